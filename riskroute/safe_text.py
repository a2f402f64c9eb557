"""Strings from users' files and options, made safe to print and to write.

* :func:`printable` — for a terminal and messages: control characters (C0 but tab, DEL, C1)
  and unpaired surrogates become visible escapes (``\\x1b``, ``\\x00``, ``\\udcff``), so a name
  cannot move the cursor, change colours or retitle the terminal (ANSI escape injection);
* :func:`xml_text`, :func:`xml_escape` — for XML outputs (KML, GPX, JUnit): the characters XML
  1.0 forbids even as references become the same visible escapes, then ``& < >`` are escaped;
* :func:`folder_name` — a name from a file name (a fleet route's config stem) made a safe
  folder name: never ``.``, ``..``, hidden, empty, with a separator or a control character;
* :func:`file_word` — a word read from a file (a GeoJSON type, an XML root element) shown only
  when it is one riskroute knows, else described by its length: a file that is not what it
  should be (a ``.env``, ``/etc/shadow``) never has its content echoed in an error.
"""

from __future__ import annotations

import re
from collections.abc import Collection

__all__ = ["file_word", "folder_name", "printable", "xml_escape", "xml_text"]

#: characters that a terminal may act on, and unpaired surrogates (undecodable bytes in argv)
_UNPRINTABLE = re.compile("[\x00-\x08\x0a-\x1f\x7f-\x9f\ud800-\udfff]")
#: characters XML 1.0 does not allow (tab, newline and carriage return are allowed)
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\ud800-\udfff\ufffe\uffff]")


def _visible(match: re.Match[str]) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def printable(text: str, *, keep_newlines: bool = False) -> str:
    """``text`` with every control character shown as an escape (``\\x1b``)."""
    if keep_newlines:
        return "\n".join(_UNPRINTABLE.sub(_visible, line) for line in str(text).split("\n"))
    return _UNPRINTABLE.sub(_visible, str(text))


def xml_text(text: str) -> str:
    """``text`` without the characters XML 1.0 forbids (shown as escapes instead)."""
    return _NOT_XML.sub(_visible, str(text))


def xml_escape(text: str) -> str:
    """:func:`xml_text`, then ``&``, ``<`` and ``>`` escaped: safe between XML tags."""
    # xml.sax.saxutils.escape's replacements, in its order: importing it imports urllib.request,
    # http.client and email (≈ 45 ms), which a command without pyproj does not need
    # (docs/benchmarks.md, "the segment walk and the terrain solve's floor")
    return xml_text(text).replace("&", "&amp;").replace(">", "&gt;").replace("<", "&lt;")


def file_word(value: object, known: Collection[str], shown: str = "{!r}") -> str:
    """A value read from a file, for an error message: formatted by ``shown`` (quoted) when it
    is in ``known``, else described (``a string of 24 characters``) so that no content of the
    file is echoed."""
    if isinstance(value, str) and value in known:
        return shown.format(value)
    if isinstance(value, str):
        return f"a string of {len(value)} characters"
    return f"a {type(value).__name__}"


def folder_name(text: str) -> str:
    """``text`` as one folder name inside another: separators and control characters become
    ``_``, and a name that is empty or starts with a dot (``.``, ``..``, ``.hidden``) gets a
    leading ``_`` (``..`` -> ``_..``), so it can neither leave its parent nor hide in it."""
    name = re.sub(r"[/\\\x00-\x1f\x7f]", "_", _UNPRINTABLE.sub("_", str(text)))
    return f"_{name}" if not name or name.startswith(".") else name

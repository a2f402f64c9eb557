"""The PDF of the report: whether WeasyPrint can run (what to install if not), the write."""

from __future__ import annotations

import re
from pathlib import Path

PDF_HELP = (
    "PDF reports need WeasyPrint and the Pango library: pip install weasyprint "
    "(or riskroute[pdf]) and apt-get install libpango-1.0-0 libpangoft2-1.0-0"
)


# ==================================================================================== writers
def pdf_available() -> str | None:
    """None when PDF output works here, else the one-line reason (naming what to install)."""
    try:
        import weasyprint  # noqa: F401
    except ImportError:
        return PDF_HELP
    except OSError as exc:  # WeasyPrint is installed but cannot load Pango
        return f"{PDF_HELP} ({' '.join(str(exc).split())[:120]})"
    return None


#: text after a tag (group 3); <style>, <script> and <title> (whose text is raw: a <wbr> in it
#: would be printed, in the PDF's title) are kept whole (group 1)
_TEXT = re.compile(r"(<(style|script|title)\b.*?</\2\s*>)|>([^<]+)", re.DOTALL | re.IGNORECASE)
#: a run of this many characters without a space or a break is given break opportunities
LONG_WORD = 24
#: ... one after every this many characters (an HTML entity counts as one and is never split)
WORD_PIECE = 12
_CHARACTER = re.compile(r"&#?\w+;|.", re.DOTALL)
_LONG_RUN = re.compile(r"(?:&#?\w+;|[^\s&<]){" + str(LONG_WORD) + ",}")


def _pieces(match: re.Match[str]) -> str:
    characters = _CHARACTER.findall(match.group(0))
    return "<wbr>".join(
        "".join(characters[i : i + WORD_PIECE]) for i in range(0, len(characters), WORD_PIECE)
    )


def printable_html(html_text: str) -> str:
    """``html_text`` with a break opportunity (``<wbr>``) every :data:`WORD_PIECE` characters of
    any text run of at least :data:`LONG_WORD` characters without a space.

    The report's stylesheet lets a table cell break inside a word in print only where the word
    would overflow (``overflow-wrap: break-word``): WeasyPrint sizes an automatic table from each
    cell's min-content width, and under ``overflow-wrap: anywhere`` finds it by laying the cell's
    text out once per character (a report laid out in 1.6× the time). A long word (a file name, a
    URL, a user's label) would then widen its column past the page; these break opportunities
    keep it inside. Only text between tags changes (no attribute, style, script or title), and only
    by ``<wbr>`` elements, which add no character to the text.
    """

    def text(match: re.Match[str]) -> str:
        if match.group(1):
            return match.group(1)
        return ">" + _LONG_RUN.sub(_pieces, match.group(3))

    return _TEXT.sub(text, html_text)


def _write_pdf(html_text: str, path: Path) -> None:
    """Lay the HTML out on A4 pages with WeasyPrint (checked with :func:`pdf_available`)."""
    import logging

    import weasyprint

    logging.getLogger("weasyprint").setLevel(logging.ERROR)
    logging.getLogger("fontTools").setLevel(logging.ERROR)
    weasyprint.HTML(string=printable_html(html_text), base_url=None).write_pdf(path)

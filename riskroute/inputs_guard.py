"""Guards on the paths a command reads and writes: no output replaces an input, no named file
of someone else's is overwritten, and (``--inputs-under DIR``) no input lies outside a folder.

The checks run before anything is computed. Paths are compared resolved (symbolic links
followed) and, for files that exist, by device and inode, so a link, a hard link or a
``../out/route.geojson`` spelling of the same file is the same file. The threat model is in
``docs/security.md``.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from riskroute.errors import InputError

__all__ = [
    "config_inputs",
    "config_urls",
    "is_own_check_report",
    "is_own_figure",
    "refuse_foreign_file",
    "refuse_inputs_outside",
    "refuse_outputs_replacing_inputs",
    "refuse_urls",
    "same_file",
]

#: the ``Software`` text a riskroute figure carries (PNG tEXt, PDF Creator, SVG metadata)
FIGURE_SOFTWARE = "riskroute"


def _keyed_sources(config: Any) -> list[tuple[str, Any]]:
    """Every file or raster URL a config reads, as ``(config key, Path or RasterURL)``."""
    found: list[tuple[str, Path | None]] = [
        ("CONFIG", Path(config.path)),
        ("route.file", config.route_path),
        ("terrain.file", config.terrain_path),
        ("harm.fatality.shelter_file", config.shelter_path),
        ("wind.file", config.wind_path),
        ("map.area", config.map_area_path),
        ("map.exclude", config.map_exclude_path),
    ]
    basemap = getattr(config, "basemap", None)
    if basemap is not None and not basemap.is_none and "://" not in basemap.source:
        candidate = config.resolve(basemap.source.strip())  # a provider's name is no file
        found.append(("basemap.source", candidate if candidate.exists() else None))
    paths = config.population_paths
    if len(paths) == 1 and config.population.by_time is None:
        found.append(("population.file", paths[0]))
    else:
        found += [(config.population.window_key(i), p) for i, p in enumerate(paths)]
    return [(key, path) for key, path in found if path is not None]


def config_inputs(config: Any) -> list[tuple[str, Path]]:
    """Every local file a :class:`~riskroute.config.Config` reads, as ``(config key, path)``.

    The config file itself is ``("CONFIG", path)``. Rasters given by URL are not files (no
    output can replace them): :func:`config_urls` lists them.
    """
    return [(key, Path(path)) for key, path in _keyed_sources(config) if not isinstance(path, str)]


def config_urls(config: Any) -> list[tuple[str, str]]:
    """The rasters a config names by URL (:class:`~riskroute.urls.RasterURL`), as
    ``(config key, url)``."""
    return [(key, str(path)) for key, path in _keyed_sources(config) if isinstance(path, str)]


def refuse_urls(urls: Iterable[tuple[str, str]], root: Path, *, file: str | Path | None) -> None:
    """Refuse every raster given by URL under ``--inputs-under DIR``: the option confines a run
    to local files under DIR, and a URL would let the config's author make the machine send
    requests (docs/security.md).

    Raises
    ------
    InputError
        At the URL's key.
    """
    for key, _url in urls:
        raise InputError(
            f"is a URL; --inputs-under {root} confines the inputs to local files under that "
            "folder (download the raster into it, or run without --inputs-under)",
            file=file,
            where=key,
        )


def same_file(a: Path, b: Path) -> bool:
    """Whether ``a`` and ``b`` are one file: the same resolved path, or the same inode."""
    return _same(_identity(a), _identity(b))


def _identity(path: Path) -> tuple[Path, tuple[int, int] | None] | None:
    """A path's resolved form and its (device, inode) when it exists; None for a symlink loop."""
    try:
        resolved = Path(path).resolve()
    except (OSError, RuntimeError):  # a symlink loop
        return None
    try:
        status = os.stat(path)
    except OSError:
        return resolved, None
    return resolved, (status.st_dev, status.st_ino)


def _same(a: tuple | None, b: tuple | None) -> bool:
    if a is None or b is None:
        return False
    return a[0] == b[0] or (a[1] is not None and a[1] == b[1])


def refuse_outputs_replacing_inputs(
    outputs: Iterable[Path],
    inputs: Iterable[tuple[str, Path]],
    *,
    file: str | Path | None,
    where: str,
) -> None:
    """Refuse, before computing, an output that would replace one of the run's inputs.

    Parameters
    ----------
    outputs : iterable of Path
        The files the command would write.
    inputs : iterable of (str, Path)
        The files it reads, with the key or option that names each.
    file : str or Path or None
        The config (or file) named in the error.
    where : str
        The option or key that chose the outputs (``output.dir``, ``--out``, ``--output``).

    Raises
    ------
    InputError
        Naming the output, the input and its key.
    """
    # each path resolved and looked up once (not once per pair)
    known = [(key, path, _identity(path)) for key, path in inputs]
    for output in outputs:
        identity = _identity(output)
        for key, path, input_identity in known:
            if _same(identity, input_identity):
                raise InputError(
                    f"the output {output} would replace the input {key} ({path}); choose "
                    "another output folder or file, or move the input",
                    file=file,
                    where=where,
                )


def refuse_inputs_outside(
    inputs: Iterable[tuple[str, Path]], root: Path, *, file: str | Path | None
) -> None:
    """Refuse any input that does not resolve to a path under ``root`` (``--inputs-under``).

    Raises
    ------
    InputError
        At the input's key, naming the folder.
    """
    base = Path(root).resolve()
    for key, path in inputs:
        try:
            resolved = Path(path).resolve()
        except (OSError, RuntimeError):
            resolved = Path(os.path.abspath(path))
        if resolved != base and base not in resolved.parents:
            raise InputError(
                f"{path} is outside {base} (--inputs-under); inputs must lie under that folder",
                file=file,
                where=key,
            )


def _head(path: Path, size: int = 65536) -> bytes:
    try:
        with open(path, "rb") as handle:
            return handle.read(size)
    except OSError:
        return b""


def is_own_check_report(path: Path) -> bool:
    """Whether ``path`` holds a report of ``riskroute check`` (text, JSON or JUnit XML)."""
    head = _head(path, 1 << 20)
    text = head.decode("utf-8", "replace")
    if '<testsuites name="riskroute check"' in text[:4096]:
        return True
    last = text.rstrip().rsplit("\n", 1)[-1]
    if re.fullmatch(r"\d+ config\(s\): .*\(exit \d\)", last):
        return True
    try:
        data = json.loads(text)
    except ValueError:
        return False
    return isinstance(data, list) and all(
        isinstance(d, dict) and {"config", "status"} <= d.keys() for d in data
    )


def is_own_figure(path: Path) -> bool:
    """Whether ``path`` is a figure riskroute drew: its ``Software`` (PNG) or ``Creator``
    (SVG, and PDF, whose information dictionary is near the end) metadata names riskroute."""
    marker = FIGURE_SOFTWARE.encode()
    if marker in _head(path):
        return True
    try:
        with open(path, "rb") as handle:
            handle.seek(max(0, os.path.getsize(path) - 65536))
            return marker in handle.read()
    except OSError:
        return False


def refuse_foreign_file(
    path: Path,
    *,
    where: str,
    force: bool,
    ours: Callable[[Path], bool],
    inputs: Iterable[tuple[str, Path]] = (),
) -> None:
    """Refuse to overwrite a named output file (``--output``, ``--plot``) that is not ours.

    An existing file that ``ours`` does not recognise as the command's own earlier output is
    refused unless ``force``; one of the command's ``inputs`` is refused always.

    Raises
    ------
    InputError
        At ``where``, naming the file.
    """
    path = Path(path)
    for key, source in inputs:
        if same_file(path, source):
            raise InputError(
                f"is the input {key}; it would be replaced: choose another file name",
                file=path,
                where=where,
            )
    if not (path.exists() or path.is_symlink()) or path.is_dir():
        return
    if not force and not ours(path):
        raise InputError(
            "exists and is not an earlier output of this command; choose another file name, "
            "or add --force to replace it",
            file=path,
            where=where,
        )

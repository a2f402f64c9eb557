"""The report rendered: section figures, the template's context, HTML and PDF.

:func:`render_html` turns a :class:`~riskroute.outputs.report.data.ReportData` into one
self-contained HTML document (CSS inline, figures as base64 PNG, no external URL); the PDF is
the same HTML laid out by WeasyPrint (A4, paginated, "Page n of N" in the footer). Nothing is
computed here: the impact distributions at the representative samples come with the data
(:attr:`~riskroute.outputs.report.data.ReportData.models`, :mod:`riskroute.pipeline.report`).

Sections, in order: 1 verdict (fatalities per flight hour against the target, SORA 2.5 intrinsic
ground risk class from the highest population density in the ground-risk footprint), 2 map and
risk along the route, 3 hotspots, 4 impact model at representative samples, 5 assumptions (every
config parameter, models, data provenance, software, method and references).
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

from riskroute.errors import InputError
from riskroute.outputs.report.context import build_context, sci
from riskroute.outputs.report.data import ReportData
from riskroute.outputs.report.map_layers import MAX_HOTSPOTS, hotspots
from riskroute.outputs.report.pdf import PDF_HELP, _write_pdf, pdf_available

__all__ = [
    "MAX_HOTSPOTS",
    "PDF_HELP",
    "build_context",
    "hotspots",
    "pdf_available",
    "render_html",
    "sci",
    "write_html_report",
    "write_pdf_report",
    "write_reports",
]


@functools.cache
def _environment():
    """The report's Jinja2 environment, made once per process: it keeps its compiled templates
    (compiling report.html.j2 took about 0.1 s of every report) and recompiles one whose file
    changed."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("riskroute", "templates"),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["sci"] = sci
    env.filters["pct"] = lambda x, d=1: (
        "—" if x is None or not math.isfinite(float(x)) else f"{100 * float(x):.{d}f} %"
    )
    env.filters["num"] = lambda x, d=0: (
        "—" if x is None or not math.isfinite(float(x)) else f"{float(x):,.{d}f}"
    )
    env.filters["path"] = _breakable_path
    env.filters["raw"] = lambda x: repr(float(x)) if x is not None else ""
    return env


def _breakable_path(value: Any) -> Any:
    """A file path that may wrap after each ``/`` (and nowhere inside a name), HTML-escaped."""
    import markupsafe

    return markupsafe.Markup("/<wbr>").join(markupsafe.escape(str(value)).split("/"))


def render_html(data: ReportData) -> str:
    """The report as one self-contained HTML document."""
    env = _environment()
    css = env.loader.get_source(env, "report.css")[0]
    return env.get_template("report.html.j2").render(css=css, **build_context(data))


#: id(outcome) -> (weak reference to it, rendered HTML): html and pdf of one run render once
_RENDERED: dict[int, tuple[Any, str]] = {}


def _html_of_outcome(outcome: Any) -> str:
    import weakref

    cached = _RENDERED.get(id(outcome))
    if cached is not None and cached[0]() is outcome:
        return cached[1]
    text = render_html(ReportData.from_outcome(outcome))
    for key in [k for k, (ref, _) in _RENDERED.items() if ref() is None]:
        del _RENDERED[key]
    _RENDERED[id(outcome)] = (weakref.ref(outcome), text)
    return text


def write_html_report(outcome: Any, path: Path) -> None:
    """report.html of a run (the writer :func:`riskroute.outputs.write_outputs` calls)."""
    Path(path).write_text(_html_of_outcome(outcome), encoding="utf-8")


def write_pdf_report(outcome: Any, path: Path) -> None:
    """report.pdf of a run (the writer :func:`riskroute.outputs.write_outputs` calls)."""
    problem = pdf_available()
    if problem:
        raise InputError(problem, where="output.formats: pdf")
    _write_pdf(_html_of_outcome(outcome), Path(path))


def write_reports(
    data: ReportData, directory: str | Path, formats: tuple[str, ...] = ("html", "pdf")
) -> list[Path]:
    """Render once and write report.html and/or report.pdf atomically into ``directory``.

    The PDF's dependencies are checked before anything is written; the files are staged and
    moved into place together (:mod:`riskroute.outputs.staging`).
    """
    from riskroute.outputs.staging import move_into_place, staging_folder

    directory = Path(directory)
    if "pdf" in formats:
        problem = pdf_available()
        if problem:
            raise InputError(problem, where="--format pdf")
    text = render_html(data)
    with staging_folder(directory) as staging:
        staged = []
        for fmt in formats:
            target = staging / f"report.{fmt}"
            if fmt == "html":
                target.write_text(text, encoding="utf-8")
            else:
                _write_pdf(text, target)
            staged.append(target)
        return move_into_place(staged, directory)

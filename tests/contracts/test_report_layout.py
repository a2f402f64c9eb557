"""The report fits its pages: every bundled config's report laid out by WeasyPrint, box by box.

Each bundled config runs once (1,000 draws, html only; the configs with a ``map:`` section make
their risk map first, so its page is laid out too) and the report is laid out with
``weasyprint.HTML(...).render()`` as the PDF writer lays it out (after
:func:`riskroute.outputs.report.pdf.printable_html`). On every page, every layout box must stay
inside the page's content box (nothing clipped at the edge, no column of a table off the page),
no page may end in a heading (the heading would stand alone, its content on the next page), and
no page before the last may be more than 80 % empty.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import invoke, map_furniture_problems

REPO = Path(__file__).resolve().parents[2]
CONFIGS = sorted((REPO / "configs").glob("*.yaml"))

#: tolerance of the box geometry [CSS px]: rounding of the layout, not a visible overflow
EPS = 0.5
#: a page before the last must be filled to at least this share of its content box's height
MIN_FILL = 0.2


def _walk(box, in_heading=False):
    heading = in_heading or getattr(box, "element_tag", None) in ("h1", "h2", "h3", "h4")
    yield box, heading
    for child in getattr(box, "children", None) or []:
        yield from _walk(child, heading)


def layout_problems(html: str) -> list[str]:
    """What does not fit in the PDF layout of ``html``, one line per problem (empty: it fits)."""
    import weasyprint
    from weasyprint.formatting_structure import boxes

    document = weasyprint.HTML(string=html).render()
    problems: list[str] = []
    count = len(document.pages)
    for number, page in enumerate(document.pages, start=1):
        page_box = page._page_box
        x0, y0 = page_box.content_box_x(), page_box.content_box_y()
        x1, y1 = x0 + page_box.width, y0 + page_box.height
        bottom, last = y0, None
        outside: set[str] = set()
        for child in page_box.children:
            if isinstance(child, boxes.MarginBox):
                continue
            for box, heading in _walk(child):
                width, height = box.border_width(), box.border_height()
                if width <= 0:
                    continue
                left = box.position_x + (box.margin_left or 0)
                top = box.position_y + (box.margin_top or 0)
                if left < x0 - EPS or left + width > x1 + EPS or top + height > y1 + EPS:
                    outside.add(f"<{box.element_tag}>")
                if isinstance(box, (boxes.LineBox, boxes.ReplacedBox)) and height > 0:
                    end = top + height
                    if end >= bottom - EPS:
                        bottom, last = max(bottom, end), ("heading" if heading else "content")
        for tag in sorted(outside):
            problems.append(f"page {number}: a {tag} box leaves the page's content area")
        if last == "heading":
            problems.append(f"page {number}: ends in a heading")
        fill = (bottom - y0) / (y1 - y0)
        if number < count and fill < MIN_FILL:
            problems.append(f"page {number} of {count}: {100 * (1 - fill):.0f} % empty")
    return problems


def test_the_checker_sees_overflow_lone_headings_and_empty_pages():
    """The checker's power: a too-wide table, a heading at the foot of a page, an empty page."""
    pytest.importorskip("weasyprint")
    page = "<style>@page { size: A4; margin: 20mm }</style>"
    wide = (
        page
        + "<table><tr>"
        + "<td style='white-space:nowrap'>xxxxxxxxxx</td>" * 20
        + "</tr></table>"
    )
    assert any("leaves the page" in p for p in layout_problems(wide))
    filler = "<p style='margin:0; height: 245mm'>text</p>"
    lone = page + filler + "<h2>Heading</h2><p style='break-before: page'>next</p>"
    assert any("ends in a heading" in p for p in layout_problems(lone))
    empty = page + "<p>one line</p><p style='break-before: page'>next page</p>"
    assert any("% empty" in p for p in layout_problems(empty))
    assert layout_problems(page + "<h2>Heading</h2><p>text</p>") == []


@pytest.mark.slow
@pytest.mark.parametrize("config", CONFIGS, ids=[c.stem for c in CONFIGS])
def test_every_bundled_report_fits_its_pages(config, tmp_path, monkeypatch):
    pytest.importorskip("weasyprint")
    from riskroute.outputs.report import map_figure

    drawn = []  # the map figures the report draws (section 2), kept to check their furniture
    draw_map = map_figure.draw_map
    monkeypatch.setattr(map_figure, "draw_map", lambda *a: drawn.append(draw_map(*a)) or drawn[-1])
    sets = ["--set", "simulation.draws=1000"]
    has_map = any(line.startswith("map:") for line in config.read_text().splitlines())
    if has_map:  # a coarse map: its page is laid out the same, at a fifth of the cost
        coarse = ["--set", "map.resolution_m=100", "--set", "map.headings=4"]
        result = invoke(["map", str(config), "--out", str(tmp_path), "--quiet", *sets, *coarse])
        assert result.exit_code == 0, result.output
    formats = ["--set", "output.formats=[json, csv, geojson, geotiff, html]"]
    result = invoke(["run", str(config), "--out", str(tmp_path), "--quiet", *sets, *formats])
    assert result.exit_code == 0, result.output
    html = (tmp_path / "report.html").read_text(encoding="utf-8")
    if has_map:  # the risk map in the --out folder is on its page, and laid out
        assert "no map was found" not in html and 'alt="Risk map of the area' in html
    from riskroute.outputs.report.pdf import printable_html

    assert layout_problems(printable_html(html)) == []
    # the map figure of section 2, as the report drew it: its legend, scale bar and north
    # arrow off the data
    assert len(drawn) == 1
    assert map_furniture_problems(drawn[0]) == []


def test_a_long_word_in_a_table_stays_on_the_page_in_print():
    """A 180-character file name in a plain cell of a two-column table, with the report's own
    stylesheet: in print a cell breaks inside a word only where it would overflow, so without
    the PDF writer's break opportunities the word widens its column off the page; with them
    it stays on it."""
    pytest.importorskip("weasyprint")
    from riskroute.outputs.report.pdf import printable_html

    css = (REPO / "riskroute" / "templates" / "report.css").read_text(encoding="utf-8")
    word = "/home/operator/" + "flight_plan_without_any_space_" * 5 + "final.plan"
    key = "sora.contingency_volume.position_holding_error_m"
    html = (
        f"<style>{css}</style><table class='params'><tr><td>{key}</td><td>{word}</td></tr></table>"
    )
    assert any("leaves the page" in p for p in layout_problems(html))
    assert layout_problems(printable_html(html)) == []


@pytest.mark.parametrize("span_m", [120.0, 199.0, 480.0, 2100.0, 4990.0, 51_000.0])
@pytest.mark.parametrize("width_in", [2.2, 7.0])
def test_scale_bar_labels_never_collide_and_sit_under_the_frame(span_m, width_in):
    """Any span on a narrow or a wide map: the two scale labels (0 and a round length of at
    least a tenth of the frame) and the N stay apart, under the frame, on the figure."""
    from riskroute.outputs.report._figure_style import _figure, scale_and_north_below

    figure = _figure(width_in, width_in + 1.0)
    ax = figure.add_subplot()
    ax.set_xlim(0.0, span_m)
    ax.set_ylim(0.0, span_m)
    ax.set_aspect("equal")
    ax.set_xlabel("longitude")
    labels = scale_and_north_below(ax, span_m, 12.0)
    assert len(labels) == 3 and labels[0].get_text() == "0" and labels[2].get_text() == "N"
    assert map_furniture_problems(figure) == []


def test_the_furniture_checker_sees_overlaps():
    """The checker's power: a legend on the data, labels on each other."""
    from matplotlib.lines import Line2D

    from riskroute.outputs.report._figure_style import _figure

    figure = _figure(5.0, 5.0)
    ax = figure.add_subplot()
    for text in ("0", "100", "N", "north"):
        ax.text(0.5, -0.2, text, transform=ax.transAxes, gid="scale-label", clip_on=False)
    ax.legend(handles=[Line2D([], [], label="route")], loc="upper left")
    problems = map_furniture_problems(figure)
    assert "'legend' lies on the map" in problems
    assert "'0' overlaps '100'" in problems

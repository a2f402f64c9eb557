"""The PDF writer's break opportunities in long words (riskroute.outputs.report.pdf)."""

from __future__ import annotations

import re

from riskroute.outputs.report.pdf import LONG_WORD, WORD_PIECE, printable_html


def test_only_long_runs_of_text_get_break_opportunities_and_the_text_is_unchanged():
    word = "a" * (3 * WORD_PIECE + 5)
    short = "b" * (LONG_WORD - 1)
    html = f"<p>{short} {word}</p>"
    out = printable_html(html)
    assert out.replace("<wbr>", "") == html
    assert out == f"<p>{short} " + "<wbr>".join(["a" * WORD_PIECE] * 3 + ["a" * 5]) + "</p>"


def test_attributes_styles_scripts_and_entities_are_left_whole():
    long = "x" * 60
    html = (
        f"<title>{long}</title>"
        f'<style>.c{{background:url("{long}")}}</style><script>var s = "{long}";</script>'
        f'<img alt="{long}" src="data:image/png;base64,{long}"><td>{"&amp;" * 30}</td>'
    )
    out = printable_html(html)
    assert out.replace("<wbr>", "") == html
    head, cell = out.split("<td>")
    assert "<wbr>" not in head  # nothing in the title, the style, the script, the attributes
    pieces = cell.removesuffix("</td>").split("<wbr>")
    assert all(re.fullmatch(r"(&amp;)+", p) for p in pieces)  # no entity cut in two
    assert len(pieces) == 3  # 30 entities, 12 characters a piece

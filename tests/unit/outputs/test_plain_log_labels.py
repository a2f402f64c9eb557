"""plain_log_labels: a log axis' and a colour bar's labels in Unicode, the same ticks labelled."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.ticker import ScalarFormatter

from riskroute.outputs.figures import plain_log_labels, plain_power


@pytest.mark.parametrize(
    "label, text",
    [
        (r"$\mathdefault{10^{-6}}$", "10⁻⁶"),
        (r"$\mathdefault{10^{0}}$", "10⁰"),
        (r"$\mathdefault{10^{12}}$", "10¹²"),
        (r"$\mathdefault{2\times10^{-7}}$", "2×10⁻⁷"),
        (r"$\mathdefault{6\times10^{3}}$", "6×10³"),
        ("", ""),
        ("0.5", "0.5"),
        (r"$\mathdefault{1.5\times10^{-7}}$", r"$\mathdefault{1.5\times10^{-7}}$"),  # not ours
        (r"$\mathdefault{-10^{-3}}$", r"$\mathdefault{-10^{-3}}$"),
    ],
)
def test_a_power_of_ten_in_superscripts_anything_else_as_it_is(label, text):
    assert plain_power(label) == text


def _figure(wrap: bool) -> tuple[Figure, object, object]:
    fig = Figure(figsize=(6.0, 4.0))
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2)
    left.set_yscale("log")
    left.set_ylim(1e-10, 3e-6)
    left.plot([0, 1], [1e-9, 1e-7])
    image = right.imshow(np.linspace(1.5e-7, 7e-6, 100).reshape(10, 10), norm=LogNorm(1.5e-7, 7e-6))
    bar = fig.colorbar(image, ax=right)
    if wrap:
        plain_log_labels(fig)
    fig.canvas.draw()
    return fig, left, bar


def test_the_same_ticks_are_labelled_with_the_same_numbers():
    _, left0, bar0 = _figure(wrap=False)
    _, left1, bar1 = _figure(wrap=True)
    for axis0, axis1 in ((left0.yaxis, left1.yaxis), (bar0.ax.yaxis, bar1.ax.yaxis)):
        for get in ("get_majorticklabels", "get_minorticklabels"):
            before = [t.get_text() for t in getattr(axis0, get)()]
            after = [t.get_text() for t in getattr(axis1, get)()]
            assert [plain_power(b) for b in before] == after
            assert not any("$" in a for a in after)
    # the colour bar spans 1.7 decades: its minor ticks carry labels (2×10⁻⁷ …), the axis' own
    # choice, kept
    minor = [t.get_text() for t in bar1.ax.yaxis.get_minorticklabels() if t.get_text()]
    assert "2×10⁻⁷" in minor and "6×10⁻⁶" in minor
    assert [t.get_text() for t in bar1.ax.yaxis.get_majorticklabels()] == ["10⁻⁷", "10⁻⁶", "10⁻⁵"]


def test_a_linear_axis_keeps_its_formatter():
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.plot([0, 1], [0, 2])
    plain_log_labels(fig)
    assert isinstance(ax.yaxis.get_major_formatter(), ScalarFormatter)

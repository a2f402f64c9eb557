"""The risk profile's minor log grid: one line at each 2–9 × 10^k inside the limits, no ticks."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from riskroute.outputs.report.figures import _minor_log_grid


@pytest.mark.parametrize("low, high", [(1e-10, 3e-6), (6.7e-11, 2.5e-5), (2.5e-9, 8e-9)])
def test_one_line_per_minor_value_inside_the_limits(low, high):
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.set_yscale("log")
    ax.set_ylim(low, high)
    _minor_log_grid(ax, low, high)
    (lines,) = ax.collections
    ys = sorted(segment[0][1] for segment in lines.get_segments())
    expected = [
        m * 10.0**k for k in range(-12, 0) for m in range(2, 10) if low < m * 10.0**k < high
    ]
    assert ys == pytest.approx(expected, rel=1e-12) and len(ys) == len(expected)
    # each line spans the axes (x in axes units), and matplotlib draws no minor ticks
    assert all(segment[0][0] == 0.0 and segment[1][0] == 1.0 for segment in lines.get_segments())
    fig.canvas.draw()
    assert len(ax.yaxis.get_minorticklocs()) == 0
    assert np.all(lines.get_alpha() == 0.12)

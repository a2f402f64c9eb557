"""save_raster: the constrained layout run once, the same pixels as matplotlib's savefig."""

from __future__ import annotations

import io

import numpy as np
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from riskroute.outputs.figures import save_raster


class _Counter(Artist):
    """An invisible artist that counts how often the figure draws it."""

    def __init__(self) -> None:
        super().__init__()
        self.draws = 0

    def draw(self, renderer) -> None:
        self.draws += 1


def _figure() -> tuple[Figure, _Counter]:
    """Two axes with shared x, a log axis, a legend outside, a colour bar and a title: what the
    constrained layout has to make room for."""
    fig = Figure(figsize=(6.0, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True)
    x = np.linspace(0.0, 10.0, 200)
    top.semilogy(x, np.exp(x), label="a long legend label, placed outside the axes")
    top.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))
    image = bottom.imshow(np.outer(x, x), aspect="auto", extent=(0, 10, 0, 1))
    fig.colorbar(image, ax=bottom, label="colour bar [units]")
    bottom.set_xlabel("distance [km]")
    fig.suptitle("A title over both")
    counter = _Counter()
    fig.add_artist(counter)
    return fig, counter


def test_the_same_png_with_one_draw_instead_of_two():
    reference, ref_counter = _figure()
    expected = io.BytesIO()
    reference.savefig(expected, format="png", dpi=120, metadata={"Software": None})
    assert ref_counter.draws == 2  # matplotlib's savefig: a draw to lay out, a draw to render

    fig, counter = _figure()
    got = io.BytesIO()
    save_raster(fig, got, 120, format="png", metadata={"Software": None})
    assert counter.draws == 1
    assert got.getvalue() == expected.getvalue()
    assert fig.get_layout_engine() is None


def test_a_figure_without_a_layout_engine_is_saved_as_is():
    fig = Figure(figsize=(3.0, 2.0))
    FigureCanvasAgg(fig)
    fig.subplots().plot([0, 1], [1, 0])
    expected = io.BytesIO()
    fig.savefig(expected, format="png", dpi=80)
    got = io.BytesIO()
    save_raster(fig, got, 80, format="png")
    assert got.getvalue() == expected.getvalue()

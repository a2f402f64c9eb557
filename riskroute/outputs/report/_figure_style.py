"""What every report figure shares: the Agg canvas, fonts, DPI, the PNG bytes, risk colours."""

from __future__ import annotations

import io
import math
from typing import Any

#: matplotlib colour of each band of :data:`riskroute.outputs.kml.RISK_BANDS` (same bounds)
RISK_COLOURS = ("#1a9641", "#a6d96a", "#fdd835", "#fd8d3c", "#d7191c")

_DPI = 150

_FONT: dict[str, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 8.5,
    "axes.titlesize": 9.5,
    "axes.labelsize": 8.5,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 7.5,
    "ytick.labelsize": 7.5,
}


def _figure(width_in: float, height_in: float):
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    params: Any = matplotlib.rcParams  # typed by key; _FONT holds valid keys
    params.update(_FONT)
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def figure_png(fig, dpi: int = _DPI) -> bytes:
    """The figure as PNG bytes (no timestamp metadata: identical figures give identical bytes)."""
    from riskroute.outputs.figures import plain_log_labels, save_raster

    plain_log_labels(fig)
    buffer = io.BytesIO()
    save_raster(fig, buffer, dpi, format="png", metadata={"Software": None})
    return buffer.getvalue()


def nice_length(length: float) -> float:
    """A round length (1, 2 or 5 × 10^k) at or below ``length``."""
    if not length > 0:
        return 1.0
    exponent = math.floor(math.log10(length))
    for step in (5.0, 2.0, 1.0):
        value = step * 10.0**exponent
        if value <= length:
            return value
    return 10.0**exponent


#: how far below the map's frame the scale bar and north arrow sit (under the tick labels and
#: the axis label) [pt]
FURNITURE_BELOW_PT = 36.0


def scale_and_north_below(
    ax: Any, span_m: float, north_deg: float, *, north_note: bool = True
) -> list[Any]:
    """A scale bar and a north arrow in the margin under a map's frame, clear of the data.

    The bar is a round length (:func:`nice_length` of a quarter of the span, so at least a tenth
    of the frame's width) in two halves, labelled only at its ends, ``0`` and its length: two
    labels at least a tenth of the frame apart never collide. The arrow at the right points to
    true north.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The map, its x axis spanning ``span_m``.
    span_m : float
        Width of the map frame [m].
    north_deg : float
        Direction of true north, counter-clockwise from the frame's up [deg].
    north_note : bool
        Say beside the arrow how far true north is from grid north (a projected frame).

    Returns
    -------
    list
        The labels drawn (the scale bar's two, then ``N``), for layout checks.
    """
    from matplotlib.transforms import offset_copy

    def at(dx_pt: float = 0.0, dy_pt: float = 0.0) -> Any:
        """Axes-fraction x, y in points from the frame's bottom edge (below it)."""
        return offset_copy(
            ax.transAxes, fig=ax.figure, x=dx_pt, y=dy_pt - FURNITURE_BELOW_PT, units="points"
        )

    bar = nice_length(span_m / 4.0)
    frac = bar / span_m
    line = {"transform": at(), "clip_on": False, "solid_capstyle": "butt"}
    ax.plot([0.0, frac], [0.0, 0.0], color="black", lw=5.5, **line)
    ax.plot([frac / 2, frac], [0.0, 0.0], color="white", lw=3.8, **line)
    label = f"{bar / 1000:g} km" if bar >= 1000 else f"{bar:g} m"
    texts = [
        ax.text(
            x,
            0.0,
            text,
            transform=at(dy_pt=5.0),
            ha="center",
            va="bottom",
            fontsize=7,
            gid="scale-label",
        )
        for x, text in ((0.0, "0"), (frac, label))
    ]
    for text in texts:
        text.set_clip_on(False)
    sin, cos = math.sin(math.radians(north_deg)), math.cos(math.radians(north_deg))
    tail = (0.985, 0.0)
    ax.annotate(
        "",
        xy=tail,
        xycoords=at(-16.0 * sin, -8.0 + 16.0 * cos),
        xytext=tail,
        textcoords=at(0.0, -8.0),
        annotation_clip=False,
        arrowprops={"arrowstyle": "-|>", "color": "black", "linewidth": 1.4},
        gid="north-arrow",
    )
    north = ax.text(
        tail[0],
        0.0,
        "N",
        transform=at(-19.0 * sin, -8.0 + 19.0 * cos),
        ha="center",
        va="bottom",
        fontsize=9,
        fontweight="bold",
        clip_on=False,
        gid="north-label",
    )
    if not north_note:
        return [*texts, north]
    ax.text(
        tail[0] - 0.03,
        0.0,
        f"north ({north_deg:+.2f}° from grid north)",
        transform=at(dy_pt=-2.0),
        ha="right",
        va="center",
        fontsize=6.5,
        clip_on=False,
        gid="north-label",
    )
    return [*texts, north]

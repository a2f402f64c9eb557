"""The impact distance density with its fits: the one figure ``riskroute descent --plot`` saves and
the report's impact model (section 4) shows.

:func:`draw_distance_density` draws what a reader of la Cour-Harbo (2020, section 2 and its
distance-distribution figures) expects on one matplotlib axes: the density histogram of the
Monte Carlo impact distances with the least-squares skew-normal and log-normal fits on top.
:func:`plot_distance_densities` saves one such panel per altitude. matplotlib is imported
lazily and drawn with the Agg canvas (no display needed).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from riskroute import __version__

if TYPE_CHECKING:
    from riskroute.descent import DistanceFits, ImpactSamples

__all__ = ["draw_distance_density", "plain_log_labels", "plot_distance_densities", "save_raster"]


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
_MATHTEXT_POWER = re.compile(r"^\$\\mathdefault\{(?:(\d+)\\times)?10\^\{(-?\d+)\}\}\$$")


def plain_power(label: str) -> str:
    """``$\\mathdefault{2\\times10^{-7}}$`` → ``2×10⁻⁷``: a log axis' mathtext label as text.

    The labels matplotlib's :class:`~matplotlib.ticker.LogFormatterSciNotation` writes (a power
    of ten, or a digit times one) in Unicode superscripts. Any other label is returned as it is.
    """
    m = _MATHTEXT_POWER.match(label)
    if m is None:
        return label
    power = "10" + m[2].translate(_SUPERSCRIPT)
    return f"{m[1]}×{power}" if m[1] else power


def plain_log_labels(fig: Any) -> None:
    """Label every log axis and colour bar of ``fig`` in Unicode instead of mathtext, with the
    same ticks labelled.

    matplotlib parses each mathtext label again for every renderer, that is for every figure
    saved: 0.1 s of a map PNG's 0.45 s, with its colour bar's 15 labels. Each axis' own
    formatter still chooses which ticks get a label and the number; :func:`plain_power` only
    writes it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Its axes' formatters other than matplotlib's log ones are left alone.
    """
    from matplotlib.ticker import Formatter, LogFormatterSciNotation

    class _Plain(Formatter):
        def __init__(self, inner: Any) -> None:
            self.inner = inner

        def set_axis(self, axis: Any) -> None:
            super().set_axis(axis)
            self.inner.set_axis(axis)

        def set_locs(self, locs: Any) -> None:
            self.inner.set_locs(locs)

        def __call__(self, x: float, pos: int | None = None) -> str:
            return plain_power(self.inner(x, pos))

        def format_data(self, value: float) -> str:
            return str(self.inner.format_data(value))

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for get, put in (
                (axis.get_major_formatter, axis.set_major_formatter),
                (axis.get_minor_formatter, axis.set_minor_formatter),
            ):
                formatter = get()
                if isinstance(formatter, LogFormatterSciNotation):
                    put(_Plain(formatter))


def save_raster(fig: Any, target: Any, dpi: float, **savefig_kwargs: Any) -> None:
    """``fig.savefig(target, dpi=dpi, …)`` for a raster format, its layout engine run once.

    matplotlib's ``savefig`` with a layout engine (the figures' ``constrained``) first draws the
    whole figure without rendering, to lay it out, then draws it again to render, laying it
    out a second time: two layout passes and a draw that is thrown away. Here the engine runs
    once, at the output's DPI, and is then removed, so that ``savefig`` draws once with the
    positions it found. The pixels are the same (every report figure of the bundled configs,
    byte for byte); a bundled report renders 14 % faster (docs/benchmarks.md "Report figures").

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        With an Agg canvas; its layout engine, if any, is removed.
    target : str, path or file-like
        Where ``savefig`` writes.
    dpi : float
        Output resolution [dots per inch].
    **savefig_kwargs
        Passed on (``format``, ``metadata``, …): a raster format only (a vector backend lays out
        at its own 72 dpi).
    """
    import matplotlib

    engine = fig.get_layout_engine()
    if engine is not None:
        fig.set_dpi(dpi)
        engine.execute(fig)
        # None with these two off removes the engine (not a place-holder, which savefig
        # would still draw for)
        off: Any = {"figure.autolayout": False, "figure.constrained_layout.use": False}
        with matplotlib.rc_context(off):
            fig.set_layout_engine(None)
    fig.savefig(target, dpi=dpi, **savefig_kwargs)


def _skew_label(fits: DistanceFits) -> str:
    s = fits.skew_normal
    return f"skew normal: ξ={s.xi:.3g} m, ω={s.omega:.3g} m, α={s.alpha:.3g}, C={s.C:.3f}"


def _log_label(fits: DistanceFits) -> str:
    f = fits.log_normal
    return f"log normal: μ={f.mu:.4g}, σ={f.sigma:.3g}, C={f.C:.3f}"


def draw_distance_density(
    ax: Any, fits: DistanceFits, draws: int, *, legend_fontsize: str | float = "x-small"
) -> None:
    """Draw the distance density histogram and both fitted curves on ``ax``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    fits : riskroute.descent.DistanceFits
        The fits of :func:`riskroute.descent.fit_distance_density` (histogram and curves).
    draws : int
        Number of Monte Carlo draws behind the histogram (for the legend).
    legend_fontsize : str or float
        Font size of the legend.
    """
    edges = fits.bin_edges
    ax.stairs(fits.density, edges, fill=True, color="0.78", label=f"Monte Carlo, {draws:,} draws")
    x = np.linspace(edges[0], edges[-1], 400)
    ax.plot(x, fits.skew_normal.pdf(x), color="tab:blue", lw=1.8, label=_skew_label(fits))
    ax.plot(x, fits.log_normal.pdf(x), color="tab:red", lw=1.5, ls="--", label=_log_label(fits))
    ax.set_xlabel("impact distance along the flight direction x [m]")
    ax.set_ylabel("probability density [1/m]")
    # Head room above the histogram so that the legend does not cover it.
    top = max(float(np.max(fits.density)), float(np.max(fits.skew_normal.pdf(x))))
    ax.set_ylim(0.0, 1.45 * top)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=legend_fontsize, loc="upper right", framealpha=0.9)


def plot_distance_densities(
    panels: Sequence[tuple[ImpactSamples, DistanceFits]],
    path: str | Path,
    *,
    title: str | None = None,
    dpi: int = 120,
) -> Path:
    """Save the distance density histograms with both fitted curves, one panel per altitude.

    Parameters
    ----------
    panels : sequence of (ImpactSamples, DistanceFits)
        One entry per altitude: the draws (for the altitude and the number of draws) and the
        fits of :func:`riskroute.descent.fit_distance_density` (histogram and curves).
    path : str or Path
        Output file; the format follows the suffix (``.png``, ``.pdf``, ``.svg`` ...).
    title : str, optional
        Figure title (e.g. the aircraft and the descent model).
    dpi : int
        Resolution of raster formats [dots per inch].

    Returns
    -------
    Path
        The file written.
    """
    if not panels:
        raise ValueError("nothing to plot: no altitudes")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    path = Path(path)
    ncols = min(3, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig = Figure(figsize=(5.2 * ncols, 4.0 * nrows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    for ax, (samples, fits) in zip(axes, panels):
        draw_distance_density(ax, fits, samples.draws)
        ax.set_title(f"altitude {samples.altitude_m:g} m")
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    if path.suffix.lower() in ("", ".png"):
        save_raster(fig, path, dpi, metadata={"Software": f"riskroute {__version__}"})
    else:
        fig.savefig(path, dpi=dpi, metadata={"Creator": f"riskroute {__version__}"})
    return path

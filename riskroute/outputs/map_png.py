"""risk_map.png and plan.png: the quicklook of a risk map, with the context a reader needs.

The map is drawn in its own CRS with a lon/lat graticule labelled at the frame's edges (the
report's, :mod:`riskroute.outputs.report.map_layers`), a colour bar always (with a note when no
cell is above zero), and a scale bar and a north arrow in the margin below the map, clear of the
data. ``plan.png`` adds the areas the plan may not enter, the start and goal, the straight line
between them and the planned route (:class:`PlanLayers`). With a basemap (``outcome.basemap``,
:mod:`riskroute.outputs.basemap`) its roads, water, buildings and place names or its tiles are
drawn under the data, with their attribution; without one nothing is fetched.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["PlanLayers", "map_figure", "write_map_png"]

#: cells read at a time for the quicklook [count]
QUICKLOOK_STRIP_CELLS = 4_000_000


@dataclass(frozen=True)
class PlanLayers:
    """What ``plan.png`` draws over the map, in lon/lat [deg].

    Attributes
    ----------
    start, goal : (lon, lat)
    straight : (lon array, lat array)
        The straight line from start to goal.
    excluded : list of (n, 2) arrays
        Outer rings of the areas the plan may not enter.
    """

    start: tuple[float, float]
    goal: tuple[float, float]
    straight: tuple[np.ndarray, np.ndarray]
    excluded: list[np.ndarray] = field(default_factory=list)


def _mean_worst(risk_map: Any) -> tuple[np.ndarray, np.ndarray, int]:
    """The mean and worst bands for display: at most ~1000 cells a side (block means and
    maxima; the files keep every cell), read in strips of whole blocks (a tiled map is never
    in memory whole)."""
    grid = risk_map.grid
    step = max(1, math.ceil(max(grid.width, grid.height) / 1000))
    strip = step * max(1, QUICKLOOK_STRIP_CELLS // (step * grid.width))
    means, worsts = [], []
    for row0 in range(0, grid.height, strip):
        mean, worst = risk_map.mean_worst_rows(row0, min(row0 + strip, grid.height))
        if step > 1:
            mean, worst = _block_mean(mean, step), _block_max(worst, step)
        means.append(mean)
        worsts.append(worst)
    return np.concatenate(means), np.concatenate(worsts), step


def _margin_scale_and_north(ax: Any, span_m: float, north_deg: float) -> None:
    """A scale bar (two halves) and a north arrow under the map's frame, outside the data."""
    from riskroute.outputs.report._figure_style import nice_length

    bar = nice_length(span_m / 5.0)
    frac = bar / span_m
    y = -0.16
    for k, colour in enumerate(("black", "white")):
        ax.add_patch(_rectangle((k * frac / 2, y), frac / 2, 0.018, colour, ax.transAxes))
    label = f"{bar / 1000:g} km" if bar >= 1000 else f"{bar:g} m"
    for x, text in ((0.0, "0"), (frac, label)):
        ax.text(
            x,
            y + 0.03,
            text,
            transform=ax.transAxes,
            ha="center",
            va="bottom",
            fontsize=7,
            clip_on=False,
        )
    sin, cos = math.sin(math.radians(north_deg)), math.cos(math.radians(north_deg))
    ax.annotate(
        "",
        xy=(0.97 - 0.02 * sin, y + 0.05 * cos),
        xytext=(0.97, y - 0.01),
        xycoords="axes fraction",
        textcoords="axes fraction",
        annotation_clip=False,
        arrowprops={"arrowstyle": "-|>", "color": "black", "linewidth": 1.4},
    )
    ax.text(
        0.97 - 0.022 * sin,
        y + 0.055 * cos,
        "N",
        transform=ax.transAxes,
        ha="center",
        va="bottom",
        fontsize=9,
        fontweight="bold",
        clip_on=False,
    )
    ax.text(
        0.90,
        y + 0.005,
        f"north ({north_deg:+.2f}° from grid north)",
        transform=ax.transAxes,
        ha="right",
        va="center",
        fontsize=6.5,
        clip_on=False,
    )


def _rectangle(xy: tuple[float, float], width: float, height: float, colour: str, transform: Any):
    from matplotlib.patches import Rectangle

    return Rectangle(
        xy, width, height, fc=colour, ec="black", lw=0.7, transform=transform, clip_on=False
    )


def write_map_png(
    outcome: Any, path: Path, *, plan: PlanLayers | None = None, title: str | None = None
) -> None:
    """risk_map.png (or plan.png with ``plan``): :func:`map_figure` saved as a PNG."""
    import matplotlib.pyplot as plt

    from riskroute.outputs.figures import plain_log_labels

    fig = map_figure(outcome, plan=plan, title=title)
    plain_log_labels(fig)
    fig.savefig(path, bbox_inches="tight", pad_inches=0.15)
    plt.close(fig)


def map_figure(outcome: Any, *, plan: PlanLayers | None = None, title: str | None = None) -> Any:
    """The quicklook as a matplotlib figure: the mean over headings on a log colour scale, the
    target contour (worst heading), the config's (or planned) route, and the context of the
    module docstring."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pyproj
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Polygon as PolygonPatch

    from riskroute.outputs.basemap import draw_basemap
    from riskroute.outputs.report.map_figure import _draw_graticule
    from riskroute.outputs.report.map_layers import _graticule

    risk_map = outcome.risk_map
    grid = risk_map.grid
    target = risk_map.target_fatalities_per_flight_hour
    mean, worst, step = _mean_worst(risk_map)
    positive = mean[np.isfinite(mean) & (mean > 0)]
    t = grid.transform
    x0, y1 = t.c, t.f
    x1, y0 = x0 + grid.width * grid.resolution_m, y1 - grid.height * grid.resolution_m
    extent = (x0, x1, y0, y1)
    aspect = (y1 - y0) / (x1 - x0) if x1 > x0 else 1.0
    fig, ax = plt.subplots(figsize=(8.0, max(3.0, min(12.0, 7.0 * aspect)) + 1.2), dpi=120)
    ax.set_facecolor("#dddddd")
    vmax = float(positive.max()) if positive.size else max(target, 1e-12)
    vmin = max(float(np.percentile(positive, 1)), vmax * 1e-6) if positive.size else vmax / 1e3
    norm = LogNorm(vmin=vmin, vmax=vmax)
    image = ax.imshow(
        np.where(mean > 0, mean, np.nan),
        extent=extent,
        origin="upper",
        cmap="inferno",
        norm=norm,
        interpolation="nearest",
        zorder=1,
    )
    bar = fig.colorbar(image, ax=ax, shrink=0.8)
    bar.set_label(
        "fatalities per flight hour (mean over headings)"
        if positive.size
        else "fatalities per flight hour: no cell above 0"
    )
    if target > 0 and vmin <= target <= vmax:
        bar.ax.axhline(target, color="cyan", linewidth=2)
    if np.isfinite(worst).any() and np.nanmax(worst) > target > 0:
        xs = x0 + (np.arange(worst.shape[1]) + 0.5) * step * grid.resolution_m
        ys = y1 - (np.arange(worst.shape[0]) + 0.5) * step * grid.resolution_m
        ax.contour(
            xs,
            ys,
            np.nan_to_num(worst, nan=0.0),
            levels=[target],
            colors="cyan",
            linewidths=0.8,
            zorder=3,
        )
        ax.plot([], [], color="cyan", label=f"worst heading = target {target:g} /h")
    to_grid = pyproj.Transformer.from_crs("EPSG:4326", grid.crs, always_xy=True)
    to_lonlat = pyproj.Transformer.from_crs(grid.crs, "EPSG:4326", always_xy=True)
    if plan is not None:
        for k, ring in enumerate(plan.excluded):
            rx, ry = to_grid.transform(ring[:, 0], ring[:, 1])
            ax.add_patch(
                PolygonPatch(
                    np.column_stack([rx, ry]),
                    closed=True,
                    fc="none",
                    ec="#ff4040",
                    hatch="///",
                    lw=1.2,
                    zorder=5,
                    label="no-fly area" if k == 0 else None,
                )
            )
        sx, sy = to_grid.transform(*plan.straight)
        ax.plot(
            sx,
            sy,
            color="#2060ff",
            linestyle="--",
            linewidth=1.4,
            zorder=6,
            label="straight line A–B",
        )
    route = getattr(outcome, "route_xy", None)
    if route is not None:
        ax.plot(
            route[0],
            route[1],
            color="#00e000",
            linewidth=1.5,
            zorder=7,
            label=getattr(outcome, "route_label", "route"),
        )
    if plan is not None:
        for (lon, lat), name in ((plan.start, "A (start)"), (plan.goal, "B (goal)")):
            px, py = to_grid.transform(lon, lat)
            ax.plot(
                px,
                py,
                marker="o",
                markersize=7,
                color="white",
                markeredgecolor="black",
                zorder=8,
                linestyle="none",
            )
            ax.annotate(
                name,
                (px, py),
                xytext=(6, 6),
                textcoords="offset points",
                fontsize=8,
                fontweight="bold",
                color="white",
                zorder=8,
                bbox={"boxstyle": "round,pad=0.2", "fc": "#303030", "ec": "none"},
            )
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    draw_basemap(ax, getattr(outcome, "basemap", None), extent, grid.crs)
    _draw_graticule(ax, _graticule(to_grid, to_lonlat, extent), extent)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", fontsize=8, framealpha=0.85)
    north = math.degrees(math.atan2(grid.frame[0, 1], grid.frame[1, 1]))
    _margin_scale_and_north(ax, x1 - x0, north)
    crs_name = grid.crs.name if hasattr(grid.crs, "name") else str(grid.crs)
    ax.set_title(
        title or f"{outcome.name}: ground risk, {risk_map.kernel.headings_deg.size} headings",
        loc="left",
        fontsize=10,
    )
    ax.set_xlabel(f"longitude (WGS84); the map is drawn in {crs_name}", fontsize=7)
    return fig


def _blocks(values: np.ndarray, step: int) -> np.ndarray:
    height, width = values.shape
    padded = np.full((-(-height // step) * step, -(-width // step) * step), np.nan, values.dtype)
    padded[:height, :width] = values
    return padded.reshape(padded.shape[0] // step, step, padded.shape[1] // step, step)


def _block_mean(values: np.ndarray, step: int) -> np.ndarray:
    """Means of step × step blocks (NaN when a block has no value)."""
    blocks = _blocks(values, step)
    finite = np.isfinite(blocks)
    count = finite.sum(axis=(1, 3))
    total = np.where(finite, blocks, 0.0).sum(axis=(1, 3))
    return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def _block_max(values: np.ndarray, step: int) -> np.ndarray:
    """Maxima of step × step blocks (NaN when a block has no value)."""
    blocks = _blocks(values, step)
    out = np.where(np.isfinite(blocks), blocks, -np.inf).max(axis=(1, 3))
    return np.where(np.isfinite(out), out, np.nan)

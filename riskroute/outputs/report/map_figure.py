"""The report's map figure: risk along the route over the population, graticule, scale bar."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from riskroute.outputs.kml import RISK_BANDS, risk_band
from riskroute.outputs.report._figure_style import (
    RISK_COLOURS,
    _figure,
    figure_png,
    scale_and_north_below,
)


@dataclass
class MapLayers:
    """What the map shows, in one local metric frame (UTM east/north [m]).

    Attributes
    ----------
    extent : tuple of float
        (x0, x1, y0, y1) of the map [m].
    pop_x, pop_y : ndarray, shape (h+1, w+1)
        Cell corners of the population window [m].
    pop_density_km2 : ndarray, shape (h, w)
        Population density [people/km²]; NaN on nodata.
    impact_x, impact_y : ndarray, shape (h, w)
        Cell centres of the impact grid [m].
    impact_probability : ndarray, shape (h, w)
        Impact probability per cell given an event during the flight.
    seg_x, seg_y : ndarray, shape (n, 2)
        Start and end of each route piece [m].
    seg_rate_over_target : ndarray, shape (n,)
    worst_xy : tuple of float
        The highest-risk sample [m].
    hotspots_xy : list of (x, y, label)
        Labelled hotspot markers.
    north_angle_deg : float
        Direction of true north in the map frame, counter-clockwise from the map's up [deg].
    crs_label : str
        The frame, for the caption.
    graticule : list of (kind, degrees, x, y)
        Lines of constant longitude (``kind == "lon"``) or latitude (``"lat"``) in the map frame
        [m], for the lon/lat grid and its edge labels.
    basemap : riskroute.outputs.basemap.Basemap, optional
        Drawn under the data (the population then lets it show through).
    crs : pyproj.CRS, optional
        The map frame's CRS (needed with a basemap).
    """

    extent: tuple[float, float, float, float]
    pop_x: np.ndarray
    pop_y: np.ndarray
    pop_density_km2: np.ndarray
    impact_x: np.ndarray
    impact_y: np.ndarray
    impact_probability: np.ndarray
    seg_x: np.ndarray
    seg_y: np.ndarray
    seg_rate_over_target: np.ndarray
    worst_xy: tuple[float, float]
    hotspots_xy: list[tuple[float, float, str]]
    north_angle_deg: float
    crs_label: str
    graticule: list = field(default_factory=list)
    basemap: Any = None
    crs: Any = None


def probability_levels(
    probability: np.ndarray, masses: Sequence[float] = (0.5, 0.9, 0.99)
) -> list[float]:
    """Cell-probability thresholds whose superlevel sets hold the given shares of the impacts.

    The region where the cell probability is ≥ the threshold for mass ``q`` is the smallest set
    of cells that holds the share ``q`` of all impacts on the grid (a highest-density region).
    """
    values = np.sort(np.asarray(probability, dtype=float).ravel())[::-1]
    values = values[values > 0]
    if values.size == 0:
        return []
    cumulative = np.cumsum(values) / values.sum()
    levels = [
        float(values[min(int(np.searchsorted(cumulative, q)), values.size - 1)]) for q in masses
    ]
    return levels


#: map colours of cells with 0 residents and of nodata / off the raster
EMPTY_COLOUR = "#f4efe1"

NODATA_COLOUR = "#c8c8c8"


def degrees_text(value: float, kind: str, step: float) -> str:
    """``73.98° W`` / ``40.70° N`` with as many decimals as the grid step needs."""
    decimals = max(0, -math.floor(math.log10(step) + 1e-9))
    hemisphere = ("E" if value >= 0 else "W") if kind == "lon" else ("N" if value >= 0 else "S")
    return f"{abs(value):.{decimals}f}° {hemisphere}"


def _draw_graticule(ax: Any, lines: list, extent: tuple[float, float, float, float]) -> None:
    """Thin lon/lat lines; their crossings with the bottom (lon) and left (lat) edges labelled."""
    x0, x1, y0, y1 = extent
    xticks, xlabels, yticks, ylabels = [], [], [], []
    for kind, degrees, x, y, *rest in lines:
        grid_step = rest[0] if rest else 0.01
        ax.plot(x, y, color="#606060", lw=0.4, alpha=0.6, zorder=4)
        if kind == "lon":
            below = np.interp(y0, y, x) if y[0] <= y0 <= y[-1] else None
            if below is not None and x0 <= below <= x1:
                xticks.append(below)
                xlabels.append(degrees_text(degrees, "lon", grid_step))
        else:
            left = np.interp(x0, x, y) if x[0] <= x0 <= x[-1] else None
            if left is not None and y0 <= left <= y1:
                yticks.append(left)
                ylabels.append(degrees_text(degrees, "lat", grid_step))
    ax.set_xticks(xticks, xlabels, fontsize=6.5)
    ax.set_yticks(yticks, ylabels, fontsize=6.5, rotation=90, va="center")
    ax.set_xlabel("longitude (WGS84)", fontsize=7)
    ax.set_ylabel("latitude (WGS84)", fontsize=7)


#: where a marker's label may go: (dx, dy) [pt] of the text's anchor and its alignment
LABEL_PLACES = (
    (6.0, 6.0, "left"),
    (-6.0, 6.0, "right"),
    (6.0, -10.0, "left"),
    (-6.0, -10.0, "right"),
    (8.0, -2.5, "left"),
    (-8.0, -2.5, "right"),
)


def _label_box(place: tuple[float, float, str], text: str) -> tuple[float, float, float, float]:
    """(left, right, bottom, top) [pt] of a 7.5 pt label at ``place``, from its marker."""
    dx, dy, ha = place
    length = 4.6 * len(text) + 2.0  # DejaVu Sans at 7.5 pt, with the white halo
    left = dx if ha == "left" else dx - length
    return left, left + length, dy - 1.5, dy + 7.5


def label_offset(
    xy: tuple[float, float],
    text: str,
    marks: Sequence[tuple[float, float, float]],
    pt_per_m: float,
    first: tuple[float, float, str] = LABEL_PLACES[0],
) -> tuple[float, float, str]:
    """The first of ``first`` and :data:`LABEL_PLACES` where the label ``text`` of the marker
    at ``xy`` [m] covers none of ``marks`` ((x [m], y [m], radius [pt]) each); the place
    farthest from them when every place covers one."""
    places = [first, *(p for p in LABEL_PLACES if p != first)]

    def clearance(place: tuple[float, float, str]) -> float:
        left, right, bottom, top = _label_box(place, text)
        gap = math.inf
        for mx, my, radius in marks:
            px = (mx - xy[0]) * pt_per_m
            py = (my - xy[1]) * pt_per_m
            nx = min(max(px, left), right)
            ny = min(max(py, bottom), top)
            gap = min(gap, math.hypot(px - nx, py - ny) - radius)
        return gap

    for place in places:
        if clearance(place) > 0.0:
            return place
    return max(places, key=clearance)


def map_figure(layers: MapLayers, target: float) -> bytes:
    """Population, the route coloured by risk, the impact footprint, scale bar and north arrow."""
    return figure_png(draw_map(layers, target))


def draw_map(layers: MapLayers, target: float) -> Any:
    """:func:`map_figure` as a matplotlib figure: the map's frame holds the data only; the scale
    bar and north arrow (:func:`scale_and_north_below`) and the legend are under it."""
    from matplotlib import colors, patheffects
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    x0, x1, y0, y1 = layers.extent
    aspect = (y1 - y0) / (x1 - x0)
    width = 7.0
    # + the margin under the frame: scale bar, north arrow and the legend (two columns)
    fig = _figure(width, min(max(width * aspect * 0.93 + 0.4, 3.6), 8.6) + 1.1)
    ax = fig.add_subplot()
    ax.set_facecolor(NODATA_COLOUR)  # nodata and off-raster areas
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    from riskroute.outputs.basemap import draw_attribution, draw_basemap

    context = draw_basemap(ax, layers.basemap, layers.extent, layers.crs, corner=None)
    # over a basemap the population is lighter and its empty cells nearly clear
    alpha, empty_alpha = (0.55, 0.25) if context else (0.9, 1.0)

    density = np.ma.masked_invalid(layers.pop_density_km2)
    finite = density.compressed()
    vmax = float(np.nanmax(finite)) if finite.size and np.nanmax(finite) > 0 else 10.0
    vmin = max(1.0, vmax / 1e4)
    norm = colors.LogNorm(vmin=vmin, vmax=max(vmax, 10.0))
    # Cells with no residents (water, parks, non-residential land) in their own colour, apart
    # from the populated cells and from nodata (outside the data's coverage).
    empty = np.ma.masked_where(density.mask | (density.filled(0.0) > 0), np.ones(density.shape))
    ax.pcolormesh(
        layers.pop_x,
        layers.pop_y,
        empty,
        cmap=colors.ListedColormap([EMPTY_COLOUR]),
        shading="flat",
        alpha=empty_alpha,
        rasterized=True,
        zorder=1,
    )
    shown = np.ma.masked_where(
        density.mask | (density.filled(0.0) <= 0), np.maximum(density.filled(0.0), vmin * 1.0001)
    )
    mesh = ax.pcolormesh(
        layers.pop_x,
        layers.pop_y,
        shown,
        cmap="Blues",
        norm=norm,
        shading="flat",
        alpha=alpha,
        rasterized=True,
        zorder=1,
    )
    colourbar = fig.colorbar(mesh, ax=ax, shrink=0.75, pad=0.01, aspect=30)
    colourbar.set_label("population density [people/km²]")

    handles: list[Any] = [
        Rectangle(
            (0, 0),
            1,
            1,
            fc=EMPTY_COLOUR,
            ec="#909090",
            lw=0.5,
            label="0 residents (water, parks, non-residential)",
        ),
    ]
    levels = probability_levels(layers.impact_probability)
    if levels and layers.impact_probability.shape[0] > 1 and layers.impact_probability.shape[1] > 1:
        ordered = sorted(set(levels))
        if len(ordered) >= 1:
            ax.contourf(
                layers.impact_x,
                layers.impact_y,
                layers.impact_probability,
                levels=[*ordered, float(np.max(layers.impact_probability)) * 1.0001],
                colors=["#7b3294"],
                alpha=0.12,
                zorder=2,
            )
            styles = {0.99: ":", 0.9: "--", 0.5: "-"}
            for mass, level in zip((0.5, 0.9, 0.99), levels):
                ax.contour(
                    layers.impact_x,
                    layers.impact_y,
                    layers.impact_probability,
                    levels=[level],
                    colors=["#7b3294"],
                    linewidths=1.0,
                    linestyles=styles[mass],
                    zorder=3,
                )
                handles.append(
                    Line2D(
                        [],
                        [],
                        color="#7b3294",
                        lw=1.0,
                        ls=styles[mass],
                        label=f"impact footprint: {mass:.0%} of impacts",
                    )
                )

    band = risk_band(layers.seg_rate_over_target)
    segments = np.stack(
        [
            np.stack([layers.seg_x[:, 0], layers.seg_y[:, 0]], axis=1),
            np.stack([layers.seg_x[:, 1], layers.seg_y[:, 1]], axis=1),
        ],
        axis=1,
    )
    # the dark outline as its own collection under the coloured one: one draw each (a stroke
    # path effect drew every piece on its own, 1.1 s of the figure for Jacksboro's 845 pieces,
    # and laid each piece's outline over the previous piece's colour at the joints)
    outline = LineCollection(
        list(segments), colors="#202020", linewidths=5.0, zorder=4.9, capstyle="round"
    )
    ax.add_collection(outline)
    route = LineCollection(
        list(segments),
        colors=[RISK_COLOURS[k] for k in band],
        linewidths=3.2,
        zorder=5,
        capstyle="round",
    )
    ax.add_collection(route)
    present = sorted(set(int(k) for k in band))
    for k in present:
        handles.append(
            Line2D(
                [],
                [],
                color=RISK_COLOURS[k],
                lw=3.2,
                path_effects=[
                    patheffects.Stroke(linewidth=5.0, foreground="#202020"),
                    patheffects.Normal(),
                ],
                label=f"route: {RISK_BANDS[k][2]}",
            )
        )
    ax.plot(*layers.seg_x[0, :1], "o", alpha=0)  # keeps autoscale quiet
    sx, sy = segments[0, 0]
    ex, ey = segments[-1, 1]
    ax.plot([sx], [sy], marker="o", ms=7, mfc="white", mec="black", zorder=6)
    # the start and end labels on a side of their marker clear of the hotspot numbers, the
    # highest-risk star and each other (the frame is about ``width`` inches of ``x1 - x0``)
    pt_per_m = 72.0 * (width - 0.7) / (x1 - x0)
    marks = [(hx, hy, 8.0) for hx, hy, _ in layers.hotspots_xy]
    marks.append((layers.worst_xy[0], layers.worst_xy[1], 8.0))
    start_at = label_offset((sx, sy), "start", marks, pt_per_m)
    ax.annotate(
        "start",
        (sx, sy),
        xytext=start_at[:2],
        textcoords="offset points",
        ha=start_at[2],
        fontsize=7.5,
        zorder=7,
        path_effects=[patheffects.withStroke(linewidth=2.5, foreground="white")],
    )
    ax.plot([ex], [ey], marker="s", ms=6, mfc="white", mec="black", zorder=6)
    start_box = _label_box(start_at, "start")
    start_centre = (
        sx + (start_box[0] + start_box[1]) / 2 / pt_per_m,
        sy + (start_box[2] + start_box[3]) / 2 / pt_per_m,
    )
    end_marks = [*marks, (start_centre[0], start_centre[1], 14.0)]
    end_at = label_offset((ex, ey), "end", end_marks, pt_per_m, first=(6.0, -10.0, "left"))
    ax.annotate(
        "end",
        (ex, ey),
        xytext=end_at[:2],
        textcoords="offset points",
        ha=end_at[2],
        fontsize=7.5,
        zorder=7,
        path_effects=[patheffects.withStroke(linewidth=2.5, foreground="white")],
    )
    ax.plot(
        [layers.worst_xy[0]],
        [layers.worst_xy[1]],
        marker="*",
        ms=13,
        mfc="#d7191c",
        mec="black",
        zorder=8,
    )
    handles.append(
        Line2D(
            [],
            [],
            marker="*",
            ms=10,
            mfc="#d7191c",
            mec="black",
            ls="none",
            label="highest-risk sample",
        )
    )
    for hx, hy, label in layers.hotspots_xy:
        ax.annotate(
            label,
            (hx, hy),
            xytext=(0, 0),
            textcoords="offset points",
            fontsize=7,
            ha="center",
            va="center",
            zorder=9,
            color="white",
            fontweight="bold",
            bbox={"boxstyle": "circle,pad=0.25", "fc": "#303030", "ec": "white", "lw": 0.8},
        )

    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    _draw_graticule(ax, layers.graticule, (x0, x1, y0, y1))

    # Scale bar and north arrow under the frame, clear of the data (labels: 0 and the length).
    span = x1 - x0
    scale_and_north_below(ax, span, layers.north_angle_deg)

    handles.append(
        Rectangle((0, 0), 1, 1, fc=NODATA_COLOUR, ec="#999999", lw=0.5, label="no population data")
    )
    if context and layers.basemap.attribution:  # the frame's corners are free of furniture
        draw_attribution(ax, layers.basemap.attribution, "lower right")
    # under the map and its scale bar, where the constrained layout makes room: it covers no data
    fig.legend(handles=handles, loc="outside lower center", ncols=2, framealpha=0.9, fontsize=7)
    ax.set_title(f"Route, population and impact footprint — {layers.crs_label}", loc="left")
    return fig

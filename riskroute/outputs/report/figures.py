"""Figures of the BVLOS report, drawn with matplotlib's Agg canvas and returned as PNG bytes.

Every function takes plain arrays (prepared by :mod:`riskroute.outputs.report.render`) and returns
the PNG of one figure, so the HTML and the PDF embed exactly the same pictures:

* :func:`map_figure` — population raster around the route, the route coloured by its risk
  against the target, the impact footprint (contours of the impact probability from
  impact_density.tif), a scale bar and a north arrow, in a local UTM frame;
* :func:`risk_profile_figure` — fatality rate per flight hour along the route (log scale), the
  target as a horizontal line, and the population under the aircraft;
* :func:`impact_model_figure` — at one route sample: the impact distance density with its
  skew-normal and log-normal least-squares fits
  (:func:`riskroute.outputs.figures.draw_distance_density`, the figure of
  ``riskroute descent --plot``), and the 2-D
  footprint of the impact points relative to the event point including the wind drift
  (paper eq. 33), with the flight and wind directions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from riskroute.outputs.figures import draw_distance_density
from riskroute.outputs.report._figure_style import RISK_COLOURS, _figure, figure_png, nice_length
from riskroute.outputs.report.map_figure import MapLayers, map_figure

__all__ = [
    "RISK_COLOURS",
    "MapLayers",
    "figure_png",
    "impact_model_figure",
    "map_figure",
    "nice_length",
    "risk_profile_figure",
]


def risk_profile_figure(
    distance_m: np.ndarray,
    rate_per_hour: np.ndarray,
    density_km2: np.ndarray,
    target: float,
    route_rate: float,
    hotspots: Sequence[tuple[float, float, str]] = (),
) -> bytes:
    """Fatality rate per flight hour along the route (log), target line, population below.

    Parameters
    ----------
    distance_m, rate_per_hour, density_km2 : ndarray
        Per route sample: distance along the route [m], λ·F_i [1/h], population density under
        the aircraft [people/km²].
    target : float
        Target fatalities per flight hour.
    route_rate : float
        The route's fatalities per flight hour (time-weighted mean).
    hotspots : sequence of (start_m, end_m, label)
        Segments to shade.
    """
    fig = _figure(7.0, 4.1)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[2.3, 1.0])
    km = np.asarray(distance_m) / 1000.0
    rate = np.asarray(rate_per_hour, dtype=float)
    # Four decades below the target are enough to read a route against it; lower rates sit on
    # the floor.
    floor = target * 1e-4
    for start, end, label in hotspots:
        for ax in (top, bottom):
            ax.axvspan(start / 1000.0, end / 1000.0, color="#fdd49e", alpha=0.55, lw=0, zorder=0)
        top.text(
            (start + end) / 2000.0,
            0.98,
            label,
            transform=top.get_xaxis_transform(),
            ha="center",
            va="top",
            fontsize=7,
            fontweight="bold",
            color="#7f2704",
        )
    top.plot(
        km,
        np.maximum(rate, floor),
        color="#08306b",
        lw=1.3,
        label="fatality rate at the sample, λ·Fᵢ",
    )
    top.axhline(target, color="#d7191c", lw=1.6, ls="--", label=f"target {target:.3g} /h")
    top.axhline(
        route_rate,
        color="#555555",
        lw=1.0,
        ls=":",
        label=f"route {route_rate:.3g} /h (time-weighted mean)",
    )
    top.set_yscale("log")
    low = floor / 1.5
    high = max(float(np.nanmax(rate)) if rate.size else target, target) * 3
    top.set_ylim(low, high)
    top.set_ylabel("fatalities per flight hour")
    top.text(
        0.005,
        0.015,
        f"rates below {floor:.0e} /h drawn at the floor",
        transform=top.transAxes,
        fontsize=6.5,
        color="#666666",
        va="bottom",
        # above the curve, on white: the note is never struck through by the rates at the floor
        zorder=10,
        bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.9, "pad": 1.0},
    )
    top.grid(True, which="major", alpha=0.35)
    _minor_log_grid(top, low, high)
    top.legend(loc="lower right", fontsize=7, framealpha=0.9)
    top.set_title("Risk along the route", loc="left")
    dens = np.asarray(density_km2, dtype=float)
    bottom.fill_between(
        km, np.where(np.isfinite(dens), dens, 0.0), color="#6baed6", alpha=0.7, lw=0, step="mid"
    )
    bottom.set_ylabel("people/km²\nunder aircraft")
    bottom.set_xlabel("distance along the route [km]")
    bottom.grid(True, alpha=0.3)
    bottom.set_xlim(0.0, max(float(km.max()) if km.size else 1.0, 1e-3))
    bottom.set_ylim(bottom=0)
    return figure_png(fig)


def _minor_log_grid(ax, low: float, high: float) -> None:
    """The minor grid of a log y axis (2–9 × 10^k) as one line collection, without minor ticks.

    matplotlib makes a tick object of two lines and two labels for each of the 8 minor ticks of
    a decade, and lays each of them out at every draw and layout pass: over the risk profile's
    five or more decades that was a third of the figure's time. The lines are the grid's own
    (colour, width, style of ``grid.*``), at the grid's z-order.
    """
    import matplotlib
    from matplotlib.ticker import NullLocator

    ax.yaxis.set_minor_locator(NullLocator())
    values = [
        m * 10.0**k
        for k in range(math.floor(math.log10(low)), math.ceil(math.log10(high)) + 1)
        for m in range(2, 10)
        if low < m * 10.0**k < high
    ]
    rc = matplotlib.rcParams
    ax.hlines(
        values,
        0.0,
        1.0,
        transform=ax.get_yaxis_transform(),
        colors=rc["grid.color"],
        linewidths=rc["grid.linewidth"],
        linestyles=rc["grid.linestyle"],
        alpha=0.12,
        zorder=1.5 if ax.get_axisbelow() == "line" else 0.5,
    )


def terrain_profile_figure(
    distance_m: np.ndarray,
    terrain_m: np.ndarray,
    height_above_ground_m: np.ndarray,
    mean_fall_m: np.ndarray,
) -> bytes:
    """The route's vertical profile over the terrain (docs/model.md §12.1).

    Parameters
    ----------
    distance_m : ndarray
        Distance along the route of each sample [m].
    terrain_m : ndarray
        Terrain elevation under the sample [m].
    height_above_ground_m : ndarray
        The sample's height above that terrain [m].
    mean_fall_m : ndarray
        Mean height of fall of the sample's draws (aircraft elevation minus the terrain at the
        impact points) [m].
    """
    fig = _figure(7.0, 3.2)
    ax = fig.subplots()
    km = np.asarray(distance_m) / 1000.0
    terrain = np.asarray(terrain_m, dtype=float)
    aircraft = terrain + np.asarray(height_above_ground_m, dtype=float)
    impact = aircraft - np.asarray(mean_fall_m, dtype=float)
    floor = float(np.nanmin(terrain)) - 0.05 * float(np.ptp(aircraft) + 1.0)
    ax.fill_between(
        km, floor, terrain, color="#c7a97a", alpha=0.8, lw=0, label="terrain under the route"
    )
    ax.plot(km, aircraft, color="#08306b", lw=1.4, label="aircraft")
    ax.plot(
        km,
        impact,
        color="#d95f0e",
        lw=0.9,
        ls="--",
        label="mean ground elevation at the impacts (aircraft − mean fall height)",
    )
    ax.set_ylim(bottom=floor)
    ax.set_xlim(0.0, max(float(km.max()) if km.size else 1.0, 1e-3))
    ax.set_xlabel("distance along the route [km]")
    ax.set_ylabel("elevation [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.9)
    ax.set_title("Vertical profile over the terrain", loc="left")
    return figure_png(fig)


def week_heatmap_figure(rows: Sequence[dict], target: float) -> bytes:
    """Fatalities per flight hour for a departure at each hour of the week (7 × 24 cells, log
    colour scale), the best and worst hours marked (docs/model.md §12.5)."""
    from matplotlib.colors import LogNorm

    rates = np.array([float(r["fatalities_per_flight_hour"]) for r in rows]).reshape(7, 24)
    fig = _figure(7.0, 2.9)
    ax = fig.subplots()
    positive = rates[rates > 0]
    low = float(positive.min()) if positive.size else target * 1e-4
    high = max(float(rates.max()), low * 1.0001)
    image = ax.imshow(
        np.maximum(rates, low),
        cmap="magma_r",
        norm=LogNorm(low, high),
        aspect="auto",
        interpolation="nearest",
    )
    worst = np.unravel_index(int(np.argmax(rates)), rates.shape)
    best = np.unravel_index(int(np.argmin(rates)), rates.shape)
    ax.scatter([worst[1]], [worst[0]], marker="s", s=60, facecolors="none", edgecolors="#00ff00")
    ax.scatter([best[1]], [best[0]], marker="o", s=50, facecolors="none", edgecolors="#2b8cbe")
    ax.set_yticks(range(7), ["Mon", "Tue", "Wed", "Thu", "Fri", "Sat", "Sun"])
    ax.set_xticks(range(0, 24, 2), [f"{h:02d}" for h in range(0, 24, 2)])
    ax.set_xlabel("departure hour (local time)")
    bar = fig.colorbar(image, ax=ax, pad=0.01)
    bar.set_label("fatalities per flight hour", fontsize=7)
    ax.set_title(
        f"Risk by departure hour (target {target:.3g} /h; square: worst, circle: best)", loc="left"
    )
    return figure_png(fig)


def impact_model_figure(
    title: str,
    distances: np.ndarray,
    fits,
    impact_east: np.ndarray,
    impact_north: np.ndarray,
    course_deg: float,
    wind_towards_deg: float | None,
    wind_label: str,
) -> bytes:
    """Distance density with its fits, and the 2-D impact footprint around the event point.

    Parameters
    ----------
    title : str
        Figure title (the sample, its altitude and speed).
    distances : ndarray
        Monte Carlo impact distances along the flight direction [m].
    fits : riskroute.descent.DistanceFits
        Skew-normal and log-normal fits of the distance density.
    impact_east, impact_north : ndarray
        Impact points relative to the ground projection of the event point, with wind drift [m].
    course_deg : float
        Flight direction, clockwise from north [deg].
    wind_towards_deg : float or None
        Direction of the mean wind vector (towards), clockwise from north [deg]; None without
        an arrow (no wind, or a mean vector that rounds to 0.0 m/s).
    wind_label : str
        Label of the wind arrow (or, without one, what the wind is: "calm (no wind)", "no mean
        wind direction …"), in the corner farthest from the impact points.
    """
    from matplotlib import patheffects

    fig = _figure(7.0, 3.15)
    fig.suptitle(title, x=0.01, ha="left", fontsize=8.5)
    left, right = fig.subplots(1, 2, width_ratios=[1.25, 1.0])
    draw_distance_density(left, fits, distances.size, legend_fontsize=6.5)
    left.set_title("distance density and fits", loc="left", fontsize=8)

    e, n = np.asarray(impact_east), np.asarray(impact_north)
    reach = float(np.nanpercentile(np.hypot(e, n), 99.5)) * 1.2 if e.size else 10.0
    reach = max(reach, 5.0)
    right.hexbin(
        e,
        n,
        gridsize=45,
        extent=(-reach, reach, -reach, reach),
        bins="log",
        cmap="magma_r",
        mincnt=1,
        linewidths=0.0,
    )
    halo = [patheffects.withStroke(linewidth=2.5, foreground="white")]
    right.plot([0], [0], marker="P", ms=8, mfc="#00441b", mec="white", zorder=6)
    c = math.radians(course_deg)
    arrow = dict(
        length_includes_head=True,
        width=reach * 0.014,
        head_width=reach * 0.07,
        head_length=reach * 0.08,
        zorder=5,
        lw=0.8,
    )
    right.arrow(
        0,
        0,
        0.55 * reach * math.sin(c),
        0.55 * reach * math.cos(c),
        fc="#00441b",
        ec="white",
        **arrow,
    )
    right.text(
        0.68 * reach * math.sin(c),
        0.68 * reach * math.cos(c),
        "flight",
        color="#00441b",
        fontsize=7,
        ha="center",
        va="center",
        fontweight="bold",
        path_effects=halo,
        zorder=7,
    )
    # the wind glyph and its label in the corner farthest from the impact cloud; no arrow for a
    # calm or a mean vector that rounds to 0.0 m/s (wind_towards_deg None), the label says so
    sx = -1.0 if e.size and float(np.nanmean(e)) > 0 else 1.0
    sy = -1.0 if n.size and float(np.nanmean(n)) > 0 else 1.0
    cx, cy = sx * 0.8 * reach, sy * 0.8 * reach
    if wind_towards_deg is not None:
        w = math.radians(wind_towards_deg)
        length = 0.3 * reach
        right.arrow(
            cx - 0.5 * length * math.sin(w),
            cy - 0.5 * length * math.cos(w),
            length * math.sin(w),
            length * math.cos(w),
            fc="#2171b5",
            ec="white",
            gid="wind-arrow",
            **arrow,
        )
    right.text(
        sx * 0.95 * reach,
        cy - sy * 0.2 * reach if wind_towards_deg is not None else sy * 0.95 * reach,
        wind_label,
        color="#08306b",
        fontsize=6,
        ha="left" if sx < 0 else "right",
        va="top" if sy > 0 else "bottom",
        path_effects=halo,
        zorder=7,
        gid="wind-label",
    )
    right.set_xlim(-reach, reach)
    right.set_ylim(-reach, reach)
    right.set_aspect("equal")
    right.set_xlabel("east of the event point [m]")
    right.set_ylabel("north [m]")
    right.grid(alpha=0.3)
    # short enough for the narrow panel of every mode (a longer title was clipped at its edge)
    right.set_title("impact points, with wind drift", loc="left", fontsize=8)
    return figure_png(fig)


def sora_volumes_figure(
    polygons: dict[str, list], route_lon: np.ndarray, route_lat: np.ndarray
) -> bytes:
    """The SORA volumes: left, flight geography, contingency volume and ground risk buffer around
    the route; right, the adjacent area's outer limit (lon/lat drawn at the route's scale).

    ``polygons``: band -> list of polygons, each a list of rings (exterior, then holes) of
    [lon, lat] points.
    """
    from matplotlib.patches import Patch, PathPatch
    from matplotlib.path import Path as MplPath
    from matplotlib.ticker import MaxNLocator

    colours = {
        "flight_geography": ("#2ca02c", "flight geography"),
        "contingency_volume": ("#ffbf00", "contingency volume"),
        "ground_risk_buffer": ("#d62728", "ground risk buffer"),
        "adjacent_area": ("#1f77b4", "adjacent area (outer limit)"),
    }
    scale = float(np.cos(np.radians(np.mean(route_lat))))
    fig = _figure(7.0, 3.6)
    axes = fig.subplots(1, 2)
    for k, ax in enumerate(axes):
        bands = ["ground_risk_buffer", "adjacent_area"] if k else list(colours)[:3]
        for band in bands:
            colour, _ = colours[band]
            for rings in polygons.get(band, []):
                if band == "adjacent_area":
                    outer = np.asarray(rings[0], dtype=float)
                    ax.plot(outer[:, 0], outer[:, 1], color=colour, lw=1.0)
                    continue
                vertices, codes = [], []
                for ring in rings:
                    xy = np.asarray(ring, dtype=float)
                    vertices.append(xy)
                    codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 2)
                    codes += [MplPath.CLOSEPOLY]
                path = MplPath(np.concatenate(vertices), codes)
                ax.add_patch(
                    PathPatch(path, facecolor=colour, edgecolor=colour, alpha=0.45, lw=0.4)
                )
        ax.plot(route_lon, route_lat, color="black", lw=0.8)
        ax.autoscale_view()
        ax.set_aspect(1.0 / scale)
        ax.tick_params(labelsize=6)
        # few, whole longitudes: no offset notation, no labels run together in a narrow panel
        ax.xaxis.set_major_locator(MaxNLocator(nbins=3))
        ax.ticklabel_format(useOffset=False)
        ax.set_xlabel("longitude [deg]", fontsize=7)
        ax.set_ylabel("latitude [deg]", fontsize=7)
    axes[0].set_title("operational volume and ground risk buffer", fontsize=8)
    axes[1].set_title("adjacent area", fontsize=8)
    fig.legend(  # under the panels: it covers no volume
        handles=[Patch(color=c, alpha=0.6, label=lbl) for c, lbl in colours.values()],
        fontsize=6,
        loc="outside lower center",
        ncols=4,
    )
    return figure_png(fig)

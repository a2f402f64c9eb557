"""The fleet's totals: fleet_summary.json, fleet.csv, fleet.geojson, fleet.html and map.html.

:func:`write_fleet_outputs` stages the requested files and moves them into place together
(:mod:`riskroute.outputs.staging`), as :func:`riskroute.outputs.write_outputs` does for a run.
The routes are coloured by their fatalities per flight hour over their own target on the
bands of route.kml (:func:`riskroute.outputs.kml.risk_band`). map.html is the interactive page
of every route's samples (:func:`riskroute.outputs.web_map_pages.fleet_page_data`); fleet.html
links it when it is written.
"""

from __future__ import annotations

import base64
import csv
import functools
import io
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from riskroute.errors import parameters_as_config_keys
from riskroute.outputs.staging import check_writable_dir, move_into_place, staging_folder

__all__ = ["fleet_csv_text", "fleet_geojson", "write_fleet_outputs"]

#: fleet.csv columns (one row per route, ranked; invalid routes last)
CSV_COLUMNS = (
    "rank",
    "name",
    "config",
    "status",
    "flights_per_year",
    "expected_fatalities_per_flight",
    "expected_fatalities_per_flight_ci95_low",
    "expected_fatalities_per_flight_ci95_high",
    "fatalities_per_flight_hour",
    "target_fatalities_per_flight_hour",
    "verdict",
    "expected_fatalities_per_year",
    "share_of_fleet",
    "flight_time_s",
    "route_length_m",
    "flight_hours_per_year",
    "message",
)
#: colours of route.kml's RISK_BANDS (< 1 %, 1–10 %, 10–100 % of target, 1–10 ×, > 10 ×)
_COLOURS = ("#1a9850", "#91cf60", "#fee08b", "#fc8d59", "#d73027")

#: fleet output formats -> the file each writes in the fleet's output folder
FLEET_FORMATS = {
    "json": "fleet_summary.json",
    "csv": "fleet.csv",
    "geojson": "fleet.geojson",
    "html": "fleet.html",
    "web": "map.html",
}


def _band(row: dict[str, Any]) -> int:
    import numpy as np

    from riskroute.outputs.kml import risk_band

    ratio = row["fatalities_per_flight_hour"] / row["target_fatalities_per_flight_hour"]
    return int(np.asarray(risk_band(np.array([ratio])))[0])


def fleet_csv_text(totals: dict[str, Any]) -> str:
    """fleet.csv: one row per route (numbers as in fleet_summary.json)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for row in totals["routes"]:
        flat = dict(row)
        ci = row.get("expected_fatalities_per_flight_ci95") or [None, None]
        flat["expected_fatalities_per_flight_ci95_low"] = ci[0]
        flat["expected_fatalities_per_flight_ci95_high"] = ci[1]
        writer.writerow(["" if flat.get(c) is None else flat[c] for c in CSV_COLUMNS])
    return buffer.getvalue()


def fleet_geojson(totals: dict[str, Any], lines: dict[str, list[list[float]]]) -> dict[str, Any]:
    """fleet.geojson: a LineString per assessed route with its figures and its band colour."""
    features = []
    for row in totals["routes"]:
        if row["status"] != "ok":
            continue
        band = _band(row)
        properties = {
            k: row[k]
            for k in (
                "rank",
                "name",
                "config",
                "flights_per_year",
                "expected_fatalities_per_flight",
                "fatalities_per_flight_hour",
                "target_fatalities_per_flight_hour",
                "verdict",
                "expected_fatalities_per_year",
                "share_of_fleet",
            )
        }
        properties |= {"risk_band": band, "stroke": _COLOURS[band], "stroke-width": 3}
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": lines[row["name"]]},
                "properties": properties,
            }
        )
    return {"type": "FeatureCollection", "name": totals["name"], "features": features}


def fleet_map_figure(
    totals: dict[str, Any], lines: dict[str, list[list[float]]], basemap: Any = None
) -> Any:
    """The network's routes coloured by their band, numbered by rank, on lon/lat axes (cos-lat
    aspect) with a lon/lat graticule, a colour bar of the bands, and a scale bar and a north
    arrow under the frame, clear of the routes; ``basemap``
    (:class:`riskroute.outputs.basemap.Basemap`, the routes' ``--basemap``) drawn below them."""
    import math

    import numpy as np
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    from riskroute.outputs.kml import RISK_BANDS
    from riskroute.outputs.report._figure_style import scale_and_north_below
    from riskroute.outputs.report.figures import _figure
    from riskroute.outputs.report.map_figure import degrees_text

    fig = _figure(7.0, 6.0)
    ax = fig.add_subplot()
    lons: list[float] = []
    lats: list[float] = []
    for row in reversed([r for r in totals["routes"] if r["status"] == "ok"]):
        coords = lines[row["name"]]
        lon = [c[0] for c in coords]
        lat = [c[1] for c in coords]
        lons += lon
        lats += lat
        ax.plot(lon, lat, color=_COLOURS[_band(row)], linewidth=2.0, solid_capstyle="round")
        ax.annotate(
            str(row["rank"]),
            (lon[0], lat[0]),
            xytext=(3, 3),
            textcoords="offset points",
            fontsize=7,
            fontweight="bold",
        )
    mid_lat = sum(lats) / len(lats) if lats else 0.0
    cos_lat = max(math.cos(math.radians(mid_lat)), 1e-6)
    if lons:
        pad_lon = max(max(lons) - min(lons), (max(lats) - min(lats)) / cos_lat, 1e-3) * 0.06
        ax.set_xlim(min(lons) - pad_lon, max(lons) + pad_lon)
        ax.set_ylim(min(lats) - pad_lon * cos_lat, max(lats) + pad_lon * cos_lat)
    ax.set_aspect(1.0 / cos_lat)
    if basemap is not None:
        from riskroute.outputs.basemap import draw_basemap

        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        draw_basemap(ax, basemap, (x0, x1, y0, y1), "EPSG:4326")
    # the graticule: whole lon/lat lines, labelled in degrees with their hemisphere
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 5, 10]))
    step_lon = float(np.diff(ax.get_xticks()[:2])[0]) if len(ax.get_xticks()) > 1 else 0.01
    step_lat = float(np.diff(ax.get_yticks()[:2])[0]) if len(ax.get_yticks()) > 1 else 0.01
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: degrees_text(v, "lon", step_lon)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: degrees_text(v, "lat", step_lat)))
    ax.grid(True, color="#909090", linewidth=0.4, alpha=0.6)
    ax.tick_params(labelsize=6.5)
    ax.set_xlabel("longitude (WGS84)", fontsize=7)
    ax.set_ylabel("latitude (WGS84)", fontsize=7)
    ax.set_title("routes coloured by fatalities per flight hour / target, numbered by rank")
    x0, x1 = ax.get_xlim()
    scale_and_north_below(ax, (x1 - x0) * 111_320.0 * cos_lat, 0.0, north_note=False)
    # a colour bar of the bands (route.kml's), beside the map: no legend on the routes
    norm = BoundaryNorm(list(range(len(_COLOURS) + 1)), len(_COLOURS))
    bar = fig.colorbar(
        ScalarMappable(norm=norm, cmap=ListedColormap(list(_COLOURS))),
        ax=ax,
        shrink=0.8,
        pad=0.02,
        aspect=25,
    )
    bar.set_ticks([k + 0.5 for k in range(len(_COLOURS))], labels=[b[2] for b in RISK_BANDS])
    bar.ax.tick_params(labelsize=6.5)
    bar.set_label("fatalities per flight hour / the route's target", fontsize=7)
    return fig


def _map_png(
    totals: dict[str, Any], lines: dict[str, list[list[float]]], basemap: Any = None
) -> bytes:
    """:func:`fleet_map_figure` as PNG bytes."""
    from riskroute.outputs.report.figures import figure_png

    return figure_png(fleet_map_figure(totals, lines, basemap))


@functools.cache
def _environment() -> Any:
    """fleet.html's Jinja2 environment, made once per process (it keeps the compiled template)."""
    import jinja2

    return jinja2.Environment(
        loader=jinja2.PackageLoader("riskroute", "templates"),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
    )


def fleet_html(
    totals: dict[str, Any],
    lines: dict[str, list[list[float]]],
    web_page: str | None = None,
    basemap: Any = None,
) -> str:
    """fleet.html: the figures, the map of the network (over ``basemap`` when given) and the
    ranking table; a relative link to ``web_page`` (the fleet's map.html, written next to it)
    when given."""
    from riskroute import __version__

    env = _environment()
    png = _map_png(totals, lines, basemap)
    return env.get_template("fleet.html.j2").render(
        s=totals,
        map_png="data:image/png;base64," + base64.b64encode(png).decode("ascii"),
        web_page=web_page,
        version=__version__,
    )


def write_fleet_outputs(
    totals: dict[str, Any],
    results: Sequence[dict[str, Any]],
    names: Sequence[str],
    directory: Path,
    formats: Iterable[str],
    *,
    fleet_file: Path | None = None,
    where: str = "output.dir",
) -> list[Path]:
    """Write the fleet's files atomically into ``directory`` (created then).

    Parameters
    ----------
    totals : dict
        :func:`riskroute.fleet.fleet_totals`.
    results : sequence of dict
        The routes' results (:func:`riskroute.fleet.assess_route`), in fleet order.
    names : sequence of str
        The routes' names, in fleet order.
    directory : Path
        The fleet's output folder.
    formats : iterable of str
        Keys of :data:`FLEET_FORMATS`.
    """
    lines = {n: r["line"] for n, r in zip(names, results) if r["status"] == "ok"}
    # the routes' basemap (--basemap applies to every route): the first one's
    basemap = next((r["basemap"] for r in results if r.get("basemap") is not None), None)
    formats = list(dict.fromkeys(formats))
    web_page = FLEET_FORMATS["web"] if "web" in formats else None

    def web() -> str:
        from riskroute.outputs.web_map import page_html
        from riskroute.outputs.web_map_pages import fleet_page_data

        pages = {n: r["web"] for n, r in zip(names, results) if r["status"] == "ok" and "web" in r}
        return page_html(fleet_page_data(totals, pages))

    makers = {
        "json": lambda: json.dumps(totals, indent=2) + "\n",
        "csv": lambda: fleet_csv_text(totals),
        "geojson": lambda: json.dumps(fleet_geojson(totals, lines)) + "\n",
        "html": lambda: fleet_html(totals, lines, web_page, basemap),
        "web": web,
    }
    directory = Path(directory)
    with parameters_as_config_keys({"directory": where}, fleet_file):
        check_writable_dir(directory)
        with staging_folder(directory) as staging:
            staged = []
            for fmt in formats:
                target = staging / FLEET_FORMATS[fmt]
                target.write_text(makers[fmt](), encoding="utf-8")
                staged.append(target)
            return move_into_place(staged, directory)

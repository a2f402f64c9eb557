"""map.html: the run on an interactive map that opens offline (output format ``web``).

One self-contained page: Leaflet (vendored, with its licence, in ``templates/vendor/``), the
run's data as JSON in the page, and a small script (``templates/web_map.js``) that draws

* the route samples coloured by their fatality rate [1/h] on a logarithmic scale with a legend;
  each sample's popup gives its position, height, speed, rate and share of the flight's risk,
  the numbers of samples.csv;
* the hotspots: the route segments with the largest shares of the risk (the report's table);
* the SORA volumes (flight geography, contingency volume, ground risk buffer, adjacent area) when
  the config has a ``sora`` section;
* the population density [people/km²] and the impact probability density [1/km²] as switchable
  image overlays, reprojected to Web Mercator (the map's projection);
* a lon/lat graticule, a scale bar and a north arrow;
* with a tile basemap configured (``basemap:``, :mod:`riskroute.outputs.basemap`) a Leaflet tile
  layer under the data with its attribution (the page still opens offline, without tiles);
  without one the page reaches no network.

:func:`web_map_data` returns what the page shows (the test compares it with samples.csv);
:func:`write_web_map` writes the page. Strings from the config and the route file reach the page
only inside JSON, which the script shows as text, never as markup.
"""

from __future__ import annotations

import base64
import io
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["MAX_POINTS", "route_web_data", "run_key", "web_map_data", "write_web_map"]

#: the vendored Leaflet (riskroute/templates/vendor/)
LEAFLET = "leaflet-1.9.4"
#: most sample markers on the page; longer routes show every k-th sample (said on the page)
MAX_POINTS = 20_000
#: most overlay pixels along one side
OVERLAY_PIXELS = 1024
#: colour map of the rates, the population and the impact density
RATE_CMAP, POPULATION_CMAP, IMPACT_CMAP = "plasma", "Greys", "viridis"


def _csv_number(value: float, digits: str = ".6g") -> float | None:
    """A value as samples.csv writes it (None for NaN)."""
    return float(f"{value:{digits}}") if math.isfinite(value) else None


#: decades a colour scale spans below its largest value (smaller values take its lowest colour)
DECADES = 4


def _log_scale(positive: np.ndarray, cmap: str) -> tuple[Any, dict[str, Any]]:
    """The log colour scale of positive values over the :data:`DECADES` below the largest (or
    from the smallest, if higher; a decade below a constant), and its legend: ``low``, ``high``,
    ``clipped`` (smaller values share the lowest colour) and 5 ``stops`` [value, hex colour]."""
    import matplotlib
    from matplotlib.colors import LogNorm, to_hex

    high = float(positive.max())
    low = max(float(positive.min()), high * 10.0**-DECADES)
    clipped = bool(positive.min() < low)
    if high <= low:
        low = high / 10.0
    norm = LogNorm(vmin=low, vmax=high, clip=True)
    colour_map = matplotlib.colormaps[cmap]
    stops = [
        [float(f"{v:.3g}"), to_hex(colour_map(float(norm(v))))] for v in np.geomspace(low, high, 5)
    ]
    return norm, {"low": low, "high": high, "clipped": clipped, "stops": stops}


def _log_colours(values: np.ndarray, cmap: str) -> tuple[list[str], dict[str, Any]]:
    """Hex colours of ``values`` on a log scale over the :data:`DECADES` below the largest value
    (or from the smallest positive one, if higher), and the legend (5 stops; ``clipped`` when
    smaller values share the lowest colour)."""
    import matplotlib
    from matplotlib.colors import to_hex

    positive = values[np.isfinite(values) & (values > 0)]
    if positive.size == 0:
        return ["#bbbbbb"] * values.size, {"stops": [], "low": None, "high": None, "clipped": False}
    norm, legend = _log_scale(positive, cmap)
    colour_map = matplotlib.colormaps[cmap]
    colours = [
        to_hex(colour_map(float(norm(v)))) if math.isfinite(v) and v > 0 else "#bbbbbb"
        for v in values
    ]
    return colours, legend


def _sample_features(outcome: Any) -> tuple[list[dict[str, Any]], dict[str, Any], int]:
    """One record per shown sample, the rate legend and the thinning step."""
    from riskroute.outputs.samples_csv import sample_columns

    columns = sample_columns(outcome)
    result = outcome.result
    rate = columns["fatality_rate_per_hour"]
    contribution = rate * columns["dt_s"]
    total = float(contribution.sum())
    share = contribution / total if total > 0 else np.zeros_like(contribution)
    n = rate.size
    step = max(1, math.ceil(n / MAX_POINTS))
    shown = np.arange(0, n, step)
    colours, legend = _log_colours(rate[shown], RATE_CMAP)
    legend["target"] = float(result.target_fatalities_per_flight_hour)
    features = []
    for k, i in enumerate(shown):
        features.append(
            {
                "i": int(i),
                "lon": _csv_number(columns["lon"][i], ".7f"),
                "lat": _csv_number(columns["lat"][i], ".7f"),
                "distance_m": _csv_number(columns["distance_m"][i]),
                "altitude_m": _csv_number(columns["altitude_m"][i]),
                "speed_mps": _csv_number(columns["speed_mps"][i]),
                "rate": _csv_number(rate[i]),
                "share": _csv_number(share[i]),
                "colour": colours[k],
            }
        )
    return features, legend, step


def _hotspots(outcome: Any) -> list[dict[str, Any]]:
    """The report's hotspot segments (:func:`riskroute.outputs.report.map_layers.hotspots`)."""
    from types import SimpleNamespace

    from riskroute.outputs.report.map_layers import hotspots
    from riskroute.outputs.samples_csv import sample_columns

    result = outcome.result
    data = SimpleNamespace(
        samples=sample_columns(outcome),
        summary={
            "target_fatalities_per_flight_hour": result.target_fatalities_per_flight_hour,
            "route_length_m": result.route_length_m,
        },
    )
    rows = hotspots(data)["rows"]  # type: ignore[arg-type]
    keys = ("rank", "start_m", "end_m", "share", "rate_per_hour", "lon", "lat")
    return [{k: _csv_number(float(row[k])) for k in keys} for row in rows[:5]]


def _overlay(values: np.ndarray, transform: Any, crs: Any, cmap: str) -> dict[str, Any] | None:
    """A grid [per km²] reprojected to Web Mercator as a PNG data URI with its lon/lat bounds
    and legend; cells at zero, NaN or nodata are transparent."""
    import matplotlib
    import matplotlib.image
    import pyproj
    import rasterio.warp

    from riskroute.raster_profile import ignore_spurious_georeferencing_warning

    values = np.asarray(values, dtype=np.float64)
    positive = values[np.isfinite(values) & (values > 0)]
    if positive.size == 0:
        return None
    height, width = values.shape
    west, north = transform @ (0, 0)
    east, south = transform @ (width, height)
    bounds = {
        "left": min(west, east),
        "bottom": min(south, north),
        "right": max(west, east),
        "top": max(south, north),
    }
    web = "EPSG:3857"
    _, out_width, out_height = rasterio.warp.calculate_default_transform(
        crs, web, width, height, **bounds
    )
    scale = max(1.0, max(out_width, out_height) / OVERLAY_PIXELS)  # at most OVERLAY_PIXELS a side
    out_width, out_height = max(1, round(out_width / scale)), max(1, round(out_height / scale))
    target, _, _ = rasterio.warp.calculate_default_transform(
        crs, web, width, height, dst_width=out_width, dst_height=out_height, **bounds
    )
    warped = np.full((out_height, out_width), np.nan)
    ignore_spurious_georeferencing_warning()
    rasterio.warp.reproject(
        np.where(np.isfinite(values), values, np.nan),
        warped,
        src_transform=transform,
        src_crs=crs,
        dst_transform=target,
        dst_crs="EPSG:3857",
        src_nodata=np.nan,
        dst_nodata=np.nan,
        resampling=rasterio.warp.Resampling.nearest,
    )
    norm, legend = _log_scale(positive, cmap)
    rgba = matplotlib.colormaps[cmap](norm(np.where(warped > 0, warped, legend["low"])))
    rgba[..., 3] = np.where(np.isfinite(warped) & (warped > 0), 0.75, 0.0)
    buffer = io.BytesIO()
    matplotlib.image.imsave(buffer, rgba, format="png")
    to_lonlat = pyproj.Transformer.from_crs("EPSG:3857", "EPSG:4326", always_xy=True)
    x0, y0 = target @ (0, 0)
    x1, y1 = target @ (out_width, out_height)
    (lon0, lon1), (lat0, lat1) = to_lonlat.transform([x0, x1], [y0, y1])
    return {
        "image": "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii"),
        "bounds": [[min(lat0, lat1), min(lon0, lon1)], [max(lat0, lat1), max(lon0, lon1)]],
        "legend": legend["stops"],
    }


def _population_overlay(outcome: Any, features: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The population density around the route [people/km²] (the run's raster, reopened)."""
    if getattr(outcome, "loaded_config", None) is None:
        return None
    from rasterio.windows import transform as window_transform

    lon = np.array([f["lon"] for f in features])
    lat = np.array([f["lat"] for f in features])
    pad_m = max(500.0, 2.0 * float(outcome.result.footprint_radius_m))
    pad_lat = pad_m / 111_320.0
    pad_lon = pad_m / (111_320.0 * max(0.05, math.cos(math.radians(float(np.mean(lat))))))
    box_lon = np.array([lon.min() - pad_lon, lon.max() + pad_lon])
    box_lat = np.array([lat.min() - pad_lat, lat.max() + pad_lat])
    edge = np.linspace(0.0, 1.0, 9)
    along_lon = box_lon[0] + edge * (box_lon[1] - box_lon[0])
    along_lat = box_lat[0] + edge * (box_lat[1] - box_lat[0])
    elon = np.concatenate([along_lon, along_lon, np.full(9, box_lon[0]), np.full(9, box_lon[1])])
    elat = np.concatenate([np.full(9, box_lat[0]), np.full(9, box_lat[1]), along_lat, along_lat])
    with outcome.open_population() as pop:
        cols, rows = pop.lonlat_to_pixel(elon, elat)
        window = pop.window_for_pixel_bounds(
            np.nanmin(cols), np.nanmin(rows), np.nanmax(cols), np.nanmax(rows)
        )
        density = pop.read_density(window) * 1e6
        transform = window_transform(window, pop.transform)
        crs = pop.crs
    return _overlay(density, transform, crs, POPULATION_CMAP)


def _impact_overlay(outcome: Any) -> dict[str, Any] | None:
    """Where the impacts of an event during the flight fall [1/km²] (impact_density.tif)."""
    impact = outcome.result.impact_density
    if impact is None:
        return None
    density = impact.probability / outcome.cell_area_m2(impact.window) * 1e6
    return _overlay(density, impact.transform, impact.crs, IMPACT_CMAP)


def _graticule(features: list[dict[str, Any]]) -> dict[str, Any]:
    """Meridians and parallels at a round spacing over the route's extent (≈ 4–8 lines)."""
    lon = np.array([f["lon"] for f in features])
    lat = np.array([f["lat"] for f in features])
    span = max(float(np.ptp(lon)), float(np.ptp(lat)), 1e-4) * 1.6
    step = min(
        (
            s
            for s in (0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0)
            if span / s <= 8
        ),
        default=10.0,
    )
    lo_lon, hi_lon = lon.min() - span / 2, lon.max() + span / 2
    lo_lat, hi_lat = lat.min() - span / 2, lat.max() + span / 2
    digits = max(0, -math.floor(math.log10(step)))
    meridians = [round(v, digits) for v in np.arange(math.ceil(lo_lon / step) * step, hi_lon, step)]
    parallels = [round(v, digits) for v in np.arange(math.ceil(lo_lat / step) * step, hi_lat, step)]
    return {
        "meridians": meridians,
        "parallels": parallels,
        "extent": [[float(lo_lat), float(lo_lon)], [float(hi_lat), float(hi_lon)]],
        "digits": digits,
    }


def run_key(outcome: Any) -> dict[str, Any]:
    """The run a page shows, as summary.json records it: ``config_sha256``, ``overrides`` and
    ``fatalities_per_flight_hour`` (``riskroute report`` links map.html only when they match)."""
    from riskroute.outputs.summary import round_significant

    return {
        "config_sha256": outcome.config_sha256,
        "overrides": list(outcome.overrides),
        "fatalities_per_flight_hour": round_significant(outcome.result.fatalities_per_flight_hour),
    }


def web_map_data(outcome: Any) -> dict[str, Any]:
    """Everything ``map.html`` shows, as JSON-ready values (see the module docstring)."""
    from riskroute.outputs.basemap import page_tiles

    result = outcome.result
    samples, legend, step = _sample_features(outcome)
    volumes = None
    if getattr(outcome, "sora", None) is not None:
        from riskroute.outputs.volumes import volumes_geojson

        volumes = volumes_geojson(outcome)
    overlays = {}
    for name, overlay in (
        ("population density [people/km²]", _population_overlay(outcome, samples)),
        ("impact probability density [1/km²]", _impact_overlay(outcome)),
    ):
        if overlay is not None:
            overlays[name] = overlay
    return {
        "name": outcome.name,
        "fatalities_per_flight_hour": _csv_number(result.fatalities_per_flight_hour, ".3g"),
        "target": float(result.target_fatalities_per_flight_hour),
        "verdict": getattr(outcome, "verdict", result.verdict),
        "samples": samples,
        "sample_count": int(result.samples.lon.size),
        "sample_step": step,
        "legend": legend,
        "hotspots": _hotspots(outcome),
        "volumes": volumes,
        "overlays": overlays,
        "graticule": _graticule(samples),
        "run": run_key(outcome),
        "tiles": page_tiles(getattr(outcome, "basemap", None)),
    }


def route_web_data(outcome: Any) -> dict[str, Any]:
    """What a fleet's map.html shows of one route (:func:`web_map_data`'s samples without their
    colours, sample count and step, hotspots, overlays and SORA volumes), for
    :func:`riskroute.outputs.web_map_pages.fleet_page_data`."""
    data = web_map_data(outcome)
    for sample in data["samples"]:
        del sample["colour"]  # the fleet colours every route on one scale
    keys = ("samples", "sample_count", "sample_step", "hotspots", "overlays", "tiles", "volumes")
    return {key: data[key] for key in keys}


def _asset(*parts: str) -> str:
    return resources.files("riskroute").joinpath("templates", *parts).read_text(encoding="utf-8")


def page_html(data: dict[str, Any]) -> str:
    """The self-contained page for :func:`web_map_data`'s ``data``."""
    from html import escape

    leaflet_js = _asset("vendor", LEAFLET, "leaflet.js").replace(
        "//# sourceMappingURL=leaflet.js.map", ""
    )
    licence = _asset("vendor", LEAFLET, "LICENSE")
    # JSON inside <script>: "<" escaped so that no string can close the element
    payload = json.dumps(data, allow_nan=False, separators=(",", ":")).replace("<", "\\u003c")
    return "\n".join(
        [
            "<!DOCTYPE html>",
            '<html lang="en"><head><meta charset="utf-8">',
            '<meta name="viewport" content="width=device-width, initial-scale=1">',
            f"<title>{escape(str(data['name']))}: ground risk map (riskroute)</title>",
            f"<style>{_asset('vendor', LEAFLET, 'leaflet.css')}</style>",
            f"<style>{_asset('web_map.css')}</style>",
            "</head><body>",
            '<div id="map"></div>',
            f"<!-- Leaflet ({LEAFLET}), inlined under its licence:\n{licence}\n-->",
            f"<script>{leaflet_js}</script>",
            f'<script type="application/json" id="riskroute-data">{payload}</script>',
            f"<script>{_asset('web_map.js')}</script>",
            "</body></html>",
            "",
        ]
    )


def write_web_map(outcome: Any, path: Path) -> None:
    """Write map.html (see the module docstring)."""
    Path(path).write_text(page_html(web_map_data(outcome)), encoding="utf-8")

"""map.html of ``riskroute map``, ``plan`` and ``fleet``: the same page as a run's.

The page is :func:`riskroute.outputs.web_map.page_html`. A map's or a plan's has no route samples:
the mean risk over headings [1/h] as an image overlay (Web Mercator, log scale over the 4 decades
below its largest value), the lines the command drew on its quicklook (the config's route; for a
plan the planned route, the straight line A–B and the no-fly areas' outlines) and the lon/lat
graticule, scale bar and north arrow. A fleet's (:func:`fleet_page_data`) has every assessed
route's samples, one switchable layer per route, coloured on one log scale of the fatality rate
[1/h] with one legend; each sample's popup names its route and gives its share of the route's
flight and of the fleet's fatalities per year; the fleet's hotspots (the routes' hotspot segments
ranked by their share of the fleet's yearly risk), the population and impact density overlays
of the :data:`FLEET_OVERLAY_ROUTES` largest contributors, and every route's SORA volumes (one
layer per band, each feature with its ``route``). Like a run's page it opens offline.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["fleet_page_data", "map_page_data", "write_map_page"]

#: the overlay's name on the page
RISK_LAYER = "risk, mean over headings [1/h]"


def _lonlat_line(crs: Any, x: np.ndarray, y: np.ndarray) -> list[list[float]]:
    import pyproj

    to_lonlat = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
    lon, lat = to_lonlat.transform(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    return [[round(float(b), 7), round(float(a), 7)] for a, b in zip(lon, lat)]  # [lat, lon]


def map_page_data(outcome: Any, plan: Any = None, title: str | None = None) -> dict[str, Any]:
    """What a map's (or, with ``plan``, a plan's) map.html shows, as JSON-ready values.

    Parameters
    ----------
    outcome : riskroute.pipeline.MapOutcome
    plan : riskroute.outputs.map_png.PlanLayers, optional
    title : str, optional
    """
    from affine import Affine

    from riskroute.outputs.basemap import page_tiles
    from riskroute.outputs.map_png import _mean_worst
    from riskroute.outputs.web_map import _graticule, _overlay

    risk_map = outcome.risk_map
    grid = risk_map.grid
    mean, _, step = _mean_worst(risk_map)
    transform = grid.transform @ Affine.scale(step)  # _mean_worst's blocks of step cells
    overlay = _overlay(mean, transform, grid.crs, "inferno")
    lines: list[dict[str, Any]] = []
    route = getattr(outcome, "route_xy", None)
    if route is not None:
        label = getattr(outcome, "route_label", "route")
        lines.append(
            {
                "name": label,
                "latlngs": _lonlat_line(grid.crs, *route),
                "colour": "#00c000",
                "dash": None,
            }
        )
    if plan is not None:
        import pyproj

        to_grid = pyproj.Transformer.from_crs("EPSG:4326", grid.crs, always_xy=True)
        sx, sy = to_grid.transform(*plan.straight)
        lines.append(
            {
                "name": "straight line A–B",
                "latlngs": _lonlat_line(grid.crs, sx, sy),
                "colour": "#2060ff",
                "dash": "6 4",
            }
        )
        for k, ring in enumerate(plan.excluded):
            lines.append(
                {
                    "name": "no-fly area" if k == 0 else f"no-fly area {k + 1}",
                    "latlngs": [[float(la), float(lo)] for lo, la in ring],
                    "colour": "#ff4040",
                    "dash": None,
                }
            )
    x0, y1 = grid.transform.c, grid.transform.f
    x1, y0 = x0 + grid.width * grid.resolution_m, y1 - grid.height * grid.resolution_m
    corners = _lonlat_line(grid.crs, np.array([x0, x1, x1, x0]), np.array([y0, y0, y1, y1]))
    points = [{"lat": la, "lon": lo} for la, lo in corners]
    return {
        "name": title or outcome.name,
        "fatalities_per_flight_hour": None,
        "target": float(risk_map.target_fatalities_per_flight_hour),
        "verdict": None,
        "samples": [],
        "sample_count": 0,
        "sample_step": 1,
        "legend": {"stops": [], "low": None, "high": None, "clipped": False},
        "hotspots": [],
        "volumes": None,
        "overlays": {RISK_LAYER: overlay} if overlay is not None else {},
        "shown": [RISK_LAYER],
        "lines": lines,
        "graticule": _graticule(points),
        "tiles": page_tiles(getattr(outcome, "basemap", None)),
    }


def write_map_page(outcome: Any, path: Path, plan: Any = None, title: str | None = None) -> None:
    """Write the map's (or plan's) map.html."""
    from riskroute.outputs.web_map import page_html

    Path(path).write_text(page_html(map_page_data(outcome, plan, title)), encoding="utf-8")


#: fleet hotspots on the page (the routes' hotspots ranked by their share of the fleet's risk)
FLEET_HOTSPOTS = 10
#: routes whose population and impact overlays the fleet's page carries (the largest
#: contributors; each overlay is an image of up to 1024² pixels)
FLEET_OVERLAY_ROUTES = 10


def fleet_page_data(totals: dict[str, Any], pages: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """What a fleet's map.html shows (the module docstring), as JSON-ready values.

    Parameters
    ----------
    totals : dict
        :func:`riskroute.fleet.fleet_totals`.
    pages : dict
        Route name -> :func:`riskroute.outputs.web_map.route_web_data` of each assessed route.
    """
    from riskroute.outputs.web_map import MAX_POINTS, RATE_CMAP, _graticule, _log_colours

    ranked = [r for r in totals["routes"] if r["status"] == "ok" and r["name"] in pages]
    budget = max(1000, MAX_POINTS // max(1, len(ranked)))  # markers per route
    routes, hotspots, overlays, volumes = [], [], {}, []
    for row in ranked:
        page = pages[row["name"]]
        for feature in (page.get("volumes") or {}).get("features", []):  # each route's SORA case
            properties = feature["properties"] | {"route": row["name"]}
            volumes.append(feature | {"properties": properties})
        every = max(1, -(-len(page["samples"]) // budget))
        routes.append(
            {
                "name": row["name"],
                "rank": row["rank"],
                "samples": [dict(p) for p in page["samples"][::every]],
                "sample_count": page["sample_count"],
                "sample_step": page["sample_step"] * every,
                "fleet_share": row["share_of_fleet"],
            }
        )
        for spot in page["hotspots"]:
            share = (spot["share"] or 0.0) * row["share_of_fleet"]
            hotspots.append(spot | {"route": row["name"], "share": float(f"{share:.6g}")})
        if row["rank"] <= FLEET_OVERLAY_ROUTES:
            for name, overlay in page["overlays"].items():
                overlays[f"{name}: {row['name']}"] = overlay
    rates = np.array(
        [np.nan if p["rate"] is None else p["rate"] for r in routes for p in r["samples"]]
    )
    colours, legend = _log_colours(rates, RATE_CMAP)
    shown = iter(colours)
    for route in routes:
        for sample in route["samples"]:
            sample["colour"] = next(shown)
    hotspots.sort(key=lambda h: -h["share"])
    hotspots = [h | {"rank": k} for k, h in enumerate(hotspots[:FLEET_HOTSPOTS], start=1)]
    everything = [p for r in routes for p in r["samples"]]
    low, high = totals["expected_fatalities_per_year_ci95"]
    headline = (
        f"{totals['expected_fatalities_per_year']:.3g} fatalities per year "
        f"(95 % interval {low:.3g} – {high:.3g}) on {len(routes)} routes"
    )
    if totals["target_fatalities_per_year"] is not None:
        headline += f", target {totals['target_fatalities_per_year']:.3g} per year"
    return {
        "name": totals["name"],
        "headline": headline,
        "fatalities_per_flight_hour": totals["fatalities_per_flight_hour"],
        "target": totals["target_fatalities_per_year"],
        "verdict": totals["verdict"],
        "samples": [],
        "routes": routes,
        "sample_count": sum(r["sample_count"] for r in routes),
        "sample_step": max((r["sample_step"] for r in routes), default=1),
        "legend": legend,
        "hotspots": hotspots,
        "volumes": {"type": "FeatureCollection", "features": volumes} if volumes else None,
        "overlays": overlays,
        "graticule": _graticule(everything or [{"lon": 0.0, "lat": 0.0}]),
        # the routes' tile basemap (--basemap applies to every route): the first one's
        "tiles": next(
            (pages[r["name"]].get("tiles") for r in ranked if pages[r["name"]].get("tiles")), None
        ),
    }

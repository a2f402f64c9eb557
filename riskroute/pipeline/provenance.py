"""What a run records besides its numbers.

File hashes, software versions, the route as flown and the people near it.
"""

from __future__ import annotations

import functools
import platform
from typing import TYPE_CHECKING, Any

import numpy as np

from riskroute import __version__
from riskroute.config import Config
from riskroute.population import PopulationRaster
from riskroute.population.coverage import people_near_route, total_people
from riskroute.route import RouteSamples, Waypoints
from riskroute.route.speeds import speed_source, value_source

if TYPE_CHECKING:  # the engine (riskroute.engine, riskroute.descent) imports numba: only on use
    from riskroute.engine import RiskResult


def software_versions() -> dict[str, str]:
    """Versions of riskroute and the libraries that shape its numbers.

    numba's and scipy's from their package metadata: a run that did not need them does not
    import them. Read once per process (the metadata look-ups search every folder of
    ``sys.path``: 7 ms a run); each call returns a new dict.
    """
    return dict(_installed_versions())


@functools.cache
def _installed_versions() -> dict[str, str]:
    from importlib import metadata

    import pyproj
    import rasterio

    return {
        "riskroute": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": metadata.version("scipy"),
        "pyproj": pyproj.__version__,
        "proj": pyproj.proj_version_str,
        "rasterio": rasterio.__version__,
        "gdal": rasterio.__gdal_version__,
        "numba": metadata.version("numba"),
    }


def _stats(values: np.ndarray, weights: np.ndarray) -> dict[str, float]:
    """min, time-weighted mean and max of sample values."""
    return {
        "min": round(float(np.min(values)), 3),
        "mean": round(float(np.average(values, weights=weights)), 3),
        "max": round(float(np.max(values)), 3),
    }


def flown_from(config: Config, waypoints: Waypoints, samples: RouteSamples) -> dict[str, Any]:
    """The altitudes [m above ground] and speeds [m/s] flown, and where each came from.

    The mean is weighted by the time at each sample. ``source`` is ``route file``, ``config
    default route.altitude_m = 80`` (the waypoints give none) or both.
    """
    out: dict[str, Any] = {}
    for name, key, values, default, flown in (
        (
            "altitude_m",
            "route.altitude_m",
            waypoints.altitude_m,
            config.route.altitude_m,
            samples.altitude_m,
        ),
        (
            "speed_mps",
            "route.speed_mps",
            waypoints.speed_mps,
            config.route.speed_mps,
            samples.speed_mps,
        ),
    ):
        source = (
            speed_source(waypoints, key, default)  # a log: its times
            if name == "speed_mps"
            else value_source(values, key, default)
        )
        out[name] = {**_stats(flown, samples.dt_s), "source": source}
    return out


def population_figures(
    population: PopulationRaster, samples: RouteSamples, result: RiskResult
) -> dict[str, Any]:
    """What a reviewer checks the population against (docs/model.md §9.4): the raster's total
    people, the people within the largest footprint radius of the route and the density under
    the route [people/km²]: min, median, time-weighted mean, max."""
    density = result.density_under_aircraft * 1e6
    total = total_people(population)
    near = people_near_route(population, samples.lon, samples.lat, result.footprint_radius_m)
    return {
        "raster_total_people": None if total is None else round(total, 1),
        "people_within_footprint": round(near, 1),
        "footprint_radius_m": round(float(result.footprint_radius_m), 3),
        "density_under_route_per_km2": {
            "min": _significant(float(np.min(density))),
            "median": _significant(float(np.median(density))),
            "mean": _significant(float(np.average(density, weights=samples.dt_s))),
            "max": _significant(float(np.max(density))),
        },
    }


def _significant(x: float, digits: int = 6) -> float:
    return float(f"{x:.{digits}g}") if x != 0 and np.isfinite(x) else x

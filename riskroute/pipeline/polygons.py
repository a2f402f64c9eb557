"""A config's polygon layers as the rasters a run reads: population (``population.column``)
and building footprints as shelter (``harm.fatality.shelter_file: buildings.osm.pbf``).

The layer is rasterised around the route as ``riskroute population prepare`` does (exact area
weighting, docs/model.md §19) — over the route's extent plus 5 km, or 35 km when the config has
a ``sora`` section (the adjacent area's farthest reach) — in the UTM zone of the route, and kept
in a cache keyed by the layer's content hash and every setting that shapes the raster, so a
second run (``check``, ``report``, a map) reads the same file without rasterising again. A
building layer named as the shelter file becomes the raster of ``riskroute ground shelter``
(10 m cells, the default p_s of open and covered ground, docs/model.md §12.6) over the route
plus 2 km, cached the same way.

The cache folder is ``$RISKROUTE_CACHE_DIR``, else ``$XDG_CACHE_HOME/riskroute``, else
``~/.cache/riskroute``; each raster is written to a temporary name and renamed into place.
"""

from __future__ import annotations

import hashlib
import json
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from riskroute.config import Config
from riskroute.digest import file_sha256
from riskroute.errors import parameters_as_config_keys
from riskroute.population.remote import cache_dir

__all__ = [
    "cache_dir",
    "polygon_layer_provenance",
    "prepared_population_path",
    "prepared_shelter_path",
]

#: the area around the route the raster covers [m]: the footprint and the people near the
#: route, or, with a sora section, the adjacent area's largest extent (SORA 2.5: 35 km)
BUFFER_M, SORA_BUFFER_M = 5_000.0, 35_000.0
#: the area around the route a shelter raster made from buildings covers [m]: the impact
#: footprint (as ``riskroute ground shelter --area CONFIG``)
SHELTER_BUFFER_M = 2_000.0


def _prepared_key(config: Config) -> tuple[str, Any, Any, str]:
    """The cache key of the config's polygon layer (hex digest), the grid's CRS, the region
    [m] the raster covers, and the layer's SHA-256 (hashed once)."""
    population = config.population
    crs, region = _route_region(config, SORA_BUFFER_M if config.sora is not None else BUFFER_M)
    sha256 = file_sha256(Path(config.population_path))
    key = {
        "source_sha256": sha256,
        "column": population.column,
        "layer": population.layer,
        "resolution_m": population.resolution_m,
        "crs": crs.to_string(),
        "bounds": [round(v, 3) for v in region.bounds],
        "method": "exact area weighting v1",
    }
    return _digest(key), crs, region, sha256


def polygon_layer_provenance(config: Config, raster: dict) -> dict:
    """The population provenance of a run on a polygon layer: the layer (its path and hash) as
    the ``file``, and what was made of it under ``prepared`` (the column, layer, resolution and
    the cache key; the cached raster's own path and size stay out, they depend on the machine).

    Parameters
    ----------
    config : Config
        A config with ``population.column``.
    raster : dict
        :meth:`~riskroute.population.PopulationRaster.provenance` of the prepared raster.
    """
    population = config.population
    digest, _, _, sha256 = _prepared_key(config)
    return {
        **raster,
        "file": str(config.population_path),
        "sha256": sha256,
        "prepared": {
            "method": "exact area weighting (docs/model.md §19)",
            "column": population.column,
            "layer": population.layer,
            "resolution_m": population.resolution_m,
            "cache_key": digest,
        },
    }


def prepared_population_path(config: Config) -> Path:
    """The people-per-cell raster of the config's polygon layer, made (or found) in the cache.

    Raises
    ------
    InputError
        A bad layer (the file named), or a grid too large (at ``population.resolution_m``).
    """
    from riskroute.population.vector import (
        polygons_reaching,
        rasterise_population,
        read_population_polygons,
        write_population_raster,
    )

    population = config.population
    assert population.column is not None and population.file is not None
    source = Path(config.population_path)  # a polygon layer is a local file (the schema)
    digest, crs, region, _ = _prepared_key(config)
    target = _cached("population", source.stem, digest)
    if target.is_file():
        return target
    polygons = read_population_polygons(source, population.column, layer=population.layer)
    clipped = polygons_reaching(polygons, region, crs)
    with parameters_as_config_keys({"resolution_m": "population.resolution_m"}, config.path):
        grid = rasterise_population(
            clipped, crs=crs, resolution_m=population.resolution_m, bounds=tuple(region.bounds)
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    tags = {
        "source": population.source or source.name,
        "column": population.column,
        "description": f"people per cell from the polygons of {source.name} by exact area "
        "weighting (population.column)",
    }
    return _replace_with(target, lambda staged: write_population_raster(grid, staged, tags=tags))


def _replace_with(target: Path, write: Callable[[Path], Any]) -> Path:
    """``target`` written whole by ``write(staged)`` into a temporary file beside it, then renamed
    over it: a concurrent run never reads a half-written cache raster."""
    with tempfile.NamedTemporaryFile(dir=target.parent, suffix=".tif", delete=False) as handle:
        staged = Path(handle.name)
    try:
        write(staged)
        staged.replace(target)
    finally:
        staged.unlink(missing_ok=True)
    return target


def _route_region(config: Config, buffer_m: float) -> tuple[Any, Any]:
    """The route's UTM CRS and the route buffered by ``buffer_m`` in it."""
    import numpy as np
    import pyproj
    import shapely

    from riskroute.route import read_route, utm_crs_for

    waypoints = read_route(config.route_path)
    lon, lat = np.asarray(waypoints.lon), np.asarray(waypoints.lat)
    crs = utm_crs_for(float(np.mean(lon)), float(np.mean(lat)))
    x, y = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon, lat)
    return crs, shapely.LineString(np.column_stack([x, y])).buffer(buffer_m)


def _digest(key: dict) -> str:
    """The cache key's hex digest (32 characters)."""
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:32]


def _cached(kind: str, stem: str, digest: str) -> Path:
    return cache_dir() / kind / f"{stem}-{digest}.tif"


def prepared_shelter_path(config: Config) -> Path:
    """The shelter raster of the config's building layer (``harm.fatality.shelter_file``),
    made (or found) in the cache (module docstring).

    Raises
    ------
    InputError
        A bad layer or PBF (the file named).
    """
    from riskroute.ground.buildings import (
        DEFAULT_RESOLUTION_M,
        METHOD,
        MODEL_TEXT,
        building_cover,
        check_building_file,
        extract_info,
        read_buildings,
        write_shelter_raster,
    )

    assert config.shelter_path is not None
    source = check_building_file(config.shelter_path)
    crs, region = _route_region(config, SHELTER_BUFFER_M)
    key = {
        "source_sha256": file_sha256(source),
        "resolution_m": DEFAULT_RESOLUTION_M,
        "crs": crs.to_string(),
        "bounds": [round(v, 3) for v in region.bounds],
        "method": [METHOD, MODEL_TEXT],
    }
    target = _cached("shelter", source.name.split(".")[0], _digest(key))
    if target.is_file():
        return target
    info = extract_info(source)
    grid = building_cover(
        read_buildings(source),
        crs=crs,
        bounds=tuple(region.bounds),
        resolution_m=DEFAULT_RESOLUTION_M,
    )
    target.parent.mkdir(parents=True, exist_ok=True)
    return _replace_with(target, lambda staged: write_shelter_raster(grid, staged, info=info))

"""Population from polygons: census blocks, Kontur hexagons, GEOSTAT grids → a raster of people.

A polygon layer with a population column (GeoPackage, Shapefile, FlatGeobuf, GeoJSON: anything
pyogrio reads; or a CSV of Eurostat/INSPIRE grid codes such as ``CRS3035RES1000mN2684000E4334000``)
becomes a GeoTIFF of **people per cell** by exact area weighting (docs/model.md §19): each cell
receives, from each polygon, the polygon's population times the share of the polygon's area that
lies in the cell,

    P_cell = Σ_polygons P_poly · area(poly ∩ cell) / area(poly),

with the areas computed in the grid's projected CRS. The shares of a polygon sum to one when the
grid holds it whole, so the people are conserved (to rounding, float64); a polygon partly outside
the grid keeps only the people of its part inside (said in :class:`Rasterised`).

:func:`read_population_polygons` reads and checks the layer; :func:`rasterise_population` makes
the grid (in the projected CRS given, the cell size given or derived from the polygons' sizes);
:func:`write_population_raster` writes it with the tags :class:`~riskroute.population.raster.
PopulationRaster` reads (units, source, column, layer). Needs geopandas (the ``data`` extra).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from riskroute.config.sections.ground import VECTOR_SUFFIXES
from riskroute.errors import InputError, ParameterError
from riskroute.raster_profile import geotiff_profile

__all__ = [
    "GRID_CODE",
    "VECTOR_SUFFIXES",
    "PopulationPolygons",
    "Rasterised",
    "default_resolution_m",
    "polygons_reaching",
    "rasterise_population",
    "read_population_polygons",
    "snapped_grid",
    "write_population_raster",
]


#: an INSPIRE / Eurostat GEOSTAT grid cell code: CRS, cell size, lower-left corner (N, E)
GRID_CODE = re.compile(r"^CRS(?P<epsg>\d{4,5})RES(?P<res>\d+)m?N(?P<n>\d+)E(?P<e>\d+)$")
#: most cells a prepared raster may have
MAX_CELLS = 25_000_000
#: most polygons read
MAX_POLYGONS = 2_000_000


@dataclass(frozen=True)
class PopulationPolygons:
    """A polygon layer's geometries and people, as read.

    Attributes
    ----------
    frame : geopandas.GeoDataFrame
        ``geometry`` (Polygon / MultiPolygon) and ``people`` [persons], in the layer's CRS.
    path : Path
    column : str
        The population column.
    layer : str or None
    """

    frame: Any
    path: Path
    column: str
    layer: str | None

    @property
    def total(self) -> float:
        """People in the layer."""
        return float(np.sum(self.frame["people"].to_numpy(dtype=float)))


@dataclass(frozen=True)
class Rasterised:
    """People per cell on a north-up grid.

    Attributes
    ----------
    people : numpy.ndarray
        People per cell, float64, ``people[row, col]`` with row 0 at the north edge; NaN where
        no polygon covers any part of the cell (outside the layer nothing is known, which is not
        the same as nobody).
    transform : affine.Affine
    crs : pyproj.CRS
    resolution_m : float
    total_in : float
        People of the polygons.
    total_out : float
        People in the grid (equal to ``total_in`` to rounding when the grid holds every polygon).
    polygons : int
    """

    people: np.ndarray
    transform: Any
    crs: Any
    resolution_m: float
    total_in: float
    total_out: float
    polygons: int


def _require_geopandas() -> Any:
    try:
        import geopandas
    except ImportError:  # pragma: no cover - the data extra is installed in CI
        raise ParameterError(
            "reading population polygons needs geopandas: pip install 'riskroute[data]'",
            "path",
        ) from None
    return geopandas


def _grid_code_frame(path: Path, column: str) -> Any:
    """A GEOSTAT-style CSV: one row per grid cell code (column GRD_ID, or any column whose
    values are codes) and a population column → squares in the code's CRS."""
    import csv

    geopandas = _require_geopandas()
    from shapely import box

    from riskroute.textfiles import read_text

    text = read_text(path, what="population grid CSV")
    rows = list(csv.DictReader(text.splitlines()))
    if not rows:
        raise InputError("no rows under the header", file=path)
    header = list(rows[0])
    if column not in header:
        raise InputError(
            f"no column {column!r} (the file has {len(header)} columns)",
            file=path,
            where="line 1",
        )
    code_columns = [c for c in header if GRID_CODE.match(str(rows[0][c]).strip() or "-")]
    if not code_columns:
        raise InputError(
            "no column of grid codes such as CRS3035RES1000mN2684000E4334000", file=path
        )
    codes, people, epsg = [], [], None
    for line, row in enumerate(rows, start=2):
        match = GRID_CODE.match(str(row[code_columns[0]]).strip())
        if match is None:
            raise InputError(
                "not a grid code", file=path, where=f"line {line}, column {code_columns[0]}"
            )
        if epsg not in (None, match["epsg"]):
            raise InputError("grid codes in two CRSs", file=path, where=f"line {line}")
        epsg = match["epsg"]
        res, north, east = float(match["res"]), float(match["n"]), float(match["e"])
        codes.append(box(east, north, east + res, north + res))
        people.append(_people_value(row[column], path, f"line {line}, column {column}"))
    return geopandas.GeoDataFrame({"people": people}, geometry=codes, crs=f"EPSG:{epsg}")


def _people_value(value: Any, path: Path, where: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError("not a number of people", file=path, where=where) from None
    if not math.isfinite(number) or number < 0:
        raise InputError(
            f"must be a finite number of people >= 0 (got {number!r})", file=path, where=where
        )
    return number


def read_population_polygons(
    path: str | Path, column: str, *, layer: str | None = None
) -> PopulationPolygons:
    """Read a polygon layer with a population column (people per polygon).

    Parameters
    ----------
    path : str or Path
        A vector file pyogrio reads, or a CSV of grid codes (:data:`GRID_CODE`).
    column : str
        The column holding the people of each polygon [persons].
    layer : str, optional
        The layer of a multi-layer file (GeoPackage); default the first.

    Raises
    ------
    InputError
        No such column, a value that is not a finite number ≥ 0, no CRS, a geometry that is not
        a polygon, more than :data:`MAX_POLYGONS` polygons.
    """
    path = Path(path)
    if path.suffix.lower() == ".csv":
        frame = _grid_code_frame(path, column)
        return PopulationPolygons(frame, path, column, None)
    geopandas = _require_geopandas()
    import pyogrio

    try:
        info = pyogrio.read_info(path, layer=layer)
    except Exception as exc:  # pyogrio raises its own DataSourceError / DataLayerError
        kind = type(exc).__name__
        raise InputError(f"not a readable polygon layer ({kind})", file=path) from None
    if int(info.get("features") or 0) > MAX_POLYGONS:
        raise InputError(
            f"{info['features']} features; at most {MAX_POLYGONS:,} are read", file=path
        )
    fields = [str(f) for f in info["fields"]]
    if column not in fields:
        raise InputError(
            f"no column {column!r} in the layer ({len(fields)} columns)",
            file=path,
            where=f"layer {layer}" if layer else None,
        )
    frame = geopandas.read_file(path, layer=layer, columns=[column], engine="pyogrio")
    if frame.crs is None:
        raise InputError("the layer has no CRS; set one in a GIS", file=path)
    kinds = set(frame.geometry.geom_type.dropna())
    if not kinds <= {"Polygon", "MultiPolygon"}:
        other = sorted(kinds - {"Polygon", "MultiPolygon"})
        raise InputError(f"geometries that are not polygons ({', '.join(other)})", file=path)
    people = [
        _people_value(v, path, f"feature {i}, column {column}")
        for i, v in enumerate(frame[column].tolist())
    ]
    frame = geopandas.GeoDataFrame({"people": people}, geometry=frame.geometry, crs=frame.crs)
    return PopulationPolygons(frame, path, column, layer)


def polygons_reaching(polygons: PopulationPolygons, region: Any, crs: Any) -> PopulationPolygons:
    """The polygons whose geometry meets ``region``'s bounding box, in ``crs`` (the grid's, so
    :func:`rasterise_population` need not reproject them again).

    Parameters
    ----------
    polygons : PopulationPolygons
    region : shapely geometry
        The area the raster is for, in ``crs`` [m].
    crs : pyproj.CRS or str
        The grid's projected CRS.
    """
    frame = polygons.frame.to_crs(crs)
    reaching = frame[frame.intersects(region.envelope)]
    return PopulationPolygons(reaching, polygons.path, polygons.column, polygons.layer)


def default_resolution_m(areas_m2: np.ndarray) -> float:
    """A cell size that resolves the polygons: a quarter of the median polygon's side, rounded
    to 1, 2 or 5 × 10ⁿ m, within [10, 1000] m."""
    side = math.sqrt(float(np.median(areas_m2))) if areas_m2.size else 100.0
    target = min(max(side / 4.0, 10.0), 1000.0)
    exponent = math.floor(math.log10(target))
    for step in (1.0, 2.0, 5.0, 10.0):
        if step * 10.0**exponent >= target * 0.75:
            return step * 10.0**exponent
    return 10.0 ** (exponent + 1)  # pragma: no cover


def snapped_grid(
    bounds: tuple[float, float, float, float], resolution_m: float
) -> tuple[float, float, int, int]:
    """West and north edges [m] and width and height [cells] of the grid holding ``bounds``,
    snapped outwards to whole cells.

    Raises
    ------
    ParameterError
        A cell size ≤ 0, more than :data:`MAX_CELLS` cells (at ``resolution_m``).
    """
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise ParameterError(f"the cell size must be > 0 m (got {resolution_m!r})", "resolution_m")
    west, south, east, north = bounds
    west = math.floor(west / resolution_m) * resolution_m
    south = math.floor(south / resolution_m) * resolution_m
    east = math.ceil(east / resolution_m) * resolution_m
    north = math.ceil(north / resolution_m) * resolution_m
    width = max(1, round((east - west) / resolution_m))
    height = max(1, round((north - south) / resolution_m))
    if width * height > MAX_CELLS:
        raise ParameterError(
            f"a grid of {width} × {height} cells at {resolution_m:g} m; at most {MAX_CELLS:,} "
            "cells: choose a coarser resolution or a smaller area",
            "resolution_m",
        )
    return west, north, width, height


def rasterise_population(
    polygons: PopulationPolygons,
    *,
    crs: Any,
    resolution_m: float | None = None,
    bounds: tuple[float, float, float, float] | None = None,
) -> Rasterised:
    """People per cell by exact area weighting (module docstring).

    Parameters
    ----------
    polygons : PopulationPolygons
    crs : pyproj.CRS or str
        A projected CRS in metres for the grid (``riskroute population prepare``: the UTM zone
        of the area, :func:`riskroute.route.utm_crs_for`).
    resolution_m : float, optional
        Cell size [m]; default :func:`default_resolution_m`.
    bounds : (west, south, east, north), optional
        The grid's extent in ``crs`` [m] (snapped outwards to whole cells); default the
        polygons' extent.

    Raises
    ------
    ParameterError
        A geographic ``crs``, a cell size ≤ 0, a grid of more than :data:`MAX_CELLS` cells.
    """
    import pyproj
    import shapely
    from rasterio.transform import from_origin

    frame = polygons.frame
    crs = pyproj.CRS.from_user_input(crs)
    if not crs.is_projected:
        raise ParameterError("the grid's CRS must be projected (metres)", "crs")
    projected = frame.to_crs(crs)
    geometries = projected.geometry.to_numpy()
    people = projected["people"].to_numpy(dtype=float)
    areas = shapely.area(geometries)
    if resolution_m is None:
        resolution_m = default_resolution_m(areas[areas > 0])
    w, s, e, n = bounds if bounds is not None else projected.total_bounds
    west, north, width, height = snapped_grid(
        (float(w), float(s), float(e), float(n)), resolution_m
    )
    grid = np.zeros((height, width), dtype=np.float64)
    covered = np.zeros((height, width), dtype=bool)
    for geometry, count, area in zip(geometries, people, areas):
        if geometry is None or area <= 0:
            continue
        x0, y0, x1, y1 = shapely.bounds(geometry)
        c0 = max(0, math.floor((x0 - west) / resolution_m))
        c1 = min(width, math.ceil((x1 - west) / resolution_m))
        r0 = max(0, math.floor((north - y1) / resolution_m))
        r1 = min(height, math.ceil((north - y0) / resolution_m))
        if c0 >= c1 or r0 >= r1:
            continue
        cols, rows = np.meshgrid(np.arange(c0, c1), np.arange(r0, r1))
        left = west + cols.ravel() * resolution_m
        top = north - rows.ravel() * resolution_m
        cells = shapely.box(left, top - resolution_m, left + resolution_m, top)
        share = shapely.area(shapely.intersection(cells, geometry)) / area
        np.add.at(grid, (rows.ravel(), cols.ravel()), count * share)
        covered[rows.ravel()[share > 0], cols.ravel()[share > 0]] = True
    grid[~covered] = np.nan
    return Rasterised(
        people=grid,
        transform=from_origin(west, north, resolution_m, resolution_m),
        crs=crs,
        resolution_m=float(resolution_m),
        total_in=float(np.sum(people)),
        total_out=float(np.nansum(grid)),
        polygons=len(geometries),
    )


def write_population_raster(
    grid: Rasterised, path: str | Path, *, tags: dict[str, str] | None = None
) -> Path:
    """Write ``grid`` as a tiled, compressed GeoTIFF of people per cell (float64, nodata NaN
    where no polygon reaches), with the ``units`` tag riskroute reads and ``tags`` (source,
    column, layer, epoch, licence, …)."""
    import rasterio

    path = Path(path)
    height, width = grid.people.shape
    profile = geotiff_profile(
        width, height, 1, "float64", grid.crs.to_wkt(), grid.transform, nodata=float("nan")
    )
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(grid.people, 1)
        dst.update_tags(units="people_per_cell", **(tags or {}))
        dst.update_tags(1, units="people_per_cell")
        dst.set_band_description(1, "people per cell (exact area weighting of polygons)")
    return path

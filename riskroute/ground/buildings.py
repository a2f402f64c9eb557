"""Sheltering from building footprints: an OpenStreetMap extract or a polygon layer → p_s per cell.

The building cover fraction of a cell is the exact area of the building polygons in it over
the cell's area, both in a local metric CRS (the UTM zone of the area):

    f_c = area(∪ buildings ∩ c) / area(c)

(the footprints are merged first, so overlapping or duplicated outlines count once). The
sheltering factor of the Dalamagkidis fatality model (docs/model.md §4.3) follows from it by the
model of docs/model.md §12.6, linear in the cover between open ground and full cover:

    p_s = p_open + (p_building − p_open) · f_c

:func:`read_buildings` reads an ``.osm.pbf`` (closed ways and multipolygons tagged
``building=*``, through GDAL's OSM driver in pyogrio) or any polygon layer pyogrio reads
(GeoPackage, Shapefile, FlatGeobuf, GeoJSON: every polygon is a building);
:func:`extract_info` says where and when the data come from (the PBF header's
``osmosis_replication_timestamp``, else the file's modification time, said so);
:func:`building_cover` makes the grid and :func:`write_shelter_raster` the GeoTIFF (band 1 p_s,
band 2 f_c) with the provenance tags the run reads. Needs geopandas (the ``data`` extra).
"""

from __future__ import annotations

import datetime as _dt
import math
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from riskroute.errors import InputError, ParameterError
from riskroute.raster_profile import geotiff_profile

__all__ = [
    "BUILDING_SUFFIXES",
    "DEFAULT_BUILDING_SHELTER",
    "DEFAULT_OPEN_SHELTER",
    "DEFAULT_RESOLUTION_M",
    "BuildingCover",
    "BuildingFootprints",
    "ExtractInfo",
    "building_cover",
    "check_building_file",
    "extract_info",
    "is_building_layer",
    "outside_extract",
    "pbf_header",
    "read_buildings",
    "shelter_from_cover",
    "write_shelter_raster",
]

#: endings of building layers (a shelter file that is not a raster)
BUILDING_SUFFIXES = (".pbf", ".gpkg", ".shp", ".fgb", ".geojson")
#: p_s of a cell without buildings (open ground: as scripts/make_shelter_from_landcover.py)
DEFAULT_OPEN_SHELTER = 0.25
#: p_s of a cell under roofs only (the top of Dalamagkidis' scale, (0, 1])
DEFAULT_BUILDING_SHELTER = 1.0
#: cell size of the shelter grid [m]: a building's scale, so a roof and the street beside it
#: are told apart
DEFAULT_RESOLUTION_M = 10.0
#: most building polygons read
MAX_BUILDINGS = 5_000_000
OSM_LICENCE = "ODbL-1.0 (Open Data Commons Open Database License)"
OSM_ATTRIBUTION = "© OpenStreetMap contributors"
#: the model, as written into the raster's tags
MODEL_TEXT = "p_s = p_open + (p_building - p_open) * building_cover (docs/model.md §12.6)"
#: what reads the buildings and makes the cover (part of the cache key of a config's layer)
METHOD = "building=* except building=no, merged, exact cover v1"


def is_building_layer(path: str | Path) -> bool:
    """Whether a shelter file names building footprints rather than a raster of p_s."""
    return Path(path).suffix.lower() in BUILDING_SUFFIXES


def check_building_file(path: str | Path) -> Path:
    """The path, if it is a file; else the InputError that names it."""
    path = Path(path)
    if not path.exists():
        raise InputError("building layer not found; check the path", file=path)
    if not path.is_file():
        raise InputError("building layer is not a file; give an .osm.pbf or a layer", file=path)
    return path


def _varint(data: bytes, pos: int) -> tuple[int, int]:
    value = shift = 0
    while True:
        if pos >= len(data) or shift > 63:
            raise ValueError("truncated varint")
        byte = data[pos]
        value |= (byte & 0x7F) << shift
        pos += 1
        if not byte & 0x80:
            return value, pos
        shift += 7


def _fields(data: bytes) -> dict[int, list[Any]]:
    """The fields of one protobuf message: number → values (ints or bytes)."""
    out: dict[int, list[Any]] = {}
    pos = 0
    while pos < len(data):
        key, pos = _varint(data, pos)
        number, kind = key >> 3, key & 7
        value: Any
        if kind == 0:
            value, pos = _varint(data, pos)
        elif kind == 2:
            size, pos = _varint(data, pos)
            if pos + size > len(data):
                raise ValueError("truncated field")
            value, pos = data[pos : pos + size], pos + size
        elif kind == 1:
            value, pos = data[pos : pos + 8], pos + 8
        elif kind == 5:
            value, pos = data[pos : pos + 4], pos + 4
        else:
            raise ValueError(f"wire type {kind}")
        out.setdefault(number, []).append(value)
    return out


def _zigzag(value: int) -> int:
    return (value >> 1) ^ -(value & 1)


def pbf_header(path: str | Path) -> dict[str, Any]:
    """The header block of an OpenStreetMap PBF file (the OSM PBF format's ``HeaderBlock``).

    Returns
    -------
    dict
        ``replication_timestamp`` (int seconds since 1970 UTC, or None), ``writing_program``
        (str or None), ``bbox`` ((west, south, east, north) [degrees] or None).

    Raises
    ------
    InputError
        The file does not start with an ``OSMHeader`` blob, or it is truncated or corrupt.
    """
    path = Path(path)
    try:
        with path.open("rb") as handle:
            head = handle.read(4)
            if len(head) < 4:
                raise ValueError("shorter than a blob header")
            (size,) = struct.unpack(">I", head)
            if size > 64 * 1024:
                raise ValueError("blob header larger than 64 KiB")
            blob_header = _fields(handle.read(size))
            if blob_header.get(1, [b""])[0] != b"OSMHeader":
                raise ValueError("the first block is not an OSMHeader")
            datasize = int(blob_header.get(3, [0])[0])
            if datasize > 32 * 1024 * 1024:
                raise ValueError("header blob larger than 32 MiB")
            blob_bytes = handle.read(datasize)
            if len(blob_bytes) < datasize:
                raise ValueError("truncated header blob")
        blob = _fields(blob_bytes)
        if 1 in blob:
            block = bytes(blob[1][0])
        elif 3 in blob:
            block = zlib.decompress(bytes(blob[3][0]))
        else:
            raise ValueError("header blob neither raw nor zlib-compressed")
        header = _fields(block)
    except (OSError, ValueError, zlib.error) as exc:
        raise InputError(
            f"not a readable OpenStreetMap PBF file ({exc}); give an .osm.pbf extract",
            file=path,
        ) from None
    bbox = None
    if 1 in header:
        box = _fields(bytes(header[1][0]))
        try:  # HeaderBBox: left, right, top, bottom in nanodegrees (sint64)
            left, right, top, bottom = (_zigzag(int(box[k][0])) * 1e-9 for k in (1, 2, 3, 4))
            bbox = (left, bottom, right, top)
        except KeyError:
            bbox = None
    stamp = header.get(32, [None])[0]
    program = header.get(16, [None])[0]
    return {
        "replication_timestamp": int(stamp) if stamp is not None else None,
        "writing_program": bytes(program).decode("utf-8", "replace") if program else None,
        "bbox": bbox,
    }


@dataclass(frozen=True)
class ExtractInfo:
    """Where the buildings come from, for the raster's tags and the report.

    Attributes
    ----------
    source : str
        The file's name (or the name given).
    extract_date : str
        ISO 8601 UTC date and time of the data.
    extract_date_from : str
        Where that date was read: the PBF header, or the file's modification time.
    licence, attribution : str or None
        ODbL and "© OpenStreetMap contributors" for an OSM extract; as given otherwise.
    """

    source: str
    extract_date: str
    extract_date_from: str
    licence: str | None
    attribution: str | None

    def tags(self) -> dict[str, str]:
        """The GeoTIFF tags (those that are known)."""
        fields = {
            "source": self.source,
            "extract_date": self.extract_date,
            "extract_date_from": self.extract_date_from,
            "licence": self.licence,
            "attribution": self.attribution,
        }
        return {k: v for k, v in fields.items() if v}


def _iso(seconds: float) -> str:
    return _dt.datetime.fromtimestamp(seconds, _dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def extract_info(
    path: str | Path,
    *,
    source: str | None = None,
    licence: str | None = None,
    attribution: str | None = None,
) -> ExtractInfo:
    """The provenance of a building layer (:class:`ExtractInfo`).

    An ``.osm.pbf`` is dated by its header's ``osmosis_replication_timestamp`` (the state of
    the OSM database the extract was cut from, as Geofabrik and osmium write it); without one,
    and for any other layer, by the file's modification time, which ``extract_date_from`` says.
    """
    path = check_building_file(path)
    osm = path.suffix.lower() == ".pbf"
    stamp = pbf_header(path)["replication_timestamp"] if osm else None
    if stamp is not None:
        date, date_from = _iso(stamp), "PBF header osmosis_replication_timestamp"
    else:
        date = _iso(path.stat().st_mtime)
        date_from = "file modification time" + (
            " (the PBF header has no osmosis_replication_timestamp)" if osm else ""
        )
    return ExtractInfo(
        source=source or path.name,
        extract_date=date,
        extract_date_from=date_from,
        licence=licence or (OSM_LICENCE if osm else None),
        attribution=attribution or (OSM_ATTRIBUTION if osm else None),
    )


def outside_extract(path: str | Path, bounds_lonlat: tuple[float, float, float, float]) -> bool:
    """Whether an area (west, south, east, north [degrees]) reaches beyond the bounding box an
    ``.osm.pbf`` header declares (False without one, or for other layers): cells out there have
    no buildings in the file, so they count as open ground."""
    if Path(path).suffix.lower() != ".pbf":
        return False
    box = pbf_header(path)["bbox"]
    if box is None:
        return False
    west, south, east, north = bounds_lonlat
    return west < box[0] or south < box[1] or east > box[2] or north > box[3]


@dataclass(frozen=True)
class BuildingFootprints:
    """Building polygons as read.

    Attributes
    ----------
    geometries : numpy.ndarray
        shapely Polygons / MultiPolygons in ``crs``.
    crs : pyproj.CRS
    path : Path
    """

    geometries: np.ndarray
    crs: Any
    path: Path


def _require_pyogrio() -> Any:
    try:
        import pyogrio
    except ImportError:  # pragma: no cover - the data extra is installed in CI
        raise ParameterError(
            "reading building footprints needs pyogrio: pip install 'riskroute[data]'", "path"
        ) from None
    return pyogrio


def read_buildings(path: str | Path, *, layer: str | None = None) -> BuildingFootprints:
    """Read building footprints.

    Parameters
    ----------
    path : str or Path
        An OpenStreetMap ``.osm.pbf`` extract (its ``multipolygons`` layer, features with a
        ``building`` tag) or a polygon layer (every polygon a building).
    layer : str, optional
        The layer of a multi-layer file (not of a PBF).

    Raises
    ------
    InputError
        A corrupt PBF, a file pyogrio cannot read, no CRS, geometries that are not polygons,
        no building polygon at all, more than :data:`MAX_BUILDINGS`.
    """
    import pyproj
    import shapely

    pyogrio = _require_pyogrio()
    path = check_building_file(path)
    osm = path.suffix.lower() == ".pbf"
    if osm:
        pbf_header(path)  # a file that is not a PBF says so, before GDAL tries
    try:
        if osm:
            frame = pyogrio.read_dataframe(
                path,
                layer="multipolygons",
                columns=["building"],
                where="building IS NOT NULL AND building <> 'no'",
            )
        else:
            info = pyogrio.read_info(path, layer=layer)
            if int(info.get("features") or 0) > MAX_BUILDINGS:
                raise InputError(
                    f"{info['features']} features; at most {MAX_BUILDINGS:,} are read", file=path
                )
            frame = pyogrio.read_dataframe(path, layer=layer, columns=[])
    except InputError:
        raise
    except Exception as exc:  # pyogrio raises its own DataSourceError / DataLayerError
        what = (
            "OpenStreetMap PBF file; it is truncated or corrupt: download the extract again"
            if osm
            else "polygon layer"
        )
        raise InputError(f"not a readable {what} ({type(exc).__name__})", file=path) from None
    if len(frame) > MAX_BUILDINGS:
        raise InputError(f"{len(frame)} buildings; at most {MAX_BUILDINGS:,} are read", file=path)
    if frame.crs is None:
        raise InputError("the layer has no CRS; set one in a GIS", file=path)
    geometries = frame.geometry.to_numpy()
    geometries = geometries[~shapely.is_missing(geometries)]
    kinds = set(shapely.get_type_id(geometries).tolist())
    polygonal = {3, 6}  # Polygon, MultiPolygon
    if not osm and not kinds <= polygonal:
        names = sorted({shapely.geometry.base.GEOMETRY_TYPES[k] for k in kinds - polygonal})
        raise InputError(
            f"geometries that are not polygons ({', '.join(names)}); give building footprints",
            file=path,
            where=f"layer {layer}" if layer else None,
        )
    geometries = geometries[np.isin(shapely.get_type_id(geometries), list(polygonal))]
    if geometries.size == 0:
        what = (
            "no building polygons (closed ways or multipolygons tagged building=*)"
            if osm
            else "no polygons"
        )
        raise InputError(f"{what}; give building footprints", file=path)
    geometries = shapely.make_valid(geometries)
    return BuildingFootprints(geometries, pyproj.CRS.from_user_input(frame.crs), path)


@dataclass(frozen=True)
class BuildingCover:
    """Building cover fraction per cell on a north-up grid.

    Attributes
    ----------
    cover : numpy.ndarray
        f_c [-] in [0, 1], ``cover[row, col]`` with row 0 at the north edge.
    transform : affine.Affine
    crs : pyproj.CRS
    resolution_m : float
    buildings : int
        Building polygons that reach the grid.
    """

    cover: np.ndarray
    transform: Any
    crs: Any
    resolution_m: float
    buildings: int


def building_cover(
    buildings: BuildingFootprints,
    *,
    crs: Any,
    bounds: tuple[float, float, float, float],
    resolution_m: float = DEFAULT_RESOLUTION_M,
) -> BuildingCover:
    """The building cover fraction of every cell (module docstring).

    Parameters
    ----------
    buildings : BuildingFootprints
    crs : pyproj.CRS or str
        A projected CRS in metres (the UTM zone of the area).
    bounds : (west, south, east, north)
        The grid's extent in ``crs`` [m], snapped outwards to whole cells.
    resolution_m : float
        Cell size [m].

    Raises
    ------
    ParameterError
        A geographic ``crs``, a cell size ≤ 0, too many cells (``resolution_m``).
    """
    import geopandas
    import pyproj
    import shapely
    from rasterio.transform import from_origin

    from riskroute.ground.cover import area_per_cell, merge_overlapping, snapped_grid

    crs = pyproj.CRS.from_user_input(crs)
    if not crs.is_projected:
        raise ParameterError("the grid's CRS must be projected (metres)", "crs")
    west, north, width, height = snapped_grid(bounds, resolution_m)
    projected = geopandas.GeoSeries(buildings.geometries, crs=buildings.crs).to_crs(crs)
    reaching = projected[projected.intersects(shapely.box(*bounds))].to_numpy()
    roofs = area_per_cell(merge_overlapping(reaching), west, north, resolution_m, (height, width))
    return BuildingCover(
        cover=np.clip(roofs / (resolution_m * resolution_m), 0.0, 1.0),
        transform=from_origin(west, north, resolution_m, resolution_m),
        crs=crs,
        resolution_m=float(resolution_m),
        buildings=int(reaching.size),
    )


def _check_shelter(value: float, name: str) -> None:
    if not (math.isfinite(value) and 0.0 < value <= 1.0):
        raise ParameterError(f"p_s must lie in (0, 1], got {value!r}", name)


def shelter_from_cover(
    cover: np.ndarray,
    p_open: float = DEFAULT_OPEN_SHELTER,
    p_building: float = DEFAULT_BUILDING_SHELTER,
) -> np.ndarray:
    """The sheltering factor p_s [-] of cells with building cover ``cover`` [-] (docs/model.md
    §12.6): ``p_open + (p_building − p_open) · cover``.

    Raises
    ------
    ParameterError
        ``p_open`` or ``p_building`` outside (0, 1].
    """
    _check_shelter(p_open, "p_open")
    _check_shelter(p_building, "p_building")
    return p_open + (p_building - p_open) * np.asarray(cover, dtype=np.float64)


def write_shelter_raster(
    grid: BuildingCover,
    path: str | Path,
    *,
    info: ExtractInfo,
    p_open: float = DEFAULT_OPEN_SHELTER,
    p_building: float = DEFAULT_BUILDING_SHELTER,
) -> Path:
    """Write the shelter GeoTIFF: band 1 p_s (what ``harm.fatality.shelter_file`` reads), band 2
    the building cover fraction, with the provenance tags (source, extract date and where it was
    read, licence, attribution) and the model's parameters."""
    import rasterio

    shelter = shelter_from_cover(grid.cover, p_open, p_building)
    path = Path(path)
    height, width = grid.cover.shape
    profile = geotiff_profile(width, height, 2, "float64", grid.crs.to_wkt(), grid.transform)
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(shelter, 1)
        dst.write(grid.cover, 2)
        dst.update_tags(
            **info.tags(),
            model=MODEL_TEXT,
            p_open=f"{p_open:g}",
            p_building=f"{p_building:g}",
            shelter_nodes=f"{p_open!r},{p_building!r}",
            resolution_m=f"{grid.resolution_m:g}",
            buildings=str(grid.buildings),
        )
        dst.set_band_description(1, "sheltering factor p_s [-] (Dalamagkidis et al. 2008)")
        dst.set_band_description(2, "building cover fraction [-]")
    return path

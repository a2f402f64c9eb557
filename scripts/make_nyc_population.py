#!/usr/bin/env python
"""Build riskroute's real NYC sample population rasters from councilcount's tax-lot estimates.

Source: the ``councilcount`` package (MIT, NYC Council Data Team), file
``councilcount/data/bbl-population-estimates_2023.csv``: one row per tax lot (BBL) with its
``latitude``, ``longitude`` (WGS84) and ``bbl_population_estimate`` [people]. The lot estimates
add up to 8,804,190 people, the 2020 census count of New York City. The borough outlines come
from ``councilcount/data/borough-boundaries.geojson`` (EPSG:2263).

Outputs (both float32, tiled 256 × 256, DEFLATE with the floating-point predictor):

``data/nyc_population_100m.tif``
    EPSG:32618 (UTM 18N), 100 m cells, **people per km²** (people in the cell / the cell's true
    area on the WGS84 ellipsoid, i.e. nominal 0.01 km² / the UTM areal scale factor), nodata
    -9999.
``data/nyc_population_3arcsec_4326.tif``
    EPSG:4326, 3″ × 3″ cells (WorldPop-like), **people per cell**, nodata -99999.

Each lot is binned, as a point, into the cell that holds its coordinates (no resampling between
the two rasters), so both hold exactly the CSV's people.

Nodata rule. The data cover New York City only, so a cell outside the city is *unknown*, not
empty. But water and parks at and near the city's shore really hold ~0 people, and a drone flying
along the shore must be able to drop into the harbour. ``borough-boundaries.geojson`` is clipped
to the shoreline (its area is 782 km², the city's land area; with water the city is ~1,220 km²),
so the water is outside the polygons. A cell is **valid** (its people, 0 if no lot) when it
touches the *valid zone*

    closing(NYC land, 1,500 m)  ∪  buffer(NYC land, 300 m)

and **nodata** otherwise (a cell that holds a lot is always valid). The morphological closing
(dilate by 1.5 km, erode by 1.5 km) fills the waters enclosed by the city itself: the East and
Harlem Rivers, Newtown Creek, Flushing Bay, Jamaica Bay, the Narrows and the water between
Brooklyn, Staten Island and Manhattan; the 300 m buffer adds a shoreline strip of harbour and
ocean. New Jersey across the Hudson (≥ ~1 km away), Nassau and Westchester beyond a 300 m strip,
and the open ocean and Long Island Sound farther than 300 m from the city stay nodata.
Limitation: along the land borders with Nassau and Westchester, and across the narrow Arthur
Kill and Kill Van Kull into New Jersey, the 300 m strip (up to 3–4 cells) is *valid with 0
people* although people live there. Routes there need a population raster of the neighbours.

Finding the data (first that works):

1. ``--source DIR``: a folder that holds ``bbl-population-estimates_2023.csv`` and
   ``borough-boundaries.geojson`` (e.g. an unzipped wheel's ``councilcount/data``);
2. an installed ``councilcount`` package (its ``data`` folder; it is not imported);
3. ``pip download --no-deps councilcount==VERSION`` into a temporary folder (the only network
   access) and read the two files from the wheel, which is a zip.

Usage::

    python scripts/make_nyc_population.py [--source DIR] [--out-dir data]

Memory: ~1 GB peak (the 115 MB CSV). Run time: ~20 s on 2 cores.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import geopandas as gpd
import numpy as np
import pandas as pd
import pyproj
import rasterio
import rasterio.features
import shapely
from affine import Affine

COUNCILCOUNT_VERSION = "0.11.4"
LOTS_CSV = "bbl-population-estimates_2023.csv"
BOROUGHS_GEOJSON = "borough-boundaries.geojson"

UTM_CRS = "EPSG:32618"
UTM_CELL_M = 100.0
UTM_NODATA = -9999.0
GEO_CELL_DEG = 3.0 / 3600.0
GEO_NODATA = -99999.0
MARGIN_M = 3000.0  # raster extent beyond the city's land [m]
CLOSING_RADIUS_M = 1500.0  # fills waters enclosed by the city [m]
SHORE_BUFFER_M = 300.0  # shoreline strip of water kept valid [m]

# Places to report in the summary: (name, lon, lat, expected "valid" or "nodata").
CHECK_POINTS = [
    ("Upper West Side, Manhattan", -73.9750, 40.7870, "valid"),
    ("East River (Williamsburg Br.)", -73.9700, 40.7130, "valid"),
    ("Jamaica Bay", -73.8300, 40.6100, "valid"),
    ("Upper Bay, 100 m off Gov. Isl.", -74.0260, 40.6880, "valid"),
    ("Atlantic, 140 m off Coney Isl.", -73.9800, 40.5700, "valid"),
    ("Long Island Sound, 160 m out", -73.7900, 40.8400, "valid"),
    ("Hudson River near Manhattan", -74.0160, 40.7400, "valid"),
    ("Hoboken, NJ", -74.0300, 40.7450, "nodata"),
    ("Jersey City downtown, NJ", -74.0450, 40.7200, "nodata"),
    ("Bayonne, NJ", -74.1100, 40.6700, "nodata"),
    ("Valley Stream, Nassau", -73.7040, 40.6640, "nodata"),
    ("Yonkers, Westchester", -73.8990, 40.9310, "nodata"),
    ("Atlantic, 5 km off Rockaway", -73.8500, 40.5300, "nodata"),
]


def find_source(source: Path | None, version: str) -> tuple[Path, str]:
    """The folder holding the councilcount data files, and how it was found."""
    if source is not None:
        return source, f"--source {source}"
    spec = importlib.util.find_spec("councilcount")
    if spec is not None and spec.origin is not None:
        data = Path(spec.origin).parent / "data"
        if (data / LOTS_CSV).exists():
            return data, f"installed councilcount at {data}"
    download = Path(tempfile.mkdtemp(prefix="councilcount_"))
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "download",
            "--no-deps",
            "--quiet",
            f"councilcount=={version}",
            "-d",
            str(download),
        ],
        check=True,
    )
    wheels = sorted(download.glob("councilcount-*.whl"))
    if not wheels:
        raise SystemExit(f"pip download gave no councilcount wheel in {download}")
    with zipfile.ZipFile(wheels[0]) as wheel:
        for name in (LOTS_CSV, BOROUGHS_GEOJSON):
            (download / name).write_bytes(wheel.read(f"councilcount/data/{name}"))
    return download, f"pip download {wheels[0].name}"


def read_lots(folder: Path) -> pd.DataFrame:
    """Tax lots: longitude, latitude [deg] and people."""
    lots = pd.read_csv(
        folder / LOTS_CSV, usecols=["longitude", "latitude", "bbl_population_estimate"]
    )
    lots = lots.rename(columns={"bbl_population_estimate": "people"})
    if lots.isna().any().any():
        raise SystemExit(
            f"{LOTS_CSV}: missing coordinates or estimates in {lots.isna().any(axis=1).sum()} rows"
        )
    if (lots.people < 0).any():
        raise SystemExit(f"{LOTS_CSV}: negative population estimates")
    return lots


def valid_zone(
    city_land_utm: shapely.Geometry,
    closing_radius_m: float = CLOSING_RADIUS_M,
    shore_buffer_m: float = SHORE_BUFFER_M,
) -> shapely.Geometry:
    """closing(city, closing_radius_m) ∪ buffer(city, shore_buffer_m), in UTM metres."""
    closed = city_land_utm.buffer(closing_radius_m, quad_segs=16).buffer(
        -closing_radius_m, quad_segs=16
    )
    return shapely.union(closed, city_land_utm.buffer(shore_buffer_m, quad_segs=16))


def grid_from_bounds(
    bounds: tuple[float, float, float, float], cell: float, margin: float
) -> tuple[Affine, int, int]:
    """A north-up grid snapped to multiples of ``cell`` covering ``bounds`` plus ``margin``."""
    left = np.floor((bounds[0] - margin) / cell) * cell
    bottom = np.floor((bounds[1] - margin) / cell) * cell
    right = np.ceil((bounds[2] + margin) / cell) * cell
    top = np.ceil((bounds[3] + margin) / cell) * cell
    width, height = round((right - left) / cell), round((top - bottom) / cell)
    return Affine(cell, 0.0, left, 0.0, -cell, top), width, height


def bin_points(
    x: np.ndarray, y: np.ndarray, weight: np.ndarray, transform: Affine, width: int, height: int
) -> np.ndarray:
    """Sum of ``weight`` per cell of a north-up grid (float64, shape (height, width))."""
    cols, rows = ~transform @ (x, y)
    cols, rows = np.floor(cols).astype(np.int64), np.floor(rows).astype(np.int64)
    inside = (cols >= 0) & (cols < width) & (rows >= 0) & (rows < height)
    if not inside.all():
        raise SystemExit(f"{(~inside).sum()} lots fall outside the grid; enlarge MARGIN_M")
    return np.bincount(rows * width + cols, weights=weight, minlength=width * height).reshape(
        height, width
    )


#: what the rasters hold, written as GeoTIFF metadata so that riskroute reads it (units are
#: checked against population.units; source, year and counts are printed in the report)
DECLARED_SOURCE = (
    f"councilcount {COUNCILCOUNT_VERSION} {LOTS_CSV} (MIT, NYC Council Data Team): tax-lot "
    "population estimates of New York City"
)
DECLARED_YEAR = "2020 (Census count; the file is labelled 2023)"
DECLARED_COUNTS = "residents by place of residence (night-time population, no workers or visitors)"


def declare(dst: rasterio.io.DatasetWriter, units: str, unit_type: str) -> None:
    """Write what the raster holds: units (tag and band unit type), source, year, counts."""
    dst.update_tags(
        source=DECLARED_SOURCE,
        made_by="riskroute scripts/make_nyc_population.py",
        units=units,
        year=DECLARED_YEAR,
        counts=DECLARED_COUNTS,
    )
    dst.update_tags(1, units=units)
    dst.set_band_unit(1, unit_type)


def write_raster(
    path: Path,
    values: np.ndarray,
    transform: Affine,
    crs: str,
    nodata: float,
    description: str,
    units: str,
    unit_type: str,
) -> None:
    """Tiled 256, DEFLATE + floating-point predictor, float32 GeoTIFF that declares its units."""
    profile = dict(
        driver="GTiff",
        width=values.shape[1],
        height=values.shape[0],
        count=1,
        dtype="float32",
        crs=crs,
        transform=transform,
        nodata=nodata,
        tiled=True,
        blockxsize=256,
        blockysize=256,
        compress="deflate",
        predictor=3,
        zlevel=9,
    )
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(values.astype(np.float32), 1)
        dst.set_band_description(1, description)
        declare(dst, units, unit_type)


def utm_true_cell_area_m2(transform: Affine, width: int, height: int) -> np.ndarray:
    """True area of each UTM cell on the WGS84 ellipsoid: nominal / areal scale [m²]."""
    cols, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    x, y = transform @ (cols, rows)
    lon, lat = pyproj.Transformer.from_crs(UTM_CRS, "EPSG:4326", always_xy=True).transform(x, y)
    factors = pyproj.Proj(UTM_CRS).get_factors(lon, lat)
    return UTM_CELL_M**2 / np.asarray(factors.areal_scale)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--source", type=Path, default=None, help=f"folder with {LOTS_CSV} and {BOROUGHS_GEOJSON}"
    )
    parser.add_argument(
        "--version",
        default=COUNCILCOUNT_VERSION,
        help="councilcount version to pip download when not installed",
    )
    parser.add_argument(
        "--closing-m",
        type=float,
        default=CLOSING_RADIUS_M,
        help="closing radius that fills waters enclosed by the city [m]",
    )
    parser.add_argument(
        "--shore-m",
        type=float,
        default=SHORE_BUFFER_M,
        help="width of the valid (0 people) strip beyond the shoreline [m]",
    )
    parser.add_argument(
        "--out-dir", type=Path, default=Path(__file__).resolve().parents[1] / "data"
    )
    args = parser.parse_args(argv)

    folder, how = find_source(args.source, args.version)
    lots = read_lots(folder)
    csv_total = float(lots.people.sum())
    boroughs = gpd.read_file(folder / BOROUGHS_GEOJSON)
    land_utm = shapely.union_all(boroughs.to_crs(UTM_CRS).geometry.values)
    zone_utm = valid_zone(land_utm, args.closing_m, args.shore_m)

    # --- UTM 18N, 100 m, people per km² ------------------------------------------------
    to_utm = pyproj.Transformer.from_crs("EPSG:4326", UTM_CRS, always_xy=True)
    x, y = to_utm.transform(lots.longitude.to_numpy(), lots.latitude.to_numpy())
    utm_transform, utm_w, utm_h = grid_from_bounds(land_utm.bounds, UTM_CELL_M, MARGIN_M)
    people_utm = bin_points(x, y, lots.people.to_numpy(), utm_transform, utm_w, utm_h)
    valid_utm = rasterio.features.rasterize(
        [zone_utm],
        out_shape=(utm_h, utm_w),
        transform=utm_transform,
        all_touched=True,
        dtype="uint8",
    ).astype(bool) | (people_utm > 0)
    area_utm_m2 = utm_true_cell_area_m2(utm_transform, utm_w, utm_h)
    density_km2 = np.where(valid_utm, people_utm / (area_utm_m2 * 1e-6), UTM_NODATA)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    utm_path = args.out_dir / "nyc_population_100m.tif"
    write_raster(
        utm_path,
        density_km2,
        utm_transform,
        UTM_CRS,
        UTM_NODATA,
        "population density [people/km2], 2023 tax-lot estimates",
        "people_per_km2",
        "people/km2",
    )

    # --- EPSG:4326, 3 arc-seconds, people per cell -------------------------------------
    zone_lonlat = gpd.GeoSeries([zone_utm], crs=UTM_CRS).to_crs("EPSG:4326").iloc[0]
    margin_deg = MARGIN_M / 111_000.0
    geo_transform, geo_w, geo_h = grid_from_bounds(
        gpd.GeoSeries([land_utm], crs=UTM_CRS).to_crs("EPSG:4326").total_bounds,
        GEO_CELL_DEG,
        margin_deg,
    )
    people_geo = bin_points(
        lots.longitude.to_numpy(),
        lots.latitude.to_numpy(),
        lots.people.to_numpy(),
        geo_transform,
        geo_w,
        geo_h,
    )
    valid_geo = rasterio.features.rasterize(
        [zone_lonlat],
        out_shape=(geo_h, geo_w),
        transform=geo_transform,
        all_touched=True,
        dtype="uint8",
    ).astype(bool) | (people_geo > 0)
    geo_path = args.out_dir / "nyc_population_3arcsec_4326.tif"
    write_raster(
        geo_path,
        np.where(valid_geo, people_geo, GEO_NODATA),
        geo_transform,
        "EPSG:4326",
        GEO_NODATA,
        "people per cell, 2023 tax-lot estimates",
        "people_per_cell",
        "people/cell",
    )

    # --- summary, read back through riskroute ------------------------------------------
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from rasterio.windows import Window

    from riskroute.population import PopulationRaster

    print(f"source: {how}")
    print(f"lots: {len(lots):,}   people in the CSV: {csv_total:,.1f}")
    print(
        f"city land {land_utm.area / 1e6:,.1f} km², valid zone {zone_utm.area / 1e6:,.1f} km² "
        f"(closing {args.closing_m:g} m, shore strip {args.shore_m:g} m)"
    )
    rasters = [
        PopulationRaster.open(utm_path, units="people_per_km2"),
        PopulationRaster.open(geo_path, units="people_per_cell"),
    ]
    for raster in rasters:
        with raster:
            window = Window(0, 0, raster.width, raster.height)
            density = raster.read_density(window)
            people = np.nansum(density * raster.cell_area_window(window))
            valid = np.isfinite(density)
            print(
                f"{raster.path.name}: {raster.width} x {raster.height} cells, "
                f"{raster.provenance()['crs']}, {raster.units}, "
                f"cell {raster.resolution_m[0]:.1f} x {raster.resolution_m[1]:.1f} m, "
                f"{valid.mean():.1%} valid, max {np.nanmax(density) * 1e6:,.0f} /km², "
                f"total {people:,.1f} people ({people / csv_total - 1:+.2e} vs CSV), "
                f"{raster.path.stat().st_size / 1e6:.2f} MB"
            )
            lon = np.array([p[1] for p in CHECK_POINTS])
            lat = np.array([p[2] for p in CHECK_POINTS])
            at = raster.density_at(lon, lat)
            for (name, _, _, expected), value in zip(CHECK_POINTS, at, strict=True):
                got = "valid" if np.isfinite(value) else "nodata"
                flag = "" if got == expected else "   <-- UNEXPECTED"
                print(f"    {name:32s} {got:6s} {value * 1e6:10,.0f} /km²{flag}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

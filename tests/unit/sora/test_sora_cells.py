"""riskroute.sora.cells.cells_touching tests only the cells near the polygon's boundary: the
same window, frame areas and fractions, bit for bit, as building and intersecting every cell
(tests/oracles/sora_cells_reference.py), on projected and geographic rasters, for buffers of
random routes, polygons with holes, multipolygons, polygons inside one cell, polygons larger
than the raster and boundaries through cell corners."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from oracles.sora_cells_reference import cells_touching_every_cell

from riskroute.population import PopulationRaster
from riskroute.sora.cells import MetricFrame, cells_touching, quad_areas

from helpers import NYC_LAT, NYC_LON, write_lonlat_raster, write_utm_raster


def _assert_same(population, polygon, frame, pad=1):
    got = cells_touching(population, polygon, frame, pad=pad)
    want = cells_touching_every_cell(population, polygon, frame, pad=pad)
    assert (got.row_off, got.col_off) == (want["row_off"], want["col_off"])
    assert got.fraction.shape == want["fraction"].shape
    np.testing.assert_array_equal(got.frame_area_m2, want["frame_area_m2"])
    np.testing.assert_array_equal(got.fraction, want["fraction"])
    return got


@pytest.fixture(scope="module")
def utm_raster(tmp_path_factory):
    path = tmp_path_factory.mktemp("cells") / "utm.tif"
    grid = write_utm_raster(path, np.ones((120, 100)), cell_m=30.0)
    with PopulationRaster.open(path, units="people_per_cell") as raster:
        frame = MetricFrame.utm_of(np.array([NYC_LON]), np.array([NYC_LAT]))
        yield raster, frame, grid


@pytest.fixture(scope="module")
def lonlat_raster(tmp_path_factory):
    path = tmp_path_factory.mktemp("cells") / "lonlat.tif"
    write_lonlat_raster(
        path, np.ones((90, 110)), west=NYC_LON - 0.03, north=NYC_LAT + 0.02, dlon=5e-4, dlat=4e-4
    )
    with PopulationRaster.open(path, units="people_per_cell") as raster:
        frame = MetricFrame.utm_of(np.array([NYC_LON]), np.array([NYC_LAT]))
        yield raster, frame


def _centre(frame):
    x, y = frame.to_metric.transform(NYC_LON, NYC_LAT)
    return float(x), float(y)


def _random_polygons(frame, rng, n):
    x0, y0 = _centre(frame)
    for _ in range(n):
        k = int(rng.integers(2, 8))
        xy = np.column_stack([x0 + rng.uniform(-1200, 1200, k), y0 + rng.uniform(-1200, 1200, k)])
        line = shapely.LineString(xy)
        yield line.buffer(float(rng.uniform(5.0, 400.0)), quad_segs=int(rng.integers(1, 9)))


@pytest.mark.parametrize("which", ["utm", "lonlat"])
def test_buffers_of_random_routes_match_every_cell(which, utm_raster, lonlat_raster):
    raster, frame = (utm_raster[0], utm_raster[1]) if which == "utm" else lonlat_raster
    rng = np.random.default_rng(20261215)
    for polygon in _random_polygons(frame, rng, 25):
        _assert_same(raster, polygon, frame, pad=int(rng.integers(1, 4)))


@pytest.mark.parametrize("which", ["utm", "lonlat"])
def test_holes_multipolygons_tiny_and_oversized_polygons(which, utm_raster, lonlat_raster):
    raster, frame = (utm_raster[0], utm_raster[1]) if which == "utm" else lonlat_raster
    x0, y0 = _centre(frame)
    ring = shapely.Point(x0, y0).buffer(900.0).difference(shapely.Point(x0 + 50, y0).buffer(300.0))
    assert len(ring.interiors) == 1
    two = shapely.MultiPolygon(
        [shapely.box(x0 - 800, y0 - 700, x0 - 200, y0 + 100), shapely.box(x0, y0, x0 + 700, y0 + 9)]
    )
    tiny = shapely.box(x0 + 3.0, y0 + 3.0, x0 + 7.0, y0 + 6.0)  # inside one cell, no corner
    huge = shapely.Point(x0, y0).buffer(5000.0)  # beyond the raster: clipped window
    sliver = shapely.Polygon([(x0 - 900, y0), (x0 + 900, y0 + 0.5), (x0 + 900, y0 + 1.0)])
    for polygon in (ring, two, tiny, huge, sliver):
        got = _assert_same(raster, polygon, frame)
        assert got.fraction.max() > 0.0
    assert _assert_same(raster, tiny, frame).fraction.sum() < 1.0


def test_boundary_along_cell_edges_and_through_corners(utm_raster):
    raster, frame, grid = utm_raster
    # corners of the raster's own cells, in its UTM zone (the frame's: the same zone here)
    assert frame.crs.to_epsg() == grid.epsg
    x, y = grid.transform @ (30, 40)
    x1, y1 = grid.transform @ (60, 80)
    on_edges = shapely.box(min(x, x1), min(y, y1), max(x, x1), max(y, y1))
    diamond = shapely.Polygon([(x, y), (x + 300, y - 300), (x + 600, y), (x + 300, y + 300)])
    got = _assert_same(raster, on_edges, frame)
    # whole cells, none cut (to the rounding of the corners' round trip through lon/lat)
    np.testing.assert_allclose(got.fraction, np.round(got.fraction), atol=1e-6)
    assert got.fraction.sum() == pytest.approx(30 * 40)
    _assert_same(raster, diamond, frame)


def test_quad_areas_are_geos_areas():
    rng = np.random.default_rng(7)
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    for scale, offset in [(1.0, 0.0), (30.0, 4.5e6), (100.0, 5e5), (1e-3, 1e6)]:
        base = rng.uniform(-1.0, 1.0, (20000, 1, 2)) * 1e5 + offset
        ring = base + square * scale + rng.normal(0.0, 0.05 * scale, (20000, 4, 2))
        np.testing.assert_array_equal(quad_areas(ring), shapely.area(shapely.polygons(ring)))
        reverse = ring[:, ::-1]  # clockwise: the same area
        np.testing.assert_array_equal(quad_areas(reverse), shapely.area(shapely.polygons(reverse)))

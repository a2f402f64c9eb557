"""The terrain solve's shortcut (docs/model.md §12.1): the march over the height nodes passes the
nodes where a bound on the terrain's slope keeps the fall above the ground, and gives the same
bits as the march over every node; the bound holds on the bilinear terrain."""

from __future__ import annotations

import numpy as np
import pytest

from riskroute.aircraft import get_preset
from riskroute.distributions import Normal
from riskroute.engine import DescentSetup
from riskroute.engine import ground as ground_module
from riskroute.engine._terrain_lookup import _terrain
from riskroute.engine.draws import draw_common_numbers
from riskroute.engine.ground import GroundStep, _local_slopes
from riskroute.engine.tables import plan_nodes
from riskroute.ground import TerrainRaster
from riskroute.harm import DalamagkidisFatality, HarmModel, JarusCriticalArea
from riskroute.route import Waypoints, sample_route
from riskroute.wind import ConstantWind, azimuth_unit_vector

from helpers import write_utm_raster

SETUP = DescentSetup(get_preset("talon"), 1.73, Normal(0.0, 2.0))
HARM = HarmModel(JarusCriticalArea(g=9.82), DalamagkidisFatality(1.0e5, 34.0, 0.5))


def rough_terrain(tmp_path, cells=160, cell_m=10.0, nodata_block=False):
    """Hills (sines) plus 0–25 m of cell noise: steep, irregular slopes everywhere."""
    rng = np.random.default_rng(5)
    x = np.arange(cells)[None, :] * cell_m
    y = np.arange(cells)[:, None] * cell_m
    dem = 300.0 + 40.0 * np.sin(x / 170.0) * np.cos(y / 130.0) + rng.uniform(0, 25, (cells, cells))
    if nodata_block:
        dem[64:70, 102:108] = np.nan  # 20 m beside the second leg
    return write_utm_raster(
        tmp_path / "dem.tif", dem, cell_m=cell_m, dtype="float64", nodata=float("nan")
    )


def ground_rows(tmp_path, dem_grid, draws, slopes=None):
    lon, lat = dem_grid.lonlat(
        dem_grid.x0 + np.array([-400.0, 0.0, 400.0]), dem_grid.y0 + np.array([-300.0, 200.0, 0.0])
    )
    waypoints = Waypoints(lon, lat, np.array([40.0, 90.0, 60.0]), np.full(3, 18.0))
    samples = sample_route(waypoints, 25.0, default_altitude_m=np.nan, default_speed_mps=np.nan)
    plan = plan_nodes(samples.speed_mps, samples.altitude_m, samples.dt_s)
    with TerrainRaster.open(dem_grid.path) as dem:
        step = GroundStep.prepare(
            samples=samples,
            terrain_elevation=None,
            terrain=dem,
            shelter=None,
            setup=SETUP,
            harm=HARM,
            draws=draws,
            plan=plan,
            wind_factor=np.ones(samples.n),
        )
        east, north = azimuth_unit_vector(samples.course_deg)
        return step.rows(0, samples.n, east, north, np.ones(samples.n), draws)


@pytest.mark.parametrize("nodata_block", [False, True])
def test_the_march_with_the_slope_bound_gives_the_bits_of_the_march_over_every_node(
    tmp_path, monkeypatch, nodata_block
):
    dem_grid = rough_terrain(tmp_path, nodata_block=nodata_block)
    draws = draw_common_numbers(600, 3, SETUP.inputs, ConstantWind(6.0, 250.0))
    bounds = []

    def recording(*args):
        out = _local_slopes(*args)
        bounds.append(out)
        return out

    monkeypatch.setattr(ground_module, "_local_slopes", recording)
    fast = ground_rows(tmp_path, dem_grid, draws)
    assert np.isfinite(np.concatenate(bounds)).mean() > 0.5  # the shortcut is taken
    monkeypatch.setattr(
        ground_module, "_local_slopes", lambda values, col, *a: np.full(col.size, np.inf)
    )
    every_node = ground_rows(tmp_path, dem_grid, draws)
    for a, b in zip(fast, every_node, strict=True):
        np.testing.assert_array_equal(a, b)
    if nodata_block:
        assert every_node[4].any()  # some falls meet the nodata and are counted the same way


def test_the_slope_bound_holds_on_the_bilinear_terrain(tmp_path):
    rng = np.random.default_rng(8)
    values = 300.0 + rng.uniform(0, 40, (40, 50))
    col, row = np.array([25.3, 1.5]), np.array([19.7, 20.0])
    jac = np.array([[[0.1, 0.02], [-0.03, -0.1]]] * 2)  # pixel per metre: ~10 m cells, rotated
    radius = np.array([60.0, 60.0])
    bound = _local_slopes(values, col, row, jac, radius)
    assert np.isinf(bound[1])  # the second sample's box leaves the window
    flat = np.ascontiguousarray(values.reshape(-1))
    for _ in range(2000):
        p, q = rng.uniform(-radius[0] / np.sqrt(2), radius[0] / np.sqrt(2), (2, 2))
        pixel_p = np.array([col[0], row[0]]) + jac[0] @ p
        pixel_q = np.array([col[0], row[0]]) + jac[0] @ q
        tp = _terrain(flat, 50, 40, *pixel_p)
        tq = _terrain(flat, 50, 40, *pixel_q)
        assert abs(tp - tq) <= bound[0] * np.hypot(*(p - q)) + 1e-9
    with_nodata = values.copy()
    with_nodata[20, 26] = np.nan
    assert np.isinf(_local_slopes(with_nodata, col, row, jac, radius)[0])

"""The week sweep makes each chunk's ground rows once for all the rasters of a run of samples
(engine.chunks._run_passes), with the results of one pass per raster, bit for bit."""

from __future__ import annotations

import numpy as np

from helpers import REPO

CONFIG = REPO / "configs" / "jacksboro_terrain.yaml"
#: Jacksboro on flat ground, its shelter raster and its population by time (three rasters)
FLAT = ("terrain=null", "route.altitude_reference=agl", "simulation.draws=500")


def _run(monkeypatch, cache_bytes: int):
    import riskroute.engine.ground as ground
    from riskroute.config import load_config
    from riskroute.pipeline import run_config

    calls = []
    rows = ground.GroundStep._rows

    def counted(self, lo, hi, *args):
        calls.append((lo, hi))
        return rows(self, lo, hi, *args)

    monkeypatch.setattr(ground, "ROW_CACHE_BYTES", cache_bytes)
    monkeypatch.setattr(ground.GroundStep, "_rows", counted)
    result = run_config(load_config(CONFIG, FLAT), report_models=False).result
    return result, calls


def test_without_a_row_cache_each_chunk_is_made_once_per_run_not_per_raster(monkeypatch):
    result, calls = _run(monkeypatch, 0)
    sweep = result.extras["by_departure_hour"]
    assert len(sweep) == 168
    # one chunk (845 samples × 500 draws), one run of samples: the sweep's three rasters share
    # its rows, the chosen hour's pass makes them again (nothing is cached): 2, not 3 + 1
    assert calls == [(0, 845), (0, 845)]
    cached, cached_calls = _run(monkeypatch, 512 * 2**20)
    assert cached_calls == [(0, 845)]
    assert np.array_equal(result.fatalities_per_event, cached.fatalities_per_event)
    assert np.array_equal(result.draw_totals, cached.draw_totals)
    assert [r["fatalities_per_flight_hour"] for r in sweep] == [
        r["fatalities_per_flight_hour"] for r in cached.extras["by_departure_hour"]
    ]


def test_passes_equal_one_pass_per_raster(monkeypatch):
    """Each of the sweep's passes equals _run_chunks on its raster alone, bit for bit."""
    import riskroute.engine.sweep as sweep
    from riskroute.engine.chunks import _run_chunks

    seen = []
    passes = sweep._run_passes

    def check(*args, **kwargs):
        out = passes(*args, **kwargs)
        (problem, draws, plan, tables, frames, footprint, threads, watch, _, ground, ranges) = args
        [(a, b, rasters)] = ranges
        for raster, sums in zip(rasters, out, strict=True):
            alone = _run_chunks(
                problem, draws, plan, tables, frames, footprint, threads, watch, None, ground,
                [(a, b, raster)], impact_density=False,
            )  # fmt: skip
            for name in ("f_mean", "outside", "nodata", "draw_totals"):
                assert np.array_equal(getattr(sums, name), getattr(alone, name)), name
        seen.append(len(rasters))
        return out

    monkeypatch.setattr(sweep, "_run_passes", check)
    _run(monkeypatch, 512 * 2**20)
    assert seen == [3]  # Jacksboro's one run of samples over its three population rasters

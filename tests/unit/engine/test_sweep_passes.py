"""The week sweep makes each chunk's ground rows once for all the rasters of a run of samples
(engine.chunks._run_passes), with the results of one pass per raster, bit for bit; a flight that
no departure hour cuts takes the chosen hour's pass from the sweep instead of running it again."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import REPO

CONFIG = REPO / "configs" / "jacksboro_terrain.yaml"
#: Jacksboro on flat ground, its shelter raster and its population by time (three rasters)
FLAT = ("terrain=null", "route.altitude_reference=agl", "simulation.draws=500")


def _run(monkeypatch, overrides=FLAT):
    import riskroute.engine.ground as ground
    from riskroute.config import load_config
    from riskroute.pipeline import run_config

    calls = []
    rows = ground.GroundStep._rows

    def counted(self, lo, hi, *args):
        calls.append((lo, hi))
        return rows(self, lo, hi, *args)

    monkeypatch.setattr(ground.GroundStep, "_rows", counted)
    result = run_config(load_config(CONFIG, overrides), report_models=False).result
    return result, calls


def test_each_chunk_is_made_once_not_once_per_pass(monkeypatch):
    result, calls = _run(monkeypatch)
    sweep = result.extras["by_departure_hour"]
    assert len(sweep) == 168
    # one chunk (845 samples × 500 draws), one run of samples: the sweep's three rasters share
    # its rows, and the chosen hour's pass is the sweep's on its raster: 1, not 3 + 1
    assert calls == [(0, 845)]


@pytest.mark.parametrize("overrides", [FLAT, ("simulation.draws=500",)], ids=["flat", "terrain"])
def test_chunks_writing_into_the_same_rows_give_the_bits_of_fresh_rows(monkeypatch, overrides):
    """The ground step's chunks share its row arrays; a run whose chunks each get fresh arrays
    (the kept buffers dropped before every chunk) gives the same numbers, bit for bit."""
    import riskroute.engine.ground as ground

    monkeypatch.setattr(ground, "GROUND_CHUNK_ELEMENTS", 100 * 500)  # 9 chunks of 100 samples
    shared, calls = _run(monkeypatch, overrides)
    assert len(calls) == 9
    outputs = ground.GroundStep._outputs

    def fresh(self, n, n_draws):
        self._buffers = ()
        return outputs(self, n, n_draws)

    monkeypatch.setattr(ground.GroundStep, "_outputs", fresh)
    alone, _ = _run(monkeypatch, overrides)
    assert np.array_equal(shared.fatalities_per_event, alone.fatalities_per_event)
    assert np.array_equal(shared.draw_totals, alone.draw_totals)
    assert shared.extras["mean_harm_area_m2"] == alone.extras["mean_harm_area_m2"]
    assert [r["fatalities_per_flight_hour"] for r in shared.extras["by_departure_hour"]] == [
        r["fatalities_per_flight_hour"] for r in alone.extras["by_departure_hour"]
    ]


def test_passes_equal_one_pass_per_raster(monkeypatch):
    """Each of the sweep's passes equals _run_chunks on its raster alone, bit for bit."""
    import riskroute.engine.sweep as sweep
    from riskroute.engine.chunks import _run_chunks

    seen = []
    passes = sweep._run_passes

    def check(loop, progress, ground, ranges, **kwargs):
        out = passes(loop, progress, ground, ranges, **kwargs)
        [(a, b, rasters)] = ranges
        for raster, sums in zip(rasters, out, strict=True):
            alone = _run_chunks(loop, None, ground, [(a, b, raster)], impact_density=False)
            for name in ("f_mean", "outside", "nodata", "draw_totals"):
                assert np.array_equal(getattr(sums, name), getattr(alone, name)), name
        seen.append(len(rasters))
        return out

    monkeypatch.setattr(sweep, "_run_passes", check)
    _run(monkeypatch)
    assert seen == [3]  # Jacksboro's one run of samples over its three population rasters


def test_the_chosen_hours_pass_is_the_sweeps_and_equals_running_it_again(monkeypatch):
    """The result taken from the sweep equals a final pass run on the chosen hour's raster."""
    import riskroute.engine.route_risk as route_risk
    import riskroute.engine.sweep as sweep

    taken, _ = _run(monkeypatch)
    hours = sweep._sweep_hours

    def without_whole_route(*args, **kwargs):
        found = hours(*args, **kwargs)
        return sweep._Sweep(found.rows, found.worst_hour)  # nothing to take: the pass runs

    monkeypatch.setattr(route_risk, "_sweep_hours", without_whole_route)
    again, calls = _run(monkeypatch)
    assert calls == [(0, 845), (0, 845)]  # the sweep's, then the chosen hour's pass
    assert np.array_equal(taken.fatalities_per_event, again.fatalities_per_event)
    assert np.array_equal(taken.draw_totals, again.draw_totals)
    assert taken.lost_impact_fraction == again.lost_impact_fraction
    assert np.array_equal(taken.impact_density.probability, again.impact_density.probability)
    assert taken.extras["mean_harm_area_m2"] == again.extras["mean_harm_area_m2"]

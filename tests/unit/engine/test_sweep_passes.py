"""The week sweep makes each chunk's ground rows once for all the rasters of a run of samples
(engine.chunks._run_passes), with the results of one pass per raster, bit for bit; the chosen
hour's result is joined from the sweep's passes instead of a pass run again; the ground step's
chunks share one set of row arrays."""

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
    rows = ground.GroundStep.rows

    def counted(self, lo, hi, *args):
        calls.append((lo, hi))
        return rows(self, lo, hi, *args)

    monkeypatch.setattr(ground.GroundStep, "rows", counted)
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


@pytest.mark.parametrize("speed", [15, 5], ids=["one run", "two runs"])
def test_the_chosen_hour_is_joined_from_the_sweeps_passes_and_equals_a_pass_run_again(
    monkeypatch, speed
):
    """The chosen hour's result is the sweep's passes on its rasters (joined in route order when
    the hours cut the route into runs of samples: at 5 m/s the flight takes 70 min), with no
    pass run again, and it equals one pass over those runs on those rasters, bit for bit."""
    import riskroute.engine.route_risk as route_risk
    from riskroute.engine.chunks import _run_chunks

    seen = {}
    hours = route_risk._sweep_hours

    def kept(loop, ground, times, sample_time, **kwargs):
        sweep = hours(loop, ground, times, sample_time, **kwargs)
        index = times.raster_index(float(sweep.worst_hour), sample_time)
        ranges = [(a, b, times.rasters[index[a]]) for a, b in sweep.runs]
        seen.update(sweep=sweep, alone=_run_chunks(loop, None, ground, ranges))
        return sweep

    monkeypatch.setattr(route_risk, "_sweep_hours", kept)
    result, calls = _run(monkeypatch, (*FLAT, f"route.speed_mps={speed}"))
    sweep, alone = seen["sweep"], seen["alone"]
    assert len(sweep.runs) == (1 if speed == 15 else 2)
    # one chunk per run at 500 draws: the sweep's, then the pass run here, and no final pass
    assert calls == [*sweep.runs, *sweep.runs]
    assert np.array_equal(result.fatalities_per_event, alone.f_mean)
    assert np.array_equal(result.draw_totals, alone.draw_totals)
    assert result.lost_impact_fraction == float(
        (alone.outside.sum() + alone.nodata.sum()) / (500 * alone.f_mean.size)
    )
    assert np.array_equal(result.impact_density.probability, alone.impact_density.probability)
    assert result.extras["mean_harm_area_m2"] == alone.ground.harm_sum / alone.ground.harm_count

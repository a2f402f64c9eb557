"""The by-time sweep: the main pass over each run of hours that shares one population raster."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from riskroute.engine.chunks import (
    _check_lost_impacts,
    _ChunkSums,
    _RouteLoop,
    _run_passes,
)
from riskroute.engine.ground import GroundStep
from riskroute.population.times import (
    PopulationTimes,
    hour_sweep_rows,
)


@dataclass(frozen=True)
class _Sweep:
    """The risk of a departure at each hour of the week (``rows``) and the worst hour."""

    rows: list[dict]
    worst_hour: int
    #: with one run of samples (no raster changes along the route for any hour): the whole
    #: route's pass on each raster, by raster index, which is the chosen hour's pass too
    whole_route: dict[int, _ChunkSums] = field(default_factory=dict)


def _sweep_hours(
    loop: _RouteLoop,
    ground: GroundStep | None,
    times: PopulationTimes,
    sample_time: np.ndarray,
    progress: Callable[[int, int], None] | None = None,
) -> _Sweep:
    """Per-draw totals for a departure at every hour of the week, with common random numbers.

    The samples are cut where the raster in use changes for some departure hour; each run of
    samples is computed once per raster that some hour gives it (same draws, same impact
    points: only the density differs), and each hour's per-draw totals are the sum over the
    runs of its rasters' totals (docs/model.md §12.5).

    With one run of samples (a flight no departure hour cuts: every flight under an hour) each
    raster's pass covers the whole route and is kept, with the problem's impact density and
    ``progress`` called over it, so that the chosen hour's pass is one of them
    (:attr:`_Sweep.whole_route`) and is not run again.
    """
    problem, draws = loop.problem, loop.draws
    hours = np.arange(168)
    index = np.stack([times.raster_index(float(h), sample_time) for h in hours])  # (168, n)
    n = index.shape[1]
    change = np.zeros(n, dtype=bool)
    change[0] = True
    change[1:] = (index[:, 1:] != index[:, :-1]).any(axis=0)
    starts = np.flatnonzero(change)
    stops = np.append(starts[1:], n)
    totals: dict[tuple[int, int], np.ndarray] = {}
    whole = starts.size == 1
    whole_route: dict[int, _ChunkSums] = {}
    for a, b in zip(starts.tolist(), stops.tolist(), strict=True):
        used = np.unique(index[:, a]).tolist()
        # one pass per raster, the run's impacts made once for all of them (_run_passes)
        passes = _run_passes(
            loop,
            progress if whole else None,
            ground,
            [(a, b, [times.rasters[r] for r in used])],
            impact_density=whole and bool(problem.impact_density),
        )
        for r, sums in zip(used, passes, strict=True):
            _check_lost_impacts(problem, sums.outside, sums.nodata, draws.n, loop.footprint.radius)
            totals[(a, r)] = sums.draw_totals
            if whole:
                whole_route[r] = sums
    per_hour = np.zeros((168, draws.n))
    for h in hours:
        for a in starts.tolist():
            per_hour[h] += totals[(a, int(index[h, a]))]
    rows = hour_sweep_rows(per_hour, float(np.sum(problem.samples.dt_s)), index[:, 0], times)
    worst = int(np.argmax([row["fatalities_per_flight_hour"] for row in rows]))
    return _Sweep(rows, worst, whole_route)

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
    """The risk of a departure at each hour of the week (``rows``) and the worst hour, with every
    pass the sweep ran: ``passes[(a, r)]`` the run of samples starting at ``a`` on raster ``r``,
    ``runs`` the runs ``(a, b)`` in route order."""

    rows: list[dict]
    worst_hour: int
    runs: list[tuple[int, int]] = field(default_factory=list)
    passes: dict[tuple[int, int], _ChunkSums] = field(default_factory=dict)

    def hour_pass(self, index: np.ndarray) -> _ChunkSums:
        """The whole route's sums for the hour whose raster of each sample is ``index``: each
        run's pass on its raster, joined in route order (:meth:`_ChunkSums.join`)."""
        return _ChunkSums.join([self.passes[(a, int(index[a]))] for a, _ in self.runs], self.runs)


def _sweep_hours(
    loop: _RouteLoop,
    ground: GroundStep | None,
    times: PopulationTimes,
    sample_time: np.ndarray,
    progress: Callable[[int, int], None] | None = None,
    compiled: bool | None = None,
) -> _Sweep:
    """Per-draw totals for a departure at every hour of the week, with common random numbers.

    The samples are cut where the raster in use changes for some departure hour; each run of
    samples is computed once per raster that some hour gives it (same draws, same impact
    points: only the density differs), and each hour's per-draw totals are the sum over the
    runs of its rasters' totals (docs/model.md §12.5).

    Every pass is kept, with the problem's impact density, and ``progress`` is called over the
    route, so that the chosen hour's result is joined from the sweep's passes
    (:meth:`_Sweep.hour_pass`) instead of a pass run again.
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
    runs = list(zip(starts.tolist(), stops.tolist(), strict=True))
    passes: dict[tuple[int, int], _ChunkSums] = {}
    for a, b in runs:
        used = np.unique(index[:, a]).tolist()
        # one pass per raster, the run's impacts made once for all of them (_run_passes)
        found = _run_passes(
            loop,
            None if progress is None else _offset_progress(progress, a),
            ground,
            [(a, b, [times.rasters[r] for r in used])],
            impact_density=bool(problem.impact_density),
            compiled=compiled,
        )
        for r, sums in zip(used, found, strict=True):
            _check_lost_impacts(problem, sums.outside, sums.nodata, draws.n, loop.footprint.radius)
            passes[(a, r)] = sums
    per_hour = np.zeros((168, draws.n))
    for h in hours:
        for a in starts.tolist():
            per_hour[h] += passes[(a, int(index[h, a]))].draw_totals
    rows = hour_sweep_rows(per_hour, float(np.sum(problem.samples.dt_s)), index[:, 0], times)
    worst = int(np.argmax([row["fatalities_per_flight_hour"] for row in rows]))
    return _Sweep(rows, worst, runs, passes)


def _offset_progress(
    progress: Callable[[int, int], None], offset: int
) -> Callable[[int, int], None]:
    """``progress`` for a pass over the samples from ``offset`` on (the pass counts from 0)."""

    def report(done: int, total: int) -> None:
        progress(min(offset + done, total), total)

    return report

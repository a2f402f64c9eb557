"""One pass of the route loop: tables, sample frames, footprint, chunks in population windows.

The compiled loop (or its numpy twin) runs over chunks of samples, each in the raster window
under its footprint; the chunk sums are combined into a :class:`RiskResult`.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from rasterio.windows import Window

from riskroute.engine._numpy_kernel import route_chunk_numpy
from riskroute.engine.draws import Draws
from riskroute.engine.ground import GroundStep
from riskroute.engine.impact_density import ImpactDensity, _ImpactTiles
from riskroute.engine.problem import MAX_LOST_FRACTION, RiskProblem, RiskResult
from riskroute.engine.tables import (
    CompactTables,
    NodePlan,
    build_compact_tables,
    check_tables,
)
from riskroute.errors import InputError
from riskroute.formatting import format_lonlat
from riskroute.population import PopulationRaster, PopulationValueError, check_route_on_raster
from riskroute.population.times import (
    PopulationTimes,
)
from riskroute.wind import azimuth_unit_vector

#: largest raster window read at once [cells]
MAX_WINDOW_CELLS = 4_000_000

#: route samples handed to the compiled loop at once
CHUNK_SAMPLES = 4096

#: largest problem (route samples × draws) run by the numpy twin of the compiled loop: below,
#: importing and starting numba (≈ 0.4 s once per process) costs more than its loop saves
#: (docs/benchmarks.md, "Start-up"); the two agree to rounding
NUMPY_KERNEL_MAX_ELEMENTS = 8_000_000


def _density_under(problem: RiskProblem, times: PopulationTimes, index: np.ndarray) -> np.ndarray:
    """Density under each sample from the raster it uses (every raster checked on the route)."""
    samples = problem.samples
    out = np.empty(samples.lon.size)
    for r, raster in enumerate(times.rasters):
        under = check_route_on_raster(raster, samples.lon, samples.lat, samples.distance_m)
        out[index == r] = under[index == r]
    return out


class _Stopwatch:
    """Wall time per stage [s], accumulated (``RiskResult.extras["timings_s"]``)."""

    def __init__(self) -> None:
        self.timings: dict[str, float] = {}
        self._clock = time.perf_counter()

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.timings[stage] = self.timings.get(stage, 0.0) + now - self._clock
        self._clock = now


@dataclass(frozen=True)
class _SampleFrames:
    """Per-sample inputs of the compiled loop: course, wind factor, weight, pixel frame."""

    course_east: np.ndarray
    course_north: np.ndarray
    wind_factor: np.ndarray
    sample_weight: np.ndarray  # λ Δt / 3600 [events per flight]
    density_under: np.ndarray  # [people/m²]
    origin_px: np.ndarray  # (n, 2)
    jacobian: np.ndarray  # (n, 2, 2) [pixel/m]


@dataclass(frozen=True)
class _Footprint:
    """Impact reach of each sample [m] and its pixel bounding box."""

    radius: np.ndarray
    box_min: np.ndarray
    box_max: np.ndarray


@dataclass
class _ChunkSums:
    """What the compiled loop returns, gathered over all chunks."""

    f_mean: np.ndarray
    outside: np.ndarray
    nodata: np.ndarray
    draw_totals: np.ndarray
    #: the impact density's tiles as accumulated (None without it; passes over runs of samples
    #: join them)
    tiles: _ImpactTiles | None = None
    ground: _GroundSums | None = None

    @property
    def impact_density(self) -> ImpactDensity | None:
        """The impact-probability grid of these sums (None without one)."""
        return self.tiles.result() if self.tiles is not None else None

    @classmethod
    def join(cls, parts: list[_ChunkSums], runs: list[tuple[int, int]]) -> _ChunkSums:
        """One pass's sums from the passes of consecutive runs of samples, each of which filled
        only its own samples (part k the samples ``runs[k]``): the bits of one pass over those
        runs as its ranges, because every sum starts from zero and adds its chunks in route
        order (the per-draw totals, the impact tiles' cells, the mean harm's sum:
        ``(c1 + c2) + c3`` either way)."""
        if len(parts) == 1:
            return parts[0]
        first = parts[0]
        f_mean = first.f_mean.copy()
        outside = first.outside.copy()
        nodata = first.nodata.copy()
        draw_totals = np.zeros_like(first.draw_totals)
        for part, (a, b) in zip(parts, runs, strict=True):
            f_mean[a:b] = part.f_mean[a:b]
            outside[a:b] = part.outside[a:b]
            nodata[a:b] = part.nodata[a:b]
            draw_totals += part.draw_totals
        grounds = [part.ground for part in parts if part.ground is not None]
        ground = _GroundSums.join(grounds, runs) if len(grounds) == len(parts) else None
        tiles = None
        if all(part.tiles is not None for part in parts):
            tiles = _ImpactTiles.join([part.tiles for part in parts if part.tiles is not None])
        return cls(f_mean, outside, nodata, draw_totals, tiles, ground)


@dataclass
class _GroundSums:
    """Per-sample results of the ground step: mean height of fall, lost draws, mean harm."""

    fall_mean: np.ndarray
    terrain_lost: np.ndarray
    shelter_lost: np.ndarray
    harm_sum: float = 0.0
    harm_count: int = 0

    @classmethod
    def empty(cls, n: int) -> _GroundSums:
        return cls(np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64))

    def add(
        self,
        lo: int,
        hi: int,
        fall: np.ndarray,
        harm: np.ndarray,
        terrain_lost: np.ndarray,
        shelter_lost: np.ndarray,
    ) -> None:
        """Record the rows of samples [lo, hi): ``fall`` (n, N), or (n, 1) without terrain."""
        self.fall_mean[lo:hi] = fall.mean(axis=1)
        self.terrain_lost[lo:hi] = terrain_lost
        self.shelter_lost[lo:hi] = shelter_lost
        self.harm_sum += float(harm.sum())
        self.harm_count += int(harm.size)

    @classmethod
    def join(cls, parts: list[_GroundSums], runs: list[tuple[int, int]]) -> _GroundSums:
        """The sums of one pass over consecutive runs of samples from each run's own (part k
        filled samples ``runs[k]``): the per-sample values taken, the harm's sum added in route
        order (the bits of one pass over those runs)."""
        joined = cls.empty(parts[0].fall_mean.size)
        for part, (a, b) in zip(parts, runs, strict=True):
            joined.fall_mean[a:b] = part.fall_mean[a:b]
            joined.terrain_lost[a:b] = part.terrain_lost[a:b]
            joined.shelter_lost[a:b] = part.shelter_lost[a:b]
            joined.harm_sum += part.harm_sum
            joined.harm_count += part.harm_count
        return joined


@dataclass(frozen=True)
class _RouteLoop:
    """What every pass of the route loop over one problem reads: the problem, its draws and node
    plan, the compact tables (None with a ground step, whose rows replace them), the samples'
    frames and footprint, the thread count and the stopwatch its stages are timed on."""

    problem: RiskProblem
    draws: Draws
    plan: NodePlan
    tables: CompactTables | None
    frames: _SampleFrames
    footprint: _Footprint
    threads: int
    stopwatch: _Stopwatch


def _usable_cpus() -> int:
    """numba's default thread count without importing numba: ``NUMBA_NUM_THREADS`` or the CPUs
    this process may run on."""
    configured = os.environ.get("NUMBA_NUM_THREADS", "").strip()
    if configured.isdigit() and int(configured) > 0:
        return int(configured)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def _engine_threads(compiled: bool) -> int:
    """Threads of the engine: numba's (which ``numba.set_num_threads`` may have lowered) when the
    compiled loop runs, otherwise the same default without importing numba."""
    if not compiled:
        return _usable_cpus()
    import numba

    return max(1, int(numba.get_num_threads()))


def use_compiled_kernel(n_samples: int, n_draws: int) -> bool:
    """Whether the compiled loop (numba) runs: above NUMPY_KERNEL_MAX_ELEMENTS samples × draws."""
    return n_samples * n_draws > NUMPY_KERNEL_MAX_ELEMENTS


def _build_tables(
    problem: RiskProblem, draws: Draws, plan: NodePlan, threads: int
) -> CompactTables:
    """The descent and harm at the nodes the samples use, checked finite."""
    tables = build_compact_tables(
        problem.descent,
        problem.harm,
        draws,
        plan.speed_nodes,
        plan.altitude_nodes,
        plan.node_speed,
        plan.node_altitude,
        threads,
    )
    check_tables(tables, problem.descent)
    return tables


def _sample_frames(problem: RiskProblem) -> _SampleFrames:
    """Course vectors, wind factors, weights, and the local pixel frames of the samples.

    Refuses a route off the raster or on nodata (:func:`check_route_on_raster`).
    """
    samples = problem.samples
    pop = problem.population
    n_samples = samples.lon.size
    course_east, course_north = azimuth_unit_vector(samples.course_deg)
    course_east = np.ascontiguousarray(course_east, dtype=np.float64)
    course_north = np.ascontiguousarray(course_north, dtype=np.float64)
    if problem.wind_height_factor is None:
        wind_factor = np.ones(n_samples)
    else:
        wind_factor = np.asarray(problem.wind_height_factor(samples.altitude_m), dtype=np.float64)
        wind_factor = np.broadcast_to(wind_factor, (n_samples,)).copy()
    sample_weight = problem.event_rate_per_flight_hour * samples.dt_s / 3600.0
    density_under = check_route_on_raster(pop, samples.lon, samples.lat, samples.distance_m)
    origin_px, jacobian = pop.local_frames(samples.lon, samples.lat)
    return _SampleFrames(
        course_east=course_east,
        course_north=course_north,
        wind_factor=wind_factor,
        sample_weight=sample_weight,
        density_under=density_under,
        origin_px=np.asarray(origin_px, dtype=np.float64),
        jacobian=np.ascontiguousarray(jacobian, dtype=np.float64),
    )


def _footprint(
    tables: CompactTables | None,
    plan: NodePlan,
    draws: Draws,
    frames: _SampleFrames,
    ground: GroundStep | None = None,
) -> _Footprint:
    """Largest impact distance of each sample (wind drift included) and its pixel box (from the
    ground step's radii when there is one, else from ``tables``)."""
    if ground is not None:
        reach = np.abs(frames.jacobian).sum(axis=2) * ground.radius[:, None]
        return _Footprint(ground.radius, frames.origin_px - reach, frames.origin_px + reach)
    if tables is None:
        raise ValueError("the footprint needs the compact tables or a ground step")
    wind_speed = np.hypot(draws.wind_east, draws.wind_north)
    row_radius = tables.footprint_radius(wind_speed)
    corner_radius = np.where(plan.node_weights > 0.0, row_radius[plan.node_rows], 0.0)
    radius = corner_radius.max(axis=1) * np.maximum(frames.wind_factor, 1.0) + 1.0
    # (n, 2): col, row half-extent
    reach_px = np.abs(frames.jacobian).sum(axis=2) * radius[:, None]
    return _Footprint(radius, frames.origin_px - reach_px, frames.origin_px + reach_px)


def _chunk_windows(
    box_min: np.ndarray, box_max: np.ndarray, width: int, height: int, start: int, stop: int
) -> list[tuple[int, int, Window]]:
    """Split samples [start, stop) into runs whose footprint window stays small."""
    lo = np.floor(box_min[start:stop].min(axis=0)).astype(int)
    hi = np.ceil(box_max[start:stop].max(axis=0)).astype(int) + 1
    col0, row0 = max(lo[0], 0), max(lo[1], 0)
    col1, row1 = min(hi[0], width), min(hi[1], height)
    cells = max(col1 - col0, 1) * max(row1 - row0, 1)
    if cells > MAX_WINDOW_CELLS and stop - start > 1:
        mid = (start + stop) // 2
        return _chunk_windows(box_min, box_max, width, height, start, mid) + _chunk_windows(
            box_min, box_max, width, height, mid, stop
        )
    return [(start, stop, Window(col0, row0, max(col1 - col0, 1), max(row1 - row0, 1)))]


def _run_chunks(
    loop: _RouteLoop,
    progress: Callable[[int, int], None] | None = None,
    ground: GroundStep | None = None,
    ranges: list[tuple[int, int, PopulationRaster]] | None = None,
    impact_density: bool | None = None,
    compiled: bool | None = None,
) -> _ChunkSums:
    """Run the compiled loop (or its numpy twin) over chunks of samples, each on a raster window
    it reads; ``compiled`` None: by the size of the problem (:func:`use_compiled_kernel`).

    ``ranges``: runs of samples ``[start, stop)`` and the population raster each reads (all on
    one grid); default: every sample on ``problem.population``. Samples outside the ranges
    keep zeros. ``loop.tables`` may be None with a ``ground`` step (its rows replace them).
    """
    if ranges is None:
        ranges = [(0, loop.problem.samples.lon.size, loop.problem.population)]
    passes = [(first, stop, [raster]) for first, stop, raster in ranges]
    return _run_passes(loop, progress, ground, passes, impact_density, compiled)[0]


def _run_passes(
    loop: _RouteLoop,
    progress: Callable[[int, int], None] | None,
    ground: GroundStep | None,
    ranges: list[tuple[int, int, list[PopulationRaster]]],
    impact_density: bool | None = None,
    compiled: bool | None = None,
) -> list[_ChunkSums]:
    """:func:`_run_chunks` for P passes at once: pass p reads, in each range, the range's p-th
    raster (every range lists P rasters, all on one grid). Each chunk's impacts (its table or
    ground rows) are made once and read by every pass before the next chunk's (the ground step
    writes every chunk's rows into the same arrays), so the ground rows of the week sweep are
    not computed again for each raster; each pass sums its chunks in the order a pass of its
    own would (the same bits).
    """
    problem, draws, plan, tables = loop.problem, loop.draws, loop.plan, loop.tables
    frames, footprint, stopwatch = loop.frames, loop.footprint, loop.stopwatch
    if tables is None and ground is None:
        raise ValueError("the route loop needs the compact tables or a ground step")
    n_passes = len(ranges[0][2]) if ranges else 1
    if any(len(rasters) != n_passes for _, _, rasters in ranges):
        raise ValueError("every range needs one raster per pass")
    if compiled is None:
        compiled = use_compiled_kernel(problem.samples.lon.size, draws.n)
    route_chunk: Callable[..., tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
    if compiled:
        from riskroute.engine._kernels import route_chunk  # numba: only where it pays
    else:
        route_chunk = route_chunk_numpy
    samples = problem.samples
    pop = problem.population
    n_samples = samples.lon.size
    if impact_density is None:
        impact_density = problem.impact_density
    flight_time = float(np.sum(samples.dt_s))
    n_blocks = max(1, min(loop.threads, 64))
    f_mean = [np.zeros(n_samples) for _ in range(n_passes)]
    outside = [np.zeros(n_samples, dtype=np.int64) for _ in range(n_passes)]
    nodata = [np.zeros(n_samples, dtype=np.int64) for _ in range(n_passes)]
    draw_totals = [np.zeros(draws.n) for _ in range(n_passes)]
    impact_tiles = [_ImpactTiles(pop) if impact_density else None for _ in range(n_passes)]
    impact_scale = samples.dt_s / max(flight_time, 1e-300) / draws.n
    origin_px = frames.origin_px
    chunk = CHUNK_SAMPLES if ground is None else ground.chunk_size(draws.n)
    ground_sums = _GroundSums.empty(n_samples)  # the passes share the rows, so these too

    done = 0
    starts = [
        (start, min(stop, start + chunk), rasters)
        for first, stop, rasters in ranges
        for start in range(first, stop, chunk)
    ]
    for start, stop, rasters in starts:
        windows = _chunk_windows(
            footprint.box_min, footprint.box_max, pop.width, pop.height, start, stop
        )
        for lo, hi, window in windows:
            col = np.ascontiguousarray(origin_px[lo:hi, 0] - window.col_off)
            row = np.ascontiguousarray(origin_px[lo:hi, 1] - window.row_off)
            if ground is None:
                assert tables is not None  # checked above
                node_rows = plan.node_rows[lo:hi]
                node_weights = plan.node_weights[lo:hi]
                distance, fall_time, harm = tables.distance, tables.fall_time, tables.harm
            else:
                distance, fall_time, harm, fall, t_lost, s_lost = ground.rows(
                    lo, hi, frames.course_east, frames.course_north, frames.wind_factor, draws
                )
                ground_sums.add(lo, hi, fall, harm, t_lost, s_lost)
                node_rows = np.repeat(np.arange(hi - lo, dtype=np.int64)[:, None], 4, axis=1)
                node_weights = np.zeros((hi - lo, 4))
                node_weights[:, 0] = 1.0
                stopwatch.lap("ground")
            for p, raster in enumerate(rasters):
                density = np.ascontiguousarray(raster.read_density(window), dtype=np.float64)
                stopwatch.lap("windows_read")
                tiles = impact_tiles[p]
                grid = np.zeros((n_blocks, density.size if tiles is not None else 0))
                f, out, nod, sums = route_chunk(
                    density.reshape(-1),
                    density.shape[1],
                    density.shape[0],
                    col,
                    row,
                    frames.jacobian[lo:hi],
                    frames.course_east[lo:hi],
                    frames.course_north[lo:hi],
                    node_rows,
                    node_weights,
                    frames.wind_factor[lo:hi],
                    frames.sample_weight[lo:hi],
                    distance,
                    fall_time,
                    harm,
                    draws.wind_east,
                    draws.wind_north,
                    n_blocks,
                    grid,
                    impact_scale[lo:hi],
                )
                f_mean[p][lo:hi] = f
                outside[p][lo:hi] = out
                nodata[p][lo:hi] = nod
                draw_totals[p] += sums.sum(axis=0)
                if tiles is not None:
                    tiles.add(window, grid.sum(axis=0).reshape(density.shape))
                del grid
                stopwatch.lap("kernel")
            done += hi - lo
            if progress is not None:
                progress(min(done, n_samples), n_samples)
    shared = ground_sums if ground is not None else None
    return [
        _ChunkSums(f_mean[p], outside[p], nodata[p], draw_totals[p], impact_tiles[p], shared)
        for p in range(n_passes)
    ]


def _check_lost_impacts(
    problem: RiskProblem, outside: np.ndarray, nodata: np.ndarray, n: int, radius: np.ndarray
) -> None:
    """Refuse samples that lose more than MAX_LOST_FRACTION of their impacts (off or nodata)."""
    samples = problem.samples
    pop = problem.population
    for counts, what in ((outside, "leaves the population raster"), (nodata, "touches nodata")):
        fraction = counts / n
        bad = fraction > MAX_LOST_FRACTION
        if not bad.any():
            continue
        i = int(np.argmax(fraction))
        finding = (
            f"the impact footprint of the route at {samples.distance_m[i]:.0f} m along it {what} "
            f"({100 * fraction[i]:.2f} % of impacts; at most {100 * MAX_LOST_FRACTION:g} % "
            "allowed);"
        )
        where = format_lonlat(samples.lon[i], samples.lat[i])
        if counts is outside:
            raise InputError(
                f"{finding} use a raster that covers the route plus {radius[i]:.0f} m around it",
                file=pop.path,
                where=where,
            )
        raise PopulationValueError(finding, parameter="nodata", file=pop.path, where=where)


def _combine(
    problem: RiskProblem,
    draws: Draws,
    plan: NodePlan,
    tables: CompactTables | None,
    frames: _SampleFrames,
    footprint: _Footprint,
    sums: _ChunkSums,
) -> RiskResult:
    """Flight totals, their 95 % intervals (from the per-draw totals) and the result; the mean
    harm is the ground rows' with a ground step, else the tables' at the nodes the samples use."""
    samples = problem.samples
    n_samples = samples.lon.size
    flight_time = float(np.sum(samples.dt_s))
    n = draws.n
    expected = float(np.sum(sums.draw_totals) / n)
    half_width = 1.959963984540054 * float(np.std(sums.draw_totals, ddof=1)) / math.sqrt(n)
    hours = flight_time / 3600.0
    per_hour = expected / hours if hours > 0 else 0.0
    ci_flight = (max(expected - half_width, 0.0), expected + half_width)
    ci_hour = (ci_flight[0] / hours, ci_flight[1] / hours) if hours > 0 else (0.0, 0.0)
    lost = float((sums.outside.sum() + sums.nodata.sum()) / max(n * n_samples, 1))
    radius = footprint.radius
    return RiskResult(
        samples=samples,
        fatalities_per_event=sums.f_mean,
        fatality_rate_per_hour=problem.event_rate_per_flight_hour * sums.f_mean,
        density_under_aircraft=frames.density_under,
        expected_fatalities_per_flight=expected,
        expected_fatalities_per_flight_ci95=ci_flight,
        fatalities_per_flight_hour=per_hour,
        fatalities_per_flight_hour_ci95=ci_hour,
        event_rate_per_flight_hour=problem.event_rate_per_flight_hour,
        target_fatalities_per_flight_hour=problem.target_fatalities_per_flight_hour,
        draws=n,
        seed=problem.seed,
        lost_impact_fraction=lost,
        footprint_radius_m=float(np.max(radius)) if radius.size else 0.0,
        impact_density=sums.impact_density,
        extras={
            "speed_nodes": int(plan.speed_nodes.size),
            "altitude_nodes": int(plan.altitude_nodes.size),
            "table_rows": int(plan.node_speed.size),
            "mean_harm_area_m2": _mean_harm(tables, plan, sums.ground),
        },
    )


def _mean_harm(tables: CompactTables | None, plan: NodePlan, ground: _GroundSums | None) -> float:
    """Mean A_c·P_F [m²]: over the ground rows of the pass with a ground step, else over the draws
    at the table nodes the samples use."""
    if ground is not None:
        return ground.harm_sum / ground.harm_count if ground.harm_count else 0.0
    if tables is None:
        raise ValueError("the mean harm needs the compact tables or a ground step's sums")
    used = np.unique(plan.node_rows[plan.node_weights > 0.0])
    return float(np.mean(tables.harm[used], dtype=np.float64))

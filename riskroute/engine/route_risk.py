"""The route risk: route samples × descent draws × wind × population → fatalities.

For an event at route sample i (position s_i, course θ_i, altitude h_i, speed v_i, time Δt_i),
the expected number of fatalities is (docs/model.md §4)

    F_i = E[ ρ(s_i + p) · A_c · P_F ],   p = R(θ_i)·[x, 0]ᵀ + w·t_im      (paper eq. 33)

over the joint distribution of the descent (C_D, vx, vy) and the wind. For the flight,

    E = λ · Σ_i (Δt_i / 3600 s) · F_i,      fatalities per flight hour = E / (Σ_i Δt_i / 3600 s).

How it is computed
------------------
* Common random numbers: one set of N joint draws (uniforms for C_D, vx and vy, and a wind
  vector) serves every sample. The estimate of E is then the mean of N independent, identically
  distributed per-draw totals g_j = λ Σ_i (Δt_i/3600) f_ij, which gives an exact Monte Carlo
  confidence interval, and routes that differ a little are compared without extra noise.
* The descent is evaluated once per (speed node, altitude node, draw) and interpolated
  bilinearly per draw between nodes; samples whose speed and altitude are on a node (constant
  cruise legs) use the node's values exactly. The interpolation error is far below the Monte
  Carlo error (see tests/unit/engine/test_risk_reference.py).
* Each draw's impact point is placed exactly and looked up in the native population grid
  through the sample's local affine frame (no reprojection, no kernel gridding, no heading bins).
* The raster is read in windows along the route, so memory does not grow with its extent.
  The optional impact-probability grid is kept in sparse 256 × 256 tiles of the raster grid
  (only tiles that impacts touch), so it grows with the route's footprint, not its bounding box.

The computation runs as named steps (:func:`compute_route_risk`): the draws, the interpolation
plan (nodes), the tables, the sample frames, the footprint, the chunks through the compiled
loop, the lost-impact check and the combination into a :class:`RiskResult`.

Performance (docs/benchmarks.md): only the (speed, altitude) nodes that some sample uses are
tabulated, one compact row each, evaluated on a few threads (numpy releases the GIL); the
compiled loop is branch-free over draws and vectorised. Stage timings are in
``RiskResult.extras["timings_s"]``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from riskroute.engine.chunks import (
    _build_tables,
    _check_lost_impacts,
    _combine,
    _density_under,
    _engine_threads,
    _Footprint,
    _footprint,
    _RouteLoop,
    _run_chunks,
    _sample_frames,
    _SampleFrames,
    _Stopwatch,
    use_compiled_kernel,
)
from riskroute.engine.discretisation import (
    _check_spacing,
    _discretisation_error,
    _refined_rate,
    _refinement_draws,
)
from riskroute.engine.draws import Draws, draw_common_numbers
from riskroute.engine.ground import GroundStep, check_ground_losses
from riskroute.engine.impact_density import _ImpactTiles
from riskroute.engine.modes import (
    BallisticMode,
    FailureMode,
    ModeRisk,
    air_tables,
    check_air_tables,
    evaluate_mode,
    interval,
    mode_draws,
)
from riskroute.engine.problem import (
    MAX_LOST_FRACTION,
    SPACING_FRACTION,
    RiskProblem,
    RiskResult,
    largest_sample_spacing_m,
)
from riskroute.engine.sweep import _sweep_hours
from riskroute.engine.tables import (
    plan_nodes,
)
from riskroute.errors import ParameterError
from riskroute.population.times import (
    _constant_runs,
    check_same_grid,
)
from riskroute.route import RouteSamples

__all__ = [
    "MAX_LOST_FRACTION",
    "SPACING_FRACTION",
    "RiskProblem",
    "RiskResult",
    "compute_route_risk",
    "largest_sample_spacing_m",
]


def _ballistic_route_risk(
    problem: RiskProblem, progress: Callable[[int, int], None] | None = None
) -> RiskResult:
    """The risk of the one ballistic mode ``problem.descent`` at ``event_rate_per_flight_hour``
    (docs/model.md §3–§4, with the ground and population-by-time steps of §12).

    Parameters
    ----------
    problem : RiskProblem
    progress : callable, optional
        Called as ``progress(samples_done, samples_total)`` after each chunk.

    Returns
    -------
    RiskResult

    Raises
    ------
    InputError
        The route or more than 0.1 % of the impacts of a sample fall off the raster.
    PopulationValueError
        (an ``InputError``, ``parameter="nodata"``) The route or more than 0.1 % of the impacts
        of a sample fall on nodata under the raster's policy ``"error"``.
    NonFiniteTablesError
        (a ``ValueError``) The descent or harm is not finite for the inputs (absurd values).
    """
    stopwatch = _Stopwatch()
    compiled = use_compiled_kernel(problem.samples.lon.size, problem.draws)
    threads = _engine_threads(compiled)
    draws = draw_common_numbers(problem.draws, problem.seed, problem.descent.inputs, problem.wind)
    stopwatch.lap("draws")
    samples = problem.samples
    plan = plan_nodes(samples.speed_mps, samples.altitude_m, samples.dt_s)
    with_ground = problem.terrain is not None or problem.shelter is not None
    # a ground step reads its own tables, checked finite in GroundStep.prepare (the terrain's
    # reach first, then every table): the compact tables are not built then
    tables = None if with_ground else _build_tables(problem, draws, plan, threads)
    stopwatch.lap("tables")
    frames = _sample_frames(problem)
    stopwatch.lap("frames")
    ground = None
    if with_ground:
        ground = GroundStep.prepare(
            samples=samples,
            terrain_elevation=problem.terrain_elevation_m,
            terrain=problem.terrain,
            shelter=problem.shelter,
            setup=problem.descent,
            harm=problem.harm,
            draws=draws,
            plan=plan,
            wind_factor=frames.wind_factor,
        )
        stopwatch.lap("ground_tables")
    footprint = _footprint(tables, plan, draws, frames, ground)
    limit, warnings = _check_spacing(problem, footprint)
    stopwatch.lap("footprint")
    loop = _RouteLoop(problem, draws, plan, tables, frames, footprint, threads, stopwatch)
    times = problem.population_times
    ranges = None
    sweep = None
    if times is not None:
        sample_time = np.cumsum(samples.dt_s) - 0.5 * samples.dt_s
        check_same_grid(times.rasters)
        if times.departure_hour_of_week is None and len(set(times.slot_raster.tolist())) > 1:
            sweep = _sweep_hours(
                loop,
                ground,
                times,
                sample_time,
                progress=progress,
                compiled=compiled,
            )
            chosen: float = float(sweep.worst_hour)
        else:
            departure = times.departure_hour_of_week
            chosen = departure if departure is not None else 0.0
        index = times.raster_index(float(chosen), sample_time)
        if sweep is None:  # with a sweep, the chosen hour's result is joined from its passes
            ranges = [(a, b, times.rasters[index[a]]) for a, b in _constant_runs(index)]
        frames = dataclasses.replace(frames, density_under=_density_under(problem, times, index))
    if sweep is not None:
        sums = sweep.hour_pass(index)  # the sweep's passes on the chosen hour's rasters
    else:
        sums = _run_chunks(loop, progress, ground, ranges, compiled=compiled)
    if ground is not None and sums.ground is not None:
        if problem.terrain is not None:
            check_ground_losses(
                samples,
                sums.ground.terrain_lost,
                draws.n,
                problem.terrain.path,
                "leaves the terrain raster or meets its nodata",
                MAX_LOST_FRACTION,
            )
        if problem.shelter is not None:
            check_ground_losses(
                samples,
                sums.ground.shelter_lost,
                draws.n,
                problem.shelter.path,
                "leaves the shelter raster or meets its nodata",
                MAX_LOST_FRACTION,
            )
    _check_lost_impacts(problem, sums.outside, sums.nodata, draws.n, footprint.radius)
    result = _combine(problem, draws, plan, tables, frames, footprint, sums)
    result.draw_totals = sums.draw_totals
    if times is not None:
        result.extras["population_times"] = {
            "departure_hour_of_week": times.departure_hour_of_week,
            "hour_of_week_used": float(chosen),
            "raster_of_sample": index,
        }
        if sweep is not None:
            result.extras["by_departure_hour"] = sweep.rows
    if ground is not None and sums.ground is not None:
        result.terrain_elevation_m = (
            None if problem.terrain is None else ground.elevation - ground.agl
        )
        result.mean_fall_height_m = sums.ground.fall_mean
        result.extras["height_nodes"] = int(ground.tables.heights.size)
        result.extras["shelter_nodes"] = [float(v) for v in ground.tables.shelter_nodes]
    result.sample_spacing_m = problem.sample_spacing_m
    result.largest_sample_spacing_m = limit
    result.warnings = warnings
    stopwatch.lap("finish")
    if problem.refined_samples:
        error, details = _discretisation_error(problem, draws, sums.draw_totals, threads)
        result.discretisation_error_per_flight_hour = error
        result.extras["discretisation"] = details
        stopwatch.lap("discretisation")
    result.extras["threads"] = threads
    result.extras["kernel"] = "numba" if compiled else "numpy"
    result.extras["timings_s"] = stopwatch.timings
    return result


def compute_route_risk(
    problem: RiskProblem, progress: Callable[[int, int], None] | None = None
) -> RiskResult:
    """Compute the risk of a route over its failure modes (docs/model.md §3–§4, §14).

    One ballistic mode (``event`` configs, or ``modes`` empty) is the ballistic computation of
    §3–§4 (with §12's terrain, shelter and population by time) number for number; several modes
    (or a glide / parachute mode) are summed per draw (§14.4).

    Parameters
    ----------
    problem : RiskProblem
    progress : callable, optional
        Called as ``progress(samples_done, samples_total)`` after each chunk.

    Returns
    -------
    RiskResult
        With ``modes``: each mode's rate, F_{i,m}, fatalities and interval, and share.

    Raises
    ------
    InputError
        The route or more than 0.1 % of the impacts of a sample fall off the raster.
    PopulationValueError
        (an ``InputError``, ``parameter="nodata"``) The route or more than 0.1 % of the impacts
        of a sample fall on nodata under the raster's policy ``"error"``.
    ParameterError
        ``terrain``, ``shelter`` or ``population_times`` with a glide or parachute mode (those
        steps are implemented for the ballistic mode only).
    NonFiniteTablesError
        (a ``ValueError``) The descent or harm is not finite for the inputs (absurd values).
    """
    modes = problem.failure_modes
    if len(modes) == 1 and isinstance(modes[0], BallisticMode):
        mode = modes[0]
        single = (
            problem
            if not problem.modes
            else dataclasses.replace(
                problem,
                modes=(),
                descent=mode.descent,
                event_rate_per_flight_hour=mode.rate_per_flight_hour,
            )
        )
        result = _ballistic_route_risk(single, progress)
        assert result.draw_totals is not None
        risk = ModeRisk(
            mode=mode.name,
            rate_per_flight_hour=float(mode.rate_per_flight_hour),
            fatalities_per_event=result.fatalities_per_event,
            draw_totals=result.draw_totals,
            expected_fatalities_per_flight=result.expected_fatalities_per_flight,
            expected_fatalities_per_flight_ci95=result.expected_fatalities_per_flight_ci95,
            fatalities_per_flight_hour=result.fatalities_per_flight_hour,
            fatalities_per_flight_hour_ci95=result.fatalities_per_flight_hour_ci95,
            share=1.0 if result.expected_fatalities_per_flight > 0 else 0.0,
            footprint_radius_m=result.footprint_radius_m,
        )
        result.modes = [risk]
        return result
    return _multi_mode_risk(problem, modes, progress)


def _multi_mode_risk(
    problem: RiskProblem,
    modes: tuple[FailureMode, ...],
    progress: Callable[[int, int], None] | None,
) -> RiskResult:
    """Several failure modes (or one glide / parachute mode), each from its own stream, summed
    per draw (docs/model.md §14.4)."""
    for name in ("terrain", "shelter", "population_times"):
        if getattr(problem, name) is not None:
            raise ParameterError(
                "is implemented for the ballistic mode only; it does not go with a glide or "
                "parachute mode yet",
                name,
            )
    stopwatch = _Stopwatch()
    threads = _engine_threads(True)  # the glide and parachute loops are compiled
    samples = problem.samples
    n_samples = samples.lon.size
    plan = plan_nodes(samples.speed_mps, samples.altitude_m, samples.dt_s)
    total_rate = float(sum(m.rate_per_flight_hour for m in modes))
    flight_time = float(np.sum(samples.dt_s))
    tiles = _ImpactTiles(problem.population) if problem.impact_density else None
    risks: list[ModeRisk] = []
    lost = 0
    limits: list[float] = []
    warnings: list[tuple[str, str]] = []
    streams: list[tuple[FailureMode, Draws, dict[str, np.ndarray], np.ndarray]] = []
    ballistic: RiskResult | None = None
    frames: _SampleFrames | None = None
    for mode in modes:
        share = mode.rate_per_flight_hour / total_rate if total_rate > 0 else 0.0
        if isinstance(mode, BallisticMode):
            one = dataclasses.replace(
                problem,
                modes=(),
                descent=mode.descent,
                event_rate_per_flight_hour=mode.rate_per_flight_hour,
                refined_samples=(),
            )
            ballistic = _ballistic_route_risk(one, progress)
            assert ballistic.draw_totals is not None
            f_mean, totals = ballistic.fatalities_per_event, ballistic.draw_totals
            radius = float(ballistic.footprint_radius_m)
            lost += round(ballistic.lost_impact_fraction * problem.draws * n_samples)
            if ballistic.largest_sample_spacing_m is not None:
                limits.append(ballistic.largest_sample_spacing_m)
            warnings += [w for w in ballistic.warnings if w not in warnings]
            if tiles is not None and ballistic.impact_density is not None:
                for window, values in ballistic.impact_density.iter_tiles():
                    tiles.add(window, values * share)
            draws = draw_common_numbers(
                problem.draws, problem.seed, mode.descent.inputs, problem.wind
            )
            own: dict[str, np.ndarray] = {}
            frames = frames or _sample_frames(one)
        else:
            rated = dataclasses.replace(
                problem, modes=(), event_rate_per_flight_hour=mode.rate_per_flight_hour
            )
            mode_frames = _sample_frames(rated)
            frames = frames or mode_frames
            draws, own = mode_draws(mode, problem.draws, problem.seed, problem.wind)
            stopwatch.lap("draws")
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                air = air_tables(mode, draws, own, plan)
            check_air_tables(mode, air, plan)
            stopwatch.lap("tables")
            point = _evaluate_mode_on(
                mode,
                air,
                draws,
                plan,
                problem,
                mode_frames,
                impact_tiles=tiles,
                impact_scale=samples.dt_s / max(flight_time, 1e-300) / draws.n * share,
            )
            stopwatch.lap("kernel")
            _check_lost_impacts(problem, point.outside, point.nodata, draws.n, point.radius)
            footprint = _Footprint(point.radius, np.zeros((0, 2)), np.zeros((0, 2)))
            limit, found = _check_spacing(problem, footprint)
            if limit is not None:
                limits.append(limit)
            warnings += [w for w in found if w not in warnings]
            f_mean, totals = point.f_mean, point.draw_totals
            radius = float(np.max(point.radius)) if point.radius.size else 0.0
            lost += int(point.outside.sum() + point.nodata.sum())
            if progress is not None:
                progress(n_samples, n_samples)
        streams.append((mode, draws, own, totals))
        risks.append(
            ModeRisk(
                mode=mode.name,
                rate_per_flight_hour=float(mode.rate_per_flight_hour),
                fatalities_per_event=f_mean,
                draw_totals=totals,
                footprint_radius_m=radius,
            )
        )
    assert frames is not None
    totals_all = np.sum([r.draw_totals for r in risks], axis=0)
    stats = interval(totals_all, flight_time)
    for risk in risks:
        for key, value in interval(risk.draw_totals, flight_time).items():
            setattr(risk, key, value)
        expected = stats["expected_fatalities_per_flight"]
        risk.share = risk.expected_fatalities_per_flight / expected if expected > 0 else 0.0
    rate_per_hour = np.sum([r.rate_per_flight_hour * r.fatalities_per_event for r in risks], axis=0)
    f_all = rate_per_hour / total_rate if total_rate > 0 else np.zeros(n_samples)
    extras: dict[str, Any] = {
        "speed_nodes": int(plan.speed_nodes.size),
        "altitude_nodes": int(plan.altitude_nodes.size),
        "table_rows": int(plan.node_speed.size),
    }
    if ballistic is not None and "mean_harm_area_m2" in ballistic.extras:
        extras["mean_harm_area_m2"] = ballistic.extras["mean_harm_area_m2"]
    result = RiskResult(
        samples=samples,
        fatalities_per_event=f_all,
        fatality_rate_per_hour=rate_per_hour,
        density_under_aircraft=frames.density_under,
        expected_fatalities_per_flight=stats["expected_fatalities_per_flight"],
        expected_fatalities_per_flight_ci95=stats["expected_fatalities_per_flight_ci95"],
        fatalities_per_flight_hour=stats["fatalities_per_flight_hour"],
        fatalities_per_flight_hour_ci95=stats["fatalities_per_flight_hour_ci95"],
        event_rate_per_flight_hour=total_rate,
        target_fatalities_per_flight_hour=problem.target_fatalities_per_flight_hour,
        draws=problem.draws,
        seed=problem.seed,
        lost_impact_fraction=float(lost / max(problem.draws * n_samples * len(risks), 1)),
        footprint_radius_m=max(r.footprint_radius_m for r in risks),
        impact_density=tiles.result() if tiles is not None else None,
        extras=extras,
        modes=risks,
        draw_totals=totals_all,
    )
    result.sample_spacing_m = problem.sample_spacing_m
    result.largest_sample_spacing_m = min(limits) if limits else None
    result.warnings = warnings
    stopwatch.lap("finish")
    if problem.refined_samples:
        error, details = _modes_discretisation_error(problem, streams, totals_all, threads)
        result.discretisation_error_per_flight_hour = error
        result.extras["discretisation"] = details
        stopwatch.lap("discretisation")
    result.extras["threads"] = threads
    result.extras["timings_s"] = stopwatch.timings
    return result


def _mode_refined_rate(
    problem: RiskProblem,
    fine: RouteSamples,
    mode: FailureMode,
    draws: Draws,
    own: dict[str, np.ndarray],
    threads: int,
) -> np.ndarray:
    """Per-draw fatalities per flight hour of one mode on the route cut into ``fine`` [1/h]."""
    if isinstance(mode, BallisticMode):
        one = dataclasses.replace(
            problem,
            modes=(),
            descent=mode.descent,
            event_rate_per_flight_hour=mode.rate_per_flight_hour,
        )
        return _refined_rate(one, fine, draws, threads)
    fine_problem = dataclasses.replace(
        problem,
        samples=fine,
        draws=draws.n,
        impact_density=False,
        refined_samples=(),
        modes=(),
        event_rate_per_flight_hour=mode.rate_per_flight_hour,
    )
    plan = plan_nodes(fine.speed_mps, fine.altitude_m, fine.dt_s)
    frames = _sample_frames(fine_problem)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        air = air_tables(mode, draws, own, plan)
    totals = _evaluate_mode_on(mode, air, draws, plan, problem, frames).draw_totals
    hours = float(np.sum(fine.dt_s)) / 3600.0
    return totals / hours if hours > 0 else np.zeros(draws.n)


def _evaluate_mode_on(
    mode: Any, air: Any, draws: Draws, plan: Any, problem: RiskProblem, frames: Any, **options: Any
) -> Any:
    """:func:`riskroute.engine.modes.evaluate_mode` of a mode's tables on the samples' frames
    (the one place that unpacks the frames for it; ``options`` as that function takes)."""
    return evaluate_mode(
        mode,
        air,
        draws,
        plan,
        problem.harm,
        problem.population,
        course_east=frames.course_east,
        course_north=frames.course_north,
        wind_factor=frames.wind_factor,
        sample_weight=frames.sample_weight,
        origin_px=frames.origin_px,
        jacobian=frames.jacobian,
        **options,
    )


def _modes_discretisation_error(
    problem: RiskProblem,
    streams: list[tuple[FailureMode, Draws, dict[str, np.ndarray], np.ndarray]],
    draw_totals: np.ndarray,
    threads: int,
) -> tuple[float, dict]:
    """:func:`_discretisation_error` over several modes: the per-draw rates are the sums over
    the modes of each mode's draw j on the refined route, each with its first m draws."""
    levels = problem.refined_samples
    hours = float(np.sum(problem.samples.dt_s)) / 3600.0
    coarse = draw_totals / hours if hours > 0 else np.zeros_like(draw_totals)
    n_samples = problem.samples.lon.size
    error, half_rate, used, first_n = 0.0, 0.0, 0, 0
    for k, fine in enumerate(levels, start=1):
        refine = 2**k
        rate: np.ndarray | None = None
        n_used = 0
        for mode, draws, own, _ in streams:
            sub = _refinement_draws(draws, n_samples, fine.lon.size)
            if k > 1 and sub.n < draws.n:  # finer levels only where they are cheap
                rate = None
                break
            cut = {name: np.ascontiguousarray(v[: sub.n]) for name, v in own.items()}
            part = _mode_refined_rate(problem, fine, mode, sub, cut, threads)
            rate = part if rate is None else rate + part
            n_used = sub.n
        if rate is None:
            break
        d = coarse[:n_used] - rate
        se = float(np.std(d, ddof=1)) / math.sqrt(n_used) if n_used > 1 else 0.0
        error = max(
            error, refine / (refine - 1) * (abs(float(np.mean(d))) + 1.959963984540054 * se)
        )
        used = k
        if k == 1:
            half_rate, first_n = float(np.mean(rate)), n_used
    return error, {
        "draws": first_n,
        "samples": int(levels[0].lon.size),
        "refinements": [2**i for i in range(1, used + 1)],
        "half_spacing_rate_per_flight_hour": half_rate,
    }

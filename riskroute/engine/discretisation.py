"""The discretisation estimate: the sample-spacing check and the half-spacing pass.

See docs/model.md §9.1.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from riskroute.engine.chunks import (
    _build_tables,
    _Footprint,
    _footprint,
    _RouteLoop,
    _run_chunks,
    _sample_frames,
    _Stopwatch,
)
from riskroute.engine.draws import Draws
from riskroute.engine.problem import RiskProblem, largest_sample_spacing_m
from riskroute.engine.tables import (
    plan_nodes,
)
from riskroute.errors import ParameterError
from riskroute.route import RouteSamples

#: samples × draws of the half-spacing pass below which it uses every draw (it is cheap then)
REFINE_FULL_WORK = 4_000_000

#: share of the main pass's samples × draws that the half-spacing pass may cost otherwise
REFINE_WORK_SHARE = 0.25

#: fewest draws of the half-spacing pass (fewer when the run has fewer)
REFINE_MIN_DRAWS = 200


def _typical_spacing(limit: float) -> float:
    """A round spacing at or below ``limit`` [m] (1, 2, 5 × 10^k), at most 10 m."""
    exponent = math.floor(math.log10(limit))
    for mantissa in (5.0, 2.0, 1.0):
        value = mantissa * 10.0**exponent
        if value <= limit:
            return min(value, 10.0)
    return min(10.0**exponent, 10.0)  # pragma: no cover - 1 × 10^k <= limit always


def _check_spacing(problem: RiskProblem, footprint: _Footprint) -> tuple[float | None, list]:
    """Refuse (or, when allowed, warn about) a spacing coarser than the footprint allows."""
    spacing = problem.sample_spacing_m
    if spacing is None:
        return None, []
    cell = float(min(problem.population.resolution_m))
    limit = largest_sample_spacing_m(footprint.radius, cell)
    if spacing <= limit:
        return limit, []
    message = (
        f"a sample spacing of {spacing:g} m is coarser than half the impact footprint radius "
        f"({float(np.median(footprint.radius)):.0f} m) or of the population cell "
        f"({cell:.0f} m): the samples skip the people between them; use a spacing of at most "
        f"{limit:.0f} m ({_typical_spacing(limit):g} m is typical)"
    )
    if not problem.allow_coarse_spacing:
        raise ParameterError(message, parameter="spacing_m")
    return limit, [("spacing_m", message)]


def _refinement_draws(draws: Draws, n_samples: int, n_refined: int) -> Draws:
    """The first m draws for the half-spacing pass: all of them when that is cheap, else as many
    as keep its cost at REFINE_WORK_SHARE of the main pass (at least REFINE_MIN_DRAWS)."""
    n = draws.n
    if n_refined * n <= REFINE_FULL_WORK:
        m = n
    else:
        m = min(n, max(REFINE_MIN_DRAWS, int(REFINE_WORK_SHARE * n * n_samples / n_refined)))
    return Draws(
        *(
            np.ascontiguousarray(getattr(draws, name)[:m])
            for name in ("u_drag", "u_horizontal", "vertical_speed", "wind_east", "wind_north")
        )
    )


def _refined_rate(
    problem: RiskProblem, fine: RouteSamples, draws: Draws, threads: int
) -> np.ndarray:
    """Per-draw fatalities per flight hour of the route cut into ``fine`` [1/h]."""
    fine_problem = dataclasses.replace(
        problem, samples=fine, draws=draws.n, impact_density=False, refined_samples=()
    )
    plan = plan_nodes(fine.speed_mps, fine.altitude_m, fine.dt_s)
    tables = _build_tables(fine_problem, draws, plan, threads)
    frames = _sample_frames(fine_problem)
    footprint = _footprint(tables, plan, draws, frames)
    loop = _RouteLoop(fine_problem, draws, plan, tables, frames, footprint, threads, _Stopwatch())
    sums = _run_chunks(loop)
    hours = float(np.sum(fine.dt_s)) / 3600.0
    return sums.draw_totals / hours if hours > 0 else np.zeros(draws.n)


def _discretisation_error(
    problem: RiskProblem,
    draws: Draws,
    draw_totals: np.ndarray,
    threads: int,
) -> tuple[float, dict]:
    """The route-discretisation error of the rate per flight hour [1/h] (docs/model.md §9.2).

    The route with every piece cut in k (k = 2, and 4, 8 where that is cheap) is run with the
    first m of the same draws (common random numbers: the difference of two discretisations is
    nearly free of Monte Carlo noise). With the per-draw difference d_j = r_j(Δ) − r_j(Δ/k) of
    the rates per flight hour, Richardson's extrapolation for a first-order rule
    (R_Δ − R ≈ k/(k − 1) · (R_Δ − R_Δ/k)) gives the estimate

        e_k = k/(k − 1) · (|mean d| + 1.96 · std(d) / sqrt(m)),   e = max over k of e_k.
    """
    levels = problem.refined_samples
    hours = float(np.sum(problem.samples.dt_s)) / 3600.0
    coarse = draw_totals / hours if hours > 0 else np.zeros_like(draw_totals)
    n_samples = problem.samples.lon.size
    first = _refinement_draws(draws, n_samples, levels[0].lon.size)
    error, half_rate, used = 0.0, 0.0, 0
    for k, fine in enumerate(levels, start=1):
        refine = 2**k
        sub = first if k == 1 else _refinement_draws(draws, n_samples, fine.lon.size)
        if k > 1 and sub.n < draws.n:  # finer levels only where they are cheap
            break
        rate = _refined_rate(problem, fine, sub, threads)
        d = coarse[: sub.n] - rate
        se = float(np.std(d, ddof=1)) / math.sqrt(sub.n) if sub.n > 1 else 0.0
        error = max(
            error, refine / (refine - 1) * (abs(float(np.mean(d))) + 1.959963984540054 * se)
        )
        used = k
        if k == 1:
            half_rate = float(np.mean(rate))
    return error, {
        "draws": first.n,
        "samples": int(levels[0].lon.size),
        "refinements": [2**i for i in range(1, used + 1)],
        "half_spacing_rate_per_flight_hour": half_rate,
    }

"""Failure modes of the engine: ballistic, glide and parachute, each with its rate and stream.

docs/model.md §14.4. The ballistic mode runs the table path of :mod:`riskroute.engine.tables`
and the compiled loop, unchanged. The glide and parachute modes are tabulated in the **air
frame** at the same (speed, altitude) nodes (along-course and lateral displacement, fall time,
air velocity at impact; float64) and evaluated per draw and sample in numpy: the wind is added
per draw (§14.1, eq. F1: ground position = air position + f(h) w t, ground velocity = air
velocity + f(h) w), then the harm A_c·P_F of the ground-relative impact speed and angle, the
impact cell and the population density.

Each mode draws from its own stream (:func:`mode_generator`): the ballistic mode from
``default_rng(seed)`` as before, the others from ``default_rng([seed, crc32(name)])``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from rasterio.windows import Window

from riskroute.aircraft import AircraftSpec
from riskroute.engine.draws import Draws
from riskroute.engine.mode_draws import (
    AirTables,
    air_tables,
    check_air_tables,
    mode_draws,
    mode_generator,
    mode_impacts,
    mode_inputs,
    single_node_plan,
)
from riskroute.engine.mode_specs import (
    MODE_NAMES,
    BallisticMode,
    FailureMode,
    GlideMode,
    ModeRisk,
    ParachuteMode,
    interval,
    mode_from_description,
)
from riskroute.engine.tables import NodePlan, NonFiniteTablesError
from riskroute.harm import HarmModel

if TYPE_CHECKING:
    from riskroute.engine.impact_density import _ImpactTiles
    from riskroute.population import PopulationRaster

__all__ = [
    "MODE_NAMES",
    "AirTables",
    "BallisticMode",
    "FailureMode",
    "GlideMode",
    "ModeRisk",
    "ParachuteMode",
    "air_tables",
    "check_air_tables",
    "evaluate_mode",
    "interval",
    "mode_draws",
    "mode_from_description",
    "mode_generator",
    "mode_impacts",
    "mode_inputs",
    "single_node_plan",
]


#: route samples per chunk of the glide and parachute modes: the loops' (samples, draws) arrays
#: of impact points and A_c·P_F (24 B a pair: 7.7 MB at 10⁴ draws) stay in cache between the
#: geometry and the look-up loop (64 samples: 12-15 % slower, docs/benchmarks.md "Issue 29")
MODE_CHUNK_SAMPLES = 32


def _aircraft_of(mode: GlideMode | ParachuteMode) -> AircraftSpec:
    return mode.aircraft if isinstance(mode, GlideMode) else mode.descent.aircraft


@dataclass
class PointSums:
    """What :func:`evaluate_mode` gathers over the samples."""

    f_mean: np.ndarray
    outside: np.ndarray
    nodata: np.ndarray
    draw_totals: np.ndarray
    radius: np.ndarray


def evaluate_mode(
    mode: GlideMode | ParachuteMode,
    tables: AirTables,
    draws: Draws,
    plan: NodePlan,
    harm: HarmModel,
    population: PopulationRaster,
    *,
    course_east: np.ndarray,
    course_north: np.ndarray,
    wind_factor: np.ndarray,
    sample_weight: np.ndarray,
    origin_px: np.ndarray,
    jacobian: np.ndarray,
    impact_tiles: _ImpactTiles | None = None,
    impact_scale: np.ndarray | None = None,
    mode_kind: Literal["glide", "parachute"] | None = None,
) -> PointSums:
    """Per sample and draw: impact point, harm, density; F_{i,m}, per-draw totals, lost draws.

    ``sample_weight`` is λ_m Δt_i / 3600; ``impact_scale`` the weight of one valid draw of
    sample i in the impact grid. The descent of a sample is the bilinear blend of its four
    table rows (``plan.node_rows``, ``plan.node_weights``), as in the ballistic loop.
    """
    from riskroute.engine._mode_kernels import mode_geometry, mode_lookup

    aircraft = _aircraft_of(mode)
    n_samples = course_east.size
    n = draws.n
    f_mean = np.zeros(n_samples)
    outside = np.zeros(n_samples, dtype=np.int64)
    nodata = np.zeros(n_samples, dtype=np.int64)
    totals = np.zeros(n)
    radius = np.zeros(n_samples)
    scale = impact_scale if impact_scale is not None else np.zeros(n_samples)
    # A_c·P_F compiled into the geometry loop where the harm model allows it (JARUS area with
    # the Dalamagkidis probability): no (S, N) speed and angle arrays, no numpy passes
    terms = harm.point_terms(mass_kg=aircraft.mass_kg, width_m=aircraft.width_m)
    harm_terms = np.asarray(terms if terms is not None else (), dtype=np.float64)
    for start in range(0, n_samples, MODE_CHUNK_SAMPLES):
        sl = slice(start, min(n_samples, start + MODE_CHUNK_SAMPLES))
        speed, angle, area, col, row, reach, extent, finite = mode_geometry(
            np.ascontiguousarray(plan.node_rows[sl]),
            np.ascontiguousarray(plan.node_weights[sl]),
            tables.distance,
            tables.lateral,
            tables.time,
            tables.vx,
            tables.v_lateral,
            tables.vy,
            np.ascontiguousarray(course_east[sl]),
            np.ascontiguousarray(course_north[sl]),
            np.ascontiguousarray(wind_factor[sl]),
            draws.wind_east,
            draws.wind_north,
            np.ascontiguousarray(origin_px[sl, 0]),
            np.ascontiguousarray(origin_px[sl, 1]),
            np.ascontiguousarray(jacobian[sl]),
            harm_terms,
            float(population.width),
            float(population.height),
        )
        radius[sl] = reach + 1.0
        if not harm_terms.size:  # a harm model without point terms: in numpy
            area = harm.expected_casualty_area(
                speed, angle, mass_kg=aircraft.mass_kg, width_m=aircraft.width_m
            )
            finite = np.isfinite(area).all(axis=1)
        if not finite.all():
            i = start + int(np.argmax(~finite))
            raise NonFiniteTablesError(
                f"the {mode.name} mode's expected casualty area A_c·P_F is not a finite number "
                f"at route sample {i}: the harm model (critical area, fatality probability) or "
                "the mode's inputs are far outside the range the model covers",
                "harm",
                quantity=f"{mode.name} expected casualty area A_c·P_F",
                inputs=mode_inputs(mode),
            )
        # the window of the impacts on the raster (the kernel's per-sample extents)
        any_inside = bool(np.isfinite(extent[:, 0]).any())
        if any_inside:
            c0, r0 = int(np.floor(extent[:, 0].min())), int(np.floor(extent[:, 2].min()))
            c1, r1 = int(np.floor(extent[:, 1].max())), int(np.floor(extent[:, 3].max()))
            window = Window(c0, r0, c1 - c0 + 1, r1 - r0 + 1)
            density = np.ascontiguousarray(population.read_density(window), dtype=np.float64)
        else:
            window, density = Window(0, 0, 1, 1), np.full((1, 1), np.nan)
        grid = np.zeros(density.shape if impact_tiles is not None else (0, 0))
        f, out, nod, sums = mode_lookup(
            density,
            int(window.col_off),
            int(window.row_off),
            float(population.width),
            float(population.height),
            col,
            row,
            np.ascontiguousarray(area, dtype=np.float64),
            np.ascontiguousarray(sample_weight[sl]),
            np.ascontiguousarray(scale[sl]),
            grid,
        )
        f_mean[sl], outside[sl], nodata[sl] = f, out, nod
        totals += sums
        if impact_tiles is not None and any_inside:
            impact_tiles.add(window, grid)
    return PointSums(f_mean, outside, nodata, totals, radius)

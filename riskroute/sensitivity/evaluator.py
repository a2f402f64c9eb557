"""Many evaluations of one config's risk, each reusing every stage its values do not change.

An evaluation is the run of the config with some keys set to new values (and the two scale
factors). :func:`riskroute.engine.compute_route_risk` runs as named steps; here each step's
result is kept under the part of the config it depends on (docs/model.md §15.3):

=========================  ====================================================  ==============
stage                      depends on                                            kept per
=========================  ====================================================  ==============
route samples, node plan   ``route``                                             route
common random numbers      ``simulation``, the vertical speed, ``wind``           draws
descent and harm tables    the above, the aircraft, event speeds, ``descent``,   tables
                           ``harm``
raster                     ``population``                                        file
sample frames              route, raster, wind height correction                 frames
raster windows             raster, window                                        window
=========================  ====================================================  ==============

What no stage depends on is exact arithmetic on the result: the event rate λ multiplies every
per-draw total (λ Σ_i Δt_i F_i, paper eq. 34), and ``population.scale`` multiplies every
density, hence every F_i. ``wind.speed_scale`` multiplies the wind vector of each draw (the
same draws, so common random numbers hold across scales). Each evaluation runs the compiled
loop once; its result equals a separate ``riskroute run`` with the same values to rounding
(tests/unit/sensitivity/test_evaluator.py).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import time
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from riskroute.config import Config
from riskroute.config.loader import config_with_values
from riskroute.config.uncertainty import SCALE_KEYS, flatten_value
from riskroute.errors import InputError, ParameterError
from riskroute.pipeline import (
    POPULATION_ADVICE,
    descent_setup_from_config,
    harm_model_from_config,
    population_raster_from_config,
    route_samples_from_config,
    wind_model_from_config,
)
from riskroute.pipeline.descent import _check_finite, _tables_error
from riskroute.pipeline.route import coarse_spacing_error

__all__ = ["Evaluation", "Evaluator"]

#: raster windows kept in memory at once
_WINDOW_CACHE = 64
#: descent tables kept at once (their size is table rows × draws)
_TABLE_CACHE = 4
#: results at λ = 1 kept at once (an evaluation that changes only λ or the population scale
#: reuses one)
_RESULT_CACHE = 256


@dataclass(frozen=True)
class Evaluation:
    """The risk of one evaluation.

    Attributes
    ----------
    values : dict
        The key → value of this evaluation.
    fatalities_per_flight_hour : float
        [1/h]
    ci95 : tuple of float
        The Monte Carlo 95 % interval of it [1/h].
    target : float
        The target of the evaluated config [1/h].
    seconds : float
        Wall time of the evaluation [s].
    """

    values: dict[str, Any]
    fatalities_per_flight_hour: float
    ci95: tuple[float, float]
    target: float
    seconds: float

    @property
    def meets_target(self) -> bool:
        """The verdict PASS: at or below the target."""
        return self.fatalities_per_flight_hour <= self.target


class _CachedRaster:
    """A population raster whose density windows are kept (an LRU of :data:`_WINDOW_CACHE`)."""

    def __init__(self, raster: Any, counters: dict[str, int]) -> None:
        self._raster = raster
        self._windows: OrderedDict[tuple[int, int, int, int], np.ndarray] = OrderedDict()
        self._counters = counters

    def read_density(self, window: Any) -> np.ndarray:
        key = (int(window.col_off), int(window.row_off), int(window.width), int(window.height))
        if key in self._windows:
            self._windows.move_to_end(key)
            return self._windows[key]
        self._counters["windows"] += 1
        density = np.ascontiguousarray(self._raster.read_density(window), dtype=np.float64)
        self._windows[key] = density
        if len(self._windows) > _WINDOW_CACHE:
            self._windows.popitem(last=False)
        return density

    def __getattr__(self, name: str) -> Any:
        return getattr(self._raster, name)


def _needs_whole_engine(config: Config) -> bool:
    """The config uses a ground step, population by time or an ``events`` list of failure
    modes: the staged path models one ballistic ``event`` on flat ground, so the evaluation runs
    the whole pipeline."""
    return (
        config.event is None
        or getattr(config, "terrain", None) is not None
        or getattr(config, "shelter_path", None) is not None
        or getattr(config.population, "by_time", None) is not None
    )


def _section_key(data: dict[str, Any], *names: str) -> str:
    """The JSON of the sections ``names`` of an effective config dict (a stage's cache key)."""
    return json.dumps([data.get(name) for name in names], sort_keys=True, default=str)


class Evaluator:
    """Evaluate the risk of a config for new values of some of its keys, stage by stage.

    Parameters
    ----------
    config : Config
        The loaded config; its own values are the defaults of every key.

    Notes
    -----
    Use as a context manager (it keeps the rasters it opened open). :attr:`builds` counts how
    often each stage was computed, :attr:`evaluations` the evaluations.
    """

    def __init__(self, config: Config) -> None:
        self.config = config
        self.builds: dict[str, int] = {
            "configs": 0,
            "routes": 0,
            "draws": 0,
            "tables": 0,
            "rasters": 0,
            "frames": 0,
            "windows": 0,
            "runs": 0,
        }
        self.evaluations = 0
        self._stack = contextlib.ExitStack()
        self._routes: dict[str, Any] = {}
        self._draws: dict[str, Any] = {}
        self._tables: OrderedDict[str, Any] = OrderedDict()
        self._rasters: dict[str, _CachedRaster] = {}
        self._frames: dict[tuple[str, str, str], Any] = {}
        self._results: OrderedDict[str, Any] = OrderedDict()

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the rasters."""
        self._stack.close()
        self._rasters.clear()

    # ------------------------------------------------------------------ stages
    def _route(self, config: Config, data: dict[str, Any]) -> tuple[str, Any, Any]:
        from riskroute.engine.tables import plan_nodes

        key = _section_key(data, "route")
        if key not in self._routes:
            self.builds["routes"] += 1
            _, samples = route_samples_from_config(config)
            plan = plan_nodes(samples.speed_mps, samples.altitude_m, samples.dt_s)
            self._routes[key] = (samples, plan)
        samples, plan = self._routes[key]
        return key, samples, plan

    def _common_numbers(
        self, config: Config, data: dict[str, Any], descent: Any
    ) -> tuple[str, Any, Any, Any]:
        from riskroute.engine.draws import draw_common_numbers

        vertical = descent.vertical_speed
        key = json.dumps([_section_key(data, "simulation", "wind"), vertical.mean, vertical.std])
        if key not in self._draws:
            self.builds["draws"] += 1
            wind, height = wind_model_from_config(config)
            draws = draw_common_numbers(
                config.simulation.draws, config.simulation.seed, descent.inputs, wind
            )
            self._draws[key] = (draws, height)
        draws, height = self._draws[key]
        return key, draws, height, vertical

    def _raster(self, config: Config, data: dict[str, Any]) -> tuple[str, _CachedRaster]:
        key = _section_key(data, "population") + str(config.population_path)
        if key not in self._rasters:
            self.builds["rasters"] += 1
            raster = self._stack.enter_context(population_raster_from_config(config))
            self._rasters[key] = _CachedRaster(raster, self.builds)
        return key, self._rasters[key]

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, values: Mapping[str, Any]) -> Evaluation:
        """The risk with ``values`` (dotted config keys and the :data:`SCALE_KEYS`).

        Raises
        ------
        InputError
            A value the config refuses, or a run that fails (e.g. impacts off the raster):
            the message starts with the values of the evaluation.
        """
        from riskroute.population import PopulationValueError

        try:
            try:
                return self._evaluate(values)
            except PopulationValueError as exc:  # its advice in the config's words
                raise InputError(
                    f"{exc.finding} {POPULATION_ADVICE[exc.parameter]}", exc.file, exc.where
                ) from None
        except InputError as exc:
            shown = ", ".join(f"{k} = {v!r}" for k, v in values.items())
            raise InputError(
                f"with {shown}: {exc.message}" if shown else exc.message, exc.file, exc.where
            ) from None

    def _evaluate(self, values: Mapping[str, Any]) -> Evaluation:
        from riskroute.engine import RiskProblem

        started = time.perf_counter()
        config_values: dict[str, Any] = {}
        for key, value in values.items():
            if key not in SCALE_KEYS:
                config_values.update(flatten_value(key, value))
        wind_scale = float(values.get("wind.speed_scale", 1.0))
        population_scale = float(values.get("population.scale", 1.0))
        config = config_with_values(self.config, config_values) if config_values else self.config
        self.builds["configs"] += 1
        if _needs_whole_engine(config):
            return self._whole_run(config, values, population_scale, wind_scale, started)

        data = config.to_dict()  # once: every stage's key is some of its sections
        route_key, samples, plan = self._route(config, data)
        descent = descent_setup_from_config(config)
        draws_key, draws, height, _ = self._common_numbers(config, data, descent)
        harm = harm_model_from_config(config)
        raster_key, raster = self._raster(config, data)
        problem = RiskProblem(
            samples=samples,
            descent=descent,
            wind=None,
            population=cast(Any, raster),
            harm=harm,
            event_rate_per_flight_hour=1.0,  # λ multiplies the result (exact)
            target_fatalities_per_flight_hour=config.target.fatalities_per_flight_hour,
            draws=config.simulation.draws,
            seed=config.simulation.seed,
            wind_height_factor=height,
            impact_density=False,
            sample_spacing_m=config.route.sample_spacing_m,
            allow_coarse_spacing="route.sample_spacing_m" in config.allow_extreme,
        )
        table_key = json.dumps([route_key, draws_key, repr(descent), _section_key(data, "harm")])
        frames_key = (route_key, raster_key, _section_key(data, "wind"))
        result_key = json.dumps([table_key, *frames_key, wind_scale])
        if result_key in self._results:  # only exact multipliers changed: no run at all
            self._results.move_to_end(result_key)
            result = self._results[result_key]
        else:
            result = self._run(problem, config, plan, draws, table_key, frames_key, wind_scale)
            self._results[result_key] = result
            if len(self._results) > _RESULT_CACHE:
                self._results.popitem(last=False)
        assert config.event is not None  # an events list takes the whole-pipeline path
        factor = config.event.rate_per_flight_hour * population_scale
        result = dataclasses.replace(
            result,
            fatalities_per_event=result.fatalities_per_event * population_scale,
            fatality_rate_per_hour=result.fatality_rate_per_hour * factor,
            expected_fatalities_per_flight=result.expected_fatalities_per_flight * factor,
            expected_fatalities_per_flight_ci95=tuple(
                factor * v for v in result.expected_fatalities_per_flight_ci95
            ),
            fatalities_per_flight_hour=result.fatalities_per_flight_hour * factor,
            fatalities_per_flight_hour_ci95=tuple(
                factor * v for v in result.fatalities_per_flight_hour_ci95
            ),
            event_rate_per_flight_hour=config.event.rate_per_flight_hour,
        )
        _check_finite(result, config)
        self.evaluations += 1
        low, high = result.fatalities_per_flight_hour_ci95
        return Evaluation(
            values=dict(values),
            fatalities_per_flight_hour=float(result.fatalities_per_flight_hour),
            ci95=(float(low), float(high)),
            target=float(config.target.fatalities_per_flight_hour),
            seconds=time.perf_counter() - started,
        )

    def _whole_run(
        self,
        config: Config,
        values: Mapping[str, Any],
        population_scale: float,
        wind_scale: float,
        started: float,
    ) -> Evaluation:
        """The whole pipeline (terrain, shelter per cell or population by time): no stage is
        kept, but λ stays exact and the population scale multiplies the result."""
        from riskroute.pipeline import run_config

        if wind_scale != 1.0:
            raise InputError(
                "wind.speed_scale is not available with terrain, harm.fatality.shelter_file or "
                "population.by_time; make the wind's own keys uncertain instead",
                file=config.path,
                where="uncertainty.wind.speed_scale",
            )
        self.builds["runs"] += 1
        result = run_config(config, impact_density=False, report_models=False).result
        low, high = result.fatalities_per_flight_hour_ci95
        self.evaluations += 1
        return Evaluation(
            values=dict(values),
            fatalities_per_flight_hour=float(result.fatalities_per_flight_hour) * population_scale,
            ci95=(float(low) * population_scale, float(high) * population_scale),
            target=float(config.target.fatalities_per_flight_hour),
            seconds=time.perf_counter() - started,
        )

    def _run(
        self,
        problem: Any,
        config: Config,
        plan: Any,
        draws: Any,
        table_key: str,
        frames_key: tuple[str, str, str],
        wind_scale: float,
    ) -> Any:
        """Tables, frames (kept), footprint and the compiled loop: the result at λ = 1."""
        from riskroute.engine import NonFiniteTablesError
        from riskroute.engine import route_risk as engine

        # the compiled loop whatever the size: a study runs tens to thousands of evaluations in
        # one process, so numba's start (≈ 0.4 s, the reason a single small run takes the numpy
        # twin) is paid once; Brooklyn's 576 evaluations at 10⁴ draws: 2× faster in all
        compiled = True
        threads = engine._engine_threads(compiled)
        self.builds["runs"] += 1
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            if table_key in self._tables:
                self._tables.move_to_end(table_key)
                tables = self._tables[table_key]
            else:
                self.builds["tables"] += 1
                try:
                    tables = engine._build_tables(problem, draws, plan, threads)
                except NonFiniteTablesError as exc:
                    raise _tables_error(config, exc) from None
                self._tables[table_key] = tables
                if len(self._tables) > _TABLE_CACHE:
                    self._tables.popitem(last=False)
            if frames_key not in self._frames:
                self.builds["frames"] += 1
                self._frames[frames_key] = engine._sample_frames(problem)
            frames = self._frames[frames_key]
            if wind_scale != 1.0:
                draws = dataclasses.replace(
                    draws,
                    wind_east=draws.wind_east * wind_scale,
                    wind_north=draws.wind_north * wind_scale,
                )
            footprint = engine._footprint(tables, plan, draws, frames)
            try:
                engine._check_spacing(problem, footprint)
            except ParameterError as exc:  # as the run says it
                raise coarse_spacing_error(config, exc) from None
            loop = engine._RouteLoop(
                problem, draws, plan, tables, frames, footprint, threads, engine._Stopwatch()
            )
            sums = engine._run_chunks(loop, compiled=compiled)
            engine._check_lost_impacts(
                problem, sums.outside, sums.nodata, draws.n, footprint.radius
            )
            result = engine._combine(problem, draws, plan, tables, frames, footprint, sums)
        return result

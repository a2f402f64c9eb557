"""``riskroute run``: every stage built from the config, the engine run, the outcome gathered.

Reads top to bottom in :func:`run_config`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from riskroute.config import Config
from riskroute.digest import file_sha256
from riskroute.errors import ParameterError
from riskroute.pipeline.basemap import basemap_from_config
from riskroute.pipeline.descent import (
    _check_finite,
    _tables_error,
    descent_setup_from_config,
    failure_modes_from_config,
)
from riskroute.pipeline.environment import (
    harm_model_from_config,
    population_raster_from_config,
    population_times_from_config,
    wind_model_from_config,
)
from riskroute.pipeline.polygons import polygon_layer_provenance
from riskroute.pipeline.provenance import (
    flown_from,
    population_figures,
    software_versions,
)
from riskroute.pipeline.route import (
    SAMPLE_ROUTE_KEYS,
    coarse_spacing_error,
    refined_samples_from_config,
    route_over_terrain_from_config,
    shelter_raster_from_config,
    terrain_raster_from_config,
)
from riskroute.pipeline.sora import certified_failure, sora_from_config
from riskroute.population import PopulationRaster
from riskroute.route import Waypoints
from riskroute.route.speeds import overspeed_warning

if TYPE_CHECKING:  # the engine (riskroute.engine, riskroute.descent) imports numba: only on use
    from riskroute.engine import RiskProblem, RiskResult


@dataclass
class RunOutcome:
    """A finished run: the result plus what the outputs need to describe it."""

    name: str
    config_file: str
    config_sha256: str
    overrides: tuple[str, ...]
    config: dict
    result: RiskResult
    provenance: dict
    models: dict
    versions: dict
    waypoints: Waypoints | None = None
    impact_cell_area: np.ndarray | None = None
    #: the run's wind model and height correction (the report's impact model draws from them)
    wind: Any = None
    wind_height_factor: Callable[[np.ndarray], np.ndarray] | None = None
    #: the loaded config (``config`` is its dict): :meth:`open_population` reopens its raster
    loaded_config: Config | None = None
    #: the folder the outputs are written to (set by :func:`riskroute.outputs.write_outputs`;
    #: the report reads ``riskroute sensitivity``'s files there)
    output_dir: Path | None = None
    #: the formats written there (set by :func:`riskroute.outputs.write_outputs`; the report
    #: links map.html when ``web`` is one of them)
    output_formats: tuple[str, ...] = ()
    #: the report's impact models (:func:`riskroute.pipeline.report.outcome_report_models`),
    #: computed by :func:`run_config` when the config asks for html or pdf
    report_models: dict | None = None
    #: file names of the population rasters (one, or one per ``population.by_time`` window)
    population_files: tuple[str, ...] = ()
    #: ``(config key, message)`` of findings that did not stop the run (allow_extreme)
    warnings: list[tuple[str, str]] | None = None
    #: altitudes and speeds flown (:func:`flown_from`) and the population under the route
    #: (:func:`population_figures`), for the summary and the report
    flown: dict | None = None
    population_figures: dict | None = None
    #: the SORA 2.5 ground-risk case (:func:`riskroute.sora.assess_route`), when the config has
    #: a ``sora`` section
    sora: Any = None
    #: why the flight fails besides its fatality rate
    #: (:func:`riskroute.pipeline.sora.certified_failure`)
    gate_failures: list[str] = field(default_factory=list)
    #: drawn under the maps (:func:`riskroute.pipeline.basemap.basemap_from_config`)
    basemap: Any = None

    @property
    def verdict(self) -> str:
        """``fail`` when the rate exceeds the target or a gate fails (:attr:`gate_failures`)."""
        return "fail" if self.gate_failures else self.result.verdict

    def cell_area_m2(self, window: Any) -> np.ndarray:
        """True cell areas [m²] of the impact-density window of the population raster.

        Computed during the run (the raster is not reopened); ``window`` must be
        ``result.impact_density.window``.
        """
        impact = self.result.impact_density
        if self.impact_cell_area is None or impact is None or window != impact.window:
            raise ValueError(
                f"cell areas are kept for the impact-density window only, not for {window}"
            )
        return self.impact_cell_area

    def open_population(self) -> contextlib.AbstractContextManager[PopulationRaster]:
        """The run's population raster, opened again by :func:`population_raster_from_config`."""
        if self.loaded_config is None:
            raise ValueError("this outcome does not hold the config it was computed from")
        return population_raster_from_config(self.loaded_config)


def run_engine(
    problem: RiskProblem, progress: Callable[[int, int], None] | None = None
) -> RiskResult:
    """:func:`riskroute.engine.compute_route_risk`, imported on first use.

    The engine pulls in numba (slow to import); reading and validating a config through this
    module (``riskroute check --validate-only``) must not.
    """
    from riskroute.engine import compute_route_risk

    return compute_route_risk(problem, progress=progress)


def run_config(
    config: Config,
    *,
    progress: Callable[[int, int], None] | None = None,
    impact_density: bool | None = None,
    report_models: bool | None = None,
) -> RunOutcome:
    """Run the whole pipeline for a config.

    Parameters
    ----------
    config : Config
        A loaded config (:func:`riskroute.config.load_config`).
    progress : callable, optional
        ``progress(done, total)`` over route samples.
    impact_density : bool, optional
        Accumulate the impact density grid; default: when ``geotiff`` (or a report) is among
        ``output.formats``.
    report_models : bool, optional
        Fit the report's impact models (:attr:`RunOutcome.report_models`); default: when ``html``
        or ``pdf`` is among ``output.formats``. A run whose outputs are not written (``check``
        without ``--out``, a sensitivity evaluation) passes False: the fits were a third of a
        sensitivity evaluation on a config with a report.
    """
    from riskroute.engine import NonFiniteTablesError, RiskProblem

    basemap = basemap_from_config(config)  # checked before the work, drawn by the outputs
    if impact_density is None:
        impact_density = bool({"geotiff", "html", "pdf", "web"} & set(config.output.formats))
    aircraft = config.aircraft_spec()
    waypoints, samples, terrain_ground = route_over_terrain_from_config(config)
    # the discretisation estimate re-runs the route on flat ground with one raster: with
    # terrain, a shelter raster or population by time it would not compare like with like
    ground_features = (
        config.terrain is not None
        or config.shelter_path is not None
        or config.population.by_time is not None
    )
    refined = () if ground_features else refined_samples_from_config(config, waypoints, samples)
    wind, height_factor = wind_model_from_config(config)
    harm = harm_model_from_config(config)
    modes = failure_modes_from_config(config, aircraft)
    descent = descent_setup_from_config(config, aircraft)
    with (
        contextlib.ExitStack() as ground_rasters,
        population_raster_from_config(config) as population,
    ):
        terrain = (
            ground_rasters.enter_context(terrain_raster_from_config(config))
            if config.terrain is not None
            else None
        )
        shelter = (
            ground_rasters.enter_context(shelter_raster_from_config(config))
            if config.shelter_path is not None
            else None
        )
        times = ground_rasters.enter_context(population_times_from_config(config))
        if times is not None:
            population = times.rasters[0]
        problem = RiskProblem(
            samples=samples,
            descent=descent,
            wind=wind,
            population=population,
            harm=harm,
            event_rate_per_flight_hour=float(sum(m.rate_per_flight_hour for m in modes)),
            target_fatalities_per_flight_hour=config.target.fatalities_per_flight_hour,
            draws=config.simulation.draws,
            seed=config.simulation.seed,
            wind_height_factor=height_factor,
            impact_density=impact_density,
            terrain=terrain,
            terrain_elevation_m=terrain_ground,
            shelter=shelter,
            population_times=times,
            sample_spacing_m=config.route.sample_spacing_m,
            allow_coarse_spacing="route.sample_spacing_m" in config.allow_extreme,
            refined_samples=refined,
            modes=modes if config.events is not None else (),
        )
        # Inputs far outside any physical range overflow inside the engine: no numpy warnings
        # on stderr, but one line (the config's bounds should keep every run finite).
        try:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                result = run_engine(problem, progress=progress)
        except NonFiniteTablesError as exc:
            raise _tables_error(config, exc) from None
        except ParameterError as exc:
            if exc.parameter != "spacing_m":
                raise
            raise coarse_spacing_error(config, exc) from None
        _check_finite(result, config)
        sora = sora_from_config(
            config, waypoints, samples, aircraft, descent, wind, height_factor, population
        )
        population_provenance = population.provenance()
        if config.population.column is not None:  # a polygon layer, prepared
            population_provenance = polygon_layer_provenance(config, population_provenance)
        if times is not None:
            population_provenance["by_time"] = [
                {
                    "days": window.day_names,
                    "hours": list(window.hours),
                    "file": str(raster.path),
                    "sha256": raster.sha256(),
                }
                for window, raster in zip(config.population.by_time or [], times.rasters)
            ]
        ground_provenance = {
            "terrain": terrain.provenance() if terrain is not None else None,
            "shelter": shelter.provenance() if shelter is not None else None,
        }
        figures = population_figures(population, samples, result)
        impact = result.impact_density
        impact_cell_area = None if impact is None else population.cell_area_m2(impact.window)

    provenance = {
        "route": {
            "file": str(config.route_path),
            "format": waypoints.format,
            "waypoints": int(waypoints.lon.size),
            "flown_log": waypoints.timed,
            "geofences": 0 if waypoints.geofence is None else len(waypoints.geofence.fences),
            "notes": list(waypoints.notes),
            "sha256": file_sha256(config.route_path),
        },
        "population": population_provenance,
        **{key: value for key, value in ground_provenance.items() if value is not None},
        "wind": {"file": str(config.wind_path), "sha256": file_sha256(config.wind_path)}
        if config.wind_path is not None
        else None,
    }
    models = {
        "aircraft": {
            "name": aircraft.name,
            "mass_kg": aircraft.mass_kg,
            "frontal_area_m2": aircraft.frontal_area_m2,
            "width_m": aircraft.width_m,
            "max_speed_mps": aircraft.max_speed_mps,
            "drag_coefficient": {
                "mean": aircraft.drag_coefficient.mean,
                "std": aircraft.drag_coefficient.std,
            },
        },
        "descent": {
            "model": descent.model,
            "gravity_mps2": descent.gravity_mps2,
            "air_density_kgm3": descent.air_density_kgm3,
            "horizontal_speed_std_mps": descent.horizontal_speed_std_mps,
            "vertical_speed_mps": {
                "mean": descent.vertical_speed.mean,
                "std": descent.vertical_speed.std,
            },
        },
        "wind": wind.describe() | ({"height_correction": config.wind.height_correction}),
        "harm": harm.describe(),
        "modes": [mode.describe() for mode in modes],
    }
    outcome = RunOutcome(
        name=config.study_name,
        config_file=str(config.path),
        config_sha256=config.sha256,
        overrides=tuple(config.overrides),
        config=config.to_dict(),
        result=result,
        provenance=provenance,
        models=models,
        versions=software_versions(),
        waypoints=waypoints,
        impact_cell_area=impact_cell_area,
        wind=wind,
        wind_height_factor=height_factor,
        loaded_config=config,
        population_files=tuple(p.name for p in config.population_paths),
        warnings=[
            *config.warnings(),
            *((SAMPLE_ROUTE_KEYS.get(p, p), m) for p, m in result.warnings),
            *overspeed_warning(samples, aircraft.max_speed_mps),
        ],
        flown=flown_from(config, waypoints, samples),
        population_figures=figures,
        sora=sora,
        gate_failures=[reason for reason in [certified_failure(config, sora)] if reason],
        basemap=basemap,
    )
    if report_models is None:
        report_models = bool({"html", "pdf"} & set(config.output.formats))
    if report_models:
        from riskroute.pipeline.report import outcome_report_models

        outcome.report_models = outcome_report_models(outcome)
    return outcome

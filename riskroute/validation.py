"""What ``riskroute check`` checks: a config, the files it names, and the risk against the target.

:func:`validate_inputs` checks, cheaply and without the Monte Carlo engine (no numba import):

* the route is readable and not degenerate (:func:`riskroute.route.read_route` and
  :func:`riskroute.route.sample_route`, with the config's defaults);
* the population raster opens, has a CRS, and holds valid cells under every route sample and
  under a ring of points ``buffer_m`` around the route (a proxy for the ground-risk footprint;
  the engine itself refuses more than 0.1 % of a sample's impacts off the raster or on nodata);
* the wind observations file, for ``wind.model: observations``, is well-formed;
* the output folder is writable (or can be created) — checked without creating anything.

:func:`check_config` adds the risk computation (:func:`riskroute.pipeline.run_config`) and the
comparison with the target; :mod:`riskroute.outputs.checks` renders the results as text, JSON
or JUnit XML. Every config is checked; an error in one never hides the others.

Examples
--------
>>> results = [check_config("configs/brooklyn.yaml", validate_only=True)]
>>> results[0].status, exit_code(results)
('pass', 0)
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from riskroute.errors import InputError, parameters_as_config_keys
from riskroute.formatting import format_lonlat
from riskroute.outputs.check_result import CheckResult, exit_code
from riskroute.outputs.summary import round_significant

__all__ = [
    "DEFAULT_BUFFER_M",
    "CheckResult",
    "check_config",
    "check_config_task",
    "exit_code",
    "validate_inputs",
]


#: distance around the route at which the raster must still hold valid cells [m]
DEFAULT_BUFFER_M = 150.0


#: compass directions of the buffer ring [deg clockwise from north]
_RING_AZIMUTHS = np.arange(0.0, 360.0, 45.0)


# ------------------------------------------------------------------------------ validation
def _check_population(config, samples, buffer_m: float) -> str:
    """Open the raster and look up the route samples and a ring ``buffer_m`` around them."""
    from pyproj import Geod

    from riskroute.pipeline import population_raster_from_config
    from riskroute.population import check_route_on_raster

    with population_raster_from_config(config) as pop:
        check_route_on_raster(pop, samples.lon, samples.lat, samples.distance_m)
        if buffer_m > 0:
            # Thin the samples to about a third of the buffer apart: the ring stays closed.
            step = max(1, round(buffer_m / 3.0 / max(config.route.sample_spacing_m, 1e-9)))
            index = np.arange(0, samples.n, step)  # and the last sample (np.unique would
            if index[-1] != samples.n - 1:  # import numpy.ma, ≈ 20 ms of a check)
                index = np.append(index, samples.n - 1)
            lon = np.repeat(samples.lon[index], _RING_AZIMUTHS.size)
            lat = np.repeat(samples.lat[index], _RING_AZIMUTHS.size)
            azimuth = np.tile(_RING_AZIMUTHS, index.size)
            ring_lon, ring_lat, _ = Geod(ellps="WGS84").fwd(
                lon, lat, azimuth, np.full(lon.size, buffer_m)
            )
            ring_lon, ring_lat = np.asarray(ring_lon), np.asarray(ring_lat)
            ring = pop.density_at(ring_lon, ring_lat)
            c, r = pop.lonlat_to_pixel(ring_lon, ring_lat)
            off = ~pop.raster_contains_pixels(c, r)
            bad = np.isnan(ring)
            if bad.any():
                k = int(np.argmax(off)) if off.any() else int(np.argmax(bad))
                sample = int(index[k // _RING_AZIMUTHS.size])
                what = "outside the raster" if off[k] else "on nodata cells"
                hint = (
                    "use a raster that covers the route plus its impact footprint"
                    if off[k]
                    else "fill the raster, or set population.nodata: zero if nobody lives there"
                )
                raise InputError(
                    f"{int(bad.sum())} of {bad.size} points {buffer_m:g} m around the route are "
                    f"{what} (first near {samples.distance_m[sample]:.0f} m along the route); "
                    "the impact footprint "
                    f"needs population data there: {hint}",
                    file=pop.path,
                    where=format_lonlat(ring_lon[k], ring_lat[k]),
                )
        xres, yres = pop.resolution_m
        return f"population {pop.path.name} ({pop._crs_text()}, {xres:.0f}×{yres:.0f} m cells)"


def _check_ground(config, samples) -> list[str]:
    """Terrain (read while sampling the route), shelter raster under the route, every
    ``population.by_time`` raster on the route and on one grid."""
    from riskroute.pipeline import (
        population_times_from_config,
        shelter_raster_from_config,
        terrain_raster_from_config,
    )
    from riskroute.population import check_route_on_raster

    done = []
    if config.terrain is not None:
        with terrain_raster_from_config(config) as terrain:
            done.append(f"terrain {terrain.path.name} ({terrain._crs_text()})")
    if config.shelter_path is not None:
        with shelter_raster_from_config(config) as shelter:
            values = shelter.values_at(samples.lon, samples.lat)
            if np.isnan(values).any():
                i = int(np.argmax(np.isnan(values)))
                raise InputError(
                    f"no shelter value under the route at {samples.distance_m[i]:.0f} m along it "
                    "(off the raster or nodata); use a shelter raster that covers the route, or "
                    "give harm.fatality.shelter for its nodata cells",
                    file=shelter.path,
                    where=format_lonlat(samples.lon[i], samples.lat[i]),
                )
            done.append(f"shelter {shelter.path.name} ({shelter._crs_text()})")
    with population_times_from_config(config) as times:
        if times is not None:
            from riskroute.population.times import check_same_grid

            check_same_grid(times.rasters)
            for raster in times.rasters:
                check_route_on_raster(raster, samples.lon, samples.lat, samples.distance_m)
            done.append(f"population by time ({len(times.rasters)} windows)")
    return done


def _check_wind(config) -> str | None:
    if config.wind_path is None:
        return None
    from riskroute.pipeline import observed_wind_from_config

    wind = observed_wind_from_config(config)
    return f"wind {config.wind_path.name} ({len(wind)} observations)"


def validate_inputs(
    config, *, buffer_m: float = DEFAULT_BUFFER_M, output_dir: Path | None = None
) -> list[str]:
    """Check the files a loaded config names, without running the Monte Carlo.

    Parameters
    ----------
    config : riskroute.config.Config
        A loaded config.
    buffer_m : float
        Distance around the route at which the population raster must still hold valid cells
        [m]; 0 checks only the route samples.
    output_dir : Path, optional
        The output folder to check instead of ``output.dir``.

    Returns
    -------
    list of str
        One short description per input checked.

    Raises
    ------
    InputError
        The first bad input, as one line naming the file and the place in it.
    """
    validated = [f"config {config.path.name}"]
    from riskroute.pipeline import route_samples_from_config  # no engine import (numba) there

    waypoints, samples = route_samples_from_config(config)
    validated.append(
        f"route {config.route_path.name} ({waypoints.lon.size} waypoints, "
        f"{samples.total_length_m / 1000:.2f} km, "
        f"{samples.n} samples)"
    )
    validated.append(_check_population(config, samples, buffer_m))
    wind = _check_wind(config)
    if wind:
        validated.append(wind)
    validated += _check_ground(config, samples)
    from riskroute.outputs.staging import check_writable_dir

    directory = output_dir if output_dir is not None else config.output_dir
    where = "--out" if output_dir is not None else "output.dir"
    with parameters_as_config_keys({"directory": where}, config.path):
        check_writable_dir(directory)
    validated.append(f"output {directory}")
    return validated


# ------------------------------------------------------------------------------ checking
def check_config(
    path: str | os.PathLike[str],
    overrides: Sequence[str] = (),
    *,
    validate_only: bool = False,
    write_outputs: bool = False,
    output_dir: Path | None = None,
    buffer_m: float = DEFAULT_BUFFER_M,
    debug: bool = False,
    inputs_under: Path | None = None,
) -> CheckResult:
    """Validate one config, and unless ``validate_only`` compute its risk against the target.

    Parameters
    ----------
    path : str or PathLike
        The config file.
    overrides : sequence of str
        ``KEY=VALUE`` overrides (``--set``).
    validate_only : bool
        Only validate the config and its inputs (fast; the engine is not imported).
    write_outputs : bool
        Also write the config's ``output.formats`` (into ``output_dir`` or ``output.dir``).
    output_dir : Path, optional
        Where to write outputs instead of ``output.dir``.
    buffer_m : float
        See :func:`validate_inputs`.
    debug : bool
        Let unexpected exceptions propagate (with their traceback) instead of reporting them.
    inputs_under : Path, optional
        Refuse inputs outside this folder (``--inputs-under``, :func:`load_config`).

    Returns
    -------
    CheckResult
        Never raises for bad input: an :class:`InputError` becomes status ``invalid``.
    """
    from riskroute.config import load_config

    start = time.perf_counter()
    shown = str(path)
    result = CheckResult(config=shown, status="invalid", message="", validate_only=validate_only)
    try:
        config = load_config(path, overrides, inputs_under=inputs_under)
        result.name = config.study_name
        result.target = config.target.fatalities_per_flight_hour
        result.validated = validate_inputs(config, buffer_m=buffer_m, output_dir=output_dir)
        if validate_only:
            result.status = "pass"
            result.message = "inputs valid: " + "; ".join(result.validated[1:])
        else:
            from riskroute.pipeline import run_config, sora_gates

            if write_outputs:
                from riskroute.outputs import refuse_run_outputs_replacing_inputs

                refuse_run_outputs_replacing_inputs(
                    config,
                    output_dir if output_dir is not None else config.output_dir,
                    config.output.formats,
                    "--out" if output_dir is not None else "output.dir",
                )
            outcome = run_config(
                config,
                impact_density=None if write_outputs else False,
                report_models=None if write_outputs else False,
            )
            risk = outcome.result
            low, high = risk.fatalities_per_flight_hour_ci95
            result.fatalities_per_flight_hour = round_significant(risk.fatalities_per_flight_hour)
            result.ci95 = [round_significant(low), round_significant(high)]
            result.expected_fatalities_per_flight = round_significant(
                risk.expected_fatalities_per_flight
            )
            result.target = risk.target_fatalities_per_flight_hour
            result.verdict = outcome.verdict
            result.status = "pass" if outcome.verdict == "pass" else "fail"
            relation = "<=" if risk.verdict == "pass" else ">"
            ratio = risk.fatalities_per_flight_hour / result.target
            error = risk.discretisation_error_per_flight_hour
            result.message = (
                f"{risk.fatalities_per_flight_hour:.3g} fatalities per flight hour "
                f"(Monte Carlo 95 % CI {low:.3g} to {high:.3g}"
                + (f"; discretisation ± {error:.2g}" if error is not None else "")
                + f") {relation} target {result.target:.3g} ({ratio:.2g} x target)"
                + "".join(f"; warning: {key}: {text}" for key, text in outcome.warnings or [])
            )
            if outcome.sora is not None:
                result.sora = outcome.sora.summary()
                gates = sora_gates(config, outcome.sora)
                if gates:
                    result.status = "fail"
                    result.message += "; SORA: " + "; ".join(gates)
                else:
                    grc, sail = outcome.sora.final_grc, outcome.sora.sail_label
                    result.message += (
                        f"; SORA final GRC {grc}, SAIL {sail}"
                        if sail is not None
                        else "; SORA: outside the specific category (certified; no SAIL)"
                        if grc is None or grc > 7
                        else "; SORA: no SAIL"
                    )
            if write_outputs:
                from riskroute.outputs import write_outputs as write

                written = write(
                    outcome,
                    output_dir if output_dir is not None else config.output_dir,
                    config.output.formats,
                    config_file=config.path,
                )
                result.written = [str(p) for p in written]
    except InputError as exc:
        result.status, result.message = "invalid", exc.one_line()
    except (ValueError, OSError) as exc:
        if debug:
            raise
        result.status, result.message = "invalid", " ".join(str(exc).split()) or type(exc).__name__
    except Exception as exc:
        if debug:
            raise
        result.status = "invalid"
        detail = " ".join(str(exc).split())
        result.message = f"internal error ({type(exc).__name__}: {detail}); rerun with --debug"
    result.duration_s = time.perf_counter() - start
    return result


def check_config_task(
    path: str | os.PathLike[str],
    overrides: Sequence[str],
    validate_only: bool,
    write_outputs: bool,
    output_dir: Path | None,
    buffer_m: float,
    debug: bool,
    inputs_under: Path | None = None,
) -> CheckResult:
    """:func:`check_config` with positional arguments: one Dask task of ``check --scheduler``."""
    return check_config(
        path,
        overrides,
        validate_only=validate_only,
        write_outputs=write_outputs,
        output_dir=output_dir,
        buffer_m=buffer_m,
        debug=debug,
        inputs_under=inputs_under,
    )

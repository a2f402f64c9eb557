"""The glide and parachute modes' harm compiled into the geometry loop (docs/model.md §14.4):
``harm_point`` from ``HarmModel.point_terms`` gives the numpy harm model's A_c·P_F to a few ulp
(the same formulas with fewer transcendental functions), the engine takes it where the models
have point terms and the numpy model otherwise, with the same result to 1e-13."""

from __future__ import annotations

import numpy as np
import pytest

from riskroute.aircraft import get_preset
from riskroute.distributions import Normal
from riskroute.engine import RiskProblem, compute_route_risk
from riskroute.engine._mode_kernels import harm_point, point_constants
from riskroute.engine.modes import GlideMode
from riskroute.harm import (
    DalamagkidisFatality,
    FixedFatality,
    HarmModel,
    JarusCriticalArea,
    LethalArea,
)
from riskroute.population import PopulationRaster
from riskroute.route import Waypoints, sample_route
from riskroute.wind import ConstantWind

from helpers import write_utm_raster

rng = np.random.default_rng(4)
SPEED = np.concatenate([rng.uniform(0, 60, 20000), [0.0, 1e-150, 1e-300, 80.0]])
ANGLE = np.concatenate([rng.uniform(0, np.pi / 2, 20000), [0.0, np.pi / 2, 1e-9, 0.7]])


def _compiled(harm, speed, angle, width):
    terms = np.asarray(harm.point_terms(mass_kg=3.0, width_m=width))
    constants = point_constants(terms)
    # the velocity's components from the angle: down / horizontal = tan θ to an ulp
    return np.array(
        [
            harm_point(v, v * np.sin(a), v * np.cos(a), terms, constants)
            for v, a in zip(speed, angle, strict=True)
        ]
    )


@pytest.mark.parametrize("width", [1.718, 0.5, 45.0])
@pytest.mark.parametrize("shelter", [0.1, 0.25, 0.5, 0.7, 1.0])  # 0.25, 0.5: P_F without exp
def test_harm_point_equals_the_numpy_harm_model(width, shelter):
    harm = HarmModel(JarusCriticalArea(g=9.82), DalamagkidisFatality(1.0e5, 34.0, shelter))
    compiled = _compiled(harm, SPEED, ANGLE, width)
    numpy = harm.expected_casualty_area(SPEED, ANGLE, mass_kg=3.0, width_m=width)
    # atol: at 1e-300 m/s the numpy model's E underflows to 0 (P_F = 0), the compiled P_F for
    # p_s = 0.5 is the true ~1e-301
    np.testing.assert_allclose(compiled, numpy, rtol=1e-13, atol=1e-290)
    assert np.all(compiled[SPEED == 0.0] == 0.0)


def test_harm_point_of_a_vertical_and_a_horizontal_impact():
    """The ends of the quarter turn: no horizontal speed (θ = 90°, tan θ infinite) and no
    vertical speed (θ = 0, raised to the JARUS lower angle)."""
    harm = HarmModel(JarusCriticalArea(g=9.82), DalamagkidisFatality(1.0e5, 34.0, 0.5))
    terms = np.asarray(harm.point_terms(mass_kg=3.0, width_m=1.718))
    constants = point_constants(terms)
    for down, horizontal, angle in [(20.0, 0.0, np.pi / 2), (0.0, 20.0, 0.0)]:
        want = harm.expected_casualty_area(
            np.array([20.0]), np.array([angle]), mass_kg=3.0, width_m=1.718
        )
        got = harm_point(20.0, down, horizontal, terms, constants)
        np.testing.assert_allclose(got, want[0], rtol=1e-13)


def test_harm_point_refuses_an_upward_or_unknown_velocity():
    harm = HarmModel(JarusCriticalArea(), DalamagkidisFatality(1.0e5, 34.0, 0.5))
    terms = np.asarray(harm.point_terms(mass_kg=3.0, width_m=1.0))
    constants = point_constants(terms)
    assert np.isnan(harm_point(10.0, -0.1, 10.0, terms, constants))
    assert np.isnan(harm_point(10.0, np.nan, 10.0, terms, constants))


def test_only_the_jarus_area_with_dalamagkidis_has_point_terms():
    kwargs = {"mass_kg": 3.0, "width_m": 1.0}
    assert HarmModel(JarusCriticalArea(), FixedFatality(0.5)).point_terms(**kwargs) is None
    assert (
        HarmModel(LethalArea(), DalamagkidisFatality(1e5, 34.0, 0.5)).point_terms(**kwargs) is None
    )


def test_the_engine_gives_the_same_glide_risk_with_the_compiled_and_the_numpy_harm(
    tmp_path, monkeypatch
):
    density = rng.uniform(100, 20000, size=(300, 300))
    grid = write_utm_raster(tmp_path / "pop.tif", density, cell_m=20.0)  # ±3 km
    lon, lat = grid.lonlat(grid.x0 + np.array([-300.0, 300.0]), grid.y0 + np.array([0.0, 80.0]))
    samples = sample_route(
        Waypoints(lon, lat, np.array([50.0, 80.0]), np.array([15.0, 19.0])),
        10.0,
        default_altitude_m=np.nan,
        default_speed_mps=np.nan,
    )
    talon = get_preset("talon")
    glide = GlideMode(1e-3, talon, Normal(10.0, 1.5), Normal(16.0, 2.0), 20.0)
    harm = HarmModel(JarusCriticalArea(g=9.82), DalamagkidisFatality(1.0e5, 34.0, 0.5))

    def run():
        with PopulationRaster.open(grid.path, units="people_per_km2") as pop:
            problem = RiskProblem(
                samples=samples,
                descent=None,
                wind=ConstantWind(5.0, 250.0),
                population=pop,
                harm=harm,
                event_rate_per_flight_hour=1e-3,
                draws=3000,
                seed=2,
                modes=(glide,),
            )
            return compute_route_risk(problem)

    compiled = run()
    monkeypatch.setattr(HarmModel, "point_terms", lambda self, **kw: None)
    numpy = run()
    np.testing.assert_allclose(
        compiled.fatalities_per_event, numpy.fatalities_per_event, rtol=1e-13
    )
    np.testing.assert_allclose(compiled.draw_totals, numpy.draw_totals, rtol=1e-13)
    assert compiled.fatalities_per_flight_hour > 0


def test_harm_point_around_the_speed_where_the_slide_term_starts():
    """The slide term is skipped where 0.8 v_h cannot exceed the least slide speed: at and
    around that horizontal speed the compiled harm is still the numpy model's."""
    harm = HarmModel(JarusCriticalArea(g=9.82), DalamagkidisFatality(1.0e5, 34.0, 0.5))
    terms = np.asarray(harm.point_terms(mass_kg=3.0, width_m=1.718))
    assert terms[1] == 1.0  # this aircraft slides
    edge = terms[5] / 0.8
    horizontal = edge * (1.0 + np.array([-1e-3, -1e-9, -1e-12, 0.0, 1e-12, 1e-9, 1e-3]))
    for down in (0.01, 0.5, 3.0):  # θ below the knee of the restitution line (the slide's case)
        speed = np.hypot(horizontal, down)
        angle = np.arctan2(down, horizontal)
        compiled = _compiled(harm, speed, angle, 1.718)
        numpy = harm.expected_casualty_area(speed, angle, mass_kg=3.0, width_m=1.718)
        np.testing.assert_allclose(compiled, numpy, rtol=1e-13)

"""compute_route_risk refuses descent and harm tables that are not finite, naming the inputs (not
the population raster)."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import write_utm_raster


def _library_run(tmp_path: Path, *, aircraft: dict | None = None, harm=None, ground=None):
    """A 100 m route over a uniform raster; ``ground`` ``"shelter"`` adds a constant shelter
    raster, ``"terrain"`` a flat DEM (the ground step, whose tables are its own)."""
    import contextlib
    import dataclasses

    import numpy as np

    from riskroute.aircraft import get_preset
    from riskroute.distributions import Normal
    from riskroute.engine import DescentSetup, RiskProblem, compute_route_risk
    from riskroute.ground import ShelterRaster, TerrainRaster
    from riskroute.harm import DalamagkidisFatality, HarmModel, JarusCriticalArea
    from riskroute.population import PopulationRaster
    from riskroute.route import Waypoints, sample_route
    from riskroute.wind import NoWind

    raster = tmp_path / "p.tif"
    write_utm_raster(raster, np.full((60, 60), 1000.0), cell_m=10.0, lon=-73.99, lat=40.70)
    waypoints = Waypoints(
        np.array([-73.99, -73.99]),
        np.array([40.6995, 40.7005]),
        np.array([50.0, 50.0]),
        np.array([12.0, 12.0]),
    )
    samples = sample_route(waypoints, 10.0, default_altitude_m=None, default_speed_mps=None)
    setup = DescentSetup(
        dataclasses.replace(get_preset("talon"), **(aircraft or {})), 1.73, Normal(0.0, 2.0)
    )
    harm = harm or HarmModel(JarusCriticalArea(g=9.82), DalamagkidisFatality(1.0e5, 34.0, 0.5))
    with contextlib.ExitStack() as stack:
        pop = stack.enter_context(PopulationRaster.open(raster, units="people_per_km2"))
        extra = {}
        if ground == "shelter":
            write_utm_raster(
                tmp_path / "s.tif", np.full((60, 60), 0.5), cell_m=10.0, lon=-73.99, lat=40.70
            )
            extra["shelter"] = stack.enter_context(ShelterRaster.open(tmp_path / "s.tif"))
        elif ground == "terrain":
            write_utm_raster(
                tmp_path / "t.tif", np.full((60, 60), 20.0), cell_m=10.0, lon=-73.99, lat=40.70
            )
            extra["terrain"] = stack.enter_context(TerrainRaster.open(tmp_path / "t.tif"))
        return compute_route_risk(
            RiskProblem(
                samples=samples,
                descent=setup,
                wind=NoWind(),
                population=pop,
                harm=harm,
                event_rate_per_flight_hour=1e-3,
                draws=500,
                seed=1,
                **extra,
            )
        )


@pytest.mark.parametrize(
    "aircraft, words",
    [
        ({"mass_kg": 1e-300}, ("impact distance", "mass_kg 1e-300")),
        ({"frontal_area_m2": 1e300}, ("impact distance", "frontal_area_m2 1e+300")),
    ],
    ids=["tiny-mass", "huge-area"],
)
def test_compute_risk_refuses_non_finite_descent_tables(
    tmp_path: Path, aircraft: dict, words
) -> None:
    """Not "impacts leave the population raster": the descent inputs are named."""
    from riskroute.engine import NonFiniteTablesError
    from riskroute.errors import InputError

    with pytest.raises(ValueError) as info:
        _library_run(tmp_path, aircraft=aircraft)
    assert isinstance(info.value, NonFiniteTablesError) and info.value.table == "distance"
    assert not isinstance(info.value, InputError)
    for word in words:
        assert word in str(info.value)
    assert "raster" not in str(info.value)


@pytest.mark.parametrize("area", [1e39, 3.2e38], ids=["overflows-float32", "above-3e38"])
def test_compute_risk_refuses_harm_tables_beyond_float32(tmp_path: Path, area: float) -> None:
    from riskroute.engine import NonFiniteTablesError
    from riskroute.harm import FixedCriticalArea, FixedFatality, HarmModel

    with pytest.raises(NonFiniteTablesError, match="expected casualty area") as info:
        _library_run(tmp_path, harm=HarmModel(FixedCriticalArea(area), FixedFatality(1.0)))
    assert info.value.table == "harm"


def test_compute_risk_valid_input_still_runs(tmp_path: Path) -> None:
    result = _library_run(tmp_path)
    assert 0 < result.fatalities_per_flight_hour < 1e-3


@pytest.mark.parametrize("ground", ["shelter", "terrain"])
def test_the_ground_step_refuses_non_finite_tables_alike(tmp_path: Path, ground: str) -> None:
    """With a ground step the run builds its tables, not the compact ones (with terrain it checks
    the terrain's reach first): either way the same error names the descent inputs, not a raster."""
    from riskroute.engine import NonFiniteTablesError
    from riskroute.harm import FixedCriticalArea, FixedFatality, HarmModel

    with pytest.raises(NonFiniteTablesError) as info:
        _library_run(tmp_path, aircraft={"mass_kg": 1e-300}, ground=ground)
    assert info.value.table == "distance" and "mass_kg 1e-300" in str(info.value)
    assert "raster" not in str(info.value)
    assert info.value.speed_mps == 12.0 and info.value.altitude_m == 50.0
    with pytest.raises(NonFiniteTablesError, match="expected casualty area") as info:
        _library_run(
            tmp_path, harm=HarmModel(FixedCriticalArea(1e39), FixedFatality(1.0)), ground=ground
        )
    assert info.value.table == "harm"
    assert 0 < _library_run(tmp_path, ground=ground).fatalities_per_flight_hour < 1e-3

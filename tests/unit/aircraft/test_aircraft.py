"""Aircraft specs and the packaged presets (paper Table 1, variance notation)."""

from __future__ import annotations

import dataclasses
import math

import pytest
import yaml

from riskroute.aircraft import (
    PRESETS,
    AircraftSpec,
    get_preset,
    load_presets,
    normal_from_mapping,
    preset_names,
)
from riskroute.distributions import Normal

from helpers import REPO


def make_spec(**changes):
    fields = dict(
        name="test",
        mass_kg=2.0,
        frontal_area_m2=0.05,
        width_m=0.8,
        max_speed_mps=20.0,
        drag_coefficient=Normal(0.8, 0.1),
        horizontal_speed=Normal(12.0, 1.0),
        vertical_speed=Normal(0.0, 1.0),
    )
    fields.update(changes)
    return AircraftSpec(**fields)


def test_presets_are_the_papers_table_1_with_std_from_variance():
    assert preset_names() == ["phantom4", "talon"]
    talon = get_preset("talon")
    assert talon.mass_kg == 3.75 and talon.frontal_area_m2 == 0.1
    # N(0.9, 0.2) in variance notation -> std sqrt(0.2) = 0.447..., N(18, 3) -> 1.732...
    assert talon.drag_coefficient == Normal(0.9, math.sqrt(0.2))
    assert talon.horizontal_speed.std == pytest.approx(1.7320508, abs=1e-6)
    assert talon.vertical_speed == Normal(0.0, 2.0)
    assert talon.width_m == 1.718
    p4 = get_preset("Phantom4")  # case-insensitive
    assert (p4.mass_kg, p4.frontal_area_m2, p4.width_m, p4.max_speed_mps) == (1.4, 0.02, 0.35, 20.0)
    assert p4.drag_coefficient.std == pytest.approx(0.4472136, abs=1e-6)
    assert p4.horizontal_speed == Normal(10.0, math.sqrt(3.0))
    assert p4.vertical_speed == Normal(0.0, math.sqrt(2.0))
    assert all(spec.source for spec in PRESETS.values())


def test_yaml_records_the_papers_variances():
    from importlib import resources

    raw = yaml.safe_load(resources.files("riskroute").joinpath("data/aircraft.yaml").read_text())
    assert raw["aircraft"]["talon"]["drag_coefficient"] == {"mean": 0.9, "variance": 0.2}
    assert raw["aircraft"]["phantom4"]["vertical_speed"] == {"mean": 0.0, "variance": 2.0}


def test_unknown_preset_lists_the_names():
    with pytest.raises(KeyError) as info:
        get_preset("cessna")
    assert "phantom4" in str(info.value) and "talon" in str(info.value)


@pytest.mark.parametrize(
    "field, value",
    [
        ("mass_kg", 0.0),
        ("mass_kg", -1.0),
        ("frontal_area_m2", 0.0),
        ("width_m", -0.1),
        ("max_speed_mps", float("nan")),
        ("mass_kg", "heavy"),
        ("vertical_speed", (0.0, -1.0)),
        ("drag_coefficient", {"mean": 0.5, "variance": -0.1}),
        ("drag_coefficient", {"mean": -0.5, "std": 0.0}),  # C_D > 0 impossible
        ("horizontal_speed", {"mean": 10.0}),
    ],
)
def test_invalid_fields_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        make_spec(**{field: value})


def test_distribution_forms_are_equivalent():
    assert normal_from_mapping({"mean": 1.0, "variance": 4.0}) == Normal(1.0, 2.0)
    assert normal_from_mapping({"mean": 1.0, "std": 2.0}) == Normal(1.0, 2.0)
    assert normal_from_mapping((1.0, 2.0)) == Normal(1.0, 2.0)
    with pytest.raises(ValueError, match="exactly one"):
        normal_from_mapping({"mean": 1.0, "std": 2.0, "variance": 4.0}, "x")


def test_with_overrides_replaces_validates_and_ignores_none():
    talon = get_preset("talon")
    heavier = talon.with_overrides(mass_kg=5.0, horizontal_speed=(20.0, 2.0), width_m=None)
    assert heavier.mass_kg == 5.0 and heavier.horizontal_speed == Normal(20.0, 2.0)
    assert heavier.width_m == talon.width_m and talon.mass_kg == 3.75  # original untouched
    with pytest.raises(ValueError, match="mass_kg"):
        talon.with_overrides(mass_kg=-1)
    with pytest.raises(ValueError, match="unknown"):
        talon.with_overrides(wingspan=2.0)


def test_spec_is_frozen_and_round_trips_through_as_dict():
    spec = make_spec()
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.mass_kg = 3.0  # type: ignore[misc]
    data = spec.as_dict()
    name = data.pop("name")
    assert AircraftSpec.from_mapping(name, data) == spec


def test_load_presets_reports_missing_fields():
    with pytest.raises(ValueError, match=r"missing.*mass_kg"):
        load_presets("aircraft:\n  x:\n    frontal_area_m2: 1\n")


def test_terminal_speed_matches_hand_value():
    talon = get_preset("talon")
    c = 0.5 * 1.3 * 0.1 * 0.9
    assert talon.drag_factor_mean() == pytest.approx(c)
    assert talon.terminal_speed_mean() == pytest.approx(math.sqrt(3.75 * 9.82 / c))


def test_presets_read_by_libyaml_as_by_the_pure_python_loader():
    from riskroute.aircraft import _safe_load

    text = (REPO / "riskroute" / "data" / "aircraft.yaml").read_text("utf-8")
    assert _safe_load(text) == yaml.safe_load(text)
    # a text libyaml refuses is read again by the pure-Python loader: its error, its marks
    bad = "aircraft:\n  x: [1, 2\n"
    with pytest.raises(yaml.YAMLError) as caught:
        _safe_load(bad)
    with pytest.raises(yaml.YAMLError) as pure:
        yaml.safe_load(bad)
    assert str(caught.value) == str(pure.value)

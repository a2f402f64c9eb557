"""Numbers do not move by accident: every bundled config (and its map), both descent presets against
``tests/golden/`` field by field (exact for integers and strings, 1e-12 relative for floats; only
the software versions may differ). A change that moves them on purpose reruns
``scripts/update_golden.py`` and says why."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from golden import (
    GOLDEN,
    REPO,
    csv_rows,
    descent_args,
    differences,
    map_configs,
    run_config_outputs,
    run_descent_json,
    run_map_summary,
)

CONFIGS = sorted((REPO / "configs").glob("*.yaml"))


def test_every_bundled_config_has_golden_numbers():
    assert CONFIGS, "no bundled configs"
    assert {c.stem for c in CONFIGS} == {
        p.name.split(".")[0] for p in GOLDEN.glob("*.summary.json")
    }


@pytest.mark.parametrize("config", CONFIGS, ids=[c.stem for c in CONFIGS])
def test_bundled_config_numbers_unchanged(config: Path, tmp_path: Path):
    summary, samples = run_config_outputs(config, tmp_path / "out")
    expected = json.loads((GOLDEN / f"{config.stem}.summary.json").read_text())
    assert differences(expected, summary, "summary") == []
    expected_rows = csv_rows((GOLDEN / f"{config.stem}.samples.csv").read_text())
    assert differences(expected_rows, csv_rows(samples), "samples") == []


MAP_CONFIGS = map_configs(CONFIGS)


def test_every_bundled_map_has_golden_numbers():
    assert MAP_CONFIGS, "no bundled config with a map"
    assert {c.stem for c in MAP_CONFIGS} == {
        p.name.split(".")[0] for p in GOLDEN.glob("*.map_summary.json")
    }


@pytest.mark.parametrize("config", MAP_CONFIGS, ids=[c.stem for c in MAP_CONFIGS])
def test_bundled_map_numbers_unchanged(config: Path, tmp_path: Path):
    expected = json.loads((GOLDEN / f"{config.stem}.map_summary.json").read_text())
    summary = run_map_summary(config, tmp_path / "map")
    assert differences(expected, summary, "map") == []
    text = json.dumps(summary)
    assert str(REPO) not in text and str(tmp_path) not in text  # paths relative to the config


@pytest.mark.parametrize("preset", sorted(descent_args))
def test_descent_json_unchanged(preset: str):
    expected = json.loads((GOLDEN / f"descent_{preset}.json").read_text())
    assert differences(expected, json.loads(run_descent_json(preset)), "descent") == []


def test_the_comparison_catches_a_moved_number():
    assert differences({"a": 1.0, "b": [1, "x"]}, {"a": 1.0 + 1e-11, "b": [1, "x"]}) == [
        ".a: 1.00000000001, expected 1.0"
    ]
    assert differences({"a": 1}, {"a": 1.0}) != []
    assert differences({"a": "x"}, {"a": "y"}) != []

"""The golden numbers: how they are produced and compared (see ``scripts/update_golden.py``).

The bundled configs' ``summary.json`` and ``samples.csv`` at their own seeds, the
``map_summary.json`` of those with a ``map:`` section, and ``riskroute descent --json --fit`` for
both presets, are stored under ``tests/golden/``. A change that moves
any of them must do so on purpose and rewrite them with the script.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from click.testing import CliRunner

from riskroute.cli import main

REPO = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).resolve().parent / "golden"

#: Fields that may differ between two correct runs: the versions of the software.
VOLATILE = {"riskroute_version", "software"}

descent_args = {
    "talon": ["descent", "--aircraft", "talon", "--altitude", "20,50,100,200", "--json", "--fit"],
    "phantom4": [
        "descent",
        "--aircraft",
        "phantom4",
        "--altitude",
        "20,50,100,200",
        "--json",
        "--fit",
    ],
    # every failure mode of the bundled multi-mode config (docs/model.md §14)
    "talon_modes": [
        "descent",
        "--config",
        str(Path(__file__).resolve().parents[1] / "configs" / "talon_modes.yaml"),
        "--altitude",
        "30,60,120",
        "--draws",
        "4000",
        "--json",
    ],
}


def run_config_outputs(config: Path, out: Path) -> tuple[dict[str, Any], str]:
    """``riskroute run CONFIG --out OUT`` in-process: the summary (less VOLATILE), samples.csv."""
    result = CliRunner().invoke(main, ["run", str(config), "--out", str(out), "--quiet"])
    if result.exit_code != 0:
        raise RuntimeError(f"riskroute run {config} failed: {result.output}")
    summary = json.loads((out / "summary.json").read_text())
    for key in VOLATILE:
        summary.pop(key, None)
    return summary, (out / "samples.csv").read_text()


def map_configs(configs: list[Path]) -> list[Path]:
    """The configs with a ``map:`` section (their map is held too)."""
    return [
        c for c in configs if any(line.startswith("map:") for line in c.read_text().splitlines())
    ]


def run_map_summary(config: Path, out: Path) -> dict[str, Any]:
    """``riskroute map CONFIG --out OUT`` in-process: map_summary.json less VOLATILE and its
    timings."""
    result = CliRunner().invoke(main, ["map", str(config), "--out", str(out), "--quiet"])
    if result.exit_code != 0:
        raise RuntimeError(f"riskroute map {config} failed: {result.output}")
    summary = json.loads((out / "map_summary.json").read_text())
    for key in (*VOLATILE, "timings_s"):
        summary.pop(key, None)
    return summary


def run_descent_json(preset: str) -> str:
    result = CliRunner().invoke(main, descent_args[preset])
    if result.exit_code != 0:
        raise RuntimeError(f"riskroute descent {preset} failed: {result.output}")
    return result.output


def differences(expected: Any, actual: Any, where: str = "", rel: float = 1e-12) -> list[str]:
    """Field-by-field differences: exact for strings, integers and booleans, ``rel`` for floats."""
    out: list[str] = []
    if isinstance(expected, dict) and isinstance(actual, dict):
        for key in sorted(set(expected) | set(actual)):
            if key not in actual:
                out.append(f"{where}.{key}: missing")
            elif key not in expected:
                out.append(f"{where}.{key}: new field")
            else:
                out += differences(expected[key], actual[key], f"{where}.{key}", rel)
    elif isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            out.append(f"{where}: {len(actual)} items, expected {len(expected)}")
        else:
            for i, (e, a) in enumerate(zip(expected, actual)):
                out += differences(e, a, f"{where}[{i}]", rel)
    elif isinstance(expected, float) and type(actual) is float:
        if not math.isclose(expected, actual, rel_tol=rel, abs_tol=0.0) and not (
            math.isnan(expected) and math.isnan(actual)
        ):
            out.append(f"{where}: {actual!r}, expected {expected!r}")
    elif type(expected) is not type(actual) or expected != actual:
        out.append(f"{where}: {actual!r}, expected {expected!r}")
    return out


def csv_rows(text: str) -> list[dict[str, Any]]:
    """samples.csv as a list of rows, numbers parsed (ints stay ints)."""
    import csv
    import io

    def parse(value: str) -> Any:
        for kind in (int, float):
            try:
                return kind(value)
            except ValueError:
                pass
        return value

    return [{k: parse(v) for k, v in row.items()} for row in csv.DictReader(io.StringIO(text))]

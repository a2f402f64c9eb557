"""Rewrite the golden numbers that ``tests/contracts/test_golden_numbers.py`` holds the product to.

Run it only in a change that moves the numbers on purpose, and say in the commit and the issue note
which numbers moved, by how much and why::

    python scripts/update_golden.py

It runs every bundled config (``configs/*.yaml``) at its own seed (and ``riskroute map`` for
those with a ``map:`` section), ``riskroute descent --json --fit`` for both aircraft presets and
``riskroute descent --config configs/talon_modes.yaml``, and writes what they print or write to
``tests/golden/``.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

from golden import (  # noqa: E402
    GOLDEN,
    descent_args,
    map_configs,
    run_config_outputs,
    run_descent_json,
    run_map_summary,
)


def main() -> None:
    GOLDEN.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for config in sorted((REPO / "configs").glob("*.yaml")):
            summary, samples = run_config_outputs(config, Path(tmp) / config.stem)
            (GOLDEN / f"{config.stem}.summary.json").write_text(
                json.dumps(summary, indent=1) + "\n"
            )
            (GOLDEN / f"{config.stem}.samples.csv").write_text(samples)
            print(f"wrote golden numbers of {config.name}")
        for config in map_configs(sorted((REPO / "configs").glob("*.yaml"))):
            summary = run_map_summary(config, Path(tmp) / f"{config.stem}_map")
            (GOLDEN / f"{config.stem}.map_summary.json").write_text(
                json.dumps(summary, indent=1) + "\n"
            )
            print(f"wrote golden map of {config.name}")
    for preset in descent_args:
        (GOLDEN / f"descent_{preset}.json").write_text(run_descent_json(preset))
        print(f"wrote golden descent of {preset}")


if __name__ == "__main__":
    main()

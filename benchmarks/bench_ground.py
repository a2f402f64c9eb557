"""Cost of the ground step (docs/model.md §12) on the bundled Jacksboro config, as ratios to its
twins measured in the same run, with issue 29's targets.

Twins of ``configs/jacksboro_terrain.yaml`` (845 samples, the same draws):

* ``bare``: none of terrain, shelter raster, population by time (the day raster, constant
  shelter 0.5, heights above ground);
* ``flat``: the shelter raster and population by time (the 168-hour sweep), no terrain;
* ``full``: the config as bundled (terrain, shelter raster, population by time);

plus the intermediate variants (terrain alone, shelter alone, …) for the split. Each variant's
time is the best of ``--repeats``. Two measures:

* default, in one process: ``run_config`` (route, rasters, engine; no output files), with the
  engine's split of the fastest run (``RiskResult.extras["timings_s"]``: the ground step's
  tables, its kernel rows, the route loop's passes) [s];
* ``--cli``: issue 29's measure, "compute" = the wall time of ``riskroute run`` less that of
  ``riskroute check --validate-only`` of the same config and overrides (subprocesses, the
  config's output formats written into a temporary folder).

Targets (issue 29): full ≤ 3× bare and ≤ 1.5× flat.

    python benchmarks/bench_ground.py [--draws 10000] [--repeats 2] [--cli]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from timing import best_of

from riskroute.config import load_config
from riskroute.pipeline import run_config

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "configs" / "jacksboro_terrain.yaml"
DAY = "[{file: ../data/jacksboro_population_day.tif, days: all, hours: [0, 24]}]"
NO_TERRAIN = ["terrain=null", "route.altitude_reference=agl"]
NO_SHELTER = ["harm.fatality.shelter=0.5", "harm.fatality.shelter_file=null"]
VARIANTS = {
    "bare": [*NO_TERRAIN, *NO_SHELTER, f"population.by_time={DAY}"],
    "flat": NO_TERRAIN,
    "full": [],
    "terrain alone": [*NO_SHELTER, f"population.by_time={DAY}"],
    "shelter alone": [*NO_TERRAIN, f"population.by_time={DAY}"],
    "terrain+shelter": [f"population.by_time={DAY}"],
    "full, one departure": ["flight.departure=2026-06-02T10:00:00-05:00"],
}
#: (variant, baseline, largest ratio) of issue 29
TARGETS = [("full", "bare", 3.0), ("full", "flat", 1.5)]


def _cli_seconds(overrides: list[str], repeats: int) -> float:
    """Issue 29's "compute": best ``riskroute run`` wall less best ``check --validate-only``."""
    sets = [arg for item in overrides for arg in ("--set", item)]
    base = [sys.executable, "-m", "riskroute"]
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as tmp:
        run = [*base, "run", str(CONFIG), *sets, "--quiet", "--out", tmp]
        check = [*base, "check", "--validate-only", str(CONFIG), *sets]

        def wall(cmd: list[str]) -> float:
            start = time.perf_counter()
            subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
            return time.perf_counter() - start

        wall(run)  # warm: numba's cache, the OS file cache
        best_run = min(wall(run) for _ in range(repeats))
        best_check = min(wall(check) for _ in range(repeats))
    return best_run - best_check


def fastest_run(overrides: list[str], repeats: int) -> tuple[float, dict[str, float]]:
    """Best ``run_config`` wall time [s] of the config with ``overrides`` (after a warm-up run)
    and the engine's split of that fastest run (``RiskResult.extras["timings_s"]``)."""
    config = load_config(CONFIG, overrides=overrides)
    runs: list = []

    def run() -> None:
        start = time.perf_counter()
        result = run_config(config, impact_density=False).result
        runs.append((time.perf_counter() - start, result))

    best = best_of(run, repeats)
    fastest = min(runs[1:], key=lambda r: r[0])[1]  # runs[0]: best_of's warm-up
    return best, dict(fastest.extras.get("timings_s", {}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--draws", type=int, default=10000)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--cli", action="store_true", help="issue 29's subprocess measure")
    parser.add_argument("--only-targets", action="store_true", help="bare, flat and full only")
    args = parser.parse_args()
    names = ["bare", "flat", "full"] if args.only_targets else list(VARIANTS)
    load = os.getloadavg()
    print(
        f"[ground] {CONFIG.name}, {args.draws} draws, best of {args.repeats}, "
        f"{'CLI compute (run - check --validate-only)' if args.cli else 'run_config in-process'}"
        f"; load {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    )
    times = {}
    for name in names:
        overrides = [*VARIANTS[name], f"simulation.draws={args.draws}"]
        if args.cli:
            times[name] = _cli_seconds(overrides, args.repeats)
        else:
            times[name], stages = fastest_run(overrides, args.repeats)
        split = ""
        if not args.cli:
            split = "   engine: " + ", ".join(
                f"{stage} {stages.get(stage, 0.0):.3f}"
                for stage in ("ground_tables", "ground", "kernel")
            )
        print(
            f"    {name:24s} {times[name]:7.3f} s   {times[name] / times['bare']:5.2f} × bare"
            + split
        )
    for variant, base, limit in TARGETS:
        ratio = times[variant] / times[base]
        verdict = "PASS" if ratio <= limit else "MISS"
        print(f"    target {variant} / {base}: {ratio:5.2f} (≤ {limit:g}) {verdict}")


if __name__ == "__main__":
    main()

"""Start-up benchmark (docs/benchmarks.md, "Start-up"): time of the commands that a user
types most, each against the floor ``python -c "import numpy, rasterio, pyproj"`` measured in the
same run, interleaved, best of N (and the median, for the spread), as wall time and as CPU time
(user + system; steadier than the wall time on a shared machine).

    python benchmarks/bench_startup.py            # best of 7
    python benchmarks/bench_startup.py --repeats 15
    git archive main | tar -x -C /tmp/before   # a checkout to compare with, then
    python benchmarks/bench_startup.py --before /tmp/before
    python benchmarks/bench_startup.py --no-bytecode   # compile riskroute from source each run

Targets (issue 9): ``riskroute run configs/brooklyn.yaml`` within 2.0x of the floor,
``riskroute check --validate-only`` on the five configs (bronx, brooklyn, central_park,
queens_survey, staten_island) within 1.5x; ``configs/*.yaml`` (all bundled configs) is timed too.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
CONFIGS = sorted(str(p.relative_to(REPO)) for p in (REPO / "configs").glob("*.yaml"))
#: the five configs that issue 9's check target names (the bundled set when it was written)
FIVE = [
    f"configs/{name}.yaml"
    for name in ("bronx", "brooklyn", "central_park", "queens_survey", "staten_island")
]


def commands(out_dir: str) -> dict[str, list[str]]:
    """The timed commands, by label (the floor first)."""
    riskroute = [sys.executable, "-m", "riskroute"]
    return {
        "floor: import numpy, rasterio, pyproj": [
            sys.executable,
            "-c",
            "import numpy, rasterio, pyproj",
        ],
        "riskroute --help": [*riskroute, "--help"],
        "riskroute check --validate-only (the five configs of issue 9)": [
            *riskroute,
            "check",
            "--validate-only",
            *FIVE,
        ],
        f"riskroute check --validate-only configs/*.yaml ({len(CONFIGS)})": [
            *riskroute,
            "check",
            "--validate-only",
            *CONFIGS,
        ],
        "riskroute run configs/brooklyn.yaml": [
            *riskroute,
            "run",
            "configs/brooklyn.yaml",
            "--quiet",
            "--out",
            out_dir,
        ],
    }


def timed_run(cmd: list[str], env: dict[str, str], cwd: Path = REPO) -> tuple[float, float]:
    """Wall time and CPU time (user + system) of one run of ``cmd`` [s]; fails loudly on a
    non-zero exit. On a shared machine the CPU time is the steadier of the two."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def with_path(root: Path, bytecode: bool = True) -> dict[str, str]:
    """The environment with ``root`` first on PYTHONPATH (its riskroute is imported).

    With ``bytecode`` (the default) ``PYTHONDONTWRITEBYTECODE`` is removed, so that the warm-up
    round writes riskroute's ``.pyc`` files and the timed rounds load them, as an installed
    package does (pip compiles at install; numpy, rasterio and pyproj, the floor, load theirs).
    Without it, every run compiles riskroute's modules from source (≈ 0.1–0.2 s CPU).
    """
    env = dict(os.environ)
    if bytecode:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
    else:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    env["PYTHONPATH"] = str(root) + (
        os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else ""
    )
    return env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=7, help="runs of each command (best of)")
    parser.add_argument(
        "--before",
        type=Path,
        default=None,
        help="another checkout (e.g. `git archive main | tar -x -C DIR`): its commands are timed "
        "too, interleaved, against the same floor",
    )
    parser.add_argument(
        "--no-bytecode",
        action="store_true",
        help="set PYTHONDONTWRITEBYTECODE: riskroute's modules are compiled from source in every "
        "run (a source checkout with bytecode writing off)",
    )
    args = parser.parse_args()
    bytecode = not args.no_bytecode
    trees = {"": REPO} if args.before is None else {"": REPO, " (before)": args.before.resolve()}
    with tempfile.TemporaryDirectory() as tmp:
        timed: dict[str, tuple[list[str], Path]] = {}
        for suffix, root in trees.items():
            for label, cmd in commands(str(Path(tmp) / "out")).items():
                if label.startswith("floor") and suffix:
                    continue
                timed[label + suffix] = (cmd, root)
        runs: dict[str, list[tuple[float, float]]] = {label: [] for label in timed}
        for cmd, root in timed.values():  # warm the OS file cache and numba's on-disk cache
            timed_run(cmd, with_path(root, bytecode), root)
        for _ in range(args.repeats):  # interleaved, so that a busy moment hits every command
            for label, (cmd, root) in timed.items():
                runs[label].append(timed_run(cmd, with_path(root, bytecode), root))
    floor_wall, floor_cpu = (min(t[k] for t in next(iter(runs.values()))) for k in (0, 1))
    print(
        f"[startup] best of {args.repeats} (and median), {os.cpu_count()} cores, "
        f"{'with' if bytecode else 'without'} riskroute's bytecode files"
    )
    print(
        f"    {'command':67s} {'wall s':>7s} {'x floor':>8s} {'median':>7s}"
        f" {'cpu s':>7s} {'x floor':>8s} {'median':>7s}"
    )
    for label, values in runs.items():
        wall = sorted(t[0] for t in values)
        cpu = sorted(t[1] for t in values)
        mid = len(values) // 2
        print(
            f"    {label:67s} {wall[0]:7.3f} {wall[0] / floor_wall:8.2f} "
            f"{wall[mid] / floor_wall:7.2f} {cpu[0]:7.3f} {cpu[0] / floor_cpu:8.2f} "
            f"{cpu[mid] / floor_cpu:7.2f}"
        )


if __name__ == "__main__":
    main()

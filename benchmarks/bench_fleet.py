"""Benchmark of ``riskroute fleet`` (docs/benchmarks.md, "Fleets").

Usage::

    python benchmarks/bench_fleet.py              # 16 routes
    python benchmarks/bench_fleet.py --routes 40 --draws 4000
    python benchmarks/bench_fleet.py --routes 1000 --cases t1 t2 l2   # the issue's benchmark

Generates N routes of 2–20 km (make_synthetic's meandering routes, Talon, 20 m spacing, the
observed Greensboro wind) over make_synthetic's synthetic 100 m population field (the 60 km
window bench_map.py uses, benchmarks/_data/pop_map.tif), and times, each in a fresh process
(imports included, as a user sees it):

* ``riskroute fleet`` on Dask's local threaded scheduler with 1 and 2 workers, the local
  multiprocessing scheduler with 2, and a ``LocalCluster`` (``--scheduler local:N``) of 1 and 2;
* the baseline: the same routes through ``riskroute run`` one process each, one after the
  other, and two at a time.

It prints routes per second and the ratios against the sequential baseline; every fleet run
must give the same fleet_summary.json (checked). The machine is shared: the 1-minute load
average is printed before each case.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DATA = HERE / "_data"
sys.path.insert(0, str(HERE))

RASTER = DATA / "pop_map.tif"
COL0 = ROW0 = 3000
CELLS = 600


def ensure_inputs(n: int, draws: int) -> Path:
    """The raster, N route CSVs and configs, and fleet.yaml in benchmarks/_data/fleet/."""
    import make_synthetic

    DATA.mkdir(exist_ok=True)
    if not RASTER.is_file():
        make_synthetic.write_raster(RASTER, COL0, ROW0, CELLS)
    folder = DATA / "fleet"
    (folder / "routes").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(16)
    for i in range(n):
        length = rng.uniform(2000.0, 20000.0)
        route = make_synthetic._random_route(rng, length + 1.0, COL0, ROW0, CELLS, 3000.0)
        route = make_synthetic._truncate(route, length)
        make_synthetic.write_route_csv(folder / "routes" / f"r{i:04d}.csv", route, f"route {i}")
        text = make_synthetic.CONFIG.format(
            name=f"fleet route {i}",
            route=f"r{i:04d}.csv",
            wind=str(make_synthetic.WIND),
            raster=str(RASTER),
            out=f"../out/r{i:04d}",
            formats="json",
        )
        text = text.replace("sample_spacing_m: 10", "sample_spacing_m: 20")
        text = text.replace("draws: 10000", f"draws: {draws}").replace("seed: 1", f"seed: {i + 1}")
        (folder / "routes" / f"r{i:04d}.yaml").write_text(text)
    for stale in (folder / "routes").glob("r*.yaml"):
        if int(stale.stem[1:]) >= n:
            stale.unlink()
    (folder / "fleet.yaml").write_text(
        "version: 1\nname: benchmark fleet\nroutes:\n"
        "  - {config: routes/r*.yaml, flights_per_year: 1000}\n"
        "output: {dir: out/fleet, formats: [json]}\n"
    )
    return folder


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    return env


def timed(args: list[str], cwd: Path) -> float:
    print(f"  load {os.getloadavg()[0]:.2f}: {' '.join(args[2:])}", flush=True)
    start = time.perf_counter()
    subprocess.run(args, cwd=cwd, env=_env(), check=False, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--routes", type=int, default=16)
    parser.add_argument("--draws", type=int, default=2000)
    parser.add_argument(
        "--cases",
        nargs="+",
        default=["t1", "t2", "p2", "l1", "l2"],
        help="fleet cases: t1/t2 threads, p2 processes, l1/l2 LocalCluster (default: all)",
    )
    parser.add_argument(
        "--baselines",
        nargs="+",
        default=["sequential", "pairs"],
        help="riskroute run one process each: sequential, pairs (two at a time)",
    )
    args = parser.parse_args(argv)
    folder = ensure_inputs(args.routes, args.draws)
    n = args.routes
    py = [sys.executable, "-m", "riskroute"]
    # warm numba's on-disk cache once, so no case pays the compilation
    subprocess.run([*py, "run", "routes/r0000.yaml", "--quiet"], cwd=folder, env=_env(), check=True)
    every = {
        "t1": ("fleet, threads, 1 worker", ["--workers", "1"]),
        "t2": ("fleet, threads, 2 workers", ["--workers", "2"]),
        "p2": ("fleet, processes, 2 workers", ["--scheduler", "processes", "--workers", "2"]),
        "l1": ("fleet, LocalCluster local:1", ["--scheduler", "local:1"]),
        "l2": ("fleet, LocalCluster local:2", ["--scheduler", "local:2"]),
    }
    cases = dict(every[key] for key in args.cases)
    times: dict[str, float] = {}
    summaries = set()
    for k, (label, extra) in enumerate(cases.items()):
        out = f"out/fleet{k}"
        times[label] = timed([*py, "fleet", "fleet.yaml", "--quiet", "--out", out, *extra], folder)
        summaries.add((folder / out / "fleet_summary.json").read_bytes())
    configs = sorted((folder / "routes").glob("r*.yaml"))
    if "sequential" in args.baselines:
        print(f"  load {os.getloadavg()[0]:.2f}: riskroute run × {n}, one after the other")
        start = time.perf_counter()
        for config in configs:
            subprocess.run([*py, "run", str(config), "--quiet"], cwd=folder, env=_env(), check=True)
        times["riskroute run, one process each, sequential"] = time.perf_counter() - start
    if "pairs" in args.baselines:
        print(f"  load {os.getloadavg()[0]:.2f}: riskroute run × {n}, two at a time", flush=True)
        start = time.perf_counter()
        for i in range(0, n, 2):
            procs = [
                subprocess.Popen([*py, "run", str(c), "--quiet"], cwd=folder, env=_env())
                for c in configs[i : i + 2]
            ]
            for p in procs:
                p.wait()
        times["riskroute run, one process each, two at a time"] = time.perf_counter() - start
    base = times.get("riskroute run, one process each, sequential") or next(iter(times.values()))
    print(f"\n{n} routes of 2–20 km, {args.draws} draws, 20 m spacing (2 cores)")
    print(f"{'case':<48} {'wall [s]':>9} {'routes/s':>9} {'× baseline':>11}")
    for label, seconds in times.items():
        print(f"{label:<48} {seconds:9.1f} {n / seconds:9.2f} {base / seconds:11.2f}")
    print("fleet_summary.json identical across schedulers:", len(summaries) == 1)
    return 0 if len(summaries) == 1 else 1


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark of tiled ``riskroute map`` up to a national map (docs/benchmarks.md, "Tiled maps").

Usage::

    python benchmarks/bench_map_tiles.py                  # 79, 158 and 316 km squares (10⁷ cells)
    python benchmarks/bench_map_tiles.py --sides 79 158   # smaller areas only
    python benchmarks/bench_map_tiles.py --no-untiled     # skip the one-block baseline

The area: squares of growing side at 100 m over make_synthetic's synthetic 100 m population
field (a 340 × 340 km window of it, benchmarks/_data/pop_national.tif, written on first use);
a 316 km square is 3,160 × 3,160 ≈ 10⁷ cells = 100,000 km². The flight: the Talon at 80 m and
18 m/s, the observed Greensboro wind with its power-law height correction, 16 headings, 10,000
draws (make_synthetic's benchmark config).

Each case runs in a fresh process (imports, cluster start-up and writing included, as a user
sees it) that computes the map and writes its outputs (risk_map.tif, a Cloud-Optimised GeoTIFF
assembled from the tiles, or with ``--layout tiles`` the tiles and a VRT mosaic):

* ``untiled``: one block in one process (the baseline);
* ``threads:2``: tiles of 512 cells on Dask's threaded scheduler, 2 threads in one process;
* ``local:1`` / ``local:2``: tiles of 512 cells on a ``distributed.LocalCluster`` of 1 / 2
  worker processes.

It prints the wall time of the computation and of the writing, the ratio against the untiled
baseline, the peak RSS of the parent process and of the workers (the largest ``ru_maxrss`` a
tile task saw in its worker process), and checks that every tiled risk_map.tif equals the
untiled one (all bands, NaN where it is NaN).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DATA = HERE / "_data"
sys.path.insert(0, str(HERE))

RASTER = DATA / "pop_national.tif"
#: the raster's window of make_synthetic's field [cells]: 340 km a side
COL0 = ROW0 = 1800
CELLS = 3400
FOLDER = DATA / "national"

CASE = r"""
import json, resource, sys, time
start = time.perf_counter()
from riskroute.config import load_config
from riskroute.outputs.risk_map import TILES_DIR, write_map_outputs
from riskroute.outputs.staging import staging_folder
from riskroute.pipeline import map_config
config_path, out, side, tile, scheduler, layout = sys.argv[1:7]
config = load_config(config_path, [f"map.bbox={sys.argv[7]}"])
with staging_folder(out) as staging:
    t0 = time.perf_counter()
    outcome = map_config(
        config,
        tile_cells=None if tile == "0" else int(tile),
        tile_dir=staging / TILES_DIR,
        scheduler=None if scheduler == "-" else scheduler,
        workers=2 if scheduler == "threads" else None,
    )
    t1 = time.perf_counter()
    write_map_outputs(outcome, out, layout=layout, staging=staging)
    t2 = time.perf_counter()
print(json.dumps({
    "cells": outcome.risk_map.grid.cells,
    "compute_s": t1 - t0,
    "write_s": t2 - t1,
    "total_s": t2 - start,
    "parent_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    "worker_mb": outcome.risk_map.extras.get("worker_peak_rss_mb"),
    "tiles": outcome.risk_map.extras.get("tiles"),
}))
"""


def ensure_inputs() -> Path:
    """The raster, a short route on it and the map config (benchmarks/_data/national/)."""
    import make_synthetic
    import numpy as np

    DATA.mkdir(exist_ok=True)
    if not RASTER.is_file():
        make_synthetic.write_raster(RASTER, COL0, ROW0, CELLS)
    FOLDER.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(7)
    route = make_synthetic._random_route(rng, 20_001.0, COL0, ROW0, CELLS, 150_000.0)
    route = make_synthetic._truncate(route, 20_000.0)
    make_synthetic.write_route_csv(FOLDER / "route.csv", route, "national map route")
    text = make_synthetic.CONFIG.format(
        name="benchmark national map",
        route="route.csv",
        wind=str(make_synthetic.WIND),
        raster=str(RASTER),
        out="out",
        formats="json",
    )
    text += (
        "map:\n  bbox: [0, 0, 1, 1]\n  resolution_m: 100\n  headings: 16\n"
        "  altitude_m: 80\n  speed_mps: 18\n"
    )
    config = FOLDER / "national.yaml"
    config.write_text(text)
    return config


def bbox(side_km: float) -> str:
    """A square of ``side_km`` centred on the raster, as lon/lat [west, south, east, north]."""
    import pyproj

    to_ll = pyproj.Transformer.from_crs(32617, 4326, always_xy=True)
    x0 = make_centre()
    half = side_km * 500.0
    # the edges' midpoints: the lon/lat box through them is about the UTM square
    xs = [x0[0] - half, x0[0], x0[0] + half, x0[0]]
    ys = [x0[1], x0[1] - half, x0[1], x0[1] + half]
    lon, lat = to_ll.transform(xs, ys)
    return f"[{lon[0]:.6f}, {lat[1]:.6f}, {lon[2]:.6f}, {lat[3]:.6f}]"


def make_centre() -> tuple[float, float]:
    import make_synthetic

    half = CELLS * make_synthetic.CELL / 2
    return (
        make_synthetic.X0 + COL0 * make_synthetic.CELL + half,
        make_synthetic.Y0 - ROW0 * make_synthetic.CELL - half,
    )


def run_case(config: Path, out: Path, side: float, tile: int, scheduler: str, layout: str) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    args = [sys.executable, "-c", CASE, str(config), str(out), str(side), str(tile)]
    args += [scheduler, layout, bbox(side)]
    done = subprocess.run(args, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"case failed: {' '.join(args[3:])}\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def same_raster(a: Path, b: Path) -> bool:
    """All bands equal, NaN where NaN (band by band: bounded memory)."""
    import numpy as np
    import rasterio

    with rasterio.open(a) as x, rasterio.open(b) as y:
        if (x.count, x.shape, x.transform) != (y.count, y.shape, y.transform):
            return False
        for band in range(1, x.count + 1):
            u, v = x.read(band), y.read(band)
            if not (
                np.array_equal(np.isnan(u), np.isnan(v))
                and np.array_equal(u[~np.isnan(u)], v[~np.isnan(v)])
            ):
                return False
    return True


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sides", type=float, nargs="+", default=[79.0, 158.0, 316.0])
    parser.add_argument("--tile", type=int, default=512)
    parser.add_argument("--no-untiled", action="store_true")
    parser.add_argument("--cases", nargs="+", default=["threads", "local:1", "local:2"])
    parser.add_argument("--layout", default="cog", choices=["cog", "tiles"])
    args = parser.parse_args(argv)
    config = ensure_inputs()
    run_case(config, FOLDER / "warm", 20.0, 0, "-", "cog")  # numba's on-disk cache warm
    print(f"{os.cpu_count()} cores; tiles of {args.tile} cells; layout {args.layout}")
    header = (
        f"{'side km':>7} {'cells':>11} {'case':>9} {'compute s':>10} {'write s':>8} "
        f"{'total s':>8} {'x untiled':>9} {'parent MB':>9} {'worker MB':>9} {'tiles':>5} same"
    )
    print(header)
    ok = True
    for side in args.sides:
        base = None
        plain = FOLDER / f"untiled_{side:g}"
        cases = ([] if args.no_untiled else ["-"]) + args.cases
        for scheduler in cases:
            out = FOLDER / f"{scheduler.replace(':', '')}_{side:g}"
            shutil.rmtree(out, ignore_errors=True)
            load = os.getloadavg()[0]
            tile = 0 if scheduler == "-" else args.tile
            layout = "cog" if scheduler == "-" else args.layout
            r = run_case(config, plain if scheduler == "-" else out, side, tile, scheduler, layout)
            if scheduler == "-":
                base = r["total_s"]
            same = "-"
            if scheduler != "-" and not args.no_untiled:
                name = "risk_map.tif" if args.layout == "cog" else "risk_map.vrt"
                same = str(same_raster(plain / "risk_map.tif", out / name))
                ok &= same == "True"
            ratio = f"{r['total_s'] / base:9.2f}" if base else f"{'':>9}"
            worker = f"{r['worker_mb']:9.0f}" if r["worker_mb"] else f"{'':>9}"
            print(
                f"{side:7g} {r['cells']:11,d} {scheduler.replace('-', 'untiled'):>9} "
                f"{r['compute_s']:10.1f} {r['write_s']:8.1f} {r['total_s']:8.1f} {ratio} "
                f"{r['parent_mb']:9.0f} {worker} {r['tiles'] or '':>5} {same}"
                f"   (load {load:.1f})",
                flush=True,
            )
            if scheduler != "-":
                shutil.rmtree(out, ignore_errors=True)  # keep the disk use bounded
        shutil.rmtree(plain, ignore_errors=True)
    print("tiled maps equal untiled:", ok)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

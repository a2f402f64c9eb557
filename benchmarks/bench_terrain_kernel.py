"""The ground step's terrain kernel alone, this checkout's against a git revision's, interleaved in
one process on the chunks the engine passes it (docs/model.md §12.1, docs/benchmarks.md "Issue
29").

It runs ``configs/jacksboro_terrain.yaml`` once through ``run_config`` with the kernel's
arguments recorded, loads ``riskroute/engine/_ground_kernels.py`` (and ``_terrain_kernels.py``,
``_terrain_lookup.py`` where the revision has them) of ``--base`` from git into a temporary
package (compiled there, its numba cache in the temporary folder), then times both kernels chunk
by chunk, alternating, best of ``--repeats``, and prints their ratio, the largest differences of
the fall heights, distances, fall times and harm, and whether the lost-draw counts agree.

The kernel of this checkout writes into arrays made once per chunk (as the engine's chunks write
into the ground step's kept arrays); a revision before 49c0b06 makes its outputs at every call.

With ``--control`` a second copy of this checkout's kernel, compiled apart, is timed in the same
alternation: on this 2-vCPU machine identical code in two copies has differed by up to 15 %
(docs/benchmarks.md, "Issue 29: the ground rows' memory"), which bounds what a comparison shows.

    python benchmarks/bench_terrain_kernel.py [--base 2ee0dee] [--draws 10000] [--repeats 3]
    python benchmarks/bench_terrain_kernel.py --base 4e16076 --repeats 6 --control
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import riskroute.engine._ground_kernels as kernels
from riskroute.config import load_config
from riskroute.pipeline import run_config

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "configs" / "jacksboro_terrain.yaml"
FILES = ("_ground_kernels.py", "_terrain_kernels.py", "_terrain_lookup.py")
#: the kernel's inputs (since 49c0b06 four output arrays follow them)
N_INPUTS = 32


def recorded_chunks(draws: int) -> list[tuple]:
    """The arguments of every ``ground_rows`` call of one run of the config."""
    calls: list[tuple] = []
    original = kernels.ground_rows

    def record(*args):
        calls.append(args)
        return original(*args)

    kernels.ground_rows = record
    try:
        run_config(
            load_config(CONFIG, overrides=[f"simulation.draws={draws}"]), impact_density=False
        )
    finally:
        kernels.ground_rows = original
    return calls


def base_kernel(revision: str | None, folder: Path, package_name: str = "base_kernels"):
    """``ground_rows`` of ``revision`` (None: this checkout's files as they are), imported from a
    copy in ``folder`` (compiled there: a second copy of the same code for ``--control``)."""
    package = folder / package_name
    package.mkdir()
    (package / "__init__.py").write_text("", encoding="utf-8")
    for name in FILES:
        if revision is None:
            text = (REPO / "riskroute" / "engine" / name).read_text(encoding="utf-8")
        else:
            shown = subprocess.run(
                ["git", "-C", str(REPO), "show", f"{revision}:riskroute/engine/{name}"],
                capture_output=True,
                text=True,
            )
            if shown.returncode != 0:
                continue
            text = shown.stdout
        for module in ("_terrain_kernels", "_terrain_lookup"):
            text = text.replace(f"riskroute.engine.{module}", f".{module}")
        (package / name).write_text(text, encoding="utf-8")
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
    return importlib.import_module(f"{package_name}._ground_kernels").ground_rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--base", default="2ee0dee", help="git revision of the other kernel")
    parser.add_argument("--draws", type=int, default=10000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--control",
        action="store_true",
        help="also time a second compiled copy of this checkout's kernel: the ratio identical "
        "code shows is what a difference must beat",
    )
    args = parser.parse_args()
    # those with terrain; their recorded outputs (the ground step's kept arrays) are replaced by
    # arrays of each chunk's own, made once, as the engine reuses its arrays from chunk to chunk
    inputs = [c[:N_INPUTS] for c in recorded_chunks(args.draws) if c[15].size > 0]
    chunks = [(*c, *(np.empty((c[5].size, c[13].size)) for _ in range(4))) for c in inputs]
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["NUMBA_CACHE_DIR"] = str(Path(tmp) / "numba")
        base_rows = base_kernel(args.base, Path(tmp))
        takes_outputs = len(inspect.signature(base_rows.py_func).parameters) > N_INPUTS

        def base(*chunk):  # a revision before 49c0b06 makes its own outputs
            return base_rows(*(chunk if takes_outputs else chunk[:N_INPUTS]))

        kernels_timed = [("base", base), ("this", kernels.ground_rows)]
        if args.control:
            kernels_timed.append(("copy", base_kernel(None, Path(tmp), "control_kernels")))
        for _, kernel in kernels_timed:
            kernel(*chunks[-1])  # compile them all
        load = os.getloadavg()
        print(
            f"[terrain kernel] {CONFIG.name}, {args.draws} draws, {len(chunks)} chunks, best of "
            f"{args.repeats}, base {args.base}; load {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
        )
        total = {name: 0.0 for name, _ in kernels_timed}
        worst = np.zeros(4)
        same_lost = True
        for chunk in chunks:
            best = {name: np.inf for name, _ in kernels_timed}
            for repeat in range(args.repeats):
                order = kernels_timed if repeat % 2 == 0 else kernels_timed[::-1]
                for name, kernel in order:
                    start = time.perf_counter()
                    out = kernel(*chunk)
                    best[name] = min(best[name], time.perf_counter() - start)
                    if name == "base":
                        reference = [np.copy(a) for a in out]
                    elif name == "this":
                        mine = [np.copy(a) for a in out]
            out = mine
            for k in range(3):  # distance, fall time, harm: relative
                scale = np.maximum(np.abs(reference[k]), 1e-300)
                worst[k] = max(worst[k], float(np.max(np.abs(out[k] - reference[k]) / scale)))
            worst[3] = max(worst[3], float(np.max(np.abs(out[3] - reference[3]))))
            same_lost &= bool(np.array_equal(out[4], reference[4]))
            same_lost &= bool(np.array_equal(out[5], reference[5]))
            print(
                f"    {chunk[8].size:4d} samples: base {best['base']:7.3f} s  this "
                f"{best['this']:7.3f} s  {best['base'] / best['this']:5.2f} ×"
            )
            for name in total:
                total[name] += best[name]
        print(
            f"    all: base {total['base']:.3f} s, this {total['this']:.3f} s: "
            f"{total['base'] / total['this']:.2f} × faster"
        )
        if args.control:
            print(
                f"    control: this {total['this']:.3f} s, a second compiled copy of it "
                f"{total['copy']:.3f} s: {total['copy'] / total['this']:.2f} × (identical code; "
                "a difference within this is not measured)"
            )
        print(
            f"    largest differences: fall height {worst[3]:.3g} m, distance {worst[0]:.3g}, "
            f"fall time {worst[1]:.3g}, harm {worst[2]:.3g} (relative); lost counts equal: "
            f"{same_lost}"
        )


if __name__ == "__main__":
    main()

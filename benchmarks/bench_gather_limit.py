"""The ballistic loop against its limit, side by side in one process.

The engine's compiled loop (``engine._kernels.route_chunk``) and two bare gather loops over the
same draws and samples.

The bare loops (numba, ``parallel=True`` over samples like the engine) do only what no
implementation can skip: per sample and draw, read the draw's distance, fall time and A_c·P_F
from the sample's first table row, rotate to the course, add the wind drift, map through the
sample's affine frame to a cell, gather the density and accumulate ρ·A_c·P_F into the sample's
sum and the draw's total. No bilinear blend between rows, no window or nodata test, no counts
(neither is a correct risk where samples sit between nodes or impacts leave the window).

* ``bare_blocked`` — **the limit**: the engine's own structure without its extras, blocks of
  :data:`riskroute.engine._kernels.DRAW_BLOCK` draws in three loops (cell index, vectorised;
  the gather, scalar; accumulate, vectorised, with the engine's re-association);
* ``bare_gather`` — the same work in one scalar loop per draw (what a plain compiled loop
  does; the engine's blocks are faster than it, 0.52× on a quiet machine, docs/benchmarks.md).

All loops run on the arguments the engine passes to ``route_chunk`` for the config (captured
from one run), chunk by chunk; the figures are the best of ``--repeats``, in ns per
sample × draw and as the ratios engine / bare. Issue 29's target: engine / bare_blocked ≤ 2.

    python benchmarks/bench_gather_limit.py [CONFIG] [--draws 10000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
from numba import njit, prange

import riskroute.engine._kernels as kernels
import riskroute.engine.chunks as chunks
from riskroute.config import load_config
from riskroute.pipeline import run_config

REPO = Path(__file__).resolve().parents[1]
#: issue 29: the engine's loop within this factor of the bare loop
TARGET = 2.0


@njit(cache=True, parallel=True, nogil=True, fastmath={"reassoc", "contract"})
def bare_gather(
    density, width, height, col0, row0, jac, ce, cn, rows, wf, sw, dist, time_, harm, we, wn, blocks
):
    """Σ_j ρ·A_c·P_F per sample and Σ_i sw·ρ·A_c·P_F per draw (block rows), nothing else."""
    n = col0.shape[0]
    n_draws = we.shape[0]
    f = np.zeros(n)
    sums = np.zeros((blocks, n_draws))
    size = (n + blocks - 1) // blocks
    wmax = width - 1.0
    hmax = height - 1.0
    for b in prange(blocks):
        out = sums[b]
        for i in range(b * size, min(n, (b + 1) * size)):
            r = rows[i, 0]
            acc = 0.0
            for j in range(n_draws):
                d = np.float64(dist[r, j])
                t = np.float64(time_[r, j])
                east = d * ce[i] + wf[i] * we[j] * t
                north = d * cn[i] + wf[i] * wn[j] * t
                col = min(max(col0[i] + jac[i, 0, 0] * east + jac[i, 0, 1] * north, 0.0), wmax)
                row = min(max(row0[i] + jac[i, 1, 0] * east + jac[i, 1, 1] * north, 0.0), hmax)
                v = density[np.int64(row) * width + np.int64(col)] * np.float64(harm[r, j])
                acc += v
                out[j] += sw[i] * v
            f[i] = acc / n_draws
    return f, sums


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _cell_index(index, dist, time_, we, wn, ce, cn, fw, c0, r0, j00, j01, j10, j11, wmax, hmax, w):
    for q in range(index.shape[0]):
        d = np.float64(dist[q])
        t = np.float64(time_[q])
        east = d * ce + fw * we[q] * t
        north = d * cn + fw * wn[q] * t
        col = min(max(c0 + j00 * east + j01 * north, 0.0), wmax)
        row = min(max(r0 + j10 * east + j11 * north, 0.0), hmax)
        index[q] = np.int64(row) * w + np.int64(col)


@njit(cache=True, nogil=True)
def _gather_only(out, density, index):
    for q in range(index.shape[0]):
        out[q] = density[index[q]]


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _sum_only(sums, rho, harm, sw):
    acc = 0.0
    for q in range(rho.shape[0]):
        f = rho[q] * np.float64(harm[q])
        acc += f
        sums[q] += sw * f
    return acc


@njit(cache=True, parallel=True, nogil=True, fastmath={"reassoc", "contract"})
def bare_blocked(
    density, width, height, col0, row0, jac, ce, cn, rows, wf, sw, dist, time_, harm, we, wn, blocks
):
    """:func:`bare_gather` in the engine's blocks: cell index and sums vectorised, gather scalar."""
    n = col0.shape[0]
    n_draws = we.shape[0]
    f = np.zeros(n)
    sums = np.zeros((blocks, n_draws))
    size = (n + blocks - 1) // blocks
    wmax = width - 1.0
    hmax = height - 1.0
    iw = np.int64(width)
    block = kernels.DRAW_BLOCK
    for b in prange(blocks):
        out = sums[b]
        index = np.empty(block, dtype=np.int64)
        rho = np.empty(block)
        for i in range(b * size, min(n, (b + 1) * size)):
            r = rows[i, 0]
            acc = 0.0
            for j0 in range(0, n_draws, block):
                j1 = min(n_draws, j0 + block)
                idx = index[: j1 - j0]
                rh = rho[: j1 - j0]
                _cell_index(
                    idx,
                    dist[r, j0:j1],
                    time_[r, j0:j1],
                    we[j0:j1],
                    wn[j0:j1],
                    ce[i],
                    cn[i],
                    wf[i],
                    col0[i],
                    row0[i],
                    jac[i, 0, 0],
                    jac[i, 0, 1],
                    jac[i, 1, 0],
                    jac[i, 1, 1],
                    wmax,
                    hmax,
                    iw,
                )
                _gather_only(rh, density, idx)
                acc += _sum_only(out[j0:j1], rh, harm[r, j0:j1], sw[i])
            f[i] = acc / n_draws
    return f, sums


def capture(config_path: Path, draws: int) -> list[tuple]:
    """The arguments of every ``route_chunk`` call of one run of the config."""
    calls: list[tuple] = []
    originals = (kernels.route_chunk, chunks.route_chunk_numpy)

    def recording(original):
        def call(*args):
            calls.append(args)
            return original(*args)

        return call

    # a small problem runs the numpy twin: the same arguments, captured the same way
    kernels.route_chunk = recording(originals[0])
    chunks.route_chunk_numpy = recording(originals[1])
    try:
        config = load_config(config_path, overrides=[f"simulation.draws={draws}"])
        run_config(config, impact_density=False)
    finally:
        kernels.route_chunk, chunks.route_chunk_numpy = originals
    return calls


def best(fn, repeats: int) -> float:
    fn()
    out = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - start)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("config", nargs="?", type=Path, default=REPO / "configs/brooklyn.yaml")
    parser.add_argument("--draws", type=int, default=10000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    calls = capture(args.config, args.draws)
    pairs = sum(int(c[3].shape[0]) * int(c[15].shape[0]) for c in calls)

    def engine() -> None:
        for c in calls:
            kernels.route_chunk(*c)

    def bare() -> None:
        for c in calls:
            bare_gather(*c[:8], c[8], *c[10:17], c[17])

    def blocked() -> None:
        for c in calls:
            bare_blocked(*c[:8], c[8], *c[10:17], c[17])

    t_engine = best(engine, args.repeats)
    t_bare = best(bare, args.repeats)
    t_blocked = best(blocked, args.repeats)
    load = os.getloadavg()
    ratio = t_engine / t_blocked
    print(
        f"[gather limit] {args.config.name}: {len(calls)} chunks, {pairs:.3g} sample × draws, "
        f"best of {args.repeats}; load {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    )
    print(
        f"    engine loop (route_chunk) {t_engine:7.3f} s   {1e9 * t_engine / pairs:6.2f} ns each"
    )
    each = 1e9 * t_blocked / pairs
    print(f"    bare loop, blocked (limit) {t_blocked:6.3f} s   {each:6.2f} ns each")
    print(f"    bare loop, scalar          {t_bare:6.3f} s   {1e9 * t_bare / pairs:6.2f} ns each")
    print(
        f"    per 1e8 sample × draws: engine {1e8 * t_engine / pairs:.3f} s, "
        f"blocked bare {1e8 * t_blocked / pairs:.3f} s, scalar bare {1e8 * t_bare / pairs:.3f} s"
    )
    print(f"    engine / scalar bare: {t_engine / t_bare:5.2f}")
    verdict = "PASS" if ratio <= TARGET else "MISS"
    print(f"    target engine / blocked bare: {ratio:5.2f} (≤ {TARGET:g}) {verdict}")


if __name__ == "__main__":
    main()

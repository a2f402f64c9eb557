"""The ground step's terrain solve against its floor, and what that floor leaves of issue 29's
ground targets, measured side by side in one process (docs/model.md §12.1, docs/benchmarks.md
"Issue 29: the terrain solve's floor").

``configs/jacksboro_terrain.yaml`` and its bare and flat twins (as ``bench_ground.py`` defines
them) run through ``run_config``, best of ``--repeats``, with the engine's split (ground tables,
ground rows, route loop). Then, on the arguments the full run passes ``ground_rows`` (captured),
chunk by chunk, alternating, best of ``--repeats``:

* ``kernel`` — the engine's ``ground_rows`` (the terrain solve, then each draw's distance, fall
  time and A_c·P_F at its height of fall, the shelter look-up);
* ``oracle`` — **the floor of this formulation**: the same rows where every draw's bracket is
  given (the node interval of the fall height the kernel found): the closed-form root on that
  one segment and the same per-draw tail; no search, no march, no slope bound;
* ``one look-up`` — the floor of any exact formulation: g evaluated once per draw at the given
  height (its table and terrain look-up), and the same tail.

The projection replaces, in the full run's time, the kernel by a floor and the ground tables by
the flat twin's (as if the terrain's tables cost nothing more), and drops the time the bracket's
inputs take (each chunk's terrain maxima and slope bounds, which neither floor reads); it prints
the ratios issue 29 asks for (full ≤ 3× bare, ≤ 1.5× flat): a ratio above its target there is out
of reach of any search for the bracket and any table cut (the oracle's), or of any exact solve
that reads each draw's terrain at all (the one look-up's).

    python benchmarks/bench_terrain_floor.py [--draws 10000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from bench_ground import CONFIG, TARGETS, VARIANTS, fastest_run
from bench_terrain_kernel import N_INPUTS, recorded_chunks
from numba import njit, prange

from riskroute.config import load_config
from riskroute.engine._ground_kernels import draw_rows, ground_rows, sample_geo
from riskroute.engine._terrain_kernels import segment_root
from riskroute.engine._terrain_lookup import _gap_at, _locate, _pixel_at


@njit(parallel=True, nogil=True)
def floor_rows(
    heights, distance, fall_time, harm, shelter_nodes, k0, k1, wk, elevation, course_east,
    course_north, wind_factor, wind_east, wind_north, dem, dem_width, dem_height, dem_col, dem_row,
    dem_jac, dem_max, shelter, sh_width, sh_height, sh_col, sh_row, sh_jac, fall_in, one_look_up,
    out_d, out_t, out_h, out_fall,
):  # fmt: skip
    """``ground_rows``' rows with each draw's height of fall ``fall_in`` given: the closed form on
    its node interval (or, ``one_look_up``, g once at it), then the same per-draw tail."""
    n = k0.shape[0]
    n_draws = wind_east.shape[0]
    for i in prange(n):
        a0 = k0[i]
        a1 = k1[i]
        w = wk[i]
        ce = course_east[i]
        cn = course_north[i]
        fw = wind_factor[i]
        z = elevation[i]
        geo = sample_geo(dem_col, dem_row, dem_jac, dem_width, dem_height, i)
        l_start, w_start = _locate(heights, max(0.0, z - dem_max[i]))
        for j in range(n_draws):
            we = fw * wind_east[j]
            wn = fw * wind_north[j]
            h = fall_in[i, j]
            lf, wf = _locate(heights, h)
            if one_look_up:
                g, _c, _r = _gap_at(
                    distance, fall_time, a0, a1, w, lf, wf, j, ce, cn, we, wn, z, h, dem, geo
                )
                fall = h + g
            else:
                ca, ra = _pixel_at(distance, fall_time, a0, a1, w, lf, j, ce, cn, we, wn, geo)
                cb, rb = _pixel_at(distance, fall_time, a0, a1, w, lf + 1, j, ce, cn, we, wn, geo)
                h_l = heights[lf]
                dh = heights[lf + 1] - h_l
                s0 = w_start if lf == l_start else 0.0
                s, ter, _status = segment_root(
                    dem, dem_width, dem_height, ca, ra, cb, rb, z, h_l, dh, s0
                )
                fall = z - ter if z - ter > 0.0 else h_l + s * dh
            out_fall[i, j] = fall
            lf, wf = _locate(heights, fall)
            draw_rows(
                out_d, out_t, out_h, i, j, we, wn, ce, cn, distance, fall_time, harm,
                shelter_nodes, a0, a1, w, lf, wf, shelter, sh_width, sh_height, sh_col[i],
                sh_row[i], sh_jac,
            )  # fmt: skip
    return out_fall


def _floor_arguments(chunk: tuple, fall: np.ndarray, one_look_up: bool) -> tuple:
    """``floor_rows``' arguments from a recorded ``ground_rows`` call and its fall heights."""
    c = chunk
    return (
        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[9], c[10], c[11], c[12], c[13], c[14],
        c[15], c[16], c[17], c[18], c[19], c[20], c[21], c[25], c[26], c[27], c[28], c[29], c[30],
        fall, one_look_up,
    )  # fmt: skip


def _runs(draws: int, repeats: int) -> dict[str, tuple[float, dict]]:
    """Best ``run_config`` time of bare, flat and full and the engine split of that run."""
    return {
        name: fastest_run([*VARIANTS[name], f"simulation.draws={draws}"], repeats)
        for name in ("bare", "flat", "full")
    }


def _bracket_inputs_seconds(draws: int) -> float:
    """Time one full run spends on the bracket's inputs alone (each chunk's terrain maxima and
    slope bounds, ``ground._local_maxima`` and ``ground._local_slopes``) [s]."""
    from riskroute.engine import ground
    from riskroute.pipeline import run_config

    spent = [0.0]
    originals = {name: getattr(ground, name) for name in ("_local_maxima", "_local_slopes")}

    def timed(function):
        def call(*args):
            start = time.perf_counter()
            try:
                return function(*args)
            finally:
                spent[0] += time.perf_counter() - start

        return call

    for name, function in originals.items():
        setattr(ground, name, timed(function))
    try:
        run_config(
            load_config(CONFIG, overrides=[f"simulation.draws={draws}"]), impact_density=False
        )
    finally:
        for name, function in originals.items():
            setattr(ground, name, function)
    return spent[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--draws", type=int, default=10000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    load = os.getloadavg()
    print(
        f"[terrain floor] {CONFIG.name}, {args.draws} draws, best of {args.repeats}; load "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    )
    runs = _runs(args.draws, args.repeats)
    for name, (wall, split) in runs.items():
        parts = ", ".join(f"{k} {split.get(k, 0.0):.3f}" for k in ("ground_tables", "ground"))
        print(f"    {name:5s} run_config {wall:6.3f} s   engine: {parts}")
    chunks = [c[:N_INPUTS] for c in recorded_chunks(args.draws) if c[15].size > 0]
    outputs = [tuple(np.empty((c[5].size, c[13].size)) for _ in range(4)) for c in chunks]
    falls = [np.copy(ground_rows(*c, *o)[3]) for c, o in zip(chunks, outputs, strict=True)]
    timed = {
        "kernel": [(ground_rows, c) for c in chunks],
        "oracle": [(floor_rows, _floor_arguments(c, f, False)) for c, f in zip(chunks, falls)],
        "one look-up": [(floor_rows, _floor_arguments(c, f, True)) for c, f in zip(chunks, falls)],
    }
    for calls in timed.values():
        kernel, arguments = calls[-1]
        kernel(*arguments, *outputs[-1])  # compile
    best = {name: [np.inf] * len(chunks) for name in timed}
    names = list(timed)
    for repeat in range(args.repeats):
        for k, out in enumerate(outputs):
            for name in names if repeat % 2 == 0 else names[::-1]:
                kernel, arguments = timed[name][k]
                start = time.perf_counter()
                kernel(*arguments, *out)
                best[name][k] = min(best[name][k], time.perf_counter() - start)
    oracle_falls = [floor_rows(*a, *o) for (_, a), o in zip(timed["oracle"], outputs)]
    worst = max(float(np.max(np.abs(a - b))) for a, b in zip(oracle_falls, falls, strict=True))
    total = {name: sum(times) for name, times in best.items()}
    print(
        f"    kernel {total['kernel']:.3f} s, oracle {total['oracle']:.3f} s "
        f"({total['kernel'] / total['oracle']:.2f} × it), one look-up {total['one look-up']:.3f} s"
        f" ({total['kernel'] / total['one look-up']:.2f} × it); the oracle's fall heights within "
        f"{worst:.2g} m of the kernel's"
    )
    bracket_inputs = _bracket_inputs_seconds(args.draws)
    print(f"    the bracket's inputs (terrain maxima, slope bounds): {bracket_inputs:.3f} s")
    full_wall, full_split = runs["full"]
    flat_tables = runs["flat"][1].get("ground_tables", 0.0)
    saved_tables = full_split.get("ground_tables", 0.0) - flat_tables
    for name in ("oracle", "one look-up"):
        projected = full_wall - (total["kernel"] - total[name]) - saved_tables - bracket_inputs
        verdicts = []
        for _full, base, limit in TARGETS:
            ratio = projected / runs[base][0]
            verdicts.append(
                f"full / {base} {ratio:.2f} (≤ {limit:g}) {'PASS' if ratio <= limit else 'MISS'}"
            )
        print(
            f"    full with the {name} for the kernel, flat's tables, no bracket inputs: "
            f"{projected:.3f} s: " + ", ".join(verdicts)
        )


if __name__ == "__main__":
    main()

"""The segment walk of the terrain fall (docs/model.md §12.1, riskroute/engine/_terrain_kernels.py)
against the node search it runs before: where g is proven strictly decreasing, the closed form on
the segment of a guessed node interval, then on its neighbours, gives the interval the node search
brackets and the root the closed form finds there, bit for bit, from any guess; where the proof
holds only above some node, the march up to it and the walk above give the march's bits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from riskroute.engine._terrain_kernels import (
    _node_search,
    _walk_segments,
    segment_root,
    solve_fall,
    terrain_falls,
)
from riskroute.engine._terrain_lookup import _locate


def gentle_case(n_draws=60, seed=3):
    """Synthetic per-draw tables (2 m height nodes) and a gentle terrain (10 m cells, slope
    ≤ 0.1), the sample about 70 m above the window's centre; the kernel's own arguments."""
    rng = np.random.default_rng(seed)
    heights = np.arange(0.0, 160.001, 2.0)
    vx = rng.normal(15.0, 1.7, n_draws)
    fall_time = np.sqrt(2.0 * heights[:, None] / 9.81) * (1.0 + 0.05 * rng.standard_normal(n_draws))
    distance = (0.9 * vx[None, :] * fall_time).astype(np.float32)[None]
    fall_time = fall_time.astype(np.float32)[None]
    y, x = np.mgrid[0:60, 0:60]
    dem = 300.0 + 6.0 * np.sin(x / 6.0) * np.cos(y / 5.0)
    wind_east = rng.normal(0.0, 2.0, n_draws)
    wind_north = rng.normal(0.0, 2.0, n_draws)
    col0 = row0 = 30.0
    geo = np.array([col0, row0, 0.1, 0.0, 0.0, -0.1, 60.0, 60.0])
    z = 300.0 + 6.0 * np.sin((col0 - 0.5) / 6.0) * np.cos((row0 - 0.5) / 5.0) + 70.0
    return heights, distance, fall_time, wind_east, wind_north, dem.ravel(), geo, z


def test_the_walk_from_any_guess_is_the_node_search_s_bracket_and_root():
    heights, distance, fall_time, we, wn, dem, geo, z = gentle_case()
    h_start = max(0.0, z - float(np.max(dem)))
    l_start, w_start = _locate(heights, h_start)
    top = heights.size - 1
    compared = 0
    brackets = set()
    for j in range(we.size):
        lb, _g_l, c_l, r_l, _g_u, c_u, r_u, status = _node_search(
            heights, distance, fall_time, 0, 0, 0.0, j, 1.0, 0.0, we[j], wn[j], z, dem, geo,
            l_start, top, l_start, -1.0,
        )  # fmt: skip
        assert status == 0
        s0 = w_start if lb == l_start else 0.0
        s, ter, root_status = segment_root(
            dem, 60, 60, c_l, r_l, c_u, r_u, z, heights[lb], heights[lb + 1] - heights[lb], s0
        )
        assert root_status == 0
        brackets.add(lb)
        for guess in range(lb - 4, lb + 5):
            walked, s_w, ter_w, ok = _walk_segments(
                heights, distance, fall_time, 0, 0, 0.0, j, 1.0, 0.0, we[j], wn[j], z, dem, geo,
                l_start, w_start, top, guess,
            )  # fmt: skip
            # three segments reach the bracket from two intervals either side, not from three
            assert ok == (abs(guess - lb) <= 2), (j, guess, lb)
            if ok:
                assert (walked, s_w, ter_w) == (lb, s, ter), (j, guess)
                compared += 1
    assert compared == 5 * we.size
    assert len(brackets) >= 3  # the draws' roots spread over several node intervals


def test_a_guess_beyond_three_segments_is_left_to_the_node_search():
    heights, distance, fall_time, we, wn, dem, geo, z = gentle_case(n_draws=5)
    l_start, w_start = _locate(heights, max(0.0, z - float(np.max(dem))))
    falls = np.empty(we.size)
    nodes = np.empty(we.size, dtype=np.int64)
    lost = terrain_falls(
        heights, distance, fall_time, 0, 0, 0.0, 1.0, 0.0, 1.0, we, wn, z, 70.0, dem, geo,
        float(np.max(dem)), 0.25, heights.size - 1, np.full((1, heights.size), 0.5), 1e-6, falls,
        nodes,
    )  # fmt: skip
    assert lost == 0
    for j in range(we.size):
        far = nodes[j] + 6
        _l, _s, ter, ok = _walk_segments(
            heights, distance, fall_time, 0, 0, 0.0, j, 1.0, 0.0, we[j], wn[j], z, dem, geo,
            l_start, w_start, heights.size - 1, far,
        )  # fmt: skip
        assert not ok and math.isnan(ter)


@pytest.mark.parametrize("below", [0.0, 64.0])
def test_above_the_nodes_the_bound_proves_the_walk_gives_the_march_s_bits(below):
    """A sample whose footprint holds terrain above it (the lower bound at 0 m), with a slope
    bound of 1: at the lowest nodes a fall moves the impact point faster than the bound allows
    (the proof fails there), above them it holds; the march up to the proven nodes, then the
    walk, gives every draw's fall, interval and found flag of the march over all nodes: 70 m
    above the ground (the roots above the proven nodes) and 6 m (below them: the march's own)."""
    heights, distance, fall_time, we, wn, dem, geo, z = gentle_case(n_draws=80, seed=5)
    z -= below
    t_max = z + 5.0  # terrain above the aircraft somewhere in reach: h_start = 0
    h_start = max(0.0, z - t_max)
    l_start, w_start = _locate(heights, h_start)
    d64 = distance[0].astype(np.float64)
    t64 = fall_time[0].astype(np.float64)
    wind = np.hypot(we, wn)
    step = np.max(np.abs(np.diff(d64, axis=0)) + wind * np.abs(np.diff(t64, axis=0)), axis=1)
    node_step = np.concatenate([step, [0.0]])
    slope_bound, skip_top = 1.0, heights.size - 1
    spacing = np.diff(heights)
    cum = np.concatenate([[0.0], np.cumsum(spacing + slope_bound * node_step[:-1])])
    failing = np.flatnonzero(~(slope_bound * node_step[:-1] < spacing))
    proven = int(failing[-1]) + 1
    assert l_start == 0 and 2 <= proven < 20  # the proof fails at a few low nodes only
    for j in range(we.size):
        common = (
            heights, distance, fall_time, 0, 0, 0.0, j, 1.0, 0.0, we[j], wn[j], z, h_start,
            l_start, w_start, dem, geo, cum, True, skip_top,
        )  # fmt: skip
        marched, found_m, interval_m, slope_m = solve_fall(*common, -1, l_start, -1.0, 1e-6)
        assert found_m
        if below:  # the root below the proven nodes: the march up to them finds it, alike
            assert interval_m < proven
            assert solve_fall(*common, proven, l_start, -1.0, 1e-6) == (
                marched, True, interval_m, slope_m,
            )  # fmt: skip
            continue
        assert interval_m > proven  # the roots lie above the proven node
        # from the right interval the walk's first segment holds the root (the slope it was
        # given comes back: no node was searched); from the lowest node the search finds it
        walked = solve_fall(*common, proven, interval_m, -1.0, 1e-6)
        searched = solve_fall(*common, proven, l_start, -1.0, 1e-6)
        assert walked == (marched, True, interval_m, -1.0), j
        assert searched[:3] == (marched, True, interval_m), j
        assert searched[3] != -1.0

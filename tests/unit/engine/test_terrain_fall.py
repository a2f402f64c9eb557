"""The terrain fall in closed form (docs/model.md §12.1, riskroute/engine/_terrain_kernels.py)
against independent values: the first root of g on a segment against a fine scan and bisection of
g with scipy's bilinear interpolation, across cell edges and nodata; the stable quadratic formula;
the ground kernel's fall heights against a brute-force first root of each draw, on gentle terrain
(the node search) and on a ridge before a valley (the first root, not the later one)."""

from __future__ import annotations

from decimal import Decimal, getcontext

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator
from scipy.optimize import brentq

from riskroute.engine._ground_kernels import ground_rows
from riskroute.engine._terrain_kernels import quadratic_first_root, segment_root
from riskroute.engine.ground import _local_slopes


def bilinear(dem):
    """scipy's linear interpolation between cell centres, at pixel (col, row)."""
    rows, cols = dem.shape
    f = RegularGridInterpolator(
        (np.arange(rows) + 0.5, np.arange(cols) + 0.5), dem, method="linear", bounds_error=True
    )
    return lambda col, row: f(np.column_stack([np.ravel(row), np.ravel(col)]))


def first_root_by_scan(g, lo, hi, n=20001):
    """First sign change of g on a fine grid of [lo, hi], bisected; (root or None, nodata met
    before it)."""
    s = np.linspace(lo, hi, n)
    values = g(s)
    bad = ~np.isfinite(values)
    down = np.flatnonzero(values <= 0.0)
    if down.size == 0:
        return None, bool(bad.any())
    k = int(down[0])
    if bad[: k + 1].any():
        return None, True
    if k == 0:
        return float(s[0]), False
    return brentq(lambda x: float(g(np.array([x]))[0]), s[k - 1], s[k], xtol=1e-14), False


def segment_case(seed):
    """A random bilinear terrain (12 × 14 cells, ±20 m; every third with nodata on the way), a
    segment of 0.05–6 cells inside the window's interior, a fall of 1–30 m along it, g > 0 at
    its start (as the solver's bracket has it)."""
    rng = np.random.default_rng(seed)
    dem = 100.0 + rng.uniform(-20.0, 20.0, (12, 14))
    ca, ra = rng.uniform(1.0, 13.0), rng.uniform(1.0, 11.0)
    length, angle = rng.uniform(0.05, 6.0), rng.uniform(0.0, 2.0 * np.pi)
    cb = float(np.clip(ca + length * np.cos(angle), 0.6, 13.4))
    rb = float(np.clip(ra + length * np.sin(angle), 0.6, 11.4))
    if seed % 3 == 0:  # the cell at two thirds of the segment
        dem[int(ra + 0.67 * (rb - ra)), int(ca + 0.67 * (cb - ca))] = np.nan
    h_l, dh = 40.0, rng.uniform(1.0, 30.0)
    s0 = rng.uniform(0.0, 0.5) if seed % 2 else 0.0
    terrain = bilinear(dem)
    start = float(terrain(ca + s0 * (cb - ca), ra + s0 * (rb - ra))[0])  # NaN next to nodata
    z = h_l + s0 * dh + (start if start == start else 100.0) + rng.uniform(0.01, 30.0)  # g(s0) > 0

    def g(s):
        return z - (h_l + s * dh) - terrain(ca + s * (cb - ca), ra + s * (rb - ra))

    return dem, (ca, ra, cb, rb, z, h_l, dh, s0), g, terrain


@pytest.mark.parametrize("seed", range(60))
def test_the_segment_root_is_the_first_root_of_a_fine_scan(seed):
    dem, (ca, ra, cb, rb, z, h_l, dh, s0), g, terrain = segment_case(seed)
    s, ter, status = segment_root(dem.ravel(), 14, 12, ca, ra, cb, rb, z, h_l, dh, s0)
    expected, nodata_first = first_root_by_scan(g, s0, 1.0)
    if nodata_first:
        assert status == 1
    elif expected is None:
        assert status == 3
    else:
        assert status == 0
        assert abs(s - expected) * dh < 1e-9
        assert abs(float(g(np.array([s]))[0])) < 1e-9
        assert ter == pytest.approx(float(terrain(ca + s * (cb - ca), ra + s * (rb - ra))[0]))


def test_the_cases_cross_cell_edges_hold_several_roots_and_meet_nodata():
    """The power of the test above: its segments cross cell edges, some hold several roots
    (the first is asked for), some meet nodata before the root, some have no root."""
    crossings = several = nodata = none = 0
    for seed in range(60):
        _dem, (ca, ra, cb, rb, _z, _h, _dh, s0), g, _t = segment_case(seed)
        crossings += int(
            np.floor(ca - 0.5) != np.floor(cb - 0.5) or np.floor(ra - 0.5) != np.floor(rb - 0.5)
        )
        values = g(np.linspace(s0, 1.0, 4001))
        several += int(np.count_nonzero(np.diff(np.sign(values[np.isfinite(values)])) != 0) > 1)
        root, nodata_first = first_root_by_scan(g, s0, 1.0, n=4001)
        nodata += int(nodata_first)
        none += int(root is None and not nodata_first)
    assert crossings >= 30
    assert several >= 3
    assert nodata >= 2
    assert none >= 2


def test_a_segment_into_the_outer_half_cell_is_left_to_bisection():
    dem = np.full((5, 5), 10.0).ravel()
    _s, _ter, status = segment_root(dem, 5, 5, 2.0, 2.0, 0.3, 2.0, 15.0, 0.0, 10.0, 0.0)
    assert status == 2


def test_the_quadratic_roots_are_the_stable_ones():
    assert quadratic_first_root(1.0, -2.0, 0.0, 1.0) == 0.5  # linear
    assert quadratic_first_root(1.0, 0.0, -4.0, 1.0) == 0.5  # gb = 0
    assert quadratic_first_root(1.0, 0.0, 1.0, 10.0) == -1.0  # no real root
    assert quadratic_first_root(1.0, -2.0, 0.0, 0.4) == -1.0  # beyond the span
    assert quadratic_first_root(-1e-12, 5.0, 1.0, 1.0) == 0.0  # g ≤ 0 at the start
    assert quadratic_first_root(2.0, -3.0, 1.0, 5.0) == pytest.approx(1.0, rel=1e-15)  # 1 and 2
    # cancellation: 1 − 10⁸ σ + σ² has the small root 1e-8·(1 + 1e-16 + …); the textbook
    # (−b − √(b² − 4ac)) / 2a gives 0 or a root wrong in its first digits here
    getcontext().prec = 50
    b = Decimal(-(10**8))
    exact = float((-b - (b * b - 4).sqrt()) / 2)
    assert quadratic_first_root(1.0, -1e8, 1.0, 1.0) == pytest.approx(exact, rel=1e-15)
    textbook = (1e8 - np.sqrt(1e16 - 4.0)) / 2.0
    assert abs(textbook - exact) / exact > 1e-3


def kernel_case(dem, agl, n_draws=150, seed=2, slope=True, col0=None, course=(1.0, 0.0), wind=2.0):
    """ground_rows on synthetic tables (K = 1, 2 m height nodes) over ``dem`` (10 m cells, the
    sample at the window's centre or at column ``col0``, the course's unit vector ``course``
    (east, north), a wind of std ``wind`` [m/s]); with the brute-force reference (the terrain
    clamped at the window's outer half-cells, as the product's is)."""
    rng = np.random.default_rng(seed)
    rows, cols = dem.shape
    heights = np.arange(0.0, 240.001, 2.0)
    vx = rng.normal(15.0, 1.7, n_draws)
    stretch = 1.0 + 0.05 * rng.standard_normal(n_draws)
    fall_time = (np.sqrt(2.0 * heights[:, None] / 9.81) * stretch[None, :]).astype(np.float32)
    distance = (0.9 * vx[None, :] * fall_time).astype(np.float32)
    wind_east = rng.normal(0.0, wind, n_draws)
    wind_north = rng.normal(0.0, wind, n_draws)
    row0 = rows / 2.0
    col0 = cols / 2.0 if col0 is None else col0
    jac = np.array([[[0.1, 0.0], [0.0, -0.1]]])  # pixel per metre: 10 m cells, rows southward
    terrain = bilinear(dem)
    z = float(terrain(col0, row0)[0]) + agl
    d64 = distance.astype(np.float64)
    t64 = fall_time.astype(np.float64)
    step = np.max(np.abs(np.diff(d64, axis=0)) + np.hypot(wind_east, wind_north) * np.abs(
        np.diff(t64, axis=0)), axis=1)  # fmt: skip
    node_step = np.concatenate([step, [0.0]])[None, :]
    radius = np.array([float(np.max(d64[-1] + np.hypot(wind_east, wind_north) * t64[-1])) + 1.0])
    bound = _local_slopes(dem, np.array([col0]), np.array([row0]), jac, radius)
    if not slope:
        bound = np.array([np.inf])
    skip_top = np.array([np.searchsorted(heights, z - np.nanmin(dem))], dtype=np.int64)
    one = np.ones(1)
    out = ground_rows(
        heights, distance[None], fall_time[None],
        np.ones((1, 1, heights.size, n_draws), np.float32), np.array([0.5]),
        np.zeros(1, np.int64), np.zeros(1, np.int64), np.zeros(1),
        np.array([agl]), np.array([z]), np.array([course[0]]), np.array([course[1]]), one,
        wind_east, wind_north,
        np.ascontiguousarray(dem.ravel()), cols, rows, np.array([col0]), np.array([row0]), jac,
        np.array([np.nanmax(dem)]), bound, skip_top, node_step, np.empty(0), 1, 1, np.zeros(1),
        np.zeros(1), np.zeros((1, 2, 2)), 1e-6,
        *(np.empty((1, n_draws)) for _ in range(4)),
    )  # fmt: skip
    reference = np.empty(n_draws)
    for j in range(n_draws):

        def g(h, j=j):
            d = np.interp(h, heights, d64[:, j])
            t = np.interp(h, heights, t64[:, j])
            east = course[0] * d + wind_east[j] * t
            north = course[1] * d + wind_north[j] * t
            col = col0 + jac[0, 0, 0] * east + jac[0, 0, 1] * north
            row = row0 + jac[0, 1, 0] * east + jac[0, 1, 1] * north
            return z - h - terrain(np.clip(col, 0.5, cols - 0.5), np.clip(row, 0.5, rows - 0.5))

        root, _ = first_root_by_scan(g, 0.0, 239.0, n=12001)
        reference[j] = root
    # g strictly decreasing from node to node above the lower bound z − T_max (the node
    # search's condition, docs/model.md §12.1): the bound times the largest move < the spacing
    low = int(np.searchsorted(heights, z - np.nanmax(dem), side="right")) - 1
    proven = bool(np.all(bound[0] * node_step[0, low : skip_top[0]] < 2.0))
    return out, reference, proven


@pytest.mark.parametrize("slope", [True, False])
def test_fall_heights_on_gentle_terrain_are_the_first_roots(slope):
    rng = np.random.default_rng(4)
    y, x = np.mgrid[0:80, 0:80]
    dem = 300.0 + 12.0 * np.sin(x / 6.0) * np.cos(y / 5.0) + rng.uniform(0.0, 1.5, (80, 80))
    (_d, _t, _h, fall, lost, _s), reference, proof = kernel_case(dem, agl=70.0, slope=slope)
    assert proof == slope  # with the slope bound, g is proven decreasing: the node search's path
    assert lost[0] == 0
    np.testing.assert_allclose(fall[0], reference, rtol=0.0, atol=1e-6)
    assert np.ptp(reference) > 4.0  # the roots spread over several node intervals


@pytest.mark.parametrize("slope", [True, False])
def test_the_fall_meets_the_ridge_before_the_valley(slope):
    dem = np.full((80, 80), 100.0)
    # a ridge 15–45 m east of the sample (its top 25–35 m), then the valley floor again; wider
    # than an impact point moves from node to node (a narrower one can be missed: §12.1)
    dem[:, 42:44] = 175.0
    (_d, _t, _h, fall, lost, _s), reference, _proof = kernel_case(dem, agl=80.0, slope=slope)
    assert lost[0] == 0
    np.testing.assert_allclose(fall[0], reference, rtol=0.0, atol=1e-6)
    # the first root is on the ridge's near flank; the valley floor's root is at 80 m
    assert np.max(fall[0]) < 60.0


def test_falls_into_the_window_s_outer_half_cell_are_bisected():
    """A sample 30 m inside the window's west edge flying west-north-west over a slope down to
    the north: impacts reach the outer half-cell (the terrain clamped there, varying along the
    rows), where the closed form does not apply and the bisection does."""
    rng = np.random.default_rng(6)
    dem = 200.0 + 3.0 * np.arange(40.0)[:, None] + rng.uniform(0.0, 1.0, (40, 40))
    (distance, _t, _h, fall, lost, _s), reference, _proof = kernel_case(
        dem, agl=20.0, slope=False, col0=3.0, course=(-0.8, 0.6), wind=0.3
    )
    # draws whose march reaches a node off the window are lost (their fall is the height above
    # ground), as before; the others are held to the reference
    kept = fall[0] != 20.0
    assert lost[0] == np.count_nonzero(~kept) < 15
    assert np.count_nonzero(kept & (3.0 - 0.08 * distance[0] < 0.45)) > 20  # column < 0.5
    np.testing.assert_allclose(fall[0][kept], reference[kept], rtol=0.0, atol=5e-6)

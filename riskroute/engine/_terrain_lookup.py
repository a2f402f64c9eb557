"""Compiled look-ups of the ground step (numba): a value's place among nodes, the per-draw tables
at a height and a speed, the bilinear terrain, and g(H) and the impact point's pixel of one draw
(docs/model.md §12.1–12.2), for :mod:`riskroute.engine._terrain_kernels` (the terrain solve) and
:mod:`riskroute.engine._ground_kernels` (the ground rows).

Each is inlined (``inline="always"``) where it is called: numba passes each array of a call field
by field, and ~10 such calls per draw cost more than the look-ups themselves (docs/benchmarks.md,
"Issue 29"); :data:`_gap_called` is :func:`_gap_at` as a call, for the rarer march.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def _interval_in(heights, value, lo, hi):
    """Node interval l in [lo, hi − 1] with ``heights[l] ≤ value < heights[l + 1]`` (clamped)."""
    if value <= heights[lo]:
        return lo
    if value >= heights[hi]:
        return hi - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if heights[mid] <= value:
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True, nogil=True, inline="always")
def _locate(nodes, value):
    """Lower index and upper weight of ``value`` on ascending ``nodes`` (clamped): the interval
    of :func:`_interval_in` over all nodes, the weight clamped to [0, 1] (NaN stays NaN)."""
    n = nodes.shape[0]
    if n == 1:
        return 0, 0.0
    lo = _interval_in(nodes, value, 0, n - 1)
    w = (value - nodes[lo]) / (nodes[lo + 1] - nodes[lo])
    if w < 0.0:
        w = 0.0
    elif w > 1.0:
        w = 1.0
    return lo, w


@njit(cache=True, nogil=True, inline="always")
def _locate_near(nodes, value, hint):
    """:func:`_locate` that first tries the interval ``hint`` (the same result, no search when
    ``value`` is in it)."""
    n = nodes.shape[0]
    if (
        n > 1
        and hint >= 0
        and hint < n - 1
        and value > nodes[0]
        and value < nodes[n - 1]
        and nodes[hint] <= value
        and value < nodes[hint + 1]
    ):
        return hint, (value - nodes[hint]) / (nodes[hint + 1] - nodes[hint])
    return _locate(nodes, value)


@njit(cache=True, nogil=True, inline="always")
def _blend(table, k0, k1, wk, l0, wl, j):
    """Table value of draw j at the located height (l0, wl), blended over speed rows k0, k1."""
    l1 = l0 if wl == 0.0 else l0 + 1
    a = np.float64(table[k0, l0, j])
    b = np.float64(table[k0, l1, j])
    c = np.float64(table[k1, l0, j])
    d = np.float64(table[k1, l1, j])
    return (1.0 - wk) * (1.0 - wl) * a + (1.0 - wk) * wl * b + wk * (1.0 - wl) * c + wk * wl * d


@njit(cache=True, nogil=True, inline="always")
def _at_node(table, k0, k1, wk, node, j):
    """Table value of draw j at height node l, blended over speed rows k0, k1 (the bits of
    :func:`_blend` at weight 0)."""
    return (1.0 - wk) * np.float64(table[k0, node, j]) + wk * np.float64(table[k1, node, j])


@njit(cache=True, nogil=True, inline="always")
def _terrain(dem, width, height, col, row):
    """Bilinear terrain elevation at fractional pixel (col, row) of the window; NaN off it or
    next to nodata. Cell values are at cell centres (col + 0.5, row + 0.5)."""
    if not (col >= 0.0 and row >= 0.0 and col < width and row < height):
        return math.nan
    x = col - 0.5
    y = row - 0.5
    if width == 1:
        x = 0.0
    if height == 1:
        y = 0.0
    x = min(max(x, 0.0), width - 1.0)
    y = min(max(y, 0.0), height - 1.0)
    i0 = min(int(x), max(width - 2, 0))
    r0 = min(int(y), max(height - 2, 0))
    i1 = min(i0 + 1, width - 1)
    r1 = min(r0 + 1, height - 1)
    u = x - i0
    v = y - r0
    z00 = dem[r0 * width + i0]
    z01 = dem[r0 * width + i1]
    z10 = dem[r1 * width + i0]
    z11 = dem[r1 * width + i1]
    if u == 0.0 and v == 0.0:
        return z00
    return (1.0 - v) * ((1.0 - u) * z00 + u * z01) + v * ((1.0 - u) * z10 + u * z11)


@njit(cache=True, nogil=True, inline="always")
def _gap_at(distance, fall_time, a0, a1, w, l0, wl, j, ce, cn, we, wn, z, h, dem, geo):
    """``g(H) = z − H − T(p(H))`` of draw j at the located height ``h`` (NaN off the DEM) and
    the impact point's pixel (col, row)."""
    if wl == 0.0:
        dd = _at_node(distance, a0, a1, w, l0, j)
        tt = _at_node(fall_time, a0, a1, w, l0, j)
    else:
        dd = _blend(distance, a0, a1, w, l0, wl, j)
        tt = _blend(fall_time, a0, a1, w, l0, wl, j)
    e = dd * ce + we * tt
    nn = dd * cn + wn * tt
    col = geo[0] + geo[2] * e + geo[3] * nn
    row = geo[1] + geo[4] * e + geo[5] * nn
    return z - h - _terrain(dem, int(geo[6]), int(geo[7]), col, row), col, row


#: :func:`_gap_at` as a call, for the march (the rarer path: compiled once, not inlined thrice)
_gap_called = njit(cache=True, nogil=True)(getattr(_gap_at, "py_func", _gap_at))


@njit(cache=True, nogil=True, inline="always")
def _pixel_at(distance, fall_time, a0, a1, w, node, j, ce, cn, we, wn, geo):
    """The impact point's pixel (col, row) of draw j at height node ``node`` (the pixel of
    :func:`_gap_at` there, without the terrain)."""
    dd = _at_node(distance, a0, a1, w, node, j)
    tt = _at_node(fall_time, a0, a1, w, node, j)
    e = dd * ce + we * tt
    nn = dd * cn + wn * tt
    return geo[0] + geo[2] * e + geo[3] * nn, geo[1] + geo[4] * e + geo[5] * nn

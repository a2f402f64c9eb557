"""Compiled height of fall of one draw on the terrain (numba), for the ground step's kernel.

A draw's height of fall H solves ``g(H) = z − H − T(p(H)) = 0`` (docs/model.md §12.1): z the
aircraft's elevation, T the bilinear terrain, p(H) the impact point of a fall of height H. Its
impact distance d(H) and fall time t(H) are the linear interpolation of the tables between height
nodes (docs/model.md §12.2), so inside a node interval p(H) moves on a straight segment, and along
a segment within one DEM cell the bilinear T is a quadratic in H. The solve (:func:`solve_fall`):

* **the bracket**, the node interval whose upper node is the first with ``g ≤ 0``: where the
  terrain's slope bound proves g strictly decreasing over every node the fall can reach (the
  bound times the largest move of any draw's impact point from node to node below the nodes'
  spacing), the root is unique: :func:`_walk_segments` tries the closed form below on the
  previous draw's interval and its neighbours (no terrain look-up at the nodes), and where that
  fails :func:`_node_search` finds the interval by regula falsi on the nodes from the previous
  draw's interval (two or three table-and-terrain look-ups); where the bound proves it only
  above some node, :func:`_march` up to that node first and the same above it where the march
  met no root; otherwise :func:`_march` marches over the nodes from the lower bound
  ``z − T_max``, passing the nodes where the bound keeps g positive;
* **the root**: the smallest root of the quadratic of each DEM cell the segment crosses, in order
  along it (:func:`segment_root`, the numerically stable formula): no iteration and no further
  table read; a segment that reaches the window's outer half-cells (where :func:`_terrain`
  clamps) is bisected instead (:func:`_bisect_root`);
* **the fall height** ``H = z − T(p(H*))`` at the root H* (exact on flat ground, where the root
  is ``z − T``).

The per-draw path is inlined (``inline="always"``) into :func:`terrain_falls`, one call per
sample: numba passes each array of a call field by field, and ~10 such calls per draw cost more
than the look-ups themselves (docs/benchmarks.md, "Issue 29"); the march, the rarer path, stays a
call (every helper inlined, the first compilation took 98 s instead of 19 s).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from riskroute.engine._terrain_lookup import (
    _gap_at,
    _gap_called,
    _interval_in,
    _locate,
    _pixel_at,
    _terrain,
)

#: The first 16 hex digits of the SHA-256 of the compiled module whose kernels this file's call
#: (inlined into them, or called): editing it must change this line too, which renews this
#: file's numba cache (tests/unit/engine/test_numba_cache_dependencies.py fails until it does).
NUMBA_CACHE_DEPENDS = {"riskroute/engine/_terrain_lookup.py": "4ed9fe533e232314"}


@njit(cache=True, nogil=True, inline="always")
def _walk_segments(
    heights, distance, fall_time, a0, a1, w, j, ce, cn, we, wn, z, dem, geo, l_start, w_start, top,
    guess,
):  # fmt: skip
    """Root of a g proven strictly decreasing (:func:`solve_fall`'s ``proven`` nodes) by the
    closed form on the segment of node interval ``guess`` first, then on its neighbours in the
    direction the segment says, without the nodes' own look-ups: the root is unique, so the
    first segment holding it inside is the bracket the node search finds.

    Returns ``(l, s, T, found)``: the interval, the root's place s in it, the terrain there;
    ``found`` False after three segments, or where a segment meets nodata or the window's edge
    (the node search decides those).
    """
    width = int(geo[6])
    height = int(geo[7])
    c = min(max(guess, l_start), top - 1)
    for _segment in range(3):
        ca, ra = _pixel_at(distance, fall_time, a0, a1, w, c, j, ce, cn, we, wn, geo)
        cb, rb = _pixel_at(distance, fall_time, a0, a1, w, c + 1, j, ce, cn, we, wn, geo)
        s0 = w_start if c == l_start else 0.0
        h_l = heights[c]
        s, ter, status = segment_root(
            dem, width, height, ca, ra, cb, rb, z, h_l, heights[c + 1] - h_l, s0
        )
        if status == 0 and s > s0:  # g > 0 at the segment's start, its root inside
            return c, s, ter, True
        if status == 0:  # g ≤ 0 at the start: the root is below
            if c == l_start:
                break
            c -= 1
        elif status == 3:  # g > 0 along the whole segment: the root is above
            if c + 1 >= top:
                break
            c += 1
        else:
            break
    return c, 0.0, math.nan, False


@njit(cache=True, nogil=True, inline="always")
def quadratic_first_root(ga, gb, gc, span):
    """Smallest σ in [0, ``span``] with ``ga + gb·σ + gc·σ² = 0``; −1 where there is none.

    ``ga ≤ 0`` is a root at 0. The roots come from the numerically stable form
    ``q = −(gb + sign(gb)·√(gb² − 4·ga·gc)) / 2``, roots ``q / gc`` and ``ga / q`` (no
    cancellation between ``gb`` and the square root); ``gc = 0`` is the linear root.
    """
    if ga <= 0.0:
        return 0.0
    if gc == 0.0:
        if gb < 0.0:
            r = -ga / gb
            if r <= span:
                return r
        return -1.0
    disc = gb * gb - 4.0 * ga * gc
    if disc < 0.0:
        return -1.0
    q = -0.5 * (gb + math.copysign(math.sqrt(disc), gb))
    r1 = q / gc
    r2 = ga / q
    lo = min(r1, r2)
    hi = max(r1, r2)
    if lo >= 0.0 and lo <= span:
        return lo
    if hi >= 0.0 and hi <= span:
        return hi
    return -1.0


@njit(cache=True, nogil=True, inline="always")
def segment_root(dem, width, height, ca, ra, cb, rb, z, h_l, dh, s0):
    """First root of ``g(s) = z − (h_l + s·dh) − T(P(s))`` for s in [``s0``, 1], the impact point
    ``P(s) = (ca, ra) + s·(cb − ca, rb − ra)`` [pixel] on a segment, T the bilinear terrain.

    Returns ``(s, T(P(s)), status)``: status 0 a root, 1 nodata met before any root, 2 the
    segment leaves the window's interior (where :func:`_terrain` clamps; bisect instead), 3 no
    root on the segment (the caller's bracket says there is one at the end: rounding).
    The cells the segment crosses are visited in order along it; in each, T is
    ``t0 + t1·σ + t2·σ²`` in σ = s − (the cell's entry), so g is a quadratic whose smallest root
    in the cell is :func:`quadratic_first_root`'s.
    """
    x0 = ca - 0.5
    y0 = ra - 0.5
    dx = cb - ca
    dy = rb - ra
    s = s0
    xs = x0 + s * dx
    ys = y0 + s * dy
    x1 = x0 + dx
    y1 = y0 + dy
    w_top = width - 1.0
    h_top = height - 1.0
    if not (
        width >= 2
        and height >= 2
        and xs >= 0.0
        and xs <= w_top
        and x1 >= 0.0
        and x1 <= w_top
        and ys >= 0.0
        and ys <= h_top
        and y1 >= 0.0
        and y1 <= h_top
    ):
        return s, math.nan, 2
    ix = min(int(xs), width - 2)
    iy = min(int(ys), height - 2)
    for _cell in range(2 * (width + height)):
        sx = math.inf
        sy = math.inf
        if dx > 0.0:
            sx = (ix + 1.0 - x0) / dx
        elif dx < 0.0:
            sx = (ix - x0) / dx
        if dy > 0.0:
            sy = (iy + 1.0 - y0) / dy
        elif dy < 0.0:
            sy = (iy - y0) / dy
        s_exit = min(sx, sy, 1.0)
        k = iy * width + ix
        z00 = dem[k]
        z01 = dem[k + 1]
        z10 = dem[k + width]
        z11 = dem[k + width + 1]
        if not (z00 == z00 and z01 == z01 and z10 == z10 and z11 == z11):
            return s, math.nan, 1
        u = x0 + s * dx - ix
        v = y0 + s * dy - iy
        a = z01 - z00
        b = z10 - z00
        c = z00 - z01 - z10 + z11
        t0 = z00 + a * u + b * v + c * u * v
        t1 = a * dx + b * dy + c * (u * dy + v * dx)
        t2 = c * dx * dy
        sigma = quadratic_first_root(z - (h_l + s * dh) - t0, -dh - t1, -t2, max(s_exit - s, 0.0))
        if sigma >= 0.0:
            return s + sigma, t0 + sigma * (t1 + sigma * t2), 0
        if s_exit >= 1.0:
            break
        if sx <= sy:
            ix += 1 if dx > 0.0 else -1
        if sy <= sx:
            iy += 1 if dy > 0.0 else -1
        if ix < 0 or iy < 0 or ix > width - 2 or iy > height - 2:
            break
        s = s_exit
    return 1.0, math.nan, 3


@njit(cache=True, nogil=True)
def _bisect_root(dem, width, height, ca, ra, cb, rb, z, h_l, dh, s0, tol):
    """A root of g on the segment of :func:`segment_root` by bisection of [s0, 1] to ``tol``
    [m] in H (g(s0) > 0 ≥ g(1)); ``(s, T(P(s)))``, T NaN where the fall met nodata."""
    lo = s0
    hi = 1.0
    for _it in range(200):
        if (hi - lo) * dh <= tol:
            break
        mid = 0.5 * (lo + hi)
        ter = _terrain(dem, width, height, ca + mid * (cb - ca), ra + mid * (rb - ra))
        if ter != ter:
            return mid, ter
        if z - (h_l + mid * dh) - ter > 0.0:
            lo = mid
        else:
            hi = mid
    return hi, _terrain(dem, width, height, ca + hi * (cb - ca), ra + hi * (rb - ra))


@njit(cache=True, nogil=True, inline="always")
def _node_search(
    heights, distance, fall_time, a0, a1, w, j, ce, cn, we, wn, z, dem, geo, lo, hi, guess, slope
):
    """Bracket of the root where g is strictly decreasing over the nodes ``lo`` … ``hi`` (g > 0
    at ``lo``, expected ≤ 0 at ``hi``): the node interval [l, l + 1] with g(l) > 0 ≥ g(l + 1),
    by regula falsi on the nodes from ``guess`` (``slope`` estimates dg/dH before two nodes are
    known), both ends evaluated.

    Returns ``(l, g_l, col_l, row_l, g_l1, col_l1, row_l1, status)``: status 0 found, 1 nodata,
    2 g(hi) > 0 (the caller marches from the lower bound instead).
    """
    lo_known = False
    hi_known = False
    g_lo = 0.0
    c_lo = 0.0
    r_lo = 0.0
    g_hi = 0.0
    c_hi = 0.0
    r_hi = 0.0
    c = min(max(guess, lo), hi)
    for it in range(heights.shape[0] + 2):
        g, col, row = _gap_at(
            distance, fall_time, a0, a1, w, c, 0.0, j, ce, cn, we, wn, z, heights[c], dem, geo
        )
        if g != g:
            return c, g, col, row, g, col, row, 1
        # the lower end, proven positive, is taken whatever its sign (0 = a root at the node)
        below = g > 0.0 or (c == lo and not lo_known)
        if below:
            lo = c
            g_lo = g
            c_lo = col
            r_lo = row
            lo_known = True
            if c == hi:
                return c, g, col, row, g, col, row, 2
        else:
            hi = c
            g_hi = g
            c_hi = col
            r_hi = row
            hi_known = True
        if hi - lo <= 1:
            if not lo_known:
                c = lo
                continue
            if not hi_known:
                c = hi
                continue
            break
        if lo_known and hi_known:
            estimate = heights[lo] + g_lo * (heights[hi] - heights[lo]) / (g_lo - g_hi)
        elif lo_known:
            estimate = heights[lo] - g_lo / slope
        else:
            estimate = heights[hi] - g_hi / slope
        node = _interval_in(heights, estimate, lo, hi)
        c = node + 1 if below else node
        if it >= 4:
            c = (lo + hi) // 2  # regula falsi slow: bisect the nodes
        c = min(max(c, lo + 1), hi - 1)
    return lo, g_lo, c_lo, r_lo, g_hi, c_hi, r_hi, 0


@njit(cache=True, nogil=True)
def _march(
    heights, distance, fall_time, a0, a1, w, j, ce, cn, we, wn, z, g_lo, known, c_lo, r_lo, base,
    dem, geo, cum, can_skip, skip_top, stop,
):  # fmt: skip
    """First node with g ≤ 0 above ``base`` up to node ``stop`` (g = ``g_lo`` > 0 at a height in
    node interval ``base``; ``known``: at node ``base`` itself, its pixel ``c_lo``, ``r_lo``),
    marching over the nodes; with ``can_skip`` the nodes where
    ``g_lo − (cum[m] − cum[base]) > 10⁻³`` m keeps g positive (valid up to ``skip_top``) are
    passed without evaluating them, and the node before the first ``g ≤ 0`` is evaluated, so the
    node found is that of the march over every node. No node above ``stop`` is passed or
    evaluated (``stop`` ≥ the node count: no such limit).

    Returns ``(node, g_node, col, row, lower_known, g_lower, col_lower, row_lower, status)``:
    the lower values are node − 1's where it was evaluated; status 0 found, 1 nodata, 2 no node
    meets the terrain, 4 g > 0 at every node up to ``stop`` (evaluated at ``stop``: the lower
    values).
    """
    n_heights = heights.shape[0]
    margin = 1e-3
    node = base + 1
    while node < n_heights:
        if node > stop:
            return node, 0.0, 0.0, 0.0, True, g_lo, c_lo, r_lo, 4
        if can_skip:
            m = node
            while (
                m < n_heights
                and m <= skip_top
                and m < stop
                and g_lo - (cum[m] - cum[base]) > margin
            ):
                m += 1
            if m >= n_heights:
                break
            if m > node:
                g_m, c_m, r_m = _gap_called(
                    distance, fall_time, a0, a1, w, m, 0.0, j, ce, cn, we, wn, z, heights[m], dem,
                    geo,
                )  # fmt: skip
                if g_m != g_m:
                    return m, g_m, c_m, r_m, False, g_lo, c_lo, r_lo, 1
                if g_m > 0.0:
                    g_lo = g_m
                    c_lo = c_m
                    r_lo = r_m
                    known = True
                    base = m
                    node = m + 1
                    continue
                g_b, c_b, r_b = _gap_called(
                    distance, fall_time, a0, a1, w, m - 1, 0.0, j, ce, cn, we, wn, z,
                    heights[m - 1], dem, geo,
                )  # fmt: skip
                if g_b == g_b and g_b > 0.0:
                    return m, g_m, c_m, r_m, True, g_b, c_b, r_b, 0
                can_skip = False  # the bound did not hold: march every node from here
        g, col, row = _gap_called(
            distance, fall_time, a0, a1, w, node, 0.0, j, ce, cn, we, wn, z, heights[node], dem, geo
        )
        if g != g:
            return node, g, col, row, False, g_lo, c_lo, r_lo, 1
        if g <= 0.0:
            return node, g, col, row, known and base == node - 1, g_lo, c_lo, r_lo, 0
        g_lo = g
        c_lo = col
        r_lo = row
        known = True
        base = node
        node += 1
    return node, 0.0, 0.0, 0.0, False, g_lo, c_lo, r_lo, 2


@njit(cache=True, nogil=True)
def _march_bracket(
    heights, distance, fall_time, a0, a1, w, j, ce, cn, we, wn, z, h_start, dem, geo, cum,
    can_skip, skip_top, stop,
):  # fmt: skip
    """Bracket of the first root by :func:`_march` from the lower bound ``h_start``, up to node
    ``stop``.

    Returns ``(l, s0, g_l, col_l, row_l, g_l1, col_l1, row_l1, status)``: the node interval l,
    the bracket's start in it (the lower bound's weight where the bracket starts there, else 0),
    g and the pixel at nodes l and l + 1; status 0 found, 1 lost (nodata, off the window, or no
    node meets the terrain), 3 the root is ``h_start`` itself (g there in ``g_l``), 4 g > 0 at
    every node up to ``stop``.
    """
    l_start, wl = _locate(heights, h_start)
    g0, c0, r0 = _gap_called(
        distance, fall_time, a0, a1, w, l_start, wl, j, ce, cn, we, wn, z, h_start, dem, geo
    )
    if g0 != g0:
        return l_start, 0.0, g0, c0, r0, g0, c0, r0, 1
    if g0 <= 0.0:
        return l_start, 0.0, g0, c0, r0, g0, c0, r0, 3
    node, g_u, c_u, r_u, known, g_l, c_l, r_l, status = _march(
        heights, distance, fall_time, a0, a1, w, j, ce, cn, we, wn, z, g0, wl == 0.0, c0, r0,
        l_start, dem, geo, cum, can_skip, skip_top, stop,
    )  # fmt: skip
    lb = node - 1
    if status == 4:
        return lb, 0.0, g_l, c_l, r_l, g_u, c_u, r_u, 4
    if status != 0:
        return lb, 0.0, g_l, c_l, r_l, g_u, c_u, r_u, 1
    s0 = wl if lb == l_start else 0.0
    if not known:
        g_l, c_l, r_l = _gap_called(
            distance, fall_time, a0, a1, w, lb, 0.0, j, ce, cn, we, wn, z, heights[lb], dem, geo
        )
        if g_l != g_l:
            return lb, 0.0, g_l, c_l, r_l, g_u, c_u, r_u, 1
    return lb, s0, g_l, c_l, r_l, g_u, c_u, r_u, 0


@njit(cache=True, nogil=True, inline="always")
def _fall_at_root(z, ter, h_l, dh, s):
    """The fall height at the root, at place s of node interval [h_l, h_l + dh]: ``z − T`` with
    T the terrain there (exact on flat ground), the root's own height where that is not
    positive."""
    return z - ter if z - ter > 0.0 else h_l + s * dh


@njit(cache=True, nogil=True, inline="always")
def solve_fall(
    heights, distance, fall_time, a0, a1, w, j, ce, cn, we, wn, z, h_start, l_start, w_start, dem,
    geo, cum, can_skip, skip_top, proven, guess, slope, tol,
):  # fmt: skip
    """Height of fall of draw j (docs/model.md §12.1), as the module docstring says.

    ``h_start`` is the lower bound ``max(0, z − T_max)`` (node interval ``l_start``, weight
    ``w_start``: the closed form starts there in that interval, as the march's does); ``cum``,
    ``can_skip`` and ``skip_top`` the march's slope bound (:func:`_march`); ``proven``: the
    lowest node from which g is proven strictly decreasing up to ``skip_top`` (−1: none; from
    ``l_start``, the whole reach: the segment walk and :func:`_node_search` from the node
    ``guess`` with ``slope`` ≈ dg/dH; from a higher node, the march up to it first, and the walk
    and search above it where the march meets no root); ``tol`` [m] the
    bisection's tolerance where the closed form does not apply. Returns ``(fall, found, l,
    slope)``: the fall height [m], whether the fall met the terrain inside the window without
    nodata, and the bracket's node interval and secant dg/dH (the next draw's ``guess`` and
    ``slope``).
    """
    s0 = 0.0
    lb = l_start
    g_l = c_l = r_l = g_u = c_u = r_u = 0.0
    status = 4  # the walk and the search decide: g proven decreasing from l_start
    if proven != l_start:
        # no proof (−1): the march over every node from h_start; the bound proven only above
        # node ``proven``: the march up to it, where g may turn (status 4: it met no root)
        lb, s0, g_l, c_l, r_l, g_u, c_u, r_u, status = _march_bracket(
            heights, distance, fall_time, a0, a1, w, j, ce, cn, we, wn, z, h_start, dem, geo, cum,
            can_skip, skip_top, proven if proven > l_start else heights.shape[0],
        )  # fmt: skip
    if status == 4:  # above node lo the root is the only one
        top = min(skip_top, heights.shape[0] - 1)
        lo = max(proven, l_start)
        lb, s, ter, found = _walk_segments(
            heights, distance, fall_time, a0, a1, w, j, ce, cn, we, wn, z, dem, geo, lo,
            w_start if lo == l_start else 0.0, top, guess,
        )  # fmt: skip
        if found:
            fall = _fall_at_root(z, ter, heights[lb], heights[lb + 1] - heights[lb], s)
            return fall, True, lb, slope
        lb, g_l, c_l, r_l, g_u, c_u, r_u, status = _node_search(
            heights, distance, fall_time, a0, a1, w, j, ce, cn, we, wn, z, dem, geo, lo, top,
            guess, slope,
        )  # fmt: skip
        # g > 0 below h_start: the march's start, the same bits
        s0 = w_start if status == 0 and lb == l_start else 0.0
        if status == 2:
            # g > 0 still at the bound's top node (the root at h_start itself, where the nodes'
            # rounding puts the top node just below it, or the terrain lower than the
            # footprint's minimum): the march from h_start over every node
            lb, s0, g_l, c_l, r_l, g_u, c_u, r_u, status = _march_bracket(
                heights, distance, fall_time, a0, a1, w, j, ce, cn, we, wn, z, h_start, dem, geo,
                cum, can_skip, skip_top, heights.shape[0],
            )  # fmt: skip
    if status == 1:  # nodata or off the window
        return 0.0, False, guess, slope
    if status == 3:  # the fall meets the terrain at the lower bound itself
        ter = z - h_start - g_l
        return (z - ter if z - ter > 0.0 else h_start), True, lb, slope
    h_l = heights[lb]
    dh = heights[lb + 1] - h_l
    width = int(geo[6])
    height = int(geo[7])
    s, ter, status = segment_root(dem, width, height, c_l, r_l, c_u, r_u, z, h_l, dh, s0)
    if status == 2:
        s, ter = _bisect_root(dem, width, height, c_l, r_l, c_u, r_u, z, h_l, dh, s0, tol)
    elif status == 3:
        ter = z - heights[lb + 1] - g_u
    if ter != ter:
        return 0.0, False, guess, slope
    secant = (g_u - g_l) / dh
    if not secant < 0.0:
        secant = slope
    return _fall_at_root(z, ter, h_l, dh, s), True, lb, secant


@njit(cache=True, nogil=True)
def terrain_falls(
    heights, distance, fall_time, a0, a1, w, ce, cn, fw, wind_east, wind_north, z, agl, dem, geo,
    t_max, slope_bound, skip_top, node_step, tol, falls, nodes,
):  # fmt: skip
    """Height of fall [m] of every draw of one sample into ``falls`` (``agl`` where the fall is
    lost) and its node interval into ``nodes`` (−1 where lost); returns the count lost.

    ``z`` the aircraft's elevation, ``t_max`` the highest terrain in the sample's footprint box,
    ``slope_bound`` the bound on the terrain's slope there [m/m] (inf: none), ``skip_top`` the
    highest node whose falls stay in that box, ``node_step`` (K, L) the largest move of any
    draw's impact point from node to node [m] (docs/model.md §12.1). One call per sample: the
    draws' loop and its look-ups are compiled into one function.
    """
    n_heights = heights.shape[0]
    # g(H) = z − H − T(p(H)); g(0) > 0 (the sample is above the ground), no root below h_start
    h_start = max(0.0, z - t_max)
    l_start, w_start = _locate(heights, h_start)
    cum = np.zeros(n_heights)
    can_skip = slope_bound < math.inf
    proven = l_start  # the lowest node from which g is proven strictly decreasing to skip_top
    if can_skip:
        # g falls by at most cum[m] − cum[l] from node l to m, and strictly from node to node
        # where the terrain's rise along the fall is bounded below the nodes' spacing
        scale = slope_bound * max(fw, 1.0)
        for node in range(n_heights - 1):
            step = max(node_step[a0, node], node_step[a1, node])
            spacing = heights[node + 1] - heights[node]
            cum[node + 1] = cum[node] + spacing + scale * step
            if l_start <= node < skip_top and not scale * step < spacing:
                proven = node + 1
    if not can_skip or proven >= min(skip_top, n_heights - 1):
        proven = -1  # no node interval proven: the march
    guess = _locate(heights, agl)[0]
    slope = -1.0
    lost = 0
    for j in range(wind_east.shape[0]):
        fall, found, guess, slope = solve_fall(
            heights, distance, fall_time, a0, a1, w, j, ce, cn, fw * wind_east[j],
            fw * wind_north[j], z, h_start, l_start, w_start, dem, geo, cum, can_skip, skip_top,
            proven, guess, slope, tol,
        )  # fmt: skip
        if found:
            falls[j] = fall
            nodes[j] = guess
        else:
            lost += 1
            falls[j] = agl
            nodes[j] = -1
    return lost

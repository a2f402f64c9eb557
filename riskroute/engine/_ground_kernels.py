"""Compiled ground step of the risk engine (numba): terrain-aware height of fall, shelter look-up.

For each route sample i and draw j it gives the impact distance, fall time and A_c·P_F of the
draw when the ground is not flat or the sheltering varies (docs/model.md §12):

* the descent of draw j is tabulated against the height of fall H at altitude nodes
  (``heights``) for each speed node; d(H), t(H) and A_c·P_F(H) are the linear interpolation
  between nodes, blended between the sample's two speed nodes;
* with terrain, H solves ``z_i − H = T(p(H))`` (aircraft elevation minus height of fall = the
  terrain elevation at the impact point ``p(H) = d(H)·course + f_w·w·t(H)``): the first root
  along the fall, its node interval found by a search on the nodes where the terrain's slope
  bound proves the root unique and by the march from the lower bound ``z_i − T_max`` elsewhere,
  then in closed form: within a node interval p(H) moves on a straight segment and the bilinear
  terrain along it is a quadratic per DEM cell (:mod:`riskroute.engine._terrain_kernels`);
* with a shelter raster, p_s is the value of the cell the impact lands in, and A_c·P_F is the
  linear interpolation between shelter nodes (exact at a node).

numba's cache of :func:`ground_rows` holds the code of the terrain kernels it calls and is
renewed only when this file changes: :data:`NUMBA_CACHE_DEPENDS` records the terrain kernels'
SHA-256, so that editing them changes this file too (a test holds it to the file).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from riskroute.engine._terrain_kernels import terrain_falls
from riskroute.engine._terrain_lookup import _blend, _locate, _locate_near

#: The first 16 hex digits of the SHA-256 of each compiled module whose kernels this file's call.
#: numba renews a cached function only when its own file changes, and the cache holds the code
#: of every kernel it calls: editing one of these files must change this line too, which renews
#: the cache (tests/unit/engine/test_numba_cache_dependencies.py fails until it does).
NUMBA_CACHE_DEPENDS = {
    "riskroute/engine/_terrain_kernels.py": "0cf0f6a66d49c34d",
    "riskroute/engine/_terrain_lookup.py": "4ed9fe533e232314",
}


@njit(cache=True, nogil=True, inline="always")
def _shelter_harm(
    out_d,  # (n, N) impact distances [m], read
    out_t,  # (n, N) fall times [s], read
    out_h,  # (n, N) A_c·P_F [m²], written at (i, j)
    i,
    j,
    we,  # wind drift velocity east of the draw at the sample, f_w·w_e [m/s]
    wn,
    ce,  # course east, north of the sample (unit vector)
    cn,
    harm,
    shelter_nodes,
    a0,
    a1,
    w,
    lf,
    wf,
    shelter,
    sh_width,
    sh_height,
    col0,  # fractional column and row of the sample in the shelter window
    row0,
    sh_jac,  # (n, 2, 2) [pixel/m]
):
    """Write A_c·P_F of draw j of sample i at the shelter of the cell its impact lands in (from
    ``out_d``, ``out_t``), the linear interpolation between shelter nodes; 0 when the cell has no
    value. Return 1 for a draw without a shelter value, else 0."""
    dd = out_d[i, j]
    tt = out_t[i, j]
    e = dd * ce + we * tt
    nn = dd * cn + wn * tt
    col = col0 + sh_jac[i, 0, 0] * e + sh_jac[i, 0, 1] * nn
    row = row0 + sh_jac[i, 1, 0] * e + sh_jac[i, 1, 1] * nn
    value = math.nan
    if col >= 0.0 and row >= 0.0 and col < sh_width and row < sh_height:
        value = shelter[int(row) * sh_width + int(col)]
    if value != value:
        out_h[i, j] = 0.0
        return 1
    s_index, s_weight = _locate(shelter_nodes, value)
    h0 = _blend(harm[s_index], a0, a1, w, lf, wf, j)
    if s_weight > 0.0 and shelter_nodes.shape[0] > 1:
        h1 = _blend(harm[s_index + 1], a0, a1, w, lf, wf, j)
        h0 = (1.0 - s_weight) * h0 + s_weight * h1
    out_h[i, j] = h0
    return 0


@njit(cache=True, nogil=True, inline="always")
def draw_rows(
    out_d, out_t, out_h, i, j, we, wn, ce, cn, distance, fall_time, harm, shelter_nodes, a0, a1, w,
    lf, wf, shelter, sh_width, sh_height, col0, row0, sh_jac,
):  # fmt: skip
    """Write draw j of sample i at its located height of fall (lf, wf): the impact distance, the
    fall time and A_c·P_F (at the shelter of its impact cell with a shelter raster, else at the
    one shelter node). Return 1 for a draw without a shelter value, else 0."""
    out_d[i, j] = _blend(distance, a0, a1, w, lf, wf, j)
    out_t[i, j] = _blend(fall_time, a0, a1, w, lf, wf, j)
    if shelter.shape[0] > 0:
        return _shelter_harm(
            out_d, out_t, out_h, i, j, we, wn, ce, cn, harm, shelter_nodes, a0, a1, w, lf, wf,
            shelter, sh_width, sh_height, col0, row0, sh_jac,
        )  # fmt: skip
    out_h[i, j] = _blend(harm[0], a0, a1, w, lf, wf, j)
    return 0


@njit(cache=True, nogil=True, inline="always")
def sample_geo(dem_col, dem_row, dem_jac, dem_width, dem_height, i):
    """Sample i's terrain frame for the terrain kernels: its fractional column and row in the
    window, its pixel-per-metre Jacobian (4 values) and the window's width and height."""
    geo = np.empty(8)
    geo[0] = dem_col[i]
    geo[1] = dem_row[i]
    geo[2] = dem_jac[i, 0, 0]
    geo[3] = dem_jac[i, 0, 1]
    geo[4] = dem_jac[i, 1, 0]
    geo[5] = dem_jac[i, 1, 1]
    geo[6] = dem_width
    geo[7] = dem_height
    return geo


@njit(cache=True, nogil=True)
def empty_rows(n, m):
    """An uninitialised (n, m) float64 array from numba's allocator (numpy's asks the kernel
    for huge pages for large arrays, whose first touch costs more here: docs/benchmarks.md)."""
    return np.empty((n, m))


@njit(cache=True, parallel=True, nogil=True)
def ground_rows(
    heights,  # (L,) height-of-fall nodes [m], ascending
    distance,  # (K, L, N) float32 [m]
    fall_time,  # (K, L, N) float32 [s]
    harm,  # (S, K, L, N) float32 A_c P_F [m²] at each shelter node
    shelter_nodes,  # (S,) ascending
    k0,  # (n,) lower speed node
    k1,  # (n,) upper speed node
    wk,  # (n,) upper speed weight
    agl,  # (n,) height above ground under the sample [m] (the fall height without terrain)
    elevation,  # (n,) aircraft elevation [m] (terrain only)
    course_east,
    course_north,
    wind_factor,
    wind_east,  # (N,)
    wind_north,  # (N,)
    dem,  # (Hd*Wd,) terrain window, NaN = nodata; size 0 = no terrain
    dem_width,
    dem_height,
    dem_col,  # (n,) fractional column of the sample in the terrain window
    dem_row,
    dem_jac,  # (n, 2, 2) [pixel/m]
    dem_max,  # (n,) highest terrain the sample's impacts can meet [m]
    dem_slope,  # (n,) bound on |ΔT| / |Δp| within the sample's footprint [m/m]; inf = unknown
    skip_top,  # (n,) highest height node whose falls stay within that footprint
    node_step,  # (K, L) largest |Δd| + |w| |Δt| of any draw from node l to l + 1 [m]
    shelter,  # (Hs*Ws,) shelter window, NaN = nodata; size 0 = no shelter raster
    sh_width,
    sh_height,
    sh_col,
    sh_row,
    sh_jac,
    tol,  # bisection tolerance on H where the closed form does not apply [m]
    out_d,  # (n, N) written: impact distance [m]
    out_t,  # (n, N) written: fall time [s]
    out_h,  # (n, N) written: A_c·P_F [m²]
    out_fall,  # (n, N), or (n, 1) without terrain, written: height of fall [m]
):
    """Return ``(dist, time, harm, fall_height, terrain_lost, shelter_lost)``: the four output
    arrays, filled, and (n,) counts. The caller passes the outputs, so that a run's chunks can
    write into the same memory (a fresh 17 MB array is first touched page by page: ≈ 2 µs per
    4 kB page here, docs/benchmarks.md). ``fall_height`` is (n, 1) without terrain, where every
    draw falls the sample's height above ground (a row per draw would only be that value N
    times: 8 bytes a draw written and read).

    ``terrain_lost[i]`` counts draws whose fall left the terrain window or met nodata (their
    fall height is the sample's height above ground); ``shelter_lost[i]`` the draws whose impact
    cell has no shelter value (their harm is 0; the engine refuses more than a few of them).
    """
    n = agl.shape[0]
    n_draws = wind_east.shape[0]
    with_terrain = dem.shape[0] > 0
    with_shelter = shelter.shape[0] > 0
    t_lost = np.zeros(n, dtype=np.int64)
    s_lost = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        a0 = k0[i]
        a1 = k1[i]
        w = wk[i]
        ce = course_east[i]
        cn = course_north[i]
        fw = wind_factor[i]
        s_lost_here = 0
        if not with_terrain:
            # flat ground: every draw falls the sample's height above ground, so d and t are one
            # pass each over the draws (contiguous, vectorised); the shelter look-up reads them
            out_fall[i, 0] = agl[i]
            l_flat, w_flat = _locate(heights, agl[i])
            for j in range(n_draws):
                out_d[i, j] = _blend(distance, a0, a1, w, l_flat, w_flat, j)
            for j in range(n_draws):
                out_t[i, j] = _blend(fall_time, a0, a1, w, l_flat, w_flat, j)
            if not with_shelter:
                for j in range(n_draws):
                    out_h[i, j] = _blend(harm[0], a0, a1, w, l_flat, w_flat, j)
            else:
                for j in range(n_draws):
                    s_lost_here += _shelter_harm(
                        out_d, out_t, out_h, i, j, fw * wind_east[j], fw * wind_north[j], ce, cn,
                        harm, shelter_nodes, a0, a1, w, l_flat, w_flat, shelter, sh_width,
                        sh_height, sh_col[i], sh_row[i], sh_jac,
                    )  # fmt: skip
            s_lost[i] = s_lost_here
            continue
        nodes = np.full(n_draws, -1, dtype=np.int64)
        geo = sample_geo(dem_col, dem_row, dem_jac, dem_width, dem_height, i)
        lost_here = terrain_falls(
            heights, distance, fall_time, a0, a1, w, ce, cn, fw, wind_east, wind_north,
            elevation[i], agl[i], dem, geo, dem_max[i], dem_slope[i], skip_top[i], node_step,
            tol, out_fall[i], nodes,
        )  # fmt: skip
        for j in range(n_draws):
            lf, wf = _locate_near(heights, out_fall[i, j], nodes[j])
            s_lost_here += draw_rows(
                out_d, out_t, out_h, i, j, fw * wind_east[j], fw * wind_north[j], ce, cn,
                distance, fall_time, harm, shelter_nodes, a0, a1, w, lf, wf, shelter, sh_width,
                sh_height, sh_col[i], sh_row[i], sh_jac,
            )  # fmt: skip
        t_lost[i] = lost_here
        s_lost[i] = s_lost_here
    return out_d, out_t, out_h, out_fall, t_lost, s_lost

"""Compiled per-draw steps of the glide and parachute modes (numba), docs/model.md §14.4.

Two loops per chunk of route samples:

* :func:`mode_geometry` — per sample i and draw j: the bilinear blend of the four air-frame
  table rows, the wind (f(h_i) w_j) added to the displacement and the impact velocity (§14.1,
  F1), the ground-relative impact speed and angle, and the impact point in raster pixels
  through the sample's local frame (§3.5); with the harm model's point terms (the JARUS area
  with the Dalamagkidis probability, ``HarmModel.point_terms``) also A_c·P_F of the impact
  (:func:`harm_point`, the numpy kernel's formulas one impact at a time, with fewer
  transcendental functions),
  otherwise the speed and angle for the harm model in numpy;
* :func:`mode_lookup` — the population density of the impact cell (1.0 inside the window,
  NaN = nodata), ρ·A_c·P_F, the per-sample mean F_{i,m}, the per-draw totals, the lost draws,
  and optionally the impact grid.

Same conventions as :mod:`riskroute.engine._kernels`: a cell (r, c) covers c ≤ col < c + 1,
r ≤ row < r + 1; an impact off the raster or on nodata counts zero people and is counted.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

_KNEE = math.radians(10.0)  # as riskroute.harm._kernels: the restitution line starts at 10°
_SLOPE = 0.2 / 80.0 * (180.0 / math.pi)
_TAIL = 700.0


@njit(cache=True, nogil=True)
def point_constants(terms):
    """Constants of :func:`harm_point` from the harm model's point terms: tan of the JARUS
    lower angle and of the restitution knee, and the factor K of the Dalamagkidis
    k = √(α/β)·(β/E)^(1/(4 p_s)) when 4 p_s is 2 (k = K / v) or 1 (k = K / v²)."""
    c = np.empty(4)
    c[0] = math.tan(terms[0])
    c[1] = math.tan(_KNEE)
    c[2] = math.exp(terms[10] + terms[8] / 2.0) / math.sqrt(terms[7])
    c[3] = math.exp(terms[10] + terms[8]) / terms[7]
    return c


@njit(cache=True, nogil=True)
def harm_point(speed, down, horizontal, terms, constants):
    """A_c·P_F [m²] of one impact of ``speed`` [m/s] whose velocity has the components ``down``
    and ``horizontal`` [m/s] (relative to the ground), from the harm model's point terms
    (``HarmModel.point_terms``) and their :func:`point_constants`: the JARUS area and the
    Dalamagkidis probability of ``riskroute.harm._kernels``, the same formulas with fewer
    transcendental functions (docs/model.md §14.4): tan θ = down / horizontal, θ itself only
    past the restitution knee, and for p_s = 0.5 or 0.25 P_F = v/(K + v) or v²/(K + v²)
    without a logarithm and an exponential. Equal to the numpy model to a few ulp. NaN for an
    upward (or NaN) impact velocity, whose angle is outside [0, π/2] (the numpy model refuses
    it)."""
    if not (down >= 0.0):
        return math.nan
    if down == 0.0:
        tan = 0.0
    elif horizontal > 0.0:
        tan = down / horizontal
    else:
        tan = math.inf  # a vertical impact
    tan = max(tan, constants[0])  # θ at least the JARUS lower angle
    # the slide term is (e v_h)² − v_min² where positive, and e ≤ 0.8: none unless 0.8 v_h
    # exceeds v_min (a parachute's drift, a slow impact), so neither θ nor the rest is needed
    # (the margin covers the rounding of v / (1 / cos θ) against v_h)
    if terms[1] != 0.0 and 0.8 * horizontal > terms[5] * (1.0 - 1e-9):
        y = math.sqrt(tan * tan + 1.0)  # 1 / cos θ
        x = math.atan(tan) - _KNEE if tan > constants[1] else 0.0
        x *= -_SLOPE
        x += 0.8  # e
        x *= speed
        x /= y  # e v_h
        y = x + terms[5]
        x -= terms[5]
        x = max(x, 0.0)
        x *= y
        x *= terms[6]  # d_s
        area = terms[2] / tan + x
    else:
        area = terms[2] / tan
    area = area * terms[3] + terms[4]
    if terms[9] == 2.0:  # p_s = 0.5: P_F = 1 / (1 + K / v)
        return area * speed / (constants[2] + speed)
    if terms[9] == 1.0:  # p_s = 0.25: P_F = 1 / (1 + K / v²)
        energy = speed * speed
        return area * energy / (constants[3] + energy)
    energy = speed * speed
    energy *= terms[7]
    log_k = np.log(energy)  # −inf at E = 0: ln k = +inf, P_F = 0
    log_k = terms[8] - log_k
    log_k /= terms[9]
    log_k += terms[10]
    if log_k > _TAIL:
        tail = math.exp(-log_k)
        return area * (tail / (1.0 + tail))
    return area / (math.exp(log_k) + 1.0)


@njit(cache=True, parallel=True, nogil=True)
def mode_geometry(
    rows,  # (S, 4) int64 table rows of the samples' corners
    weights,  # (S, 4) bilinear weights
    distance,  # (M, N) air-frame distance along the course [m]
    lateral,  # (M, N) air-frame offset to the right of the course [m]
    time,  # (M, N) fall time [s]
    vx,  # (M, N) air velocity at impact along the course [m/s]
    v_lateral,  # (M, N) ... to the right [m/s]
    vy,  # (M, N) ... down [m/s]
    course_east,  # (S,)
    course_north,  # (S,)
    wind_factor,  # (S,)
    wind_east,  # (N,) [m/s]
    wind_north,  # (N,) [m/s]
    origin_col,  # (S,) absolute pixel column of the sample
    origin_row,  # (S,)
    jacobian,  # (S, 2, 2) [pixel/m]
    harm_terms,  # (11,) HarmModel.point_terms, or (0,): speed and angle out instead of harm
    raster_width,  # columns of the population raster
    raster_height,  # rows
):
    """Return ``(speed, angle, harm, col, row, reach, extent, finite)``.

    ``speed``, ``angle``: (S, N) impact speed [m/s] and angle below the horizontal [rad]
    relative to the ground (without harm terms; else (0, 0)); ``harm``: (S, N) A_c·P_F [m²]
    (with harm terms; else (0, 0)); ``col``, ``row``: (S, N) the impact point in absolute pixel
    coordinates; ``reach``: (S,) the largest impact distance of each sample [m]; ``extent``:
    (S, 4) the smallest and largest column and row of the sample's impacts on the raster
    (+inf, −inf, +inf, −inf when none is); ``finite``: (S,) whether every A_c·P_F of the
    sample is a finite number (True without harm terms)."""
    n_samples, n = rows.shape[0], wind_east.shape[0]
    with_harm = harm_terms.shape[0] > 0
    shape = (0, 0) if with_harm else (n_samples, n)
    speed = np.empty(shape)
    angle = np.empty(shape)
    harm = np.empty((n_samples, n) if with_harm else (0, 0))
    constants = point_constants(harm_terms) if with_harm else np.empty(0)
    col = np.empty((n_samples, n))
    row = np.empty((n_samples, n))
    reach = np.zeros(n_samples)
    extent = np.empty((n_samples, 4))
    finite = np.ones(n_samples, dtype=np.bool_)
    for i in prange(n_samples):
        r0, r1, r2, r3 = rows[i, 0], rows[i, 1], rows[i, 2], rows[i, 3]
        w0, w1, w2, w3 = weights[i, 0], weights[i, 1], weights[i, 2], weights[i, 3]
        ce, cn, fw = course_east[i], course_north[i], wind_factor[i]
        j00, j01 = jacobian[i, 0, 0], jacobian[i, 0, 1]
        j10, j11 = jacobian[i, 1, 0], jacobian[i, 1, 1]
        c0, q0 = origin_col[i], origin_row[i]
        far = 0.0
        c_lo, c_hi, r_lo, r_hi = math.inf, -math.inf, math.inf, -math.inf
        all_finite = True
        for j in range(n):
            d = w0 * distance[r0, j]
            la = w0 * lateral[r0, j]
            t = w0 * time[r0, j]
            ux = w0 * vx[r0, j]
            ul = w0 * v_lateral[r0, j]
            uy = w0 * vy[r0, j]
            if w1 != 0.0:
                d += w1 * distance[r1, j]
                la += w1 * lateral[r1, j]
                t += w1 * time[r1, j]
                ux += w1 * vx[r1, j]
                ul += w1 * v_lateral[r1, j]
                uy += w1 * vy[r1, j]
            if w2 != 0.0:
                d += w2 * distance[r2, j]
                la += w2 * lateral[r2, j]
                t += w2 * time[r2, j]
                ux += w2 * vx[r2, j]
                ul += w2 * v_lateral[r2, j]
                uy += w2 * vy[r2, j]
            if w3 != 0.0:
                d += w3 * distance[r3, j]
                la += w3 * lateral[r3, j]
                t += w3 * time[r3, j]
                ux += w3 * vx[r3, j]
                ul += w3 * v_lateral[r3, j]
                uy += w3 * vy[r3, j]
            we = fw * wind_east[j]
            wn = fw * wind_north[j]
            w_along = we * ce + wn * cn
            w_across = we * cn - wn * ce
            gx = ux + w_along
            gl = ul + w_across
            h2 = gx * gx + gl * gl
            horizontal = math.sqrt(h2)
            v = math.sqrt(h2 + uy * uy)
            if with_harm:
                value = harm_point(v, uy, horizontal, harm_terms, constants)
                harm[i, j] = value
                all_finite = all_finite and math.isfinite(value)
            else:
                speed[i, j] = v
                angle[i, j] = math.atan2(uy, horizontal)
            along = d + w_along * t
            across = la + w_across * t
            far = max(far, along * along + across * across)
            east = along * ce + across * cn
            north = along * cn - across * ce
            c = c0 + j00 * east + j01 * north
            r = q0 + j10 * east + j11 * north
            col[i, j] = c
            row[i, j] = r
            if c >= 0.0 and r >= 0.0 and c < raster_width and r < raster_height:
                c_lo = min(c_lo, c)
                c_hi = max(c_hi, c)
                r_lo = min(r_lo, r)
                r_hi = max(r_hi, r)
        reach[i] = math.sqrt(far)
        extent[i, 0], extent[i, 1], extent[i, 2], extent[i, 3] = c_lo, c_hi, r_lo, r_hi
        finite[i] = all_finite
    return speed, angle, harm, col, row, reach, extent, finite


@njit(cache=True, nogil=True)
def mode_lookup(
    density,  # (H, W) float64 window of people/m², NaN = nodata
    col_off,  # window's first column in the raster
    row_off,  # window's first row in the raster
    raster_width,
    raster_height,
    col,  # (S, N) absolute pixel coordinates of the impacts
    row,
    area,  # (S, N) A_c·P_F [m²]
    sample_weight,  # (S,) λ_m Δt_i / 3600
    impact_scale,  # (S,) weight of one valid draw in the impact grid
    grid,  # (H, W) accumulator, or (0, 0) for none
):
    """Return ``(f_mean, outside, nodata, totals)``: F_{i,m} [people], the draws off the raster
    and on nodata per sample, and Σ_i sample_weight_i f_ij per draw."""
    n_samples, n = col.shape
    height, width = density.shape
    with_grid = grid.shape[0] > 0
    f_mean = np.zeros(n_samples)
    outside = np.zeros(n_samples, dtype=np.int64)
    nodata = np.zeros(n_samples, dtype=np.int64)
    totals = np.zeros(n)
    for i in range(n_samples):
        acc = 0.0
        sw = sample_weight[i]
        for j in range(n):
            c = col[i, j]
            r = row[i, j]
            if not (c >= 0.0 and r >= 0.0 and c < raster_width and r < raster_height):
                outside[i] += 1
                continue
            ic = np.int64(np.floor(c)) - col_off
            ir = np.int64(np.floor(r)) - row_off
            if ic < 0 or ir < 0 or ic >= width or ir >= height:  # pragma: no cover - window
                outside[i] += 1
                continue
            rho = density[ir, ic]
            if rho != rho:
                nodata[i] += 1
                continue
            f = rho * area[i, j]
            acc += f
            totals[j] += sw * f
            if with_grid:
                grid[ir, ic] += impact_scale[i]
        f_mean[i] = acc / n
    return f_mean, outside, nodata, totals

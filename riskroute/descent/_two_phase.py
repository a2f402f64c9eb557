"""Compiled integrator of ``m v' = m g − c(t) |v| v`` with a drag that jumps at the deployment time.

``c(t) = c1`` before ``t_d`` (the aircraft), ``c2`` after it (aircraft + canopy). One adaptive
Dormand–Prince 8(5,3) integration per element (:mod:`._dop853`; own step size; relative
tolerance ``rtol`` per step on velocities and positions), whose step is cut to end exactly at
``t_d``, so the jump of the drag is never inside a step. The step that crosses the ground is
shortened by Newton's method (safeguarded by bisection) on its own length ``s``: ``y(s) = H``
with ``dy/ds = vy(s)``, each evaluation a DOP853 step of length ``s`` from the start of the step,
so the impact is as accurate as any step (to ~1e-14 of the step in time).

Once the canopy is open and the descent near-vertical (``vx ≤ SWITCH · vy``), ``|v| = vy (1 +
O(SWITCH²))`` and the rest of the fall is the exact closed form for the drag ``c vy v`` (paper
eqs. 2–3, phase 3 from the start): the kernel stops there and returns the height still to fall.
"""

from __future__ import annotations

import numba
import numpy as np

from riskroute.descent._dop853 import dop853_step
from riskroute.descent._mode_checks import FloatArray

#: The first 16 hex digits of the SHA-256 of each compiled module whose kernels this file's call.
#: numba renews a cached function only when its own file changes, and the cache holds the code
#: of every kernel it calls: editing one of these files must change this line too, which renews
#: the cache (tests/unit/engine/test_numba_cache_dependencies.py fails until it does).
NUMBA_CACHE_DEPENDS = {"riskroute/descent/_dop853.py": "6fdbae9203a06f39"}

#: Relative tolerance per step.
RTOL = 1e-10
#: Near-vertical threshold vx/vy after which the closed form finishes the fall (see above).
SWITCH = 1e-4
#: Steps per element before giving up (NaN results).
_MAX_STEPS = 200_000


@numba.njit(cache=True, parallel=True)
def two_phase_kernel(
    H: FloatArray,
    k1: FloatArray,
    k2: FloatArray,
    g: FloatArray,
    vx0: FloatArray,
    vy0: FloatArray,
    td: FloatArray,
    rtol: float,
    switch: float,
    X: FloatArray,
    T: FloatArray,
    VX: FloatArray,
    VY: FloatArray,
    rest: FloatArray,
    deployed: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Integrate from ``x = y = 0``, ``v = (vx0, vy0)`` until ``y = H`` (y positive downwards).

    Drag per unit mass ``k1 = c1/m`` [1/m] for ``t < td``, ``k2 = c2/m`` after. Writes the
    impact ``X`` [m], ``T`` [s], ``VX``, ``VY`` [m/s], ``rest = 0`` and ``deployed`` (the ground
    came after ``td``); or, once the canopy is open and ``vx ≤ switch · vy``, the state then and
    the height still to fall ``rest > 0`` (to be finished by the closed form for drag
    ``c2 vy v``); NaN (and ``deployed``) where the integration did not finish.
    """
    for i in numba.prange(H.size):
        Hi = H[i]
        gi = g[i]
        x = 0.0
        y = 0.0
        t = 0.0
        vx = vx0[i]
        vy = vy0[i]
        tdi = td[i]
        phase2 = tdi <= 0.0
        k = k2[i] if phase2 else k1[i]
        if Hi <= 0.0 and vy >= 0.0:
            X[i] = 0.0
            T[i] = 0.0
            VX[i] = vx
            VY[i] = vy
            rest[i] = 0.0
            deployed[i] = False  # on the ground at t = 0: before any deployment (t_d < 0 never)
            continue
        sp = np.sqrt(vx * vx + vy * vy)
        ax = -k * sp * vx
        ay = gi - k * sp * vy
        tau = 1.0 / np.sqrt(k * gi)  # [s] Γ/g of the current drag
        h = 0.05 * tau / (1.0 + sp * k * tau)
        done = False
        for _ in range(_MAX_STEPS):
            to_td = False
            if not phase2 and t + h >= tdi:
                h = tdi - t
                to_td = True
            xn, yn, vxn, vyn, axn, ayn, e5v, e3v, e5x, e5y, e3x, e3y = dop853_step(
                x, y, vx, vy, ax, ay, k, gi, h
            )
            gam = np.sqrt(gi / k)  # [m/s] Γ of the current drag
            vel_scale = rtol * (max(sp, abs(vxn), abs(vyn)) + gam)
            # positions: each relative to itself (x may be ≪ y), floor 1 mm
            x_scale = rtol * (abs(x) + abs(xn) + 1e-3)
            y_scale = rtol * (abs(y) + abs(yn) + 1e-3)
            # Hairer's DOP853 error norm |e5|² / sqrt(|e5|² + 0.01 |e3|²), max over components
            e5 = max(e5v / vel_scale, e5x / x_scale, e5y / y_scale)
            e3 = max(e3v / vel_scale, e3x / x_scale, e3y / y_scale)
            den = e5 * e5 + 0.01 * e3 * e3
            err = e5 * e5 / np.sqrt(den) if den > 0.0 else 0.0
            # err^(-1/8) by three square roots (no libm pow)
            factor = (
                min(10.0, max(0.2, 0.9 / np.sqrt(np.sqrt(np.sqrt(err))))) if err > 0.0 else 10.0
            )
            if err > 1.0:
                h *= factor
                continue
            if yn >= Hi and vyn > 0.0:
                if vy < 0.0 and -vy > 1e-300 * ay:
                    # the step holds the top of the arc and the ground: to (before) the top first
                    # (a climb slower than 1e-300 ay has its top within the step's first ulp:
                    # shortening to it would underflow the step to 0, as in descent/ode.py)
                    h = min(0.5 * h, -vy / ay)
                    continue
                # the ground inside this step: Newton on the step length s, y(s) = H
                lo = 0.0
                hi = h
                s = h * min(1.0, max(0.0, (Hi - y) / (yn - y))) if yn > y else h
                for _ in range(60):
                    ys, vys = dop853_step(x, y, vx, vy, ax, ay, k, gi, s)[1:4:2]
                    f = ys - Hi
                    if f > 0.0:
                        hi = s
                    elif f < 0.0:
                        lo = s
                    else:
                        break
                    s_new = s - f / vys if vys > 0.0 else 0.5 * (lo + hi)
                    if not (lo < s_new < hi):
                        s_new = 0.5 * (lo + hi)
                    converged = abs(s_new - s) <= 1e-15 * h or hi - lo <= 1e-15 * h
                    s = s_new
                    if converged:
                        break
                xs, ys, vxs, vys = dop853_step(x, y, vx, vy, ax, ay, k, gi, s)[:4]
                X[i] = xs
                T[i] = t + s
                VX[i] = max(vxs, 0.0)
                VY[i] = vys
                rest[i] = 0.0
                deployed[i] = phase2
                done = True
                break
            x = xn
            y = yn
            # vx keeps its sign (≥ 0); a step several Γ/g long can overshoot 0 by ~rtol Γ
            vx = max(vxn, 0.0)
            vy = vyn
            sp = np.sqrt(vx * vx + vy * vy)
            if to_td:
                t = tdi
                phase2 = True
                k = k2[i]
                ax = -k * sp * vx
                ay = gi - k * sp * vy
                tau = 1.0 / np.sqrt(k * gi)
                h = min(h * factor, 0.05 * tau / (1.0 + sp * k * tau))
            else:
                t += h
                ax = axn
                ay = ayn
                h *= factor
            if phase2 and vy > 0.0 and vx <= switch * vy:
                X[i] = x
                T[i] = t
                VX[i] = vx
                VY[i] = vy
                rest[i] = Hi - y
                deployed[i] = True
                done = True
                break
        if not done:
            X[i] = np.nan
            T[i] = np.nan
            VX[i] = np.nan
            VY[i] = np.nan
            rest[i] = 0.0
            deployed[i] = True  # NaN must reach the caller, not be replaced by a ballistic fall

"""The simulation's compiled loops (numba): the right-hand side of brm_dyn.simulation.dynamics and the two
integrators that call it without leaving compiled code, so a step costs microseconds instead of
scipy's tens (bench/simulation_speed.py).

- ``dopri5``: Dormand–Prince 5(4), the tableau and error control of scipy's RK45 (error norm
  RMS of err / (atol + max(|y|, |y_new|) rtol), step factor 0.9 err^(−1/5) within [0.2, 10],
  no growth right after a rejection), with each output time hit as a step end (no interpolant).
- ``rk4``: classical fixed-step Runge–Kutta.

Both take the right-hand side's arguments as one tuple ``args`` (brm_dyn.simulation.dynamics.derivative
after t, y, with ``control`` and ``held`` last) and stop early, with a status, when
max_i |ω_c,i − ω_i| exceeds ``rate_limit`` (rad/s; inf for none) or after ``max_steps``
accepted steps (the caller then checks its wall clock and calls again).
Importing this module imports numba; brm_dyn.simulation.engagement imports it when it first integrates.
The integrators' helpers are inlined into them (numba IR, ``inline="always"``): a helper of its own
would be one more library that links ``derivative`` and has LLVM optimize it once more, the largest
part of the first run's compile.
"""

import numba
import numpy as np
from numba.extending import register_jitable

from brm_dyn.simulation import dynamics
from brm_dyn.simulation.state import OMEGA, OMEGA_C

for _kernel in dynamics.KERNELS:
    register_jitable(_kernel)
derivative = numba.njit(cache=True)(dynamics.derivative)

DONE, MAX_STEPS, RATE_LIMIT, STEP_UNDERFLOW = 0, 1, 2, 3

# Dormand–Prince 5(4): nodes, stage weights, 5th-order weights, error weights (5th − 4th order)
_C2, _C3, _C4, _C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
_A21 = 1.0 / 5.0
_A31, _A32 = 3.0 / 40.0, 9.0 / 40.0
_A41, _A42, _A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
_A51, _A52, _A53, _A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
_A61, _A62, _A63, _A64, _A65 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0
_B1, _B3, _B4, _B5, _B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
_E1, _E3, _E4, _E5, _E6, _E7 = (-71.0 / 57600.0, 71.0 / 16695.0, -71.0 / 1920.0, 17253.0 / 339200.0,
                                -22.0 / 525.0, 1.0 / 40.0)


@numba.njit(inline="always")
def _f(t, y, a):
    return derivative(t, y, a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12],
                      a[13], a[14], a[15], a[16], a[17])


@numba.njit(inline="always")
def _rate_error(y):
    return max(abs(y[OMEGA_C] - y[OMEGA]), abs(y[OMEGA_C + 1] - y[OMEGA + 1]), abs(y[OMEGA_C + 2] - y[OMEGA + 2]))


@numba.njit(inline="always")
def _rms(v):
    return np.sqrt(np.mean(v * v))


@numba.njit(inline="always")
def _initial_step(t0, y0, f0, rtol, atol, a):
    """scipy's select_initial_step for an order-4 error estimate."""
    scale = atol + np.abs(y0) * rtol
    d0, d1 = _rms(y0 / scale), _rms(f0 / scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    f1 = _f(t0 + h0, y0 + h0 * f0, a)
    d2 = _rms((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.2
    return min(100.0 * h0, h1)


@numba.njit(cache=True)
def dopri5(t0, t1, y0, t_out, out, rtol, atol, h, max_steps, rate_limit, a):
    """Integrate from t0 to t1 (s); rows of ``out`` get y at the times ``t_out`` (sorted, in
    (t0, t1)) in order. h: the first step (≤ 0: chosen). Returns (y, t, next h, rows written,
    right-hand-side calls, status)."""
    y = y0.copy()
    t = t0
    f = _f(t, y, a)
    calls = 1
    if h <= 0.0:
        h = _initial_step(t, y, f, rtol, atol, a)
        calls += 1
    k = 0
    steps = 0
    rejected = False
    while t < t1:
        if steps >= max_steps:
            return y, t, h, k, calls, MAX_STEPS
        target = t_out[k] if k < t_out.size else t1
        landing = h >= target - t
        hs = target - t if landing else h
        k2 = _f(t + _C2 * hs, y + hs * _A21 * f, a)
        k3 = _f(t + _C3 * hs, y + hs * (_A31 * f + _A32 * k2), a)
        k4 = _f(t + _C4 * hs, y + hs * (_A41 * f + _A42 * k2 + _A43 * k3), a)
        k5 = _f(t + _C5 * hs, y + hs * (_A51 * f + _A52 * k2 + _A53 * k3 + _A54 * k4), a)
        k6 = _f(t + hs, y + hs * (_A61 * f + _A62 * k2 + _A63 * k3 + _A64 * k4 + _A65 * k5), a)
        y_new = y + hs * (_B1 * f + _B3 * k3 + _B4 * k4 + _B5 * k5 + _B6 * k6)
        k7 = _f(t + hs, y_new, a)
        calls += 6
        err = hs * (_E1 * f + _E3 * k3 + _E4 * k4 + _E5 * k5 + _E6 * k6 + _E7 * k7)
        en = _rms(err / (atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol))
        if en <= 1.0:
            t = target if landing else t + hs
            y, f = y_new, k7
            steps += 1
            factor = 10.0 if en == 0.0 else min(10.0, 0.9 * en ** -0.2)
            if rejected:
                factor = min(1.0, factor)
            rejected = False
            h = max(h, hs * factor) if landing else hs * factor
            if landing and k < t_out.size:
                for j in range(y.size):  # not out[k] = y: see dynamics._put
                    out[k, j] = y[j]
                k += 1
            if _rate_error(y) > rate_limit:
                return y, t, h, k, calls, RATE_LIMIT
        else:
            h = hs * (max(0.2, 0.9 * en ** -0.2) if np.isfinite(en) else 0.2)
            rejected = True
            if h < 1e-14 * max(1.0, abs(t)):
                return y, t, h, k, calls, STEP_UNDERFLOW
    return y, t, h, k, calls, DONE


@numba.njit(cache=True)
def rk4(t0, n, h, y0, max_steps, rate_limit, a):
    """``n`` classical Runge–Kutta steps of h (s) from t0 (at most ``max_steps`` of them).
    Returns (y, steps taken, right-hand-side calls, status)."""
    y = y0.copy()
    t = t0
    for i in range(min(n, max_steps)):
        k1 = _f(t, y, a)
        k2 = _f(t + 0.5 * h, y + 0.5 * h * k1, a)
        k3 = _f(t + 0.5 * h, y + 0.5 * h * k2, a)
        k4 = _f(t + h, y + h * k3, a)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        t = t0 + (i + 1) * h
        if _rate_error(y) > rate_limit:
            return y, i + 1, 4 * (i + 1), RATE_LIMIT
    steps = min(n, max_steps)
    return y, steps, 4 * steps, DONE if steps == n else MAX_STEPS

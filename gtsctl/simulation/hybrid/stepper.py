"""The integrator of the hybrid engine: scipy's RK45, one step at a time, in a frozen mode.

Plain Python in the kernel style (numpy + math, loops over scalars), compiled together with
:mod:`gtsctl.simulation.hybrid.engine`: the initial step selection, the step with its error
control and the quartic dense output of ``scipy.integrate.RK45`` (same coefficients, same
error norm, same safety factors), with the time passed to the field and either
direction of integration (the event refinement may step back).  It is the one step loop
of every compiled run: the event-exact declarations and the state-decided closed loop
(``engine='ivp'``, a one-mode declaration without guards:
:mod:`gtsctl.simulation.hybrid.state_decided`) alike.  The field is the
declaration's ``decl_field`` (rebound by the compiler), behind the state and finiteness
checks of :func:`rk_field`.  The state has any length n >= 4: the plant's 4 components (the
declaration's ``decl_field``), then the controller's (``decl_cfield``).
"""

from __future__ import annotations

import math

import numpy as np

from gtsctl.simulation.status import (ST_ABORTED, ST_BAD_INITIAL, ST_BUDGET, ST_CHATTER,  # noqa: F401  (the engine's)
                                     ST_DIVERGED, ST_OK, ST_STEP_TOO_SMALL)

from gtsctl.models.registry import DEFAULT_ATOL, DEFAULT_RTOL  # noqa: E402,F401  (the one default, issue 23)
DEFAULT_MAX_STEPS = 1_000_000
"""Step attempts before a run gives up (the engine's budget is 6 max_steps + 2 field evaluations)."""

# scipy's RK45: Dormand-Prince 5(4), quartic dense output (scipy.integrate._ivp.rk.RK45)
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
])
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])
_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0
_ERR_EXP = -1.0 / 5.0  # -1/(error estimator order + 1)



def decl_field(t, x, mode, d):  # pragma: no cover - replaced
    """dx1..dx4 of the frozen mode (the declaration's field; rebound by the compiler)."""
    raise NotImplementedError


def decl_cfield(t, x, mode, d, out):  # pragma: no cover - replaced
    """out[:] = derivatives of the states after the plant's 4 (rebound by the compiler)."""
    raise NotImplementedError


def state_tuple(y):
    """The state as the declaration takes it: (x1, x2, x3, x4, the rest as an array)."""
    return (y[0], y[1], y[2], y[3], y[4:])


def rk_field(t, y, mode, d, out, state_limit):
    """out[:] = the field at y; False if y leaves |y| <= state_limit or anything is not finite."""
    n = y.shape[0]
    for i in range(n):
        if not (abs(y[i]) <= state_limit):  # False for NaN too
            return False
    x = state_tuple(y)
    d0, d1, d2, d3 = decl_field(t, x, mode, d)
    out[0] = d0
    out[1] = d1
    out[2] = d2
    out[3] = d3
    if n > 4:
        decl_cfield(t, x, mode, d, out[4:])
    for i in range(n):
        if not math.isfinite(out[i]):
            return False
    return True


def _rms(v, scale):
    """Root mean square of v / scale (scipy's error norm)."""
    s = 0.0
    for i in range(v.shape[0]):
        s += (v[i] / scale[i]) ** 2
    return math.sqrt(s / v.shape[0])


def rk_initial_step(t0, y0, f0, t_bound, direction, mode, d, rtol, atol, max_step, state_limit, yt, f1, scale):
    """scipy.integrate._ivp.common.select_initial_step (order 4): (h_abs, ok)."""
    interval = abs(t_bound - t0)
    if interval == 0.0:
        return 0.0, True
    n = y0.shape[0]
    for i in range(n):
        scale[i] = atol + abs(y0[i]) * rtol
    d0 = _rms(y0, scale)
    d1 = _rms(f0, scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        yt[i] = y0[i] + h0 * direction * f0[i]
    ok = rk_field(t0 + h0 * direction, yt, mode, d, f1, state_limit)
    if not ok:
        return 0.0, False
    s = 0.0
    for i in range(n):
        s += ((f1[i] - f0[i]) / scale[i]) ** 2
    d2 = math.sqrt(s / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    return min(100.0 * h0, h1, interval, max_step), True


def rk_step(t, y, f, h_abs, direction, t_bound, mode, d, rtol, atol, max_step, state_limit, K, y_new, yt, f1,
          scale, err):
    """One accepted step of scipy's RK45._step_impl from (t, y), f = field(t, y).

    Returns (status, t_new, h, h_abs_next, nfev); y_new and K (stages, K[6] = f(t_new))
    hold the step.  status: ST_OK, ST_STEP_TOO_SMALL or ST_DIVERGED.

    A trial step whose stage leaves the state limit, or whose field or error is not finite,
    is rejected like a step with too large an error (h shrinks by _MIN_FACTOR), as solve_ivp
    does with an infinite field (the scipy back end): a long trial step may carry a stage
    past a guard into the frozen mode's continued field, or into the FL law's near-singular
    torque in the gap, which a shorter step never reaches.  The run is ST_DIVERGED only when
    no step can be taken from t (the step size fell below the minimum) and a trial stage from
    t left the limit (returned time: t, the last time reached).  Until stop 28 the first such
    stage ended the run, at that stage's time, where the scipy back end went on
    (tests/test_properties.py).
    """
    n = y.shape[0]
    min_step = 10.0 * abs(np.nextafter(t, direction * np.inf) - t)
    if h_abs > max_step:
        h_abs = max_step
    elif h_abs < min_step:
        h_abs = min_step
    nfev = 0
    rejected = False
    beyond = False  # a trial stage from t left the limit (or a field or error was not finite)
    while True:
        if h_abs < min_step:
            if beyond:
                return ST_DIVERGED, t, 0.0, h_abs, nfev
            return ST_STEP_TOO_SMALL, t, 0.0, h_abs, nfev
        h = h_abs * direction
        t_new = t + h
        if direction * (t_new - t_bound) > 0.0:
            t_new = t_bound
        h = t_new - t
        h_abs = abs(h)
        for i in range(n):
            K[0, i] = f[i]
        ok = True
        for s in range(1, 6):
            for i in range(n):
                acc = 0.0
                for j in range(s):
                    acc += K[j, i] * _A[s, j]
                yt[i] = y[i] + acc * h
            ok = rk_field(t + _C[s] * h, yt, mode, d, f1, state_limit)
            nfev += 1
            if not ok:
                break
            for i in range(n):
                K[s, i] = f1[i]
        if ok:
            for i in range(n):
                acc = 0.0
                for j in range(6):
                    acc += K[j, i] * _B[j]
                y_new[i] = y[i] + h * acc
            ok = rk_field(t + h, y_new, mode, d, f1, state_limit)
            nfev += 1
        error_norm = math.inf
        if ok:
            for i in range(n):
                K[6, i] = f1[i]
            for i in range(n):
                scale[i] = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                acc = 0.0
                for j in range(7):
                    acc += K[j, i] * _E[j]
                err[i] = acc * h
            error_norm = _rms(err, scale)
        if not math.isfinite(error_norm):  # a stage beyond the limit, a field or an error not finite
            beyond = True
            h_abs *= _MIN_FACTOR
            rejected = True
            continue
        if error_norm < 1.0:
            if error_norm == 0.0:
                factor = _MAX_FACTOR
            else:
                factor = min(_MAX_FACTOR, _SAFETY * error_norm**_ERR_EXP)
            if rejected:
                factor = min(1.0, factor)
            return ST_OK, t_new, h, h_abs * factor, nfev
        h_abs *= max(_MIN_FACTOR, _SAFETY * error_norm**_ERR_EXP)
        rejected = True


def rk_dense_coefficients(K, Q):
    """Q = K^T P: the quartic dense output y_old + h Q @ [s, s^2, s^3, s^4]."""
    for i in range(Q.shape[0]):
        for m in range(4):
            acc = 0.0
            for j in range(7):
                acc += K[j, i] * _P[j, m]
            Q[i, m] = acc


def rk_dense(t, t_old, h, y_old, Q, out):
    s = (t - t_old) / h
    for i in range(out.shape[0]):
        out[i] = y_old[i] + h * (s * (Q[i, 0] + s * (Q[i, 1] + s * (Q[i, 2] + s * Q[i, 3]))))


def rk_integrate_to(t0, y0, t1, mode, d, rtol, atol, state_limit, out, w):
    """out[:] = the flow of ``mode`` from (t0, y0) to t1 (either direction), RK45 without events.

    ``w`` is scratch space (arrays). Returns (status, nfev).
    """
    K, y, y_new, yt, f, f1, scale, err = w
    n = y.shape[0]
    for i in range(n):
        y[i] = y0[i]
        out[i] = y0[i]
    if t1 == t0:
        return ST_OK, 0
    direction = 1.0 if t1 > t0 else -1.0
    if not rk_field(t0, y, mode, d, f, state_limit):
        return ST_DIVERGED, 1
    nfev = 1
    h_abs, ok = rk_initial_step(t0, y, f, t1, direction, mode, d, rtol, atol, np.inf, state_limit, yt, f1, scale)
    nfev += 1
    if not ok:
        return ST_DIVERGED, nfev
    t = t0
    while direction * (t - t1) < 0.0:
        st, t_new, h, h_abs, nf = rk_step(t, y, f, h_abs, direction, t1, mode, d, rtol, atol, np.inf, state_limit,
                                        K, y_new, yt, f1, scale, err)
        nfev += nf
        if st != ST_OK:
            return st, nfev
        t = t_new
        for i in range(n):
            y[i] = y_new[i]
            f[i] = K[6, i]
    for i in range(n):
        out[i] = y[i]
    return ST_OK, nfev

"""The compiled integrator of the closed loop: scipy's RK45, written as a kernel.

:func:`_rk45` is the Dormand-Prince 5(4) pair with the step-size control, initial step
selection and quartic dense output of ``scipy.integrate.RK45`` (same coefficients, same
error norm, same safety factors), written once as a plain loop over the closed-loop
kernels of :mod:`gtsctl.models.loop` and compiled by :mod:`gtsctl.simulation.compile`.
So the fast path and ``control.input_output_response`` (which runs scipy's RK45) take
essentially the same steps; see ``docs/fastpath.md`` for the measured alternatives.

Like the model kernels, this module uses numpy and math only.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gtsctl.models.loop import closed_loop_outputs, closed_loop_rhs
from gtsctl.params import FIELDS, ParamVector
from gtsctl.simulation.status import ST_BUDGET, ST_DIVERGED, ST_OK, ST_STEP_TOO_SMALL

__all__ = ["LoopConfig", "DEFAULT_RTOL", "DEFAULT_ATOL", "DEFAULT_MAX_STEPS"]

from gtsctl.models.registry import DEFAULT_ATOL, DEFAULT_RTOL  # noqa: E402  (the one default, issue 23)
DEFAULT_MAX_STEPS = 1_000_000
"""Step attempts (accepted + rejected) before the integrator gives up."""

# integrator status codes (returned by the compiled integrator): the engine's set
_OK, _TOO_MANY_STEPS, _STEP_TOO_SMALL, _NON_FINITE = ST_OK, ST_BUDGET, ST_STEP_TOO_SMALL, ST_DIVERGED




class LoopConfig(NamedTuple):
    """Everything the closed-loop right-hand side needs besides x and the parameters.

    A NamedTuple of scalars, understood by both Python and numba (the ``c`` argument of the
    kernels of :mod:`gtsctl.models.loop`).  Build it with
    :meth:`gtsctl.simulation.fastpath.FastClosedLoop.config` rather than by position.

    Parameters
    ----------
    r : float
        Constant reference for theta_l [rad].
    k1, k2, k3, k4 : float
        Outer-loop gains k of eq. 29, v = M r - k z [1/s^4, 1/s^3, 1/s^2, 1/s on z1..z4].
    M : float
        Reference gain of eq. 29 [1/s^4].
    tau_max : float
        Torque limit [N m] (``inf``: none).
    plant : int
        A :data:`gtsctl.models.registry.PLANT_CODES` value.
    friction : int
        A :data:`gtsctl.models.registry.FRICTION_CODES` value (physical plant).
    v_stick : float
        Karnopp band of the Stribeck friction [rad/s] (physical plant).

    See Also
    --------
    gtsctl.simulation.fastpath.FastClosedLoop : builds it (``.config(r)``).
    gtsctl.models.loop.closed_loop_rhs : reads it.

    Examples
    --------
    >>> from gtsctl.simulation.fastpath import FastClosedLoop
    >>> c = FastClosedLoop("physical", friction="stribeck").config(2.0)
    >>> (c.k1, c.k2, c.k3, c.k4, c.M)    # poles -3: (s + 3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81 (eq. 31)
    (81.0, 108.0, 54.0, 12.0, 81.0)
    >>> c.plant, c.friction              # PLANT_CODES['physical'], FRICTION_CODES['stribeck']
    (2, 1)
    """

    r: float
    k1: float
    k2: float
    k3: float
    k4: float
    M: float
    tau_max: float
    plant: int
    friction: int
    v_stick: float


# --------------------------------------------------------------------------------------
# the integrator: scipy's RK45 (Dormand-Prince 5(4), quartic dense output), compiled
# --------------------------------------------------------------------------------------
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


def _eval_rhs(y, p, pd, c, out):
    """out[:] = closed_loop_rhs(y); returns False if any component is not finite."""
    # a tuple of scalars, not the array: no reference counting inside the inlined kernels,
    # so the compiler can share the common subexpressions of plant and controller
    d0, d1, d2, d3 = closed_loop_rhs((y[0], y[1], y[2], y[3]), p, pd, c)
    out[0] = d0
    out[1] = d1
    out[2] = d2
    out[3] = d3
    return math.isfinite(d0) and math.isfinite(d1) and math.isfinite(d2) and math.isfinite(d3)


def _rms(v, scale):
    s = 0.0
    for i in range(v.shape[0]):
        s += (v[i] / scale[i]) ** 2
    return math.sqrt(s / v.shape[0])


def _rk45(x0, t_eval, p, pd, c, rtol, atol, max_steps):
    """Integrate the closed loop from x0 at t_eval[0]; states at t_eval (columns of Y).

    Returns (Y, status, nfev, n_accepted, n_rejected, t_stop).  Mirrors
    scipy.integrate.RK45 (select_initial_step, _step_impl, RkDenseOutput) and
    solve_ivp's t_eval handling (points in (t_old, t] of each step, side='right').
    """
    n = 4
    nt = t_eval.shape[0]
    Y = np.full((n, nt), np.nan)
    K = np.empty((7, n))
    Q = np.empty((n, 4))
    y = x0.copy()
    y_new = np.empty(n)
    yt = np.empty(n)
    scale = np.empty(n)
    err = np.empty(n)
    f = np.empty(n)
    f1 = np.empty(n)
    t = t_eval[0]
    t_bound = t_eval[nt - 1]
    nfev = 0
    n_acc = 0
    n_rej = 0
    for i in range(n):
        if not math.isfinite(y[i]):
            return Y, _NON_FINITE, nfev, n_acc, n_rej, t
    ok = _eval_rhs(y, p, pd, c, f)
    nfev += 1
    if not ok:
        return Y, _NON_FINITE, nfev, n_acc, n_rej, t

    # initial step: scipy.integrate._ivp.common.select_initial_step (order 4)
    interval = abs(t_bound - t)
    for i in range(n):
        scale[i] = atol + abs(y[i]) * rtol
    d0 = _rms(y, scale)
    d1 = _rms(f, scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        yt[i] = y[i] + h0 * f[i]
    ok = _eval_rhs(yt, p, pd, c, f1)
    nfev += 1
    if not ok:
        return Y, _NON_FINITE, nfev, n_acc, n_rej, t
    for i in range(n):
        err[i] = f1[i] - f[i]
    d2 = _rms(err, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    h_abs = min(100.0 * h0, h1, interval)

    ie = 0  # next t_eval index to fill
    steps = 0
    while t < t_bound:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        h = 0.0
        while not accepted:
            if h_abs < min_step:
                return Y, _STEP_TOO_SMALL, nfev, n_acc, n_rej, t
            if steps >= max_steps:
                return Y, _TOO_MANY_STEPS, nfev, n_acc, n_rej, t
            steps += 1
            t_new = t + h_abs
            if t_new - t_bound > 0.0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            # Runge-Kutta stages (scipy rk_step)
            for i in range(n):
                K[0, i] = f[i]
            finite = True
            for s in range(1, 6):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += K[j, i] * _A[s, j]
                    yt[i] = y[i] + acc * h
                finite = _eval_rhs(yt, p, pd, c, f1) and finite
                nfev += 1
                for i in range(n):
                    K[s, i] = f1[i]
            for i in range(n):
                acc = 0.0
                for j in range(6):
                    acc += K[j, i] * _B[j]
                y_new[i] = y[i] + h * acc
            finite = _eval_rhs(y_new, p, pd, c, f1) and finite
            nfev += 1
            for i in range(n):
                K[6, i] = f1[i]
            if not finite:
                return Y, _NON_FINITE, nfev, n_acc, n_rej, t
            for i in range(n):
                scale[i] = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                acc = 0.0
                for j in range(7):
                    acc += K[j, i] * _E[j]
                err[i] = acc * h
            error_norm = _rms(err, scale)
            if not math.isfinite(error_norm):
                return Y, _NON_FINITE, nfev, n_acc, n_rej, t
            if error_norm < 1.0:
                if error_norm == 0.0:
                    factor = _MAX_FACTOR
                else:
                    factor = min(_MAX_FACTOR, _SAFETY * error_norm**_ERR_EXP)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(_MIN_FACTOR, _SAFETY * error_norm**_ERR_EXP)
                rejected = True
                n_rej += 1
        n_acc += 1
        # dense output on (t, t_new]: y_old + h Q @ [x, x^2, x^3, x^4], Q = K^T P,
        # with Q formed once per step and the quartic evaluated by Horner's rule
        if ie < nt and t_eval[ie] <= t_new:
            for i in range(n):
                for m in range(4):
                    acc = 0.0
                    for j in range(7):
                        acc += K[j, i] * _P[j, m]
                    Q[i, m] = acc
        while ie < nt and t_eval[ie] <= t_new:
            xx = (t_eval[ie] - t) / h
            for i in range(n):
                Y[i, ie] = y[i] + h * (xx * (Q[i, 0] + xx * (Q[i, 1] + xx * (Q[i, 2] + xx * Q[i, 3]))))
            ie += 1
        t = t_new
        for i in range(n):
            y[i] = y_new[i]
            f[i] = f1[i]
    return Y, _OK, nfev, n_acc, n_rej, t


def _outputs(Y, p, pd, c):
    """closed_loop_outputs at every column of Y (4, n), as an array (9, n)."""
    nt = Y.shape[1]
    out = np.empty((9, nt))
    for k in range(nt):
        o = closed_loop_outputs((Y[0, k], Y[1, k], Y[2, k], Y[3, k]), p, pd, c)
        for j in range(9):
            out[j, k] = o[j]
    return out


def _pvec(row):
    """The ParamVector of a parameter row (FIELDS order) -- numba cannot star-unpack arrays."""
    return ParamVector(row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8],
                       row[9], row[10], row[11], row[12], row[13], row[14], row[15], row[16], row[17])


def _simulate_one(x0, t_eval, p, pd, c, rtol, atol, max_steps):
    """(Y (4, n), OUT (9, n), stats, t_stop); stats = [status, nfev, n_accepted, n_rejected]."""
    Y, status, nfev, n_acc, n_rej, t_stop = _rk45(x0, t_eval, p, pd, c, rtol, atol, max_steps)
    OUT = _outputs(Y, p, pd, c)
    if status == _OK:
        for k in range(Y.shape[1]):  # a torque can only be non-finite if the FL law broke down
            if not math.isfinite(OUT[0, k]):
                status = _NON_FINITE
                t_stop = t_eval[k]
                break
    stats = np.array([status, nfev, n_acc, n_rej], dtype=np.int64)
    return Y, OUT, stats, t_stop


def _simulate_many(X0, t_eval, PM, PD, R, c, rtol, atol, max_steps):
    """Serial loop over runs k: initial state X0[k], plant parameters PM[k], design
    parameters PD[k] (rows in FIELDS order), reference R[k]."""
    N = X0.shape[0]
    nt = t_eval.shape[0]
    Ys = np.empty((N, 4, nt))
    OUTs = np.empty((N, 9, nt))
    stats = np.empty((N, 4), dtype=np.int64)
    t_stop = np.empty(N)
    for k in range(N):
        p = _pvec(PM[k])
        pd = _pvec(PD[k])
        ck = LoopConfig(R[k], c.k1, c.k2, c.k3, c.k4, c.M, c.tau_max, c.plant, c.friction, c.v_stick)
        Y, OUT, st, ts = _simulate_one(X0[k], t_eval, p, pd, ck, rtol, atol, max_steps)
        Ys[k] = Y
        OUTs[k] = OUT
        stats[k] = st
        t_stop[k] = ts
    return Ys, OUTs, stats, t_stop


assert len(FIELDS) == 18, "update _pvec when ParamVector changes"


"""The generic event engine: RK45 with dense output, root finding on it, transitions, restarts.

Plain Python in the kernel style (numpy + math, loops over scalars), compiled by
:mod:`gtsctl.simulation.hybrid.compiled` with the ``decl_*`` names below rebound to a
model's declaration (see :mod:`gtsctl.models.hybrid_gts` for the contract).  The engine
knows nothing about the model: it integrates ``decl_field`` in a frozen mode, watches
the guards ``decl_guard`` that ``decl_direction`` makes active, locates the earliest
crossing on the step's quartic dense output (Brent's method, as scipy's ``solve_ivp``),
refines it along the flow (one Newton step, as the scipy back end), applies
``decl_transition`` and restarts.  The state has 4 components.

Integrator: the Dormand-Prince 5(4) pair with the step control, initial step and dense
output of ``scipy.integrate.RK45`` (the coefficients of :mod:`gtsctl.simulation.fastpath`).

Budget and chattering: at most ``max_nfev`` right-hand-side evaluations, and at most
``event_burst`` events in any window of ``event_burst / max_event_rate`` seconds, the same
rule as the scipy back end.  A failure is a status code (``ST_*``) with the time and mode
where it happened; the caller turns it into one message.
"""

from __future__ import annotations

import math

import numpy as np

from gtsctl.simulation.fastpath import _A, _B, _C, _E, _ERR_EXP, _MAX_FACTOR, _MIN_FACTOR, _P, _SAFETY

__all__ = ["ST_OK", "ST_CHATTER", "ST_BUDGET", "ST_DIVERGED", "ST_STEP_TOO_SMALL", "ST_BAD_INITIAL",
           "engine_run", "engine_many"]

ST_OK = 0
ST_CHATTER = 1
ST_BUDGET = 2
ST_DIVERGED = 3
ST_STEP_TOO_SMALL = 4
ST_BAD_INITIAL = 5

EPS4 = 4.0 * np.finfo(float).eps
"""xtol and rtol of the root finder on the dense output (scipy's solve_event_equation)."""


# --------------------------------------------------------------------------------------
# the declaration slots (rebound by the compiler; these stubs only document the contract)
# --------------------------------------------------------------------------------------
DECL_N_GUARDS = 1
DECL_N_OUTPUTS = 1


def decl_initial(x, d):  # pragma: no cover - replaced
    """(status, mode, x1..x4) at the start."""
    raise NotImplementedError


def decl_field(t, x, mode, d):  # pragma: no cover - replaced
    """dx of the frozen mode."""
    raise NotImplementedError


def decl_direction(i, mode, d):  # pragma: no cover - replaced
    """Crossing direction of guard i in mode (0: inactive)."""
    raise NotImplementedError


def decl_guard(i, t, x, mode, d):  # pragma: no cover - replaced
    """Value of guard i."""
    raise NotImplementedError


def decl_transition(i, t, x, mode, d):  # pragma: no cover - replaced
    """(new mode, x1..x4) after guard i fired."""
    raise NotImplementedError


def decl_code(mode, d):  # pragma: no cover - replaced
    """Public code of a mode."""
    raise NotImplementedError


def decl_outputs(t, x, mode, d):  # pragma: no cover - replaced
    """Output row at (t, x) in mode."""
    raise NotImplementedError


# --------------------------------------------------------------------------------------
# pieces
# --------------------------------------------------------------------------------------
def _field(t, y, mode, d, out, state_limit):
    """out[:] = decl_field(t, y); False if y leaves |y| <= state_limit or anything is not finite."""
    for i in range(4):
        if not (abs(y[i]) <= state_limit):  # False for NaN too
            return False
    d0, d1, d2, d3 = decl_field(t, (y[0], y[1], y[2], y[3]), mode, d)
    out[0] = d0
    out[1] = d1
    out[2] = d2
    out[3] = d3
    return math.isfinite(d0) and math.isfinite(d1) and math.isfinite(d2) and math.isfinite(d3)


def _guard(i, t, y, mode, d, direction):
    """Guard value; an exact zero counts as "not crossed yet" (a body resting on a corner)."""
    v = decl_guard(i, t, (y[0], y[1], y[2], y[3]), mode, d)
    if v == 0.0:
        return -direction * 1e-300
    return v


def _rms(v, scale):
    s = 0.0
    for i in range(v.shape[0]):
        s += (v[i] / scale[i]) ** 2
    return math.sqrt(s / v.shape[0])


def _initial_step(t0, y0, f0, t_bound, direction, mode, d, rtol, atol, max_step, state_limit, yt, f1, scale):
    """scipy.integrate._ivp.common.select_initial_step (order 4): (h_abs, ok)."""
    interval = abs(t_bound - t0)
    if interval == 0.0:
        return 0.0, True
    for i in range(4):
        scale[i] = atol + abs(y0[i]) * rtol
    d0 = _rms(y0, scale)
    d1 = _rms(f0, scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(4):
        yt[i] = y0[i] + h0 * direction * f0[i]
    ok = _field(t0 + h0 * direction, yt, mode, d, f1, state_limit)
    if not ok:
        return 0.0, False
    s = 0.0
    for i in range(4):
        s += ((f1[i] - f0[i]) / scale[i]) ** 2
    d2 = math.sqrt(s / 4.0) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    return min(100.0 * h0, h1, interval, max_step), True


def _step(t, y, f, h_abs, direction, t_bound, mode, d, rtol, atol, max_step, state_limit, K, y_new, yt, f1,
          scale, err):
    """One accepted step of scipy's RK45._step_impl from (t, y), f = field(t, y).

    Returns (status, t_new, h, h_abs_next, nfev); y_new and K (stages, K[6] = f(t_new))
    hold the step.  status: ST_OK, ST_STEP_TOO_SMALL or ST_DIVERGED.
    """
    min_step = 10.0 * abs(np.nextafter(t, direction * np.inf) - t)
    if h_abs > max_step:
        h_abs = max_step
    elif h_abs < min_step:
        h_abs = min_step
    nfev = 0
    rejected = False
    while True:
        if h_abs < min_step:
            return ST_STEP_TOO_SMALL, t, 0.0, h_abs, nfev
        h = h_abs * direction
        t_new = t + h
        if direction * (t_new - t_bound) > 0.0:
            t_new = t_bound
        h = t_new - t
        h_abs = abs(h)
        for i in range(4):
            K[0, i] = f[i]
        for s in range(1, 6):
            for i in range(4):
                acc = 0.0
                for j in range(s):
                    acc += K[j, i] * _A[s, j]
                yt[i] = y[i] + acc * h
            ok = _field(t + _C[s] * h, yt, mode, d, f1, state_limit)
            nfev += 1
            if not ok:
                return ST_DIVERGED, t + _C[s] * h, h, h_abs, nfev
            for i in range(4):
                K[s, i] = f1[i]
        for i in range(4):
            acc = 0.0
            for j in range(6):
                acc += K[j, i] * _B[j]
            y_new[i] = y[i] + h * acc
        ok = _field(t + h, y_new, mode, d, f1, state_limit)
        nfev += 1
        if not ok:
            return ST_DIVERGED, t + h, h, h_abs, nfev
        for i in range(4):
            K[6, i] = f1[i]
        for i in range(4):
            scale[i] = atol + max(abs(y[i]), abs(y_new[i])) * rtol
            acc = 0.0
            for j in range(7):
                acc += K[j, i] * _E[j]
            err[i] = acc * h
        error_norm = _rms(err, scale)
        if not math.isfinite(error_norm):
            return ST_DIVERGED, t_new, h, h_abs, nfev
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


def _dense_coefficients(K, Q):
    """Q = K^T P: the quartic dense output y_old + h Q @ [s, s^2, s^3, s^4]."""
    for i in range(4):
        for m in range(4):
            acc = 0.0
            for j in range(7):
                acc += K[j, i] * _P[j, m]
            Q[i, m] = acc


def _dense(t, t_old, h, y_old, Q, out):
    s = (t - t_old) / h
    for i in range(4):
        out[i] = y_old[i] + h * (s * (Q[i, 0] + s * (Q[i, 1] + s * (Q[i, 2] + s * Q[i, 3]))))


def _gd(i, t, t_old, h, y_old, Q, mode, d, direction, yt):
    """Guard i along the step's dense output."""
    _dense(t, t_old, h, y_old, Q, yt)
    return _guard(i, t, yt, mode, d, direction)


def _brentq(i, xa, xb, t_old, h, y_old, Q, mode, d, direction, yt):
    """Root of guard i on the dense output in [xa, xb]: scipy's brentq (xtol = rtol = 4 eps)."""
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    fpre = _gd(i, xpre, t_old, h, y_old, Q, mode, d, direction, yt)
    fcur = _gd(i, xcur, t_old, h, y_old, Q, mode, d, direction, yt)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if (fpre < 0.0) == (fcur < 0.0):
        return xcur  # no sign change on the interpolant (the step ends check said one): take the step end
    for _ in range(100):
        if fpre != 0.0 and fcur != 0.0 and ((fpre < 0.0) != (fcur < 0.0)):
            xblk = xpre
            fblk = fpre
            spre = xcur - xpre
            scur = spre
        if abs(fblk) < abs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (EPS4 + EPS4 * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0.0 else -delta
        fcur = _gd(i, xcur, t_old, h, y_old, Q, mode, d, direction, yt)
    return xcur


def _integrate_to(t0, y0, t1, mode, d, rtol, atol, state_limit, out, w):
    """out[:] = the flow of ``mode`` from (t0, y0) to t1 (either direction), RK45 without events.

    ``w`` is scratch space (arrays). Returns (status, nfev).
    """
    K, y, y_new, yt, f, f1, scale, err = w
    for i in range(4):
        y[i] = y0[i]
        out[i] = y0[i]
    if t1 == t0:
        return ST_OK, 0
    direction = 1.0 if t1 > t0 else -1.0
    if not _field(t0, y, mode, d, f, state_limit):
        return ST_DIVERGED, 1
    nfev = 1
    h_abs, ok = _initial_step(t0, y, f, t1, direction, mode, d, rtol, atol, np.inf, state_limit, yt, f1, scale)
    nfev += 1
    if not ok:
        return ST_DIVERGED, nfev
    t = t0
    while direction * (t - t1) < 0.0:
        st, t_new, h, h_abs, nf = _step(t, y, f, h_abs, direction, t1, mode, d, rtol, atol, np.inf, state_limit,
                                        K, y_new, yt, f1, scale, err)
        nfev += nf
        if st != ST_OK:
            return st, nfev
        t = t_new
        for i in range(4):
            y[i] = y_new[i]
            f[i] = K[6, i]
    for i in range(4):
        out[i] = y[i]
    return ST_OK, nfev


def _sample(t, y, mode, d, Y, OUT, k):
    """Column k of the output arrays: state y at t in mode; returns the mode's public code."""
    code = decl_code(mode, d)
    for i in range(4):
        Y[i, k] = y[i]
    o = decl_outputs(t, (y[0], y[1], y[2], y[3]), mode, d)
    for j in range(DECL_N_OUTPUTS):
        OUT[j, k] = o[j]
    return code


def _grow(a, n):
    """a copy of a with room for at least n entries (doubling)."""
    b = np.empty(max(2 * a.shape[0], n), dtype=a.dtype)
    b[: a.shape[0]] = a
    return b


def _refine(i, t_k, y_k, t_e, xe, mode, d, rtol, atol, state_limit, w, x1, xp, fr):
    """One Newton step on guard i along the flow (not the interpolant), as the scipy back end.

    The state at t_e is recomputed by integrating from the step start t_k to exactly t_e,
    then t_e is corrected by -g / (dg/dt) (central difference along the field) and the
    flow is continued to the corrected time.  Returns (t_e, nfev); ``xe`` is updated.
    """
    st, nfev = _integrate_to(t_k, y_k, t_e, mode, d, rtol, atol, state_limit, x1, w)
    if st != ST_OK:
        return t_e, nfev
    g1 = decl_guard(i, t_e, (x1[0], x1[1], x1[2], x1[3]), mode, d)
    ok = _field(t_e, x1, mode, d, fr, state_limit)
    nfev += 1
    for k in range(4):
        xe[k] = x1[k]
    if not ok:
        return t_e, nfev
    h = 1e-7 * (t_e - t_k)
    gp = decl_guard(i, t_e + h, (x1[0] + h * fr[0], x1[1] + h * fr[1], x1[2] + h * fr[2], x1[3] + h * fr[3]),
                    mode, d)
    gm = decl_guard(i, t_e - h, (x1[0] - h * fr[0], x1[1] - h * fr[1], x1[2] - h * fr[2], x1[3] - h * fr[3]),
                    mode, d)
    gd = (gp - gm) / (2.0 * h)
    if not (gd != 0.0 and math.isfinite(gd)):
        return t_e, nfev
    dt = -g1 / gd
    if not abs(dt) < 0.5 * (t_e - t_k):
        return t_e, nfev
    if dt == 0.0:
        return t_e, nfev
    st, nf2 = _integrate_to(t_e, x1, t_e + dt, mode, d, rtol, atol, state_limit, xe, w)
    if st != ST_OK:
        for k in range(4):
            xe[k] = x1[k]
        return t_e, nfev + nf2
    return t_e + dt, nfev + nf2


def engine_run(x0, t_eval, t0, t_final, d, rtol, atol, max_step, max_nfev, max_event_rate, event_burst,
               state_limit, refine):
    """Simulate the declared model from x0 at t0 to t_final; samples at t_eval (sorted, in [t0, t_final]).

    Returns (Y (4, n), OUT (n_outputs, n), CODES (n,), EV_T (m,), EV_META (m, 3), INFO (8,)):
    states, outputs and public mode codes on the grid; the event timeline (time; old code,
    new code, guard index) of the events that change the mode or reset the state; INFO =
    [status, nfev, segments, t_stop, mode at t_stop, filled grid points, firings, t of failure,
    first firing in the chatter window, firings in it].
    """
    nt = t_eval.shape[0]
    ng = DECL_N_GUARDS
    Y = np.full((4, nt), np.nan)
    OUT = np.full((DECL_N_OUTPUTS, nt), np.nan)
    CODES = np.zeros(nt, dtype=np.int64)
    ev_t = np.empty(16)
    ev_meta = np.empty((16, 3), dtype=np.int64)
    fire = np.empty(16)
    INFO = np.zeros(10)
    K = np.empty((7, 4))
    Q = np.empty((4, 4))
    y = np.empty(4)
    y_new = np.empty(4)
    yt = np.empty(4)
    f = np.empty(4)
    f1 = np.empty(4)
    scale = np.empty(4)
    err = np.empty(4)
    xe = np.empty(4)
    yk = np.empty(4)
    x1 = np.empty(4)
    xp = np.empty(4)
    fr = np.empty(4)
    w = (np.empty((7, 4)), np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4))
    g_old = np.zeros(ng)
    dirs = np.zeros(ng, dtype=np.int64)

    st0, mode, a0, a1, a2, a3 = decl_initial((x0[0], x0[1], x0[2], x0[3]), d)
    INFO[0] = ST_BAD_INITIAL
    if st0 != 0:
        return Y, OUT, CODES, ev_t[:0], ev_meta[:0], INFO
    y[0] = a0
    y[1] = a1
    y[2] = a2
    y[3] = a3
    t = t0
    window = event_burst / max_event_rate
    ie = 0
    nfev = 0
    nseg = 0
    n_ev = 0
    n_fire = 0
    lo = 0
    status = ST_OK
    t_fail = t0
    while True:
        nseg += 1
        while ie < nt and t_eval[ie] <= t:  # grid points at the segment start: its initial state
            CODES[ie] = _sample(t_eval[ie], y, mode, d, Y, OUT, ie)
            ie += 1
        if t >= t_final:
            break
        ok = _field(t, y, mode, d, f, state_limit)
        nfev += 1
        if not ok:
            status = ST_DIVERGED
            t_fail = t
            break
        for i in range(ng):
            dirs[i] = decl_direction(i, mode, d)
            if dirs[i] != 0:
                g_old[i] = _guard(i, t, y, mode, d, dirs[i])
        h_abs, ok = _initial_step(t, y, f, t_final, 1.0, mode, d, rtol, atol, max_step, state_limit, yt, f1, scale)
        nfev += 1
        if not ok:
            status = ST_DIVERGED
            t_fail = t
            break
        fired = -1
        t_root = t_final
        h = 0.0
        while t < t_final:
            if nfev > max_nfev:
                status = ST_BUDGET
                t_fail = t
                break
            st, t_new, h, h_abs, nf = _step(t, y, f, h_abs, 1.0, t_final, mode, d, rtol, atol, max_step,
                                            state_limit, K, y_new, yt, f1, scale, err)
            nfev += nf
            if st != ST_OK:
                status = st
                t_fail = t_new
                break
            _dense_coefficients(K, Q)
            t_root = t_new
            for i in range(ng):
                if dirs[i] == 0:
                    continue
                gn = _guard(i, t_new, y_new, mode, d, dirs[i])
                go = g_old[i]
                if (dirs[i] > 0 and go <= 0.0 and gn >= 0.0) or (dirs[i] < 0 and go >= 0.0 and gn <= 0.0):
                    r = _brentq(i, t, t_new, t, h, y, Q, mode, d, dirs[i], yt)
                    if fired < 0 or r < t_root:
                        t_root = r
                        fired = i
                g_old[i] = gn
            if fired >= 0:
                break
            while ie < nt and t_eval[ie] <= t_new:
                _dense(t_eval[ie], t, h, y, Q, yt)
                CODES[ie] = _sample(t_eval[ie], yt, mode, d, Y, OUT, ie)
                ie += 1
            t = t_new
            for i in range(4):
                y[i] = y_new[i]
                f[i] = K[6, i]
        if status != ST_OK or fired < 0:
            break
        # the event: locate, refine, sample the rest of the old segment, transition
        for i in range(4):
            yk[i] = y[i]
        _dense(t_root, t, h, y, Q, xe)
        t_e = t_root
        if refine and t_e > t:
            t_e, nf = _refine(fired, t, yk, t_e, xe, mode, d, rtol, atol, state_limit, w, x1, xp, fr)
            nfev += nf
        while ie < nt and t_eval[ie] < t_e:
            _dense(min(t_eval[ie], t_root), t, h, yk, Q, yt)
            CODES[ie] = _sample(t_eval[ie], yt, mode, d, Y, OUT, ie)
            ie += 1
        new_mode, b0, b1, b2, b3 = decl_transition(fired, t_e, (xe[0], xe[1], xe[2], xe[3]), mode, d)
        if new_mode != mode or b0 != xe[0] or b1 != xe[1] or b2 != xe[2] or b3 != xe[3]:
            if n_ev == ev_t.shape[0]:
                ev_t = _grow(ev_t, n_ev + 1)
                meta = np.empty((ev_t.shape[0], 3), dtype=np.int64)
                meta[:n_ev] = ev_meta[:n_ev]
                ev_meta = meta
            ev_t[n_ev] = t_e
            ev_meta[n_ev, 0] = decl_code(mode, d)
            ev_meta[n_ev, 1] = decl_code(new_mode, d)
            ev_meta[n_ev, 2] = fired
            n_ev += 1
        if n_fire == fire.shape[0]:
            fire = _grow(fire, n_fire + 1)
        fire[n_fire] = t_e
        n_fire += 1
        while lo < n_fire and fire[lo] < t_e - window:
            lo += 1
        t = t_e
        mode = new_mode
        y[0] = b0
        y[1] = b1
        y[2] = b2
        y[3] = b3
        if n_fire - lo > event_burst:
            status = ST_CHATTER
            t_fail = t
            while ie < nt and t_eval[ie] <= t:
                CODES[ie] = _sample(t_eval[ie], y, mode, d, Y, OUT, ie)
                ie += 1
            break
    INFO[0] = status
    INFO[1] = nfev
    INFO[2] = nseg
    INFO[3] = t if status == ST_OK or status == ST_CHATTER else t_fail
    INFO[4] = mode
    INFO[5] = ie
    INFO[6] = n_fire
    INFO[7] = t_fail
    INFO[8] = fire[lo] if n_fire > lo else t
    INFO[9] = n_fire - lo
    return Y, OUT, CODES, ev_t[:n_ev].copy(), ev_meta[:n_ev].copy(), INFO

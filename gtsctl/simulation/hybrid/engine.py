"""The generic event engine: RK45 with dense output, root finding on it, transitions, restarts.

Plain Python in the kernel style (numpy + math, loops over scalars), compiled by
:mod:`gtsctl.simulation.hybrid.compiled` with the ``decl_*`` names below rebound to a
model's declaration (see :mod:`gtsctl.models.hybrid_gts` for the contract).  The engine
knows nothing about the model: it integrates ``decl_field`` in a frozen mode, watches
the guards ``decl_guard`` that ``decl_direction`` makes active, locates the earliest
crossing on the step's quartic dense output (Brent's method, as scipy's ``solve_ivp``),
refines it along the flow (one Newton step, as the scipy back end), applies
``decl_transition`` and restarts.  The state has n >= 4 components: the plant's 4 (the
declaration's modes, guards and resets act on them), then the controller's (continuous:
a transition leaves them unchanged; their field is ``decl_cfield``).  The kernels receive
the state as ``(x1, x2, x3, x4, xc)``, ``xc`` the array of the controller's states.

Integrator: :mod:`gtsctl.simulation.hybrid.stepper`, the Dormand-Prince 5(4) pair with the
step control, initial step and dense output of ``scipy.integrate.RK45``.

A declaration without guards (``DECL_N_GUARDS = 0``: the state-decided loop of
``engine='ivp'``, :mod:`gtsctl.simulation.hybrid.state_decided`) runs as one segment; its
event code (guards, root finding, refinement, transitions) sits behind branches on that
constant, which numba removes before typing, so it is not compiled for such a declaration.

Budget and chattering: at most ``max_nfev`` right-hand-side evaluations, and at most
``event_burst`` events in any window of ``event_burst / max_event_rate`` seconds, the same
rule as the scipy back end.  Abort and progress: the control array ``ctl`` (``CTL_*``), read
and written once per step, lets a caller running the compiled engine in a worker thread
(without the GIL) stop it at once and watch it.  A failure is a status code (``ST_*``) with the time and mode
where it happened; the caller turns it into one message.

Longer than 500 lines: the one step loop (:func:`engine_dense`) also samples the dense solution
on the metric grid for the batch kernel's solution metrics, inside the steps it takes; split
across modules, the loop's sampling and its stepping could drift apart.
"""

from __future__ import annotations

import math

import numpy as np

from gtsctl.simulation.hybrid.stepper import (ST_ABORTED, ST_BAD_INITIAL, ST_BUDGET, ST_CHATTER, ST_DIVERGED, ST_OK,
                                              ST_STEP_TOO_SMALL, rk_dense, rk_dense_coefficients, rk_field,
                                              rk_initial_step, rk_integrate_to, rk_step, state_tuple)

__all__ = ["ST_OK", "ST_CHATTER", "ST_BUDGET", "ST_DIVERGED", "ST_STEP_TOO_SMALL", "ST_BAD_INITIAL", "ST_ABORTED",
           "CTL_ABORT", "CTL_T", "CTL_NFEV", "CTL_SIZE", "engine_run", "engine_dense"]

CTL_ABORT, CTL_T, CTL_NFEV, CTL_SIZE = 0, 1, 2, 3
"""Slots of the control array ``ctl`` shared with the calling thread: ``ctl[CTL_ABORT]`` != 0
stops the run at the next step (status ST_ABORTED; the caller's reason: Ctrl-C, a
wall-clock budget); the engine writes the time reached and the evaluations used to
``ctl[CTL_T]`` and ``ctl[CTL_NFEV]`` after every accepted step (progress)."""


EPS = float(np.finfo(float).eps)
EPS4 = 4.0 * EPS
"""xtol and rtol of the root finder on the dense output (scipy's solve_event_equation)."""


# ---- the declaration slots (rebound by the compiler; these stubs only document the contract)
DECL_N_GUARDS = 1
DECL_N_OUTPUTS = 1


def decl_initial(x, d):  # pragma: no cover - replaced
    """(status, mode, x1..x4) at the start."""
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


def decl_knot(t, mode, d):
    """(t_k, i): the next time after t at which guard i fires by the clock alone, or (inf, -1).

    A declaration without such times keeps this default.  A knot (a tabulated input's next
    sample instant) is not searched for: the step is shortened to end on it, and guard i fires
    there with the step's own state (no root finding, no refinement).
    """
    return math.inf, -1


# ---- pieces
def _guard(i, t, y, mode, d, direction, off):
    """Guard value less its level ``off`` (:func:`level_after`); an exact zero counts as "not
    crossed yet" (a body resting on a corner)."""
    v = decl_guard(i, t, state_tuple(y), mode, d) - off
    if v == 0.0:
        return -direction * 1e-300
    return v


def level_after(i, t, y, mode, d, direction, r, yt):
    """The level guard i crosses in the segment that starts after it fired at residual r.

    The fired guard was located to the locator's accuracy: its value r at the event state
    (old mode) is zero to that accuracy, of either sign.  When the transition leaves the
    guard as it was (new start value g0 within the rounding size nu of r: nu is the guard's
    change when each state moves by 16 eps of itself), the segment crosses the level
    g0 + direction * nu, from exactly nu short of it.  At 0 instead, a g0 on the far side
    would never fire again (a return within the segment's first step, or any return, was
    missed), and a g0 at rounding size on the near side could make a root at the start.
    A transition that changes the guard's quantity (an impact, a new sample interval)
    keeps the level 0.
    """
    g0 = decl_guard(i, t, state_tuple(y), mode, d)
    for k in range(y.shape[0]):
        yt[k] = y[k]
    nu = 0.0
    for k in range(y.shape[0]):
        yt[k] = y[k] + 16.0 * EPS * abs(y[k])
        nu += abs(decl_guard(i, t, state_tuple(yt), mode, d) - g0)
        yt[k] = y[k]
    if nu > 0.0 and abs(g0 - r) <= 4.0 * nu:
        return g0 + direction * nu
    return 0.0


def _gd(i, t, t_old, h, y_old, Q, mode, d, direction, off, yt):
    """Guard i (less ``off``) along the step's dense output."""
    rk_dense(t, t_old, h, y_old, Q, yt)
    return _guard(i, t, yt, mode, d, direction, off)


def _brentq(i, xa, xb, t_old, h, y_old, Q, mode, d, direction, off, yt):
    """Root of guard i (less ``off``) on the dense output in [xa, xb]: scipy's brentq (xtol = rtol = 4 eps)."""
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    fpre = _gd(i, xpre, t_old, h, y_old, Q, mode, d, direction, off, yt)
    fcur = _gd(i, xcur, t_old, h, y_old, Q, mode, d, direction, off, yt)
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
        fcur = _gd(i, xcur, t_old, h, y_old, Q, mode, d, direction, off, yt)
    return xcur


def _sample(t, y, mode, d, Y, OUT, k):
    """Column k of the output arrays: state y at t in mode; returns the mode's public code."""
    code = decl_code(mode, d)
    for i in range(y.shape[0]):
        Y[i, k] = y[i]
    o = decl_outputs(t, state_tuple(y), mode, d)
    for j in range(DECL_N_OUTPUTS):
        OUT[j, k] = o[j]
    return code


def _grow(a, n):
    """a copy of a with room for at least n entries (doubling)."""
    b = np.empty(max(2 * a.shape[0], n), dtype=a.dtype)
    for i in range(a.shape[0]):  # a loop, not a slice assignment: no formatted shape error to compile
        b[i] = a[i]
    return b


def _keep(ds, k, t, mode, y):
    """``ds`` (grown if needed) with dense sample k = (t, mode, y[0..n-1]) written at stride n + 2."""
    s = y.shape[0] + 2
    if (k + 1) * s > ds.shape[0]:
        ds = _grow(ds, (k + 1) * s)
    ds[k * s] = t
    ds[k * s + 1] = mode
    for i in range(y.shape[0]):
        ds[k * s + 2 + i] = y[i]
    return ds


def _refine(i, t_k, y_k, t_e, xe, mode, d, off, rtol, atol, state_limit, w, x1, xp, fr):
    """One Newton step on guard i (its level ``off``, see :func:`_guard`) along the flow (not the interpolant), as the scipy back end.

    The state at t_e is recomputed by integrating from the step start t_k to exactly t_e,
    then t_e is corrected by -g / (dg/dt) (central difference along the field) and the
    flow is continued to the corrected time.  Returns (t_e, nfev); ``xe`` is updated.
    """
    st, nfev = rk_integrate_to(t_k, y_k, t_e, mode, d, rtol, atol, state_limit, x1, w)
    if st != ST_OK:
        return t_e, nfev
    n = x1.shape[0]
    g1 = decl_guard(i, t_e, state_tuple(x1), mode, d) - off
    ok = rk_field(t_e, x1, mode, d, fr, state_limit)
    nfev += 1
    for k in range(n):
        xe[k] = x1[k]
    if not ok:
        return t_e, nfev
    h = 1e-7 * (t_e - t_k)
    for k in range(n):
        xp[k] = x1[k] + h * fr[k]
    gp = decl_guard(i, t_e + h, state_tuple(xp), mode, d)
    for k in range(n):
        xp[k] = x1[k] - h * fr[k]
    gm = decl_guard(i, t_e - h, state_tuple(xp), mode, d)
    gd = (gp - gm) / (2.0 * h)
    if not (gd != 0.0 and math.isfinite(gd)):
        return t_e, nfev
    dt = -g1 / gd
    if not abs(dt) < 0.5 * (t_e - t_k):
        return t_e, nfev
    if dt == 0.0:
        return t_e, nfev
    st, nf2 = rk_integrate_to(t_e, x1, t_e + dt, mode, d, rtol, atol, state_limit, xe, w)
    if st != ST_OK:
        for k in range(n):
            xe[k] = x1[k]
        return t_e, nfev + nf2
    return t_e + dt, nfev + nf2


def engine_run(x0, t_eval, t0, t_final, d, rtol, atol, max_step, max_nfev, max_event_rate, event_burst,
               state_limit, refine, ctl):
    """Simulate the declared model from x0 at t0 to t_final; samples at t_eval.

    The contract of every back end: integrate the field of the frozen mode, watch the guards
    ``decl_direction`` makes active (a guard fires when it crosses 0 in its direction; an
    exact 0 at a segment start is "not crossed yet"; the guard that just fired crosses its own
    start level, :func:`level_after`), locate the earliest crossing, apply
    ``decl_transition`` (new mode and plant state; the controller's states are continuous)
    and restart, until t_final or a failure.  Run it compiled (``compile_model(model).run``)
    or as a plain-Python copy (``plain_copy``): this module holds only the ``decl_*`` stubs.

    Parameters
    ----------
    x0 : ndarray, shape (n,)
        Initial state: theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], then
        the controller's states (n >= 4).
    t_eval : ndarray, shape (n_t,)
        Sorted output times in [t0, t_final] [s].
    t0, t_final : float
        Start and end time [s].
    d : GtsData or tuple
        What the declaration reads (passed through to every kernel).
    rtol, atol : float
        Tolerances of the RK45 step control (atol in the state units).
    max_step : float
        Largest step [s] (``inf``: none).
    max_nfev : int
        Budget of right-hand-side evaluations (then ST_BUDGET).
    max_event_rate : float
        Events per second of the chatter rule [1/s]: more than ``event_burst`` firings
        within ``event_burst / max_event_rate`` s is ST_CHATTER.
    event_burst : int
        See ``max_event_rate``.
    state_limit : float
        A state beyond it or a non-finite field is ST_DIVERGED [rad, rad/s].
    refine : bool
        One Newton step on each event time along the flow (not the interpolant).
    ctl : ndarray, shape (CTL_SIZE,)
        Control array shared with the calling thread (see :data:`CTL_ABORT`).

    Returns
    -------
    Y : ndarray, shape (n, n_t)
        States on the grid (NaN past the point reached).
    OUT : ndarray, shape (DECL_N_OUTPUTS, n_t)
        The declaration's outputs on the grid.
    CODES : ndarray of int64, shape (n_t,)
        Public mode code (``decl_code``) on the grid.
    EV_T : ndarray, shape (m,)
        Event times [s] of the events that change the mode or reset the state.
    EV_META : ndarray of int64, shape (m, 3)
        Old code, new code, guard index of each event.
    INFO : ndarray, shape (12,)
        [status (``ST_*``: 0 ok, 1 chattering, 2 budget, 3 diverged, 4 step too small,
        5 bad initial state, 6 aborted), nfev, segments, t_stop, mode at t_stop, filled grid
        points, firings, t of failure, first firing in the chatter window, firings in it,
        accepted steps, rejected steps].
    KNOTS : ndarray, shape (k,)
        The end of every accepted step and every event time (the knots of the dense
        solution, independent of t_eval; the solution metrics read the dense output).

    See Also
    --------
    gtsctl.simulation.hybrid.gts.run_gts : calls it and packs a ``RawRun``.
    gtsctl.simulation.hybrid.scipy_backend.run_scipy : the same contract on ``solve_ivp``.

    Examples
    --------
    The free motor closing the gap (the ``simulate_events`` example: Table 1 gap, q starts at
    -0.0005 rad with omega_m = 0.3 rad/s), compiled, against the scipy back end:

    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.compiled import compile_model
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data, gts_model
    >>> from gtsctl.simulation.hybrid.scipy_backend import run_scipy
    >>> from gtsctl.simulation.hybrid.worker import new_control
    >>> model, x0, t = gts_model("physical"), np.array([0.0, 0.0, -0.0005, 0.3]), np.linspace(0.0, 0.01, 11)
    >>> d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("physical", "viscous"))
    >>> run = compile_model(model).run
    >>> Y, OUT, CODES, EV_T, EV_META, INFO, KNOTS = run(x0, t, 0.0, 0.01, d, 1e-10, 1e-12, np.inf, 10**6,
    ...                                                 1000.0, 50, 1e8, True, new_control())
    >>> int(INFO[0]), EV_META.tolist()     # ST_OK; code 0 -> 1 (backlash -> contact) at guard 0, the corner
    (0, [[0, 1, 0]])
    >>> round(float(EV_T[0]), 4)           # as simulate_events: 1.5 mrad at ~0.3 rad/s, slowed by friction
    0.0051
    >>> ref = run_scipy(model, d, x0, t, 0.0, 0.01)          # DOP853: the independent implementation
    >>> bool(np.max(np.abs(Y - ref.x)) < 1e-6)               # tests/test_engine_agreement.py bound: 1e-7
    True
    """
    Y, OUT, CODES, EV_T, EV_META, INFO, KNOTS, _DS = engine_dense(x0, t_eval, t0, t_final, d, rtol, atol, max_step,
                                                                  max_nfev, max_event_rate, event_burst, state_limit,
                                                                  refine, ctl, 0)
    return Y, OUT, CODES, EV_T, EV_META, INFO, KNOTS


def engine_dense(x0, t_eval, t0, t_final, d, rtol, atol, max_step, max_nfev, max_event_rate, event_burst,
                 state_limit, refine, ctl, per_step):
    """:func:`engine_run`, which also samples the dense solution ``per_step`` times inside every step.

    The samples are those of the engine run on :func:`gtsctl.simulation.metrics.metric_grid`
    of the run's knots (``per_step`` points per knot interval: its start, then ``j / per_step``
    of the way to its end; the last knot), with the same state and mode, taken during this
    one run: interior points of a step from its dense output (of the step that holds an
    event: clamped to the located root, as the output grid is), a knot at a step end from
    its step, t0 and each event time from the state after the transition.  Nothing depends
    on ``t_eval``.  (A run with more knot intervals than ``(max_points - 1) // per_step`` gets a
    sparser ``metric_grid``: the caller compares the sample count with it.)

    Parameters
    ----------
    x0, t_eval, t0, t_final, d, rtol, atol, max_step, max_nfev, max_event_rate, event_burst, state_limit, refine, ctl
        As :func:`engine_run`.
    per_step : int
        Dense samples per knot interval (0: none, then this is :func:`engine_run`).

    Returns
    -------
    Y, OUT, CODES, EV_T, EV_META, INFO, KNOTS
        As :func:`engine_run`.
    DS : ndarray, shape (m * (n + 2),)
        The m dense samples, flat, stride n + 2: time [s], mode (the packed mode of the
        sample, as a float), the n states.

    See Also
    --------
    engine_run
    gtsctl.simulation.exact.dense_trace : the same samples from two runs (knots, then the grid).

    Examples
    --------
    The free motor closing the gap (the ``engine_run`` example), plain Python, SAMPLES_PER_STEP
    samples per step: metric_grid of the knots, point for point:

    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.compiled import plain_copy
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data, gts_model
    >>> from gtsctl.simulation.metrics import SAMPLES_PER_STEP, metric_grid
    >>> model = gts_model("physical")
    >>> run = plain_copy(engine_dense, model.overrides())
    >>> d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("physical", "viscous"))
    >>> *_, INFO, KNOTS, DS = run(np.array([0.0, 0.0, -0.0005, 0.3]), np.array([0.0, 0.01]), 0.0, 0.01, d,
    ...                           1e-10, 1e-12, np.inf, 10**6, 1000.0, 50, 1e8, True, np.zeros(3), SAMPLES_PER_STEP)
    >>> samples = DS.reshape(-1, 6)
    >>> bool(np.array_equal(samples[:, 0], metric_grid(KNOTS, 0.0, 0.01)))
    True
    """
    nt = t_eval.shape[0]
    ng = DECL_N_GUARDS
    n = x0.shape[0]
    Y = np.empty((n, nt))
    Y.fill(np.nan)
    OUT = np.empty((DECL_N_OUTPUTS, nt))
    OUT.fill(np.nan)
    CODES = np.zeros(nt, dtype=np.int64)
    ev_t = np.empty(16)
    ev_meta = np.empty((16, 3), dtype=np.int64)
    fire = np.empty(16)
    steps = np.empty(64)
    n_st = 0
    INFO = np.zeros(12)
    K = np.empty((7, n))
    Q = np.empty((n, 4))
    y = np.empty(n)
    y_new = np.empty(n)
    yt = np.empty(n)
    f = np.empty(n)
    f1 = np.empty(n)
    scale = np.empty(n)
    err = np.empty(n)
    xe = np.empty(n)
    yk = np.empty(n)
    x1 = np.empty(n)
    xp = np.empty(n)
    fr = np.empty(n)
    w = (np.empty((7, n)), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n))
    g_old = np.zeros(ng)
    off = np.zeros(ng)  # the level of each guard this segment (_guard): 0, or the fired guard's start value
    dirs = np.zeros(ng, dtype=np.int64)
    ds = np.empty(64 * (n + 2) if per_step > 0 else 0)
    n_ds = 0
    t_ds = t0

    st0, mode, a0, a1, a2, a3 = decl_initial(state_tuple(x0), d)
    INFO[0] = ST_BAD_INITIAL
    if st0 != 0:
        return Y, OUT, CODES, ev_t[:0], ev_meta[:0], INFO, steps[:0], ds[:0]
    y[0] = a0
    y[1] = a1
    y[2] = a2
    y[3] = a3
    for i in range(4, n):
        y[i] = x0[i]
    t = t0
    window = event_burst / max_event_rate
    ie = 0
    nfev = 0
    nseg = 0
    n_acc = 0
    n_rej = 0
    n_ev = 0
    n_fire = 0
    lo = 0
    status = ST_OK
    t_fail = t0
    h_knot = 0.0  # the step size to go on with after a knot (0: estimate one)
    fired = -1  # the guard that ended the last segment (-1: none yet)
    r_fired = 0.0  # its value at the event state, in the old mode
    while True:
        nseg += 1
        while ie < nt and t_eval[ie] <= t:  # grid points at the segment start: its initial state
            CODES[ie] = _sample(t_eval[ie], y, mode, d, Y, OUT, ie)
            ie += 1
        if per_step > 0 and (n_ds == 0 or t > t_ds):  # t0 or an event time: the state after the transition
            ds = _keep(ds, n_ds, t, mode, y)
            n_ds += 1
            t_ds = t
        if t >= t_final:
            break
        ok = rk_field(t, y, mode, d, f, state_limit)
        nfev += 1
        if not ok:
            status = ST_DIVERGED
            t_fail = t
            break
        for i in range(ng):
            if DECL_N_GUARDS == 0:  # a constant: numba prunes the guard code of a declaration without guards
                break
            dirs[i] = decl_direction(i, mode, d)
            off[i] = 0.0
            if dirs[i] != 0:
                if i == fired:  # located to rounding: see level_after
                    off[i] = level_after(i, t, y, mode, d, dirs[i], r_fired, yt)
                g_old[i] = _guard(i, t, y, mode, d, dirs[i], off[i])
        t_end = t_final  # the segment's end: t_final, or the declaration's next knot before it
        knot_guard = -1
        if DECL_N_GUARDS != 0:  # (a constant: pruned for a declaration without guards)
            t_knot, knot_guard = decl_knot(t, mode, d)
            if t < t_knot < t_final:
                t_end = t_knot
        if h_knot > 0.0:  # after a knot the state is continuous: go on with the step size the run had
            h_abs = h_knot
        else:
            h_abs, ok = rk_initial_step(t, y, f, t_end, 1.0, mode, d, rtol, atol, max_step, state_limit, yt, f1, scale)
            nfev += 1
        if not ok:
            status = ST_DIVERGED
            t_fail = t
            break
        fired = -1
        at_knot = False
        h_knot = 0.0
        t_root = t_final
        h = 0.0
        while t < t_final:
            if nfev > max_nfev:
                status = ST_BUDGET
                t_fail = t
                break
            if ctl[CTL_ABORT] != 0.0:
                status = ST_ABORTED
                t_fail = t
                break
            h_pre = h_abs
            st, t_new, h, h_abs, nf = rk_step(t, y, f, h_abs, 1.0, t_end, mode, d, rtol, atol, max_step,
                                            state_limit, K, y_new, yt, f1, scale, err)
            nfev += nf
            if st != ST_OK:
                status = st
                t_fail = t_new
                break
            n_acc += 1
            n_rej += nf // 6 - 1  # each attempt costs 6 evaluations
            rk_dense_coefficients(K, Q)
            t_root = t_new
            for i in range(ng):
                if DECL_N_GUARDS == 0:  # (see the segment start)
                    break
                if dirs[i] == 0:
                    continue
                gn = _guard(i, t_new, y_new, mode, d, dirs[i], off[i])
                go = g_old[i]
                if (dirs[i] > 0 and go <= 0.0 and gn >= 0.0) or (dirs[i] < 0 and go >= 0.0 and gn <= 0.0):
                    r = _brentq(i, t, t_new, t, h, y, Q, mode, d, dirs[i], off[i], yt)
                    if fired < 0 or r < t_root:
                        t_root = r
                        fired = i
                g_old[i] = gn
            if fired < 0 and t_new == t_end and t_end < t_final:  # the step ended on the knot: its guard fires
                fired = knot_guard
                t_root = t_new
                at_knot = True
                h_knot = max(h_abs, h_pre)  # the next proposal (small if the step was shortened), or the last
            if fired >= 0:
                break
            while ie < nt and t_eval[ie] <= t_new:
                rk_dense(t_eval[ie], t, h, y, Q, yt)
                CODES[ie] = _sample(t_eval[ie], yt, mode, d, Y, OUT, ie)
                ie += 1
            if per_step > 0:  # metric_grid's points in (t, t_new]: j / per_step of the step, then its end
                for j in range(1, per_step):
                    g = t + (t_new - t) * (j / per_step)
                    rk_dense(g, t, h, y, Q, yt)
                    ds = _keep(ds, n_ds, g, mode, yt)
                    n_ds += 1
                rk_dense(t_new, t, h, y, Q, yt)
                ds = _keep(ds, n_ds, t_new, mode, yt)
                n_ds += 1
                t_ds = t_new
            t = t_new
            ctl[CTL_T] = t
            ctl[CTL_NFEV] = nfev
            if n_st == steps.shape[0]:
                steps = _grow(steps, n_st + 1)
            steps[n_st] = t_new
            n_st += 1
            for i in range(n):
                y[i] = y_new[i]
                f[i] = K[6, i]
        if status != ST_OK or fired < 0:
            break
        if DECL_N_GUARDS == 0:  # (see the segment start: no guard, no event; never reached at run time)
            break
        # the event: locate, refine, sample the rest of the old segment, transition
        for i in range(n):
            yk[i] = y[i]
        t_e = t_root
        if at_knot:  # the step's own end state: nothing to locate or refine
            for i in range(n):
                xe[i] = y_new[i]
        else:
            rk_dense(t_root, t, h, y, Q, xe)
        if refine and t_e > t and not at_knot:
            t_e, nf = _refine(fired, t, yk, t_e, xe, mode, d, off[fired], rtol, atol, state_limit, w, x1, xp, fr)
            nfev += nf
        while ie < nt and t_eval[ie] < t_e:
            rk_dense(min(t_eval[ie], t_root), t, h, yk, Q, yt)
            CODES[ie] = _sample(t_eval[ie], yt, mode, d, Y, OUT, ie)
            ie += 1
        if per_step > 0:  # metric_grid's points in (t, t_e), as the output grid's (clamped to the root)
            for j in range(1, per_step):
                g = t + (t_e - t) * (j / per_step)
                if g < t_e:
                    rk_dense(min(g, t_root), t, h, yk, Q, yt)
                    ds = _keep(ds, n_ds, g, mode, yt)
                    n_ds += 1
                    t_ds = g
        r_fired = decl_guard(fired, t_e, state_tuple(xe), mode, d)
        new_mode, b0, b1, b2, b3 = decl_transition(fired, t_e, state_tuple(xe), mode, d)
        if new_mode != mode or b0 != xe[0] or b1 != xe[1] or b2 != xe[2] or b3 != xe[3]:
            if n_ev == ev_t.shape[0]:
                ev_t = _grow(ev_t, n_ev + 1)
                meta = np.empty((ev_t.shape[0], 3), dtype=np.int64)
                for j in range(3 * n_ev):  # a loop, not a slice assignment (see _grow)
                    meta[j // 3, j % 3] = ev_meta[j // 3, j % 3]
                ev_meta = meta
            ev_t[n_ev] = t_e
            ev_meta[n_ev, 0] = decl_code(mode, d)
            ev_meta[n_ev, 1] = decl_code(new_mode, d)
            ev_meta[n_ev, 2] = fired
            n_ev += 1
        if n_st == steps.shape[0]:
            steps = _grow(steps, n_st + 1)
        steps[n_st] = t_e
        n_st += 1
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
        for i in range(4, n):  # the controller's states are continuous
            y[i] = xe[i]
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
    INFO[10] = n_acc
    INFO[11] = n_rej
    return (Y, OUT, CODES, ev_t[:n_ev].copy(), ev_meta[:n_ev].copy(), INFO, steps[:n_st].copy(),
            ds[:n_ds * (n + 2)].copy())

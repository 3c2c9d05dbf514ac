"""The scipy back end of the hybrid engine: the declaration's kernels called from Python.

Each segment integrates the frozen mode's field with :func:`scipy.integrate.solve_ivp`;
the guards the declaration makes active are terminal events (brentq on the dense
output), refined by one Newton step along the flow, then the declared transition is
applied and the run restarts.  The same budget and chatter rule as the compiled engine
(:mod:`gtsctl.simulation.hybrid.engine`).  Any ``solve_ivp`` method works (default of the
callers: DOP853), and the declaration may be a plain-Python copy with a Python
controller callback rebound into it.
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np
from scipy.integrate import solve_ivp

from gtsctl.simulation.hybrid.engine import EPS, ST_BAD_INITIAL, ST_BUDGET, ST_CHATTER, ST_DIVERGED, ST_OK, \
    ST_STEP_TOO_SMALL
from gtsctl.models.registry import DEFAULT_ATOL, DEFAULT_RTOL
from gtsctl.simulation.hybrid.compiled import plain_copy
from gtsctl.simulation.hybrid.model import HybridModel, RawRun

__all__ = ["run_scipy"]


class _BudgetExceeded(Exception):
    """Raised inside the right-hand side when the evaluation budget is spent."""


class _Diverged(Exception):
    """Raised inside the right-hand side when the state or its derivative leaves the limit."""


def _tup(x):
    """The state as the declaration takes it: (x1, x2, x3, x4, controller states as an array)."""
    return (float(x[0]), float(x[1]), float(x[2]), float(x[3]), np.asarray(x[4:], dtype=float))


def _full_field(model, t, x, mode, d):
    """The field of every state: the plant's 4 (``field``), then the controller's (``cfield``)."""
    xt = _tup(x)
    dx = np.empty(len(x))
    dx[:4] = model.field(t, xt, mode, d)
    if len(x) > 4:
        out = np.empty(len(x) - 4)
        model.cfield(t, xt, mode, d, out)
        dx[4:] = out
    return dx


def run_scipy(model: HybridModel, d, x0, t_eval, t0: float, t_final: float, *, method: str = "DOP853",
              rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, max_step: float = math.inf, max_nfev: int = 10**6,
              max_event_rate: float = 1000.0, event_burst: int = 50, state_limit: float = 1e8,
              refine: bool = True) -> RawRun:
    """Run the declaration ``model`` with data ``d`` from x0 at t0 to t_final; sample at t_eval.

    The same contract as the compiled engine (:func:`~gtsctl.simulation.hybrid.engine.engine_run`)
    on :func:`scipy.integrate.solve_ivp`: one ``solve_ivp`` call per segment, the active
    guards as terminal events, one Newton step on each event time, the same budget and
    chatter rule.  Any declaration runs, including a plain-Python copy with a Python
    controller (:meth:`~gtsctl.simulation.hybrid.model.HybridModel.rebound`).

    Parameters
    ----------
    model : HybridModel
        The declaration.
    d : object
        What its kernels read (:class:`~gtsctl.models.contracts.GtsData` for the GTS).
    x0 : array_like, shape (n,)
        Initial state: the plant's 4 (GTS: theta_l [rad], omega_l [rad/s], theta_m [rad],
        omega_m [rad/s]), then the controller's.
    t_eval : ndarray, shape (n_t,)
        Sorted output times in [t0, t_final] [s].
    t0, t_final : float
        Start and end time [s].
    method : str
        ``solve_ivp`` method (default DOP853, 7th-order dense output).
    rtol, atol : float
        Tolerances (atol in the state units).
    max_step : float
        Largest step [s].
    max_nfev : int
        Budget of right-hand-side evaluations (then status 'budget').
    max_event_rate : float
        More than ``event_burst`` events within ``event_burst / max_event_rate`` s is
        'chattering' [1/s].
    event_burst : int
        See ``max_event_rate``.
    state_limit : float
        A state beyond it or a non-finite field is 'diverged' [state units].
    refine : bool
        One Newton step on each event time along the flow.

    Returns
    -------
    RawRun
        With ``backend='scipy'`` and ``steps=(-1, -1)`` (solve_ivp does not report them).

    See Also
    --------
    gtsctl.simulation.hybrid.engine.engine_run : the compiled engine (RK45).
    gtsctl.simulation.hybrid.gts.run_gts : picks the back end.

    Examples
    --------
    The hybrid4 paper scenario (Sec. 5: x0 = (2, 0.5, 10, 1), r = 2 rad, poles -3) on scipy:

    >>> import numpy as np
    >>> from gtsctl.design.outer_loop import design_outer_loop
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data, gts_model
    >>> model = gts_model("hybrid4")
    >>> d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("hybrid4", "two-line",
    ...              design=design_outer_loop(-3.0), r=2.0))
    >>> raw = run_scipy(model, d, [2.0, 0.5, 10.0, 1.0], np.linspace(0.0, 10.0, 11), 0.0, 10.0)
    >>> raw.backend, raw.status, sum(old != new for _, old, new, _ in raw.events)   # README: 4 switches
    ('scipy', 0, 4)
    >>> [model.guard_names[g] for *_, g in raw.events][:2]   # the impact, then the friction line
    ['gap closes (q = -alpha_l)', '|omega_m| = v_sw']
    >>> round(float(raw.x[0, -1]), 6)                        # README: theta_l(10 s) = 1.998579 rad
    1.998579
    """
    with np.errstate(over="ignore", invalid="ignore"):  # a divergence is caught and reported, not warned
        return _run(model, d, x0, t_eval, t0, t_final, method, rtol, atol, max_step, max_nfev, max_event_rate,
                    event_burst, state_limit, refine)


_KERNELS = ("initial", "field", "cfield", "direction", "guard", "transition", "code", "outputs")
_SCALAR_MODELS: dict = {}


def _scalar_model(model: HybridModel) -> HybridModel:
    """The declaration with its kernels copied for Python scalars (``plain_copy(scalar=True)``).

    The kernels are written for numba, on scalars; in Python their numpy calls on floats cost
    more than the arithmetic (the paper hybrid4 run: 0.41 -> 0.2x s).  Kept per declaration.
    """
    key = model.key
    if key not in _SCALAR_MODELS:
        if len(_SCALAR_MODELS) > 32:  # a Python controller rebinds a new declaration per call
            _SCALAR_MODELS.clear()
        _SCALAR_MODELS[key] = (model, dataclasses.replace(
            model, many=None, **{f: plain_copy(getattr(model, f), {}, scalar=True) for f in _KERNELS}))
    return _SCALAR_MODELS[key][1]


def _run(model, d, x0, t_eval, t0, t_final, method, rtol, atol, max_step, max_nfev, max_event_rate, event_burst,
         state_limit, refine):
    model = _scalar_model(model)
    x0 = np.asarray(x0, dtype=float)
    n = x0.size
    try:
        st, mode, *y0 = model.initial(_tup(x0), d)
    except OverflowError:  # a Python float ** (or math.exp) where the compiled kernels give inf: diverged at t0
        return RawRun(t_eval[:0], np.empty((n, 0)), np.empty((len(model.output_names), 0)), np.empty(0, int), [],
                      ST_DIVERGED, t0, 0, 0, 0, (t0, 0), "scipy", repr(x0.tolist()))
    if st != 0:
        return RawRun(t_eval[:0], np.empty((n, 0)), np.empty((len(model.output_names), 0)), np.empty(0, int), [],
                      ST_BAD_INITIAL, t0, mode, 0, 0, (t0, 0), "scipy")
    x = np.concatenate([np.array(y0, dtype=float), x0[4:]])
    t = float(t0)
    window = event_burst / max_event_rate
    segments = []  # (t_start, t_end, OdeSolution or None, x_start, mode)
    timeline = []
    recent = collections.deque()
    nfev = 0
    status, detail = ST_OK, ""
    t_fail = t
    fired, r_fired = -1, 0.0  # the guard that ended the last segment, its value at the event state
    while True:
        active = [(i, model.direction(i, mode, d)) for i in range(model.n_guards)]
        active = [(i, s) for i, s in active if s != 0]
        evs, levels = [], []
        for i, s in active:
            level = _level_after(model, d, i, t, x, mode, s, r_fired) if i == fired else 0.0
            levels.append(level)

            def ev(tt, xx, _i=i, _m=mode, _off=-s * 1e-300, _level=level):
                # an exact zero counts as "not crossed yet": a guard resting on 0 (a body at
                # rest on a corner) must not fire at every step, as scipy would make it
                val = model.guard(_i, tt, _tup(xx), _m, d) - _level
                return val if val != 0.0 else _off
            ev.terminal = True
            ev.direction = s
            evs.append(ev)
        budget = [max_nfev - nfev]
        beyond = []  # the last (t, x) where a stage left the limit or its field was not finite

        def rhs(tt, xx, _m=mode, _b=budget, _beyond=beyond):
            # a stage beyond the limit may belong to a trial step the solver is about to reject (a long
            # step carried past a guard into the frozen mode's continued field): an infinite field
            # makes solve_ivp reject it and shrink h (error norm inf/nan).  Only when it cannot go on
            # (step too small) from there is the run a divergence (issue 22: tests/test_properties.py)
            _b[0] -= 1
            if _b[0] < 0:
                raise _BudgetExceeded
            dx = None
            if np.all(np.isfinite(xx)) and np.max(np.abs(xx)) <= state_limit:
                try:
                    dx = _full_field(model, tt, xx, _m, d)
                except OverflowError:  # as a non-finite field (the compiled kernels give inf there)
                    dx = None
            if dx is None or not np.all(np.isfinite(dx)):
                _beyond[:] = [(float(tt), np.array(xx, dtype=float))]
                return np.full(len(xx), np.inf)
            return dx

        try:
            sol = solve_ivp(rhs, (t, t_final), x, method=method, rtol=rtol, atol=atol, max_step=max_step,
                            events=evs or None, dense_output=True)
        except _Diverged as exc:
            t_d, x_d = exc.args
            status, t_fail, detail = ST_DIVERGED, float(t_d), repr(np.asarray(x_d).tolist())
            break
        except _BudgetExceeded:
            status, t_fail = ST_BUDGET, t
            break
        nfev += sol.nfev
        if sol.status == -1 and beyond and beyond[0][0] >= sol.t[-1]:
            # diverged at the last accepted time, from which no step could be taken (at t0: "at t = 0 s")
            status, t_fail, detail = ST_DIVERGED, float(sol.t[-1]), repr(beyond[0][1].tolist())
            break
        if sol.status == -1:
            status, t_fail, detail = ST_STEP_TOO_SMALL, t, sol.message
            break
        t_end = float(sol.t[-1])
        segments.append((t, t_end, sol.sol if t_end > t else None, x.copy(), mode))
        if sol.status == 0:
            t = t_final
            break
        hits = [(sol.t_events[k][0], k) for k in range(len(active)) if len(sol.t_events[k])]
        t_e, k = min(hits)
        x_e = sol.y_events[k][0]
        gi = active[k][0]
        if refine:
            t_e, x_e, nf = _refine_event(model, d, mode, gi, sol, t_e, x_e, method, rtol, atol,
                                         levels[k])
            nfev += nf
        r_fired = model.guard(gi, t_e, _tup(x_e), mode, d)
        new_mode, *x_new = model.transition(gi, t_e, _tup(x_e), mode, d)
        x_new = np.concatenate([np.array(x_new, dtype=float), x_e[4:]])  # the controller's states are continuous
        if new_mode != mode or not np.array_equal(x_new, x_e):
            timeline.append((float(t_e), int(model.code(mode, d)), int(model.code(new_mode, d)), gi))
        recent.append(t_e)
        while recent and recent[0] < t_e - window:
            recent.popleft()
        t, x, mode, fired = float(t_e), x_new, new_mode, gi
        if len(recent) > event_burst:
            status, t_fail = ST_CHATTER, t
            segments.append((t, t, None, x.copy(), mode))
            break
    if status not in (ST_OK, ST_CHATTER):
        return RawRun(t_eval[:0], np.empty((n, 0)), np.empty((len(model.output_names), 0)), np.empty(0, int),
                      timeline, status, t_fail, mode, nfev, len(segments), (t, 0), "scipy", detail)
    grid = t_eval[t_eval <= t] if status != ST_OK else t_eval
    X, OUT, codes = _sample(model, d, segments, grid)
    win = (float(recent[0]), len(recent)) if recent else (t, 0)
    knots = np.concatenate([np.r_[s[2].ts, s[1]] if s[2] is not None else np.array([s[0], s[1]])
                            for s in segments]) if segments else np.empty(0)
    return RawRun(grid, X, OUT, codes, timeline, status, t, mode, nfev, len(segments), win, "scipy",
                  knots=np.unique(knots))


def _level_after(model, d, i, t, x, mode, direction, r):
    """The level guard i crosses after it fired at residual r: :func:`~gtsctl.simulation.hybrid.engine.level_after`."""
    g0 = model.guard(i, t, _tup(x), mode, d)
    nu = 0.0
    for k in range(len(x)):
        xk = x.copy()
        xk[k] = x[k] + 16.0 * EPS * abs(x[k])
        nu += abs(model.guard(i, t, _tup(xk), mode, d) - g0)
    return g0 + direction * nu if nu > 0.0 and abs(g0 - r) <= 4.0 * nu else 0.0


def _refine_event(model, d, mode, gi, sol, t_e, x_e, method, rtol, atol, level=0.0):
    """One Newton step on the guard along the solver's flow (not its interpolant).

    solve_ivp locates the root of g(t, sol(t)) on the step's dense output, whose error is
    larger than the step's own.  Here the state at t_e is recomputed by integrating from
    the last accepted step to exactly t_e, and t_e is corrected by -g / (dg/dt).
    Returns (t_e, x_e, nfev); the originals if the correction leaves the last step.
    """
    t_k, x_k = float(sol.t[-2]), sol.y[:, -2]
    if not t_e > t_k:
        return t_e, x_e, 0

    def rhs(tt, xx):
        return _full_field(model, tt, xx, mode, d)

    def g(tt, xx):
        return model.guard(gi, tt, _tup(xx), mode, d) - level

    r1 = solve_ivp(rhs, (t_k, t_e), x_k, method=method, rtol=rtol, atol=atol)
    x1 = r1.y[:, -1]
    g1 = g(t_e, x1)
    f1 = np.asarray(rhs(t_e, x1), dtype=float)
    h = 1e-7 * (t_e - t_k)
    gd = (g(t_e + h, x1 + h * f1) - g(t_e - h, x1 - h * f1)) / (2.0 * h)
    nfev = r1.nfev + 1
    if not (gd != 0.0 and math.isfinite(gd)):
        return t_e, x1, nfev
    dt = -g1 / gd
    if not abs(dt) < 0.5 * (t_e - t_k):
        return t_e, x1, nfev
    if dt == 0.0:
        return t_e, x1, nfev
    r2 = solve_ivp(rhs, (t_e, t_e + dt), x1, method=method, rtol=rtol, atol=atol)
    return float(t_e + dt), r2.y[:, -1], nfev + r2.nfev


def _sample(model, d, segments, grid):
    """States, outputs and mode codes on ``grid`` from the segments (later segment wins at a tie)."""
    n = grid.size
    X = np.empty((segments[0][3].size, n))
    OUT = np.empty((len(model.output_names), n))
    codes = np.empty(n, dtype=int)
    starts = np.array([s[0] for s in segments])
    idx = np.clip(np.searchsorted(starts, grid, side="right") - 1, 0, len(segments) - 1)
    for j in np.unique(idx):
        t0, t1, sol, xs, m = segments[j]
        sel = np.nonzero(idx == j)[0]
        tt = grid[sel]
        if sol is None:
            xx = np.repeat(xs[:, None], tt.size, axis=1)
        else:
            xx = sol(np.clip(tt, t0, t1))
            if xx.ndim == 1:
                xx = xx[:, None]
        X[:, sel] = xx
        codes[sel] = model.code(m, d)
        for s in sel:
            OUT[:, s] = model.outputs(grid[s], _tup(X[:, s]), m, d)
    return X, OUT, codes

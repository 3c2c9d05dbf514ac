"""Event-exact runs behind :class:`~gtsctl.simulation.fastpath.FastClosedLoop` and batches.

``FastClosedLoop.simulate()`` and :func:`~gtsctl.simulation.batch.run_batch` run the GTS
declaration (:mod:`gtsctl.models.hybrid_gts`) on the hybrid engine by default
(``engine='events'``): impacts, stiction and Filippov sliding are resolved exactly, on
the compiled back end when numba is there.  The state-decided integration of the loop's
right-hand side (``engine='ivp'``, what ``control.input_output_response`` does) stays
available; on a plant whose switches it cannot resolve it says so once, in one warning line
naming what it misses (:func:`unresolved_switch`).
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.models.fl_law import FL_SINGULAR
from gtsctl.simulation.hybrid.engine import ST_ABORTED, ST_BUDGET, ST_CHATTER, ST_DIVERGED, ST_OK, ST_STEP_TOO_SMALL
from gtsctl.simulation.status import run_failure_message
from gtsctl.errors import user_stacklevel
from gtsctl.vocabulary import retired
from gtsctl.simulation.hybrid.gts import GtsData, gts_config, gts_data, gts_model, resolve_backend, run_gts

__all__ = ["MAX_EVENT_RATE", "EVENT_BURST", "STATE_LIMIT", "unresolved_switch", "outer_loop_data",
           "OUTER_LOOP_INPUTS", "dense_trace"]
# The engine calls behind FastClosedLoop.simulate, run_batch and simulate() (simulate_exact,
# exact_chunk, simulate_state_decided, state_decided_chunk, _loop_data, exact_failure_message,
# warn_state_decided) are private: only the package calls them, through those public entry points.

MAX_EVENT_RATE = 1000.0
EVENT_BURST = 50
"""The chatter limit of the event engine: at most EVENT_BURST events in EVENT_BURST / MAX_EVENT_RATE s."""
STATE_LIMIT = sys.float_info.max
"""Only a non-finite state counts as divergence on the fast path (as for engine 'ivp')."""


OUTER_LOOP_INPUTS = ("r", "z1", "z2", "z3", "z4")
"""The inputs of a user's outer loop, in order: the reference and the FL coordinates (eq. 21);
its one output is v, the FL law's input (eq. 29's place)."""


def outer_loop_data(outer_loop, x0=None):
    """(A, B, C, D) and the initial state of a user's outer loop, a python-control ``StateSpace``.

    The engine takes a linear outer loop in place of eq. 29 as these four arrays, its inputs
    in the order of :data:`OUTER_LOOP_INPUTS`.  The built-in loop v = M r - k z (eq. 29) is
    ``ct.ss([], [], [], [[M, -k1, -k2, -k3, -k4]])``.

    Parameters
    ----------
    outer_loop : control.StateSpace
        Continuous time, inputs (r [rad], z1..z4 [rad, rad/s, rad/s^2, rad/s^3]) in that
        order (or named so, in any order: they are taken by name), one output v [rad/s^4].
    x0 : array_like, optional
        Its initial state (default zeros), one number per state.

    Returns
    -------
    (A, B, C, D) : tuple of ndarray
        Shapes (n, n), (n, 5), (1, n), (1, 5), inputs in the order r, z1..z4.
    xc0 : ndarray, shape (n,)
        The initial state.

    Raises
    ------
    GtsctlInputError
        Not a ``StateSpace``, discrete time, not 5 inputs and 1 output, non-finite entries,
        or an ``x0`` of the wrong size; the message names the value.

    See Also
    --------
    gtsctl.simulation.simulator.simulate : its ``outer_loop=`` argument.
    gtsctl.design.outer_loop.design_outer_loop : the gains of the built-in loop.

    Examples
    --------
    Poles -3 (fourfold): (s + 3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81 gives k = (81, 108, 54, 12)
    and M = 81 (eqs. 29-31, by hand).  Named inputs are put in the engine's order:

    >>> import control as ct
    >>> outer = ct.ss([], [], [], [[-81, -108, -54, -12, 81]], inputs=["z1", "z2", "z3", "z4", "r"], outputs=["v"])
    >>> (A, B, C, D), xc0 = outer_loop_data(outer)
    >>> D.tolist(), A.shape, xc0.size          # r first, then z1..z4; a static loop has no state
    ([[81.0, -81.0, -108.0, -54.0, -12.0]], (0, 0), 0)
    >>> integral = ct.ss([[0.0]], [[1.0, -1.0, 0, 0, 0]], [[0.5]], [[81, -81, -108, -54, -12]])  # + 0.5 int(r - z1)
    >>> outer_loop_data(integral, x0=[0.2])[1]
    array([0.2])
    """
    import control as ct

    if not isinstance(outer_loop, ct.StateSpace):
        raise GtsctlInputError(f"outer_loop is a {type(outer_loop).__name__}; it must be a control.StateSpace with inputs "
                               f"{', '.join(OUTER_LOOP_INPUTS)} and one output v")
    if not outer_loop.isctime():
        raise GtsctlInputError(f"outer_loop has dt = {outer_loop.dt!r}; it must be continuous-time (dt = 0)")
    if outer_loop.ninputs != 5 or outer_loop.noutputs != 1:
        raise GtsctlInputError(f"outer_loop has {outer_loop.ninputs} inputs and {outer_loop.noutputs} outputs; it must "
                               f"take ({', '.join(OUTER_LOOP_INPUTS)}) and give one output v")
    A, B, C, D = (np.array(m, dtype=float).reshape(shape) for m, shape in (
        (outer_loop.A, (outer_loop.nstates, outer_loop.nstates)), (outer_loop.B, (outer_loop.nstates, 5)),
        (outer_loop.C, (1, outer_loop.nstates)), (outer_loop.D, (1, 5))))
    labels = list(outer_loop.input_labels)
    if sorted(labels) == sorted(OUTER_LOOP_INPUTS):  # named inputs: take them by name
        order = [labels.index(n) for n in OUTER_LOOP_INPUTS]
        B, D = B[:, order], D[:, order]
    if not all(np.all(np.isfinite(m)) for m in (A, B, C, D)):
        raise GtsctlInputError("outer_loop has non-finite entries in its A, B, C or D matrix")
    n = A.shape[0]
    xc0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).ravel()
    if xc0.size != n or not np.all(np.isfinite(xc0)):
        raise GtsctlInputError(f"outer_loop_x0 = {np.asarray(x0).tolist()!r} must be {n} finite numbers (the outer "
                               "loop's states)")
    return (A, B, C, D), xc0


def unresolved_switch(plant: str, friction: str) -> str | None:
    """What the state-decided integration cannot resolve on this plant (None: nothing).

    ``engine='ivp'`` (and ``control.input_output_response``) decides the switches from the
    state at each solver step: on hybrid4 the impact needs a reset, on the physical plant
    with Stribeck friction the motor must be held at exactly omega_m = 0.  The event engine
    (``engine='events'``) resolves both; the fast path's warning quotes this text.

    Parameters
    ----------
    plant : str
        Plant name (``'smooth'``, ``'hybrid4'``, ``'physical'``).
    friction : str
        Friction name of the plant (``'stribeck'``, ``'two-line'``, ...).

    Returns
    -------
    str or None
        The switch it misses, in one phrase; None where it resolves every switch.

    See Also
    --------
    gtsctl.simulation.fastpath.FastClosedLoop.simulate : warns with it for ``engine='ivp'``.

    Examples
    --------
    >>> unresolved_switch("smooth", "two-line") is None       # smooth dead zone: no switch to miss
    True
    >>> unresolved_switch("hybrid4", "two-line").split(":")[0]
    'the impact'
    >>> unresolved_switch("physical", "stribeck").split(":")[0]
    'the sticking'
    """
    if plant == "hybrid4":
        return ("the impact: the gap closing gets no plastic-impact reset, so the closing speed persists in "
                "contact and q leaves the gap")
    if plant == "physical" and friction == "stribeck":
        return "the sticking: stiction is a Karnopp band |omega_m| <= v_stick instead of omega_m held at exactly 0"
    return None


def warn_state_decided(plant: str, friction: str, who: str) -> None:
    """One warning line if ``who`` runs the state-decided integration on a plant it cannot resolve."""
    what = unresolved_switch(plant, friction)
    if what is not None:
        warnings.warn(f"{who}: the state-decided integration cannot resolve {what}; engine='events' is exact",
                      UserWarning, stacklevel=user_stacklevel())  # the user's line, whatever the path


def _loop_data(loop, r: float, p=None, pd=None) -> GtsData:
    """The declaration's data for ``loop`` (a FastClosedLoop) with reference ``r`` [rad]."""
    c = gts_config(loop.plant, loop.friction, design=loop.design, r=r, tau_max=loop.tau_max,
                   sign_at_rest=loop.sign_at_rest)
    return GtsData(loop.params.vector() if p is None else p, loop.design_params.vector() if pd is None else pd, c)


def exact_failure_message(status: int, t_stop: float, rtol: float, atol: float, max_steps: int,
                          detail: str = "", backend: str = "numba", event_limits=None) -> str:
    """One line for an engine status, in the words of the fast path's messages (``event_limits``:
    the run's (rate, burst) of the chatter rule when not the default, e.g. widened for a record)."""

    if status == ST_BUDGET:
        return run_failure_message(ST_BUDGET, t_stop, rtol, atol, max_steps)
    if status == ST_ABORTED:
        return (f"wall-clock budget {detail} spent at t = {t_stop:.6g} s; raise it "
                "(gtsctl.simulation.hybrid.worker.engine_limits) or shorten the run")
    if status == ST_STEP_TOO_SMALL:
        if backend == "scipy":
            return f"scipy solve_ivp gave up after t = {t_stop:.6g} s: {detail}"
        return run_failure_message(ST_STEP_TOO_SMALL, t_stop, rtol, atol, max_steps)
    if status == ST_CHATTER:
        rate, burst = (MAX_EVENT_RATE, EVENT_BURST) if event_limits is None else event_limits
        widened = "" if event_limits is None else ", widened for the record's sample instants"
        return (f"chattering/Zeno: more than {burst} events within {burst / rate:g} s before "
                f"t = {t_stop:.9g} s (event limit of the exact engine{widened})")
    return run_failure_message(ST_DIVERGED, t_stop, rtol, atol, max_steps)


def simulate_exact(loop, x, t_eval, r, rtol, atol, max_steps, backend):
    """(raw run, back end, event timeline) of ``loop`` from x on t_eval, event-exact (the engine on
    ``backend``); :meth:`~gtsctl.simulation.fastpath.FastClosedLoop.simulate` makes the GtsResponse (so
    this module does not import the fast path: no circle, ``tests/test_layout.py``)."""
    kind = resolve_backend(backend)
    raw = run_gts(gts_model(loop.plant), _loop_data(loop, r), x, t_eval, float(t_eval[0]), float(t_eval[-1]),
                  backend=kind, method="RK45", rtol=rtol, atol=atol, max_nfev=6 * int(max_steps) + 2,
                  max_event_rate=MAX_EVENT_RATE, event_burst=EVENT_BURST, state_limit=STATE_LIMIT)
    if raw.status != ST_OK:
        raise GtsctlNumericalError(exact_failure_message(raw.status, raw.t_stop, rtol, atol, max_steps, raw.detail,
                                                         raw.backend))
    names = gts_model(loop.plant).guard_names
    events = tuple((t, old, new, names[g]) for t, old, new, g in raw.events)
    return raw, kind, events


def dense_trace(loop, x0, r: float, t_final: float, p, pd, rtol: float, atol: float, max_steps: int):
    """The dense solution of one event-exact run of ``loop``, read at :func:`~gtsctl.simulation.metrics.metric_grid`
    times on the engine's own steps: what ``simulate()`` judges its metrics on, for a batch run.

    The engine runs twice: once for its step ends and event times (the knots), once sampled
    on the metric grid of those knots (the steps do not depend on the output times, so both
    runs are the same solution, and the same as the batch kernel's run of that point).
    Nothing here depends on a caller's output grid.

    Parameters
    ----------
    loop : FastClosedLoop
        Plant kind, outer-loop design, torque limit, friction.
    x0 : array_like, shape (4,)
        Initial state [rad, rad/s, rad, rad/s].
    r : float
        Step reference [rad].
    t_final : float
        End of the run [s].
    p, pd : ParamVector
        Plant and controller-design parameters (``GearboxParams.vector()``).
    rtol, atol, max_steps
        As :func:`gtsctl.simulation.batch.run_batch` (the same budget, 6 max_steps + 2 evaluations).

    Returns
    -------
    DenseTrace

    Raises
    ------
    GtsctlNumericalError
        The run failed (the one line of the batch's message for that status).

    See Also
    --------
    gtsctl.simulation.metrics.peak_abs_torque, gtsctl.simulation.metrics.dense_settling_time

    Examples
    --------
    >>> from gtsctl.simulation.fastpath import FastClosedLoop
    >>> from gtsctl.simulation.metrics import peak_abs_torque
    >>> loop = FastClosedLoop("hybrid4")
    >>> v = loop.params.vector()
    >>> trace = dense_trace(loop, [2.0, 0.5, 10.0, 1.0], 2.0, 10.0, v, v, 1e-10, 1e-12, 100000)
    >>> round(peak_abs_torque(trace)[0], 3)            # issue 21: simulate() gives 1.539 N m
    1.539
    """
    from gtsctl.simulation.metrics import DenseTrace, metric_grid

    model = gts_model(loop.plant)
    data = _loop_data(loop, float(r), p, pd)
    x = np.ascontiguousarray(x0, dtype=float)
    kw = dict(backend="numba", method="RK45", rtol=rtol, atol=atol, max_nfev=6 * int(max_steps) + 2,
              max_event_rate=MAX_EVENT_RATE, event_burst=EVENT_BURST, state_limit=STATE_LIMIT)
    raw = run_gts(model, data, x, np.array([0.0, t_final]), 0.0, t_final, **kw)
    if raw.status == ST_OK:
        grid = metric_grid(raw.knots, 0.0, t_final)
        raw = run_gts(model, data, x, grid, 0.0, t_final, **kw)
    if raw.status != ST_OK:
        raise GtsctlNumericalError(exact_failure_message(raw.status, raw.t_stop, rtol, atol, max_steps, raw.detail,
                                                         raw.backend))
    return DenseTrace.from_run(raw)


def exact_chunk(task):
    """(X, OUT, stats, t_stop, dense) of a batch task, event-exact on the compiled engine.

    ``stats`` rows are [status, nfev, switch count, segments, event count]; status 0 ok,
    else an engine ``ST_*`` code.  ``dense`` is None, or with ``task.dense_metrics`` an (m, 3)
    array [max |tau| [N m], its time [s], 2 % settling time [s] (NaN: never)] read off the
    dense solution of the same run, as :func:`dense_trace` and :mod:`gtsctl.simulation.metrics`
    read them (NaN for a failed run).
    """
    from gtsctl.simulation.hybrid.compiled import compile_model
    from gtsctl.simulation.kernel_cache import ensure_compiled
    from gtsctl.simulation.metrics import MAX_METRIC_POINTS, SAMPLES_PER_STEP, SETTLING_BAND, SETTLING_MIN_DWELL

    K = compile_model(gts_model(task.loop.plant))
    data = _loop_data(task.loop, 0.0)
    rate, burst = MAX_EVENT_RATE, EVENT_BURST
    if task.table is not None:  # open loop from a record: its sample instants are events (tabulated.py)
        from gtsctl.simulation.tabulated import TabulatedInput

        data = gts_data(data.p, data.pd, gts_config(task.loop.plant, task.loop.friction, table=True), data.lc,
                        task.table)
        rate, burst = TabulatedInput(task.table[:, 0], task.table[:, 1]).event_limits(MAX_EVENT_RATE, EVENT_BURST,
                                                                                      float(task.table[0, 0]))
    per_step = SAMPLES_PER_STEP if task.dense_metrics else 0
    args = (np.ascontiguousarray(task.x0, dtype=float), task.t, np.ascontiguousarray(task.plant_rows, dtype=float),
            np.ascontiguousarray(task.design_rows, dtype=float), np.ascontiguousarray(task.r, dtype=float), data.c,
            data.aux,
            float(task.rtol), float(task.atol), np.inf, 6 * int(task.max_steps) + 2, rate, burst,
            STATE_LIMIT, True, np.zeros(3), per_step, MAX_METRIC_POINTS, SETTLING_BAND, SETTLING_MIN_DWELL)
    ensure_compiled(K.many, args, "event engine batch kernel")
    X, OUT, INFO, switches, DM = K.many(*args)
    stats = np.column_stack([INFO[:, 0], INFO[:, 1], switches, INFO[:, 2], INFO[:, 12]]).astype(np.int64)
    t_stop = INFO[:, 3].copy()
    for k in range(X.shape[0]):  # a failed run is NaN from its failure on (the engine stopped filling there)
        if stats[k, 0] != ST_OK:
            n = int(INFO[k, 5])
            X[k, :, n:] = np.nan
            OUT[k, :, n:] = np.nan
            OUT[k, 1, n:] = FL_SINGULAR  # what the law returns on a non-finite state (as engine 'ivp')
            OUT[k, 4, n:] = 0
    dense = None
    if task.dense_metrics:
        dense = DM[:, :3].copy()
        for k in np.flatnonzero((stats[:, 0] == ST_OK) & (DM[:, 3] == 0.0)):  # a thinned metric grid: two runs
            dense[k] = _dense_metrics_rerun(task, k)
    return X, OUT, stats, t_stop, dense


def _dense_metrics_rerun(task, k):
    """[peak |tau|, its time, settling time] of run k of ``task`` by :func:`dense_trace` (a run too long
    for the batch kernel's grid of SAMPLES_PER_STEP points per step: metric_grid thins it)."""
    from gtsctl.params import ParamVector
    from gtsctl.simulation.metrics import dense_settling_time, peak_abs_torque

    r = float(task.r[k])
    try:
        trace = dense_trace(task.loop, task.x0[k], r, float(task.t[-1]), ParamVector(*task.plant_rows[k]),
                            ParamVector(*task.design_rows[k]), task.rtol, task.atol, task.max_steps)
    except GtsctlNumericalError:
        return np.full(3, np.nan)
    peak, when = peak_abs_torque(trace)
    ts = dense_settling_time(trace, r)
    return np.array([peak, when, np.nan if ts is None else ts])


def _first_bad_torque(out) -> int:
    """Index of the first sample whose torque is not finite (the FL law broke down there), else -1."""
    bad = ~np.isfinite(out[0])
    return int(np.argmax(bad)) if bad.any() else -1


def simulate_state_decided(loop, x, t_eval, r, rtol, atol, max_steps, backend):
    """(RawRun, back end) of ``loop`` from x on t_eval, state-decided (``engine='ivp'``): the one-mode
    declaration of :mod:`gtsctl.simulation.hybrid.state_decided` on the engine of ``backend``
    (FastClosedLoop.simulate builds the GtsResponse: this module does not import fastpath)."""
    from gtsctl.simulation.hybrid.state_decided import STATE_DECIDED, loop_data

    kind = resolve_backend(backend)
    data, t0, t1, budget = loop_data(loop, r), float(t_eval[0]), float(t_eval[-1]), 6 * int(max_steps) + 2
    if kind == "numba":  # compiled (or loaded) here, so that the notice names the fast path, not the event engine
        from gtsctl.simulation.hybrid.compiled import compile_model
        from gtsctl.simulation.kernel_cache import ensure_compiled

        ensure_compiled(compile_model(STATE_DECIDED).run, (x, t_eval, t0, t1, data, float(rtol), float(atol), np.inf,
                                                           budget, MAX_EVENT_RATE, EVENT_BURST, STATE_LIMIT, False,
                                                           np.zeros(3)), "fast path")
    raw = run_gts(STATE_DECIDED, data, x, t_eval, t0, t1, backend=kind, method="RK45", rtol=rtol, atol=atol,
                  max_nfev=budget, max_event_rate=MAX_EVENT_RATE, event_burst=EVENT_BURST, state_limit=STATE_LIMIT,
                  refine=False)
    if raw.status != ST_OK:
        raise GtsctlNumericalError(exact_failure_message(raw.status, raw.t_stop, rtol, atol, max_steps, raw.detail,
                                                         raw.backend))
    k = _first_bad_torque(raw.out)
    if k >= 0:
        raise GtsctlNumericalError(exact_failure_message(ST_DIVERGED, float(t_eval[k]), rtol, atol, max_steps))
    return raw, kind


def state_decided_chunk(task):
    """(X, OUT, stats, t_stop) of a batch task, state-decided on the compiled engine.

    ``stats`` rows are [status, nfev, accepted steps, rejected steps]; status 0 ok, else an
    engine ``ST_*`` code (a non-finite torque on a sample: ST_DIVERGED at that time).
    """
    from gtsctl.simulation.hybrid.compiled import compile_model
    from gtsctl.simulation.hybrid.state_decided import STATE_DECIDED
    from gtsctl.simulation.kernel_cache import ensure_compiled

    K = compile_model(STATE_DECIDED)
    args = (np.ascontiguousarray(task.x0, dtype=float), task.t, np.ascontiguousarray(task.plant_rows, dtype=float),
            np.ascontiguousarray(task.design_rows, dtype=float), np.ascontiguousarray(task.r, dtype=float),
            task.loop.config(0.0), float(task.rtol), float(task.atol), 6 * int(task.max_steps) + 2, STATE_LIMIT,
            np.zeros(3))
    ensure_compiled(K.many, args, "fast path")
    X, OUT, INFO = K.many(*args)
    stats = np.column_stack([INFO[:, 0], INFO[:, 1], INFO[:, 10], INFO[:, 11]]).astype(np.int64)
    t_stop = INFO[:, 3].copy()
    for k in range(X.shape[0]):
        if stats[k, 0] == ST_OK:
            j = _first_bad_torque(OUT[k])
            if j >= 0:
                stats[k, 0], t_stop[k] = ST_DIVERGED, task.t[j]
        if stats[k, 0] != ST_OK:  # NaN from the failure on (the engine stopped filling there)
            n = int(INFO[k, 5])
            X[k, :, n:] = np.nan
            OUT[k, :, n:] = np.nan
            OUT[k, 1, n:] = FL_SINGULAR  # what the law returns on a non-finite state
            OUT[k, 4, n:] = 0
    return X, OUT, stats, t_stop
__getattr__ = retired(__name__)  # a retired name answers with its successor (docs/vocabulary.md)

"""The GTS declarations as :class:`HybridModel` objects, and running them on either back end.

:func:`gts_model` names the declaration of :mod:`gtsctl.models.hybrid_gts` for a plant
(the kernels are shared; only the guard names differ: the hybrid4 gap *closes*, the
physical dead zone has *corners*).  :func:`gts_config` and :func:`gts_data` build the
data the declaration reads, :func:`run_gts` runs one closed or open loop on the compiled back
end (``backend='numba'``) or on scipy (``'scipy'``) and :func:`failure_message` words how it
ended.  ``_gts_many``, the model's batch kernel (``HybridModel.many``), is the compiled loop
behind :func:`gtsctl.simulation.batch.run_batch`; it is private: it is reached only through
:func:`~gtsctl.simulation.hybrid.compiled.compile_model` (``.many``), and its arguments are the
batch module's arrays.

A debugging walk through one run (the same calls :func:`gtsctl.simulation.events.simulate_events`
makes): ``gts_model(plant)`` -> ``gts_config(...)`` -> ``gts_data(...)`` -> ``run_gts(...)``
(a :class:`~gtsctl.simulation.hybrid.model.RawRun`) -> ``failure_message(...)``.

Longer than 500 lines: the docstrings of that walk (each with its Parameters and a run that
checks a published number) are two thirds of it; the code is under 250 lines, one topic.
"""

from __future__ import annotations

import collections
import math
import warnings

import numpy as np

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.models import hybrid_gts as hg
from gtsctl.models.hybrid_gts import gts_torque  # a kernel: the batch kernel reads the output row's tau
from gtsctl.models.contracts import NO_AUX, NO_LINEAR, NO_TABLE, GtsConfig, GtsData
from gtsctl.models.dynamics import describe_mode
from gtsctl.models.registry import DEFAULT_ATOL, DEFAULT_RTOL, FRICTION_CODES, FRICTION_TWO_LINE, PLANT_CODES
from gtsctl.params import ParamVector
from gtsctl.simulation.hybrid.trouble import fl_law_problem
from gtsctl.simulation.hybrid.state_decided import param_row_vector  # a kernel: the ParamVector of a parameter row
from gtsctl.simulation.hybrid.dense_metrics import dense_peak_abs, dense_settling
from gtsctl.simulation.hybrid.engine import (ST_ABORTED, ST_BUDGET, ST_CHATTER, ST_DIVERGED, ST_OK, ST_STEP_TOO_SMALL,
                                             engine_dense)
from gtsctl.simulation.hybrid.stepper import state_tuple
from gtsctl.simulation.hybrid.model import HybridModel, RawRun
from gtsctl.validation import choice

__all__ = ["GTS_PLANTS", "SIGN_AT_REST", "NO_LINEAR", "NO_TABLE", "NO_AUX", "GtsConfig", "GtsData", "gts_model", "gts_config", "gts_data",
           "run_gts", "resolve_backend", "failure_message", "python_controller"]

GTS_PLANTS = PLANT_CODES
SIGN_AT_REST = {"zero": hg.SIGN_ZERO, "torque": hg.SIGN_TORQUE}
"""The FL law's sign(omega_m) with the motor held at omega_m = 0 (see hybrid_gts.SIGN_ZERO)."""


_GUARD_NAMES = {
    hg.G_MESH: "mesh torque reverses",
    hg.G_ZERO: "omega_m = 0",
    hg.G_LINE: "|omega_m| = v_sw",
    hg.G_JUMP: "friction jump appears",
    hg.G_BREAKAWAY: "breakaway (|A| = F_s)",
    hg.G_SLIP_UP: "slip + (Filippov exit)",
    hg.G_SLIP_DOWN: "slip - (Filippov exit)",
    hg.G_SAMPLE: "sample instant (tabulated input)",
}


def _names(right: str, left: str) -> tuple:
    names = dict(_GUARD_NAMES)
    names[hg.G_RIGHT] = right
    names[hg.G_LEFT] = left
    return tuple(names[i] for i in range(hg.N_GUARDS))


def _grid_size(knots, t0, t_final, per_step, max_points):
    """Size of ``metric_grid(knots, t0, t_final, per_step, max_points)`` if it keeps ``per_step``
    points per knot interval, else -1 (a run so long that the grid is thinned)."""
    nk = 1
    last = t0
    for i in range(knots.shape[0]):
        v = min(max(knots[i], t0), t_final)
        if v > last:
            nk += 1
            last = v
    if t_final > last:
        nk += 1
    if nk < 2 or (max_points - 1) // (nk - 1) < per_step:
        return -1
    return (nk - 1) * per_step + 1


def _solution_metrics(DS, n, knots, breaks, t0, t_final, r, d, per_step, max_points, band, min_dwell, DM, k):
    """DM[k] = [max |tau| [N m], its time [s], 2 % settling time [s] (NaN: never), 1] from the dense
    samples DS of :func:`~gtsctl.simulation.hybrid.engine.engine_dense` -- what
    :func:`gtsctl.simulation.exact.dense_trace` and the metrics of :mod:`gtsctl.simulation.metrics`
    give (``breaks``: the run's event times); DM[k, 3] = 0 (and NaN metrics) where the samples are
    not metric_grid's (a thinned grid)."""
    s = n + 2
    m = DS.shape[0] // s
    size = _grid_size(knots, t0, t_final, per_step, max_points)
    if size != m or m < 1 or DS[(m - 1) * s] != t_final:
        DM[k, 3] = 0.0
        return
    T = np.empty(m)
    E = np.empty(m)
    W = np.empty(m)
    TAU = np.empty(m)
    y = np.empty(n)
    for j in range(m):
        T[j] = DS[j * s]
        for i in range(n):
            y[i] = DS[j * s + 2 + i]
        E[j] = y[0] - r
        W[j] = y[1]
        TAU[j] = gts_torque(T[j], state_tuple(y), int(DS[j * s + 1]), d)[0]  # the output row's tau (gts_outputs)
    peak, t_peak = dense_peak_abs(T, TAU, breaks)
    DM[k, 0] = peak
    DM[k, 1] = t_peak
    DM[k, 2] = dense_settling(T, E, W, band, min_dwell, breaks)
    DM[k, 3] = 1.0


def _gts_many(X0, t_eval, PM, PD, R, c, aux, rtol, atol, max_step, max_nfev, max_event_rate, event_burst, state_limit,
              refine, ctl, per_step, max_points, band, min_dwell):
    """Serial batch: run k from X0[k] with plant parameters PM[k], design parameters PD[k]
    (rows in FIELDS order), reference R[k], linear controller and table in ``aux`` (X0 rows: plant and
    controller states).  Returns (Ys, OUTs, INFOs, switch counts, DMs); INFOs has 13 columns: the
    engine's 12 INFO slots, then the run's event count (rows of EV_META).  With ``per_step`` > 0
    the same run also samples its dense solution on metric_grid (``per_step``, ``max_points``) and
    DMs[k] is [max |tau| [N m], its time [s], settling time [s] in ``band`` with ``min_dwell``
    (NaN: never), 1 if computed] (:func:`_solution_metrics`; NaN and 0 for a failed or thinned run)."""
    N = X0.shape[0]
    nt = t_eval.shape[0]
    Ys = np.empty((N, X0.shape[1], nt))
    OUTs = np.empty((N, hg.N_OUTPUTS, nt))
    INFOs = np.zeros((N, 13))  # the engine's INFO (12), then the run's event count
    switches = np.zeros(N, dtype=np.int64)
    DMs = np.empty((N, 4))
    DMs.fill(np.nan)
    for k in range(N):
        ck = GtsConfig(c.plant, c.friction, c.ctrl, c.tau0, R[k], c.k1, c.k2, c.k3, c.k4, c.M, c.tau_max,
                       c.sliding, c.sign_at_rest)
        d = GtsData(param_row_vector(PM[k]), param_row_vector(PD[k]), ck, aux)
        Y, OUT, CODES, EV_T, EV_META, INFO, KNOTS, DS = engine_dense(X0[k], t_eval, t_eval[0], t_eval[nt - 1], d, rtol,
                                                                     atol, max_step, max_nfev, max_event_rate,
                                                                     event_burst, state_limit, refine, ctl, per_step)
        for i in range(Y.shape[0]):  # loops, not slice assignments: no formatted shape error to compile
            for j in range(nt):
                Ys[k, i, j] = Y[i, j]
        for i in range(OUT.shape[0]):
            for j in range(nt):
                OUTs[k, i, j] = OUT[i, j]
        for i in range(12):
            INFOs[k, i] = INFO[i]
        INFOs[k, 12] = EV_META.shape[0]
        n = 0
        for j in range(EV_META.shape[0]):
            if EV_META[j, 0] != EV_META[j, 1]:
                n += 1
        switches[k] = n
        DMs[k, 3] = 0.0
        if per_step > 0 and INFO[0] == ST_OK:
            _solution_metrics(DS, X0.shape[1], KNOTS, EV_T, t_eval[0], t_eval[nt - 1], R[k], d, per_step, max_points, band,
                              min_dwell, DMs, k)
    return Ys, OUTs, INFOs, switches, DMs


_MODELS = {
    plant: HybridModel(
        name=plant, initial=hg.gts_initial, field=hg.gts_field, cfield=hg.gts_controller_field, direction=hg.gts_direction, guard=hg.gts_guard,
        transition=hg.gts_transition, code=hg.gts_code, outputs=hg.gts_outputs,
        guard_names=(_names("gap closes (q = alpha_r)", "gap closes (q = -alpha_l)") if plant == "hybrid4"
                     else _names("corner q = alpha_r", "corner q = -alpha_l")),
        output_names=hg.OUTPUT_NAMES, mode_name=hg.mode_name, many=_gts_many, knot=hg.gts_knot)
    for plant in GTS_PLANTS
}


def gts_model(plant: str) -> HybridModel:
    """The declaration of ``plant``: one set of kernels, the plant's guard names.

    All three plants share the kernels of :mod:`gtsctl.models.hybrid_gts` (the plant code in
    :class:`GtsConfig` selects the equations); only the names of guards 0 and 1 differ: the
    hybrid4 gap *closes*, the physical dead zone has *corners*.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
        Plant name (:data:`GTS_PLANTS`).

    Returns
    -------
    HybridModel
        The shared declaration, with ``many`` the compiled batch kernel.

    Raises
    ------
    GtsctlInputError
        For an unknown plant name.

    See Also
    --------
    gtsctl.simulation.hybrid.model.HybridModel : what a declaration holds.
    run_gts : runs it.

    Examples
    --------
    >>> m = gts_model("hybrid4")
    >>> m.n_guards, m.guard_names[0]          # hybrid_gts.N_GUARDS; guard G_RIGHT, q - alpha_r
    (10, 'gap closes (q = alpha_r)')
    >>> gts_model("physical").guard_names[0], gts_model("physical").field is m.field
    ('corner q = alpha_r', True)
    >>> gts_model("rigid")
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: plant = 'rigid'; choose one of smooth, hybrid4, physical
    """
    choice("plant", plant, GTS_PLANTS)
    return _MODELS[plant]


def gts_config(plant: str, friction: str, *, tau0: float = 0.0, design=None, r: float = 0.0,
               tau_max: float = math.inf, sliding: str = "stick", sign_at_rest: str = "zero",
               linear: str | None = None, table: bool = False) -> GtsConfig:
    """The :class:`GtsConfig` of a plant and its controller, by name.

    Open loop (constant ``tau0``) if ``design`` is None, else the FL law with the outer loop
    ``design`` (k, M of eq. 29) and reference ``r``; ``linear`` hands the torque or the outer
    loop to the linear controller of :class:`GtsData` instead.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
        Plant name.
    friction : {'viscous', 'stribeck', 'two-line'}
        Motor friction of the physical plant (hybrid4 and smooth always use 'two-line').
    tau0 : float
        Constant motor torque [N m] (open loop).
    design : object with ``k`` (4 gains) and ``M``, optional
        Outer-loop design, e.g. :func:`gtsctl.design_outer_loop` or
        :func:`gtsctl.simulation.events.fl_feedback`.
    r : float
        Constant reference for theta_l [rad].
    tau_max : float
        Torque limit [N m] (``inf``: none).
    sliding : {'stick', 'cross'}
        'cross': never hold the motor in Filippov sliding (a diagnostic).
    sign_at_rest : {'zero', 'torque'}
        The FL law's sign(omega_m) with the motor held at 0 (:data:`SIGN_AT_REST`).
    linear : {None, 'torque', 'fl'}
        'torque': the torque is the data's linear controller on (r, x1..x4) (e.g. a PID);
        'fl': the FL law with the data's linear outer loop on (r, z1..z4).
    table : bool
        The torque is the data's table (``CTRL_TABLE``: a measured record, open loop).

    Returns
    -------
    GtsConfig

    Raises
    ------
    GtsctlInputError
        For an unknown ``linear`` or ``sign_at_rest``.

    See Also
    --------
    gts_data : adds the parameters.
    GtsConfig : the fields.

    Examples
    --------
    >>> c = gts_config("physical", "stribeck", tau0=0.5)
    >>> c.ctrl, c.tau0, c.friction    # CTRL_CONSTANT = 0; FRICTION_CODES['stribeck'] = 1
    (0, 0.5, 1)
    >>> gts_config("smooth", "viscous", linear="pid")
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: linear = 'pid'; choose 'torque', 'fl' or None
    """
    if table:
        ctrl, k, M = hg.CTRL_TABLE, (0.0, 0.0, 0.0, 0.0), 0.0
    elif linear == "torque":
        ctrl, k, M = hg.CTRL_LINEAR, (0.0, 0.0, 0.0, 0.0), 0.0
    elif linear == "fl":
        ctrl, k, M = hg.CTRL_FL_LINEAR, (0.0, 0.0, 0.0, 0.0), 0.0
    elif linear is not None:
        raise GtsctlInputError(f"linear = {linear!r}; choose 'torque', 'fl' or None")
    elif design is None:
        ctrl, k, M = hg.CTRL_CONSTANT, (0.0, 0.0, 0.0, 0.0), 0.0
    else:
        ctrl, k, M = hg.CTRL_FL, tuple(float(v) for v in design.k), float(design.M)
    fr = FRICTION_CODES[friction] if plant == "physical" else FRICTION_TWO_LINE
    choice("sign_at_rest", sign_at_rest, SIGN_AT_REST)
    return GtsConfig(GTS_PLANTS[plant], fr, ctrl, float(tau0), float(r), k[0], k[1], k[2], k[3], M,
                     float(tau_max), hg.SLIDE_CROSS if sliding == "cross" else hg.SLIDE_STICK,
                     SIGN_AT_REST[sign_at_rest])


def gts_data(p, pd, c, lc=NO_LINEAR, tab=NO_TABLE) -> GtsData:
    """:class:`GtsData` from parameter vectors, a config, a linear controller (A, B, C, D) and a table.

    Parameters
    ----------
    p, pd : ParamVector
        Plant parameters and the parameters the FL law is designed on
        (:meth:`gtsctl.params.GearboxParams.vector`).
    c : GtsConfig
        The loop (:func:`gts_config`).
    lc : tuple of 4 array_like, optional
        Linear controller (A, B, C, D), see :class:`GtsData`.
    tab : array_like, shape (n, 3), optional
        Tabulated torque (t_k, tau_k, s_k) of ``CTRL_TABLE``, see :class:`GtsData`.
        Both are packed into the one buffer ``aux`` (what the compiled engine takes).

    Returns
    -------
    GtsData

    See Also
    --------
    GtsData, gts_config, run_gts

    Examples
    --------
    A PID on theta_l as (A, B, C, D) with inputs (r, x1..x4): one integrator state
    (the PID loop of :mod:`gtsctl.limit_cycles.pid_loop` builds these for you):

    >>> from gtsctl.params import TABLE1
    >>> pid = ([[0]], [[1, -1, 0, 0, 0]], [[0.2]], [[1, -1, -0.02, 0, 0]])  # ki = 0.2; kp = 1, kd = 0.02
    >>> d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("physical", "viscous", linear="torque"), pid)
    >>> [(m.dtype.name, m.shape) for m in d.lc]
    [('float64', (1, 1)), ('float64', (1, 5)), ('float64', (1, 1)), ('float64', (1, 5))]
    """
    return GtsData(p, pd, c, hg.data_buffer(lc, tab))


def resolve_backend(requested: str) -> str:
    """The back end a request runs on: 'numba' or 'scipy'.

    'auto' is numba if installed, else scipy with one warning; 'numba' without numba is an
    error.  Shares the "numba is missing" state of :mod:`gtsctl.simulation.compile` (one
    warning per process for both paths).

    Parameters
    ----------
    requested : {'auto', 'numba', 'scipy'}
        The back end asked for.

    Returns
    -------
    str
        'numba' or 'scipy'.

    Raises
    ------
    GtsctlInputError
        For another name, or 'numba' without numba installed.

    See Also
    --------
    gtsctl.simulation.compile.numba_available, run_gts

    Examples
    --------
    >>> from gtsctl.simulation.compile import numba_available
    >>> resolve_backend("scipy"), resolve_backend("auto") == ("numba" if numba_available() else "scipy")
    ('scipy', True)
    >>> resolve_backend("gpu")
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: backend = 'gpu'; choose 'auto', 'numba' or 'scipy'
    """
    from gtsctl.simulation import compile as _compile

    if requested not in ("auto", "numba", "scipy"):
        raise GtsctlInputError(f"backend = {requested!r}; choose 'auto', 'numba' or 'scipy'")
    if requested == "scipy":
        return "scipy"
    missing, first = _compile.numba_missing()
    if first:
        if requested == "auto":
            warnings.warn("numba is not installed: gtsctl's compiled paths (the event engine, the fast path) fall "
                          "back to scipy solve_ivp, tens to hundreds of times slower (gtsctl bench measures it); "
                          "install it with pip install 'gtsctl[fast]'",
                          UserWarning, stacklevel=3)
    if missing:
        if requested == "numba":
            raise GtsctlInputError("backend = 'numba' but numba is not installed (pip install 'gtsctl[fast]')")
        return "scipy"
    return "numba"


def run_gts(model: HybridModel, d, x0, t_eval, t0: float, t_final: float, *, backend: str, method: str = "RK45",
            rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, max_step: float = math.inf, max_nfev: int = 10**6,
            max_event_rate: float = 1000.0, event_burst: int = 50, state_limit: float = 1e8,
            refine: bool = True) -> RawRun:
    """Run ``model`` with data ``d`` on ``backend`` ('numba': compiled RK45; 'scipy': solve_ivp ``method``).

    The compiled run goes through :func:`~gtsctl.simulation.hybrid.worker.call_interruptible`
    (Ctrl-C stops it at once) with the wall-clock budget and progress callback of
    :func:`~gtsctl.simulation.hybrid.worker.engine_limits`; a spent budget is status
    ST_ABORTED with ``detail`` naming it.  Nothing is raised for a failed run: the status
    says how it ended and :func:`failure_message` words it.

    Parameters
    ----------
    model : HybridModel
        The declaration (:func:`gts_model`; the scipy back end also takes a
        :meth:`~gtsctl.simulation.hybrid.model.HybridModel.rebound` copy).
    d : GtsData
        What the declaration reads (:func:`gts_data`).
    x0 : array_like, shape (n,)
        Initial state theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], then
        the linear controller's states.
    t_eval : array_like, shape (n_t,)
        Sorted output times in [t0, t_final] [s].
    t0, t_final : float
        Start and end time [s].
    backend : {'numba', 'scipy'}
        The compiled engine or :func:`~gtsctl.simulation.hybrid.scipy_backend.run_scipy`
        (see :func:`resolve_backend`).
    method : str
        ``solve_ivp`` method of the scipy back end (the compiled engine is RK45).
    rtol, atol : float
        Integration tolerances (atol in the state units [rad, rad/s]).
    max_step : float
        Largest step [s].
    max_nfev : int
        Budget of right-hand-side evaluations (status 'budget' past it).
    max_event_rate : float
        With ``event_burst``: more than ``event_burst`` events within
        ``event_burst / max_event_rate`` seconds is chattering [1/s].
    event_burst : int
        See ``max_event_rate``.
    state_limit : float
        A state beyond it [rad, rad/s] (or a non-finite field) is status 'diverged'.
    refine : bool
        One Newton step on each event time along the flow.

    Returns
    -------
    RawRun
        Samples, timeline and status (:class:`~gtsctl.simulation.hybrid.model.RawRun`).

    Raises
    ------
    KeyboardInterrupt
        A compiled run stopped by SIGINT/SIGTERM.

    See Also
    --------
    gtsctl.simulation.events.simulate_events : the front end (checked input, a result object).
    failure_message : the one line of a status.

    Examples
    --------
    The paper's scenario (Sec. 5: x0 = (2, 0.5, 10, 1), r = 2 rad, poles -3) on hybrid4,
    compiled:

    >>> import numpy as np
    >>> from gtsctl.design.outer_loop import design_outer_loop
    >>> from gtsctl.params import TABLE1
    >>> model = gts_model("hybrid4")
    >>> d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("hybrid4", "two-line",
    ...              design=design_outer_loop(-3.0), r=2.0))
    >>> raw = run_gts(model, d, [2.0, 0.5, 10.0, 1.0], np.linspace(0.0, 10.0, 11), 0.0, 10.0, backend="numba")
    >>> raw.status, raw.x.shape, raw.out.shape         # 0 = 'ok'; 4 states, 9 outputs, 11 times
    (0, (4, 11), (9, 11))
    >>> sum(old != new for _, old, new, _ in raw.events)   # README: 4 switches
    4
    >>> round(float(raw.x[0, -1]), 6)                  # README: theta_l(10 s) = 1.998579 rad
    1.998579
    """
    if backend == "scipy":
        from gtsctl.simulation.hybrid.scipy_backend import run_scipy

        return run_scipy(model, d, x0, t_eval, t0, t_final, method=method, rtol=rtol, atol=atol, max_step=max_step,
                         max_nfev=max_nfev, max_event_rate=max_event_rate, event_burst=event_burst,
                         state_limit=state_limit, refine=refine)
    from gtsctl.simulation.hybrid.compiled import compile_model
    from gtsctl.simulation.hybrid.worker import ABORT_INTERRUPT, call_interruptible, current_limits, new_control

    K = compile_model(model)
    ctl = new_control()
    wall, progress = current_limits()
    args = (np.ascontiguousarray(x0, dtype=float), np.ascontiguousarray(t_eval, dtype=float), float(t0),
            float(t_final), d, float(rtol), float(atol), float(max_step), int(max_nfev), float(max_event_rate),
            int(event_burst), float(state_limit), bool(refine), ctl)
    Y, OUT, CODES, EV_T, EV_META, INFO, KNOTS = call_interruptible(K.run, args, ctl, wall, progress)
    n = int(INFO[5])
    events = [(float(EV_T[j]), int(EV_META[j, 0]), int(EV_META[j, 1]), int(EV_META[j, 2]))
              for j in range(EV_T.shape[0])]
    status = int(INFO[0])
    if status == ST_ABORTED and ctl[0] == ABORT_INTERRUPT:  # stopped by SIGINT/SIGTERM, whose handler did not raise
        raise KeyboardInterrupt("gtsctl: compiled engine run interrupted")
    detail = f"max_wall_time = {wall:g} s" if status == ST_ABORTED else ""
    return RawRun(np.asarray(t_eval)[:n], Y[:, :n], OUT[:, :n], CODES[:n], events, status, float(INFO[3]),
                  int(INFO[4]), int(INFO[1]), int(INFO[2]), (float(INFO[8]), int(INFO[9])), "numba",
                  steps=(int(INFO[10]), int(INFO[11])), knots=np.asarray(KNOTS, dtype=float), detail=detail)


def python_controller(fn):
    """A Python callback tau = fn(t, x) in the place of the declaration's controller kernel.

    Parameters
    ----------
    fn : callable
        ``fn(t, x) -> tau``: time [s], the plant's 4 states as an ndarray [rad, rad/s],
        motor torque [N m].

    Returns
    -------
    callable
        ``gts_controller_torque(t, x, d) -> (tau, fl_status)`` with fl_status 0, the signature of
        :func:`gtsctl.models.hybrid_gts.gts_controller_torque`; plug it in with
        ``model.rebound(gts_controller_torque=...)`` (plain Python: the scipy back end only).

    Raises
    ------
    GtsctlNumericalError
        From the returned function, when ``fn`` returns a value that is not finite.

    See Also
    --------
    gtsctl.simulation.hybrid.model.HybridModel.rebound
    gtsctl.simulation.events.simulate_events : takes such a callback as ``controller``.

    Examples
    --------
    >>> import numpy as np
    >>> damper = python_controller(lambda t, x: -2.0 * x[3])   # tau = -2 omega_m
    >>> damper(0.0, (0.0, 0.0, 0.0, 1.5, np.zeros(0)), None)   # -2 * 1.5 N m, status 0
    (-3.0, 0)
    >>> model = gts_model("physical").rebound(gts_controller_torque=damper)
    >>> model.many is None                                      # a plain-Python copy
    True
    """
    def gts_controller_torque(t, x, d):
        tau = float(fn(t, np.array(x[:4], dtype=float)))
        if not math.isfinite(tau):
            raise GtsctlNumericalError(f"controller returned tau = {tau!r} at t = {t!r} s")
        return tau, 0
    return gts_controller_torque


def failure_message(raw, model, d, nfev_limit: int, state_limit: float, max_event_rate: float,
                    event_burst: int) -> str:
    """One line on how a back end's run of ``model`` with data ``d`` ended.

    Parameters
    ----------
    raw : RawRun
        The run (:func:`run_gts`).
    model : HybridModel
        Its declaration (guard and mode names).
    d : GtsData
        Its data.
    nfev_limit : int
        The evaluation budget the run had (``max_nfev``).
    state_limit : float
        Its state limit [rad, rad/s].
    max_event_rate : float
        Its chatter rule's event rate [1/s].
    event_burst : int
        Its chatter rule's burst.

    Returns
    -------
    str
        One line per status (:data:`~gtsctl.simulation.hybrid.model.STATUS_NAMES`): where it
        stopped (time, mode), why, and what to change.

    See Also
    --------
    run_gts
    gtsctl.simulation.events.simulate_events : raises it as ``GtsctlNumericalError``.

    Examples
    --------
    A free motor closing the gap (the ``simulate_events`` example: Table 1 gap, q starts at
    -0.0005 rad with omega_m = 0.3 rad/s), once to the end and once on a
    budget of 20, spent in contact, just after the corner at t = 5.13 ms:

    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> model = gts_model("physical")
    >>> d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("physical", "viscous"))
    >>> x0, t = [0.0, 0.0, -0.0005, 0.3], np.linspace(0.0, 0.01, 11)
    >>> raw = run_gts(model, d, x0, t, 0.0, 0.01, backend="scipy")
    >>> failure_message(raw, model, d, 10**6, 1e8, 1000.0, 50)
    'reached t_final = 0.01 s'
    >>> raw = run_gts(model, d, x0, t, 0.0, 0.01, backend="scipy", max_nfev=20)
    >>> print(failure_message(raw, model, d, 20, 1e8, 1000.0, 50))  # doctest: +ELLIPSIS
    solver crawling: 20 right-hand-side evaluations used before t_final, in mode 'contact, low speed' after t = 0.005129... s; a discontinuity that is no guard (e.g. inside the controller) or a stiff segment; raise max_nfev to insist
    """
    where = f"in mode {describe_mode(model.code(raw.mode, d))!r}"
    if raw.status == ST_OK:
        return f"reached t_final = {raw.t[-1]:g} s" if raw.t.size else "reached t_final"
    if raw.status == ST_CHATTER:
        t0, n = raw.window
        window = event_burst / max_event_rate
        names = collections.Counter(model.guard_names[e[3]] for e in raw.events[-event_burst:])
        return (f"chattering/Zeno: {n} events within {raw.t_stop - t0:.3g} s before t = {raw.t_stop:.9g} s "
                f"(limit {event_burst} per {window:g} s; max_event_rate = {max_event_rate:g}/s); guards: "
                + ", ".join(f"{k} x{v}" for k, v in names.most_common()))
    if raw.status == ST_DIVERGED:
        if d.c.ctrl in (hg.CTRL_FL, hg.CTRL_FL_LINEAR):  # name the cause where the FL law is (issue 21)
            exact = raw.t.size and raw.t[-1] == raw.t_stop  # the stop state is a sample (e.g. at t = 0)
            why = fl_law_problem(ParamVector(*map(float, d.pd)), raw.x[:4, -1] if exact else None)
            if why:
                return f"{why} (the run stopped at t = {raw.t_stop:.6g} s, {where}: the derivative is not finite)"
        x = f": x = {raw.detail}" if raw.detail else ""
        return (f"the state diverged at t = {raw.t_stop:.6g} s{x} is not finite or beyond {state_limit:g} (or its "
                f"derivative is not finite: e.g. an overflow, or the FL law singular), {where}")
    if raw.status == ST_BUDGET:
        return (f"solver crawling: {nfev_limit} right-hand-side evaluations used before t_final, {where} after "
                f"t = {raw.t_stop:.9g} s; a discontinuity that is no guard (e.g. inside the controller) or a stiff "
                "segment; raise max_nfev to insist")
    if raw.status == ST_ABORTED:
        return (f"wall-clock budget {raw.detail} spent at t = {raw.t_stop:.6g} s of the run, {where}; raise it "
                "(SolverOptions(max_wall_time=...), gtsctl.simulation.hybrid.worker.engine_limits) or shorten t_final")
    if raw.status == ST_STEP_TOO_SMALL:
        why = f": {raw.detail}" if raw.detail else ": the step size underflowed (10 ulp of t)"
        return f"solver failed at t = {raw.t_stop:.9g} s {where}{why}"
    return f"bad initial state (status {raw.status})"

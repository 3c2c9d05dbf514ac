"""Simulate a GTS plant, open loop or closed by the FL law; summarize, plot, export.

:func:`simulate` runs the loop on the event engine (engine 'events', the default) or builds
the loop of :mod:`gtsctl.systems.closed_loop` and integrates it with
``control.input_output_response`` (engine 'ivp'); it returns the one time result,
:class:`~gtsctl.simulation.response.GtsResponse` (a ``control.TimeResponseData``: the
sampled signals, the events, and the metrics -- settling time, steady-state error, maximum
torque, mode switches).  Only engine 'ivp' imports python-control.

Engines (``engine=``; the integrator is ``SolverOptions.method``):

* ``'ivp'``: one ``input_output_response`` run of the loop as built.  Switches are
  counted on the output grid (a lower bound), and hybrid4 gets no impact reset.
* ``'events'`` (default): the event-driven simulation of :mod:`gtsctl.simulation.events`: modes
  are discrete states, guards are located by root finding, hybrid4 gets its plastic
  impact at the gap closing, stiction and Filippov sliding are stuck modes.  Its switch
  count is exact (independent of the output grid); ``summary()`` says which one it
  reports.  ``q`` and ``T_mesh`` are the engine's, in each sample's frozen mode.  Filippov
  sliding on omega_m = 0 (the former ``'sliding'`` method) is one of its stuck modes.  A
  user's own outer loop (``outer_loop=``, a python-control ``StateSpace``) runs here only.

Numerical trouble is never returned as a result: a solver failure, a non-finite or
exploding state, and a run that exceeds its budget of right-hand-side evaluations or
wall-clock time (the symptom of chattering) raise :class:`GtsctlNumericalError` with a
diagnosis.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Sequence

import numpy as np

from gtsctl.design.outer_loop import normalize_poles
from gtsctl.simulation.response import GtsResponse, sampled_switches, time_response
from gtsctl.models.scenario import PAPER_POLES, PAPER_REFERENCE, PAPER_T_FINAL, PAPER_X0
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.params import TABLE1, GearboxParams
from gtsctl.vocabulary import new_form, retired
from gtsctl.validation import choice, instance, integer, output_times, plant_friction, real_scalar, real_vector
from gtsctl.simulation.metrics import DenseTrace, metric_grid
from gtsctl.models.registry import CONTROLLERS, DEFAULT_ATOL, DEFAULT_RTOL, ENGINES, FRICTION_MODELS, PLANT_KINDS, STATE_NAMES

__all__ = [
    "SolverOptions",
    "simulate",
]

CHATTER_MIN_FLIPS = 2000
CHATTER_FRACTION = 0.2
"""A run is stopped as chattering once omega_m has changed sign at least CHATTER_MIN_FLIPS
times between successive right-hand-side evaluations, and in more than CHATTER_FRACTION of
them (a regular run crosses omega_m = 0 a handful of times in thousands of evaluations)."""
from gtsctl.models.dynamics import STATE_LIMIT  # noqa: E402  (|state| above it counts as divergence)


@dataclasses.dataclass(frozen=True)
class SolverOptions:
    """ODE solver settings and the budget that bounds a run.

    Attributes
    ----------
    method : str
        The integrator: a ``scipy.integrate.solve_ivp`` method ('RK45', 'LSODA', 'DOP853', ...)
        (``integrator`` before).
    rtol, atol : float
        Relative and absolute tolerances.
    max_step : float
        Largest step [s] (``inf``: solver's choice).
    max_nfev : int
        Budget of right-hand-side evaluations; a run that needs more is stopped and
        reported (chattering makes a solver crawl).
    max_wall_time : float
        Wall-clock budget [s], a second guard against a crawling solver (engine 'ivp'; and
        the compiled engine of engine 'events', each of its calls, compilation excluded).

    Raises
    ------
    GtsctlTypeError
        A value that is not a number (``rtol='1e-8'``, ``max_wall_time=True``; bools are not
        numbers here).
    GtsctlInputError
        A number out of range (not > 0, NaN; inf only for ``max_step`` and ``max_wall_time``).

    See Also
    --------
    simulate : its ``solver`` argument.

    Examples
    --------
    >>> opts = SolverOptions(rtol=1e-8, atol=1e-10)
    >>> opts.method, opts.rtol, SolverOptions().rtol     # the default: DEFAULT_RTOL, as every entry point
    ('RK45', 1e-08, 1e-10)
    """

    method: str = "RK45"
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    max_step: float = math.inf
    max_nfev: int = 100_000
    max_wall_time: float = 120.0

    def __post_init__(self) -> None:
        # numbers are Python or numpy reals; a string or a bool is a type error (GtsctlTypeError),
        # not "must be > 0" and not 1 s (issue 21); max_step and max_wall_time may be inf (no bound)
        for name in ("rtol", "atol", "max_step", "max_wall_time"):
            value = real_scalar(f"solver option {name}", getattr(self, name), positive=True,
                                allow_inf=name in ("max_step", "max_wall_time"))
            object.__setattr__(self, name, value)
        object.__setattr__(self, "max_nfev", integer("solver option max_nfev", self.max_nfev, minimum=1))

    def solve_ivp_kwargs(self) -> dict:
        """Keywords for ``solve_ivp`` (through ``input_output_response``)."""
        kw = {"method": self.method, "rtol": self.rtol, "atol": self.atol}
        if math.isfinite(self.max_step):
            kw["max_step"] = self.max_step
        return kw


SolverOptions.__init__ = new_form(  # type: ignore[method-assign]  (the old keywords, for one release)
    "SolverOptions(method=..., rtol=..., atol=..., max_step=..., max_nfev=..., max_wall_time=...)",
    renamed={"integrator": "method", "max_rhs_evals": "max_nfev"})(SolverOptions.__init__)


# ----------------------------------------------------------------------------------------
# integration
# ----------------------------------------------------------------------------------------
class _BudgetExceeded(Exception):
    """Raised inside the right-hand side to stop a run that exceeds its budget."""


class _Monitor:
    """Counts right-hand-side evaluations, watches the state, enforces the budget."""

    def __init__(self, options: SolverOptions):
        self.options = options
        self.evals = 0
        self.start = time.perf_counter()
        self.sign_changes = 0
        self.last_sign = 0.0
        self.t_reached = -math.inf
        self.reason = ""

    def check(self, t: float, x: np.ndarray) -> None:
        self.evals += 1
        self.t_reached = max(self.t_reached, float(t))
        if not np.all(np.isfinite(x)) or np.max(np.abs(x)) > STATE_LIMIT:
            self.reason = f"state {np.asarray(x).tolist()} at t = {t:.6g} s is not finite or beyond {STATE_LIMIT:g}"
            raise _BudgetExceeded
        s = math.copysign(1.0, x[3]) if x[3] != 0.0 else 0.0
        if s != 0.0 and self.last_sign != 0.0 and s != self.last_sign:
            self.sign_changes += 1
        if s != 0.0:
            self.last_sign = s
        if self.sign_changes >= CHATTER_MIN_FLIPS and self.sign_changes > CHATTER_FRACTION * self.evals:
            self.reason = f"{self.evals} right-hand-side evaluations"
            raise _BudgetExceeded
        if self.evals > self.options.max_nfev:
            self.reason = f"more than {self.options.max_nfev} right-hand-side evaluations"
            raise _BudgetExceeded
        if self.evals % 256 == 0 and time.perf_counter() - self.start > self.options.max_wall_time:
            self.reason = f"more than {self.options.max_wall_time:g} s of wall-clock time"
            raise _BudgetExceeded

    def wall_time(self) -> float:
        return time.perf_counter() - self.start

    def error(self, context: str) -> GtsctlNumericalError:
        if self.reason.startswith("state"):
            return GtsctlNumericalError(f"{context}: the state diverged: {self.reason}")
        diagnosis = ""
        if self.sign_changes >= CHATTER_MIN_FLIPS // 20:
            diagnosis = (
                f" in which omega_m changed sign {self.sign_changes} times: the solver is chattering on "
                f"sign(omega_m) at omega_m = 0 (a torque below breakaway makes the motor stick); "
                f"engine='events' holds it there exactly"
            )
        return GtsctlNumericalError(
            f"{context}: stopped at t = {self.t_reached:.6g} s after {self.reason}{diagnosis}"
        )


def _monitored(sys, monitor: _Monitor):
    """``sys`` (a ``control.InterconnectedSystem``) wrapped so that each right-hand-side call is monitored."""
    import control as ct

    def updfcn(t, x, u, prm):
        monitor.check(t, x)
        return sys.dynamics(t, x, u)

    def outfcn(t, x, u, prm):
        return sys.output(t, x, u)

    return ct.nlsys(updfcn, outfcn, inputs=sys.ninputs, outputs=sys.noutputs,
                    states=sys.nstates, name="monitored")


def _run(sys, timepts, r, x0, options):
    """One ``input_output_response`` call; returns (t, x, y)."""
    import control as ct

    kwargs = options.solve_ivp_kwargs()
    try:
        # the run starts at t = 0 whatever the first output time (t_eval within [0, t_final])
        span = timepts if timepts[0] == 0.0 else np.array([0.0, timepts[-1]])
        resp = ct.input_output_response(sys, span, r, x0, t_eval=timepts, solve_ivp_kwargs=kwargs)
    except RuntimeError as exc:  # solve_ivp reported failure
        raise GtsctlNumericalError(f"ODE solver failed: {exc}") from None
    return np.atleast_1d(resp.time), np.atleast_2d(resp.states), np.atleast_2d(resp.outputs)


def _simulate_ivp(sys, T, r, x0, options, monitor):
    """(t, x, signals by output name, stats) of one ``input_output_response`` run of the loop ``sys``."""
    t, x, y = _run(_monitored(sys, monitor), T, r, x0, options)
    return t, x, dict(zip(sys.output_labels, y)), {"segments": 1}


def _simulate_events(plant, params, x0, r, t_final, t_eval, poles, tau_max, friction, design_params, controller,
                     open_loop_torque, options, sign_at_rest="zero", outer_loop=None, outer_loop_x0=None):
    """(t, x, signals by name, stats) of the event engine's run (:func:`gtsctl.simulation.events.simulate_events`).

    Two engine calls: the run on the output grid, then the same run sampled on the metric
    grid (:func:`~gtsctl.simulation.metrics.metric_grid`), which is built from the first
    run's step ends and event times and so cannot be asked for in the first call.
    """
    from gtsctl.simulation import events
    from gtsctl.models.hybrid_gts import OUTPUT_NAMES

    design_params = params if design_params is None else design_params
    if controller == "fl":
        law = events.fl_feedback(poles, r, tau_max=tau_max, sign_at_rest=sign_at_rest, params=design_params)
    else:
        law = float(open_loop_torque)
    loop_kw = {} if outer_loop is None else {"outer_loop": outer_loop, "outer_loop_x0": outer_loop_x0}
    res, raw, resample = events.run_events(plant, law, x0, t_final, params, **{
        **events.EVENT_DEFAULTS, "t_eval": t_eval, "friction": friction if plant == "physical" else None,
        "method": options.method, "rtol": options.rtol, "atol": options.atol, "max_step": options.max_step,
        "state_limit": STATE_LIMIT, **loop_kw})
    if not res.ok:
        raise GtsctlNumericalError(f"event-driven simulation stopped: {res.message}")
    # q, T_mesh and mode as the engine recorded them in each sample's frozen mode (one definition:
    # hybrid_gts.gts_outputs), not the plant's state-decided output re-evaluated here
    sig = {n: res.x[i] for i, n in enumerate(STATE_NAMES)}
    sig.update(q=res.q, T_mesh=res.T_mesh, mode=res.mode, tau=res.tau)
    if controller == "fl":
        # z = T(x) (eq. 21) on the design parameters: the engine's output rows (gts_outputs calls
        # fl_transform on each sample), tests/test_simulate.py checks them against fl_transform
        for name in ("z1", "z2", "z3", "z4"):
            sig[name] = raw.out[OUTPUT_NAMES.index(name)]
        sig["fl_status"] = np.where(np.abs(res.tau) >= tau_max, 1, 0)
    extra = {"segments": res.stats["segments"], "event_rhs_evals": res.nfev, "dense": None, "timeline": res.events,
             "knots": res.knots, "backend": res.backend}
    if res.knots is not None and res.knots.size:
        # the metrics read the dense solution inside every solver step (the steps do not depend on
        # the output grid, so the same run sampled on these times has the same steps)
        dense = resample(metric_grid(res.knots, 0.0, t_final))
        extra["dense"] = DenseTrace.from_run(dense)  # tau: output row 0 (OUTPUT_NAMES)
    if outer_loop is not None:
        extra["outer_loop_states"] = int(res.x.shape[0] - 4)
    return res.t, res.x[:4], sig, extra


# ----------------------------------------------------------------------------------------
# public entry point
# ----------------------------------------------------------------------------------------
@new_form("simulate(plant, controller, x0, r, t_final, *, params=..., poles=..., t_eval=..., engine='events', "
          "solver=SolverOptions(method=...), ...)", positional=5, renamed={"method": "engine", "points": "t_eval"})
def simulate(
    plant: str = "smooth",
    controller: str = "fl",
    x0: Sequence[float] = PAPER_X0,
    r: float = PAPER_REFERENCE,
    t_final: float = PAPER_T_FINAL,
    *,
    params: GearboxParams = TABLE1,
    poles: Sequence[complex] | float = PAPER_POLES,
    t_eval: int | Sequence[float] | None = None,
    friction: str = "viscous",
    tau_max: float = math.inf,
    design_params: GearboxParams | None = None,
    open_loop_torque: float = 0.0,
    engine: str = "events",
    solver: SolverOptions | None = None,
    sign_at_rest: str = "zero",
    outer_loop=None,
    outer_loop_x0: Sequence[float] | None = None,
) -> GtsResponse:
    """Simulate a plant, closed by the smooth-model FL law or in open loop.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
        Plant model (:mod:`gtsctl.systems.plants`).
    controller : {'fl', 'none'}
        ``'fl'``: the FL law (designed on the smooth model with ``design_params``) and the
        outer loop with ``poles``.  ``'none'``: open loop, constant torque
        ``open_loop_torque`` (0 by default: "without any control signal", Fig. 4).
    x0 : 4 floats
        Initial state theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s]
        (default: the paper's [2, 0.5, 10, 1]).
    r : float
        Reference load angle [rad] (default 2).
    t_final : float
        Length of the run [s] (default 10).
    poles : complex or 4 complex
        Outer-loop poles [1/s] (default all at -3, eq. 31).
    params : GearboxParams
        Plant parameters (default Table 1).
    t_eval : int or sequence of float, optional
        Output times [s], strictly increasing within [0, t_final], or their number, evenly
        spaced on [0, t_final] (>= 2; default 1001; was ``points``).
    friction : {'viscous', 'stribeck', 'two-line'}
        Motor friction of the physical plant.
    tau_max : float
        FL torque limit [N m] (inf: none).
    design_params : GearboxParams, optional
        Parameters of the smooth model the FL law is designed on (default ``params``).
    open_loop_torque : float
        Motor torque for ``controller='none'`` [N m].
    engine : {'events', 'ivp'}
        What runs the loop (module notes; the integrator is ``solver.method``). The default, ``'events'``, gives
        switch counts independent of the output grid, the hybrid4 impact reset, exact
        stiction and Filippov sliding.
    solver : SolverOptions, optional
        Integrator, tolerances and the run's budget.
    sign_at_rest : {'zero', 'torque'}
        sign(omega_m) of the FL law's friction compensation with the motor held at
        omega_m = 0 (see :func:`gtsctl.simulation.events.fl_feedback`; 'zero': none at
        rest, the default; 'torque': in the commanded direction).  Method 'events' only.
    outer_loop : control.StateSpace, optional
        Your own outer loop instead of the pole placement v = M r - k z (eq. 29): a
        continuous-time system with inputs (r, z1, z2, z3, z4) and one output v
        [rad/s^4] (the FL law's input); its states are simulated with the plant's,
        event-exactly.  ``poles`` are then not used.  Method 'events' only; the built-in
        loop is ``ct.ss([], [], [], [[M, -k1, -k2, -k3, -k4]])``.
    outer_loop_x0 : sequence of float, optional
        Initial state of ``outer_loop`` (default zeros).

    Returns
    -------
    GtsResponse
        The one time result (a ``control.TimeResponseData``); engine 'events': its metrics
        from the dense solution, its ``events`` the timeline.

    Raises
    ------
    GtsctlInputError
        For any bad argument (the message names it).
    GtsctlNumericalError
        Solver failure, a diverging state, a singular FL law, or a run over budget
        (chattering); before the run, a mesh stiffness too fast for ``t_final``
        (:func:`~gtsctl.simulation.hybrid.trouble.loop_stiffness_problem`).

    See Also
    --------
    gtsctl.simulation.fastpath.FastClosedLoop : the same loop compiled, ~0.2 ms a run.
    gtsctl.systems.closed_loop.build_closed_loop : the loop as a python-control system.
    gtsctl.simulation.response.GtsResponse : the result, a ``control.TimeResponseData``.

    Examples
    --------
    >>> res = simulate()                        # the paper's scenario: smooth plant, poles at -3, r = 2 rad
    >>> round(float(res.theta_l[-1]), 6)        # theta_l(10 s) reaches r (README: error -1.5e-10 rad)
    2.0
    >>> s = res.summary()
    >>> round(s["settling_time"], 2), s["switch_count"]  # README metrics table, smooth row
    (3.26, 3)
    """
    choice("plant", plant, PLANT_KINDS)
    choice("controller", controller, CONTROLLERS)
    plant_friction(plant, choice("friction", friction, FRICTION_MODELS))
    choice("engine", engine, ENGINES)
    x0 = real_vector("x0", x0, 4)
    if max(abs(v) for v in x0) > STATE_LIMIT:  # the run would count as diverged at once
        raise GtsctlInputError(f"x0 = {list(x0)!r} is beyond the state limit {STATE_LIMIT:g} [rad, rad/s]")
    r = real_scalar("r", r)
    t_final = real_scalar("t_final", t_final, positive=True)
    T = output_times(t_eval, t_final)
    tau_max = real_scalar("tau_max", tau_max, positive=True, allow_inf=True)
    open_loop_torque = real_scalar("open_loop_torque", open_loop_torque)
    instance("params", params, GearboxParams)
    instance("design_params", design_params, GearboxParams, allow_none=True)
    solver = SolverOptions() if solver is None else instance("solver", solver, SolverOptions)
    choice("sign_at_rest", sign_at_rest, ("zero", "torque"))
    if outer_loop is not None:
        from gtsctl.simulation.exact import outer_loop_data

        outer_loop_data(outer_loop, outer_loop_x0)  # its shape and x0, before any work
        if controller != "fl":
            raise GtsctlInputError(f"outer_loop needs controller='fl' (the FL law it drives), not {controller!r}")
    elif outer_loop_x0 is not None:
        raise GtsctlInputError("outer_loop_x0 is given without an outer_loop")
    if engine != "events" and (outer_loop is not None or sign_at_rest != "zero"):
        what = "outer_loop" if outer_loop is not None else f"sign_at_rest = {sign_at_rest!r}"
        raise GtsctlInputError(f"{what} needs engine='events' (the state-decided engine {engine!r} has neither)")
    pole_tuple = tuple(complex(p) for p in normalize_poles(poles)) if controller == "fl" else ()
    from gtsctl.simulation.hybrid.trouble import loop_stiffness_problem

    pd = (params if design_params is None else design_params).vector() if controller == "fl" else None
    stiff = loop_stiffness_problem(plant, params.vector(), pd, t_final)
    if stiff:  # before either engine's run: engine 'ivp' crawled into its budget (issue 21)
        raise GtsctlNumericalError(stiff)
    monitor = _Monitor(solver)
    context = f"simulate(plant={plant!r}, controller={controller!r}, engine={engine!r})"
    if engine == "events":
        from gtsctl.simulation.hybrid.worker import current_limits, engine_limits

        wall, progress = current_limits()  # the compiled engine: solver.max_wall_time, unless a tighter one is set
        with engine_limits(min(wall, solver.max_wall_time), progress):
            t, x, sig, extra = _simulate_events(plant, params, x0, r, t_final, T, poles, tau_max,
                                                friction, design_params, controller, open_loop_torque, solver,
                                                sign_at_rest, outer_loop, outer_loop_x0)
    else:
        from gtsctl.simulation.exact import warn_state_decided
        from gtsctl.systems.closed_loop import build_closed_loop

        warn_state_decided(plant, friction, context)
        sys = build_closed_loop(plant, controller, params=params, poles=poles if controller == "fl" else PAPER_POLES,
                                tau_max=tau_max, friction=friction, design_params=design_params,
                                open_loop_torque=open_loop_torque)
        try:
            t, x, sig, extra = _simulate_ivp(sys, T, r, x0, solver, monitor)
        except _BudgetExceeded:
            raise monitor.error(context) from None
    if t.size != T.size:
        raise GtsctlNumericalError(f"{context}: the solver stopped at t = {t[-1] if t.size else 0:.6g} s "
                                   f"of {t_final:.6g} s")
    if not (np.all(np.isfinite(x)) and all(np.all(np.isfinite(v)) for v in sig.values())):
        raise GtsctlNumericalError(f"{context}: non-finite values in the response")
    evals = extra.pop("event_rhs_evals", monitor.evals)
    dense = extra.pop("dense", None)
    events = extra.pop("timeline", None)
    knots = extra.pop("knots", None)
    backend = extra.pop("backend", "python-control")
    stats = {"nfev": evals, "wall_time": monitor.wall_time(), **extra,
             "method": solver.method, "rtol": solver.rtol, "atol": solver.atol, "t_stop": float(t[-1])}
    return _response(t, x, sig, r, plant, controller, engine, friction, x0, pole_tuple, tau_max, open_loop_torque,
                     stats, dense, events, knots, backend)


def _response(t, x, sig, r, plant, controller, engine, friction, x0, poles, tau_max, open_loop_torque, stats, dense,
              events, knots, backend) -> GtsResponse:
    """The :class:`~gtsctl.simulation.response.GtsResponse` of a :func:`simulate` run (either engine)."""
    is_fl = controller == "fl"
    outputs = {"tau": sig["tau"], "q": sig["q"], "T_mesh": sig["T_mesh"], "mode": np.rint(sig["mode"]).astype(int)}
    if is_fl:
        outputs["fl_status"] = np.rint(sig["fl_status"]).astype(int)
        outputs |= {f"z{i}": sig[f"z{i}"] for i in range(1, 5)}
    setup = ({"poles": [[float(complex(p).real), float(complex(p).imag)] for p in poles],
              "tau_max": None if math.isinf(tau_max) else float(tau_max)} if is_fl
             else {"open_loop_torque": float(open_loop_torque)})
    fr = f", {friction} friction" if plant == "physical" else ""
    scenario = f"{plant} plant{fr}, controller {controller}, engine {engine}, r = {r:g} rad"
    return time_response(t, np.vstack([sig[s] for s in STATE_NAMES]), outputs, r=r, scenario=scenario,
                         sysname=f"{plant}_{controller}_loop", engine=engine, backend=backend, events=events,
                         switch_count=None if events is not None else sampled_switches(outputs["mode"]),
                         stats=stats, dense=dense, knots=knots, plant=plant, friction=friction, controller=controller,
                         x0=x0, setup=setup)


__getattr__ = retired(__name__)  # a retired name answers with its successor (docs/vocabulary.md)

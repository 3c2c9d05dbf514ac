"""Event-driven simulation of the hybrid and discontinuous GTS models.

``control.input_output_response`` sees a mode switch only at its solver steps.  Here the
mode is a discrete state, frozen between events: each segment integrates that mode's
smooth field, the guards are located by root finding on the dense output, and at each
event the simulation restarts in the new mode, after any reset.  The model is the
declaration of :mod:`gtsctl.models.hybrid_gts` (modes, fields, guards with directions,
transitions); the engine of :mod:`gtsctl.simulation.hybrid` runs it on one of two back
ends: the compiled one (numba, RK45 with dense output; the default) or scipy's
``solve_ivp`` (any method, DOP853 by default).  Both use the same guards, rules and chatter limit.
Longer than 500 lines: the docstrings of FLController, fl_feedback and simulate_events (their
Parameters and runnable examples) are half of it; the one front end of the engine stays whole.

Guards (the table is in ``docs/events.md``): the hybrid4 gap closing (plastic impact) and
the reversal of its contact torque; the corners of the physical dead zone; |omega_m| = v_sw
of the two-line friction; omega_m = 0 with exact Stribeck stiction or Filippov sliding held
as a stuck mode, or passed through when the FL law makes it removable (:data:`JUMP_RTOL`).

The number of events per unit of simulated time is bounded (``max_event_rate``, with a
burst allowance ``event_burst``); beyond it the run stops and reports: it raises
:class:`~gtsctl.errors.GtsctlNumericalError` (``on_chatter='raise'``, the default) or
returns the partial result flagged with ``status='chattering'``.

Outputs are interpolated from the segments' dense output onto the requested grid: the events, the switch count and the solution do not depend on it.

Notes
-----
A hybrid4 state starting on a flank gets the plastic-impact reset at t = 0 (no event); one beyond a flank is rejected.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from typing import Callable, Sequence

import numpy as np

from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError, GtsctlTypeError
from gtsctl.models import dynamics as dyn
from gtsctl.models import hybrid_gts as hg
from gtsctl.models.fl_law import FL_SINGULAR, fl_torque, fl_transform, outer_loop_input
from gtsctl.models.hybrid_gts import JUMP_RTOL
from gtsctl.models.registry import DEFAULT_ATOL, DEFAULT_RTOL, PLANT_KINDS
from gtsctl.models.scenario import PAPER_POLES
from gtsctl.params import TABLE1, GearboxParams
from gtsctl.simulation.response import STATE_NAMES, Event, GtsResponse, time_response
from gtsctl.vocabulary import new_form, retired
from gtsctl.validation import choice, instance, integer, output_times, real_scalar, real_vector
from gtsctl.simulation.hybrid.engine import ST_BAD_INITIAL, ST_CHATTER, ST_OK
from gtsctl.simulation.exact import outer_loop_data
from gtsctl.simulation.hybrid.gts import NO_LINEAR, SIGN_AT_REST, GtsData, failure_message, gts_config, gts_data, \
    gts_model, python_controller, resolve_backend, run_gts
from gtsctl.simulation.hybrid.trouble import loop_stiffness_problem
from gtsctl.simulation.tabulated import TabulatedInput

__all__ = [
    "EVENT_PLANTS",
    "SLIDING_POLICIES",
    "BACKENDS",
    "JUMP_RTOL",
    "FLFeedback",
    "fl_feedback",
    "simulate_events",
]

EVENT_PLANTS, SLIDING_POLICIES, BACKENDS = PLANT_KINDS, ("stick", "cross"), ("auto", "numba", "scipy")
__getattr__ = retired(__name__)  # a retired name (FLController) answers with its successor
_Q, _T_MESH = hg.OUTPUT_NAMES.index("q"), hg.OUTPUT_NAMES.index("T_mesh")  # rows of the engine's outputs


# --------------------------------------------------------------------------------------
# the FL controller as a callback tau(t, x)
# --------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class FLFeedback:
    """Static state feedback tau = FL(x, v), v = -k . z + M r, z = T(x) (eqs. 21, 23, 29).

    The *FL feedback* of ``docs/vocabulary.md``: the law of :mod:`gtsctl.models.fl_law` (smooth model,
    ``params``, which may differ from the plant's) closed by the outer loop; the law alone as a
    python-control system is :func:`gtsctl.systems.closed_loop.fl_law_system`.  Call as ``controller(t, x) -> tau``.

    ``sign_at_rest`` is the law's sign(omega_m) when omega_m = 0 exactly, the knife edge
    of its friction compensation a_i sign(omega_m) (see :func:`fl_feedback`).

    Parameters
    ----------
    params : GearboxParams
        Model parameters the law is designed on (smooth model).
    k : tuple of 4 floats
        Outer-loop gains k1..k4 [1/s^4, 1/s^3, 1/s^2, 1/s] (eq. 29).
    M : float
        Reference gain [1/s^4].
    r : float
        Constant reference of theta_l [rad].
    tau_max : float
        Torque limit [N m] (``inf``: none).
    sign_at_rest : {'zero', 'torque'}
        sign(omega_m) of the friction compensation at omega_m = 0 exactly.

    Raises
    ------
    GtsctlInputError
        An unknown ``sign_at_rest``.
    GtsctlNumericalError
        When called at a state where the law is singular (status FL_SINGULAR).

    See Also
    --------
    fl_feedback : builds it from poles.
    simulate_events : runs a plant under it.

    Examples
    --------
    The law cancels the friction F = a1 sign(omega_m) + b1 omega_m it sees, so tau = tau_0 + F
    (eq. 23: the fourth derivative of theta_l is affine in tau - F).  At rest (omega_m = 0) 'zero' takes sign(0) = 0
    and 'torque' the sign of tau_0: they differ by a1 = 1.5 N m (Table 1), in tau_0's direction.

    >>> from gtsctl.params import TABLE1
    >>> x = [1.0, 0.0, 5.01, 0.0]                        # in contact (q = 0.01 rad > alpha_r), motor at rest
    >>> zero = FLFeedback(TABLE1, (81.0, 108.0, 54.0, 12.0), 81.0, r=2.0, tau_max=float("inf"))
    >>> torque = FLFeedback(TABLE1, (81.0, 108.0, 54.0, 12.0), 81.0, r=2.0, tau_max=float("inf"),
    ...                       sign_at_rest="torque")
    >>> round(torque(0.0, x) - zero(0.0, x), 9)          # + a1, tau_0 > 0 here (r above theta_l)
    1.5
    >>> x_moving = [2.0, 0.5, 10.0, 1.0]                  # the paper's x0: omega_m = 1, no knife edge
    >>> torque(0.0, x_moving) == zero(0.0, x_moving)
    True
    """

    params: GearboxParams
    k: tuple
    M: float
    r: float
    tau_max: float
    sign_at_rest: str = "zero"

    def __post_init__(self) -> None:
        if self.sign_at_rest not in SIGN_AT_REST:
            raise GtsctlInputError(f"sign_at_rest = {self.sign_at_rest!r}; choose one of {', '.join(SIGN_AT_REST)}")
        object.__setattr__(self, "_p", self.params.vector())

    def __call__(self, t: float, x) -> float:
        """Motor torque [N m] at time ``t`` [s] and state ``x`` (eq. 16)."""
        if self.sign_at_rest == "torque" and x[3] == 0.0:  # compensate in the commanded direction
            tau0 = self._law(t, [x[0], x[1], x[2], 0.0])
            x = [x[0], x[1], x[2], 0.0 if tau0 == 0.0 else math.copysign(1e-300, tau0)]
        return self._law(t, x)

    def _law(self, t: float, x) -> float:
        p = self._p
        z = fl_transform(x, p)
        v = outer_loop_input(z[0], z[1], z[2], z[3], *self.k, self.M, self.r)
        tau, status = fl_torque(x, v, p, self.tau_max)
        if status == FL_SINGULAR:
            raise GtsctlNumericalError(f"FL law singular at t = {float(t):.6g} s, x = {list(map(float, x))!r}")
        return tau


@new_form("fl_feedback(poles, r, *, params=..., tau_max=inf, sign_at_rest='zero')", positional=2)
def fl_feedback(poles=PAPER_POLES, r: float = 2.0, *, params: GearboxParams = TABLE1, tau_max: float = math.inf,
                sign_at_rest: str = "zero") -> FLFeedback:
    """The paper's closed-loop controller as state feedback ``tau(t, x)`` for :func:`simulate_events`.

    FL law (smooth model) + outer loop with ``poles``.  The same law as a python-control
    block (inputs x and v) is :func:`gtsctl.systems.closed_loop.fl_law_system`
    (``gtsctl.fl_law_system``); this one closes the loop itself, for the event engine.

    Parameters
    ----------
    params : GearboxParams
        Model parameters the law is designed on (keyword-only: the one order, docs/vocabulary.md).
    poles : float or sequence of 4
        Closed-loop chain poles (eq. 31: all at -3 gives k = [81, 108, 54, 12], M = 81).
    r : float
        Constant reference for theta_l [rad].
    tau_max : float
        Torque limit [N m] (``inf``: none).
    sign_at_rest : {'zero', 'torque'}
        sign(omega_m) in the law's friction compensation a_i sign(omega_m) when the motor is
        at omega_m = 0 exactly -- the knife edge that decides whether a Stribeck motor
        sticks.  'zero' (default): sign(0) = 0, the law cancels the friction of a moving
        motor only; at rest it adds no compensation, so the motor stays stuck while the
        remaining torque is within F_s (the paper scenario ends 0.143 rad past r, still
        ringing).  'torque': the sign of the torque the law commands without compensation,
        i.e. a friction feed-forward in the commanded direction (a torque-sign compensator);
        the compensation a1 then helps the motor break away.

    Returns
    -------
    FLFeedback
        Callable ``controller(t, x) -> tau`` [N m].

    See Also
    --------
    simulate_events : runs a plant under it.
    gtsctl.design.outer_loop.design_outer_loop : k and M from the poles.
    gtsctl.systems.closed_loop.fl_law_system : the same law as a python-control block.

    Examples
    --------
    >>> law = fl_feedback(r=2.0)        # Table 1, poles -3: k = [81, 108, 54, 12], M = 81 (eq. 31)
    >>> law.k, law.M
    ((81.0, 108.0, 54.0, 12.0), 81.0)
    """
    if isinstance(poles, GearboxParams):  # the old order fl_feedback(params, poles, r), for one release
        raise GtsctlTypeError("fl_feedback(params, ...) is an old form: the new form is fl_feedback(poles, r, *, params=...)")
    instance("params", params, GearboxParams)
    r, sign_at_rest = real_scalar("r", r, unit="rad"), choice("sign_at_rest", sign_at_rest, tuple(SIGN_AT_REST))
    if not real_scalar("tau_max", tau_max, allow_inf=True, unit="N m") > 0.0:
        raise GtsctlInputError(f"tau_max = {tau_max!r} must be > 0 [N m] (inf for no limit)")
    d = design_outer_loop(poles)
    return FLFeedback(params=params, k=tuple(float(v) for v in d.k), M=float(d.M), r=float(r),
                        tau_max=float(tau_max), sign_at_rest=sign_at_rest)

# --------------------------------------------------------------------------------------
# the simulator
# --------------------------------------------------------------------------------------
def _check_inputs(plant, friction, x0, t_final, controller, sliding, on_chatter, t_eval, rtol, atol,
                  max_event_rate, event_burst):
    choice("plant", plant, EVENT_PLANTS)
    if plant == "physical":
        fr = "viscous" if friction is None else choice("friction", friction, tuple(dyn.FRICTION_CODES))
    elif friction not in (None, "two-line"):
        raise GtsctlInputError(f"friction = {friction!r}: plant {plant!r} always uses 'two-line' friction")
    else:
        fr = "two-line"
    x0 = np.asarray(real_vector("x0", x0, 4))
    t_final = real_scalar("t_final", t_final, positive=True, unit="s")
    if not callable(controller) and not isinstance(controller, TabulatedInput):
        real_scalar("controller", controller, unit="N m, a TabulatedInput, or a callable tau(t, x)")
    choice("sliding", sliding, SLIDING_POLICIES)
    choice("on_chatter", on_chatter, ("raise", "stop"))
    for name, val in (("rtol", rtol), ("atol", atol), ("max_event_rate", max_event_rate)):
        real_scalar(name, val, positive=True)
    integer("event_burst", event_burst, minimum=1)
    if t_eval is None or isinstance(t_eval, (int, np.integer)):  # a number of times (t_eval=None: 1001)
        t_eval = output_times(t_eval, float(t_final))
    else:
        if isinstance(t_eval, (str, bytes)) or np.ndim(t_eval) != 1 or np.asarray(t_eval).dtype.kind not in "iuf":
            raise GtsctlTypeError(f"t_eval = {t_eval!r:.60} must be times in seconds (got {type(t_eval).__name__})")
        t_eval = np.asarray(t_eval, dtype=float).ravel()
        if (t_eval.size < 1 or not np.all(np.isfinite(t_eval)) or np.any(np.diff(t_eval) < 0.0)
                or t_eval[0] < 0.0 or t_eval[-1] > t_final):
            raise GtsctlInputError(f"t_eval must be sorted finite times in [0, t_final = {t_final!r}] s")
    return fr, x0, t_eval

@new_form("simulate_events(plant, controller, x0, t_final, *, params=..., t_eval=None, method=None, ...)", positional=4,
          renamed={"points": "t_eval"})
def simulate_events(
    plant: str,
    controller: float | Callable[[float, np.ndarray], float] = 0.0,
    x0: Sequence[float] = (2.0, 0.5, 10.0, 1.0),
    t_final: float = 10.0,
    *,
    params: GearboxParams = TABLE1,
    friction: str | None = None,
    t_eval: int | Sequence[float] | None = None,
    method: str | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    max_step: float = math.inf,
    sliding: str = "stick",
    max_event_rate: float = 1000.0,
    event_burst: int = 50,
    on_chatter: str = "raise",
    refine: bool = True,
    max_nfev: int | None = None,
    state_limit: float = 1e8,
    backend: str = "auto",
    outer_loop=None,
    outer_loop_x0=None,
) -> GtsResponse:
    """Simulate a GTS plant with exact mode switching (guards located by root finding).

    Parameters
    ----------
    plant : {'hybrid4', 'physical', 'smooth'}
        Model (eqs. 8-11 with plastic impacts; eq. 1-3/7 with the exact dead zone;
        eqs. 17-18).
    controller : float, TabulatedInput or callable
        A constant motor torque [N m], a measured torque record
        (:class:`~gtsctl.simulation.tabulated.TabulatedInput`: open loop, every sample instant
        an event of the run, not listed in ``events``), or static state feedback
        ``tau = controller(t, x)`` (e.g. :func:`fl_feedback`).  A callback is evaluated with omega_m on the
        current friction branch: beyond omega_m = 0 it sees omega_m = +-1e-300, in a stuck
        mode exactly 0 (so sign(omega_m) in the controller switches with the plant's).
    x0 : sequence of 4 floats
        Initial state (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s]).
    t_final : float
        End time [s]; the run starts at t = 0.
    params : GearboxParams
        Plant parameters, keyword-only: the order (plant, controller, x0, t_final, then
        ``params=``) is that of :func:`gtsctl.simulation.simulator.simulate`.
    friction : {'viscous', 'stribeck', 'two-line'}, optional
        Motor friction of the physical plant (default 'viscous'); hybrid4 and smooth
        always use 'two-line'.  Stribeck uses exact stiction (no Karnopp band).
    t_eval : int or sequence of float, optional
        Output times [s], sorted, in [0, t_final], or their number (default 1001; was ``points``); not the solver's.
    method, rtol, atol, max_step
        Integrator of every segment: a :func:`scipy.integrate.solve_ivp` method (DOP853:
        its 7th-order dense output makes the event location accurate), or 'RK45', which the
        compiled back end implements (scipy's step control and quartic dense output).
        None (default): 'RK45' where the compiled back end can run (see ``backend``), else 'DOP853'.
    sliding : {'stick', 'cross'}
        At omega_m = 0 without stiction: 'stick' holds the motor in a stuck mode while
        Filippov sliding lasts (both one-sided fields point into the surface); 'cross'
        always crosses (a diagnostic that chatters in that case).
    max_event_rate : float
        Events allowed per second of simulated time [1/s] ...
    event_burst : int
        ... in any window of event_burst / max_event_rate seconds at most ``event_burst``
        events (defaults: 50 events in 50 ms).  Exceeded: chattering or Zeno behaviour.
    on_chatter : {'raise', 'stop'}
        On exceeding the event rate: raise GtsctlNumericalError, or return the result so
        far with ``status='chattering'``.
    refine : bool
        Correct each event time by one Newton step on the guard, integrating from the
        last accepted step instead of trusting the interpolant (see ``docs/events.md``).
    max_nfev : int, optional
        Budget of right-hand-side evaluations, all segments (default 100000 + 20000 per
        simulated second; the paper's loop needs 2000-9000): a discontinuity the simulator
        does not know of (a relay in the controller) is an error instead of a hang.
    state_limit : float
        |state| [rad, rad/s] beyond which the run counts as diverged (default 1e8); an x0
        beyond it is bad input, a state or derivative leaving it (or not finite) raises.
    outer_loop, outer_loop_x0 : control.StateSpace, sequence of float, optional
        A user's outer loop (inputs r, z1..z4; output v) instead of v = M r - k z, states
        appended (``x``: 4 + n_c rows); ``controller``: an :class:`FLFeedback` (law, r,
        tau_max, sign_at_rest); see :func:`gtsctl.simulation.exact.outer_loop_data`.
    backend : {'auto', 'numba', 'scipy'}
        Which back end runs the declaration.  'auto': the compiled one when numba is
        installed, ``method`` is 'RK45' or None and the controller is a constant or an
        :class:`FLFeedback` (a kernel); scipy otherwise (with one warning if numba is
        missing).  'numba' insists (an input error if it cannot).

    Returns
    -------
    GtsResponse
        The one time result: the samples, ``events`` (the timeline), ``switch_count`` (exact),
        ``status`` ('ok' or 'chattering'), ``stats`` and ``metrics``.

    Raises
    ------
    GtsctlInputError
        Bad input (the message names it).
    GtsctlNumericalError
        The event rate limit was exceeded (with ``on_chatter='raise'``), the evaluation
        budget was spent, a segment's solver failed, the controller returned a
        non-finite torque, or the state diverged (beyond ``state_limit`` or not finite; a singular FL
        law is named: :func:`~gtsctl.simulation.hybrid.trouble.fl_law_problem`); before the run, a mesh
        stiffness too fast for ``t_final`` (:func:`~gtsctl.simulation.hybrid.trouble.loop_stiffness_problem`).

    See Also
    --------
    gtsctl.simulation.simulator.simulate : the closed loop with metrics.
    gtsctl.simulation.fastpath.FastClosedLoop : the compiled loop on the same engine.

    Examples
    --------
    The paper's FL loop on the four-rule model: the gap closes twice (impacts), four
    mode switches (``docs/events.md``; 4 switches, 2 contacts in ``analysis/events_vs_steps.py``):

    >>> res = simulate_events('hybrid4', fl_feedback(r=2.0), [2, 0.5, 10, 1], 10.0)
    >>> res.switch_count, len(res.event_times('gap closes'))
    (4, 2)
    >>> round(float(res.states[0, -1]), 2)        # theta_l(10 s) [rad], r = 2
    2.0
    """
    return run_events(plant, controller, x0, t_final, params, friction=friction, t_eval=t_eval,
                      method=method, rtol=rtol, atol=atol, max_step=max_step, sliding=sliding,
                      max_event_rate=max_event_rate, event_burst=event_burst, on_chatter=on_chatter, refine=refine,
                      max_nfev=max_nfev, state_limit=state_limit, backend=backend, outer_loop=outer_loop,
                      outer_loop_x0=outer_loop_x0)[0]


def run_events(plant, controller, x0, t_final, params, *, friction, t_eval, method, rtol, atol, max_step,
               sliding, max_event_rate, event_burst, on_chatter, refine, max_nfev, state_limit, backend, outer_loop,
               outer_loop_x0):
    """:func:`simulate_events` (arguments checked the same way), and what a caller needs beyond its result.

    Returns ``(result, raw, resample)``: the :class:`~gtsctl.simulation.response.GtsResponse`, the engine's
    :class:`~gtsctl.simulation.hybrid.model.RawRun` (all output rows, z1..z4 among them), and
    ``resample(t_eval) -> RawRun``, the same run (same declaration, data, back end and
    options, no re-validation) sampled on other times; its steps and events do not depend on
    the times, so neither does its solution (:func:`~gtsctl.simulation.metrics.metric_grid`
    reads it inside every step).  ``resample`` raises ``GtsctlNumericalError`` (the one line
    of :func:`~gtsctl.simulation.hybrid.gts.failure_message`) if the repeat ends otherwise.
    """
    if isinstance(controller, GearboxParams):  # the params in the controller's place
        raise GtsctlTypeError(f"controller = {controller!r:.60} is a GearboxParams: the order is simulate_events(plant, "
                              "controller, x0, t_final, *, params=...), as simulate")
    instance("params", params, GearboxParams)
    fr, x0, t_eval = _check_inputs(plant, friction, x0, t_final, controller, sliding, on_chatter, t_eval,
                                   rtol, atol, max_event_rate, event_burst)
    state_limit = real_scalar("state_limit", state_limit, positive=True, unit="rad, rad/s")
    if np.max(np.abs(x0)) > state_limit:
        raise GtsctlInputError(f"x0 = {x0.tolist()!r} is beyond the state limit {state_limit:g} [rad, rad/s]")
    t_final = float(t_final)
    if max_nfev is None:
        nfev_limit = int(100_000 + 20_000 * t_final)
    else:
        nfev_limit = integer("max_nfev", max_nfev, minimum=1)
    choice("backend", backend, BACKENDS)
    max_step = real_scalar("max_step", max_step, positive=True, allow_inf=True)
    instance("refine", refine, (bool, np.bool_))
    model = gts_model(plant)
    lc, tab = NO_LINEAR, np.zeros((0, 3))
    if outer_loop is not None:
        if not isinstance(controller, FLFeedback):
            raise GtsctlInputError(f"outer_loop needs an FLFeedback as controller (the law), not {controller!r}")
        lc, xc0 = outer_loop_data(outer_loop, outer_loop_x0)
        x0 = np.concatenate([x0, xc0])
    if isinstance(controller, FLFeedback):
        c = gts_config(plant, fr, design=controller, r=controller.r, tau_max=controller.tau_max, sliding=sliding,
                       sign_at_rest=controller.sign_at_rest, linear=None if outer_loop is None else "fl")
        pd = controller.params.vector()
    elif isinstance(controller, TabulatedInput):  # a record: its sample instants are events (see tabulated.py)
        c = gts_config(plant, fr, sliding=sliding, table=True)
        pd = params.vector()
        tab = controller.table(0.0)
        max_event_rate, event_burst = controller.event_limits(max_event_rate, event_burst)
    elif callable(controller):
        c = gts_config(plant, fr, sliding=sliding)
        pd = params.vector()
        model = model.rebound(gts_controller_torque=python_controller(controller))
    else:
        c = gts_config(plant, fr, tau0=float(controller), sliding=sliding)
        pd = params.vector()
    kernel = model.many is not None  # not a rebound Python copy
    None if method is None else instance("method", method, str)
    if backend == "numba" and not (kernel and method in (None, "RK45")):
        raise GtsctlInputError(f"backend = 'numba' runs method 'RK45' with a constant or FLFeedback controller, "
                               f"not method = {method!r} with controller = {controller!r}")
    compiled = backend == "numba" or (backend == "auto" and kernel and method in (None, "RK45"))
    use = resolve_backend(backend) if compiled else "scipy"
    if method is None:  # the compiled back end's integrator where it runs, scipy's most accurate elsewhere
        method = "RK45" if use == "numba" else "DOP853"
    if stiff := loop_stiffness_problem(plant, params.vector(), pd if isinstance(controller, FLFeedback) else None,
                                       t_final):  # a contact too fast for the time axis, before the run (issue 21)
        raise GtsctlNumericalError(stiff)
    d = gts_data(params.vector(), pd, c, lc, tab)

    def run(times):
        return run_gts(model, d, x0, times, 0.0, t_final, backend=use, method=method, rtol=rtol, atol=atol,
                       max_step=max_step, max_nfev=nfev_limit, max_event_rate=max_event_rate,
                       event_burst=event_burst, state_limit=state_limit, refine=refine)

    def resample(times):
        again = run(times)
        if again.status != raw.status:  # the same run: a budget spent (wall clock) is the one way
            raise GtsctlNumericalError(failure_message(again, model, d, nfev_limit, state_limit, max_event_rate,
                                                       event_burst))
        return again

    raw = run(t_eval)
    if raw.status == ST_BAD_INITIAL:
        q = x0[2] - params.k_g * x0[0]
        raise GtsctlInputError(
            f"x0 gives q = {q!r} rad outside the gap [-alpha_l, alpha_r] = [{-params.alpha_l!r}, {params.alpha_r!r}]: "
            "the rigid hybrid4 model cannot start with the teeth interpenetrating")
    label = f"{plant}/{fr}" if plant == "physical" else plant
    message = failure_message(raw, model, d, nfev_limit, state_limit, max_event_rate, event_burst)
    if raw.status not in (ST_OK, ST_CHATTER) or (raw.status == ST_CHATTER and on_chatter == "raise"):
        raise GtsctlNumericalError(message)
    timeline = [Event(t, old, new, model.guard_names[g]) for t, old, new, g in raw.events
                if g != hg.G_SAMPLE or old != new]  # a record's sample instants: listed where they change the code
    dense = None
    if raw.status == ST_OK and raw.knots is not None and raw.knots.size:
        def dense():  # the metrics read the solution (metric_grid of the run's knots), built when first asked
            from gtsctl.simulation.metrics import DenseTrace, metric_grid

            return DenseTrace.from_run(resample(metric_grid(raw.knots, 0.0, t_final)))
    return (_response(raw, timeline, message, label, plant, fr, controller, x0, t_final, method, rtol, atol, dense),
            raw, resample)


def _response(raw, timeline, message, label, plant, friction, controller, x0, t_final, method, rtol, atol,
              dense=None) -> GtsResponse:
    """The :class:`~gtsctl.simulation.response.GtsResponse` of an event-engine run, from its ``RawRun``
    (``dense``: its DenseTrace, or a callable that builds it)."""
    status = "ok" if raw.status == ST_OK else "chattering"
    n_x = raw.x.shape[0]
    names = list(STATE_NAMES) + [f"x_c{i}" for i in range(n_x - 4)]  # a user's outer loop: its states appended
    outputs = {"tau": raw.out[0], "q": raw.out[_Q], "T_mesh": raw.out[_T_MESH], "mode": raw.codes.astype(int)}
    r = controller.r if isinstance(controller, FLFeedback) else None
    described = _describe_controller(controller)
    scenario = f"{label} (event engine), {described}" + ("" if r is None else f", r = {r:g} rad")
    stats = {"nfev": int(raw.nfev), "segments": int(raw.n_segments), "method": method, "rtol": float(rtol),
             "atol": float(atol), "t_stop": float(raw.t_stop if status != "ok" else t_final)}
    if raw.steps[0] >= 0:
        stats |= {"n_accepted": int(raw.steps[0]), "n_rejected": int(raw.steps[1])}
    return time_response(raw.t, raw.x, outputs, r=r, state_names=names, scenario=scenario,
                         sysname=label.replace("/", "_"), engine="events", backend=raw.backend, status=status,
                         message=message, events=timeline, stats=stats, knots=raw.knots, dense=dense, plant=plant,
                         friction=friction or "", controller=described, x0=x0[:4], loop=controller
                         if isinstance(controller, FLFeedback) else None)


EVENT_DEFAULTS = {name: prm.default for name, prm in inspect.signature(simulate_events).parameters.items()
                   if prm.kind is inspect.Parameter.KEYWORD_ONLY and name != "params"}
"""The keyword defaults of :func:`simulate_events` (its signature), for :func:`run_events`'s callers."""


def _describe_controller(controller) -> str:
    """A few words on what drove the plant (for the result's scenario line)."""
    if isinstance(controller, FLFeedback):
        return f"FL, k = {list(controller.k)}, M = {controller.M:g}"
    if isinstance(controller, TabulatedInput):
        return f"tabulated torque, {controller.t.size} samples, {controller.hold}"
    if callable(controller):
        return f"callback {getattr(controller, '__name__', type(controller).__name__)}"
    return f"constant torque {float(controller):g} N m"


class _FrozenPlant:
    """The declaration at omega_m = 0: one-sided d omega_m/dt (``net``), :data:`JUMP_RTOL`'s ``jump_excess``."""

    def __init__(self, kind, params, friction, controller, sliding):
        fr = {v: k for k, v in dyn.FRICTION_CODES.items()}[friction]
        if isinstance(controller, FLFeedback):
            c = gts_config(kind, fr, design=controller, r=controller.r, tau_max=controller.tau_max, sliding=sliding)
            pd = controller.params.vector()
        else:
            c = gts_config(kind, fr, tau0=float(controller), sliding=sliding)
            pd = params.vector()
        self.d = GtsData(params.vector(), pd, c)

    def net(self, t, x, region, side):
        return hg.net_acceleration(t, (*map(float, x[:4]), np.zeros(0)), region, side, self.d)

    def jump_excess(self, t, x, region):
        return hg.jump_excess(t, (*map(float, x[:4]), np.zeros(0)), region, self.d)

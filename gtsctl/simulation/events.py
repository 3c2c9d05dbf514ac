"""Event-driven simulation of the hybrid and discontinuous GTS models.

Longer than 500 lines: engine and GTS rules are still one module; issue 9 splits it into a
generic engine that runs declared models and the GTS declarations.

``control.input_output_response`` sees a mode switch only at its solver steps.  Here the
mode is a discrete state, frozen between events: each segment integrates that mode's
smooth field with :func:`scipy.integrate.solve_ivp`, the guards are terminal events
(root finding on the dense output), and at each event the simulation restarts in the
new mode, after any reset.  The equations come from :mod:`gtsctl.models.dynamics` (its
mode-explicit kernels ``*_given``, ``*_branch``, ``hybrid4_impact``).

Guards (``docs/events.md`` has the full table):

* hybrid4: the gap closes (q = alpha_r or q = -alpha_l) -> plastic impact, momentum
  conserved, then contact if the constraint torque T presses the flanks; in contact,
  T reverses sign -> backlash.
* physical: q crosses a corner of the exact dead zone (alpha_r, -alpha_l).
* two-line friction (hybrid4, smooth, physical 'two-line'): |omega_m| = v_sw (line d1/d2).
* omega_m = 0 (friction with a jump at zero speed): Stribeck stiction (stuck while the
  applied torque |A| <= F_s, breakaway when |A| > F_s), or, without stiction, Filippov
  sliding (both one-sided fields point into omega_m = 0) held as a stuck mode with the
  equivalent friction instead of chattering.  When the closed-loop jump at omega_m = 0
  is negligible (the FL law cancels the friction jump), the crossing is removable: the
  motor passes through without events (``HOLD_THROUGH``, :data:`JUMP_RTOL`).

The number of events per unit of simulated time is bounded (``max_event_rate``, with a
burst allowance ``event_burst``); beyond it the run stops and reports: it raises
:class:`~gtsctl.errors.GtsctlNumericalError` (``on_chatter='raise'``, the default) or
returns the partial result flagged with ``status='chattering'``.

Outputs are interpolated from the segments' dense output onto the requested grid, so
the events, the switch count and the solution do not depend on the grid.

Notes
-----
A hybrid4 state that starts on a flank gets the plastic-impact reset at t = 0 (not
recorded as an event); one that starts beyond a flank is rejected.
"""

from __future__ import annotations

import collections
import dataclasses
import math
from typing import Callable, NamedTuple, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from gtsctl.models import dynamics as dyn
from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.models.friction import two_line_branch
from gtsctl.models.registry import PLANT_KINDS
from gtsctl.models.scenario import PAPER_POLES
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.models.fl_law import FL_SINGULAR, fl_torque, fl_transform, outer_loop_input
from gtsctl.params import TABLE1, GearboxParams

__all__ = [
    "EVENT_PLANTS",
    "SLIDING_POLICIES",
    "JUMP_RTOL",
    "Mode",
    "Event",
    "EventSimResult",
    "FLController",
    "fl_controller",
    "simulate_events",
]

EVENT_PLANTS = PLANT_KINDS
SLIDING_POLICIES = ("stick", "cross")

TINY_SPEED = 1e-300
"""|omega_m| [rad/s] at which one-sided limits at omega_m = 0 are evaluated.

A controller such as the FL law contains sign(omega_m); at omega_m = +-1e-300 it returns
its one-sided limits while every continuous term is unchanged to the last bit.
"""

SLACK_ACC = 1e-9
"""Rounding slack [rad/s^2] when a just-fired stuck-mode guard is trusted (see select_at_zero)."""

JUMP_RTOL = 1e-9
"""Relative size below which the closed-loop jump of d omega_m/dt at omega_m = 0 is removable.

At an omega_m = 0 crossing the one-sided accelerations a+ and a- [rad/s^2] are compared:
if |a+ - a-| <= JUMP_RTOL (|a+| + |a-| + J0), with J0 the plant's own (open-loop) friction
jump there, the closed-loop field is continuous across omega_m = 0 up to rounding (the FL
law cancels the friction jump: the rounding residue is ~1e-14 rad/s^2 against J0 = 100
rad/s^2 for Table 1), and the motor passes through omega_m = 0 without events (mode
``HOLD_THROUGH``).  A real discontinuity (open loop: |a+ - a-| = J0) is never removable.
"""

HOLD_NONE, HOLD_STICTION, HOLD_FILIPPOV, HOLD_THROUGH = 0, 1, 2, 3


class Mode(NamedTuple):
    """Discrete state of the event-driven simulation.

    Attributes
    ----------
    region : int
        Dead-zone branch: +1 right flank (q >= alpha_r), -1 left flank, 0 in the gap.
        For hybrid4 it is the contact flank (0: backlash); for smooth always 0.
    side : int
        sign(omega_m) branch of the friction, +1 or -1; 0 when the motor is stuck
        (omega_m held at exactly 0).
    line : int
        Two-line friction line: 1 (d1, |omega_m| <= v_sw) or 2 (d2); 1 for other friction.
    hold : int
        Why a stuck motor stays stuck: 1 stiction (|A| <= F_s), 2 Filippov sliding; 0 if moving.
        3 (``HOLD_THROUGH``): moving on line 1 through a removable omega_m = 0 (see
        :data:`JUMP_RTOL`); the friction branch then follows sign(omega_m) inside the field,
        ``side`` is only the branch at omega_m = 0 exactly, and there is no omega_m = 0 guard.
    """

    region: int
    side: int
    line: int
    hold: int = HOLD_NONE


class Event(NamedTuple):
    """One entry of the mode timeline: time [s], mode codes before/after, guard name."""

    t: float
    old_mode: int
    new_mode: int
    guard: str


@dataclasses.dataclass
class EventSimResult:
    """Result of :func:`simulate_events`.

    Attributes
    ----------
    plant : str
        'hybrid4', 'physical' or 'smooth' (with the friction model, e.g. 'physical/stribeck').
    t : ndarray, shape (N,)
        Output grid [s].
    x : ndarray, shape (4, N)
        States theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s] on the grid
        (after the reset at an event time).
    tau : ndarray, shape (N,)
        Motor torque [N m] on the grid.
    mode : ndarray of int, shape (N,)
        Mode code (bit flags of :mod:`gtsctl.models.dynamics`) on the grid.
    events : list of Event
        Timeline of every discrete-state change (t, old code, new code, guard).  A sign
        flip of omega_m changes the friction branch but not the code (old == new).
    switch_count : int
        Number of events that change the mode code.
    status : str
        'ok', or 'chattering' (event-rate limit hit; the arrays end at ``t_stop``).
    message : str
        Human-readable status.
    t_stop : float
        Last simulated time [s] (= t_final if status == 'ok').
    n_segments : int
        Number of solve_ivp restarts.
    nfev : int
        Right-hand-side evaluations, all segments.
    """

    plant: str
    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    mode: np.ndarray
    events: list
    switch_count: int
    status: str
    message: str
    t_stop: float
    n_segments: int
    nfev: int

    @property
    def ok(self) -> bool:
        """True if the run reached t_final."""
        return self.status == "ok"

    def event_times(self, guard: str | None = None) -> np.ndarray:
        """Times [s] of the events, optionally only those whose guard name starts with ``guard``."""
        return np.array([e.t for e in self.events if guard is None or e.guard.startswith(guard)])

    def guard_counts(self) -> dict[str, int]:
        """How many events each guard caused."""
        return dict(collections.Counter(e.guard for e in self.events))

    def plot(self, ax=None):
        """Plot theta_l, omega_m, tau and the mode code against time.

        Parameters
        ----------
        ax : sequence of 4 matplotlib Axes, optional
            Created (one figure, shared time axis) if omitted.

        Returns
        -------
        sequence of Axes
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(4, 1, sharex=True, figsize=(7, 8))
        ax[0].plot(self.t, self.x[0], label="theta_l")
        ax[0].set_ylabel("theta_l [rad]")
        ax[1].plot(self.t, self.x[3], label="omega_m")
        ax[1].set_ylabel("omega_m [rad/s]")
        ax[2].plot(self.t, self.tau)
        ax[2].set_ylabel("tau [N m]")
        ax[3].step(self.t, self.mode, where="post")
        ax[3].set_ylabel("mode code")
        ax[3].set_xlabel("t [s]")
        for e in self.events:
            if e.old_mode != e.new_mode:
                ax[3].axvline(e.t, color="0.8", lw=0.5, zorder=0)
        ax[0].set_title(f"{self.plant}: {len(self.events)} events, {self.switch_count} switches ({self.status})")
        return ax

    def __repr__(self) -> str:
        n = len(self.t)
        return (
            f"EventSimResult(plant={self.plant!r}, t=[{self.t[0]:g}, {self.t[-1]:g}] s, {n} points, "
            f"{len(self.events)} events, switch_count={self.switch_count}, status={self.status!r})"
        )


# --------------------------------------------------------------------------------------
# the FL controller as a callback tau(t, x)
# --------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class FLController:
    """Static state feedback tau = FL(x, v), v = -k . z + M r, z = T(x) (eqs. 21, 23, 29).

    The law is the hand-derived one of :mod:`gtsctl.models.fl_law` for the smooth model with
    ``params`` (which may differ from the simulated plant's parameters).
    Call as ``controller(t, x) -> tau`` [N m].

    Raises
    ------
    GtsctlNumericalError
        When called at a state where the law is singular (status FL_SINGULAR).
    """

    params: GearboxParams
    k: tuple
    M: float
    r: float
    tau_max: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "_p", self.params.vector())

    def __call__(self, t: float, x) -> float:
        """Motor torque [N m] at time ``t`` [s] and state ``x`` (eq. 16)."""
        p = self._p
        z = fl_transform(x, p)
        v = outer_loop_input(z[0], z[1], z[2], z[3], *self.k, self.M, self.r)
        tau, status = fl_torque(x, v, p, self.tau_max)
        if status == FL_SINGULAR:
            raise GtsctlNumericalError(f"FL law singular at t = {t!r} s, x = {list(map(float, x))!r}")
        return tau


def fl_controller(
    params: GearboxParams = TABLE1, poles=PAPER_POLES, r: float = 2.0, tau_max: float = math.inf
) -> FLController:
    """The paper's closed-loop controller: FL law (smooth model) + outer loop with ``poles``.

    Parameters
    ----------
    params : GearboxParams
        Model parameters the law is designed on.
    poles : float or sequence of 4
        Closed-loop chain poles (eq. 31: all at -3 gives k = [81, 108, 54, 12], M = 81).
    r : float
        Constant reference for theta_l [rad].
    tau_max : float
        Torque limit [N m] (``inf``: none).
    """
    if not isinstance(params, GearboxParams):
        raise GtsctlInputError(f"params = {params!r} must be a GearboxParams")
    if not math.isfinite(r):
        raise GtsctlInputError(f"r = {r!r} must be a finite reference angle [rad]")
    if not tau_max > 0.0:
        raise GtsctlInputError(f"tau_max = {tau_max!r} must be > 0 [N m] (inf for no limit)")
    d = design_outer_loop(poles)
    return FLController(params=params, k=tuple(float(v) for v in d.k), M=float(d.M), r=float(r),
                        tau_max=float(tau_max))


# --------------------------------------------------------------------------------------
# the plant in frozen-mode form
# --------------------------------------------------------------------------------------
class _BudgetExceeded(Exception):
    """Raised inside the right-hand side when the evaluation budget is spent."""


class _Diverged(Exception):
    """Raised inside the right-hand side when the state or its derivative leaves the limit."""


class _Guard(NamedTuple):
    name: str
    fun: Callable  # g(t, x) -> float
    direction: int  # fires when g crosses 0 in this direction


class _FrozenPlant:
    """One plant with its controller: fields, guards and transitions per frozen :class:`Mode`."""

    def __init__(self, kind, params, friction, controller, sliding):
        self.kind = kind
        self.p = params.vector()
        self.friction = friction  # FRICTION_* code
        self.sliding = sliding
        self.v_sw = params.v_sw
        self.has_jump = friction in (dyn.FRICTION_TWO_LINE, dyn.FRICTION_STRIBECK)
        self.has_lines = friction == dyn.FRICTION_TWO_LINE
        self.stiction = friction == dyn.FRICTION_STRIBECK
        if callable(controller):
            self._ctrl = controller
            self._const = None
        else:
            self._ctrl = None
            self._const = float(controller)

    # -- mode code -------------------------------------------------------------------
    def code(self, m: Mode) -> int:
        c = 0
        if m.region != 0:
            c |= dyn.MODE_CONTACT
        if self.has_lines and m.line == 2 and m.side != 0:
            c |= dyn.MODE_HIGH_SPEED
        if m.side == 0:
            c |= dyn.MODE_STUCK
        return c

    # -- controller ------------------------------------------------------------------
    def torque(self, t, x, side):
        """Controller torque; sign(omega_m) frozen to ``side`` (0: omega_m = 0 exactly)."""
        if self._const is not None:
            return self._const
        xe = x
        if self.has_jump and (side == 0 or x[3] * side <= 0.0):
            # the controller sees the mode's side of omega_m = 0 (its one-sided limit)
            xe = np.array([x[0], x[1], x[2], side * TINY_SPEED], dtype=float)
        tau = float(self._ctrl(t, xe))
        if not math.isfinite(tau):
            raise GtsctlNumericalError(f"controller returned tau = {tau!r} at t = {t!r} s")
        return tau

    # -- fields ----------------------------------------------------------------------
    def _field(self, x, tau, region, f_m):
        """dx of the moving (not stuck) motor with friction f_m, in dead-zone/contact region."""
        p = self.p
        if self.kind == "hybrid4":
            return dyn.hybrid4_rhs_given(x, tau, p, region != 0, f_m)
        if self.kind == "physical":
            T = dyn.dead_zone_branch(x[2] - p.k_g * x[0], region, p)
            return dyn.physical_rhs_given(x, tau, p, T, f_m)
        return dyn.smooth_rhs_given(x, tau, p, f_m)

    @staticmethod
    def effective(x, m: Mode) -> Mode:
        """The frozen mode at state x: in ``HOLD_THROUGH`` the side follows sign(omega_m)."""
        if m.hold == HOLD_THROUGH and x[3] != 0.0:
            s = 1 if x[3] > 0.0 else -1
            if s != m.side:
                return m._replace(side=s)
        return m

    def rhs(self, t, x, m: Mode):
        m = self.effective(x, m)
        tau = self.torque(t, x, m.side)
        if m.side == 0:
            if self.kind == "hybrid4" and m.region != 0:
                return (0.0, 0.0, 0.0, 0.0)  # the rigid pair at rest
            d = self._field(x, tau, m.region, 0.0)
            return (d[0], d[1], 0.0, 0.0)  # motor held, load free
        f_m = dyn.motor_friction_branch(x[3], self.p, self.friction, m.side, m.line)
        return self._field(x, tau, m.region, f_m)

    def motor_acc_at_zero(self, t, x, region, side, f_m):
        """d omega_m/dt at omega_m = 0 (side +-1: one-sided limit; 0: exactly 0) with friction f_m."""
        xe = np.array([x[0], x[1], x[2], side * TINY_SPEED], dtype=float)
        if self.kind == "hybrid4" and region != 0:
            xe[1] = side * TINY_SPEED / self.p.k_g
        tau = self.torque(t, xe, side)
        return self._field(xe, tau, region, f_m)[3]

    def net(self, t, x, region, side):
        """One-sided d omega_m/dt just beside omega_m = 0 on ``side`` (+1/-1), sliding friction."""
        f = dyn.motor_friction_branch(side * TINY_SPEED, self.p, self.friction, side, 1)
        return self.motor_acc_at_zero(t, x, region, side, f)

    def jump_excess(self, t, x, region):
        """|a+ - a-| - JUMP_RTOL (|a+| + |a-| + J0) [rad/s^2] at omega_m = 0 (<= 0: removable).

        a+-: closed-loop one-sided d omega_m/dt (:meth:`net`); J0: the same jump with zero
        torque, i.e. the plant's own friction jump.  Only two-line friction (no stiction).
        """
        a_up, a_down = self.net(t, x, region, +1), self.net(t, x, region, -1)
        j0 = []
        for side in (1, -1):
            xe = np.array([x[0], x[1], x[2], side * TINY_SPEED], dtype=float)
            if self.kind == "hybrid4" and region != 0:
                xe[1] = side * TINY_SPEED / self.p.k_g
            f = dyn.motor_friction_branch(xe[3], self.p, self.friction, side, 1)
            j0.append(self._field(xe, 0.0, region, f)[3])
        scale = abs(a_up) + abs(a_down) + abs(j0[0] - j0[1])
        return abs(a_up - a_down) - JUMP_RTOL * scale

    def breakaway(self, t, x, region):
        """> 0 iff |applied torque| > F_s at omega_m = 0 (scaled by 1/inertia)."""
        F_s = self.p.F_s
        return max(self.motor_acc_at_zero(t, x, region, 0, F_s), -self.motor_acc_at_zero(t, x, region, 0, -F_s))

    def contact_torque(self, t, x, m: Mode):
        """Constraint torque T of the rigid pair (hybrid4) in mode m [N m]."""
        m = self.effective(x, m)
        tau = self.torque(t, x, m.side)
        f_m = dyn.motor_friction_branch(x[3], self.p, self.friction, m.side, m.line)
        return dyn.hybrid4_contact_torque_given(x, tau, self.p, f_m)[1]

    # -- guards ----------------------------------------------------------------------
    def guards(self, m: Mode) -> list:
        p = self.p
        out = []
        if self.kind == "hybrid4":
            if m.region == 0:
                out.append(_Guard("gap closes (q = alpha_r)", lambda t, x: x[2] - p.k_g * x[0] - p.alpha_r, +1))
                out.append(_Guard("gap closes (q = -alpha_l)", lambda t, x: x[2] - p.k_g * x[0] + p.alpha_l, -1))
            elif m.side != 0:
                out.append(_Guard("mesh torque reverses", lambda t, x: self.contact_torque(t, x, m), -m.region))
        elif self.kind == "physical":
            if m.region == 0:
                out.append(_Guard("corner q = alpha_r", lambda t, x: x[2] - p.k_g * x[0] - p.alpha_r, +1))
                out.append(_Guard("corner q = -alpha_l", lambda t, x: x[2] - p.k_g * x[0] + p.alpha_l, -1))
            elif m.region > 0:
                out.append(_Guard("corner q = alpha_r", lambda t, x: x[2] - p.k_g * x[0] - p.alpha_r, -1))
            else:
                out.append(_Guard("corner q = -alpha_l", lambda t, x: x[2] - p.k_g * x[0] + p.alpha_l, +1))
        if not self.has_jump:
            return out
        if m.hold == HOLD_THROUGH:
            out.append(_Guard("|omega_m| = v_sw", lambda t, x: abs(x[3]) - self.v_sw, +1))
            out.append(_Guard("friction jump appears", lambda t, x: self.jump_excess(t, x, m.region), +1))
        elif m.side != 0:
            s = m.side
            out.append(_Guard("omega_m = 0", lambda t, x: x[3], -s))
            if self.has_lines:
                out.append(_Guard("|omega_m| = v_sw", lambda t, x: s * x[3] - self.v_sw, +1 if m.line == 1 else -1))
        elif m.hold == HOLD_STICTION:
            out.append(_Guard("breakaway (|A| = F_s)", lambda t, x: self.breakaway(t, x, m.region), +1))
        else:
            out.append(_Guard("slip + (Filippov exit)", lambda t, x: self.net(t, x, m.region, +1), +1))
            out.append(_Guard("slip - (Filippov exit)", lambda t, x: -self.net(t, x, m.region, -1), +1))
        return out

    # -- transitions -----------------------------------------------------------------
    def select_at_zero(self, t, x, region, came_from, exiting=None):
        """(side, hold) of the motor at omega_m = 0.

        ``came_from`` is the side before (0: none); ``exiting`` names the stuck-mode guard
        that just fired ('breakaway', 'slip +', 'slip -'), which is then trusted: at its
        root the deciding quantity is zero up to rounding, so it is not re-tested.
        """
        net_up = self.net(t, x, region, +1)
        net_down = self.net(t, x, region, -1)
        if exiting in ("slip +", "slip -"):
            s = 1 if exiting == "slip +" else -1
            if s * (net_up if s > 0 else net_down) >= -SLACK_ACC:
                return s, HOLD_NONE
        elif exiting == "breakaway":
            a0 = self.motor_acc_at_zero(t, x, region, 0, 0.0)
            s = 1 if a0 >= 0.0 else -1
            for side in (s, -s):
                if side * (net_up if side > 0 else net_down) >= -SLACK_ACC:
                    return side, HOLD_NONE
            return 0, HOLD_FILIPPOV
        elif self.sliding == "cross" and came_from != 0:
            return -came_from, HOLD_NONE  # diagnostic: never stick, always cross
        elif self.stiction and self.breakaway(t, x, region) <= 0.0:
            return 0, HOLD_STICTION
        elif not self.stiction and self.jump_excess(t, x, region) <= 0.0:
            # removable: the closed-loop field is continuous here; pass through, no events
            a = 0.5 * (net_up + net_down)
            s = (1 if a > 0.0 else -1) if a != 0.0 else (-came_from if came_from != 0 else 1)
            return s, HOLD_THROUGH
        up, down = net_up > 0.0, net_down < 0.0
        if up and down:  # repulsive surface: follow the sign of the applied torque
            a0 = self.motor_acc_at_zero(t, x, region, 0, 0.0)
            return (1 if a0 >= 0.0 else -1), HOLD_NONE
        if up:
            return 1, HOLD_NONE
        if down:
            return -1, HOLD_NONE
        return 0, HOLD_FILIPPOV

    def line_of(self, w):
        if not self.has_lines:
            return 1
        return int(two_line_branch(w, self.p.a1, self.p.b1, self.p.a2, self.p.b2))

    def settle(self, t, x, region, came_from, exiting=None):
        """Friction branch and (hybrid4) contact consistent with state x: (Mode, x)."""
        x = np.array(x, dtype=float)
        for _ in range(3):
            if not self.has_jump:
                side, hold = 1, HOLD_NONE
            elif x[3] != 0.0:
                side, hold = (1 if x[3] > 0.0 else -1), HOLD_NONE
            else:
                side, hold = self.select_at_zero(t, x, region, came_from, exiting)
            m = Mode(region, side, self.line_of(x[3]), hold)
            if side == 0 and self.kind == "hybrid4" and region != 0:
                x[1] = 0.0  # the pair rests
            if self.kind == "hybrid4" and region != 0 and side != 0:
                if exiting is not None:
                    # leaving a stuck contact: the pair rests and T = 0 at this instant;
                    # the motor keeps pushing the flank iff it moves towards it
                    if side != region:
                        region = 0
                        continue
                elif self.contact_torque(t, x, m) * region < 0.0:  # the flanks would pull apart
                    region = 0
                    continue
            return m, x
        return m, x

    def initial(self, x0):
        p = self.p
        q = x0[2] - p.k_g * x0[0]
        x = np.array(x0, dtype=float)
        region = 0
        if self.kind == "hybrid4":
            tol = 1e-12 * max(1.0, abs(x0[2]))
            if q > p.alpha_r + tol or q < -p.alpha_l - tol:
                raise GtsctlInputError(
                    f"x0 gives q = {q!r} rad outside the gap [-alpha_l, alpha_r] = [{-p.alpha_l!r}, {p.alpha_r!r}]: "
                    "the rigid hybrid4 model cannot start with the teeth interpenetrating"
                )
            if q >= p.alpha_r - tol or q <= -p.alpha_l + tol:
                region = 1 if q >= p.alpha_r - tol else -1
                x = np.array(dyn.hybrid4_impact(x, p), dtype=float)
        elif self.kind == "physical":
            qd = x0[3] - p.k_g * x0[1]
            if q > p.alpha_r or (q == p.alpha_r and qd > 0.0):
                region = 1
            elif q < -p.alpha_l or (q == -p.alpha_l and qd < 0.0):
                region = -1
        return self.settle(0.0, x, region, 0)

    def transition(self, guard: str, t, x, m: Mode):
        """New (Mode, state) after ``guard`` fired at (t, x) in mode m."""
        x = np.array(x, dtype=float)
        p = self.p
        if guard.startswith("gap closes"):
            region = 1 if "alpha_r" in guard else -1
            x = np.array(dyn.hybrid4_impact(x, p), dtype=float)
            return self.settle(t, x, region, m.side)
        if guard == "mesh torque reverses":
            if p.alpha_r + p.alpha_l == 0.0:  # no gap: the other flank takes over at once
                return Mode(-m.region, m.side, m.line, m.hold), x
            return Mode(0, m.side, m.line, m.hold), x
        if guard.startswith("corner"):
            if m.region == 0:
                region = 1 if "alpha_r" in guard else -1
            else:
                region = 0
            return Mode(region, m.side, m.line, m.hold), x
        if guard == "|omega_m| = v_sw":
            if m.hold == HOLD_THROUGH:  # leaves the neighbourhood of omega_m = 0 on line 2
                return Mode(m.region, 1 if x[3] > 0.0 else -1, 2, HOLD_NONE), x
            return Mode(m.region, m.side, 2 if m.line == 1 else 1, m.hold), x
        if guard == "friction jump appears":  # back to a frozen branch with its omega_m = 0 guard
            if x[3] == 0.0:
                return self.settle(t, x, m.region, m.side)
            return Mode(m.region, 1 if x[3] > 0.0 else -1, m.line, HOLD_NONE), x
        if guard == "omega_m = 0":
            x[3] = 0.0
            if self.kind == "hybrid4" and m.region != 0:
                x[1] = 0.0
            return self.settle(t, x, m.region, m.side)
        # leaving a stuck mode (breakaway or Filippov exit)
        x[3] = 0.0
        exiting = "breakaway" if guard.startswith("breakaway") else guard[:6]
        return self.settle(t, x, m.region, 0, exiting)


# --------------------------------------------------------------------------------------
# the simulator
# --------------------------------------------------------------------------------------
def _check_inputs(plant, friction, x0, t_final, controller, sliding, on_chatter, points, t_eval, rtol, atol,
                  max_event_rate, event_burst):
    if plant not in EVENT_PLANTS:
        raise GtsctlInputError(f"plant = {plant!r}; choose one of {', '.join(EVENT_PLANTS)}")
    if plant == "physical":
        fr = "viscous" if friction is None else friction
        if fr not in dyn.FRICTION_CODES:
            raise GtsctlInputError(f"friction = {friction!r}; choose one of {', '.join(dyn.FRICTION_CODES)}")
    else:
        if friction not in (None, "two-line"):
            raise GtsctlInputError(f"friction = {friction!r}: plant {plant!r} always uses 'two-line' friction")
        fr = "two-line"
    x0 = np.asarray(x0, dtype=float).ravel()
    if x0.size != 4 or not np.all(np.isfinite(x0)):
        raise GtsctlInputError(f"x0 = {x0.tolist()!r} must be 4 finite numbers (theta_l, omega_l, theta_m, omega_m)")
    if not (isinstance(t_final, (int, float)) and math.isfinite(t_final) and t_final > 0.0):
        raise GtsctlInputError(f"t_final = {t_final!r} must be a finite time > 0 [s]")
    if not callable(controller):
        if isinstance(controller, bool) or not isinstance(controller, (int, float)) or not math.isfinite(controller):
            raise GtsctlInputError(f"controller = {controller!r} must be a finite torque [N m] or a callable tau(t, x)")
    if sliding not in SLIDING_POLICIES:
        raise GtsctlInputError(f"sliding = {sliding!r}; choose one of {', '.join(SLIDING_POLICIES)}")
    if on_chatter not in ("raise", "stop"):
        raise GtsctlInputError(f"on_chatter = {on_chatter!r}; choose 'raise' or 'stop'")
    for name, val in (("rtol", rtol), ("atol", atol), ("max_event_rate", max_event_rate)):
        if not (math.isfinite(val) and val > 0.0):
            raise GtsctlInputError(f"{name} = {val!r} must be a finite number > 0")
    if isinstance(event_burst, bool) or not isinstance(event_burst, int) or event_burst < 1:
        raise GtsctlInputError(f"event_burst = {event_burst!r} must be an integer >= 1")
    if t_eval is None:
        if isinstance(points, bool) or not isinstance(points, int) or points < 2:
            raise GtsctlInputError(f"points = {points!r} must be an integer >= 2")
        t_eval = np.linspace(0.0, float(t_final), points)
    else:
        t_eval = np.asarray(t_eval, dtype=float).ravel()
        if (t_eval.size < 1 or not np.all(np.isfinite(t_eval)) or np.any(np.diff(t_eval) < 0.0)
                or t_eval[0] < 0.0 or t_eval[-1] > t_final):
            raise GtsctlInputError(f"t_eval must be sorted finite times in [0, t_final = {t_final!r}] s")
    return fr, x0, t_eval


def simulate_events(
    plant: str,
    params: GearboxParams = TABLE1,
    x0: Sequence[float] = (2.0, 0.5, 10.0, 1.0),
    t_final: float = 10.0,
    controller: float | Callable[[float, np.ndarray], float] = 0.0,
    *,
    friction: str | None = None,
    points: int = 1001,
    t_eval: Sequence[float] | None = None,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_step: float = math.inf,
    sliding: str = "stick",
    max_event_rate: float = 1000.0,
    event_burst: int = 50,
    on_chatter: str = "raise",
    refine: bool = True,
    max_nfev: int | None = None,
    state_limit: float = 1e8,
) -> EventSimResult:
    """Simulate a GTS plant with exact mode switching (guards located by root finding).

    Parameters
    ----------
    plant : {'hybrid4', 'physical', 'smooth'}
        Model (eqs. 8-11 with plastic impacts; eq. 1-3/7 with the exact dead zone;
        eqs. 17-18).
    params : GearboxParams
        Plant parameters.
    x0 : sequence of 4 floats
        Initial state (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s]).
    t_final : float
        End time [s]; the run starts at t = 0.
    controller : float or callable
        A constant motor torque [N m], or static state feedback ``tau = controller(t, x)``
        (e.g. :func:`fl_controller`).  A callback is evaluated with omega_m on the
        current friction branch: beyond omega_m = 0 it sees omega_m = +-1e-300, in a stuck
        mode exactly 0 (so sign(omega_m) in the controller switches with the plant's).
    friction : {'viscous', 'stribeck', 'two-line'}, optional
        Motor friction of the physical plant (default 'viscous'); hybrid4 and smooth
        always use 'two-line'.  Stribeck uses exact stiction (no Karnopp band).
    points : int
        Number of output points on [0, t_final] (ignored if ``t_eval`` is given).
    t_eval : sequence of float, optional
        Output times [s], sorted, within [0, t_final].  They do not affect the solver.
    method, rtol, atol, max_step
        Passed to :func:`scipy.integrate.solve_ivp` for every segment (DOP853: its
        7th-order dense output makes the event location accurate).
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
        simulated second; the paper's closed loop needs about 2000-9000).  A discontinuity
        the simulator does not know of, e.g. a relay inside the controller, makes the
        solver crawl; the budget turns that into an error instead of a hang.
    state_limit : float
        |state| [rad, rad/s] beyond which the run counts as diverged (default 1e8, as
        ``gtsctl.simulation.simulator.STATE_LIMIT``); an x0 beyond it is rejected as input, a state or
        derivative that leaves it (or is not finite) during the run raises.

    Returns
    -------
    EventSimResult

    Raises
    ------
    GtsctlInputError
        Bad input (the message names it).
    GtsctlNumericalError
        The event rate limit was exceeded (with ``on_chatter='raise'``), the evaluation
        budget was spent, a segment's solver failed, the controller returned a
        non-finite torque, or the state diverged (beyond ``state_limit`` or not finite).

    Examples
    --------
    >>> res = simulate_events('hybrid4', x0=[2, 0.5, 10, 1], t_final=10.0,
    ...                       controller=fl_controller(r=2.0))        # doctest: +SKIP
    """
    if not isinstance(params, GearboxParams):
        raise GtsctlInputError(f"params = {params!r} must be a GearboxParams")
    fr, x0, t_eval = _check_inputs(plant, friction, x0, t_final, controller, sliding, on_chatter, points, t_eval,
                                   rtol, atol, max_event_rate, event_burst)
    if not (isinstance(state_limit, (int, float)) and math.isfinite(state_limit) and state_limit > 0.0):
        raise GtsctlInputError(f"state_limit = {state_limit!r} must be a finite number > 0 [rad, rad/s]")
    state_limit = float(state_limit)
    if np.max(np.abs(x0)) > state_limit:
        raise GtsctlInputError(f"x0 = {x0.tolist()!r} is beyond the state limit {state_limit:g} [rad, rad/s]")
    fp = _FrozenPlant(plant, params, dyn.FRICTION_CODES[fr], controller, sliding)
    label = f"{plant}/{fr}" if plant == "physical" else plant
    t_final = float(t_final)
    window = event_burst / max_event_rate
    if max_nfev is None:
        nfev_limit = int(100_000 + 20_000 * t_final)
    elif isinstance(max_nfev, bool) or not isinstance(max_nfev, int) or max_nfev < 1:
        raise GtsctlInputError(f"max_nfev = {max_nfev!r} must be an integer >= 1")
    else:
        nfev_limit = max_nfev

    mode, x = fp.initial(x0)
    t = 0.0
    segments = []  # (t_start, t_end, OdeSolution or None, x_start, mode)
    timeline = []
    recent = collections.deque()
    nfev = 0
    status, message = "ok", f"reached t_final = {t_final:g} s"
    while True:
        guards = fp.guards(mode)
        evs = []
        for g in guards:
            def ev(tt, xx, _f=g.fun, _off=-g.direction * 1e-300):
                # an exact zero counts as "not crossed yet": a guard resting on 0 (a body at
                # rest on a corner) must not fire at every step, as scipy would make it
                val = _f(tt, xx)
                return val if val != 0.0 else _off
            ev.terminal = True
            ev.direction = g.direction
            evs.append(ev)
        m = mode
        budget = [nfev_limit - nfev]

        def rhs(tt, xx, _m=m, _b=budget):
            _b[0] -= 1
            if _b[0] < 0:
                raise _BudgetExceeded
            if not (np.all(np.isfinite(xx)) and np.max(np.abs(xx)) <= state_limit):
                raise _Diverged(tt, xx)
            dx = fp.rhs(tt, xx, _m)
            if not all(math.isfinite(v) for v in dx):
                raise _Diverged(tt, xx)
            return dx

        try:
            with np.errstate(over="ignore", invalid="ignore"):  # a divergence is caught above, not warned
                sol = solve_ivp(rhs, (t, t_final), x, method=method, rtol=rtol, atol=atol, max_step=max_step,
                                events=evs or None, dense_output=True)
        except _Diverged as exc:
            t_d, x_d = exc.args
            raise GtsctlNumericalError(
                f"the state diverged at t = {float(t_d):.6g} s: x = {np.asarray(x_d).tolist()!r} is not finite or "
                f"beyond {state_limit:g} (or its derivative is not finite), in mode "
                f"{dyn.describe_mode(fp.code(mode))!r}"
            ) from None
        except _BudgetExceeded:
            raise GtsctlNumericalError(
                f"solver crawling: {nfev_limit} right-hand-side evaluations used before t_final, in mode "
                f"{dyn.describe_mode(fp.code(mode))!r} after t = {t:.9g} s; a discontinuity that is no guard "
                "(e.g. inside the controller) or a stiff segment; raise max_nfev to insist"
            ) from None
        nfev += sol.nfev
        if sol.status == -1:
            raise GtsctlNumericalError(f"solver failed at t = {t:.9g} s in mode {dyn.describe_mode(fp.code(mode))!r}: "
                                       f"{sol.message}")
        t_end = float(sol.t[-1])
        segments.append((t, t_end, sol.sol if t_end > t else None, x.copy(), mode))
        if sol.status == 0:
            break
        # the earliest guard that fired
        hits = [(sol.t_events[i][0], i) for i in range(len(guards)) if len(sol.t_events[i])]
        t_e, i = min(hits)
        x_e = sol.y_events[i][0]
        if refine:
            t_e, x_e, nf = _refine_event(fp, m, guards[i], sol, t_e, x_e, method, rtol, atol)
            nfev += nf
        new_mode, x_new = fp.transition(guards[i].name, t_e, x_e, mode)
        old_code, new_code = fp.code(mode), fp.code(new_mode)
        if new_mode != mode or not np.array_equal(x_new, x_e):
            timeline.append(Event(float(t_e), old_code, new_code, guards[i].name))
        recent.append(t_e)
        while recent and recent[0] < t_e - window:
            recent.popleft()
        t, x, mode = float(t_e), x_new, new_mode
        if len(recent) > event_burst:
            names = collections.Counter(e.guard for e in timeline[-event_burst:])
            message = (f"chattering/Zeno: {len(recent)} events within {t_e - recent[0]:.3g} s before t = {t_e:.9g} s "
                       f"(limit {event_burst} per {window:g} s; max_event_rate = {max_event_rate:g}/s); guards: "
                       + ", ".join(f"{k} x{v}" for k, v in names.most_common()))
            if on_chatter == "raise":
                raise GtsctlNumericalError(message)
            status = "chattering"
            segments.append((t, t, None, x.copy(), mode))
            break
    t_stop = t if status != "ok" else t_final
    grid = t_eval[t_eval <= t_stop] if status != "ok" else t_eval
    X, tau, codes = _sample(fp, segments, grid)
    switch_count = sum(1 for e in timeline if e.old_mode != e.new_mode)
    return EventSimResult(plant=label, t=grid, x=X, tau=tau, mode=codes, events=timeline, switch_count=switch_count,
                          status=status, message=message, t_stop=t_stop, n_segments=len(segments), nfev=nfev)


def _refine_event(fp, m, guard, sol, t_e, x_e, method, rtol, atol):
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
        return fp.rhs(tt, xx, m)

    r1 = solve_ivp(rhs, (t_k, t_e), x_k, method=method, rtol=rtol, atol=atol)
    x1 = r1.y[:, -1]
    g1 = guard.fun(t_e, x1)
    f1 = np.asarray(rhs(t_e, x1), dtype=float)
    h = 1e-7 * (t_e - t_k)
    gd = (guard.fun(t_e + h, x1 + h * f1) - guard.fun(t_e - h, x1 - h * f1)) / (2.0 * h)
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


def _sample(fp: _FrozenPlant, segments, grid):
    """States, torque and mode code on ``grid`` from the segments (later segment wins at a tie)."""
    n = grid.size
    X = np.empty((4, n))
    tau = np.empty(n)
    codes = np.empty(n, dtype=int)
    starts = np.array([s[0] for s in segments])
    # index of the last segment starting at or before each grid time
    idx = np.searchsorted(starts, grid, side="right") - 1
    idx = np.clip(idx, 0, len(segments) - 1)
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
        if m.side == 0:  # held exactly
            xx[3] = 0.0
        X[:, sel] = xx
        codes[sel] = fp.code(m)
        for k, s in enumerate(sel):
            tau[s] = fp.torque(grid[s], X[:, s], fp.effective(X[:, s], m).side)
    return X, tau, codes

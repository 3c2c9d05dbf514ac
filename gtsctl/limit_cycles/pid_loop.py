"""The PID loop on the load angle around the physical plant, and its loop breaking.

Longer than 500 lines: the module notes below and the numpydoc sections and examples of its
public names (the code is under 300 lines); the loop, its law and its G(s) belong together.

The control law (motor-speed damping instead of a derivative of the error):

    tau = Kp e + Ki z - Kd omega_m,   e = r - theta_l,   dz/dt = e.

Closed around the physical plant (eq. 1 with the exact dead zone of eq. 2), the loop
has one nonlinearity on the mesh: the torque ``u = Dead(q)``, ``q = theta_m - k_g theta_l``.
Cutting the loop there leaves a linear system from ``u`` to ``q``, so that (with r
constant)

    q = -G(s) u,   u = Dead(q).

:func:`linear_part` extracts G(s) from the interconnected python-control system:
it linearizes the closed loop (``control.linearize``) once inside the gap (slope 0)
and once on a flank (slope k), and reads the injection of the mesh torque from the
difference of the two Jacobians, ``A_contact - A_gap = k b_T c_q`` (rank one, checked).
Then ``G = -c_q (sI - A_gap)^-1 b_T``.  By hand (see ``tests/test_pid_loop.py``):

    G(s) = [(J_l + k_g^2 J_m) s^3 + (c_l + k_g^2 (c_m + Kd)) s^2 + k_g Kp s + k_g Ki]
           / [s^3 (J_l s + c_l) (J_m s + c_m + Kd)].

The triple pole at s = 0 (integral action, and two free rigid-body angles when the
teeth are apart) means: for small mesh gain the loop is unstable, so the integrator
drives the gear through the gap (hunting), and the dc balance of a cycle is that the
mean mesh torque balances the steady load (zero here: ``J_l dw_l = k_g u - c_l w_l``
averaged over a period).

The equations are not retyped: the plant is :func:`gtsctl.models.dynamics.physical_rhs`, the
law is :func:`pid_torque`, used by the python-control controller, by the right-hand side
:meth:`PIDLoop.rhs`, and (its coefficients read off it) by the event engine's linear
controller (:meth:`PIDLoop.engine_data`).

Stick phase of the two-line model.  Eq. 7 alone has no stick phase: at omega_m = 0 the
term a1 sign(omega_m) flips with every solver step and a continuous solver chatters
(Filippov sliding) without advancing.  The stiction rule of eq. 3 (stuck while
omega_m = 0 and |applied torque| <= F_s; friction = applied torque) holds for the
linearized model as well, with breakaway level a1 (= F_s in Table 1: d1 touches the
Stribeck curve at (0+, F_s)).  :func:`two_line_stick_friction` adds it with Karnopp's
band ``|omega_m| <= v_stick``, exactly as :func:`gtsctl.models.friction.stribeck_friction`
does for the Stribeck model, and the loop with ``friction='two-line'`` uses it in
both views (:meth:`PIDLoop.rhs` and :meth:`PIDLoop.system`).  ``v_stick = 0`` gives
back eq. 7 as :func:`gtsctl.models.dynamics.physical_rhs` has it (no stick phase).
"""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import control as ct
import numpy as np

from gtsctl.models import dynamics as dyn
from gtsctl.models.backlash import dead_zone
from gtsctl.limit_cycles.describing import (AsymmetricDeadZoneDF, DeadZoneDF, StribeckFrictionDF, TwoLineFrictionDF)
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.reprs import html_summary
from gtsctl.validation import choice, instance, real_scalar
from gtsctl.models.friction import two_line_stick_friction
from gtsctl.params import GearboxParams
from gtsctl.systems.plants import DEFAULT_V_STICK, PLANT_OUTPUT_NAMES, STATE_NAMES, param_vector, physical_plant

__all__ = [
    "PIDGains",
    "pid_torque",
    "pid_controller",
    "two_line_stick_friction",
    "PIDLoop",
    "LinearPart",
    "linear_part",
    "FRICTION_CHOICES",
    "LOOP_STATES",
]

FRICTION_CHOICES = {"viscous": "viscous", "stribeck": "stribeck", "two-line": "two-line"}
"""Friction names accepted by :class:`PIDLoop` -> the plant's friction model (the names of
:data:`gtsctl.models.registry.FRICTION_MODELS`; 'two-line' is eq. 7 with the stick phase)."""

LOOP_STATES = ("theta_l", "omega_l", "theta_m", "omega_m", "z")
"""State order of :meth:`PIDLoop.rhs`: the plant's x1..x4 and the error integral z [rad s]."""


@dataclasses.dataclass(frozen=True)
class PIDGains:
    """Gains of ``tau = Kp e + Ki z - Kd omega_m``.

    Attributes
    ----------
    kp : float
        Proportional gain [N m/rad].
    ki : float
        Integral gain [N m/(rad s)].
    kd : float
        Motor-speed damping [N m s/rad].

    Raises
    ------
    GtsctlTypeError
        A gain that is not a number (a string, a bool).
    GtsctlInputError
        A gain that is not finite.

    See Also
    --------
    PIDLoop : the loop these gains close.

    Examples
    --------
    >>> import numpy as np
    >>> PIDGains(1.0, np.float32(0.25), 0)     # numpy scalars are numbers; stored as float
    PIDGains(kp=1.0, ki=0.25, kd=0.0)
    """

    kp: float
    ki: float
    kd: float

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            value = getattr(self, name)
            object.__setattr__(self, name, real_scalar(name, value))  # numpy scalars too; not bool or str


def pid_torque(theta_l, omega_m, z, r, kp, ki, kd):
    """The control law ``tau = Kp (r - theta_l) + Ki z - Kd omega_m`` [N m].

    The one definition of the law: the python-control block (:func:`pid_controller`), the
    right-hand side :meth:`PIDLoop.rhs` and the event engine's coefficients
    (:meth:`PIDLoop.engine_data`) all call it.  Works elementwise on arrays.

    Parameters
    ----------
    theta_l : float or ndarray
        Load angle [rad].
    omega_m : float or ndarray
        Motor speed [rad/s].
    z : float or ndarray
        Integral of the error ``e = r - theta_l`` [rad s].
    r : float or ndarray
        Reference of the load angle [rad].
    kp : float
        Proportional gain [N m/rad].
    ki : float
        Integral gain [N m/(rad s)].
    kd : float
        Motor-speed damping [N m s/rad].

    Returns
    -------
    float or ndarray
        Motor torque tau [N m].

    See Also
    --------
    pid_controller : the law as a python-control system.
    PIDGains : the three gains.

    Examples
    --------
    >>> round(pid_torque(0.25, 4.0, 3.0, 1.0, kp=2.0, ki=0.5, kd=0.1), 12)   # by hand: 2 (1 - 0.25) + 0.5 3 - 0.1 4
    2.6
    """
    return kp * (r - theta_l) + ki * z - kd * omega_m


def pid_controller(gains: PIDGains, name: str = "pid") -> ct.NonlinearIOSystem:
    """The law as a python-control system: inputs ``r, theta_l, omega_m``, state ``z``, output ``tau``.

    ``dz/dt = r - theta_l`` [rad], ``tau =`` :func:`pid_torque` [N m]; the gains are the
    system's parameters (``kp, ki, kd``), so ``params=`` of a python-control call overrides them.

    Parameters
    ----------
    gains : PIDGains
        Kp [N m/rad], Ki [N m/(rad s)], Kd [N m s/rad].
    name : str
        System name (the prefix of its signals in an interconnect).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``r`` [rad], ``theta_l`` [rad], ``omega_m`` [rad/s]; state ``z`` [rad s];
        output ``tau`` [N m].

    See Also
    --------
    PIDLoop.system : this block closed around the physical plant.
    pid_torque : the law it evaluates.

    Examples
    --------
    >>> pid = pid_controller(PIDGains(2.0, 0.5, 0.1))
    >>> pid.input_labels, pid.state_labels, pid.output_labels
    (['r', 'theta_l', 'omega_m'], ['z'], ['tau'])
    >>> u = [1.0, 0.25, 4.0]                       # r, theta_l, omega_m
    >>> float(pid.dynamics(0, [3.0], u)[0])         # dz/dt = r - theta_l = 0.75 (by hand)
    0.75
    >>> round(float(pid.output(0, [3.0], u)[0]), 12)  # 2 (1 - 0.25) + 0.5 3 - 0.1 4 = 2.6 N m (by hand)
    2.6
    """

    def updfcn(t, x, u, prm):
        return np.array([u[0] - u[1]])

    def outfcn(t, x, u, prm):
        return np.array([pid_torque(u[1], u[2], x[0], u[0], prm["kp"], prm["ki"], prm["kd"])])

    return ct.nlsys(updfcn, outfcn, name=name, inputs=["r", "theta_l", "omega_m"], states=["z"],
                    outputs=["tau"], params=dataclasses.asdict(gains))


def _two_line_stick_rhs(x, tau, p, v_stick):
    """Eq. 1 (exact dead zone) with :func:`two_line_stick_friction` on the motor."""
    T = dead_zone(x[2] - p.k_g * x[0], p.k_r, p.k_l, p.alpha_r, p.alpha_l)
    f_m = float(two_line_stick_friction(x[3], tau - T, p, v_stick))
    return dyn.physical_rhs_given(x, tau, p, T, f_m)


def _two_line_stick_plant(params: GearboxParams, v_stick: float, name: str) -> ct.NonlinearIOSystem:
    """The physical plant with two-line friction and its stick phase, as ``control.nlsys``.

    Same inputs, states and outputs as :func:`gtsctl.systems.plants.physical_plant`; the mode
    output adds ``MODE_STUCK`` while the band holds the motor.
    """

    def updfcn(t, x, u, prm):
        return np.array(_two_line_stick_rhs(x, u[0], param_vector(prm), v_stick), dtype=float)

    def outfcn(t, x, u, prm):
        p = param_vector(prm)
        q, T, mode = dyn.physical_out(x, u[0], p, dyn.FRICTION_TWO_LINE, v_stick)
        if abs(x[3]) <= v_stick and abs(u[0] - T) <= p.a1:
            mode += dyn.MODE_STUCK
        return np.array([x[0], x[1], x[2], x[3], q, T, mode], dtype=float)

    return ct.nlsys(updfcn, outfcn, name=name, inputs=["tau"], states=list(STATE_NAMES), outputs=list(PLANT_OUTPUT_NAMES),
                    params=params.to_dict())


@dataclasses.dataclass(frozen=True)
class LinearPart:
    """The linear part of the loop seen by the dead zone: ``q = -G(s) u``, ``u = Dead(q)``.

    Attributes
    ----------
    G : control.TransferFunction
        ``u -> -q`` [rad/(N m)].
    G_ss : control.StateSpace
        The same as a state-space system (the loop's five states).
    T_w : control.StateSpace
        ``u -> omega_m`` [rad/(s N m)]: the motor speed the cycle drives through friction.
    rank1_residual : float
        ``max |A_contact - A_gap - k b_T c_q| / max |A_contact - A_gap|`` for both flanks:
        how well the dead zone enters through q alone (finite-difference level, ~1e-8).
    c_m : float
        The viscous motor friction used [N m s/rad].

    See Also
    --------
    linear_part : builds it.
    gtsctl.limit_cycles.pid_prediction.predict_pid_loop : its harmonic balance with the dead zone.

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> lp = linear_part(TABLE1, PIDGains(1.0, 0.2, 0.02))
    >>> [round(float(p.real), 6) for p in np.sort_complex(lp.G_ss.poles())]   # -(c_m + Kd)/J_m, -c_l/J_l, s^3 (hand)
    [-12.0, -0.24, 0.0, 0.0, 0.0]
    >>> g = lp(1j * 1000.0)    # high frequency: G ~ -(J_l + k_g^2 J_m)/(J_l J_m w^2) = -0.75/0.005e6 (hand)
    >>> round(g.real / -1.5e-4, 2)
    1.0
    >>> lp(1j * np.array([1.0, 10.0, 100.0])).shape   # an array of s is evaluated in one call
    (3,)
    """

    G: ct.TransferFunction
    G_ss: ct.StateSpace
    T_w: ct.StateSpace
    rank1_residual: float
    c_m: float

    takes_arrays: ClassVar[bool] = True
    """:meth:`__call__` evaluates a whole array of ``s`` in one call (read by
    :func:`~gtsctl.limit_cycles.harmonic_balance.harmonic_balance` for its Nyquist grid)."""

    def __call__(self, s):
        """G at the complex frequency ``s`` [rad/(N m)]: a complex for a scalar ``s``, an array for an array.

        ``C (sI - A)^-1 B + D`` from the state space (no pole-zero cancellation), every ``s``
        in one batched :func:`numpy.linalg.solve`: python-control's ``StateSpace.__call__``
        (without slycot) solves the same systems one frequency at a time and re-tries
        ``import slycot`` on each call, which made a 2000-point Nyquist scan half of
        :func:`~gtsctl.limit_cycles.pid_prediction.predict_pid_loop` (issue 12).  At a pole:
        ``inf + nan j``, as python-control returns there.
        """
        s_arr = np.asarray(s, dtype=complex)
        A, B, C, D = (np.asarray(m, dtype=float) for m in (self.G_ss.A, self.G_ss.B, self.G_ss.C, self.G_ss.D))
        M = s_arr.reshape(-1, 1, 1) * np.eye(A.shape[0]) - A
        try:
            x = np.linalg.solve(M, np.broadcast_to(B, (M.shape[0],) + B.shape))
            g = (C @ x)[:, 0, 0] + D[0, 0]
        except np.linalg.LinAlgError:  # some s is a pole: point by point, inf there
            g = np.array([_solve_or_inf(Mi, B, C, D) for Mi in M])
        return complex(g[0]) if s_arr.ndim == 0 else g.reshape(s_arr.shape)

    def __repr__(self) -> str:
        num, den = (np.ravel(np.asarray(c, dtype=float)) for c in (self.G.num[0][0], self.G.den[0][0]))
        poles = np.sort_complex(self.G_ss.poles())
        return (f"LinearPart(G = u -> -q of order {den.size - 1}, dc {'integrator' if abs(den[-1]) < 1e-12 else 'finite'}, "
                f"poles [{', '.join(f'{p:.4g}' for p in poles)}], c_m={self.c_m:g} N m s/rad, "
                f"rank-1 residual {self.rank1_residual:.1e})")

    def _repr_html_(self) -> str:
        return html_summary("LinearPart", {"G": "u = Dead(q) [N m] -> -q [rad]", "order": self.G_ss.nstates,
                                           "poles": ", ".join(f"{p:.4g}" for p in np.sort_complex(self.G_ss.poles())),
                                           "c_m [N m s/rad]": f"{self.c_m:g}",
                                           "rank-1 residual": f"{self.rank1_residual:.1e}"})


def _solve_or_inf(M, B, C, D) -> complex:
    """``C M^-1 B + D`` for one frequency, ``inf + nan j`` where ``M = sI - A`` is singular."""
    try:
        return complex((C @ np.linalg.solve(M, B))[0, 0] + D[0, 0])
    except np.linalg.LinAlgError:
        return complex(np.inf, np.nan)


class PIDLoop:
    """The PID-on-load-angle loop around the physical plant.

    Parameters
    ----------
    params : GearboxParams
        Gearbox parameters (e.g. :data:`gtsctl.params.TABLE1`).
    gains : PIDGains
        Controller gains.
    friction : {'viscous', 'stribeck', 'two-line'}
        Motor friction of the plant ('two-line' = the model of eq. 7 with the stick phase
        of eq. 3, breakaway a1).
    r : float
        Constant reference of the load angle [rad].
    v_stick : float
        Karnopp band of the stiction [rad/s] (Stribeck and two-line) of the python-control
        view (:meth:`system`, :meth:`rhs`).  For the two-line model 0 means no stick phase
        there.  :func:`~gtsctl.limit_cycles.detection.simulate_pid_loop` runs the event
        engine, where the motor sticks at omega_m = 0 exactly and the band plays no part.

    Raises
    ------
    GtsctlInputError
        A bad friction, r or v_stick; a half-gap alpha_r or alpha_l beyond the state limit
        (:data:`gtsctl.models.dynamics.STATE_LIMIT`, 1e8 rad): from rest the motor would
        have to pass the limit, where a run counts as diverged, before it meets a flank, so
        no simulation of the loop could mean anything (issue 21: ``--gap 1e300`` was reported
        as "the signal settled").
    GtsctlTypeError
        ``params`` not a GearboxParams, ``gains`` not a PIDGains.

    See Also
    --------
    gtsctl.limit_cycles.pid_prediction.predict_pid_loop, gtsctl.limit_cycles.detection.simulate_pid_loop

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> loop = PIDLoop(TABLE1, PIDGains(kp=1.0, ki=0.2, kd=0.02), r=1.0)
    >>> loop
    PIDLoop(Kp=1, Ki=0.2, Kd=0.02, friction='viscous', r=1, alpha_r=0.001, alpha_l=0.002)
    """

    def __init__(self, params: GearboxParams, gains: PIDGains, friction: str = "viscous",
                 r: float = 0.0, v_stick: float = DEFAULT_V_STICK):
        instance("params", params, GearboxParams)
        instance("gains", gains, PIDGains)
        choice("friction", friction, FRICTION_CHOICES)
        r = real_scalar("r", r, unit="rad")
        if not real_scalar("v_stick", v_stick, unit="rad/s") >= 0.0:
            raise GtsctlInputError(f"v_stick = {v_stick!r} must be a finite speed >= 0 [rad/s]")
        for name in ("alpha_r", "alpha_l"):
            gap = getattr(params, name)
            if gap > dyn.STATE_LIMIT:  # contact lies beyond the states a run may reach (issue 21)
                raise GtsctlInputError(
                    f"{name} = {gap:g} rad (CLI --gap) is beyond the state limit {dyn.STATE_LIMIT:g} rad: the motor "
                    f"would pass the limit before it meets a flank, so the loop never closes in a simulation")
        self.params = params
        self.gains = gains
        self.friction = friction
        self.plant_friction = FRICTION_CHOICES[friction]
        self.r = float(r)
        self.v_stick = float(v_stick)
        self._code = dyn.FRICTION_CODES[self.plant_friction]
        self._p = params.vector()

    # -- python-control view ------------------------------------------------------
    def system(self) -> ct.InterconnectedSystem:
        """The closed loop as a ``control`` interconnect: input ``r``, outputs the plant's + ``tau``."""
        if self.plant_friction == "two-line":
            plant = _two_line_stick_plant(self.params, self.v_stick, name="plant")
        else:
            plant = physical_plant(self.params, friction=self.plant_friction, v_stick=self.v_stick, name="plant")
        pid = pid_controller(self.gains, name="pid")
        return ct.interconnect(
            [plant, pid],
            connections=[["plant.tau", "pid.tau"], ["pid.theta_l", "plant.theta_l"], ["pid.omega_m", "plant.omega_m"]],
            inplist=["pid.r"], inputs=["r"],
            outlist=["plant.theta_l", "plant.omega_l", "plant.theta_m", "plant.omega_m", "plant.q",
                     "plant.T_mesh", "pid.tau"],
            outputs=["theta_l", "omega_l", "theta_m", "omega_m", "q", "T_mesh", "tau"],
            ignore_outputs=["plant.mode"], name="pid_loop",
        )

    # -- fast view for solve_ivp --------------------------------------------------
    def rhs(self, t: float, y) -> list[float]:
        """d/dt of ``(theta_l, omega_l, theta_m, omega_m, z)`` (same kernels as :meth:`system`)."""
        g = self.gains
        tau = pid_torque(y[0], y[3], y[4], self.r, g.kp, g.ki, g.kd)
        if self._code == dyn.FRICTION_TWO_LINE:
            dx = _two_line_stick_rhs(y[:4], tau, self._p, self.v_stick)
        else:
            dx = dyn.physical_rhs(y[:4], tau, self._p, self._code, self.v_stick)
        return [dx[0], dx[1], dx[2], dx[3], self.r - y[0]]

    # -- the event engine's view ----------------------------------------------------
    def engine_data(self):
        """The physical plant's declaration data with this PID as a linear controller (state z).

        ``tau = C z + D [r, theta_l, omega_l, theta_m, omega_m]`` and ``dz/dt = A z + B [...]``
        with the coefficients read off :func:`pid_torque` and :meth:`rhs` (both linear), so the
        law keeps one definition.  Returns a :class:`~gtsctl.models.contracts.GtsData`.
        """
        from gtsctl.simulation.hybrid.gts import gts_config, gts_data

        g = self.gains
        def tau(th, w, z, r):
            return pid_torque(th, w, z, r, g.kp, g.ki, g.kd)

        D = [[tau(0.0, 0.0, 0.0, 1.0), tau(1.0, 0.0, 0.0, 0.0), 0.0, 0.0, tau(0.0, 1.0, 0.0, 0.0)]]
        C = [[tau(0.0, 0.0, 1.0, 0.0)]]
        e = [PIDLoop(self.params, g, "viscous", r=r).rhs(0.0, [th, 0.0, 0.0, 0.0, 0.0])[4]
             for r, th in ((1.0, 0.0), (0.0, 1.0))]  # dz/dt at unit r and unit theta_l
        B = [[e[0], e[1], 0.0, 0.0, 0.0]]
        c = gts_config("physical", self.plant_friction, r=self.r, linear="torque")
        return gts_data(self._p, self._p, c, (np.zeros((1, 1)), np.array(B), np.array(C), np.array(D)))

    def torque(self, y) -> float:
        """The control torque at the loop state ``y`` [N m]."""
        g = self.gains
        return pid_torque(y[0], y[3], y[4], self.r, g.kp, g.ki, g.kd)

    def mesh_angle(self, y):
        """``q = theta_m - k_g theta_l`` for loop states ``y`` (shape (5, ...)) [rad]."""
        return np.asarray(y[2]) - self.params.k_g * np.asarray(y[0])

    # -- describing-function ingredients --------------------------------------------
    def dead_zone_df(self) -> AsymmetricDeadZoneDF:
        """The mesh nonlinearity as a describing function (symmetric class when the sides agree)."""
        p = self.params
        if p.k_r == p.k_l and p.alpha_r == p.alpha_l:
            return DeadZoneDF(p.k_r, p.alpha_r)
        return AsymmetricDeadZoneDF.from_params(p)

    def friction_df(self):
        """Describing function of the motor friction (speed -> torque); None for viscous."""
        if self.plant_friction == "stribeck":
            return StribeckFrictionDF.from_params(self.params)
        if self.plant_friction == "two-line":
            return TwoLineFrictionDF.from_params(self.params)
        return None

    def linear_part(self, c_m: float | None = None) -> LinearPart:
        """G(s) seen by the dead zone, with viscous motor friction ``c_m`` (default the plant's)."""
        return linear_part(self.params, self.gains, c_m=c_m)

    def _repr_html_(self) -> str:
        g = self.gains
        return html_summary("PID loop", {"gains": f"Kp = {g.kp:g}, Ki = {g.ki:g}, Kd = {g.kd:g}",
                                         "friction": self.friction, "reference r [rad]": f"{self.r:g}",
                                         "half-gaps [rad]": f"{self.params.alpha_r:g}, {self.params.alpha_l:g}"})

    def __repr__(self) -> str:
        g = self.gains
        stick = f", v_stick={self.v_stick:g}" if self.plant_friction != "viscous" else ""
        return (f"PIDLoop(Kp={g.kp:g}, Ki={g.ki:g}, Kd={g.kd:g}, friction={self.friction!r}{stick}, r={self.r:g}, "
                f"alpha_r={self.params.alpha_r:g}, alpha_l={self.params.alpha_l:g})")


def linear_part(params: GearboxParams, gains: PIDGains, c_m: float | None = None) -> LinearPart:
    """Extract the linear part G(s) of the loop, ``q = -G(s) Dead(q)``, from the interconnect.

    The closed loop (viscous motor friction ``c_m``) is linearized with
    :func:`control.linearize` at a point inside the gap and at points on each flank.
    The loop is affine in each region, so the Jacobians are exact there; their
    difference is ``k b_T c_q`` with ``c_q = dq/dx`` (the ``q`` row of C), which gives
    the mesh-torque injection ``b_T``.  The gap is opened to 1 rad on each side for
    the extraction (G does not depend on it) so the finite differences of
    ``linearize`` stay inside one region.

    Parameters
    ----------
    params : GearboxParams
        Gearbox parameters.
    gains : PIDGains
        Controller gains.
    c_m : float, optional
        Viscous motor friction [N m s/rad] (may be an equivalent, even negative,
        damping from a friction describing function); default ``params.c_m``.

    Returns
    -------
    LinearPart

    Raises
    ------
    GtsctlNumericalError
        If the two flanks do not give the same injection (the dead zone would not
        enter through q alone): a modelling bug.
    GtsctlInputError
        A non-finite ``c_m``, or gains so large that the mesh stiffness is lost in rounding.

    See Also
    --------
    PIDLoop.linear_part : the same for a loop object.
    gtsctl.limit_cycles.harmonic_balance.harmonic_balance : solves ``1 + G N = 0`` with it.

    Examples
    --------
    README limit-cycle table, row 1 (symmetric gap 0.05 rad, stiffness 0.3, Kp 1, Ki 0.2,
    Kd 0.02): the cycle sits where G(j omega) is real (omega = 2.917 rad/s) and the dead
    zone's describing function at A = 0.1479 rad is -1/G there.

    >>> from gtsctl.limit_cycles.describing import DeadZoneDF
    >>> from gtsctl.params import TABLE1
    >>> sym = TABLE1.replace(alpha_r=0.05, alpha_l=0.05, k_r=0.3, k_l=0.3)
    >>> lp = linear_part(sym, PIDGains(1.0, 0.2, 0.02))
    >>> g = lp(1j * 2.91669)                              # README omega, 6 digits
    >>> round(abs(g.imag / g.real), 5)                    # on the negative real axis: phase -180 deg
    0.0
    >>> round(float(DeadZoneDF(0.3, 0.05).describing_function(0.147938)) * g.real, 4)   # N(A) G = -1
    -1.0
    >>> other = linear_part(TABLE1, PIDGains(1.0, 0.2, 0.02))(2j)   # Table 1's gaps and flanks
    >>> bool(abs(lp(2j) - other) < 1e-9 * abs(other))    # gap and stiffness are in N, not in G (hand G, module notes)
    True
    """
    c_m = params.c_m if c_m is None else float(c_m)
    if not math.isfinite(c_m):
        raise GtsctlInputError(f"c_m = {c_m!r} must be finite [N m s/rad]")
    wide = params.replace(alpha_r=1.0, alpha_l=1.0)
    loop = PIDLoop(wide, gains, "viscous")
    sys = loop.system()
    prm = {"c_m": c_m}
    labels = sys.state_labels
    i_thm = labels.index("plant_theta_m") if "plant_theta_m" in labels else 2
    out = sys.output_labels
    iq, iw = out.index("q"), out.index("omega_m")

    def jac(q0):
        x0 = np.zeros(sys.nstates)
        x0[i_thm] = q0
        lin = ct.linearize(sys, x0, [0.0], params=prm)
        return np.asarray(lin.A), np.asarray(lin.C)

    A_gap, C = jac(0.0)
    c_q = C[iq]
    c_w = C[iw]
    injections, resid = [], 0.0
    for q0, k in ((2.0, params.k_r), (-2.0, params.k_l)):
        A_c, _ = jac(q0)
        D = A_c - A_gap
        b_T = D @ c_q / (k * (c_q @ c_q))
        resid = max(resid, float(np.max(np.abs(D - k * np.outer(b_T, c_q))) / np.max(np.abs(D))))
        injections.append(b_T)
    b_T = injections[0]
    bad = not (np.all(np.isfinite(A_gap)) and np.all(np.isfinite(b_T))) or resid > 1e-6 or \
        np.max(np.abs(injections[0] - injections[1])) > 1e-6 * np.max(np.abs(b_T))
    scale = float(np.max(np.abs(A_gap))) if np.all(np.isfinite(A_gap)) else math.inf
    share = float(np.max(np.abs(D)))
    if bad and not scale * 1e-8 < share:  # the mesh stiffness drowns in the rounding of the gains' entries
        raise GtsctlInputError(
            f"gains kp={gains.kp:g}, ki={gains.ki:g}, kd={gains.kd:g} are too large next to the mesh stiffness "
            f"(k_r={params.k_r:g}, k_l={params.k_l:g} N m/rad): the loop's Jacobian reaches {scale:.3g} and the "
            f"dead zone's part of it ({share:.3g}) is lost in rounding; use gains within ~1e8 times the stiffness")
    if bad:
        raise GtsctlNumericalError(f"loop breaking: the dead zone does not enter through q alone (residual {resid:.3g})")
    # named signals: u = Dead(q) [N m] in, -q [rad] out (else python-control titles plots "G$converted")
    G_ss = ct.ss(A_gap, -b_T.reshape(-1, 1), c_q.reshape(1, -1), 0.0, name="G", inputs=["u"], outputs=["minus_q"])
    T_w = ct.ss(A_gap, b_T.reshape(-1, 1), c_w.reshape(1, -1), 0.0, name="T_w", inputs=["u"], outputs=["omega_m"])
    G = ct.tf(G_ss, name="G")
    return LinearPart(G=G, G_ss=G_ss, T_w=T_w, rank1_residual=resid, c_m=c_m)

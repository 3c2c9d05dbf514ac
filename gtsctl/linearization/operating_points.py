"""Operating points of the three plants: equilibria and steady-rotation trims.

A GTS never has an isolated equilibrium: shifting both angles by the same load angle
(theta_l -> theta_l + d, theta_m -> theta_m + k_g d) changes nothing.  And under a
constant torque it does not come to rest, it *rotates*: the angles grow while the
velocities and the backlash angle ``q = theta_m - k_g theta_l`` stay constant.  Both
cases are one problem here, a **velocity trim**:

    fix theta_l and the motor speed omega_m; find omega_l, theta_m (i.e. q) and tau with
    theta_l' = omega_m / k_g   (so that q' = omega_m - k_g omega_l = 0),
    omega_l' = 0,  omega_m' = 0.

``omega_m = 0`` gives an equilibrium, ``omega_m != 0`` a steady rotation.  The root is
found by :func:`control.find_operating_point`; ``omega_m`` is imposed as the output
``omega_m`` (so that unknowns and equations balance, 4 = 4).  The hybrid4 contact rule
is rigid: every q on a flank is a valid contact, so q is not an unknown there; it is
fixed at the guess and the equation omega_l' = omega_m'/k_g (redundant in contact) is
dropped from the root problem -- and checked afterwards like every other equation.

Failures are reported, never returned: ``find_operating_point`` returns ``None`` states
when :func:`scipy.optimize.root` gives up, and can report success for a point that does
not solve the equations (``root_method='lm'`` returns a least-squares point).  Both become
:class:`~gtsctl.errors.GtsctlNumericalError` naming the plant and the requested point.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Iterator

import control as ct
import numpy as np

from gtsctl.models import dynamics as dyn
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.params import TABLE1, GearboxParams
from gtsctl.systems.plants import PLANT_KINDS, STATE_NAMES, make_plant
from gtsctl.validation import choice, instance, real_scalar, shown
from gtsctl.vocabulary import new_form

__all__ = [
    "Trim",
    "find_trim",
    "find_equilibrium",
    "plant_friction",
    "velocity_residual",
    "DEFAULT_TRIM_TOL",
]

DEFAULT_TRIM_TOL = 1e-8
"""Largest accepted |omega_l'|, |omega_m'| [rad/s^2] and |q'| [rad/s] at a trim."""

_FLANK_OFFSET = 0.01
"""Default guess: this far onto the flank in the direction of motion [rad]."""


def plant_friction(plant: str, friction: str | None) -> str:
    """The motor-friction model of ``plant``: ``friction`` checked, or the plant's default.

    ``physical`` takes ``'viscous'`` (default), ``'stribeck'`` or ``'two-line'``;
    ``hybrid4`` and ``smooth`` are built on the two-line model (eq. 7) and accept only it.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
    friction : str or None
        Requested model; None for the plant's default.

    Returns
    -------
    str

    Raises
    ------
    GtsctlInputError
        Unknown plant, unknown friction model, or a friction model the plant does not have.

    See Also
    --------
    gtsctl.systems.plants.make_plant

    Examples
    --------
    >>> plant_friction("physical", None), plant_friction("hybrid4", None)
    ('viscous', 'two-line')
    """
    choice("plant", plant, PLANT_KINDS)
    if friction is not None:
        choice("friction", friction, tuple(dyn.FRICTION_CODES))
    if plant == "physical":
        friction = "viscous" if friction is None else friction
        if friction not in dyn.FRICTION_CODES:
            raise GtsctlInputError(
                f"friction = {friction!r}; the physical plant takes one of {', '.join(dyn.FRICTION_CODES)}"
            )
        return friction
    if friction not in (None, "two-line"):
        raise GtsctlInputError(f"friction = {friction!r}: the {plant} plant has two-line friction (eq. 7) only")
    return "two-line"


def _plant(plant: str, params: GearboxParams, friction: str) -> ct.NonlinearIOSystem:
    options = {"friction": friction} if plant == "physical" else {}
    return make_plant(plant, params, **options)


def velocity_residual(xdot: np.ndarray, k_g: float) -> float:
    """max(|omega_l'|, |omega_m'|, |q'|) of a state derivative: 0 at an exact trim.

    Parameters
    ----------
    xdot : array_like, shape (4,)
        (theta_l', omega_l', theta_m', omega_m') [rad/s, rad/s^2, rad/s, rad/s^2].
    k_g : float
        Gear ratio [-]; q' = theta_m' - k_g theta_l'.

    Returns
    -------
    float
        [rad/s^2 or rad/s].

    See Also
    --------
    find_trim : accepts a point when this is below ``tol``.

    Examples
    --------
    >>> velocity_residual([0.2, 0.0, 1.0, 0.0], k_g=5.0)   # omega_l = omega_m/k_g, no accelerations
    0.0
    """
    xdot = np.asarray(xdot, dtype=float)
    return float(max(abs(xdot[1]), abs(xdot[3]), abs(xdot[2] - k_g * xdot[0])))


@dataclasses.dataclass(frozen=True)
class Trim:
    """A velocity trim (equilibrium or steady rotation) of one plant.

    Unpacks like python-control's ``OperatingPoint``: ``x, u = trim``.

    Attributes
    ----------
    plant, friction : str
        Plant kind and motor-friction model.
    params : GearboxParams
        The parameters it was computed with.
    states : ndarray, shape (4,)
        (theta_l, omega_l, theta_m, omega_m) [rad, rad/s, rad, rad/s].
    tau : float
        The motor torque that holds the trim [N m].
    xdot : ndarray, shape (4,)
        State derivative there: (omega_m/k_g, ~0, omega_m, ~0).
    residual : float
        :func:`velocity_residual` of ``xdot``.
    root_message : str
        What :func:`scipy.optimize.root` said.

    See Also
    --------
    find_trim, find_equilibrium : build it.
    gtsctl.linearization.linearize.linearize_trim : linearizes at it.

    Examples
    --------
    >>> trim = find_trim("physical", omega_m=1.0)
    >>> x, u = trim
    >>> round(trim.q, 6), round(float(u[0]), 6)   # hand: q = alpha_r + c_l (omega_m/k_g)/(k_g k_r) = 0.001 + 0.016
    (0.017, 0.1048)
    """

    plant: str
    friction: str
    params: GearboxParams
    states: np.ndarray
    tau: float
    xdot: np.ndarray
    residual: float
    root_message: str

    @property
    def omega_m(self) -> float:
        """Motor speed [rad/s]."""
        return float(self.states[3])

    @property
    def q(self) -> float:
        """Backlash angle theta_m - k_g theta_l [rad]."""
        return float(self.states[2] - self.params.k_g * self.states[0])

    @property
    def kind(self) -> str:
        """``'equilibrium'`` (omega_m = 0) or ``'steady rotation'``."""
        return "equilibrium" if self.omega_m == 0.0 else "steady rotation"

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter((self.states, np.array([self.tau])))

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {
            "plant": self.plant, "friction": self.friction, "kind": self.kind,
            "states": dict(zip(STATE_NAMES, map(float, self.states))), "tau": self.tau, "q": self.q,
            "residual": self.residual,
        }

    def __repr__(self) -> str:
        x = ", ".join(f"{n}={v:.6g}" for n, v in zip(STATE_NAMES, self.states))
        return (f"Trim({self.plant}/{self.friction} {self.kind}: {x}, q={self.q:.6g} rad, "
                f"tau={self.tau:.6g} N m, residual={self.residual:.2g})")


@new_form("find_trim(plant, *, params=..., omega_m=0.0, theta_l=0.0, ...)", positional=1)
def find_trim(
    plant: str,
    *,
    params: GearboxParams = TABLE1,
    omega_m: float = 0.0,
    theta_l: float = 0.0,
    q_guess: float | None = None,
    tau_guess: float = 0.0,
    friction: str | None = None,
    tol: float = DEFAULT_TRIM_TOL,
    root_method: str | None = None,
) -> Trim:
    """Velocity trim at motor speed ``omega_m``: equilibrium (0) or steady rotation.

    Solves omega_l = omega_m/k_g, omega_l' = 0, omega_m' = 0 for (omega_l, theta_m, tau)
    with :func:`control.find_operating_point` (for hybrid4 theta_m is fixed by the guess,
    see the module notes).

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
        The plant.
    params : GearboxParams
        Gearbox parameters (default Table 1).
    omega_m : float
        Motor speed [rad/s]; 0 asks for an equilibrium.
    theta_l : float
        Load angle where the trim is placed (the problem is invariant to it) [rad].
    q_guess : float, optional
        Initial guess for q [rad].  Default: 0 (mid-gap) at rest, otherwise 0.01 rad onto
        the flank that drives the motion (``alpha_r + 0.01`` for omega_m > 0).
    tau_guess : float
        Initial guess for the torque [N m].
    friction : str, optional
        Motor friction of the physical plant (see :func:`plant_friction`).
    tol : float
        Accepted :func:`velocity_residual` [rad/s^2, rad/s].
    root_method : str, optional
        Passed to :func:`scipy.optimize.root` through ``find_operating_point``.

    Returns
    -------
    Trim

    Raises
    ------
    GtsctlInputError
        Bad plant/friction name or a non-finite number.
    GtsctlNumericalError
        The root finder gave up (``find_operating_point`` returned ``None`` states), or
        its point does not satisfy the trim equations to ``tol`` (no such trim exists,
        e.g. hybrid4 inside the gap, or a torque below the friction minimum).

    See Also
    --------
    gtsctl.linearization.linearize.linearize_trim : the linear model at the trim.
    find_equilibrium : the rest case, omega_m = 0.

    Examples
    --------
    >>> trim = find_trim("physical", omega_m=1.0)
    >>> round(trim.tau, 6)   # c_m + c_l/k_g^2 = 0.1 + 0.12/25 [N m s/rad] times 1 rad/s
    0.1048
    """
    friction = plant_friction(plant, friction)
    instance("params", params, GearboxParams)
    omega_m = real_scalar("omega_m", omega_m, unit="rad/s")
    theta_l = real_scalar("theta_l", theta_l, unit="rad")
    tau_guess = real_scalar("tau_guess", tau_guess, unit="N m")
    tol = real_scalar("tol", tol, positive=True)
    instance("root_method", root_method, str, allow_none=True)
    if q_guess is None:
        if omega_m > 0.0:
            q_guess = params.alpha_r + _FLANK_OFFSET
        elif omega_m < 0.0:
            q_guess = -params.alpha_l - _FLANK_OFFSET
        else:
            q_guess = 0.0
    else:
        q_guess = real_scalar("q_guess", q_guess, unit="rad")

    k_g = params.k_g
    sys = _plant(plant, params, friction)
    x0 = [theta_l, omega_m / k_g, q_guess + k_g * theta_l, omega_m]
    dx0 = [omega_m / k_g, 0.0, omega_m, 0.0]
    y0 = np.zeros(sys.noutputs)
    y0[STATE_NAMES.index("omega_m")] = omega_m
    if plant == "hybrid4":  # rigid contact: q is not an unknown (module notes)
        ix, idx = [0, 2], [0, 3]
    else:
        ix, idx = [0], [0, 1, 3]
    where = f"{plant} plant ({friction} friction), omega_m = {shown(omega_m)} rad/s, q guess = {shown(q_guess)} rad"
    with warnings.catch_warnings():
        # kernels may overflow/divide while the root finder probes far-away points
        warnings.simplefilter("ignore", RuntimeWarning)
        op = ct.find_operating_point(
            sys, x0, [tau_guess], y0, ix=ix, idx=idx, iy=[STATE_NAMES.index("omega_m")], dx0=dx0,
            root_method=root_method,
        )
    message = " ".join(str(getattr(op.result, "message", "")).split())
    if op.states is None or op.inputs is None:
        raise GtsctlNumericalError(
            f"no operating point for the {where}: control.find_operating_point returned None "
            f"(scipy root: {message})"
        )
    states = np.asarray(op.states, dtype=float)
    tau = float(np.asarray(op.inputs, dtype=float)[0])
    if not (np.all(np.isfinite(states)) and math.isfinite(tau)):
        raise GtsctlNumericalError(f"no operating point for the {where}: the root finder returned non-finite values")
    xdot = np.asarray(sys._rhs(0.0, states, np.array([tau])), dtype=float)
    residual = velocity_residual(xdot, k_g)
    if not residual <= tol:
        raise GtsctlNumericalError(
            f"no operating point for the {where}: the root finder's point (q = "
            f"{states[2] - k_g * states[0]:.6g} rad, tau = {tau:.6g} N m) leaves a residual "
            f"{residual:.3g} > tol = {tol:.3g} (omega_l' = {xdot[1]:.3g}, omega_m' = {xdot[3]:.3g} "
            f"rad/s^2, q' = {xdot[2] - k_g * xdot[0]:.3g} rad/s; scipy root: {message})"
        )
    return Trim(plant, friction, params, states, tau, xdot, residual, message)


def find_equilibrium(plant: str, params: GearboxParams = TABLE1, **options) -> Trim:
    """Equilibrium (all speeds zero): :func:`find_trim` with ``omega_m = 0``.

    At rest q lies in the gap (the flanks would push the bodies) and tau balances the
    friction at zero speed (0 for the sign-type models, whose sign(0) = 0).  For the
    smooth model q is the unique zero of Ts.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
    params : GearboxParams
    **options
        Passed to :func:`find_trim` (not ``omega_m``).

    Returns
    -------
    Trim

    See Also
    --------
    find_trim

    Examples
    --------
    >>> eq = find_equilibrium("physical")
    >>> eq.tau, eq.q                           # at rest mid-nothing: no torque, q = 0 inside the gap
    (0.0, 0.0)
    """
    if "omega_m" in options:
        raise GtsctlInputError("find_equilibrium fixes omega_m = 0; use find_trim for a steady rotation")
    return find_trim(plant, params=params, omega_m=0.0, **options)

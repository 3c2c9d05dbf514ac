"""Linearization of the three plants, with honest treatment of non-differentiable points.

Longer than 500 lines: the numpydoc sections and examples of its public classes and
functions (the code is under 480 lines; the Jacobians live in ``jacobians.py``).

``linearize(plant, x, tau)`` returns the Jacobians of the plant at (x, tau) as a
``control.StateSpace`` with the input ``tau``, the four states and the outputs
``theta_l, omega_l, theta_m, omega_m, q, T_mesh`` (the integer ``mode`` output is a
label, not a signal: it is not linearized).  Two methods:

* ``'analytic'`` (default): the Jacobians below, built from the *derivatives* the model
  modules export -- :func:`~gtsctl.models.backlash.dead_zone_slope`,
  :func:`~gtsctl.models.backlash.smooth_dead_zone_d1`, :func:`~gtsctl.models.friction.stribeck_curve_d1`,
  :func:`~gtsctl.models.friction.two_line_branch` (slope b_i) -- evaluated on the same branch the
  kernels of :mod:`gtsctl.models.dynamics` take at that point.
* ``'numeric'``: central differences on the python-control plant, with a relative step
  (:data:`~gtsctl.linearization.jacobians.NUMERIC_REL_STEP` times max(1, |x_i|)), checked against the analytic Jacobians at a
  differentiable point (a warning when they disagree by more than :data:`~gtsctl.linearization.jacobians.NUMERIC_CHECK_RTOL`); refused as numerical trouble where a torque or state is so large that the steps change
  xdot below its rounding, :func:`~gtsctl.linearization.jacobians.require_resolved`).

**Non-differentiable points.**  The models switch on surfaces s(x, tau) = 0:

==============================  ============================================  ===========
surface                         what switches                                  plants
==============================  ============================================  ===========
q = alpha_r, q = -alpha_l        corners of the exact dead zone (eq. 2)         physical,
                                 (slope 0 <-> k_r, k_l; hybrid4: the mode)      hybrid4
omega_m = 0                      Coulomb term a_i sign(w) (eq. 7) or Stribeck   two-line,
                                 F_s sign(w) with stiction (eq. 3)              stribeck
|omega_m| = v_sw                 friction line d1 <-> d2 (eq. 6-7: b1 <-> b2)   two-line
Ts(q) = 0                        B of eq. 15 is J_m at this single q, J_m +      smooth
                                 J_l/k_g^2 on both sides (|sign(Ts)|)
T_mesh = 0 on a flank            hybrid4 contact <-> release                     hybrid4
==============================  ============================================  ===========

A finite difference across such a surface is a spike, not a derivative: forward
differences at omega_m = 0 with the two-line friction give A[3, 3] = -a1/(1e-6 J)
~ -5e7 1/s (smooth plant).  So a point is **at** a surface when a perturbation of at most
``band`` in every state and in tau can reach it:
``|s(x, tau)| <= band * (||ds/dx||_1 + |ds/dtau|)`` (``band`` = 1e-6 by default, the step of
:func:`control.linearize`; e.g. 6e-6 rad in q for k_g = 5; a central difference of method
'numeric' that still crosses a surface shows as a disagreement with the analytic Jacobians), widened by the Karnopp stick
band ``v_stick`` for the Stribeck friction.  Such a surface is reported as
non-differentiable only if the pieces actually differ there (Jacobians or vector field
differ by more than 0.1 %): a hybrid4 corner where the bodies separate anyway is smooth.
At a non-differentiable point there is no single linearization: the result carries
``nondifferentiable`` (the reasons) and ``one_sided``, the analytic linearizations of each
adjacent piece, evaluated at the point moved onto that side by ``2 * band`` (scaled as
above) -- or, for the hybrid4 release surface, with the mode forced.  One-sided models
always use the analytic Jacobians (finite differences cannot take one-sided steps).

Transfer functions tau -> theta_l come from a minimal realization (orthogonal Krylov
bases of the controllable and then the observable subspace), so the uncontrollable
q' mode of the rigid hybrid4 contact and the decoupled gap cancel exactly; in the gap
of the physical and hybrid4 plants theta_l does not respond to tau at all (transfer
function 0).
"""


from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Sequence

import control as ct
import numpy as np

from gtsctl.reprs import html_summary
from gtsctl.models import dynamics as dyn
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.linearization.operating_points import Trim, plant_friction
from gtsctl.params import TABLE1, GearboxParams
from gtsctl.validation import choice, instance, real_scalar, real_vector, shown
from gtsctl.vocabulary import new_form, retired
from gtsctl.systems.plants import DEFAULT_V_STICK, STATE_NAMES, make_plant
from gtsctl.linearization.jacobians import friction_code, hybrid4_in_contact, analytic_jacobian  # noqa: F401
from gtsctl.linearization.jacobians import (NUMERIC_CHECK_RTOL, NUMERIC_REL_STEP, compare_numeric,  # noqa: F401
                                            numeric_jacobian, require_finite, require_resolved)
from gtsctl.linearization.realization import TauToThetaL, format_complex, snap_to_zero, tau_to_theta_l  # noqa: F401
from gtsctl.linearization.switching import Surface, surfaces_near, smooth_ts_zero  # noqa: F401

__all__ = ["LIN_OUTPUTS", "DEFAULT_BAND", "JACOBIANS", "linearize", "linearize_trim", "LinearModel", "Linearization"]

LIN_OUTPUTS = list(STATE_NAMES) + ["q", "T_mesh"]
"""Outputs of every linearization (the plant outputs without ``mode``)."""

DEFAULT_BAND = 1e-6
"""Half-width of "at a switching surface", per state [rad, rad/s] and for tau [N m]."""

JACOBIANS = ("analytic", "numeric")
"""How :func:`linearize` takes the Jacobians (``jacobian=``, ``method`` before; ``method`` is the
integrator's name everywhere, docs/vocabulary.md): hand-derived or ``control.linearize``."""

_SAME_RTOL = 1e-3
"""Two pieces count as the same linearization if they differ by less than this (relative)."""


# --------------------------------------------------------------------------------------
# result objects
# --------------------------------------------------------------------------------------
def _matrix_list(M) -> list[list[float]]:
    return [[float(v) for v in row] for row in np.asarray(M, dtype=float)]


def _eig_pairs(ev) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in ev]


@dataclasses.dataclass(frozen=True)
class LinearModel:
    """One linearization: x' ~ xdot + A (x - states) + B (tau - tau).

    Attributes
    ----------
    label : str
        ``''`` for the linearization at the point, else the side (e.g. ``'omega_m>0'``).
    states : ndarray (4,)
        Where it was evaluated [rad, rad/s, rad, rad/s].
    tau : float
        Torque there [N m].
    xdot : ndarray (4,)
        The vector field there (the drift; non-zero away from a trim).
    sys : control.StateSpace
        (A, B, C, D) with the outputs :data:`LIN_OUTPUTS`.

    See Also
    --------
    linearize : builds it.

    Examples
    --------
    >>> lin = linearize("smooth", [0.0, 0.0, 0.0, 1.0], 0.0)
    >>> lin.model.sys.A.shape, lin.model.label
    ((4, 4), '')
    """

    label: str
    states: np.ndarray
    tau: float
    xdot: np.ndarray
    sys: ct.StateSpace

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A [1/s], sorted by real then imaginary part (parts below 1e-12 ||A|| -> 0)."""
        A = np.asarray(self.sys.A, dtype=float)
        ev = snap_to_zero(np.linalg.eigvals(A), 1e-12 * max(np.linalg.norm(A, 2), 1.0))
        return ev[np.lexsort((ev.imag, ev.real))]

    def transfer(self) -> TauToThetaL:
        """theta_l/tau (see :func:`tau_to_theta_l`)."""
        return tau_to_theta_l(self.sys)

    def to_dict(self) -> dict:
        """JSON-ready dict: A, B, C, D, eigenvalues ([re, im] pairs), xdot, tf."""
        g = self.transfer()
        return {
            "states": dict(zip(STATE_NAMES, map(float, self.states))), "tau": float(self.tau),
            "xdot": [float(v) for v in self.xdot],
            "A": _matrix_list(self.sys.A), "B": _matrix_list(self.sys.B),
            "C": _matrix_list(self.sys.C), "D": _matrix_list(self.sys.D),
            "eigenvalues": _eig_pairs(self.eigenvalues),
            "tau_to_theta_l": {"responds": g.responds, "poles": _eig_pairs(g.poles),
                               "zeros": _eig_pairs(g.zeros), "gain": g.gain, "text": str(g)},
        }


@dataclasses.dataclass(frozen=True)
class Linearization:
    """Linearization of a plant at (x, tau), or the reasons there is none.

    Attributes
    ----------
    plant, friction, jacobian : str
    states : ndarray (4,)
        The requested point [rad, rad/s, rad, rad/s].
    tau : float
        The requested torque [N m].
    xdot : ndarray (4,)
        The vector field at the point (kernel value).
    mode : str
        The plant's mode there (:func:`gtsctl.models.dynamics.describe_mode`).
    band : float
        The "at a surface" band used (see the module notes).
    model : LinearModel or None
        The linearization; ``None`` at a non-differentiable point.
    nondifferentiable : tuple of str
        Why there is no single linearization (empty if there is one).
    one_sided : dict of str -> LinearModel
        At a non-differentiable point: the linearization of each adjacent piece.

    See Also
    --------
    linearize, linearize_trim

    Examples
    --------
    >>> lin = linearize("physical", [0.0, 0.0, 0.001, 0.0], 0.0)     # q = alpha_r: a dead-zone corner
    >>> lin.model is None, sorted(lin.one_sided)                     # one model per side instead
    (True, ['q<alpha_r', 'q>alpha_r'])
    """

    plant: str
    friction: str
    jacobian: str
    states: np.ndarray
    tau: float
    xdot: np.ndarray
    mode: str
    band: float
    model: LinearModel | None
    nondifferentiable: tuple[str, ...]
    one_sided: dict[str, LinearModel]

    @property
    def differentiable(self) -> bool:
        """True if the plant is differentiable at the point (``model`` is set)."""
        return self.model is not None

    def _need_model(self) -> LinearModel:
        if self.model is None:
            raise GtsctlNumericalError(
                f"{self.plant} plant is not differentiable at this point ({'; '.join(self.nondifferentiable)}); "
                f"use .one_sided ({', '.join(self.one_sided)})"
            )
        return self.model

    @property
    def sys(self) -> ct.StateSpace:
        """The StateSpace (raises GtsctlNumericalError at a non-differentiable point)."""
        return self._need_model().sys

    @property
    def A(self) -> np.ndarray:
        return np.asarray(self.sys.A)

    @property
    def B(self) -> np.ndarray:
        return np.asarray(self.sys.B)

    @property
    def C(self) -> np.ndarray:
        return np.asarray(self.sys.C)

    @property
    def D(self) -> np.ndarray:
        return np.asarray(self.sys.D)

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A [1/s]."""
        return self._need_model().eigenvalues

    @property
    def models(self) -> dict[str, LinearModel]:
        """``{'': model}`` where differentiable, else :attr:`one_sided`."""
        return {"": self.model} if self.model is not None else dict(self.one_sided)

    def transfer(self) -> TauToThetaL:
        """theta_l/tau at the point (raises at a non-differentiable point; see :attr:`models`)."""
        return self._need_model().transfer()

    @property
    def mesh_stiffness(self) -> float | None:
        """Small-signal mesh stiffness dT_mesh/dq [N m/rad] (None for hybrid4: rigid constraint)."""
        if self.plant == "hybrid4" or self.model is None:
            return None
        return float(np.asarray(self.model.sys.C)[5, 2])

    def to_dict(self) -> dict:
        """JSON-ready dict with A, B, C, D, eigenvalues, nondifferentiable, one_sided."""
        out = {
            "plant": self.plant, "friction": self.friction, "jacobian": self.jacobian,
            "states": dict(zip(STATE_NAMES, map(float, self.states))), "tau": float(self.tau),
            "xdot": [float(v) for v in self.xdot], "mode": self.mode, "band": self.band,
            "inputs": ["tau"], "outputs": list(LIN_OUTPUTS),
            "nondifferentiable": list(self.nondifferentiable) if self.nondifferentiable else False,
        }
        if self.model is not None:
            d = self.model.to_dict()
            out.update({k: d[k] for k in ("A", "B", "C", "D", "eigenvalues", "tau_to_theta_l")})
            out["one_sided"] = None
        else:
            out.update({"A": None, "B": None, "C": None, "D": None, "eigenvalues": None, "tau_to_theta_l": None})
            out["one_sided"] = {k: m.to_dict() for k, m in self.one_sided.items()}
        return out

    def plot(self, ax=None, omega=None, label: str | None = None):
        """Bode plot of theta_l/tau (each one-sided model at a non-differentiable point).

        Parameters
        ----------
        ax : pair of matplotlib Axes, optional
            (magnitude, phase) axes; new ones if omitted.
        omega : array_like, optional
            Frequencies [rad/s]; default 1e-2 .. 1e3.
        label : str, optional
            Legend prefix (default: the plant name).

        Returns
        -------
        (ax_mag, ax_phase)
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, sharex=True, figsize=(6.5, 5.5))
        ax_mag, ax_ph = ax
        omega = np.logspace(-2, 3, 400) if omega is None else np.asarray(omega, dtype=float)
        prefix = self.plant if label is None else label
        for side, model in self.models.items():
            g = model.transfer()
            name = prefix + (f" [{side}]" if side else "")
            if not g.responds:
                ax_mag.plot([], [], " ", label=f"{name}: theta_l/tau = 0 (no response)")
                continue
            resp = g.tf(1j * omega)
            resp = np.asarray(resp).reshape(-1)
            (line,) = ax_mag.loglog(omega, np.abs(resp), label=name)
            # the phase of a model in the colour of its magnitude (the two axes cycle apart)
            ax_ph.semilogx(omega, np.degrees(np.unwrap(np.angle(resp))), label=name, color=line.get_color())
        ax_mag.set_ylabel("|theta_l/tau| [rad/(N m)]")
        ax_ph.set_ylabel("phase [deg]")
        ax_ph.set_xlabel("omega [rad/s]")
        ax_mag.legend(fontsize="small")
        ax_mag.grid(True, which="both", alpha=0.3)
        ax_ph.grid(True, which="both", alpha=0.3)
        return ax_mag, ax_ph

    def __repr__(self) -> str:
        x = ", ".join(f"{n}={v:.6g}" for n, v in zip(STATE_NAMES, self.states))
        head = f"Linearization({self.plant}/{self.friction}, {self.jacobian}, at {x}, tau={self.tau:.6g} N m, {self.mode}"
        if self.model is not None:
            return head + f"; eigenvalues {format_complex(self.eigenvalues)})"
        return head + f"; NOT differentiable: {'; '.join(self.nondifferentiable)}; sides: {', '.join(self.one_sided)})"

    def _repr_html_(self) -> str:
        rows = {"plant": f"{self.plant} ({self.friction} friction)", "jacobian": self.jacobian,
                "state": ", ".join(f"{n} = {v:.6g}" for n, v in zip(STATE_NAMES, self.states)),
                "tau [N m]": f"{self.tau:.6g}", "mode": self.mode}
        if self.model is not None:
            rows["eigenvalues"] = format_complex(self.eigenvalues)
        else:
            rows["NOT differentiable"] = "; ".join(self.nondifferentiable)
            rows["one-sided models"] = ", ".join(self.one_sided)
        return html_summary("Linearization", rows)


# --------------------------------------------------------------------------------------
# linearize
# --------------------------------------------------------------------------------------
def _check_point(x, tau) -> tuple[np.ndarray, float]:
    arr = np.array(real_vector("x", np.ravel(x) if isinstance(x, np.ndarray) else x, 4))  # theta_l, ..., omega_m
    if np.max(np.abs(arr)) > dyn.STATE_LIMIT:
        raise GtsctlInputError(f"x = {arr.tolist()!r} is beyond the state limit {dyn.STATE_LIMIT:g} [rad, rad/s] "
                               f"(the same as simulate's)")
    return arr, real_scalar("tau", tau)  # [N m]


def kernel_rhs(plant, friction, x, tau, p, v_stick):
    if plant == "physical":
        return np.array(dyn.physical_rhs(x, tau, p, friction_code(friction), v_stick), dtype=float)
    if plant == "hybrid4":
        return np.array(dyn.hybrid4_rhs(x, tau, p), dtype=float)
    return np.array(dyn.smooth_rhs(x, tau, p), dtype=float)


def _side_drift(plant, friction, x, tau, contact, params, v_stick):
    """Vector field on a side; for a forced hybrid4 mode, from that mode's kernel."""
    p = params.vector()
    if contact is None or plant != "hybrid4":
        return kernel_rhs(plant, friction, x, tau, p, v_stick)
    if contact:
        acc = float(dyn.hybrid4_contact_torque(x, tau, p)[0])
        return np.array([x[1], acc / p.k_g, x[3], acc])
    free = np.array(x, dtype=float)                      # the backlash rule does not depend on q:
    free[2] = 0.5 * (p.alpha_r - p.alpha_l) + p.k_g * free[0]   # evaluate it mid-gap
    return kernel_rhs(plant, friction, free, tau, p, v_stick)


def _ss(A, B, C, D, name):
    return ct.ss(A, B, C, D, states=list(STATE_NAMES), inputs=["tau"], outputs=list(LIN_OUTPUTS), name=name)


def _same(m1: LinearModel, m2: LinearModel) -> bool:
    for a, b in ((m1.sys.A, m2.sys.A), (m1.sys.B, m2.sys.B), (m1.sys.C, m2.sys.C), (m1.sys.D, m2.sys.D),
                 (m1.xdot, m2.xdot)):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if np.max(np.abs(a - b), initial=0.0) > _SAME_RTOL * (1.0 + max(np.max(np.abs(a)), np.max(np.abs(b)))):
            return False
    return True


@new_form("linearize(plant, x, tau, *, params=..., friction=None, jacobian='analytic', band=...)", positional=3,
          renamed={"method": "jacobian"})
def linearize(
    plant: str,
    x: Sequence[float],
    tau: float = 0.0,
    *,
    params: GearboxParams = TABLE1,
    friction: str | None = None,
    jacobian: str = "analytic",
    band: float = DEFAULT_BAND,
    v_stick: float = DEFAULT_V_STICK,
) -> Linearization:
    """Linearize a plant at (x, tau), or say why it is not differentiable there.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
    x : sequence of 4 floats
        (theta_l, omega_l, theta_m, omega_m) [rad, rad/s, rad, rad/s]; any point, not
        only an operating point (``xdot`` of the result says how far from a trim it is).
    tau : float
        Motor torque [N m].
    params : GearboxParams
    friction : str, optional
        Motor friction of the physical plant ('viscous', 'stribeck', 'two-line').
    jacobian : {'analytic', 'numeric'}
        Analytic Jacobians, or central differences with a relative step (module notes),
        compared with the analytic ones.
    band : float
        "At a switching surface" band [state units, N m] (module notes).
    v_stick : float
        Karnopp band of the Stribeck friction [rad/s].

    Returns
    -------
    Linearization
        ``.model`` (a :class:`LinearModel`) where differentiable; otherwise
        ``.nondifferentiable`` (reasons) and ``.one_sided`` (side -> LinearModel).

    Raises
    ------
    GtsctlInputError
        Bad plant, friction, jacobian, point or band.
    GtsctlNumericalError
        The vector field or a Jacobian overflows; with ``jacobian='numeric'``, the central
        differences are lost to cancellation (a torque or state so large that a step changes
        xdot below its rounding, :func:`~gtsctl.linearization.jacobians.require_resolved`).

    See Also
    --------
    gtsctl.linearization.operating_points.find_trim, linearize_trim

    Examples
    --------
    >>> lin = linearize("physical", [0.0, 0.0, 0.001, 0.0], 0.0)      # q = alpha_r = 0.001 rad: a dead-zone corner
    >>> lin.model is None, len(lin.nondifferentiable) > 0
    (True, True)
    >>> lin = linearize("smooth", [0.0, 0.0, 0.0, 1.0], 0.0)          # smooth model, moving motor
    >>> lin.model.sys.A.shape
    (4, 4)
    """
    friction = plant_friction(plant, friction)
    x, tau = _check_point(x, tau)
    instance("params", params, GearboxParams)
    choice("jacobian", jacobian, JACOBIANS)
    band = real_scalar("band", band, positive=True)
    v_stick = real_scalar("v_stick", v_stick, unit="rad/s")
    if v_stick < 0.0:
        raise GtsctlInputError(f"v_stick = {shown(v_stick)} must be >= 0 [rad/s]")
    p = params.vector()

    def analytic_model(xs, ts, contact, label):
        A, B, C, D = analytic_jacobian(plant, xs, ts, params, friction=friction, v_stick=v_stick, contact=contact)
        drift = _side_drift(plant, friction, xs, ts, contact, params, v_stick)
        return LinearModel(label, np.array(xs), float(ts), drift, _ss(A, B, C, D, f"{plant}_lin{('_' + label) if label else ''}"))

    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below, not warned
        xdot = kernel_rhs(plant, friction, x, tau, p, v_stick)
    require_finite("the vector field xdot", plant, x, tau, xdot)
    with np.errstate(over="ignore", invalid="ignore"):
        analytic_centre = analytic_model(x, tau, None, "")
    require_finite("the analytic Jacobian", plant, x, tau, analytic_centre.sys.A, analytic_centre.sys.B)
    if jacobian == "analytic":
        centre = analytic_centre
    else:
        sys = make_plant(plant, params, **({"friction": friction, "v_stick": v_stick} if plant == "physical" else {}))
        out_fun = {"physical": lambda xx, tt: dyn.physical_out(xx, tt, p, friction_code(friction), v_stick),
                   "hybrid4": lambda xx, tt: dyn.hybrid4_out(xx, tt, p),
                   "smooth": lambda xx, tt: dyn.smooth_out(xx, tt, p)}[plant]

        def piece(xx, tt):  # the mode code and the friction branch sign(omega_m)
            return int(out_fun(xx, tt)[2]), math.copysign(1.0, xx[3]) if xx[3] != 0.0 else 0.0

        with np.errstate(over="ignore", invalid="ignore"):
            A, B, C, D, steps = numeric_jacobian(sys, x, tau, piece)
        # rounding of the differences: terms of size ~max|z| lose eps*max|z| each, divided by the step
        rounding = float(4.0 * np.finfo(float).eps * max(1.0, np.max(np.abs(np.r_[x, tau]))) / np.min(steps))
        require_finite("the finite-difference Jacobian", plant, x, tau, A, B, C, D)
        # a value so large that the steps change it below its rounding: zeros, not a Jacobian (issue 21)
        y = np.asarray(sys._out(0.0, x, np.array([tau])), dtype=float)[:6]
        require_resolved(np.hstack([A, B]), xdot, [f"{n}'" for n in STATE_NAMES], steps, plant, x, tau)
        require_resolved(np.hstack([C[:6], D[:6]]), y, list(LIN_OUTPUTS), steps, plant, x, tau)
        centre = LinearModel("", x.copy(), tau, xdot, _ss(A, B, C[:6], D[:6], f"{plant}_lin"))

    reasons: list[str] = []
    flagged: list[Surface] = []
    for surf in surfaces_near(plant, friction, x, tau, params, v_stick, band):
        models = [analytic_model(*side.move(x, tau, None), side.label) for side in surf.sides]
        if all(_same(centre, m) for m in models):
            continue  # the pieces agree here: differentiable after all
        reasons.append(surf.reason)
        flagged.append(surf)

    out_mode = {"physical": lambda: dyn.physical_out(x, tau, p, friction_code(friction), v_stick),
                "hybrid4": lambda: dyn.hybrid4_out(x, tau, p),
                "smooth": lambda: dyn.smooth_out(x, tau, p)}[plant]()[2]
    common = dict(plant=plant, friction=friction, jacobian=jacobian, states=x, tau=tau, xdot=xdot,
                  mode=dyn.describe_mode(int(out_mode)), band=band)
    if not flagged:
        if jacobian == "numeric":
            compare_numeric(centre.sys, analytic_centre.sys, plant, x, tau, NUMERIC_CHECK_RTOL + rounding)
        return Linearization(model=centre, nondifferentiable=(), one_sided={}, **common)
    one_sided: dict[str, LinearModel] = {}
    for combo in itertools.product(*(s.sides for s in flagged)):
        xs, ts, contact = x.copy(), tau, None
        for side in combo:
            xs, ts, contact = side.move(xs, ts, contact)
        label = " & ".join(side.label for side in combo)
        one_sided[label] = analytic_model(xs, ts, contact, label)
    return Linearization(model=None, nondifferentiable=tuple(reasons), one_sided=one_sided, **common)


@new_form("linearize_trim(trim, *, jacobian='analytic', band=...)", renamed={"method": "jacobian"})
def linearize_trim(trim: Trim, *, jacobian: str = "analytic", band: float = DEFAULT_BAND) -> Linearization:
    """:func:`linearize` at a :class:`~gtsctl.linearization.operating_points.Trim` (same plant, friction, params).

    Parameters
    ----------
    trim : Trim
        From :func:`~gtsctl.linearization.operating_points.find_trim`.
    jacobian : {'analytic', 'numeric'}
    band : float
        As :func:`linearize`.

    Returns
    -------
    Linearization

    See Also
    --------
    linearize

    Examples
    --------
    >>> from gtsctl.linearization.operating_points import find_trim
    >>> lin = linearize_trim(find_trim("physical", omega_m=1.0))
    >>> round(float(abs(lin.model.eigenvalues[0])), 3)                   # contact pole (closing note, issue 5)
    6.667
    """
    return linearize(trim.plant, trim.states, trim.tau, params=trim.params, friction=trim.friction,
                     jacobian=jacobian, band=band)


__getattr__ = retired(__name__)  # a retired name answers with its successor (docs/vocabulary.md)

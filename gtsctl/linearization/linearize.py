"""Linearization of the three plants, with honest treatment of non-differentiable points.

``linearize(plant, x, tau)`` returns the Jacobians of the plant at (x, tau) as a
``control.StateSpace`` with the input ``tau``, the four states and the outputs
``theta_l, omega_l, theta_m, omega_m, q, T_mesh`` (the integer ``mode`` output is a
label, not a signal: it is not linearized).  Two methods:

* ``'analytic'`` (default): the Jacobians below, built from the *derivatives* the model
  modules export -- :func:`~gtsctl.models.backlash.dead_zone_slope`,
  :func:`~gtsctl.models.backlash.smooth_dead_zone_d1`, :func:`~gtsctl.models.friction.stribeck_curve_d1`,
  :func:`~gtsctl.models.friction.two_line_branch` (slope b_i) -- evaluated on the same branch the
  kernels of :mod:`gtsctl.models.dynamics` take at that point.
* ``'numeric'``: :func:`control.linearize` (forward differences, step 1e-6) on the plant.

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
:func:`control.linearize`; e.g. 6e-6 rad in q for k_g = 5), widened by the Karnopp stick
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
from typing import Callable, Sequence

import control as ct
import numpy as np
from scipy.optimize import brentq

from gtsctl.models import dynamics as dyn
from gtsctl.models.backlash import dead_zone, dead_zone_slope, smooth_dead_zone, smooth_dead_zone_d1
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.models.friction import stribeck_curve_d1, two_line_branch
from gtsctl.linearization.operating_points import Trim, find_trim, plant_friction
from gtsctl.params import TABLE1, GearboxParams, ParamVector
from gtsctl.systems.plants import DEFAULT_V_STICK, STATES, make_plant

__all__ = [
    "LIN_OUTPUTS",
    "DEFAULT_BAND",
    "METHODS",
    "analytic_jacobian",
    "linearize",
    "linearize_trim",
    "LinearModel",
    "Linearization",
    "TauToThetaL",
    "tau_to_theta_l",
    "GapContactComparison",
    "gap_vs_contact",
    "gap_motor_trim",
    "smooth_ts_zero",
]

LIN_OUTPUTS = list(STATES) + ["q", "T_mesh"]
"""Outputs of every linearization (the plant outputs without ``mode``)."""

DEFAULT_BAND = 1e-6
"""Half-width of "at a switching surface", per state [rad, rad/s] and for tau [N m]."""

METHODS = ("analytic", "numeric")

_SAME_RTOL = 1e-3
"""Two pieces count as the same linearization if they differ by less than this (relative)."""


# --------------------------------------------------------------------------------------
# analytic Jacobians
# --------------------------------------------------------------------------------------
def _friction_code(friction: str) -> int:
    return dyn.FRICTION_CODES[friction]


def _two_line_slope(w: float, p: ParamVector) -> float:
    """b_i of the active line of eq. 7 (d1 for |w| <= v_sw, else d2) [N m s/rad]."""
    return p.b1 if two_line_branch(w, p.a1, p.b1, p.a2, p.b2) == 1 else p.b2


def _physical_jac(x, tau, p: ParamVector, code: int, v_stick: float):
    dq = np.array([-p.k_g, 0.0, 1.0, 0.0])
    q = x[2] - p.k_g * x[0]
    K = float(dead_zone_slope(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, side=1.0))
    applied = tau - float(dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l))
    # motor friction F(w, applied): dF/dw and dF/d(applied)
    if code == dyn.FRICTION_VISCOUS:
        Fw, Fa = p.c_m, 0.0
    elif code == dyn.FRICTION_TWO_LINE:
        Fw, Fa = _two_line_slope(x[3], p), 0.0
    elif abs(x[3]) <= v_stick:  # Stribeck, stuck band: F = applied (held) or F_s sign (breakaway)
        Fw, Fa = 0.0, (1.0 if abs(applied) <= p.F_s else 0.0)
    else:
        Fw, Fa = float(stribeck_curve_d1(x[3], p.F_c, p.F_s, p.F_v, p.v_s)), 0.0
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[1] = p.k_g * K * dq / p.J_l            # J_l w_l' = k_g Dead(q) - c_l w_l      (eq. 1)
    A[1, 1] -= p.c_l / p.J_l
    A[3] = -(1.0 - Fa) * K * dq / p.J_m      # J_m w_m' = tau - Dead - F(w, tau - Dead)
    A[3, 3] -= Fw / p.J_m
    B = np.array([0.0, 0.0, 0.0, (1.0 - Fa) / p.J_m])
    return A, B, K * dq, 0.0


def _hybrid4_jac(x, tau, p: ParamVector, contact: bool):
    Fw = _two_line_slope(x[3], p)
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    if contact:  # eqs. 10-11 (E4): J_r w_m' = tau - F(w_m) - c_l w_l/k_g, w_l' = w_m'/k_g
        Jr = dyn.rigid_pair_inertia(p)
        dacc = np.array([0.0, -p.c_l / (p.k_g * Jr), 0.0, -Fw / Jr])
        A[1], A[3] = dacc / p.k_g, dacc
        B = np.array([0.0, 1.0 / (p.k_g * Jr), 0.0, 1.0 / Jr])
        # T = (J_l acc/k_g + c_l w_l)/k_g  (dynamics.hybrid4_contact_torque)
        cT = dyn.reflected_load_inertia(p) * dacc + np.array([0.0, p.c_l / p.k_g, 0.0, 0.0])
        return A, B, cT, dyn.reflected_load_inertia(p) / Jr
    A[1, 1] = -p.c_l / p.J_l                 # eqs. 8-9: free bodies
    A[3, 3] = -Fw / p.J_m
    return A, np.array([0.0, 0.0, 0.0, 1.0 / p.J_m]), np.zeros(4), 0.0


def _smooth_jac(x, tau, p: ParamVector):
    dq = np.array([-p.k_g, 0.0, 1.0, 0.0])
    q = x[2] - p.k_g * x[0]
    K = float(smooth_dead_zone_d1(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho))
    Binert = float(dyn.smooth_inertia(smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho), p))
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[1] = p.k_g * K * dq / p.J_l            # x2' = (-c_l x2 + k_g Ts(q))/J_l     (E7)
    A[1, 1] -= p.c_l / p.J_l
    A[3, 3] = -_two_line_slope(x[3], p) / Binert   # x4' = (tau - F(x4))/B       (E6, E8)
    return A, np.array([0.0, 0.0, 0.0, 1.0 / Binert]), K * dq, 0.0


def _hybrid4_contact(x, tau, p: ParamVector) -> bool:
    return bool(int(dyn.hybrid4_out(x, tau, p)[2]) & dyn.MODE_CONTACT)


def analytic_jacobian(
    plant: str,
    x: Sequence[float],
    tau: float,
    params: GearboxParams = TABLE1,
    *,
    friction: str | None = None,
    v_stick: float = DEFAULT_V_STICK,
    contact: bool | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Analytic (A, B, C, D) of a plant at (x, tau), outputs :data:`LIN_OUTPUTS`.

    The contract: A = df/dx, B = df/dtau, C = dh/dx, D = dh/dtau of the plant's
    vector field f and outputs h, on the branch the kernels take at (x, tau).  At a
    switching surface that is one of the one-sided derivatives; :func:`linearize`
    decides whether the point is non-differentiable.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
    x : sequence of 4 floats
        (theta_l, omega_l, theta_m, omega_m) [rad, rad/s, rad, rad/s].
    tau : float
        Motor torque [N m].
    params : GearboxParams
    friction : str, optional
        Motor friction of the physical plant.
    v_stick : float
        Karnopp band of the Stribeck friction [rad/s] (as in :func:`~gtsctl.systems.plants.physical_plant`).
    contact : bool, optional
        hybrid4 only: force the contact (True) or backlash (False) rule.

    Returns
    -------
    A : ndarray (4, 4); B : ndarray (4, 1); C : ndarray (6, 4); D : ndarray (6, 1)
    """
    friction = plant_friction(plant, friction)
    p = params.vector()
    x = np.asarray(x, dtype=float)
    if plant == "physical":
        A, b, cT, dT = _physical_jac(x, tau, p, _friction_code(friction), v_stick)
    elif plant == "hybrid4":
        A, b, cT, dT = _hybrid4_jac(x, tau, p, _hybrid4_contact(x, tau, p) if contact is None else contact)
    else:
        A, b, cT, dT = _smooth_jac(x, tau, p)
    C = np.vstack([np.eye(4), [-p.k_g, 0.0, 1.0, 0.0], cT])
    D = np.zeros((6, 1))
    D[5, 0] = dT
    return A, b.reshape(4, 1), C, D


# --------------------------------------------------------------------------------------
# transfer function tau -> theta_l
# --------------------------------------------------------------------------------------
def _krylov(A: np.ndarray, v: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of span{v, Av, A^2 v, ...} (Arnoldi with re-orthogonalization)."""
    n = A.shape[0]
    scale = max(np.linalg.norm(A, 2), 1.0)
    nv = np.linalg.norm(v)
    if nv <= tol * max(scale, nv) or nv == 0.0:
        return np.zeros((n, 0))
    Q = [v / nv]
    for _ in range(n - 1):
        w = A @ Q[-1]
        M = np.column_stack(Q)
        for _ in range(2):
            w = w - M @ (M.T @ w)
        nw = np.linalg.norm(w)
        if nw <= tol * scale:
            break
        Q.append(w / nw)
    return np.column_stack(Q)


@dataclasses.dataclass(frozen=True)
class TauToThetaL:
    """The transfer function theta_l(s)/tau(s) of one linearization.

    Attributes
    ----------
    tf : control.TransferFunction
        Minimal (cancelled) transfer function [rad/(N m)]; the zero function if theta_l
        does not respond to tau.
    poles, zeros : ndarray of complex
        Of the minimal realization [1/s].
    gain : float
        High-frequency gain: theta_l/tau ~ gain / s^(relative degree).
    order : int
        Order of the minimal realization (0 if there is no response).
    """

    tf: ct.TransferFunction
    poles: np.ndarray
    zeros: np.ndarray
    gain: float
    order: int

    @property
    def responds(self) -> bool:
        """False when theta_l does not respond to tau at all (e.g. the gap)."""
        return self.order > 0 or self.gain != 0.0

    def __str__(self) -> str:
        if not self.responds:
            return "theta_l/tau = 0  (theta_l does not respond to tau)"
        num, den = (np.atleast_1d(np.squeeze(v)) for v in (self.tf.num[0][0], self.tf.den[0][0]))
        return f"theta_l/tau = ({_poly_str(num)}) / ({_poly_str(den)})  [rad/(N m)]"

    def __repr__(self) -> str:
        return (f"TauToThetaL(order={self.order}, poles={_fmt_complex(self.poles)}, "
                f"zeros={_fmt_complex(self.zeros)}, gain={self.gain:.6g})")


def _poly_str(c: np.ndarray) -> str:
    n = len(c) - 1
    terms = []
    for i, a in enumerate(c):
        if a == 0.0:
            continue
        k = n - i
        s = "" if k == 0 else ("s" if k == 1 else f"s^{k}")
        terms.append(f"{a:.6g}" + (f" {s}" if s else ""))
    return " + ".join(terms).replace("+ -", "- ") or "0"


def _fmt_complex(z: np.ndarray) -> str:
    return "[" + ", ".join(f"{v.real:.6g}" + (f"{v.imag:+.6g}j" if v.imag else "") for v in np.asarray(z)) + "]"


def _snap(values, atol: float) -> np.ndarray:
    """Round real/imaginary parts below ``atol`` to exact zeros (eigenvalue rounding noise)."""
    z = np.asarray(values, dtype=complex).reshape(-1)
    return np.where(np.abs(z.real) <= atol, 0.0, z.real) + 1j * np.where(np.abs(z.imag) <= atol, 0.0, z.imag)


def tau_to_theta_l(sys: ct.StateSpace, tol: float = 1e-10) -> TauToThetaL:
    """theta_l/tau of a linearization, from its minimal realization.

    The controllable subspace (Krylov space of (A, b)) and then the observable part of
    it (Krylov space of (A1^T, c1^T)) are taken with orthonormal bases; what is left is
    minimal, so cancelled modes never show up as poles.  ``tol`` is relative to ||A||_2.
    The zeros are the finite invariant zeros (:meth:`control.StateSpace.zeros`); the
    gain is the first non-zero Markov parameter c A^(r-1) b, r = order - #zeros.
    """
    A = np.asarray(sys.A, dtype=float)
    b = np.asarray(sys.B, dtype=float)[:, 0]
    c = np.asarray(sys.C, dtype=float)[0]
    d = float(np.asarray(sys.D, dtype=float)[0, 0])
    Q = _krylov(A, b, tol)
    A1, b1, c1 = Q.T @ A @ Q, Q.T @ b, c @ Q
    V = _krylov(A1.T, c1, tol) if Q.shape[1] else np.zeros((0, 0))
    A2, b2, c2 = V.T @ A1 @ V, V.T @ b1, c1 @ V
    n = A2.shape[0]
    if n == 0:
        tf = ct.tf([d], [1.0])
        return TauToThetaL(tf, np.array([], complex), np.array([], complex), d, 0)
    scale = max(np.linalg.norm(A2, 2), 1.0)
    poles = _snap(np.linalg.eigvals(A2), 1e-12 * scale)
    minimal = ct.ss(A2, b2.reshape(n, 1), c2.reshape(1, n), [[d]])
    zeros = _snap([z for z in minimal.zeros() if np.isfinite(z) and abs(z) < 1e8 * scale], 1e-12 * scale)
    r = n - len(zeros)
    gain = d if r == 0 else float(c2 @ np.linalg.matrix_power(A2, r - 1) @ b2)
    tf = ct.zpk(zeros, poles, gain) if gain != 0.0 else ct.tf([0.0], [1.0])
    return TauToThetaL(tf, poles, zeros, gain, n)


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
        ev = _snap(np.linalg.eigvals(A), 1e-12 * max(np.linalg.norm(A, 2), 1.0))
        return ev[np.lexsort((ev.imag, ev.real))]

    def transfer(self) -> TauToThetaL:
        """theta_l/tau (see :func:`tau_to_theta_l`)."""
        return tau_to_theta_l(self.sys)

    def to_dict(self) -> dict:
        """JSON-ready dict: A, B, C, D, eigenvalues ([re, im] pairs), xdot, tf."""
        g = self.transfer()
        return {
            "states": dict(zip(STATES, map(float, self.states))), "tau": float(self.tau),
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
    plant, friction, method : str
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
    """

    plant: str
    friction: str
    method: str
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
            "plant": self.plant, "friction": self.friction, "method": self.method,
            "states": dict(zip(STATES, map(float, self.states))), "tau": float(self.tau),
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
            ax_mag.loglog(omega, np.abs(resp), label=name)
            ax_ph.semilogx(omega, np.degrees(np.unwrap(np.angle(resp))), label=name)
        ax_mag.set_ylabel("|theta_l/tau| [rad/(N m)]")
        ax_ph.set_ylabel("phase [deg]")
        ax_ph.set_xlabel("omega [rad/s]")
        ax_mag.legend(fontsize="small")
        ax_mag.grid(True, which="both", alpha=0.3)
        ax_ph.grid(True, which="both", alpha=0.3)
        return ax_mag, ax_ph

    def __repr__(self) -> str:
        x = ", ".join(f"{n}={v:.6g}" for n, v in zip(STATES, self.states))
        head = f"Linearization({self.plant}/{self.friction}, {self.method}, at {x}, tau={self.tau:.6g} N m, {self.mode}"
        if self.model is not None:
            return head + f"; eigenvalues {_fmt_complex(self.eigenvalues)})"
        return head + f"; NOT differentiable: {'; '.join(self.nondifferentiable)}; sides: {', '.join(self.one_sided)})"


# --------------------------------------------------------------------------------------
# switching surfaces
# --------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Side:
    label: str
    move: Callable  # (x, tau, contact) -> (x, tau, contact)


@dataclasses.dataclass(frozen=True)
class _Surface:
    reason: str
    sides: tuple[_Side, ...]


def smooth_ts_zero(params: GearboxParams = TABLE1) -> float:
    """The q where Ts(q) = 0 (eq. 12), i.e. where eq. 15 gives B = J_m [rad].

    Ts is strictly increasing, negative at q = -alpha_l - 1 and positive at alpha_r + 1.
    """
    p = params.vector()

    def ts(q):
        return float(smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho))

    return float(brentq(ts, -p.alpha_l - 1.0, p.alpha_r + 1.0, xtol=1e-15, rtol=4 * np.finfo(float).eps))


def _set_q(q_new: float, k_g: float):
    def move(x, tau, contact):
        y = np.array(x, dtype=float)
        y[2] = q_new + k_g * y[0]
        return y, tau, contact
    return move


def _set_w(w_new: float):
    def move(x, tau, contact):
        y = np.array(x, dtype=float)
        y[3] = w_new
        return y, tau, contact
    return move


def _force_contact(flag: bool):
    def move(x, tau, contact):
        return x, tau, flag
    return move


def _cluster(value: float, candidates: list[tuple[float, str]], reach: float, step: float, name: str,
             make_move: Callable) -> _Surface | None:
    """One surface for all candidate switching values within ``reach`` of ``value``."""
    near = sorted((v, sym, why) for v, sym, why in candidates if abs(value - v) <= reach)
    if not near:
        return None
    (lo, lo_sym, _), (hi, hi_sym, _) = near[0], near[-1]
    reason = "; ".join(f"{why} ({name} = {value:.6g}, within {reach:.2g} of {v:.6g})" for v, _, why in near)
    return _Surface(reason, (_Side(f"{name}<{lo_sym}", make_move(lo - step)),
                             _Side(f"{name}>{hi_sym}", make_move(hi + step))))


def _surfaces(plant: str, friction: str, x: np.ndarray, tau: float, params: GearboxParams,
              v_stick: float, band: float) -> list[_Surface]:
    p = params.vector()
    k_g = p.k_g
    q = x[2] - k_g * x[0]
    reach_q = band * (1.0 + k_g)      # ||ds/dx||_1 of s = q - const
    out: list[_Surface] = []
    if plant in ("physical", "hybrid4"):
        cands = [(p.alpha_r, "alpha_r", "q = alpha_r: right corner of the exact dead zone (eq. 2)"),
                 (-p.alpha_l, "-alpha_l", "q = -alpha_l: left corner of the exact dead zone (eq. 2)")]
        s = _cluster(q, cands, reach_q, 2 * reach_q, "q", lambda v: _set_q(v, k_g))
    else:
        cands = [(smooth_ts_zero(params), "q0", "Ts(q) = 0: eq. 15 gives B = J_m at this single q, "
                                          "J_m + J_l/k_g^2 on both sides")]
        s = _cluster(q, cands, reach_q, 2 * reach_q, "q", lambda v: _set_q(v, k_g))
    if s is not None:
        out.append(s)
    w = x[3]
    if friction == "two-line":
        cands = [(0.0, "0", "omega_m = 0: Coulomb jump a1 sign(omega_m) of the two-line friction (eq. 7)"),
                 (params.v_sw, "v_sw", "omega_m = v_sw: friction line d1 -> d2, slope b1 -> b2 (eqs. 6-7)"),
                 (-params.v_sw, "-v_sw", "omega_m = -v_sw: friction line d1 -> d2, slope b1 -> b2 (eqs. 6-7)")]
        s = _cluster(w, cands, band, 2 * band, "omega_m", _set_w)
        if s is not None:
            out.append(s)
    elif friction == "stribeck":
        reach = band + v_stick
        s = _cluster(w, [(0.0, "0", f"omega_m = 0: Stribeck jump F_s sign(omega_m) and stiction "
                               f"(Karnopp band {v_stick:.2g} rad/s, eq. 3)")], reach, 2 * reach, "omega_m", _set_w)
        if s is not None:
            q_now = x[2] - k_g * x[0]
            applied = tau - float(dead_zone(q_now, p.k_r, p.k_l, p.alpha_r, p.alpha_l))
            sides = s.sides
            if abs(applied) <= p.F_s:
                sides = sides + (_Side("stuck", _set_w(0.0)),)
            out.append(_Surface(s.reason, sides))
    if plant == "hybrid4" and (q >= p.alpha_r - reach_q or q <= -p.alpha_l + reach_q):
        T = float(dyn.hybrid4_contact_torque(x, tau, p)[1])
        Jr = dyn.rigid_pair_inertia(p)
        Jlr = dyn.reflected_load_inertia(p)
        fw = max(abs(p.b1), abs(p.b2))
        grad = Jlr / Jr + abs(p.c_l / k_g - Jlr * p.c_l / (k_g * Jr)) + Jlr * fw / Jr
        if abs(T) <= band * grad:
            out.append(_Surface(
                f"T_mesh = 0 on a flank: hybrid4 contact <-> release (constraint torque {T:.3g} N m, "
                f"within {band * grad:.2g})",
                (_Side("contact", _force_contact(True)), _Side("released", _force_contact(False)))))
    return out


# --------------------------------------------------------------------------------------
# linearize
# --------------------------------------------------------------------------------------
def _check_point(x, tau) -> tuple[np.ndarray, float]:
    try:
        arr = np.asarray(x, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise GtsctlInputError(f"x = {x!r} must be 4 numbers (theta_l, omega_l, theta_m, omega_m)") from None
    if arr.size != 4 or not np.all(np.isfinite(arr)):
        raise GtsctlInputError(f"x = {x!r} must be 4 finite numbers (theta_l, omega_l, theta_m, omega_m)")
    if isinstance(tau, bool) or not isinstance(tau, (int, float, np.floating)) or not math.isfinite(tau):
        raise GtsctlInputError(f"tau = {tau!r} must be a finite torque [N m]")
    return arr, float(tau)


def _kernel_rhs(plant, friction, x, tau, p, v_stick):
    if plant == "physical":
        return np.array(dyn.physical_rhs(x, tau, p, _friction_code(friction), v_stick), dtype=float)
    if plant == "hybrid4":
        return np.array(dyn.hybrid4_rhs(x, tau, p), dtype=float)
    return np.array(dyn.smooth_rhs(x, tau, p), dtype=float)


def _side_drift(plant, friction, x, tau, contact, params, v_stick):
    """Vector field on a side; for a forced hybrid4 mode, from that mode's kernel."""
    p = params.vector()
    if contact is None or plant != "hybrid4":
        return _kernel_rhs(plant, friction, x, tau, p, v_stick)
    if contact:
        acc = float(dyn.hybrid4_contact_torque(x, tau, p)[0])
        return np.array([x[1], acc / p.k_g, x[3], acc])
    free = np.array(x, dtype=float)                      # the backlash rule does not depend on q:
    free[2] = 0.5 * (p.alpha_r - p.alpha_l) + p.k_g * free[0]   # evaluate it mid-gap
    return _kernel_rhs(plant, friction, free, tau, p, v_stick)


def _ss(A, B, C, D, name):
    return ct.ss(A, B, C, D, states=list(STATES), inputs=["tau"], outputs=list(LIN_OUTPUTS), name=name)


def _same(m1: LinearModel, m2: LinearModel) -> bool:
    for a, b in ((m1.sys.A, m2.sys.A), (m1.sys.B, m2.sys.B), (m1.sys.C, m2.sys.C), (m1.sys.D, m2.sys.D),
                 (m1.xdot, m2.xdot)):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if np.max(np.abs(a - b), initial=0.0) > _SAME_RTOL * (1.0 + max(np.max(np.abs(a)), np.max(np.abs(b)))):
            return False
    return True


def linearize(
    plant: str,
    x: Sequence[float],
    tau: float = 0.0,
    params: GearboxParams = TABLE1,
    *,
    friction: str | None = None,
    method: str = "analytic",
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
    method : {'analytic', 'numeric'}
        Analytic Jacobians, or :func:`control.linearize` (forward differences).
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
        Bad plant, friction, method, point or band.
    """
    friction = plant_friction(plant, friction)
    x, tau = _check_point(x, tau)
    if method not in METHODS:
        raise GtsctlInputError(f"method = {method!r}; choose one of {', '.join(METHODS)}")
    if not (math.isfinite(band) and band > 0.0):
        raise GtsctlInputError(f"band = {band!r} must be a finite number > 0")
    p = params.vector()

    def analytic_model(xs, ts, contact, label):
        A, B, C, D = analytic_jacobian(plant, xs, ts, params, friction=friction, v_stick=v_stick, contact=contact)
        drift = _side_drift(plant, friction, xs, ts, contact, params, v_stick)
        return LinearModel(label, np.array(xs), float(ts), drift, _ss(A, B, C, D, f"{plant}_lin{('_' + label) if label else ''}"))

    xdot = _kernel_rhs(plant, friction, x, tau, p, v_stick)
    if method == "analytic":
        centre = analytic_model(x, tau, None, "")
    else:
        sys = make_plant(plant, params, **({"friction": friction, "v_stick": v_stick} if plant == "physical" else {}))
        lin = ct.linearize(sys, x, [tau])
        centre = LinearModel("", x.copy(), tau, xdot,
                             _ss(lin.A, lin.B, np.asarray(lin.C)[:6], np.asarray(lin.D)[:6], f"{plant}_lin"))

    reasons: list[str] = []
    flagged: list[_Surface] = []
    for surf in _surfaces(plant, friction, x, tau, params, v_stick, band):
        models = [analytic_model(*side.move(x, tau, None), side.label) for side in surf.sides]
        if all(_same(centre, m) for m in models):
            continue  # the pieces agree here: differentiable after all
        reasons.append(surf.reason)
        flagged.append(surf)

    out_mode = {"physical": lambda: dyn.physical_out(x, tau, p, _friction_code(friction), v_stick),
                "hybrid4": lambda: dyn.hybrid4_out(x, tau, p),
                "smooth": lambda: dyn.smooth_out(x, tau, p)}[plant]()[2]
    common = dict(plant=plant, friction=friction, method=method, states=x, tau=tau, xdot=xdot,
                  mode=dyn.describe_mode(int(out_mode)), band=band)
    if not flagged:
        return Linearization(model=centre, nondifferentiable=(), one_sided={}, **common)
    one_sided: dict[str, LinearModel] = {}
    for combo in itertools.product(*(s.sides for s in flagged)):
        xs, ts, contact = x.copy(), tau, None
        for side in combo:
            xs, ts, contact = side.move(xs, ts, contact)
        label = " & ".join(side.label for side in combo)
        one_sided[label] = analytic_model(xs, ts, contact, label)
    return Linearization(model=None, nondifferentiable=tuple(reasons), one_sided=one_sided, **common)


def linearize_trim(trim: Trim, *, method: str = "analytic", band: float = DEFAULT_BAND) -> Linearization:
    """:func:`linearize` at a :class:`~gtsctl.linearization.operating_points.Trim` (same plant, friction, params)."""
    return linearize(trim.plant, trim.states, trim.tau, trim.params, friction=trim.friction,
                     method=method, band=band)


# --------------------------------------------------------------------------------------
# gap versus contact
# --------------------------------------------------------------------------------------
def gap_motor_trim(plant: str, params: GearboxParams = TABLE1, *, omega_m: float = 1.0,
                   friction: str | None = None, q: float | None = None,
                   v_stick: float = DEFAULT_V_STICK) -> tuple[np.ndarray, float]:
    """A point inside the gap with the load at rest and the motor spinning steadily.

    x = (0, 0, q, omega_m) with q mid-gap by default, and the tau that makes omega_m' = 0
    (found from two kernel evaluations: omega_m' is affine in tau there).  It is a trim of
    the velocities (q drifts at omega_m while the gap is crossed), the natural place to
    linearize "in the gap" when omega_m = 0 is a friction discontinuity.

    Returns
    -------
    x : ndarray (4,), tau : float [N m]
    """
    friction = plant_friction(plant, friction)
    p = params.vector()
    q = 0.5 * (params.alpha_r - params.alpha_l) if q is None else float(q)
    x = np.array([0.0, 0.0, q, float(omega_m)])
    d0 = _kernel_rhs(plant, friction, x, 0.0, p, v_stick)[3]
    d1 = _kernel_rhs(plant, friction, x, 1.0, p, v_stick)[3]
    if d1 == d0:
        raise GtsctlNumericalError(f"{plant} plant: omega_m' does not depend on tau at q = {q!r} rad")
    tau = -d0 / (d1 - d0)
    if abs(_kernel_rhs(plant, friction, x, tau, p, v_stick)[3]) > 1e-9 * (1.0 + abs(d0)):
        raise GtsctlNumericalError(f"{plant} plant: omega_m' is not affine in tau at q = {q!r} rad")
    return x, float(tau)


@dataclasses.dataclass(frozen=True)
class GapContactComparison:
    """Linearizations of one plant inside the gap and in contact.

    Attributes
    ----------
    plant, friction : str
    gap : Linearization
        At :func:`gap_motor_trim` (motor spinning in the gap, load at rest).
    contact : Linearization
        At the steady-rotation trim :func:`~gtsctl.linearization.operating_points.find_trim` (right flank).
    """

    plant: str
    friction: str
    gap: Linearization
    contact: Linearization

    def rows(self) -> list[dict]:
        """One dict per case: eigenvalues, poles, zeros, gain and whether theta_l responds."""
        out = []
        for name, lin in (("gap", self.gap), ("contact", self.contact)):
            for side, model in lin.models.items():
                g = model.transfer()
                out.append({"case": name + (f" [{side}]" if side else ""), "eigenvalues": model.eigenvalues,
                            "poles": g.poles, "zeros": g.zeros, "gain": g.gain, "responds": g.responds})
        return out

    def __repr__(self) -> str:
        lines = [f"GapContactComparison({self.plant}/{self.friction})"]
        for r in self.rows():
            tf = "theta_l/tau = 0 (no response)" if not r["responds"] else \
                f"poles {_fmt_complex(r['poles'])}, zeros {_fmt_complex(r['zeros'])}, gain {r['gain']:.6g}"
            lines.append(f"  {r['case']:8s} eig {_fmt_complex(r['eigenvalues'])}; {tf}")
        return "\n".join(lines)

    def plot(self, ax=None):
        """Bode plots of theta_l/tau in the gap and in contact, on one pair of axes."""
        ax = self.gap.plot(ax=ax, label=f"{self.plant} gap")
        return self.contact.plot(ax=ax, label=f"{self.plant} contact")


def gap_vs_contact(plant: str, params: GearboxParams = TABLE1, *, omega_m: float = 1.0,
                   friction: str | None = None, method: str = "analytic") -> GapContactComparison:
    """Linearize ``plant`` inside the gap and in contact at motor speed ``omega_m`` [rad/s].

    In the gap the exact-dead-zone plants decouple (theta_l/tau = 0); in contact the
    physical plant is a two-mass spring with stiffness k_r (right flank) and the hybrid4
    plant a rigid inertia J_m + J_l/k_g^2.  The smooth model has no gap to speak of with
    Table 1 (its Ts' ~ (k_r + k_l)/2 mid-gap; see ``analysis/gap_stiffness.py``).
    """
    friction = plant_friction(plant, friction)
    xg, tg = gap_motor_trim(plant, params, omega_m=omega_m, friction=friction)
    gap = linearize(plant, xg, tg, params, friction=friction, method=method)
    trim = find_trim(plant, params, omega_m=omega_m, friction=friction)
    contact = linearize_trim(trim, method=method)
    return GapContactComparison(plant, friction, gap, contact)

"""Jacobians of the three models at a point: analytic (on a chosen side of each switching surface) and by central differences."""

from __future__ import annotations

import warnings
from typing import Sequence

import numpy as np

from gtsctl.errors import GtsctlNumericalError

from gtsctl.models import dynamics as dyn
from gtsctl.models.backlash import dead_zone, dead_zone_slope, smooth_dead_zone, smooth_dead_zone_d1
from gtsctl.models.friction import stribeck_curve_d1, two_line_branch
from gtsctl.linearization.operating_points import plant_friction
from gtsctl.params import TABLE1, GearboxParams, ParamVector
from gtsctl.systems.plants import DEFAULT_V_STICK, STATE_NAMES
from gtsctl.validation import shown

__all__ = ['analytic_jacobian', 'numeric_jacobian', 'NUMERIC_REL_STEP', 'NUMERIC_MIN_ULPS', 'NUMERIC_CHECK_RTOL',
           'NUMERIC_CANCEL_RTOL', 'compare_numeric', 'require_resolved', 'require_finite']


# --------------------------------------------------------------------------------------
# analytic Jacobians
# --------------------------------------------------------------------------------------
def friction_code(friction: str) -> int:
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


def hybrid4_in_contact(x, tau, p: ParamVector) -> bool:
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

    See Also
    --------
    numeric_jacobian : central differences, for the comparison.
    gtsctl.linearization.linearize.linearize : the entry point that uses both.

    Examples
    --------
    >>> A, B, C, D = analytic_jacobian("smooth", [0.0, 0.0, 0.0, 1.0], 0.0)
    >>> round(float(A[3, 3]), 4)                 # -b2/B, B = J_m + J_l/k_g^2 = 0.03: -0.1/0.03 (eqs. 15, 18)
    -3.3333
    >>> round(float(B[3, 0]), 4)                 # 1/B [1/(kg m^2)]
    33.3333
    """
    friction = plant_friction(plant, friction)
    p = params.vector()
    x = np.asarray(x, dtype=float)
    if plant == "physical":
        A, b, cT, dT = _physical_jac(x, tau, p, friction_code(friction), v_stick)
    elif plant == "hybrid4":
        A, b, cT, dT = _hybrid4_jac(x, tau, p, hybrid4_in_contact(x, tau, p) if contact is None else contact)
    else:
        A, b, cT, dT = _smooth_jac(x, tau, p)
    C = np.vstack([np.eye(4), [-p.k_g, 0.0, 1.0, 0.0], cT])
    D = np.zeros((6, 1))
    D[5, 0] = dT
    return A, b.reshape(4, 1), C, D


NUMERIC_REL_STEP = float(np.finfo(float).eps) ** (1.0 / 3.0)
"""Relative step of the central differences, h_j = NUMERIC_REL_STEP * max(1, |z_j|) (~6e-6: the
optimum of truncation error h^2 against rounding eps/h), shrunk where needed (:func:`numeric_jacobian`)."""
NUMERIC_MIN_ULPS = 1000.0
"""The step is never shrunk below this many units in the last place of z_j."""
NUMERIC_CHECK_RTOL = 1e-5
"""Numeric and analytic Jacobians disagreeing by more than this (relative to 1 + max |entry|), plus
the rounding the steps allow (4 eps max|z| / min h), are reported as a warning."""
NUMERIC_CANCEL_RTOL = 1e-3
"""Finite differences whose rounding (4 eps |f_i| / h_j, :func:`require_resolved`) exceeds this
fraction of the Jacobian's entries are refused as numerical trouble: fewer than three digits survive."""


def numeric_jacobian(sys, x: np.ndarray, tau: float, piece):
    """A, B, C, D of ``sys`` at (x, tau) by central differences with a relative step per variable.

    The step h_j = NUMERIC_REL_STEP * max(1, |z_j|) (z = (x, tau)) scales with the variable,
    so it stays far above the float spacing of a large state (a fixed 1e-6 on theta = 1e9 is
    eight ulps, and comes out as a 5 % wrong step).  The model's switching surfaces sit at
    absolute places (the backlash gap is a few mrad of q = theta_m - k_g theta_l, also when
    theta is large), so h_j is divided by 10 while a perturbed point falls in another piece
    (``piece(x, tau)`` differs from the centre's), down to NUMERIC_MIN_ULPS ulps.  The step
    actually taken, (z_j + h) - (z_j - h) in floating point, is the divisor.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A plant of :mod:`gtsctl.systems.plants`.
    x : ndarray, shape (4,)
        State [rad, rad/s, rad, rad/s].
    tau : float
        Motor torque [N m].
    piece : callable
        ``piece(x, tau)``: a label of the smooth piece (mode) the point lies in.

    Returns
    -------
    A, B, C, D : ndarray
        The Jacobians.
    steps : ndarray
        The central-difference step taken per variable of (x, tau).

    See Also
    --------
    analytic_jacobian, compare_numeric

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.systems.plants import smooth_plant
    >>> A, B, C, D, steps = numeric_jacobian(smooth_plant(), np.array([0.0, 0.0, 0.0, 1.0]), 0.0, lambda x, t: 0)
    >>> round(float(A[3, 3]), 4)                 # = the analytic -b2/B
    -3.3333
    """
    z = np.r_[x, tau]
    n = x.size

    def f(zz):
        return np.asarray(sys._rhs(0.0, zz[:n], zz[n:]), dtype=float)

    def g(zz):
        return np.asarray(sys._out(0.0, zz[:n], zz[n:]), dtype=float)

    centre = piece(z[:n], z[n])
    steps = np.empty(z.size)
    F = np.empty((n, z.size))
    G = np.empty((g(z).size, z.size))
    for j in range(z.size):
        h = NUMERIC_REL_STEP * max(1.0, abs(z[j]))
        h_min = NUMERIC_MIN_ULPS * float(np.spacing(max(1.0, abs(z[j]))))
        while True:
            zp, zm = z.copy(), z.copy()
            zp[j] += h
            zm[j] -= h
            same = piece(zp[:n], zp[n]) == centre and piece(zm[:n], zm[n]) == centre
            if same or h / 10.0 < h_min:
                break
            h /= 10.0
        h2 = zp[j] - zm[j]  # the step actually taken (rounding)
        steps[j] = h2
        F[:, j] = (f(zp) - f(zm)) / h2
        G[:, j] = (g(zp) - g(zm)) / h2
    return F[:, :n], F[:, n:], G[:, :n], G[:, n:], steps


def compare_numeric(numeric, analytic, plant, x, tau, rtol: float) -> None:
    """Warn when the finite differences (state space ``numeric``) disagree with the analytic Jacobians
    (``analytic``) by more than ``rtol`` relative to 1 + max |entry| (at a differentiable point).

    Parameters
    ----------
    numeric, analytic : control.StateSpace
        The two linearizations.
    plant : str
        Plant name for the message.
    x : array_like
        The point [rad, rad/s, rad, rad/s].
    tau : float
        Torque [N m].
    rtol : float
        Allowed relative difference.

    Warns
    -----
    UserWarning
        One line naming the worst entry.

    See Also
    --------
    numeric_jacobian

    Examples
    --------
    >>> import control as ct
    >>> compare_numeric(ct.ss([[-1.0]], [[1.0]], [[1.0]], 0), ct.ss([[-1.0]], [[1.0]], [[1.0]], 0), "smooth", [0], 0.0, 1e-6)
    """
    worst, where = 0.0, ""
    for name in "ABCD":
        a = np.asarray(getattr(numeric, name), dtype=float)
        b = np.asarray(getattr(analytic, name), dtype=float)
        scale = 1.0 + max(np.max(np.abs(a)), np.max(np.abs(b)))
        i, j = np.unravel_index(np.argmax(np.abs(a - b)), a.shape)
        d = float(abs(a[i, j] - b[i, j]) / scale)
        if d > worst:
            worst, where = d, f"{name}[{i},{j}]: numeric {a[i, j]:.6g}, analytic {b[i, j]:.6g}"
    if worst > rtol:
        warnings.warn(f"numeric and analytic linearizations of the {plant} plant disagree at x = "
                      f"{np.asarray(x).tolist()!r}, tau = {tau:g}: {where} (relative {worst:.1e} > "
                      f"{rtol:.1e}); trust the analytic one", stacklevel=3)


def require_resolved(F, values, rows: Sequence[str], steps, plant: str, x, tau) -> None:
    """Raise :class:`GtsctlNumericalError` if the central differences ``F`` are lost to cancellation.

    Entry (i, j) is (f_i(z + h_j) - f_i(z - h_j)) / (2 h_j): both values carry a rounding of
    about eps |f_i|, so the difference has an error of at least 4 eps |f_i| / (2 h_j) (the
    terms summed into f_i are at least |f_i| in size).  Where that noise is more than
    :data:`NUMERIC_CANCEL_RTOL` of 1 + max |F|, the small terms are gone: at tau = 1e200 the
    omega_m row of A of the physical plant comes out as zeros (issue 21), not [150, 0, -30, -10].

    Parameters
    ----------
    F : array_like, shape (m, n)
        Central differences of ``m`` values by the ``n`` variables z = (x, tau) (e.g. [A B]).
    values : array_like, shape (m,)
        The values differenced, at the centre (e.g. xdot).
    rows : sequence of str
        Their names, for the message (e.g. ``theta_l'``).
    steps : array_like, shape (n,)
        The step taken per variable, (z_j + h) - (z_j - h), as :func:`numeric_jacobian` returns it.
    plant : str
        Plant name for the message.
    x : array_like
        The point [rad, rad/s, rad, rad/s].
    tau : float
        Torque [N m].

    Raises
    ------
    GtsctlNumericalError
        One line naming the worst entry, the value it is taken from, the noise, and whether the
        torque or the state makes the value so large.

    See Also
    --------
    numeric_jacobian, compare_numeric

    Examples
    --------
    >>> import numpy as np
    >>> x = np.array([0.0, 0.0, 0.01, 1.0])
    >>> require_resolved(np.eye(4, 5), [0.0, 0.0, 1.0, 0.0], "abcd", np.full(5, 1e-5), "smooth", x, 0.0)  # nothing lost
    >>> require_resolved(np.zeros((4, 5)), [0.0, 0.0, 1.0, 1e202], "abcd", np.full(5, 1e-5), "physical", x, 1e200)
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlNumericalError: central differences of the physical plant at x = [0.0, 0.0, 0.01, 1.0], tau = 1e+200 are lost to cancellation: d = 1e+202 is too large for a step of 1e-05 in theta_l (rounding noise ~8.9e+191 against Jacobian entries of ~1); the torque tau = 1e+200 N m (CLI --tau) is too large for finite differences: use the analytic method
    """
    F = np.atleast_2d(np.asarray(F, dtype=float))
    mag = np.abs(np.asarray(values, dtype=float)).reshape(-1, 1)
    noise = 4.0 * np.finfo(float).eps * mag / np.abs(np.asarray(steps, dtype=float)).reshape(1, -1)
    scale = 1.0 + np.max(np.abs(F), initial=0.0)
    i, j = np.unravel_index(np.argmax(noise), noise.shape)
    if not noise[i, j] > NUMERIC_CANCEL_RTOL * scale:
        return
    xs = np.asarray(x, dtype=float).reshape(-1)
    cols = list(STATE_NAMES) + ["tau"] if F.shape[1] == len(STATE_NAMES) + 1 else [f"z[{k}]" for k in range(F.shape[1])]
    if abs(float(tau)) >= np.max(np.abs(xs), initial=0.0):
        cause = f"the torque tau = {float(tau):g} N m (CLI --tau) is too large"
    else:
        cause = f"the state (max |x| = {np.max(np.abs(xs)):g}) is too large"
    raise GtsctlNumericalError(
        f"central differences of the {plant} plant at x = {xs.tolist()!r}, tau = {float(tau):g} are lost to "
        f"cancellation: {rows[i]} = {float(mag[i, 0]):g} is too large for a step of {float(steps[j]):.2g} in {cols[j]} "
        f"(rounding noise ~{float(noise[i, j]):.2g} against Jacobian entries of ~{scale:.3g}); {cause} for "
        f"finite differences: use the analytic method")


def require_finite(what: str, plant: str, x, tau, *arrays) -> None:
    """Raise :class:`GtsctlNumericalError` (overflow) if any of ``arrays`` is not finite.

    Parameters
    ----------
    what : str
        What the arrays are, for the message.
    plant : str
        Plant name.
    x : array_like
        The point.
    tau : float
        Torque [N m].
    *arrays : array_like
        The values to check.

    Raises
    ------
    GtsctlNumericalError
        Naming ``what``, the plant and the point.

    See Also
    --------
    gtsctl.linearization.linearize.linearize : reports an overflow through it (exit 3 at the CLI).

    Examples
    --------
    >>> require_finite("xdot", "smooth", [0, 0, 0, 0], 1e308, [1.0, float("inf")])
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlNumericalError: xdot of the smooth plant at x = [0, 0, 0, 0], tau = 1e+308 is not finite (overflow: the torque or the state is too large for the model)
    """
    for a in arrays:
        if not np.all(np.isfinite(np.asarray(a, dtype=float))):
            raise GtsctlNumericalError(
                f"{what} of the {plant} plant at x = {np.asarray(x).tolist()!r}, tau = {shown(tau)} is not finite "
                f"(overflow: the torque or the state is too large for the model)")

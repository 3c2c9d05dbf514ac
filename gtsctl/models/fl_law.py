"""Feedback-linearizing (FL) law for the smooth model, hand-derived (eqs. 19-27, errata E11-E13).

For the smooth model (eqs. 17-18 as corrected) with output h(x) = x1 = theta_l, write
q = x3 - k_g x1, q' = x4 - k_g x2, Ts, Ts', Ts'' at q, and for the active friction line i

    f4 = -(b_i x4 + a_i sign(x4)) / B,   g4 = 1/B   (the x4 row: x4' = f4 + g4 tau),

with B = J_m + |sign(Ts)| J_l/k_g^2 (eq. 15; piecewise constant, so it has no derivative
terms).  The Lie derivatives along f, with g = (0, 0, 0, g4):

    z1 = h        = x1
    z2 = Lf h     = x2
    z3 = Lf^2 h   = (-c_l x2 + k_g Ts) / J_l
    z4 = Lf^3 h   = -(c_l/J_l) z3 + (k_g/J_l) Ts' q'
    Lf^4 h        = -(c_l/J_l) z4 + (k_g/J_l) (Ts'' q'^2 + Ts' (f4 - k_g z3))
    Lg Lf^3 h     = (k_g/J_l) Ts' g4,      Lg Lf^k h = 0 for k < 3

(h, z2, z3 do not depend on x4, and z4 depends on x4 only through q').  Since
Ts' = k_r s1 + k_l s2 > 0 (s1, s2 of eq. 22), the relative degree is 4 everywhere and
z = T(x) (eq. 21) is a full change of coordinates: there are no internal dynamics.  The law

    tau = alpha + beta v,   alpha = -Lf^4 h / (Lg Lf^3 h),   beta = 1 / (Lg Lf^3 h)

(eq. 23 corrected) gives z4' = v, i.e. the chain of eq. 28.  beta = J_l B / (k_g Ts') is
eq. 25/27.  It grows without bound as Ts' -> 0 (large rho inside the gap: Ts' ~
k_r e^{-rho k_r alpha_r} + k_l e^{-rho k_l alpha_l} at q = 0), hence the optional torque
limit of :func:`fl_torque`.  ``gtsctl.design.fl_symbolic`` derives the same law symbolically from
f, g, h; ``tests/test_fl_symbolic.py`` checks the two agree.

The kernels are scalar and numba-compilable, like :mod:`gtsctl.models.dynamics`.
"""

from __future__ import annotations

import math


from gtsctl.models.backlash import smooth_dead_zone, smooth_dead_zone_d1, smooth_dead_zone_d2
from gtsctl.models.dynamics import smooth_inertia, smooth_rhs_given
from gtsctl.models.friction import two_line_friction

__all__ = ["outer_loop_input", "FL_OK", "FL_SATURATED", "FL_SINGULAR", "smooth_fl_terms", "fl_transform", "fl_alpha_beta",
           "fl_torque", "fl_torque_given", "fl_state_finite"]

FL_OK = 0
"""Status of :func:`fl_torque`: the exact FL torque, within the limit."""
FL_SATURATED = 1
"""Status of :func:`fl_torque`: the limit is active, tau = +-tau_max (linearization lost)."""
FL_SINGULAR = 2
"""Status of :func:`fl_torque`: no finite torque (Lg Lf^3 h underflowed, or a non-finite
state); tau is NaN and the caller must stop."""


def smooth_fl_terms(x, p):
    """(z1, z2, z3, z4, Lf^4 h, Lg Lf^3 h) of the smooth model at state ``x``.

    Parameters
    ----------
    x : sequence of 4 floats
        State (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s]), eq. 16.
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    tuple of 6 floats
        z1 [rad], z2 [rad/s], z3 [rad/s^2], z4 [rad/s^3] (eq. 21 corrected),
        Lf^4 h [rad/s^4] and Lg Lf^3 h [rad/(s^4 N m)] (> 0; may underflow to 0).

    See Also
    --------
    fl_transform, fl_torque
    gtsctl.design.fl_symbolic.smooth_model_symbolic : the sympy derivation these are checked against.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p, x = TABLE1.vector(), (2.0, 0.5, 10.0, 1.0)            # Table 1, the paper's x0
    >>> terms = smooth_fl_terms(x, p)
    >>> terms[:2], bool(terms[5] > 0)                           # z1 = theta_l, z2 = omega_l; Lg Lf^3 h > 0
    ((2.0, 0.5), True)

    Notes
    -----
    The drift terms z3 and f4 come from :func:`gtsctl.models.dynamics.smooth_rhs_given`
    at tau = 0, so the friction line is the model's own (line 1 for |x4| <= v_sw, eq. 6,
    else line 2; sign(0) = 0).
    """
    # the drift f(x) of x' = f(x) + g(x) tau is the smooth model at tau = 0: its x2 row is
    # z3 = Lf^2 h and its x4 row is f4 (dynamics.smooth_rhs_given: one copy of eqs. 17-18)
    f_m = two_line_friction(x[3], p.a1, p.b1, p.a2, p.b2)
    _, z3, _, f4 = smooth_rhs_given(x, 0.0, p, f_m)
    q = x[2] - p.k_g * x[0]
    qd = x[3] - p.k_g * x[1]
    Ts = smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
    Ts1 = smooth_dead_zone_d1(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
    Ts2 = smooth_dead_zone_d2(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
    B = smooth_inertia(Ts, p)
    z4 = -(p.c_l / p.J_l) * z3 + (p.k_g / p.J_l) * Ts1 * qd
    Lf4h = -(p.c_l / p.J_l) * z4 + (p.k_g / p.J_l) * (Ts2 * qd * qd + Ts1 * (f4 - p.k_g * z3))
    LgLf3h = (p.k_g / p.J_l) * Ts1 / B
    return x[0], x[1], z3, z4, Lf4h, LgLf3h


def fl_transform(x, p):
    """z = T(x) of eq. 21 (corrected, E11): (theta_l, omega_l, theta_l'', theta_l''').

    Units [rad], [rad/s], [rad/s^2], [rad/s^3]; see :func:`smooth_fl_terms`.

    Parameters
    ----------
    x : sequence of 4 floats
        State [rad, rad/s, rad, rad/s].
    p : ParamVector

    Returns
    -------
    tuple of 4 floats

    See Also
    --------
    smooth_fl_terms

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p, x = TABLE1.vector(), (2.0, 0.5, 10.0, 1.0)            # Table 1, the paper's x0
    >>> fl_transform(x, p)[:2]
    (2.0, 0.5)
    """
    z1, z2, z3, z4, _, _ = smooth_fl_terms(x, p)
    return z1, z2, z3, z4


def fl_alpha_beta(x, p):
    """(alpha, beta) of u = alpha(x) + beta(x) v (eqs. 23-27 corrected).

    alpha = -Lf^4 h / Lg Lf^3 h [N m], beta = 1 / Lg Lf^3 h [N m s^4/rad], as Python
    floats.  Where Lg Lf^3 h is tiny they may overflow to +-inf, and where it underflowed
    to 0 they are (NaN, inf): use :func:`fl_torque` for a torque that is never non-finite.

    Parameters
    ----------
    x : sequence of 4 floats
        State [rad, rad/s, rad, rad/s].
    p : ParamVector

    Returns
    -------
    alpha : float
        [N m].
    beta : float
        [N m s^4/rad].

    See Also
    --------
    fl_torque

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p, x = TABLE1.vector(), (2.0, 0.5, 10.0, 1.0)            # Table 1, the paper's x0
    >>> alpha, beta = fl_alpha_beta(x, p)
    >>> tau, status = fl_torque(x, 3.0, p, float("inf"))
    >>> abs(tau - (alpha + beta * 3.0)) < 1e-12, status          # u = alpha + beta v, FL_OK
    (True, 0)
    """
    _, _, _, _, Lf4h, LgLf3h = smooth_fl_terms(x, p)
    g = float(LgLf3h)
    if g > 0.0:
        return -float(Lf4h) / g, 1.0 / g
    return math.nan, math.inf


def fl_torque(x, v, p, tau_max):
    """(tau, status): the FL torque for outer-loop input ``v``, limited to |tau| <= tau_max.

    Parameters
    ----------
    x : sequence of 4 floats
        State of the smooth model, eq. 16.
    v : float
        Outer-loop input (eq. 29), the desired theta_l'''' [rad/s^4].
    p : ParamVector
        Gearbox parameters.
    tau_max : float
        Torque limit [N m], > 0; ``math.inf`` for none.

    Returns
    -------
    tau : float
        (v - Lf^4 h) / Lg Lf^3 h [N m] if finite and within the limit; else +-tau_max
        (sign of the exact torque); NaN only with status FL_SINGULAR.
    status : int
        FL_OK, FL_SATURATED (the limit is active) or FL_SINGULAR (Lg Lf^3 h underflowed
        or the exact torque overflowed, and no finite limit was given; or the state/v is
        not finite).  Callers must stop on FL_SINGULAR.

    See Also
    --------
    fl_alpha_beta, outer_loop_input

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p, x = TABLE1.vector(), (2.0, 0.5, 10.0, 1.0)            # Table 1, the paper's x0
    >>> fl_torque(x, 1e9, p, 5.0)                                # a huge v: the limit is active
    (5.0, 1)
    """
    if not fl_state_finite(x, v):
        return math.nan, FL_SINGULAR
    return fl_torque_given(smooth_fl_terms(x, p), v, tau_max)


def fl_state_finite(x, v):
    """True if the state x (4 floats) and the outer-loop input v are finite (the FL law's domain).

    Parameters
    ----------
    x : sequence of 4 floats
        State [rad, rad/s, rad, rad/s].
    v : float
        Outer-loop input [rad/s^4].

    Returns
    -------
    bool

    See Also
    --------
    fl_torque, fl_torque_given

    Examples
    --------
    >>> fl_state_finite((2.0, 0.5, 10.0, 1.0), 0.0), fl_state_finite((2.0, 0.5, float("nan"), 1.0), 0.0)
    (True, False)
    """
    return (math.isfinite(x[0]) and math.isfinite(x[1]) and math.isfinite(x[2]) and math.isfinite(x[3])
            and math.isfinite(v))


def fl_torque_given(terms, v, tau_max):
    """(tau, status) of :func:`fl_torque` from the terms :func:`smooth_fl_terms` already computed.

    A caller that needs both z = T(x) and the torque (the event engine's controller) computes
    the terms once; :func:`fl_torque` is this on ``smooth_fl_terms(x, p)``, after its
    finiteness check (:func:`fl_state_finite`).

    Parameters
    ----------
    terms : tuple of 6 floats
        ``smooth_fl_terms(x, p)``: (z1, z2, z3, z4, Lf^4 h, Lg Lf^3 h).
    v : float
        Outer-loop input (eq. 29) [rad/s^4], finite.
    tau_max : float
        Torque limit [N m], > 0; ``math.inf`` for none.

    Returns
    -------
    tau : float
    status : int
        As :func:`fl_torque`.

    See Also
    --------
    fl_torque

    Examples
    --------
    The same torque as :func:`fl_torque` at the paper's x0 (Table 1, v = 0):

    >>> from gtsctl.params import TABLE1
    >>> p, x = TABLE1.vector(), (2.0, 0.5, 10.0, 1.0)
    >>> fl_torque_given(smooth_fl_terms(x, p), 0.0, math.inf) == fl_torque(x, 0.0, p, math.inf)
    True
    """
    Lf4h, LgLf3h = terms[4], terms[5]
    # Python floats: division overflow gives inf quietly (numpy scalars would warn)
    num = float(v) - float(Lf4h)
    g = float(LgLf3h)
    if not (math.isfinite(num) and math.isfinite(g)):
        return math.nan, FL_SINGULAR
    if g > 0.0:
        tau = num / g
    elif num == 0.0:
        return math.nan, FL_SINGULAR  # 0/0: Lg Lf^3 h = 0, the law is undefined here
    else:
        tau = math.copysign(math.inf, num)
    if abs(tau) <= tau_max:  # False for tau = +-inf unless tau_max = inf
        if math.isfinite(tau):
            return tau, FL_OK
        return math.nan, FL_SINGULAR
    if math.isfinite(tau_max):
        return math.copysign(tau_max, num), FL_SATURATED
    return math.nan, FL_SINGULAR


def outer_loop_input(z1, z2, z3, z4, k1, k2, k3, k4, M, r):
    """v = M r - k z of eq. 29 [rad/s^4]: the outer pole-placement loop, the only copy.

    ``k1..k4`` and ``M`` come from :func:`gtsctl.design.outer_loop.design_outer_loop`
    (eqs. 30-31), ``r`` is the load-angle reference [rad].

    Parameters
    ----------
    z1, z2, z3, z4 : float
        Chain state [rad, rad/s, rad/s^2, rad/s^3].
    k1, k2, k3, k4 : float
        Gains [1/s^4, 1/s^3, 1/s^2, 1/s].
    M : float
        Forward gain [1/s^4].
    r : float
        Reference [rad].

    Returns
    -------
    float
        v [rad/s^4].

    See Also
    --------
    gtsctl.design.outer_loop.design_outer_loop

    Examples
    --------
    >>> outer_loop_input(2.0, 0, 0, 0, 81, 108, 54, 12, 81, 2.0)   # at rest on r = 2: v = 81*2 - 81*2
    0.0
    """
    return M * r - (k1 * z1 + k2 * z2 + k3 * z3 + k4 * z4)

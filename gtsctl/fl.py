"""Feedback-linearizing (FL) law for the smooth model, hand-derived (eqs. 19-27, errata E9-E11).

For the smooth model (eqs. 17-18 as corrected) with output h(x) = x1 = theta_l, write
q = x3 - k_g x1, q' = x4 - k_g x2, Ts, Ts', Ts'' at q, and for the active friction line i

    f4 = -(b_i x4 + a_i sign(x4)) / B,   g4 = 1/B   (the x4 row: x4' = f4 + g4 tau).

The Lie derivatives along f, with g = (0, 0, 0, g4):

    z1 = h        = x1
    z2 = Lf h     = x2
    z3 = Lf^2 h   = (-c_l x2 + k_g Ts) / J_l
    z4 = Lf^3 h   = -(c_l/J_l) z3 + (k_g/J_l) Ts' q'
    Lf^4 h        = -(c_l/J_l) z4 + (k_g/J_l) (Ts'' q'^2 + Ts' (f4 - k_g z3))
    Lg Lf^3 h     = (k_g/J_l) Ts' g4,      Lg Lf^k h = 0 for k < 3,

so the relative degree is 4 everywhere (Ts' > 0) and z = T(x) (eq. 21) is a full change
of coordinates: there are no internal dynamics.  The law

    tau = (v - Lf^4 h) / (Lg Lf^3 h)     (eq. 23 corrected: alpha = -Lf^4 h / Lg Lf^3 h)

gives z4' = v, i.e. the chain of eq. 28.  beta = 1/(Lg Lf^3 h) = J_l B / (k_g Ts'),
which is eq. 25/27 once Ts' = k_r s1 + k_l s2.  It grows without bound as Ts' -> 0
(large rho inside the gap), hence the optional torque limit.

The kernels are scalar and numba-compilable, like :mod:`gtsctl.dynamics`.
"""

from __future__ import annotations

import math

import numpy as np

from .backlash import smooth_dead_zone, smooth_dead_zone_d1, smooth_dead_zone_d2
from .dynamics import smooth_inertia

__all__ = ["FL_OK", "FL_SATURATED", "FL_SINGULAR", "smooth_fl_terms", "fl_transform", "fl_torque"]

FL_OK = 0
FL_SATURATED = 1
FL_SINGULAR = 2


def smooth_fl_terms(x, p):
    """(z1, z2, z3, z4, Lf^4 h, Lg Lf^3 h) of the smooth model at state ``x``."""
    q = x[2] - p.k_g * x[0]
    qd = x[3] - p.k_g * x[1]
    Ts = smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
    Ts1 = smooth_dead_zone_d1(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
    Ts2 = smooth_dead_zone_d2(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
    B = smooth_inertia(Ts, p)
    if abs(x[3]) <= (p.a1 - p.a2) / (p.b2 - p.b1):
        a, b = p.a1, p.b1
    else:
        a, b = p.a2, p.b2
    f4 = -(b * x[3] + a * np.sign(x[3])) / B
    z3 = (-p.c_l * x[1] + p.k_g * Ts) / p.J_l
    z4 = -(p.c_l / p.J_l) * z3 + (p.k_g / p.J_l) * Ts1 * qd
    Lf4h = -(p.c_l / p.J_l) * z4 + (p.k_g / p.J_l) * (Ts2 * qd * qd + Ts1 * (f4 - p.k_g * z3))
    LgLf3h = (p.k_g / p.J_l) * Ts1 / B
    return x[0], x[1], z3, z4, Lf4h, LgLf3h


def fl_transform(x, p):
    """z = T(x) of eq. 21 (corrected, E10): (theta_l, omega_l, theta_l'', theta_l''')."""
    z1, z2, z3, z4, _, _ = smooth_fl_terms(x, p)
    return z1, z2, z3, z4


def fl_torque(x, v, p, tau_max):
    """(tau, status): the FL torque for outer-loop input ``v``, limited to |tau| <= tau_max.

    status is FL_OK, FL_SATURATED (the limit is active) or FL_SINGULAR (Lg Lf^3 h
    underflowed and no finite limit was given; tau is then NaN and callers must stop).
    """
    z1, z2, z3, z4, Lf4h, LgLf3h = smooth_fl_terms(x, p)
    num = v - Lf4h
    if LgLf3h > 0.0:
        tau = num / LgLf3h
    else:
        tau = math.copysign(math.inf, num)
    if math.isfinite(tau) and abs(tau) <= tau_max:
        return tau, FL_OK
    if math.isfinite(tau_max):
        return math.copysign(tau_max, num), FL_SATURATED
    return math.nan, FL_SINGULAR

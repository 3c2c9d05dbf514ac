"""Friction models: Stribeck with stiction (eq. 3) and its two-line linearization (eqs. 4-7).

Pure functions, vectorized over numpy arrays, numpy ufuncs only (compilable by numba).
Speeds in [rad/s], torques in [N m].  The friction torque opposes motion: the motor
equation reads ``J_m dw/dt = tau - Dead(q) - friction``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gtsctl.errors import GtsctlInputError

__all__ = [
    "stribeck_curve",
    "stribeck_curve_d1",
    "stribeck_friction",
    "two_line_friction",
    "two_line_branch",
    "TwoLineFriction",
    "two_line_from_stribeck",
    "PAPER_TWO_LINE",
]


def stribeck_curve(v, F_c, F_s, F_v, v_s):
    """Sliding friction of eq. 3 (erratum E1): (F_c + (F_s - F_c) e^{-|v|/v_s}) sign(v) + F_v v."""
    return (F_c + (F_s - F_c) * np.exp(-np.abs(v) / v_s)) * np.sign(v) + F_v * v


def stribeck_curve_d1(v, F_c, F_s, F_v, v_s):
    """d/dv of :func:`stribeck_curve` for v != 0: F_v - (F_s - F_c)/v_s e^{-|v|/v_s} [N m s/rad]."""
    return F_v - (F_s - F_c) / v_s * np.exp(-np.abs(v) / v_s)


def stribeck_friction(v, applied, F_c, F_s, F_v, v_s, v_stick=0.0):
    """Stribeck friction with stiction, eq. 3 [N m].

    While the surfaces stick (``|v| <= v_stick``; ``v_stick = 0`` means exactly v = 0) the
    friction balances the applied torque up to the breakaway level: it equals
    ``applied`` if ``|applied| <= F_s``, and ``F_s sign(applied)`` otherwise (breakaway).
    When sliding it is :func:`stribeck_curve`.  A positive ``v_stick`` is Karnopp's
    band, which lets a continuous solver hold a stuck motor.

    Parameters
    ----------
    v : array_like
        Sliding speed [rad/s].
    applied : array_like
        The other torques on the body, which friction must balance to stick [N m].
    """
    stuck = np.abs(v) <= v_stick
    hold = np.where(np.abs(applied) <= F_s, applied, F_s * np.sign(applied))
    return np.where(stuck, hold, stribeck_curve(v, F_c, F_s, F_v, v_s))


def two_line_branch(v, a1, b1, a2, b2):
    """Which line of eq. 7 is active: 1 if ``|v| <= v_sw`` (d1), else 2 (d2)."""
    v_sw = (a1 - a2) / (b2 - b1)
    return np.where(np.abs(v) <= v_sw, 1, 2)


def two_line_friction(v, a1, b1, a2, b2):
    """Two-line friction, eq. 7 (erratum E3): a_i sign(v) + b_i v, i = 1 for |v| <= v_sw, else 2."""
    v_sw = (a1 - a2) / (b2 - b1)
    low = np.abs(v) <= v_sw
    return np.where(low, a1, a2) * np.sign(v) + np.where(low, b1, b2) * v


class TwoLineFriction(NamedTuple):
    """The lines d1 (a1 + b1 v) and d2 (a2 + b2 v) of eqs. 4-5, for v > 0; odd for v < 0."""

    a1: float
    b1: float
    a2: float
    b2: float

    @property
    def v_sw(self) -> float:
        """Speed where the lines meet, eq. 6: (a1 - a2)/(b2 - b1) [rad/s]."""
        return (self.a1 - self.a2) / (self.b2 - self.b1)

    def __call__(self, v):
        """Friction torque at speed ``v`` [N m]."""
        return two_line_friction(v, *self)


PAPER_TWO_LINE = TwoLineFriction(a1=1.5, b1=-2.2, a2=0.5567, b2=0.1)
"""The (a1, b1, a2, b2) of Table 1; v_sw = 0.9433/2.3 = 0.41013 rad/s (erratum E5)."""


def two_line_from_stribeck(F_c: float, F_s: float, F_v: float, v_s: float, v_max: float) -> TwoLineFriction:
    """Tangent lines of the Stribeck curve at v = 0+ and at v = v_max (eqs. 4-6).

    d1 touches the curve at (0+, F_s): a1 = F_s, b1 = F_v - (F_s - F_c)/v_s.
    d2 touches it at v_max: b2 = curve'(v_max), a2 = curve(v_max) - b2 v_max.

    Raises
    ------
    GtsctlInputError
        If ``v_max`` is not a finite positive speed, or the lines do not meet at a
        positive speed (no Stribeck dip: F_s <= F_c).
    """
    if not (math.isfinite(v_max) and v_max > 0.0):
        raise GtsctlInputError(f"v_max = {v_max!r} must be a finite speed > 0 [rad/s]")
    a1 = float(F_s)
    b1 = float(stribeck_curve_d1(0.0, F_c, F_s, F_v, v_s))
    b2 = float(stribeck_curve_d1(v_max, F_c, F_s, F_v, v_s))
    a2 = float(stribeck_curve(v_max, F_c, F_s, F_v, v_s)) - b2 * v_max
    lines = TwoLineFriction(a1, b1, a2, b2)
    if not (b2 > b1 and a1 > a2):
        raise GtsctlInputError(
            f"F_s = {F_s!r}, F_c = {F_c!r}: the tangents at 0+ and v_max meet at v_sw = {lines.v_sw!r}; "
            "a two-line model needs F_s > F_c (a Stribeck dip)"
        )
    return lines

"""Friction models: Stribeck with stiction (eq. 3) and its two-line linearization (eqs. 4-7).

Pure functions, vectorized over numpy arrays, numpy ufuncs only (compilable by numba).
Speeds in [rad/s], torques in [N m].  The friction torque opposes motion: the motor
equation reads ``J_m dw/dt = tau - Dead(q) - friction``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "stribeck_curve",
    "stribeck_curve_d1",
    "stribeck_friction",
    "two_line_friction",
    "two_line_branch",
    "two_line_stick_friction",
    "switching_speed",
]


def stribeck_curve(v, F_c, F_s, F_v, v_s):
    """Sliding friction of eq. 3 (erratum E1): (F_c + (F_s - F_c) e^{-|v|/v_s}) sign(v) + F_v v.

    Parameters
    ----------
    v : float or ndarray
        Sliding speed [rad/s].
    F_c, F_s : float
        Coulomb and static friction torque [N m].
    F_v : float
        Viscous coefficient [N m s/rad].
    v_s : float
        Stribeck velocity [rad/s].

    Returns
    -------
    float or ndarray
        [N m].

    See Also
    --------
    stribeck_friction : with stiction at v = 0.

    Examples
    --------
    >>> F_c, F_s, F_v, v_s = 0.5567, 1.5, 0.1, 0.41013          # the Stribeck curve of erratum E2
    >>> round(float(stribeck_curve(1e-12, F_c, F_s, F_v, v_s)), 9)     # v -> 0+: F_s
    1.5
    >>> float(stribeck_curve(0.0, F_c, F_s, F_v, v_s))                 # sign(0) = 0
    0.0
    """
    return (F_c + (F_s - F_c) * np.exp(-np.abs(v) / v_s)) * np.sign(v) + F_v * v


def stribeck_curve_d1(v, F_c, F_s, F_v, v_s):
    """d/dv of :func:`stribeck_curve` for v != 0: F_v - (F_s - F_c)/v_s e^{-|v|/v_s} [N m s/rad].

    Parameters
    ----------
    v : float or ndarray
        Sliding speed [rad/s].
    F_c, F_s : float
        Coulomb and static friction torque [N m].
    F_v : float
        Viscous coefficient [N m s/rad].
    v_s : float
        Stribeck velocity [rad/s].

    Returns
    -------
    float or ndarray
        [N m s/rad].

    See Also
    --------
    stribeck_curve

    Examples
    --------
    >>> F_c, F_s, F_v, v_s = 0.5567, 1.5, 0.1, 0.41013          # the Stribeck curve of erratum E2
    >>> round(float(stribeck_curve_d1(0.0, F_c, F_s, F_v, v_s)), 3)     # the slope b1 of d1 (erratum E2)
    -2.2
    """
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
    F_c, F_s : float
        Coulomb and static friction torque [N m].
    F_v : float
        Viscous coefficient [N m s/rad].
    v_s : float
        Stribeck velocity [rad/s].
    v_stick : float
        Karnopp band [rad/s], >= 0.

    Returns
    -------
    float or ndarray
        Friction torque [N m].

    See Also
    --------
    stribeck_curve : the sliding branch.

    Examples
    --------
    >>> F_c, F_s, F_v, v_s = 0.5567, 1.5, 0.1, 0.41013          # the Stribeck curve of erratum E2
    >>> float(stribeck_friction(0.0, 1.0, F_c, F_s, F_v, v_s))           # stuck: balances 1 N m < F_s
    1.0
    >>> float(stribeck_friction(0.0, 2.0, F_c, F_s, F_v, v_s))           # breakaway at F_s
    1.5
    """
    stuck = np.abs(v) <= v_stick
    hold = np.where(np.abs(applied) <= F_s, applied, F_s * np.sign(applied))
    return np.where(stuck, hold, stribeck_curve(v, F_c, F_s, F_v, v_s))


def switching_speed(a1, b1, a2, b2):
    """Speed where the lines d1 and d2 meet, eq. 6 (erratum E5): (a1 - a2)/(b2 - b1) [rad/s].

    The only place this formula is written (``tests/test_layout.py`` checks it).

    Parameters
    ----------
    a1, b1, a2, b2 : float
        The lines d1, d2 [N m, N m s/rad].

    Returns
    -------
    float
        v_sw [rad/s].

    See Also
    --------
    two_line_branch

    Examples
    --------
    >>> a1, b1, a2, b2 = 1.5, -2.2, 0.5567, 0.1                 # Table 1
    >>> round(switching_speed(a1, b1, a2, b2), 5)        # 0.9433/2.3
    0.41013
    """
    return (a1 - a2) / (b2 - b1)


def two_line_branch(v, a1, b1, a2, b2):
    """Which line of eq. 7 is active: 1 if ``|v| <= v_sw`` (d1), else 2 (d2).

    The one friction-line selection of gtsctl: models, FL law and simulators call it.

    Parameters
    ----------
    v : float or ndarray
        Motor speed [rad/s].
    a1, a2 : float
        Intercepts of the lines d1, d2 [N m].
    b1, b2 : float
        Slopes of the lines [N m s/rad].

    Returns
    -------
    int or ndarray of int
        1 or 2.

    See Also
    --------
    two_line_friction, switching_speed

    Examples
    --------
    >>> a1, b1, a2, b2 = 1.5, -2.2, 0.5567, 0.1                 # Table 1
    >>> two_line_branch(np.array([0.1, 1.0]), a1, b1, a2, b2).tolist()
    [1, 2]
    """
    return np.where(np.abs(v) <= switching_speed(a1, b1, a2, b2), 1, 2)


def two_line_friction(v, a1, b1, a2, b2):
    """Two-line friction, eq. 7 (erratum E3): a_i sign(v) + b_i v, i = 1 for |v| <= v_sw, else 2.

    Parameters
    ----------
    v : float or ndarray
        Motor speed [rad/s].
    a1, a2 : float
        Intercepts of the lines d1, d2 [N m].
    b1, b2 : float
        Slopes of the lines [N m s/rad].

    Returns
    -------
    float or ndarray
        [N m].

    See Also
    --------
    two_line_stick_friction : with a stick phase.

    Examples
    --------
    >>> a1, b1, a2, b2 = 1.5, -2.2, 0.5567, 0.1                 # Table 1
    >>> round(float(two_line_friction(1.0, a1, b1, a2, b2)), 4)   # d2 at 1 rad/s: 0.5567 + 0.1
    0.6567
    """
    low = two_line_branch(v, a1, b1, a2, b2) == 1
    return np.where(low, a1, a2) * np.sign(v) + np.where(low, b1, b2) * v


def two_line_stick_friction(w_m, applied, p, v_stick):
    """Two-line friction (eq. 7) with the stiction rule of eq. 3, breakaway level a1 [N m].

    While ``|w_m| <= v_stick`` (Karnopp's band; 0 means exactly w_m = 0) the friction
    holds the motor: it equals ``applied`` if ``|applied| <= a1``, else ``a1 sign(applied)``
    (breakaway).  Outside the band it is :func:`two_line_friction`.

    Composed, not retyped: the stick branch is that of :func:`stribeck_friction`
    evaluated at v = 0 with the breakaway level ``F_s = a1`` (its sliding-curve arguments
    are then unused), and the sliding branch is :func:`two_line_friction`.

    Parameters
    ----------
    w_m : float or ndarray
        Motor speed [rad/s].
    applied : float or ndarray
        The other torques on the motor, ``tau - Dead(q)`` [N m].
    p : ParamVector
        Parameters (uses a1, b1, a2, b2).
    v_stick : float
        Karnopp band [rad/s], >= 0.

    Returns
    -------
    float or ndarray
        [N m].

    See Also
    --------
    two_line_friction, stribeck_friction

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> float(two_line_stick_friction(0.0, 1.0, p, 0.0)), float(two_line_stick_friction(0.0, 2.0, p, 0.0))
    (1.0, 1.5)
    """
    hold = stribeck_friction(0.0 * w_m, applied, p.a1, p.a1, 0.0, 1.0, 0.0)
    return np.where(np.abs(w_m) <= v_stick, hold, two_line_friction(w_m, p.a1, p.b1, p.a2, p.b2))

"""Backlash nonlinearities: the exact dead zone (eq. 2) and the smooth one Ts (eq. 12).

All functions are pure, vectorized over numpy arrays (scalars work too), and
written with numpy ufuncs only, so that :mod:`gtsctl.simulation.fastpath` can compile the very
same code with numba.  ``q = theta_m - k_g * theta_l`` is the backlash angle [rad];
the returned torques are in [N m] (motor side).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "dead_zone",
    "dead_zone_slope",
    "dead_zone_energy",
    "smooth_dead_zone",
    "smooth_dead_zone_d1",
    "smooth_dead_zone_d2",
    "softplus",
    "logistic",
    "logistic_d1",
]


def softplus(u):
    """ln(1 + e^u), overflow-free for every u: max(u, 0) + log1p(e^-|u|).

    Parameters
    ----------
    u : float or ndarray
        Argument [-].

    Returns
    -------
    float or ndarray

    See Also
    --------
    smooth_dead_zone : Ts of eq. 12, a difference of two softplus terms.

    Examples
    --------
    >>> round(float(softplus(0.0)), 12), float(softplus(1000.0)), float(softplus(-1000.0))   # ln 2; u; e^u underflows
    (0.69314718056, 1000.0, 0.0)
    """
    return np.maximum(u, 0.0) + np.log1p(np.exp(-np.abs(u)))


def logistic(u):
    """1/(1 + e^-u), overflow-free for every u, with full relative accuracy for u < 0.

    Parameters
    ----------
    u : float or ndarray
        Argument [-].

    Returns
    -------
    float or ndarray

    See Also
    --------
    softplus : whose derivative it is.

    Examples
    --------
    >>> float(logistic(0.0)), float(logistic(1000.0)), float(logistic(-1000.0))
    (0.5, 1.0, 0.0)
    """
    return np.exp(np.minimum(u, 0.0)) / (1.0 + np.exp(-np.abs(u)))


def logistic_d1(u):
    """Derivative of :func:`logistic`: e^-|u| / (1 + e^-|u|)^2.

    Parameters
    ----------
    u : float or ndarray
        Argument [-].

    Returns
    -------
    float or ndarray

    See Also
    --------
    logistic

    Examples
    --------
    >>> float(logistic_d1(0.0))                      # s (1 - s) at s = 1/2
    0.25
    """
    e = np.exp(-np.abs(u))
    return e / (1.0 + e) ** 2


def dead_zone(q, k_r, k_l, alpha_r, alpha_l):
    """Exact asymmetric dead zone Dead(q), eq. 2 [N m].

    ``k_r (q - alpha_r)`` for ``q >= alpha_r``, 0 in the gap ``-alpha_l <= q <= alpha_r``,
    ``k_l (q + alpha_l)`` for ``q <= -alpha_l``.  Stiffnesses in [N m/rad], gaps in [rad].

    Parameters
    ----------
    q : float or ndarray
        Backlash angle theta_m - k_g theta_l [rad].
    k_r, k_l : float
        Right and left flank stiffness [N m/rad].
    alpha_r, alpha_l : float
        Right and left half-gaps [rad].

    Returns
    -------
    float or ndarray
        Dead(q) [N m].

    See Also
    --------
    smooth_dead_zone : the smooth approximation Ts.
    dead_zone_slope : its one-sided slopes.

    Examples
    --------
    >>> k_r, k_l, a_r, a_l = 0.3, 0.2, 0.001, 0.002          # Table 1
    >>> [round(float(dead_zone(q, k_r, k_l, a_r, a_l)), 6) for q in (-0.012, 0.0, 0.011)]   # k_l (q + a_l), 0, k_r (q - a_r)
    [-0.002, 0.0, 0.003]
    """
    return k_r * np.maximum(q - alpha_r, 0.0) + k_l * np.minimum(q + alpha_l, 0.0)


def dead_zone_slope(q, k_r, k_l, alpha_r, alpha_l, side=1.0):
    """One-sided slope of Dead(q) [N m/rad]: from the right if ``side > 0``, else from the left.

    Dead is not differentiable at the corners ``q = alpha_r`` and ``q = -alpha_l``; there
    the two sides differ (0 and k_r, or k_l and 0).  Elsewhere both sides agree.

    Parameters
    ----------
    q : float or ndarray
        Backlash angle theta_m - k_g theta_l [rad].
    k_r, k_l : float
        Right and left flank stiffness [N m/rad].
    alpha_r, alpha_l : float
        Right and left half-gaps [rad].
    side : float
        > 0: the slope from the right; otherwise from the left.

    Returns
    -------
    float or ndarray
        [N m/rad].

    See Also
    --------
    dead_zone

    Examples
    --------
    >>> k_r, k_l, a_r, a_l = 0.3, 0.2, 0.001, 0.002          # Table 1
    >>> float(dead_zone_slope(a_r, k_r, k_l, a_r, a_l, 1.0)), float(dead_zone_slope(a_r, k_r, k_l, a_r, a_l, -1.0))
    (0.3, 0.0)
    """
    right = side > 0.0
    above_r = np.where(right, q >= alpha_r, q > alpha_r)
    below_l = np.where(right, q < -alpha_l, q <= -alpha_l)
    return np.where(above_r, k_r, 0.0) + np.where(below_l, k_l, 0.0)


def dead_zone_energy(q, k_r, k_l, alpha_r, alpha_l):
    """Potential energy of the dead-zone spring, V(q) with V' = Dead(q) [J].

    ``k_r (q - alpha_r)^2 / 2`` beyond the right flank, ``k_l (q + alpha_l)^2 / 2`` beyond
    the left one, 0 in the gap.

    Parameters
    ----------
    q : float or ndarray
        Backlash angle theta_m - k_g theta_l [rad].
    k_r, k_l : float
        Right and left flank stiffness [N m/rad].
    alpha_r, alpha_l : float
        Right and left half-gaps [rad].

    Returns
    -------
    float or ndarray
        V(q) [J].

    See Also
    --------
    dead_zone : V'(q).

    Examples
    --------
    >>> k_r, k_l, a_r, a_l = 0.3, 0.2, 0.001, 0.002          # Table 1
    >>> round(float(dead_zone_energy(0.011, k_r, k_l, a_r, a_l)), 9)     # 0.3 * 0.01^2 / 2
    1.5e-05
    """
    return 0.5 * k_r * np.maximum(q - alpha_r, 0.0) ** 2 + 0.5 * k_l * np.minimum(q + alpha_l, 0.0) ** 2


def smooth_dead_zone(q, k_r, k_l, alpha_r, alpha_l, rho):
    """Smooth dead zone Ts(q), eq. 12 [N m].

    Ts(q) = (1/rho) ln[(1 + e^{rho k_r (q - alpha_r)}) / (1 + e^{-rho k_l (q + alpha_l)})],
    evaluated as a difference of two softplus terms, so that it never overflows.
    ``|Ts - Dead| < ln(2)/rho`` everywhere; ``rho`` in [1/(N m)].

    Parameters
    ----------
    q : float or ndarray
        Backlash angle theta_m - k_g theta_l [rad].
    k_r, k_l : float
        Right and left flank stiffness [N m/rad].
    alpha_r, alpha_l : float
        Right and left half-gaps [rad].
    rho : float
        Soft degree of eq. 12 [1/(N m)].

    Returns
    -------
    float or ndarray
        Ts(q) [N m].

    See Also
    --------
    dead_zone, smooth_dead_zone_d1

    Examples
    --------
    >>> k_r, k_l, a_r, a_l = 0.3, 0.2, 0.001, 0.002          # Table 1
    >>> ts = float(smooth_dead_zone(100.0, k_r, k_l, a_r, a_l, 20.0))
    >>> abs(ts - float(dead_zone(100.0, k_r, k_l, a_r, a_l))) < 1e-12  # far on a flank (rho k_r q = 600) Ts = Dead
    True
    """
    return (softplus(rho * k_r * (q - alpha_r)) - softplus(-rho * k_l * (q + alpha_l))) / rho


def smooth_dead_zone_d1(q, k_r, k_l, alpha_r, alpha_l, rho):
    """Ts'(q) = k_r s1 + k_l s2 > 0 [N m/rad], with s1, s2 the logistic terms of eq. 22.

    Parameters
    ----------
    q : float or ndarray
        Backlash angle theta_m - k_g theta_l [rad].
    k_r, k_l : float
        Right and left flank stiffness [N m/rad].
    alpha_r, alpha_l : float
        Right and left half-gaps [rad].
    rho : float
        Soft degree of eq. 12 [1/(N m)].

    Returns
    -------
    float or ndarray
        [N m/rad].

    See Also
    --------
    smooth_dead_zone, smooth_dead_zone_d2

    Examples
    --------
    >>> k_r, k_l, a_r, a_l = 0.3, 0.2, 0.001, 0.002          # Table 1
    >>> round(float(smooth_dead_zone_d1(100.0, k_r, k_l, a_r, a_l, 20.0)), 9)  # far right: k_r
    0.3
    """
    return k_r * logistic(rho * k_r * (q - alpha_r)) + k_l * logistic(-rho * k_l * (q + alpha_l))


def smooth_dead_zone_d2(q, k_r, k_l, alpha_r, alpha_l, rho):
    """Ts''(q) = rho (k_r^2 s1 (1 - s1) - k_l^2 s2 (1 - s2)) [N m/rad^2].

    Parameters
    ----------
    q : float or ndarray
        Backlash angle theta_m - k_g theta_l [rad].
    k_r, k_l : float
        Right and left flank stiffness [N m/rad].
    alpha_r, alpha_l : float
        Right and left half-gaps [rad].
    rho : float
        Soft degree of eq. 12 [1/(N m)].

    Returns
    -------
    float or ndarray
        [N m/rad^2].

    See Also
    --------
    smooth_dead_zone_d1

    Examples
    --------
    >>> k_r, k_l, a_r, a_l = 0.3, 0.2, 0.001, 0.002          # Table 1
    >>> abs(float(smooth_dead_zone_d2(100.0, k_r, k_l, a_r, a_l, 20.0))) < 1e-9  # straight far on a flank
    True
    """
    # k * k, not k**2: Python's float ** raises OverflowError (k = 1e300) where * gives inf, as numba does
    return rho * (
        k_r * k_r * logistic_d1(rho * k_r * (q - alpha_r)) - k_l * k_l * logistic_d1(-rho * k_l * (q + alpha_l))
    )

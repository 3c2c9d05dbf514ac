"""Describing functions of the GTS nonlinearities, with their closed forms.

Longer than 500 lines: one class per nonlinearity, each with its closed form and the
checks of its parameters; they share the dual-input ramp integral and read best together.

Every class is a :class:`control.DescribingFunctionNonlinearity`: ``F(x)`` is the
nonlinearity itself (the static map, or the hysteresis with its memory) and
``F.describing_function(A)`` the analytic first-harmonic gain for the input
``A sin(theta)``, so :func:`control.describing_function` and
:func:`control.describing_function_response` use the closed form.

The asymmetric dead zone needs more than python-control offers: its output has a mean,
so the input that keeps a loop with an integrator in balance is ``B + A sin(theta)``
with a bias ``B != 0``.  :class:`AsymmetricDeadZoneDF` gives the dual-input
describing function: the first-harmonic gain ``N_A(A, B)`` and the mean output
``M_0(A, B)`` (= ``N_0(A, B) B``, with ``N_0`` the bias gain).

=============================  ===================================  =========================
class                          nonlinearity                         used for
=============================  ===================================  =========================
:class:`DeadZoneDF`            symmetric dead zone, eq. 2           backlash, alpha_r = alpha_l
:class:`AsymmetricDeadZoneDF`  dead zone of eq. 2, both flanks      backlash (dual input)
:class:`FrictionBacklashDF`    friction-controlled backlash         play with hysteresis
:class:`CoulombFrictionDF`     F_c sign(v) + F_v v (relay)          Coulomb friction
:class:`StribeckFrictionDF`    sliding curve of eq. 3               Stribeck friction
:class:`TwoLineFrictionDF`     two-line friction, eq. 7             linearized friction
=============================  ===================================  =========================

:func:`numeric_describing_function` is an independent quadrature (midpoint rule over
one period, with a warm-up period for a nonlinearity with memory) used to check the
closed forms.

References
----------
.. [1] A. Gelb and W. E. Vander Velde, *Multiple-Input Describing Functions and
   Nonlinear System Design*, McGraw-Hill, 1968 (dead zone, backlash, relay; the
   dual-input describing function).
.. [2] K. J. Astrom and R. M. Murray, *Feedback Systems*, 2nd ed., 2021, sec. 10.5.
"""

from __future__ import annotations

import functools
import math
from typing import Callable

import numpy as np
import scipy.optimize
import scipy.special
from control import DescribingFunctionNonlinearity

from gtsctl.models.backlash import dead_zone
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.models.friction import stribeck_curve, switching_speed, two_line_friction
from gtsctl.validation import real_scalar, shown
from gtsctl.vocabulary import new_form

__all__ = [
    "DeadZoneDF",
    "AsymmetricDeadZoneDF",
    "FrictionBacklashDF",
    "CoulombFrictionDF",
    "StribeckFrictionDF",
    "TwoLineFrictionDF",
    "ramp_dual_input",
    "numeric_describing_function",
]


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------
def _elementwise(method):
    """Let a scalar ``method(self, A, ...)`` take an array of amplitudes too (same shape out)."""

    @functools.wraps(method)
    def wrapper(self, A, *args, **kwargs):
        if np.ndim(A) == 0:
            return method(self, A, *args, **kwargs)
        arr = np.asarray(A, dtype=float)
        return np.array([method(self, a, *args, **kwargs) for a in arr.ravel()]).reshape(arr.shape)

    return wrapper


def _check_amplitude(A: float) -> float:
    A = real_scalar("amplitude A", A)
    if not (math.isfinite(A) and A >= 0.0):
        raise GtsctlInputError(f"amplitude A = {shown(A)} must be a finite number >= 0")
    return A


def _check(name: str, value: float, rule: str, unit: str) -> float:
    value = real_scalar(name, value, unit=unit)
    ok = math.isfinite(value) and (rule == "any" or (rule == "pos" and value > 0) or (rule == "nonneg" and value >= 0))
    if not ok:
        need = {"pos": "> 0", "nonneg": ">= 0", "any": "finite"}[rule]
        raise GtsctlInputError(f"{name} = {shown(value)} must be {need} [{unit}]")
    return value


def _f(x: float) -> float:
    """(2/pi)(asin x + x sqrt(1 - x^2)) clipped to +-1 outside [-1, 1] (python-control's ``_f``)."""
    if x >= 1.0:
        return 1.0
    if x <= -1.0:
        return -1.0
    return (math.asin(x) + x * math.sqrt(1.0 - x * x)) * 2.0 / math.pi


def ramp_dual_input(A: float, B: float, c: float) -> tuple[float, float]:
    """Dual-input describing function of the unit ramp ``R(x) = max(x - c, 0)``.

    For ``x = B + A sin(theta)`` with ``s = (c - B)/A`` and ``theta0 = asin(s)`` the
    ramp is active on ``theta0 < theta < pi - theta0``, and

    * first-harmonic gain  ``n = b_1/A = (1 - f(s))/2``, with
      ``f(s) = (2/pi)(asin s + s sqrt(1 - s^2))``;
    * mean output ``m = (A/(2 pi)) [2 sqrt(1 - s^2) - s (pi - 2 theta0)]``;

    ``n = 0, m = 0`` for ``s >= 1`` (never active), ``n = 1, m = B - c`` for ``s <= -1``
    (always active).  The dead zone is a sum of two such ramps.

    Parameters
    ----------
    A : float
        Amplitude of the sinusoid [input unit], >= 0.
    B : float
        Bias (mean) of the input [input unit].
    c : float
        Corner of the ramp [input unit].

    Returns
    -------
    n, m : float
        First-harmonic gain [-] and mean output [input unit].

    See Also
    --------
    AsymmetricDeadZoneDF.dual_input : two ramps.

    Examples
    --------
    >>> n, m = ramp_dual_input(1.0, 0.0, 0.0)     # corner at the mean: s = 0, n = 1/2, m = A/pi (hand)
    >>> round(n, 6), round(m, 6)
    (0.5, 0.31831)
    """
    if A == 0.0:
        return (1.0, B - c) if B > c else (0.0, 0.0)
    s = (c - B) / A
    if s >= 1.0:
        return 0.0, 0.0
    if s <= -1.0:
        return 1.0, B - c
    th0 = math.asin(s)
    n = 0.5 * (1.0 - _f(s))
    m = A / (2.0 * math.pi) * (2.0 * math.sqrt(1.0 - s * s) - s * (math.pi - 2.0 * th0))
    return n, m


# --------------------------------------------------------------------------------------
# dead zones (backlash as a spring with a gap, eq. 2)
# --------------------------------------------------------------------------------------
class AsymmetricDeadZoneDF(DescribingFunctionNonlinearity):
    """Dead zone of eq. 2 with flank slopes ``k_r, k_l`` and half-gaps ``alpha_r, alpha_l``.

    ``Dead(x) = k_r max(x - alpha_r, 0) + k_l min(x + alpha_l, 0)``.  For the input
    ``x = B + A sin(theta)`` (dual input [1]_), with :func:`ramp_dual_input` ``(n, m)``:

    * ``N_A(A, B) = k_r n(A, B, alpha_r) + k_l n(A, -B, alpha_l)``  (first-harmonic gain),
    * ``M_0(A, B) = k_r m(A, B, alpha_r) - k_l m(A, -B, alpha_l)``  (mean output),

    the left flank being the ramp of ``-x`` mirrored.  The describing function is real
    (the map is static and single-valued).

    Parameters
    ----------
    k_r, k_l : float
        Right and left flank stiffness [N m/rad], > 0.
    alpha_r, alpha_l : float
        Right and left half-gap [rad], >= 0.
    bias : float
        Input bias ``B`` [rad] used by :meth:`describing_function` (default 0).

    See Also
    --------
    DeadZoneDF : the symmetric case.
    gtsctl.limit_cycles.harmonic_balance.harmonic_balance : uses the dual-input DF and the bias.

    Examples
    --------
    >>> F = AsymmetricDeadZoneDF(0.3, 0.2, 0.001, 0.002)
    >>> round(F.first_harmonic_gain(0.1, 0.0), 6)
    0.245544
    """

    def __init__(self, k_r: float, k_l: float, alpha_r: float, alpha_l: float, bias: float = 0.0):
        super().__init__()
        self.k_r = _check("k_r", k_r, "pos", "N m/rad")
        self.k_l = _check("k_l", k_l, "pos", "N m/rad")
        self.alpha_r = _check("alpha_r", alpha_r, "nonneg", "rad")
        self.alpha_l = _check("alpha_l", alpha_l, "nonneg", "rad")
        self.bias = _check("bias", bias, "any", "rad")

    @classmethod
    def from_params(cls, params) -> "AsymmetricDeadZoneDF":
        """The dead zone of a :class:`~gtsctl.params.GearboxParams`."""
        return cls(params.k_r, params.k_l, params.alpha_r, params.alpha_l)

    def __call__(self, x):
        """Dead(x), eq. 2 [N m] (:func:`gtsctl.models.backlash.dead_zone`)."""
        return dead_zone(x, self.k_r, self.k_l, self.alpha_r, self.alpha_l)

    def _isstatic(self) -> bool:
        return True

    @property
    def min_active_amplitude(self) -> float:
        """Smallest amplitude [rad] at which a sinusoid (with its best bias) reaches a flank:
        half the total gap, (alpha_r + alpha_l)/2.  Below it N_A = 0: the input stays in the gap."""
        return 0.5 * (self.alpha_r + self.alpha_l)

    def dual_input(self, A: float, B: float) -> tuple[float, float]:
        """``(N_A(A, B), M_0(A, B))``: first-harmonic gain [N m/rad] and mean output [N m]."""
        A = _check_amplitude(A)
        B = float(B)
        n_r, m_r = ramp_dual_input(A, B, self.alpha_r)
        n_l, m_l = ramp_dual_input(A, -B, self.alpha_l)
        return self.k_r * n_r + self.k_l * n_l, self.k_r * m_r - self.k_l * m_l

    @_elementwise
    def first_harmonic_gain(self, A: float, B: float = 0.0) -> float:
        """``N_A(A, B)`` [N m/rad]."""
        return self.dual_input(A, B)[0]

    @_elementwise
    def mean_output(self, A: float, B: float = 0.0) -> float:
        """``M_0(A, B)``, the mean of Dead(B + A sin theta) over a period [N m]."""
        return self.dual_input(A, B)[1]

    def bias_gain(self, A: float, B: float) -> float:
        """``N_0(A, B) = M_0(A, B)/B`` [N m/rad] (python-control's missing bias term); B != 0."""
        if B == 0.0:
            raise GtsctlInputError("bias B = 0.0: the bias gain N_0 = M_0/B needs B != 0")
        return self.mean_output(A, B) / B

    def bias_for_mean(self, A: float, target: float = 0.0) -> float:
        """The bias ``B`` [rad] with ``M_0(A, B) = target`` (the dc balance).

        ``M_0`` is continuous and non-decreasing in ``B``, strictly increasing once
        the sinusoid touches a flank, so the root is unique where it exists.  For
        ``target = 0`` and ``A <= (alpha_r + alpha_l)/2`` every centred bias in the gap
        qualifies; the midpoint of the gap ``(alpha_r - alpha_l)/2`` is returned.

        Raises
        ------
        GtsctlNumericalError
            If the bracketing root search fails.
        """
        A = _check_amplitude(A)
        target = float(target)
        half = 0.5 * (self.alpha_r + self.alpha_l)
        mid = 0.5 * (self.alpha_r - self.alpha_l)
        if target == 0.0 and A <= half:
            return mid
        k_min = min(self.k_r, self.k_l)
        span = A + half + abs(target) / k_min + 1.0
        lo, hi = mid - span, mid + span
        g = lambda B: self.mean_output(A, B) - target  # noqa: E731
        try:
            return float(scipy.optimize.brentq(g, lo, hi, xtol=1e-15 * max(1.0, A), rtol=4 * np.finfo(float).eps))
        except ValueError as exc:  # pragma: no cover - g changes sign on [lo, hi] by construction
            raise GtsctlNumericalError(f"bias for mean output {target!r} at A = {shown(A)}: {exc}") from None

    @_elementwise
    def describing_function(self, A: float) -> float:
        """``N_A(A, self.bias)`` for the input ``self.bias + A sin theta`` [N m/rad]."""
        return self.first_harmonic_gain(A, self.bias)

    def __repr__(self) -> str:
        return (f"AsymmetricDeadZoneDF(k_r={self.k_r:g}, k_l={self.k_l:g}, "
                f"alpha_r={self.alpha_r:g}, alpha_l={self.alpha_l:g})")


class DeadZoneDF(AsymmetricDeadZoneDF):
    """Symmetric dead zone, slope ``k`` beyond the half-gap ``alpha`` (eq. 2 with equal sides).

    ``N(A) = k (1 - f(alpha/A))`` for ``A > alpha``, 0 otherwise, with
    ``f(x) = (2/pi)(asin x + x sqrt(1 - x^2))`` [1]_.  The mean output of a centred
    sinusoid is 0, so the dc balance of a loop with an integrator gives ``B = 0``.

    Parameters
    ----------
    k : float
        Flank stiffness [N m/rad], > 0.
    alpha : float
        Half-gap [rad], >= 0.

    See Also
    --------
    AsymmetricDeadZoneDF : unequal flanks and a bias.
    control.describing_function : python-control's numeric DF.
    """

    def __init__(self, k: float, alpha: float):
        """Slope ``k`` [N m/rad] beyond the half-gap ``alpha`` [rad] on both sides.

        Examples
        --------
        >>> F = DeadZoneDF(1.0, 0.1)
        >>> round(float(F.describing_function(0.2)), 6)   # 1 - f(0.5), f(x) = (2/pi)(asin x + x sqrt(1 - x^2))
        0.391002
        >>> F.describing_function([0.05, 0.1]).tolist()   # inside the gap: 0
        [0.0, 0.0]
        """
        k, alpha = _check("k", k, "pos", "N m/rad"), _check("alpha", alpha, "nonneg", "rad")
        super().__init__(k, k, alpha, alpha)
        self.k = self.k_r
        self.alpha = self.alpha_r

    def bias_for_mean(self, A: float, target: float = 0.0) -> float:
        """B with ``M_0(A, B) = target``; 0 for ``target = 0`` (odd map: a centred input has zero mean)."""
        if float(target) == 0.0:
            _check_amplitude(A)
            return 0.0
        return super().bias_for_mean(A, target)

    @_elementwise
    def describing_function(self, A: float) -> float:
        """``N(A) = k (1 - f(alpha/A))`` [N m/rad]."""
        A = _check_amplitude(A)
        if A <= self.alpha:
            return 0.0
        return self.k * (1.0 - _f(self.alpha / A))

    def __repr__(self) -> str:
        return f"DeadZoneDF(k={self.k:g}, alpha={self.alpha:g})"


# --------------------------------------------------------------------------------------
# friction-controlled backlash (hysteresis)
# --------------------------------------------------------------------------------------
class FrictionBacklashDF(DescribingFunctionNonlinearity):
    """Friction-controlled backlash of half-width ``alpha`` and gain ``k`` (hysteresis).

    The output ``y`` stays put while the input moves inside the play, and follows
    ``k (x -+ alpha)`` once the input pushes a side.  For ``A > alpha``, with
    ``x = 1 - 2 alpha/A`` ([1]_, Gelb & Vander Velde #48):

    ``N(A) = k [1/2 + f(x)/2] - j k (4/pi)(alpha/A)(1 - alpha/A)``,

    0 for ``A <= alpha``.  The lag (negative imaginary part) is the hysteresis.
    This is python-control's ``friction_backlash_nonlinearity(b)`` with
    ``b = 2 alpha`` and a gain ``k``.

    Parameters
    ----------
    k : float
        Gain of the engaged transmission [output/input unit], > 0.
    alpha : float
        Half-width of the play [input unit], >= 0.

    The order (gain, then the gap) is that of :class:`DeadZoneDF` and
    :class:`AsymmetricDeadZoneDF` (issue 23; it was ``(alpha, k=1)``).

    See Also
    --------
    control.friction_backlash_nonlinearity : python-control's, with b = 2 alpha.

    Examples
    --------
    >>> F = FrictionBacklashDF(1.0, 0.5)
    >>> N = complex(F.describing_function(1.0))   # x = 0: k/2 - j (4/pi)(1/2)(1/2) = 0.5 - 0.3183j (hand)
    >>> round(N.real, 4), round(N.imag, 4)
    (0.5, -0.3183)
    """

    @new_form("FrictionBacklashDF(k, alpha), gain first as DeadZoneDF(k, alpha)", positional=3)
    def __init__(self, k: float, alpha: float):
        super().__init__()
        self.alpha = _check("alpha", alpha, "nonneg", "input unit")
        self.k = _check("k", k, "pos", "output/input unit")
        self.center = 0.0

    def reset(self, center: float = 0.0) -> None:
        """Put the middle of the play at ``center`` [input unit]."""
        self.center = float(center)

    def __call__(self, x):
        """One step of the play: move the centre if ``x`` pushes a side; output ``k * centre``."""
        x = float(np.squeeze(x))
        if x - self.center > self.alpha:
            self.center = x - self.alpha
        elif x - self.center < -self.alpha:
            self.center = x + self.alpha
        return self.k * self.center

    def _isstatic(self) -> bool:
        return False

    @property
    def min_active_amplitude(self) -> float:
        """Smallest amplitude that moves the output: the half-width ``alpha`` of the play."""
        return self.alpha

    @_elementwise
    def describing_function(self, A: float) -> complex:
        """Complex describing function [output/input unit], lagging (Im <= 0)."""
        A = _check_amplitude(A)
        if A <= self.alpha:
            return 0.0 + 0.0j
        d = self.alpha / A
        re = 0.5 * (1.0 + _f(1.0 - 2.0 * d))
        im = -4.0 / math.pi * d * (1.0 - d)
        return complex(self.k * re, self.k * im)

    def __repr__(self) -> str:
        return f"FrictionBacklashDF(k={self.k:g}, alpha={self.alpha:g})"


# --------------------------------------------------------------------------------------
# friction (speed -> torque)
# --------------------------------------------------------------------------------------
class CoulombFrictionDF(DescribingFunctionNonlinearity):
    """Coulomb friction ``F_c sign(v)`` plus viscous ``F_v v`` (an ideal relay when F_v = 0).

    ``N(A) = 4 F_c/(pi A) + F_v`` [N m s/rad] ([2]_, relay); infinite at A = 0.

    Parameters
    ----------
    F_c : float
        Coulomb friction torque (relay height) [N m], >= 0.
    F_v : float
        Viscous coefficient [N m s/rad], >= 0.

    See Also
    --------
    StribeckFrictionDF, TwoLineFrictionDF

    Examples
    --------
    >>> round(float(CoulombFrictionDF(1.0).describing_function(2.0)), 6)   # 4 F_c/(pi A) = 2/pi (textbook)
    0.63662
    """

    def __init__(self, F_c: float, F_v: float = 0.0):
        super().__init__()
        self.F_c = _check("F_c", F_c, "nonneg", "N m")
        self.F_v = _check("F_v", F_v, "nonneg", "N m s/rad")

    def __call__(self, v):
        return self.F_c * np.sign(v) + self.F_v * v

    def _isstatic(self) -> bool:
        return True

    @_elementwise
    def describing_function(self, A: float) -> float:
        A = _check_amplitude(A)
        if A == 0.0:
            return math.inf if self.F_c > 0 else self.F_v
        return 4.0 * self.F_c / (math.pi * A) + self.F_v

    def __repr__(self) -> str:
        return f"CoulombFrictionDF(F_c={self.F_c:g}, F_v={self.F_v:g})"


_STRUVE_SWITCH = 12.0
"""Above this ``a = A/v_s`` the Struve closed form cancels catastrophically; use the series."""


def _stribeck_integral(a: float) -> float:
    """S(a) = int_0^pi e^{-a sin t} sin t dt = 2 + pi (L_1(a) - I_1(a)).

    L_1 is the modified Struve function, I_1 the modified Bessel function.  For
    ``a > 12`` the difference ``L_1 - I_1`` loses all digits, and the asymptotic series
    ``S ~ 2 sum_k binom(2k, k) 4^-k (2k+1)!/a^(2k+2)`` (from ``u = sin t``, expanding
    ``(1 - u^2)^(-1/2)``) is used, truncated at its smallest term (relative error
    < 2e-4 at a = 12, < 1e-7 at a = 20; the Stribeck term is a small part of N there).
    """
    if a <= _STRUVE_SWITCH:
        return 2.0 + math.pi * (float(scipy.special.modstruve(1, a)) - float(scipy.special.iv(1, a)))
    # term_0 = 2/a^2, term_{k+1} = term_k (2k+1)(2k+3)/a^2
    term, total = 2.0 / (a * a), 0.0
    for k in range(200):
        total += term
        nxt = term * (2 * k + 1) * (2 * k + 3) / (a * a)
        if nxt >= term or nxt < 1e-17 * total:
            break
        term = nxt
    return total


class StribeckFrictionDF(DescribingFunctionNonlinearity):
    """Stribeck sliding friction of eq. 3: ``(F_c + (F_s - F_c) e^{-|v|/v_s}) sign(v) + F_v v``.

    For ``v = A sin theta``:

    ``N(A) = F_v + (2/(pi A)) [2 F_c + (F_s - F_c) S(A/v_s)]``,

    with ``S(a) = int_0^pi e^{-a sin t} sin t dt = 2 + pi (L_1(a) - I_1(a))``
    (modified Struve L_1 and Bessel I_1).  Stiction (sticking at v = 0) takes no time
    on a sinusoid and does not enter.

    Parameters
    ----------
    F_c, F_s : float
        Coulomb and static friction torque [N m], >= 0.
    F_v : float
        Viscous coefficient [N m s/rad], >= 0.
    v_s : float
        Stribeck velocity [rad/s], > 0.

    See Also
    --------
    numeric_describing_function : the independent check of the closed form.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> F = StribeckFrictionDF.from_params(TABLE1)
    >>> N_num, _ = numeric_describing_function(F, 1.0)
    >>> abs(float(F.describing_function(1.0)) - N_num.real) < 1e-6     # closed form = quadrature
    True
    """

    def __init__(self, F_c: float, F_s: float, F_v: float, v_s: float):
        super().__init__()
        self.F_c = _check("F_c", F_c, "nonneg", "N m")
        self.F_s = _check("F_s", F_s, "nonneg", "N m")
        self.F_v = _check("F_v", F_v, "nonneg", "N m s/rad")
        self.v_s = _check("v_s", v_s, "pos", "rad/s")

    @classmethod
    def from_params(cls, params) -> "StribeckFrictionDF":
        """The Stribeck friction of a :class:`~gtsctl.params.GearboxParams`."""
        return cls(params.F_c, params.F_s, params.F_v, params.v_s)

    def __call__(self, v):
        """The sliding curve of eq. 3 (:func:`gtsctl.models.friction.stribeck_curve`) [N m]."""
        return stribeck_curve(v, self.F_c, self.F_s, self.F_v, self.v_s)

    def _isstatic(self) -> bool:
        return True

    @_elementwise
    def describing_function(self, A: float) -> float:
        A = _check_amplitude(A)
        if A == 0.0:
            return math.inf if self.F_s > 0 or self.F_c > 0 else self.F_v
        S = _stribeck_integral(A / self.v_s)
        return self.F_v + 2.0 / (math.pi * A) * (2.0 * self.F_c + (self.F_s - self.F_c) * S)

    def __repr__(self) -> str:
        return f"StribeckFrictionDF(F_c={self.F_c:g}, F_s={self.F_s:g}, F_v={self.F_v:g}, v_s={self.v_s:g})"


class TwoLineFrictionDF(DescribingFunctionNonlinearity):
    """Two-line friction of eq. 7: ``a_i sign(v) + b_i v``, line 1 for ``|v| <= v_sw``, else 2.

    Written as line 2 everywhere plus the correction ``c sign(v) + d v`` on
    ``|v| <= v_sw`` (``c = a1 - a2``, ``d = b1 - b2``).  With ``theta_w = asin(v_sw/A)``:

    * ``A <= v_sw``: ``N(A) = 4 a1/(pi A) + b1``;
    * ``A > v_sw``: ``N(A) = 4 a2/(pi A) + b2 + (4/(pi A)) [c (1 - cos theta_w)
      + d A (theta_w/2 - sin(2 theta_w)/4)]``.

    ``N`` may be negative (b1 < 0 is the falling Stribeck branch): negative damping.

    Parameters
    ----------
    a1, b1, a2, b2 : float
        Lines d1 and d2 of eqs. 4-5 [N m], [N m s/rad]; ``v_sw = (a1 - a2)/(b2 - b1) > 0``.

    See Also
    --------
    gtsctl.models.friction.two_line_friction : the nonlinearity.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> F = TwoLineFrictionDF.from_params(TABLE1)
    >>> round(F.v_sw, 5)                                               # eq. 6
    0.41013
    >>> N_num, _ = numeric_describing_function(F, 1.0)
    >>> abs(float(F.describing_function(1.0)) - N_num.real) < 1e-6     # closed form = quadrature
    True
    """

    def __init__(self, a1: float, b1: float, a2: float, b2: float):
        super().__init__()
        self.a1, self.b1, self.a2, self.b2 = (_check(n, v, "any", u) for n, v, u in (
            ("a1", a1, "N m"), ("b1", b1, "N m s/rad"), ("a2", a2, "N m"), ("b2", b2, "N m s/rad")))
        if self.b2 == self.b1 or not switching_speed(self.a1, self.b1, self.a2, self.b2) > 0:
            raise GtsctlInputError(f"a1={shown(a1)}, b1={shown(b1)}, a2={shown(a2)}, b2={shown(b2)} give no switching speed v_sw > 0 (eq. 6)")
        self.v_sw = switching_speed(self.a1, self.b1, self.a2, self.b2)

    @classmethod
    def from_params(cls, params) -> "TwoLineFrictionDF":
        """The two-line friction of a :class:`~gtsctl.params.GearboxParams`."""
        return cls(params.a1, params.b1, params.a2, params.b2)

    def __call__(self, v):
        """Eq. 7 (:func:`gtsctl.models.friction.two_line_friction`) [N m]."""
        return two_line_friction(v, self.a1, self.b1, self.a2, self.b2)

    def _isstatic(self) -> bool:
        return True

    @_elementwise
    def describing_function(self, A: float) -> float:
        A = _check_amplitude(A)
        if A == 0.0:
            return math.inf if self.a1 > 0 else self.b1
        if A <= self.v_sw:
            return 4.0 * self.a1 / (math.pi * A) + self.b1
        tw = math.asin(self.v_sw / A)
        c, d = self.a1 - self.a2, self.b1 - self.b2
        corr = 4.0 / (math.pi * A) * (c * (1.0 - math.cos(tw)) + d * A * (tw / 2.0 - math.sin(2.0 * tw) / 4.0))
        return 4.0 * self.a2 / (math.pi * A) + self.b2 + corr

    def __repr__(self) -> str:
        return f"TwoLineFrictionDF(a1={self.a1:g}, b1={self.b1:g}, a2={self.a2:g}, b2={self.b2:g})"


# --------------------------------------------------------------------------------------
# independent numerical check
# --------------------------------------------------------------------------------------
def numeric_describing_function(F: Callable, A: float, B: float = 0.0, num_points: int = 20000) -> tuple[complex, float]:
    """First-harmonic gain and mean output of ``F(B + A sin theta)`` by quadrature.

    Midpoint rule over one period (spectrally accurate for smooth periodic
    integrands, O(num_points^-2) at kinks).  A nonlinearity with memory (no
    ``_isstatic`` or ``_isstatic() == False``) is first driven through one warm-up
    period.  This is an independent reference for the closed forms, not used by them.

    Parameters
    ----------
    F : callable
        The nonlinearity, ``F(x)``; arrays accepted when static.
    A : float
        Amplitude [input unit], > 0.
    B : float
        Bias of the input [input unit].
    num_points : int
        Quadrature points over one period.

    Returns
    -------
    N : complex
        ``(b_1 + j a_1)/A`` with ``b_1, a_1`` the sine and cosine Fourier coefficients.
    mean : float
        Mean output over the period.

    See Also
    --------
    DeadZoneDF, control.describing_function

    Examples
    --------
    >>> N, mean = numeric_describing_function(DeadZoneDF(1.0, 0.1), 0.2)
    >>> round(N.real, 6), round(float(DeadZoneDF(1.0, 0.1).describing_function(0.2)), 6)   # = the closed form
    (0.391002, 0.391002)
    """
    A = _check_amplitude(A)
    if A == 0.0:
        raise GtsctlInputError("amplitude A = 0.0: the numeric describing function needs A > 0")
    theta = (np.arange(num_points) + 0.5) * (2.0 * np.pi / num_points)
    x = B + A * np.sin(theta)
    static = hasattr(F, "_isstatic") and F._isstatic()
    if static:
        y = np.asarray(F(x), dtype=float)
        if y.shape != x.shape:
            y = np.array([float(np.squeeze(F(xi))) for xi in x])
    else:
        for xi in x:
            F(xi)
        y = np.array([float(np.squeeze(F(xi))) for xi in x])
    b1 = 2.0 * np.mean(y * np.sin(theta))
    a1 = 2.0 * np.mean(y * np.cos(theta))
    return complex(b1 / A, a1 / A), float(np.mean(y))

"""Outer loop of the FL design (eqs. 28-31): gains k and forward gain M for any four poles.

The linearized system (eq. 28) is the Brunovsky chain z' = A z + b v, y = z1, with
A the 4x4 shift matrix and b = e4.  With v = -k z + M r (eq. 29) the closed-loop matrix
A - b k is a companion matrix whose characteristic polynomial is

    det(sI - A + b k) = s^4 + k4 s^3 + k3 s^2 + k2 s + k1,

so k is read off the desired polynomial prod(s - p_i) directly.  We do not call
``control.place`` or ``control.acker``: in python-control 0.10.2 ``place`` (scipy's
``place_poles``) refuses a pole repeated more than rank(B) = 1 times and returns silently
wrong gains for clustered poles (at a spread of 1e-5 even a closed loop with a pole in the
right half plane), and ``acker`` returns a 1-D array; ``tests/test_design.py`` keeps
"canary" tests of these bugs.  Unit dc gain from r to y needs M = -1/(c (A - b k)^-1 b)
= k1 (eq. 30).

The result is verified through the characteristic polynomial, not through eigenvalues (a
4-fold pole is ill-conditioned: a perturbation eps of k moves it by eps^(1/4)):
det(sI - A + b k) is evaluated by LU (``numpy.linalg.det``) at points on circles of radius
2|p_i| and 1, and compared with prod(s - p_i) evaluated directly from the poles.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Iterable

import numpy as np

from gtsctl.reprs import html_summary
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError, GtsctlTypeError
from gtsctl.models.scenario import PAPER_POLES
from gtsctl.validation import shown, user_stacklevel

__all__ = ["OuterLoopDesign", "design_outer_loop", "normalize_poles", "chain_matrices", "charpoly_residual",
           "format_pole", "format_charpoly", "CHECK_TOL"]


ORDER = 4
"""Length of the chain = relative degree of the smooth model."""

CHECK_TOL = 1e-10
"""Largest accepted relative residual of the characteristic-polynomial check.

Measured residuals are 1e-15 to 2e-14 for poles from 1e-8 to 1e8 [1/s]; a relative error
of 1e-6 in any one gain gives a residual >= 9e-7 (``tests/test_design.py``)."""

_CONJ_RTOL = 1e-12
"""Relative distance at which two poles count as each other's conjugate."""


def chain_matrices() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, b, c) of the Brunovsky chain of eq. 28: 4x4 shift, b = e4 (4x1), c = e1 (1x4).

    Returns
    -------
    A : ndarray, shape (4, 4)
        Shift matrix, ones on the superdiagonal.
    b : ndarray, shape (4, 1)
        Input vector e4.
    c : ndarray, shape (1, 4)
        Output vector e1 (z1 = theta_l).

    See Also
    --------
    design_outer_loop : places the poles of A - b k.

    Examples
    --------
    >>> A, b, c = chain_matrices()
    >>> A[0].tolist(), b.ravel().tolist(), c.ravel().tolist()
    ([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0])
    """
    A = np.diag(np.ones(ORDER - 1), 1)
    b = np.zeros((ORDER, 1))
    b[-1, 0] = 1.0
    c = np.zeros((1, ORDER))
    c[0, 0] = 1.0
    return A, b, c


def _as_pole_array(poles) -> np.ndarray:
    """``poles`` as a flat complex array, or a GtsctlInputError naming the bad value.

    Accepted: one number (Python or numpy scalar, complex allowed) or a flat sequence /
    1-D array of numbers.  Refused: strings, None, bools (``True`` is not a pole), nested
    sequences and arrays of more than one dimension (a 2x2 array is not four poles).
    """
    if isinstance(poles, (str, bytes)):
        raise GtsctlTypeError(f"poles = {shown(poles)}: give numbers, not a string")
    if poles is None:
        raise GtsctlTypeError("poles = None are not numbers (got NoneType)")
    try:
        arr = np.asarray(poles)
    except (TypeError, ValueError):
        raise GtsctlTypeError(f"poles = {shown(poles)} are not numbers") from None
    if arr.ndim > 1:
        raise GtsctlInputError(f"poles = {shown(poles)}: give 1 or 4 numbers as a flat sequence, "
                               f"not an array of shape {arr.shape}")
    items = list(poles) if isinstance(poles, (list, tuple)) else [poles]
    if arr.dtype == bool or any(isinstance(v, (bool, np.bool_)) for v in items):
        raise GtsctlTypeError(f"poles = {shown(poles)}: True/False are not poles (got bool)")
    if arr.dtype.kind not in "iufc":
        raise GtsctlTypeError(f"poles = {shown(poles)} are not numbers (got {type(poles).__name__})")
    return np.atleast_1d(arr.astype(complex)).ravel()


def normalize_poles(poles: complex | Iterable[complex]) -> np.ndarray:
    """Four closed-loop poles from one value (all four) or four values.

    Parameters
    ----------
    poles : complex or sequence of complex
        One pole (used four times) or four poles [1/s].  Complex poles must come in
        conjugate pairs with equal multiplicity.

    Returns
    -------
    ndarray of complex, shape (4,)
        The poles, with each complex pair made exactly conjugate.

    Raises
    ------
    GtsctlInputError
        Not numbers, a count other than 1 or 4, a non-finite value, or a complex pole
        without its conjugate.

    Warns
    -----
    UserWarning
        For a pole with Re >= 0 (the closed loop would not be asymptotically stable).

    See Also
    --------
    design_outer_loop : the design from these poles.
    format_pole : the text form used in messages.

    Examples
    --------
    >>> normalize_poles(-3).tolist()                        # one value: all four poles
    [(-3+0j), (-3+0j), (-3+0j), (-3+0j)]
    >>> normalize_poles([-2 + 1j, -2 - 1j, -5, -5])[:2].tolist()
    [(-2+1j), (-2-1j)]
    """
    arr = _as_pole_array(poles)
    if arr.size == 1:
        arr = np.repeat(arr, ORDER)
    if arr.size != ORDER:
        raise GtsctlInputError(
            f"poles = {_fmt_list(arr)}: give 1 value (all four poles) or 4 values, not {arr.size}")
    for p in arr:
        if not np.isfinite(p):
            raise GtsctlInputError(f"pole {format_pole(p)} is not finite")
    arr = arr.copy()
    # every complex pole needs its conjugate, with matching multiplicity; make pairs exact
    unmatched = [i for i in range(ORDER) if arr[i].imag != 0.0]
    while unmatched:
        i = unmatched.pop(0)
        p = arr[i]
        tol = _CONJ_RTOL * max(1.0, abs(p))
        partner = [j for j in unmatched if abs(arr[j] - np.conj(p)) <= tol]
        if not partner:
            raise GtsctlInputError(
                f"complex pole {format_pole(p)} has no conjugate {format_pole(np.conj(p))} among the poles "
                f"{_fmt_list(arr)}")
        unmatched.remove(partner[0])
        arr[partner[0]] = np.conj(p)
    unstable = [p for p in arr if p.real >= 0.0]
    if unstable:
        warnings.warn(f"pole{'s' if len(unstable) > 1 else ''} {', '.join(format_pole(p) for p in unstable)} "
                      f"with Re >= 0: the closed loop is not asymptotically stable", stacklevel=user_stacklevel())
    return arr


def format_pole(p: complex) -> str:
    """A pole as text: ``-3`` or ``-2+1j``.

    Parameters
    ----------
    p : complex
        A pole [1/s].

    Returns
    -------
    str

    See Also
    --------
    format_charpoly

    Examples
    --------
    >>> format_pole(-3), format_pole(-2 + 1j)
    ('-3', '-2+1j')
    """
    p = complex(p)
    if p.imag == 0.0:
        return f"{p.real:.10g}"
    return f"{p.real:.10g}{p.imag:+.10g}j"


def _fmt_list(arr) -> str:
    return "[" + ", ".join(format_pole(p) for p in arr) + "]"


def format_charpoly(coeffs, var: str = "s") -> str:
    """A monic polynomial, highest power first, as text: ``s^4 + 12 s^3 + ... + 81``.

    Parameters
    ----------
    coeffs : sequence of float
        Coefficients, highest power first (the first is 1).
    var : str
        Name of the variable.

    Returns
    -------
    str

    See Also
    --------
    format_pole, OuterLoopDesign

    Examples
    --------
    >>> format_charpoly([1, 12, 54, 108, 81])             # (s + 3)^4, eq. 31
    's^4 + 12 s^3 + 54 s^2 + 108 s + 81'
    """
    n = len(coeffs) - 1
    out = []
    for i, c in enumerate(coeffs):
        power = n - i
        mono = "" if power == 0 else (var if power == 1 else f"{var}^{power}")
        c = float(c)
        if i == 0:
            out.append(mono if c == 1.0 and mono else f"{c:.10g} {mono}".strip())
            continue
        if c == 0.0:
            continue
        sign = "-" if c < 0 else "+"
        mag = abs(c)
        term = mono if (mag == 1.0 and mono) else f"{mag:.10g} {mono}".strip()
        out.append(f"{sign} {term}")
    return " ".join(out)


@dataclasses.dataclass(frozen=True)
class OuterLoopDesign:
    """Result of :func:`design_outer_loop`.

    Attributes
    ----------
    poles : ndarray of complex, shape (4,)
        Closed-loop poles of the chain [1/s].
    k : ndarray, shape (4,)
        State-feedback gains of eq. 29, v = -k z + M r: [k1, k2, k3, k4] multiply
        [z1, z2, z3, z4] ([1/s^4], [1/s^3], [1/s^2], [1/s]).
    M : float
        Forward gain of eq. 30, unit dc gain r -> z1 [1/s^4].
    charpoly : ndarray, shape (5,)
        Desired monic polynomial prod(s - p_i), highest power first.
    check_residual : float
        max |det(sI - A + b k) - prod(s - p_i)| / |prod(s - p_i)| over the check points.

    See Also
    --------
    design_outer_loop : builds it.
    gtsctl.systems.closed_loop.outer_loop : the design as a ``control.ss`` block.

    Examples
    --------
    >>> d = design_outer_loop(-3)
    >>> d.k.tolist(), d.M                                 # eq. 31: (s + 3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81
    ([81.0, 108.0, 54.0, 12.0], 81.0)
    """

    poles: np.ndarray
    k: np.ndarray
    M: float
    charpoly: np.ndarray
    check_residual: float

    def closed_loop(self):
        """The closed linear chain (28)+(29) as a ``control.StateSpace`` from r to z1."""
        import control as ct

        A, b, c = chain_matrices()
        return ct.ss(A - b @ self.k[None, :], b * self.M, c, 0.0, inputs="r", outputs="z1",
                     states=[f"z{i + 1}" for i in range(ORDER)], name="outer_loop_chain")

    def plot(self, ax=None, t_final: float | None = None):
        """Unit-step response r -> z1 of the closed chain (python-control ``step_response``).

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw (a new figure if None).
        t_final : float, optional
            End time [s]; default 10 / min |Re p_i| (about 10 time constants of the slowest
            pole), or 10 s if a pole has Re >= 0.

        Returns
        -------
        matplotlib Axes
        """
        import control as ct
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        if t_final is None:
            slowest = float(np.min(-self.poles.real))
            t_final = 10.0 / slowest if slowest > 0.0 else 10.0
        resp = ct.step_response(self.closed_loop(), T=np.linspace(0.0, t_final, 500))
        ax.plot(resp.time, np.ravel(resp.outputs), label=f"z1 = theta_l, poles {_fmt_list(self.poles)}")
        ax.axhline(1.0, color="0.6", lw=0.8, ls="--")  # pragma: no mutate (styling: grey, thin)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("z1 / r [-]")
        ax.set_title(f"outer loop, poles {_fmt_list(self.poles)}")
        ax.legend(loc="lower right")  # pragma: no mutate (styling: where the legend sits)
        return ax

    def charpoly_text(self) -> str:
        """The characteristic polynomial as text, e.g. ``s^4 + 12 s^3 + 54 s^2 + 108 s + 81``."""
        return format_charpoly(self.charpoly)

    def to_dict(self) -> dict:
        """JSON-ready summary: poles as [re, im] pairs, k, M, charpoly and the check."""
        return {
            "poles": [[float(p.real), float(p.imag)] for p in self.poles],
            "k": [float(v) for v in self.k],
            "M": float(self.M),
            "charpoly": [float(v) for v in self.charpoly],
            "check_residual": float(self.check_residual),
            "check_tol": CHECK_TOL,
        }

    def _repr_html_(self) -> str:
        return html_summary("Outer-loop design (eqs. 29-31)", {
            "poles": _fmt_list(self.poles), "k": "[" + ", ".join(f"{v:.6g}" for v in self.k) + "]",
            "M": f"{self.M:.6g}", "characteristic polynomial": format_charpoly(self.charpoly),
            "check residual": f"{self.check_residual:.1e}"})

    def __repr__(self) -> str:
        k = ", ".join(f"{v:.6g}" for v in self.k)
        return (f"OuterLoopDesign(poles={_fmt_list(self.poles)}, k=[{k}], M={self.M:.6g}, "
                f"check_residual={self.check_residual:.1e})")


def design_outer_loop(poles: complex | Iterable[complex] = PAPER_POLES) -> OuterLoopDesign:
    """Gains k and M such that det(sI - A + b k) = prod(s - p_i) and r -> z1 has unit dc gain.

    k = [c0, c1, c2, c3] for prod(s - p_i) = s^4 + c3 s^3 + c2 s^2 + c1 s + c0, and M = c0
    (eqs. 29-31).  Works for real, complex-conjugate, repeated and clustered poles.

    Parameters
    ----------
    poles : complex or sequence of complex
        One pole (all four) or four poles [1/s]; default: eq. 31, all at -3.

    Returns
    -------
    OuterLoopDesign

    Raises
    ------
    GtsctlInputError
        Bad poles (see :func:`normalize_poles`), or a pole at s = 0 (no M gives unit dc
        gain, eq. 30).
    GtsctlNumericalError
        If the characteristic-polynomial check fails (residual > :data:`CHECK_TOL`).

    Warns
    -----
    UserWarning
        For a pole with Re >= 0.

    See Also
    --------
    normalize_poles : the pole argument's rules.
    gtsctl.systems.closed_loop.build_closed_loop : the loop closed with this design.

    Examples
    --------
    >>> d = design_outer_loop(-3)
    >>> d.k.tolist(), d.M
    ([81.0, 108.0, 54.0, 12.0], 81.0)
    >>> d.charpoly_text()
    's^4 + 12 s^3 + 54 s^2 + 108 s + 81'
    """
    p = normalize_poles(poles)
    coeffs = np.poly(p)  # product of (s - p_i); real for exact conjugate pairs
    coeffs = np.real_if_close(coeffs, tol=1)  # exact pairs -> numpy already returns real
    if np.iscomplexobj(coeffs):  # pragma: no cover - normalize_poles makes pairs exact
        raise GtsctlNumericalError(f"polynomial of poles {_fmt_list(p)} is not real: {coeffs.tolist()}")
    coeffs = np.asarray(coeffs, dtype=float)
    k = coeffs[1:][::-1].copy()  # [c0, c1, c2, c3]
    M = float(coeffs[-1])
    if M == 0.0 and np.any(p == 0.0):
        raise GtsctlInputError(f"poles {_fmt_list(p)} include s = 0: no forward gain M gives unit dc gain (eq. 30)")
    if not (M != 0.0 and np.all(np.isfinite(coeffs))):  # no pole is 0: the product under/overflowed
        raise GtsctlNumericalError(
            f"poles {_fmt_list(p)}: the coefficients of prod(s - p_i) {'underflow to 0' if M == 0.0 else 'overflow'} "
            f"in floating point (M = prod(-p_i) = {M:g}); choose poles with |p| roughly in [1e-70, 1e70]")
    residual = charpoly_residual(k, p)
    if not residual <= CHECK_TOL:
        raise GtsctlNumericalError(
            f"closed-loop characteristic polynomial check failed for poles {_fmt_list(p)}: "
            f"residual {residual:.2e} > {CHECK_TOL:.0e}")
    return OuterLoopDesign(poles=p, k=k, M=M, charpoly=coeffs, check_residual=residual)


def charpoly_residual(k, poles) -> float:
    """Relative mismatch of det(sI - A + b k) and prod(s - p_i) on circles around the poles.

    The check points lie on circles of radius 2|p_i| (each pole magnitude) and 1, 7 points
    each; points closer than a quarter radius to a pole are skipped.  Two monic quartics
    that agree at 4 distinct points are equal, so a small residual at these >= 7 points
    proves k places the poles, at every scale of pole magnitude.

    Parameters
    ----------
    k : array_like, shape (4,)
        Gains [k1, k2, k3, k4] of v = -k z.
    poles : array_like of complex, shape (4,)

    Returns
    -------
    float
        max |det - prod| / |prod| over the check points (NaN-safe: NaN -> inf).

    See Also
    --------
    design_outer_loop : stores it as ``check_residual``.

    Examples
    --------
    >>> charpoly_residual([81, 108, 54, 12], [-3, -3, -3, -3]) < 1e-12   # the gains of eq. 31 (hand)
    True
    >>> charpoly_residual([80, 108, 54, 12], [-3, -3, -3, -3]) > 1e-3    # one gain off
    True
    """
    A, b, _ = chain_matrices()
    k = np.asarray(k, dtype=float).reshape(1, ORDER)
    poles = np.asarray(poles, dtype=complex).ravel()
    Acl = A - b @ k
    mags = np.abs(poles)
    radii = np.array(sorted({float(r) for r in 2.0 * mags[mags > 0.0]} | {1.0}))
    angles = 0.3 + 2.0 * np.pi * np.arange(7) / 7
    s = (radii[:, None] * np.exp(1j * angles)[None, :]).ravel()  # radius by radius, as the points were visited
    s = s[np.min(np.abs(s[:, None] - poles[None, :]), axis=1) >= 0.25 * np.repeat(radii, angles.size)]
    if s.size == 0:
        return 0.0
    det = np.linalg.det(s[:, None, None] * np.eye(ORDER) - Acl)  # one batched LAPACK call, same factorization each
    ref = np.prod(s[:, None] - poles[None, :], axis=1)
    with np.errstate(all="ignore"):
        diff = det - ref  # |.| as hypot: what abs() of one complex gives (numpy's array abs may differ by an ulp)
        r = np.hypot(diff.real, diff.imag) / np.hypot(ref.real, ref.imag)
    return float(np.max(np.where(np.isfinite(r), r, math.inf)))

"""Outer loop of the FL design (eqs. 28-31): gains k and forward gain M for any four poles.

The linearized system (eq. 28) is the Brunovsky chain z' = A z + b v, y = z1, with
A the 4x4 shift matrix and b = e4.  With v = -k z + M r (eq. 29) the closed-loop matrix
A - b k is a companion matrix whose characteristic polynomial is

    s^4 + k4 s^3 + k3 s^2 + k2 s + k1,

so k is read off the desired polynomial prod(s - p_i) directly -- no ``place``/``acker``
(python-control's ``place`` rejects poles repeated more than rank(B) times and is
inaccurate for clustered ones).  Unit dc gain from r to y needs M = k1 (eq. 30).
The result is verified by evaluating det(sI - (A - b k)) at points on a circle around the
poles, not through eigenvalues (a 4-fold pole is ill-conditioned).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from .errors import GtsctlInputError, GtsctlNumericalError

__all__ = ["OuterLoopDesign", "design_outer_loop", "normalize_poles", "chain_matrices", "PAPER_POLES"]

PAPER_POLES = (-3.0, -3.0, -3.0, -3.0)
"""Eq. 31: all four closed-loop poles at -3."""

ORDER = 4


def chain_matrices() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, b, c) of the Brunovsky chain of eq. 28: 4x4 shift, b = e4, c = e1."""
    A = np.diag(np.ones(ORDER - 1), 1)
    b = np.zeros((ORDER, 1))
    b[-1, 0] = 1.0
    c = np.zeros((1, ORDER))
    c[0, 0] = 1.0
    return A, b, c


def normalize_poles(poles) -> np.ndarray:
    """Four closed-loop poles from one value (all four) or four values.

    Raises
    ------
    GtsctlInputError
        Wrong count, a non-finite value, or a complex pole without its conjugate.

    Warns
    -----
    UserWarning
        For a pole with Re >= 0 (the closed loop would not be asymptotically stable).
    """
    arr = np.atleast_1d(np.asarray(poles, dtype=complex)).ravel()
    if arr.size == 1:
        arr = np.repeat(arr, ORDER)
    if arr.size != ORDER:
        raise GtsctlInputError(f"poles = {list(np.atleast_1d(poles))!r}: give 1 value (all four poles) or 4 values, not {arr.size}")
    bad = [p for p in arr if not np.isfinite(p)]
    if bad:
        raise GtsctlInputError(f"pole {bad[0]!r} is not finite")
    # every complex pole needs its conjugate, with matching multiplicity
    unmatched = list(arr[np.abs(arr.imag) > 0])
    while unmatched:
        p = unmatched.pop(0)
        idx = [i for i, c in enumerate(unmatched) if abs(c - np.conj(p)) <= 1e-12 * max(1.0, abs(p))]
        if not idx:
            raise GtsctlInputError(f"complex pole {p!r} has no conjugate {np.conj(p)!r} among the poles")
        unmatched.pop(idx[0])
    for p in arr:
        if p.real >= 0.0:
            warnings.warn(f"pole {p!r} has Re >= 0: the closed loop is not asymptotically stable", stacklevel=2)
    return arr


@dataclasses.dataclass(frozen=True)
class OuterLoopDesign:
    """Result of :func:`design_outer_loop`.

    Attributes
    ----------
    poles : ndarray of complex, shape (4,)
    k : ndarray, shape (4,)
        State-feedback gains of eq. 29, v = -k z + M r.
    M : float
        Forward gain of eq. 30 (unit dc gain r -> z1).
    charpoly : ndarray, shape (5,)
        Desired monic polynomial prod(s - p_i), highest power first.
    check_residual : float
        max |det(sI - A + b k) - charpoly(s)| / |charpoly(s)| over the check points.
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

    def to_dict(self) -> dict:
        """JSON-ready summary: poles as [re, im] pairs, k, M, charpoly and the check."""
        return {
            "poles": [[float(p.real), float(p.imag)] for p in self.poles],
            "k": [float(v) for v in self.k],
            "M": float(self.M),
            "charpoly": [float(v) for v in self.charpoly],
            "check_residual": float(self.check_residual),
        }

    def __repr__(self) -> str:
        k = ", ".join(f"{v:.6g}" for v in self.k)
        return f"OuterLoopDesign(k=[{k}], M={self.M:.6g}, check_residual={self.check_residual:.1e})"


CHECK_TOL = 1e-9


def design_outer_loop(poles=PAPER_POLES) -> OuterLoopDesign:
    """Gains k and M that put the closed-loop chain's poles at ``poles`` (eqs. 29-31).

    k = [c0, c1, c2, c3] for prod(s - p_i) = s^4 + c3 s^3 + c2 s^2 + c1 s + c0, and M = c0.

    Raises
    ------
    GtsctlInputError
        Bad poles (see :func:`normalize_poles`).
    GtsctlNumericalError
        If the verification of the characteristic polynomial fails.

    Examples
    --------
    >>> d = design_outer_loop(-3)
    >>> d.k.tolist(), d.M
    ([81.0, 108.0, 54.0, 12.0], 81.0)
    """
    p = normalize_poles(poles)
    coeffs = np.poly(p)  # product of (s - p_i), exact up to rounding for any multiplicity
    if np.max(np.abs(coeffs.imag)) > 1e-9 * np.max(np.abs(coeffs)):
        raise GtsctlNumericalError(f"polynomial of poles {p.tolist()} is not real: {coeffs.tolist()}")
    coeffs = coeffs.real
    k = coeffs[1:][::-1].copy()  # [c0, c1, c2, c3]
    M = float(coeffs[-1])
    if M == 0.0:
        raise GtsctlInputError(f"poles {p.tolist()} include s = 0: no forward gain M gives unit dc gain (eq. 30)")
    residual = _charpoly_residual(k, coeffs, p)
    if not residual <= CHECK_TOL:
        raise GtsctlNumericalError(f"closed-loop characteristic polynomial check failed: residual {residual:.2e}")
    return OuterLoopDesign(poles=p, k=k, M=M, charpoly=coeffs, check_residual=residual)


def _charpoly_residual(k: np.ndarray, coeffs: np.ndarray, poles: np.ndarray) -> float:
    """Relative mismatch of det(sI - (A - b k)) and the desired polynomial on a circle."""
    A, b, _ = chain_matrices()
    Acl = A - b @ k[None, :]
    radius = 2.0 * max(1.0, float(np.max(np.abs(poles))))
    s_points = radius * np.exp(1j * (0.3 + 2.0 * np.pi * np.arange(7) / 7))
    res = 0.0
    for s in s_points:
        det = np.linalg.det(s * np.eye(ORDER) - Acl)
        ref = np.polyval(coeffs, s)
        res = max(res, abs(det - ref) / abs(ref))
    return float(res)

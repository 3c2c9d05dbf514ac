"""The tau -> theta_l transfer function of a linear model: minimal realization, poles, zeros."""

from __future__ import annotations

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np


__all__ = ['TauToThetaL', 'tau_to_theta_l']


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

    See Also
    --------
    tau_to_theta_l : builds it.

    Examples
    --------
    >>> from gtsctl.linearization.linearize import linearize_trim
    >>> from gtsctl.linearization.operating_points import find_trim
    >>> h = tau_to_theta_l(linearize_trim(find_trim("physical", omega_m=1.0)).model.sys)
    >>> h.order, round(h.gain, 6)              # in contact: k_g k_r / (J_m J_l) = 5 * 0.3 / 0.005
    (4, 300.0)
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
        return (f"TauToThetaL(order={self.order}, poles={format_complex(self.poles)}, "
                f"zeros={format_complex(self.zeros)}, gain={self.gain:.6g})")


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


def format_complex(z: np.ndarray) -> str:
    return "[" + ", ".join(f"{v.real:.6g}" + (f"{v.imag:+.6g}j" if v.imag else "") for v in np.asarray(z)) + "]"


def snap_to_zero(values, atol: float) -> np.ndarray:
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

    Parameters
    ----------
    sys : control.StateSpace
        A linearization with input ``tau`` and ``theta_l`` as its first output.
    tol : float
        Rank tolerance of the Krylov bases, relative to ||A||_2.

    Returns
    -------
    TauToThetaL

    See Also
    --------
    gtsctl.linearization.linearize.linearize

    Examples
    --------
    >>> import control as ct
    >>> h = tau_to_theta_l(ct.ss([[0, 1], [0, -1]], [[0], [1]], [[1, 0]], 0))   # 1/(s (s + 1))
    >>> h.order, sorted(float(p.real) for p in h.poles)
    (2, [-1.0, 0.0])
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
    poles = snap_to_zero(np.linalg.eigvals(A2), 1e-12 * scale)
    minimal = ct.ss(A2, b2.reshape(n, 1), c2.reshape(1, n), [[d]])
    zeros = snap_to_zero([z for z in minimal.zeros() if np.isfinite(z) and abs(z) < 1e8 * scale], 1e-12 * scale)
    r = n - len(zeros)
    gain = d if r == 0 else float(c2 @ np.linalg.matrix_power(A2, r - 1) @ b2)
    tf = ct.zpk(zeros, poles, gain) if gain != 0.0 else ct.tf([0.0], [1.0])
    return TauToThetaL(tf, poles, zeros, gain, n)

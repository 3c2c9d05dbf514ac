"""Harmonic balance: predicted limit cycles of a linear loop closed by one nonlinearity.

The loop is ``x = -G(s) u``, ``u = F(x)``.  With ``x = B + A sin(omega t)`` and the
(dual-input) describing function ``N_A(A, B)`` and mean output ``M_0(A, B)`` of ``F``,
a limit cycle satisfies

* first harmonic:  ``1 + G(j omega) N_A(A, B) = 0``        (two real equations);
* dc balance:      ``M_0(A, B) = m*`` if G has a pole at s = 0 (an integrator forces
  the mean output to balance the steady load ``m*``), else ``B + G(0) M_0(A, B) = 0``.

The dc equation gives ``B(A)``; the first harmonic is then solved for ``(A, omega)``
with a Newton-type root finder in ``(ln A, ln omega)`` (so A > 0 and omega > 0 by
construction), started from every crossing of the Nyquist curve ``G(j omega)`` with
the locus ``-1/N_A(A, B(A))``.  A root is reported only if the solver converged, the
residual ``|1 + G N_A|`` is below ``tol`` and ``A`` lies inside the amplitude range
scanned; the residuals are part of the result.  This avoids what
:func:`control.describing_function_response` does: it reports the minimum of
``|1 + G N|^2`` found by ``scipy.optimize.minimize`` even where that minimum is not a
root, or lies at a negative amplitude (see ``tests/test_harmonic_balance.py``).

Stability (Loeb criterion): write ``1 + G(j omega) N(A) = X(A, omega) + j Y(A, omega)``.
A perturbation ``dA`` of a cycle gives the growth rate ``sigma = Im(P_A / P_omega) dA``,
so the cycle is stable iff

    dX/dA dY/domega - dX/domega dY/dA > 0,

evaluated along the dc balance ``B = B(A)`` (the slow dynamics of the bias are not
examined).

:func:`predict_pid_loop` applies this to :class:`gtsctl.limit_cycles.pid_loop.PIDLoop`.  With a
nonlinear motor friction (Stribeck, two-line) the loop has a second nonlinearity,
on the motor speed; its (real) describing function ``N_f(A_w)`` acts as an equivalent
viscous damping ``c_eq``, and the unknowns become ``(A, omega, c_eq)`` with the third
equation ``c_eq = N_f(|T_w(j omega)| N_A A)`` (``T_w``: mesh torque -> motor speed).

Longer than 500 lines: the solver and its two result types (with their plot and Jupyter
views) are one contract, and the notes above state its mathematics.

References
----------
.. [1] A. Gelb and W. E. Vander Velde, *Multiple-Input Describing Functions and
   Nonlinear System Design*, McGraw-Hill, 1968, ch. 2 and 6 (harmonic balance, the
   limit-cycle stability criterion, dual-input describing functions).
.. [2] J. M. Loeb, "Advances in nonlinear servo theory", in *Frequency Response*,
   R. Oldenburger (ed.), Macmillan, 1956.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Sequence

import numpy as np
import scipy.optimize

from gtsctl.reprs import html_summary
from gtsctl.errors import GtsctlInputError, GtsctlTypeError, GtsctlNumericalError
from gtsctl.validation import real_scalar, shown

__all__ = [
    "PredictedCycle",
    "HarmonicBalanceResult",
    "harmonic_balance",
    "loeb_determinant",
]


@dataclasses.dataclass(frozen=True)
class PredictedCycle:
    """One predicted limit cycle ``x = B + A sin(omega t)``.

    Attributes
    ----------
    amplitude : float
        A [input unit of the nonlinearity, rad for the mesh angle q].
    omega : float
        Angular frequency [rad/s].
    bias : float
        B, the mean of x [same unit as A].
    stable : bool
        Loeb criterion (:func:`loeb_determinant` > 0).
    residual : float
        ``|1 + G(j omega) N_A(A, B)|`` at the solution [-].
    dc_residual : float
        Residual of the dc balance [output unit of the nonlinearity, N m for the mesh].
    loeb : float
        The Loeb determinant ``X_A Y_omega - X_omega Y_A`` [s/(rad unit)].
    N : complex
        ``N_A(A, B)`` at the solution.
    extra : dict
        Model-specific values (e.g. the equivalent friction ``c_eq``, motor-speed amplitude).

    See Also
    --------
    harmonic_balance : finds them.

    Examples
    --------
    >>> import control as ct
    >>> import numpy as np
    >>> G = ct.tf([8], [1, 2, 2, 1])                       # python-control's describing-function example
    >>> result = harmonic_balance(G, ct.saturation_nonlinearity(1), np.linspace(1.01, 10, 500))
    >>> cycle = result.cycles[0]
    >>> round(cycle.omega ** 2, 9), cycle.stable             # omega = sqrt 2: phase crossover of G (hand)
    (2.0, True)
    """

    amplitude: float
    omega: float
    bias: float
    stable: bool
    residual: float
    dc_residual: float
    loeb: float
    N: complex
    extra: dict = dataclasses.field(default_factory=dict)

    @property
    def period(self) -> float:
        """2 pi / omega [s]."""
        return 2.0 * math.pi / self.omega

    def to_dict(self) -> dict:
        """The JSON form used by ``gtsctl limit-cycle``."""
        d = {"omega": self.omega, "amplitude": self.amplitude, "bias": self.bias, "stable": bool(self.stable),
             "residual": self.residual, "dc_residual": self.dc_residual}
        d.update({k: float(v) for k, v in self.extra.items()})
        return d

    def __repr__(self) -> str:
        return (f"PredictedCycle(A={self.amplitude:.6g}, omega={self.omega:.6g} rad/s, B={self.bias:.4g}, "
                f"{'stable' if self.stable else 'unstable'}, |1+GN|={self.residual:.1e})")

    def _repr_html_(self) -> str:
        return html_summary("Predicted limit cycle", {
            "amplitude A": f"{self.amplitude:.6g}", "omega [rad/s]": f"{self.omega:.6g}",
            "period [s]": f"{self.period:.6g}", "bias B": f"{self.bias:.4g}",
            "Loeb": "stable" if self.stable else "unstable", "|1 + G N|": f"{self.residual:.1e}"})


@dataclasses.dataclass
class HarmonicBalanceResult:
    """Result of :func:`harmonic_balance`: the predicted cycles and what is needed to plot them.

    Attributes
    ----------
    cycles : list of PredictedCycle
        Accepted solutions, by increasing amplitude.
    rejected : list of tuple
        ``(A, omega, residual, reason)`` of candidate crossings the solver did not
        confirm (kept for diagnosis).
    G : callable
        ``s -> G(s)``.
    N : callable
        ``A -> N_A(A, B(A))`` along the dc balance.
    amplitudes, omegas : ndarray
        The scan grids.

    See Also
    --------
    harmonic_balance : builds it.
    gtsctl.limit_cycles.pid_prediction.predict_pid_loop : the same for the GTS PID loop.

    Examples
    --------
    >>> import control as ct
    >>> import numpy as np
    >>> G = ct.tf([8], [1, 2, 2, 1])                       # python-control's describing-function example
    >>> result = harmonic_balance(G, ct.saturation_nonlinearity(1), np.linspace(1.01, 10, 500))
    >>> len(result.cycles), round(result.cycles[0].amplitude, 4)   # N(A) = 3/8 = 1/|G(j sqrt 2)| gives A = 3.3440
    (1, 3.344)
    """

    cycles: list
    rejected: list
    G: Callable
    N: Callable
    amplitudes: np.ndarray
    omegas: np.ndarray

    def __len__(self) -> int:
        return len(self.cycles)

    def __iter__(self):
        return iter(self.cycles)

    def __repr__(self) -> str:
        if not self.cycles:
            return f"HarmonicBalanceResult(no limit cycle; {len(self.rejected)} candidate(s) rejected)"
        rows = [f"  A={c.amplitude:.6g} omega={c.omega:.6g} B={c.bias:.4g} "
                f"{'stable' if c.stable else 'unstable'} |1+GN|={c.residual:.1e}" for c in self.cycles]
        return "HarmonicBalanceResult(\n" + "\n".join(rows) + f"\n  {len(self.rejected)} candidate(s) rejected)"

    def _repr_html_(self) -> str:
        rows = {f"cycle {i + 1}": repr(c)[len("PredictedCycle("):-1] for i, c in enumerate(self.cycles)}
        return html_summary("Harmonic balance", rows or {"result": "no limit cycle"}
                            | {"rejected candidates": len(self.rejected)})

    def plot(self, ax=None, simulated: tuple[float, float] | None = None, omega_range=None):
        """Nyquist curve of G with the ``-1/N(A)`` locus and the cycles.

        Parameters
        ----------
        ax : matplotlib Axes, optional
        simulated : (amplitude, omega), optional
            A simulated cycle: marks ``G(j omega_sim)`` and ``-1/N(A_sim)``.
        omega_range : (float, float), optional
            Frequencies of the Nyquist curve [rad/s] (default: around the cycles).
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(6, 5))
        ref = [c.omega for c in self.cycles] + ([simulated[1]] if simulated else [])
        if omega_range is None:
            omega_range = (min(ref) / 5, max(ref) * 5) if ref else (self.omegas[0], self.omegas[-1])
        w = np.geomspace(*omega_range, 800)
        g = np.array([self.G(1j * wi) for wi in w])
        ax.plot(g.real, g.imag, label="G(jω)")
        locus = []
        for a in self.amplitudes:
            n = self.N(a)
            if n != 0 and np.isfinite(n):
                locus.append(-1.0 / n)
        locus = np.array(locus)
        ax.plot(locus.real, locus.imag, "--", label="−1/N(A)")
        for c in self.cycles:
            p = self.G(1j * c.omega)
            ax.plot(p.real, p.imag, "o" if c.stable else "s", mfc="none" if not c.stable else None,
                    label=f"HB: A={c.amplitude:.3g}, ω={c.omega:.3g} ({'stable' if c.stable else 'unstable'})")
        if simulated is not None:
            a_s, w_s = simulated
            p = self.G(1j * w_s)
            n = self.N(a_s)
            ax.plot(p.real, p.imag, "x", ms=9, label=f"sim: G(jω), ω={w_s:.3g}")
            if n != 0:
                ax.plot((-1 / n).real, (-1 / n).imag, "+", ms=11, label=f"sim: −1/N(A), A={a_s:.3g}")
        if ref:
            centre = [self.G(1j * r) for r in ref]
            scale = 4 * max(abs(c) for c in centre)
            ax.set_xlim(-scale, scale * 0.5)
            ax.set_ylim(-scale, scale)
        ax.axhline(0, color="0.7", lw=0.5)
        ax.axvline(0, color="0.7", lw=0.5)
        ax.set_xlabel("Re")
        ax.set_ylabel("Im")
        ax.legend(fontsize=7)
        ax.set_title("Nyquist of G and −1/N(A)")
        return ax


# --------------------------------------------------------------------------------------
# generic solver
# --------------------------------------------------------------------------------------
def _as_callable(G) -> Callable[[complex], complex]:
    if callable(G):
        return lambda s: complex(np.squeeze(G(s)))
    raise GtsctlInputError(f"G = {G!r} must be an LTI system or a callable s -> G(s)")


def _on_grid(G, Gf: Callable[[complex], complex], s: np.ndarray) -> np.ndarray:
    """``G`` at every point of ``s``: in one call when G takes arrays, else point by point.

    python-control's LTI systems take an array of ``s`` (``G(s)``, squeezed to ``s.shape`` for a
    SISO system), and so does an object that says so with ``takes_arrays = True``
    (:class:`gtsctl.limit_cycles.pid_loop.LinearPart`); any other callable is called per point.
    """
    if getattr(G, "takes_arrays", False) or (hasattr(G, "poles") and hasattr(G, "frequency_response")):
        values = np.asarray(G(s), dtype=complex)
        if values.shape == s.shape:
            return values
    return np.array([Gf(si) for si in s])


def _has_integrator(G) -> bool:
    poles = getattr(G, "poles", None)
    if poles is None:
        return False
    p = np.asarray(poles())
    scale = max(1.0, float(np.max(np.abs(p)))) if p.size else 1.0
    return bool(np.any(np.abs(p) <= 1e-9 * scale))


def _segment_crossings(a: np.ndarray, b: np.ndarray, block: int = 32):
    """(i, s, j, t), by i then j, for each crossing ``a[i] + s (a[i+1] - a[i]) = b[j] + t (b[j+1] - b[j])``.

    s, t in [0, 1]; finite, non-parallel segments only.  A crossing at a vertex is reported once, by the
    segment starting there (s or t = 0), or by the one ending there (= 1) if no finite one follows.
    """
    p, r, q, u = a[:-1], np.diff(a), b[:-1], np.diff(b)
    live_a, live_b = np.isfinite(p) & np.isfinite(r), np.isfinite(q) & np.isfinite(u)
    idx = np.arange(-(-len(q) // block))[:, None] * block + np.arange(block + 1)
    ends = np.where(idx < len(b), b[np.minimum(idx, len(b) - 1)], np.nan)   # the points of each block of b
    # boxes of a's segments against those of blocks of b, padded by 1e-9 of the coordinates so that
    # rounding loses no pair the exact test accepts (at angles above ~1e-6 rad); then that test
    with np.errstate(invalid="ignore"):
        pad_a = 1e-9 * np.maximum(np.abs(p), np.abs(a[1:]))[:, None]
        pad_b = 1e-9 * np.fmax.reduce(np.abs(ends), axis=1)
        near = live_a[:, None]
        for part in (np.real, np.imag):
            lo, hi = np.minimum(part(p), part(a[1:]))[:, None], np.maximum(part(p), part(a[1:]))[:, None]
            near = near & (lo - pad_a <= np.fmax.reduce(part(ends), axis=1) + pad_b) \
                & (hi + pad_a >= np.fmin.reduce(part(ends), axis=1) - pad_b)
    i, m = np.nonzero(near)
    i, j = np.repeat(i, block), (m[:, None] * block + np.arange(block)).ravel()
    i, j = i[j < len(q)], j[j < len(q)]
    d, ri, uj = q[j] - p[i], r[i], u[j]
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = ri.real * uj.imag - ri.imag * uj.real
        s = (d.real * uj.imag - d.imag * uj.real) / cross
        t = (d.real * ri.imag - d.imag * ri.real) / cross
    last_a, last_b = np.append(~live_a[1:], True)[i], np.append(~live_b[1:], True)[j]
    ok = (np.isfinite(s) & np.isfinite(t) & (np.abs(cross) > 0) & (s >= 0) & (s <= 1) & (t >= 0) & (t <= 1)
          & ((s < 1) | last_a) & ((t < 1) | last_b))
    return [(int(ii), float(ss), int(jj), float(tt)) for ii, ss, jj, tt in zip(i[ok], s[ok], j[ok], t[ok])]


def loeb_determinant(P: Callable[[float, float], complex], A: float, omega: float, rel_step: float = 1e-6) -> float:
    """``X_A Y_omega - X_omega Y_A`` of ``P(A, omega) = X + jY`` by central differences.

    Positive: the cycle is stable (Loeb criterion).  The sign is the same in any
    increasing reparametrization of A and omega (e.g. logarithms).

    Parameters
    ----------
    P : callable
        ``P(A, omega) -> complex``, the harmonic-balance residual, e.g. 1 + G(j omega) N(A).
    A : float
        Amplitude of the cycle [input unit].
    omega : float
        Its frequency [rad/s].
    rel_step : float
        Relative central-difference step.

    Returns
    -------
    float

    See Also
    --------
    harmonic_balance

    Examples
    --------
    >>> import control as ct
    >>> G, F = ct.tf([8], [1, 2, 2, 1]), ct.saturation_nonlinearity(1)
    >>> P = lambda A, w: 1 + complex(G(1j * w)) * F.describing_function(A)
    >>> loeb_determinant(P, 3.344, 2 ** 0.5) > 0                    # the saturation cycle is stable
    True
    """
    hA, hw = rel_step * A, rel_step * omega
    PA = (P(A + hA, omega) - P(A - hA, omega)) / (2 * hA)
    Pw = (P(A, omega + hw) - P(A, omega - hw)) / (2 * hw)
    return float(PA.real * Pw.imag - Pw.real * PA.imag)


def _grid(name: str, values) -> np.ndarray:
    """``values`` as a float array, or a GtsctlTypeError naming ``name`` (strings, None, objects)."""
    if isinstance(values, (str, bytes)) or values is None:
        raise GtsctlTypeError(f"{name} = {shown(values)} must be a grid of numbers (got {type(values).__name__})")
    arr = np.asarray(values)
    if arr.dtype.kind not in "iuf":
        raise GtsctlTypeError(f"{name} must be a grid of real numbers (got dtype {arr.dtype})")
    return arr.astype(float)


def harmonic_balance(
    G,
    F,
    amplitudes: Sequence[float],
    omegas: Sequence[float] | None = None,
    mean_target: float = 0.0,
    integrator: bool | None = None,
    tol: float = 1e-8,
) -> HarmonicBalanceResult:
    """Limit cycles of ``x = -G(s) F(x)`` by harmonic balance (see the module notes).

    Parameters
    ----------
    G : LTI system or callable
        Linear part; called as ``G(s)`` for complex ``s``.  The Nyquist scan calls it once
        with the whole array ``1j * omegas`` when G takes arrays (python-control LTI systems,
        :class:`~gtsctl.limit_cycles.pid_loop.LinearPart`), else once per frequency.
    F : DescribingFunctionNonlinearity
        The nonlinearity.  If it has ``dual_input(A, B) -> (N_A, M_0)`` and
        ``bias_for_mean(A, target)`` (e.g. :class:`gtsctl.limit_cycles.describing.AsymmetricDeadZoneDF`)
        the bias is solved from the dc balance; otherwise ``B = 0`` and
        ``F.describing_function(A)`` is used (a centred, odd nonlinearity).
    amplitudes : sequence of float
        Amplitude grid to scan (> 0, increasing); a root outside its range is rejected.
    omegas : sequence of float, optional
        Frequency grid of the Nyquist scan [rad/s] (default ``logspace(-3, 3, 2000)``).
    mean_target : float
        Mean output required by the dc balance when G has an integrator (the steady load).
    integrator : bool, optional
        Whether G has a pole at s = 0 (default: detected from ``G.poles()``).
    tol : float
        Largest accepted ``|1 + G(j omega) N_A|``.

    Returns
    -------
    HarmonicBalanceResult

    See Also
    --------
    loeb_determinant : the stability test.
    control.describing_function_response : python-control's intersection search.

    Examples
    --------
    >>> import control as ct
    >>> import numpy as np
    >>> G = ct.tf([8], [1, 2, 2, 1])                       # python-control's describing-function example
    >>> result = harmonic_balance(G, ct.saturation_nonlinearity(1), np.linspace(1.01, 10, 500))
    >>> c = result.cycles[0]
    >>> round(c.amplitude, 4), round(c.omega, 5), c.residual < 1e-8     # closing note, issue 5: A 3.3440, w = sqrt 2
    (3.344, 1.41421, True)
    """
    if not callable(G):
        raise GtsctlTypeError(f"G = {G!r:.60} must be an LTI system or a callable G(s) (got {type(G).__name__})")
    if not hasattr(F, "describing_function"):
        raise GtsctlTypeError(f"F = {F!r:.60} must be a describing-function nonlinearity (got {type(F).__name__})")
    amps = _grid("amplitudes", amplitudes)
    mean_target = real_scalar("mean_target", mean_target)
    if integrator is not None and not isinstance(integrator, (bool, np.bool_)):
        raise GtsctlTypeError(f"integrator = {integrator!r} must be True, False or None (got {type(integrator).__name__})")
    tol = real_scalar("tol", tol, positive=True)
    if amps.ndim != 1 or amps.size < 2 or not np.all(np.isfinite(amps)) or np.any(amps <= 0) or np.any(np.diff(amps) <= 0):
        raise GtsctlInputError("amplitudes must be an increasing grid of at least 2 finite values > 0")
    gap = getattr(F, "min_active_amplitude", 0.0)
    if amps[-1] <= gap:
        raise GtsctlInputError(
            f"every amplitude (largest {amps[-1]:.6g}) lies inside the gap of {F!r}: N(A) = 0 for "
            f"A <= {gap:.6g}; scan amplitudes above {gap:.6g}")
    w = np.geomspace(1e-3, 1e3, 2000) if omegas is None else _grid("omegas", omegas)
    if w.ndim != 1 or w.size < 2 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise GtsctlInputError("omegas must be a grid of at least 2 finite frequencies > 0 [rad/s]")
    Gf = _as_callable(G)
    if integrator is None:
        integrator = _has_integrator(G)
    dual = hasattr(F, "dual_input") and hasattr(F, "bias_for_mean")
    g0 = None if integrator else Gf(0.0).real

    def bias(A: float) -> float:
        if not dual:
            return 0.0
        if integrator:
            return F.bias_for_mean(A, mean_target)
        # B + G(0) M_0(A, B) = 0
        h = lambda B: B + g0 * F.mean_output(A, B)  # noqa: E731
        span = 10.0 * (A + 1.0)
        return float(scipy.optimize.brentq(h, -span, span, xtol=1e-14))

    def dc_residual(A: float, B: float) -> float:
        if not dual:
            return 0.0
        if integrator:
            return abs(F.mean_output(A, B) - mean_target)
        return abs(B + g0 * F.mean_output(A, B))

    def N(A: float) -> complex:
        if dual:
            return complex(F.dual_input(A, bias(A))[0])
        return complex(np.squeeze(F.describing_function(A)))

    def P(A: float, omega: float) -> complex:
        return 1.0 + Gf(1j * omega) * N(A)

    # coarse crossings of the Nyquist curve with -1/N
    Nv = np.array([N(a) for a in amps])
    with np.errstate(divide="ignore", invalid="ignore"):
        locus = np.where((Nv != 0) & np.isfinite(Nv), -1.0 / Nv, np.nan + 0j)
    nyq = _on_grid(G, Gf, 1j * w)
    seeds = []
    for i, s, j, t in _segment_crossings(locus, nyq):
        seeds.append((amps[i] + s * (amps[i + 1] - amps[i]), w[j] + t * (w[j + 1] - w[j])))

    def eqs(y):
        A, om = math.exp(y[0]), math.exp(y[1])
        v = P(A, om)
        return [v.real, v.imag]

    cycles, rejected = [], []
    for a0, w0 in seeds:
        try:
            sol = scipy.optimize.root(eqs, [math.log(a0), math.log(w0)], method="hybr", options={"xtol": 1e-13})
            A, om = math.exp(sol.x[0]), math.exp(sol.x[1])
            res = abs(P(A, om))
        except (ValueError, OverflowError, GtsctlNumericalError) as exc:
            rejected.append((a0, w0, math.nan, f"solver error: {exc}"))
            continue
        if not (sol.success and res <= tol):
            rejected.append((A, om, res, "no root (solver did not converge or residual above tol)"))
            continue
        if not (amps[0] <= A <= amps[-1]):
            rejected.append((A, om, res, "amplitude outside the scanned range"))
            continue
        if any(abs(A - c.amplitude) <= 1e-6 * A and abs(om - c.omega) <= 1e-6 * om for c in cycles):
            continue
        B = bias(A)
        det = loeb_determinant(P, A, om)
        cycles.append(PredictedCycle(amplitude=A, omega=om, bias=B, stable=det > 0, residual=res,
                                     dc_residual=dc_residual(A, B), loeb=det, N=N(A)))
    cycles.sort(key=lambda c: c.amplitude)
    return HarmonicBalanceResult(cycles=cycles, rejected=rejected, G=Gf, N=N, amplitudes=amps, omegas=w)


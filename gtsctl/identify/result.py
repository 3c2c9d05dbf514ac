"""What a fit returns: :class:`FitResult` (table, correlations, identifiability, plot, TOML).

The uncertainty is the usual one of nonlinear least squares at the optimum: covariance
s^2 (J^T J)^-1 with J the Jacobian of the weighted residuals in the physical parameters and
s^2 the weighted residual variance (RSS / (N - p)); 95 % intervals estimate +- t_{0.975, N-p}
standard error.  Identifiability is read from the same Jacobian, scaled by the estimates
(relative sensitivities): its singular values say how many combinations the record fixes,
the correlations which parameters it fixes only together, and the fitted trajectory why a
parameter is not seen (the left flank never reached, the motor never stuck, ...).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from gtsctl.models.dynamics import MODE_STUCK
from gtsctl.params import FIELDS, GearboxParams

__all__ = ["FitResult", "identifiability_notes", "combination_notes", "CORRELATION_LIMIT", "RELATIVE_SE_LIMIT", "SINGULAR_LIMIT"]

CORRELATION_LIMIT = 0.95
"""|correlation| above which two parameters are reported as determined only in combination."""
RELATIVE_SE_LIMIT = 0.25
"""Standard error / |estimate| above which a parameter is reported as not determined by the record."""
SINGULAR_LIMIT = 1.0
"""A singular value of the scaled Jacobian below it: changing that combination of the parameters by 100 %
moves the residual by less than one noise standard deviation (not determined)."""


@dataclasses.dataclass(frozen=True, repr=False)
class FitResult:
    """A fitted gearbox: estimates, uncertainty, identifiability, data and fit.

    Attributes
    ----------
    params : GearboxParams
        The fitted parameters (the fixed ones as given).
    free : tuple of str
        The fitted parameter names.
    estimate, stderr, ci_low, ci_high : ndarray, shape (p,)
        Estimate, standard error and 95 % interval per free parameter (the parameter's unit).
    corr : ndarray, shape (p, p)
        Correlation matrix of the estimates.
    rms : dict of str -> float
        Residual RMS per measured signal [rad, rad/s].
    singular_values : ndarray, shape (p,)
        Of the Jacobian scaled by the estimates and the residual standard deviation: the
        sensitivity of the record to a relative change of each combination (largest first).
    notes : tuple of str
        Identifiability, said plainly (empty: every parameter determined).
    t : ndarray
        The record's times [s].
    measured, fitted : dict of str -> ndarray
        The measured signals and the fitted model's, on ``t``.
    plant, friction : str
    dof : int
        Residuals minus free parameters.
    evaluations : tuple (int, int)
        (batches, simulations) the fit ran.
    starts : int
        Number of starts.

    See Also
    --------
    gtsctl.identify.fit.fit_record : makes it.

    Examples
    --------
    The gap of a synthetic rig (Table 1, 16-bit encoders), the rest fixed.  A 0.5 s chirp
    hardly loads the left flank, and the result says so:

    >>> from gtsctl.identify import excitation, fit_record, synthesize
    >>> rec = synthesize(*excitation("chirp", t_final=0.5), rng=np.random.default_rng(0))
    >>> res = fit_record(rec, free=("alpha_r", "alpha_l"))
    >>> sorted(res.to_dict()["parameters"]), [n.split(":")[0] for n in res.notes]
    (['alpha_l', 'alpha_r'], ['alpha_l'])
    >>> print(res.to_toml().splitlines()[0])
    # gtsctl fit: physical plant, stribeck friction; free: alpha_r, alpha_l
    """

    params: GearboxParams
    free: tuple
    estimate: np.ndarray
    stderr: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    corr: np.ndarray
    rms: dict
    singular_values: np.ndarray
    notes: tuple
    t: np.ndarray
    measured: dict
    fitted: dict
    plant: str
    friction: str
    dof: int
    evaluations: tuple = (0, 0)
    starts: int = 1

    def table(self) -> str:
        """The estimates as a text table: estimate, standard error, 95 % interval per parameter."""
        lines = [f"{'parameter':<10} {'estimate':>12} {'std error':>11} {'95 % interval':>27}"]
        for i, name in enumerate(self.free):
            lines.append(f"{name:<10} {self.estimate[i]:>12.5g} {self.stderr[i]:>11.3g} "
                         f"[{self.ci_low[i]:>11.5g}, {self.ci_high[i]:>11.5g}]")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-ready: each free parameter's estimate, standard error and 95 % interval, the residual RMS,
        the correlation matrix, the singular values and the identifiability notes."""
        return {"plant": self.plant, "friction": self.friction,
                "parameters": {name: {"estimate": float(self.estimate[i]), "stderr": float(self.stderr[i]),
                                      "ci95": [float(self.ci_low[i]), float(self.ci_high[i])]}
                               for i, name in enumerate(self.free)},
                "rms": {k: float(v) for k, v in self.rms.items()},
                "correlation": [[round(float(v), 6) for v in row] for row in self.corr],
                "singular_values": [float(v) for v in self.singular_values],
                "identifiability": list(self.notes), "dof": int(self.dof),
                "simulations": int(self.evaluations[1]), "starts": int(self.starts)}

    def to_toml(self) -> str:
        """Every parameter as TOML, what ``gtsctl simulate --params`` and ``gtsctl design --params`` read."""
        head = [f"# gtsctl fit: {self.plant} plant, {self.friction} friction; free: {', '.join(self.free)}"]
        return "\n".join(head + [f"{name} = {float(getattr(self.params, name))!r}" for name in FIELDS]) + "\n"

    def plot(self, ax=None):
        """Data and fit (top row of each signal) and residuals, against time; a ``control.ControlPlot``."""
        import control as ct
        from matplotlib.figure import Figure

        names = list(self.measured)
        if ax is None:
            fig = Figure(figsize=(7, 2.2 * 2 * len(names)))
            axes = fig.subplots(2 * len(names), 1, sharex=True)
        else:
            axes = np.atleast_1d(ax)
            fig = axes[0].figure
        axes = np.asarray(axes).ravel()
        lines = []
        for j, name in enumerate(names):
            a, b = axes[2 * j], axes[2 * j + 1]
            lines.append(a.plot(self.t, self.measured[name], ".", ms=2, label=f"{name} measured"))
            lines.append(a.plot(self.t, self.fitted[name], "-", lw=1, label=f"{name} fit"))
            a.set_ylabel(name)
            a.legend(loc="best", fontsize=7)
            lines.append(b.plot(self.t, self.measured[name] - self.fitted[name], "-", lw=0.7))
            b.set_ylabel(f"residual\n(rms {self.rms[name]:.2g})")
        axes[-1].set_xlabel("t [s]")
        fig.suptitle(f"fit: {self.plant}/{self.friction}, free {', '.join(self.free)}", fontsize=9)
        return ct.ControlPlot(np.array(lines, dtype=object).reshape(-1, 1), axes.reshape(-1, 1), fig)

    def __repr__(self) -> str:
        rms = ", ".join(f"{k} {v:.3g}" for k, v in self.rms.items())
        notes = "".join(f"\n  - {n}" for n in self.notes) or "\n  every free parameter is determined"
        return (f"FitResult({self.plant}/{self.friction}, {len(self.free)} free, {self.t.size} samples, "
                f"residual RMS: {rms})\n{self.table()}\nidentifiability:{notes}")


def _reason(name: str, p: GearboxParams, q: np.ndarray, w: np.ndarray, stuck: bool) -> str:
    """Why the record may not show parameter ``name``: read from the fitted trajectory ('' if nothing plain)."""
    if name in ("alpha_l", "k_l") and np.min(q) > -p.alpha_l:
        return (f"the record never crosses the gap to the left flank (q >= {np.min(q):.3g} rad > -alpha_l): "
                f"{name} is not identifiable")
    if name in ("alpha_r", "k_r") and np.max(q) < p.alpha_r:
        return (f"the record never reaches the right flank (q <= {np.max(q):.3g} rad < alpha_r): "
                f"{name} is not identifiable")
    if name == "F_s" and not stuck:
        return "the motor never sticks (omega_m never held at 0): the breakaway level F_s is never tested"
    if name in ("a2", "b2") and np.max(np.abs(w)) < p.v_sw:
        return f"the motor stays below v_sw = {p.v_sw:.3g} rad/s: the high-speed line ({name}) is never used"
    if name == "v_s" and np.max(np.abs(w)) < 0.5 * p.v_s:
        return f"the motor stays below v_s / 2 = {0.5 * p.v_s:.3g} rad/s: the Stribeck decay is barely seen"
    return ""


def identifiability_notes(free, estimate, stderr, corr, p, q, w, stuck) -> tuple:
    """Plain statements about what the record does not determine (see the module docstring).

    Parameters
    ----------
    free : sequence of str
        Parameter names.
    estimate, stderr : ndarray
        Estimates and standard errors.
    corr : ndarray
        Correlation matrix.
    p : GearboxParams
        The parameters the trajectory was simulated with.
    q, w : ndarray
        Dead-zone coordinate q [rad] and motor speed omega_m [rad/s] along the fitted (or planned) run.
    stuck : bool
        Whether the motor was held at omega_m = 0 at some sample.

    Returns
    -------
    tuple of str

    See Also
    --------
    FitResult.notes : where a fit reports them.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> notes = identifiability_notes(["J_l", "alpha_l"], np.array([0.5, 0.002]), np.array([0.001, 0.01]),
    ...                               np.eye(2), TABLE1, np.array([0.0, 0.0015]), np.array([0.0, 1.0]), True)
    >>> print(notes[0])
    alpha_l: the record never crosses the gap to the left flank (q >= 0 rad > -alpha_l): alpha_l is not identifiable (standard error 500 % of the estimate)
    """
    notes = []
    rel = np.abs(stderr) / np.maximum(np.abs(estimate), 1e-300)
    for i, name in enumerate(free):
        if not (rel[i] <= RELATIVE_SE_LIMIT):
            why = _reason(name, p, q, w, stuck) or "its effect on the record is within the noise"
            pct = "infinite" if not math.isfinite(rel[i]) else f"{100 * rel[i]:.0f} %"
            notes.append(f"{name}: {why} (standard error {pct} of the estimate)")
    n = len(free)
    for i in range(n):
        for j in range(i + 1, n):
            if abs(corr[i, j]) > CORRELATION_LIMIT:
                notes.append(f"{free[i]} and {free[j]}: correlation {corr[i, j]:.3f} (the record determines them "
                             "only in combination)")
    return tuple(notes)


def combination_notes(free, J_scaled) -> tuple:
    """The singular values of the scaled Jacobian, and a note for each combination it leaves open.

    A right singular vector with a singular value below :data:`SINGULAR_LIMIT` and more than
    one component above 0.3 is a combination of several parameters that the record does not
    fix (each alone may still look determined).

    Parameters
    ----------
    free : sequence of str
        The free parameters (the Jacobian's columns).
    J_scaled : ndarray, shape (N, p)
        d residual / d relative parameter change, in noise standard deviations.

    Returns
    -------
    singular_values : ndarray, shape (p,)
        Largest first.
    notes : tuple of str
        One per open combination, its components (of the unit vector) largest first.

    See Also
    --------
    identifiability_notes : the notes on single parameters and pairs.

    Examples
    --------
    Two parameters that act only through their sum (equal columns): the difference is open.

    >>> J = np.column_stack([np.linspace(0.0, 30.0, 50)] * 2)
    >>> sv, notes = combination_notes(["J_m", "J_l"], J)
    >>> print(notes[0][:47])
    the combination 0.71 J_m - 0.71 J_l (relative c
    """
    _, sv, vt = np.linalg.svd(np.asarray(J_scaled, dtype=float), full_matrices=False)
    notes = []
    for value, v in zip(sv, vt):
        big = [(abs(c), free[i], c) for i, c in enumerate(v) if abs(c) > 0.3]
        if value < SINGULAR_LIMIT and len(big) > 1:
            big.sort(key=lambda b: (-round(b[0], 12), list(free).index(b[1])))  # largest first, then as given
            sign = 1.0 if big[0][2] >= 0 else -1.0  # a singular vector's sign is arbitrary: the first is +
            combo = " ".join(f"{'+' if sign * c >= 0 else '-'} {abs(c):.2f} {name}" for _, name, c in big)
            notes.append(f"the combination {combo.lstrip('+ ')} (relative changes) is not determined: singular "
                         f"value {value:.2g} of the scaled Jacobian (a 100 % change moves the residual by less "
                         "than the noise)")
    return sv, tuple(notes)


def build_result(problem, sol, J, starts: int = 1, tried=(), *, simulate_record, friction: str) -> FitResult:
    """The :class:`FitResult` of a converged least-squares solution (for the fit only, which passes its
    ``simulate_record`` and the friction's name: this module does not import the fit)."""
    from scipy import stats

    u = np.asarray(sol.x, dtype=float)
    p = problem.params(u)
    est = np.array([getattr(p, name) for name in problem.free])
    Jp = J / problem.scale  # d residual / d parameter, physical units
    N, k = J.shape
    dof = max(N - k, 1)
    s2 = float(np.sum(sol.fun ** 2)) / dof
    JtJ = Jp.T @ Jp
    try:
        cov = s2 * np.linalg.pinv(JtJ, rcond=1e-15, hermitian=True)
    except np.linalg.LinAlgError:
        cov = np.full((k, k), np.nan)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    se = np.where(np.diag(JtJ) > 0.0, se, np.inf)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    np.fill_diagonal(corr, 1.0)
    half = stats.t.ppf(0.975, dof) * se
    sv, combos = combination_notes(problem.free, Jp * np.abs(est) / math.sqrt(s2 if s2 > 0.0 else 1.0))
    rec = problem.record
    res = simulate_record(rec, [p], plant=problem.plant, friction=problem.friction, hold=problem.hold, x0=problem.x0)
    rows = {"theta_l": 0, "omega_l": 1, "theta_m": 2, "omega_m": 3}
    fitted = {name: res.x[0, rows[name]].copy() for name in rec.outputs}
    rms = {name: float(np.sqrt(np.mean((fitted[name] - rec.measured[name]) ** 2))) for name in rec.outputs}
    stuck = bool(np.any(np.asarray(res.outputs["mode"][0]) & MODE_STUCK))
    notes = identifiability_notes(problem.free, est, se, corr, p, res.outputs["q"][0], res.x[0, 3], stuck)
    notes = notes + combos
    return FitResult(params=p, free=problem.free, estimate=est, stderr=se, ci_low=est - half, ci_high=est + half,
                     corr=corr, rms=rms, singular_values=sv, notes=notes, t=rec.t.copy(),
                     measured={k_: v.copy() for k_, v in rec.measured.items()}, fitted=fitted, plant=problem.plant,
                     friction=friction, dof=int(dof),
                     evaluations=(problem.batches, problem.runs), starts=starts)

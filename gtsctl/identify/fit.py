"""The grey-box fit: the event-exact engine driven by the record, scipy's least_squares on top.

The residual of a parameter set is the weighted difference between the measured signals
and the simulation of the chosen plant and friction, open loop, driven by the record's
torque (:class:`~gtsctl.simulation.tabulated.TabulatedInput`) from the record's first
sample.  The free parameters are scaled by their start values (the fit sees numbers of order
one); the Jacobian is forward differences, all of them in one
:func:`~gtsctl.simulation.batch.run_batch` call per iteration.  The dead zone makes the cost
non-convex in the gap, so several starts may be asked for (the first is the given start, the
others drawn log-uniformly within the bounds, seeded).

Weights: a first pass weights each signal by 1 / its standard deviation; a second pass,
from the first optimum, by 1 / its residual RMS, so that each signal counts as its own
noise level, and the covariance s^2 (J^T J)^-1 (s^2 = the weighted residual variance) holds
per signal.  Intervals are estimate +- t_{0.975, N - p} standard error.
"""

from __future__ import annotations

import concurrent.futures
import math
import os

import numpy as np

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.identify.record import MEASURED, Record
from gtsctl.params import FIELDS, TABLE1, GearboxParams
from gtsctl.validation import integer

__all__ = ["default_free", "default_bounds", "simulate_record", "fit_record", "RELATIVE_STEP"]

RELATIVE_STEP = 1e-6
"""Forward-difference step of the Jacobian, relative to the scaled parameter (rtol 1e-10 of the
engine makes the difference noise ~1e-4 of a column)."""
FAILED_RESIDUAL = 1e3
"""Weighted residual given to every sample of a run that failed (diverged, chattered): far
worse than any fit, finite, so the optimizer steps back."""
_PLANT_FIELDS = {"hybrid4": ("J_m", "J_l", "c_l", "alpha_r", "alpha_l"),
                 "physical": ("J_m", "J_l", "c_l", "k_r", "k_l", "alpha_r", "alpha_l"),
                 "smooth": ("J_m", "J_l", "c_l", "k_r", "k_l", "alpha_r", "alpha_l", "rho")}
_FRICTION_FIELDS = {"viscous": ("c_m",), "stribeck": ("F_c", "F_s", "F_v", "v_s"),
                    "two-line": ("a1", "b1", "a2", "b2")}


def _friction(plant: str, friction: str | None) -> str:
    if plant == "physical":
        return friction or "stribeck"
    return "two-line"


def default_free(plant: str = "physical", friction: str | None = "stribeck") -> tuple:
    """The parameters a fit frees by default: those the plant and friction use, but J_m (known from the motor's data sheet)
    and the friction's shape parameters of a Stribeck curve (v_s, F_v: kept).

    Parameters
    ----------
    plant : {'physical', 'hybrid4', 'smooth'}
    friction : {'stribeck', 'viscous', 'two-line'}, optional
        Motor friction of the physical plant (the others use the two lines).

    Returns
    -------
    tuple of str

    See Also
    --------
    fit_record

    Examples
    --------
    >>> default_free("physical", "stribeck")     # the issue's 8 parameters
    ('J_l', 'c_l', 'k_r', 'k_l', 'alpha_r', 'alpha_l', 'F_c', 'F_s')
    >>> default_free("hybrid4")
    ('J_l', 'c_l', 'alpha_r', 'alpha_l', 'a1', 'b1', 'a2', 'b2')
    """
    fr = _friction(plant, friction)
    keep = {"J_m", "v_s", "F_v"}
    return tuple(f for f in _PLANT_FIELDS[plant] + _FRICTION_FIELDS[fr] if f not in keep)


def default_bounds(name: str, start: float) -> tuple[float, float]:
    """Default (low, high) of a free parameter: a factor 10 either side of its start.

    Parameters
    ----------
    name : str
        Parameter name (the two-line friction's slopes b1, b2, which may be negative, get
        -10 |start| - 1 .. 10 |start| + 1).
    start : float
        Its start value (the parameter's unit).

    Returns
    -------
    (float, float)

    See Also
    --------
    fit_record : its ``bounds`` override these.

    Examples
    --------
    >>> default_bounds("alpha_l", 0.002), default_bounds("b1", -2.2)
    ((0.0002, 0.02), (-23.0, 23.0))
    """
    if name in ("b1", "b2"):
        return -10.0 * abs(start) - 1.0, 10.0 * abs(start) + 1.0
    return start / 10.0, start * 10.0


def simulate_record(record: Record, param_sets, *, plant: str = "physical", friction: str | None = "stribeck",
                    hold: str = "zoh", x0=None, executor=None):
    """Every parameter set's open-loop run driven by the record's torque, on the record's times.

    One :func:`~gtsctl.simulation.batch.run_batch` call (event-exact, compiled).

    Parameters
    ----------
    record : Record
    param_sets : sequence of GearboxParams
    plant, friction : str
        As :func:`gtsctl.simulation.events.simulate_events`.
    hold : {'zoh', 'linear'}
        The torque between samples.
    x0 : array_like, shape (4,), optional
        Initial state (default :meth:`Record.x0`).
    executor : concurrent.futures.Executor, optional
        Runs the parameter sets in parallel (as :func:`~gtsctl.simulation.batch.run_batch`).

    Returns
    -------
    BatchResult
        ``x`` (N, 4, n); failed runs have a non-zero ``status`` (NaN from the failure on).

    See Also
    --------
    gtsctl.simulation.batch.run_batch, gtsctl.simulation.tabulated.TabulatedInput

    Examples
    --------
    Two load inertias under the same 1 N m record (below F_s = 1.5 N m: the motor never moves):

    >>> from gtsctl.identify.record import record_from_arrays
    >>> rec = record_from_arrays(np.arange(20) * 1e-3, np.ones(20), theta_m=np.zeros(20))
    >>> res = simulate_record(rec, [TABLE1, TABLE1.replace(J_l=0.6)])
    >>> res.status.tolist(), float(np.max(np.abs(res.x)))
    ([0, 0], 0.0)
    """
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.fastpath import FastClosedLoop

    loop = FastClosedLoop(plant=plant, friction=_friction(plant, friction))
    x0 = record.x0() if x0 is None else np.asarray(x0, dtype=float)
    return run_batch(loop, params=list(param_sets), x0=x0, t_eval=record.t, controller=record.input(hold),
                     on_error="record", executor=executor)


class FitProblem:
    """The residual and its Jacobian in the scaled parameters u (p_i = scale_i u_i), with a cache
    so that least_squares' fun(u) then jac(u) at one point cost one batch."""

    def __init__(self, record, plant, friction, hold, base, free, scale, weights, x0):
        self.record, self.plant, self.friction, self.hold = record, plant, friction, hold
        self.base, self.free, self.scale, self.x0 = base, tuple(free), np.asarray(scale), x0
        self.rows = [MEASURED.index(name) for name in record.outputs]
        self.y = np.concatenate([record.measured[name] for name in record.outputs])
        self.weights = np.asarray(weights, dtype=float)
        self.cache = {}
        self.upper = None  # the scaled upper bounds (set by _solve): the difference steps stay inside
        self.batches = 0
        self.runs = 0
        self.executor = None  # a thread pool for the Jacobian's runs (fit_record's workers)

    def params(self, u) -> GearboxParams:
        return self.base.replace(**{name: float(s * v) for name, s, v in zip(self.free, self.scale, u)})

    def _residuals(self, sets):
        res = simulate_record(self.record, sets, plant=self.plant, friction=self.friction, hold=self.hold,
                              x0=self.x0, executor=self.executor if len(sets) > 1 else None)
        self.batches += 1
        self.runs += len(sets)
        n = self.record.n
        w = np.repeat(self.weights, n)
        out = []
        for k in range(len(sets)):
            if res.status[k] != 0:
                out.append(np.full(w.size, FAILED_RESIDUAL))
                continue
            sim = np.concatenate([res.x[k, r] for r in self.rows])
            out.append(w * (sim - self.y))
        return out, res

    def fun(self, u):
        key = tuple(np.asarray(u, dtype=float))
        if key not in self.cache:
            self.cache = {key: self._residuals([self.params(u)])[0][0]}
        return self.cache[key]

    def jac(self, u):
        u = np.asarray(u, dtype=float)
        key = tuple(u)
        steps = RELATIVE_STEP * np.maximum(np.abs(u), 1e-3)
        upper = np.full(u.size, np.inf) if self.upper is None else self.upper
        steps = np.where(u + steps > upper, -steps, steps)  # stay within the bounds
        sets = [self.params(u + steps[i] * np.eye(u.size)[i]) for i in range(u.size)]
        center = key not in self.cache
        if center:
            sets.append(self.params(u))
        rs, _ = self._residuals(sets)
        if center:
            self.cache = {key: rs[-1]}
        f0 = self.cache[key]
        return np.column_stack([(rs[i] - f0) / steps[i] for i in range(u.size)])


def _check_free(free, plant, friction):
    fr = _friction(plant, friction)
    usable = set(_PLANT_FIELDS[plant] + _FRICTION_FIELDS[fr])
    for name in free:
        if name not in FIELDS:
            raise GtsctlInputError(f"free parameter {name!r} is not a gearbox parameter ({', '.join(FIELDS)})")
        if name not in usable:
            raise GtsctlInputError(f"free parameter {name!r} does not act on the {plant} plant with {fr} friction "
                                   f"(use {', '.join(sorted(usable))})")
    if len(set(free)) != len(free) or not free:
        raise GtsctlInputError(f"free = {list(free)!r}: give distinct parameter names, at least one")


def _solve(problem, u0, lower, upper, max_nfev):
    from scipy.optimize import least_squares

    problem.upper = upper
    return least_squares(problem.fun, u0, jac=problem.jac, bounds=(lower, upper), method="trf", max_nfev=max_nfev,
                         x_scale=1.0)


def fit_record(record: Record, *, plant: str = "physical", friction: str | None = "stribeck", free=None,
               start: GearboxParams = TABLE1, bounds: dict | None = None, n_starts: int = 1, hold: str = "zoh",
               seed: int = 0, max_nfev: int = 60, x0=None, workers: int | None = None):
    """Fit the free gearbox parameters to a measured record (grey box, event-exact simulation).

    Parameters
    ----------
    record : Record
        Time, torque and measured signals (:func:`~gtsctl.identify.record.load_record`).
    plant : {'physical', 'hybrid4', 'smooth'}
        The model fitted.
    friction : {'stribeck', 'viscous', 'two-line'}, optional
        Motor friction of the physical plant.
    free : sequence of str, optional
        Parameters to fit (default :func:`default_free`); the others keep ``start``'s values.
    start : GearboxParams
        Start values (default Table 1) and the fixed parameters.
    bounds : dict of str -> (float, float), optional
        Bounds of free parameters (default :func:`default_bounds`).
    n_starts : int
        Number of starts: ``start``, then log-uniform draws within the bounds (seeded by ``seed``).
    hold : {'zoh', 'linear'}
        The torque between the record's samples.
    seed : int
        Seed of the extra starts.
    max_nfev : int
        Residual evaluations allowed per start (least_squares' ``max_nfev``).
    x0 : array_like, shape (4,), optional
        Initial state (default: the record's first sample, speeds 0 where not measured).
    workers : int, optional
        Threads that run the Jacobian's simulations side by side (the compiled engine releases
        the GIL; default: the machine's cores, at most 4; 1: in this thread).  The answer does
        not depend on it.

    Returns
    -------
    FitResult
        :class:`~gtsctl.identify.result.FitResult`: the parameters, intervals, correlations,
        residual RMS, identifiability notes.

    Raises
    ------
    GtsctlInputError
        An unknown or inapplicable free parameter, bad bounds, a start outside its bounds.
    GtsctlNumericalError
        No start converged (least_squares ran out of evaluations, or every run failed).

    See Also
    --------
    gtsctl.identify.result.FitResult, gtsctl.identify.design.expected_intervals

    Examples
    --------
    The gap of a synthetic Table 1 rig (1 s chirp), the other parameters known:

    >>> from gtsctl.identify.design import excitation, synthesize
    >>> rec = synthesize(*excitation("chirp", t_final=1.0), rng=np.random.default_rng(0))
    >>> res = fit_record(rec, free=("alpha_r", "alpha_l"))
    >>> [round(float(v) / 1e-3, 2) for v in res.estimate]       # Table 1: 1 and 2 mrad
    [1.0, 2.01]
    """
    free = tuple(default_free(plant, friction) if free is None else free)
    _check_free(free, plant, friction)
    bounds = dict(bounds or {})
    for name in bounds:
        if name not in free:
            raise GtsctlInputError(f"bounds given for {name!r}, which is not free ({', '.join(free)})")
    s0 = np.array([getattr(start, name) for name in free], dtype=float)
    scale = np.where(s0 != 0.0, np.abs(s0), 1.0)
    lo, hi = [], []
    for name, v in zip(free, s0):
        a, b = bounds.get(name, default_bounds(name, v))
        if not (math.isfinite(a) and math.isfinite(b) and a < b):
            raise GtsctlInputError(f"bounds of {name} = ({a!r}, {b!r}): need finite low < high")
        if not a <= v <= b:
            raise GtsctlInputError(f"start {name} = {v!r} is outside its bounds ({a!r}, {b!r})")
        lo.append(a)
        hi.append(b)
    lower, upper = np.array(lo) / scale, np.array(hi) / scale
    std = np.array([np.std(record.measured[name]) for name in record.outputs])
    weights = 1.0 / np.where(std > 0.0, std, 1.0)
    problem = FitProblem(record, plant, friction, hold, start, free, scale, weights, x0)
    workers = min(4, os.cpu_count() or 1) if workers is None else integer("workers", workers, minimum=1)
    if workers == 1:
        return _fit(problem, record, n_starts, seed, lower, upper, s0, scale, max_nfev, weights)
    with concurrent.futures.ThreadPoolExecutor(workers, thread_name_prefix="gtsctl-fit") as pool:
        problem.executor = pool
        return _fit(problem, record, n_starts, seed, lower, upper, s0, scale, max_nfev, weights)


def _fit(problem, record, n_starts, seed, lower, upper, s0, scale, max_nfev, weights):
    """fit_record's starts, reweighted pass and result, on a built problem."""
    from gtsctl.identify.result import build_result

    rng = np.random.default_rng(seed)
    starts = [s0 / scale]
    for _ in range(int(n_starts) - 1):  # log-uniform within the bounds where they are positive
        ok = (lower > 0)
        draw = np.where(ok, np.exp(rng.uniform(np.log(np.where(ok, lower, 1.0)), np.log(np.where(ok, upper, 1.0)))),
                        rng.uniform(lower, upper))
        starts.append(draw)
    best = None
    tried = []
    for u0 in starts:
        sol = _solve(problem, np.clip(u0, lower, upper), lower, upper, max_nfev)
        tried.append((float(sol.cost), int(sol.status)))
        if sol.status > 0 and (best is None or sol.cost < best.cost):
            best = sol
    if best is None:
        raise GtsctlNumericalError(f"the fit did not converge from any of {len(starts)} start(s) within "
                                   f"{max_nfev} evaluations each (least_squares status {tried[0][1]}); "
                                   "raise --max-nfev, give more --starts or start values closer to the record")
    # second pass: each signal weighted by its own residual RMS (its noise level)
    r = problem.fun(best.x).reshape(len(record.outputs), record.n) / weights[:, None]
    rms = np.sqrt(np.mean(r ** 2, axis=1))
    problem.weights = 1.0 / np.where(rms > 0.0, rms, 1.0)
    problem.cache = {}
    final = _solve(problem, best.x, lower, upper, max_nfev)
    if final.status <= 0:
        raise GtsctlNumericalError(f"the fit did not converge in its reweighted pass within {max_nfev} evaluations; "
                                   "raise --max-nfev")
    J = problem.jac(final.x)
    return build_result(problem, final, J, starts=len(starts), tried=tried, simulate_record=simulate_record,
                         friction=_friction(problem.plant, problem.friction))

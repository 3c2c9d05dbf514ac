"""What one chunk of a sweep computes: :func:`evaluate_chunk`, a pure function of a :class:`ChunkJob`.

The closed-loop study hands the whole chunk to :func:`gtsctl.simulation.batch.run_batch`
(the compiled batch path: one compiled call per few dozen points, no compile per point,
failures recorded, not raised).  The limit-cycle study loops over the chunk's points with
:func:`~gtsctl.limit_cycles.pid_prediction.predict_pid_loop` and/or
:func:`~gtsctl.limit_cycles.detection.simulate_pid_loop`.

Metrics of the closed-loop study (one run from ``x0`` to ``t_final``, reference ``r``):

=================  =========================================================================
final_error        theta_l(t_final) - r [rad]
abs_final_error    abs(final_error) [rad]
settling_time      2 % settling time read off the dense solution inside every solver step, as simulate()
                   reads it (the values of :func:`gtsctl.simulation.metrics.dense_settling_time` on
                   :func:`gtsctl.simulation.exact.dense_trace`, computed in the batch kernel from the
                   same run: ``run_batch(..., dense_metrics=True)``); NaN if the run never settles [s]
peak_torque        max abs(tau) off the same dense solution (:func:`~gtsctl.simulation.metrics.peak_abs_torque`)
                   [N m]; neither depends on ``study.points``
final_omega_m      omega_m(t_final) [rad/s]
stuck              at rest off target: abs(omega_m(t_final)) <= stick_speed and abs(final_error) > stick_error
mode_changes       changes of the plant's mode flags between output samples (sampled, a lower bound
                   of the switch count)
switch_count       mode-changing events counted by the engine (``BatchResult.switch_count``, event-exact
                   path); -1 where run_batch does not count them (the state-decided path)
event_count        every event of the run's timeline, mode-changing or not (``BatchResult.event_count``:
                   ``len(simulate_events(...).events)`` of the point); -1 on the state-decided path
nfev               right-hand-side evaluations
=================  =========================================================================

Metrics of the limit-cycle study (mesh angle q = theta_m - k_g theta_l): ``n_predicted``
(harmonic-balance roots), ``pred_amplitude``/``pred_omega``/``pred_bias`` of the stable predicted
cycle of largest amplitude (NaN if none) [rad, rad/s, rad], ``pred_stable`` (a stable cycle is
predicted), ``sim_status`` (``cycle``, ``equilibrium``, ``diverged``, ``not converged``),
``sim_amplitude``/``sim_omega``/``sim_mean``, and ``rel_err_amplitude``/``rel_err_omega``
of :func:`~gtsctl.limit_cycles.detection.compare`.

Only ``mode_changes`` reads the output samples: a study without it runs metrics-only (each run
samples its two ends, ``study.points`` is not used), one compiled run per point.

Every point gets a row: ``status`` 0 for a completed point, the engine's failure code
(non-zero; the state-decided RK45 has 1 too many steps, 2 step-size underflow, 3 non-finite), :data:`STATUS_INVALID` for
parameters that :class:`~gtsctl.params.GearboxParams` refuses, :data:`STATUS_FAILED` for a
numerical failure of the limit-cycle study; ``reason`` says why in one line ('' when 0).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.params import GearboxParams
from gtsctl.sweep.spec import apply_parameters

__all__ = ["ChunkJob", "evaluate_chunk", "column_dtypes", "STATUS_INVALID", "STATUS_FAILED", "REASON_WIDTH"]

STATUS_INVALID = 100
"""A point whose parameter set GearboxParams refuses (e.g. a1, b1, a2, b2 giving v_sw <= 0)."""
STATUS_FAILED = 101
"""A point of the limit-cycle study whose prediction or simulation failed numerically."""
REASON_WIDTH = 240
"""Characters kept of a failure reason (a fixed-width string column)."""

_DTYPES = {
    "final_error": "f8", "abs_final_error": "f8", "settling_time": "f8", "peak_torque": "f8",
    "final_omega_m": "f8", "stuck": "?", "mode_changes": "i8", "switch_count": "i8", "event_count": "i8",
    "nfev": "i8",
    "n_predicted": "i8", "pred_amplitude": "f8", "pred_omega": "f8", "pred_bias": "f8", "pred_stable": "?",
    "sim_status": "U16", "sim_amplitude": "f8", "sim_omega": "f8", "sim_mean": "f8",
    "rel_err_amplitude": "f8", "rel_err_omega": "f8",
}


def column_dtypes(names, metrics) -> list[tuple[str, str]]:
    """The columns of a sweep table, in order: index, the parameters, the metrics, status, reason.

    Parameters
    ----------
    names : sequence of str
        The swept parameters.
    metrics : sequence of str
        The metrics.

    Returns
    -------
    list of (str, str)
        Column name and numpy dtype.

    See Also
    --------
    evaluate_chunk : fills them.

    Examples
    --------
    >>> column_dtypes(["gap"], ["final_error"])[:3]
    [('index', 'i8'), ('gap', 'f8'), ('final_error', 'f8')]
    """
    return ([("index", "i8")] + [(n, "f8") for n in names] + [(m, _DTYPES[m]) for m in metrics]
            + [("status", "i8"), ("reason", f"U{REASON_WIDTH}")])


@dataclasses.dataclass(frozen=True)
class ChunkJob:
    """One chunk of a sweep, as picklable plain data (what a pool or Dask worker receives).

    Attributes
    ----------
    study : dict
        The validated study options (:attr:`gtsctl.sweep.spec.SweepSpec.study`).
    base : GearboxParams
        Parameters a point does not change; the controller design of the closed loop.
    metrics : tuple of str
    chunk : int
        Chunk number.
    start : int
        Index of the chunk's first point.
    values : dict of str -> ndarray
        The chunk's value of every swept parameter.

    See Also
    --------
    evaluate_chunk : computes it.

    Examples
    --------
    >>> from gtsctl.sweep.run import _jobs
    >>> from gtsctl.sweep.spec import parse_spec
    >>> spec = parse_spec({"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...                    "parameters": {"J_l_error": [-0.1, 0.1]}})
    >>> job = next(_jobs(spec, 64, set()))
    >>> job.chunk, job.start
    (0, 0)
    """

    study: dict
    base: GearboxParams
    metrics: tuple
    chunk: int
    start: int
    values: dict

    @property
    def size(self) -> int:
        return int(next(iter(self.values.values())).size)


def _empty(job: ChunkJob) -> dict[str, np.ndarray]:
    n = job.size
    cols = {}
    for name, dt in column_dtypes(job.values, job.metrics):
        if dt == "f8":
            cols[name] = np.full(n, np.nan)
        else:
            cols[name] = np.zeros(n, dtype=dt)
    cols["index"] = np.arange(job.start, job.start + n, dtype=np.int64)
    for name, v in job.values.items():
        cols[name] = np.asarray(v, dtype=float).copy()
    return cols


def _points(job: ChunkJob, cols) -> list[tuple[int, GearboxParams, dict]]:
    """The valid points of the chunk: (row, plant parameters, other values); invalid rows marked."""
    out = []
    names = list(job.values)
    for i in range(job.size):
        try:
            prm, other = apply_parameters(job.study["kind"], job.base, {n: job.values[n][i] for n in names})
        except GtsctlInputError as exc:
            cols["status"][i] = STATUS_INVALID
            cols["reason"][i] = f"invalid parameters: {exc}"[:REASON_WIDTH]
            continue
        out.append((i, prm, other))
    return out


def evaluate_chunk(job: ChunkJob) -> dict[str, np.ndarray]:
    """Compute every point of ``job``; returns the chunk's columns (see :func:`column_dtypes`).

    Failures of single points are recorded in ``status`` and ``reason``; nothing is raised
    for them.

    Parameters
    ----------
    job : ChunkJob

    Returns
    -------
    dict of str to ndarray
        One entry per column, one value per point.

    See Also
    --------
    gtsctl.sweep.run.run_sweep : maps it over the chunks.

    Examples
    --------
    >>> from gtsctl.sweep.run import _jobs
    >>> from gtsctl.sweep.spec import parse_spec
    >>> spec = parse_spec({"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...                    "parameters": {"J_l_error": [-0.1, 0.1]}})
    >>> job = next(_jobs(spec, 64, set()))
    >>> cols = evaluate_chunk(job)
    >>> cols["status"].tolist(), bool(abs(cols["final_error"]).max() < 1e-6)   # smooth plant: the FL loop reaches r
    ([0, 0], True)
    """
    cols = _empty(job)
    points = _points(job, cols)
    if points:
        if job.study["kind"] == "closed-loop":
            _closed_loop(job, cols, points)
        else:
            _limit_cycle(job, cols, points)
    return {name: cols[name] for name, _ in column_dtypes(job.values, job.metrics)}


def _closed_loop(job: ChunkJob, cols, points) -> None:
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.fastpath import FastClosedLoop

    s = job.study
    poles = s["poles"] * 4 if len(s["poles"]) == 1 else s["poles"]
    loop = FastClosedLoop(plant=s["plant"], params=job.base, poles=poles, tau_max=s["tau_max"],
                          friction=s["friction"], design_params=job.base)
    rows = np.array([i for i, _, _ in points])
    r = np.array([other.get("r", s["r"]) for _, _, other in points], dtype=float)
    # metrics-only: only mode_changes is read off the output samples; without it each run samples
    # nothing but its ends (the final state), and the dense metrics come from the same run
    t = np.linspace(0.0, s["t_final"], s["points"] if "mode_changes" in cols else 2)
    dense = "settling_time" in cols or "peak_torque" in cols
    res = run_batch(loop, params=[prm for _, prm, _ in points], x0=s["x0"], r=r, t_eval=t, design=s["design"],
                    rtol=s["rtol"], atol=s["atol"], on_error="record", dense_metrics=dense)
    status = np.asarray(res.status, dtype=np.int64)
    cols["status"][rows] = status
    for i, msg in zip(np.flatnonzero(status), res.messages):
        cols["reason"][rows[i]] = msg.split(": ", 1)[-1][:REASON_WIDTH]  # drop run_batch's "run k: "
    ok = status == 0
    err = res.final_error
    w_end = res.x[:, 3, -1]
    values = {
        "final_error": err,
        "abs_final_error": np.abs(err),
        "final_omega_m": w_end,
    }
    if dense:
        values["peak_torque"] = res.dense_metrics["peak_torque"]
        values["settling_time"] = res.dense_metrics["settling_time"]  # NaN: never settles
    for name, v in values.items():
        if name in cols:
            cols[name][rows[ok]] = v[ok]
    if "nfev" in cols:  # failed runs too: how far they got
        cols["nfev"][rows] = np.asarray(res.nfev, dtype=np.int64)
    if "stuck" in cols:
        cols["stuck"][rows] = ok & (np.abs(w_end) <= s["stick_speed"]) & (np.abs(err) > s["stick_error"])
    if "switch_count" in cols:
        counts = getattr(res, "switch_count", None)
        cols["switch_count"][rows] = -1 if counts is None else np.asarray(counts, dtype=np.int64)
    if "event_count" in cols:
        counts = getattr(res, "event_count", None)
        cols["event_count"][rows] = -1 if counts is None else np.asarray(counts, dtype=np.int64)
    if "mode_changes" in cols:
        mode = res.outputs["mode"]
        cols["mode_changes"][rows[ok]] = np.count_nonzero(np.diff(mode, axis=1), axis=1)[ok]


def _limit_cycle(job: ChunkJob, cols, points) -> None:
    from gtsctl.limit_cycles.detection import BUDGET_ADVICE, compare, simulate_pid_loop
    from gtsctl.limit_cycles.pid_prediction import predict_pid_loop
    from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop

    s = job.study
    for i, prm, other in points:
        try:
            gains = PIDGains(*(other.get(g, s.get(g)) for g in ("kp", "ki", "kd")))
            loop = PIDLoop(prm, gains, friction=s["friction"], r=other.get("r", s["r"]), v_stick=s["v_stick"])
            pred = predict_pid_loop(loop) if s["predict"] else None
            sim = (simulate_pid_loop(loop, x0=s["x0"], t_final=s["t_final"], max_nfev=s["max_nfev"])
                   if s["simulate"] else None)
        except (GtsctlNumericalError, GtsctlInputError) as exc:
            # the advice in the spec's words: gtsctl sweep has no --max-nfev or --t-final
            text = str(exc).replace(BUDGET_ADVICE, "raise study.max_nfev in the spec, or shorten study.t_final")
            cols["status"][i] = STATUS_FAILED
            cols["reason"][i] = text.splitlines()[0][:REASON_WIDTH] if text else type(exc).__name__
            continue
        if pred is not None:
            stable = [c for c in pred.cycles if c.stable]
            _set(cols, "n_predicted", i, len(pred.cycles))
            _set(cols, "pred_stable", i, bool(stable))
            if stable:
                c = max(stable, key=lambda c: c.amplitude)
                _set(cols, "pred_amplitude", i, c.amplitude)
                _set(cols, "pred_omega", i, c.omega)
                _set(cols, "pred_bias", i, c.bias)
        if sim is not None:
            _set(cols, "sim_status", i, sim.detection.status)
            if sim.cycle is not None:
                _set(cols, "sim_amplitude", i, sim.cycle.amplitude)
                _set(cols, "sim_omega", i, sim.cycle.omega)
                _set(cols, "sim_mean", i, sim.cycle.mean)
        if pred is not None and sim is not None:
            cmp = compare(pred, sim)
            if cmp.rel_err_amplitude is not None:
                _set(cols, "rel_err_amplitude", i, cmp.rel_err_amplitude)
                _set(cols, "rel_err_omega", i, cmp.rel_err_omega)


def _set(cols, name, i, value) -> None:
    if name in cols:
        cols[name][i] = value

"""Batch runs of the FL closed loop: N parameter sets / initial states / references in one call.

Longer than 500 lines: the numpydoc sections and runnable examples of its public classes and
functions (the code is under 420 lines).

The unit of work is a pure function, :func:`run_chunk`, that simulates a
:class:`BatchTask` (a chunk of runs sharing one closed loop and one time grid) with the
compiled fast path and returns plain arrays.  :func:`run_batch` splits the runs into
chunks and maps :func:`run_chunk` over them:

* ``executor=None`` (default): compiled calls that each loop over a chunk of runs -- no
  Python per run, no compile per run (the parameters are run-time values, not
  compile-time constants).
* ``executor=<concurrent.futures.Executor>``: ``executor.map(run_chunk, chunks)``.  Any
  object with a ``map(fn, iterable)`` of that shape works: a
  ``ProcessPoolExecutor`` on this machine, or a Dask cluster through
  ``distributed.Client(...).get_executor()``.  Tasks and results pickle; each worker
  loads the compiled code from numba's disk cache on its first chunk.

Monte Carlo over the load inertia and the backlash gap::

    rng = np.random.default_rng(1)
    plants = sample_params(TABLE1, 200, rng, J_l=(0.4, 0.6), alpha_r=(0.0005, 0.002))
    res = run_batch(FastClosedLoop(), params=plants)     # controller designed on TABLE1
    res.final_error                                       # theta_l(10 s) - r per run [rad]
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Iterable, Sequence

import numpy as np

from gtsctl.simulation import fastpath
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError, GtsctlTypeError
from gtsctl.simulation.fastpath import DEFAULT_ATOL, DEFAULT_MAX_NFEV, DEFAULT_MAX_STEPS, DEFAULT_RTOL, FastClosedLoop
from gtsctl.models.scenario import PAPER_REFERENCE as PAPER_R
from gtsctl.models.scenario import PAPER_T_FINAL, PAPER_X0
from gtsctl.models.registry import ENGINES, OUTPUT_NAMES
from gtsctl.params import FIELDS, GearboxParams, ParamVector
from gtsctl.vocabulary import new_form
from gtsctl.validation import choice, instance, integer, shown  # noqa: F401

__all__ = ["BatchTask", "ChunkResult", "BatchResult", "run_chunk", "run_batch", "sample_params", "DESIGN_MODES"]

SERIAL_CHUNK = 32
"""Runs per compiled call without an executor: chunks of ~3 MB of output stay fast (one
chunk of 200 runs measured 1.4x slower per run than chunks of 25-50: memory traffic)."""
MAX_CHUNK = 64
"""Upper bound of the default chunk size with an executor."""

DESIGN_MODES = ("nominal", "matched")
"""``'nominal'``: every run's controller is designed on the loop's ``design_params``
(a robustness study: the plant varies, the controller does not).  ``'matched'``: each
run's controller is designed on that run's own plant parameters."""


@dataclasses.dataclass(frozen=True)
class BatchTask:
    """A chunk of runs: what :func:`run_chunk` needs, as picklable plain data.

    Attributes
    ----------
    loop : FastClosedLoop
        Plant kind, outer-loop gains, torque limit, friction model (shared by the chunk).
    x0 : ndarray, shape (m, 4)
        Initial states [rad, rad/s, rad, rad/s].
    plant_rows, design_rows : ndarray, shape (m, 18)
        Plant and controller-design parameters, one row per run, in ``FIELDS`` order.
    r : ndarray, shape (m,)
        Step references [rad].
    t : ndarray, shape (n,)
        Output times [s], shared.
    rtol, atol : float
    max_steps : int
    first_index : int
        Index of the chunk's first run in the whole batch (for messages).
    engine : {'events', 'ivp'}
        Event-exact engine (default) or the state-decided right-hand side.
    dense_metrics : bool
        Also read peak |tau| and the settling time off each run's dense solution (engine
        'events'; see :func:`run_batch`).
    table : ndarray, shape (k, 3), optional
        A tabulated torque (:meth:`~gtsctl.simulation.tabulated.TabulatedInput.table`) that
        drives every run open loop instead of the loop's controller; None: the loop's controller.

    See Also
    --------
    run_chunk : runs it.

    Examples
    --------
    >>> import numpy as np
    >>> loop = FastClosedLoop("smooth")
    >>> task = BatchTask(loop=loop, x0=np.array([[2.0, 0.5, 10.0, 1.0]]),
    ...                  plant_rows=np.array([loop.params.vector()]), design_rows=np.array([loop.params.vector()]),
    ...                  r=np.array([2.0]), t=np.linspace(0.0, 10.0, 11), rtol=1e-8, atol=1e-10, max_steps=100000,
    ...                  first_index=0, engine="events")
    >>> run_chunk(task).x.shape                                   # (runs, states, times)
    (1, 4, 11)
    """

    loop: FastClosedLoop
    x0: np.ndarray
    plant_rows: np.ndarray
    design_rows: np.ndarray
    r: np.ndarray
    t: np.ndarray
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    max_steps: int = DEFAULT_MAX_STEPS
    first_index: int = 0
    engine: str = "events"
    dense_metrics: bool = False
    table: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class ChunkResult:
    """Arrays of one chunk: ``x`` (m, 4, n), ``out`` (m, 9, n), ``stats`` (m, 4 or 5), ``t_stop`` (m,).

    ``stats`` rows: [status, nfev, n_accepted, n_rejected] (engine 'ivp') or [status, nfev,
    switch count, segments, event count] (engine 'events'); status a code of
    :data:`gtsctl.simulation.status.STATUS_NAMES` for both engines.

    Attributes
    ----------
    x : ndarray, shape (m, 4, n)
        States [rad, rad/s, rad, rad/s].
    out : ndarray, shape (m, 9, n)
        Outputs in ``OUTPUT_NAMES`` order.
    stats : ndarray, shape (m, 4) ('ivp') or (m, 5) ('events')
    t_stop : ndarray, shape (m,)
        Where each run stopped [s].
    first_index : int
        Index of the chunk's first run in the batch.
    dense : ndarray, shape (m, 3), optional
        With ``BatchTask.dense_metrics``: [max |tau| [N m], its time [s], settling time [s]]
        off the dense solution (NaN: failed, or never settled); else None.

    See Also
    --------
    run_chunk

    Examples
    --------
    >>> loop = FastClosedLoop("smooth")
    >>> batch = run_batch(loop, r=[1.0, 2.0], t_eval=[0.0, 5.0, 10.0])
    >>> batch.x.shape                                            # two runs, 4 states, 3 times
    (2, 4, 3)
    """

    x: np.ndarray
    out: np.ndarray
    stats: np.ndarray
    t_stop: np.ndarray
    first_index: int
    dense: np.ndarray | None = None


def run_chunk(task: BatchTask) -> ChunkResult:
    """Simulate every run of ``task`` with the compiled fast path (a pure function).

    Failed runs are not raised here: their ``stats[:, 0]`` status is non-zero and their
    trajectory is NaN from the failure on; :func:`run_batch` decides what to do.

    Parameters
    ----------
    task : BatchTask

    Returns
    -------
    ChunkResult

    Raises
    ------
    GtsctlNumericalError
        If numba is not available (batch runs need the compiled path).

    See Also
    --------
    run_batch : maps it over the chunks.

    Examples
    --------
    >>> loop = FastClosedLoop("smooth")
    >>> batch = run_batch(loop, r=[1.0, 2.0], t_eval=[0.0, 5.0, 10.0])
    >>> int(batch.switch_count[1])                             # r = 2: the paper run, 3 switches (README)
    3
    """
    from gtsctl.simulation.exact import exact_chunk, state_decided_chunk
    from gtsctl.simulation.hybrid.gts import resolve_backend

    if resolve_backend("auto") != "numba":
        raise GtsctlNumericalError("batch runs need numba (pip install 'gtsctl[fast]'); "
                                   "loop over FastClosedLoop.simulate for the scipy fallback")
    if task.engine == "events":
        X, OUT, stats, t_stop, dense = exact_chunk(task)
        return ChunkResult(x=X, out=OUT, stats=stats, t_stop=t_stop, first_index=task.first_index, dense=dense)
    X, OUT, stats, t_stop = state_decided_chunk(task)  # the one-mode declaration on the same engine
    return ChunkResult(x=X, out=OUT, stats=stats, t_stop=t_stop, first_index=task.first_index)


@dataclasses.dataclass(frozen=True, repr=False)
class BatchResult:
    """Trajectories of N closed-loop runs on one time grid.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times [s].
    x : ndarray, shape (N, 4, n)
        States per run (NaN after a failure).
    outputs : dict of str -> ndarray, shape (N, n)
        Output rows by name, one row per run: ``tau`` [N m], ``fl_status``, ``q`` [rad], ``T_mesh`` [N m],
        ``mode``, ``z1..z4`` (as ``batch[i].outputs``).
    status : ndarray of int, shape (N,)
        0 for a completed run; else its failure code, named by
        :data:`gtsctl.simulation.status.STATUS_NAMES` (the same codes for both engines).
    messages : tuple of str
        One message per failed run (empty if all completed).
    nfev : ndarray of int, shape (N,)
    r : ndarray, shape (N,)
        References [rad].
    plant_rows : ndarray, shape (N, 18)
        Plant parameters of each run (``FIELDS`` order).
    switch_count : ndarray of int, shape (N,), optional
        Mode-changing events per run (engine 'events'; None for 'ivp').
    event_count : ndarray of int, shape (N,), optional
        Every event of the run's timeline, mode-changing or not (e.g. a sign flip of omega_m
        that keeps the code): what ``len(simulate_events(...).events)`` counts (engine
        'events'; None for 'ivp', which has no events).
    loop : FastClosedLoop or None
        The loop that ran (for the scenario line).
    dense_metrics : dict of str -> ndarray, shape (N,), optional
        With ``run_batch(..., dense_metrics=True)``: ``peak_torque`` max |tau| [N m],
        ``peak_time`` [s] and ``settling_time`` (2 %) [s] read off each run's dense solution, as
        ``simulate()`` reads them -- independent of ``t`` (NaN for a failed run; settling_time
        NaN if it never settles).  None otherwise.

    ``states`` is ``x`` (the name every time result shares).  Each run is the one time
    result, a :class:`~gtsctl.simulation.response.GtsResponse`: ``batch[i]``, ``batch.trace(i)``,
    ``for run in batch``; ``to_timeresponse()`` gives the batch as one multi-trace
    python-control ``TimeResponseData`` (a trace per run).

    See Also
    --------
    run_batch : makes it.
    gtsctl.simulation.response.GtsResponse : the shared time-response type.

    Examples
    --------
    Three references on the smooth plant; the FL loop ends on each (README: -1.5e-10 rad at r = 2):

    >>> import numpy as np
    >>> res = run_batch(FastClosedLoop(), r=[1.0, 2.0, 3.0], t_eval=np.linspace(0.0, 10.0, 51))
    >>> res.states.shape, bool(np.all(np.abs(res.final_error) < 1e-8))
    ((3, 4, 51), True)
    >>> df = res.to_pandas()
    >>> sorted(set(df["trace"])), len(df)
    (['run 0', 'run 1', 'run 2'], 153)
    >>> per_run = df.groupby("trace")[["switch_count", "events"]].first()
    >>> per_run.loc["run 1"].tolist()   # README: 3 switches at r = 2; + an omega_m = 0 crossing (same code)
    [3, 4]
    >>> run = res[1]                      # the one time result, per run
    >>> type(run).__name__, run.switch_count, run.metrics["events"]
    ('GtsResponse', 3, 4)
    """

    t: np.ndarray
    x: np.ndarray
    outputs: dict
    status: np.ndarray
    messages: tuple
    nfev: np.ndarray
    r: np.ndarray
    plant_rows: np.ndarray
    switch_count: np.ndarray | None = None
    event_count: np.ndarray | None = None
    loop: Any = dataclasses.field(default=None, compare=False)
    dense_metrics: dict | None = None

    @property
    def n_runs(self) -> int:
        """Number of runs N."""
        return int(self.x.shape[0])

    @property
    def states(self) -> np.ndarray:
        """States per run, shape (N, 4, n) (the same array as ``x``)."""
        return self.x

    @property
    def ok(self) -> np.ndarray:
        """Boolean mask of the completed runs."""
        return self.status == 0

    @property
    def theta_l(self) -> np.ndarray:
        """Load angle per run, shape (N, n) [rad]."""
        return self.x[:, 0, :]

    @property
    def final_error(self) -> np.ndarray:
        """theta_l(t_end) - r per run [rad]."""
        return self.theta_l[:, -1] - self.r

    @property
    def peak_torque(self) -> np.ndarray:
        """max |tau| over the run, per run [N m]."""
        return np.max(np.abs(self.outputs["tau"]), axis=1)

    def param(self, name: str) -> np.ndarray:
        """One plant parameter across the runs, e.g. ``res.param('J_l')``."""
        if name not in FIELDS:
            raise GtsctlInputError(f"unknown parameter {name!r}; known: {', '.join(FIELDS)}")
        return self.plant_rows[:, FIELDS.index(name)]

    @property
    def metrics(self) -> dict:
        """Per run (arrays of N): ``settling_time`` [s] (2 % band; NaN if not settled or failed),
        ``steady_state_error`` r - theta_l(end) [rad], ``switch_count`` (exact for engine
        'events', counted on the grid for 'ivp'), ``events`` (every event of the run, engine
        'events'; None for 'ivp'), ``metrics_from``: the settling time is the dense solution's
        with ``dense_metrics=True``, else the samples'."""
        from gtsctl.simulation.metrics import settling_time
        from gtsctl.simulation.response import Metrics, sampled_switches

        if self.dense_metrics is not None:
            ts = np.where(self.ok, self.dense_metrics["settling_time"], math.nan)
        else:
            ts = np.array([math.nan if not ok else (lambda v: math.nan if v is None else v)(
                settling_time(self.t, self.theta_l[i], float(self.r[i]))) for i, ok in enumerate(self.ok)])
        return Metrics({"settling_time": ts, "steady_state_error": self.r - self.theta_l[:, -1],
                        "switch_count": self.switch_count if self.switch_count is not None
                        else sampled_switches(self.outputs["mode"]), "events": self.event_count,
                        "metrics_from": "solution" if self.dense_metrics is not None else "output samples"})

    @property
    def scenario(self) -> str:
        """One line: number of runs, plant, friction (the plot title; a string, as ``GtsResponse.scenario``)."""
        lo, hi = float(np.min(self.r)), float(np.max(self.r))
        ref = f"r = {lo:g} rad" if lo == hi else f"r = {lo:g} .. {hi:g} rad"
        if self.loop is None:
            return f"batch of {self.n_runs} runs, {ref}"
        lp = self.loop
        friction = f", {lp.friction} friction" if lp.plant == "physical" else ""
        return f"batch of {self.n_runs} runs: {lp.plant} plant{friction}, FL, {ref}"

    # -- one GtsResponse per run ----------------------------------------------------------
    def __len__(self) -> int:
        return self.n_runs

    def __getitem__(self, i: int):
        """Run ``i`` as the one time result, a :class:`~gtsctl.simulation.response.GtsResponse`."""
        return self.trace(i)

    def __iter__(self):
        return (self.trace(i) for i in range(self.n_runs))

    def trace(self, i: int):
        """Run ``i`` as a :class:`~gtsctl.simulation.response.GtsResponse` (also ``batch[i]``).

        Its metrics are the run's: the dense solution's settling time and max |tau| with
        ``dense_metrics=True`` (``metrics_from`` says so), else the samples'; the switch and
        event counts of the engine (a batch keeps no timeline: ``events`` is None).
        """
        from gtsctl.simulation.response import time_response
        from gtsctl.simulation.status import STATUS_NAMES

        integer("i", i)
        if not -self.n_runs <= i < self.n_runs:
            raise GtsctlInputError(f"run i = {i!r} is not in this batch of {self.n_runs} runs")
        i = int(i) % self.n_runs
        engine = "events" if self.switch_count is not None else "ivp"
        status = STATUS_NAMES[int(self.status[i])]
        message = next((m for m in self.messages if m.startswith(f"run {i}: ")), None)
        update = {} if self.event_count is None else {"events": int(self.event_count[i])}
        if self.dense_metrics is not None and status == "ok":
            ts = float(self.dense_metrics["settling_time"][i])
            update |= {"settling_time": None if math.isnan(ts) else ts,
                       "max_abs_tau": float(self.dense_metrics["peak_torque"][i]),
                       "metrics_from": "solution (overshoot: output samples)"}
        return time_response(self.t, self.x[i], {k: v[i] for k, v in self.outputs.items()}, r=float(self.r[i]),
                             scenario=f"run {i} of a {self.scenario}", sysname=f"batch_run_{i}", engine=engine,
                             backend="numba", status=status, message=message,
                             switch_count=None if self.switch_count is None else int(self.switch_count[i]),
                             stats={"nfev": int(self.nfev[i])}, loop=self.loop,
                             plant="" if self.loop is None else self.loop.plant,
                             friction="" if self.loop is None else self.loop.friction, controller="fl",
                             metrics_update=update)

    def _response(self):
        """The batch as one multi-trace GtsResponse (traces ``run 0 .. run N-1``), for the plot and the table."""
        from gtsctl.simulation.response import time_response

        return time_response(self.t, self.x, self.outputs, r=self.r, scenario=self.scenario, sysname="batch",
                             metrics=self.metrics)

    def to_timeresponse(self):
        """The batch as python-control's multi-trace ``control.TimeResponseData`` (traces
        ``run 0 .. run N-1``): states ``theta_l .. omega_m``, outputs the states and every output
        of the runs, input ``r`` per run."""
        return self._response().to_timeresponse()

    def to_pandas(self):
        """A table: columns time, trace, r, the states and every output, then the run's
        ``switch_count`` and ``events`` (:attr:`metrics`; repeated on each of its rows,
        ``pd.NA`` where not counted)."""
        import pandas as pd

        df = self._response().to_pandas()
        labels = [f"run {i}" for i in range(self.n_runs)]
        m = self.metrics
        for name in ("switch_count", "events"):
            counts = m[name]
            values = [pd.NA] * self.n_runs if counts is None else [int(v) for v in np.asarray(counts)]
            df[name] = pd.array(df["trace"].map(dict(zip(labels, values))), dtype="Int64")
        return df

    def plot(self, ax=None):
        """theta_l (and r), tau and mode of every run, overlaid; returns a ``control.ControlPlot``."""
        return self._response().plot(ax=ax)

    def __repr__(self) -> str:
        err = self.final_error[self.ok]
        spread = f", |final error| <= {np.max(np.abs(err)):.2e} rad" if err.size else ""
        return f"BatchResult(runs={self.n_runs}, failed={int(np.sum(~self.ok))}, points={self.t.size}{spread})"

    def _repr_html_(self) -> str:
        from gtsctl.reprs import html_summary

        m = self.metrics
        err = np.abs(self.final_error[self.ok])
        ts = m["settling_time"][np.isfinite(m["settling_time"])]
        sw = np.asarray(m["switch_count"])
        rows = {"scenario": self.scenario,
                "runs": f"{self.n_runs} ({int(np.sum(~self.ok))} failed)",
                "t [s]": f"{self.t[0]:.3g} .. {self.t[-1]:.3g} ({self.t.size} points)",
                "|final error| [rad]": f"median {np.median(err):.3g}, max {np.max(err):.3g}" if err.size else "-",
                "settled (2 %)": f"{ts.size} of {self.n_runs}" + (f", median {np.median(ts):.3g} s" if ts.size else ""),
                "switch_count": f"{int(np.min(sw))} .. {int(np.max(sw))}" if sw.size else "-",
                "peak |tau| [N m]": f"max {np.nanmax(self.peak_torque):.4g}"}
        if self.messages:
            rows["first failure"] = self.messages[0][:200]
        return html_summary("Batch", rows)


def sample_params(base: GearboxParams, n: int, rng: np.random.Generator, **ranges) -> list[GearboxParams]:
    """``n`` parameter sets: ``base`` with each named field drawn uniformly from its (low, high).

    Example: ``sample_params(TABLE1, 100, rng, J_l=(0.4, 0.6), alpha_l=(0.001, 0.003))``.
    Every set is validated like :class:`~gtsctl.params.GearboxParams`.

    Parameters
    ----------
    base : GearboxParams
        Fields not drawn keep these values.
    n : int
        Number of sets, >= 1.
    rng : numpy.random.Generator
        Source of the draws (seed it for a reproducible study).
    **ranges : (float, float)
        Field name -> (low, high), in the field's unit.

    Returns
    -------
    list of GearboxParams

    Raises
    ------
    GtsctlInputError
        Unknown field, a range that is not (low <= high), ``n < 1``, or a drawn value out
        of the field's allowed range.

    See Also
    --------
    run_batch : takes the list as ``params``.

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> sets = sample_params(TABLE1, 3, np.random.default_rng(0), J_l=(0.4, 0.6))
    >>> len(sets), all(0.4 <= s.J_l <= 0.6 for s in sets), sets[0].J_m == TABLE1.J_m
    (3, True, True)
    """
    instance("base", base, GearboxParams)
    integer("n", n, minimum=1)
    draws = {}
    for name, bounds in ranges.items():
        if name not in FIELDS:
            raise GtsctlInputError(f"unknown gearbox parameter {name!r}; known keys: {', '.join(FIELDS)}")
        try:
            lo, hi = (float(v) for v in bounds)
        except (TypeError, ValueError):
            raise GtsctlInputError(f"{name} = {shown(bounds)} must be a (low, high) pair") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise GtsctlInputError(f"{name} = {shown(bounds)} must be a finite (low, high) pair with low <= high")
        draws[name] = rng.uniform(lo, hi, size=int(n))
    return [base.replace(**{k: float(v[i]) for k, v in draws.items()}) for i in range(int(n))]


def _rows(params: Sequence[GearboxParams], what: str) -> np.ndarray:
    if isinstance(params, (GearboxParams, str, bytes)) or not hasattr(params, "__len__"):
        raise GtsctlTypeError(f"{what} must be a sequence of GearboxParams (got {type(params).__name__})")
    for i, prm in enumerate(params):
        instance(f"{what}[{i}]", prm, GearboxParams)
    return np.array([prm.vector() for prm in params], dtype=float).reshape(len(params), len(FIELDS))


def _numbers(value, what: str) -> np.ndarray:
    if isinstance(value, (str, bytes)) or np.asarray(value).dtype.kind not in "iuf":
        raise GtsctlTypeError(f"{what} = {value!r:.60} must be numbers (got {type(value).__name__})")
    return np.asarray(value, dtype=float)


def _broadcast(value, n: int, width: int | None, what: str) -> np.ndarray:
    arr = _numbers(value, what)
    shape = (n,) if width is None else (n, width)
    if arr.shape == shape:
        out = arr
    elif arr.shape == shape[1:]:
        out = np.broadcast_to(arr, shape)
    else:
        raise GtsctlInputError(f"{what} has shape {arr.shape}; expected {shape[1:] or '()'} or {shape}")
    if not np.all(np.isfinite(out)):
        raise GtsctlInputError(f"{what} contains a non-finite value")
    return np.ascontiguousarray(out)


def _chunks(n: int, chunksize: int) -> Iterable[slice]:
    for start in range(0, n, chunksize):
        yield slice(start, min(n, start + chunksize))


@new_form("run_batch(loop, x0, r, t_final, *, params=None, t_eval=None, engine='events', ...)", positional=4,
          renamed={"method": "engine", "max_steps": "max_nfev", "t": "t_eval"})
def run_batch(
    loop: FastClosedLoop,
    x0: Any = PAPER_X0,
    r: Any = PAPER_R,
    t_final: float | None = None,
    *,
    params: Sequence[GearboxParams] | None = None,
    t_eval: int | Sequence[float] | None = None,
    design: str = "nominal",
    executor: Any = None,
    chunksize: int | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    max_nfev: int = DEFAULT_MAX_NFEV,
    on_error: str = "raise",
    engine: str = "events",
    dense_metrics: bool = False,
    controller: Any = None,
) -> BatchResult:
    """Simulate N runs of ``loop``: one per parameter set, initial state or reference.

    N is ``len(params)`` if given, else the leading length of ``x0`` (shape (N, 4)) or
    ``r`` (shape (N,)); the others are broadcast.  Everything else (plant kind, gains,
    torque limit, time grid, tolerances) is shared.

    Parameters
    ----------
    loop : FastClosedLoop
        The closed loop; its ``params`` are used when ``params`` is None.
    x0 : array_like, shape (4,) or (N, 4)
        Initial states [rad, rad/s, rad, rad/s].
    r : float or array_like, shape (N,)
        Step references [rad].
    t_final, t_eval
        End of the runs and their output times, as :meth:`FastClosedLoop.simulate`
        (default 1001 times on [0, 10] s; ``t_eval`` was ``t``).
    params : sequence of GearboxParams, optional
        Plant parameters per run (see :func:`sample_params`).
    design : {'nominal', 'matched'}
        Controller design per run (see :data:`DESIGN_MODES`).
    executor : concurrent.futures.Executor-like, optional
        Maps :func:`run_chunk` over the chunks (default: in this process, one compiled loop).
    chunksize : int, optional
        Runs per task (default: :data:`SERIAL_CHUNK` without an executor, else about
        four tasks per worker, at most :data:`MAX_CHUNK`).
    rtol, atol, max_nfev
        As :meth:`FastClosedLoop.simulate` (the budget per run).
    on_error : {'raise', 'record'}
        ``'raise'``: GtsctlNumericalError naming the first failed run; ``'record'``:
        keep going, failed runs have a non-zero ``status`` and a message.
    engine : {'events', 'ivp'}
        ``'events'`` (default): every run event-exact on the compiled hybrid engine (as
        :meth:`FastClosedLoop.simulate`); ``'ivp'``: the state-decided right-hand side.
    dense_metrics : bool
        Also read max |tau| and the 2 % settling time off each run's dense solution, in the
        same compiled run (``BatchResult.dense_metrics``): the values of
        :func:`gtsctl.simulation.exact.dense_trace` with
        :func:`~gtsctl.simulation.metrics.peak_abs_torque` and
        :func:`~gtsctl.simulation.metrics.dense_settling_time`, as ``simulate()`` reports them,
        whatever ``t_eval``.  A run that needs only these metrics and its final state can take
        ``t_eval=[0, t_final]`` (no output grid: the metrics-only mode of the sweeps).  Method
        'events' only.
    controller : TabulatedInput, optional
        A measured torque record that drives every run open loop in place of the loop's FL
        controller (the loop then gives the plant and friction only): many parameter sets, one
        record, as a fit's Jacobian needs.  Method 'events' only.

    Returns
    -------
    BatchResult
        Arrays with the run index first: ``x`` (N, 4, len(t)), ``outputs``, ``status``,
        ``switch_count``, ``final_error`` [rad].

    Raises
    ------
    GtsctlInputError
        Inconsistent shapes, bad values or options.
    GtsctlNumericalError
        A run failed and ``on_error='raise'``, or numba is missing.

    See Also
    --------
    sample_params : parameter sets for a Monte Carlo study.
    gtsctl.sweep.run.run_sweep : sweeps from a TOML spec, resumable, on a pool or Dask.

    Examples
    --------
    >>> loop = FastClosedLoop("hybrid4")
    >>> batch = run_batch(loop, x0=[[2, 0.5, 10, 1], [2, 0, 10, 0]])   # the paper's x0, and at rest at r
    >>> batch.status.tolist(), batch.switch_count.tolist()               # hybrid4 paper run: 4 switches
    ([0, 0], [4, 0])
    >>> [round(float(v), 6) for v in batch.theta_l[:, -1]]   # README: 1.998579; at rest on r it stays
    [1.998579, 2.0]
    """
    instance("loop", loop, FastClosedLoop)
    choice("design", design, DESIGN_MODES)
    choice("on_error", on_error, ("raise", "record"))
    from gtsctl.simulation import exact

    choice("engine", engine, ENGINES)
    if params is not None:
        _rows(params, "params")
    if executor is not None and not callable(getattr(executor, "map", None)):
        raise GtsctlTypeError(f"executor = {executor!r:.60} must have a .map() (got {type(executor).__name__})")
    if dense_metrics and engine != "events":
        raise GtsctlInputError("dense_metrics=True needs engine='events' (the state-decided path has no dense "
                               "solution to read)")
    table = None
    if controller is not None:
        from gtsctl.simulation.tabulated import TabulatedInput

        instance("controller", controller, TabulatedInput)
        if engine != "events" or dense_metrics:
            raise GtsctlInputError("controller=TabulatedInput needs engine='events' (the sample instants are events) "
                                   "and no dense_metrics (they judge the FL loop's reference step)")
    if engine == "ivp":
        exact.warn_state_decided(loop.plant, loop.friction, f"run_batch(FastClosedLoop(plant={loop.plant!r}))")
    max_steps = fastpath.steps_of(max_nfev)  # the kernels count step attempts
    fastpath.check_tolerances(rtol, atol, max_steps)
    t_eval = fastpath.run_output_times(t_final, t_eval, "run_batch(loop, x0, r, t_final, *, t_eval=...)")
    if controller is not None:
        table = controller.table(float(t_eval[0]))

    x0_arr, r_arr = _numbers(x0, "x0"), _numbers(r, "r")
    if params is not None:
        n = len(params)
    elif x0_arr.ndim == 2:
        n = x0_arr.shape[0]
    elif r_arr.ndim == 1:
        n = r_arr.shape[0]
    else:
        n = 1
    if n < 1:
        raise GtsctlInputError("the batch is empty: give at least one parameter set, initial state or reference")
    plant_rows = _rows(params, "params") if params is not None else np.tile(np.asarray(loop.params.vector()), (n, 1))
    design_rows = plant_rows if design == "matched" else np.tile(np.asarray(loop.design_params.vector()), (n, 1))
    x0_rows = _broadcast(x0_arr, n, 4, "x0")
    r_rows = _broadcast(r_arr, n, None, "r")

    if chunksize is None:
        workers = getattr(executor, "_max_workers", None) or 2
        chunksize = SERIAL_CHUNK if executor is None else max(1, min(MAX_CHUNK, math.ceil(n / (4 * workers))))
    integer("chunksize", chunksize, minimum=1)
    tasks = [BatchTask(loop=loop, x0=x0_rows[s], plant_rows=plant_rows[s], design_rows=design_rows[s], r=r_rows[s],
                       t=t_eval, rtol=float(rtol), atol=float(atol), max_steps=int(max_steps), first_index=s.start,
                       engine=engine, dense_metrics=bool(dense_metrics), table=table)
             for s in _chunks(n, int(chunksize))]
    if executor is None:
        chunks = [run_chunk(task) for task in tasks]
    else:
        chunks = list(executor.map(run_chunk, tasks))
    chunks.sort(key=lambda c: c.first_index)

    X = np.concatenate([c.x for c in chunks])
    OUT = np.concatenate([c.out for c in chunks])
    stats = np.concatenate([c.stats for c in chunks])
    t_stop = np.concatenate([c.t_stop for c in chunks])
    status = stats[:, 0].astype(int)
    why = exact.exact_failure_message  # one set of status codes, one wording, for both engines
    from gtsctl.simulation.hybrid.trouble import loop_stiffness_problem

    span = float(t_eval[-1] - t_eval[0])

    limits = None  # the chatter rule a record's run had (its sample instants widen the burst)
    if table is not None and engine == "events":
        limits = controller.event_limits(exact.MAX_EVENT_RATE, exact.EVENT_BURST, float(t_eval[0]))

    def reason(i: int) -> str:  # a stiffness too fast for the time axis is named as such (issue 21)
        stiff = loop_stiffness_problem(loop.plant, ParamVector(*plant_rows[i]), ParamVector(*design_rows[i]), span)
        return stiff or why(int(status[i]), float(t_stop[i]), rtol, atol, max_steps, event_limits=limits)

    messages = tuple(f"run {i}: " + reason(int(i)) for i in np.flatnonzero(status))
    if messages and on_error == "raise":
        more = f" (and {len(messages) - 1} more failed runs)" if len(messages) > 1 else ""
        raise GtsctlNumericalError(messages[0] + more)
    dense = None
    if dense_metrics:
        D = np.concatenate([c.dense for c in chunks])
        dense = {"peak_torque": D[:, 0], "peak_time": D[:, 1], "settling_time": D[:, 2]}
    outputs = {name: OUT[:, j, :] for j, name in enumerate(OUTPUT_NAMES)}
    outputs["fl_status"] = outputs["fl_status"].astype(int)
    outputs["mode"] = outputs["mode"].astype(int)
    return BatchResult(t=t_eval.copy(), x=X, outputs=outputs, status=status, messages=messages,
                       nfev=stats[:, 1].copy(), r=r_rows.copy(), plant_rows=plant_rows.copy(),
                       switch_count=stats[:, 2].copy() if engine == "events" else None,
                       event_count=stats[:, 4].copy() if engine == "events" else None, loop=loop,
                       dense_metrics=dense)

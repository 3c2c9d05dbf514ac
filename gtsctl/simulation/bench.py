"""Benchmark of the paper's closed-loop scenario: fast path vs python-control, side by side.

Longer than 500 lines: the numpydoc sections and examples of its public names and the
result's table and JSON forms (the code, without docstrings, comments and blank lines, is under 380
lines).

Scenario (section 5 of the paper): Table 1, smooth plant closed by the FL law with all
four outer-loop poles at -3 (eq. 31), x0 = [2, 0.5, 10, 1], r = 2, 10 s, output every
10 ms.  Three ways to simulate it are timed in one process, each the median of
``repeat`` runs after one untimed warm-up:

* ``baseline``: ``control.input_output_response`` on the python-control interconnect
  (:func:`gtsctl.systems.closed_loop.build_closed_loop`), scipy RK45.
* ``fast``: :class:`gtsctl.simulation.fastpath.FastClosedLoop` (``engine='ivp'``), the model
  kernels as a one-mode declaration on the compiled event engine (its RK45: same method, same
  tolerances).
* ``reference``: an INDEPENDENT REFERENCE -- the closed-loop equations of the smooth
  plant written out by hand (:mod:`gtsctl.simulation.bench_reference`, the one place in gtsctl
  where they are re-typed, on purpose), declared the same way and run by the same compiled
  engine.  ``fast / reference``
  is the price of compiling the shared kernels instead of hand code (target: < 2).

The entry points against the event engine they run on (issue 18), the paper's scenario on
:data:`ENTRY_PLANT` (hybrid4), the same tolerances and grid, warm, interleaved (the order
rotated each round):

* ``engine``: :func:`~gtsctl.simulation.events.simulate_events` on the compiled back end,
  the engine's own run (``gtsctl bench --plant hybrid4``: ``events_fast_s``);
* ``simulate``: :func:`gtsctl.simulate` (engine 'events': the run on the grid, then the same
  run sampled inside every step for the metrics, and the result);
* ``fastclosedloop``: :meth:`FastClosedLoop.simulate` (event-exact, one engine call).

``simulate_over_engine`` (goal <= 3) and ``fastclosedloop_over_engine`` (goal <= 1.5) are
the ratios of the medians of that one measurement.

:func:`_measure_startup` (``run_bench(startup=True)``, ``gtsctl bench --cold``) times the compile latency in fresh processes (empty numba cache,
then the warm disk cache).  The integrator alternatives of ``docs/fastpath.md`` (scipy with a
compiled RHS, CyRK, SUNDIALS CVODE through scikit-sundae) are timed by
``benchmarks/candidates.py`` in a checkout; they are not part of the library.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Callable

import numpy as np

from gtsctl.simulation import fastpath
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError, MissingDependencyError
from gtsctl.simulation.bench_reference import reference_kernels
from gtsctl.simulation.fastpath import FastClosedLoop
from gtsctl.models.scenario import PAPER_REFERENCE as PAPER_R
from gtsctl.models.scenario import PAPER_T_FINAL, PAPER_X0

__all__ = [
    "ENTRY_PLANT",
    "BENCH_RTOL",
    "BENCH_ATOL",
    "BENCH_POINTS",
    "BENCH_BATCH",
    "MIN_REPEAT",
    "BenchResult",
    "reference_kernels",
    "run_bench",
    "machine_info",
]
# _measure_startup (two fresh processes, one of which compiles for minutes) is reached through
# run_bench(startup=True) and ``gtsctl bench --cold``; only the package calls it.

BENCH_RTOL = 1e-8
"""rtol of the benchmark, both sides."""
BENCH_ATOL = 1e-10
"""atol of the benchmark, both sides."""
BENCH_POINTS = 1001
"""Output grid of the benchmark: 0..10 s every 10 ms."""
MIN_REPEAT = 5
BENCH_BATCH = 50
"""Runs in the benchmark's Monte Carlo batch."""
BENCH_SEED = 20261213
ENTRY_PLANT = "hybrid4"
"""Plant of the entry-point measurement (``simulate()`` and ``FastClosedLoop`` against the engine)."""


# --------------------------------------------------------------------------------------
# the benchmark
# --------------------------------------------------------------------------------------
def machine_info() -> dict:
    """Platform, CPU model and count, and the versions that matter for the timings.

    Returns
    -------
    dict
        ``platform``, ``cpu`` (model name from /proc/cpuinfo where there is one),
        ``cpu_count``, and the versions of ``python``, ``numba`` (None if missing),
        ``control``, ``numpy``, ``scipy``.

    See Also
    --------
    run_bench : records it with every benchmark (``BenchResult.machine``).

    Examples
    --------
    >>> import numpy as np
    >>> info = machine_info()
    >>> sorted(info)
    ['control', 'cpu', 'cpu_count', 'numba', 'numpy', 'platform', 'python', 'scipy']
    >>> info["numpy"] == np.__version__, info["cpu_count"] >= 1
    (True, True)
    """
    import control
    import scipy

    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        import numba

        numba_version = numba.__version__
    except ImportError:
        numba_version = None
    return {
        "platform": platform.platform(),
        "cpu": cpu,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numba": numba_version,
        "control": control.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
    }


@dataclasses.dataclass(frozen=True, repr=False)
class BenchResult:
    """Timings of :func:`run_bench` [s] (medians) and the deviations between the trajectories.

    Attributes
    ----------
    baseline_s, fast_s, reference_s : float
        Median times [s] of ``control.input_output_response``, the fast path and the
        hand-written compiled reference.
    max_abs_diff, reference_max_abs_diff : float
        max |theta_l,fast - theta_l,baseline| and the same against the reference [rad].
    first_call_s : float
        The fast path's first call in the process [s]; ``first_call_source`` says from where
        (compile or disk cache).
    repeat : int
    rtol, atol : float
    n_points, nfev_fast : int
    backend : str
    machine : dict
        :func:`machine_info`.
    batch_n : int
        Runs of the batch measurement (0: none); ``batch_per_run_s`` and
        ``batch_single_per_run_s`` [s] per run in one batch and one by one.
    startup : dict or None
        ``run_bench(startup=True)``: the compile latency in fresh processes (cold and cached).
    baseline_runs, fast_runs, reference_runs : tuple of float
        Every timed run [s].
    entry_plant : str
        Plant of the entry-point measurement (:data:`ENTRY_PLANT`; '' when not measured).
    engine_s, simulate_s, fastclosedloop_s : float
        Medians [s] of the event engine's own run, ``simulate()`` and
        ``FastClosedLoop.simulate()`` on ``entry_plant``, measured together (NaN: not measured).
    engine_runs, simulate_runs, fastclosedloop_runs : tuple of float
        Every timed run of the three [s].

    See Also
    --------
    run_bench : makes it.

    Examples
    --------
    >>> res = BenchResult(baseline_s=0.5, fast_s=2e-4, reference_s=1e-4, max_abs_diff=2e-15,
    ...                   reference_max_abs_diff=3e-15, first_call_s=0.3, first_call_source="disk cache",
    ...                   repeat=9, rtol=1e-8, atol=1e-10, n_points=1001, nfev_fast=986, backend="numba",
    ...                   machine={})
    >>> res.ratio, res.reference_ratio              # 0.5 / 2e-4, 2e-4 / 1e-4
    (2500.0, 2.0)
    >>> import dataclasses
    >>> res = dataclasses.replace(res, entry_plant="hybrid4", engine_s=2e-3, simulate_s=5e-3, fastclosedloop_s=2.4e-3)
    >>> res.simulate_over_engine, round(res.fastclosedloop_over_engine, 6)   # 5e-3 / 2e-3, 2.4e-3 / 2e-3
    (2.5, 1.2)
    """

    baseline_s: float
    fast_s: float
    reference_s: float
    max_abs_diff: float
    reference_max_abs_diff: float
    first_call_s: float
    first_call_source: str
    repeat: int
    rtol: float
    atol: float
    n_points: int
    nfev_fast: int
    backend: str
    machine: dict
    batch_n: int = 0
    batch_per_run_s: float = math.nan
    batch_single_per_run_s: float = math.nan
    startup: dict | None = None
    baseline_runs: tuple = ()
    fast_runs: tuple = ()
    reference_runs: tuple = ()
    entry_plant: str = ""
    engine_s: float = math.nan
    simulate_s: float = math.nan
    fastclosedloop_s: float = math.nan
    engine_runs: tuple = ()
    simulate_runs: tuple = ()
    fastclosedloop_runs: tuple = ()

    @property
    def ratio(self) -> float:
        """baseline / fast: how many times faster the fast path is."""
        return self.baseline_s / self.fast_s

    @property
    def reference_ratio(self) -> float:
        """fast / reference: the cost of the shared kernels vs hand-written code (target < 2)."""
        return self.fast_s / self.reference_s

    @property
    def simulate_over_engine(self) -> float:
        """simulate / engine: what ``simulate()`` costs in runs of the engine it calls (goal <= 3)."""
        return self.simulate_s / self.engine_s

    @property
    def fastclosedloop_over_engine(self) -> float:
        """fastclosedloop / engine: the same for ``FastClosedLoop.simulate()`` (goal <= 1.5)."""
        return self.fastclosedloop_s / self.engine_s

    def to_dict(self) -> dict:
        """JSON-ready dict (``gtsctl bench --json``)."""
        d = {
            "baseline_s": self.baseline_s,
            "fast_s": self.fast_s,
            "ratio": self.ratio,
            "max_abs_diff": self.max_abs_diff,
            "reference_s": self.reference_s,
            "reference_ratio": self.reference_ratio,
            "reference_max_abs_diff": self.reference_max_abs_diff,
            "warm_call_s": self.fast_s,
            "first_call_s": self.first_call_s,
            "first_call_source": self.first_call_source,
            "cold_compile_s": None,
            "cached_compile_s": None,
            "batch_n": self.batch_n,
            "batch_per_run_s": self.batch_per_run_s if self.batch_n else None,
            "batch_single_per_run_s": self.batch_single_per_run_s if self.batch_n else None,
            "batch_vs_single": self.batch_per_run_s / self.batch_single_per_run_s if self.batch_n else None,
            "repeat": self.repeat,
            "rtol": self.rtol,
            "atol": self.atol,
            "n_points": self.n_points,
            "nfev_fast": self.nfev_fast,
            "backend": self.backend,
            "scenario": {"plant": "smooth", "params": "table1", "poles": [-3.0] * 4, "x0": list(PAPER_X0),
                         "r": PAPER_R, "t_final": PAPER_T_FINAL},
            "machine": self.machine,
            "runs": {"baseline_s": list(self.baseline_runs), "fast_s": list(self.fast_runs),
                     "reference_s": list(self.reference_runs)},
        }
        if self.entry_plant:
            d.update({"entry_plant": self.entry_plant, "engine_s": self.engine_s, "simulate_s": self.simulate_s,
                      "fastclosedloop_s": self.fastclosedloop_s, "simulate_over_engine": self.simulate_over_engine,
                      "fastclosedloop_over_engine": self.fastclosedloop_over_engine})
            d["runs"].update({"engine_s": list(self.engine_runs), "simulate_s": list(self.simulate_runs),
                              "fastclosedloop_s": list(self.fastclosedloop_runs)})
        if self.startup:
            d["cold_compile_s"] = self.startup["cold"]["first_call_s"]
            d["cached_compile_s"] = self.startup["cached"]["first_call_s"]
            d["startup"] = self.startup
        return d

    def table(self) -> str:
        """The figures as a Markdown table (for the README)."""
        rows = [
            ("`control.input_output_response` (interconnect)", self.baseline_s, "1"),
            ("fast path, warm (compiled kernels + compiled RK45)", self.fast_s, f"{self.ratio:.0f}x faster"),
            ("hand-written compiled reference (same RK45)", self.reference_s,
             f"fast/reference = {self.reference_ratio:.2f}"),
        ]
        lines = ["| way to simulate | median time | |", "|---|---|---|"]
        lines += [f"| {name} | {_fmt_s(t)} | {note} |" for name, t, note in rows]
        lines.append(f"| fast path, first call in this process ({self.first_call_source}) | "
                     f"{_fmt_s(self.first_call_s)} | |")
        if self.batch_n:
            lines.append(f"| batch of {self.batch_n} Monte Carlo runs (J_l, gap), one `run_batch` call, per run | "
                         f"{_fmt_s(self.batch_per_run_s)} | "
                         f"{self.batch_per_run_s / self.batch_single_per_run_s:.2f} x one-by-one |")
            lines.append(f"| the same {self.batch_n} runs, one `simulate()` call each, per run | "
                         f"{_fmt_s(self.batch_single_per_run_s)} | |")
        if self.entry_plant:
            lines.append(f"| {self.entry_plant}: the event engine's own run (`simulate_events`, compiled) | "
                         f"{_fmt_s(self.engine_s)} | 1 |")
            lines.append(f"| {self.entry_plant}: `gtsctl.simulate()` (run, metric run, result), warm | "
                         f"{_fmt_s(self.simulate_s)} | {self.simulate_over_engine:.2f} x engine (goal <= 3) |")
            lines.append(f"| {self.entry_plant}: `FastClosedLoop.simulate()`, warm | {_fmt_s(self.fastclosedloop_s)} | "
                         f"{self.fastclosedloop_over_engine:.2f} x engine (goal <= 1.5) |")
        if self.startup:
            lines.append(f"| fast path, first call, fresh process, empty cache (compile) | "
                         f"{_fmt_s(self.startup['cold']['first_call_s'])} | |")
            lines.append(f"| fast path, first call, fresh process, warm disk cache | "
                         f"{_fmt_s(self.startup['cached']['first_call_s'])} | |")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        from gtsctl.reprs import html_summary

        rows = {"input_output_response": _fmt_s(self.baseline_s),
                "fast path (warm)": f"{_fmt_s(self.fast_s)}: {self.ratio:.0f}x faster, max |dtheta_l| "
                                    f"{self.max_abs_diff:.1e} rad",
                "hand-written reference": f"{_fmt_s(self.reference_s)}: fast/reference = {self.reference_ratio:.2f}",
                "first call": f"{_fmt_s(self.first_call_s)} ({self.first_call_source})",
                "settings": f"median of {self.repeat}, rtol {self.rtol:g}, atol {self.atol:g}, "
                            f"{self.n_points} points, {self.backend}"}
        if self.batch_n:
            rows["batch"] = (f"{self.batch_n} runs, {_fmt_s(self.batch_per_run_s)} per run "
                             f"({self.batch_per_run_s / self.batch_single_per_run_s:.2f} x one-by-one)")
        if self.entry_plant:
            rows[f"entry points ({self.entry_plant})"] = (
                f"engine {_fmt_s(self.engine_s)}; simulate() {self.simulate_over_engine:.2f} x, "
                f"FastClosedLoop {self.fastclosedloop_over_engine:.2f} x the engine")
        m = self.machine or {}
        rows["machine"] = f"{m.get('cpu', '?')}, {m.get('cpu_count', '?')} cpus, python {m.get('python', '?')}"
        return html_summary("Benchmark (paper scenario)", rows)

    def __repr__(self) -> str:
        return (f"BenchResult(baseline={_fmt_s(self.baseline_s)}, fast={_fmt_s(self.fast_s)}, "
                f"ratio={self.ratio:.0f}, max_abs_diff={self.max_abs_diff:.1e} rad, "
                f"reference={_fmt_s(self.reference_s)}, fast/reference={self.reference_ratio:.2f})")

    def plot(self, ax=None):
        """Bar chart of the three median times (log scale); returns the axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        names = ["input_output_response", "fast path", "hand-written ref."]
        ax.bar(names, [self.baseline_s, self.fast_s, self.reference_s])
        ax.set_yscale("log")
        ax.set_ylabel("median time [s]")
        return ax


def _fmt_s(t: float) -> str:
    if t >= 1.0:
        return f"{t:.2f} s"
    if t >= 1e-3:
        return f"{t * 1e3:.1f} ms"
    return f"{t * 1e6:.0f} us"


def _timed(fn: Callable) -> tuple[float, object]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def run_bench(repeat: int = MIN_REPEAT, rtol: float = BENCH_RTOL, atol: float = BENCH_ATOL,
              n_points: int = BENCH_POINTS, batch: int = BENCH_BATCH, startup: bool = False,
              entry_points: bool = True) -> BenchResult:
    """Time the paper's scenario three ways, in this process; medians of ``repeat`` runs.

    Parameters
    ----------
    repeat : int
        Timed runs of each way (>= 5), after one untimed warm-up each.
    rtol, atol : float
        Tolerances, the same for every way.
    n_points : int
        Output grid on [0, 10] s.
    batch : int
        Also time a batch of this many Monte Carlo runs (J_l and both half-gaps drawn
        uniformly within +-20 % / [0.5, 2] x of Table 1; controller on Table 1); 0 skips.
    startup : bool
        Also time the compile latency in two fresh processes (``gtsctl bench --cold``): one
        with an empty numba cache, which compiles (minutes), one on the cache it left.
    entry_points : bool
        Also time ``simulate()`` and ``FastClosedLoop.simulate()`` against the event engine's
        own run on :data:`ENTRY_PLANT` (see the module notes).

    Returns
    -------
    BenchResult
        Medians [s], the ratios, the deviations between the trajectories [rad], the machine.

    Raises
    ------
    GtsctlInputError
        ``repeat < 5`` or bad tolerances.
    GtsctlNumericalError
        If a run fails.
    MissingDependencyError
        If numba is missing (the benchmark compiles both the fast path and the reference).

    See Also
    --------
    gtsctl.simulation.bench_events.run_events_bench : the event engine's benchmark.
    reference_kernels : the hand-written yardstick.

    Examples
    --------
    The smallest real run (11 output points, loose tolerances, no batch); what it shows is
    structure, not speed: the three ways simulate the same loop, so their trajectories agree
    to about the tolerance, and the fast path and the yardstick share one integrator, so
    they agree to rounding (``tests/test_fastpath.py``: 1e-11 rad at rtol 1e-8).

    >>> res = run_bench(repeat=5, rtol=1e-3, atol=1e-5, n_points=11, batch=0)
    >>> res.repeat, len(res.fast_runs), res.ratio > 0, res.reference_ratio > 0
    (5, 5, True, True)
    >>> bool(res.max_abs_diff < 1e-3), bool(res.reference_max_abs_diff < 1e-9)   # [rad]
    (True, True)
    >>> res.entry_plant, len(res.simulate_runs), res.simulate_over_engine == res.simulate_s / res.engine_s
    ('hybrid4', 5, True)
    """
    import control as ct

    if int(repeat) != repeat or repeat < MIN_REPEAT:
        raise GtsctlInputError(f"repeat = {repeat!r} must be an integer >= {MIN_REPEAT}")
    if int(n_points) != n_points or n_points < 2:
        raise GtsctlInputError(f"n_points = {n_points!r} must be an integer >= 2")
    if not fastpath.numba_available():
        raise MissingDependencyError("gtsctl bench times the numba-compiled fast path and needs numba: "
                                     "pip install 'gtsctl[fast]'")
    loop = FastClosedLoop()
    t_eval = np.linspace(0.0, PAPER_T_FINAL, int(n_points))
    x0 = np.array(PAPER_X0, dtype=float)
    sys_ = loop.system()
    c = loop.config(PAPER_R)
    p = loop.params.vector()

    hits0, misses0 = _cache_counts()
    first_call_s, first = _timed(lambda: loop.simulate(x0, PAPER_R, t_eval=t_eval, rtol=rtol, atol=atol, engine="ivp"))
    hits1, misses1 = _cache_counts()
    if misses1 > misses0:
        source = "compiled"
    elif hits1 > hits0:
        source = "disk cache"
    else:
        source = "already compiled in this process"
    ref = reference_kernels()

    def baseline():
        return ct.input_output_response(sys_, t_eval, PAPER_R, x0, solve_ivp_kwargs={"rtol": rtol, "atol": atol})

    def fast():
        return loop.simulate(x0, PAPER_R, t_eval=t_eval, rtol=rtol, atol=atol, engine="ivp")

    def reference():
        Y, out, status = ref.simulate(x0, t_eval, p, c, float(rtol), float(atol), fastpath.DEFAULT_MAX_STEPS)
        if status != 0:
            raise GtsctlNumericalError(f"hand-written reference failed with status {status}")
        return Y

    # untimed warm-up of each (compiles the reference, warms caches); then the baseline
    # runs, then fast and reference alternating (ABBA), so neither always runs right after
    # the other or after the cache-flushing baseline
    resp, fres, Yref = baseline(), fast(), reference()
    tb, tf, tr = [], [], []
    for _ in range(int(repeat)):
        t, resp = _timed(baseline)
        tb.append(t)
    for i in range(int(repeat)):
        for which in ((fast, reference) if i % 2 == 0 else (reference, fast)):
            t, out = _timed(which)
            if which is fast:
                tf.append(t)
                fres = out
            else:
                tr.append(t)
                Yref = out
    batch_per_run = single_per_run = math.nan
    if batch:
        batch_per_run, single_per_run = _time_batch(loop, int(batch), t_eval, rtol, atol, int(repeat))
    entry = _time_entry_points(t_eval, float(rtol), float(atol), int(repeat)) if entry_points else {}
    theta_base = np.asarray(resp.outputs[list(resp.output_labels).index("theta_l")])
    max_diff = float(np.max(np.abs(fres.theta_l - theta_base)))
    ref_diff = float(np.max(np.abs(fres.theta_l - Yref[0])))
    return BenchResult(
        baseline_s=statistics.median(tb), fast_s=statistics.median(tf), reference_s=statistics.median(tr),
        max_abs_diff=max_diff, reference_max_abs_diff=ref_diff, first_call_s=first_call_s,
        first_call_source=source, repeat=int(repeat), rtol=float(rtol), atol=float(atol),
        n_points=int(n_points), nfev_fast=int(fres.nfev), backend=first.backend, machine=machine_info(),
        batch_n=int(batch), batch_per_run_s=batch_per_run, batch_single_per_run_s=single_per_run, startup=_measure_startup() if startup else None,
        baseline_runs=tuple(tb), fast_runs=tuple(tf), reference_runs=tuple(tr), **entry,
    )


def _time_entry_points(t_eval, rtol: float, atol: float, repeat: int) -> dict:
    """BenchResult fields of the entry points against the engine on ENTRY_PLANT: one untimed warm-up
    each, then ``repeat`` rounds of the three, the order rotated each round."""
    from gtsctl.models.scenario import PAPER_POLES
    from gtsctl.params import TABLE1
    from gtsctl.simulation.events import fl_feedback, simulate_events
    from gtsctl.simulation.simulator import SolverOptions, simulate

    x0 = np.array(PAPER_X0, dtype=float)
    law = fl_feedback(PAPER_POLES, PAPER_R, params=TABLE1)
    loop = FastClosedLoop(plant=ENTRY_PLANT)
    solver = SolverOptions(rtol=rtol, atol=atol)  # RK45, simulate()'s integrator and the compiled engine's
    n = int(t_eval.size)

    def engine():
        return simulate_events(ENTRY_PLANT, law, x0, PAPER_T_FINAL, params=TABLE1, t_eval=t_eval, method="RK45", rtol=rtol,
                               atol=atol, backend="numba")

    def simulate_():
        return simulate(plant=ENTRY_PLANT, t_eval=n, solver=solver)

    def fastclosedloop():
        return loop.simulate(x0, PAPER_R, t_eval=t_eval, rtol=rtol, atol=atol)

    ways = [("engine", engine), ("simulate", simulate_), ("fastclosedloop", fastclosedloop)]
    outs = {name: fn() for name, fn in ways}  # warm-up (compiles or loads the engine)
    if not (np.array_equal(outs["simulate"].t, outs["engine"].t) and np.array_equal(outs["fastclosedloop"].t,
                                                                                  outs["engine"].t)):
        raise GtsctlNumericalError("entry-point benchmark: the three ways did not sample the same grid")
    times: dict = {name: [] for name, _ in ways}
    for i in range(repeat):
        for name, fn in ways[i % 3:] + ways[:i % 3]:
            times[name].append(_timed(fn)[0])
    fields = {"entry_plant": ENTRY_PLANT}
    for name, _ in ways:
        fields[f"{name}_s"] = statistics.median(times[name])
        fields[f"{name}_runs"] = tuple(times[name])
    return fields


def _time_batch(loop: FastClosedLoop, n: int, t_eval, rtol: float, atol: float, repeat: int) -> tuple[float, float]:
    """Median time per run [s] of a seeded Monte Carlo batch over J_l and the gap: in one
    :func:`~gtsctl.simulation.batch.run_batch` call, and the same runs one ``simulate()`` call each."""
    from gtsctl.simulation.batch import run_batch, sample_params

    base = loop.params
    plants = sample_params(base, n, np.random.default_rng(BENCH_SEED), J_l=(0.8 * base.J_l, 1.2 * base.J_l),
                           alpha_r=(0.5 * base.alpha_r, 2.0 * base.alpha_r),
                           alpha_l=(0.5 * base.alpha_l, 2.0 * base.alpha_l))

    loops = [FastClosedLoop(plant=loop.plant, params=prm, design_params=loop.design_params) for prm in plants]
    x0 = np.array(PAPER_X0, dtype=float)

    def batch():
        return run_batch(loop, params=plants, t_eval=t_eval, rtol=rtol, atol=atol, engine="ivp")

    def one_by_one():
        return [lp.simulate(x0, PAPER_R, t_eval=t_eval, rtol=rtol, atol=atol, engine="ivp") for lp in loops]

    batch(), one_by_one()
    tb, ts = [], []
    for _ in range(repeat):
        tb.append(_timed(batch)[0])
        ts.append(_timed(one_by_one)[0])
    return statistics.median(tb) / n, statistics.median(ts) / n


def _cache_counts() -> tuple[int, int]:
    """(disk-cache hits, misses) of the fast path's compiled roots so far (misses = compiles)."""
    from gtsctl.simulation.hybrid.compiled import compile_model
    from gtsctl.simulation.hybrid.state_decided import STATE_DECIDED

    K = compile_model(STATE_DECIDED)
    stats = [d.stats for d in (K.run, K.many)]
    return (sum(sum(s.cache_hits.values()) for s in stats), sum(sum(s.cache_misses.values()) for s in stats))


_STARTUP_SCRIPT = r"""
import json, time
t0 = time.perf_counter()
from gtsctl.simulation import fastpath
from gtsctl.simulation.hybrid.compiled import compile_model
from gtsctl.simulation.hybrid.state_decided import STATE_DECIDED
t1 = time.perf_counter()
loop = fastpath.FastClosedLoop()
loop.simulate(engine="ivp")
t2 = time.perf_counter()
loop.simulate(engine="ivp")
t3 = time.perf_counter()
K = compile_model(STATE_DECIDED)
stats = [d.stats for d in (K.run, K.many)]
print(json.dumps({"import_s": t1 - t0, "first_call_s": t2 - t1, "warm_call_s": t3 - t2,
                  "cache_hits": sum(sum(s.cache_hits.values()) for s in stats),
                  "cache_misses": sum(sum(s.cache_misses.values()) for s in stats)}))
"""


def _measure_startup(cache_dir: str | None = None) -> dict:
    """Compile latency of the fast path in two fresh Python processes.

    ``cold``: an empty numba cache (``NUMBA_CACHE_DIR`` set to a new folder), so the
    first call compiles; ``cached``: a second process on the same folder, so the first
    call loads the compiled code from disk.  Each reports ``import_s`` (importing
    gtsctl.simulation.fastpath), ``first_call_s`` (first ``simulate()``), ``warm_call_s`` and the
    numba ``cache_hits`` / ``cache_misses`` (a miss is a compilation).
    """
    own = cache_dir is None
    tmp = tempfile.TemporaryDirectory(prefix="gtsctl-numba-") if own else None
    folder = tmp.name if own else cache_dir
    env = dict(os.environ, NUMBA_CACHE_DIR=folder)
    out = {}
    try:
        for label in ("cold", "cached"):
            proc = subprocess.run([sys.executable, "-c", _STARTUP_SCRIPT], env=env, capture_output=True,
                                  text=True, timeout=600)
            if proc.returncode != 0:
                last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
                raise GtsctlNumericalError(f"startup measurement ({label}) failed: {last}")
            out[label] = json.loads(proc.stdout.strip().splitlines()[-1])
    finally:
        if tmp is not None:
            tmp.cleanup()
    return out

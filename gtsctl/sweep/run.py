"""Run a sweep: chunks to a local process pool (default) or a Dask cluster, results to a folder.

Longer than 500 lines: the numpydoc sections and examples of its public names (the code
is under 420 lines).

:func:`run_sweep` splits the points of a :class:`~gtsctl.sweep.spec.SweepSpec` into chunks,
maps :func:`gtsctl.sweep.studies.evaluate_chunk` over the chunks that are not written yet,
and writes each chunk's columns as it arrives (:class:`~gtsctl.sweep.store.SweepStore`):

* ``workers=1``: in this process, one chunk after the other;
* ``workers=N``: a :class:`concurrent.futures.ProcessPoolExecutor` of N processes (forked on
  Linux after the compiled kernels are loaded, so no worker compiles);
* ``dask=ADDRESS``: ``distributed.Client(ADDRESS).map(evaluate_chunk, chunks)``; the cluster
  schedules, gtsctl only collects (``pip install 'gtsctl[dask]'``).

Whatever the executor, a chunk is the same pure function of the same data, so the table
does not depend on it, nor on how often the sweep was interrupted and resumed.
"""

from __future__ import annotations

import concurrent.futures
import concurrent.futures.process
import dataclasses
import datetime
import math
import multiprocessing
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError, GtsctlTypeError, MissingDependencyError
from gtsctl.sweep.spec import SweepSpec, load_spec, parse_spec
from gtsctl.sweep.store import SweepStore, chunk_files, code_fingerprint, load_results, to_table
from gtsctl.sweep.studies import STATUS_INVALID, ChunkJob, column_dtypes, evaluate_chunk
from gtsctl.validation import integer

__all__ = ["run_sweep", "execute", "warm_up", "SweepRun", "default_chunk_size", "Progress", "PLAIN_INTERVAL",
           "MAX_WORKERS"]

PLAIN_INTERVAL = 2.0
"""Seconds between two plain progress lines when stderr is not a terminal."""
DASK_CONNECT_TIMEOUT = 10.0
"""Seconds to wait for a Dask scheduler to answer."""
MAX_WORKERS = 256
"""Most local worker processes (the CLI's ``--workers`` and :func:`run_sweep` alike)."""
CLOSED_LOOP_CHUNK = 64
"""Points per chunk of the closed-loop study: ~2 compiled calls of run_batch, ~0.05 s of work."""


def default_chunk_size(spec: SweepSpec) -> int:
    """Points per chunk: 64 for the closed loop; 8 predictions, or 1 simulation, for limit cycles.

    Parameters
    ----------
    spec : SweepSpec

    Returns
    -------
    int

    See Also
    --------
    run_sweep : its ``chunk_size`` default.

    Examples
    --------
    >>> from gtsctl.sweep.spec import parse_spec
    >>> spec = parse_spec({"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...                    "parameters": {"J_l_error": [-0.1, 0.1]}})
    >>> default_chunk_size(spec)
    64
    """
    if spec.kind == "closed-loop":
        return CLOSED_LOOP_CHUNK
    return 1 if spec.study["simulate"] else 8


@dataclasses.dataclass(repr=False)
class SweepRun:
    """A finished sweep: its table, the summary (also ``summary.json``) and its folder (None: in memory).

    Attributes
    ----------
    table : pandas.DataFrame or numpy structured array
        One row per point.
    summary : dict
        Points, failures, timing, executor.
    folder : Path or None
        Where it is stored.

    See Also
    --------
    execute : returns it.

    Examples
    --------
    >>> from gtsctl.sweep.spec import parse_spec
    >>> spec = parse_spec({"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...                    "parameters": {"J_l_error": [-0.1, 0.1]}})
    >>> run = execute(spec, progress=False, as_frame=False)
    >>> run.folder is None, run.summary["n_points"], run.summary["failed"]
    (True, 2, 0)
    """

    table: Any
    summary: dict
    folder: Path | None

    def _columns(self) -> list[str]:
        names = getattr(self.table, "columns", None)
        if names is None:
            names = getattr(getattr(self.table, "dtype", None), "names", None) or ()
        return [str(c) for c in names]

    def _cells(self) -> dict:
        s = self.summary
        cols = self._columns()
        shown = ", ".join(cols[:12]) + (f", ... ({len(cols)} columns)" if len(cols) > 12 else "")
        rate = s.get("points_per_s")
        return {"points": f"{s.get('n_points')} ({s.get('computed_now')} computed now, {s.get('resumed_from')} resumed)",
                "failed / invalid": f"{s.get('failed')} / {s.get('invalid')}",
                "time": f"{s.get('elapsed_s')} s" + ("" if rate is None else f", {rate} points/s"),
                "executor": f"{s.get('executor')}, {s.get('workers')} workers, chunks of {s.get('chunk_size')}",
                "columns": shown, "folder": "in memory" if self.folder is None else str(self.folder)}

    def __repr__(self) -> str:
        c = self._cells()
        return (f"SweepRun({c['points']}; failed/invalid {c['failed / invalid']}; {c['time']}; "
                f"{len(self._columns())} columns; {c['folder']})")

    def _repr_html_(self) -> str:
        from gtsctl.reprs import html_summary

        return html_summary("Sweep", self._cells())


class Progress:
    """Count, rate and ETA: a tqdm bar on a terminal, plain lines every :data:`PLAIN_INTERVAL` s otherwise.

    Parameters
    ----------
    total, initial : int
        Points in the sweep, and points already done (a resumed sweep).
    enabled : bool
    stream : file, default sys.stderr
    t0 : float, optional
        ``time.perf_counter()`` at the start of the work (default: now).

    See Also
    --------
    run_sweep : shows it with ``progress=True``.

    Examples
    --------
    >>> import io
    >>> stream = io.StringIO()
    >>> bar = Progress(total=4, enabled=True, stream=stream)
    >>> bar.update(4)
    >>> bar.close()
    >>> "4/4" in stream.getvalue()
    True
    """

    def __init__(self, total: int, initial: int = 0, enabled: bool = True, stream=None, desc: str = "sweep",
                 t0: float | None = None):
        self.total, self.n, self.initial, self.desc = total, initial, initial, desc
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.t0 = time.perf_counter() if t0 is None else t0
        self.last = -math.inf
        self.printed = None  # the count of the last plain line: close() does not print it again
        self.bar = None
        if enabled and getattr(self.stream, "isatty", lambda: False)():
            try:
                import tqdm
            except ImportError:
                pass
            else:
                tqdm.tqdm.monitor_interval = 0  # no monitor thread: the pool may fork after this
                self.bar = tqdm.tqdm(total=total, initial=initial, unit="pt", desc=desc, file=self.stream,
                                     smoothing=0.05, dynamic_ncols=True)

    def line(self, now: float | None = None) -> str:
        """``sweep: 320/10000 points (3.2 %), 1510 points/s, elapsed 0:00:01, ETA 0:00:06``."""
        elapsed = (time.perf_counter() if now is None else now) - self.t0
        rate = (self.n - self.initial) / elapsed if elapsed > 0 else math.nan
        eta = (self.total - self.n) / rate if rate > 0 else math.nan
        return (f"{self.desc}: {self.n}/{self.total} points ({100.0 * self.n / max(self.total, 1):.1f} %), "
                f"{rate:.0f} points/s, elapsed {_clock(elapsed)}, ETA {_clock(eta)}")

    def update(self, k: int) -> None:
        self.n += k
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.update(k)
            return
        now = time.perf_counter()
        if now - self.last >= PLAIN_INTERVAL:
            self.last = now
            self.printed = self.n
            print(self.line(now), file=self.stream, flush=True)

    def close(self) -> None:
        """End the bar; plain lines: the final count, unless the last line showed it already."""
        if self.bar is not None:
            self.bar.close()
        elif self.enabled and self.printed != self.n:
            self.printed = self.n
            print(self.line(), file=self.stream, flush=True)


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


def _as_spec(spec) -> SweepSpec:
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, (str, Path)):
        return load_spec(spec)
    if isinstance(spec, Mapping):
        return parse_spec(spec)
    raise GtsctlTypeError(f"spec = {spec!r:.60} must be a SweepSpec, a TOML file name or a dict "
                          f"(got {type(spec).__name__})")


def _jobs(spec: SweepSpec, chunk_size: int, skip: set[int]) -> Iterator[ChunkJob]:
    values = spec.points()
    for chunk, start in enumerate(range(0, spec.n_points, chunk_size)):
        if chunk in skip:
            continue
        stop = min(spec.n_points, start + chunk_size)
        yield ChunkJob(study=dict(spec.study), base=spec.base, metrics=spec.metrics, chunk=chunk, start=start,
                       values={k: np.ascontiguousarray(v[start:stop]) for k, v in values.items()})


class _DeferredInterrupt:
    """Within ``with``: the first Ctrl-C only sets ``.hit`` (the running chunk finishes and is
    written, then the loop stops); a second one interrupts at once.  A KeyboardInterrupt inside
    the compiled code would surface as a SystemError of numba's, not as an interruption."""

    def __init__(self):
        self.hit = False
        self.previous = None

    def _handler(self, signum, frame):
        self.hit = True
        signal.signal(signal.SIGINT, self.previous)

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
        return False


def warm_up(spec: SweepSpec) -> None:
    """Run the sweep's first point once (result discarded), so that whatever the batch path
    compiles -- the state-decided kernels or the event engine -- is compiled (or loaded from
    numba's disk cache) in this process before any worker starts.

    Parameters
    ----------
    spec : SweepSpec

    See Also
    --------
    execute : calls it before starting a pool.

    Examples
    --------
    >>> from gtsctl.sweep.spec import parse_spec
    >>> spec = parse_spec({"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...                    "parameters": {"J_l_error": [-0.1, 0.1]}})
    >>> warm_up(spec)        # compiles (or loads) the engine; returns nothing
    """
    job = next(_jobs(spec, 1, set()))
    evaluate_chunk(job)


def _ignore_sigint() -> None:  # pool workers: Ctrl-C is the parent's to handle
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_chunk(job: ChunkJob) -> tuple[int, dict]:
    return job.chunk, evaluate_chunk(job)


def _local(jobs: list[ChunkJob], workers: int) -> Iterator[tuple[int, dict]]:
    if workers == 1:
        for job in jobs:
            yield _run_chunk(job)
        return
    fork = sys.platform.startswith("linux") and threading.active_count() == 1
    ctx = multiprocessing.get_context("fork" if fork else "spawn")
    pool = concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_ignore_sigint)
    try:
        futures = [pool.submit(_run_chunk, job) for job in jobs]
        for fut in concurrent.futures.as_completed(futures):
            try:
                result = fut.result()
            except concurrent.futures.process.BrokenProcessPool:
                raise GtsctlNumericalError("a worker process died (killed, or out of memory); the chunks written "
                                           "so far are kept: run again with --resume") from None
            yield result
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _dask_client(dask: Any):
    """The client of ``dask`` (an address or a Client) and whether this function opened it.

    Called before anything is written: a missing dask.distributed or a scheduler that does
    not answer leaves no sweep folder behind."""
    try:
        import distributed
    except ImportError:
        raise MissingDependencyError(f"--dask {dask!r:.60} needs the package dask.distributed, which is not "
                                     "installed: pip install 'gtsctl[dask]' (or pip install distributed)") from None
    if isinstance(dask, distributed.Client):
        return dask, False
    try:
        return distributed.Client(dask, timeout=DASK_CONNECT_TIMEOUT, set_as_default=False), True
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise GtsctlInputError(f"--dask {dask!r}: cannot connect to a dask scheduler ({text})") from None


def _dask(jobs: list[ChunkJob], client) -> Iterator[tuple[int, dict]]:
    import distributed

    futures = client.map(_run_chunk, jobs, pure=False)
    for fut, result in distributed.as_completed(futures, loop=client.loop, with_results=True):
        yield result


def execute(spec, out: str | Path | None = None, *, workers: int = 1, dask: Any = None, resume: bool = False,
            progress: bool | None = None, chunk_size: int | None = None, as_frame: bool | None = None,
            stream=None) -> SweepRun:
    """Run a sweep; see :func:`run_sweep`.  Returns the table and the run's summary.

    Parameters
    ----------
    spec, out, workers, dask, resume, progress, chunk_size, as_frame
        As :func:`run_sweep`.
    stream : file, optional
        Where progress goes (default ``sys.stderr``).

    Returns
    -------
    SweepRun

    See Also
    --------
    run_sweep : the same, returning only the table.

    Examples
    --------
    >>> from gtsctl.sweep.spec import parse_spec
    >>> spec = parse_spec({"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...                    "parameters": {"J_l_error": [-0.1, 0.1]}})
    >>> run = execute(spec, progress=False, as_frame=False)
    >>> run.table["J_l_error"].tolist(), run.summary["computed_now"]
    ([-0.1, 0.1], 2)
    """
    spec = _as_spec(spec)
    workers = integer("workers", workers, minimum=1, maximum=MAX_WORKERS)
    if out is not None and not isinstance(out, (str, Path)):
        raise GtsctlTypeError(f"out = {out!r:.60} must be a folder path (got {type(out).__name__})")
    for name, flag in (("resume", resume), ("progress", progress), ("as_frame", as_frame)):
        if not (flag is None and name != "resume") and not isinstance(flag, (bool, np.bool_)):
            raise GtsctlTypeError(f"{name} = {flag!r:.60} must be True or False (got {type(flag).__name__})")
    if dask is not None and workers != 1:
        raise GtsctlInputError("--workers and --dask exclude each other: the Dask cluster has its own workers")
    if resume and out is None:
        raise GtsctlInputError("resume needs the output folder of the sweep (--out)")
    chunk_size = default_chunk_size(spec) if chunk_size is None else chunk_size
    chunk_size = integer("chunk_size", chunk_size, minimum=1)
    if spec.kind == "closed-loop":
        from gtsctl.simulation.compile import numba_available

        if not numba_available():
            raise MissingDependencyError("the closed-loop sweep runs the compiled batch path: pip install 'gtsctl[fast]'")
    client, owned = _dask_client(dask) if dask is not None else (None, False)  # before anything is written
    store = None
    try:
        from gtsctl import __version__

        columns = column_dtypes(spec.names, spec.metrics)
        manifest = {"spec": spec.canonical(), "digest": spec.digest, "n_points": spec.n_points,
                    "chunk_size": chunk_size, "columns": columns, "gtsctl": __version__, "code": code_fingerprint()}
        store = SweepStore(out, manifest, resume=resume) if out is not None else None
        if spec.kind == "closed-loop":
            warm_up(spec)  # once here: forked workers inherit the compiled code, others find the disk cache
        return _execute(spec, store, jobs=list(_jobs(spec, chunk_size, store.done() if store else set())),
                        columns=columns, workers=workers, dask=dask, client=client, progress=progress,
                        as_frame=as_frame, stream=stream, chunk_size=chunk_size, version=__version__)
    except BaseException as exc:
        if store is not None and not store.discard() and store.written_now and isinstance(exc, GtsctlInputError):
            raise GtsctlInputError(f"{exc}; the {store.written_now} chunk(s) written are kept in "
                                   f"{str(store.folder)!r}: make room, then run again with --resume") from None
        raise
    finally:
        if owned:
            client.close()


def _execute(spec: SweepSpec, store, *, jobs, columns, workers, dask, client, progress, as_frame, stream,
             chunk_size, version) -> SweepRun:
    """The run of :func:`execute` once the store exists: chunks to the executor, results to the store."""
    n_done = spec.n_points - sum(j.size for j in jobs)
    t0 = time.perf_counter()
    results = _dask(jobs, client) if client is not None else _local(jobs, workers)
    memory: dict[int, dict] = {}
    bar = None
    try:
        with _DeferredInterrupt() as interrupt:
            for chunk, cols in results:
                if bar is None:  # after the pool's first fork
                    bar = Progress(spec.n_points, n_done, enabled=progress is not False, stream=stream, t0=t0)
                if store is not None:
                    store.write_chunk(chunk, cols)
                else:
                    memory[chunk] = cols
                bar.update(int(cols["index"].size))
                if interrupt.hit:
                    raise KeyboardInterrupt
            if interrupt.hit:
                raise KeyboardInterrupt
    finally:
        results.close()
        if bar is not None:
            bar.close()
    elapsed = time.perf_counter() - t0
    if store is not None:
        table = load_results(store.folder, as_frame=as_frame)
        status = np.asarray(table["status"])
    else:
        merged = {k: np.concatenate([memory[c][k] for c in sorted(memory)]) for k, _ in columns}
        table = to_table(merged, as_frame)
        status = merged["status"]
    computed = spec.n_points - n_done
    summary = {
        "n_points": spec.n_points, "computed_now": computed, "resumed_from": n_done,
        "failed": int(np.count_nonzero((status != 0) & (status != STATUS_INVALID))),
        "invalid": int(np.count_nonzero(status == STATUS_INVALID)),
        "elapsed_s": round(elapsed, 4), "points_per_s": round(computed / elapsed, 1) if elapsed > 0 else None,
        "executor": f"dask {dask}" if isinstance(dask, str) else ("dask" if dask is not None else
                                                                   ("serial" if workers == 1 else "process pool")),
        "workers": workers, "chunk_size": chunk_size, "gtsctl": version,
        "finished": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    if store is not None:
        store.write_summary(summary)
    return SweepRun(table=table, summary=summary, folder=None if store is None else store.folder)


def run_sweep(spec, out: str | Path | None = None, *, workers: int = 1, dask: Any = None, resume: bool = False,
              progress: bool | None = None, chunk_size: int | None = None, as_frame: bool | None = None):
    """Run the sweep of ``spec`` and return its table, one row per point.

    Parameters
    ----------
    spec : SweepSpec, path or dict
        A spec (:func:`gtsctl.sweep.spec.load_spec` reads the TOML form).
    out : path, optional
        Folder for the results, written chunk by chunk (see :mod:`gtsctl.sweep.store`);
        None keeps them in memory only.
    workers : int
        Local processes (1: this process).
    dask : str or distributed.Client, optional
        Scheduler address (``tcp://host:8786``) or client of an existing Dask cluster.
    resume : bool
        Finish the sweep already in ``out`` (refused if its spec differs).
    progress : bool, optional
        Show progress on stderr (default yes).
    chunk_size : int, optional
        Points per chunk (default :func:`default_chunk_size`).
    as_frame : bool, optional
        None: a pandas DataFrame if pandas is installed, else a numpy structured array.

    Returns
    -------
    pandas.DataFrame or numpy structured array
        Columns ``index``, the parameters, the metrics, ``status``, ``reason``
        (:mod:`gtsctl.sweep.studies`).

    Raises
    ------
    GtsctlInputError
        A bad spec or option, a folder that holds another sweep, a Dask address that does not answer.
    MissingDependencyError
        numba (closed loop) or dask.distributed (``dask=``) missing.

    See Also
    --------
    gtsctl.sweep.spec.load_spec : the TOML spec.
    gtsctl.sweep.store.load_results : read a finished sweep's folder.

    Examples
    --------
    >>> spec = {"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...         "parameters": {"J_l_error": [-0.1, 0.1]}}
    >>> table = run_sweep(spec, progress=False, as_frame=False)
    >>> table["J_l_error"].tolist(), table["status"].tolist()
    ([-0.1, 0.1], [0, 0])
    """
    return execute(spec, out, workers=workers, dask=dask, resume=resume, progress=progress, chunk_size=chunk_size,
                   as_frame=as_frame).table


def written_points(folder: str | Path) -> int:
    """Points already written in a sweep folder (for messages after an interruption)."""
    from gtsctl.sweep.store import read_chunk

    return sum(int(read_chunk(p)["index"].size) for p in chunk_files(folder).values())

"""A compiled engine call that Ctrl-C stops at once, with a wall-clock budget and progress.

The compiled engine (:func:`gtsctl.simulation.hybrid.engine.engine_run`) runs without the
GIL (``nogil=True``) and reads a small control array ``ctl`` once per step; setting its
abort slot stops it at the next step.  :func:`call_interruptible` has two ways to set it:

* with a progress callback, the engine runs in a worker thread while the calling thread
  waits in short, interruptible joins: Ctrl-C (``KeyboardInterrupt`` in the calling main
  thread) sets the slot and is re-raised at once; the same loop enforces the budget and
  calls the progress callback (in the calling thread);
* without one (the common, short call: no thread hand-over, which costs milliseconds on a
  loaded machine), the engine runs in the calling thread; in the main thread the signal
  wakeup fd (:func:`signal.set_wakeup_fd`) is pointed for the duration of the call at a
  socket that a small watcher thread reads, and a SIGINT or SIGTERM byte there sets the slot.
  Python's own handler then runs as soon as the call returns (``KeyboardInterrupt``).  A
  wall-clock budget is then kept by one watchdog thread per process (:class:`_Watchdog`),
  which sleeps until the earliest deadline of the runs in flight and sets their abort slot;
  arming it costs a lock and a heap push, not a thread hand-over (``simulate()`` always has
  a budget, ``SolverOptions.max_wall_time``).

Either way no exception unwinds through compiled code, and the engine only computes arrays:
every write stays in the calling thread.

:func:`engine_limits` sets the budget and the progress callback for the engine calls made
inside a ``with`` block (a context variable), so front ends such as ``gtsctl simulate``
need no new arguments down the call chain.
"""

from __future__ import annotations

import atexit
import contextlib
import contextvars
import heapq
import itertools
import math
import os
import signal
import socket
import threading
import time

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.simulation.hybrid.engine import CTL_ABORT, CTL_NFEV, CTL_SIZE, CTL_T

__all__ = ["ABORT_INTERRUPT", "ABORT_WALL", "engine_limits", "current_limits", "new_control", "call_interruptible"]

ABORT_INTERRUPT, ABORT_WALL = 1.0, 2.0
"""Values of ``ctl[CTL_ABORT]``: why the caller stopped the engine (Ctrl-C, wall-clock budget)."""
POLL = 0.05
"""Seconds between the waiting thread's checks (interrupt latency, budget resolution)."""
STOP_WAIT = 2.0
"""Seconds the caller waits for the worker to stop after Ctrl-C before re-raising anyway."""

_LIMITS: contextvars.ContextVar = contextvars.ContextVar("gtsctl_engine_limits", default=(math.inf, None))


@contextlib.contextmanager
def engine_limits(max_wall_time: float = math.inf, progress=None):
    """Wall-clock budget [s] and progress callback for the compiled engine calls in this block.

    A context variable: every compiled engine call inside the ``with`` block (in this thread
    or task, however deep the call chain) runs under these limits; they are restored at the
    block's end.  A spent budget ends the run with status 'aborted' and the one-line message
    of :func:`~gtsctl.simulation.hybrid.gts.failure_message` (``simulate_events`` and
    ``simulate`` raise it as ``GtsctlNumericalError``).

    Parameters
    ----------
    max_wall_time : float
        Wall-clock budget of each engine call [s] (``inf``: none; compiling is not counted).
    progress : callable, optional
        ``progress(t, nfev, elapsed)``, called about twice a second from the calling thread
        with the simulated time reached [s], the evaluations used and the wall-clock time [s].

    Returns
    -------
    contextlib.AbstractContextManager
        The block's limits (:func:`current_limits` reads them).

    Raises
    ------
    GtsctlInputError
        If ``max_wall_time`` is not a number > 0.

    See Also
    --------
    call_interruptible : enforces them.
    gtsctl.simulation.simulator.SolverOptions : ``max_wall_time`` of ``simulate()``.

    Examples
    --------
    >>> with engine_limits(max_wall_time=5.0):
    ...     current_limits()
    (5.0, None)
    >>> current_limits()                          # the default outside: no budget, no progress
    (inf, None)
    >>> with engine_limits(max_wall_time=0):
    ...     pass
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: max_wall_time = 0 must be a number > 0 [s]
    """
    if not (isinstance(max_wall_time, (int, float)) and max_wall_time > 0.0):
        raise GtsctlInputError(f"max_wall_time = {max_wall_time!r} must be a number > 0 [s]")
    token = _LIMITS.set((float(max_wall_time), progress))
    try:
        yield
    finally:
        _LIMITS.reset(token)


def current_limits() -> tuple:
    """(max_wall_time [s], progress callback or None) in effect.

    Returns
    -------
    tuple (float, callable or None)
        Set by the innermost :func:`engine_limits` block; ``(inf, None)`` outside any.

    See Also
    --------
    engine_limits

    Examples
    --------
    >>> current_limits()
    (inf, None)
    """
    return _LIMITS.get()


def new_control() -> np.ndarray:
    """A fresh control array for one engine call (all slots 0).

    Returns
    -------
    ndarray, shape (CTL_SIZE,)
        Slots ``CTL_ABORT`` (set != 0 to stop the run: :data:`ABORT_INTERRUPT`,
        :data:`ABORT_WALL`), ``CTL_T`` (time reached [s]) and ``CTL_NFEV`` (evaluations used),
        written by the engine after every accepted step (:mod:`~gtsctl.simulation.hybrid.engine`).

    See Also
    --------
    call_interruptible, gtsctl.simulation.hybrid.engine.engine_run

    Examples
    --------
    >>> new_control().tolist()                    # CTL_SIZE = 3 slots: abort, t, nfev
    [0.0, 0.0, 0.0]
    """
    return np.zeros(CTL_SIZE)


def _compiled_for(fn, args):
    """Compile the numba dispatcher ``fn`` for the types of ``args`` in the calling thread
    (one line on stderr while it compiles: :func:`gtsctl.simulation.kernel_cache.compile_notice`)."""
    from gtsctl.simulation.kernel_cache import ensure_compiled

    ensure_compiled(fn, args, "event engine")


class _Watchdog:
    """One daemon thread that sets ``ctl[CTL_ABORT] = ABORT_WALL`` for runs past their deadline.

    :meth:`arm` registers a run's control array with its deadline (a heap push under a lock;
    the thread is woken only when the new deadline is the earliest); :meth:`disarm` marks it
    done.  Done entries leave the heap when they reach its top or when it is compacted.
    """

    COMPACT = 1024
    """Heap size at which done entries are swept out."""

    def __init__(self):
        self._reset()

    def _reset(self) -> None:
        """Empty, no thread (also in a forked child: the thread did not come along, and its lock may
        have been held at the fork)."""
        self._cond = threading.Condition()
        self._heap: list = []  # (deadline, seq, entry); entry = [ctl], [None] once done
        self._seq = itertools.count()
        self._thread = None

    def arm(self, ctl: np.ndarray, budget: float) -> list:
        """Watch ``ctl`` for ``budget`` seconds from now; returns the entry for :meth:`disarm`."""
        deadline = time.monotonic() + budget
        entry = [ctl]
        with self._cond:
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="gtsctl-watchdog", daemon=True)
                self._thread.start()
            if len(self._heap) >= self.COMPACT:
                self._heap = [e for e in self._heap if e[2][0] is not None]
                heapq.heapify(self._heap)
            earliest = not self._heap or deadline < self._heap[0][0]
            heapq.heappush(self._heap, (deadline, next(self._seq), entry))
            if earliest:
                self._cond.notify()
        return entry

    @staticmethod
    def disarm(entry: list) -> None:
        """The run of ``entry`` is over: its deadline no longer applies."""
        entry[0] = None

    def _run(self) -> None:
        with self._cond:
            while True:
                now = time.monotonic()
                while self._heap and (self._heap[0][2][0] is None or self._heap[0][0] <= now):
                    _, _, entry = heapq.heappop(self._heap)
                    ctl = entry[0]
                    if ctl is not None and ctl[CTL_ABORT] == 0.0:
                        ctl[CTL_ABORT] = ABORT_WALL
                    entry[0] = None
                self._cond.wait(self._heap[0][0] - now if self._heap else None)


_WATCHDOG = _Watchdog()
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_WATCHDOG._reset)


STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM})
"""Signals that stop a compiled run in the main thread (their handlers interrupt or exit)."""
_ACTIVE: list = []  # control arrays of the runs in the main thread
_WATCH: dict = {}


def _watcher_socket():
    """The write end of the socket the watcher thread reads (created once per process)."""
    if "w" not in _WATCH:
        r, w = socket.socketpair()
        w.setblocking(False)  # signal.set_wakeup_fd needs a non-blocking descriptor

        def watch():
            while True:
                data = r.recv(256)
                if not data:
                    return
                if any(b in STOP_SIGNALS for b in data):
                    for ctl in list(_ACTIVE):
                        ctl[CTL_ABORT] = ABORT_INTERRUPT

        threading.Thread(target=watch, name="gtsctl-signal-watch", daemon=True).start()
        _WATCH["r"], _WATCH["w"] = r, w
        atexit.register(w.close)  # the watcher reads end-of-file and returns
        atexit.register(r.close)
    return _WATCH["w"]


def _direct(fn, args, ctl):
    """``fn(*args)`` in the calling thread; in the main thread a SIGINT/SIGTERM aborts it.

    For the duration of the call the Python handlers of the stop signals are replaced by one
    that only records the signal (a handler that raised while numba boxes the results would
    leave an exception set inside the dispatcher); after the call the recorded signals are
    handed to the original handlers (``KeyboardInterrupt``, the CLI's exit).
    """
    if threading.current_thread() is not threading.main_thread():
        return fn(*args)  # signals are handled by the main thread only
    pending = []

    def hold(signum, frame):
        pending.append(signum)
        ctl[CTL_ABORT] = ABORT_INTERRUPT

    w = _watcher_socket()
    olds = {}
    for s in STOP_SIGNALS:
        h = signal.getsignal(s)
        if h is not None:  # None: a handler not installed from Python, left alone
            olds[s] = signal.signal(s, hold)
    _ACTIVE.append(ctl)
    old_fd = signal.set_wakeup_fd(w.fileno(), warn_on_full_buffer=False)
    try:
        return fn(*args)
    finally:
        signal.set_wakeup_fd(old_fd)
        _ACTIVE.remove(ctl)
        for s, h in olds.items():
            signal.signal(s, h)
        for s in dict.fromkeys(pending):
            h = olds.get(s)
            if callable(h):
                h(s, None)  # default_int_handler raises KeyboardInterrupt here, in Python
            elif h == signal.SIG_DFL:
                signal.raise_signal(s)


def call_interruptible(fn, args, ctl, max_wall_time: float = math.inf, progress=None, progress_every: float = 0.5):
    """``fn(*args)`` -- a compiled engine call that reads ``ctl`` -- stoppable at once.

    With progress: a worker thread; the budget sets ``ctl[CTL_ABORT] = ABORT_WALL`` (the
    engine then returns its ST_ABORTED status, the caller words the message);
    ``KeyboardInterrupt`` in the waiting thread sets ``ABORT_INTERRUPT``, waits up to
    :data:`STOP_WAIT` s for the worker to stop, and is re-raised.  Without: the calling
    thread (see the module notes), the budget kept by the process's watchdog thread; a run a
    stop signal aborted returns with ``ctl[CTL_ABORT] = ABORT_INTERRUPT`` and the signal's
    handler runs right after (a handler of another signal runs only once the call returns).

    Parameters
    ----------
    fn : callable
        The call, e.g. ``compile_model(model).run``; it must check ``ctl[CTL_ABORT]``
        regularly and return when it is set (the engine does so once per step).
    args : tuple
        Its arguments (``ctl`` among them).
    ctl : ndarray, shape (CTL_SIZE,)
        The control array ``fn`` reads (:func:`new_control`).
    max_wall_time : float
        Wall-clock budget [s] (``inf``: none; a first compile of ``fn`` is done before the
        clock starts).
    progress : callable, optional
        ``progress(t, nfev, elapsed)``, see :func:`engine_limits`.
    progress_every : float
        Seconds between progress calls [s].

    Returns
    -------
    object
        What ``fn`` returned (after an abort: what it returned on seeing the slot).

    Raises
    ------
    KeyboardInterrupt
        Ctrl-C while waiting for the worker (after setting ``ABORT_INTERRUPT``); anything
        ``fn`` raised is re-raised in the calling thread.

    See Also
    --------
    engine_limits : sets the budget and progress for the calls in a block.
    gtsctl.simulation.hybrid.gts.run_gts : its caller.

    Examples
    --------
    Any function that watches the abort slot, here one that would spin for ever, stopped by
    a 0.1 s budget:

    >>> import time
    >>> from gtsctl.simulation.hybrid.engine import CTL_ABORT
    >>> def spin(ctl):
    ...     while ctl[CTL_ABORT] == 0.0:
    ...         time.sleep(0.005)
    ...     return "stopped"
    >>> ctl = new_control()
    >>> call_interruptible(spin, (ctl,), ctl, max_wall_time=0.1), bool(ctl[CTL_ABORT] == ABORT_WALL)
    ('stopped', True)

    The compiled engine under a budget ends with the one-line message (hybrid4 paper
    scenario, Sec. 5, stretched to 10^4 s with steps of at most 1 ms: 10^7 steps, far more
    than 0.2 s of work):

    >>> from gtsctl.simulation.events import fl_feedback, simulate_events
    >>> with engine_limits(max_wall_time=0.2):
    ...     simulate_events("hybrid4", fl_feedback(), [2.0, 0.5, 10.0, 1.0], 1e4, max_step=1e-3, method="RK45",
    ...                     t_eval=2, backend="numba")     # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlNumericalError: wall-clock budget max_wall_time = 0.2 s spent at t = ... s of the run, in mode ...; raise it (SolverOptions(max_wall_time=...), gtsctl.simulation.hybrid.worker.engine_limits) or shorten t_final
    """
    _compiled_for(fn, args)  # compile (or load from the disk cache) here: announced, not on the budget's clock
    if progress is None:
        if max_wall_time == math.inf:
            return _direct(fn, args, ctl)
        entry = _WATCHDOG.arm(ctl, max_wall_time)
        try:
            return _direct(fn, args, ctl)
        finally:
            _WATCHDOG.disarm(entry)
    box: dict = {}

    def work():
        try:
            box["out"] = fn(*args)
        except BaseException as exc:  # handed to the caller's thread
            box["exc"] = exc

    th = threading.Thread(target=work, name="gtsctl-engine", daemon=True)
    start = last = time.monotonic()
    th.start()
    try:
        while th.is_alive():
            th.join(POLL)
            now = time.monotonic()
            if now - start > max_wall_time and ctl[CTL_ABORT] == 0.0:
                ctl[CTL_ABORT] = ABORT_WALL
            if progress is not None and now - last >= progress_every and th.is_alive():
                last = now
                progress(float(ctl[CTL_T]), int(ctl[CTL_NFEV]), now - start)
    except KeyboardInterrupt:
        ctl[CTL_ABORT] = ABORT_INTERRUPT
        th.join(STOP_WAIT)
        raise
    if "exc" in box:
        raise box["exc"]
    return box["out"]

"""A compiled engine call in a worker thread: Ctrl-C at once, a wall-clock budget, progress.

The compiled engine (:func:`gtsctl.simulation.hybrid.engine.engine_run`) runs without the
GIL (``nogil=True``) and reads a small control array ``ctl`` once per step.
:func:`call_interruptible` runs it in a worker thread while the calling (main) thread waits
in short, interruptible joins: a Ctrl-C (``KeyboardInterrupt`` in the main thread) sets the
abort slot, the engine stops at its next step, and the interrupt is re-raised at once and
cleanly (no exception unwinds through compiled code).  The same loop enforces a wall-clock
budget and reports progress.  The worker only computes arrays: every write stays in the
calling thread.

:func:`engine_limits` sets the budget and the progress callback for the engine calls made
inside a ``with`` block (a context variable), so front ends such as ``gtsctl simulate``
need no new arguments down the call chain.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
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

    ``progress(t, nfev, elapsed)`` is called about twice a second from the calling thread
    with the simulated time reached [s], the evaluations used and the wall-clock time [s].
    """
    if not (isinstance(max_wall_time, (int, float)) and max_wall_time > 0.0):
        raise GtsctlInputError(f"max_wall_time = {max_wall_time!r} must be a number > 0 [s]")
    token = _LIMITS.set((float(max_wall_time), progress))
    try:
        yield
    finally:
        _LIMITS.reset(token)


def current_limits() -> tuple:
    """(max_wall_time [s], progress callback or None) in effect."""
    return _LIMITS.get()


def new_control() -> np.ndarray:
    """A fresh control array for one engine call (all slots 0)."""
    return np.zeros(CTL_SIZE)


def _compiled_for(fn, args):
    """Compile the numba dispatcher ``fn`` for the types of ``args`` in the calling thread."""
    compile_ = getattr(fn, "compile", None)
    if compile_ is not None and getattr(fn, "typeof_pyval", None) is not None:
        compile_(tuple(fn.typeof_pyval(a) for a in args))


def call_interruptible(fn, args, ctl, max_wall_time: float = math.inf, progress=None, progress_every: float = 0.5):
    """``fn(*args)`` -- a compiled engine call that reads ``ctl`` -- in a worker thread.

    Returns its result.  The budget sets ``ctl[CTL_ABORT] = ABORT_WALL`` (the engine then
    returns its ST_ABORTED status, the caller words the message); ``KeyboardInterrupt`` in
    the waiting thread sets ``ABORT_INTERRUPT``, waits up to :data:`STOP_WAIT` s for the
    worker to stop, and is re-raised.
    """
    if threading.current_thread() is not threading.main_thread() and progress is None and max_wall_time == math.inf:
        return fn(*args)  # no signal reaches this thread, nothing to watch: no second thread
    _compiled_for(fn, args)  # compile (or load from the disk cache) here: not on the budget's clock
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

"""Compile every compiled configuration ahead of time: for a lab server or a container image.

:func:`warmup` runs the smallest real call of each compiled root, so that numba compiles it
(or loads it from gtsctl's kernel cache, :mod:`gtsctl.simulation.kernel_cache`) now rather
than in a student's first cell:

* the event engine (``simulate``, ``simulate_events``, ``FastClosedLoop``, the PID loop, a
  user's outer loop: one compiled engine, the configuration is data);
* the event engine's batch kernel (``run_batch``, sweeps);
* the state-decided fast path, one run and a batch (``engine='ivp'``: the same engine compiled
  for its one-mode declaration, :mod:`gtsctl.simulation.hybrid.state_decided`; a compile of its
  own, since a declaration's kernels are compiled into the engine).

``gtsctl warmup`` prints what it compiled and how long each took.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

__all__ = ["Warmed", "warmup", "TARGETS"]

TARGETS = ("event engine", "event engine batch kernel", "fast path", "fast path batch")
"""What :func:`warmup` compiles, in order."""


@dataclasses.dataclass(frozen=True)
class Warmed:
    """One compiled root after :func:`warmup`.

    Parameters
    ----------
    what : str
        One of :data:`TARGETS`.
    seconds : float
        Wall time of its first call [s] (the compile, or the load from the cache).
    compiled : bool
        True if numba compiled it (its cache held no entry), False if it loaded.

    See Also
    --------
    warmup : returns them.

    Examples
    --------
    >>> Warmed("fast path", 18.3, True).compiled
    True
    """

    what: str
    seconds: float
    compiled: bool


def _was_cached(dispatcher) -> bool:
    from gtsctl.simulation.kernel_cache import is_cached

    return is_cached(dispatcher)


def warmup(targets=TARGETS) -> list[Warmed]:
    """Compile (or load) the compiled roots of :data:`TARGETS`; one short real run each.

    Parameters
    ----------
    targets : iterable of str
        A subset of :data:`TARGETS`.

    Returns
    -------
    list of Warmed

    Raises
    ------
    gtsctl.errors.MissingDependencyError
        Without numba (nothing to compile: the scipy back end needs no warm-up).
    gtsctl.errors.GtsctlInputError
        For an unknown target.

    See Also
    --------
    gtsctl.simulation.kernel_cache.cache_root : where the compiled code goes.

    Examples
    --------
    After a warm-up every target loads from the cache (the suite has compiled them):

    >>> [w.what for w in warmup(["event engine"])]
    ['event engine']
    """
    from gtsctl.errors import GtsctlInputError, MissingDependencyError
    from gtsctl.simulation.compile import numba_available

    targets = list(targets)
    for t in targets:
        if t not in TARGETS:
            raise GtsctlInputError(f"warm-up target {t!r}; choose from {', '.join(TARGETS)}")
    if not numba_available():
        raise MissingDependencyError("numba is not installed: nothing to compile (pip install 'gtsctl[fast]')")
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.events import fl_feedback, simulate_events
    from gtsctl.simulation.fastpath import FastClosedLoop
    from gtsctl.simulation.hybrid.compiled import compile_model
    from gtsctl.simulation.hybrid.gts import gts_model
    from gtsctl.simulation.hybrid.state_decided import STATE_DECIDED

    engine = compile_model(gts_model("hybrid4"))
    fast = compile_model(STATE_DECIDED)
    loop, smooth = FastClosedLoop("hybrid4"), FastClosedLoop("smooth")  # the fast path: smooth (no state-decided warning)
    t = np.linspace(0.0, 0.05, 3)
    x0 = np.array([[2.0, 0.5, 10.0, 1.0], [2.0, 0.0, 10.0, 0.0]])
    calls = {
        "event engine": (engine.run, lambda: simulate_events("hybrid4", fl_feedback(), t_final=0.05, t_eval=3,
                                                             backend="numba", method="RK45")),
        "event engine batch kernel": (engine.many, lambda: run_batch(loop, x0=x0, t_eval=t)),
        "fast path": (fast.run, lambda: smooth.simulate(t_eval=t, engine="ivp")),
        "fast path batch": (fast.many, lambda: run_batch(smooth, x0=x0, t_eval=t, engine="ivp")),
    }
    out = []
    for what in targets:
        dispatcher, call = calls[what]
        cached = _was_cached(dispatcher)
        t0 = time.perf_counter()
        call()
        out.append(Warmed(what, time.perf_counter() - t0, not cached))
    return out

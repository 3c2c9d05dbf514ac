"""A hybrid model as data, and the raw result both back ends return.

A :class:`HybridModel` bundles the kernels of a declaration (see
:mod:`gtsctl.models.hybrid_gts` for the contract) with the names used for reporting:
one name per guard index and a function naming a mode.  The engines read guards by
index only; the names appear in timelines and messages.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np

from gtsctl.simulation.hybrid.compiled import plain_copy

__all__ = ["HybridModel", "RawRun", "STATUS_NAMES"]

STATUS_NAMES = ("ok", "chattering", "budget", "diverged", "step too small", "bad initial state", "aborted")


@dataclasses.dataclass(frozen=True)
class HybridModel:
    """Declaration of a hybrid model: kernels plus names.

    Attributes
    ----------
    name : str
        Model label, e.g. ``'hybrid4'`` or ``'physical/stribeck'``.
    initial, field, cfield, direction, guard, transition, code, outputs : callable
        The declaration's kernels (signatures in :mod:`gtsctl.models.hybrid_gts`); ``cfield``
        writes the derivatives of the states after the plant's 4 (the controller's).
    guard_names : tuple of str
        Name of each guard index (reporting only).
    output_names : tuple of str
        Names of the entries of ``outputs``.
    mode_name : callable
        Readable name of a mode (reporting only).
    many : callable, optional
        A kernel looping ``engine_run`` over a batch of runs (compiled with the engine).
    """

    name: str
    initial: Callable
    field: Callable
    cfield: Callable
    direction: Callable
    guard: Callable
    transition: Callable
    code: Callable
    outputs: Callable
    guard_names: tuple
    output_names: tuple
    mode_name: Callable
    many: Callable | None = None

    @property
    def n_guards(self) -> int:
        return len(self.guard_names)

    @property
    def key(self) -> tuple:
        """Identity of the kernels: declarations with the same kernels share one compiled engine."""
        fns = (self.initial, self.field, self.cfield, self.direction, self.guard, self.transition, self.code, self.outputs,
               self.many)
        return tuple(id(f) for f in fns) + (self.n_guards, len(self.output_names))

    def overrides(self) -> dict:
        """The engine's declaration slots bound to this model's kernels."""
        return {"decl_initial": self.initial, "decl_field": self.field, "decl_cfield": self.cfield,
                "decl_direction": self.direction,
                "decl_guard": self.guard, "decl_transition": self.transition, "decl_code": self.code,
                "decl_outputs": self.outputs, "DECL_N_GUARDS": self.n_guards,
                "DECL_N_OUTPUTS": len(self.output_names)}

    def rebound(self, **names) -> "HybridModel":
        """Plain-Python copies of the kernels with global ``names`` rebound (e.g. a controller)."""
        fields = ("initial", "field", "cfield", "direction", "guard", "transition", "code", "outputs")
        return dataclasses.replace(self, many=None, **{f: plain_copy(getattr(self, f), names) for f in fields})


@dataclasses.dataclass
class RawRun:
    """What a back end returns: samples, timeline and status (messages are built by the caller).

    ``x`` (n_states, n) and ``out`` (n_outputs, n) on the grid points reached (``t``);
    ``events``: list of (t, old code, new code, guard index); ``status`` an index of
    :data:`STATUS_NAMES`; ``t_stop`` last simulated time; ``mode`` the mode there;
    ``window`` (first firing time, count) of the chatter window; ``detail`` a back-end
    message (solver failure) or the failing state; ``steps`` (accepted, rejected) steps of
    the main integration (-1 when the back end does not count them); ``knots`` the ends of the
    accepted steps and the event times (where the dense solution's pieces join), or None.
    """

    t: np.ndarray
    x: np.ndarray
    out: np.ndarray
    codes: np.ndarray
    events: list
    status: int
    t_stop: float
    mode: int
    nfev: int
    n_segments: int
    window: tuple
    backend: str
    detail: str = ""
    steps: tuple = (-1, -1)
    knots: np.ndarray | None = None

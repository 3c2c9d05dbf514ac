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
from gtsctl.simulation.status import STATUS_NAMES  # noqa: F401  (the codes of RawRun.status)

__all__ = ["HybridModel", "RawRun", "STATUS_NAMES"]



@dataclasses.dataclass(frozen=True)
class HybridModel:
    """Declaration of a hybrid model: kernels plus names.

    The model is data; the engine owns stepping, root finding and restarts and knows nothing
    about it.  A declaration states: the **modes** (integers; the field is smooth while the
    mode is frozen), the **field** of each mode, **guards** g_i(t, x) with a crossing
    **direction** per mode (+1: g rises through 0, -1: falls, 0: inactive in that mode) and
    the **transition** (new mode, reset of the plant state x1..x4) when guard i fires.  The
    state is ``(x1, x2, x3, x4, xc)``: 4 plant states, then an array ``xc`` of controller
    states, continuous across transitions.  Every kernel also receives ``d``, the model's data
    (:class:`~gtsctl.models.contracts.GtsData` for the GTS), passed through untouched.

    Attributes
    ----------
    name : str
        Model label, e.g. ``'hybrid4'`` or ``'physical/stribeck'``.
    initial : callable
        ``initial(x, d) -> (status, mode, x1, x2, x3, x4)``: the mode consistent with x0
        (status != 0: no mode fits, the run ends 'bad initial state').
    field : callable
        ``field(t, x, mode, d) -> (dx1, dx2, dx3, dx4)``: the plant's derivatives in a frozen mode.
    cfield : callable
        ``cfield(t, x, mode, d, out)``: writes the controller states' derivatives to ``out``.
    direction : callable
        ``direction(i, mode, d) -> int``: crossing direction of guard i in mode (+1, -1, 0).
    guard : callable
        ``guard(i, t, x, mode, d) -> float``: g_i; the event is its crossing of 0.
    transition : callable
        ``transition(i, t, x, mode, d) -> (mode, x1, x2, x3, x4)`` after guard i fired.
    code : callable
        ``code(mode, d) -> int``: public mode code (what results and timelines show).
    outputs : callable
        ``outputs(t, x, mode, d) -> tuple``: the output row (``len(output_names)`` values).
    guard_names : tuple of str
        Name of each guard index (reporting only: the engines read guards by index).
    output_names : tuple of str
        Names of the entries of ``outputs``.
    mode_name : callable
        Readable name of a mode (reporting only).
    many : callable, optional
        A kernel looping ``engine_run`` over a batch of runs (compiled with the engine).
    knot : callable, optional
        ``knot(t, mode, d) -> (t_k, i)``: the next time after t at which guard i fires by the
        clock alone (a tabulated input's sample instant), or ``(inf, -1)``.  The compiled engine
        ends a step there and fires guard i with the step's own state (no root search); the
        guard itself must still be declared, for the scipy back end.  Default: no knots.

    See Also
    --------
    gtsctl.models.hybrid_gts : the GTS declaration (the kernels' contract in full).
    gtsctl.simulation.hybrid.gts.gts_model : the GTS plants as HybridModel objects.
    gtsctl.simulation.hybrid.engine.engine_run : the engine that runs any declaration.
    RawRun : what a run returns.

    Examples
    --------
    A new model needs no change to the engine: a ball dropped from 1 m (x1 height [m], x2
    velocity [m/s]; x3, x4 unused), one guard (the floor, x1 falling through 0) whose
    transition reverses the velocity with restitution e = 0.5; ``d = (g, e)``:

    >>> import numpy as np
    >>> def initial(x, d): return 0, 0, x[0], x[1], 0.0, 0.0
    >>> def field(t, x, mode, d): return x[1], -d[0], 0.0, 0.0
    >>> def cfield(t, x, mode, d, out): pass
    >>> def direction(i, mode, d): return -1
    >>> def guard(i, t, x, mode, d): return x[0]
    >>> def transition(i, t, x, mode, d): return mode, 0.0, -d[1] * x[1], 0.0, 0.0
    >>> def code(mode, d): return 0
    >>> def energy(t, x, mode, d): return (0.5 * x[1] ** 2 + d[0] * x[0],)   # per unit mass [J/kg]
    >>> ball = HybridModel("ball", initial, field, cfield, direction, guard, transition, code, energy,
    ...                    guard_names=("floor",), output_names=("energy",), mode_name=lambda m: "flight")
    >>> from gtsctl.simulation.hybrid.scipy_backend import run_scipy
    >>> raw = run_scipy(ball, (9.81, 0.5), [1.0, 0.0, 0.0, 0.0], np.linspace(0.0, 1.0, 5), 0.0, 1.0)
    >>> [round(t, 4) for t, *_ in raw.events]   # sqrt(2 h / g) = 0.4515 s, then + 2 e sqrt(2 g h) / g
    [0.4515, 0.903]
    >>> raw.out[0].round(4).tolist()            # g h = 9.81, times e^2 = 0.25 after each bounce
    [9.81, 9.81, 2.4525, 2.4525, 0.6131]

    The compiled engine runs it unchanged (its plain-Python copy here, see
    :func:`~gtsctl.simulation.hybrid.compiled.plain_copy`; between bounces the flight is
    a parabola, which both integrators reproduce exactly, so they agree to rounding):

    >>> from gtsctl.simulation.hybrid.compiled import plain_copy
    >>> from gtsctl.simulation.hybrid.engine import engine_run
    >>> run = plain_copy(engine_run, ball.overrides())
    >>> Y, OUT, CODES, EV_T, EV_META, INFO, KNOTS = run(np.array([1.0, 0.0, 0.0, 0.0]), np.linspace(0.0, 1.0, 5),
    ...     0.0, 1.0, (9.81, 0.5), 1e-10, 1e-12, np.inf, 10**5, 1000.0, 50, 1e8, True, np.zeros(3))
    >>> int(INFO[0]), EV_T.round(4).tolist(), bool(np.max(np.abs(Y - raw.x)) < 1e-9)
    (0, [0.4515, 0.903], True)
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
    knot: Callable | None = None

    @property
    def n_guards(self) -> int:
        return len(self.guard_names)

    @property
    def key(self) -> tuple:
        """Identity of the kernels: declarations with the same kernels share one compiled engine."""
        fns = (self.initial, self.field, self.cfield, self.direction, self.guard, self.transition, self.code, self.outputs,
               self.many, self.knot)
        return tuple(id(f) for f in fns) + (self.n_guards, len(self.output_names))

    def overrides(self) -> dict:
        """The engine's declaration slots bound to this model's kernels."""
        return {"decl_initial": self.initial, "decl_field": self.field, "decl_cfield": self.cfield,
                "decl_direction": self.direction,
                "decl_guard": self.guard, "decl_transition": self.transition, "decl_code": self.code,
                "decl_outputs": self.outputs, "DECL_N_GUARDS": self.n_guards,
                "DECL_N_OUTPUTS": len(self.output_names), **({"decl_knot": self.knot} if self.knot else {})}

    def rebound(self, **names) -> "HybridModel":
        """Plain-Python copies of the kernels with global ``names`` rebound (e.g. a controller)."""
        fields = ("initial", "field", "cfield", "direction", "guard", "transition", "code", "outputs") + \
            (("knot",) if self.knot else ())
        return dataclasses.replace(self, many=None, **{f: plain_copy(getattr(self, f), names) for f in fields})


@dataclasses.dataclass
class RawRun:
    """What a back end returns: samples, timeline and status (messages are built by the caller).

    Parameters
    ----------
    t : ndarray, shape (N,)
        The grid points reached [s] (the first N of ``t_eval``).
    x : ndarray, shape (n_states, N)
        States on ``t``: theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s] for
        the GTS (after the reset at an event time), then the controller's states.
    out : ndarray, shape (n_outputs, N)
        The declaration's outputs on ``t`` (GTS: ``tau`` [N m], ``fl_status``, ``q`` [rad],
        ``T_mesh`` [N m], ``mode``, ``z1..z4``, see ``HybridModel.output_names``).
    codes : ndarray of int, shape (N,)
        Public mode code on ``t``.
    events : list of tuple
        (t [s], old code, new code, guard index) of every event that changed the mode or
        reset the state (old == new: a reset or a change inside one public code).
    status : int
        Index of :data:`STATUS_NAMES` (0 'ok' ... 6 'aborted').
    t_stop : float
        Last simulated time [s] (t_final for 'ok'; the failure time otherwise).
    mode : int
        The (internal) mode at ``t_stop``.
    nfev : int
        Right-hand-side evaluations used.
    n_segments : int
        Integration segments (one per restart after an event, plus the first).
    window : tuple (float, int)
        (first firing time [s], count) of the chatter window at the end.
    backend : str
        'numba' or 'scipy'.
    detail : str
        A back-end message (solver failure, the spent wall-clock budget) or the failing state.
    steps : tuple (int, int)
        (accepted, rejected) steps of the main integration; (-1, -1) when the back end does
        not count them (scipy).
    knots : ndarray or None
        The ends of the accepted steps and the event times [s] (where the dense solution's
        pieces join), or None.

    See Also
    --------
    gtsctl.simulation.hybrid.gts.run_gts : returns it.
    gtsctl.simulation.hybrid.gts.failure_message : words its status.
    gtsctl.simulation.response.GtsResponse : the user-facing result built from it.

    Examples
    --------
    The free motor closing the gap (the ``simulate_events`` example: Table 1 gap, q starts at
    -0.0005 rad with omega_m = 0.3 rad/s):

    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data, gts_model, run_gts
    >>> model = gts_model("physical")
    >>> d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("physical", "viscous"))
    >>> raw = run_gts(model, d, [0.0, 0.0, -0.0005, 0.3], np.linspace(0.0, 0.01, 11), 0.0, 0.01, backend="scipy")
    >>> STATUS_NAMES[raw.status], raw.x.shape, raw.out.shape, raw.codes.tolist()
    ('ok', (4, 11), (9, 11), [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1])
    >>> t_e, old, new, guard = raw.events[0]      # one event: backlash (code 0) -> contact (1), ~5 ms
    >>> round(t_e, 4), old, new, model.guard_names[guard]
    (0.0051, 0, 1, 'corner q = alpha_r')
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

"""Compiled fast path for the FL closed loops: :class:`FastClosedLoop`.

By default (``engine='events'``) a run is event-exact: the plant is the hybrid declaration
of :mod:`gtsctl.models.hybrid_gts` run by the compiled engine of
:mod:`gtsctl.simulation.hybrid` (impacts, stiction and Filippov sliding resolved exactly;
see :mod:`gtsctl.simulation.exact`).  ``engine='ivp'`` is the state-decided closed loop of
:mod:`gtsctl.models.loop` (plant + FL law + outer loop, eqs. 21-31), the very same functions
that the python-control systems of :mod:`gtsctl.systems` call, declared as one mode without
guards (:mod:`gtsctl.simulation.hybrid.state_decided`) and run on the same engine; on
hybrid4 or Stribeck friction it warns what it cannot resolve.

Fallback
--------
Without numba the same declarations run on the engine's scipy back end
(``scipy.integrate.solve_ivp``, RK45, same tolerances), after one warning.

Numerical trouble -- a non-finite state or derivative, a step size that underflows,
too many steps -- raises :class:`~gtsctl.errors.GtsctlNumericalError`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence

import numpy as np

from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError, GtsctlTypeError
from gtsctl.models.registry import ENGINES, OUTPUT_NAMES
from gtsctl.models.loop import closed_loop_outputs, closed_loop_rhs, fl_feedback_torque  # noqa: F401  (API)
from gtsctl.models.registry import DEFAULT_V_STICK, FRICTION_CODES, PLANT_CODES, PLANT_HYBRID4, PLANT_PHYSICAL, PLANT_SMOOTH  # noqa: F401
from gtsctl.models.scenario import PAPER_POLES, PAPER_REFERENCE as PAPER_R, PAPER_T_FINAL, PAPER_X0
from gtsctl.params import TABLE1, GearboxParams
from gtsctl.simulation.compile import numba_available  # noqa: F401  (API)
from gtsctl.simulation.hybrid.state_decided import LoopConfig
from gtsctl.models.registry import DEFAULT_ATOL, DEFAULT_RTOL
from gtsctl.simulation.hybrid.stepper import DEFAULT_MAX_STEPS
from gtsctl.simulation.response import GtsResponse, time_response
from gtsctl.simulation.status import ST_OK
from gtsctl.vocabulary import new_form, retired
from gtsctl.validation import choice, instance, integer, output_times, plant_friction, real_scalar, shown

__all__ = [
    "PLANT_CODES",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_MAX_NFEV",
    "LoopConfig",
    "FastClosedLoop",
    "numba_available",
    "check_status",
    "fl_feedback_torque",
    "closed_loop_rhs",
    "closed_loop_outputs",
]


# --------------------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------------------
DEFAULT_MAX_NFEV = 6 * DEFAULT_MAX_STEPS + 2
"""The budget of a fast-path run [right-hand-side evaluations]: DEFAULT_MAX_STEPS RK45 step
attempts of 6 evaluations each (FSAL), plus the first two."""


def steps_of(max_nfev: int) -> int:
    """The RK45 step attempts a budget of ``max_nfev`` evaluations pays for: (max_nfev - 2) // 6, >= 1."""
    return max(1, (int(integer("max_nfev", max_nfev, minimum=1)) - 2) // 6)


def check_tolerances(rtol: float, atol: float, max_steps: int) -> None:
    rtol, atol = real_scalar("rtol", rtol), real_scalar("atol", atol)
    integer("max_steps", max_steps, minimum=1)
    if not (math.isfinite(rtol) and 1e-14 <= rtol < 1.0):
        raise GtsctlInputError(f"rtol = {rtol!r} must be in [1e-14, 1)")
    if not (math.isfinite(atol) and atol > 0.0):
        raise GtsctlInputError(f"atol = {atol!r} must be a finite value > 0")
    if int(max_steps) != max_steps or max_steps < 1:
        raise GtsctlInputError(f"max_steps = {max_steps!r} must be a positive integer")


def run_output_times(t_final, t_eval, form: str) -> np.ndarray:
    """The output times of a fast-path run (:func:`~gtsctl.validation.output_times`, the run
    starting at ``t_eval[0]``); a grid in ``t_final``'s place is the old form ``(x0, r, t)``."""
    if t_final is not None and np.ndim(t_final) == 1:
        raise GtsctlTypeError(f"t_final = {shown(t_final, 60)} is a time grid (an old form): the new form is "
                              f"{form}")
    if t_final is not None:
        t_final = real_scalar("t_final", t_final, positive=True, unit="s")
    elif t_eval is None or isinstance(t_eval, (int, np.integer)):
        t_final = PAPER_T_FINAL
    return output_times(t_eval, t_final, start="any")


def _state(x0) -> np.ndarray:
    try:
        kind = np.asarray(x0).dtype.kind
    except ValueError:  # a ragged sequence, e.g. [array([1, 2]), 0, 0, 0]
        raise GtsctlInputError(f"x0 = {shown(x0)} must be 4 numbers (a flat sequence)") from None
    if isinstance(x0, (str, bytes)) or kind not in "iuf":
        raise GtsctlTypeError(f"x0 = {shown(x0, 60)} must be 4 numbers (got {type(x0).__name__})")
    arr = np.asarray(x0, dtype=float).ravel()
    if arr.size != 4:
        raise GtsctlInputError(f"x0 = {shown(x0)} must have 4 values (theta_l, omega_l, theta_m, omega_m)")
    if not np.all(np.isfinite(arr)):
        raise GtsctlInputError(f"x0 = {arr.tolist()!r} contains a non-finite value")
    from gtsctl.models.dynamics import STATE_LIMIT

    if np.max(np.abs(arr)) > STATE_LIMIT:  # as simulate(): the run would count as diverged at once (issue 21)
        raise GtsctlInputError(f"x0 = {arr.tolist()!r} is beyond the state limit {STATE_LIMIT:g} [rad, rad/s]")
    return arr.copy()


from gtsctl.simulation.status import run_failure_message as _failure_message  # noqa: E402  (its one home)


@dataclasses.dataclass(frozen=True)
class FastClosedLoop:
    """The FL closed loop of a plant, simulated by the compiled fast path.

    The model definitions are the same as :func:`gtsctl.systems.closed_loop.build_closed_loop`
    (``.system()`` returns that python-control system): plant kernels of
    :mod:`gtsctl.models.dynamics`, the FL law of :mod:`gtsctl.models.fl_law`, the outer loop of
    :mod:`gtsctl.design.outer_loop`.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
        Plant driven by the controller (the controller always uses the smooth model).
    params : GearboxParams
        Gearbox parameters (default Table 1).
    poles : float or sequence of 4
        Outer-loop poles (eq. 31: all at -3).
    tau_max : float
        Torque limit [N m] (``inf``: none).
    friction : {'viscous', 'stribeck', 'two-line'}
        Motor friction of the physical plant (the other two have the two-line model).
    design_params : GearboxParams, optional
        Parameters of the smooth model the FL law is designed on; default ``params``.
    v_stick : float
        Karnopp band of the Stribeck friction [rad/s] (physical plant); ``.system()``
        exists only for the default band of :func:`gtsctl.systems.plants.physical_plant`.
    sign_at_rest : {'zero', 'torque'}
        The FL law's sign(omega_m) with the motor held at omega_m = 0 (engine 'events'):
        'zero' (default) no friction compensation at rest, 'torque' compensation in the
        commanded direction; see :func:`gtsctl.simulation.events.fl_feedback`.

    See Also
    --------
    gtsctl.simulation.batch.run_batch : many runs of one loop.
    gtsctl.simulation.simulator.simulate : the python-control path with the same models.

    Examples
    --------
    The paper scenario (smooth plant, poles -3, x0 = [2, 0.5, 10, 1], r = 2): the load
    settles on r (README metrics: steady-state error -1.5e-10 rad, 3 switches):

    >>> res = FastClosedLoop().simulate()
    >>> round(float(res.theta_l[-1]), 3), res.switch_count
    (2.0, 3)
    """

    plant: str = "smooth"
    _: dataclasses.KW_ONLY  # plant first, then the controller's and the model's keywords (issue 23)
    params: GearboxParams = TABLE1
    poles: Any = PAPER_POLES
    tau_max: float = math.inf
    friction: str = "viscous"
    design_params: GearboxParams | None = None
    v_stick: float = DEFAULT_V_STICK
    sign_at_rest: str = "zero"

    def __post_init__(self) -> None:
        choice("plant", self.plant, tuple(PLANT_CODES))
        instance("params", self.params, GearboxParams)
        if self.design_params is None:
            object.__setattr__(self, "design_params", self.params)
        instance("design_params", self.design_params, GearboxParams)
        plant_friction(self.plant, choice("friction", self.friction, tuple(FRICTION_CODES)))
        if not real_scalar("tau_max", self.tau_max, allow_inf=True, unit="N m") > 0.0:
            raise GtsctlInputError(f"tau_max = {self.tau_max!r} must be > 0 [N m] (inf for no limit)")
        choice("sign_at_rest", self.sign_at_rest, ("zero", "torque"))
        if not real_scalar("v_stick", self.v_stick, unit="rad/s") >= 0.0:
            raise GtsctlInputError(f"v_stick = {self.v_stick!r} must be a finite speed >= 0 [rad/s]")
        object.__setattr__(self, "_design", design_outer_loop(self.poles))
        object.__setattr__(self, "_p", self.params.vector())
        object.__setattr__(self, "_pd", self.design_params.vector())

    @property
    def design(self):
        """The :class:`~gtsctl.design.outer_loop.OuterLoopDesign` (k, M) of ``poles``."""
        return self._design  # type: ignore[attr-defined]

    def config(self, r: float) -> LoopConfig:
        """The :class:`LoopConfig` for reference ``r`` [rad]."""
        r = real_scalar("r", r, unit="rad")
        k = self.design.k
        return LoopConfig(float(r), float(k[0]), float(k[1]), float(k[2]), float(k[3]), float(self.design.M),
                          float(self.tau_max), PLANT_CODES[self.plant], FRICTION_CODES[self.friction],
                          float(self.v_stick))

    def system(self):
        """The same closed loop as a python-control system (input ``r``), from
        :func:`gtsctl.systems.closed_loop.build_closed_loop`."""
        from gtsctl.systems.closed_loop import build_closed_loop

        if self.v_stick != DEFAULT_V_STICK:
            raise GtsctlInputError(f"v_stick = {self.v_stick!r}: build_closed_loop has the fixed Karnopp band "
                                   f"{DEFAULT_V_STICK!r} rad/s; no python-control twin for another value")
        return build_closed_loop(plant=self.plant, params=self.params, poles=self.poles, tau_max=self.tau_max,
                                 friction=self.friction, design_params=self.design_params)

    @new_form("FastClosedLoop(plant, ...).simulate(x0, r, t_final, *, t_eval=None, engine='events', ...)", positional=4,
              renamed={"method": "engine", "max_steps": "max_nfev", "t": "t_eval"})
    def simulate(
        self,
        x0: Sequence[float] = PAPER_X0,
        r: float = PAPER_R,
        t_final: float | None = None,
        *,
        t_eval: int | Sequence[float] | None = None,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
        max_nfev: int = DEFAULT_MAX_NFEV,
        backend: str = "auto",
        engine: str = "events",
    ) -> GtsResponse:
        """Simulate from ``x0`` with the constant reference ``r`` [rad], reported at the times ``t_eval``.

        Parameters
        ----------
        x0 : sequence of 4 floats
            Initial state [rad, rad/s, rad, rad/s] (default: the paper's [2, 0.5, 10, 1]).
        r : float
            Step reference [rad], held over the whole run (eq. 29).
        t_final : float, optional
            End of the run [s] (default: ``t_eval[-1]``, or 10 s without output times).
        t_eval : int or sequence of float, optional
            Strictly increasing output times [s], the run starting at ``t_eval[0]``; or their
            number on [0, t_final].  Default: 1001 times on [0, t_final] (was ``t``).
        rtol, atol : float
            Tolerances of the RK45 step control (the error norm of scipy's RK45).
        max_nfev : int
            Budget of right-hand-side evaluations, all segments (engine 'ivp': (max_nfev - 2) // 6
            RK45 step attempts).
        backend : {'auto', 'numba', 'scipy'}
            ``'auto'``: numba if installed, else scipy with a warning.
        engine : {'events', 'ivp'}
            ``'events'`` (default): event-exact (the hybrid engine; Stribeck friction has
            exact stiction, so ``v_stick`` plays no part).  ``'ivp'``: the state-decided
            right-hand side (as ``control.input_output_response``); it warns on hybrid4 and
            Stribeck friction, whose impact / sticking it cannot resolve.

        Raises
        ------
        GtsctlInputError
            Bad x0, r, t or tolerances.
        GtsctlNumericalError
            Non-finite state, step-size underflow, too many steps, or chattering (events);
            before the run, a mesh stiffness (plant or design model) too fast for the time axis
            (:func:`~gtsctl.simulation.hybrid.trouble.loop_stiffness_problem`).
        """
        from gtsctl.simulation import exact

        choice("engine", engine, ENGINES)
        choice("backend", backend, ("auto", "numba", "scipy"))
        t_eval = run_output_times(t_final, t_eval, "FastClosedLoop.simulate(x0, r, t_final, *, t_eval=...)")
        x = _state(x0)
        max_steps = steps_of(max_nfev)  # the kernels count step attempts
        check_tolerances(rtol, atol, max_steps)
        self.config(r)  # validates r
        from gtsctl.simulation.hybrid.trouble import loop_stiffness_problem

        stiff = loop_stiffness_problem(self.plant, self._p, self._pd, float(t_eval[-1] - t_eval[0]))  # type: ignore[attr-defined]
        if stiff:  # as simulate(): before the run, not "the loop may be chattering" after it (issue 21)
            raise GtsctlNumericalError(stiff)
        if engine == "events":
            raw, kind, events = exact.simulate_exact(self, x, t_eval, float(r), float(rtol), float(atol), int(max_steps),
                                                      backend)
            return _result(self, "events", t_eval, x, float(r), raw, kind, rtol, atol, events)
        if self.sign_at_rest != "zero":
            raise GtsctlInputError(f"sign_at_rest = {self.sign_at_rest!r} needs engine='events' (the state-decided "
                                   "loop never holds the motor at omega_m = 0)")
        exact.warn_state_decided(self.plant, self.friction, f"FastClosedLoop(plant={self.plant!r}).simulate")
        raw, kind = exact.simulate_state_decided(self, x, t_eval, float(r), float(rtol), float(atol), int(max_steps),
                                                  backend)
        return _result(self, "ivp", t_eval, x, float(r), raw, kind, rtol, atol, None)


FastClosedLoop.__init__ = new_form(  # type: ignore[method-assign]  (the old positional params, for one release)
    "FastClosedLoop(plant, *, params=..., poles=..., tau_max=..., friction=..., ...)", positional=2)(FastClosedLoop.__init__)


def check_status(stats, t_stop: float, rtol: float, atol: float, max_steps: int, what: str = "") -> None:
    """Raise GtsctlNumericalError if the compiled integrator's ``stats[0]`` is not OK.

    Parameters
    ----------
    stats : sequence
        The integrator's statistics; ``stats[0]`` is its status code.
    t_stop : float
        Where it stopped [s].
    rtol, atol : float
        Its tolerances.
    max_steps : int
        Its step budget.
    what : str
        Prefix of the message (which run).

    Raises
    ------
    GtsctlNumericalError
        Naming the cause and the remedy.

    See Also
    --------
    FastClosedLoop.simulate

    Examples
    --------
    >>> check_status([0], 10.0, 1e-8, 1e-10, 100000)          # status 0: OK, nothing raised
    """
    status = int(stats[0])
    if status != ST_OK:
        raise GtsctlNumericalError(what + _failure_message(status, float(t_stop), rtol, atol, max_steps))


def _result(loop: FastClosedLoop, engine: str, t_eval, x0, r: float, raw, backend: str, rtol, atol,
            events) -> GtsResponse:
    """The :class:`~gtsctl.simulation.response.GtsResponse` of one fast-path run, from the engine's
    ``RawRun`` (states ``raw.x`` (4, n), outputs ``raw.out`` in ``OUTPUT_NAMES`` order)."""
    outputs = dict(zip(OUTPUT_NAMES, raw.out))
    outputs["fl_status"] = outputs["fl_status"].astype(int)
    outputs["mode"] = outputs["mode"].astype(int)
    friction = f", {loop.friction} friction" if loop.plant == "physical" else ""
    poles = ", ".join(f"{complex(p).real:g}" if complex(p).imag == 0 else f"{complex(p):g}"
                      for p in np.atleast_1d(loop.poles))
    scenario = f"{loop.plant} plant{friction}, FL poles {poles}, engine {engine}, r = {r:g} rad"
    n_acc, n_rej = raw.steps
    stats = {"nfev": int(raw.nfev), "segments": int(getattr(raw, "n_segments", 1)), "method": "RK45",
             "rtol": float(rtol), "atol": float(atol), "t_stop": float(t_eval[-1]), "n_accepted": int(n_acc),
             "n_rejected": int(n_rej)}
    return time_response(t_eval, raw.x, outputs, r=r, scenario=scenario, sysname="fast_loop", engine=engine,
                         backend=backend, events=events, stats=stats, knots=getattr(raw, "knots", None),
                         plant=loop.plant, friction=loop.friction, controller="fl", x0=x0, loop=loop,
                         setup={"poles": [[float(complex(p).real), float(complex(p).imag)]
                                          for p in np.atleast_1d(loop.poles)],
                                "tau_max": None if math.isinf(loop.tau_max) else float(loop.tau_max)})


FastResult = GtsResponse
"""The old name of the fast path's result, for one release: the one class (docs/vocabulary.md)."""


__getattr__ = retired(__name__)  # a retired name answers with its successor (docs/vocabulary.md)

"""The FL closed loop: plant + FL block + pole-placement outer loop, joined by signal names.

Block diagram (every arrow is a named signal; ``control.interconnect`` wires them)::

    r ----------------------> [outer] --v--> [fl] --tau--> [plant] --theta_l..omega_m-->
                                 ^              ^                        |
                                 +--z1..z4-- [fl_z] <--------------------+

* ``plant``: any of the three models of :mod:`gtsctl.systems.plants` (input ``tau``).
* ``fl_z`` and ``fl`` (:func:`fl_blocks`): the static feedback-linearizing law of
  :mod:`gtsctl.models.fl_law` (eqs. 19-27 as corrected, errata E11-E13) as two blocks,
  the coordinates ``z = T(x)`` (eq. 21) and the torque ``tau = (v - Lf^4 h) / (Lg Lf^3 h)``.
  It is always designed on the *smooth* model (``design_params``), so the same law can
  close each plant: on the smooth plant with ``design_params == params`` it is exact,
  on the others it is the model-plant mismatch study.
* ``outer``: the linear static outer loop ``v = -k z + M r`` (eq. 29), or a user's own
  ``control.ss`` with inputs ``z1..z4, r`` and output ``v``.

Why two FL blocks: python-control 0.10.2 resolves static feed-through by Jacobi passes, at
most ``len(syslist) + 1`` of them, and the chain x -> z -> v -> tau is four passes deep (a
fifth confirms convergence).  With one FL block the loop has three subsystems, four passes,
and ``interconnect`` raises "algebraic loop detected" although there is no loop (z does not
depend on v).  With the law split in two, any user's ``ct.interconnect([plant, fl_z, fl,
outer])`` has the passes it needs.  ``tests/test_closed_loop.py`` checks both facts.

The FL block captures its parameters in a closure instead of a python-control
``params`` dict on purpose: ``interconnect`` merges all subsystem ``params`` into one
dict and hands every subsystem the merged values, which would silently overwrite the
plant's parameters with the design's (or the reverse) and erase the mismatch.
"""

from __future__ import annotations

import math
from typing import Sequence

import control as ct
import numpy as np

from gtsctl.design.outer_loop import OuterLoopDesign, design_outer_loop
from gtsctl.models.scenario import PAPER_POLES
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError, GtsctlTypeError
from gtsctl.models.fl_law import FL_SINGULAR, fl_torque, fl_transform
from gtsctl.models.registry import CONTROLLERS
from gtsctl.params import TABLE1, GearboxParams
from gtsctl.systems.plants import FRICTION_MODELS, PLANT_KINDS, PLANT_OUTPUT_NAMES, STATE_NAMES, make_plant
from gtsctl.validation import choice, instance, plant_friction, real_scalar
from gtsctl.vocabulary import new_form, retired

__all__ = [
    "CONTROLLERS",
    "Z_SIGNALS",
    "CLOSED_LOOP_OUTPUTS",
    "OPEN_LOOP_OUTPUTS",
    "fl_law_system",
    "outer_loop",
    "fl_blocks",
    "open_loop_torque_block",
    "build_closed_loop",
]

Z_SIGNALS = ["z1", "z2", "z3", "z4"]
CLOSED_LOOP_OUTPUTS = list(PLANT_OUTPUT_NAMES) + ["tau"] + Z_SIGNALS + ["fl_status"]
"""Outputs of the FL closed loop: plant states, q, T_mesh, mode, then tau, z1..z4, fl_status."""
OPEN_LOOP_OUTPUTS = list(PLANT_OUTPUT_NAMES) + ["tau"]
"""Outputs of the open loop (controller ``'none'``)."""


def _check_params(name: str, value) -> GearboxParams:
    return instance(name, value, GearboxParams)


def _check_tau_max(tau_max: float) -> float:
    tau_max = real_scalar("tau_max", tau_max, allow_inf=True, unit="N m")
    if not tau_max > 0.0:  # also rejects NaN; +inf means "no limit"
        raise GtsctlInputError(f"tau_max = {tau_max!r} must be > 0 (inf for no limit) [N m]")
    return tau_max


def _checked_torque(t, xs, v, p, tau_max):
    """(tau, status) of the FL law; a singular law is a GtsctlNumericalError, never a non-finite torque."""
    tau, status = fl_torque(xs, v, p, tau_max)
    if status == FL_SINGULAR or not math.isfinite(tau):
        raise GtsctlNumericalError(
            f"FL law singular at t = {t:.6g} s, x = {[float(v) for v in xs]}: Lg Lf^3 h = 0 "
            f"(Ts'(q) underflowed); give a finite tau_max or a smaller rho"
        )
    return tau, status


def fl_law_system(params: GearboxParams = TABLE1, tau_max: float = math.inf,
                  name: str = "fl") -> ct.NonlinearIOSystem:
    """The feedback-linearizing law of the smooth model as a static ``control.nlsys``.

    The *FL law* alone (input v), not the FL feedback that closes the loop with the outer
    loop (:class:`gtsctl.simulation.events.FLFeedback`; ``docs/vocabulary.md``).

    Inputs ``theta_l, omega_l, theta_m, omega_m`` (the measured state x [rad, rad/s]) and
    ``v`` (outer-loop input [rad/s^4]); outputs ``tau`` [N m], ``z1..z4`` (z = T(x),
    eq. 21 corrected, erratum E11) and ``fl_status`` (FL_OK = 0, FL_SATURATED = 1).

    Parameters
    ----------
    params : GearboxParams
        The *design* model's parameters (the smooth model the law is derived for).
    tau_max : float
        Torque limit [N m]; ``inf`` (default) for none.  With a limit, ``fl_status`` is 1
        wherever it is active and the loop is no longer exactly linear.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        A static system (no states).

    Raises
    ------
    GtsctlNumericalError
        When evaluated at a state where ``Lg Lf^3 h`` underflows (``Ts'(q) -> 0``) and no
        finite ``tau_max`` is given: the law is singular there, and a non-finite torque
        is never returned.

    See Also
    --------
    fl_blocks : the same law as two blocks, for a loop built with ``ct.interconnect``.

    Examples
    --------
    >>> fl = fl_law_system()
    >>> fl.input_labels[-1], fl.output_labels[0]
    ('v', 'tau')
    """
    p = _check_params("params", params).vector()
    tau_max = _check_tau_max(tau_max)

    def outfcn(t, x, u, prm):
        xs = (u[0], u[1], u[2], u[3])
        tau, status = _checked_torque(t, xs, u[4], p, tau_max)
        z1, z2, z3, z4 = fl_transform(xs, p)
        return np.array([tau, z1, z2, z3, z4, status], dtype=float)

    return ct.nlsys(None, outfcn, name=name, inputs=list(STATE_NAMES) + ["v"],
                    outputs=["tau"] + Z_SIGNALS + ["fl_status"])


def fl_blocks(params: GearboxParams = TABLE1, tau_max: float = math.inf
              ) -> tuple[ct.NonlinearIOSystem, ct.NonlinearIOSystem]:
    """The feedback-linearizing law as two static blocks ``(fl_z, fl)``, for ``ct.interconnect``.

    ``fl_z``: inputs ``theta_l, omega_l, theta_m, omega_m``, outputs ``z1..z4`` (z = T(x),
    eq. 21 corrected).  ``fl``: inputs the state and ``v`` [rad/s^4], outputs ``tau`` [N m]
    and ``fl_status``.  Connected by signal names to a plant and an outer loop with inputs
    ``z1..z4, r`` and output ``v``, the loop simulates without the false "algebraic loop"
    of python-control (module notes).  Parameters as :func:`fl_law_system`.

    Parameters
    ----------
    params : GearboxParams
        The design model's parameters.
    tau_max : float
        Torque limit [N m]; ``inf`` for none.

    Returns
    -------
    fl_z, fl : control.NonlinearIOSystem
        The coordinate change and the torque law.

    See Also
    --------
    fl_law_system : the law as one block.
    build_closed_loop : plant, these blocks and the outer loop, joined.

    Examples
    --------
    >>> import control as ct
    >>> from gtsctl.systems.plants import smooth_plant
    >>> fl_z, fl = fl_blocks()
    >>> outer = ct.ss([], [], [], [[-81, -108, -54, -12, 81]], inputs=["z1", "z2", "z3", "z4", "r"],
    ...               outputs=["v"], name="my_outer")
    >>> loop = ct.interconnect([smooth_plant(), fl_z, fl, outer], inputs=["r"], outputs=["theta_l"],
    ...                        check_unused=False)
    >>> res = ct.input_output_response(loop, [0.0, 5.0], 2.0, X0=[2.0, 0.5, 10.0, 1.0])
    >>> round(float(res.outputs[-1]), 3)
    2.0
    """
    p = _check_params("params", params).vector()
    tau_max = _check_tau_max(tau_max)

    def z_out(t, x, u, prm):
        return np.array(fl_transform((u[0], u[1], u[2], u[3]), p), dtype=float)

    def tau_out(t, x, u, prm):
        return np.array(_checked_torque(t, (u[0], u[1], u[2], u[3]), u[4], p, tau_max), dtype=float)

    transform = ct.nlsys(None, z_out, name="fl_z", inputs=list(STATE_NAMES), outputs=Z_SIGNALS)
    torque = ct.nlsys(None, tau_out, name="fl", inputs=list(STATE_NAMES) + ["v"], outputs=["tau", "fl_status"])
    return transform, torque


def outer_loop(design: OuterLoopDesign, name: str = "outer") -> ct.StateSpace:
    """The outer loop of eq. 29 as a static ``control.ss``: v = -k z + M r.

    Inputs ``z1..z4, r``; output ``v``.  ``design`` comes from
    :func:`gtsctl.design.outer_loop.design_outer_loop`.

    Parameters
    ----------
    design : OuterLoopDesign
        Gains k [1/s^4 .. 1/s] and M [1/s^4].
    name : str
        System name.

    Returns
    -------
    control.StateSpace
        Static (no states): inputs ``z1..z4, r``, output ``v`` [rad/s^4].

    See Also
    --------
    fl_blocks : the blocks it feeds.

    Examples
    --------
    >>> from gtsctl.design.outer_loop import design_outer_loop
    >>> outer_loop(design_outer_loop(-3)).D.tolist()      # [-k, M] of eq. 31
    [[-81.0, -108.0, -54.0, -12.0, 81.0]]
    """
    instance("design", design, OuterLoopDesign)
    D = np.hstack([-np.asarray(design.k, dtype=float), [float(design.M)]])[None, :]
    return ct.ss(np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((1, 0)), D,
                 inputs=Z_SIGNALS + ["r"], outputs=["v"], name=name)


def open_loop_torque_block(torque: float = 0.0, name: str = "none") -> ct.NonlinearIOSystem:
    """The 'no controller' block: a constant motor torque ``tau = torque`` [N m], whatever r is.

    Parameters
    ----------
    torque : float
        Motor torque [N m].
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Static: input ``r`` (ignored), output ``tau``.

    See Also
    --------
    build_closed_loop : uses it for ``controller='none'``.

    Examples
    --------
    >>> block = open_loop_torque_block(0.5)
    >>> block.input_labels, block.output_labels
    (['r'], ['tau'])
    """
    torque = real_scalar("open_loop_torque", torque, unit="N m")

    def outfcn(t, x, u, prm):
        return np.array([torque])

    return ct.nlsys(None, outfcn, name=name, inputs=["r"], outputs=["tau"])


@new_form("build_closed_loop(plant, controller, *, params=..., poles=..., tau_max=..., friction=..., ...)", positional=2)
def build_closed_loop(
    plant: str = "smooth",
    controller: str = "fl",
    *,
    params: GearboxParams = TABLE1,
    poles: Sequence[complex] | float = PAPER_POLES,
    tau_max: float = math.inf,
    friction: str = "viscous",
    design_params: GearboxParams | None = None,
    open_loop_torque: float = 0.0,
) -> ct.InterconnectedSystem:
    """The plant closed by the smooth-model FL law and the outer loop (eqs. 19-31).

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
        The plant model (see :mod:`gtsctl.systems.plants`).
    controller : {'fl', 'none'}
        ``'none'``: open loop, the motor torque is the constant ``open_loop_torque``.
    params : GearboxParams
        The plant's parameters (default Table 1; keyword-only, as every entry point).
    poles : complex or sequence of 4 complex
        Closed-loop poles of the linear chain (eq. 31; default all at -3 [1/s]).
    tau_max : float
        FL torque limit [N m] (``inf``: none).
    friction : {'viscous', 'stribeck', 'two-line'}
        Motor friction of the ``'physical'`` plant (ignored by the other two, which use the
        two-line model by definition).
    design_params : GearboxParams, optional
        Parameters of the smooth model the FL law is designed on; default ``params``.
    open_loop_torque : float
        Motor torque of the open loop [N m] (only for ``controller='none'``).

    Returns
    -------
    control.InterconnectedSystem
        Input ``r`` [rad]; states ``<plant>_theta_l`` ... (the plant's four states);
        outputs :data:`CLOSED_LOOP_OUTPUTS` (``'fl'``) or :data:`OPEN_LOOP_OUTPUTS`
        (``'none'``).

    Raises
    ------
    GtsctlInputError
        Unknown plant, controller or friction model; bad poles, parameters or limit.

    See Also
    --------
    gtsctl.simulation.simulator.simulate : runs this loop (event-driven by default).

    Examples
    --------
    >>> import control as ct
    >>> loop = build_closed_loop("smooth")                   # the paper's design, poles at -3
    >>> res = ct.input_output_response(loop, [0.0, 10.0], 2.0, X0=[2.0, 0.5, 10.0, 1.0])
    >>> round(float(res.outputs[0][-1]), 4)                  # theta_l(10 s) -> r = 2
    2.0
    """
    if isinstance(controller, GearboxParams):  # the old order (plant, params, poles, ...), for one release
        raise GtsctlTypeError(f"controller = {controller!r:.60} is a GearboxParams (an old form): the new form is "
                              "build_closed_loop(plant, controller, *, params=..., poles=..., ...)")
    params = _check_params("params", params)
    design_params = params if design_params is None else _check_params("design_params", design_params)
    if plant not in PLANT_KINDS:
        choice("plant", plant, PLANT_KINDS)
    if controller not in CONTROLLERS:
        choice("controller", controller, CONTROLLERS)
    choice("friction", friction, FRICTION_MODELS)
    plant_friction(plant, friction)  # the smooth and hybrid4 models have two-line friction built in
    options = {"friction": friction} if plant == "physical" else {}
    plant_sys = make_plant(plant, params, **options)

    if controller == "none":
        return ct.interconnect(
            [plant_sys, open_loop_torque_block(open_loop_torque)],
            inputs=["r"], outputs=OPEN_LOOP_OUTPUTS, name=f"{plant}_open_loop", params={},
        )

    design = design_outer_loop(poles)
    fl_z, fl = fl_blocks(design_params, tau_max)
    outer = outer_loop(design)
    # explicit name-based connections
    connections = [[f"{plant_sys.name}.tau", "fl.tau"]]
    connections += [[f"fl.{s}", f"{plant_sys.name}.{s}"] for s in STATE_NAMES]
    connections += [[f"fl_z.{s}", f"{plant_sys.name}.{s}"] for s in STATE_NAMES]
    connections += [["fl.v", "outer.v"]]
    connections += [[f"outer.{z}", f"fl_z.{z}"] for z in Z_SIGNALS]
    outlist = [f"{plant_sys.name}.{s}" for s in PLANT_OUTPUT_NAMES]
    outlist += ["fl.tau"] + [f"fl_z.{z}" for z in Z_SIGNALS] + ["fl.fl_status"]
    return ct.interconnect(
        [plant_sys, fl_z, fl, outer], connections=connections,
        inplist=["outer.r"], inputs=["r"], outlist=outlist, outputs=CLOSED_LOOP_OUTPUTS,
        name=f"{plant}_fl_loop", params={},
    )


__getattr__ = retired(__name__)  # a retired name answers with its successor (docs/vocabulary.md)

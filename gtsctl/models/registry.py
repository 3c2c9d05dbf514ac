"""Plant and friction names and their integer codes: the one table every layer reads.

Kernels branch on the integer codes (numba compiles them as constants); the python-control
wrappers, the simulators and the CLI offer the names.
"""

PLANT_SMOOTH = 0
PLANT_HYBRID4 = 1
PLANT_PHYSICAL = 2
PLANT_CODES = {"smooth": PLANT_SMOOTH, "hybrid4": PLANT_HYBRID4, "physical": PLANT_PHYSICAL}
"""Plant name -> code: the smooth two-rule model (eqs. 12-18), the four-rule model
(eqs. 8-11) and the physical two-inertia model with the exact dead zone (eqs. 1-2)."""
PLANT_KINDS = tuple(PLANT_CODES)

FRICTION_VISCOUS = 0
FRICTION_STRIBECK = 1
FRICTION_TWO_LINE = 2
FRICTION_CODES = {"viscous": FRICTION_VISCOUS, "stribeck": FRICTION_STRIBECK, "two-line": FRICTION_TWO_LINE}
"""Motor-friction name -> code: c_m w (viscous), Stribeck with stiction (eq. 3), the two
lines d1/d2 (eqs. 4-7).  The physical plant takes any of them; hybrid4 and smooth use the
two lines."""
FRICTION_MODELS = tuple(FRICTION_CODES)

STATE_NAMES = ("theta_l", "omega_l", "theta_m", "omega_m")
"""The plant's states, in order (eq. 16): load angle [rad], load speed [rad/s], motor angle
[rad], motor speed [rad/s]."""

OUTPUT_NAMES = ("tau", "fl_status", "q", "T_mesh", "mode", "z1", "z2", "z3", "z4")
"""The output rows of a compiled loop run, in order (the fast path's
:func:`~gtsctl.models.loop.closed_loop_outputs` and the hybrid declaration's
:func:`~gtsctl.models.hybrid_gts.gts_outputs`): motor torque [N m], FL status, mesh angle q
[rad], mesh torque [N m], mode code, z1..z4 (eq. 21)."""

ENGINES = ("events", "ivp")
"""What runs a simulated loop (``engine=``): 'events', the event-driven engine (modes as discrete
states, guards located by root finding), or 'ivp', the state-decided right-hand side as
``control.input_output_response`` integrates it.  Not the integrator: that is ``method``."""

CONTROLLERS = ("fl", "none")
"""Controllers of a simulated loop: the FL law with the outer loop (eqs. 21-31), or none (a
constant open-loop torque)."""

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12
"""The default tolerances of every simulation entry point (``rtol=``, ``atol=``; scipy's names),
here once.  1e-8/1e-10 already agree with python-control to 1e-6 rad on every plant, but on
the discontinuous hybrid4 plant both are then 2e-6 rad off the converged solution;
1e-10/1e-12 bring that to 6e-9 rad (docs/fastpath.md)."""

DEFAULT_V_STICK = 1e-6
"""Karnopp band of the Stribeck motor friction in continuous simulation [rad/s] (here, not in
:mod:`gtsctl.systems.plants`, so that the compiled paths -- FastClosedLoop, run_batch, the
sweeps -- read it without importing python-control)."""

__all__ = [
    "STATE_NAMES", "OUTPUT_NAMES", "ENGINES", "CONTROLLERS", "DEFAULT_V_STICK", "DEFAULT_RTOL", "DEFAULT_ATOL",
    "PLANT_SMOOTH", "PLANT_HYBRID4", "PLANT_PHYSICAL", "PLANT_CODES", "PLANT_KINDS",
    "FRICTION_VISCOUS", "FRICTION_STRIBECK", "FRICTION_TWO_LINE", "FRICTION_CODES", "FRICTION_MODELS",
]

"""The GTS plants as hybrid models: modes, fields, guards and transitions, as kernels.

This module *declares* the hybrid models of the geared transmission (hybrid4 with plastic
impacts; physical with viscous, Stribeck or two-line friction; smooth with two-line
friction) for the engine of :mod:`gtsctl.simulation.hybrid`.  All are scalar kernels
(numpy, ``math``, calls to :mod:`~gtsctl.models.dynamics` and ``fl_law``): the scipy
back end calls them from Python, the compiled one hands copies to numba.  No equation
is re-typed (fields ``dynamics.*_rhs_given``, impact ``hybrid4_impact``).
Longer than 500 lines: a declaration is one contract (modes, fields, guards, resets);
split, the omega_m = 0 rules of guards and transitions would sit apart.  (About half the
lines are the kernels' docstrings with their runnable Table 1 examples.)

The state is the plant's x1..x4 followed by the controller's states xc (none for a
constant or the static FL loop); the kernels receive it as the tuple ``(x1, x2, x3, x4, xc)``
with ``xc`` an array.  Transitions reset the plant part only: the controller states are
continuous.

The declaration (the engine calls nothing else):

``gts_initial(x, d) -> (status, mode, x1, x2, x3, x4)``
    Mode consistent with the initial state (hybrid4 on a flank: plastic impact first).
``gts_field(t, x, mode, d) -> (dx1, dx2, dx3, dx4)``
    The smooth field of a frozen mode (continued smoothly past its guards).
``gts_controller_field(t, x, mode, d, out)``
    out[:] = d xc/dt, the controller states' derivatives (nothing when there are none).
``gts_direction(i, mode, d) -> int``
    Crossing direction of guard ``i`` in ``mode``: +1 (g rises through 0), -1, or 0 when
    the guard is not active in that mode.
``gts_guard(i, t, x, mode, d) -> float``
    Guard function g_i; the event is g_i crossing 0 in its direction.
``gts_transition(i, t, x, mode, d) -> (mode, x1, x2, x3, x4)``
    New mode and reset state when guard ``i`` fired at (t, x) in ``mode``.
``gts_code(mode, d) -> int``, ``gts_outputs(t, x, mode, d) -> tuple``
    The public mode code (bit flags of :mod:`~gtsctl.models.dynamics`) and the output row.

The controller is part of the data: a constant torque, or the FL law with the outer loop
(:func:`gtsctl.models.loop.fl_feedback_torque`), evaluated on the mode's side of
omega_m = 0 (so sign(omega_m) inside the law switches with the plant's friction).

A mode is one integer: :func:`mode_pack` (region, side, line, hold), see
:func:`mode_name`.  ``d`` is a :class:`~gtsctl.models.contracts.GtsData` (plant
parameters ``p``, design parameters ``pd``, the loop's configuration ``c``: plant and
friction codes, controller kind and gains, sliding policy).  ``docs/events.md`` has the table of guards and transitions.
"""

from __future__ import annotations

import math

import numpy as np

from gtsctl.models.backlash import smooth_dead_zone
from gtsctl.models.dynamics import (
    MODE_CONTACT, MODE_HIGH_SPEED, MODE_STUCK, dead_zone_branch, hybrid4_contact_torque_given, hybrid4_impact,
    hybrid4_rhs_given, motor_friction_branch, physical_rhs_given, smooth_rhs_given,
)
from gtsctl.models.fl_law import FL_SINGULAR, fl_state_finite, fl_torque_given, fl_transform, outer_loop_input, smooth_fl_terms
from gtsctl.models.friction import switching_speed
from gtsctl.models.loop import linear_controller_buffer, linear_controller_field, linear_controller_output
from gtsctl.models.registry import FRICTION_STRIBECK, FRICTION_TWO_LINE, OUTPUT_NAMES, PLANT_HYBRID4, PLANT_PHYSICAL

__all__ = [
    "CTRL_CONSTANT", "CTRL_FL", "CTRL_LINEAR", "CTRL_FL_LINEAR", "CTRL_TABLE", "MODE_STRIDE", "SLIDE_STICK", "SLIDE_CROSS", "SIGN_ZERO", "SIGN_TORQUE",
    "HOLD_NONE", "HOLD_STICTION", "HOLD_FILIPPOV", "HOLD_THROUGH",
    "G_RIGHT", "G_LEFT", "G_MESH", "G_ZERO", "G_LINE", "G_JUMP", "G_BREAKAWAY", "G_SLIP_UP", "G_SLIP_DOWN",
    "G_SAMPLE", "N_GUARDS", "N_OUTPUTS", "OUTPUT_NAMES", "TINY_SPEED", "SLACK_ACC", "JUMP_RTOL",
    "mode_pack", "mode_unpack", "mode_name",
    "gts_initial", "gts_field", "gts_controller_field", "gts_direction", "gts_guard", "gts_knot", "gts_transition", "gts_code", "gts_outputs",
    "gts_torque", "gts_controller_torque", "table_torque", "jump_excess", "net_acceleration",
    "data_buffer", "buffer_parts",
]

CTRL_CONSTANT, CTRL_FL, CTRL_LINEAR, CTRL_FL_LINEAR, CTRL_TABLE = 0, 1, 2, 3, 4
"""Controller kinds: a constant torque; the FL law with the static outer loop v = M r - k z
(eq. 29); a linear controller with states, tau = C xc + D [r, x1..x4] (e.g. the PID loop);
the FL law with a linear outer loop with states, v = C xc + D [r, z1..z4] (a user's own);
a tabulated torque tau(t) (a measured record, open loop: :func:`table_torque` on the data's
``tab``, one sample interval per mode, the sample instants the guard ``G_SAMPLE``)."""
MODE_STRIDE = 72
"""The mode integer is ``mode_pack(...) + MODE_STRIDE * k``: k the sample interval of a
tabulated input (CTRL_TABLE; 0 otherwise), so the field of a mode is that interval's torque,
continued smoothly past the next sample instant as every field is past its guards."""
SLIDE_STICK, SLIDE_CROSS = 0, 1
SIGN_ZERO, SIGN_TORQUE = 0, 1
"""What sign(omega_m) the FL law uses with the motor held at omega_m = 0 exactly (the knife
edge of its friction compensation a_i sign(omega_m)): SIGN_ZERO, sign(0) = 0, no compensation
at rest (default: the law cancels the friction of a moving motor only); SIGN_TORQUE, the sign
of the torque the law commands without compensation (friction feed-forward in the commanded
direction, as a drive with a torque-sign compensator does)."""

TINY_SPEED = 1e-300
"""|omega_m| [rad/s] at which one-sided limits at omega_m = 0 are evaluated.

A controller such as the FL law contains sign(omega_m); at omega_m = +-1e-300 it returns
its one-sided limits while every continuous term is unchanged to the last bit.
"""
SLACK_ACC = 1e-9
"""Rounding slack [rad/s^2] when a just-fired stuck-mode guard is trusted (see select_at_zero)."""
JUMP_RTOL = 1e-9
"""Relative size below which the closed-loop jump of d omega_m/dt at omega_m = 0 is removable.

At an omega_m = 0 crossing the one-sided accelerations a+ and a- [rad/s^2] are compared:
if |a+ - a-| <= JUMP_RTOL (|a+| + |a-| + J0), with J0 the plant's own (open-loop) friction
jump there, the closed-loop field is continuous across omega_m = 0 up to rounding (the FL
law cancels the friction jump: the rounding residue is ~1e-14 rad/s^2 against J0 = 100
rad/s^2 for Table 1), and the motor passes through omega_m = 0 without events (mode
``HOLD_THROUGH``).  A real discontinuity (open loop: |a+ - a-| = J0) is never removable.
"""

# why a motor at omega_m = 0 stays there (hold), or passes through (HOLD_THROUGH)
HOLD_NONE, HOLD_STICTION, HOLD_FILIPPOV, HOLD_THROUGH = 0, 1, 2, 3
# which stuck-mode guard just fired (select_at_zero trusts it)
EXIT_NONE, EXIT_BREAKAWAY, EXIT_SLIP_UP, EXIT_SLIP_DOWN = 0, 1, 2, 3

# guard indices
G_RIGHT = 0  # q - alpha_r: hybrid4 gap closes on the right flank / physical corner
G_LEFT = 1  # q + alpha_l
G_MESH = 2  # hybrid4 in contact: the constraint torque T reverses
G_ZERO = 3  # omega_m = 0 (friction with a jump there)
G_LINE = 4  # |omega_m| = v_sw (two-line friction, eq. 6)
G_JUMP = 5  # passing through omega_m = 0: a friction jump appears in the closed-loop field
G_BREAKAWAY = 6  # stuck by stiction: |A| - F_s rises through 0
G_SLIP_UP = 7  # stuck by Filippov sliding: the field on the + side turns away from omega_m = 0
G_SLIP_DOWN = 8  # ... on the - side
G_SAMPLE = 9  # tabulated input: t - t_{k+1}, the next sample instant (the interval index advances)
N_GUARDS = 10

N_OUTPUTS = 9  # len(OUTPUT_NAMES), the rows of gts_outputs


# --------------------------------------------------------------------------------------
# modes
# --------------------------------------------------------------------------------------
def mode_pack(region, side, line, hold):
    """One integer for a mode (region, side, line, hold): the engine's mode number.

    ``(region + 1) + 3 (side + 1) + 9 (line - 1) + 18 hold``, one-to-one on region, side in
    {-1, 0, 1}, line in {1, 2}, hold in HOLD_* (0..3); :func:`mode_unpack` inverts it.

    Parameters
    ----------
    region : int
        Dead-zone branch (physical) or contact flank (hybrid4): +1 right, 0 gap, -1 left
        (always 0 for the smooth plant).
    side : int
        Friction branch sign(omega_m), +1 or -1; 0 when the motor is held at omega_m = 0.
    line : int
        Two-line friction line: 1 for |omega_m| <= v_sw, 2 beyond (eq. 6); 1 for the other
        frictions.
    hold : int
        HOLD_STICTION / HOLD_FILIPPOV (why a held motor stays), HOLD_THROUGH (moving through
        a removable omega_m = 0), HOLD_NONE.

    Returns
    -------
    int
        The packed mode, 0..71.

    See Also
    --------
    mode_unpack, mode_name, gts_code : the public bit flags of a mode.

    Examples
    --------
    >>> mode_pack(0, 1, 1, HOLD_NONE), mode_pack(1, 1, 1, HOLD_NONE)   # 1 + 3*2; one region up
    (7, 8)
    >>> mode_pack(-1, 0, 2, HOLD_STICTION)                          # 0 + 3*1 + 9*1 + 18*1
    30
    """
    return (region + 1) + 3 * (side + 1) + 9 * (line - 1) + 18 * hold


def mode_unpack(mode):
    """(region, side, line, hold) of a packed mode: the inverse of :func:`mode_pack`.

    Parameters
    ----------
    mode : int
        A packed mode (0..71).

    Returns
    -------
    region : int
        +1 right flank / dead-zone branch, 0 gap, -1 left.
    side : int
        sign(omega_m) of the friction branch, 0 held at omega_m = 0.
    line : int
        Two-line friction line, 1 or 2.
    hold : int
        HOLD_NONE, HOLD_STICTION, HOLD_FILIPPOV or HOLD_THROUGH.

    See Also
    --------
    mode_pack, mode_name

    Examples
    --------
    >>> mode_unpack(30)                       # the mode_pack example: left, held, line 2, stiction
    (-1, 0, 2, 1)
    >>> import itertools                      # the round trip over every combination
    >>> combos = list(itertools.product((-1, 0, 1), (-1, 0, 1), (1, 2), range(4)))
    >>> all(mode_unpack(mode_pack(*m)) == m for m in combos), len({mode_pack(*m) for m in combos})
    (True, 72)
    """
    return mode % 3 - 1, (mode // 3) % 3 - 1, (mode // 9) % 2 + 1, (mode // 18) % 4


def mode_name(mode: int) -> str:
    """Readable name of a packed mode, e.g. ``'contact right, side +, line 1'``.

    Parameters
    ----------
    mode : int
        A packed mode (:func:`mode_pack`).

    Returns
    -------
    str
        Region, side, line and (when held or passing through) the hold, comma-separated.

    See Also
    --------
    mode_pack, gtsctl.models.dynamics.describe_mode : the names of the public mode codes.

    Examples
    --------
    >>> mode_name(mode_pack(1, 1, 1, HOLD_NONE))
    'contact right, side +, line 1'
    >>> mode_name(mode_pack(0, 0, 1, HOLD_FILIPPOV))
    'gap, held at omega_m = 0, line 1, Filippov sliding'
    """
    region, side, line, hold = mode_unpack(int(mode))
    words = [{1: "contact right", 0: "gap", -1: "contact left"}[region]]
    words.append({1: "side +", -1: "side -", 0: "held at omega_m = 0"}[side])
    words.append(f"line {line}")
    if hold:
        words.append({HOLD_STICTION: "stiction", HOLD_FILIPPOV: "Filippov sliding",
                      HOLD_THROUGH: "passing through omega_m = 0"}[hold])
    if mode >= MODE_STRIDE:
        words.append(f"sample interval {int(mode) // MODE_STRIDE}")
    return ", ".join(words)


def _has_jump(c):
    """Whether the closed-loop field may jump at omega_m = 0: the plant's friction (two-line,
    Stribeck) or the FL law's, whose friction compensation is the smooth model's two lines
    (sign(omega_m) a1, eq. 6) whatever the plant: on a viscous plant it adds a jump of
    2 a1 / J_m that the plant does not have (until stop 28 no event located it)."""
    return (c.friction == FRICTION_TWO_LINE or c.friction == FRICTION_STRIBECK or c.ctrl == CTRL_FL
            or c.ctrl == CTRL_FL_LINEAR)


def _sgn(v):
    if v > 0.0:
        return 1
    return -1


def _effective(x, mode):
    """The frozen mode at state x: in HOLD_THROUGH the side follows sign(omega_m)."""
    region, side, line, hold = mode_unpack(mode)
    if hold == HOLD_THROUGH and x[3] != 0.0:
        s = _sgn(x[3])
        if s != side:
            return mode_pack(region, s, line, hold) + (mode - mode % MODE_STRIDE)
    return mode


def gts_code(mode, d):
    """Public mode code of ``mode``: MODE_CONTACT | MODE_HIGH_SPEED | MODE_STUCK bit flags.

    The code results and plots carry (:func:`gtsctl.models.dynamics.describe_mode`):
    contact for a flank or dead-zone branch, high speed on two-line friction's line 2 of a
    moving motor, stuck for a motor held at omega_m = 0.

    Parameters
    ----------
    mode : int
        A packed mode (:func:`mode_pack`).
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`); its friction code
        decides whether line 2 means high speed.

    Returns
    -------
    int
        The bit flags of :mod:`~gtsctl.models.dynamics`.

    See Also
    --------
    mode_name, gts_outputs : the code is the output ``mode``.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))   # open loop, tau = 3 N m
    >>> gts_code(mode_pack(1, 1, 2, HOLD_NONE), d)        # right flank, line 2: MODE_CONTACT | MODE_HIGH_SPEED = 1 | 2
    3
    >>> gts_code(mode_pack(0, 0, 1, HOLD_STICTION), d)    # gap, motor held: MODE_STUCK
    4
    """
    region, side, line, hold = mode_unpack(mode)
    code = 0
    if region != 0:
        code |= MODE_CONTACT
    if d.c.friction == FRICTION_TWO_LINE and line == 2 and side != 0:
        code |= MODE_HIGH_SPEED
    if side == 0:
        code |= MODE_STUCK
    return code


# --------------------------------------------------------------------------------------
# controller and fields
# --------------------------------------------------------------------------------------
def gts_controller_torque(t, x, d):
    """(tau [N m], FL status) of the loop's controller at (t, x), as ``d.c.ctrl`` says.

    CTRL_CONSTANT: ``tau0``; CTRL_FL: the FL law (eq. 23 corrected) fed by the outer loop
    v = M r - k z (eq. 29); CTRL_LINEAR: the linear controller of ``d.aux`` on (r, x1..x4);
    CTRL_FL_LINEAR: the FL law fed by the linear controller on (r, z1..z4).  sign(omega_m)
    inside the law is taken from x as given (:func:`gts_field` passes the mode's side).
    The torque of the hybrid declaration's *controller* (any of the four kinds), not only the
    FL feedback (``docs/vocabulary.md``).

    Parameters
    ----------
    t : float
        Time [s] (the controllers are time-invariant; kept for the declaration's signature).
    x : tuple
        (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], xc), ``xc`` the
        controller states (float array, empty when there are none).
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`).

    Returns
    -------
    tau : float
        Motor torque [N m].
    status : int
        FL_OK, FL_SATURATED or FL_SINGULAR of :mod:`~gtsctl.models.fl_law` (0, FL_OK, for the
        constant and linear controllers).

    See Also
    --------
    gtsctl.models.loop.fl_feedback_torque : the same FL loop on the fast path.
    gtsctl.models.loop.linear_controller_output

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))
    >>> gts_controller_torque(0.0, (0.0, 0.0, 0.0, 0.0, np.zeros(0)), d)      # the constant tau0
    (3.0, 0)

    A PI controller tau = (r - theta_l) + 0.2 xc, xc' = r - theta_l (A = 0, B = [1, -1, 0, 0, 0],
    C = 0.2, D = [1, -1, 0, 0, 0]), at r = 2 rad, theta_l = 1.5 rad, xc = 0.5 rad s:

    >>> lc = (np.zeros((1, 1)), np.array([[1.0, -1.0, 0, 0, 0]]), np.array([[0.2]]), np.array([[1.0, -1.0, 0, 0, 0]]))
    >>> dl = gts_data(p, p, gts_config("physical", "viscous", linear="torque", r=2.0), lc)
    >>> tau, status = gts_controller_torque(0.0, (1.5, 0.0, 7.5, 0.0, np.array([0.5])), dl)
    >>> round(float(tau), 12), status                                      # 0.5 + 0.2 * 0.5
    (0.6, 0)
    """
    c = d.c
    if c.ctrl == CTRL_CONSTANT:
        return c.tau0, 0
    if c.ctrl == CTRL_LINEAR:
        return linear_controller_output(x[4], c.r, x[0], x[1], x[2], x[3], d.aux, _lc_at(d.aux)), 0
    # the FL law as in loop.fl_feedback_torque, fed by eq. 29 or by the linear outer loop; one
    # copy of the law in the compiled field (it is inlined at every call site)
    if not fl_state_finite(x, 0.0):
        return math.nan, FL_SINGULAR
    terms = smooth_fl_terms(x, d.pd)  # once: z = T(x) and the torque share them
    z1, z2, z3, z4 = terms[0], terms[1], terms[2], terms[3]
    if c.ctrl == CTRL_FL:
        v = outer_loop_input(z1, z2, z3, z4, c.k1, c.k2, c.k3, c.k4, c.M, c.r)
    else:
        v = linear_controller_output(x[4], c.r, z1, z2, z3, z4, d.aux, _lc_at(d.aux))
    if not math.isfinite(v):
        return math.nan, FL_SINGULAR
    return fl_torque_given(terms, v, c.tau_max)


def gts_controller_field(t, x, mode, d, out):
    """out[:] = d xc/dt, the controller states' derivatives (linear controllers; none for the others).

    CTRL_LINEAR: A xc + B [r, x1..x4]; CTRL_FL_LINEAR: A xc + B [r, z1..z4] with z the FL
    coordinates (eq. 21) on the design parameters; the constant and static FL controllers have
    no states and leave ``out`` untouched.

    Parameters
    ----------
    t : float
        Time [s].
    x : tuple
        (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], xc), ``xc`` the
        controller states (float array of length n_c).
    mode : int
        The packed mode (the controller field does not depend on it: the states are continuous).
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`), its linear controller
        ``(A, B, C, D)`` in ``d.aux``.
    out : ndarray
        (n_c,) float array, overwritten with d xc/dt [controller-state units per s].

    Returns
    -------
    None
        The derivatives are written into ``out`` (no allocation in the compiled engine).

    See Also
    --------
    gts_controller_torque, gtsctl.models.loop.linear_controller_field

    Examples
    --------
    The PI controller of :func:`gts_controller_torque` (xc' = r - theta_l) at r = 2 rad, theta_l = 1.5 rad:

    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> lc = (np.zeros((1, 1)), np.array([[1.0, -1.0, 0, 0, 0]]), np.array([[0.2]]), np.array([[1.0, -1.0, 0, 0, 0]]))
    >>> dl = gts_data(p, p, gts_config("physical", "viscous", linear="torque", r=2.0), lc)
    >>> out = np.zeros(1)
    >>> gts_controller_field(0.0, (1.5, 0.0, 7.5, 0.0, np.array([0.5])), mode_pack(0, 1, 1, HOLD_NONE), dl, out)
    >>> out.tolist()                                                       # r - theta_l
    [0.5]
    """
    c = d.c
    if c.ctrl == CTRL_LINEAR:
        linear_controller_field(x[4], c.r, x[0], x[1], x[2], x[3], d.aux, _lc_at(d.aux), out)
    elif c.ctrl == CTRL_FL_LINEAR:
        z1, z2, z3, z4 = fl_transform(x, d.pd)
        linear_controller_field(x[4], c.r, z1, z2, z3, z4, d.aux, _lc_at(d.aux), out)


def data_buffer(lc, tab):
    """The one float64 buffer ``GtsData.aux`` of a linear controller and a table.

    Layout: [n_c, n_tab, the table's n_tab rows (t_k, tau_k, s_k), then the linear controller
    A (n_c, n_c), B (n_c, 5), C (1, n_c), D (1, 5)] (row-major,
    :func:`~gtsctl.models.loop.linear_controller_buffer`).  One array instead of five: numba
    passes every array as seven or nine machine words with a reference count, at every call of
    every kernel that takes the data.

    Parameters
    ----------
    lc : tuple of 4 array_like
        The linear controller (A, B, C, D) (no states: A (0, 0), B (0, 5), C (1, 0), D (1, 5)).
    tab : array_like, shape (n_tab, 3)
        Tabulated torque rows (:func:`table_torque`); (0, 3) for none.

    Returns
    -------
    ndarray, shape (2 + 3 n_tab + n_c^2 + 6 n_c + 5,)

    See Also
    --------
    buffer_parts : the inverse.

    Examples
    --------
    >>> aux = data_buffer((np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((1, 0)), np.ones((1, 5))), np.zeros((0, 3)))
    >>> aux.tolist()                          # n_c = 0, no table; D = [1, 1, 1, 1, 1]
    [0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    >>> [m.shape for m in buffer_parts(aux)[0]], buffer_parts(aux)[1].shape
    ([(0, 0), (0, 5), (1, 0), (1, 5)], (0, 3))
    """
    A, B, C, D = (np.asarray(m, dtype=float) for m in lc)
    tab = np.reshape(np.asarray(tab, dtype=float), (-1, 3))
    return np.ascontiguousarray(np.concatenate([[float(A.shape[0]), float(tab.shape[0])], tab.ravel(),
                                                linear_controller_buffer(A, B, C, D)]))


def buffer_parts(aux):
    """((A, B, C, D), tab) from a :func:`data_buffer` (copies, for Python code and messages).

    Parameters
    ----------
    aux : ndarray
        A buffer of :func:`data_buffer`.

    Returns
    -------
    lc : tuple of 4 ndarray
        A (n_c, n_c), B (n_c, 5), C (1, n_c), D (1, 5).
    tab : ndarray, shape (n_tab, 3)

    See Also
    --------
    data_buffer

    Examples
    --------
    A PI controller (one state) and a two-row table, packed and read back:

    >>> lc = ([[0.0]], [[1.0, -1.0, 0, 0, 0]], [[0.2]], [[1.0, -1.0, 0, 0, 0]])
    >>> (A, B, C, D), tab = buffer_parts(data_buffer(lc, [[0.0, 1.0, 10.0], [0.1, 2.0, 0.0]]))
    >>> C.tolist(), D.shape, tab[1].tolist()
    ([[0.2]], (1, 5), [0.1, 2.0, 0.0])
    """
    n, m = int(aux[0]), int(aux[1])
    o = 2 + 3 * m
    tab = np.array(aux[2:o]).reshape(m, 3)
    sizes = ((n, n), (n, 5), (1, n), (1, 5))
    parts = []
    for shape in sizes:
        k = shape[0] * shape[1]
        parts.append(np.array(aux[o:o + k]).reshape(shape))
        o += k
    return tuple(parts), tab


def _lc_at(aux):
    """Index of the linear controller in a :func:`data_buffer`."""
    return 2 + 3 * int(aux[1])


def table_torque(t, k, tab):
    """The tabulated torque of sample interval ``k`` at time t [N m]: tau_k + s_k (t - t_k).

    ``tab`` rows are (t_k [s], tau_k [N m], s_k [N m/s]): s_k = 0 for a zero-order hold,
    the slope to the next sample for linear interpolation (0 on the last row: the last value
    is held).  Beyond t_{k+1} the line of interval k continues (the frozen mode's field is
    smooth past its guard; the guard G_SAMPLE moves the run to interval k + 1 exactly there).

    Parameters
    ----------
    t : float
        Time [s].
    k : int
        Sample interval (the mode's ``mode // MODE_STRIDE``).
    tab : ndarray
        The data's buffer (:func:`data_buffer`), which holds the table's rows
        (:class:`gtsctl.simulation.tabulated.TabulatedInput` builds them).

    Returns
    -------
    float
        Motor torque [N m].

    See Also
    --------
    gts_controller_torque, gts_guard : G_SAMPLE is t - t_{k+1}.

    Examples
    --------
    >>> rows = np.array([[0.0, 1.0, 10.0], [0.1, 2.0, 0.0]])   # linear from 1 N m to 2 N m over 0.1 s
    >>> none = (np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((1, 0)), np.zeros((1, 5)))
    >>> aux = data_buffer(none, rows)
    >>> float(table_torque(0.05, 0, aux)), float(table_torque(0.2, 1, aux))
    (1.5, 2.0)
    """
    i = 2 + 3 * k
    return tab[i + 1] + tab[i + 2] * (t - tab[i])


def _torque(t, x, side, k, d):
    """Controller torque and status with sign(omega_m) frozen to ``side`` (0: omega_m = 0), in sample interval k."""
    if d.c.ctrl == CTRL_TABLE:
        return table_torque(t, k, d.aux), 0
    if _has_jump(d.c) and (side == 0 or x[3] * side <= 0.0):
        if side == 0 and d.c.sign_at_rest == SIGN_TORQUE:
            # held at omega_m = 0: compensate friction in the direction the law commands
            tau0, status = gts_controller_torque(t, (x[0], x[1], x[2], 0.0, x[4]), d)
            s = 1 if tau0 > 0.0 else (-1 if tau0 < 0.0 else 0)
            return gts_controller_torque(t, (x[0], x[1], x[2], s * TINY_SPEED, x[4]), d)
        # the controller sees the mode's side of omega_m = 0 (its one-sided limit)
        return gts_controller_torque(t, (x[0], x[1], x[2], side * TINY_SPEED, x[4]), d)
    return gts_controller_torque(t, x, d)


def gts_torque(t, x, mode, d):
    """(tau [N m], FL status) at (t, x) in ``mode``: the controller torque of the output row.

    The loop's controller with sign(omega_m) frozen to the side of the mode in effect at x
    (:func:`_effective`): the ``tau`` and ``fl_status`` of :func:`gts_outputs`, which calls
    it, and what the batch kernel's peak_torque reads on the dense samples (without the rest
    of the row).

    Parameters
    ----------
    t : float
        Time [s].
    x : tuple
        (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], xc).
    mode : int
        The packed mode (the frozen mode of the step the sample lies in).
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`).

    Returns
    -------
    tau : float
        Motor torque [N m].
    status : int
        FL status (:func:`gts_controller_torque`).

    See Also
    --------
    gts_outputs, gts_controller_torque

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))
    >>> gts_torque(0.0, (0.0, 0.0, 0.0005, 1.0, np.zeros(0)), mode_pack(0, 1, 2, HOLD_NONE), d)   # the constant tau0
    (3.0, 0)
    """
    region, side, line, hold = mode_unpack(_effective(x, mode))
    return _torque(t, x, side, mode // MODE_STRIDE, d)


def _plant_field(x, tau, region, f_m, d):
    """dx of the moving motor with friction f_m in dead-zone branch / contact ``region``."""
    p = d.p
    if d.c.plant == PLANT_HYBRID4:
        return hybrid4_rhs_given(x, tau, p, region != 0, f_m)
    if d.c.plant == PLANT_PHYSICAL:
        T = dead_zone_branch(x[2] - p.k_g * x[0], region, p)
        return physical_rhs_given(x, tau, p, T, f_m)
    return smooth_rhs_given(x, tau, p, f_m)


def gts_field(t, x, mode, d):
    """The smooth field of the frozen ``mode`` at (t, x): (theta_l', omega_l', theta_m', omega_m').

    The mode fixes the dead-zone branch or contact, the friction branch (side, line) and what
    sign(omega_m) the controller sees; the field is continued smoothly past the mode's guards
    (where the solver's trial stages may land).  Held at omega_m = 0 (side 0) the motor rests
    (hybrid4 in contact: the whole pair rests); the plant parts are ``dynamics.*_rhs_given``.

    Parameters
    ----------
    t : float
        Time [s].
    x : tuple
        (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], xc), ``xc`` the
        controller states (float array).
    mode : int
        The packed mode (:func:`mode_pack`).
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`).

    Returns
    -------
    tuple of 4 floats
        x' [rad/s, rad/s^2, rad/s, rad/s^2] of the plant (the controller's: :func:`gts_controller_field`).

    See Also
    --------
    gts_guard, gts_transition, gtsctl.models.dynamics.hybrid4_rhs_given

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))   # open loop, tau = 3 N m
    >>> xc = np.zeros(0)                                                  # no controller states

    On the right flank at rest the pair accelerates with the reflected inertia (E4):
    (tau - a1) / (J_m + J_l/k_g^2) = (3 - 1.5) / (0.01 + 0.5/25) = 50 rad/s^2, the load at 50/k_g:

    >>> [round(v, 9) for v in gts_field(0.0, (0.0, 0.0, 0.001, 0.0, xc), mode_pack(1, 1, 1, HOLD_NONE), d)]
    [0.0, 10.0, 0.0, 50.0]

    In the gap on line 1 the free motor keeps line 1 past v_sw (frozen mode): at omega_m = 1 rad/s,
    (tau - a1 - b1 * 1) / J_m = (3 - 1.5 + 2.2) / 0.01 = 370 rad/s^2:

    >>> round(gts_field(0.0, (0.0, 0.0, 0.0, 1.0, xc), mode_pack(0, 1, 1, HOLD_NONE), d)[3], 9)
    370.0
    """
    region, side, line, hold = mode_unpack(_effective(x, mode))
    tau, status = _torque(t, x, side, mode // MODE_STRIDE, d)
    if side == 0:
        if d.c.plant == PLANT_HYBRID4 and region != 0:
            return 0.0, 0.0, 0.0, 0.0  # the rigid pair at rest
        d0, d1, d2, d3 = _plant_field(x, tau, region, 0.0, d)
        return d0, d1, 0.0, 0.0  # motor held, load free
    f_m = motor_friction_branch(x[3], d.p, d.c.friction, side, line)
    return _plant_field(x, tau, region, f_m, d)


def _acc_at_zero(t, x, region, side, f_m, k, d):
    """d omega_m/dt at omega_m = 0 (side +-1: one-sided limit; 0: exactly 0) with friction f_m."""
    w1 = x[1]
    if d.c.plant == PLANT_HYBRID4 and region != 0:
        w1 = side * TINY_SPEED / d.p.k_g
    xe = (x[0], w1, x[2], side * TINY_SPEED, x[4])
    tau, status = _torque(t, xe, side, k, d)
    return _plant_field(xe, tau, region, f_m, d)[3]


def net_acceleration(t, x, region, side, d, k=0):
    """One-sided d omega_m/dt just beside omega_m = 0 on ``side``, with sliding friction there.

    The closed-loop acceleration at omega_m = side * TINY_SPEED: the controller sees that side
    (its sign(omega_m) one-sided limit), the friction is the sliding one of that side (line 1).
    Its sign decides sticking (Filippov: both sides point at omega_m = 0) and which way a motor
    leaves 0.  hybrid4 in contact moves the pair (reflected inertia, erratum E4).

    Parameters
    ----------
    t : float
        Time [s].
    x : tuple
        (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], xc); omega_m is
        replaced by +-TINY_SPEED.
    region : int
        Dead-zone branch / contact flank (+1, 0, -1).
    side : int
        +1 or -1: the side of omega_m = 0.
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`).
    k : int
        Sample interval of a tabulated input (CTRL_TABLE; unused otherwise).

    Returns
    -------
    float
        d omega_m/dt [rad/s^2].

    See Also
    --------
    jump_excess, gts_guard : the slip guards G_SLIP_UP / G_SLIP_DOWN are its values.

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))   # open loop, tau = 3 N m
    >>> x = (0.0, 0.0, 0.001, 0.0, np.zeros(0))
    >>> [float(net_acceleration(0.0, x, 0, s, d)) for s in (1, -1)]      # gap: (3 -+ a1)/J_m, a1 = 1.5
    [150.0, 450.0]
    >>> [float(net_acceleration(0.0, x, 1, s, d)) for s in (1, -1)]      # right flank: (3 -+ 1.5)/0.03
    [50.0, 150.0]
    """
    f = motor_friction_branch(side * TINY_SPEED, d.p, d.c.friction, side, 1)
    return _acc_at_zero(t, x, region, side, f, k, d)


def jump_excess(t, x, region, d, k=0):
    """|a+ - a-| - JUMP_RTOL (|a+| + |a-| + J0) [rad/s^2] at omega_m = 0 (<= 0: removable).

    a+-: closed-loop one-sided d omega_m/dt (:func:`net_acceleration`); J0: the same jump
    with zero torque, the plant's own friction jump.  The FL law cancels the friction jump
    (a+ = a- up to rounding), so its motor passes through omega_m = 0 without events
    (HOLD_THROUGH); an open loop keeps the full jump |a+ - a-| = J0.

    Parameters
    ----------
    t : float
        Time [s].
    x : tuple
        (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], xc).
    region : int
        Dead-zone branch / contact flank (+1, 0, -1).
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`).
    k : int
        Sample interval of a tabulated input (CTRL_TABLE; unused otherwise).

    Returns
    -------
    float
        [rad/s^2]; the guard G_JUMP of a motor passing through omega_m = 0.

    See Also
    --------
    net_acceleration, JUMP_RTOL

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> from gtsctl.design.outer_loop import design_outer_loop
    >>> p = TABLE1.vector()
    >>> x = (0.0, 0.0, 0.0, 0.0, np.zeros(0))

    Open loop (tau = 3 N m) in the gap: a+ = 150, a- = 450, J0 = 2 a1/J_m = 300 rad/s^2, so
    300 - 1e-9 (150 + 450 + 300):

    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))
    >>> round(jump_excess(0.0, x, 0, d), 7)
    299.9999991

    The FL loop (poles -3, r = 2 rad) on the smooth plant it is designed on cancels the jump:

    >>> dfl = gts_data(p, p, gts_config("smooth", "two-line", design=design_outer_loop([-3, -3, -3, -3]), r=2.0))
    >>> bool(jump_excess(0.0, x, 0, dfl) <= 0.0)
    True
    """
    a_up = net_acceleration(t, x, region, 1, d, k)
    a_down = net_acceleration(t, x, region, -1, d, k)
    j_up = 0.0
    j_down = 0.0
    for side in (1, -1):
        w1 = x[1]
        if d.c.plant == PLANT_HYBRID4 and region != 0:
            w1 = side * TINY_SPEED / d.p.k_g
        xe = (x[0], w1, x[2], side * TINY_SPEED, x[4])
        f = motor_friction_branch(xe[3], d.p, d.c.friction, side, 1)
        a0 = _plant_field(xe, 0.0, region, f, d)[3]
        if side > 0:
            j_up = a0
        else:
            j_down = a0
    scale = abs(a_up) + abs(a_down) + abs(j_up - j_down)
    return abs(a_up - a_down) - JUMP_RTOL * scale


def _breakaway(t, x, region, k, d):
    """> 0 iff |applied torque| > F_s at omega_m = 0 (scaled by 1/inertia)."""
    F_s = d.p.F_s
    return max(_acc_at_zero(t, x, region, 0, F_s, k, d), -_acc_at_zero(t, x, region, 0, -F_s, k, d))


def _contact_torque(t, x, mode, d):
    """Constraint torque T of the rigid pair (hybrid4) in ``mode`` [N m]."""
    region, side, line, hold = mode_unpack(_effective(x, mode))
    tau, status = _torque(t, x, side, mode // MODE_STRIDE, d)
    f_m = motor_friction_branch(x[3], d.p, d.c.friction, side, line)
    return hybrid4_contact_torque_given(x, tau, d.p, f_m)[1]


# --------------------------------------------------------------------------------------
# guards
# --------------------------------------------------------------------------------------
def gts_direction(i, mode, d):
    """Crossing direction of guard ``i`` in ``mode``: +1 (g rises through 0), -1, 0 not a guard there.

    Parameters
    ----------
    i : int
        Guard index G_RIGHT .. G_SLIP_DOWN (0 .. N_GUARDS - 1).
    mode : int
        The packed mode (:func:`mode_pack`).
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`): plant and friction
        codes decide which guards exist.

    Returns
    -------
    int
        +1, -1 or 0.

    See Also
    --------
    gts_guard, gts_transition

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))

    In the gap, moving forward on line 1: q rises to alpha_r (G_RIGHT +1) or falls to -alpha_l
    (G_LEFT -1), omega_m falls through 0 (G_ZERO, -side), |omega_m| rises through v_sw (G_LINE +1):

    >>> [gts_direction(i, mode_pack(0, 1, 1, HOLD_NONE), d) for i in range(N_GUARDS)]
    [1, -1, 0, -1, 1, 0, 0, 0, 0, 0]

    On the right flank the mesh torque T ends the contact falling through 0 (-region):

    >>> gts_direction(G_MESH, mode_pack(1, 1, 1, HOLD_NONE), d)
    -1
    """
    region, side, line, hold = mode_unpack(mode)
    plant = d.c.plant
    if i == G_SAMPLE:  # a tabulated input: the next sample instant, if there is one
        return 1 if d.c.ctrl == CTRL_TABLE and mode // MODE_STRIDE + 1 < d.aux[1] else 0
    if i == G_RIGHT:
        if plant == PLANT_HYBRID4 and region == 0:
            return 1
        if plant == PLANT_PHYSICAL and region >= 0:
            return 1 if region == 0 else -1
        return 0
    if i == G_LEFT:
        if plant == PLANT_HYBRID4 and region == 0:
            return -1
        if plant == PLANT_PHYSICAL and region <= 0:
            return -1 if region == 0 else 1
        return 0
    if i == G_MESH:
        if plant == PLANT_HYBRID4 and region != 0 and side != 0:
            return -region
        return 0
    if not _has_jump(d.c):
        return 0
    if hold == HOLD_THROUGH:
        if i == G_LINE or i == G_JUMP:
            return 1
        return 0
    if side != 0:
        if i == G_ZERO:
            return -side
        if i == G_LINE and d.c.friction == FRICTION_TWO_LINE:
            return 1 if line == 1 else -1
        return 0
    if hold == HOLD_STICTION:
        return 1 if i == G_BREAKAWAY else 0
    if i == G_SLIP_UP or i == G_SLIP_DOWN:
        return 1
    return 0


def gts_knot(t, mode, d):
    """The next sample instant of a tabulated input and its guard: (t_{k+1} [s], G_SAMPLE), or (inf, -1).

    The engine ends a step on it and fires ``G_SAMPLE`` there (its declaration element
    ``knot``): the sample instants are knots of the integration, not roots to search for.

    Parameters
    ----------
    t : float
        Time [s] (unused: the mode holds the sample interval k).
    mode : int
        Packed mode, ``mode_pack(...) + MODE_STRIDE * k``.
    d : GtsData
        The loop's data (``d.aux`` holds the table of a ``CTRL_TABLE`` controller, :func:`data_buffer`).

    Returns
    -------
    tuple of (float, int)
        The next sample instant t_{k+1} [s] and ``G_SAMPLE``; ``(inf, -1)`` without a table or
        after its last sample.

    See Also
    --------
    gts_guard : G_SAMPLE, the same instant as a guard (for the scipy back end).
    gtsctl.simulation.hybrid.model.HybridModel : the ``knot`` element.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("physical", "viscous"))
    >>> gts_knot(0.0, 0, d)                      # no tabulated input: no knot
    (inf, -1)
    """
    if d.c.ctrl == CTRL_TABLE:
        k = mode // MODE_STRIDE + 1
        if k < d.aux[1]:  # the table's rows (t_k, tau_k, s_k) from aux[2] on (data_buffer)
            return d.aux[2 + 3 * k], G_SAMPLE
    return math.inf, -1


def gts_guard(i, t, x, mode, d):
    """Value of guard ``i`` at (t, x) in ``mode``: the event is its crossing of 0 (:func:`gts_direction`).

    G_RIGHT q - alpha_r, G_LEFT q + alpha_l (q = theta_m - k_g theta_l); G_MESH the hybrid4
    contact torque T [N m]; G_ZERO omega_m; G_LINE |omega_m| - v_sw (eq. 6); G_JUMP
    :func:`jump_excess`; G_BREAKAWAY |applied torque| - F_s (scaled by 1/inertia); G_SLIP_UP /
    G_SLIP_DOWN the one-sided accelerations (:func:`net_acceleration`, the - side negated).

    Parameters
    ----------
    i : int
        Guard index (0 .. N_GUARDS - 1).
    t : float
        Time [s].
    x : tuple
        (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], xc).
    mode : int
        The packed mode.
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`).

    Returns
    -------
    float
        The guard value, in the unit of its quantity ([rad], [rad/s], [N m] or [rad/s^2]).

    See Also
    --------
    gts_direction, gts_transition

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> xc = np.zeros(0)

    The physical dead zone's corner q = alpha_r = 0.001 rad: the sign flips across it.

    >>> dp = gts_data(p, p, gts_config("physical", "viscous"))
    >>> gap = mode_pack(0, 1, 1, HOLD_NONE)
    >>> [round(gts_guard(G_RIGHT, 0.0, (0.0, 0.0, q, 0.0, xc), gap, dp), 12) for q in (0.0005, 0.0015)]
    [-0.0005, 0.0005]

    hybrid4 on the right flank at rest, tau = 3 N m: the pair accelerates at 50 rad/s^2 (see
    :func:`gts_field`), so T = (J_l * 50/k_g) / k_g = 1 N m pushes the load:

    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))
    >>> round(gts_guard(G_MESH, 0.0, (0.0, 0.0, 0.001, 0.0, xc), mode_pack(1, 1, 1, HOLD_NONE), d), 9)
    1.0
    """
    p = d.p
    region, side, line, hold = mode_unpack(mode)
    k = mode // MODE_STRIDE
    if i == G_SAMPLE:
        return t - d.aux[2 + 3 * (k + 1)]
    if i == G_RIGHT:
        return x[2] - p.k_g * x[0] - p.alpha_r
    if i == G_LEFT:
        return x[2] - p.k_g * x[0] + p.alpha_l
    if i == G_MESH:
        return _contact_torque(t, x, mode, d)
    if i == G_ZERO:
        return x[3]
    if i == G_LINE:
        if hold == HOLD_THROUGH:
            return abs(x[3]) - switching_speed(p.a1, p.b1, p.a2, p.b2)
        return side * x[3] - switching_speed(p.a1, p.b1, p.a2, p.b2)
    if i == G_JUMP:
        return jump_excess(t, x, region, d, k)
    if i == G_BREAKAWAY:
        return _breakaway(t, x, region, k, d)
    if i == G_SLIP_UP:
        return net_acceleration(t, x, region, 1, d, k)
    return -net_acceleration(t, x, region, -1, d, k)


# --------------------------------------------------------------------------------------
# transitions
# --------------------------------------------------------------------------------------
def _select_at_zero(t, x, region, came_from, exiting, k, d):
    """(side, hold) of the motor at omega_m = 0.

    ``came_from`` is the side before (0: none); ``exiting`` the stuck-mode guard that just
    fired (EXIT_*), which is then trusted: at its root the deciding quantity is zero up to
    rounding, so it is not re-tested.
    """
    net_up = net_acceleration(t, x, region, 1, d, k)
    net_down = net_acceleration(t, x, region, -1, d, k)
    stiction = d.c.friction == FRICTION_STRIBECK
    if exiting == EXIT_SLIP_UP or exiting == EXIT_SLIP_DOWN:
        s = 1 if exiting == EXIT_SLIP_UP else -1
        if s * (net_up if s > 0 else net_down) >= -SLACK_ACC:
            return s, HOLD_NONE
    elif exiting == EXIT_BREAKAWAY:
        a0 = _acc_at_zero(t, x, region, 0, 0.0, k, d)
        s = 1 if a0 >= 0.0 else -1
        for side in (s, -s):
            if side * (net_up if side > 0 else net_down) >= -SLACK_ACC:
                return side, HOLD_NONE
        return 0, HOLD_FILIPPOV
    elif d.c.sliding == SLIDE_CROSS and came_from != 0:
        return -came_from, HOLD_NONE  # diagnostic: never stick, always cross
    elif stiction and _breakaway(t, x, region, k, d) <= 0.0:
        return 0, HOLD_STICTION
    elif not stiction and jump_excess(t, x, region, d, k) <= 0.0:
        # removable: the closed-loop field is continuous here; pass through, no events
        a = 0.5 * (net_up + net_down)
        if a != 0.0:
            s = 1 if a > 0.0 else -1
        else:
            s = -came_from if came_from != 0 else 1
        return s, HOLD_THROUGH
    up = net_up > 0.0
    down = net_down < 0.0
    if up and down:  # repulsive surface: follow the sign of the applied torque
        a0 = _acc_at_zero(t, x, region, 0, 0.0, k, d)
        return (1 if a0 >= 0.0 else -1), HOLD_NONE
    if up:
        return 1, HOLD_NONE
    if down:
        return -1, HOLD_NONE
    return 0, HOLD_FILIPPOV


def _line_of(w, d):
    p = d.p
    if d.c.friction != FRICTION_TWO_LINE or abs(w) <= switching_speed(p.a1, p.b1, p.a2, p.b2):
        return 1
    return 2


def _settle(t, x, region, came_from, exiting, k, d):
    """Friction branch and (hybrid4) contact consistent with x in sample interval k: (mode, x1, x2, x3, x4),
    the mode without the interval (``mode_pack``)."""
    x0, x1, x2, x3, xc = x[0], x[1], x[2], x[3], x[4]
    hybrid4 = d.c.plant == PLANT_HYBRID4
    mode = 0
    for _ in range(3):
        if not _has_jump(d.c):
            side, hold = 1, HOLD_NONE
        elif x3 != 0.0:
            side, hold = _sgn(x3), HOLD_NONE
        else:
            side, hold = _select_at_zero(t, (x0, x1, x2, x3, xc), region, came_from, exiting, k, d)
        mode = mode_pack(region, side, _line_of(x3, d), hold)
        if side == 0 and hybrid4 and region != 0:
            x1 = 0.0  # the pair rests
        if hybrid4 and region != 0 and side != 0:
            if exiting != EXIT_NONE:
                # leaving a stuck contact: the pair rests and T = 0 at this instant;
                # the motor keeps pushing the flank iff it moves towards it
                if side != region:
                    region = 0
                    continue
            elif _contact_torque(t, (x0, x1, x2, x3, xc), mode + MODE_STRIDE * k, d) * region < 0.0:  # the flanks would pull apart
                region = 0
                continue
        return mode, x0, x1, x2, x3
    return mode, x0, x1, x2, x3


def gts_initial(x, d):
    """(status, mode, x1..x4): the mode consistent with the initial state, and the state to start from.

    hybrid4 with q on a flank (to 1e-12 max(1, |theta_m|) rad) starts with the plastic impact
    (:func:`~gtsctl.models.dynamics.hybrid4_impact`); q outside [-alpha_l, alpha_r] is
    refused.  The physical plant's dead-zone branch follows q (at a corner: the side q is
    moving to); the friction branch follows omega_m (at 0: stick, slide or pass through, as the
    one-sided accelerations decide).

    Parameters
    ----------
    x : tuple
        (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], xc), ``xc`` the
        controller states (float array).
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`).

    Returns
    -------
    status : int
        0, or 1 when the hybrid4 teeth interpenetrate (q outside the gap).
    mode : int
        The packed mode (0 with status 1).
    x1, x2, x3, x4 : float
        The plant state to start from [rad, rad/s, rad, rad/s] (after an impact).

    See Also
    --------
    gts_transition, mode_name

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))
    >>> xc = np.zeros(0)

    The motor at 1 rad/s meets the load at rest on the right flank (q = alpha_r = 0.001 rad):
    momentum J_m * 1 shared by J_m + J_l/k_g^2 = 0.03 gives omega_m = 1/3, omega_l = 1/15:

    >>> status, mode, *y = gts_initial((0.0, 0.0, 0.001, 1.0, xc), d)
    >>> status, mode_name(mode), [round(v, 6) for v in y]
    (0, 'contact right, side +, line 1', [0.0, 0.066667, 0.001, 0.333333])
    >>> gts_initial((0.0, 0.0, 0.01, 1.0, xc), d)[0]                      # q = 0.01 > alpha_r
    1
    """
    p = d.p
    q = x[2] - p.k_g * x[0]
    y = x
    region = 0
    if d.c.plant == PLANT_HYBRID4:
        tol = 1e-12 * max(1.0, abs(x[2]))
        if q > p.alpha_r + tol or q < -p.alpha_l - tol:
            return 1, 0, x[0], x[1], x[2], x[3]
        if q >= p.alpha_r - tol or q <= -p.alpha_l + tol:
            region = 1 if q >= p.alpha_r - tol else -1
            y0, y1, y2, y3 = hybrid4_impact(y, p)
            y = (y0, y1, y2, y3, x[4])
    elif d.c.plant == PLANT_PHYSICAL:
        qd = x[3] - p.k_g * x[1]
        if q > p.alpha_r or (q == p.alpha_r and qd > 0.0):
            region = 1
        elif q < -p.alpha_l or (q == -p.alpha_l and qd < 0.0):
            region = -1
    # the run starts where a tabulated input's row 0 does (TabulatedInput.table(t0)); every other
    # controller is time-invariant, so its torque at the start does not depend on t
    t_start = d.aux[2] if d.c.ctrl == CTRL_TABLE and d.aux[1] > 0 else 0.0
    mode, y0, y1, y2, y3 = _settle(t_start, y, region, 0, EXIT_NONE, 0, d)
    return 0, mode, y0, y1, y2, y3


def gts_transition(i, t, x, mode, d):
    """(new mode, x1..x4) after guard ``i`` fired at (t, x) in ``mode``: the reset.

    A sample instant of a tabulated input (G_SAMPLE) keeps the state and moves to the next
    sample interval, settling the friction branch and the hybrid4 contact anew with the new
    torque (a stuck motor may break away, a contact may open, at once).

    hybrid4's gap closing is a plastic impact (angles kept, speeds to the shared rigid-pair
    speed) followed by the contact test (the flanks stay together iff the mesh torque pushes);
    the physical corners change the dead-zone branch only; omega_m = 0 and the stuck-mode
    exits choose the side and hold (stick, slide, pass through); the other guards change the
    friction line.  Controller states are continuous (not reset).

    Parameters
    ----------
    i : int
        The guard that fired (0 .. N_GUARDS - 1).
    t : float
        Event time [s].
    x : tuple
        (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], xc) at the event.
    mode : int
        The packed mode before the event.
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`).

    Returns
    -------
    mode : int
        The packed mode after the event.
    x1, x2, x3, x4 : float
        The plant state after the reset [rad, rad/s, rad, rad/s].

    See Also
    --------
    gts_guard, gts_initial, gtsctl.models.dynamics.hybrid4_impact

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> xc = np.zeros(0)
    >>> gap = mode_pack(0, 1, 1, HOLD_NONE)

    hybrid4, tau = 3 N m: the gap closes at q = alpha_r with the motor at 1 rad/s, the load at
    rest; plastic impact to omega_m = 0.01 * 1 / 0.03 = 1/3 rad/s, and the motor keeps pushing:

    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))
    >>> mode, *y = gts_transition(G_RIGHT, 0.0, (0.0, 0.0, 0.001, 1.0, xc), gap, d)
    >>> mode_name(mode), [round(v, 6) for v in y]
    ('contact right, side +, line 1', [0.0, 0.066667, 0.001, 0.333333])

    The physical plant's corner: the right branch, the state unchanged.

    >>> dp = gts_data(p, p, gts_config("physical", "viscous"))
    >>> gts_transition(G_RIGHT, 0.0, (0.0, 0.0, 0.001, 1.0, xc), gap, dp) == (mode_pack(1, 1, 1, HOLD_NONE), 0.0, 0.0, 0.001, 1.0)
    True
    """
    k = mode // MODE_STRIDE
    if i == G_SAMPLE:
        region, side, line, hold = mode_unpack(mode)
        m, y0, y1, y2, y3 = _settle(t, x, region, side, EXIT_NONE, k + 1, d)
        return m + MODE_STRIDE * (k + 1), y0, y1, y2, y3
    m, y0, y1, y2, y3 = _transition(i, t, x, mode % MODE_STRIDE, k, d)
    return m + MODE_STRIDE * k, y0, y1, y2, y3


def _transition(i, t, x, mode, k, d):
    """:func:`gts_transition` of the guards of the plant, in sample interval k (``mode`` without it)."""
    p = d.p
    region, side, line, hold = mode_unpack(mode)
    x0, x1, x2, x3, xc = x[0], x[1], x[2], x[3], x[4]
    if i == G_RIGHT or i == G_LEFT:
        flank = 1 if i == G_RIGHT else -1
        if d.c.plant == PLANT_HYBRID4:  # the gap closes: plastic impact
            y0, y1, y2, y3 = hybrid4_impact(x, p)
            return _settle(t, (y0, y1, y2, y3, xc), flank, side, EXIT_NONE, k, d)
        new_region = flank if region == 0 else 0  # physical: next dead-zone branch
        return mode_pack(new_region, side, line, hold), x0, x1, x2, x3
    if i == G_MESH:
        if p.alpha_r + p.alpha_l == 0.0:  # no gap: the other flank takes over at once
            return mode_pack(-region, side, line, hold), x0, x1, x2, x3
        return mode_pack(0, side, line, hold), x0, x1, x2, x3
    if i == G_LINE:
        if hold == HOLD_THROUGH:  # leaves the neighbourhood of omega_m = 0 on line 2
            return mode_pack(region, _sgn(x3), 2, HOLD_NONE), x0, x1, x2, x3
        return mode_pack(region, side, 2 if line == 1 else 1, hold), x0, x1, x2, x3
    if i == G_JUMP:  # back to a frozen branch with its omega_m = 0 guard
        if x3 == 0.0:
            return _settle(t, x, region, side, EXIT_NONE, k, d)
        return mode_pack(region, _sgn(x3), line, HOLD_NONE), x0, x1, x2, x3
    if i == G_ZERO:
        if d.c.plant == PLANT_HYBRID4 and region != 0:
            x1 = 0.0
        return _settle(t, (x0, x1, x2, 0.0, xc), region, side, EXIT_NONE, k, d)
    # leaving a stuck mode (breakaway or Filippov exit)
    exiting = EXIT_BREAKAWAY
    if i == G_SLIP_UP:
        exiting = EXIT_SLIP_UP
    elif i == G_SLIP_DOWN:
        exiting = EXIT_SLIP_DOWN
    return _settle(t, (x0, x1, x2, 0.0, xc), region, 0, exiting, k, d)


# --------------------------------------------------------------------------------------
# outputs
# --------------------------------------------------------------------------------------
def gts_outputs(t, x, mode, d):
    """The output row at (t, x) in ``mode``: (tau, fl_status, q, T_mesh, mode code, z1..z4).

    In :data:`OUTPUT_NAMES` order: the controller torque and FL status (the mode's side of
    omega_m = 0), q = theta_m - k_g theta_l, the torque through the mesh T_mesh (physical: the
    dead zone's branch k_r (q - alpha_r) / 0 / k_l (q + alpha_l); hybrid4: the contact torque
    in contact, 0 in the gap and for a pair held at rest; smooth: Ts(q) of eq. 12), the public
    mode code (:func:`gts_code`) and the FL coordinates z (eq. 21) on the design parameters.

    Parameters
    ----------
    t : float
        Time [s].
    x : tuple
        (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s], xc).
    mode : int
        The packed mode (the frozen mode of the step the sample lies in).
    d : GtsData
        The loop's data (:class:`~gtsctl.models.contracts.GtsData`).

    Returns
    -------
    tuple of 9 floats
        tau [N m], fl_status, q [rad], T_mesh [N m], mode code, z1 [rad], z2 [rad/s],
        z3 [rad/s^2], z4 [rad/s^3].

    See Also
    --------
    gts_code, gtsctl.models.loop.closed_loop_outputs : the fast path's (state-decided) row.

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> p = TABLE1.vector()
    >>> xc = np.zeros(0)

    The physical plant on its right flank: q = 0.016 - 5 * 0.001 = 0.011 rad, T = k_r (q - alpha_r)
    = 0.3 * 0.01 = 0.003 N m, code MODE_CONTACT = 1:

    >>> dp = gts_data(p, p, gts_config("physical", "viscous"))
    >>> row = dict(zip(OUTPUT_NAMES, gts_outputs(0.0, (0.001, 0.0, 0.016, 0.0, xc), mode_pack(1, 1, 1, HOLD_NONE), dp)))
    >>> round(row["q"], 12), round(row["T_mesh"], 12), row["mode"]
    (0.011, 0.003, 1.0)

    hybrid4 in the gap transmits nothing (tau = 3 N m, line 2: code MODE_HIGH_SPEED = 2):

    >>> d = gts_data(p, p, gts_config("hybrid4", "two-line", tau0=3.0))
    >>> row = dict(zip(OUTPUT_NAMES, gts_outputs(0.0, (0.0, 0.0, 0.0005, 1.0, xc), mode_pack(0, 1, 2, HOLD_NONE), d)))
    >>> row["tau"], row["T_mesh"], row["mode"]
    (3.0, 0.0, 2.0)
    """
    p = d.p
    m = _effective(x, mode)
    region, side, line, hold = mode_unpack(m)
    tau, status = gts_torque(t, x, mode, d)
    q = x[2] - p.k_g * x[0]
    if d.c.plant == PLANT_HYBRID4:
        T = 0.0
        if region != 0:
            if side != 0:  # held in contact the pair rests (omega_l = 0): no load torque, T = 0
                T = _contact_torque(t, x, m, d)
    elif d.c.plant == PLANT_PHYSICAL:
        T = dead_zone_branch(q, region, p)
    else:
        T = smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
    z1, z2, z3, z4 = fl_transform(x, d.pd)
    return tau, float(status), q, T, float(gts_code(mode, d)), z1, z2, z3, z4

"""The GTS plants as hybrid models: modes, fields, guards and transitions, as kernels.

This module *declares* the hybrid models of the geared transmission (hybrid4 with plastic
impacts; physical with viscous, Stribeck or two-line friction; smooth with two-line
friction) for the engine of :mod:`gtsctl.simulation.hybrid`.  All are scalar kernels
(numpy, ``math``, calls to :mod:`~gtsctl.models.dynamics` and ``fl_law``): the scipy
back end calls them from Python, the compiled one hands copies to numba.  No equation
is re-typed (fields ``dynamics.*_rhs_given``, impact ``hybrid4_impact``).
Longer than 500 lines: a declaration is one contract (modes, fields, guards, resets);
split, the omega_m = 0 rules of guards and transitions would sit apart.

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
(:func:`gtsctl.models.loop.closed_loop_torque`), evaluated on the mode's side of
omega_m = 0 (so sign(omega_m) inside the law switches with the plant's friction).

A mode is one integer: :func:`mode_pack` (region, side, line, hold), see
:func:`mode_name`.  ``d`` is a :class:`~gtsctl.simulation.hybrid.gts.GtsData` (plant
parameters ``p``, design parameters ``pd``, the loop's configuration ``c``: plant and
friction codes, controller kind and gains, sliding policy).  ``docs/events.md`` has the table of guards and transitions.
"""

from __future__ import annotations

from gtsctl.models.backlash import smooth_dead_zone
from gtsctl.models.dynamics import (
    MODE_CONTACT, MODE_HIGH_SPEED, MODE_STUCK, dead_zone_branch, hybrid4_contact_torque_given, hybrid4_impact,
    hybrid4_rhs_given, motor_friction_branch, physical_rhs_given, smooth_rhs_given,
)
from gtsctl.models.fl_law import fl_torque, fl_transform, outer_loop_input
from gtsctl.models.friction import switching_speed
from gtsctl.models.loop import linear_controller_field, linear_controller_output
from gtsctl.models.registry import FRICTION_STRIBECK, FRICTION_TWO_LINE, PLANT_HYBRID4, PLANT_PHYSICAL

__all__ = [
    "CTRL_CONSTANT", "CTRL_FL", "CTRL_LINEAR", "CTRL_FL_LINEAR", "SLIDE_STICK", "SLIDE_CROSS", "SIGN_ZERO", "SIGN_TORQUE",
    "HOLD_NONE", "HOLD_STICTION", "HOLD_FILIPPOV", "HOLD_THROUGH",
    "G_RIGHT", "G_LEFT", "G_MESH", "G_ZERO", "G_LINE", "G_JUMP", "G_BREAKAWAY", "G_SLIP_UP", "G_SLIP_DOWN",
    "N_GUARDS", "N_OUTPUTS", "OUTPUT_NAMES", "TINY_SPEED", "SLACK_ACC", "JUMP_RTOL",
    "mode_pack", "mode_unpack", "mode_name",
    "gts_initial", "gts_field", "gts_controller_field", "gts_direction", "gts_guard", "gts_transition", "gts_code", "gts_outputs",
    "controller_torque", "jump_excess", "net_acceleration",
]

CTRL_CONSTANT, CTRL_FL, CTRL_LINEAR, CTRL_FL_LINEAR = 0, 1, 2, 3
"""Controller kinds: a constant torque; the FL law with the static outer loop v = M r - k z
(eq. 29); a linear controller with states, tau = C xc + D [r, x1..x4] (e.g. the PID loop);
the FL law with a linear outer loop with states, v = C xc + D [r, z1..z4] (a user's own)."""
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
N_GUARDS = 9

OUTPUT_NAMES = ("tau", "fl_status", "q", "T_mesh", "mode", "z1", "z2", "z3", "z4")
N_OUTPUTS = 9


# --------------------------------------------------------------------------------------
# modes
# --------------------------------------------------------------------------------------
def mode_pack(region, side, line, hold):
    """One integer for (region, side, line, hold).

    region: dead-zone branch / contact flank (+1, 0, -1; hybrid4: contact flank, 0 backlash);
    side: friction branch sign(omega_m) (+1, -1), 0 when the motor is held at omega_m = 0;
    line: two-line friction line (1: |omega_m| <= v_sw, 2: beyond; 1 for other friction);
    hold: HOLD_STICTION / HOLD_FILIPPOV (why a held motor stays), HOLD_THROUGH (moving
    through a removable omega_m = 0), HOLD_NONE.
    """
    return (region + 1) + 3 * (side + 1) + 9 * (line - 1) + 18 * hold


def mode_unpack(mode):
    """(region, side, line, hold) of a packed mode."""
    return mode % 3 - 1, (mode // 3) % 3 - 1, (mode // 9) % 2 + 1, mode // 18


def mode_name(mode: int) -> str:
    """Readable name of a packed mode, e.g. ``'contact right, side +, line 1'``."""
    region, side, line, hold = mode_unpack(int(mode))
    words = [{1: "contact right", 0: "gap", -1: "contact left"}[region]]
    words.append({1: "side +", -1: "side -", 0: "held at omega_m = 0"}[side])
    words.append(f"line {line}")
    if hold:
        words.append({HOLD_STICTION: "stiction", HOLD_FILIPPOV: "Filippov sliding",
                      HOLD_THROUGH: "passing through omega_m = 0"}[hold])
    return ", ".join(words)


def _has_jump(c):
    return c.friction == FRICTION_TWO_LINE or c.friction == FRICTION_STRIBECK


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
            return mode_pack(region, s, line, hold)
    return mode


def gts_code(mode, d):
    """Public mode code: MODE_CONTACT | MODE_HIGH_SPEED | MODE_STUCK bit flags."""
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
def controller_torque(t, x, d):
    """(tau [N m], FL status) of the loop's controller: constant, FL law + outer loop (eqs. 23, 29),
    a linear controller on (r, x1..x4), or the FL law with a linear outer loop on (r, z1..z4)."""
    c = d.c
    if c.ctrl == CTRL_CONSTANT:
        return c.tau0, 0
    if c.ctrl == CTRL_LINEAR:
        return linear_controller_output(x[4], c.r, x[0], x[1], x[2], x[3], d.lc), 0
    # the FL law as in loop.closed_loop_torque, fed by eq. 29 or by the linear outer loop; one
    # copy of the law in the compiled field (it is inlined at every call site)
    z1, z2, z3, z4 = fl_transform(x, d.pd)
    if c.ctrl == CTRL_FL:
        v = outer_loop_input(z1, z2, z3, z4, c.k1, c.k2, c.k3, c.k4, c.M, c.r)
    else:
        v = linear_controller_output(x[4], c.r, z1, z2, z3, z4, d.lc)
    return fl_torque(x, v, d.pd, c.tau_max)


def gts_controller_field(t, x, mode, d, out):
    """out[:] = d xc/dt of the controller states (linear controllers; none for the others)."""
    c = d.c
    if c.ctrl == CTRL_LINEAR:
        linear_controller_field(x[4], c.r, x[0], x[1], x[2], x[3], d.lc, out)
    elif c.ctrl == CTRL_FL_LINEAR:
        z1, z2, z3, z4 = fl_transform(x, d.pd)
        linear_controller_field(x[4], c.r, z1, z2, z3, z4, d.lc, out)


def _torque(t, x, side, d):
    """Controller torque and status with sign(omega_m) frozen to ``side`` (0: omega_m = 0)."""
    if _has_jump(d.c) and (side == 0 or x[3] * side <= 0.0):
        if side == 0 and d.c.sign_at_rest == SIGN_TORQUE:
            # held at omega_m = 0: compensate friction in the direction the law commands
            tau0, status = controller_torque(t, (x[0], x[1], x[2], 0.0, x[4]), d)
            s = 1 if tau0 > 0.0 else (-1 if tau0 < 0.0 else 0)
            return controller_torque(t, (x[0], x[1], x[2], s * TINY_SPEED, x[4]), d)
        # the controller sees the mode's side of omega_m = 0 (its one-sided limit)
        return controller_torque(t, (x[0], x[1], x[2], side * TINY_SPEED, x[4]), d)
    return controller_torque(t, x, d)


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
    """The smooth field of the frozen ``mode`` at (t, x)."""
    region, side, line, hold = mode_unpack(_effective(x, mode))
    tau, status = _torque(t, x, side, d)
    if side == 0:
        if d.c.plant == PLANT_HYBRID4 and region != 0:
            return 0.0, 0.0, 0.0, 0.0  # the rigid pair at rest
        d0, d1, d2, d3 = _plant_field(x, tau, region, 0.0, d)
        return d0, d1, 0.0, 0.0  # motor held, load free
    f_m = motor_friction_branch(x[3], d.p, d.c.friction, side, line)
    return _plant_field(x, tau, region, f_m, d)


def _acc_at_zero(t, x, region, side, f_m, d):
    """d omega_m/dt at omega_m = 0 (side +-1: one-sided limit; 0: exactly 0) with friction f_m."""
    w1 = x[1]
    if d.c.plant == PLANT_HYBRID4 and region != 0:
        w1 = side * TINY_SPEED / d.p.k_g
    xe = (x[0], w1, x[2], side * TINY_SPEED, x[4])
    tau, status = _torque(t, xe, side, d)
    return _plant_field(xe, tau, region, f_m, d)[3]


def net_acceleration(t, x, region, side, d):
    """One-sided d omega_m/dt just beside omega_m = 0 on ``side`` (+1/-1), sliding friction."""
    f = motor_friction_branch(side * TINY_SPEED, d.p, d.c.friction, side, 1)
    return _acc_at_zero(t, x, region, side, f, d)


def jump_excess(t, x, region, d):
    """|a+ - a-| - JUMP_RTOL (|a+| + |a-| + J0) [rad/s^2] at omega_m = 0 (<= 0: removable).

    a+-: closed-loop one-sided d omega_m/dt (:func:`net_acceleration`); J0: the same jump
    with zero torque, the plant's own friction jump.
    """
    a_up = net_acceleration(t, x, region, 1, d)
    a_down = net_acceleration(t, x, region, -1, d)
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


def _breakaway(t, x, region, d):
    """> 0 iff |applied torque| > F_s at omega_m = 0 (scaled by 1/inertia)."""
    F_s = d.p.F_s
    return max(_acc_at_zero(t, x, region, 0, F_s, d), -_acc_at_zero(t, x, region, 0, -F_s, d))


def _contact_torque(t, x, mode, d):
    """Constraint torque T of the rigid pair (hybrid4) in ``mode`` [N m]."""
    region, side, line, hold = mode_unpack(_effective(x, mode))
    tau, status = _torque(t, x, side, d)
    f_m = motor_friction_branch(x[3], d.p, d.c.friction, side, line)
    return hybrid4_contact_torque_given(x, tau, d.p, f_m)[1]


# --------------------------------------------------------------------------------------
# guards
# --------------------------------------------------------------------------------------
def gts_direction(i, mode, d):
    """Crossing direction of guard ``i`` in ``mode`` (0: not a guard of that mode)."""
    region, side, line, hold = mode_unpack(mode)
    plant = d.c.plant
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


def gts_guard(i, t, x, mode, d):
    """Value of guard ``i`` at (t, x) in ``mode``."""
    p = d.p
    region, side, line, hold = mode_unpack(mode)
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
        return jump_excess(t, x, region, d)
    if i == G_BREAKAWAY:
        return _breakaway(t, x, region, d)
    if i == G_SLIP_UP:
        return net_acceleration(t, x, region, 1, d)
    return -net_acceleration(t, x, region, -1, d)


# --------------------------------------------------------------------------------------
# transitions
# --------------------------------------------------------------------------------------
def _select_at_zero(t, x, region, came_from, exiting, d):
    """(side, hold) of the motor at omega_m = 0.

    ``came_from`` is the side before (0: none); ``exiting`` the stuck-mode guard that just
    fired (EXIT_*), which is then trusted: at its root the deciding quantity is zero up to
    rounding, so it is not re-tested.
    """
    net_up = net_acceleration(t, x, region, 1, d)
    net_down = net_acceleration(t, x, region, -1, d)
    stiction = d.c.friction == FRICTION_STRIBECK
    if exiting == EXIT_SLIP_UP or exiting == EXIT_SLIP_DOWN:
        s = 1 if exiting == EXIT_SLIP_UP else -1
        if s * (net_up if s > 0 else net_down) >= -SLACK_ACC:
            return s, HOLD_NONE
    elif exiting == EXIT_BREAKAWAY:
        a0 = _acc_at_zero(t, x, region, 0, 0.0, d)
        s = 1 if a0 >= 0.0 else -1
        for side in (s, -s):
            if side * (net_up if side > 0 else net_down) >= -SLACK_ACC:
                return side, HOLD_NONE
        return 0, HOLD_FILIPPOV
    elif d.c.sliding == SLIDE_CROSS and came_from != 0:
        return -came_from, HOLD_NONE  # diagnostic: never stick, always cross
    elif stiction and _breakaway(t, x, region, d) <= 0.0:
        return 0, HOLD_STICTION
    elif not stiction and jump_excess(t, x, region, d) <= 0.0:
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
        a0 = _acc_at_zero(t, x, region, 0, 0.0, d)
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


def _settle(t, x, region, came_from, exiting, d):
    """Friction branch and (hybrid4) contact consistent with x: (mode, x1, x2, x3, x4)."""
    x0, x1, x2, x3, xc = x[0], x[1], x[2], x[3], x[4]
    hybrid4 = d.c.plant == PLANT_HYBRID4
    mode = 0
    for _ in range(3):
        if not _has_jump(d.c):
            side, hold = 1, HOLD_NONE
        elif x3 != 0.0:
            side, hold = _sgn(x3), HOLD_NONE
        else:
            side, hold = _select_at_zero(t, (x0, x1, x2, x3, xc), region, came_from, exiting, d)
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
            elif _contact_torque(t, (x0, x1, x2, x3, xc), mode, d) * region < 0.0:  # the flanks would pull apart
                region = 0
                continue
        return mode, x0, x1, x2, x3
    return mode, x0, x1, x2, x3


def gts_initial(x, d):
    """(status, mode, x1..x4) at the start; status 1: hybrid4 teeth interpenetrate (q outside the gap)."""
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
    mode, y0, y1, y2, y3 = _settle(0.0, y, region, 0, EXIT_NONE, d)
    return 0, mode, y0, y1, y2, y3


def gts_transition(i, t, x, mode, d):
    """(new mode, x1..x4) after guard ``i`` fired at (t, x) in ``mode``."""
    p = d.p
    region, side, line, hold = mode_unpack(mode)
    x0, x1, x2, x3, xc = x[0], x[1], x[2], x[3], x[4]
    if i == G_RIGHT or i == G_LEFT:
        flank = 1 if i == G_RIGHT else -1
        if d.c.plant == PLANT_HYBRID4:  # the gap closes: plastic impact
            y0, y1, y2, y3 = hybrid4_impact(x, p)
            return _settle(t, (y0, y1, y2, y3, xc), flank, side, EXIT_NONE, d)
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
            return _settle(t, x, region, side, EXIT_NONE, d)
        return mode_pack(region, _sgn(x3), line, HOLD_NONE), x0, x1, x2, x3
    if i == G_ZERO:
        if d.c.plant == PLANT_HYBRID4 and region != 0:
            x1 = 0.0
        return _settle(t, (x0, x1, x2, 0.0, xc), region, side, EXIT_NONE, d)
    # leaving a stuck mode (breakaway or Filippov exit)
    exiting = EXIT_BREAKAWAY
    if i == G_SLIP_UP:
        exiting = EXIT_SLIP_UP
    elif i == G_SLIP_DOWN:
        exiting = EXIT_SLIP_DOWN
    return _settle(t, (x0, x1, x2, 0.0, xc), region, 0, exiting, d)


# --------------------------------------------------------------------------------------
# outputs
# --------------------------------------------------------------------------------------
def gts_outputs(t, x, mode, d):
    """(tau, fl_status, q, T_mesh, mode code, z1..z4) at (t, x) in ``mode`` (OUTPUT_NAMES)."""
    p = d.p
    m = _effective(x, mode)
    region, side, line, hold = mode_unpack(m)
    tau, status = _torque(t, x, side, d)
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

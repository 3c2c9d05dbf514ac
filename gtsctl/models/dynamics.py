"""Right-hand sides of the three GTS models: the one source of truth for the equations.

Longer than 500 lines: the three models are one source of truth for the equations, and each
kernel carries numpydoc sections and a Table 1 example (the code is under 230 lines).

Each model is a pair of scalar kernels over the state ``x = (theta_l, omega_l, theta_m,
omega_m)`` (x1..x4 of eq. 16), the motor torque ``tau`` [N m] and a
:class:`~gtsctl.params.ParamVector` ``p``:

* ``<model>_rhs(x, tau, p, ...) -> (dx1, dx2, dx3, dx4)``
* ``<model>_out(x, tau, p, ...) -> (q, transmitted_torque, mode)``

:mod:`gtsctl.systems.plants` wraps them in ``control.nlsys``; :mod:`gtsctl.simulation.fastpath` compiles
the same functions with numba.  They use only numpy ufuncs, ``if`` on scalars and
calls to the pure nonlinearities, so both can run them.

Sign conventions (eq. 1): the backlash torque T acts on the motor as ``-T`` and on the
load as ``+k_g T``; friction opposes motion.

Mode codes are bit flags, the same for every model:
``MODE_CONTACT`` (teeth touch), ``MODE_HIGH_SPEED`` (|omega_m| > v_sw, friction line d2),
``MODE_STUCK`` (stiction holds the motor).
"""

from __future__ import annotations

import numpy as np

from gtsctl.models.backlash import dead_zone, smooth_dead_zone, smooth_dead_zone_d1  # noqa: F401  (kernels)
from gtsctl.models.friction import stribeck_friction, two_line_branch, two_line_friction
from gtsctl.models.registry import FRICTION_CODES, FRICTION_STRIBECK, FRICTION_TWO_LINE, FRICTION_VISCOUS  # noqa: F401

__all__ = [
    "STATE_LIMIT",
    "FRICTION_VISCOUS",
    "FRICTION_STRIBECK",
    "FRICTION_TWO_LINE",
    "FRICTION_CODES",
    "MODE_CONTACT",
    "MODE_HIGH_SPEED",
    "MODE_STUCK",
    "describe_mode",
    "physical_rhs",
    "physical_out",
    "hybrid4_rhs",
    "hybrid4_out",
    "hybrid4_contact_torque",
    "smooth_rhs",
    "smooth_out",
    "smooth_inertia",
    "reflected_load_inertia",
    "rigid_pair_inertia",
    "high_speed",
    "dead_zone_branch",
    "motor_friction_branch",
    "physical_rhs_given",
    "hybrid4_contact_torque_given",
    "hybrid4_rhs_given",
    "hybrid4_impact",
    "smooth_rhs_given",
]

STATE_LIMIT = 1e8
"""Largest |state| [rad, rad/s] the models are used at: a simulation whose state leaves it
counts as diverged, and an initial state or a linearization point beyond it is refused."""

MODE_CONTACT = 1
MODE_HIGH_SPEED = 2
MODE_STUCK = 4


def describe_mode(mode: int) -> str:
    """Human-readable name of a mode code, e.g. ``'contact, high speed'``.

    Parameters
    ----------
    mode : int
        Bit flags MODE_CONTACT | MODE_HIGH_SPEED | MODE_STUCK.

    Returns
    -------
    str

    See Also
    --------
    gtsctl.models.hybrid_gts.mode_name : the engine's mode names.

    Examples
    --------
    >>> describe_mode(MODE_CONTACT | MODE_HIGH_SPEED), describe_mode(MODE_STUCK)
    ('contact, high speed', 'backlash, low speed, stuck')
    """
    mode = int(mode)
    words = ["contact" if mode & MODE_CONTACT else "backlash"]
    words.append("high speed" if mode & MODE_HIGH_SPEED else "low speed")
    if mode & MODE_STUCK:
        words.append("stuck")
    return ", ".join(words)


def reflected_load_inertia(p):
    """The load inertia seen at the motor shaft, J_l/k_g^2 [kg m^2] (erratum E4).

    Parameters
    ----------
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    float
        [kg m^2].

    See Also
    --------
    rigid_pair_inertia

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> reflected_load_inertia(p)                 # 0.5/5^2
    0.02
    """
    return p.J_l / (p.k_g * p.k_g)  # not k_g**2: a Python float ** raises OverflowError at k_g = 1e200


def rigid_pair_inertia(p):
    """Inertia of motor and load locked in contact, J_m + J_l/k_g^2 [kg m^2] (eqs. 10-11, E4).

    Parameters
    ----------
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    float
        [kg m^2].

    See Also
    --------
    reflected_load_inertia, smooth_inertia

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> rigid_pair_inertia(p)                     # 0.01 + 0.02
    0.03
    """
    return p.J_m + reflected_load_inertia(p)


def contact_frequency(p):
    """Angular frequency of the mesh oscillation in contact, sqrt(k (1/J_m + k_g^2/J_l)) [rad/s], k the stiffer flank.

    In contact q = theta_m - k_g theta_l obeys q'' = -k q (1/J_m + k_g^2/J_l) (eqs. 1-2 without
    friction): motor and reflected load against each other, the rigid pair's relative mode.

    Parameters
    ----------
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    float
        [rad/s].

    See Also
    --------
    rigid_pair_inertia

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> round(contact_frequency(p), 6)            # sqrt(0.3 (1/0.01 + 1/0.02)) = sqrt(45)
    6.708204
    """
    k = p.k_r if p.k_r > p.k_l else p.k_l
    # k (1/J_m + 1/J_refl) = k (J_m + J_refl)/(J_m J_refl), without the product J_m J_refl (it overflows at J ~ 1e160)
    return float(np.sqrt(k * (1.0 / p.J_m + 1.0 / reflected_load_inertia(p))))


def high_speed(w_m, p):
    """True when the two-line friction runs on line d2, |omega_m| > v_sw (eqs. 6-7).

    Parameters
    ----------
    w_m : float
        Motor speed [rad/s].
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    bool

    See Also
    --------
    gtsctl.models.friction.two_line_branch

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> bool(high_speed(1.0, p)), bool(high_speed(0.1, p))   # v_sw = 0.41013 rad/s
    (True, False)
    """
    return two_line_branch(w_m, p.a1, p.b1, p.a2, p.b2) == 2


# --------------------------------------------------------------------------------------
# physical: the two-inertia model of eq. 1 with the exact dead zone of eq. 2
# --------------------------------------------------------------------------------------
def _motor_friction(w_m, applied, p, friction, v_stick):
    """Motor friction torque [N m] for the selected model (FRICTION_* code)."""
    if friction == FRICTION_STRIBECK:
        return stribeck_friction(w_m, applied, p.F_c, p.F_s, p.F_v, p.v_s, v_stick)
    if friction == FRICTION_TWO_LINE:
        return two_line_friction(w_m, p.a1, p.b1, p.a2, p.b2)
    return p.c_m * w_m


def physical_rhs(x, tau, p, friction, v_stick):
    """Eq. 1: J_m dw_m = tau - Dead(q) - F_m(w_m);  J_l dw_l = k_g Dead(q) - c_l w_l.

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.
    friction : int
        FRICTION_VISCOUS, FRICTION_STRIBECK or FRICTION_TWO_LINE.
    v_stick : float
        Karnopp band of the Stribeck friction [rad/s].

    Returns
    -------
    tuple of 4 floats
        x' [rad/s, rad/s^2, rad/s, rad/s^2].

    See Also
    --------
    physical_out, physical_rhs_given

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> dx = physical_rhs((0.0, 0.0, 0.0, 1.0), 0.1, p, FRICTION_VISCOUS, 0.0)
    >>> float(dx[3])                               # in the gap: (tau - c_m omega_m)/J_m = (0.1 - 0.1)/0.01
    0.0
    """
    q = x[2] - p.k_g * x[0]
    T = dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l)
    f_m = _motor_friction(x[3], tau - T, p, friction, v_stick)
    return physical_rhs_given(x, tau, p, T, f_m)


def physical_out(x, tau, p, friction, v_stick):
    """(q, Dead(q), mode) of the physical model.

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.
    friction : int
        FRICTION_VISCOUS, FRICTION_STRIBECK or FRICTION_TWO_LINE.
    v_stick : float
        Karnopp band of the Stribeck friction [rad/s].

    Returns
    -------
    q : float
        Backlash angle [rad].
    T : float
        Transmitted torque [N m].
    mode : int
        Bit flags (MODE_*).

    See Also
    --------
    physical_rhs

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> q, T, mode = physical_out((0.0, 0.0, 0.011, 0.0), 0.0, p, FRICTION_VISCOUS, 0.0)
    >>> q, round(float(T), 12), mode              # k_r (q - alpha_r) = 0.3 * 0.01, in contact
    (0.011, 0.003, 1)
    """
    q = x[2] - p.k_g * x[0]
    T = dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l)
    mode = 0
    if q > p.alpha_r or q < -p.alpha_l:
        mode += MODE_CONTACT
    if friction == FRICTION_TWO_LINE and high_speed(x[3], p):
        mode += MODE_HIGH_SPEED
    if friction == FRICTION_STRIBECK and abs(x[3]) <= v_stick and abs(tau - T) <= p.F_s:
        mode += MODE_STUCK
    return q, T, mode


# --------------------------------------------------------------------------------------
# hybrid4: the four-rule model of eqs. 8-11 (rigid contact, two-line friction)
# --------------------------------------------------------------------------------------
def hybrid4_contact_torque(x, tau, p):
    """(acceleration of the rigid pair [rad/s^2], constraint torque T [N m]) in contact.

    With the teeth locked, (J_m + J_l/k_g^2) dw_m = tau - F(w_m) - c_l w_l / k_g
    (eqs. 10-11 with erratum E4), and the torque passed through the mesh is
    T = (J_l dw_m / k_g + c_l w_l) / k_g, from the load equation J_l dw_l = k_g T - c_l w_l.

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    acc : float
        d omega_m/dt of the pair [rad/s^2].
    T : float
        Mesh torque [N m].

    See Also
    --------
    hybrid4_rhs

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> tuple(map(float, hybrid4_contact_torque((0.0, 0.0, 0.001, 0.0), 0.03, p)))   # at rest on the flank: 0.03/0.03; T = J_l acc/k_g^2
    (1.0, 0.02)
    """
    f_m = two_line_friction(x[3], p.a1, p.b1, p.a2, p.b2)
    return hybrid4_contact_torque_given(x, tau, p, f_m)


def _hybrid4_in_contact(x, tau, p):
    """Contact rule: the gap is closed and the mesh torque presses the flanks together.

    Enter: q reaches a flank (q >= alpha_r or q <= -alpha_l).  Stay while the constraint
    torque T has the sign that keeps the flanks pressed (T >= 0 on the right flank, T <= 0
    on the left one); leave when T would reverse.  T has the sign of the relative
    acceleration q'' the two bodies would have if free, so leaving contact is the same
    as "the bodies would move apart".
    """
    q = x[2] - p.k_g * x[0]
    if q >= p.alpha_r or q <= -p.alpha_l:
        acc, T = hybrid4_contact_torque(x, tau, p)
        if q >= p.alpha_r:
            return T >= 0.0
        return T <= 0.0
    return False


def hybrid4_rhs(x, tau, p):
    """Eqs. 8-11: free bodies in backlash, a rigid pair (inertia J_m + J_l/k_g^2) in contact.

    Without event handling the closing speed q' at impact persists as a constant q' in
    contact (no plastic-impact reset); :mod:`gtsctl.simulation.events` applies that reset.

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    tuple of 4 floats
        x' [rad/s, rad/s^2, rad/s, rad/s^2].

    See Also
    --------
    hybrid4_out, hybrid4_impact

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> float(hybrid4_rhs((0.0, 0.0, 0.0, 0.0), 0.01, p)[3])   # free motor in the gap: tau/J_m
    1.0
    """
    f_m = two_line_friction(x[3], p.a1, p.b1, p.a2, p.b2)
    return hybrid4_rhs_given(x, tau, p, _hybrid4_in_contact(x, tau, p), f_m)


def hybrid4_out(x, tau, p):
    """(q, mesh torque T, mode) of the four-rule model; T = 0 in backlash.

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    q : float
        Backlash angle [rad].
    T : float
        Transmitted torque [N m].
    mode : int
        Bit flags (MODE_*).

    See Also
    --------
    hybrid4_rhs

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> hybrid4_out((0.0, 0.0, 0.0, 0.0), 0.0, p)   # mid-gap at rest: no torque, backlash
    (0.0, 0.0, 0)
    """
    q = x[2] - p.k_g * x[0]
    mode = 0
    T = 0.0
    if _hybrid4_in_contact(x, tau, p):
        acc, T = hybrid4_contact_torque(x, tau, p)
        mode += MODE_CONTACT
    if high_speed(x[3], p):
        mode += MODE_HIGH_SPEED
    return q, T, mode


# --------------------------------------------------------------------------------------
# smooth: the proposed two-rule model, eqs. 13-18 with errata E6-E8
# --------------------------------------------------------------------------------------
def smooth_inertia(Ts, p):
    """B of eq. 15: J_m + |sign(Ts)| J_l/k_g^2 [kg m^2] (= J_m + J_l/k_g^2 unless Ts == 0).

    Parameters
    ----------
    Ts : float
        Smooth dead-zone torque [N m].
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    float
        B [kg m^2].

    See Also
    --------
    rigid_pair_inertia

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> float(smooth_inertia(1.0, p)), float(smooth_inertia(0.0, p))   # J_m + J_l/k_g^2, or J_m where Ts = 0
    (0.03, 0.01)
    """
    return p.J_m + abs(np.sign(Ts)) * reflected_load_inertia(p)


def smooth_rhs(x, tau, p):
    """Eqs. 17-18 as corrected (E6-E8).

    dx2 = (-c_l x2 + k_g Ts(q)) / J_l ;  dx4 = (tau - b_i x4 - a_i sign(x4)) / B,
    with line i = 1 for |x4| <= v_sw and i = 2 otherwise, and B from eq. 15.

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    tuple of 4 floats
        x' [rad/s, rad/s^2, rad/s, rad/s^2].

    See Also
    --------
    smooth_out, smooth_rhs_given

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> float(smooth_rhs((0.0, 0.0, 0.0, 0.0), 0.3, p)[3])   # at rest: tau/B = 0.3/0.03
    10.0
    """
    f_m = two_line_friction(x[3], p.a1, p.b1, p.a2, p.b2)
    return smooth_rhs_given(x, tau, p, f_m)


def smooth_out(x, tau, p):
    """(q, Ts(q), mode) of the smooth model; only the friction branch is a mode here.

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    q : float
        Backlash angle [rad].
    T : float
        Transmitted torque [N m].
    mode : int
        Bit flags (MODE_*).

    See Also
    --------
    smooth_rhs

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> smooth_out((0.0, 0.0, 0.0, 1.0), 0.0, p)[2] == MODE_HIGH_SPEED   # 1 rad/s > v_sw
    True
    """
    q = x[2] - p.k_g * x[0]
    Ts = smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
    mode = MODE_HIGH_SPEED if high_speed(x[3], p) else 0
    return q, Ts, mode


# --------------------------------------------------------------------------------------
# mode-explicit kernels, for the event-driven simulator (gtsctl.simulation.events)
# --------------------------------------------------------------------------------------
# The kernels above decide the mode from the state and then call these.  An event-driven simulator freezes
# the mode between events and integrates that mode's smooth field (continued a little
# past its guards, where the solver's trial stages may land), so these kernels take the
# branch as arguments.  Inside a mode's own region they equal the state-decided kernels
# above; tests/test_events.py checks that at random states.
def dead_zone_branch(q, region, p):
    """Dead(q) of eq. 2 on a frozen branch [N m]: region +1 right flank, -1 left flank, 0 gap.

    Parameters
    ----------
    q : float
        Backlash angle [rad].
    region : int
        +1 right flank, -1 left flank, 0 gap.
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    float
        [N m].

    See Also
    --------
    gtsctl.models.backlash.dead_zone : the state-decided one.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> round(dead_zone_branch(0.011, 1, p), 12), dead_zone_branch(0.0, 0, p)
    (0.003, 0.0)
    """
    if region > 0:
        return p.k_r * (q - p.alpha_r)
    if region < 0:
        return p.k_l * (q + p.alpha_l)
    return 0.0 * q


def motor_friction_branch(v, p, friction, side, line):
    """Sliding motor friction [N m] on a frozen branch: sign(v) -> ``side``, line i -> ``line``.

    Stribeck (eq. 3, sliding part): (F_c + (F_s - F_c) e^{-side v / v_s}) side + F_v v,
    continued past v = 0 (side v < 0) as F_s side + F_v v, which is continuous and cannot
    overflow.  Two-line (eq. 7): a_i side + b_i v with i = ``line`` (1: |v| <= v_sw, 2:
    beyond).  Viscous: c_m v (no branch).

    Parameters
    ----------
    v : float
        Motor speed [rad/s].
    p : ParamVector
        Gearbox parameters.
    friction : int
        FRICTION_* code.
    side : float
        +1 or -1: the sign of the sliding direction.
    line : int
        Two-line friction line, 1 or 2.

    Returns
    -------
    float
        [N m].

    See Also
    --------
    gtsctl.models.friction.two_line_friction

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> motor_friction_branch(1.0, p, FRICTION_TWO_LINE, 1.0, 2)   # a2 + b2 * 1
    0.6567
    """
    if friction == FRICTION_STRIBECK:
        e = np.exp(-np.maximum(side * v, 0.0) / p.v_s)
        return (p.F_c + (p.F_s - p.F_c) * e) * side + p.F_v * v
    if friction == FRICTION_TWO_LINE:
        if line == 1:
            return p.a1 * side + p.b1 * v
        return p.a2 * side + p.b2 * v
    return p.c_m * v


def physical_rhs_given(x, tau, p, T, f_m):
    """Eq. 1 with the dead-zone torque ``T`` and the motor friction ``f_m`` given [N m].

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.
    T : float
        Dead-zone torque [N m].
    f_m : float
        Motor friction [N m].

    Returns
    -------
    tuple of 4 floats
        x' [rad/s, rad/s^2, rad/s, rad/s^2].

    See Also
    --------
    physical_rhs

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> physical_rhs_given((0.0, 0.0, 0.0, 0.0), 1.0, p, 0.0, 0.0)[3]   # tau/J_m
    100.0
    """
    dw_l = (p.k_g * T - p.c_l * x[1]) / p.J_l
    dw_m = (tau - T - f_m) / p.J_m
    return x[1], dw_l, x[3], dw_m


def hybrid4_contact_torque_given(x, tau, p, f_m):
    """:func:`hybrid4_contact_torque` with the motor friction ``f_m`` given: (acc, T).

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.
    f_m : float
        Motor friction [N m].

    Returns
    -------
    acc : float
        [rad/s^2].
    T : float
        [N m].

    See Also
    --------
    hybrid4_contact_torque

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> tuple(map(float, hybrid4_contact_torque_given((0.0, 0.0, 0.001, 0.0), 0.03, p, 0.0)))
    (1.0, 0.02)
    """
    acc = (tau - f_m - p.c_l * x[1] / p.k_g) / rigid_pair_inertia(p)
    T = (p.J_l * acc / p.k_g + p.c_l * x[1]) / p.k_g
    return acc, T


def hybrid4_rhs_given(x, tau, p, contact, f_m):
    """Eqs. 8-11 in a frozen mode: rigid pair if ``contact`` else free bodies; friction ``f_m``.

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.
    contact : bool
        The frozen mode.
    f_m : float
        Motor friction [N m].

    Returns
    -------
    tuple of 4 floats
        x' [rad/s, rad/s^2, rad/s, rad/s^2].

    See Also
    --------
    hybrid4_rhs

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> tuple(map(float, hybrid4_rhs_given((0.0, 0.0, 0.0, 0.0), 0.03, p, True, 0.0)))   # the pair accelerates at 1 rad/s^2
    (0.0, 0.2, 0.0, 1.0)
    """
    if contact:
        acc, T = hybrid4_contact_torque_given(x, tau, p, f_m)
        return x[1], acc / p.k_g, x[3], acc
    return x[1], -p.c_l * x[1] / p.J_l, x[3], (tau - f_m) / p.J_m


def hybrid4_impact(x, p):
    """Plastic impact of the teeth, conserving angular momentum (motor side).

    omega_m+ = k_g omega_l+ = (J_m omega_m + J_l omega_l / k_g) / (J_m + J_l / k_g^2);
    the angles are unchanged.  Returns the post-impact state.

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    p : ParamVector
        Gearbox parameters.

    Returns
    -------
    tuple of 4 floats
        The state just after the impact.

    See Also
    --------
    hybrid4_rhs

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> x = hybrid4_impact((0.0, 0.0, 0.001, 1.0), p)   # the motor hits a load at rest: 0.01 * 1/0.03
    >>> round(x[3], 6), round(x[1], 6)
    (0.333333, 0.066667)
    """
    w_m = (p.J_m * x[3] + p.J_l * x[1] / p.k_g) / rigid_pair_inertia(p)
    return x[0], w_m / p.k_g, x[2], w_m


def smooth_rhs_given(x, tau, p, f_m):
    """:func:`smooth_rhs` (eqs. 17-18, E6-E8) with the motor friction ``f_m`` given.

    Parameters
    ----------
    x : sequence of 4 floats
        State theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : float
        Motor torque [N m].
    p : ParamVector
        Gearbox parameters.
    f_m : float
        Motor friction [N m].

    Returns
    -------
    tuple of 4 floats
        x' [rad/s, rad/s^2, rad/s, rad/s^2].

    See Also
    --------
    smooth_rhs

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p = TABLE1.vector()
    >>> float(smooth_rhs_given((0.0, 0.0, 0.0, 0.0), 0.3, p, 0.0)[3])
    10.0
    """
    q = x[2] - p.k_g * x[0]
    Ts = smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
    B = smooth_inertia(Ts, p)
    return x[1], (-p.c_l * x[1] + p.k_g * Ts) / p.J_l, x[3], (tau - f_m) / B

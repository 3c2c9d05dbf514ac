"""The plant kernels of gtsctl.models.dynamics, one rule at a time, against hand values.

Written from the survivors of mutation testing (tools/mutation.py): each test pins a rule
of a kernel that the rest of the fast suite reached only through whole simulations, or not
at all (mode flags on their boundaries, the load's viscous term, the impact's momentum).
Every expected value is worked by hand from Table 1 (J_m = 0.01, J_l = 0.5, k_g = 5,
c_m = 0.1, c_l = 0.12, k_r = 0.3, k_l = 0.2, alpha_r = 0.001, alpha_l = 0.002, a1 = 1.5,
b1 = -2.2, a2 = 0.5567, b2 = 0.1, F_c = 0.5567, F_s = 1.5, F_v = 0.1) or from a modified set
with binary-exact numbers where a test sits on a boundary (an equality must hold to the bit).
"""

import dataclasses
import math

import pytest

from gtsctl.models import dynamics as dyn
from gtsctl.models.friction import stribeck_friction, two_line_friction, two_line_stick_friction
from gtsctl.models.registry import FRICTION_STRIBECK, FRICTION_TWO_LINE, FRICTION_VISCOUS
from gtsctl.params import TABLE1

P = TABLE1.vector()
CONTACT, HIGH, STUCK = dyn.MODE_CONTACT, dyn.MODE_HIGH_SPEED, dyn.MODE_STUCK
# binary-exact flank: k_r = 0.5, alpha_r = 0.25, so q = 0.75 gives Dead(q) = 0.25 exactly
EXACT = dataclasses.replace(TABLE1, k_r=0.5, alpha_r=0.25).vector()


def test_dead_zone_branch_is_the_frozen_branch_of_eq_2():
    # Hand: k_r (q - alpha_r) = 0.3 * 0.010; k_l (q + alpha_l) = 0.2 * -0.010; the gap branch is 0 anywhere,
    # and a frozen flank branch continues past its corner (0.3 * (0 - 0.001)).
    assert dyn.dead_zone_branch(0.011, 1, P) == pytest.approx(0.003, abs=1e-15)
    assert dyn.dead_zone_branch(-0.012, -1, P) == pytest.approx(-0.002, abs=1e-15)
    assert dyn.dead_zone_branch(0.5, 0, P) == 0.0
    assert dyn.dead_zone_branch(0.0, 1, P) == pytest.approx(-0.0003, abs=1e-15)


def test_contact_frequency_uses_the_stiffer_flank():
    # Hand: sqrt(k (1/J_m + k_g^2/J_l)) = sqrt(k * (100 + 50)); the stiffer flank is k_r = 0.3 in Table 1
    # and k_l = 0.4 after the swap.
    assert dyn.contact_frequency(P) == pytest.approx(math.sqrt(0.3 * 150.0), rel=1e-14)
    stiff_left = dataclasses.replace(TABLE1, k_l=0.4).vector()
    assert dyn.contact_frequency(stiff_left) == pytest.approx(math.sqrt(0.4 * 150.0), rel=1e-14)


@pytest.mark.parametrize("v, side", [(0.2, 1.0), (-0.2, -1.0), (1.3, 1.0)])
def test_stribeck_branch_is_eq_3_while_sliding(v, side):
    # Hand: (F_c + (F_s - F_c) exp(-|v| / v_s)) sign(v) + F_v v; and the same as eq. 3's own function
    # (gtsctl.models.friction.stribeck_friction, tested against hand values in test_friction.py).
    hand = (P.F_c + (P.F_s - P.F_c) * math.exp(-abs(v) / P.v_s)) * side + P.F_v * v
    got = dyn.motor_friction_branch(v, P, FRICTION_STRIBECK, side, 1)
    assert got == pytest.approx(hand, rel=1e-14)
    assert got == pytest.approx(float(stribeck_friction(v, 0.0, P.F_c, P.F_s, P.F_v, P.v_s)), rel=1e-14)


def test_stribeck_branch_continues_past_zero_as_static_level():
    # Hand: on the + branch at v = -0.1 (past v = 0): F_s * (+1) + F_v * (-0.1) = 1.5 - 0.01.
    assert dyn.motor_friction_branch(-0.1, P, FRICTION_STRIBECK, 1.0, 1) == pytest.approx(1.49, abs=1e-14)


def test_two_line_and_viscous_branches():
    # Hand: line 1: a1 + b1 v = 1.5 - 0.44 at v = 0.2; line 2 on the - side: -a2 + b2 (-1) = -0.6567;
    # viscous: c_m v = 0.07 at v = 0.7 (side and line unused); line 2 at v = -2: -0.5567 - 0.2.
    assert dyn.motor_friction_branch(0.2, P, FRICTION_TWO_LINE, 1.0, 1) == pytest.approx(1.06, abs=1e-14)
    assert dyn.motor_friction_branch(-1.0, P, FRICTION_TWO_LINE, -1.0, 2) == pytest.approx(-0.6567, abs=1e-14)
    assert dyn.motor_friction_branch(0.7, P, FRICTION_VISCOUS, -1.0, 2) == pytest.approx(0.07, abs=1e-14)
    assert dyn.motor_friction_branch(-2.0, P, FRICTION_TWO_LINE, -1.0, 2) == pytest.approx(-0.7567, abs=1e-14)


def test_physical_load_feels_its_own_viscous_friction():
    # Hand (eq. 1): in the gap (T = 0) J_l dw_l = -c_l w_l: -0.12 * 2 / 0.5 = -0.48 rad/s^2.
    d = dyn.physical_rhs((0.0, 2.0, 0.0, 0.0), 0.0, P, FRICTION_VISCOUS, 0.0)
    assert d[0] == 2.0 and d[1] == pytest.approx(-0.48, abs=1e-14)


def test_physical_stiction_holds_the_net_torque_on_the_motor():
    # Hand (eq. 3, stuck): on the right flank q = 0.75 of EXACT, Dead = 0.25; tau = 1.0, so the motor feels
    # tau - Dead = 0.75 <= F_s and the friction holds exactly that: dw_m = 0.  (With tau + Dead = 1.25 as
    # the applied torque the friction would overshoot and dw_m = -50.)
    d = dyn.physical_rhs((0.0, 0.0, 0.75, 0.0), 1.0, EXACT, FRICTION_STRIBECK, 0.0)
    assert d[3] == 0.0


def test_physical_stribeck_reads_the_karnopp_band():
    # Hand: at w_m = 0.005 inside a band v_stick = 0.01 the motor is held (dw_m = 0); with v_stick = 0 it
    # slides: dw_m = (1.0 - 0.25 - f) / J_m with f = eq. 3 at 0.005, f > 0.75 (F_c = 0.5567 + most of F_s).
    x = (0.0, 0.0, 0.75, 0.005)
    assert dyn.physical_rhs(x, 1.0, EXACT, FRICTION_STRIBECK, 0.01)[3] == 0.0
    f = (EXACT.F_c + (EXACT.F_s - EXACT.F_c) * math.exp(-0.005 / EXACT.v_s)) + EXACT.F_v * 0.005
    assert dyn.physical_rhs(x, 1.0, EXACT, FRICTION_STRIBECK, 0.0)[3] == pytest.approx((0.75 - f) / 0.01, rel=1e-12)


@pytest.mark.parametrize("x, friction, tau, mode", [
    ((0.0, 0.0, 0.001, 0.0), FRICTION_VISCOUS, 0.0, 0),            # q = alpha_r: the corner is still the gap
    ((0.0, 0.0, -0.002, 0.0), FRICTION_VISCOUS, 0.0, 0),           # q = -alpha_l: likewise
    ((0.0, 0.0, -0.0015, 0.0), FRICTION_VISCOUS, 0.0, 0),          # inside the gap
    ((0.0, 0.0, 0.011, 1.0), FRICTION_TWO_LINE, 0.0, CONTACT + HIGH),  # both flags: |w_m| = 1 > v_sw = 0.41
    ((0.0, 0.0, 0.0, 1.0), FRICTION_VISCOUS, 0.0, 0),              # viscous friction has no line, no flag
    ((0.0, 0.0, 0.0, 0.2), FRICTION_TWO_LINE, 0.0, 0),             # line 1: |w_m| <= v_sw
    ((0.0, 0.0, 0.75, 0.0), FRICTION_STRIBECK, 1.75, CONTACT + STUCK),  # tau - Dead = F_s exactly: still stuck
    ((0.0, 0.0, 0.75, 0.0), FRICTION_STRIBECK, 1.7500001, CONTACT),  # just past breakaway
])
def test_physical_mode_flags(x, friction, tau, mode):
    params = EXACT if x[2] == 0.75 else P
    q, T, got = dyn.physical_out(x, tau, params, friction, 0.0)
    assert got == mode


def test_hybrid4_contact_rule_on_both_flanks():
    # Hand: contact holds while the constraint torque presses the flanks: T >= 0 on the right, T <= 0 on the
    # left.  At rest (w = 0, so two-line friction a_i sign(0) = 0) with tau = 0 the pair does not
    # accelerate and T = 0 exactly: both flanks stay in contact (the rule's equality).
    assert dyn.hybrid4_out((0.0, 0.0, 0.001, 0.0), 0.0, P)[2] == CONTACT
    assert dyn.hybrid4_out((0.0, 0.0, -0.002, 0.0), 0.0, P)[2] == CONTACT
    # pushed into the right flank (tau = 0.5): T = J_l acc / k_g^2 = 0.5 * (0.5 / 0.03) / 25 = 0.333 in (0, 1)
    q, T, mode = dyn.hybrid4_out((0.0, 0.0, 0.011, 0.0), 0.5, P)
    assert mode == CONTACT and T == pytest.approx(0.5 * (0.5 / 0.03) / 25.0, rel=1e-12)
    # the same push on the left flank pulls it apart: T = +0.333 > 0 there, no contact, T reported as 0
    assert dyn.hybrid4_out((0.0, 0.0, -0.012, 0.0), 0.5, P)[1:] == (0.0, 0)
    # contact and the high-speed line together: both flags (|w_m| = 1 > v_sw)
    assert dyn.hybrid4_out((0.0, 0.2, 1.011, 1.0), 2.0, P)[2] == CONTACT + HIGH


def test_hybrid4_contact_reads_the_backlash_angle():
    # q = theta_m - k_g theta_l = 0.05 - 5 * 0.01 = 0: in the gap although theta_m alone is past the flank.
    assert dyn.hybrid4_out((0.01, 0.0, 0.05, 0.0), 0.5, P)[2] == 0


def test_smooth_mode_is_the_friction_line_only():
    assert dyn.smooth_out((0.0, 0.0, 0.011, 0.1), 0.0, P)[2] == 0      # |w_m| <= v_sw, on a flank
    assert dyn.smooth_out((0.0, 0.0, 0.0, -1.0), 0.0, P)[2] == HIGH


def test_hybrid4_free_bodies_in_backlash():
    # Hand (eqs. 8-9 in backlash): d theta_l = w_l = 0.3; d w_l = -c_l w_l / J_l = -0.072;
    # d theta_m = w_m = 0.1; d w_m = (tau - f_m) / J_m with f_m = a1 + b1 * 0.1 = 1.28: (2 - 1.28) / 0.01 = 72.
    d = dyn.hybrid4_rhs((7.0, 0.3, 35.0, 0.1), 2.0, P)
    assert d == pytest.approx((0.3, -0.072, 0.1, 72.0), abs=1e-12)


def test_hybrid4_impact_conserves_motor_side_momentum():
    # Hand: J_m w_m + (J_l / k_g) w_l = 0.01 * 3 + 0.1 * 0.2 = 0.05 before; the pair's inertia
    # J_m + J_l / k_g^2 = 0.03, so w_m = 5/3 and w_l = w_m / k_g = 1/3 after; the angles do not jump.
    x = (1.0, 0.2, 5.001, 3.0)
    th_l, w_l, th_m, w_m = dyn.hybrid4_impact(x, P)
    assert (th_l, th_m) == (1.0, 5.001)
    assert w_m == pytest.approx(5.0 / 3.0, rel=1e-14) and w_l == pytest.approx(1.0 / 3.0, rel=1e-14)


def test_two_line_stick_friction_inside_and_outside_the_band():
    # Hand: inside a band v_stick = 0.01 the friction holds the applied torque up to a1 = 1.5 (then a1 sign);
    # outside it is eq. 7: a1 + b1 * 0.2 = 1.06.
    assert two_line_stick_friction(0.005, 1.0, P, 0.01) == 1.0
    assert two_line_stick_friction(-0.005, -2.0, P, 0.01) == -1.5
    assert two_line_stick_friction(0.2, 1.0, P, 0.01) == pytest.approx(1.06, abs=1e-14)
    assert two_line_stick_friction(0.2, 1.0, P, 0.01) == two_line_friction(0.2, P.a1, P.b1, P.a2, P.b2)

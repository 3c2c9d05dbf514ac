"""The GTS hybrid declaration's kernels (gtsctl/models/hybrid_gts.py), called directly: no engine, no numba.

The references are written out here, not taken from the module:

* the fields of each frozen mode from the paper's equations, typed by hand below: eq. 1 (the
  physical plant, dead zone of eq. 2), eqs. 8-11 (hybrid4: free bodies in the gap, the rigid
  pair J_m + J_l/k_g^2 in contact, erratum E4), eqs. 12, 15, 17-18 as corrected (E6-E8: the
  smooth plant), the frictions of eqs. 3 (Stribeck, sliding branch) and 6-7 (two lines);
* the FL controller: the exact linearization z' = (z2, z3, z4, M r - k z) by central
  differences (eqs. 21-29, gains by hand from (s + 3)^4, eq. 31), and otherwise the torque of
  :func:`gtsctl.models.fl_law.fl_torque` (a separately written module with its own tests) at an
  outer-loop input v computed here; the linear controllers by numpy's matrix products;
* the guards' values and crossing directions from the table of docs/events.md, the plastic
  impact by the momentum balance J_m omega_m + (J_l / k_g) omega_l derived in :func:`momentum`,
  the choice at omega_m = 0 (stick, slide, Filippov, pass through) from the one-sided
  accelerations computed by hand, with the inclusive ends each rule's docstring states (where
  no float state reaches an end exactly, the accelerations or the jump are set by monkeypatch);
* the tabulated torque (the one controller that reads t and the sample interval k) in every
  kernel, so that a kernel handing on the wrong t or k shows.

Plain Python and fast (about two seconds): the tests the mutation run (tools/mutation.py) uses
for hybrid_gts.py (1655 mutants: 1607 killed, 48 equivalent in tools/mutation_equivalent.toml).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtsctl.models import hybrid_gts as hg
from gtsctl.models.dynamics import MODE_CONTACT, MODE_HIGH_SPEED, MODE_STUCK
from gtsctl.models.fl_law import FL_SATURATED, FL_SINGULAR, fl_torque, fl_transform
from gtsctl.models.hybrid_gts import (
    G_BREAKAWAY, G_JUMP, G_LEFT, G_LINE, G_MESH, G_RIGHT, G_SAMPLE, G_SLIP_DOWN, G_SLIP_UP, G_ZERO,
    HOLD_FILIPPOV, HOLD_NONE, HOLD_STICTION, HOLD_THROUGH, MODE_STRIDE, N_GUARDS, mode_pack,
)
from gtsctl.params import TABLE1
from gtsctl.simulation.hybrid.gts import NO_LINEAR, gts_config, gts_data

P = TABLE1.vector()
PD = TABLE1.replace(J_l=0.6, c_l=0.15, a1=1.2).vector()  # a design mismatch: the law must read pd, the plant p
XC = np.zeros(0)
K = (81.0, 108.0, 54.0, 12.0)  # (s + 3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81: k1..k4 on z1..z4 (eq. 31)
M = 81.0  # = k1: unit DC gain from r to theta_l (eq. 30)
R = 2.0
REL = 1e-12  # the kernels and the hand formulas round differently: a few ulps of relative error


class _Design:
    k, M = K, M


def data(plant, friction="two-line", p=P, pd=P, lc=NO_LINEAR, tab=np.zeros((0, 3)), **kw):
    return gts_data(p, pd, gts_config(plant, friction, **kw), lc, tab)


def fl(plant, friction="two-line", p=P, pd=P, r=R, **kw):
    return data(plant, friction, p, pd, design=_Design, r=r, **kw)


def close(a, b, rel=REL, abs_=1e-12):
    """Element-wise closeness of two equally long float tuples (a shape mismatch fails)."""
    a, b = [float(v) for v in a], [float(v) for v in b]
    return len(a) == len(b) and all(math.isclose(u, v, rel_tol=rel, abs_tol=abs_) for u, v in zip(a, b))


def near(a, b, rel=REL, abs_=1e-12):
    """One float against another (float() refuses an array, so a kernel returning one fails)."""
    return math.isclose(float(a), float(b), rel_tol=rel, abs_tol=abs_)


# --------------------------------------------------------------------------------------
# the paper's equations, typed here (independent of gtsctl.models.dynamics)
# --------------------------------------------------------------------------------------
def v_sw(p):
    """Eq. 6: the speed where the two friction lines meet, (a1 - a2) / (b2 - b1) [rad/s]."""
    return (p.a1 - p.a2) / (p.b2 - p.b1)


def friction_ref(v, p, friction, side, line):
    """Motor friction on a frozen branch [N m]: c_m v; eq. 3 sliding; eq. 7 line ``line``."""
    if friction == "viscous":
        return p.c_m * v
    if friction == "stribeck":  # eq. 3 on side `side`, continued as F_s side + F_v v past v = 0
        return (p.F_c + (p.F_s - p.F_c) * math.exp(-max(side * v, 0.0) / p.v_s)) * side + p.F_v * v
    a, b = (p.a1, p.b1) if line == 1 else (p.a2, p.b2)
    return a * side + b * v


def dead_zone_ref(q, region, p):
    """Eq. 2 on a branch [N m]."""
    return p.k_r * (q - p.alpha_r) if region > 0 else (p.k_l * (q + p.alpha_l) if region < 0 else 0.0)


def smooth_ts_ref(q, p):
    """Eq. 12: Ts(q) = (ln(1 + e^{rho k_r (q - alpha_r)}) - ln(1 + e^{-rho k_l (q + alpha_l)})) / rho [N m]."""
    return (math.log1p(math.exp(p.rho * p.k_r * (q - p.alpha_r)))
            - math.log1p(math.exp(-p.rho * p.k_l * (q + p.alpha_l)))) / p.rho


def j_pair(p):
    """The rigid pair's inertia at the motor, J_m + J_l / k_g^2 (E4) [kg m^2]."""
    return p.J_m + p.J_l / p.k_g ** 2


def field_ref(plant, x, tau, region, f, p):
    """x' of a moving motor with friction f [N m]: eq. 1 / eqs. 8-11 / eqs. 17-18 (E6-E8)."""
    th_l, w_l, th_m, w_m = x[:4]
    q = th_m - p.k_g * th_l
    if plant == "physical":
        T = dead_zone_ref(q, region, p)
        return w_l, (p.k_g * T - p.c_l * w_l) / p.J_l, w_m, (tau - T - f) / p.J_m
    if plant == "hybrid4":
        if region == 0:  # eqs. 8-9: two free bodies
            return w_l, -p.c_l * w_l / p.J_l, w_m, (tau - f) / p.J_m
        # eqs. 10-11 with omega_m = k_g omega_l: J_pair w_m' = tau - f - (c_l / k_g) w_l
        acc = (tau - f - p.c_l * w_l / p.k_g) / j_pair(p)
        return w_l, acc / p.k_g, w_m, acc
    Ts = smooth_ts_ref(q, p)  # eq. 15: B = J_m + J_l/k_g^2 where Ts != 0
    return w_l, (-p.c_l * w_l + p.k_g * Ts) / p.J_l, w_m, (tau - f) / j_pair(p)


def contact_torque_ref(x, tau, f, p):
    """The hybrid4 constraint torque [N m]: the load's equation J_l w_l' = k_g T - c_l w_l with w_l' = acc / k_g."""
    acc = (tau - f - p.c_l * x[1] / p.k_g) / j_pair(p)
    return (p.J_l * acc / p.k_g + p.c_l * x[1]) / p.k_g


def v_ref(z, r=R):
    """Eq. 29: v = M r - k z [rad/s^4]."""
    return M * r - sum(k * zi for k, zi in zip(K, z))


def states(rng, n=12, q_span=3e-3, w_span=5.0):
    out = []
    for _ in range(n):
        th_l = rng.uniform(-1.0, 3.0)
        out.append((th_l, rng.uniform(-1.0, 1.0), P.k_g * th_l + rng.uniform(-q_span, q_span),
                    rng.uniform(-w_span, w_span), XC))
    return out


# --------------------------------------------------------------------------------------
# modes
# --------------------------------------------------------------------------------------
def test_mode_names_spell_every_part():
    # the words of mode_name's docstring, one combination of each part
    assert hg.mode_name(mode_pack(1, 1, 1, HOLD_NONE)) == "contact right, side +, line 1"
    assert hg.mode_name(mode_pack(-1, -1, 2, HOLD_NONE)) == "contact left, side -, line 2"
    assert hg.mode_name(mode_pack(0, 0, 1, HOLD_STICTION)) == "gap, held at omega_m = 0, line 1, stiction"
    assert hg.mode_name(mode_pack(0, 0, 1, HOLD_FILIPPOV)) == "gap, held at omega_m = 0, line 1, Filippov sliding"
    assert (hg.mode_name(mode_pack(0, 1, 1, HOLD_THROUGH) + 3 * MODE_STRIDE)
            == "gap, side +, line 1, passing through omega_m = 0, sample interval 3")
    assert hg.mode_name(np.int64(mode_pack(0, -1, 1, 0) + MODE_STRIDE)) == "gap, side -, line 1, sample interval 1"
    assert hg.mode_name(MODE_STRIDE) == "contact left, side -, line 1, sample interval 1"  # mode 0 of interval 1


def test_mode_codes_are_the_bit_flags_of_contact_high_speed_and_stuck():
    # dynamics' bit flags: contact = a flank (any region but the gap), high speed = line 2 of the two-line
    # friction with the motor moving, stuck = held at omega_m = 0
    two, visc = data("hybrid4"), data("physical", "viscous")
    for region in (-1, 0, 1):
        for side in (-1, 0, 1):
            for line in (1, 2):
                for hold in range(4):
                    mode = mode_pack(region, side, line, hold)
                    contact = MODE_CONTACT if region else 0
                    stuck = MODE_STUCK if side == 0 else 0
                    high = MODE_HIGH_SPEED if (line == 2 and side) else 0
                    assert hg.gts_code(mode, two) == contact | stuck | high, hg.mode_name(mode)
                    assert hg.gts_code(mode, visc) == contact | stuck, hg.mode_name(mode)


# --------------------------------------------------------------------------------------
# the flat buffer, the table, the controllers
# --------------------------------------------------------------------------------------
def _pi2():
    """A two-state linear controller with every entry distinct (so a transposed or shifted read shows)."""
    A = np.array([[-1.0, 0.5], [0.25, -2.0]])
    B = np.arange(10.0).reshape(2, 5) / 10.0 - 0.3
    C = np.array([[0.7, -0.4]])
    D = np.array([[1.1, -1.3, 0.2, -0.05, 0.01]])
    return A, B, C, D


TAB = np.array([[0.0, 1.0, 10.0], [0.1, 2.0, -5.0], [0.25, 1.25, 0.0]])  # rows (t_k, tau_k, s_k)


def test_the_buffer_layout_is_sizes_then_table_then_a_b_c_d_row_major():
    A, B, C, D = _pi2()
    aux = hg.data_buffer((A, B, C, D), TAB)
    # layout of data_buffer's docstring, built here with plain lists
    want = [2.0, 3.0] + TAB.ravel().tolist() + A.ravel().tolist() + B.ravel().tolist() + C.ravel().tolist() \
        + D.ravel().tolist()
    assert aux.dtype == np.float64 and aux.flags.c_contiguous
    assert aux.tolist() == want
    (A2, B2, C2, D2), tab = hg.buffer_parts(aux)
    for got, ref in zip((A2, B2, C2, D2, tab), (A, B, C, D, TAB)):
        assert got.shape == ref.shape and np.array_equal(got, ref)
    assert hg._lc_at(aux) == 2 + 9  # the controller starts after the sizes and the 3 x 3 table


def test_table_torque_is_the_line_of_its_interval():
    aux = hg.data_buffer(NO_LINEAR, TAB)
    # tau_k + s_k (t - t_k) by hand from TAB; past t_{k+1} the line of interval k continues
    assert near(hg.table_torque(0.05, 0, aux), 1.0 + 10.0 * 0.05, rel=REL)
    assert near(hg.table_torque(0.2, 1, aux), 2.0 - 5.0 * 0.1, rel=REL)
    assert near(hg.table_torque(0.3, 0, aux), 1.0 + 10.0 * 0.3, rel=REL)
    assert hg.table_torque(9.0, 2, aux) == 1.25


def test_the_constant_and_linear_controllers(rng):
    d = data("physical", "viscous", tau0=-0.75)
    assert hg.gts_controller_torque(0.0, (1.0, 2.0, 3.0, 4.0, XC), d) == (-0.75, 0)
    out = np.array([7.0, 8.0])
    hg.gts_controller_field(0.0, (1.0, 2.0, 3.0, 4.0, XC), 7, d, out)
    assert out.tolist() == [7.0, 8.0]  # no states: untouched
    A, B, C, D = _pi2()
    r = 0.3
    dl = data("physical", "viscous", lc=(A, B, C, D), linear="torque", r=r)
    for x in states(rng, 5):
        xc = rng.normal(size=2)
        u = np.array([r, *x[:4]])
        tau, status = hg.gts_controller_torque(0.0, (*x[:4], xc), dl)
        assert status == 0 and near(tau, (C @ xc + D @ u)[0], rel=1e-12, abs_=1e-12)
        out = np.zeros(2)
        hg.gts_controller_field(0.0, (*x[:4], xc), 7, dl, out)
        assert close(out, A @ xc + B @ u)


def test_the_fl_controller_is_eq_29_into_the_law_of_the_design_model(rng):
    # fl_law.fl_torque at v = M r - k z(x; pd) computed here; pd != p, a torque limit that binds for some states
    d = fl("physical", "viscous", p=P, pd=PD, tau_max=3.0)
    saturated = 0
    for x in states(rng, 20):
        want = fl_torque(x[:4], v_ref(fl_transform(x[:4], PD)), PD, 3.0)
        assert hg.gts_controller_torque(0.0, x, d) == want
        saturated += want[1] == FL_SATURATED
    assert 0 < saturated < 20  # both branches of the limit were exercised
    # the FL law with a linear outer loop: v = C xc + D [r, z1..z4] (numpy)
    A, B, C, D = _pi2()
    dl = data("physical", "viscous", p=P, pd=PD, lc=(A, B, C, D), linear="fl", r=R)
    for x in states(rng, 5):
        xc = rng.normal(size=2)
        u = np.array([R, *fl_transform(x[:4], PD)])
        tau, status = hg.gts_controller_torque(0.0, (*x[:4], xc), dl)
        assert (tau, status) == pytest.approx(fl_torque(x[:4], (C @ xc + D @ u)[0], PD, math.inf), rel=1e-12)
        out = np.zeros(2)
        hg.gts_controller_field(0.0, (*x[:4], xc), 7, dl, out)
        assert close(out, A @ xc + B @ u)


def test_the_fl_controller_refuses_a_non_finite_state_or_input():
    d = fl("smooth")
    tau, status = hg.gts_controller_torque(0.0, (0.0, math.inf, 0.0, 0.0, XC), d)
    assert math.isnan(tau) and status == FL_SINGULAR
    tau, status = hg.gts_controller_torque(0.0, (0.0, 0.0, math.nan, 0.0, XC), d)
    assert math.isnan(tau) and status == FL_SINGULAR
    tau, status = hg.gts_controller_torque(0.0, (0.0, 0.0, 0.0, 0.0, XC), fl("smooth", r=math.inf))  # v = inf
    assert math.isnan(tau) and status == FL_SINGULAR


def test_the_smooth_fl_loop_is_exactly_linear_in_z(rng):
    # eqs. 21-29: with the law designed on the plant, z' = (z2, z3, z4, M r - k z) along the field;
    # central differences of fl_law.fl_transform, h = 1e-6 s, error ~h^2 |z'''| -> rtol 1e-5
    d = fl("smooth")
    h = 1e-6
    for x in states(rng, 12, q_span=0.05):
        side = 1 if x[3] > 0 else -1
        line = 1 if abs(x[3]) <= v_sw(P) else 2
        f = np.array(hg.gts_field(0.0, x, mode_pack(0, side, line, HOLD_NONE), d))
        xa = np.array(x[:4])
        dz = (np.array(fl_transform(tuple(xa + h * f), P)) - np.array(fl_transform(tuple(xa - h * f), P))) / (2 * h)
        z = fl_transform(x[:4], P)
        want = np.array([z[1], z[2], z[3], v_ref(z)])
        assert np.allclose(dz, want, rtol=1e-5, atol=1e-5 * (1.0 + np.abs(want).max())), (x, dz, want)


# --------------------------------------------------------------------------------------
# fields
# --------------------------------------------------------------------------------------
PLANTS = [("hybrid4", "two-line", (-1, 0, 1)), ("physical", "viscous", (-1, 0, 1)),
          ("physical", "stribeck", (-1, 0, 1)), ("physical", "two-line", (-1, 0, 1)), ("smooth", "two-line", (0,))]


@pytest.mark.parametrize("plant, friction, regions", PLANTS)
def test_the_field_of_each_moving_mode_is_the_papers_equation(plant, friction, regions, rng):
    tau0 = 0.7
    d = data(plant, friction, tau0=tau0)
    lines = (1, 2) if friction == "two-line" else (1,)
    for x in states(rng, 6):
        for region in regions:
            for side in (1, -1):
                for line in lines:
                    mode = mode_pack(region, side, line, HOLD_NONE)
                    want = field_ref(plant, x, tau0, region, friction_ref(x[3], P, friction, side, line), P)
                    assert close(hg.gts_field(0.0, x, mode, d), want), (hg.mode_name(mode), x)


@pytest.mark.parametrize("plant, friction, regions", PLANTS)
def test_a_held_motor_rests_and_a_held_hybrid4_pair_rests_whole(plant, friction, regions, rng):
    d = data(plant, friction, tau0=0.7)
    for x in states(rng, 4):
        for region in regions:
            mode = mode_pack(region, 0, 1, HOLD_STICTION)
            got = hg.gts_field(0.0, x, mode, d)
            if plant == "hybrid4" and region != 0:
                assert got == (0.0, 0.0, 0.0, 0.0)
            else:  # the load moves on (eq. 1 / 8 / 17 load row), the motor stays at omega_m = 0
                want = field_ref(plant, x, 0.7, region, 0.0, P)
                assert close(got, (want[0], want[1], 0.0, 0.0)) and got[2:] == (0.0, 0.0)


def test_passing_through_zero_follows_the_sign_of_omega_m():
    # HOLD_THROUGH: the side in effect is sign(omega_m), whatever side the mode was entered on; the
    # sample interval (mode // MODE_STRIDE) is kept (the tabulated torque of interval 1 is 2 - 5 (t - 0.1))
    d = data("physical", "two-line", tab=TAB, table=True)
    t = 0.15
    tau = 2.0 - 5.0 * (t - 0.1)
    for w, entered in ((0.2, -1), (-0.2, 1), (0.2, 1)):
        x = (0.0, 0.1, 0.0, w, XC)
        mode = mode_pack(0, entered, 1, HOLD_THROUGH) + MODE_STRIDE
        want = field_ref("physical", x, tau, 0, friction_ref(w, P, "two-line", 1 if w > 0 else -1, 1), P)
        assert close(hg.gts_field(t, x, mode, d), want), (w, entered)
    # at omega_m = 0 exactly the mode's own side stays in effect
    x = (0.0, 0.1, 0.0, 0.0, XC)
    for entered in (1, -1):
        want = field_ref("physical", x, tau, 0, friction_ref(0.0, P, "two-line", entered, 1), P)
        assert close(hg.gts_field(t, x, mode_pack(0, entered, 1, HOLD_THROUGH) + MODE_STRIDE, d), want)


def test_the_controller_sees_the_modes_side_of_omega_m_zero():
    # two-line friction has a jump at omega_m = 0, so the FL law (which compensates a_i sign(omega_m))
    # is evaluated at omega_m = side * 1e-300 while the state has not crossed to the mode's side yet
    d = fl("physical", "two-line", pd=PD)
    for w in (-0.3, 0.0, 0.3):
        x = (0.2, 0.1, 1.0 + 0.001, w, XC)
        for side in (1, -1):
            seen = w if w * side > 0 else side * 1e-300
            xs = (x[0], x[1], x[2], seen)
            tau, status = fl_torque(xs, v_ref(fl_transform(xs, PD)), PD, math.inf)
            mode = mode_pack(0, side, 1, HOLD_NONE)
            assert hg.gts_torque(0.0, x, mode, d) == (tau, status), (w, side)
            assert hg.gts_outputs(0.0, x, mode, d)[0] == tau
            want = field_ref("physical", x, tau, 0, friction_ref(w, P, "two-line", side, 1), P)
            assert close(hg.gts_field(0.0, x, mode, d), want)
        # held (side 0): SIGN_ZERO gives the law sign(0) = 0; SIGN_TORQUE the sign of that torque
        xs = (x[0], x[1], x[2], 0.0)
        tau0, _ = fl_torque(xs, v_ref(fl_transform(xs, PD)), PD, math.inf)
        held = mode_pack(0, 0, 1, HOLD_FILIPPOV)
        assert hg.gts_torque(0.0, x, held, d)[0] == tau0
        xs = (x[0], x[1], x[2], math.copysign(1e-300, tau0))
        tau_s, _ = fl_torque(xs, v_ref(fl_transform(xs, PD)), PD, math.inf)
        assert tau_s != tau0
        assert hg.gts_torque(0.0, x, held, fl("physical", "two-line", pd=PD, sign_at_rest="torque"))[0] == tau_s
    # a viscous plant has no jump, but the FL law has its own (its two-line compensation, sign(omega_m) a1):
    # since stop 28 the law sees the mode's side there too (hybrid_gts._has_jump); a constant torque does not
    dv = fl("physical", "viscous", pd=PD)
    x = (0.2, 0.1, 1.001, -0.3, XC)
    xs = (x[0], x[1], x[2], 1e-300)
    assert hg.gts_torque(0.0, x, mode_pack(0, 1, 1, HOLD_NONE), dv) == fl_torque(
        xs, v_ref(fl_transform(xs, PD)), PD, math.inf)
    assert hg.gts_torque(0.0, x, mode_pack(0, 1, 1, HOLD_NONE), data("physical", "viscous", tau0=0.7)) == (0.7, 0)
    # the effective side of a HOLD_THROUGH mode decides what the law sees
    x = (0.2, 0.1, 1.001, 0.3, XC)
    assert hg.gts_torque(0.0, x, mode_pack(0, -1, 1, HOLD_THROUGH), d) == fl_torque(
        x[:4], v_ref(fl_transform(x[:4], PD)), PD, math.inf)


# --------------------------------------------------------------------------------------
# accelerations at omega_m = 0
# --------------------------------------------------------------------------------------
def acc0_ref(plant, x, tau, region, f, p=P):
    """d omega_m/dt at omega_m = 0 with friction f [rad/s^2]; the hybrid4 pair in contact rests (omega_l = 0)."""
    xe = (x[0], 0.0 if (plant == "hybrid4" and region) else x[1], x[2], 0.0)
    return field_ref(plant, xe, tau, region, f, p)[3]


@pytest.mark.parametrize("plant, friction, regions", [PLANTS[0], PLANTS[2], PLANTS[3], PLANTS[4]])
def test_one_sided_accelerations_jump_and_breakaway_by_hand(plant, friction, regions):
    q_of = {1: 0.004, 0: 0.0003, -1: -0.005}  # q in each region [rad] (alpha_r = 0.001, alpha_l = 0.002)
    for tau0 in (3.0, 1.0, -0.4):
        d = data(plant, friction, tau0=tau0)
        for region in regions:
            x = (0.3, 0.4, P.k_g * 0.3 + q_of[region], 0.0, XC)  # omega_l = 0.4: ignored by a pair in contact
            # sliding friction just beside 0: a1 side (two-line, line 1) or F_s side (Stribeck)
            f1 = P.a1 if friction == "two-line" else P.F_s
            up, down = acc0_ref(plant, x, tau0, region, f1), acc0_ref(plant, x, tau0, region, -f1)
            assert near(hg.net_acceleration(0.0, x, region, 1, d), up, rel=REL)
            assert near(hg.net_acceleration(0.0, x, region, -1, d), down, rel=REL)
            # |a+ - a-| - 1e-9 (|a+| + |a-| + J0), J0 the same jump at zero torque (JUMP_RTOL's docstring)
            j0 = abs(acc0_ref(plant, x, 0.0, region, f1) - acc0_ref(plant, x, 0.0, region, -f1))
            want = abs(up - down) - 1e-9 * (abs(up) + abs(down) + j0)
            assert near(hg.jump_excess(0.0, x, region, d), want, rel=1e-13, abs_=1e-13)
            assert near(hg.gts_guard(G_JUMP, 0.0, x, mode_pack(region, 1, 1, HOLD_THROUGH), d), want, rel=1e-13)
            assert near(hg.gts_guard(G_SLIP_UP, 0.0, x, mode_pack(region, 0, 1, HOLD_FILIPPOV), d), up, rel=REL)
            assert near(hg.gts_guard(G_SLIP_DOWN, 0.0, x, mode_pack(region, 0, 1, HOLD_FILIPPOV), d), -down, rel=REL)
            # breakaway: (|applied| - F_s) / inertia > 0, the applied torque tau - T(q) at rest
            brk = max(acc0_ref(plant, x, tau0, region, P.F_s), -acc0_ref(plant, x, tau0, region, -P.F_s))
            assert near(hg.gts_guard(G_BREAKAWAY, 0.0, x, mode_pack(region, 0, 1, HOLD_STICTION), d), brk, rel=REL)


def test_the_fl_loop_removes_the_friction_jump_and_an_open_loop_does_not():
    x = (0.1, 0.2, 0.5 + 0.0004, 0.0, XC)
    assert hg.jump_excess(0.0, x, 0, fl("smooth")) <= 0.0
    assert hg.jump_excess(0.0, x, 0, fl("smooth", pd=PD)) > 0.0  # the law cancels pd's a1, not the plant's
    assert near(hg.jump_excess(0.0, x, 0, data("smooth", tau0=0.0)), 2 * P.a1 / j_pair(P) * (1 - 2e-9), rel=1e-12)


# --------------------------------------------------------------------------------------
# guards
# --------------------------------------------------------------------------------------
def test_flank_guards_change_sign_at_the_flanks():
    d = data("physical", "viscous")
    gap = mode_pack(0, 1, 1, HOLD_NONE)
    for th_l in (0.0, 1.3):
        for dq, sign in ((-1e-6, -1), (1e-6, 1)):
            x = (th_l, 0.0, P.k_g * th_l + P.alpha_r + dq, 0.0, XC)
            assert np.sign(hg.gts_guard(G_RIGHT, 0.0, x, gap, d)) == sign
            assert near(hg.gts_guard(G_RIGHT, 0.0, x, gap, d), dq, abs_=1e-12)  # q - alpha_r
            x = (th_l, 0.0, P.k_g * th_l - P.alpha_l + dq, 0.0, XC)
            assert np.sign(hg.gts_guard(G_LEFT, 0.0, x, gap, d)) == sign
            assert near(hg.gts_guard(G_LEFT, 0.0, x, gap, d), dq, abs_=1e-12)  # q + alpha_l


def test_speed_guards(rng):
    d = data("hybrid4")
    vs = v_sw(P)  # (1.5 - 0.5567) / (0.1 + 2.2) = 0.41013 rad/s (eq. 6)
    for w in (-1.0, -0.2, 0.3, 0.8):
        x = (0.0, 0.0, 0.0, w, XC)
        assert hg.gts_guard(G_ZERO, 0.0, x, mode_pack(0, 1, 1, 0), d) == w
        for side in (1, -1):
            assert near(hg.gts_guard(G_LINE, 0.0, x, mode_pack(0, side, 2, 0), d), side * w - vs)
        assert near(hg.gts_guard(G_LINE, 0.0, x, mode_pack(0, -1, 1, HOLD_THROUGH), d), abs(w) - vs)


def test_the_mesh_guard_is_the_contact_torque(rng):
    for tau0 in (3.0, -2.0):
        d = data("hybrid4", tau0=tau0)
        for x in states(rng, 6):
            for region in (1, -1):
                for side, line in ((1, 1), (-1, 2)):
                    mode = mode_pack(region, side, line, HOLD_NONE)
                    want = contact_torque_ref(x, tau0, friction_ref(x[3], P, "two-line", side, line), P)
                    assert near(hg.gts_guard(G_MESH, 0.0, x, mode, d), want, rel=REL, abs_=1e-12)
    # the T of gts_guard's docstring: right flank at rest, tau = 3: T = J_l (50 / k_g) / k_g = 1 N m
    assert contact_torque_ref((0, 0, 0, 0), 3.0, P.a1, P) == pytest.approx(1.0, rel=1e-12)


def test_the_sample_guard_and_knot_are_the_next_sample_instant():
    d = data("physical", "viscous", tab=TAB, table=True)
    assert hg.gts_knot(0.0, mode_pack(0, 1, 1, 0), d) == (0.1, G_SAMPLE)
    assert hg.gts_knot(0.0, mode_pack(0, 1, 1, 0) + MODE_STRIDE, d) == (0.25, G_SAMPLE)
    assert hg.gts_knot(0.0, mode_pack(0, 1, 1, 0) + 2 * MODE_STRIDE, d) == (math.inf, -1)  # the last row is held
    assert hg.gts_knot(0.0, 0, data("physical", "viscous", tab=TAB)) == (math.inf, -1)  # a table, but not the controller
    assert near(hg.gts_guard(G_SAMPLE, 0.05, XC, mode_pack(0, 1, 1, 0), d), 0.05 - 0.1, rel=REL)
    assert near(hg.gts_guard(G_SAMPLE, 0.3, XC, mode_pack(0, 1, 1, 0) + MODE_STRIDE, d), 0.3 - 0.25, rel=REL)
    gap = mode_pack(0, 1, 1, 0)
    assert [hg.gts_direction(G_SAMPLE, gap + k * MODE_STRIDE, d) for k in range(3)] == [1, 1, 0]
    assert hg.gts_direction(G_SAMPLE, gap, data("physical", "viscous", tab=TAB)) == 0


# the guard table of docs/events.md as (mode, {guard: direction}); every guard not listed is 0
#: G_RIGHT .. G_SLIP_DOWN = 0 .. 8
DIRECTIONS = {
    "hybrid4": [
        (mode_pack(0, 1, 1, HOLD_NONE), {G_RIGHT: 1, G_LEFT: -1, G_ZERO: -1, G_LINE: 1}),
        (mode_pack(0, -1, 2, HOLD_NONE), {G_RIGHT: 1, G_LEFT: -1, G_ZERO: 1, G_LINE: -1}),
        (mode_pack(1, 1, 1, HOLD_NONE), {G_MESH: -1, G_ZERO: -1, G_LINE: 1}),
        (mode_pack(-1, -1, 1, HOLD_NONE), {G_MESH: 1, G_ZERO: 1, G_LINE: 1}),
        (mode_pack(1, 0, 1, HOLD_FILIPPOV), {G_SLIP_UP: 1, G_SLIP_DOWN: 1}),
        (mode_pack(0, 0, 1, HOLD_FILIPPOV), {G_RIGHT: 1, G_LEFT: -1, G_SLIP_UP: 1, G_SLIP_DOWN: 1}),
        (mode_pack(1, 1, 1, HOLD_THROUGH), {G_MESH: -1, G_LINE: 1, G_JUMP: 1}),
        (mode_pack(0, -1, 1, HOLD_THROUGH), {G_RIGHT: 1, G_LEFT: -1, G_LINE: 1, G_JUMP: 1}),
    ],
    "physical/viscous": [
        (mode_pack(0, 1, 1, HOLD_NONE), {G_RIGHT: 1, G_LEFT: -1}),
        (mode_pack(1, 1, 1, HOLD_NONE), {G_RIGHT: -1}),
        (mode_pack(-1, 1, 1, HOLD_NONE), {G_LEFT: 1}),
    ],
    "physical/stribeck": [
        (mode_pack(0, 1, 1, HOLD_NONE), {G_RIGHT: 1, G_LEFT: -1, G_ZERO: -1}),
        (mode_pack(1, -1, 1, HOLD_NONE), {G_RIGHT: -1, G_ZERO: 1}),
        (mode_pack(-1, 0, 1, HOLD_STICTION), {G_LEFT: 1, G_BREAKAWAY: 1}),
        (mode_pack(0, 0, 1, HOLD_FILIPPOV), {G_RIGHT: 1, G_LEFT: -1, G_SLIP_UP: 1, G_SLIP_DOWN: 1}),
    ],
    "smooth/two-line": [
        (mode_pack(0, 1, 2, HOLD_NONE), {G_ZERO: -1, G_LINE: -1}),
        (mode_pack(0, 0, 1, HOLD_STICTION), {G_BREAKAWAY: 1}),
        (mode_pack(0, 1, 1, HOLD_THROUGH), {G_LINE: 1, G_JUMP: 1}),
    ],
}


@pytest.mark.parametrize("which", sorted(DIRECTIONS))
def test_guard_directions_are_the_table_of_docs_events(which):
    plant, _, friction = which.partition("/")
    d = data(plant, friction or "two-line")
    for mode, active in DIRECTIONS[which]:
        want = [active.get(i, 0) for i in range(N_GUARDS)]
        assert [hg.gts_direction(i, mode, d) for i in range(N_GUARDS)] == want, hg.mode_name(mode)


# --------------------------------------------------------------------------------------
# transitions
# --------------------------------------------------------------------------------------
def momentum(x, p=P):
    """Angular momentum at the motor shaft: J_m omega_m + (J_l / k_g) omega_l [kg m^2/s].

    Derivation: at the impact the mesh transmits an impulse I to the motor (-I) and k_g I to
    the load (the mesh torque k_g T of eq. 1 / 10), so J_m dw_m = -I and J_l dw_l = k_g I;
    J_m dw_m + (J_l / k_g) dw_l = 0.  Plastic: afterwards omega_m = k_g omega_l.
    """
    return p.J_m * x[3] + p.J_l / p.k_g * x[1]


def test_the_impact_conserves_momentum_and_locks_the_pair(rng):
    d = data("hybrid4", tau0=0.0)
    for _ in range(8):
        th_l = rng.uniform(0.0, 2.0)
        for flank, guard, q in ((1, G_RIGHT, P.alpha_r), (-1, G_LEFT, -P.alpha_l)):
            x = (th_l, rng.uniform(-1, 1), P.k_g * th_l + q, rng.uniform(-5, 5), XC)
            mode, *y = hg.gts_transition(guard, 0.0, x, mode_pack(0, 1, 1, HOLD_NONE), d)
            assert y[0] == x[0] and y[2] == x[2]  # angles kept
            assert near(y[3], P.k_g * y[1], rel=1e-12)  # rigid pair
            assert near(momentum(y), momentum(x), rel=1e-12, abs_=1e-15)
            w = momentum(x) / j_pair(P)  # the shared motor speed
            assert near(y[3], w, rel=1e-12)
            # the contact holds iff the constraint torque presses the flanks (T * flank >= 0)
            side = 1 if w > 0 else -1
            line = 1 if abs(w) <= v_sw(P) else 2
            T = contact_torque_ref(y, 0.0, friction_ref(w, P, "two-line", side, line), P)
            region = flank if T * flank >= 0 else 0
            assert mode == mode_pack(region, side, line, HOLD_NONE), (hg.mode_name(mode), x, T)


def test_after_the_impact_the_torque_decides_contact_or_separation():
    # the motor at 1 rad/s closes the right flank on a load at rest: omega_m+ = 0.01 / 0.03 = 1/3 rad/s
    x = (0.0, 0.0, P.alpha_r, 1.0, XC)
    gap = mode_pack(0, 1, 1, HOLD_NONE)
    for tau0, region in ((3.0, 1), (-3.0, 0)):  # T = 1 N m - ... > 0 pushes; tau = -3 pulls the teeth apart
        mode, *y = hg.gts_transition(G_RIGHT, 0.0, x, gap, data("hybrid4", tau0=tau0))
        assert mode == mode_pack(region, 1, 1, HOLD_NONE) and y == pytest.approx([0.0, 1 / 15, P.alpha_r, 1 / 3], rel=1e-12)
    # the same from gts_initial: a start on the flank is the impact first
    for tau0, region in ((3.0, 1), (-3.0, 0)):
        status, mode, *y = hg.gts_initial(x, data("hybrid4", tau0=tau0))
        assert (status, mode) == (0, mode_pack(region, 1, 1, HOLD_NONE)) and y == pytest.approx([0.0, 1 / 15, P.alpha_r, 1 / 3])
    # left flank, motor backwards: -1 rad/s -> -1/3, the torque -3 presses, +3 separates
    xl = (0.0, 0.0, -P.alpha_l, -1.0, XC)
    for tau0, region in ((-3.0, -1), (3.0, 0)):
        mode, *y = hg.gts_transition(G_LEFT, 0.0, xl, mode_pack(0, -1, 1, HOLD_NONE), data("hybrid4", tau0=tau0))
        assert mode == mode_pack(region, -1, 1, HOLD_NONE) and near(y[3], -1 / 3, rel=1e-12)


def test_physical_corners_change_the_branch_only():
    d = data("physical", "two-line")
    x = (0.1, 0.2, 0.5 + P.alpha_r, 0.3, XC)
    for guard, before, after in ((G_RIGHT, 0, 1), (G_RIGHT, 1, 0), (G_LEFT, 0, -1), (G_LEFT, -1, 0)):
        for side, line, hold in ((1, 2, HOLD_NONE), (-1, 1, HOLD_THROUGH)):
            got = hg.gts_transition(guard, 0.0, x, mode_pack(before, side, line, hold) + 2 * MODE_STRIDE, d)
            assert got == (mode_pack(after, side, line, hold) + 2 * MODE_STRIDE, 0.1, 0.2, 0.5 + P.alpha_r, 0.3)


def test_mesh_reversal_opens_the_gap_or_hands_over_without_one():
    x = (0.1, 0.2, 0.5, 0.3, XC)
    got = hg.gts_transition(G_MESH, 0.0, x, mode_pack(1, 1, 2, HOLD_NONE), data("hybrid4"))
    assert got == (mode_pack(0, 1, 2, HOLD_NONE), 0.1, 0.2, 0.5, 0.3)
    no_gap = P._replace(alpha_r=0.0, alpha_l=0.0)
    got = hg.gts_transition(G_MESH, 0.0, x, mode_pack(1, -1, 1, HOLD_NONE), data("hybrid4", p=no_gap))
    assert got == (mode_pack(-1, -1, 1, HOLD_NONE), 0.1, 0.2, 0.5, 0.3)
    symmetric = P._replace(alpha_r=0.001, alpha_l=0.001)  # alpha_r - alpha_l = 0, but a gap of 2 mrad
    got = hg.gts_transition(G_MESH, 0.0, x, mode_pack(1, -1, 1, HOLD_NONE), data("hybrid4", p=symmetric))
    assert got[0] == mode_pack(0, -1, 1, HOLD_NONE)
    only_left = P._replace(alpha_r=0.0)  # one flank at 0 is still a gap
    got = hg.gts_transition(G_MESH, 0.0, x, mode_pack(1, -1, 1, HOLD_NONE), data("hybrid4", p=only_left))
    assert got[0] == mode_pack(0, -1, 1, HOLD_NONE)


def test_line_switches_and_the_end_of_passing_through():
    d = data("smooth", tau0=0.5)
    x = (0.1, 0.2, 0.5, 0.6, XC)
    for line, other in ((1, 2), (2, 1)):
        got = hg.gts_transition(G_LINE, 0.0, x, mode_pack(0, -1, line, HOLD_NONE) + MODE_STRIDE, d)
        assert got == (mode_pack(0, -1, other, HOLD_NONE) + MODE_STRIDE, 0.1, 0.2, 0.5, 0.6)
    for w, side in ((0.45, 1), (-0.45, -1)):  # HOLD_THROUGH leaves on line 2, on the side of omega_m
        got = hg.gts_transition(G_LINE, 0.0, (0.1, 0.2, 0.5, w, XC), mode_pack(0, -side, 1, HOLD_THROUGH), d)
        assert got == (mode_pack(0, side, 2, HOLD_NONE), 0.1, 0.2, 0.5, w)
    for w, side in ((0.05, 1), (-0.05, -1)):  # the jump appears: the frozen branch sign(omega_m), its line
        got = hg.gts_transition(G_JUMP, 0.0, (0.1, 0.2, 0.5, w, XC), mode_pack(0, -side, 1, HOLD_THROUGH), d)
        assert got == (mode_pack(0, side, 1, HOLD_NONE), 0.1, 0.2, 0.5, w)
    # ... at omega_m = 0 exactly the rules at zero decide: tau = 0.5 < a1 = 1.5, both sides point at 0
    got = hg.gts_transition(G_JUMP, 0.0, (0.1, 0.2, 0.5, 0.0, XC), mode_pack(0, 1, 1, HOLD_THROUGH), d)
    assert got == (mode_pack(0, 0, 1, HOLD_FILIPPOV), 0.1, 0.2, 0.5, 0.0)


def test_omega_m_zero_two_line_slide_on_or_filippov():
    # gap, open loop: a+ = (tau - a1) / J_m, a- = (tau + a1) / J_m (a1 = 1.5 N m)
    x = (0.1, 0.3, 0.5, 1e-17, XC)  # omega_m is set to exactly 0; the free load keeps omega_l
    for tau0, side, hold in ((3.0, 1, HOLD_NONE), (-3.0, -1, HOLD_NONE), (1.0, 0, HOLD_FILIPPOV), (-1.0, 0, HOLD_FILIPPOV)):
        got = hg.gts_transition(G_ZERO, 0.0, x, mode_pack(0, 1, 1, HOLD_NONE), data("hybrid4", tau0=tau0))
        assert got == (mode_pack(0, side, 1, hold), 0.1, 0.3, 0.5, 0.0), tau0
    # in contact the pair stops whole: omega_l set to 0 as well (a1 / J_pair both ways: Filippov at tau = 1)
    x = (0.1, 0.3, 0.5 + P.alpha_r, 1e-17, XC)
    got = hg.gts_transition(G_ZERO, 0.0, x, mode_pack(1, 1, 1, HOLD_NONE), data("hybrid4", tau0=1.0))
    assert got == (mode_pack(1, 0, 1, HOLD_FILIPPOV), 0.1, 0.0, 0.5 + P.alpha_r, 0.0)
    # ... and slides on with tau = 3 > a1, omega_l = omega_m / k_g = 0 too
    got = hg.gts_transition(G_ZERO, 0.0, x, mode_pack(1, 1, 1, HOLD_NONE), data("hybrid4", tau0=3.0))
    assert got == (mode_pack(1, 1, 1, HOLD_NONE), 0.1, 0.0, 0.5 + P.alpha_r, 0.0)
    # the diagnostic 'cross' never holds: it reverses the side it came from
    for came in (1, -1):
        got = hg.gts_transition(G_ZERO, 0.0, x, mode_pack(0, came, 1, HOLD_NONE), data("hybrid4", tau0=1.0, sliding="cross"))
        assert got[0] == mode_pack(0, -came, 1, HOLD_NONE)


def test_omega_m_zero_stribeck_sticks_below_breakaway():
    x = (0.1, 0.3, 0.5, 0.0, XC)  # physical gap: the applied torque is tau (T = 0)
    for tau0, side, hold in ((1.0, 0, HOLD_STICTION), (-1.4, 0, HOLD_STICTION), (2.0, 1, HOLD_NONE), (-2.0, -1, HOLD_NONE)):
        got = hg.gts_transition(G_ZERO, 0.0, x, mode_pack(0, 1, 1, HOLD_NONE), data("physical", "stribeck", tau0=tau0))
        assert got == (mode_pack(0, side, 1, hold), 0.1, 0.3, 0.5, 0.0), tau0
    # on a flank the dead-zone torque adds: T = k_r (q - alpha_r) = 0.3 * 10 = 3 N m against tau = 1 -> |1 - 3| > F_s
    xr = (0.0, 0.0, P.alpha_r + 10.0, 0.0, XC)
    got = hg.gts_transition(G_ZERO, 0.0, xr, mode_pack(1, 1, 1, HOLD_NONE), data("physical", "stribeck", tau0=1.0))
    assert got[0] == mode_pack(1, -1, 1, HOLD_NONE)


NEG = P._replace(a1=-1.0, a2=-1.5)  # a friction that pushes (negative Coulomb levels): omega_m = 0 repels


def test_a_repulsive_zero_follows_the_applied_torque():
    # a+ = (tau + 1) / J_m > 0 and a- = (tau - 1) / J_m < 0 for |tau| < 1: leave towards sign(tau) (a0 >= 0: +)
    x = (0.1, 0.3, 0.5, 0.0, XC)
    for tau0, side in ((0.5, 1), (-0.5, -1), (0.0, 1)):
        got = hg.gts_transition(G_ZERO, 0.0, x, mode_pack(0, 1, 1, HOLD_NONE), data("hybrid4", p=NEG, tau0=tau0))
        assert got[0] == mode_pack(0, side, 1, HOLD_NONE), tau0


def test_stuck_mode_exits_are_trusted_at_their_root():
    x = (0.1, 0.0, 0.5, 0.0, XC)
    held = mode_pack(0, 0, 1, HOLD_FILIPPOV)
    # at the root of G_SLIP_UP a+ = (tau - a1) / J_m = 0: slide up (the rules alone would keep it held)
    got = hg.gts_transition(G_SLIP_UP, 0.0, x, held, data("hybrid4", tau0=P.a1))
    assert got == (mode_pack(0, 1, 1, HOLD_NONE), 0.1, 0.0, 0.5, 0.0)
    got = hg.gts_transition(G_SLIP_DOWN, 0.0, x, held, data("hybrid4", tau0=-P.a1))
    assert got == (mode_pack(0, -1, 1, HOLD_NONE), 0.1, 0.0, 0.5, 0.0)
    # within the rounding slack (1e-9 rad/s^2) still trusted; 1e-3 rad/s^2 away it is not: held again
    got = hg.gts_transition(G_SLIP_UP, 0.0, x, held, data("hybrid4", tau0=P.a1 - 5e-12))  # a+ = -5e-10
    assert got[0] == mode_pack(0, 1, 1, HOLD_NONE)
    got = hg.gts_transition(G_SLIP_UP, 0.0, x, held, data("hybrid4", tau0=P.a1 - 1e-5))  # a+ = -1e-3
    assert got[0] == held
    got = hg.gts_transition(G_SLIP_DOWN, 0.0, x, held, data("hybrid4", tau0=-P.a1 + 1e-5))
    assert got[0] == held
    # breakaway (Stribeck) at its root |tau| = F_s: slide towards sign(tau); below it: Filippov
    stuck = mode_pack(0, 0, 1, HOLD_STICTION)
    for tau0, side, hold in ((P.F_s, 1, HOLD_NONE), (-P.F_s, -1, HOLD_NONE), (1.0, 0, HOLD_FILIPPOV)):
        got = hg.gts_transition(G_BREAKAWAY, 0.0, x, stuck, data("physical", "stribeck", tau0=tau0))
        assert got == (mode_pack(0, side, 1, hold), 0.1, 0.0, 0.5, 0.0), tau0
    # both sides open (a pushing friction) at zero torque: the tie goes to +, else to the torque's side
    for tau0, side in ((0.0, 1), (-0.5, -1)):
        got = hg.gts_transition(G_BREAKAWAY, 0.0, x, stuck, data("hybrid4", p=NEG, tau0=tau0))
        assert got[0] == mode_pack(0, side, 1, HOLD_NONE), tau0


def test_leaving_a_stuck_contact_keeps_the_flank_only_when_pushing_it():
    x = (0.1, 0.0, 0.5 + P.alpha_r, 0.0, XC)
    held = mode_pack(1, 0, 1, HOLD_FILIPPOV)
    # in contact a+ = (tau - a1) / J_pair: at tau = a1 the motor slides up, pushing the right flank
    got = hg.gts_transition(G_SLIP_UP, 0.0, x, held, data("hybrid4", tau0=P.a1))
    assert got[0] == mode_pack(1, 1, 1, HOLD_NONE)
    # at tau = -a1 it slides down, away from the right flank: the gap opens (then a- = 0 in the gap too)
    got = hg.gts_transition(G_SLIP_DOWN, 0.0, x, held, data("hybrid4", tau0=-P.a1))
    assert got[0] == mode_pack(0, -1, 1, HOLD_NONE)
    xl = (0.1, 0.0, 0.5 - P.alpha_l, 0.0, XC)
    got = hg.gts_transition(G_SLIP_DOWN, 0.0, xl, mode_pack(-1, 0, 1, HOLD_FILIPPOV), data("hybrid4", tau0=-P.a1))
    assert got[0] == mode_pack(-1, -1, 1, HOLD_NONE)


def test_a_removable_zero_is_passed_through_on_the_side_of_the_acceleration(monkeypatch):
    # the FL loop on its own smooth model cancels the friction jump: HOLD_THROUGH, towards the sign of
    # the (continuous) acceleration; reference: fl_law's torque at omega_m = +-1e-300, eqs. 17-18 by hand
    d = fl("smooth")
    for q in (0.004, -0.005):
        x = (0.1, 0.2, 0.5 + q, 0.0, XC)
        accs = []
        for s in (1, -1):
            xs = (x[0], x[1], x[2], s * 1e-300)
            tau, _ = fl_torque(xs, v_ref(fl_transform(xs, P)), P, math.inf)
            accs.append(field_ref("smooth", xs, tau, 0, s * P.a1, P)[3])
        side = 1 if accs[0] + accs[1] > 0 else -1
        for came in (1, -1):
            got = hg.gts_transition(G_ZERO, 0.0, x, mode_pack(0, came, 1, HOLD_NONE), d)
            assert got == (mode_pack(0, side, 1, HOLD_THROUGH), 0.1, 0.2, 0.5 + q, 0.0), (q, accs)
    # an equilibrium at omega_m = 0 (both one-sided accelerations 0): pass on away from where it came from
    monkeypatch.setattr(hg, "net_acceleration", lambda t, x, region, side, d, k=0: 0.0)
    for came, side in ((1, -1), (-1, 1)):
        assert hg.gts_transition(G_ZERO, 0.0, x, mode_pack(0, came, 1, HOLD_NONE), d)[0] == mode_pack(0, side, 1, HOLD_THROUGH)
    assert hg.gts_initial(x, d)[1] == mode_pack(0, 1, 1, HOLD_THROUGH)  # from nowhere: +


def test_a_sample_instant_moves_to_the_next_interval_with_its_torque():
    # a stuck Stribeck motor with tau = 1 < F_s until t = 0.1, then 2 > F_s: it breaks away at once
    tab = np.array([[0.0, 1.0, 0.0], [0.1, 2.0, 0.0]])
    d = data("physical", "stribeck", tab=tab, table=True)
    x = (0.0, 0.0, 0.0, 0.0, XC)
    stuck = mode_pack(0, 0, 1, HOLD_STICTION)
    assert hg.gts_initial(x, d)[:2] == (0, stuck)
    got = hg.gts_transition(G_SAMPLE, 0.1, x, stuck, d)
    assert got == (mode_pack(0, 1, 1, HOLD_NONE) + MODE_STRIDE, 0.0, 0.0, 0.0, 0.0)
    # a moving motor keeps its branch and moves to the next interval; other guards keep the interval
    got = hg.gts_transition(G_SAMPLE, 0.1, (0.0, 0.0, 0.0, -0.2, XC), mode_pack(0, -1, 1, HOLD_NONE), d)
    assert got[0] == mode_pack(0, -1, 1, HOLD_NONE) + MODE_STRIDE
    got = hg.gts_transition(G_ZERO, 0.3, x, mode_pack(0, 1, 1, HOLD_NONE) + MODE_STRIDE, d)
    assert got[0] == mode_pack(0, 1, 1, HOLD_NONE) + MODE_STRIDE  # interval 1's 2 N m > F_s


# --------------------------------------------------------------------------------------
# initial mode
# --------------------------------------------------------------------------------------
def test_initial_hybrid4_inside_on_and_beyond_the_flanks():
    d = data("hybrid4", tau0=3.0)
    assert hg.gts_initial((0.0, 0.5, 0.0, -1.0, XC), d) == (0, mode_pack(0, -1, 2, HOLD_NONE), 0.0, 0.5, 0.0, -1.0)
    assert hg.gts_initial((0.0, 0.5, 0.0, 0.2, XC), d) == (0, mode_pack(0, 1, 1, HOLD_NONE), 0.0, 0.5, 0.0, 0.2)
    # the tolerance 1e-12 max(1, |theta_m|): at theta_m = 100 rad it is 1e-10 rad
    th_m = 100.0
    for dq, status in ((5e-11, 0), (-5e-11, 0), (3e-10, 1)):
        th_l = (th_m - P.alpha_r - dq) / P.k_g  # q = alpha_r + dq
        got = hg.gts_initial((th_l, 0.0, th_m, 1.0, XC), d)
        assert got[0] == status, dq
        if status:
            assert got == (1, 0, th_l, 0.0, th_m, 1.0)  # refused, the state handed back
        else:
            assert got[1] == mode_pack(1, 1, 1, HOLD_NONE) and near(got[5], 1 / 3, rel=1e-12)
    for dq, status in ((-5e-13, 0), (2e-12, 1)):  # near theta_m = 0 the tolerance is 1e-12 rad
        got = hg.gts_initial((0.0, 0.0, -P.alpha_l - dq, -1.0, XC), d)
        assert got[0] == status, dq
    got = hg.gts_initial((0.0, 0.0, -P.alpha_l, -1.0, XC), data("hybrid4", tau0=-3.0))
    assert got[:2] == (0, mode_pack(-1, -1, 1, HOLD_NONE)) and near(got[5], -1 / 3, rel=1e-12)
    # beyond the right flank by 1e-9 rad near 0 (tolerance 1e-12): interpenetration
    assert hg.gts_initial((0.0, 0.0, P.alpha_r + 1e-9, 0.0, XC), d)[0] == 1


def test_initial_physical_branch_follows_q_and_at_a_corner_its_motion():
    d = data("physical", "viscous")
    ar, al = P.alpha_r, P.alpha_l
    cases = [  # (theta_m, omega_l, omega_m) with theta_l = 0: q = theta_m, qd = omega_m - k_g omega_l
        ((ar + 1e-4, 0.0, 0.0), 1), ((ar, 0.0, 0.1), 1), ((ar, 0.0, 0.0), 0), ((ar, 0.1, 0.1), 0),
        ((-al - 1e-4, 0.0, 0.0), -1), ((-al, 0.0, -0.1), -1), ((-al, 0.0, 0.0), 0), ((-al, -0.1, -0.1), 0),
        ((0.0, 0.0, 0.3), 0),
    ]
    for (th_m, w_l, w_m), region in cases:
        got = hg.gts_initial((0.0, w_l, th_m, w_m, XC), d)
        assert got == (0, mode_pack(region, 1, 1, HOLD_NONE), 0.0, w_l, th_m, w_m), (th_m, w_l, w_m)
    # the smooth plant has no regions; a two-line friction at rest decides the side (tau = 3 > a1: +)
    got = hg.gts_initial((0.0, 0.0, 0.01, 0.0, XC), data("smooth", tau0=3.0))
    assert got == (0, mode_pack(0, 1, 1, HOLD_NONE), 0.0, 0.0, 0.01, 0.0)


# --------------------------------------------------------------------------------------
# outputs
# --------------------------------------------------------------------------------------
def test_outputs_row(rng):
    # (tau, fl_status, q, T_mesh, mode code, z1..z4) with z on the design parameters (fl_law.fl_transform)
    for plant, friction, regions in PLANTS:
        d = fl(plant, friction, pd=PD, tau_max=3.0)
        for x in states(rng, 4):
            for region in regions:
                for side in (1, -1, 0):
                    mode = mode_pack(region, side, 1, HOLD_FILIPPOV if side == 0 else HOLD_NONE)
                    seen = x[3] if x[3] * side > 0 else side * 1e-300  # the FL law's own jump (stop 28)
                    xs = (x[0], x[1], x[2], seen)
                    tau, status = fl_torque(xs, v_ref(fl_transform(xs, PD)), PD, 3.0)
                    q = x[2] - P.k_g * x[0]
                    if plant == "physical":
                        T = dead_zone_ref(q, region, P)
                    elif plant == "smooth":
                        T = smooth_ts_ref(q, P)
                    elif region and side:
                        T = contact_torque_ref(x, tau, friction_ref(x[3], P, friction, side, 1), P)
                    else:
                        T = 0.0  # the gap, or a held pair (omega_l = 0, no load torque)
                    code = (MODE_CONTACT if region else 0) | (MODE_STUCK if side == 0 else 0)
                    row = hg.gts_outputs(0.0, x, mode, d)
                    assert len(row) == hg.N_OUTPUTS == len(hg.OUTPUT_NAMES)
                    assert row[0] == tau and row[1] == float(status) and type(row[1]) is float
                    assert near(row[2], q, rel=1e-12, abs_=1e-15)
                    assert near(row[3], T, rel=1e-10, abs_=1e-12), (plant, region, side)
                    assert row[4] == float(code) and type(row[4]) is float
                    assert close(row[5:], fl_transform(x[:4], PD))
    # HOLD_THROUGH entered on side - with omega_m > 0: the contact torque of side + (line 1)
    d = data("hybrid4", tau0=2.0)
    x = (0.0, 0.1, P.alpha_r, 0.2, XC)
    T = hg.gts_outputs(0.0, x, mode_pack(1, -1, 1, HOLD_THROUGH), d)[3]
    assert near(T, contact_torque_ref(x, 2.0, friction_ref(0.2, P, "two-line", 1, 1), P), rel=REL)


def test_the_flat_rows_of_a_table_are_read_row_major():
    # data_buffer reshapes the table to (-1, 3): a flat row-major list is the same table
    aux = hg.data_buffer(NO_LINEAR, TAB.ravel().tolist())
    assert np.array_equal(hg.buffer_parts(aux)[1], TAB)
    assert hg.data_buffer(NO_LINEAR, [])[:2].tolist() == [0.0, 0.0]


# --------------------------------------------------------------------------------------
# boundaries of the rules (the inclusive ends the docstrings state)
# --------------------------------------------------------------------------------------
def test_initial_flank_tolerance_is_inclusive():
    # 'q on a flank (to 1e-12 max(1, |theta_m|) rad)': at theta_l = 0, q = theta_m exactly, tol = 1e-12
    ar, al = P.alpha_r, P.alpha_l
    right, left = data("hybrid4", tau0=3.0), data("hybrid4", tau0=-3.0)
    for th_m, d, w, region in ((ar + 1e-12, right, 1.0, 1), (ar - 1e-12, right, 1.0, 1),
                               (-al - 1e-12, left, -1.0, -1), (-al + 1e-12, left, -1.0, -1)):
        status, mode, *y = hg.gts_initial((0.0, 0.0, th_m, w, XC), d)
        assert status == 0 and hg.mode_unpack(mode)[0] == region, th_m
        assert near(y[3], w / 3, rel=1e-12)  # the impact: J_m w / J_pair = w / 3


def test_the_first_line_includes_v_sw():
    # eq. 6: line 1 for |omega_m| <= v_sw; at omega_m = v_sw exactly (the same expression as switching_speed)
    d = data("hybrid4", tau0=0.0)
    for w, line in ((v_sw(P), 1), (-v_sw(P), 1), (np.nextafter(v_sw(P), 1.0), 2)):
        assert hg.gts_initial((0.0, 0.0, 0.0, w, XC), d)[1] == mode_pack(0, 1 if w > 0 else -1, line, HOLD_NONE), w


def test_stick_and_slide_at_the_ends_of_the_rules():
    x = (0.1, 0.3, 0.5, 0.0, XC)
    gap = mode_pack(0, 1, 1, HOLD_NONE)
    # Stribeck (eq. 3): stick while |A| <= F_s; at |A| = F_s it sticks, 5 mN m above (0.5 rad/s^2) it slides
    for tau0, want in ((P.F_s, mode_pack(0, 0, 1, HOLD_STICTION)), (P.F_s + 0.005, mode_pack(0, 1, 1, HOLD_NONE))):
        assert hg.gts_transition(G_ZERO, 0.0, x, gap, data("physical", "stribeck", tau0=tau0))[0] == want, tau0
    # two-line: slide only if a one-sided field points away (a+ > 0 or a- < 0); a+ = 0 at tau = a1 is held
    for tau0, want in ((P.a1, mode_pack(0, 0, 1, HOLD_FILIPPOV)), (-P.a1, mode_pack(0, 0, 1, HOLD_FILIPPOV)),
                       (P.a1 + 0.005, mode_pack(0, 1, 1, HOLD_NONE)), (-P.a1 - 0.005, mode_pack(0, -1, 1, HOLD_NONE))):
        assert hg.gts_transition(G_ZERO, 0.0, x, gap, data("hybrid4", tau0=tau0))[0] == want, tau0


def test_the_decisions_at_zero_on_given_accelerations(monkeypatch):
    # the rules of _select_at_zero on one-sided accelerations set here (net_acceleration replaced):
    x = (0.1, 0.0, 0.5, 0.0, XC)
    d = data("hybrid4", tau0=0.0)
    gap = mode_pack(0, 1, 1, HOLD_NONE)
    held = mode_pack(0, 0, 1, HOLD_FILIPPOV)
    # equal accelerations on both sides: no jump, removable; pass through towards their sign
    for a, side in ((0.5, 1), (-0.5, -1), (2e-3, 1)):
        monkeypatch.setattr(hg, "net_acceleration", lambda t, x, region, s, d, k=0, a=a: a)
        assert hg.gts_transition(G_ZERO, 0.0, x, gap, d)[0] == mode_pack(0, side, 1, HOLD_THROUGH), a
    # a stuck-mode exit is trusted down to -SLACK_ACC = -1e-9 rad/s^2 inclusive (a+ = -1e-9, a- = +1e-9)
    monkeypatch.setattr(hg, "net_acceleration", lambda t, x, region, s, d, k=0: -1e-9 * s)
    assert hg.gts_transition(G_SLIP_UP, 0.0, x, held, d)[0] == mode_pack(0, 1, 1, HOLD_NONE)
    assert hg.gts_transition(G_SLIP_DOWN, 0.0, x, held, d)[0] == mode_pack(0, -1, 1, HOLD_NONE)
    stuck = mode_pack(0, 0, 1, HOLD_STICTION)  # breakaway at zero torque: a0 = 0 -> side + first
    assert hg.gts_transition(G_BREAKAWAY, 0.0, x, stuck, data("physical", "stribeck"))[0] == mode_pack(0, 1, 1, HOLD_NONE)
    # 'jump_excess <= 0: removable' inclusive: at 0 the motor passes through
    monkeypatch.undo()
    monkeypatch.setattr(hg, "jump_excess", lambda t, x, region, d, k=0: 0.0)
    assert hg.gts_transition(G_ZERO, 0.0, x, gap, data("hybrid4", tau0=3.0))[0] == mode_pack(0, 1, 1, HOLD_THROUGH)


# --------------------------------------------------------------------------------------
# the FL controller at omega_m = 0
# --------------------------------------------------------------------------------------
def fl_at(x, w, pd=P):
    """fl_law's torque at x with omega_m replaced by w (eq. 29 input computed here)."""
    xs = (x[0], x[1], x[2], w)
    return fl_torque(xs, v_ref(fl_transform(xs, pd)), pd, math.inf)[0]


def test_one_sided_accelerations_and_breakaway_with_the_fl_loop():
    # the law sees omega_m = side * 1e-300 (its one-sided limit) and the plant's omega_l (0 for a pair in contact)
    for plant, friction, region, q in (("physical", "two-line", 1, 0.004), ("physical", "stribeck", -1, -0.005),
                                       ("smooth", "two-line", 0, 0.0003), ("hybrid4", "two-line", 1, P.alpha_r),
                                       ("hybrid4", "two-line", 0, 0.0)):
        d = fl(plant, friction, pd=PD)
        x = (0.3, 0.4, P.k_g * 0.3 + q, 0.0, XC)
        w_l = 0.0 if (plant == "hybrid4" and region) else x[1]
        f1 = P.F_s if friction == "stribeck" else P.a1
        for s in (1, -1):
            xs = (x[0], w_l, x[2], s * 1e-300)
            want = field_ref(plant, xs, fl_at(xs, s * 1e-300, PD), region, s * f1, P)[3]
            assert near(hg.net_acceleration(0.0, x, region, s, d), want), (plant, region, s)
        # breakaway: the law at rest (sign(0) = 0), the applied torque against +-F_s
        xs = (x[0], w_l, x[2], 0.0)
        tau = fl_at(xs, 0.0, PD)
        brk = max(field_ref(plant, xs, tau, region, P.F_s, P)[3], -field_ref(plant, xs, tau, region, -P.F_s, P)[3])
        assert near(hg.gts_guard(G_BREAKAWAY, 0.0, x, mode_pack(region, 0, 1, HOLD_STICTION), d), brk), plant


def test_the_fl_loop_passes_through_zero_on_every_plant():
    # the law designed with the plant's own two-line friction cancels its jump on each plant; the side is
    # that of the mean one-sided acceleration (fl_law's torque, the plant's equation by hand); both signs occur
    signs = set()
    for plant, region, q in (("physical", 1, 0.004), ("physical", -1, -0.005), ("hybrid4", 1, P.alpha_r),
                             ("hybrid4", 0, 0.0), ("smooth", 0, 0.004), ("smooth", 0, -0.005)):
        d = fl(plant)
        for th_l in (0.1, 2.5):
            x = (th_l, 0.2, P.k_g * th_l + q, 0.0, XC)
            w_l = 0.0 if plant == "hybrid4" else x[1]  # G_ZERO stops a pair in contact; the free load (gap) at 0.2

            def side_of(region):
                acc = [field_ref(plant, (x[0], w_l, x[2], s * 1e-300), fl_at((x[0], w_l, x[2]), s * 1e-300), region,
                                 s * P.a1, P)[3] for s in (1, -1)]
                return 1 if acc[0] + acc[1] > 0 else -1

            side, where = side_of(region), region
            if plant == "hybrid4" and region and side != region:
                # moving off the flank: the contact torque J_l acc / k_g^2 pulls (sign of the side), the gap opens
                where = 0
                side = side_of(0)
            signs.add(side)
            got = hg.gts_transition(G_ZERO, 0.0, (x[0], w_l, *x[2:]), mode_pack(region, 1, 1, HOLD_NONE), d)
            assert got[0] == mode_pack(where, side, 1, HOLD_THROUGH), (plant, region, th_l)
    assert signs == {1, -1}


def test_a_small_mismatch_leaves_a_real_jump():
    # pd's a1 1 mN m above the plant's: a+ - a- = 2 * 0.001 / J_m = 0.2 rad/s^2, not removable (JUMP_RTOL ~1e-9)
    d = fl("physical", pd=TABLE1.replace(a1=P.a1 + 0.001).vector())
    x = (0.1, 0.2, 0.5 + 0.0003, 0.0, XC)
    assert 0.19 < hg.jump_excess(0.0, x, 0, d) < 0.21
    assert hg.mode_unpack(hg.gts_transition(G_ZERO, 0.0, x, mode_pack(0, 1, 1, HOLD_NONE), d)[0])[3] != HOLD_THROUGH


PD3 = TABLE1.replace(a1=3.0).vector()  # the law compensates a1 = 3 N m on a plant with 1.5: omega_m = 0 repels


def _fl_linear_at(x, tau_target, pd, **kw):
    """The FL law with a linear outer loop of no states whose output is the constant v giving tau_target at x.

    v = D [r, z] with D = (v, 0, 0, 0, 0) and r = 1; v = Lf4h + tau_target Lg Lf3h from fl_law's own terms
    at omega_m = 0 (tau_target = 0: v = Lf4h exactly, so the law commands exactly 0 N m there)."""
    from gtsctl.models.fl_law import smooth_fl_terms
    terms = smooth_fl_terms((x[0], x[1], x[2], 0.0), pd)
    v = terms[4] + tau_target * terms[5]
    lc = (np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((1, 0)), np.array([[v, 0.0, 0.0, 0.0, 0.0]]))
    return data("physical", kw.pop("friction", "two-line"), pd=pd, lc=lc, linear="fl", r=1.0, **kw), v


def test_sign_at_rest_torque_compensates_in_the_direction_of_the_command():
    x = (0.2, 0.1, 1.001, 0.0, XC)
    held = mode_pack(0, 0, 1, HOLD_FILIPPOV)
    for target in (3.0, 0.5, 0.0, -0.5, -3.0):
        d, v = _fl_linear_at(x, target, P, sign_at_rest="torque")
        tau0 = fl_torque(x[:4], v, P, math.inf)[0]  # the command without compensation, sign(0) = 0
        assert near(tau0, target, rel=1e-9, abs_=1e-12)
        s = (tau0 > 0) - (tau0 < 0)
        want = fl_torque((x[0], x[1], x[2], s * 1e-300), v, P, math.inf)
        assert hg.gts_torque(0.0, x, held, d) == want, target
        if s == 0:  # exactly 0 N m commanded: no direction, no compensation (the law at +1e-300 would add a1)
            assert want[0] == 0.0 and fl_torque((x[0], x[1], x[2], 1e-300), v, P, math.inf)[0] > 1.0


def test_a_repulsive_zero_under_the_fl_loop_follows_the_uncompensated_torque():
    # the law adds +-3 N m at omega_m = +-0, the plant's friction is 1.5: both sides point away; the side is that
    # of the law's torque at rest (-0.5 N m here), not of its one-sided limits (+2.5 / -3.5 N m)
    x = (0.2, 0.1, 1.001, 0.0, XC)
    for friction, guard, mode in (("two-line", G_ZERO, mode_pack(0, 1, 1, HOLD_NONE)),
                                  ("stribeck", G_BREAKAWAY, mode_pack(0, 0, 1, HOLD_STICTION))):
        for target, side in ((-0.5, -1), (0.5, 1)):
            d, v = _fl_linear_at(x, target, PD3, friction=friction)
            assert fl_torque((x[0], x[1], x[2], 1e-300), v, PD3, math.inf)[0] > 2.0  # the + limit pushes +
            assert hg.gts_transition(guard, 0.0, x, mode, d)[0] == mode_pack(0, side, 1, HOLD_NONE), (friction, target)


# --------------------------------------------------------------------------------------
# the sample interval reaches every kernel (CTRL_TABLE: t and k decide the torque)
# --------------------------------------------------------------------------------------
TABK = np.array([[0.0, -3.0, 0.0], [0.1, 0.5, 0.0], [0.3, 3.0, 0.0]])  # interval 0: -3 N m, 1: 0.5, 2: 3


def tabled(plant, friction="two-line", p=P, **kw):
    return data(plant, friction, p=p, tab=TABK, table=True, **kw)


def test_the_table_torque_in_fields_guards_and_outputs():
    t, k, tau = 0.2, 1, 0.5
    for plant, friction, region in (("hybrid4", "two-line", 1), ("hybrid4", "two-line", 0), ("physical", "stribeck", 1),
                                    ("physical", "two-line", -1), ("smooth", "two-line", 0)):
        d = tabled(plant, friction)
        q = {1: 0.004 if plant == "physical" else P.alpha_r, 0: 0.0003, -1: -0.005}[region]
        x = (0.3, 0.4, P.k_g * 0.3 + q, 0.2, XC)
        moving = mode_pack(region, 1, 1, HOLD_NONE) + k * MODE_STRIDE
        assert hg.gts_torque(t, x, moving, d) == (tau, 0)
        f = friction_ref(x[3], P, friction, 1, 1)
        assert close(hg.gts_field(t, x, moving, d), field_ref(plant, x, tau, region, f, P))
        row = hg.gts_outputs(t, x, moving, d)
        assert row[0] == tau and row[1] == 0.0
        if plant == "hybrid4" and region:
            assert near(row[3], contact_torque_ref(x, tau, f, P))
            assert near(hg.gts_guard(G_MESH, t, x, moving, d), contact_torque_ref(x, tau, f, P))
            through = mode_pack(region, -1, 1, HOLD_THROUGH) + k * MODE_STRIDE  # entered on -, omega_m > 0
            assert near(hg.gts_outputs(t, x, through, d)[3], contact_torque_ref(x, tau, f, P))
        x0 = (x[0], x[1], x[2], 0.0, XC)
        f1 = P.F_s if friction == "stribeck" else P.a1
        for kk, tk in ((k, tau), (None, -3.0)):  # k omitted: interval 0
            args = () if kk is None else (kk,)
            up, down = acc0_ref(plant, x0, tk, region, f1), acc0_ref(plant, x0, tk, region, -f1)
            assert near(hg.net_acceleration(t, x0, region, 1, d, *args), up)
            assert near(hg.net_acceleration(t, x0, region, -1, d, *args), down)
            j0 = abs(acc0_ref(plant, x0, 0.0, region, f1) - acc0_ref(plant, x0, 0.0, region, -f1))
            jump = abs(up - down) - 1e-9 * (abs(up) + abs(down) + j0)
            assert near(hg.jump_excess(t, x0, region, d, *args), jump, rel=1e-13, abs_=1e-13)
        up, down = acc0_ref(plant, x0, tau, region, f1), acc0_ref(plant, x0, tau, region, -f1)
        assert near(hg.gts_guard(G_JUMP, t, x0, mode_pack(region, 1, 1, HOLD_THROUGH) + MODE_STRIDE, d),
                    abs(up - down) - 1e-9 * (abs(up) + abs(down) + abs(acc0_ref(plant, x0, 0.0, region, f1)
                                                                        - acc0_ref(plant, x0, 0.0, region, -f1))),
                    rel=1e-13, abs_=1e-13)
        held = mode_pack(region, 0, 1, HOLD_FILIPPOV) + MODE_STRIDE
        assert near(hg.gts_guard(G_SLIP_UP, t, x0, held, d), up)
        assert near(hg.gts_guard(G_SLIP_DOWN, t, x0, held, d), -down)
        brk = max(acc0_ref(plant, x0, tau, region, P.F_s), -acc0_ref(plant, x0, tau, region, -P.F_s))
        assert near(hg.gts_guard(G_BREAKAWAY, t, x0, mode_pack(region, 0, 1, HOLD_STICTION) + MODE_STRIDE, d), brk)


def test_the_table_torque_in_transitions():
    t = 0.2
    x = (0.1, 0.0, 0.5, 0.0, XC)
    i1 = MODE_STRIDE  # interval 1: 0.5 N m < a1, F_s (held); interval 0 would be -3 N m (slides -)
    filippov = mode_pack(0, 0, 1, HOLD_FILIPPOV) + i1
    d = tabled("hybrid4")
    assert hg.gts_transition(G_ZERO, t, x, mode_pack(0, 1, 1, HOLD_NONE) + i1, d)[0] == filippov
    assert hg.gts_transition(G_JUMP, t, x, mode_pack(0, 1, 1, HOLD_THROUGH) + i1, d)[0] == filippov
    assert hg.gts_transition(G_SLIP_UP, t, x, filippov, d)[0] == filippov  # a+ = -100 rad/s^2: not at the root
    ds = tabled("physical", "stribeck")
    assert hg.gts_transition(G_ZERO, t, x, mode_pack(0, 1, 1, HOLD_NONE) + i1, ds)[0] == mode_pack(0, 0, 1, HOLD_STICTION) + i1
    assert hg.gts_transition(G_BREAKAWAY, t, x, mode_pack(0, 0, 1, HOLD_STICTION) + i1, ds)[0] == filippov
    # a pushing friction (a1 = -1 N m): 0.5 N m leaves +, interval 0's -3 N m would leave -
    neg = tabled("physical", p=NEG)
    assert hg.gts_transition(G_ZERO, t, x, mode_pack(0, 1, 1, HOLD_NONE) + i1, neg)[0] == mode_pack(0, 1, 1, HOLD_NONE) + i1
    # interval 2 (3 N m) keeps the flank after the impact at 1 rad/s; interval 0 (-3 N m) would open it
    xr = (0.0, 0.0, P.alpha_r, 1.0, XC)
    got = hg.gts_transition(G_RIGHT, 0.35, xr, mode_pack(0, 1, 1, HOLD_NONE) + 2 * MODE_STRIDE, d)
    assert got[0] == mode_pack(1, 1, 1, HOLD_NONE) + 2 * MODE_STRIDE
    # a stuck Stribeck motor at the sample instant 0.3 s: 0.5 -> 3 N m breaks away (the 'cross' diagnostic
    # does not apply to a motor that came from rest)
    dc = tabled("physical", "stribeck", sliding="cross")
    got = hg.gts_transition(G_SAMPLE, 0.3, x, mode_pack(0, 0, 1, HOLD_STICTION) + i1, dc)
    assert got == (mode_pack(0, 1, 1, HOLD_NONE) + 2 * MODE_STRIDE, 0.1, 0.0, 0.5, 0.0)


def test_a_sample_instant_keeps_a_pushed_contact_moving_backwards():
    # hybrid4 on the right flank, the pair moving backwards (omega_m = -0.2, omega_l = omega_m / k_g), the torque
    # steps 0 -> 3 N m: the constraint torque (by hand) presses the flank, so the contact stays
    tab = np.array([[0.0, 0.0, 0.0], [0.1, 3.0, 0.0]])
    d = data("hybrid4", tab=tab, table=True)
    x = (0.0, -0.04, P.alpha_r, -0.2, XC)
    assert contact_torque_ref(x, 3.0, friction_ref(-0.2, P, "two-line", -1, 1), P) > 0.0
    got = hg.gts_transition(G_SAMPLE, 0.1, x, mode_pack(1, -1, 1, HOLD_NONE), d)
    assert got == (mode_pack(1, -1, 1, HOLD_NONE) + MODE_STRIDE, 0.0, -0.04, P.alpha_r, -0.2)


def test_initial_mode_reads_the_table_at_t_0():
    # the table's line at t = 0 (1 N m, rising 1 N m/s): a Stribeck motor at rest sticks (1 < F_s = 1.5)
    tab = np.array([[0.0, 1.0, 1.0], [5.0, 6.0, 0.0]])
    d = data("physical", "stribeck", tab=tab, table=True)
    assert hg.gts_initial((0.0, 0.0, 0.0, 0.0, XC), d)[:2] == (0, mode_pack(0, 0, 1, HOLD_STICTION))


def test_initial_mode_reads_the_table_at_the_runs_start():
    # found by this module (an xfail until the fix of stop 28: gts_initial read the table at t = 0)
    # run_batch(t_eval starting at t0 = 1 s) hands TabulatedInput.table(1.0): row 0 = (1.0, tau(1) = 2, slope 1);
    # at t0 the torque 2 N m > F_s = 1.5, so the motor at rest breaks away at once (eq. 3)
    tab = np.array([[1.0, 2.0, 1.0], [5.0, 6.0, 0.0]])
    d = data("physical", "stribeck", tab=tab, table=True)
    assert hg.gts_initial((0.0, 0.0, 0.0, 0.0, XC), d)[1] == mode_pack(0, 1, 1, HOLD_NONE)


def test_the_cross_diagnostic_after_an_impact_that_stops_the_pair():
    # J_m omega_m + (J_l / k_g) omega_l = 0.01 * 0.5 - 0.1 * 0.05 = 0: the impact stops the pair (omega_m+ = 0);
    # 'cross' then reverses the side the motor came from (+ -> -); the flank holds (T = J_l a1 / (J_pair k_g^2) > 0)
    x = (0.0, -0.05, P.alpha_r, 0.5, XC)
    assert P.J_m * x[3] + P.J_l * x[1] / P.k_g == 0.0  # exactly, in the order hybrid4_impact rounds it
    got = hg.gts_transition(G_RIGHT, 0.0, x, mode_pack(0, 1, 1, HOLD_NONE), data("hybrid4", sliding="cross"))
    assert got == (mode_pack(1, -1, 1, HOLD_NONE), 0.0, 0.0, P.alpha_r, 0.0)


def test_breakaway_under_the_fl_loop_reads_the_law_at_rest_on_both_sides():
    # (|A| - F_s) / J_m with A the law's torque at omega_m = 0 (no compensation), here A = -1 N m < 0: the
    # second (negative) side decides, -(A + F_s) / J_m = -50 rad/s^2 (the first is (A - F_s) / J_m = -250)
    x = (0.2, 0.1, 1.001, 0.0, XC)
    for target in (-1.0, 1.0):
        d, v = _fl_linear_at(x, target, P, friction="stribeck")
        A = fl_torque(x[:4], v, P, math.inf)[0]
        assert near(A, target, rel=1e-9)
        want = max((A - P.F_s) / P.J_m, -(A + P.F_s) / P.J_m)
        assert near(hg.gts_guard(G_BREAKAWAY, 0.0, x, mode_pack(0, 0, 1, HOLD_STICTION), d), want, rel=1e-9), target


def test_a_contact_without_torque_stays_until_the_mesh_guard_ends_it(monkeypatch):
    # after the impact the flanks separate only if T would pull them apart (T * flank < 0); at T = 0 exactly
    # they stay, and G_MESH (direction -flank) ends the contact if T then reverses
    monkeypatch.setattr(hg, "_contact_torque", lambda t, x, mode, d: 0.0)
    x = (0.0, 0.0, P.alpha_r, 1.0, XC)
    assert hg.gts_transition(G_RIGHT, 0.0, x, mode_pack(0, 1, 1, HOLD_NONE), data("hybrid4"))[0] == mode_pack(1, 1, 1, HOLD_NONE)


def test_the_cross_diagnostic_when_the_jump_reappears_at_zero():
    # G_JUMP with omega_m = 0 exactly: the rules at zero, under 'cross' the side reverses (+ -> -) instead of holding
    x = (0.1, 0.2, 0.5, 0.0, XC)
    got = hg.gts_transition(G_JUMP, 0.0, x, mode_pack(0, 1, 1, HOLD_THROUGH), data("hybrid4", tau0=0.5, sliding="cross"))
    assert got == (mode_pack(0, -1, 1, HOLD_NONE), 0.1, 0.2, 0.5, 0.0)

"""The three plants as control.NonlinearIOSystem: signals, sign conventions, invariants."""

import control as ct
import numpy as np
import pytest

from gtsctl.models import dynamics as dyn
from gtsctl.models.backlash import dead_zone, dead_zone_energy, smooth_dead_zone
from gtsctl.errors import GtsctlInputError
from gtsctl.systems.plants import PLANT_OUTPUT_NAMES, STATE_NAMES, hybrid4_plant, make_plant, physical_plant, smooth_plant

PAPER_X0 = [2.0, 0.5, 10.0, 1.0]


@pytest.mark.parametrize("kind", ["smooth", "hybrid4", "physical"])
def test_signal_names(kind):
    sys = make_plant(kind)
    assert isinstance(sys, ct.NonlinearIOSystem)
    assert sys.input_labels == ["tau"]
    assert sys.state_labels == list(STATE_NAMES) == ["theta_l", "omega_l", "theta_m", "omega_m"]
    assert sys.output_labels == list(PLANT_OUTPUT_NAMES)


@pytest.mark.parametrize(
    "sys",
    [smooth_plant(), hybrid4_plant(), physical_plant(), physical_plant(friction="stribeck"),
     physical_plant(friction="two-line")],
    ids=["smooth", "hybrid4", "physical-viscous", "physical-stribeck", "physical-two-line"],
)
def test_every_plant_simulates_with_input_output_response(sys):
    # tau = 3 N m > a1 = F_s = 1.5 N m: the motor keeps accelerating (no sign() chattering).
    t = np.linspace(0.0, 1.0, 101)
    res = ct.input_output_response(sys, t, 3.0, PAPER_X0)
    y = res.outputs
    assert y.shape == (len(PLANT_OUTPUT_NAMES), t.size)
    assert np.all(np.isfinite(y))
    # q output = theta_m - k_g theta_l (definition, exact up to rounding).
    np.testing.assert_allclose(y[4], y[2] - 5.0 * y[0], atol=1e-12)
    assert y[3, -1] > PAPER_X0[3]  # the driven motor sped up


def test_physical_sign_convention(pvec):
    # Eq. 1: the motor feels -Dead(q), the load +k_g Dead(q). q = 0.011 -> Dead = 0.003 (hand).
    x = (0.0, 0.0, 0.011, 0.0)
    dx = dyn.physical_rhs(x, 0.0, pvec, dyn.FRICTION_VISCOUS, 0.0)
    assert dx[3] == pytest.approx(-0.003 / 0.01, rel=1e-12)
    assert dx[1] == pytest.approx(5.0 * 0.003 / 0.5, rel=1e-12)


def test_physical_conserves_energy_and_momentum_without_friction(params):
    # Invariants of eq. 1 with tau = 0, c_m = c_l = 0:
    #   E = J_m w_m^2/2 + J_l w_l^2/2 + V(q)  and  L = J_m w_m + J_l w_l / k_g.
    # A wide gap (0.05 rad) makes the run cross both flanks and the gap several times.
    prm = params.replace(c_m=0.0, c_l=0.0, alpha_r=0.05, alpha_l=0.03)
    sys = physical_plant(prm)
    t = np.linspace(0.0, 5.0, 2001)
    x0 = [0.0, 0.0, 0.0, 2.0]
    res = ct.input_output_response(sys, t, 0.0, x0, solve_ivp_method="DOP853",
                                   solve_ivp_kwargs=dict(rtol=1e-11, atol=1e-12, max_step=0.01))
    th_l, w_l, th_m, w_m = res.states
    q = th_m - prm.k_g * th_l
    E = 0.5 * prm.J_m * w_m**2 + 0.5 * prm.J_l * w_l**2 + dead_zone_energy(q, prm.k_r, prm.k_l, prm.alpha_r, prm.alpha_l)
    L = prm.J_m * w_m + prm.J_l * w_l / prm.k_g
    # E0 = 0.01 * 4 / 2 = 0.02 J (hand). Tolerance: 1e-7 relative (solver rtol 1e-11,
    # the kinks of Dead cost accuracy at the crossings).
    assert E[0] == pytest.approx(0.02, rel=1e-15)
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-7
    assert np.max(np.abs(L - L[0])) < 1e-9
    # The run really exercised the contact: some energy was stored in the spring.
    assert np.max(dead_zone_energy(q, prm.k_r, prm.k_l, prm.alpha_r, prm.alpha_l)) > 1e-3


def test_smooth_input_enters_x4_as_tau_over_B(pvec):
    # Eq. 15-18 with erratum E6: the input vector is (0, 0, 0, 1/B), B = J_m + J_l/k_g^2 = 0.03.
    sys = smooth_plant()
    x = np.array(PAPER_X0)
    d = sys.dynamics(0.0, x, [2.0]) - sys.dynamics(0.0, x, [0.0])
    np.testing.assert_allclose(d, [0.0, 0.0, 0.0, 2.0 / 0.03], rtol=1e-12, atol=1e-12)


def test_smooth_load_equation_sign(pvec):
    # Erratum E7: x2' = (-c_l x2 + k_g Ts(q))/J_l (eq. 14's sign; eqs. 17-18 print -k_g).
    x = (0.0, 0.3, 0.05, 0.0)
    ts = smooth_dead_zone(0.05, 0.3, 0.2, 0.001, 0.002, 20.0)
    dx = dyn.smooth_rhs(x, 0.0, pvec)
    assert dx[1] == pytest.approx((-0.12 * 0.3 + 5.0 * ts) / 0.5, rel=1e-12)
    assert ts > 0 and dx[1] > 0  # the motor ahead of the load pulls the load forward


def test_smooth_friction_branches(pvec):
    # Eq. 17 (|x4| <= v_sw): line d1 (a1, b1); eq. 18: line d2 (a2, b2). B = 0.03 (hand).
    low = dyn.smooth_rhs((0, 0, 0, 0.2), 0.0, pvec)[3]
    high = dyn.smooth_rhs((0, 0, 0, 1.0), 0.0, pvec)[3]
    assert low == pytest.approx(-(1.5 - 2.2 * 0.2) / 0.03, rel=1e-12)
    assert high == pytest.approx(-(0.5567 + 0.1 * 1.0) / 0.03, rel=1e-12)
    assert dyn.smooth_out((0, 0, 0, 1.0), 0.0, pvec)[2] == dyn.MODE_HIGH_SPEED


def test_hybrid4_backlash_mode_is_free(pvec):
    # Eq. 8: in the gap the load only feels c_l, the motor tau - a1 sign - b1 w.
    x = (0.0, 0.4, 0.0, 0.2)  # q = 0: inside the gap
    dx = dyn.hybrid4_rhs(x, 1.0, pvec)
    assert dx[1] == pytest.approx(-0.12 * 0.4 / 0.5, rel=1e-12)
    assert dx[3] == pytest.approx((1.0 - (1.5 - 2.2 * 0.2)) / 0.01, rel=1e-12)
    q, T, mode = dyn.hybrid4_out(x, 1.0, pvec)
    assert (T, mode) == (0.0, 0)


def test_hybrid4_contact_is_rigid_with_reflected_inertia(pvec):
    # Eq. 11 with erratum E4: (J_m + J_l/k_g^2) w_m' = tau - a2 - b2 w_m - c_l w_l/k_g.
    w_m = 1.0
    x = (0.0, w_m / 5.0, 0.001, w_m)   # q = alpha_r, velocities consistent
    tau = 3.0
    acc_hand = (tau - 0.5567 - 0.1 * w_m - 0.12 * 0.2 / 5.0) / 0.03
    dx = dyn.hybrid4_rhs(x, tau, pvec)
    assert dx[3] == pytest.approx(acc_hand, rel=1e-12)
    assert dx[1] == pytest.approx(acc_hand / 5.0, rel=1e-12)
    q, T, mode = dyn.hybrid4_out(x, tau, pvec)
    # Mesh torque from the load equation: T = (J_l acc/k_g + c_l w_l)/k_g (hand), > 0 here.
    assert T == pytest.approx((0.5 * acc_hand / 5 + 0.12 * 0.2) / 5, rel=1e-12)
    assert mode == dyn.MODE_CONTACT | dyn.MODE_HIGH_SPEED


def test_hybrid4_leaves_contact_when_torque_would_reverse(pvec):
    # Braking the motor hard on the right flank would need a pulling mesh torque (T < 0):
    # the teeth separate and the motor decelerates alone.
    x = (0.0, 0.2, 0.001, 1.0)
    acc, T = dyn.hybrid4_contact_torque(x, -5.0, pvec)
    assert T < 0
    q, T_out, mode = dyn.hybrid4_out(x, -5.0, pvec)
    assert T_out == 0.0 and not mode & dyn.MODE_CONTACT


def test_physical_stuck_mode_flag(pvec):
    q, T, mode = dyn.physical_out((0, 0, 0, 0.0), 1.0, pvec, dyn.FRICTION_STRIBECK, 1e-6)
    assert mode & dyn.MODE_STUCK
    q, T, mode = dyn.physical_out((0, 0, 0, 0.0), 2.0, pvec, dyn.FRICTION_STRIBECK, 1e-6)
    assert not mode & dyn.MODE_STUCK  # |tau| > F_s = 1.5: breakaway
    assert dyn.describe_mode(dyn.MODE_CONTACT | dyn.MODE_STUCK) == "contact, low speed, stuck"


def test_stribeck_plant_holds_below_breakaway():
    # Stiction: tau = 1 < F_s = 1.5 from rest in the gap -> the motor does not move.
    res = ct.input_output_response(physical_plant(friction="stribeck"), np.linspace(0, 1, 11), 1.0, [0, 0, 0, 0])
    np.testing.assert_array_equal(res.states[3], 0.0)


def test_bad_plant_and_friction_names():
    with pytest.raises(GtsctlInputError, match="'rigid'"):
        make_plant("rigid")
    with pytest.raises(GtsctlInputError, match="'coulomb'"):
        physical_plant(friction="coulomb")
    with pytest.raises(GtsctlInputError, match="v_stick"):
        physical_plant(friction="stribeck", v_stick=-1.0)


def test_params_override_per_simulation():
    # python-control's params mechanism reaches the kernels: doubling J_l halves the load's
    # viscous deceleration in the gap (eq. 8 with tau_ext = c_l w_l).
    sys = hybrid4_plant()
    x = np.array([0.0, 0.4, 0.0, 0.0])
    a1 = sys.dynamics(0.0, x, [0.0])[1]
    a2 = sys.dynamics(0.0, x, [0.0], params={"J_l": 1.0})[1]
    assert a2 == pytest.approx(a1 / 2, rel=1e-12)
    assert dead_zone(0.0, 0.3, 0.2, 0.001, 0.002) == 0.0

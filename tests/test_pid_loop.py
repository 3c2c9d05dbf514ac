"""The PID loop: the interconnect, the solve_ivp right-hand side, and G(s) vs the hand derivation."""

import control as ct
import numpy as np
import pytest

from gtsctl.errors import GtsctlInputError
from gtsctl.models.friction import two_line_friction
from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop, linear_part, pid_torque
from gtsctl.models.friction import two_line_stick_friction


def hand_G(p, g):
    """Independent reference, derived by hand (not used by the library).

    Load: (J_l s^2 + c_l s) th_l = k_g u.  Motor: (J_m s^2 + c_m s) th_m = tau - u,
    tau = (Kp + Ki/s)(r - th_l) - Kd s th_m.  With r = 0 and q = th_m - k_g th_l:
    q = -G u,  G = (1 + C P_l)/M + k_g P_l,  P_l = k_g/(s (J_l s + c_l)),
    M = s (J_m s + c_m + Kd), C = (Kp s + Ki)/s.  Over a common denominator:
    """
    num = [p.J_l + p.k_g**2 * p.J_m, p.c_l + p.k_g**2 * (p.c_m + g.kd), p.k_g * g.kp, p.k_g * g.ki]
    den = np.polymul([1.0, 0.0, 0.0, 0.0], np.polymul([p.J_l, p.c_l], [p.J_m, p.c_m + g.kd]))
    return ct.tf(num, den)


GAINS = [PIDGains(1.0, 0.2, 0.02), PIDGains(3.0, 0.0, 0.1), PIDGains(0.5, 1.5, 0.0)]


@pytest.mark.parametrize("g", GAINS)
@pytest.mark.parametrize("sym", [True, False])
def test_extracted_G_equals_hand_G(params, g, sym):
    p = params.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05) if sym else params
    lp = linear_part(p, g)
    ref = hand_G(p, g)
    # frequency response: linearize uses finite differences of an affine map, so the
    # extraction is exact up to rounding; measured ~1e-11, tolerance 1e-8
    w = np.geomspace(1e-3, 1e3, 25)
    np.testing.assert_allclose(np.array([lp(1j * x) for x in w]), ref(1j * w), rtol=1e-8)
    # coefficients of the (unreduced, 5-state) transfer function, monic denominator
    num, den = np.squeeze(lp.G.num[0][0]), np.squeeze(lp.G.den[0][0])
    rnum, rden = np.squeeze(ref.num[0][0]), np.squeeze(ref.den[0][0])
    np.testing.assert_allclose(den / den[0], rden / rden[0], rtol=1e-8, atol=1e-8)
    rnum = np.concatenate([np.zeros(num.size - rnum.size), rnum]) / rden[0]
    np.testing.assert_allclose(num / den[0], rnum, rtol=1e-8, atol=1e-8 * np.max(np.abs(rnum)))
    assert lp.rank1_residual < 1e-8  # the dead zone enters through q alone


def test_G_does_not_depend_on_the_gap(params):
    g = GAINS[0]
    a = linear_part(params, g)
    b = linear_part(params.replace(alpha_r=0.3, alpha_l=0.7), g)
    assert a(2j) == pytest.approx(b(2j), rel=1e-10)


def test_c_m_override_is_the_viscous_plant(params):
    g = GAINS[0]
    a = linear_part(params, g, c_m=0.7)
    b = linear_part(params.replace(c_m=0.7), g)
    assert a(0.5j) == pytest.approx(b(0.5j), rel=1e-10)
    # a negative equivalent damping is allowed (friction DFs can give one)
    assert np.isfinite(linear_part(params, g, c_m=-0.05)(1j))


def test_T_w_is_motor_speed_response(params):
    # u -> omega_m, by hand: omega_m = s th_m, th_m = -(C P_l + 1) u / M (r = 0)
    g = GAINS[0]
    lp = linear_part(params, g)
    s = 1.3j
    P_l = params.k_g / (s * (params.J_l * s + params.c_l))
    M = s * (params.J_m * s + params.c_m + g.kd)
    C = (g.kp * s + g.ki) / s
    assert complex(np.squeeze(lp.T_w(s))) == pytest.approx(-s * (C * P_l + 1) / M, rel=1e-8)


@pytest.mark.parametrize("friction", ["viscous", "stribeck", "two-line"])
def test_rhs_equals_interconnect(params, rng, friction):
    loop = PIDLoop(params, GAINS[0], friction, r=0.7)
    sys = loop.system()
    for _ in range(5):
        y = rng.normal(scale=[0.01, 0.5, 0.05, 2.0, 0.3])
        np.testing.assert_allclose(loop.rhs(0.0, y), sys.dynamics(0.0, y, [0.7]), rtol=1e-13, atol=1e-13)
        out = sys.output(0.0, y, [0.7])
        assert out[sys.output_labels.index("tau")] == pytest.approx(loop.torque(y), rel=1e-14)
        assert out[sys.output_labels.index("q")] == pytest.approx(loop.mesh_angle(y), rel=1e-14)


@pytest.mark.parametrize("friction", ["stribeck", "two-line"])
def test_rhs_equals_interconnect_in_the_stick_band(params, rng, friction):
    # states inside the Karnopp band, applied torque below and above the breakaway level
    loop = PIDLoop(params, GAINS[0], friction, r=0.7, v_stick=1e-3)
    sys = loop.system()
    for th_l in (0.0, 0.7, -2.0, 3.0):  # tau = Kp (0.7 - th_l) + Ki z: 0.7, 0, 2.7, -2.3 N m (+ z part)
        y = np.array([th_l, 0.0, 5.0 * th_l, rng.uniform(-1e-3, 1e-3), rng.normal()])
        np.testing.assert_allclose(loop.rhs(0.0, y), sys.dynamics(0.0, y, [0.7]), rtol=1e-13, atol=1e-13)


def test_two_line_stick_friction_by_hand(pvec):
    # Table 1: a1 = 1.5 N m (breakaway), b1 = -2.2, v_sw = 0.41013 rad/s; exact values by hand
    v = 1e-4
    assert two_line_stick_friction(0.0, 0.9, pvec, v) == 0.9  # stuck: friction = applied
    assert two_line_stick_friction(-5e-5, -1.4, pvec, v) == -1.4
    assert two_line_stick_friction(5e-5, 2.0, pvec, v) == 1.5  # breakaway: a1 sign(applied)
    assert two_line_stick_friction(5e-5, -2.0, pvec, v) == -1.5
    # outside the band: eq. 7 as before, whatever the applied torque
    for w in (2e-4, -0.3, 0.5, -2.0):
        assert two_line_stick_friction(w, 0.9, pvec, v) == two_line_friction(w, pvec.a1, pvec.b1, pvec.a2, pvec.b2)
    assert two_line_stick_friction(0.3, 0.9, pvec, v) == pytest.approx(1.5 - 2.2 * 0.3, rel=1e-15)
    # v_stick = 0: only exactly w = 0 sticks
    assert two_line_stick_friction(0.0, 0.9, pvec, 0.0) == 0.9
    assert two_line_stick_friction(1e-12, 0.9, pvec, 0.0) == pytest.approx(1.5, rel=1e-11)


def test_linearized_loop_sticks_at_rest(params):
    # at rest with r = 1: tau = Kp = 1 N m < a1 = 1.5 N m, q = 0 in the gap -> the motor
    # is held (d omega_m/dt = 0 exactly); without the band (v_stick = 0, omega_m = 1e-9)
    # the two-line friction pushes back with a1 + b1 w: dw = (1 - 1.5 + 2.2e-9)/J_m
    stuck = PIDLoop(params, GAINS[0], "two-line", r=1.0)
    assert stuck.rhs(0.0, [0.0, 0.0, 0.0, 1e-9, 0.0])[3] == 0.0
    slide = PIDLoop(params, GAINS[0], "two-line", r=1.0, v_stick=0.0)
    assert slide.rhs(0.0, [0.0, 0.0, 0.0, 1e-9, 0.0])[3] == pytest.approx((1.0 - 1.5 + 2.2e-9 - 0.02e-9) / 0.01,
                                                                          rel=1e-12)
    assert "v_stick=1e-06" in repr(stuck)
    with pytest.raises(GtsctlInputError, match="v_stick = -1"):
        PIDLoop(params, GAINS[0], "two-line", v_stick=-1.0)


def test_pid_torque_law():
    # tau = Kp (r - th_l) + Ki z - Kd w_m with numbers by hand: 2*(1-0.25) + 0.5*3 - 0.1*4 = 2.6
    assert pid_torque(0.25, 4.0, 3.0, 1.0, 2.0, 0.5, 0.1) == pytest.approx(2.6, rel=1e-15)


def test_bad_input(params):
    with pytest.raises(GtsctlInputError, match="kp = nan"):
        PIDGains(float("nan"), 0.1, 0.1)
    with pytest.raises(GtsctlInputError, match="friction = 'dry'"):
        PIDLoop(params, GAINS[0], "dry")
    with pytest.raises(GtsctlInputError, match="gains"):
        PIDLoop(params, None)


@pytest.mark.parametrize("sym", [True, False])
def test_vectorized_G_equals_python_control(params, sym):
    # issue 12: LinearPart evaluates every s in one batched numpy solve; the independent
    # implementation is python-control's own frequency response of the same state space
    # (StateSpace.horner: slycot's tb05ad or its per-frequency solve).  Measured: equal to the
    # last bit here; tolerance 1e-12 relative.
    p = params.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05) if sym else params
    lp = linear_part(p, GAINS[0])
    w = np.array([1e-3, 0.07, 1.0, 2.9167, 40.0, 1e3])  # both ends of the default Nyquist grid, the cycle's omega
    ref = ct.frequency_response(lp.G_ss, w).complex
    np.testing.assert_allclose(lp(1j * w), ref, rtol=1e-12)
    grid = lp(1j * w.reshape(2, 3))  # any shape in, the same shape out; a scalar gives a complex
    assert grid.shape == (2, 3) and isinstance(lp(1j * w[2]), complex)
    assert lp(1j * w[2]) == pytest.approx(ref[2], rel=1e-12)
    assert np.isinf(lp(0.0).real) and np.isnan(lp(0.0).imag)  # the triple pole at s = 0: inf + nan j, as python-control
    with_pole = lp(np.array([0.0, 1j]))  # a pole in the batch: inf there, the others still evaluated
    assert np.isinf(with_pole[0].real) and with_pole[1] == pytest.approx(complex(np.squeeze(lp.G_ss(1j))), rel=1e-12)

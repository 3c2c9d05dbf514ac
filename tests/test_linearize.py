"""Operating points and linearization: analytic Jacobians, non-differentiable points, transfer functions.

Sources of the expected numbers:
* "control.linearize": python-control's forward differences (step 1e-6) on the nlsys plants.
* "central FD": an independent central difference of the plants' updfcn/outfcn, written here.
* "hand": closed forms derived in the comments from eq. 1, eqs. 8-11 (E4), eqs. 12-18 (E6-E8)
  with Table 1 (J_m = 0.01, J_l = 0.5, k_g = 5, c_m = 0.1, c_l = 0.12, k_r = 0.3, k_l = 0.2,
  alpha_r = 0.001, alpha_l = 0.002, rho = 20, a1 = 1.5, b1 = -2.2, a2 = 0.5567, b2 = 0.1).
"""

import math

import control as ct
import numpy as np
import pytest

from gtsctl.models import dynamics as dyn
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.linearization.gap_contact import gap_motor_trim, gap_vs_contact
from gtsctl.linearization.jacobians import analytic_jacobian
from gtsctl.linearization.linearize import LIN_OUTPUTS, linearize, linearize_trim
from gtsctl.linearization.realization import tau_to_theta_l
from gtsctl.linearization.switching import smooth_ts_zero
from gtsctl.linearization.operating_points import Trim, find_equilibrium, find_trim
from gtsctl.params import TABLE1
from gtsctl.systems.plants import make_plant

P = TABLE1
JR = P.J_m + P.J_l / P.k_g**2  # 0.03 kg m^2 (E4)
V_SW = P.v_sw  # 0.9433/2.3 = 0.410130 rad/s (eq. 6)

CASES = [("physical", "viscous"), ("physical", "two-line"), ("physical", "stribeck"),
         ("hybrid4", None), ("smooth", None)]
CASE_IDS = ["physical-viscous", "physical-two-line", "physical-stribeck", "hybrid4", "smooth"]


def _plant(kind, friction):
    return make_plant(kind, P, **({"friction": friction} if kind == "physical" else {}))


def _central_fd(sys, x, tau, h=1e-6):
    """Independent reference: central differences of the plant's updfcn/outfcn (mode row dropped)."""
    x = np.asarray(x, float)
    f = lambda xx, uu: np.asarray(sys.updfcn(0.0, xx, np.array([uu]), sys.params), float)  # noqa: E731
    g = lambda xx, uu: np.asarray(sys.outfcn(0.0, xx, np.array([uu]), sys.params), float)[:6]  # noqa: E731
    A, C = np.zeros((4, 4)), np.zeros((6, 4))
    for i in range(4):
        e = np.zeros(4)
        e[i] = h
        A[:, i] = (f(x + e, tau) - f(x - e, tau)) / (2 * h)
        C[:, i] = (g(x + e, tau) - g(x - e, tau)) / (2 * h)
    B = ((f(x, tau + h) - f(x, tau - h)) / (2 * h)).reshape(4, 1)
    D = ((g(x, tau + h) - g(x, tau - h)) / (2 * h)).reshape(6, 1)
    return A, B, C, D


def _smooth_point(kind, friction, rng):
    """A random point at least 1e-3 away (in q, omega_m, and hybrid4's T) from every switching surface."""
    while True:
        th_l, w_l, tau = rng.uniform(-1, 1), rng.uniform(-2, 2), rng.uniform(-2, 2)
        q = rng.choice([rng.uniform(-0.05, -P.alpha_l), rng.uniform(-P.alpha_l, P.alpha_r), rng.uniform(P.alpha_r, 0.05)])
        w_m = rng.uniform(-2, 2)
        if min(abs(q - P.alpha_r), abs(q + P.alpha_l)) < 1e-4 or min(abs(w_m), abs(abs(w_m) - V_SW)) < 1e-3:
            continue
        x = np.array([th_l, w_l, q + P.k_g * th_l, w_m])
        if kind == "hybrid4" and abs(dyn.hybrid4_contact_torque(x, tau, P.vector())[1]) < 1e-2:
            continue
        return x, tau


# --------------------------------------------------------------------------------------
# analytic Jacobians = control.linearize = central differences at random smooth points
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind,friction", CASES, ids=CASE_IDS)
def test_analytic_jacobian_matches_control_linearize_and_central_fd(kind, friction, rng):
    sys = _plant(kind, friction)
    for _ in range(25):
        x, tau = _smooth_point(kind, friction, rng)
        A, B, C, D = analytic_jacobian(kind, x, tau, P, friction=friction)
        lin = ct.linearize(sys, x, [tau])
        # control.linearize: forward differences, step 1e-6.  Truncation <= h/2 max|f''|; the
        # largest f'' here is the Stribeck curve's (F_s - F_c)/(v_s^2 J_m) ~ 560 1/(rad s), so
        # <= 3e-4; the smooth Ts'' term is ~ k_g^3 Ts''/J_l ~ 60 -> 3e-5; rounding ~ 1e-8.
        for mine, ref in ((A, lin.A), (B, lin.B), (C, np.asarray(lin.C)[:6]), (D, np.asarray(lin.D)[:6])):
            np.testing.assert_allclose(mine, ref, rtol=0, atol=1e-3)
        # central FD (h = 1e-6): truncation h^2/6 max|f'''| < 1e-6, rounding ~ 1e-16*|f|/h ~ 1e-8.
        for mine, ref in zip((A, B, C, D), _central_fd(sys, x, tau)):
            np.testing.assert_allclose(mine, ref, rtol=0, atol=2e-6)


def test_linearize_numeric_matches_the_analytic_jacobian(recwarn):
    # jacobian='numeric': central differences with a relative step; reference: the analytic Jacobian
    # (itself checked by hand in test_physical_contact_jacobian_by_hand).  Truncation error of a
    # central difference ~ h^2 |f'''| with h ~ 6e-6, rounding ~ eps/h ~ 4e-11: 1e-7 absolute.
    x, tau = np.array([0.1, 0.3, 0.51, 1.2]), 0.4
    res = linearize("physical", x, tau, params=P, jacobian="numeric")
    ref = linearize("physical", x, tau, params=P, jacobian="analytic")
    np.testing.assert_allclose(res.A, ref.A, rtol=0, atol=1e-7)
    np.testing.assert_allclose(res.B, ref.B, rtol=0, atol=1e-7)
    assert res.sys.output_labels == LIN_OUTPUTS
    assert res.sys.state_labels == ["theta_l", "omega_l", "theta_m", "omega_m"]
    assert not [w for w in recwarn if "disagree" in str(w.message)]


def test_linearize_numeric_large_state_uses_a_relative_step():
    # Issue 10: a fixed step 1e-6 on theta = 1e9 is 8 ulps and gave A[theta_m, omega_m] = 0.9537
    # instead of 1.  Inside the state limit, at theta ~ 1e7 (q = 0: in the gap), the hand values
    # of the free (backlash) mode: A[2,3] = 1 exactly, A[3,3] = -c_m/J_m = -10, A[1,1] = -c_l/J_l = -0.24;
    # tolerance: the rounding of q = theta_m - k_g theta_l at 5e7 (eps * 5e7 / h, ~1e-3 relative).
    res = linearize("physical", [1e7, 0.0, 5e7, 1e7], 0.0, params=P, jacobian="numeric")
    assert res.A[2, 3] == pytest.approx(1.0, rel=1e-9)
    assert res.A[3, 3] == pytest.approx(-10.0, rel=1e-3)
    assert res.A[1, 1] == pytest.approx(-0.24, rel=1e-3)
    assert abs(res.A[3, 0]) < 1e-3  # no spurious mesh torque: the step did not leave the gap


def test_linearize_numeric_disagreement_is_reported(monkeypatch):
    # a wrong finite difference (forced here: a plant whose rhs is 1 % off the analytic model's)
    # must be reported, not returned silently
    import gtsctl.linearization.linearize as lz

    real = lz.make_plant

    def skewed(*args, **kwargs):
        sys = real(*args, **kwargs)
        rhs = sys._rhs
        sys._rhs = lambda t, x, u: np.asarray(rhs(t, x, u)) * 1.01
        return sys

    monkeypatch.setattr(lz, "make_plant", skewed)
    with pytest.warns(UserWarning, match="numeric and analytic linearizations .* disagree"):
        linearize("physical", [0.1, 0.3, 0.51, 1.2], 0.4, params=P, jacobian="numeric")


@pytest.mark.parametrize("x, tau, exc, words", [
    ([1e9, 0.0, 5e9, 1e9], 0.0, GtsctlInputError, "state limit"),
    ([0.0, 0.0, 0.0, 0.0], 1e308, GtsctlNumericalError, "not finite"),
    ([0.0, 0.0, 0.0, 0.0], 10**400, GtsctlInputError, "beyond the float range"),
    ([0.0, 0.0, 0.0, 0.0], True, GtsctlInputError, "tau = True"),
])
@pytest.mark.parametrize("jacobian", ["analytic", "numeric"])
def test_linearize_extreme_numbers(x, tau, exc, words, jacobian):
    with pytest.raises(exc, match=words):
        linearize("smooth", x, tau, params=P, jacobian=jacobian)


def test_physical_contact_jacobian_by_hand():
    # Right flank, viscous friction (eq. 1, Dead' = k_r):
    # A[1] = [-k_g^2 k_r, -c_l, k_g k_r, 0]/J_l = [-15, -0.24, 3, 0];
    # A[3] = [k_g k_r, 0, -k_r, -c_m]/J_m = [150, 0, -30, -10]; B[3] = 1/J_m = 100. Exact (rtol 1e-12).
    A, B, C, D = analytic_jacobian("physical", [0.0, 0.2, 0.017, 1.0], 0.1048, P)
    np.testing.assert_allclose(A, [[0, 1, 0, 0], [-15, -0.24, 3, 0], [0, 0, 0, 1], [150, 0, -30, -10]],
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(B.ravel(), [0, 0, 0, 100], rtol=1e-12)
    np.testing.assert_allclose(C[5], [-1.5, 0, 0.3, 0], rtol=1e-12)  # T_mesh row: k_r dq/dx


# --------------------------------------------------------------------------------------
# operating points
# --------------------------------------------------------------------------------------
def test_physical_steady_rotation_closed_form():
    # Hand: q' = 0 -> w_l = w_m/k_g; load: k_g k_r (q - alpha_r) = c_l w_l; motor: tau = T + c_m w_m.
    # w_m = 1: q = alpha_r + c_l/(k_g^2 k_r) = 0.001 + 0.016 = 0.017 rad; tau = 0.12/25 + 0.1 = 0.1048 N m.
    trim = find_trim("physical", omega_m=1.0)
    x, u = trim  # unpacks like control's OperatingPoint
    assert isinstance(trim, Trim) and trim.kind == "steady rotation"
    assert trim.q == pytest.approx(0.017, abs=1e-10)  # root tolerance ~1e-12
    assert u[0] == pytest.approx(0.1048, abs=1e-10)
    assert x[1] == pytest.approx(0.2, abs=1e-12)
    assert trim.residual <= 1e-8


def test_hybrid4_and_smooth_and_stribeck_trim_torques():
    # hybrid4 contact, eqs. 10-11: tau = a2 + b2 w_m + c_l w_l/k_g = 0.5567 + 0.1 + 0.0048 = 0.6615 N m.
    assert find_trim("hybrid4", omega_m=1.0).tau == pytest.approx(0.6615, abs=1e-10)
    # smooth, x4' = (tau - a2 - b2 w_m)/B = 0: tau = 0.6567; load: k_g Ts(q) = c_l w_l -> Ts(q) = 0.0048 N m.
    sm = find_trim("smooth", omega_m=1.0)
    assert sm.tau == pytest.approx(0.6567, abs=1e-10)
    from gtsctl.models.backlash import smooth_dead_zone
    assert smooth_dead_zone(sm.q, P.k_r, P.k_l, P.alpha_r, P.alpha_l, P.rho) == pytest.approx(0.0048, abs=1e-10)
    # physical + Stribeck (eq. 3, E1): tau = F_c + (F_s - F_c) e^{-1/v_s} + F_v + c_l/k_g^2 (hand, math.exp).
    st = find_trim("physical", omega_m=1.0, friction="stribeck")
    expected = P.F_c + (P.F_s - P.F_c) * math.exp(-1.0 / P.v_s) + P.F_v + P.c_l / P.k_g**2
    assert st.tau == pytest.approx(expected, abs=1e-10)
    # Negative speed: odd symmetry (hand).
    assert find_trim("hybrid4", omega_m=-1.0).tau == pytest.approx(-0.6615, abs=1e-10)


def test_smooth_equilibrium_is_the_zero_of_ts():
    eq = find_equilibrium("smooth")
    assert eq.kind == "equilibrium" and eq.tau == pytest.approx(0.0, abs=1e-12)
    # q0 by bisection of Ts (smooth_ts_zero); same point to the root tolerance 1e-9 rad.
    assert eq.q == pytest.approx(smooth_ts_zero(P), abs=1e-9)
    # Hand bound: Ts(q) = 0 lies inside the gap, between -alpha_l and alpha_r.
    assert -P.alpha_l < eq.q < P.alpha_r


def test_find_operating_point_none_is_reported():
    # Guess inside the gap: Dead' = 0 there, the root Jacobian is singular in theta_m and
    # scipy's hybr gives up; control.find_operating_point then returns None states.
    sys = _plant("physical", "viscous")
    y0 = np.zeros(sys.noutputs)
    y0[3] = 1.0
    raw = ct.find_operating_point(sys, [0, 0.2, 0.0, 1.0], [0.0], y0, ix=[0], iy=[3], idx=[0, 1, 3],
                                  dx0=[0.2, 0, 1.0, 0])
    assert raw.states is None  # the python-control behaviour we rely on detecting
    with pytest.raises(GtsctlNumericalError, match=r"physical plant.*omega_m = 1\.0.*returned None"):
        find_trim("physical", omega_m=1.0, q_guess=0.0)


def test_least_squares_point_with_success_flag_is_rejected():
    # root_method='lm' reports success at the same bad guess but leaves a residual (checked here).
    with pytest.raises(GtsctlNumericalError, match=r"physical plant.*residual"):
        find_trim("physical", omega_m=1.0, q_guess=0.0, root_method="lm")


def test_no_steady_rotation_inside_the_hybrid4_gap():
    # In the gap the load only decelerates (w_l' = -c_l w_l/J_l != 0): no trim; the dropped
    # equation is checked afterwards.
    with pytest.raises(GtsctlNumericalError, match="hybrid4 plant.*residual"):
        find_trim("hybrid4", omega_m=1.0, q_guess=0.0)


def test_trim_input_errors():
    with pytest.raises(GtsctlInputError, match="plant = 'nope'"):
        find_trim("nope")
    with pytest.raises(GtsctlInputError, match="friction = 'stribeck'"):
        find_trim("smooth", friction="stribeck")
    with pytest.raises(GtsctlInputError, match="omega_m = nan"):
        find_trim("physical", omega_m=float("nan"))


# --------------------------------------------------------------------------------------
# non-differentiable points
# --------------------------------------------------------------------------------------
def test_coulomb_spike_is_avoided_at_omega_zero():
    x = [0.0, 0.0, 0.0, 0.0]
    # The hazard: forward differences at w_m = 0 across a1 sign(w_m): A[3,3] = -a1/(1e-6 B)
    # = -1.5/(1e-6 * 0.03) = -5e7 (hand) for the smooth plant.
    raw = ct.linearize(_plant("smooth", None), x, [0.0])
    assert raw.A[3, 3] == pytest.approx(-1.5 / (1e-6 * JR), rel=1e-5)
    for jacobian in ("analytic", "numeric"):
        res = linearize("smooth", x, 0.0, params=P, jacobian=jacobian)
        assert not res.differentiable and res.model is None
        assert any("omega_m = 0" in r for r in res.nondifferentiable)
        assert set(res.one_sided) == {"omega_m<0", "omega_m>0"}
        for side, m in res.one_sided.items():
            # Hand: on either side the friction slope is b1 -> A[3,3] = -b1/B = 2.2/0.03 = 73.33;
            # the drift jumps: w_m' = -/+ a1/B = -/+ 50 rad/s^2 (O(1e-6) from the 2e-6 offset).
            assert m.sys.A[3, 3] == pytest.approx(2.2 / JR, rel=1e-12)
            assert np.max(np.abs(m.sys.A)) < 1e3  # no spike anywhere
            sign = 1.0 if side == "omega_m>0" else -1.0
            assert m.xdot[3] == pytest.approx(-sign * 1.5 / JR, rel=1e-5)
        with pytest.raises(GtsctlNumericalError, match="not differentiable"):
            res.A  # noqa: B018 - the property must refuse


@pytest.mark.parametrize("kind,friction", [("hybrid4", None), ("physical", "two-line"), ("physical", "stribeck")])
def test_omega_zero_flagged_for_every_sign_friction(kind, friction):
    res = linearize(kind, [0.0, 0.0, 0.0, 0.0], 0.0, params=P, friction=friction)
    assert not res.differentiable
    assert any(r.startswith("omega_m = 0") for r in res.nondifferentiable)
    assert {"omega_m<0", "omega_m>0"} <= set(res.one_sided)
    if friction == "stribeck":
        # |applied| = 0 <= F_s: the stuck piece is offered too; stuck -> w_m' row is zero (hand: F = applied).
        np.testing.assert_array_equal(res.one_sided["stuck"].sys.A[3], np.zeros(4))
        assert res.one_sided["stuck"].sys.B[3, 0] == 0.0


def test_viscous_physical_at_rest_in_the_gap_is_differentiable():
    # No sign term, q = 0 is 1e-3 from a corner: a plain equilibrium, eigenvalues by hand
    # {0, 0, -c_l/J_l = -0.24, -c_m/J_m = -10} (exact, atol 1e-12).
    res = linearize_trim(find_equilibrium("physical"))
    assert res.differentiable and res.nondifferentiable == ()
    np.testing.assert_allclose(np.sort(res.eigenvalues.real), [-10, -0.24, 0, 0], atol=1e-12)


@pytest.mark.parametrize("w", [V_SW, -V_SW])
def test_switching_speed_flagged_with_both_lines(w):
    res = linearize("smooth", [0.0, 0.0, 0.0, w], 0.5, params=P)
    assert not res.differentiable
    assert any("v_sw" in r for r in res.nondifferentiable)
    slopes = sorted(-m.sys.A[3, 3] * JR for m in res.one_sided.values())
    # Hand: the two pieces have friction slopes b1 = -2.2 (inside) and b2 = 0.1 (outside).
    np.testing.assert_allclose(slopes, [P.b1, P.b2], rtol=1e-12)


@pytest.mark.parametrize("q_corner,k_flank", [(P.alpha_r, P.k_r), (-P.alpha_l, P.k_l)], ids=["right", "left"])
def test_dead_zone_corners_flagged_with_both_slopes(q_corner, k_flank):
    res = linearize("physical", [0.0, 0.0, q_corner, 1.0], 0.1, params=P)
    assert not res.differentiable
    assert any("corner of the exact dead zone" in r for r in res.nondifferentiable)
    # Hand: A[1, 2] = k_g Dead'(q)/J_l = 0 in the gap, k_g k/J_l on the flank (3.0 right, 2.0 left).
    np.testing.assert_allclose(sorted(m.sys.A[1, 2] for m in res.one_sided.values()),
                               [0.0, P.k_g * k_flank / P.J_l], atol=1e-12)
    # Each side equals control.linearize at the side's point (2 bands from the corner; the
    # forward step moves q by at most 5e-6 < 1.2e-5): piecewise linear -> rounding only.
    for m in res.one_sided.values():
        num = linearize("physical", m.states, m.tau, params=P, jacobian="numeric")
        assert num.differentiable
        np.testing.assert_allclose(m.sys.A, num.A, atol=1e-6)


def test_tolerance_band_decides_at_a_corner():
    # band = 1e-6 per state -> reach in q = 1e-6 (1 + k_g) = 6e-6 rad (documented rule).
    assert not linearize("physical", [0, 0, P.alpha_r + 5e-6, 1.0], 0.1, params=P).differentiable
    near = linearize("physical", [0, 0, P.alpha_r + 7e-6, 1.0], 0.1, params=P)
    assert near.differentiable
    # Just outside the band the forward step of control.linearize (|dq| <= 5e-6) no longer crosses.
    np.testing.assert_allclose(near.A, linearize("physical", near.states, 0.1, params=P, jacobian="numeric").A, atol=1e-6)


def test_hybrid4_corner_flagged_only_when_the_flanks_press():
    # Steady drive on the right flank (T = c_l w_l/k_g > 0): contact on one side, free on the other.
    x = [0.0, 0.2, P.alpha_r, 1.0]
    res = linearize("hybrid4", x, 0.6615, params=P)
    assert not res.differentiable
    modes = sorted(m.sys.B[3, 0] for m in res.one_sided.values())
    np.testing.assert_allclose(modes, [1 / JR, 1 / P.J_m], rtol=1e-12)  # hand: rigid pair vs free motor
    # Pulling back (tau = -1 N m): T < 0, the bodies separate on both sides -> no switch, differentiable.
    assert linearize("hybrid4", x, -1.0, params=P).differentiable


def test_hybrid4_release_surface_flagged_at_rest_on_a_flank():
    # At rest on the flank with tau = 0 the constraint torque is exactly 0 (hand: acc = 0, w_l = 0).
    res = linearize("hybrid4", [0.0, 0.0, 0.01, 0.0], 0.0, params=P)
    assert any("contact <-> release" in r for r in res.nondifferentiable)


def test_smooth_ts_zero_is_an_isolated_inertia_value():
    q0 = smooth_ts_zero(P)
    res = linearize("smooth", [0.0, 0.0, q0, 1.0], 0.6567, params=P)
    assert any("Ts(q) = 0" in r for r in res.nondifferentiable)
    # Hand (eq. 15): B = J_m at q0 only; both sides have B = J_m + J_l/k_g^2 -> B-matrix entry 1/0.03.
    for m in res.one_sided.values():
        assert m.sys.B[3, 0] == pytest.approx(1 / JR, rel=1e-12)
    # Away from q0 (and 1e-3 from everything else) the smooth plant is differentiable.
    assert linearize("smooth", [0.0, 0.0, 0.0, 1.0], 0.6567, params=P).differentiable


def test_linearize_input_errors():
    with pytest.raises(GtsctlInputError, match="x = "):
        linearize("smooth", [0, 0, 0], 0.0)
    with pytest.raises(GtsctlInputError, match="x = "):
        linearize("smooth", [0, 0, float("nan"), 0], 0.0)
    with pytest.raises(GtsctlInputError, match="tau = "):
        linearize("smooth", [0, 0, 0, 1], float("inf"))
    with pytest.raises(GtsctlInputError, match="jacobian = 'fd'"):
        linearize("smooth", [0, 0, 0, 1], 0.0, jacobian="fd")
    with pytest.raises(GtsctlInputError, match="friction = 'viscous'"):
        linearize("hybrid4", [0, 0, 0, 1], 0.0, friction="viscous")


# --------------------------------------------------------------------------------------
# transfer functions tau -> theta_l; gap versus contact
# --------------------------------------------------------------------------------------
def test_physical_gap_has_no_response_and_contact_is_two_mass_spring():
    cmp_ = gap_vs_contact("physical", P, omega_m=1.0)
    g_gap = cmp_.gap.transfer()
    assert not g_gap.responds and g_gap.order == 0  # motor decoupled in the gap: theta_l/tau = 0
    g = cmp_.contact.transfer()
    # Hand (two-mass spring, k = k_r): Pm = J_m s^2 + c_m s + k, Pl = J_l s^2 + c_l s + k_g^2 k,
    # theta_l/tau = k_g k / (Pm Pl - k_g^2 k^2).  Poles = roots of that quartic (np.roots), gain
    # k_g k/(J_m J_l) = 300.  Tolerance: eigenvalue rounding, 1e-9.
    k = P.k_r
    den = np.polysub(np.polymul([P.J_m, P.c_m, k], [P.J_l, P.c_l, P.k_g**2 * k]), [P.k_g**2 * k**2])
    np.testing.assert_allclose(np.sort_complex(g.poles), np.sort_complex(np.roots(den)), atol=1e-9)
    assert g.gain == pytest.approx(P.k_g * k / (P.J_m * P.J_l), rel=1e-12)
    assert g.zeros.size == 0
    # Frequency response at 2 rad/s against the hand formula (rtol 1e-9).
    s = 2j
    expected = P.k_g * k / np.polyval(den, s)
    assert complex(g.tf(s)) == pytest.approx(expected, rel=1e-9)


def test_hybrid4_contact_is_rigid_reflected_inertia():
    cmp_ = gap_vs_contact("hybrid4", P, omega_m=1.0)
    assert not cmp_.gap.transfer().responds
    g = cmp_.contact.transfer()
    # Hand (E4): theta_l/tau = 1/(k_g s (J_r s + b2 + c_l/k_g^2)): order 2 after cancelling the
    # uncontrollable q' mode; poles {0, -(0.1 + 0.0048)/0.03 = -3.49333}; gain 1/(k_g J_r) = 6.6667.
    assert g.order == 2
    np.testing.assert_allclose(np.sort(g.poles.real), [-(P.b2 + P.c_l / P.k_g**2) / JR, 0.0], atol=1e-12)
    assert g.gain == pytest.approx(1 / (P.k_g * JR), rel=1e-12)
    # The 4-state A has the triple zero (two positions, the conserved q') -- hand.
    np.testing.assert_allclose(np.sort(cmp_.contact.eigenvalues.real), [-3.493333333333333, 0, 0, 0], atol=1e-12)


def test_smooth_transfer_function_chain():
    # Hand: motor (B s + b_i) w_m = tau, load J_l s^2 + c_l s + k_g^2 K, K = Ts'(q):
    # theta_l/tau = k_g K / (s (B s + b2)(J_l s^2 + c_l s + k_g^2 K)) at w_m = 1 (> v_sw, line d2).
    res = linearize("smooth", [0.0, 0.2, 0.0, 1.0], 0.6567, params=P)
    K = res.mesh_stiffness
    den = np.polymul(np.polymul([1.0, 0.0], [JR, P.b2]), [P.J_l, P.c_l, P.k_g**2 * K])
    g = res.transfer()
    np.testing.assert_allclose(np.sort_complex(g.poles), np.sort_complex(np.roots(den)), atol=1e-9)
    assert g.gain == pytest.approx(P.k_g * K / (JR * P.J_l), rel=1e-12)


@pytest.mark.parametrize("rho", [2.0, 20.0, 2e3, 2e5])
def test_smooth_small_signal_stiffness_closed_form(rho):
    # Closed form (eq. 12 differentiated, eq. 22's s1, s2 at q = 0):
    # Ts'(0) = k_r / (1 + e^{rho k_r alpha_r}) + k_l / (1 + e^{rho k_l alpha_l}).
    prm = P.replace(rho=rho)
    closed = P.k_r / (1 + math.exp(rho * P.k_r * P.alpha_r)) + P.k_l / (1 + math.exp(rho * P.k_l * P.alpha_l))
    res = linearize("smooth", [0.0, 0.0, 0.0, 1.0], 0.6567, params=prm)
    assert res.mesh_stiffness == pytest.approx(closed, rel=1e-12)
    assert res.A[1, 2] == pytest.approx(P.k_g * closed / P.J_l, rel=1e-12)
    # control.linearize agrees to its forward-difference error (Ts'' h/2 <= rho k^2/8 * 1e-6 ~ 1e-3 at 2e5).
    num = linearize("smooth", [0.0, 0.0, 0.0, 1.0], 0.6567, params=prm, jacobian="numeric")
    assert num.mesh_stiffness == pytest.approx(closed, abs=2e-3)


def test_table1_rho_has_practically_no_gap():
    # With rho = 20: rho k alpha = 0.006 and 0.008 << 1, so Ts'(0) = (k_r + k_l)/2 to 0.4 %
    # (closed form: 0.24909 vs 0.25); the exact dead zone has 0 there.
    res = linearize("smooth", [0.0, 0.0, 0.0, 1.0], 0.6567, params=P)
    assert res.mesh_stiffness == pytest.approx((P.k_r + P.k_l) / 2, rel=4e-3)
    assert linearize("physical", [0.0, 0.0, 0.0, 1.0], 0.1, params=P).mesh_stiffness == 0.0


def test_gap_motor_trim_holds_the_motor_speed():
    for kind, fr in CASES:
        x, tau = gap_motor_trim(kind, P, omega_m=1.0, friction=fr)
        xdot = linearize(kind, x, tau, params=P, friction=fr).xdot
        assert abs(xdot[3]) < 1e-9  # motor steady (kernel value; tau from the affine solve)
        if kind == "smooth":
            # No real gap: Ts(q_mid) != 0 pulls the load, w_l' = k_g Ts(q_mid)/J_l (eq. 14, E7).
            from gtsctl.models.backlash import smooth_dead_zone
            ts = smooth_dead_zone(x[2], P.k_r, P.k_l, P.alpha_r, P.alpha_l, P.rho)
            assert xdot[1] == pytest.approx(P.k_g * ts / P.J_l, rel=1e-12) and ts != 0.0
        else:
            assert xdot[1] == 0.0  # exact dead zone: no torque in the gap, load at rest


def test_minimal_realization_cancels_exactly():
    # A system whose tau -> theta_l path is a pure double integrator plus an unobservable,
    # uncontrollable mode: theta_l/tau = 1/s^2 (hand).
    sys = ct.ss([[0, 1, 0], [0, 0, 0], [0, 0, -5]], [[0], [1], [0]], [[1, 0, 1]], [[0]])
    g = tau_to_theta_l(sys)
    assert g.order == 2 and g.gain == 1.0
    np.testing.assert_array_equal(g.poles, [0, 0])


def test_plots_draw_and_say_no_response(tmp_path):
    import matplotlib.pyplot as plt

    cmp_ = gap_vs_contact("physical", P)
    ax_mag, ax_ph = cmp_.plot()
    labels = [t.get_text() for t in ax_mag.get_legend().get_texts()]
    assert any("no response" in t for t in labels) and any("contact" in t for t in labels)
    assert len(ax_mag.lines) == 2  # the empty legend entry for the gap and the contact curve
    ax_mag.figure.savefig(tmp_path / "bode.png")
    plt.close("all")
    res = linearize("smooth", [0, 0, 0, 0], 0.0, params=P)
    ax_mag, _ = res.plot()
    assert len([ln for ln in ax_mag.lines if len(ln.get_xdata())]) == 2  # one curve per side
    plt.close("all")
    assert "NOT differentiable" in repr(res) and "GapContactComparison" in repr(cmp_)


def test_to_dict_shapes():
    d = linearize("physical", [0.0, 0.2, 0.017, 1.0], 0.1048, params=P).to_dict()
    assert d["nondifferentiable"] is False and d["one_sided"] is None
    assert np.shape(d["A"]) == (4, 4) and np.shape(d["C"]) == (6, 4) and np.shape(d["eigenvalues"]) == (4, 2)
    d = linearize("smooth", [0, 0, 0, 0], 0.0, params=P).to_dict()
    assert d["A"] is None and isinstance(d["nondifferentiable"], list)
    assert set(d["one_sided"]) == {"omega_m<0", "omega_m>0"}


# --------------------------------------------------------------------------------------
# analysis/gap_stiffness.py in quick mode
# --------------------------------------------------------------------------------------
def test_gap_stiffness_study_quick(tmp_path, load_analysis):
    mod = load_analysis("gap_stiffness")
    assert mod.main(["--quick", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "gap_stiffness.png").stat().st_size > 0
    text = (tmp_path / "gap_stiffness.csv").read_text().splitlines()
    header = text[0].split(",")
    rows = [dict(zip(header, line.split(","))) for line in text[1:]]
    by_rho = {float(r["rho"]): r for r in rows}
    r20 = by_rho[20.0]
    closed = P.k_r / (1 + math.exp(20 * P.k_r * P.alpha_r)) + P.k_l / (1 + math.exp(20 * P.k_l * P.alpha_l))
    assert float(r20["Ts_d1_0"]) == pytest.approx(closed, rel=1e-9)  # written with 10 significant digits
    assert float(r20["gap_width_eff"]) == 0.0  # Ts' never drops below min(k)/2 = 0.1 at rho = 20
    # As rho grows the effective gap tends to the true one, alpha_r + alpha_l = 0.003 rad (within 5 %
    # at rho = 2e5, where the smoothing width 1/(rho k) <= 2.5e-5 rad).
    assert float(by_rho[2e5]["gap_width_eff"]) == pytest.approx(P.alpha_r + P.alpha_l, rel=0.05)


def test_gap_vs_contact_plot_colours_and_title():
    """Each model's phase is drawn in its magnitude's colour; the figure says what it shows."""
    import matplotlib.pyplot as plt

    ax_mag, ax_ph = gap_vs_contact("physical", P, omega_m=1.0).plot()
    mags = {ln.get_label(): ln.get_color() for ln in ax_mag.get_lines() if ln.get_xdata().size}
    phases = {ln.get_label(): ln.get_color() for ln in ax_ph.get_lines()}
    assert mags and set(phases) == set(mags)
    assert all(phases[k] == mags[k] for k in mags)
    assert "gap" in ax_mag.get_title() and "contact" in ax_mag.get_title()
    plt.close("all")


def test_linearize_numeric_refuses_a_jacobian_lost_to_cancellation():
    # Issue 21: the rounding of the central differences is 4 eps |xdot_i| / (2 h) at least
    # (jacobians.require_resolved).  Physical plant, right flank (q = 0.01), omega_m = 1, h = 6.06e-6:
    # xdot[omega_m] ~ tau/J_m = 100 tau, so the noise is ~7.3e-9 tau against entries of ~151 (hand, A[3]
    # = [150, 0, -30, -10]); the limit NUMERIC_CANCEL_RTOL = 1e-3 lies at tau ~ 2e7 N m.
    x = [0.0, 0.0, 0.01, 1.0]
    ok = linearize("physical", x, 1e6, params=P, jacobian="numeric")   # noise 7e-3 absolute: the hand row to 1e-4
    np.testing.assert_allclose(ok.A[3], [150, 0, -30, -10], rtol=0, atol=1e-2)
    for tau in (1e8, 1e200, -1e200):
        with pytest.raises(GtsctlNumericalError, match="lost to cancellation: omega_m' .* the torque tau"):
            linearize("physical", x, tau, params=P, jacobian="numeric")
    lin = linearize("physical", x, 1e200, params=P)  # the analytic Jacobian does not difference: exact (hand)
    np.testing.assert_allclose(lin.A[3], [150, 0, -30, -10], rtol=1e-12, atol=1e-12)

"""Tests of gtsctl.models.fl_law: the hand-derived FL law of the smooth model (eqs. 19-27 corrected).

The independent reference is the model itself: ``gtsctl.models.dynamics.smooth_rhs``.  Along the
flow of x' = smooth_rhs(x, tau) with tau from :func:`fl_torque`, the 4th time derivative of
theta_l must equal v (that is what "feedback-linearizing" means, eq. 28).  We compute it by
nested 4th-order central differences of smooth_rhs along its own vector field, in extended
precision (numpy longdouble) so that the 1/h^2 roundoff of the nesting stays small.
The symbolic (sympy) derivation is compared in ``tests/test_fl_symbolic.py``.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gtsctl.models.backlash import smooth_dead_zone_d1, smooth_dead_zone_d2
from gtsctl.models.dynamics import smooth_rhs
from gtsctl.models.fl_law import FL_OK, FL_SATURATED, FL_SINGULAR, fl_alpha_beta, fl_torque, fl_transform, smooth_fl_terms
from gtsctl.params import TABLE1

LD = np.longdouble


def _d_along(fun, x, F, h):
    """d/de fun(x + e F) at e = 0, 4th-order central stencil (error ~ h^4)."""
    return (fun(x - 2 * h * F) - 8 * fun(x - h * F) + 8 * fun(x + h * F) - fun(x + 2 * h * F)) / (12 * h)


def _derivatives_fd(x, tau, p, h):
    """(theta_l'', theta_l''', theta_l'''') along the flow of smooth_rhs with tau held fixed."""
    tau, h, x = LD(tau), LD(h), np.asarray(x, dtype=LD)

    def field(y):
        return np.array(smooth_rhs(y, tau, p), dtype=LD)

    def acc(y):  # theta_l'' = x2'
        return smooth_rhs(y, tau, p)[1]

    def jerk(y):  # theta_l''' = d/dt x2' along the field
        return _d_along(acc, y, field(y), h)

    return acc(x), jerk(x), _d_along(jerk, x, field(x), h)


def _random_state(rng, p, rho):
    """A state with q near the gap (within a few 1/(rho k)) and x4 on a random friction line."""
    v_sw = (p.a1 - p.a2) / (p.b2 - p.b1)
    x1, x2 = rng.uniform(-3, 3), rng.uniform(-2, 2)
    q = rng.uniform(-1, 1) * max(0.01, 5 / (rho * min(p.k_r, p.k_l)))
    x4 = (rng.uniform(0, v_sw) if rng.random() < 0.5 else rng.uniform(v_sw, 10)) * rng.choice([-1, 1])
    return (x1, x2, q + p.k_g * x1, x4)


@pytest.mark.parametrize("rho", [1.0, 20.0, 200.0])
def test_fourth_derivative_of_load_angle_equals_v(rho, rng):
    """theta_l'''' = v with tau = fl_torque(x, v): the law linearizes smooth_rhs exactly."""
    p = TABLE1.replace(rho=rho).vector()
    v_sw = (p.a1 - p.a2) / (p.b2 - p.b1)
    checked = 0
    while checked < 40:
        x = _random_state(rng, p, rho)
        v = rng.uniform(-50, 50)
        tau, status = fl_torque(x, v, p, math.inf)
        assert status == FL_OK
        F = smooth_rhs(x, tau, p)
        qd, qdd = x[3] - p.k_g * x[1], F[3] - p.k_g * F[1]
        # step: 0.5 % of the time scale on which Ts(q(t)) changes
        rate = max(1.0, rho * p.k_r * abs(qd), math.sqrt(rho * p.k_r * abs(qdd)))
        h = 0.005 / rate
        if 4 * h * abs(F[3]) > min(abs(abs(x[3]) - v_sw), abs(x[3])):
            continue  # the stencil would cross a friction switch (|x4| = v_sw or x4 = 0)
        acc, jerk, snap = _derivatives_fd(x, tau, p, h)
        z1, z2, z3, z4 = fl_transform(x, p)
        # tolerance 1e-6 relative: measured <= 4e-9 (truncation ~ (h rate)^4, roundoff
        # ~ 1e-19 |acc| / h^2 in longdouble); a wrong term in the law gives errors O(1)
        assert float(snap) == pytest.approx(v, rel=1e-6, abs=1e-6)
        assert float(jerk) == pytest.approx(z4, rel=1e-6, abs=1e-6)
        assert float(acc) == pytest.approx(z3, rel=1e-14, abs=1e-14)  # same formula, rounding only
        assert (z1, z2) == (x[0], x[1])
        checked += 1


def test_torque_enters_only_the_fourth_derivative(pvec):
    """Relative degree 4, numerically: z1..z4 do not change with x4's input channel.

    T(x) depends on x4 only through z4 (via q'), and theta_l'''' is affine in tau with
    slope Lg Lf^3 h.
    """
    x = (0.3, -0.2, 0.3 * 5 + 0.01, 0.2)
    for k in range(3):
        assert fl_transform((x[0], x[1], x[2], 7.0), pvec)[k] == fl_transform(x, pvec)[k]
    terms = smooth_fl_terms(x, pvec)
    # slope of theta_l'''' in tau: Lf4h + LgLf3h tau at tau = 0 and tau = 1 from fl_torque's inverse
    t0, _ = fl_torque(x, 0.0, pvec, math.inf)
    t1, _ = fl_torque(x, 1.0, pvec, math.inf)
    assert 1.0 / (t1 - t0) == pytest.approx(terms[5], rel=1e-12)
    # closed form of the decoupling term: k_g Ts'(q) / (J_l B) (hand derivation in gtsctl.models.fl_law)
    q = x[2] - pvec.k_g * x[0]
    Ts1 = smooth_dead_zone_d1(q, pvec.k_r, pvec.k_l, pvec.alpha_r, pvec.alpha_l, pvec.rho)
    assert terms[5] == pytest.approx(pvec.k_g * Ts1 / (pvec.J_l * (pvec.J_m + pvec.J_l / pvec.k_g**2)), rel=1e-15)


def test_alpha_beta_consistent_with_torque(pvec, rng):
    for _ in range(20):
        x = _random_state(rng, pvec, pvec.rho)
        v = rng.uniform(-10, 10)
        alpha, beta = fl_alpha_beta(x, pvec)
        tau, status = fl_torque(x, v, pvec, math.inf)
        assert status == FL_OK
        assert alpha + beta * v == pytest.approx(tau, rel=1e-12, abs=1e-12)  # same terms, reordered


def test_friction_branch_matches_dynamics(pvec):
    """On both friction lines, at their meeting speed v_sw and at x4 = 0 (sign(0) = 0), the
    law uses smooth_rhs's friction line.  (The lines meet at v_sw, eq. 6, so the choice at
    exactly |x4| = v_sw is immaterial; at 0.5 v_sw a swapped line changes the friction by
    0.47 N m, x4' by 16 rad/s^2 and theta_l'''' by ~40 rad/s^4.)

    Finite differences cannot straddle the switch, so theta_l'''' is taken from the chain
    rule d/dt z4 = -(c_l/J_l) z4 + (k_g/J_l)(Ts'' q'^2 + Ts' q''), with q'' = x4' - k_g x2'
    read from smooth_rhs (whose friction line is the one under test); the chain rule itself
    is checked by finite differences in test_fourth_derivative_of_load_angle_equals_v.
    """
    p = pvec
    v_sw = (p.a1 - p.a2) / (p.b2 - p.b1)
    for x4 in (0.0, 0.5 * v_sw, -0.5 * v_sw, v_sw, np.nextafter(v_sw, 10), -2 * v_sw, 2 * v_sw):
        x = (0.1, 0.05, 0.5 + 0.003, x4)
        v = 2.0
        tau, status = fl_torque(x, v, p, math.inf)
        assert status == FL_OK
        _, dx2, _, dx4 = smooth_rhs(x, tau, p)
        q, qd = x[2] - p.k_g * x[0], x[3] - p.k_g * x[1]
        Ts1 = smooth_dead_zone_d1(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
        Ts2 = smooth_dead_zone_d2(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
        z4 = fl_transform(x, p)[3]
        snap = -(p.c_l / p.J_l) * z4 + (p.k_g / p.J_l) * (Ts2 * qd**2 + Ts1 * (dx4 - p.k_g * dx2))
        assert snap == pytest.approx(v, rel=1e-12, abs=1e-12)


# --------------------------------------------------------------------------------------
# the singularity: beta = J_l B / (k_g Ts'(q)) -> inf as Ts' -> 0 (large rho in the gap)
# --------------------------------------------------------------------------------------
def _wide_gap(rho):
    """A 0.05 rad half-gap on each side: Ts'(0) ~ k_r e^{-rho k_r 0.05} + k_l e^{-rho k_l 0.05}."""
    return TABLE1.replace(rho=rho, alpha_r=0.05, alpha_l=0.05).vector()


X_GAP = (0.0, 0.0, 0.0, 0.0)  # q = 0: the middle of the gap
X_GAP_MOVING = (0.2, 0.1, 1.0 + 0.01, 0.3)  # q = 0.01 inside the gap, moving


@pytest.mark.parametrize("rho", [1.0, 20.0, 1e3, 1e4, 3e4])
def test_beta_at_gap_centre_closed_form(rho):
    """beta(q=0) = J_l B / (k_g (k_r/(1+e^{rho k_r a_r}) + k_l/(1+e^{rho k_l a_l}))) (eq. 22)."""
    p = _wide_gap(rho)
    _, beta = fl_alpha_beta(X_GAP, p)
    B = p.J_m + p.J_l / p.k_g**2
    Ts1 = p.k_r / (1 + math.exp(rho * p.k_r * p.alpha_r)) + p.k_l / (1 + math.exp(rho * p.k_l * p.alpha_l))
    assert beta == pytest.approx(p.J_l * B / (p.k_g * Ts1), rel=1e-12)  # closed form; rounding only


def test_beta_grows_with_rho_inside_gap():
    betas = [fl_alpha_beta(X_GAP, _wide_gap(rho))[1] for rho in (1, 20, 100, 1e3, 1e4, 3e4)]
    assert all(b2 > b1 for b1, b2 in zip(betas, betas[1:]))
    assert betas[-2] > 1e40  # measured 4.03e41 at rho = 1e4
    # in contact beta stays bounded: J_l B / (k_g k_r) = 0.5 * 0.03 / 1.5 = 0.01 for large rho
    assert fl_alpha_beta((0.0, 0.0, 0.5, 0.0), _wide_gap(1e4))[1] == pytest.approx(0.01, rel=1e-9)


@pytest.mark.parametrize("x", [X_GAP, X_GAP_MOVING])
@pytest.mark.parametrize("v", [1.0, -1.0])
def test_large_rho_in_gap_saturates(x, v):
    """rho = 1e4, 0.05 rad gap: the exact torque is ~1e41 N m; with tau_max it is clipped."""
    p = _wide_gap(1e4)
    alpha, beta = fl_alpha_beta(x, p)
    exact = alpha + beta * v
    tau, status = fl_torque(x, v, p, 5.0)
    assert status == FL_SATURATED
    assert tau == math.copysign(5.0, exact)


def test_underflowing_decoupling_is_singular_not_infinite():
    """rho = 1e6: Ts'(0) = 0.3 e^-15000 + 0.2 e^-10000 underflows to 0 -> NaN, FL_SINGULAR."""
    p = _wide_gap(1e6)
    assert smooth_fl_terms(X_GAP, p)[5] == 0.0
    tau, status = fl_torque(X_GAP, 1.0, p, math.inf)
    assert status == FL_SINGULAR and math.isnan(tau)
    # with a finite limit the same point is a (reported) saturation
    tau, status = fl_torque(X_GAP, 1.0, p, 5.0)
    assert status == FL_SATURATED and abs(tau) == 5.0
    # and rho = 1e5 (Ts' ~ 1e-436 after underflow... = 0) likewise
    assert fl_torque(X_GAP_MOVING, 1.0, _wide_gap(1e5), math.inf)[1] == FL_SINGULAR


def test_overflowing_torque_is_singular():
    """rho = 3e4: Ts' ~ 1e-131 is representable but |v| / Lg Lf^3 h overflows for huge v."""
    p = _wide_gap(3e4)
    tau, status = fl_torque(X_GAP, 1e200, p, math.inf)
    assert status == FL_SINGULAR and math.isnan(tau)


def test_non_finite_state_is_singular(pvec):
    for x in ((math.nan, 0.0, 0.0, 0.0), (0.0, 0.0, math.inf, 0.0)):
        tau, status = fl_torque(x, 1.0, pvec, 5.0)
        assert status == FL_SINGULAR and math.isnan(tau)
    assert fl_torque((0.0, 0.0, 0.0, 0.0), math.nan, pvec, 5.0)[1] == FL_SINGULAR


def test_limit_inactive_is_exact(pvec):
    x = (0.1, 0.0, 0.6, 0.1)
    exact, st0 = fl_torque(x, 3.0, pvec, math.inf)
    assert st0 == FL_OK
    assert fl_torque(x, 3.0, pvec, abs(exact) * 1.001) == (exact, FL_OK)
    assert fl_torque(x, 3.0, pvec, abs(exact) * 0.5) == (math.copysign(abs(exact) * 0.5, exact), FL_SATURATED)


@settings(max_examples=200, deadline=None)
@given(
    x=st.tuples(*[st.floats(-50, 50)] * 4),
    v=st.floats(-1e6, 1e6),
    log_rho=st.floats(-1, 7),
    tau_max=st.sampled_from([0.1, 10.0, 1e3, math.inf]),
)
def test_torque_never_non_finite(x, v, log_rho, tau_max):
    """Property: tau is finite with |tau| <= tau_max, or NaN with FL_SINGULAR (and only then)."""
    p = TABLE1.replace(rho=10.0**log_rho).vector()
    tau, status = fl_torque(x, v, p, tau_max)
    if status == FL_SINGULAR:
        assert math.isnan(tau) and tau_max == math.inf
    else:
        assert math.isfinite(tau) and abs(tau) <= tau_max
        assert status in (FL_OK, FL_SATURATED)


def test_zero_decoupling_with_zero_numerator_is_singular(params):
    # rho = 1e12 inside the gap: Ts' underflows to 0 exactly, so Lg Lf^3 h = 0; with the state at
    # rest and v = Lf^4 h the numerator is 0 too.  0/0 is not a torque: FL_SINGULAR, NaN.
    from gtsctl.models.fl_law import FL_SINGULAR, fl_torque, smooth_fl_terms

    p = params.replace(rho=1e12).vector()
    x = (0.0, 0.0, 0.0, 0.0)
    *_, Lf4h, LgLf3h = smooth_fl_terms(x, p)
    assert LgLf3h == 0.0
    tau, status = fl_torque(x, float(Lf4h), p, math.inf)
    assert status == FL_SINGULAR and math.isnan(tau)


def test_outer_loop_input_is_eq_29_term_by_term():
    """Hand: v = M r - (k1 z1 + k2 z2 + k3 z3 + k4 z4) = 81 * 2 - (81 + 216 + 162 + 48) = -345 (distinct z,
    so a sign slip on any one term shows)."""
    from gtsctl.models.fl_law import outer_loop_input

    assert outer_loop_input(1.0, 2.0, 3.0, 4.0, 81.0, 108.0, 54.0, 12.0, 81.0, 2.0) == -345.0


def test_alpha_beta_where_the_law_is_singular():
    """Lg Lf^3 h = 0 exactly (rho = 1e7 in the gap: Ts' underflows to 0): the law is undefined, returned as
    (nan, inf) -- never a ZeroDivisionError."""
    import dataclasses

    from gtsctl.models.fl_law import fl_alpha_beta, smooth_fl_terms
    from gtsctl.params import TABLE1

    p = dataclasses.replace(TABLE1, rho=1e7).vector()
    assert smooth_fl_terms((0.0, 0.0, 0.0, 0.1), p)[-1] == 0.0
    alpha, beta = fl_alpha_beta((0.0, 0.0, 0.0, 0.1), p)
    assert math.isnan(alpha) and beta == math.inf


def test_fl_torque_given_on_its_boundaries():
    """Hand cases of u = (v - Lf^4 h) / Lg Lf^3 h with synthetic terms (z1..z4 unused): a gain below 1,
    |tau| exactly at the limit (not saturated), a non-finite gain with a finite limit (singular, not the
    limit), and the finiteness of every state component (found by mutation testing)."""
    from gtsctl.models.fl_law import FL_OK, FL_SINGULAR, fl_state_finite, fl_torque_given

    terms = (0.0, 0.0, 0.0, 0.0, 1.0, 0.5)                       # num = v - 1, g = 0.5
    assert fl_torque_given(terms, 2.0, math.inf) == (2.0, FL_OK)
    assert fl_torque_given(terms, 2.0, 2.0) == (2.0, FL_OK)       # |tau| = tau_max is inside the limit
    tau, status = fl_torque_given((0.0, 0.0, 0.0, 0.0, 0.0, math.nan), 1.0, 5.0)
    assert math.isnan(tau) and status == FL_SINGULAR
    for i in range(4):
        x = [0.0, 0.0, 0.0, 0.0]
        x[i] = math.nan
        assert not fl_state_finite(x, 0.0)
    assert fl_state_finite([0.0, 0.0, 0.0, 0.0], 0.0) and not fl_state_finite([0.0] * 4, math.inf)

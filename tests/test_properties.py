"""Property-based tests (hypothesis) of the models and the engine, with random parameters (issue 22 item 3).

Each property is derived by hand in its test's docstring; the reference is that derivation (a
conservation law, a closed form or an exact identity), never gtsctl's own earlier output.

Parameters.  :class:`gtsctl.params.GearboxParams` accepts any positive inertia, stiffness and
friction value (``_check_field``: 'pos' / 'nonneg'), which is no range to draw from; the draws
here are log-uniform within a factor of 5 of Table 1 (``PARAMS``), inertias and stiffnesses
included, with the gaps up to 0.05 rad (the lab explorers' +-0.025 and +-0.05 rad, the README's
limit-cycle table).  That keeps every run resolvable (contact period >> the run's tolerance)
and each example fast.

Speed.  The number of examples comes from a settings profile: ``GTSCTL_HYPOTHESIS=ci`` (the
default, about 30 s on a warm cache on the 2-core machine) or ``=thorough`` (10x the examples,
for a contributor hunting a counterexample).  The profiles are applied per test (``_prof``),
not loaded globally, so the other test files keep their own settings.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from gtsctl.models.backlash import dead_zone, dead_zone_slope, smooth_dead_zone, smooth_dead_zone_d1
from gtsctl.models.dynamics import hybrid4_impact, physical_rhs, rigid_pair_inertia
from gtsctl.models.friction import stribeck_friction
from gtsctl.models.registry import FRICTION_VISCOUS
from gtsctl.params import TABLE1

settings.register_profile("gtsctl-ci", deadline=None, derandomize=True, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("gtsctl-thorough", deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
_PROFILE = {"ci": "gtsctl-ci", "thorough": "gtsctl-thorough"}[os.environ.get("GTSCTL_HYPOTHESIS", "ci")]
_SCALE = 10 if _PROFILE == "gtsctl-thorough" else 1


def _prof(n: int):
    """Settings of one test: the profile, ``n`` examples in CI (``10 n`` when thorough)."""
    return settings(settings.get_profile(_PROFILE), max_examples=n * _SCALE)


def _around(value: float, factor: float = 5.0):
    """Log-uniform in [value/factor, value*factor]."""
    lo, hi = math.log(value / factor), math.log(value * factor)
    return st.floats(lo, hi).map(math.exp)


PARAMS = st.fixed_dictionaries({
    "J_m": _around(TABLE1.J_m), "J_l": _around(TABLE1.J_l), "k_g": _around(TABLE1.k_g, 2.0),
    "k_r": _around(TABLE1.k_r), "k_l": _around(TABLE1.k_l),
    "alpha_r": st.floats(1e-4, 0.05), "alpha_l": st.floats(1e-4, 0.05),
})
"""Gearbox parameters around Table 1 (see the module docstring); friction keeps Table 1's values."""

finite = st.floats(-1.0, 1.0)


# --------------------------------------------------------------------------------------
# the dead zone, eq. 2
# --------------------------------------------------------------------------------------
@_prof(200)
@given(p=PARAMS, u=st.floats(0.01, 0.99), h=st.floats(1e-6, 0.1))
def test_dead_zone_branches_continuity_and_slopes(p, u, h):
    """Eq. 2: Dead(q) = k_r (q - a_r) for q > a_r, 0 for -a_l <= q <= a_r, k_l (q + a_l) for q < -a_l.

    Hence (i) inside the gap it is exactly 0; (ii) outside it is affine with slope k_r (right) or
    k_l (left), so a chord of length h on one side has slope k_r / k_l to rounding; (iii) it is
    continuous at the corners: |Dead(a_r + h)| = k_r h and |Dead(-a_l - h)| = k_l h -> 0;
    (iv) dead_zone_slope gives the same slopes.  Tolerance: rounding of q - a (1e-12 relative).
    """
    k_r, k_l, a_r, a_l = p["k_r"], p["k_l"], p["alpha_r"], p["alpha_l"]
    D = lambda q: float(dead_zone(q, k_r, k_l, a_r, a_l))  # noqa: E731
    inside = -a_l + u * (a_r + a_l)
    assert D(inside) == 0.0 and float(dead_zone_slope(inside, k_r, k_l, a_r, a_l)) == 0.0
    qr, ql = a_r + u + 1e-3, -a_l - u - 1e-3
    assert (D(qr + h) - D(qr)) / h == pytest.approx(k_r, rel=1e-8)
    assert (D(ql) - D(ql - h)) / h == pytest.approx(k_l, rel=1e-8)
    assert float(dead_zone_slope(qr, k_r, k_l, a_r, a_l)) == k_r
    assert float(dead_zone_slope(ql, k_r, k_l, a_r, a_l)) == k_l
    assert D(a_r + h) == pytest.approx(k_r * h, rel=1e-9, abs=1e-15)
    assert D(-a_l - h) == pytest.approx(-k_l * h, rel=1e-9, abs=1e-15)
    assert D(a_r) == 0.0 and D(-a_l) == 0.0


@_prof(200)
@given(p=PARAMS, log_rho=st.floats(2.0, 6.0), d=st.floats(0.0, 1.0))
def test_smooth_dead_zone_limits(p, log_rho, d):
    """The smooth dead zone Ts = [softplus(rho k_r (q - a_r)) - softplus(-rho k_l (q + a_l))]/rho.

    Its slope Ts' = k_r s(rho k_r (q - a_r)) + k_l s(-rho k_l (q + a_l)), s the logistic function.
    Far outside the gap (distance >= 40/(rho min(k_r, k_l)) beyond a corner; with the larger k
    alone the other flank's term k s(-rho k (q + a)) need not be small -- this test's first draft
    missed that) both arguments are >= 40 or <= -40, so s = 1 or 0 within e^-40: Ts' -> k_r on the right, k_l on the left, and Ts differs
    from Dead by at most ln2/rho + e^-40/rho.  Mid-gap, Ts' <= (k_r + k_l) e^{-rho k g} with g the
    distance to the nearer corner: the slope -> 0 inside the gap.
    """
    k_r, k_l, a_r, a_l = p["k_r"], p["k_l"], p["alpha_r"], p["alpha_l"]
    rho = 10.0**log_rho
    k_min = min(k_r, k_l)  # both logistic terms must be saturated, the other flank's too
    far_r = a_r + 40.0 / (rho * k_min) + d
    far_l = -a_l - 40.0 / (rho * k_min) - d
    assert float(smooth_dead_zone_d1(far_r, k_r, k_l, a_r, a_l, rho)) == pytest.approx(k_r, rel=1e-12)
    assert float(smooth_dead_zone_d1(far_l, k_r, k_l, a_r, a_l, rho)) == pytest.approx(k_l, rel=1e-12)
    for q in (far_r, far_l):
        assert abs(float(smooth_dead_zone(q, k_r, k_l, a_r, a_l, rho)) - float(dead_zone(q, k_r, k_l, a_r, a_l))) \
            <= math.log(2.0) / rho * (1 + 1e-9) + 1e-15 * (1 + abs(q) * (k_r + k_l))
    mid = 0.5 * (a_r - a_l)
    g = 0.5 * (a_r + a_l)
    bound = (k_r + k_l) * math.exp(-rho * min(k_r, k_l) * g)
    assert float(smooth_dead_zone_d1(mid, k_r, k_l, a_r, a_l, rho)) <= bound * (1 + 1e-9) + 1e-300


# --------------------------------------------------------------------------------------
# stick / slip: Stribeck friction with stiction, eq. 3
# --------------------------------------------------------------------------------------
@_prof(200)
@given(F_s=st.floats(0.6, 5.0), ratio=st.floats(0.0, 3.0), sign=st.sampled_from([-1.0, 1.0]))
def test_stiction_threshold_kernel(F_s, ratio, sign):
    """At v = 0 friction balances the applied torque A while |A| <= F_s (net torque A - F = 0:
    the body stays stuck) and saturates at F_s sign(A) beyond (net torque A - F_s sign(A) != 0: it
    breaks away).  Exact: the kernel must return A itself, resp. F_s sign(A)."""
    A = sign * ratio * F_s
    F = float(stribeck_friction(0.0, A, 0.5567, F_s, 0.1, 0.41))
    if abs(A) <= F_s:
        assert F == A
    else:
        assert F == sign * F_s and abs(A - F) > 0.0


@pytest.fixture(scope="module")
def _numba():
    pytest.importorskip("numba")


@_prof(8)
@given(F_s=st.floats(0.8, 3.0), ratio=st.floats(0.0, 2.0).filter(lambda r: abs(r - 1.0) > 0.02),
       sign=st.sampled_from([-1.0, 1.0]))
def test_stick_slip_threshold_on_the_engine(_numba, F_s, ratio, sign):
    """The physical plant with Stribeck friction, motor and load at rest mid-gap (q = 0, gap
    +-0.05 rad), constant motor torque tau = ratio F_s.  While the motor is stuck the mesh torque is
    Dead(0) = 0, so the torque friction must balance is tau alone: by eq. 3 the motor stays stuck
    (omega_m = 0 exactly, theta_m unchanged) iff |tau| <= F_s.  Above it the net torque at
    breakaway is |tau| - F_s > 0: the motor moves the way tau pushes.  Ratios within 2 % of 1 are
    left out (the knife edge, tests/test_knife_edge.py).  The run ends atbefore t = 0.05 s (left of the stuck case: q stays 0; in the slip case q <= 600 rad/s^2 t^2/2 =
    0.75 rad, where Dead(q) < 0.3 N m: the motor keeps moving forward)."""
    params = TABLE1.replace(F_s=F_s, F_c=min(TABLE1.F_c, 0.5 * F_s), alpha_r=0.05, alpha_l=0.05)
    tau = sign * ratio * F_s
    from gtsctl.simulation.events import simulate_events

    res = simulate_events("physical", tau, (0.0, 0.0, 0.0, 0.0), 0.05, params=params, friction="stribeck", t_eval=11,
                          method="DOP853", backend="scipy")
    if ratio <= 1.0:
        assert np.all(res.x[3] == 0.0) and np.all(res.x[2] == 0.0)
    else:
        assert np.all(sign * res.x[3, 1:] > 0.0)


# --------------------------------------------------------------------------------------
# free flight: energy balance
# --------------------------------------------------------------------------------------
@_prof(15)
@given(p=PARAMS, w=st.tuples(finite, st.floats(-0.2, 0.2)), a=st.floats(-1.0, 1.0), b=st.floats(-1.0, 1.0),
       om=st.floats(0.0, 2000.0))
def test_energy_balance_in_free_flight(p, w, a, b, om):
    """Frictionless (c_m = c_l = 0), backlash open: eq. 1 reduces to J_m w_m' = tau, J_l w_l' = 0.
    Multiply by w_m and w_l: d/dt (J_m w_m^2/2 + J_l w_l^2/2) = tau w_m, so the kinetic energy
    change over [0, t] equals the motor's work W = int tau w_m dt (integrated alongside as an
    extra state).  tau(t) = a + b sin(om t) [N m].  The gaps are opened to +-0.05..0.1 rad and
    q(0) = 0; over t = 0.005 s, |q'| <= |w_m| + k_g |w_l| <= 1 + 10 * 0.2 and |tau|/J_m <= 2/0.002, so
    |q| <= 3 * 0.005 + 1000 * 0.005^2 / 2 = 0.0275 < 0.05 (asserted on the run).
    The plain-Python kernel physical_rhs, DOP853 at rtol 1e-12: bound 1e-9 (1 + |W| + E0)."""
    params = TABLE1.replace(c_m=0.0, c_l=0.0, **{**p, "alpha_r": p["alpha_r"] + 0.05, "alpha_l": p["alpha_l"] + 0.05})
    pv = params.vector()
    tau = lambda t: a + b * math.sin(om * t)  # noqa: E731

    def f(t, y):
        d = physical_rhs(y[:4], tau(t), pv, FRICTION_VISCOUS, 0.0)
        return [*d, tau(t) * y[3]]

    x0 = [0.0, w[1], 0.0, w[0]]
    sol = solve_ivp(f, (0.0, 0.005), x0 + [0.0], method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    assert sol.success
    q = sol.y[2] - params.k_g * sol.y[0]
    assert np.all((q < params.alpha_r) & (q > -params.alpha_l))  # free flight the whole time
    E = lambda y: 0.5 * params.J_m * y[3] ** 2 + 0.5 * params.J_l * y[1] ** 2  # noqa: E731
    E0, E1, W = E(sol.y[:, 0]), E(sol.y[:, -1]), sol.y[4, -1]
    assert abs((E1 - E0) - W) <= 1e-9 * (1.0 + abs(W) + E0)


# --------------------------------------------------------------------------------------
# the plastic impact of hybrid4
# --------------------------------------------------------------------------------------
@_prof(200)
@given(p=PARAMS, w_m=st.floats(-10.0, 10.0), w_l=st.floats(-2.0, 2.0))
def test_impact_conserves_momentum_with_zero_restitution(p, w_m, w_l):
    """Plastic impact of the teeth.  During the impact an impulsive mesh torque T acts on the
    motor as -T and on the load as +k_g T (eq. 1's sign convention); with P = int T dt over the
    impact, J_m dw_m = -P and J_l dw_l = k_g P, so L = J_m w_m + (J_l/k_g) w_l is conserved (the
    angular momentum referred to the motor shaft), and the angles do not jump.  Plastic means a
    coefficient of restitution e = 0: the relative speed q' = w_m - k_g w_l is 0 after.  Solving
    both: w_m+ = L/(J_m + J_l/k_g^2) = k_g w_l+.  The energy lost is the relative-motion energy,
    dE = -mu (w_m - k_g w_l)^2 / 2 with mu = J_m J_r/(J_m + J_r), J_r = J_l/k_g^2 (Koenig's
    theorem); so E never grows.  Tolerance: rounding, 1e-12 relative."""
    params = TABLE1.replace(**p)
    pv = params.vector()
    x = (0.3, w_l, 1.7, w_m)
    y = hybrid4_impact(x, pv)
    k_g, J_m, J_l = params.k_g, params.J_m, params.J_l
    L = lambda s: J_m * s[3] + J_l / k_g * s[1]  # noqa: E731
    E = lambda s: 0.5 * J_m * s[3] ** 2 + 0.5 * J_l * s[1] ** 2  # noqa: E731
    scale = J_m * abs(w_m) + J_l / k_g * abs(w_l) + 1e-300
    assert (y[0], y[2]) == (x[0], x[2])
    assert abs(L(y) - L(x)) <= 1e-12 * scale
    assert abs(y[3] - k_g * y[1]) <= 1e-12 * (abs(y[3]) + 1e-300)  # e = 0
    J_r = J_l / k_g**2
    mu = J_m * J_r / (J_m + J_r)
    assert rigid_pair_inertia(pv) == pytest.approx(J_m + J_r, rel=1e-15)
    assert E(y) - E(x) == pytest.approx(-0.5 * mu * (w_m - k_g * w_l) ** 2, rel=1e-9, abs=1e-12 * (E(x) + 1e-300))


@_prof(6)
@given(p=PARAMS, push=st.floats(1.5, 3.0), w_m0=st.floats(0.5, 3.0), w_l0=st.floats(-0.2, 0.2))
def test_impact_on_the_engine(_numba, p, push, w_m0, w_l0):
    """The same impact as the engine applies it (hybrid4, compiled back end): from the gap's middle
    the motor, driven by tau = push a1 (above the friction's a1), reaches the right flank; at the
    first contact event t_c the state 1e-9 s after (the rigid pair: q' stays 0 once it is 0) has
    q' = w_m - k_g w_l = 0 (e = 0) and the momentum L = J_m w_m + (J_l/k_g) w_l of the state 1e-9 s
    before (L' is bounded by the torques, |L'| <= |tau| + |f_m| + c_l |w_l|/k_g < 50 N m, so L moves
    < 1e-7 in those 2e-9 s)."""
    from gtsctl.simulation.events import simulate_events

    params = TABLE1.replace(**p)
    tau = push * params.a1
    x0 = (0.0, w_l0, 0.5 * (params.alpha_r - params.alpha_l), w_m0)  # q(0) mid-gap
    run = simulate_events("hybrid4", tau, x0, 2.0, params=params, t_eval=3, method="RK45", backend="numba")
    contacts = [e.t for e in run.events if not (e.old_mode & 1) and (e.new_mode & 1)]
    assume(contacts)  # the motor closes the gap within 2 s (it does unless w_l0 runs away)
    t_c = contacts[0]
    at = simulate_events("hybrid4", tau, x0, t_c + 1e-6, params=params, t_eval=[0.0, t_c - 1e-9, t_c + 1e-9],
                         method="RK45", backend="numba")
    before, after = at.x[:, 1], at.x[:, 2]
    k_g, J_m, J_l = params.k_g, params.J_m, params.J_l
    assert abs(after[3] - k_g * after[1]) <= 1e-9 * (1.0 + abs(after[3]))
    L = lambda s: J_m * s[3] + J_l / k_g * s[1]  # noqa: E731
    assert abs(L(after) - L(before)) <= 1e-7
    assert abs(before[3] - k_g * before[1]) > 1e-6  # a real impact: the speeds differed before


# --------------------------------------------------------------------------------------
# time reversal of the frictionless, backlash-free chain
# --------------------------------------------------------------------------------------
@_prof(15)
@given(p=PARAMS, x0=st.tuples(finite, finite, finite, finite), T=st.floats(0.1, 2.0))
def test_time_reversal_of_the_linear_chain(p, x0, T):
    """With c_m = c_l = 0, tau = 0, a_r = a_l = 0 and k_r = k_l = k, eq. 1 is the linear chain
    J_m w_m' = -k q, J_l w_l' = k_g k q, q = theta_m - k_g theta_l: positions' second derivatives
    depend on positions only, so if x(t) is a solution, so is R x(-t) with R = diag(1, -1, 1, -1).
    Hence integrating forward T from x0 to x1 and then forward T from R x1 gives R x0.  DOP853 at
    rtol 1e-12 on the plain-Python kernel; bound 1e-8 of the state's scale (the error of two runs
    of ~T * omega_c / (2 pi) <= 30 periods each)."""
    params = TABLE1.replace(c_m=0.0, c_l=0.0, J_m=p["J_m"], J_l=p["J_l"], k_g=p["k_g"], k_r=p["k_r"], k_l=p["k_r"],
                            alpha_r=0.0, alpha_l=0.0)
    pv = params.vector()

    def f(t, y):
        return physical_rhs(y, 0.0, pv, FRICTION_VISCOUS, 0.0)

    x0 = (x0[0], x0[1], x0[2], 0.1 + abs(x0[3]))  # not the equilibrium at rest (hypothesis finds x0 = 0)
    R = np.array([1.0, -1.0, 1.0, -1.0])
    x1 = solve_ivp(f, (0.0, T), x0, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
    back = solve_ivp(f, (0.0, T), R * x1, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
    scale = 1.0 + np.max(np.abs(x1))
    np.testing.assert_allclose(R * back, x0, rtol=0, atol=1e-8 * scale)
    # not vacuous: the chain moved (omega_m(0) >= 0.1 rad/s), so x1 = x0 would not pass for R back = x0
    assert np.max(np.abs(x1 - np.asarray(x0))) > 1e-12 * scale


# --------------------------------------------------------------------------------------
# the engine against scipy's event location on random scenarios
# --------------------------------------------------------------------------------------
def _run_or_verdict(*args, **kw):
    """The run, or the first sentence of its GtsctlNumericalError ('the state diverged at t = ... s')."""
    from gtsctl.errors import GtsctlNumericalError
    from gtsctl.simulation.events import simulate_events

    try:
        return simulate_events(*args, **kw)
    except GtsctlNumericalError as exc:
        return str(exc).split(" is not finite")[0].split(":")[0]


@_prof(10)
@given(p=PARAMS, config=st.sampled_from([("hybrid4", None), ("physical", "stribeck"), ("physical", "viscous"),
                                         ("smooth", None)]),
       r=st.floats(-3.0, 3.0), dx=st.tuples(st.floats(-0.5, 0.5), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)))
@example(p={"J_m": 0.0020000000000000005, "J_l": math.exp(0.5567), "k_g": 2.5, "k_r": 1.0, "k_l": 1.0,
            "alpha_r": 0.029418730654759726, "alpha_l": 0.01748576227318947},
         config=("physical", "viscous"), r=2.424668372580939, dx=(0.2738266046095421, 0.5436095041708096, 0.0))
@example(p={"J_m": math.exp(-4.0), "J_l": 1.0, "k_g": math.exp(1.0), "k_r": math.exp(-2.5),
                         "k_l": math.exp(-1.5), "alpha_r": 0.03125, "alpha_l": 0.0234375},
         config=("physical", "viscous"), r=3.0, dx=(0.0, 0.0, 0.0))
@example(p={"J_m": math.exp(-6.0), "J_l": math.exp(0.78125), "k_g": math.exp(2.0), "k_r": 1.0,
                         "k_l": 1.0, "alpha_r": 0.0078125, "alpha_l": 0.046875},
         config=("physical", "viscous"), r=2.0, dx=(0.0, -1.0, 0.0))
def test_engine_agrees_with_scipy_events(_numba, p, config, r, dx):
    """The compiled RK45 engine and the scipy back end with DOP853 (another integrator, scipy's
    own event location) on random plants, references and initial states under the FL law (poles
    -3, designed on the plant itself), 2 s of each run, both at rtol 1e-12 / atol 1e-14:

    - a run that fails fails on both (hypothesis found hybrid4 loops whose FL law blows up at
      t = 0.339159 s on every back end and integrator; and ill-posed ones where the verdict and its
      time depend on the integrator: compiled RK45 'diverged at t = 1.20 s', scipy RK45 'step size
      too small at 1.98 s', DOP853 at 1.59 s -- so only "both fail" is required);
    - otherwise the same mode sequence, event times within 1e-8 s and final states within
      1e-8 (1 + max |x|), the bounds of tests/test_engine_agreement.py scaled with the state.

    Why rtol 1e-12: at the default 1e-10 the compiled RK45's global error on random loops reached
    1.2e-8 s in event times and 9.5e-7 in the final state (hypothesis: hybrid4, J_m = 0.0025, k_g =
    7.4 and 9.5, r = 3; against DOP853 at rtol 1e-13, which DOP853 at 1e-10 met to 6e-10 s / 2e-8):
    RK45's error, not a bug (it converges: 6e-11 s / 6.5e-9 at rtol 1e-12).  At 1e-12 the bounds
    keep a margin of ~100x on those draws.

    The bounds hold for a loop that stays within |x| <= 100: an unstable loop amplifies the
    integration error by its growth (hypothesis found a hybrid4 loop at |x| = 433 after 2 s, 60
    events, RK45 1.2e-8 s and DOP853 1.4e-9 s off the DOP853 rtol 1e-12 event times), so those
    draws are left out (``assume``), not loosened for.

    Found by GTSCTL_HYPOTHESIS=thorough, fixed on stop 28 (the two examples below): loops that one back
    end finished and the other did not -- physical/viscous, e.g. J_m = e^-4, J_l = 1, k_g = e, k_r = e^-2.5,
    k_l = e^-1.5, alpha_r = 1/32, alpha_l = 3/128, r = 3, x0 = 0: the compiled RK45 ended 'ok', DOP853 at
    rtol 1e-12 stopped with 'step size too small' at t = 1.1258 s.  There omega_m crosses 0, and the FL
    law's two-line friction compensation (the smooth model's sign(omega_m) a1) makes the closed-loop
    field jump by 2 a1 / J_m, which the viscous plant does not: no event located it, RK45 stepped over
    the jump and DOP853 at 1e-12 could not.  hybrid_gts._has_jump now counts the FL law's jump: omega_m
    = 0 is an event on every FL loop, and all back ends agree.  And (the first example): physical/viscous,
    J_m = 0.002, r = 2.42: on leaving the right flank at t = 0.900169 s the FL law's torque in the gap is
    ~3.5e14 N m (its input gain Lg Lf^3 h, through the smooth dead zone's slope, is tiny there), and the
    motor crosses the gap in ~1 ns; the compiled RK45 called its first trial stage beyond the state
    limit a divergence, where scipy rejects the step and goes on; stepper.rk_step now rejects it too
    (test_a_trial_stage_beyond_the_limit_is_no_divergence), and all back ends give max |x| = 20.27.

    No max_step (``GTSCTL_PROP_MAX_STEP`` sets one): DOP853's long trial steps carry stages past a
    guard into the frozen mode's continued field, which hypothesis found the scipy back end calling
    a divergence (fixed: test_a_trial_stage_beyond_the_limit_is_no_divergence below)."""
    from gtsctl.simulation.events import fl_feedback

    plant, friction = config
    params = TABLE1.replace(**p)
    q0 = dx[2] * (params.alpha_r if dx[2] >= 0.0 else params.alpha_l)  # in the closed gap [-alpha_l, alpha_r]
    x0 = (dx[0], dx[1], params.k_g * dx[0] + q0, 0.5 * dx[1])
    law = fl_feedback(-3.0, r, params=params)
    kw = dict(friction=friction, t_eval=21, rtol=1e-12, atol=1e-14,
              max_step=float(os.environ.get("GTSCTL_PROP_MAX_STEP", "inf")))
    a = _run_or_verdict(plant, law, x0, 2.0, params=params, method="RK45", backend="numba", **kw)
    b = _run_or_verdict(plant, law, x0, 2.0, params=params, method="DOP853", backend="scipy", **kw)
    if isinstance(a, str) or isinstance(b, str):
        assert isinstance(a, str) and isinstance(b, str), (a, b)  # one back end failed, the other did not
        return
    assume(np.max(np.abs(b.x)) <= 100.0)
    assert [(e.old_mode, e.new_mode, e.guard) for e in a.events] == [(e.old_mode, e.new_mode, e.guard) for e in b.events]
    assert np.max(np.abs(a.event_times() - b.event_times()), initial=0.0) <= 1e-8
    np.testing.assert_allclose(a.x[:, -1], b.x[:, -1], rtol=0, atol=1e-8 * (1.0 + np.max(np.abs(b.x))))


# the example hypothesis found (see above): hybrid4, FL law, r = 0, x0 = (0, 0.5, 0, 0.25)
_FALSE_DIVERGENCE = dict(J_m=0.010730224613626216, J_l=0.10601565200651945, k_g=math.exp(1.75), k_r=1.0,
                         k_l=math.exp(-1.03125), alpha_r=0.046875, alpha_l=0.029296875)


def test_a_trial_stage_beyond_the_limit_is_no_divergence(_numba):
    """The example hypothesis found; a bug of the scipy back end, fixed with this test.

    The run is bounded: the compiled RK45, scipy's RK45 and scipy's DOP853 with max_step 1e-3 all
    give theta_l(3) = -0.7556276, max |x| = 4.38, 5 events.  Unbounded DOP853 (rtol 1e-10) took a
    trial step from t = 0.0986 s past the 'omega_m = 0' guard (t = 0.0996 s) to t = 0.18 s; in the
    frozen mode's continuation past the guard the motor's field grows at ~200/s, a trial stage
    left state_limit = 1e8 and the back end raised 'the state diverged at t = 0.18 s' instead of
    letting solve_ivp reject the step (scipy_backend rhs -> _Diverged).  Now such a stage returns an
    infinite field (the step is rejected, h shrinks) and only a run that cannot step on from there is
    a divergence.  The compiled stepper (stepper.rk_step) did the same since stop 28, when hypothesis
    found it mattering there too (physical/viscous, the FL law's near-singular torque in the gap: the
    @example with J_m = 0.002 above).  Reference: the compiled RK45 run; bound 1e-7 (the agreement
    bound above)."""
    from gtsctl.simulation.events import fl_feedback, simulate_events

    params = TABLE1.replace(**_FALSE_DIVERGENCE)
    law = fl_feedback(-3.0, 0.0, params=params)
    x0 = (0.0, 0.5, 0.0, 0.25)
    ok = simulate_events("hybrid4", law, x0, 3.0, params=params, t_eval=3, method="RK45", backend="numba")
    small = simulate_events("hybrid4", law, x0, 3.0, params=params, t_eval=3, method="DOP853", backend="scipy",
                            max_step=1e-3)
    assert np.max(np.abs(ok.x - small.x)) <= 1e-7 and np.max(np.abs(ok.x)) < 5.0  # bounded, both agree
    res = simulate_events("hybrid4", law, x0, 3.0, params=params, t_eval=3, method="DOP853", backend="scipy")
    np.testing.assert_allclose(res.x[:, -1], ok.x[:, -1], rtol=0, atol=1e-7)

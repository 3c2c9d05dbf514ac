"""Tests of gtsctl.simulation.events: event-driven simulation of the hybrid/discontinuous models.

Expected numbers come from closed forms derived in the comments (free flight, constant
acceleration, exponential approach to omega_m = 0, momentum balance at impact), from the
state-decided kernels of gtsctl.models.dynamics (for the mode-explicit ones), or from the same
simulation on another output grid / at much tighter tolerance (convergence checks).
"""

import math

import numpy as np
import pytest

from gtsctl.models import dynamics as dyn
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.simulation.events import fl_feedback, simulate_events
from gtsctl.simulation.response import GtsResponse
from gtsctl.models.fl_law import fl_torque, fl_transform
from gtsctl.params import TABLE1

PAPER_X0 = [2.0, 0.5, 10.0, 1.0]  # Section 5 of the paper
# no friction at all on the physical plant: free flight in the gap is exact uniform motion
FREE = TABLE1.replace(c_m=0.0, c_l=0.0)


# --------------------------------------------------------------------------------------
# mode-explicit kernels == state-decided kernels inside their own regions
# --------------------------------------------------------------------------------------
def _random_states(rng, n):
    # q spread over both flanks and the gap; speeds on both friction lines and signs
    x1 = rng.uniform(-1, 1, n)
    q = rng.uniform(-0.01, 0.01, n)
    return np.column_stack([x1, rng.uniform(-1, 1, n), q + TABLE1.k_g * x1, rng.uniform(-1.5, 1.5, n)])


def _branch(x, p):
    q = x[2] - p.k_g * x[0]
    region = 1 if q > p.alpha_r else (-1 if q < -p.alpha_l else 0)
    side = 1 if x[3] > 0 else -1
    line = 1 if abs(x[3]) <= TABLE1.v_sw else 2
    return region, side, line


@pytest.mark.parametrize("friction", ["viscous", "two-line", "stribeck"])
def test_physical_branch_kernels_match_state_decided(pvec, rng, friction):
    # source: dynamics.physical_rhs (state-decided, v_stick = 0 so stribeck is sliding for
    # x4 != 0); tolerance: rounding of identical arithmetic, 1e-12 relative
    code = dyn.FRICTION_CODES[friction]
    for x in _random_states(rng, 200):
        region, side, line = _branch(x, pvec)
        tau = rng.uniform(-3, 3)
        T = dyn.dead_zone_branch(x[2] - pvec.k_g * x[0], region, pvec)
        f = dyn.motor_friction_branch(x[3], pvec, code, side, line)
        got = dyn.physical_rhs_given(x, tau, pvec, T, f)
        want = dyn.physical_rhs(x, tau, pvec, code, 0.0)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_hybrid4_and_smooth_branch_kernels_match_state_decided(pvec, rng):
    # source: dynamics.hybrid4_rhs / hybrid4_contact_torque / smooth_rhs; tolerance 1e-12
    code = dyn.FRICTION_TWO_LINE
    for x in _random_states(rng, 200):
        _, side, line = _branch(x, pvec)
        tau = rng.uniform(-3, 3)
        f = dyn.motor_friction_branch(x[3], pvec, code, side, line)
        contact = bool(dyn.hybrid4_out(x, tau, pvec)[2] & dyn.MODE_CONTACT)
        np.testing.assert_allclose(dyn.hybrid4_rhs_given(x, tau, pvec, contact, f), dyn.hybrid4_rhs(x, tau, pvec),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(dyn.hybrid4_contact_torque_given(x, tau, pvec, f),
                                   dyn.hybrid4_contact_torque(x, tau, pvec), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(dyn.smooth_rhs_given(x, tau, pvec, f), dyn.smooth_rhs(x, tau, pvec),
                                   rtol=1e-12, atol=1e-12)


def test_impact_conserves_momentum_and_locks_the_pair(pvec, rng):
    # hand: plastic impact -> common speed; motor-side momentum J_m w_m + J_l w_l / k_g kept
    for x in _random_states(rng, 50):
        y = dyn.hybrid4_impact(x, pvec)
        before = pvec.J_m * x[3] + pvec.J_l * x[1] / pvec.k_g
        after = pvec.J_m * y[3] + pvec.J_l * y[1] / pvec.k_g
        assert after == pytest.approx(before, rel=1e-13, abs=1e-15)
        assert y[3] == pytest.approx(pvec.k_g * y[1], rel=1e-15, abs=1e-15)
        assert (y[0], y[2]) == (x[0], x[2])


# --------------------------------------------------------------------------------------
# contact instants against closed forms (the "1e-9 s" requirement)
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("q0, w, flank", [(-0.0005, 0.3, "alpha_r"), (0.0004, -0.25, "alpha_l")])
def test_free_flight_contact_instant(q0, w, flank):
    # physical, viscous friction with c_m = c_l = 0, tau = 0: in the gap nothing acts, so
    # q(t) = q0 + w t (load at rest); contact at t* = (alpha_r - q0)/w or (-alpha_l - q0)/w.
    # tolerance: 1e-9 s (the issue); achieved ~1e-16 s (uniform motion is integrated exactly)
    t_star = (FREE.alpha_r - q0) / w if flank == "alpha_r" else (-FREE.alpha_l - q0) / w
    res = simulate_events("physical", 0.0, [0.0, 0.0, q0, w], 2 * t_star, params=FREE, friction="viscous")
    first = res.events[0]
    assert first.guard == f"corner q = {'-' if flank == 'alpha_l' else ''}{flank}"
    assert (first.old_mode, first.new_mode) == (0, dyn.MODE_CONTACT)
    assert abs(first.t - t_star) <= 1e-9


def test_constant_acceleration_contact_instant():
    # physical, c_m = c_l = 0, constant tau in the gap: q'' = tau/J_m, load at rest;
    # q0 + w0 t + a t^2/2 = alpha_r  ->  t* = (-w0 + sqrt(w0^2 + 2 a (alpha_r - q0)))/a.
    # tolerance 1e-9 s
    tau, q0, w0 = 0.02, -0.0015, -0.01
    a = tau / FREE.J_m
    t_star = (-w0 + math.sqrt(w0**2 + 2 * a * (FREE.alpha_r - q0))) / a
    res = simulate_events("physical", tau, [0.0, 0.0, q0, w0], 1.5 * t_star, params=FREE, friction="viscous")
    assert res.events[0].guard == "corner q = alpha_r"
    assert abs(res.events[0].t - t_star) <= 1e-9


def test_hybrid4_impact_instant_and_plastic_reset():
    # hybrid4, load at rest (omega_l = 0 -> no load friction), motor at w0 on line d2 with
    # tau = a2 + b2 w0 balancing the friction: uniform motion q = q0 + w0 t, so the gap closes
    # at t* = (alpha_r - q0)/w0 (tolerance 1e-9 s).  Plastic impact (momentum balance):
    # w_m+ = J_m w0 / (J_m + J_l/k_g^2) = 0.01/0.03 w0 = w0/3, w_l+ = w_m+/k_g (tolerance 1e-12).
    # After it tau - F(w0/3) = 0.6567 - (1.5 - 2.2/3) < 0: the motor is braked, the mesh
    # torque would pull the flanks apart, so the teeth separate at once (backlash, code 0).
    p = TABLE1
    w0, q0 = 1.0, -0.0007
    tau = p.a2 + p.b2 * w0
    t_star = (p.alpha_r - q0) / w0
    res = simulate_events("hybrid4", tau, [0.0, 0.0, q0, w0], 2 * t_star, params=p, t_eval=[0.0, t_star * (1 + 1e-12)])
    ev = res.events[0]
    assert ev.guard == "gap closes (q = alpha_r)"
    assert abs(ev.t - t_star) <= 1e-9
    assert ev.old_mode == dyn.MODE_HIGH_SPEED and ev.new_mode == 0  # line d2 -> d1 at w0/3, no contact
    w_plus = p.J_m * w0 / (p.J_m + p.J_l / p.k_g**2)
    assert w_plus == pytest.approx(w0 / 3, rel=1e-12)
    np.testing.assert_allclose(res.x[[1, 3], -1], [w_plus / p.k_g, w_plus], rtol=1e-9)


def test_hybrid4_contact_kept_when_pushing():
    # hybrid4 starting at rest on the right flank with tau = 2 N m > a1 = 1.5 N m: the
    # motor breaks loose on line d1 pushing the load, so contact holds (code CONTACT) and the
    # pair accelerates rigidly: omega_m = k_g omega_l throughout (tolerance 1e-9 rad/s)
    p = TABLE1
    res = simulate_events("hybrid4", 2.0, [0.0, 0.0, p.alpha_r, 0.0], 0.05, params=p, t_eval=11)
    assert np.all(res.mode & dyn.MODE_CONTACT)
    np.testing.assert_allclose(res.x[3], p.k_g * res.x[1], atol=1e-9)
    assert res.x[3, -1] > 0.0


# --------------------------------------------------------------------------------------
# omega_m = 0: Filippov sliding as a stuck mode, stiction, chattering and Zeno
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("plant, friction", [("hybrid4", None), ("physical", "two-line")])
def test_two_line_sticks_instead_of_chattering(plant, friction):
    # open loop tau = 1 < a1 = 1.5 N m, motor at w0 = 0.1 rad/s in the gap, load at rest.
    # On line d1: J_m w' = tau - a1 - b1 w  ->  w = w_e + (w0 - w_e) e^{lam t},
    # lam = -b1/J_m = 220 1/s, w_e = (a1 - tau)/(-b1) = 0.2273 rad/s > w0, so w reaches 0 at
    # t_s = ln(w_e / (w_e - w0)) / lam.  There both one-sided fields point into omega_m = 0
    # (tau - a1 < 0 < tau + a1): Filippov sliding -> one event, then stuck (omega_m == 0
    # exactly).  theta_m(t_s) = w_e t_s + (w0 - w_e)(e^{lam t_s} - 1)/lam.  Tolerances: 1e-9 s,
    # 1e-12 rad.
    p = TABLE1
    tau, w0 = 1.0, 0.1
    lam = -p.b1 / p.J_m
    w_e = (p.a1 - tau) / (-p.b1)
    t_s = math.log(w_e / (w_e - w0)) / lam
    th_s = w_e * t_s + (w0 - w_e) * (math.exp(lam * t_s) - 1.0) / lam
    res = simulate_events(plant, tau, [0.0, 0.0, 0.0, w0], 0.5, params=p, friction=friction, t_eval=51)
    assert res.ok and len(res.events) == 1
    ev = res.events[0]
    assert ev.guard == "omega_m = 0" and ev.new_mode == dyn.MODE_STUCK
    assert abs(ev.t - t_s) <= 1e-9
    after = res.t > t_s
    assert np.all(res.x[3, after] == 0.0)
    np.testing.assert_allclose(res.x[2, after], th_s, atol=1e-12)


def test_crossing_policy_chatters_and_is_stopped():
    # same case with the diagnostic policy sliding='cross' (no stuck mode): the motor flips
    # branch at the same instant again and again.  It must be stopped and reported.
    args = ("physical", 1.0, [0.0, 0.0, 0.0, 0.1], 0.5)
    with pytest.raises(GtsctlNumericalError, match="chattering/Zeno"):
        simulate_events(*args, params=TABLE1, friction="two-line", sliding="cross")
    res = simulate_events(*args, params=TABLE1, friction="two-line", sliding="cross", on_chatter="stop")
    assert res.status == "chattering" and not res.ok
    assert "omega_m = 0" in res.message
    assert res.t_stop < 0.01  # the stick instant t_s = 2.64 ms of the previous test
    assert res.t[-1] <= res.t_stop


def _twisting(t, x):
    # twisting relay on the motor: tau = -10 sign(theta_m) - 2 sign(omega_m); with the
    # friction jump a1 = 1.5 it converges to theta_m = omega_m = 0 in finite time through
    # infinitely many omega_m = 0 crossings (a Zeno point)
    return -10.0 * np.sign(x[2]) - 2.0 * np.sign(x[3])


def test_zeno_sequence_is_stopped():
    # a very wide gap (100 rad) so the motor never touches the load
    wide = TABLE1.replace(alpha_r=100.0, alpha_l=100.0)
    args = ("physical", _twisting, [0.0, 0.0, 0.05, 0.0], 2.0)
    with pytest.raises(GtsctlNumericalError, match="chattering/Zeno"):
        simulate_events(*args, params=wide, friction="two-line")
    res = simulate_events(*args, params=wide, friction="two-line", on_chatter="stop")
    assert res.status == "chattering"
    zero = res.event_times("omega_m = 0")
    gaps = np.diff(zero)
    # the crossings accumulate: intervals shrink (last one < 1% of the first)
    assert len(zero) > 20 and gaps[-1] < 0.01 * gaps[0]
    assert 0.0 < res.t_stop < 2.0


def test_stiction_holds_then_breaks_away_at_F_s():
    # physical Stribeck, motor at rest in the gap (no mesh torque), tau(t) = c t: stuck
    # (stiction) from t = 0 until |tau| = F_s, i.e. t_b = F_s / c (tolerance 1e-9 s);
    # then it slides forward.
    p = TABLE1
    c = 3.0
    res = simulate_events("physical", lambda t, x: c * t, [0.0, 0.0, 0.0, 0.0], 0.6, params=p, friction="stribeck",
                          t_eval=61)
    assert res.mode[0] == dyn.MODE_STUCK
    ev = res.events[0]
    assert ev.guard == "breakaway (|A| = F_s)" and ev.new_mode == 0
    assert abs(ev.t - p.F_s / c) <= 1e-9
    assert np.all(res.x[3, res.t < ev.t] == 0.0) and res.x[3, -1] > 0.0


# --------------------------------------------------------------------------------------
# the paper's closed loop: grid independence and convergence
# --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def paper_controller():
    return fl_feedback(poles=-3.0, r=2.0, params=TABLE1)


@pytest.mark.parametrize("plant, friction", [("hybrid4", None), ("physical", "two-line"), ("physical", "stribeck")])
def test_switch_count_independent_of_output_grid(paper_controller, plant, friction):
    # the solver's steps never see the grid: the event lists must be identical, bit for bit,
    # and the states at the common grid times equal (tolerance 1e-12, interpolation of the
    # same dense output; linspace may round the shared times differently by 1 ulp)
    runs = [simulate_events(plant, paper_controller, PAPER_X0, 10.0, params=TABLE1, friction=friction, t_eval=n)
            for n in (101, 5001)]
    a, b = runs
    assert a.ok and b.ok
    assert a.switch_count == b.switch_count and a.switch_count > 0
    assert a.events == b.events
    np.testing.assert_allclose(a.x, b.x[:, ::50], rtol=0, atol=1e-12)
    if plant == "hybrid4":
        # the FL law cancels the friction jump (tau - F is continuous at omega_m = 0), so
        # the motor crosses omega_m = 0 instead of sticking
        assert not np.any(b.mode & dyn.MODE_STUCK)
        assert "omega_m = 0" in a.guard_counts()
        # rigid teeth with plastic impacts: q never leaves [-alpha_l, alpha_r] (tolerance
        # 1e-9 rad; the nlsys hybrid4, without the reset, drifts to q = -1.77 rad here)
        q = b.x[2] - TABLE1.k_g * b.x[0]
        assert np.all(q <= TABLE1.alpha_r + 1e-9) and np.all(q >= -TABLE1.alpha_l - 1e-9)


def test_physical_two_line_matches_plain_integration_of_state_decided_kernel(paper_controller):
    # independent path: scipy solve_ivp (no events, DOP853, rtol 1e-10) on the state-decided
    # dynamics.physical_rhs.  The physical plant has no reset and here no sliding, so both
    # solve the same ODE; final states agree to 1e-9 (measured 7e-12)
    from scipy.integrate import solve_ivp

    p = TABLE1.vector()
    ref = solve_ivp(lambda t, x: dyn.physical_rhs(x, paper_controller(t, x), p, dyn.FRICTION_TWO_LINE, 0.0),
                    (0.0, 10.0), PAPER_X0, method="DOP853", rtol=1e-10, atol=1e-12)
    res = simulate_events("physical", paper_controller, PAPER_X0, 10.0, params=TABLE1, friction="two-line", t_eval=2)
    np.testing.assert_allclose(res.x[:, -1], ref.y[:, -1], rtol=0, atol=1e-9)


def test_closed_loop_event_times_converge(paper_controller):
    # convergence check: default tolerances vs rtol = 1e-13 (same guards in the same order);
    # event times agree to 1e-8 s (measured 8e-12 s), final state to 1e-9
    kw = dict(friction=None, t_eval=11)
    a = simulate_events("hybrid4", paper_controller, PAPER_X0, 10.0, params=TABLE1, **kw)
    b = simulate_events("hybrid4", paper_controller, PAPER_X0, 10.0, params=TABLE1, rtol=1e-13, atol=1e-15, **kw)
    assert [e.guard for e in a.events] == [e.guard for e in b.events]
    assert np.max(np.abs(a.event_times() - b.event_times())) <= 1e-8
    np.testing.assert_allclose(a.x[:, -1], b.x[:, -1], atol=1e-9)


def test_fl_feedback_is_the_paper_law(pvec):
    # eq. 29 with eq. 31's k = [81, 108, 54, 12], M = 81, through gtsctl.models.fl_law (tolerance 1e-12)
    ctrl = fl_feedback(poles=-3.0, r=2.0, params=TABLE1)
    assert ctrl.k == (81.0, 108.0, 54.0, 12.0) and ctrl.M == 81.0
    x = [2.0, 0.5, 10.0, 1.0]
    z = fl_transform(x, pvec)
    v = 81.0 * 2.0 - (81 * z[0] + 108 * z[1] + 54 * z[2] + 12 * z[3])
    assert ctrl(0.0, x) == pytest.approx(fl_torque(x, v, pvec, math.inf)[0], rel=1e-12)


# --------------------------------------------------------------------------------------
# result object and input checking
# --------------------------------------------------------------------------------------
def test_result_repr_and_plot():
    res = simulate_events("physical", 0.0, [0.0, 0.0, -0.0005, 0.3], 0.01, params=FREE, t_eval=21)
    assert isinstance(res, GtsResponse)
    text = repr(res)
    assert "physical/viscous" in text and f"switch_count = {res.switch_count}" in text
    cplt = res.plot()
    assert cplt.axes.shape == (3, 1)  # the one class's plot: theta_l, tau, mode
    cplt = res.plot(signals=("theta_l", "omega_m", "tau", "mode"))
    assert cplt.axes.shape == (4, 1)
    grey = [ln for ln in cplt.axes[3, 0].get_lines() if ln.get_color() == "0.8"]
    assert len(grey) == res.switch_count  # a line per mode-changing event
    assert res.x.shape == (4, 21) and res.tau.shape == (21,) and res.mode.dtype.kind == "i"


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(plant="linear"), "plant = 'linear'"),
        (dict(friction="coulomb"), "friction = 'coulomb'"),
        (dict(plant="hybrid4", friction="stribeck"), "always uses 'two-line'"),
        (dict(x0=[1.0, 2.0]), "x0 = "),
        (dict(x0=[0.0, 0.0, math.nan, 0.0]), "x0 = "),
        (dict(t_final=-1.0), "t_final = -1.0"),
        (dict(controller=math.inf), "controller = inf"),
        (dict(sliding="slide"), "sliding = 'slide'"),
        (dict(on_chatter="ignore"), "on_chatter = 'ignore'"),
        (dict(t_eval=1), "t_eval = 1"),
        (dict(t_eval=[0.0, 2.0]), "t_eval"),
        (dict(rtol=0.0), "rtol = 0.0"),
        (dict(event_burst=0), "event_burst = 0"),
        (dict(plant="hybrid4", x0=[0.0, 0.0, 0.01, 0.0]), "outside the gap"),
    ],
)
def test_bad_input_is_one_line_error(kwargs, match):
    args = dict(plant="physical", x0=[0.0, 0.0, 0.0, 0.0], t_final=1.0)
    args.update(kwargs)
    plant = args.pop("plant")
    with pytest.raises(GtsctlInputError, match=match) as info:
        simulate_events(plant, params=TABLE1, **args)
    assert "\n" not in str(info.value)


def test_non_finite_controller_output_is_a_numerical_error():
    with pytest.raises(GtsctlNumericalError, match="controller returned"):
        simulate_events("physical", lambda t, x: math.nan, [0.0, 0.0, 0.0, 0.1], 0.1, params=TABLE1)


def test_discontinuity_inside_the_controller_hits_the_evaluation_budget():
    # a speed relay tau = -5 sign(omega_m - 0.2) slides on omega_m = 0.2, a surface that is
    # no guard of the plant (viscous friction): the solver crawls; the budget stops it
    relay = lambda t, x: -5.0 * np.sign(x[3] - 0.2)  # noqa: E731
    with pytest.raises(GtsctlNumericalError, match="solver crawling"):
        simulate_events("physical", relay, [0.0, 0.0, 0.0, 0.0], 1.0, params=TABLE1, friction="viscous", max_nfev=20000)


# --------------------------------------------------------------------------------------
# removable omega_m = 0 crossings (FL closed loop at rest) and the divergence guard
# --------------------------------------------------------------------------------------
def test_removable_jump_criterion(pvec):
    # source: the FL law cancels the two-line jump a1 sign(omega_m) (tests/test_closed_loop.py
    # checks the closed-loop field is continuous), so |a+ - a-| is rounding (~1e-14 rad/s^2)
    # and jump_excess < 0; open loop the jump is the plant's own 2 a1 / B (eq. 18: B is the
    # smooth model's motor inertia, here at q = 0; Table 1: 100 rad/s^2) > 0; an FL law
    # designed with a1 10 % off leaves a jump 2 (0.1 a1) / B = 10 rad/s^2, far above
    # JUMP_RTOL (|a+| + |a-| + 100) ~ 1e-7: not removable (tolerances: rounding, 1e-12
    # relative; 1e-6 for the off case, whose excess subtracts the ~1e-7 threshold).
    from gtsctl.simulation.events import _FrozenPlant

    x = np.array([2.0, 0.0, 2.0 * TABLE1.k_g, 0.0])
    closed = _FrozenPlant("smooth", TABLE1, dyn.FRICTION_TWO_LINE, fl_feedback(r=2.0), "stick")
    assert closed.jump_excess(0.0, x, 0) < 0.0
    open_loop = _FrozenPlant("smooth", TABLE1, dyn.FRICTION_TWO_LINE, 0.0, "stick")
    jump = abs(open_loop.net(0.0, x, 0, 1) - open_loop.net(0.0, x, 0, -1))
    B = dyn.smooth_inertia(dyn.smooth_dead_zone(0.0, pvec.k_r, pvec.k_l, pvec.alpha_r, pvec.alpha_l, pvec.rho), pvec)
    assert jump == pytest.approx(2.0 * TABLE1.a1 / B, rel=1e-12)
    assert open_loop.jump_excess(0.0, x, 0) > 0.0
    off = _FrozenPlant("smooth", TABLE1, dyn.FRICTION_TWO_LINE,
                       fl_feedback(r=2.0, params=TABLE1.replace(a1=1.1 * TABLE1.a1)), "stick")
    assert off.jump_excess(0.0, x, 0) == pytest.approx(0.2 * TABLE1.a1 / B, rel=1e-6)


@pytest.mark.parametrize("plant, x0, r, t_final, ref", [
    # references: the same run at rtol 1e-12 / atol 1e-14 (convergence check; that run
    # needs no removable crossing to finish either).  Tolerance 1e-8 rad: the loose RK45
    # run (rtol 1e-8, the CLI default) is measured 3e-12 (smooth) and 5.6e-10 (hybrid4) off.
    ("smooth", PAPER_X0, 2.0, 30.0, "tight"),
    ("smooth", [0.0, 0.0, 0.0, 0.0], 1.0, 20.0, "tight"),
    ("hybrid4", PAPER_X0, 2.0, 100.0, "tight"),
])
def test_fl_at_rest_crosses_omega_m_zero_without_chattering(plant, x0, r, t_final, ref):
    # Under the FL law the closed-loop field is continuous at omega_m = 0, so near the
    # equilibrium the omega_m = 0 crossings are rounding noise (|omega_m| ~ 1e-12).  With
    # the CLI's solver settings these used to trip the chattering limit (t = 21.6 s,
    # 15.2 s, 34 s); now they are removable: a handful of events, no chattering.
    law = fl_feedback(r=r)
    res = simulate_events(plant, law, x0, t_final, params=TABLE1, method="RK45", rtol=1e-8, atol=1e-10, t_eval=201)
    assert res.ok and res.t_stop == t_final
    assert len(res.event_times("omega_m = 0")) < 10
    tight = simulate_events(plant, law, x0, t_final, params=TABLE1, rtol=1e-12, atol=1e-14, t_eval=201, method="DOP853")
    assert tight.ok
    assert abs(res.x[0, -1] - tight.x[0, -1]) <= 1e-8
    # the FL law drives the smooth model to theta_l = r exactly (eq. 31, steady state);
    # hybrid4 (rigid gap, plastic impacts) rests 1.43e-3 rad short of it: not checked here
    if plant == "smooth":
        assert abs(res.x[0, -1] - r) <= 1e-8


def test_huge_x0_is_rejected_as_input():
    with pytest.raises(GtsctlInputError, match=r"x0 = \[1e\+300.*state limit"):
        simulate_events("smooth", fl_feedback(), [1e300, 0.0, 0.0, 0.0], 1.0, params=TABLE1)
    with pytest.raises(GtsctlInputError, match="state_limit"):
        simulate_events("smooth", 0.0, PAPER_X0, 1.0, params=TABLE1, state_limit=math.inf)


def test_divergence_is_a_numerical_error_without_warnings():
    # omega_m = 9e7 rad/s on the smooth plant (inside the limit 1e8): the FL torque then is huge and
    # DOP853 leaves |x| <= 1e8 (measured: t = 0.44 s); it must stop with a one-line
    # GtsctlNumericalError, not return garbage, and no RuntimeWarning may leak.  (On the smooth
    # plant, where the law is exact, 1e7 is a knife edge of rounding: with numpy 2.4.6 / scipy
    # 1.17.1 that run recovers and ends at r, on main too; 3e7 fails the step.)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # diverged or gave up: which of the two varies between machines with the same numpy/scipy
        # (it diverged on earlier guests; this fresh AMD EPYC guest gives up at the same
        # t = 0.43998 s); both are the reported trouble this test asks for, never a trajectory
        with pytest.raises(GtsctlNumericalError, match="diverged|step size is less than") as info:
            simulate_events("smooth", fl_feedback(), [0.0, 0.0, 0.0, 9e7], 10.0, params=TABLE1, method="DOP853")
    assert "\n" not in str(info.value)
    # Left open (issue 18 notes): RK45 does not diverge on this run (it ends at 2.0035 rad), on both
    # back ends alike (the same omega_m to 1e-6 relative through t = 0.4402 s).  At t = 0.43998 s
    # omega_m swings by 7e6 rad/s in 5 us (about 1.5e12 rad/s^2 under an FL torque of 1e12 N m):
    # DOP853 diverges or gives up there, as does a plain solve_ivp of the loop at rtol 1e-12.  The
    # verdict at such inputs depends on the integrator: the test pins DOP853's.


def test_a_trial_stage_beyond_the_limit_is_no_divergence():
    # hybrid4 from omega_m = 1e7 rad/s used to be the second case above: DOP853 'diverged' while RK45
    # ended at theta_l(10) = 14.29 rad.  It was a trial stage of a step solve_ivp would have rejected,
    # called a divergence by the scipy back end (found by tests/test_properties.py, issue 22); now
    # such a stage rejects the step.  Reference: the compiled RK45 (another integrator); bound 1e-6
    # rad (rtol 1e-10 on states up to 1e7 rad/s at t = 0; measured 1.2e-7)
    import warnings

    x0 = [0.0, 0.0, 0.0, 1e7]
    ref = simulate_events("hybrid4", fl_feedback(), x0, 10.0, params=TABLE1, method="RK45", backend="numba")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = simulate_events("hybrid4", fl_feedback(), x0, 10.0, params=TABLE1, method="DOP853", backend="scipy")
    assert got.switch_count == ref.switch_count == 5
    assert abs(got.x[0, -1] - ref.x[0, -1]) <= 1e-6 and got.ok


# --------------------------------------------------------------------------------------
# q and T_mesh recorded by the engine == the python-control plant's own output function
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("plant, friction", [("smooth", None), ("hybrid4", None), ("physical", "viscous"),
                                             ("physical", "stribeck"), ("physical", "two-line")])
@pytest.mark.parametrize("control, method", [("fl", "RK45"), (0.5, "RK45"), (-0.3, "RK45"), ("fl", "DOP853")])
def test_recorded_q_and_T_mesh_match_the_plant_output_function(plant, friction, control, method):
    # independent implementation: gtsctl.systems.plants (the NonlinearIOSystem's outfcn, the
    # state-decided kernels dynamics.*_out) at every sample; tolerance 1e-12 (same arithmetic).
    # The rigid hybrid4 contact sits at q = flank up to rounding (|q - flank| < 1e-12 checked), where
    # the state-decided rule decides by the sign of q - flank: the plant is asked on the flank itself
    # (T in contact does not depend on q).  A pair held at rest in contact carries T = 0 (load
    # equation J_l w_l' = k_g T - c_l w_l with w_l = w_l' = 0), which the state-decided plant,
    # without stiction, does not know: checked against that closed form instead.
    from gtsctl.systems.plants import make_plant

    p = TABLE1
    law = fl_feedback(-3, 2.0, params=p) if control == "fl" else control
    res = simulate_events(plant, law, PAPER_X0, 10.0, params=p, friction=friction, t_eval=1001, method=method)  # numba; scipy
    assert res.q.shape == res.T_mesh.shape == res.t.shape
    sysp = make_plant(plant, p, **({"friction": friction} if friction else {}))
    labels = list(sysp.output_labels)
    X = res.x[:4].copy()
    contact = (res.mode & dyn.MODE_CONTACT) != 0
    held = contact & ((res.mode & dyn.MODE_STUCK) != 0)
    if plant == "hybrid4":
        flank = np.where(res.q > 0.0, p.alpha_r, -p.alpha_l)
        assert np.all(np.abs(res.q - flank)[contact] < 1e-12)
        X[2] = np.where(contact, p.k_g * X[0] + flank + np.sign(flank) * 1e-12, X[2])  # just on the flank
        assert np.all(res.T_mesh[~contact] == 0.0)  # backlash: nothing through the mesh
        assert np.all(res.T_mesh[held] == 0.0) and np.all(res.x[1][held] == 0.0)
    Y = np.array([sysp.output(t, x, [tau]) for t, x, tau in zip(res.t, X.T, res.tau)]).T
    free = ~held if plant == "hybrid4" else np.ones(res.t.size, bool)
    np.testing.assert_allclose(res.T_mesh[free], Y[labels.index("T_mesh")][free], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res.q, res.x[2] - p.k_g * res.x[0], rtol=0, atol=1e-12)
    assert np.any(res.T_mesh != 0.0)  # the comparison is not vacuous
    df = res.to_pandas()
    assert np.array_equal(df["T_mesh"].to_numpy(), res.T_mesh) and np.array_equal(df["q"].to_numpy(), res.q)


def test_the_default_integrator_is_the_compiled_one_where_it_can_run():
    """method=None: the compiled RK45 for a kernel controller with numba installed, scipy's
    DOP853 for a Python callback or backend='scipy'; an explicit method is kept.  The two
    agree on the paper hybrid4 run to the engine-agreement bound (1e-7 rad final state,
    tests/test_engine_agreement.py)."""
    from gtsctl.simulation.compile import numba_available

    law = fl_feedback(r=2.0)
    default = simulate_events("hybrid4", law, [2, 0.5, 10, 1], 10.0, t_eval=3)
    assert default.backend == ("numba" if numba_available() else "scipy")
    scipy = simulate_events("hybrid4", law, [2, 0.5, 10, 1], 10.0, t_eval=3, backend="scipy")
    explicit = simulate_events("hybrid4", law, [2, 0.5, 10, 1], 10.0, t_eval=3, method="DOP853")
    assert scipy.backend == explicit.backend == "scipy"
    np.testing.assert_array_equal(scipy.x, explicit.x)  # both DOP853 on scipy
    assert default.switch_count == scipy.switch_count
    np.testing.assert_allclose(default.x[:, -1], scipy.x[:, -1], rtol=0, atol=1e-7)
    callback = simulate_events("physical", lambda t, x: 0.1, [0.0, 0.0, 0.0, 0.0], 0.01, t_eval=3)
    assert callback.backend == "scipy"
    with pytest.raises(TypeError, match="method"):
        simulate_events("hybrid4", law, [2, 0.5, 10, 1], 0.1, method=45)

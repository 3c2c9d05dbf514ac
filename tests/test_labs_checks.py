"""The labs' self-checking exercises: each accepts the right answer and rejects wrong ones.

Right answers are worked out here by hand (the arithmetic is in the comments), not taken
from the check functions or the library.
"""

import math

import pytest

from gtsctl.labs import checks as C


def _verdicts(right, wrongs, check, **kw):
    assert check(right, **kw).ok, check(right, **kw)
    for wrong in wrongs:
        res = check(wrong, **kw)
        assert not res.ok, (wrong, res)
        assert res.hint, "a wrong answer gets a hint"


def test_dead_zone():
    # q = 0.011 > alpha_r = 0.001: k_r (q - alpha_r) = 0.3 * 0.010 = 0.003 N m (eq. 2)
    _verdicts(0.003, [0.0033, 0.0, None, "x", float("nan")], C.check_dead_zone, q=0.011)
    # in the gap: 0; left flank q = -0.012: k_l (q + alpha_l) = 0.2 * (-0.010) = -0.002
    _verdicts(0.0, [0.001], C.check_dead_zone, q=0.0)
    _verdicts(-0.002, [0.002, -0.0024], C.check_dead_zone, q=-0.012)


def test_smooth_kink_error():
    # eq. 12 at q = alpha_r, rho = 20: (ln 2 - ln(1 + e^{-20 * 0.2 * 0.003}))/20
    right = (math.log(2.0) - math.log(1.0 + math.exp(-0.012))) / 20.0  # = 2.99e-4 N m
    _verdicts(right, [math.log(2.0) / 20.0, 0.0, -right], C.check_smooth_kink_error, rho=20.0)


def test_switching_speed():
    # (1.5 - 0.5567)/(0.1 + 2.2) = 0.9433/2.3 = 0.410130 rad/s
    _verdicts(0.41013, [-0.41013, 0.9433, 0.45], C.check_switching_speed)


def test_breakaway_torque():
    # erratum E1: breakaway at F_s = 1.5 N m (not F_c = 0.5567)
    _verdicts(1.5, [0.5567, 3.0], C.check_breakaway_torque)


def test_relative_degree():
    _verdicts(4, [3, 2, 4.5, True, None, "four"], C.check_relative_degree)


def test_gains():
    # (s+1)(s+2)(s+3)(s+4) = s^4 + 10 s^3 + 35 s^2 + 50 s + 24 (multiplied out by hand)
    poles = [-1, -2, -3, -4]
    assert C.check_gains([24, 50, 35, 10], 24, poles=poles).ok
    for k, M in [([10, 35, 50, 24], 24), ([24, 50, 35, 10], 1.0), ([24, 50, 35], 24), (None, None),
                 ([24, 50, 35, 11], 24)]:
        res = C.check_gains(k, M, poles=poles)
        assert not res.ok and res.hint, (k, M, res)
    # (s+3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81, the paper's eq. 31
    assert C.check_gains([81, 108, 54, 12], 81, poles=-3).ok


def test_place_repeated():
    # scipy's place_poles rejects a pole repeated more than rank(B) = 1 times
    _verdicts(False, [True, "no", None], C.check_place_repeated)


def test_settling_ratio():
    _verdicts(0.5, [2.0, 0.25], C.check_settling_ratio)


def test_impact_speed():
    # (0.01 * 2 + 0.5 * 0.1 / 5) / (0.01 + 0.5 / 25) = (0.02 + 0.01) / 0.03 = 1.0 rad/s
    _verdicts(1.0, [2.0, 0.5, 0.02 / 0.03], C.check_impact_speed, omega_l=0.1, omega_m=2.0)


def test_exact_switch_count():
    _verdicts("events", ["fixed", "ivp", None], C.check_exact_switch_count)


def test_gap_eigenvalues():
    # -c_l/J_l = -0.12/0.5 = -0.24, -c_m/J_m = -0.1/0.01 = -10
    _verdicts([-10.0, -0.24, 0.0, 0.0], [[-10.0, -0.24, 0.0], [-0.1, -0.24, 0.0, 0.0], [1j, -1j, 0, 0], None],
              C.check_gap_eigenvalues)


def test_gap_eigenvalues_of_the_library_linearization():
    from gtsctl.linearization.gap_contact import gap_vs_contact

    assert C.check_gap_eigenvalues(gap_vs_contact("physical").gap.eigenvalues).ok


def test_contact_frequency():
    # sqrt(0.3 * (1/0.01 + 25/0.5)) = sqrt(0.3 * 150) = sqrt(45) = 6.7082 rad/s
    _verdicts(math.sqrt(45.0), [math.sqrt(30.0), 45.0, 4.856], C.check_contact_frequency)


def test_dead_zone_df():
    # delta/A = 0.25: 1 - (2/pi)(asin 0.25 + 0.25 sqrt(0.9375)) = 1 - 0.63662 (0.25268 + 0.24206)
    # = 0.68504, times k = 0.3 -> 0.205512
    _verdicts(0.205512, [0.3, 0.0, 0.2], C.check_dead_zone_df, A=0.1, delta=0.025, k=0.3)
    _verdicts(0.0, [0.1], C.check_dead_zone_df, A=0.02, delta=0.025, k=0.3)


def test_dead_zone_df_agrees_with_the_library():
    from gtsctl.limit_cycles.describing import DeadZoneDF

    N = DeadZoneDF(0.3, 0.025).describing_function(0.1)
    assert C.check_dead_zone_df(N, A=0.1, delta=0.025, k=0.3).ok


def test_gains_code_task():
    # right: numpy's np.poly (an independent implementation of prod(s - p_i)); k = [c0, c1, c2, c3],
    # M = c0 as in test_gains' hand arithmetic for poles -1..-4 (24, 50, 35, 10)
    import numpy as np

    def by_poly(poles):
        c = np.poly(poles).real
        return c[:0:-1], c[-1]

    assert C.check_gains_code(by_poly).ok, C.check_gains_code(by_poly)
    assert np.allclose(by_poly([-1, -2, -3, -4])[0], [24, 50, 35, 10])

    def by_place(poles):  # python-control refuses four poles at -3 on a single input
        import control as ct

        A, B = np.diag([1.0, 1.0, 1.0], 1), np.array([[0.0], [0.0], [0.0], [1.0]])
        K = ct.place(A, B, poles)
        return K.ravel(), K[0, 0]

    res = C.check_gains_code(by_place)
    assert not res.ok and res.message.startswith("poles (-3, -3, -3, -3) raised"), res
    wrongs = {
        "reversed": (lambda p: (by_poly(p)[0][::-1], by_poly(p)[1]), "does not place the poles"),
        "M wrong": (lambda p: (by_poly(p)[0], 1.0), "M = 1.0 is not"),
        "not done": (lambda p: (None, None), "returns None"),
        "one thing": (lambda p: by_poly(p)[0], "return two things"),
        "called": ((np.zeros(4), 0.0), "not a function"),
    }
    for name, (func, said) in wrongs.items():
        res = C.check_gains_code(func)
        assert not res.ok and said in res.message and res.hint, (name, res)


def test_df_quadrature_code_task():
    # right: the library's own quadrature of the Fourier integral (an independent implementation
    # of the same N(A), numeric_describing_function), and the textbook closed form written here
    import numpy as np

    from gtsctl.limit_cycles.describing import DeadZoneDF, numeric_describing_function

    def by_library(A, delta, k):
        return numeric_describing_function(DeadZoneDF(k, delta), A)[0]  # (gain, mean output)

    def closed(A, delta, k):  # Gelb and Vander Velde, N = 0 inside the gap
        d = delta / A
        return 0.0 if d >= 1 else k * (1 - 2 / math.pi * (math.asin(d) + d * math.sqrt(1 - d * d)))

    def coarse(A, delta, k):  # a rectangle rule on 12 points: too coarse near the gap's edge
        psi = np.linspace(0, 2 * np.pi, 12, endpoint=False)
        q = A * np.sin(psi)
        dz = np.where(q > delta, k * (q - delta), np.where(q < -delta, k * (q + delta), 0.0))
        return 2 * np.mean(dz * np.sin(psi)) / A

    assert C.check_df_quadrature(closed).ok, C.check_df_quadrature(closed)
    res = C.check_df_quadrature(by_library)
    assert res.ok, res
    wrongs = {
        "slope only": (lambda A, delta, k: k, "N(A = 0.02)"),
        "no 1/pi": (lambda A, delta, k: math.pi * closed(A, delta, k), "N(A = 0.03)"),
        "coarse": (coarse, "is off by more than 0.5 %"),
        "not done": (lambda A, delta, k: None, "returns None"),
        "raises": (lambda A, delta, k: 1 / 0, "raised ZeroDivisionError"),
        "an array": (lambda A, delta, k: np.zeros(3), "shape (3,)"),
        "called": (0.2, "not a function"),
    }
    for name, (func, said) in wrongs.items():
        res = C.check_df_quadrature(func)
        assert not res.ok and said in res.message and res.hint, (name, res)


def test_cycle_exists():
    _verdicts(True, [False, "yes"], C.check_cycle_exists, simulated_amplitude=0.07)
    _verdicts(False, [True], C.check_cycle_exists, simulated_amplitude=None)


def test_df_fails():
    _verdicts("stribeck", ["viscous", None], C.check_df_fails)


def test_compensation_jump():
    # 2 a1 = 3 N m
    _verdicts(3.0, [1.5, 0.0, -3.0], C.check_compensation_jump)


def test_compensation_jump_matches_the_law():
    """The law itself jumps by 2 a1 across omega_m = 0 (the check's premise)."""
    import numpy as np

    from gtsctl.models.fl_law import fl_torque
    from gtsctl.params import TABLE1

    p = TABLE1.vector()
    x = np.array([1.9, 0.0, 9.5, 0.0])
    lo, _ = fl_torque(np.array([1.9, 0.0, 9.5, -1e-12]), 0.3, p, np.inf)
    hi, _ = fl_torque(np.array([1.9, 0.0, 9.5, 1e-12]), 0.3, p, np.inf)
    assert x[3] == 0.0
    assert C.check_compensation_jump(hi - lo).ok
    assert hi - lo == pytest.approx(3.0, rel=1e-6)


def test_zero_error_plant():
    _verdicts("smooth", ["hybrid4", "physical"], C.check_zero_error_plant)


def test_result_prints_one_line_with_hint():
    bad = C.check_switching_speed(1.0)
    assert repr(bad).startswith("not yet:") and "Hint:" in repr(bad)
    assert "not yet" in bad._repr_html_()
    good = C.check_switching_speed(0.41013)
    assert repr(good).startswith("right:") and "Hint" not in repr(good)


# ---- issue 19: checks that teach -----------------------------------------------------------
def test_three_significant_figures_pass():
    # the DF of test_dead_zone_df, 0.205512, rounded by hand to 3 figures
    assert C.check_dead_zone_df(0.206, A=0.1, delta=0.025, k=0.3).ok
    # sqrt(45) = 6.7082 -> 6.71; 0.41013 -> 0.410; (0.02 + 0.01)/0.03 = 1 -> 1.00
    assert C.check_contact_frequency(6.71).ok
    assert C.check_switching_speed(0.410).ok
    assert C.check_impact_speed(1.00, omega_l=0.1, omega_m=2.0).ok
    # 2.99e-4 N m (test_smooth_kink_error) to 3 figures
    assert C.check_smooth_kink_error(2.99e-4, rho=20.0).ok
    # a value 1 % off is still not right
    assert not C.check_dead_zone_df(0.205512 * 1.01, A=0.1, delta=0.025, k=0.3).ok


def test_messages_state_the_tolerance():
    msg = C.check_dead_zone(0.1, q=0.011).message
    assert "off by more than 0.5 %" in msg, msg
    assert "0%" not in msg


@pytest.mark.parametrize("check, wrong, form", [
    (C.check_place_repeated, "False", "True or False"),
    (C.check_cycle_exists, 0, "True or False"),
    (C.check_exact_switch_count, 0, "'events' or 'ivp'"),
    (C.check_exact_switch_count, "fixed", "'events' or 'ivp'"),
    (C.check_df_fails, "coulomb", "'viscous' or 'stribeck'"),
    (C.check_zero_error_plant, "rigid", "'smooth' or 'hybrid4' or 'physical'"),
    (C.check_switching_speed, "0.41", "a number"),
    (C.check_switching_speed, True, "a number"),
])
def test_a_wrong_form_names_the_accepted_one(check, wrong, form):
    res = check(wrong)
    assert not res.ok and form in res.message, res


def test_word_answers_in_other_spellings():
    assert C.check_exact_switch_count("event driven").ok
    assert C.check_exact_switch_count("Event-driven").ok
    assert C.check_zero_error_plant("smooth model").ok
    assert C.check_df_fails("Stribeck friction").ok
    assert not C.check_zero_error_plant("model").ok


def test_exercises_tell_apart_what_table1_makes_equal():
    from gtsctl.params import TABLE1

    # v_sw of other lines: (1.2 - 0.5)/(0.12 + 1.5) = 0.7/1.62 = 0.43210 rad/s, not v_s = 0.41013
    lines = TABLE1.replace(a1=1.2, b1=-1.5, a2=0.5, b2=0.12)
    assert C.check_switching_speed(0.4321, params=lines).ok
    assert not C.check_switching_speed(0.41013, params=lines).ok
    # breakaway is F_s (eq. 3, E1), not the line's a1: with F_s = 1.8, a1 = 1.5 fails
    stick = TABLE1.replace(F_s=1.8)
    assert C.check_breakaway_torque(1.8, params=stick).ok
    assert not C.check_breakaway_torque(1.5, params=stick).ok
    # the jump is 2 a1 = 2.4 with a1 = 1.2, not 2 F_s = 3
    comp = TABLE1.replace(a1=1.2)
    assert C.check_compensation_jump(2.4, params=comp).ok
    assert not C.check_compensation_jump(3.0, params=comp).ok


def test_cycle_exists_simulates_the_loop_itself():
    import gtsctl

    # the viscous loop of lab 5 oscillates (simulate_pid_loop, 200 s: A = 0.0715 rad, omega = 2.83 rad/s)
    sym = gtsctl.TABLE1.replace(alpha_r=0.025, alpha_l=0.025, k_r=0.3, k_l=0.3)
    loop = gtsctl.PIDLoop(sym, gtsctl.PIDGains(kp=1.0, ki=0.2, kd=0.02), r=1.0)
    assert C.check_cycle_exists(True, loop=loop).ok
    assert not C.check_cycle_exists(False, loop=loop).ok


def test_html_links_the_errata():
    # issue 19 item 5: an erratum code a student reads links to docs/errata.md
    html = C.check_switching_speed(-1.0)._repr_html_()
    assert '<a href="../docs/errata.md">erratum E5</a>' in html


def _eq1(t, x, u, p):
    """Eq. 1 with viscous motor friction, as a learner writes it (the library's dead zone)."""
    from gtsctl.models.backlash import dead_zone

    T = dead_zone(x[2] - p["k_g"] * x[0], p["k_r"], p["k_l"], p["alpha_r"], p["alpha_l"])
    return [x[1], (p["k_g"] * T - p["c_l"] * x[1]) / p["J_l"], x[3], (u[0] - T - p["c_m"] * x[3]) / p["J_m"]]


def _nlsys(f, **kw):
    import control as ct

    from gtsctl.params import TABLE1

    options = dict(states=["theta_l", "omega_l", "theta_m", "omega_m"], inputs=["tau"], params=TABLE1.to_dict())
    options.update(kw)
    return ct.nlsys(f, None, **options)


def test_update_code_task():
    import numpy as np

    import gtsctl

    # the check's eq. 1 is the library's physical plant (an independent implementation) at its states
    for p in (gtsctl.TABLE1, C.OTHER_GEARBOX):
        lib = gtsctl.physical_plant(p, friction="viscous")
        for x, tau in C.UPDATE_CASES:
            assert np.allclose(C._eq1_by_hand(x, tau, p), lib.dynamics(0.0, x, [tau]), rtol=1e-12, atol=1e-12)
    # the cases cover the gap and both flanks (q = theta_m - k_g theta_l, Table 1)
    qs = [x[2] - 5.0 * x[0] for x, _ in C.UPDATE_CASES]
    assert min(qs) < -0.002 and max(qs) > 0.001 and any(-0.002 < q < 0.001 for q in qs)
    assert C.check_update_code(_eq1, _nlsys(_eq1)).ok, C.check_update_code(_eq1, _nlsys(_eq1))

    def typed_in(t, x, u, p):  # Table 1's numbers typed in: right for Table 1 only
        return _eq1(t, x, u, gtsctl.TABLE1.to_dict())

    def no_gear(t, x, u, p):  # the load feels T, not k_g T
        d = _eq1(t, x, u, p)
        return [d[0], d[1] / p["k_g"], d[2], d[3]]

    wrongs = {
        "typed in": (typed_in, _nlsys(typed_in), "another gearbox"),
        "no gear": (no_gear, _nlsys(no_gear), "omega_l' ="),
        "sign": ((lambda t, x, u, p: [-v for v in _eq1(t, x, u, p)]), None, "the system is None"),
        "not done": ((f := lambda t, x, u, p: None), _nlsys(f), "returns None"),
        "not numbers": ((h := lambda t, x, u, p: "dx"), _nlsys(h), "not 4 numbers"),
        "shape": ((g := lambda t, x, u, p: _eq1(t, x, u, p)[:3]), _nlsys(g), "shape (3,)"),
        "no params": (_eq1, _nlsys(_eq1, params={}), "KeyError"),
        "names": (_eq1, _nlsys(_eq1, states=4), "name them"),
        "other function": (no_gear, _nlsys(_eq1), "not built from your update function"),
        "called": (None, _nlsys(_eq1), "not a function"),
    }
    for name, (func, sys, said) in wrongs.items():
        res = C.check_update_code(func, sys)
        assert not res.ok and said in res.message and res.hint, (name, res)
    # the message names the state and the learner's value, not the expected one (-0.12 rad/s^2 = -c_l omega_l/J_l)
    res = C.check_update_code(no_gear, _nlsys(no_gear))
    assert res.message == "at x = (1, 0.5, 5.0005, 2), tau = 1 N m (Table 1): omega_l' = -0.024 is off.", res


def test_impact_code_task():
    from gtsctl.models.dynamics import hybrid4_impact

    def library(x, p):  # the library's reset map: an independent implementation
        return hybrid4_impact(x, p.vector())

    def by_hand(x, p):  # (J_m w_m + J_l w_l/k_g)/(J_m + J_l/k_g^2), lab 3's hand formula
        w = (p.J_m * x[3] + p.J_l * x[1] / p.k_g) / (p.J_m + p.J_l / p.k_g ** 2)
        return x[0], w / p.k_g, x[2], w

    assert C.check_impact_code(library).ok and C.check_impact_code(by_hand).ok, C.check_impact_code(by_hand)

    def no_ratio(x, p):  # momentum without the gear ratio
        w = (p.J_m * x[3] + p.J_l * x[1]) / (p.J_m + p.J_l)
        return x[0], w / p.k_g, x[2], w

    def table1_ratio(x, p):  # k_g = 5 typed in: wrong for the case with k_g = 4
        w = (p.J_m * x[3] + p.J_l * x[1] / 5) / (p.J_m + p.J_l / 25)
        return x[0], w / p.k_g, x[2], w

    wrongs = {
        "no ratio": (no_ratio, "omega_m = "),
        "typed in": (table1_ratio, "k_g = 4"),
        "angles": (lambda x, p: (0.0,) + tuple(by_hand(x, p)[1:]), "theta_l changed"),
        "apart": (lambda x, p: (x[0], x[3], x[2], x[3]), "must be k_g omega_l"),
        "not done": (lambda x, p: None, "returns None"),
        "shape": (lambda x, p: by_hand(x, p)[1:], "shape (3,)"),
        "raises": (lambda x, p: p["J_m"], "raised TypeError"),
        "called": (by_hand((0, 0, 0, 1.0), C.TABLE1), "not a function"),
    }
    for name, (func, said) in wrongs.items():
        res = C.check_impact_code(func)
        assert not res.ok and said in res.message and res.hint, (name, res)


def _central(sys, x0, tau0, h=1e-6):
    import numpy as np

    f = lambda x, tau: np.asarray(sys.dynamics(0.0, x, [tau]))  # noqa: E731
    E = np.eye(4)
    A = np.column_stack([(f(x0 + h * E[j], tau0) - f(x0 - h * E[j], tau0)) / (2 * h) for j in range(4)])
    return A, ((f(x0, tau0 + h) - f(x0, tau0 - h)) / (2 * h)).reshape(4, 1)


def test_jacobian_code_task():
    import numpy as np

    import gtsctl

    # the hand Jacobians agree with the library's linearization (analytic, an independent implementation)
    for x, tau, p in C.JACOBIAN_CASES:
        lin = gtsctl.linearize("physical", list(x), tau, params=p)
        A, B = C._jacobian_by_hand(x, p)
        assert np.allclose(lin.A, A, rtol=1e-9, atol=1e-12) and np.allclose(np.ravel(lin.B), B, rtol=1e-9)
    assert C.check_jacobian_code(_central).ok, C.check_jacobian_code(_central)
    # a forward difference and python-control's own linearize pass too
    forward = lambda sys, x0, tau0: tuple(  # noqa: E731
        np.column_stack([(np.asarray(sys.dynamics(0, x0 + 1e-7 * e, [tau0])) - np.asarray(sys.dynamics(0, x0, [tau0])))
                         / 1e-7 for e in basis]) for basis in (np.eye(4),)) + (
        ((np.asarray(sys.dynamics(0, x0, [tau0 + 1e-7])) - np.asarray(sys.dynamics(0, x0, [tau0]))) / 1e-7),)
    assert C.check_jacobian_code(forward).ok, C.check_jacobian_code(forward)
    assert C.check_jacobian_code(lambda sys, x0, tau0: (sys.linearize(x0, [tau0]).A, sys.linearize(x0, [tau0]).B)).ok

    wrongs = {
        "transposed": (lambda s, x, u: (_central(s, x, u)[0].T, _central(s, x, u)[1]), "A[0, 1] (row theta_l', column omega_l) = 0 is off"),
        "step too big": (lambda s, x, u: _central(s, x, u, h=0.01), "(Table 1)"),  # straddles the gap's corners at q = 0
        "B wrong": (lambda s, x, u: (_central(s, x, u)[0], 2 * _central(s, x, u)[1]), "B[3]"),
        "B shape": (lambda s, x, u: (_central(s, x, u)[0], np.zeros(3)), "B has shape (3,)"),
        "not done": (lambda s, x, u: (None, None), "returns None"),
        "one thing": (lambda s, x, u: _central(s, x, u)[0], "return two arrays"),
        "called": (np.eye(4), "not a function"),
    }
    for name, (func, said) in wrongs.items():
        res = C.check_jacobian_code(func)
        assert not res.ok and said in res.message and res.hint, (name, res)


def test_sweep_code_task():
    import numpy as np

    import gtsctl

    def sweep(errors):  # run_batch, as the lab asks: another path than the check's per-plant simulate()
        loop = gtsctl.FastClosedLoop("physical", friction="stribeck")
        plants = [gtsctl.TABLE1.replace(J_l=0.5 * (1 + e / 100)) for e in errors]
        batch = gtsctl.run_batch(loop, params=plants)
        return batch.r - batch.theta_l[:, -1]

    assert C.check_sweep_code(sweep).ok, C.check_sweep_code(sweep)
    right = np.asarray(sweep(C.SWEEP_ERRORS))
    # lab 6: the physical plant with Stribeck friction stops 0.1 rad or more off r (docs/robustness.md: 0.11-0.15 rad
    # at 20 s); the errors differ with J_l, so a sweep that ignores them fails
    assert np.all(np.abs(right) > 0.05) and np.ptp(right) > 1e-3

    def matched(errors):  # the law redesigned per plant: not the robustness question
        plants = [gtsctl.TABLE1.replace(J_l=0.5 * (1 + e / 100)) for e in errors]
        batch = gtsctl.run_batch(gtsctl.FastClosedLoop("physical", friction="stribeck"), params=plants, design="matched")
        return batch.r - batch.theta_l[:, -1]

    wrongs = {
        "sign": (lambda e: -sweep(e), "the sign"),
        "matched": (matched, "at J_l error -20 %"),
        "no plants": (lambda e: np.full(len(e), right[1]), "at J_l error -20 %"),
        "count": (lambda e: sweep(e)[:2], "2 values for 4 errors"),
        "not done": (lambda e: None, "returns None"),
        "raises": (lambda e: gtsctl.run_batch(None), "raised"),
        "called": (right, "not a function"),
    }
    for name, (func, said) in wrongs.items():
        res = C.check_sweep_code(func)
        assert not res.ok and said in res.message and res.hint, (name, res)

"""A measured torque record as the input (issue 20, item 1): gtsctl.simulation.tabulated.

References: the closed form of a linear ODE (the physical plant held on its right flank with
viscous friction is linear: x' = A x + B tau + e), exact per sample interval by the matrix
exponential of the system augmented with the input's own dynamics (tau' = 0 for the hold,
tau'' = 0 for the line); the scipy back end (DOP853, scipy's event location: the independent
implementation); the chatter rule's window counted by hand.
"""

import numpy as np
import pytest
from scipy.linalg import expm

from gtsctl.errors import GtsctlInputError
from gtsctl.params import TABLE1
from gtsctl.simulation.batch import run_batch
from gtsctl.simulation.events import simulate_events
from gtsctl.simulation.fastpath import FastClosedLoop
from gtsctl.simulation.tabulated import TabulatedInput

pytest.importorskip("numba")

P = TABLE1
X0_CONTACT = [0.0, 0.0, 0.011, 0.0]  # q = 0.011 rad > alpha_r: on the right flank


def _contact_matrices(p):
    """x' = A x + B tau + e on the right branch, T = k_r (theta_m - k_g theta_l - alpha_r), viscous c_m (eq. 1)."""
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-p.k_g ** 2 * p.k_r / p.J_l, -p.c_l / p.J_l, p.k_g * p.k_r / p.J_l, 0.0],
                  [0.0, 0.0, 0.0, 1.0],
                  [p.k_g * p.k_r / p.J_m, 0.0, -p.k_r / p.J_m, -p.c_m / p.J_m]])
    B = np.array([0.0, 0.0, 0.0, 1.0 / p.J_m])
    e = np.array([0.0, -p.k_g * p.k_r * p.alpha_r / p.J_l, 0.0, p.k_r * p.alpha_r / p.J_m])
    return A, B, e


def _closed_form(inp, x0, t_out, p):
    """The exact solution at t_out (sample instants): z = [x, 1, tau, slope], z' = M z per interval."""
    A, B, e = _contact_matrices(p)
    M = np.zeros((7, 7))
    M[:4, :4], M[:4, 4], M[:4, 5] = A, e, B
    M[5, 6] = 1.0  # tau' = slope (0 for the hold)
    s = inp.slopes
    x = np.asarray(x0, dtype=float)
    out = [x.copy()]
    for k in range(len(t_out) - 1):
        z = np.concatenate([x, [1.0, inp.tau[k], s[k]]])
        x = (expm(M * (t_out[k + 1] - t_out[k])) @ z)[:4]
        out.append(x.copy())
    return np.array(out).T


def _steps(n, dt, seed=3):
    """A piecewise-constant torque record in [0.2, 1.2] N m: the motor keeps the right flank loaded."""
    rng = np.random.default_rng(seed)
    return np.arange(n) * dt, 0.2 + rng.random(n)


@pytest.mark.parametrize("hold", ["zoh", "linear"])
def test_record_on_the_flank_is_the_matrix_exponential(hold):
    t, tau = _steps(201, 1e-3)
    inp = TabulatedInput(t, tau, hold=hold)
    res = simulate_events("physical", inp, X0_CONTACT, t[-1], params=P, friction="viscous", t_eval=t, backend="numba")
    assert res.backend == "numba" and res.ok
    assert np.min(res.q) > P.alpha_r  # stayed on the flank: the linear closed form applies throughout
    ref = _closed_form(inp, X0_CONTACT, t, P)
    # rtol 1e-10 / atol 1e-12 integration over 200 knots: bound 1e-9 (the states are O(0.01..1))
    np.testing.assert_allclose(res.x, ref, rtol=0, atol=1e-9)
    assert res.events == ()  # sample instants that change nothing public are not listed


def test_sample_instants_are_knots():
    t, tau = _steps(51, 2e-3)
    res = simulate_events("physical", TabulatedInput(t, tau), X0_CONTACT, t[-1], params=P, friction="viscous",
                          backend="numba")
    assert np.all(np.isin(t[1:], res.knots))  # every sample instant ends a step exactly


def test_a_knot_costs_a_shortened_step_not_a_root_search():
    # a 1 kHz record of a constant torque against the constant-torque controller, on the flank:
    # the same answer (to the integrators' 1e-10), and each of the 100 sample instants costs at
    # most one shortened step and the restart's field evaluation (6 + 1 evaluations; located as
    # a root and refined along the flow it cost about 13 more)
    t = np.linspace(0.0, 0.1, 101)
    inp = TabulatedInput(t, np.full(t.size, 0.4))
    knots = simulate_events("physical", inp, X0_CONTACT, 0.1, params=P, friction="viscous", t_eval=t, backend="numba")
    plain = simulate_events("physical", 0.4, X0_CONTACT, 0.1, params=P, friction="viscous", t_eval=t, backend="numba")
    assert np.max(np.abs(knots.states - plain.states)) < 1e-9
    assert knots.nfev <= plain.nfev + 7 * (t.size - 1), (knots.nfev, plain.nfev)


def test_stuck_motor_breaks_away_at_the_sample_instant():
    # Stribeck stiction, motor at rest in the gap: 0 N m, then 3 N m > F_s = 1.5 N m from t = 0.05 s.
    t = np.array([0.0, 0.05])
    res = simulate_events("physical", TabulatedInput(t, [0.0, 3.0]), [0.0, 0.0, 0.0, 0.0], 0.06, params=P,
                          friction="stribeck", t_eval=[0.0, 0.05, 0.06], backend="numba")
    assert res.events[0].guard == "sample instant (tabulated input)" and res.events[0].t == 0.05
    assert res.x[3, 1] == 0.0 and res.x[3, 2] > 0.0  # stuck until 0.05 s, moving after


CASES = [("smooth", None), ("hybrid4", None), ("physical", "viscous"), ("physical", "stribeck"),
         ("physical", "two-line")]


@pytest.mark.parametrize("plant, friction", CASES)
@pytest.mark.parametrize("hold", ["zoh", "linear"])
def test_compiled_and_scipy_back_ends_agree(plant, friction, hold):
    # a 1 kHz record that crosses the gap both ways and sticks (3 N m > F_s, a1)
    t = np.arange(301) * 1e-3
    inp = TabulatedInput(t, 3.0 * np.sin(2 * np.pi * 10.0 * t), hold=hold)
    kw = dict(friction=friction, t_eval=t[::10])
    a = simulate_events(plant, inp, [0.0, 0.0, 0.0, 0.0], 0.3, params=P, backend="numba", **kw)
    b = simulate_events(plant, inp, [0.0, 0.0, 0.0, 0.0], 0.3, params=P, backend="scipy", method="DOP853", **kw)
    assert a.ok and b.ok and a.switch_count == b.switch_count and a.switch_count > 0
    assert [(e.old_mode, e.new_mode, e.guard) for e in a.events] == [(e.old_mode, e.new_mode, e.guard) for e in b.events]
    # the bounds of tests/test_engine_agreement.py (integration error at rtol 1e-10)
    assert np.max(np.abs(a.event_times() - b.event_times())) <= 1e-8
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-7)


def test_a_2khz_record_is_not_chattering():
    # 2000 sample events/s against the default rule of 50 per 50 ms: the limits make room for them
    t = np.arange(401) * 5e-4
    inp = TabulatedInput(t, 3.0 * np.sin(2 * np.pi * 10.0 * t))
    assert inp.event_limits(1000.0, 50) == (3020.0, 151)  # 50 + (0.05 / 5e-4 + 1) instants in a closed 50 ms window
    res = simulate_events("physical", inp, [0.0] * 4, 0.2, params=P, friction="stribeck", backend="numba")
    assert res.ok and res.switch_count > 0


def test_run_batch_with_a_record_matches_simulate_events():
    t = np.arange(201) * 1e-3
    inp = TabulatedInput(t, 3.0 * np.sin(2 * np.pi * 10.0 * t))
    sets = [P, P.replace(alpha_l=0.003, J_l=0.4)]
    batch = run_batch(FastClosedLoop("physical", friction="stribeck"), params=sets, x0=[0.0] * 4, t_eval=t,
                      controller=inp)
    for k, prm in enumerate(sets):
        one = simulate_events("physical", inp, [0.0] * 4, t[-1], params=prm, friction="stribeck", t_eval=t, backend="numba")
        np.testing.assert_array_equal(batch.x[k], one.x)  # the same compiled run: equal to the bit
        # the torque applied: the record's (the last instant is t_final, reached from the interval it ends)
        np.testing.assert_array_equal(batch.outputs["tau"][k][:-1], inp.torque(t[:-1]))
        assert batch.switch_count[k] == one.switch_count


@pytest.mark.parametrize("t, tau, hold, words", [
    ([0.0, 1.0], [1.0], "zoh", "t has 2 values and tau 1"),
    ([0.0, np.nan], [1.0, 2.0], "zoh", "t[1] is not finite"),
    ([0.0, 1.0], [1.0, np.inf], "zoh", "tau[1] = inf is not finite"),
    ([0.0, 1.0, 0.5], [1.0, 2.0, 3.0], "zoh", "strictly increasing"),
    ([0.0, 1.0], [1.0, 2.0], "cubic", "hold = 'cubic'"),
])
def test_bad_records_are_named(t, tau, hold, words):
    with pytest.raises(GtsctlInputError, match=words.replace("[", r"\[").replace("]", r"\]")):
        TabulatedInput(t, tau, hold=hold)


def test_a_record_that_starts_late_is_refused():
    with pytest.raises(GtsctlInputError, match="starts at t = 0.1 s, after the run's start"):
        simulate_events("physical", TabulatedInput([0.1, 0.2], [1.0, 1.0]), [0.0] * 4, 0.3, params=P, backend="numba")


def test_a_chattering_record_run_names_the_widened_limit():
    # a 2 kHz record alternating +-1.8 N m about a motor at rest (Stribeck, F_s = 1.5): each sample
    # instant breaks the motor away or sticks it, about 2000 plant events/s against the allowance of 50
    # per 50 ms.  The limit the run had is 50 + the 101 sample instants a closed 50 ms window holds at
    # 2 kHz = 151 (counted by hand), and the message quotes it, not the default 50
    t = np.arange(201) * 5e-4
    tau = np.where(np.arange(201) % 2 == 0, 1.8, -1.8)
    res = run_batch(FastClosedLoop(plant="physical", friction="stribeck"), params=[TABLE1], x0=[0.0] * 4, t_eval=t,
                    controller=TabulatedInput(t, tau), on_error="record")
    assert res.status.tolist() == [1] and len(res.messages) == 1
    assert "more than 151 events within 0.05 s" in res.messages[0] and "sample instants" in res.messages[0]


def test_a_run_that_starts_mid_record_is_the_shifted_run():
    """The plant is time-invariant: a record's run from t0 = 1 s equals the same samples from t = 0
    (the record shifted by 1 s), to rounding (measured 2e-14).  The torque ramp 1 + t N m is 2 N m at
    t0, above F_s = 1.5 N m: the motor at rest breaks away at once.  Until stop 28 the initial mode
    read the record at t = 0 (1 N m, stuck): the motor stayed stuck for the first interval and
    omega_m was 8.9 rad/s off at 1.1 s."""
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.fastpath import FastClosedLoop

    loop = FastClosedLoop("physical", friction="stribeck")
    t = np.linspace(0.0, 3.0, 31)
    late = run_batch(loop, x0=[0, 0, 0, 0], t_eval=np.linspace(1.0, 3.0, 21),
                     controller=TabulatedInput(t, 1.0 + t, hold="linear"))
    shifted = run_batch(loop, x0=[0, 0, 0, 0], t_eval=np.linspace(0.0, 2.0, 21),
                        controller=TabulatedInput(t[10:] - 1.0, 2.0 + t[:21], hold="linear"))
    assert late.status.tolist() == shifted.status.tolist() == [0]
    assert np.max(np.abs(late.x - shifted.x)) < 1e-10
    assert late.x[0, 3, 1] > 8.0  # moving at 1.1 s (stuck until then: 0)

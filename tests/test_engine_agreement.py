"""One model, one answer: the compiled and the scipy back ends of the hybrid engine agree,
and every fast entry point (FastClosedLoop, simulate; run_batch in tests/test_batch.py) returns the event-exact numbers.

References: the scipy back end with its default integrator (DOP853, 7th-order dense output)
is the independent implementation -- the same declaration called from Python, another
integrator and scipy's own event location; the compiled back end implements RK45.  So the
agreement bounds (the issue's: same mode sequence and switch count, event times within
1e-8 s, final states within 1e-7) are integration-error bounds at rtol 1e-10 / atol 1e-12
(measured: event times <= 3.2e-10 s, final states <= 4.6e-10, worst on physical/stribeck).
Between the entry points the computation is the same call, so they must be equal to the bit.
"""

import numpy as np
import pytest

from gtsctl.params import TABLE1
from gtsctl.simulation.batch import run_batch
from gtsctl.simulation.events import fl_feedback, simulate_events
from gtsctl.simulation.fastpath import FastClosedLoop
from gtsctl.simulation.simulator import SolverOptions, simulate

pytest.importorskip("numba")

CONFIGS = [("smooth", None), ("hybrid4", None), ("physical", "viscous"), ("physical", "stribeck"),
           ("physical", "two-line")]
SCENARIOS = {
    "paper": ([2.0, 0.5, 10.0, 1.0], 2.0, -3.0),  # Sec. 5 of the paper
    "rest": ([0.0, 0.0, 0.0, 0.0], 2.0, -3.0),  # a step from rest
    "poles": ([2.0, 0.5, 10.0, 1.0], 2.0, (-2.0, -3.0, -4.0, -5.0)),  # other outer-loop poles
}
CASES = [(plant, fr, name) for plant, fr in CONFIGS for name in SCENARIOS]
T_FINAL = 10.0
GRID = np.linspace(0.0, T_FINAL, 11)


def _runs(plant, friction, scenario, **kw):
    """One scenario; scipy's DOP853 (the independent back end) unless ``kw`` says otherwise."""
    kw = {"method": "DOP853", "backend": "scipy", **kw}
    x0, r, poles = SCENARIOS[scenario]
    law = fl_feedback(poles, r, params=TABLE1)
    return simulate_events(plant, law, x0, T_FINAL, params=TABLE1, friction=friction, t_eval=GRID, **kw)


def _sequence(res):
    return [(e.old_mode, e.new_mode, e.guard) for e in res.events]


@pytest.fixture(scope="module")
def compiled():
    return {case: _runs(*case, method="RK45", backend="numba") for case in CASES}


@pytest.mark.parametrize("plant, friction, scenario", CASES)
def test_compiled_and_scipy_back_ends_agree(compiled, plant, friction, scenario):
    a = compiled[plant, friction, scenario]
    b = _runs(plant, friction, scenario)  # scipy back end, DOP853 (the independent implementation)
    assert a.backend == "numba" and b.backend == "scipy"
    assert a.ok and b.ok
    assert _sequence(a) == _sequence(b)
    assert a.switch_count == b.switch_count and a.switch_count > 0
    assert np.max(np.abs(a.event_times() - b.event_times())) <= 1e-8
    np.testing.assert_allclose(a.x[:, -1], b.x[:, -1], rtol=0, atol=1e-7)


@pytest.mark.parametrize("plant, friction", CONFIGS)
def test_same_integrator_on_both_back_ends(compiled, plant, friction):
    # scipy's RK45 and its compiled port take the same steps: agreement to rounding of the
    # event location (bound 1e-9 s / 1e-9, measured <= 1.5e-10 on physical/stribeck)
    a = compiled[plant, friction, "paper"]
    b = _runs(plant, friction, "paper", method="RK45", backend="scipy")
    assert _sequence(a) == _sequence(b)
    assert np.max(np.abs(a.event_times() - b.event_times())) <= 1e-9
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)


@pytest.mark.parametrize("plant, friction, scenario", CASES)
def test_fast_entry_points_return_the_event_exact_numbers(compiled, plant, friction, scenario):
    ref = compiled[plant, friction, scenario]
    x0, r, poles = SCENARIOS[scenario]
    loop = FastClosedLoop(plant=plant, friction=friction or "viscous", poles=poles)
    fast = loop.simulate(x0, r, t_eval=GRID)
    assert fast.engine == "events" and fast.backend == "numba"
    np.testing.assert_array_equal(fast.x, ref.x)
    np.testing.assert_array_equal(fast.tau, ref.tau)
    assert fast.switch_count == ref.switch_count
    assert [e[3] for e in fast.events] == [e.guard for e in ref.events]
    # run_batch = single runs: tested once, in tests/test_batch.py::test_batch_equals_single_runs
    sim = simulate(plant, "fl", x0, r, T_FINAL, poles=poles, params=TABLE1, t_eval=GRID.size, friction=friction or "viscous",
                   solver=SolverOptions(rtol=1e-10, atol=1e-12))
    np.testing.assert_array_equal(sim.states, ref.x)
    assert sim.switch_count == ref.switch_count


def test_the_issue_numbers_are_gone():
    # the issue's table: the old non-event fast path gave theta_l(10) = 3.753501 on hybrid4
    # (impact lost) and 1.999787 on Stribeck (sticking lost); the event-exact value is the
    # scipy engine's (DOP853), which the fast path must now reproduce within 1e-7 rad
    for plant, friction in [("hybrid4", None), ("physical", "stribeck")]:
        exact = _runs(plant, friction, "paper").x[0, -1]
        fast = FastClosedLoop(plant=plant, friction=friction or "viscous").simulate(t_eval=GRID).theta_l[-1]
        assert abs(fast - exact) <= 1e-7
        ivp = FastClosedLoop(plant=plant, friction=friction or "viscous")
        with pytest.warns(UserWarning, match="cannot resolve"):
            old = ivp.simulate(t_eval=GRID, engine="ivp").theta_l[-1]
        assert abs(old - exact) > 1e-3  # the state-decided run really misses the switch


@pytest.mark.parametrize("plant, friction, what", [("hybrid4", "viscous", "the impact"),
                                                   ("physical", "stribeck", "the sticking")])
def test_state_decided_method_says_what_it_cannot_resolve(plant, friction, what):
    # the warning depends on the plant only (exact._unresolved), so 10 ms of python-control's
    # integration shows it (1 s of hybrid4 took 31 s there: the impact makes it crawl)
    with pytest.warns(UserWarning, match=f"cannot resolve {what}") as record:
        simulate(plant, t_eval=3, t_final=0.01, friction=friction, engine="ivp")
    assert len(record) == 1 and "\n" not in str(record[0].message)
    with pytest.warns(UserWarning, match=f"cannot resolve {what}"):
        run_batch(FastClosedLoop(plant=plant, friction=friction), t_eval=np.linspace(0.0, 1.0, 3), engine="ivp")


def test_state_decided_method_is_quiet_where_it_is_exact():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        FastClosedLoop(plant="physical", friction="two-line").simulate(t_eval=np.linspace(0.0, 1.0, 3), engine="ivp")
        FastClosedLoop().simulate(t_eval=np.linspace(0.0, 1.0, 3), engine="ivp")

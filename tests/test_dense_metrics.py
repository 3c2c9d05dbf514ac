"""Solution metrics in the batch kernel (issue 18 item 5): run_batch(dense_metrics=True).

The batch kernel samples each run's dense solution on metric_grid's points during the run
(``engine.engine_dense``) and reads peak |tau| and the settling time there with kernel twins of
``gtsctl.simulation.metrics`` (``dense_metrics.dense_peak_abs``, ``dense_metrics.dense_settling``).  The
reference is the Python path that simulate() and, before, the sweep used: two engine runs
(``exact.dense_trace``: knots, then the metric grid) and the Python metric functions.  Both sides
do the same floating-point operations on the same samples, so the expected tolerance is zero:
bit for bit.
"""

import math

import numpy as np
import pytest

from gtsctl.params import TABLE1
from gtsctl.simulation.hybrid.dense_metrics import dense_peak_abs, dense_settling
from gtsctl.simulation.metrics import (SAMPLES_PER_STEP, SETTLING_BAND, SETTLING_MIN_DWELL, DenseTrace,
                                       dense_settling_time, metric_grid, peak_abs_torque)

# ---- the kernel ports against the Python functions (plain Python calls of the kernels) -----------------------
T = np.linspace(0.0, 10.0, 2001)
_rng = np.random.default_rng(18)
SIGNALS = {
    # name: (theta_l - r, omega_l, tau) on T
    "closed forms (ln 50 s, pi/2)": (-np.exp(-T), np.exp(-T), np.sin(T)),
    "kink at the peak": (0.5 * np.exp(-T) * np.cos(3 * T), np.gradient(0.5 * np.exp(-T) * np.cos(3 * T), T),
                         1.0 - np.abs(T - 5.0)),
    "never settles": (np.sin(T), np.cos(T), np.cos(2 * T)),
    "at rest on r": (0 * T, 0 * T, 0 * T),
    "last sample outside": (np.where(T < 9.99, 1e-4, 1.0), 0 * T, -T),
    "noise": (_rng.normal(size=T.size), _rng.normal(size=T.size), _rng.normal(size=T.size)),
}
UNEVEN = np.sort(np.r_[T, 5.0 + 1e-9, 2.0 + 3e-7])  # an event-like pair of close samples
BREAKS = {"no events": np.empty(0), "events": np.array([2.0, 5.0 + 1e-9, 9.9975])}


@pytest.mark.parametrize("name", SIGNALS)
@pytest.mark.parametrize("t", [T, UNEVEN], ids=["even", "uneven"])
@pytest.mark.parametrize("breaks", BREAKS.values(), ids=BREAKS.keys())
def test_kernel_ports_equal_the_python_metrics(name, t, breaks):
    e, w, tau = (np.interp(t, T, s) for s in SIGNALS[name])
    trace = DenseTrace(t, e + 2.0, w, tau, breaks)
    assert dense_peak_abs(t, tau, breaks) == peak_abs_torque(trace)  # (peak, time), bit for bit
    ref = dense_settling_time(trace, 2.0)
    got = dense_settling(t, trace.theta_l - 2.0, w, SETTLING_BAND, SETTLING_MIN_DWELL, breaks)
    assert (ref is None and math.isnan(got)) or got == ref


def test_no_refinement_across_an_event():
    """A torque that rises to 1.4 N m and jumps to -0.05 at an event (t_e = 1 s, the first sample
    after it at t_e, as the metric grid has it): sup |tau| is the left limit 1.4 (closed form), and
    the samples' peak refined must not exceed it.  Across the jump the parabola through
    1.3975, 1.4 - 2.5e-3 and 0.05 rose to ~1.6 (the physical/Stribeck paper run: 1.62-1.75 N m)."""
    t = np.r_[np.linspace(0.0, 1.0, 401)[:-1], 1.0, np.linspace(1.0025, 2.0, 399)]
    tau = np.where(t < 1.0, 0.4 + t, -0.05)
    trace = DenseTrace(t, 0 * t, 0 * t, tau, np.array([1.0]))
    peak, when = peak_abs_torque(trace)
    assert peak <= 1.4 and peak == np.max(np.abs(tau))  # the largest sample: 1.4 - 2.5e-3
    assert dense_peak_abs(t, tau, np.array([1.0])) == (peak, when)
    unaware = peak_abs_torque(DenseTrace(t, 0 * t, 0 * t, tau))  # the old rule, without the event time
    assert unaware[0] > 1.4  # what it was: the parabola through the jump


def test_the_stribeck_peak_is_the_solution_s():
    """physical/Stribeck paper run: the peak |tau| is the left limit at the omega_m = 0 event
    (t_e = 0.990336 s), where the torque jumps from 1.4477 to -0.05 N m.  Reference: the scipy back
    end (DOP853, its own event time) sampled on 20001 points and 40 points approaching its t_e from
    the left (1e-3 .. 1e-11 s before): sup |tau| = that max.  The metric reads samples, so it may
    sit below the sup by the torque's change over one metric sample: bound 1e-4 N m (measured
    6e-6).  Before stop 28 it was 1.622 N m at 8 samples per step (the parabola across the jump)."""
    from gtsctl.simulation.events import fl_feedback, simulate_events
    from gtsctl.simulation.simulator import simulate

    law, x0 = fl_feedback(-3.0, 2.0, params=TABLE1), [2.0, 0.5, 10.0, 1.0]
    first = simulate_events("physical", law, x0, 10.0, friction="stribeck", backend="scipy", t_eval=[0.0, 10.0])
    t_e = next(e.t for e in first.events if e.guard == "omega_m = 0")
    grid = np.unique(np.r_[np.linspace(0.0, 10.0, 20001), t_e - np.logspace(-3, -11, 40)])
    ref = simulate_events("physical", law, x0, 10.0, friction="stribeck", backend="scipy", t_eval=grid)
    sup = float(np.max(np.abs(ref.tau)))
    peak = simulate("physical", "fl", friction="stribeck", t_final=10.0).metrics["max_abs_tau"]
    assert sup - 1e-4 <= peak <= sup + 1e-9


def test_kernel_ports_on_a_dense_trace():
    """The ports on the solution they are made for: the paper hybrid4 run's dense trace (issue 21: 1.539 N m)."""
    from gtsctl.simulation.exact import dense_trace
    from gtsctl.simulation.fastpath import FastClosedLoop

    loop = FastClosedLoop("hybrid4")
    v = loop.params.vector()
    tr = dense_trace(loop, [2.0, 0.5, 10.0, 1.0], 2.0, 10.0, v, v, 1e-10, 1e-12, 100000)
    assert dense_peak_abs(tr.t, tr.tau, tr.breaks) == peak_abs_torque(tr)
    assert round(dense_peak_abs(tr.t, tr.tau, tr.breaks)[0], 3) == 1.539  # issue 21: simulate() gives 1.539 N m
    for r in (2.0, 1.99, 2.2):  # scales from the run's own deviation: settles for none, or some, of them
        ref = dense_settling_time(tr, r)
        got = dense_settling(tr.t, tr.theta_l - r, tr.omega_l, SETTLING_BAND, SETTLING_MIN_DWELL, tr.breaks)
        assert (ref is None and math.isnan(got)) or got == ref


def test_engine_dense_samples_are_the_metric_grid_run():
    """engine_dense's samples during one run = a second run on metric_grid(knots) (dense_trace's
    method), bit for bit, both on the plain-Python engine (the paper hybrid4 run: ~372 steps,
    ~1490 samples at 4 per step).  Plain Python on both sides: the compiled engine's rounding differs from it by
    machine (LLVM may contract to FMA), enough to move a step and so the knots; the compiled batch
    kernel is checked against simulate() below."""
    from gtsctl.simulation.exact import EVENT_BURST, MAX_EVENT_RATE, STATE_LIMIT, _loop_data
    from gtsctl.simulation.fastpath import FastClosedLoop
    from gtsctl.simulation.hybrid.compiled import plain_copy
    from gtsctl.simulation.hybrid.engine import engine_dense, engine_run
    from gtsctl.simulation.hybrid.gts import gts_model

    loop = FastClosedLoop("hybrid4")
    overrides = gts_model("hybrid4").overrides()
    dense, run = plain_copy(engine_dense, overrides), plain_copy(engine_run, overrides)
    x0, d = np.array([2.0, 0.5, 10.0, 1.0]), _loop_data(loop, 2.0)
    opts = (1e-10, 1e-12, np.inf, 600002, MAX_EVENT_RATE, EVENT_BURST, STATE_LIMIT, True, np.zeros(3))
    *_, INFO, KNOTS, DS = dense(x0, np.array([0.0, 10.0]), 0.0, 10.0, d, *opts, SAMPLES_PER_STEP)
    samples = DS.reshape(-1, 6)
    grid = metric_grid(KNOTS, 0.0, 10.0)
    assert INFO[0] == 0 and samples.shape[0] > 1000 and np.array_equal(samples[:, 0], grid)
    Y, *_, INFO2, KNOTS2 = run(x0, grid, 0.0, 10.0, d, *opts)
    assert INFO2[0] == 0 and np.array_equal(KNOTS2, KNOTS)  # the grid does not move the steps
    np.testing.assert_array_equal(samples[:, 2], Y[0])
    np.testing.assert_array_equal(samples[:, 3], Y[1])


# ---- the compiled batch kernel against dense_trace and simulate() ----------------------------------------
pytest.importorskip("numba")

CASES = [("hybrid4", "two-line"), ("physical", "stribeck"), ("smooth", "two-line")]
X0 = np.array([[2.0, 0.5, 10.0, 1.0], [2.0, 0.5, 10.0, 1.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
PLANTS = [TABLE1, TABLE1.replace(J_l=0.4, alpha_r=0.003, alpha_l=0.003), TABLE1.replace(J_l=0.6),
          TABLE1.replace(alpha_r=0.0005, alpha_l=0.0005)]


def _reference(loop, k):
    from gtsctl.simulation.exact import dense_trace

    tr = dense_trace(loop, X0[k], 2.0, 10.0, PLANTS[k].vector(), TABLE1.vector(), 1e-10, 1e-12, 100000)
    peak, when = peak_abs_torque(tr)
    ts = dense_settling_time(tr, 2.0)
    return peak, when, math.nan if ts is None else ts


@pytest.mark.parametrize("plant, friction", CASES, ids=[c[0] for c in CASES])
def test_batch_dense_metrics_equal_dense_trace_at_any_grid(plant, friction):
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.fastpath import FastClosedLoop

    loop = FastClosedLoop(plant, friction=friction)
    ref = np.array([_reference(loop, k) for k in range(len(PLANTS))])
    finals = []
    for points in (2, 101, 1001, 100000):
        res = run_batch(loop, params=PLANTS, x0=X0, r=2.0, t_eval=np.linspace(0.0, 10.0, points), rtol=1e-10, atol=1e-12,
                        dense_metrics=True)
        got = np.column_stack([res.dense_metrics[k] for k in ("peak_torque", "peak_time", "settling_time")])
        np.testing.assert_array_equal(got, ref)  # bit for bit, whatever the output grid
        finals.append(res.x[:, :, -1])
    for f in finals[1:]:
        np.testing.assert_array_equal(f, finals[0])  # the final state is the same sample of the same run
    assert np.isfinite(ref[:, 2]).any() or plant != "smooth"  # smooth settles (README 3.26 s on the paper run)


@pytest.mark.parametrize("plant, friction", CASES, ids=[c[0] for c in CASES])
def test_batch_dense_metrics_equal_simulate(plant, friction):
    """An independent call path: simulate() (simulate_events, its own law and loop) at its tolerances."""
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.fastpath import FastClosedLoop
    from gtsctl.simulation.simulator import SolverOptions, simulate

    ref = simulate(plant=plant, friction=friction, solver=SolverOptions(rtol=1e-8, atol=1e-10)).summary()
    res = run_batch(FastClosedLoop(plant, friction=friction), t_eval=[0.0, 10.0], rtol=1e-8, atol=1e-10,
                    dense_metrics=True)
    assert res.dense_metrics["peak_torque"][0] == pytest.approx(ref["max_abs_tau"], rel=1e-12, abs=1e-12)
    ts = ref["settling_time"]
    got = res.dense_metrics["settling_time"][0]
    assert (ts is None and math.isnan(got)) or got == pytest.approx(ts, abs=1e-9)
    # issue 21 (hybrid4 1.539; smooth: bad-inputs.md 1.5713); physical/Stribeck 1.4477, the left limit at its
    # omega_m = 0 event (test_dense_metrics.py::test_the_stribeck_peak_is_the_solution_s: scipy's own samples;
    # issue 21 said 1.622, the parabola across that jump, fixed on stop 28)
    issue = {"physical": 1.4477, "hybrid4": 1.539, "smooth": 1.571}[plant]
    assert res.dense_metrics["peak_torque"][0] == pytest.approx(issue, abs=5e-4)


def test_a_thinned_metric_grid_falls_back_to_dense_trace(monkeypatch):
    """A run with more knot intervals than MAX_METRIC_POINTS / 8 gets a thinner metric_grid than the kernel
    samples: the kernel flags it and the chunk reruns that point by dense_trace (the same values)."""
    from gtsctl.simulation import exact, metrics
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.fastpath import FastClosedLoop

    loop = FastClosedLoop("hybrid4")
    full = run_batch(loop, params=PLANTS[:2], x0=X0[:2], t_eval=[0.0, 10.0], rtol=1e-10, atol=1e-12, dense_metrics=True)
    calls = []
    rerun = exact._dense_metrics_rerun
    monkeypatch.setattr(exact, "_dense_metrics_rerun", lambda task, k: calls.append(k) or rerun(task, k))
    monkeypatch.setattr(metrics, "MAX_METRIC_POINTS", 200)  # the kernel's cap only: 200 points < 8 per step
    thin = run_batch(loop, params=PLANTS[:2], x0=X0[:2], t_eval=[0.0, 10.0], rtol=1e-10, atol=1e-12, dense_metrics=True)
    assert calls == [0, 1]
    for key in ("peak_torque", "peak_time", "settling_time"):
        np.testing.assert_array_equal(thin.dense_metrics[key], full.dense_metrics[key])


def test_dense_metrics_need_the_event_engine():
    from gtsctl.errors import GtsctlInputError
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.fastpath import FastClosedLoop

    with pytest.raises(GtsctlInputError, match="dense_metrics=True needs engine='events'"):
        run_batch(FastClosedLoop("smooth"), dense_metrics=True, engine="ivp")
    assert run_batch(FastClosedLoop("smooth"), t_eval=[0.0, 10.0]).dense_metrics is None

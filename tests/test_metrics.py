"""Metrics from the solution, not from the output samples (issue 10, point 4).

The event-driven run reads its dense output inside every solver step (gtsctl.simulation.metrics);
the settling time, the peak torque and the overshoot must then be the same for any number of
output points, and agree with independent references: the linear chain that the FL law makes
exact on the smooth plant, solved in closed form (matrix exponential) and root-found with brentq.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.models.fl_law import fl_transform
from gtsctl.params import TABLE1
from gtsctl.simulation.metrics import (DenseTrace, _parabola_peak, dense_settling_time, metric_grid,
                                       peak_abs_torque)
from gtsctl.simulation.simulator import simulate

STEP = dict(x0=(0.0, 0.0, 0.0, 0.0), r=1.0, poles=[-1 + 2j, -1 - 2j, -4.0, -4.0], t_final=10.0)
"""A step from rest with complex poles: theta_l overshoots r (the paper's scenario starts on r)."""


@pytest.fixture(scope="module")
def runs():
    """The paper's scenario and the step, each at 101, 1001 and 100001 output points."""
    return {n: (simulate(t_eval=n), simulate(t_eval=n, **STEP)) for n in (101, 1001, 100001)}


@pytest.mark.parametrize("metric", ["settling_time", "max_abs_tau", "overshoot"])
def test_metrics_do_not_depend_on_the_output_grid(runs, metric):
    # issue 10: max_abs_tau read 1.529 at 1001 points and 1.556 at 2001; the metric must agree
    # within 1e-6 for 101, 1001 and 100001 points
    for k in (0, 1):
        values = [runs[n][k].summary()[metric] for n in (101, 1001, 100001)]
        if values[0] is None:
            assert values == [None, None, None] and metric == "overshoot" and k == 0  # no step: theta_l(0) = r
            continue
        assert max(values) - min(values) <= 1e-6, values
    assert runs[1001][0].summary()["metrics_from"] == "solution"


def _chain(poles, z0, r):
    """z1(t) of the linear chain z' = (A - b k) z + b M r (eqs. 28-29) in closed form, and z2 = z1'."""
    d = design_outer_loop(poles)
    A = np.diag(np.ones(3), 1)
    A[3, :] = -d.k
    b = np.array([0.0, 0.0, 0.0, 1.0])
    z_eq = -np.linalg.solve(A, b * d.M * r)  # the equilibrium (z1 = r for the unit dc gain)

    def z(t):
        return z_eq + scipy.linalg.expm(A * t) @ (np.asarray(z0) - z_eq)

    return (lambda t: z(t)[0]), (lambda t: z(t)[1])


def _chain_settling(z1, z2, r, t_final, band=0.02):
    """The documented 2 % rule on the chain: scale = max |z1 - r| (extrema where z2 = z1' = 0, and t = 0),
    then the last time |z1 - r| = band * scale, each by brentq on a 1 ms bracket grid."""
    grid = np.linspace(0.0, t_final, 10001)
    e = np.array([z1(t) - r for t in grid])
    w = np.array([z2(t) for t in grid])
    extrema = [0.0] + [scipy.optimize.brentq(z2, grid[i], grid[i + 1], xtol=1e-14)
                       for i in np.nonzero(np.sign(w[:-1]) * np.sign(w[1:]) < 0)[0]]
    scale = max(abs(z1(t) - r) for t in extrema)
    level = band * scale
    i = np.nonzero(np.abs(e) > level)[0][-1]
    return scipy.optimize.brentq(lambda t: abs(z1(t) - r) - level, grid[i], grid[i + 1], xtol=1e-14), extrema


@pytest.mark.parametrize("case", ["paper", "step"])
def test_settling_time_and_overshoot_match_the_linear_chain(runs, case):
    # smooth plant under FL = the linear chain exactly (to the solver's rtol 1e-8, atol 1e-10):
    # theta_l = z1 with z(0) = T(x0).  Tolerance 1e-6 s on the settling time: a state error of
    # ~1e-9 rad over the slope of |z1 - r| at the crossing (~1e-2 rad/s).  Overshoot: 1e-7 rad.
    res = runs[1001][0 if case == "paper" else 1]
    z0 = fl_transform(np.array(res.x0), TABLE1.vector())
    z1, z2 = _chain([complex(*p) for p in res.setup["poles"]], z0, res.r)
    ts, extrema = _chain_settling(z1, z2, res.r, 10.0)
    assert res.metrics["settling_time"] == pytest.approx(ts, abs=1e-6)
    if case == "step":  # r - theta_l(0) = 1 > 0: overshoot = max(theta_l - r)
        ref = max(z1(t) - res.r for t in extrema)
        assert ref > 0.01  # complex poles at -1 +- 2j do overshoot
        assert res.metrics["overshoot"] == pytest.approx(ref, abs=1e-7)


def test_a_long_run_still_settles(runs):
    # issue 10: --t-final 1e4 reported settling_time null (the band was scaled by the largest
    # *sampled* deviation, 10 s apart).  The transient is the same as in the 10 s run: the same
    # settling time within 1e-6 s
    long = simulate(t_final=1e4, t_eval=1001)
    assert long.metrics["settling_time"] == pytest.approx(runs[1001][0].metrics["settling_time"], abs=1e-6)


def test_peak_torque_bounds_every_sample(runs):
    # the solution's peak is >= every sample of it (a sample is a value of the solution), for the
    # densest output grid too; and it is reached: within 1e-3 N m of the 100001-point sample max
    for k in (0, 1):
        peak = runs[1001][k].metrics["max_abs_tau"]
        dense_samples = np.max(np.abs(runs[100001][k].tau))
        assert peak >= dense_samples - 1e-12
        assert peak - dense_samples < 1e-3


def test_parabola_refines_a_smooth_peak_and_keeps_a_jump():
    # cos(t) near 0 sampled at h = 0.1 offset by 0.03: the vertex of the parabola through three
    # samples is within h^3-ish of the true peak (1 at t = 0): 1e-4 in value and time
    t = np.array([-0.13, -0.03, 0.07])
    tv, v = _parabola_peak(t, np.cos(t), 1)
    assert abs(v - 1.0) < 1e-4 and abs(tv) < 1e-3
    # a jump between unevenly spaced samples (an event): no extrapolation beyond the sample
    t = np.array([0.0, 1e-6, 1e-3])
    y = np.array([1.4, 1.57, 1.569])
    assert _parabola_peak(t, y, 1) == (1e-6, 1.57)


def test_metric_grid_and_hand_made_trace():
    # 4 points per step on knots 1, 2, 3 from t0 = 0: 0, 0.25, ..., 3 (13 points, exact)
    assert metric_grid([1.0, 2.0, 3.0], 0.0, 3.0, 4).tolist() == [i * 0.25 for i in range(13)]
    # the point cap: 7 points allowed on 3 steps -> 2 per step (0, 0.5, ..., 3), never fewer than the knots
    assert metric_grid([1.0, 2.0, 3.0], 0.0, 3.0, 4, max_points=7).tolist() == [i * 0.5 for i in range(7)]
    assert metric_grid([1.0, 2.0, 3.0], 0.0, 3.0, 4, max_points=2).tolist() == [0.0, 1.0, 2.0, 3.0]
    # y = 1 - exp(-t) (slope exp(-t)), r = 1: scale 1, 2 % band exits at t = ln 50 = 3.912023 s;
    # Hermite interpolation between samples 0.1 s apart: error ~ h^4/384 ~ 3e-7 s; tolerance 1e-6
    t = np.linspace(0.0, 20.0, 201)
    trace = DenseTrace(t=t, theta_l=1 - np.exp(-t), omega_l=np.exp(-t), tau=np.sin(t))
    assert dense_settling_time(trace, 1.0) == pytest.approx(np.log(50.0), abs=1e-6)
    assert peak_abs_torque(trace)[0] == pytest.approx(1.0, abs=1e-5)  # |sin| peaks at 1


def test_simulate_events_metrics_come_from_the_solution():
    """simulate_events' metrics are simulate()'s (the same run, read on the metric grid of its knots),
    whatever its t_eval: 11 or 5001 output samples give the same settling time and peak |tau|, bit for
    bit (until stop 28 they were judged on the samples); the result still pickles (the trace is built)."""
    import pickle

    from gtsctl.params import TABLE1
    from gtsctl.simulation.events import fl_feedback, simulate_events
    from gtsctl.simulation.simulator import simulate

    law = fl_feedback(-3.0, 2.0, params=TABLE1)
    runs = [simulate_events("smooth", law, [0.0, 0.0, 0.0, 0.0], 10.0, t_eval=n) for n in (11, 5001)]
    ref = simulate("smooth", "fl", x0=[0.0, 0.0, 0.0, 0.0], t_final=10.0).metrics
    for res in runs:
        m = res.metrics
        assert m["metrics_from"] == "solution"
        assert m["settling_time"] == runs[0].metrics["settling_time"] and m["max_abs_tau"] == runs[0].metrics["max_abs_tau"]
    assert runs[0].metrics["settling_time"] == pytest.approx(ref["settling_time"], abs=1e-9)
    assert pickle.loads(pickle.dumps(runs[1])).metrics == runs[1].metrics

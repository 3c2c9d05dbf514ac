"""One result type for time responses (issue 11): every time result converts to python-control's
TimeResponseData with named signals, carries its metrics, and plots as a ControlPlot.

Expected values are the result's own raw arrays (the conversion must not change a number), the
definitions of the metrics (steady-state error r - theta_l(end), settling time of
gtsctl.simulation.metrics.settling_time on the same samples), and the mode names of
gtsctl.models.dynamics.describe_mode (hybrid4 visits backlash and contact, bit flag 1).
"""

import inspect
import math

import control as ct
import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import gtsctl  # noqa: E402
from gtsctl.errors import GtsctlInputError  # noqa: E402
from gtsctl.limit_cycles.detection import simulate_pid_loop  # noqa: E402
from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop  # noqa: E402
from gtsctl.models.dynamics import describe_mode  # noqa: E402
from gtsctl.params import TABLE1  # noqa: E402
from gtsctl.simulation.batch import run_batch  # noqa: E402
from gtsctl.simulation.events import fl_feedback, simulate_events  # noqa: E402
from gtsctl.simulation.fastpath import FastClosedLoop  # noqa: E402
from gtsctl.simulation.metrics import settling_time  # noqa: E402
from gtsctl.simulation.response import STATE_NAMES, GtsResponse, time_response  # noqa: E402

pytest.importorskip("pandas")

GRID = np.linspace(0.0, 10.0, 51)
STATES = list(STATE_NAMES)


@pytest.fixture(scope="module")
def results():
    loop = PIDLoop(TABLE1, PIDGains(1.0, 0.2, 0.02), r=1.0)
    return {
        "simulation": gtsctl.simulate(plant="hybrid4", t_eval=51),
        "fast": FastClosedLoop(plant="hybrid4").simulate(t_eval=GRID),
        "events": simulate_events("hybrid4", fl_feedback(r=2.0), [2.0, 0.5, 10.0, 1.0], 10.0, t_eval=51),
        "loop": simulate_pid_loop(loop, t_final=20.0, t_eval=1001),
        "batch": run_batch(FastClosedLoop(plant="hybrid4"), r=[1.0, 2.0, 3.0], t_eval=GRID),
    }


# columns of to_pandas() beyond 'time' (and 'trace' for the batch), per entry point
FL_OUTPUTS = ["tau", "q", "T_mesh", "mode", "fl_status", "z1", "z2", "z3", "z4"]
COLUMNS = {
    "simulation": ["r", *STATES, *FL_OUTPUTS],
    "fast": ["r", *STATES, "tau", "fl_status", "q", "T_mesh", "mode", "z1", "z2", "z3", "z4"],
    "events": ["r", *STATES, "tau", "q", "T_mesh", "mode"],
    "loop": ["r", *STATES, "z", "q", "tau", "mode"],
    "batch": ["r", *STATES, "tau", "fl_status", "q", "T_mesh", "mode", "z1", "z2", "z3", "z4", "switch_count", "events"],
}


@pytest.mark.parametrize("name", list(COLUMNS))
def test_every_time_result_is_the_one_class_and_converts_to_python_control(results, name):
    res = results[name]
    runs = list(res) if name == "batch" else [res]
    assert all(type(run) is GtsResponse for run in runs) and len(runs) == (3 if name == "batch" else 1)
    resp = res.to_timeresponse()
    assert isinstance(resp, ct.TimeResponseData) and not isinstance(resp, GtsResponse)
    assert resp.state_labels[:4] == STATES and resp.input_labels == ["r"]
    df = res.to_pandas()
    lead = ["time", "trace"] if name == "batch" else ["time"]
    assert list(df.columns) == lead + COLUMNS[name]
    # the reference: python-control's own table of the converted response, column by column
    ref = resp.to_pandas()
    for col in ref.columns:
        assert (df[col] == ref[col]).all(), col
    # the same state-array name everywhere, and the frame holds the raw numbers unchanged
    states = res.states
    if name == "batch":
        assert states.shape == (3, 4, GRID.size) and len(df) == 3 * GRID.size
        for i in range(3):
            rows = df[df["trace"] == f"run {i}"]
            np.testing.assert_array_equal(rows["theta_l"].to_numpy(), states[i, 0])
            np.testing.assert_array_equal(rows["tau"].to_numpy(), res.outputs["tau"][i])
            np.testing.assert_array_equal(res[i].states, states[i])
            np.testing.assert_array_equal(res[i].outputs["tau"], res.outputs["tau"][i])
            assert (rows["r"] == res.r[i]).all() and res[i].r == res.r[i]
        return
    assert len(df) == res.t.size
    np.testing.assert_array_equal(df["time"].to_numpy(), res.t)
    for k, s in enumerate(STATES):
        np.testing.assert_array_equal(df[s].to_numpy(), states[k])
        np.testing.assert_array_equal(res.states[s], states[k])  # by name, as python-control's NamedSignal
    np.testing.assert_array_equal(resp.outputs["tau"], res.outputs["tau"])
    np.testing.assert_array_equal(df["tau"].to_numpy(), res.tau)
    if name == "loop":
        np.testing.assert_array_equal(res.tau, res.loop.torque(res.states))  # the law on the states
        np.testing.assert_array_equal(df["z"].to_numpy(), res.states["z"])
    np.testing.assert_array_equal(df["q"].to_numpy(), res.q)
    np.testing.assert_array_equal(df["mode"].to_numpy(), res.mode)
    if name != "loop":
        np.testing.assert_array_equal(df["T_mesh"].to_numpy(), res.T_mesh)


@pytest.mark.parametrize("name", list(COLUMNS))
def test_metrics_are_carried(results, name):
    res = results[name]
    m = res.metrics
    assert {"settling_time", "steady_state_error", "switch_count", "events", "metrics_from"} <= set(m)
    if name == "batch":
        np.testing.assert_array_equal(m["steady_state_error"], res.r - res.theta_l[:, -1])  # definition
        np.testing.assert_array_equal(m["switch_count"], res.switch_count)
        np.testing.assert_array_equal(m["events"], res.event_count)
        for i in range(3):
            ts = settling_time(res.t, res.theta_l[i], res.r[i])
            assert (math.isnan(m["settling_time"][i]) and ts is None) or m["settling_time"][i] == ts
            one = res[i].metrics  # the run's own GtsResponse: the same numbers
            assert one["settling_time"] == ts and one["switch_count"] == res.switch_count[i]
            assert one["events"] == res.event_count[i] and one["steady_state_error"] == m["steady_state_error"][i]
        return
    theta = res.states[0]
    r = 1.0 if name == "loop" else 2.0
    assert m["steady_state_error"] == r - theta[-1]  # definition, exactly
    assert m["switch_count"] == res.switch_count and m["events"] == len(res.events)
    if name in ("fast", "loop"):  # no dense solution kept: judged on the samples
        assert m["metrics_from"] == "output samples" and m["settling_time"] == settling_time(res.t, theta, r)
    if name in ("simulation", "events"):  # the dense solution's, independent of the samples (tests/test_metrics.py)
        assert m["metrics_from"] == "solution" and res.dense is not None
    if name == "loop":  # the engine's exact count, at least the changes seen on the grid
        assert m["switch_count"] >= np.count_nonzero(np.diff(res.mode)) and m["events"] >= 1
        assert m["amplitude"] is None or m["amplitude"] == res.cycle.amplitude


def test_the_conversions_agree_across_engines(results):
    """simulate(), FastClosedLoop and simulate_events run the same event-exact hybrid4 loop: the
    same switch count and theta_l within 1e-6 rad (two back ends, rtol 1e-8..1e-10)."""
    a, b, c = (results[k] for k in ("simulation", "fast", "events"))
    assert a.metrics["switch_count"] == b.metrics["switch_count"] == c.metrics["switch_count"]
    np.testing.assert_allclose(a.outputs[0], b.outputs[0], atol=1e-6)
    np.testing.assert_allclose(c.outputs[0], a.outputs[0], atol=1e-6)


@pytest.mark.parametrize("name", list(COLUMNS))
def test_plot_is_a_control_plot_with_mode_names_and_the_scenario(results, name):
    res = results[name]
    cplt = res.plot()
    assert isinstance(cplt, ct.ControlPlot)
    axes = cplt.axes[:, 0]
    title = axes[0].get_title()
    if name == "loop":
        assert "PID loop Kp=1" in title and "r = 1 rad" in title
        np.testing.assert_array_equal(cplt.lines[0, 0][0].get_ydata(), res.q)
        plt.close("all")
        return
    assert "hybrid4" in title and "r = " in title
    labels = [t.get_text() for t in axes[-1].get_yticklabels()]
    assert axes[-1].get_ylabel() == "mode"
    assert describe_mode(0) in labels and describe_mode(1) in labels  # backlash and contact, not 0/1
    assert all(not lab.isdigit() for lab in labels)
    first = cplt.lines[0, 0][0]
    np.testing.assert_array_equal(first.get_xdata(), res.t)
    np.testing.assert_array_equal(first.get_ydata(), res.states[0] if name != "batch" else res.theta_l[0])
    legend = [t.get_text() for t in axes[0].get_legend().get_texts()]
    assert any(text.startswith("r = ") for text in legend)
    plt.close("all")


def test_batch_plot_overlays_every_run_with_its_reference(results):
    res = results["batch"]
    cplt = res.plot()
    legend = [t.get_text() for t in cplt.axes[0, 0].get_legend().get_texts()]
    assert legend == ["run 0", "run 1", "run 2", "r = 1 rad", "r = 2 rad", "r = 3 rad"]
    plt.close("all")


def test_time_response_rejects_mismatched_names():
    with pytest.raises(ValueError, match="states have 4 rows but 3 names"):
        time_response([0.0, 1.0], np.zeros((4, 2)), {}, state_names=["a", "b", "c"])


def test_response_without_reference_has_no_input():
    res = simulate_events("physical", 0.0, [0.0, 0.0, -0.0005, 0.3], 0.01, t_eval=11)
    assert res.ninputs == 0 and res.r is None and res.metrics["steady_state_error"] is None
    assert res.to_timeresponse().ninputs == 0
    assert "constant torque 0 N m" in res.scenario


# --------------------------------------------------------------------------------------
# names (issue 11): one fl_law_system, distinct METHODS, one argument order
# --------------------------------------------------------------------------------------
def test_one_fl_controller_and_distinct_method_tables():
    from gtsctl.linearization import linearize
    from gtsctl.simulation import events, exact, simulator

    assert gtsctl.fl_law_system.__module__ == "gtsctl.systems.closed_loop"
    assert not hasattr(events, "fl_law_system")
    for mod in (linearize, exact, simulator):
        assert not hasattr(mod, "METHODS"), mod.__name__
    # one table of engines (engine=), apart from the integrator (method=) and the Jacobian methods
    from gtsctl.models.registry import ENGINES
    assert ENGINES == ("events", "ivp")
    assert not hasattr(simulator, "SIMULATE_METHODS") and not hasattr(exact, "FAST_METHODS")
    assert linearize.JACOBIANS == ("analytic", "numeric")


def test_simulate_events_takes_its_arguments_in_simulates_order():
    shared = ["plant", "controller", "x0", "t_final", "params"]
    for fn in (gtsctl.simulate, simulate_events):
        sig = inspect.signature(fn).parameters
        assert [n for n in sig if n in shared] == shared, fn.__name__
        for name in ("params", "t_eval", "friction"):  # keyword-only (issue 23)
            assert sig[name].kind is inspect.Parameter.KEYWORD_ONLY, (fn.__name__, name)


def test_the_old_argument_order_is_a_one_line_error_naming_the_new_one():
    # params was the 5th positional argument; it is keyword-only now (issue 23), as in simulate
    with pytest.raises(GtsctlInputError, match=r"the new form is simulate_events\(plant, controller, x0, t_final, \*, "
                                               r"params=") as info:
        simulate_events("physical", 0.0, [0.0, 0.0, 0.0, 0.0], 1.0, TABLE1)
    assert "\n" not in str(info.value)
    with pytest.raises(GtsctlInputError, match=r"the order is simulate_events\(plant, controller, x0"):
        simulate_events("physical", TABLE1, [0.0, 0.0, 0.0, 0.0], 1.0)  # params in the controller's place

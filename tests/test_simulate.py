"""Tests of gtsctl.simulation.simulator: metrics, export, plotting, the budget guard and sliding."""

import csv
import math

import control as ct
import matplotlib.pyplot as plt
import numpy as np
import pytest

from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.models.fl_law import fl_transform

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.simulation.metrics import settling_time
from gtsctl.simulation.response import GtsResponse
from gtsctl.simulation.simulator import SolverOptions, simulate


@pytest.fixture(scope="module")
def paper_run():
    """The paper's Sec. 5 scenario (Figs. 5, 6): smooth plant, FL, x0 = [2, .5, 10, 1], r = 2."""
    return simulate()


# --------------------------------------------------------------------------------------
# settling time (hand-checked signals)
# --------------------------------------------------------------------------------------
def test_settling_time_first_order_step():
    # y = 1 - e^{-t}, r = 1: |y - r| = e^{-t} <= 0.02 from t = ln 50 = 3.912 s (closed form);
    # on a 1 ms grid the answer is the first sample after ln 50 (tolerance one sample)
    t = np.linspace(0, 10, 10001)
    ts = settling_time(t, 1 - np.exp(-t), 1.0)
    assert math.log(50) <= ts <= math.log(50) + 1e-3


def test_settling_time_none_and_zero_step():
    t = np.linspace(0, 10, 1001)
    assert settling_time(t, np.sin(t), 0.0) is None  # still outside the band at t = 10
    # a decaying oscillation that passes r at the last sample (sin(pi k) = 0) has not settled
    tt = np.linspace(0, 10 * np.pi, 1001)
    assert settling_time(tt, 2.0 + np.exp(-0.05 * tt) * np.sin(tt), 2.0) is None
    # in the band for the last 10 % of the run or more: settled (y = 1 - e^{-t}, ln 50 = 3.9 s)
    assert settling_time(t, 1 - np.exp(-t), 1.0) is not None
    assert settling_time(t, np.full(t.size, 2.0), 2.0) == 0.0  # already at rest on r
    # zero step (y(0) = r): the scale is the largest deviation, here 1 at t = 1
    y = 2.0 + t * np.exp(1 - t)  # peak deviation 1 at t = 1, decays after
    ts = settling_time(t, y, 2.0)
    assert ts is not None and np.all(np.abs(y[t >= ts] - 2.0) <= 0.02)
    assert abs(y[t < ts][-1] - 2.0) > 0.02


# --------------------------------------------------------------------------------------
# the paper's scenario
# --------------------------------------------------------------------------------------
def test_summary_keys_and_paper_numbers(paper_run, params):
    s = paper_run.summary()
    for key in ("t_final", "final_state", "load_angle_final", "steady_state_error", "settling_time",
                "max_abs_tau", "switch_count"):
        assert key in s
    assert s["t_final"] == 10.0 and len(s["final_state"]) == 4
    # linear chain with 4 poles at -3: at t = 10 s, |e| ~ e^{-30} * poly(10) ~ 1.5e-10 rad
    assert abs(s["steady_state_error"]) < 1e-8
    # Settling time: independent reference = the linear chain (28)+(29) that FL makes
    # exact, z' = (A - b k) z + b M r from z(0) = T(x0), simulated by python-control on a
    # 1e-4 s grid and judged here by the documented 2 % rule (scale = max |z1 - r|, first
    # instant after which |z1 - r| stays <= 2 % of it).  Tolerance: one output sample
    # (t_final/(points - 1) = 0.01 s).  measured: chain 3.2600 s, simulation 3.26 s.
    x0 = np.array(paper_run.states[:, 0])
    z0 = np.array(fl_transform(x0, params.vector()))
    t_fine = np.linspace(0.0, 10.0, 100001)
    z1 = ct.forced_response(design_outer_loop(-3).closed_loop(), t_fine, np.full(t_fine.size, paper_run.r),
                            X0=z0).outputs
    err = np.abs(z1 - paper_run.r)
    ts_chain = t_fine[np.nonzero(err > 0.02 * err.max())[0][-1] + 1]
    dt_out = paper_run.t[1] - paper_run.t[0]
    assert s["settling_time"] is not None and abs(s["settling_time"] - ts_chain) <= dt_out * (1 + 1e-9)
    # Torque: the summary's max is that of the solution (tests/test_metrics.py), so it bounds
    # every returned sample from above (a sample is a value of the solution; 1e-12 rounding).  Physical bound at the end: the motor is at rest (|omega_m| < 1e-6), and the
    # smooth model's motor row dx4 = (tau - b_i x4 - a_i sign x4)/B (eq. 18, E6-E8) keeps
    # x4 = 0 (sliding) only while the two-line friction can hold it, |tau| <= a1:
    # |tau(t_final)| <= a1 (tolerance 1e-9 relative).
    # measured: tau(10) = -1.4999999929 N m (the FL law leans on the stiction limit),
    # max |tau| = 1.5713 N m of the solution (the 1001 samples reach 1.529).
    assert s["max_abs_tau"] >= float(np.max(np.abs(paper_run.tau))) - 1e-12
    assert abs(paper_run.omega_m[-1]) < 1e-6 and abs(paper_run.omega_l[-1]) < 1e-6
    assert abs(paper_run.tau[-1]) <= params.a1 * (1 + 1e-9)
    assert s["solver"]["nfev"] > 0
    assert isinstance(s["switch_count"], int)
    assert "smooth" in repr(paper_run) and "settles in" in repr(paper_run)


def test_csv_round_trip(paper_run, tmp_path):
    path = paper_run.to_csv(tmp_path / "run.csv")
    with path.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "theta_l", "omega_l", "theta_m", "omega_m", "tau", "mode"]
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (paper_run.t.size, 7)
    np.testing.assert_array_equal(data[:, 1], paper_run.theta_l)  # repr() round-trips exactly
    np.testing.assert_array_equal(data[:, 5], paper_run.tau)


def test_csv_text_is_what_csv_writer_gave(tmp_path):
    # the block writer's text equals, byte for byte, the csv.writer rows it replaced (repr of each
    # float, the mode as an integer, CRLF), also for values whose repr is special
    import copy
    import io

    res = simulate(plant="hybrid4", t_eval=2001)
    states = res.states.copy()
    states[:, :6] = [[-0.0, np.inf, -np.inf, np.nan, 1e-300, 1e16], [5e-324, 1e22, 0.1, 1 / 3, -2.5e-05, 123456789.0],
                     [2.0, -1e-17, 1e300, 7.0, 0.5, 1e-4], [1e15, 9.999999999999999e15, -1.0, 0.0, 3.0, 1.5e-5]]
    rng = np.random.default_rng(5)
    states[:, 6:1006] = rng.normal(size=(4, 1000)) * 10.0 ** rng.integers(-20, 20, size=(4, 1000))
    res = copy.copy(res)
    res.x = states  # the CSV's state columns are the result's states
    ref = io.StringIO(newline="")
    writer = csv.writer(ref)
    writer.writerow(["t", "theta_l", "omega_l", "theta_m", "omega_m", "tau", "mode"])
    for row in np.column_stack([res.t, res.states.T, res.tau, res.mode]):
        writer.writerow([repr(float(v)) for v in row[:-1]] + [int(row[-1])])
    path = res.to_csv(tmp_path / "run.csv")
    assert path.read_bytes() == ref.getvalue().encode()
    buf = io.StringIO(newline="")
    res.to_csv(buf)
    assert buf.getvalue() == ref.getvalue()


def test_csv_unwritable_path(paper_run, tmp_path):
    with pytest.raises(GtsctlInputError, match="cannot write CSV"):
        paper_run.to_csv(tmp_path / "no" / "such" / "dir.csv")


def test_plot(paper_run):
    import control as ct

    cplt = paper_run.plot()
    assert isinstance(cplt, ct.ControlPlot) and cplt.axes.shape == (3, 1)
    assert [a.get_ylabel() for a in cplt.axes[:, 0]] == ["theta_l [rad]", "tau [N m]", "mode"]
    np.testing.assert_array_equal(cplt.lines[0, 0][0].get_ydata(), paper_run.theta_l)  # the data drawn
    fig, ax = plt.subplots()
    one = paper_run.plot(ax=ax)
    assert one.axes.shape == (1, 1) and one.axes[0, 0] is ax
    plt.close("all")


def test_sliding_method_is_gone():
    # Filippov sliding on omega_m = 0 is a stuck mode of engine 'events' (issue 9)
    with pytest.raises(GtsctlInputError, match="engine = 'sliding'; choose one of events, ivp"):
        simulate(engine="sliding")


@pytest.mark.parametrize("plant", ["hybrid4", "physical"])
def test_fl_on_other_plants_is_finite(plant):
    res = simulate(plant=plant, t_final=3.0, t_eval=301)
    assert np.all(np.isfinite(res.states)) and np.all(np.isfinite(res.tau))


# --------------------------------------------------------------------------------------
# open loop: chattering detected, sliding solved
# --------------------------------------------------------------------------------------
def test_open_loop_below_breakaway_is_reported_as_chattering():
    # tau = 0 < a1: the motor stops at t ~ 0.04 s and plain RK45 chatters on sign(omega_m)
    with pytest.raises(GtsctlNumericalError, match="chattering on sign\\(omega_m\\)"):
        simulate(controller="none", engine="ivp")


def test_budget_guard():
    with pytest.raises(GtsctlNumericalError, match="more than 50 right-hand-side evaluations"):
        simulate(engine="ivp", solver=SolverOptions(max_nfev=50))


def test_open_loop_sliding_matches_hand_solution(params):
    """Smooth model, tau = 0: the motor row x4' = -(a_i sign x4 + b_i x4)/B does not see the
    load (eq. 14), so it has a closed form.  Line 2 from x4 = 1 down to v_sw, line 1 down to
    0, then stuck (|tau| = 0 < a1).  For a line x4' = -(a + b x4)/B:
    t = (B/b) ln((x_a + a/b)/(x_b + a/b)) and displacement = (B/b)(x_a - x_b) - (a/b) t.
    """
    res = simulate(controller="none")  # engine 'events': Filippov sliding is a stuck mode
    B = params.J_m + params.J_l / params.k_g**2
    v = params.v_sw

    def leg(a, b, xa, xb):
        t = (B / b) * math.log((xa + a / b) / (xb + a / b))
        return t, (B / b) * (xa - xb) - (a / b) * t

    t1, d1 = leg(params.a2, params.b2, 1.0, v)
    t2, d2 = leg(params.a1, params.b1, v, 0.0)
    # one line switch at v_sw, then held at omega_m = 0 at t1 + t2 (tolerance 1e-6 s: event
    # location at rtol 1e-8)
    assert res.switch_count == 2 and res.metrics["switch_count_on"] == "events"
    stuck = res.t > t1 + t2 + 1e-6
    assert np.all(res.omega_m[stuck] == 0.0)  # exactly on the surface
    # tolerance 1e-7 rad: solver rtol 1e-8 on an angle of ~10 rad
    np.testing.assert_allclose(res.theta_m[stuck], 10.0 + d1 + d2, rtol=0, atol=1e-7)
    assert res.summary()["max_abs_tau"] == 0.0


def test_open_loop_above_breakaway_runs_away(params):
    # tau = 1 N m > a2 at speed: line 2 steady state omega = (tau - a2)/b2 = 4.433 rad/s
    # (hand), reached with time constant B/b2 = 0.3 s: after 10 s the residual is e^-33.
    res = simulate(controller="none", open_loop_torque=1.0)
    assert res.omega_m[-1] == pytest.approx((1.0 - params.a2) / params.b2, rel=1e-7)


# --------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, word", [
    ({"x0": [1, 2, 3]}, "x0"),
    ({"x0": [1, 2, 3, float("nan")]}, "x0"),
    ({"t_final": -1.0}, "t_final"),
    ({"t_final": float("inf")}, "t_final"),
    ({"r": float("nan")}, "r"),
    ({"points": 1}, "points"),
    ({"plant": "rigid"}, "plant"),
    ({"controller": "pid"}, "controller"),
    ({"engine": "euler"}, "engine"),
    ({"friction": "coulomb"}, "friction"),
    ({"poles": [-3, -3j]}, "pole"),
    ({"tau_max": -1}, "tau_max"),
])
def test_bad_input(kwargs, word):
    with pytest.raises(GtsctlInputError, match=word):
        simulate(**kwargs)


def test_bad_solver_options():
    with pytest.raises(GtsctlInputError, match="rtol"):
        SolverOptions(rtol=0.0)
    with pytest.raises(GtsctlInputError, match="max_nfev"):
        SolverOptions(max_nfev=1.5)


@pytest.mark.parametrize("kwargs, name", [
    ({"rtol": "1e-8"}, "rtol"),          # issue 21: "must be > 0" before
    ({"atol": None}, "atol"),
    ({"max_wall_time": True}, "max_wall_time"),  # issue 21: accepted as 1 s before
    ({"max_step": np.bool_(True)}, "max_step"),
    ({"max_nfev": True}, "max_nfev"),
])
def test_solver_options_of_the_wrong_type_are_type_errors(kwargs, name):
    from gtsctl.errors import GtsctlTypeError

    with pytest.raises(GtsctlTypeError) as exc:
        SolverOptions(**kwargs)
    text = str(exc.value)
    assert "\n" not in text and f"solver option {name} = " in text and "got " in text


def test_solver_options_accept_numpy_numbers_and_inf():
    opts = SolverOptions(rtol=np.float32(1e-6), max_nfev=np.int64(10), max_step=math.inf,
                         max_wall_time=math.inf)
    assert type(opts.rtol) is float and opts.rtol == pytest.approx(1e-6, rel=1e-7)  # float32 rounding
    assert type(opts.max_nfev) is int and opts.max_nfev == 10
    with pytest.raises(GtsctlInputError, match="rtol"):
        SolverOptions(rtol=math.inf)


def test_result_is_a_dataclass(paper_run):
    assert isinstance(paper_run, GtsResponse)
    assert paper_run.states.shape == (4, 1001) and paper_run.mode.dtype.kind == "i"


# --------------------------------------------------------------------------------------
# the default event-driven path at rest, and its divergence guard
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw", [
    dict(t_final=30.0),                                   # stopped at t = 21.6 s before the fix
    dict(x0=(0.0, 0.0, 0.0, 0.0), r=1.0, t_final=20.0),   # step from rest; stopped at 15.2 s
])
def test_events_at_rest_agree_with_ivp(kw):
    # independent reference: plain RK45 on the nlsys (engine 'ivp'), which treats omega_m = 0
    # without events.  Tolerance 1e-9 rad: measured differences are below 1e-11 rad (both
    # have steady error ~1e-12).
    ev = simulate(**kw)
    assert ev.engine == "events"
    assert abs(ev.theta_l[-1] - simulate(**kw, engine="ivp").theta_l[-1]) <= 1e-9
    assert abs(ev.theta_l[-1] - ev.r) <= 1e-9  # FL on the smooth model: theta_l -> r (eq. 31)


def test_events_hybrid4_long_run_finishes():
    # stopped as chattering at t = 34 s before the fix.  Reference: the event-driven run of
    # the first 40 s (the state is at rest by then: |omega| < 1e-9): the final angle must
    # not move (tolerance 1e-9 rad; measured 1e-11).  engine 'ivp' is no reference here:
    # the hybrid4 nlsys has no impact reset and ends elsewhere (3.93 rad).
    long = simulate("hybrid4", t_final=100.0)
    short = simulate("hybrid4", t_final=40.0)
    assert abs(long.theta_l[-1] - short.theta_l[-1]) <= 1e-9


@pytest.mark.parametrize("plant, kw", [("hybrid4", {}), ("physical", {"friction": "stribeck"}),
                                       ("hybrid4", {"controller": "none", "open_loop_torque": -0.3})])
def test_events_route_takes_q_and_T_mesh_from_the_engine(plant, kw):
    # one definition (hybrid_gts.gts_outputs, in each sample's frozen mode): simulate()'s signals
    # are the event result's, bit for bit -- e.g. a hybrid4 pair held at rest in contact carries
    # T_mesh = 0 (load equation with w_l = w_l' = 0), which re-evaluating the state-decided plant
    # output (no stiction) gave as -0.2 N m = J_l (tau/(J_m + J_l/k_g^2)) / k_g^2 at tau = -0.3 N m
    from gtsctl.models.dynamics import MODE_CONTACT, MODE_STUCK
    from gtsctl.params import TABLE1
    from gtsctl.simulation.events import fl_feedback, simulate_events

    res = simulate(plant, **kw, t_eval=501)
    law = kw.get("open_loop_torque", 0.0) if kw.get("controller") == "none" else fl_feedback(-3, 2.0, params=TABLE1)
    ev = simulate_events(plant, law, (2.0, 0.5, 10.0, 1.0), 10.0, params=TABLE1, friction=kw.get("friction"), t_eval=501,
                         method="RK45", rtol=1e-10, atol=1e-12)  # the one default (DEFAULT_RTOL, DEFAULT_ATOL)
    assert np.array_equal(res.T_mesh, ev.T_mesh) and np.array_equal(res.q, ev.q)
    if kw.get("controller") == "none":
        held = ((res.mode & MODE_CONTACT) != 0) & ((res.mode & MODE_STUCK) != 0)
        assert held.any() and np.all(res.T_mesh[held] == 0.0)


@pytest.mark.parametrize("plant, kw", [("hybrid4", {}), ("physical", {"friction": "stribeck"}), ("smooth", {}),
                                       ("hybrid4", {"design_params": "J_l x 1.2"})])
def test_events_z_is_fl_transform_of_the_samples(plant, kw, params):
    # z = T(x) (eq. 21) on the design parameters: simulate() takes it from the engine's output rows
    # (gts_outputs); the kernel fl_transform, called on the (4, n) samples at once (it broadcasts) and
    # on each sample alone, gives the same numbers (1e-12 relative: an independent evaluation)
    import dataclasses

    if "design_params" in kw:
        kw = {"design_params": dataclasses.replace(params, J_l=1.2 * params.J_l)}
    res = simulate(plant, **kw, t_eval=301)
    pd = kw.get("design_params", params).vector()
    z_vec = np.array(fl_transform(res.states, pd))
    z_one = np.array([fl_transform(x, pd) for x in res.states.T]).T
    assert np.array_equal(z_vec, z_one)  # the kernel broadcasts over samples: the same arithmetic
    np.testing.assert_allclose(res.outputs[["z1", "z2", "z3", "z4"]], z_one, rtol=1e-12, atol=1e-12 * np.max(np.abs(z_one)))


def test_events_run_needs_no_python_control():
    # engine 'events' builds no python-control interconnect: a fresh process that runs it and prints
    # the summary has not imported control (the 'ivp' method needs it and imports it itself)
    import subprocess
    import sys

    code = ("import sys; import gtsctl; r = gtsctl.simulate(plant='hybrid4', t_eval=11); r.summary(); "
            "print('control' in sys.modules, r.switch_count)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "4"]  # README: 4 switches


def test_huge_x0_is_input_error():
    with pytest.raises(GtsctlInputError, match=r"x0 = \[1e\+300.*state limit"):
        simulate(x0=(1e300, 0.0, 0.0, 0.0))


def test_events_divergence_is_numerical_error():
    # x0 = 1e7 (inside STATE_LIMIT = 1e8): the solution blows up at t = 0.40136 s.  The compiled RK45's
    # steps shrink to nothing there ("the step size underflowed"); the scipy back end's last stages are
    # inf ("diverged at t = 0.40136 s"): the same time, either report.  (Until stop 28 the compiled
    # engine stopped at the first trial stage beyond the limit and named that stage's time, 1.80 s.)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(GtsctlNumericalError, match=r"(diverged|step size underflowed).* 0\.4013|0\.4013.*(diverged|step size underflowed)"):
            simulate(x0=(1e7, 0.0, 0.0, 0.0))


def test_plot_mode_axis_shows_mode_names_and_title_the_scenario():
    """The mode panel is labelled with describe_mode names, not bit flags (hybrid4 visits
    backlash and contact, dynamics.MODE_CONTACT = 1)."""
    res = simulate(plant="hybrid4", t_eval=201)
    axes = res.plot().axes[:, 0]
    labels = [t.get_text() for t in axes[2].get_yticklabels()]
    assert "backlash, low speed" in labels and "contact, low speed" in labels
    assert all(not lab.isdigit() for lab in labels)
    title = axes[0].get_title()
    assert "hybrid4" in title and "engine events" in title and "r = 2 rad" in title
    plt.close("all")


def test_result_converts_to_python_control_time_response():
    """The result converts to python-control's TimeResponseData with named signals, so .to_pandas() works."""
    import control as ct

    res = simulate(plant="hybrid4", t_eval=51)
    resp = res.to_timeresponse()
    assert isinstance(resp, ct.TimeResponseData)
    assert resp.output_labels == ["theta_l", "omega_l", "theta_m", "omega_m", "tau", "q", "T_mesh", "mode",
                                  "fl_status", "z1", "z2", "z3", "z4"]
    np.testing.assert_array_equal(resp.outputs[0], res.theta_l)
    np.testing.assert_array_equal(resp.outputs[4], res.tau)
    df = resp.to_pandas()
    assert {"time", "r", "theta_l", "tau", "mode"} <= set(df.columns) and len(df) == 51
    np.testing.assert_array_equal(df["mode"].to_numpy(), res.mode)


@pytest.mark.parametrize("engine", ["events", "ivp"])
@pytest.mark.parametrize("plant", ["smooth", "hybrid4", "physical"])
def test_an_unresolvable_stiffness_is_the_same_verdict_for_both_engines(params, plant, engine):
    # issue 21: k_r = 1e12, J_m = 1e-12 -- engine 'ivp' gave "state diverged" (smooth), "more than 100000
    # evaluations" (hybrid4) or 120 s of wall clock (physical); now the events method's line, before the run.
    # Contact period 2 pi/sqrt(k_r (1/J_m + k_g^2/J_l)) = 6.28e-12 s (hand), below 1e-9 of t_final = 10 s.
    stiff = params.replace(k_r=1e12, J_m=1e-12)
    with pytest.raises(GtsctlNumericalError, match=r"mesh stiffness k_r = 1e\+12.*contact period of 6\.28e-12 s") as e:
        simulate(plant=plant, params=stiff, engine=engine, t_eval=11)
    assert "\n" not in str(e.value) and ("design model" in str(e.value)) == (plant == "hybrid4")

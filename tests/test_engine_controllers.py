"""Controller states on the hybrid engine (issue 9 part 2) and the interruptible compiled call (issue 10).

The engine runs x = [plant (4), controller (n_c)]: the PID limit-cycle loop (state z) and a
user's own outer loop given as a python-control StateSpace, on both back ends; a compiled run
stops at once on Ctrl-C and on a wall-clock budget.
"""

import functools
import json
import os
import pathlib
import signal
import threading
import time

import control as ct
import numpy as np
import pytest

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.limit_cycles.detection import simulate_pid_loop
from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop
from gtsctl.params import TABLE1
from gtsctl.simulation.events import fl_feedback, simulate_events
from gtsctl.simulation.hybrid.worker import engine_limits
from gtsctl.simulation.simulator import SolverOptions, simulate

SYM = TABLE1.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05)  # the issue-5 starting case
GAINS = PIDGains(1.0, 0.2, 0.02)

# Reference: the converged scipy DOP853 event integration of the same loops, made by
# tests/references/pid_cycles.py (rtol 1e-12 / atol 1e-14, agreeing with rtol 1e-10 to 1e-9
# relative; measured 1e-13) and stored in tests/references/pid_cycles.json.  (It replaces a pin
# of the former integrator's output, which was gtsctl's own earlier result, issue 22.)  The
# README table rounds them (0.1431, 2.835; 0.006355, 2.871, mean -1.14e-3).
_REF = json.loads((pathlib.Path(__file__).parent / "references" / "pid_cycles.json").read_text())["cases"]
CYCLES = {"symmetric": SYM, "table1": TABLE1}


# --------------------------------------------------------------------------------------
# the PID loop on the engine
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", sorted(CYCLES))
def test_pid_viscous_cycles(case):
    # the compiled RK45 at its default rtol 1e-8 / atol 1e-10 against the DOP853 reference
    # (same sample grid, so only integration error differs): A and omega within 1e-7 relative,
    # the mean within 1e-7 of A (measured: 6.5e-9, 1.8e-9 and 8.4e-10 of A, worst on table1),
    # a bound of ~15x the measured error, 10x the run's rtol
    ref = _REF[case]
    A, w, mean = ref["amplitude"], ref["omega"], ref["mean"]
    sim = simulate_pid_loop(PIDLoop(CYCLES[case], GAINS, r=1.0), t_final=100.0)
    assert sim.detection.status == "cycle"
    assert sim.cycle.amplitude == pytest.approx(A, rel=1e-7)
    assert sim.cycle.omega == pytest.approx(w, rel=1e-7)
    assert abs(sim.cycle.mean - mean) <= 1e-7 * A
    assert sim.states.shape[0] == 5 and sim.state_labels[4] == "z"  # theta_l, omega_l, theta_m, omega_m and the PID state z


def test_pid_state_is_the_error_integral():
    # z' = r - theta_l (PIDLoop.rhs): z(t) is the integral of the error, here by the trapezoid
    # rule on the 1 ms output grid (its error ~ dt^2 |theta_l''| t / 12 < 1e-6 over 5 s)
    sim = simulate_pid_loop(PIDLoop(SYM, GAINS, "stribeck", r=1.0), t_final=5.0, t_eval=5001)
    e = 1.0 - sim.states[0]
    z = np.concatenate([[0.0], np.cumsum(0.5 * (e[1:] + e[:-1]) * np.diff(sim.t))])
    np.testing.assert_allclose(sim.states[4], z, rtol=0, atol=1e-6)


@pytest.mark.parametrize("friction", ["stribeck", "two-line"])
def test_pid_back_ends_agree(friction):
    # the same declaration on the compiled RK45 and on scipy's RK45: identical step control, so
    # the states agree to rounding amplified by the event refinement; bound 1e-7 (rtol 1e-8 runs)
    loop = PIDLoop(SYM, GAINS, friction, r=1.0)
    a = simulate_pid_loop(loop, t_final=6.0, t_eval=601, backend="numba")
    b = simulate_pid_loop(loop, t_final=6.0, t_eval=601, backend="scipy")
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-7)


def test_pid_stick_slip_is_exact_without_a_band():
    # v_stick = 0 used to make sign(omega_m) chatter; the engine holds the motor at exactly 0
    loop = PIDLoop(SYM, GAINS, "two-line", r=1.0, v_stick=0.0)
    sim = simulate_pid_loop(loop, t_final=20.0, t_eval=2001)
    assert np.any(sim.states[3] == 0.0) and np.any(sim.states[3] != 0.0)  # stuck phases and slip phases


def test_pid_budget_message():
    loop = PIDLoop(SYM, GAINS)
    with pytest.raises(GtsctlNumericalError, match=r"budget max_nfev = 500 spent .* --max-nfev") as exc:
        simulate_pid_loop(loop, t_final=100.0, max_nfev=500)
    assert "\n" not in str(exc.value)


# --------------------------------------------------------------------------------------
# a user's outer loop (python-control StateSpace) on the engine
# --------------------------------------------------------------------------------------
POLES = [-2.0, -3.0, -4.0, -5.0]


def _user_gains():
    """k and M by the user's own pole placement on the Brunovsky chain z' = A z + B v (eq. 28):
    control.place, independent of gtsctl's design; M = k1 gives theta_l -> r."""
    A = np.eye(4, k=1)
    B = np.array([[0.0], [0.0], [0.0], [1.0]])
    k = np.asarray(ct.place(A, B, POLES)).ravel()
    return k, k[0]


def _static_loop():
    k, M = _user_gains()
    return ct.ss(np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((1, 0)), [[M, -k[0], -k[1], -k[2], -k[3]]],
                 inputs=["r", "z1", "z2", "z3", "z4"], outputs=["v"])


def _dynamic_loop():
    # a loop with a state: xc' = z2 (= d theta_l/dt), v = M r - k1 xc - k2 z2 - k3 z3 - k4 z4; from
    # xc(0) = theta_l(0) it is the same law (xc = theta_l), reached through an integrator
    k, M = _user_gains()
    return ct.ss([[0.0]], [[0.0, 0.0, 1.0, 0.0, 0.0]], [[-k[0]]], [[M, 0.0, -k[1], -k[2], -k[3]]])


CONFIGS = [("hybrid4", None), ("physical", "stribeck"), ("smooth", None)]


@pytest.mark.parametrize("plant, friction", CONFIGS)
@pytest.mark.parametrize("kind", ["static", "dynamic"])
def test_user_outer_loop_equals_built_in(plant, friction, kind):
    # Reference: the built-in pole-placement loop with the same poles.  Tolerance: the same
    # mode sequence, event times within 1e-6 s and states within 1e-6: the two laws round
    # differently (D u vs M r - k z; the integrator state), and sticking decisions amplify it
    # (measured on the scipy back end: 1.5e-9 static, 3.2e-8 dynamic on Stribeck)
    x0 = [2.0, 0.5, 10.0, 1.0]
    law = fl_feedback(poles=POLES, r=2.0)
    kw = dict(x0=x0, t_final=10.0, friction=friction, method="RK45", backend="numba")
    ref = simulate_events(plant, controller=law, **kw)
    loop, xc0 = (_static_loop(), None) if kind == "static" else (_dynamic_loop(), [x0[0]])
    got = simulate_events(plant, controller=law, outer_loop=loop, outer_loop_x0=xc0, **kw)
    assert got.x.shape[0] == 4 + loop.nstates
    assert [(e.old_mode, e.new_mode) for e in got.events] == [(e.old_mode, e.new_mode) for e in ref.events]
    np.testing.assert_allclose([e.t for e in got.events], [e.t for e in ref.events], rtol=0, atol=1e-6)
    np.testing.assert_allclose(got.x[:4], ref.x, rtol=0, atol=1e-6)
    if kind == "dynamic":  # the controller state is theta_l
        np.testing.assert_allclose(got.x[4], got.x[0], rtol=0, atol=1e-9)


def test_simulate_takes_an_outer_loop():
    # gtsctl.simulate(outer_loop=...) on hybrid4 = the built-in poles (same bound as above)
    ref = simulate("hybrid4", poles=POLES)
    got = simulate("hybrid4", poles=POLES, outer_loop=_dynamic_loop(), outer_loop_x0=[2.0])
    np.testing.assert_allclose(got.states, ref.states, rtol=0, atol=1e-6)
    assert got.switch_count == ref.switch_count and got.stats["outer_loop_states"] == 1


@pytest.mark.parametrize("bad, needle", [
    (ct.tf([1], [1, 1]), "outer_loop is a TransferFunction; it must be a control.StateSpace"),
    (ct.ss([[0.0]], [[1.0, 0, 0, 0]], [[1.0]], [[0, 0, 0, 0]]), "has 4 inputs and 1 outputs"),
    (ct.ss([], [], [], np.zeros((2, 5))), "has 5 inputs and 2 outputs"),
    (ct.ss([[0.5]], [[1.0, 0, 0, 0, 0]], [[1.0]], [[0, 0, 0, 0, 0]], dt=0.1), "dt = 0.1"),
])
def test_outer_loop_shape_is_checked(bad, needle):
    with pytest.raises(GtsctlInputError, match=needle) as exc:
        simulate("hybrid4", outer_loop=bad)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("kw, needle", [
    (dict(outer_loop_x0=[1.0, 2.0]), "outer_loop_x0 = \\[1.0, 2.0\\] must be 1 finite numbers"),
    (dict(controller="none"), "needs controller='fl'"),
    (dict(engine="ivp"), "outer_loop needs engine='events'"),
])
def test_outer_loop_arguments_are_checked(kw, needle):
    with pytest.raises(GtsctlInputError, match=needle):
        simulate("hybrid4", outer_loop=_dynamic_loop(), **kw)
    with pytest.raises(GtsctlInputError, match="without an outer_loop"):
        simulate("hybrid4", outer_loop_x0=[1.0])


def test_simulate_sign_at_rest():
    # the knife edge (tests/test_knife_edge.py) through gtsctl.simulate: 'torque' = the events
    # engine with fl_feedback(sign_at_rest='torque') at the same tolerances (bit for bit);
    # physically the Stribeck motor breaks away and the load ends near r (< 1e-3 rad; measured
    # 2.2e-4), while with 'zero' it sticks and ends 0.143 rad past r
    zero = simulate("physical", friction="stribeck")
    torque = simulate("physical", friction="stribeck", sign_at_rest="torque")
    ev = simulate_events("physical", x0=[2.0, 0.5, 10.0, 1.0], t_final=10.0, friction="stribeck", method="RK45",
                         controller=fl_feedback(r=2.0, sign_at_rest="torque"))  # the one default, as simulate
    assert torque.theta_l[-1] == ev.x[0, -1]
    assert abs(torque.theta_l[-1] - 2.0) < 1e-3 < 0.1 < zero.theta_l[-1] - 2.0
    with pytest.raises(GtsctlInputError, match="sign_at_rest = 'up'"):
        simulate(sign_at_rest="up")
    with pytest.raises(GtsctlInputError, match="needs engine='events'"):
        simulate(sign_at_rest="torque", engine="ivp")


# --------------------------------------------------------------------------------------
# the compiled call: Ctrl-C at once, a wall-clock budget, progress
# --------------------------------------------------------------------------------------
LONG = dict(x0=[0.0, 0.0, 0.0, 0.0], t_final=1000.0, controller=0.5, friction="viscous", method="RK45",
            backend="numba", max_step=1e-5, t_eval=11)
"""A compiled run of 1e8 steps (minutes): only an interrupt or a budget ends it quickly."""


@functools.lru_cache(maxsize=None)
def _paper_reference() -> float:
    """theta_l(10) of the paper's hybrid4 run by the scipy back end, DOP853 at rtol 1e-12 / atol 1e-14
    (about 1 s): the independent integrator and event location.  Converged: the rtol 1e-10 run agrees
    to 1.5e-14 rad (measured).  The README rounds it to 1.998579; the README is not the source."""
    ref = simulate_events("hybrid4", x0=[2, 0.5, 10, 1], t_final=10.0, controller=fl_feedback(r=2.0),
                          method="DOP853", backend="scipy", rtol=1e-12, atol=1e-14)
    assert ref.switch_count == 4
    return float(ref.x[0, -1])


def _assert_paper_run_still_right():
    # the compiled RK45 at its default rtol 1e-10 / atol 1e-12 on the paper's hybrid4 run: within
    # 1e-9 rad of the DOP853 reference (integration-error bound, as tests/test_engine_agreement.py;
    # measured 1.1e-13 rad), so an engine left broken by the interrupt fails here
    res = simulate_events("hybrid4", x0=[2, 0.5, 10, 1], t_final=10.0, controller=fl_feedback(r=2.0),
                          method="RK45", backend="numba")
    assert res.switch_count == 4
    assert abs(res.x[0, -1] - _paper_reference()) <= 1e-9


def _warm():
    simulate_events("physical", **{**LONG, "t_final": 1e-3})  # compiled (or loaded) before any clock runs


def test_ctrl_c_stops_a_compiled_run_at_once():
    # the common call (no budget, no progress) runs in this thread: a SIGINT, sent here by a
    # timer thread as a terminal would, reaches the engine through the signal wakeup fd
    _warm()
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        simulate_events("physical", **LONG)
    timer.join()
    assert time.monotonic() - start < 5.0  # at once (the next step); 5 s: a loaded machine
    assert signal.set_wakeup_fd(-1) == -1  # the wakeup fd was given back (pytest sets none)
    _assert_paper_run_still_right()  # and the engine still works


def test_ctrl_c_stops_a_compiled_run_in_the_worker_thread():
    # with a progress callback the engine runs in a worker thread; setitimer raises
    # KeyboardInterrupt in this (waiting) thread, which stops the worker and re-raises
    _warm()

    def alarm(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGALRM, alarm)
    start = time.monotonic()
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.5)
        with pytest.raises(KeyboardInterrupt), engine_limits(max_wall_time=600.0, progress=lambda t, n, e: None):
            simulate_events("physical", **LONG)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    # at once: the waiting thread polls every 50 ms; bound 5 s for a loaded machine
    assert time.monotonic() - start < 5.0
    for th in threading.enumerate():  # the worker stopped cleanly (it checks the abort flag per step)
        if th.name == "gtsctl-engine":
            th.join(5.0)
            assert not th.is_alive()
    _assert_paper_run_still_right()  # and the engine still works


def test_wall_clock_budget_is_one_line_with_the_remedy():
    _warm()
    seen = []
    with engine_limits(max_wall_time=1.2, progress=lambda t, nfev, el: seen.append((t, nfev))):
        with pytest.raises(GtsctlNumericalError, match=r"wall-clock budget max_wall_time = 1.2 s spent") as exc:
            simulate_events("physical", **LONG)
    msg = str(exc.value)
    assert "\n" not in msg and "raise it" in msg and "shorten t_final" in msg
    assert seen and all(b >= a for a, b in zip(seen, seen[1:]))  # progress: t and nfev only grow
    # through gtsctl.simulate: SolverOptions.max_wall_time bounds the events path too
    with pytest.raises(GtsctlNumericalError, match="wall-clock budget max_wall_time = 0.5 s"):
        simulate("physical", t_final=1000.0, solver=SolverOptions(max_step=1e-5, max_wall_time=0.5))


def test_budget_without_progress_runs_in_the_calling_thread():
    # a budget alone (what simulate() always has) needs no worker thread: the process's
    # watchdog sets the abort slot at the deadline, and SIGINT still stops the run at once
    _warm()
    started = []
    orig_start = threading.Thread.start

    def spy(self):
        started.append(self.name)
        return orig_start(self)

    threading.Thread.start = spy
    try:
        start = time.monotonic()
        with engine_limits(max_wall_time=0.3), pytest.raises(GtsctlNumericalError, match="max_wall_time = 0.3 s spent"):
            simulate_events("physical", **LONG)
        assert time.monotonic() - start < 5.0  # 0.3 s and the next step; 5 s: a loaded machine
        timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
        start = time.monotonic()
        timer.start()
        with engine_limits(max_wall_time=600.0), pytest.raises(KeyboardInterrupt):
            simulate_events("physical", **LONG)
        timer.join()
        assert time.monotonic() - start < 5.0
    finally:
        threading.Thread.start = orig_start
    assert "gtsctl-engine" not in started  # no hand-over to a worker thread


def test_budget_holds_in_a_forked_child():
    # a process pool forks with the watchdog thread running in the parent: the child gets a fresh
    # watchdog (os.register_at_fork), so its budget still ends the run
    import multiprocessing

    _warm()
    with engine_limits(max_wall_time=600.0):  # the parent's watchdog thread is running
        simulate_events("physical", **{**LONG, "t_final": 1e-3})
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as pool:
        message = pool.apply_async(_budgeted_long_run).get(timeout=120)
    assert "max_wall_time = 0.3 s spent" in message


def _budgeted_long_run() -> str:
    try:
        with engine_limits(max_wall_time=0.3):
            simulate_events("physical", **LONG)
    except GtsctlNumericalError as exc:
        return str(exc)
    return "not stopped"


def test_cli_progress_only_on_a_terminal(capsys, monkeypatch):
    import sys

    from gtsctl.cli.simulate import _progress

    assert _progress(10.0, []) is None  # captured stderr is no terminal
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    shown = []
    show = _progress(10.0, shown)
    show(5.0, 1000, 0.5)  # the first second stays quiet
    show(5.0, 1000, 2.0)
    assert capsys.readouterr().err.startswith("\rgtsctl simulate: t = 5 of 10 s (50 %), 2 s") and shown == [5.0]

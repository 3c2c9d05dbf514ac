"""Cycle detection, and harmonic-balance predictions checked by simulation."""

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.limit_cycles.harmonic_balance import harmonic_balance
from gtsctl.limit_cycles.pid_prediction import predict_pid_loop
from gtsctl.limit_cycles.detection import compare, detect_cycle, simulate_pid_loop
from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop
from test_harmonic_balance import hand_starting_case  # independent reference (tests/ is on sys.path)


def test_detect_synthetic_cycle():
    # s = 0.3 + 2 sin(1.7 t) + a 3rd harmonic: period 2 pi/1.7, half peak-to-peak known
    t = np.linspace(0, 100, 100001)
    s = 0.3 + 2.0 * np.sin(1.7 * t) + 0.2 * np.sin(5.1 * t)
    det = detect_cycle(t, s)
    assert det.status == "cycle"
    c = det.cycle
    assert c.omega == pytest.approx(1.7, rel=1e-6)  # linear interpolation of crossings, dt = 1e-3
    # half peak-to-peak of 2 sin x + 0.2 sin 3x: max at sin x = sqrt((2 - 0.6)... ) -> numerically
    x = np.linspace(0, 2 * np.pi, 2000001)
    ref = 0.5 * np.ptp(2.0 * np.sin(x) + 0.2 * np.sin(3 * x))
    assert c.amplitude == pytest.approx(ref, rel=1e-5)
    assert c.mean == pytest.approx(0.3, abs=1e-4)  # whole periods: the sines average out


def test_detect_equilibrium_and_divergence():
    t = np.linspace(0, 50, 5001)
    assert detect_cycle(t, np.exp(-t) * np.sin(3 * t)).status == "equilibrium"
    assert detect_cycle(t, np.exp(0.5 * t) * np.sin(3 * t)).status == "diverged"
    assert detect_cycle(t, np.sin(0.05 * t)).status == "not converged"  # < 1 period in the tail
    with pytest.raises(GtsctlInputError, match="settle_fraction"):
        detect_cycle(t, t, settle_fraction=1.0)


def test_textbook_saturation_loop_by_simulation():
    # Machinery check: 8/(s^3 + 2 s^2 + 2 s + 1) with saturation(1) (python-control's
    # describing-function example; HB gives A = 3.344, omega = sqrt 2).  Independent
    # simulation of x = -H sat(x) in state space.
    H = ct.ss(ct.tf([8], [1, 2, 2, 1]))
    A, B, C = (np.asarray(m) for m in (H.A, H.B, H.C))
    t = np.linspace(0, 200, 20001)
    sol = solve_ivp(lambda t, z: A @ z - B[:, 0] * np.clip(C[0] @ z, -1, 1), (0, 200), [0.1, 0, 0],
                    t_eval=t, rtol=1e-10, atol=1e-12, max_step=0.05)
    det = detect_cycle(t, C[0] @ sol.y)
    assert det.status == "cycle"
    hb = harmonic_balance(ct.tf([8], [1, 2, 2, 1]), ct.saturation_nonlinearity(1), np.linspace(1.0001, 10, 200))
    c = hb.cycles[0]
    # Closed form (tests/test_harmonic_balance.py): Im H = 0 at omega = sqrt 2, H = -8/3, so
    # A solves (2/pi)(asin(1/A) + sqrt(1 - A^-2)/A) = 3/8 (textbook saturation DF, brentq).
    # measured: simulation A = 3.3799, omega = 1.4067; the DF is an approximation, the
    # errors (-1.1 %, +0.5 %) are bounded here at 2 % and 1 %.
    from scipy.optimize import brentq

    A_ref = brentq(lambda A: (2 / np.pi) * (np.arcsin(1 / A) + np.sqrt(1 - A**-2) / A) - 3 / 8, 1.0, 100.0)
    assert det.cycle.amplitude == pytest.approx(A_ref, rel=0.02)
    assert det.cycle.omega == pytest.approx(math.sqrt(2), rel=0.01)
    assert abs(c.amplitude - det.cycle.amplitude) / det.cycle.amplitude < 0.02
    assert abs(c.omega - det.cycle.omega) / det.cycle.omega < 0.01


@pytest.fixture
def gts_sym(params):
    """Issue 5 starting case: symmetric gap 0.05 rad, k = 0.3 N m/rad, Table 1 otherwise."""
    return params.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05)


def test_gts_starting_case_prediction_vs_simulation(gts_sym):
    loop = PIDLoop(gts_sym, PIDGains(1.0, 0.2, 0.02), r=1.0)
    sim = simulate_pid_loop(loop, t_final=100.0)
    assert sim.detection.status == "cycle"
    cmp = compare(predict_pid_loop(loop), sim)
    # Independent expectation: the phase crossover w* of the hand-derived G(s) (np.roots of
    # Im G(jw) = 0) and the textbook dead-zone DF amplitude N(A*) = -1/G(jw*) (helpers in
    # tests/test_harmonic_balance.py; w* = 2.91669 rad/s, A* = 0.147938 rad).  Tolerance 5 %:
    # the describing-function (first-harmonic) approximation error, not a solver error.
    # measured: simulation (A, omega) = (0.14305, 2.8346): A* is +3.4 %, w* +2.9 % high.
    w_ref, A_ref = hand_starting_case(gts_sym, 1.0, 0.2, 0.02)
    assert sim.cycle.omega == pytest.approx(w_ref, rel=0.05)
    assert sim.cycle.amplitude == pytest.approx(A_ref, rel=0.05)
    assert 0 < cmp.rel_err_amplitude < 0.05 and 0 < cmp.rel_err_omega < 0.05
    # Physical invariants of the detected orbit, computed here from the raw q(t):
    # (i) the period is the mean spacing of the upward zero crossings of q over the
    # detection window (linear interpolation; tolerance 1e-3 relative: the output grid
    # of >= 20 samples/s interpolated on a 2.2 s period); (ii) the symmetric dead zone is
    # odd, so the orbit is symmetric and q averages to 0 over whole periods (tolerance
    # 1e-4 A: solver tolerance and the finite number of periods).
    t, q = sim.t, sim.q
    win = (t >= sim.cycle.t_start) & (t <= sim.cycle.t_end)
    tw, qw = t[win], q[win]
    i = np.nonzero((qw[:-1] < 0) & (qw[1:] >= 0))[0]
    t_up = tw[i] - qw[i] * (tw[i + 1] - tw[i]) / (qw[i + 1] - qw[i])
    assert len(t_up) >= 5
    assert 2 * np.pi / np.mean(np.diff(t_up)) == pytest.approx(sim.cycle.omega, rel=1e-3)
    assert sim.cycle.period == pytest.approx(2 * np.pi / sim.cycle.omega, rel=1e-12)
    assert abs(sim.cycle.mean) < 1e-4 * sim.cycle.amplitude
    n = len(t_up) - 1  # whole periods between the first and last upward crossing
    seg = (t >= t_up[0]) & (t <= t_up[-1])
    assert n >= 4 and abs(np.trapezoid(q[seg], t[seg]) / (t_up[-1] - t_up[0])) < 1e-3 * sim.cycle.amplitude


def test_gts_asymmetric_prediction_vs_simulation(params):
    # Table 1 (k_r = 0.3, k_l = 0.2, alpha_r = 0.001, alpha_l = 0.002): the bias matters
    loop = PIDLoop(params, PIDGains(1.0, 0.2, 0.02), r=1.0)
    sim = simulate_pid_loop(loop, t_final=100.0)
    assert sim.detection.status == "cycle"
    cmp = compare(predict_pid_loop(loop), sim)
    pred = cmp.predicted[0]
    # measured: predicted B = -1.176e-3, simulated mean -1.140e-3 (3 %); A +5.3 %, omega +1.6 %
    # Physical: the weaker (k_l < k_r), wider (alpha_l > alpha_r) left flank lets q sit
    # left of centre, so the mean is negative; the DF bias agrees within 5 % (DF error).
    assert sim.cycle.mean < 0
    assert pred.bias == pytest.approx(sim.cycle.mean, rel=0.05)
    # A memoryless nonlinearity has a real first-harmonic gain, so omega is still the phase
    # crossover of the hand-derived G(s) (G does not depend on k or alpha); tolerance 3 %
    # (DF approximation, measured 1.6 %)
    w_ref, _ = hand_starting_case(params.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05), 1.0, 0.2, 0.02)
    assert sim.cycle.omega == pytest.approx(w_ref, rel=0.03)
    assert abs(cmp.rel_err_amplitude) < 0.07 and abs(cmp.rel_err_omega) < 0.03


@pytest.mark.parametrize("kp, ki, status", [(0.1, 0.0, "equilibrium"), (3.0, 0.2, "diverged")])
def test_gts_gains_without_cycle_by_simulation(gts_sym, kp, ki, status):
    # no harmonic-balance root for these gains (tests/test_harmonic_balance.py)
    loop = PIDLoop(gts_sym, PIDGains(kp, ki, 0.02), r=1.0)
    sim = simulate_pid_loop(loop, t_final=100.0)
    assert sim.detection.status == status and sim.cycle is None
    assert compare(predict_pid_loop(loop), sim).rel_err_omega is None


def test_diverged_run_keeps_its_mode_array_and_counts(gts_sym):
    # Kp = 3 diverges (README; the test above).  The samples up to the divergence carry the
    # engine's mode code; independent check: the dead-zone contact flag from q itself
    # (q beyond a corner of the physical dead zone, eq. 2, 1e-9 rad away from the corners)
    from gtsctl.models.dynamics import MODE_CONTACT

    sim = simulate_pid_loop(PIDLoop(gts_sym, PIDGains(3.0, 0.2, 0.02), r=1.0), t_final=100.0)
    assert sim.detection.status == "diverged"
    assert sim.mode is not None and sim.mode.shape == sim.t.shape and sim.t.size > 100
    outside = (sim.q > gts_sym.alpha_r + 1e-9) | (sim.q < -gts_sym.alpha_l - 1e-9)
    inside = (sim.q < gts_sym.alpha_r - 1e-9) & (sim.q > -gts_sym.alpha_l + 1e-9)
    assert outside.any() and inside.any()
    assert np.all((sim.mode[outside] & MODE_CONTACT) != 0) and np.all((sim.mode[inside] & MODE_CONTACT) == 0)
    # the exact counts bound the changes seen on the grid from above
    assert len(sim.events) >= sim.switch_count >= np.count_nonzero(np.diff(sim.mode)) > 0
    assert sim.metrics["events"] == len(sim.events) and "mode" in sim.to_pandas().columns
    assert sim.status == "diverged" and not sim.success and sim.metrics["cycle"] == "diverged"


def test_simulation_bad_input_and_budget(gts_sym):
    loop = PIDLoop(gts_sym, PIDGains(1.0, 0.2, 0.02))
    with pytest.raises(GtsctlInputError, match="x0"):
        simulate_pid_loop(loop, x0=[1.0, 2.0])
    with pytest.raises(GtsctlInputError, match="t_final"):
        simulate_pid_loop(loop, t_final=-1.0)
    with pytest.raises(GtsctlNumericalError, match="budget max_nfev = 1000 spent"):
        simulate_pid_loop(loop, x0=[0, 0, 1, 0], t_final=100.0, max_nfev=1000)


def test_analysis_limit_cycles_quick(tmp_path, load_analysis):
    """analysis/limit_cycles.py in quick mode writes its table and figure (3 loops, ~4 s)."""
    mod = load_analysis("limit_cycles")
    assert mod.main(["--quick", "--out", str(tmp_path)]) == 0
    rows = list(__import__("csv").DictReader(open(tmp_path / "limit_cycles.csv")))
    assert [r["sim_status"] for r in rows] == ["cycle", "cycle", "equilibrium"]
    # the prediction errors of the first two rows are the ones pinned in the tests above
    assert abs(float(rows[0]["err_A"])) < 0.05 and abs(float(rows[1]["err_A"])) < 0.07
    assert (tmp_path / "limit_cycles.png").stat().st_size > 10_000
    assert "3/3 loops" in (tmp_path / "limit_cycles.md").read_text()


def test_linearized_stick_phase_and_breakaway(gts_sym):
    # Closed form: from rest with r = 1 the load stays at 0 (q = 0 inside the gap, no mesh
    # torque), e = 1, z = t, tau = Kp + Ki t.  Eq. 3's stick rule with breakaway a1 = 1.5 N m
    # holds the motor until Kp + Ki t = a1: t* = (1.5 - 1)/0.2 = 2.5 s.  Tolerance 2e-3 s:
    # the output sampling (1e-3 s) plus the time to cross the 1e-6 rad/s band at
    # (tau - a1)/J_m.
    loop = PIDLoop(gts_sym, PIDGains(1.0, 0.2, 0.02), "two-line", r=1.0)
    sim = simulate_pid_loop(loop, t_final=3.0, t_eval=3001)
    moving = np.abs(sim.states[3]) > loop.v_stick
    t_break = sim.t[np.argmax(moving)]
    assert moving.any() and t_break == pytest.approx(2.5, abs=2e-3)
    assert np.all(sim.states[0][sim.t < 2.49] == 0.0)  # the load never moved while the motor stuck
    # no chattering: max_step = 0.01 s alone costs 6 x 300 = 1800 evaluations; measured 2324
    assert sim.nfev < 5_000


@pytest.mark.parametrize("friction", ["two-line", "stribeck"])
def test_no_stick_band_needed_on_the_engine(gts_sym, friction):
    # v_stick = 0 made the former solve_ivp integrator chatter on sign(omega_m) after the
    # breakaway (t = 2.5 s, above).  On the event engine the motor is held at omega_m = 0
    # exactly (stiction / Filippov sliding as stuck modes), so the band plays no part: the
    # runs with v_stick = 0 and the default band are the same run (bit for bit)
    loop = PIDLoop(gts_sym, PIDGains(1.0, 0.2, 0.02), friction, r=1.0, v_stick=0.0)
    a = simulate_pid_loop(loop, t_final=20.0, t_eval=1001)
    b = simulate_pid_loop(PIDLoop(gts_sym, PIDGains(1.0, 0.2, 0.02), friction, r=1.0), t_final=20.0,
                          t_eval=1001)
    assert np.array_equal(a.states, b.states) and np.any(a.states[3] == 0.0)

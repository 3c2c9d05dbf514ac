"""``gtsctl limit-cycle`` through ``main([...])``."""

import json

import pytest

from gtsctl.cli import main
from gtsctl.params import TABLE1
from test_harmonic_balance import hand_starting_case  # independent reference (tests/ is on sys.path)

BASE = ["limit-cycle", "--kp", "1.0", "--ki", "0.2", "--kd", "0.02"]


def test_json_starting_case(capsys, tmp_path):
    prm = tmp_path / "sym.toml"
    prm.write_text("k_l = 0.3\n")
    rc = main(BASE + ["--gap", "0.05", "--params", str(prm), "--t-final", "100", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["predicted"]) == 1
    p = out["predicted"][0]
    assert set(p) >= {"omega", "amplitude", "bias", "stable"}
    # Independent reference: phase crossover of the hand-derived G(s) by np.roots and the
    # textbook dead-zone DF root (tests/test_harmonic_balance.py helpers; 2.91669 rad/s,
    # 0.147938 rad).  Tolerance rel 1e-6: the JSON keeps ~repr precision, the prediction
    # agrees with the reference to 1e-8.
    w_ref, A_ref = hand_starting_case(TABLE1.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05), 1.0, 0.2, 0.02)
    assert p["omega"] == pytest.approx(w_ref, rel=1e-6) and p["amplitude"] == pytest.approx(A_ref, rel=1e-6)
    assert p["stable"] is True and p["bias"] == 0.0
    s = out["simulated"]
    # simulated vs the same references: tolerance 5 %, the describing-function
    # approximation error (measured: omega -2.8 %, A -3.3 %); mean 0 by symmetry
    # (odd dead zone), tolerance 1e-4 rad (solver tolerance, finite number of periods)
    assert s["omega"] == pytest.approx(w_ref, rel=0.05) and s["amplitude"] == pytest.approx(A_ref, rel=0.05)
    assert abs(s["mean"]) < 1e-4


def test_stiffness_option_symmetric_case_has_zero_bias(capsys):
    # --gap 0.05 --stiffness 0.3 is the symmetric case without a params file.  A
    # symmetric dead zone is odd, so its DF has no bias term (Gelb & Vander Velde ch. 2):
    # the predicted bias is 0 (tolerance 1e-9 rad); same crossover as above (rel 1e-6).
    rc = main(BASE + ["--gap", "0.05", "--stiffness", "0.3", "--t-final", "30", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["predicted"]) == 1
    p = out["predicted"][0]
    assert abs(p["bias"]) <= 1e-9
    w_ref, A_ref = hand_starting_case(TABLE1.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05), 1.0, 0.2, 0.02)
    assert p["omega"] == pytest.approx(w_ref, rel=1e-6) and p["amplitude"] == pytest.approx(A_ref, rel=1e-6)


def test_no_cycle_gives_empty_and_null(capsys, tmp_path):
    prm = tmp_path / "sym.toml"
    prm.write_text("k_l = 0.3\nalpha_r = 0.05\nalpha_l = 0.05\n")
    rc = main(["limit-cycle", "--kp", "0.1", "--ki", "0", "--kd", "0.02", "--params", str(prm),
               "--t-final", "100", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["predicted"] == [] and out["simulated"] is None
    assert out["simulation_status"] == "equilibrium"


def test_text_and_plot(capsys, tmp_path):
    png = tmp_path / "nyq.png"
    rc = main(BASE + ["--t-final", "60", "--x0", "0,0,0.01,0", "--plot", str(png)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "predicted: A=" in text and "simulated: A=" in text and "relative error" in text
    assert png.stat().st_size > 10_000  # a rendered figure, not an empty file


@pytest.mark.parametrize("argv, needle", [
    (["limit-cycle", "--kp", "1", "--ki", "0.2"], "--kd"),
    (BASE + ["--friction", "dry"], "invalid choice: 'dry'"),
    (BASE + ["--x0", "1,2"], "'1,2' must be 4 comma-separated numbers"),
    (BASE + ["--t-final", "-5"], "'-5' must be > 0"),
    (BASE + ["--gap", "-0.1"], "--gap -0.1"),
    (BASE + ["--stiffness", "0"], "--stiffness 0.0 must be > 0"),
    (BASE + ["--stiffness", "-0.3"], "--stiffness -0.3 must be > 0"),
    (BASE + ["--v-stick", "-0.5"], "'-0.5' must be >= 0"),
    (BASE + ["--params", "/nonexistent/p.toml"], "cannot read parameter file"),
])
def test_bad_input_one_line_exit_2(capsys, argv, needle):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and needle in err


def test_linearized_without_stick_band_runs(capsys):
    # --v-stick 0 made the former integrator chatter after breakaway (t = 2.5 s); the event
    # engine holds the motor at omega_m = 0 exactly, so the run is a normal one (exit 0)
    rc = main(BASE + ["--gap", "0.05", "--friction", "two-line", "--v-stick", "0", "--t-final", "20", "--json"])
    assert rc == 0
    assert json.loads(capsys.readouterr().out)["simulation_status"] == "equilibrium"


def test_linearized_with_stick_band_runs(capsys):
    # the default band holds the motor: no chattering, a normal (short) run, exit 0
    rc = main(BASE + ["--gap", "0.05", "--friction", "two-line", "--t-final", "20", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["friction"] == "two-line" and out["v_stick"] == 1e-6
    # measured: in 20 s the load rings down after the first breakaway (t = 2.5 s) while the
    # motor sticks again, so the detector reports a decay ('equilibrium'); the stick-slip
    # cycle (period ~66 s) needs t_final ~ 3000 s (see the report of this change)
    assert out["simulation_status"] == "equilibrium" and out["simulated"] is None


def test_help_has_example(capsys):
    assert main(["limit-cycle", "--help"]) == 0
    text = capsys.readouterr().out
    assert "example:" in text and "--stiffness 0.3" in text


# ---- issue 21: numbers at the extremes ---------------------------------------------------------

README_LOOP = ["limit-cycle", "--kp", "1", "--ki", "0.2", "--kd", "0.02", "--gap", "0.05"]


@pytest.mark.parametrize("stiffness", ["1e100", "1e200", "1e300"])
def test_an_unresolvable_stiffness_is_exit_3_not_a_diverged_result(capsys, stiffness):
    """Issue 21: "simulated: no cycle (diverged ... t = 0.0045 s)", exit 0, before."""
    status = main([*README_LOOP, "--stiffness", stiffness, "--t-final", "20"])
    out, err = capsys.readouterr()
    assert status == 3 and out == "" and err.count("\n") == 1, (status, err)
    assert "numerical failure" in err and "mesh stiffness" in err and f"k_r = {float(stiffness):g}" in err
    assert "diverged" not in err


def test_an_x0_beyond_the_state_limit_is_refused_as_simulate_does(capsys):
    """Issue 21: --x0 1e300,0,0,0 accepted, then "diverged at t = 0 s", exit 0."""
    assert main([*README_LOOP, "--stiffness", "0.3", "--x0", "1e300,0,0,0"]) == 2
    err_lc = capsys.readouterr().err
    assert main(["simulate", "--x0", "1e300,0,0,0", "--t-eval", "11"]) == 2
    err_sim = capsys.readouterr().err
    for err in (err_lc, err_sim):
        assert err.count("\n") == 1 and "x0" in err and "beyond the state limit 1e+08" in err, err


def test_fast_closed_loop_refuses_the_x0_simulate_refuses():
    """Issue 21: FastClosedLoop("hybrid4").simulate(x0=[1e300, 0, 0, 0]) was a numerical failure."""
    from gtsctl.errors import GtsctlInputError
    from gtsctl.simulation.fastpath import FastClosedLoop
    from gtsctl.simulation.simulator import simulate

    for call in (lambda: FastClosedLoop("hybrid4").simulate(x0=[1e300, 0, 0, 0]),
                 lambda: simulate("hybrid4", x0=[1e300, 0, 0, 0])):
        with pytest.raises(GtsctlInputError, match=r"beyond the state limit 1e\+08"):
            call()


def test_the_readme_stiffness_still_runs(capsys):
    """The guard leaves ordinary stiffness alone: k = 0.3 has a contact period of 2 pi/sqrt(45) = 0.94 s."""
    from gtsctl.models.dynamics import contact_frequency

    assert contact_frequency(TABLE1.replace(k_r=0.3, k_l=0.3).vector()) == pytest.approx(45 ** 0.5, rel=1e-12)
    assert main([*README_LOOP, "--stiffness", "0.3", "--t-final", "20", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("gap", ["1e300", "1e10", "1.0000001e8"])
def test_a_gap_beyond_the_state_limit_is_refused_before_the_run(capsys, tmp_path, gap):
    """Issue 21: --gap 1e300 printed "peak-to-peak 332 in the tail: the signal settled", exit 0 (the
    equilibrium floor is 1e-6 of the gap); from rest the motor must pass the state limit 1e8 rad
    (models.dynamics.STATE_LIMIT) to meet a flank.  Exit 2 naming the value and the bound, before the
    prediction (no figure written), and the same from a parameter file."""
    plot = tmp_path / "nyquist.png"
    assert main([*README_LOOP, "--stiffness", "0.3", "--gap", gap, "--plot", str(plot)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err, err
    assert f"alpha_r = {float(gap):g} rad" in err and "--gap" in err and "state limit 1e+08" in err
    assert list(tmp_path.iterdir()) == []
    prm = tmp_path / "wide.toml"
    prm.write_text(f"alpha_l = {gap}\n")
    assert main([*BASE, "--params", str(prm)]) == 2
    assert f"alpha_l = {float(gap):g} rad" in capsys.readouterr().err


def test_a_gap_at_the_state_limit_is_still_accepted():
    """The bound is inclusive: alpha = STATE_LIMIT builds a loop (the run may then diverge, honestly)."""
    from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop
    from gtsctl.models.dynamics import STATE_LIMIT

    loop = PIDLoop(TABLE1.replace(alpha_r=STATE_LIMIT, alpha_l=STATE_LIMIT), PIDGains(1.0, 0.2, 0.02))
    assert loop.params.alpha_r == STATE_LIMIT

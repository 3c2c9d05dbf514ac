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

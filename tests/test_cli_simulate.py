"""Tests of ``gtsctl simulate`` through ``main([...])``."""

import json

import numpy as np
import pytest

from gtsctl.cli import main


def _json(capsys):
    out = capsys.readouterr().out
    return json.loads(out)


def test_defaults_are_the_paper_scenario(capsys):
    assert main(["simulate", "--json"]) == 0
    s = _json(capsys)
    assert s["plant"] == "smooth" and s["controller"] == "fl"
    assert s["x0"] == [2.0, 0.5, 10.0, 1.0] and s["reference"] == 2.0 and s["t_final"] == 10.0
    assert s["poles"] == [[-3.0, 0.0]] * 4
    # linear-chain residual at 10 s ~ 1.5e-10 rad (test_simulate); tolerance 1e-8
    assert abs(s["steady_state_error"]) < 1e-8
    for key in ("final_state", "load_angle_final", "settling_time", "max_abs_tau", "switch_count"):
        assert key in s
    assert len(s["final_state"]) == 4


def test_text_output_and_files(tmp_path, capsys):
    csv_path, png = tmp_path / "run.csv", tmp_path / "run.png"
    assert main(["simulate", "--t-eval", "201", "--t-final", "4", "--csv", str(csv_path), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "settling time" in out and "max |tau|" in out
    data = np.loadtxt(csv_path, delimiter=",", skiprows=1)
    assert data.shape == (201, 7) and np.all(np.isfinite(data))
    assert csv_path.read_text().splitlines()[0] == "t,theta_l,omega_l,theta_m,omega_m,tau,mode"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_complex_poles_and_params_file(tmp_path, capsys):
    toml = tmp_path / "g.toml"
    toml.write_text("J_l = 0.6\n")
    assert main(["simulate", "--poles=-2+1j,-2-1j,-5,-5", "--ref", "1", "--x0", "0,0,0,0", "--t-final", "6",
                 "--t-eval", "301", "--params", str(toml), "--json"]) == 0
    s = _json(capsys)
    assert s["poles"][0] == [-2.0, 1.0]
    assert abs(s["steady_state_error"]) < 1e-4  # chain poles at -2, -5: e^-12 * poly at 6 s


def test_open_loop_chattering_is_exit_3_and_sliding_works(capsys):
    assert main(["simulate", "--controller", "none", "--engine", "ivp", "--t-final", "1"]) == 3
    err = capsys.readouterr().err
    assert "chattering" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert main(["simulate", "--controller", "none", "--t-final", "1", "--json"]) == 0  # events: the motor is held
    s = _json(capsys)
    assert s["max_abs_tau"] == 0.0 and s["final_state"][3] == 0.0


def test_events_method_counts_switches_exactly(capsys):
    assert main(["simulate", "--plant", "hybrid4", "--engine", "events", "--json", "--t-final", "3"]) == 0
    s = _json(capsys)
    assert s["switch_count_on"] == "events" and s["switch_count"] >= 1


@pytest.mark.parametrize("argv, word", [
    (["--x0", "1,2,3"], "--x0"),
    (["--x0", "1,2,3,nan"], "--x0"),
    (["--t-final", "-1"], "--t-final"),
    (["--t-final", "0"], "--t-final"),
    (["--ref", "inf"], "--ref"),
    (["--plant", "rigid"], "--plant"),
    (["--controller", "pid"], "--controller"),
    (["--t-eval", "1"], "--t-eval"),
    (["--poles", "-1,-2"], "--poles"),
    (["--poles=-2+1j,-2,-3,-4"], "conjugate"),
    (["--tau-max", "-5"], "--tau-max"),
    (["--friction", "coulomb"], "--friction"),
    (["--plant", "smooth", "--friction", "stribeck"], "friction"),
    (["--csv", "/nonexistent_dir/x.csv"], "--csv"),
    (["--plot", "/nonexistent_dir/x.png"], "--plot"),
    (["--params", "/nonexistent_dir/p.toml"], "p.toml"),
])
def test_bad_input_is_one_line_exit_2(argv, word, capsys):
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert word in err


def test_help_has_an_example(capsys):
    assert main(["simulate", "--help"]) == 0
    out = capsys.readouterr().out
    assert "example" in out and "gtsctl simulate" in out


@pytest.mark.parametrize("plant", ["hybrid4", "physical"])
def test_default_switch_count_does_not_depend_on_the_output_grid(plant, capsys):
    # Issue 4: the default method is event-driven, so the count is the same for any grid.
    counts = []
    for n in ("101", "5001"):
        assert main(["simulate", "--plant", plant, "--t-eval", n, "--json"]) == 0
        s = _json(capsys)
        assert s["switch_count_on"] == "events"
        counts.append(s["switch_count"])
    assert counts[0] == counts[1] > 0


def test_simulate_events_imports_no_python_control():
    """gtsctl simulate (engine 'events', the default) runs on the event engine: it must not pay for
    python-control's import (issue 18: 2.65 s of the 4.0 s the command took)."""
    import subprocess
    import sys

    code = ("import sys; from gtsctl.cli import main; rc = main(['simulate', '--plant', 'hybrid4', '--json']); "
            "print('heavy', sorted(m for m in ('control', 'matplotlib') if m in sys.modules), rc)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(res.stdout.split("heavy")[0])["switch_count"] == 4  # README: hybrid4, 4 switches
    assert "heavy [] 0" in res.stdout


# ---- issue 21: the cause of a failure at the extremes, named --------------------------------------
@pytest.mark.parametrize("plant", ["smooth", "hybrid4", "physical"])
@pytest.mark.parametrize("toml, words", [
    # Ts'(0) = k_r L(-rho k_r alpha_r) + k_l L(-rho k_l alpha_l) (eq. 12 at the paper's q0 = 10 - 5*2 = 0):
    # rho = 1e9: exp(-3e5) and exp(-4e5), 0 in floats; k = 1e12, rho = 20: exp(-2e10), exp(-4e10) (hand)
    ("rho = 1e9\n", ["rho = 1e+09", "rho k_r (alpha_r - q) = 3e+05", "rho k_l (q + alpha_l) = 4e+05"]),
    ("k_r = 1e12\nk_l = 1e12\n", ["k_r = 1e+12, k_l = 1e+12", "rho k_r (alpha_r - q) = 2e+10"]),
])
def test_a_singular_fl_law_is_named_not_a_diverged_state(tmp_path, capsys, plant, toml, words):
    """Issue 21: "the state diverged at t = 0 s" for a finite paper state; the cause is the FL law."""
    prm = tmp_path / "p.toml"
    prm.write_text(toml)
    assert main(["simulate", "--plant", plant, "--params", str(prm), "--t-eval", "11"]) == 3
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err.count("\n") == 1, cap.err
    assert "the FL law is singular at q = 0 rad" in cap.err and "Lg Lf^3 h = 0" in cap.err
    assert all(w in cap.err for w in words), cap.err
    assert "diverged" not in cap.err and "tau_max" in cap.err


@pytest.mark.parametrize("plant", ["smooth", "hybrid4", "physical"])
def test_an_unresolvable_stiffness_is_named_not_chattering(tmp_path, capsys, plant):
    """Issue 21: k_r = 1e12, J_m = 1e-12 gave "diverged" (smooth) or "solver crawling" (exit 3 after the budget).
    Contact period 2 pi/sqrt(k_r (1/J_m + k_g^2/J_l)) = 6.28e-12 s (hand), below 1e-9 of t_final = 10 s."""
    prm = tmp_path / "p.toml"
    prm.write_text("k_r = 1e12\nJ_m = 1e-12\n")
    assert main(["simulate", "--plant", plant, "--params", str(prm), "--t-eval", "11"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "mesh stiffness k_r = 1e+12" in err and "contact period of 6.28e-12 s" in err
    assert "chattering" not in err and "crawling" not in err and "diverged" not in err

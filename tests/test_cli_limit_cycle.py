"""``gtsctl limit-cycle`` through ``main([...])``."""

import json

import pytest

from gtsctl.cli import main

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
    # same numbers as tests/test_harmonic_balance.py / test_limit_cycle.py (starting case)
    assert p["omega"] == pytest.approx(2.9167, abs=1e-4) and p["amplitude"] == pytest.approx(0.14794, abs=1e-5)
    assert p["stable"] is True and p["bias"] == 0.0
    s = out["simulated"]
    assert s["omega"] == pytest.approx(2.8346, rel=2e-3) and s["amplitude"] == pytest.approx(0.14305, rel=2e-3)
    assert abs(s["mean"]) < 1e-4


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
    (BASE + ["--v-stick", "-0.5"], "'-0.5' must be >= 0"),
    (BASE + ["--params", "/nonexistent/p.toml"], "cannot read parameter file"),
])
def test_bad_input_one_line_exit_2(capsys, argv, needle):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and needle in err


def test_linearized_without_stick_band_fails_fast_exit_3(capsys):
    # --v-stick 0: eq. 7 without a stick phase chatters after breakaway (t = 2.5 s); the
    # progress check stops it (tests/test_limit_cycle.py) with one line naming the cause
    rc = main(BASE + ["--gap", "0.05", "--friction", "linearized", "--v-stick", "0"])
    assert rc == 3
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "sign(omega_m) chattering" in err and "--v-stick" in err


def test_linearized_with_stick_band_runs(capsys):
    # the default band holds the motor: no chattering, a normal (short) run, exit 0
    rc = main(BASE + ["--gap", "0.05", "--friction", "linearized", "--t-final", "20", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["friction"] == "linearized" and out["v_stick"] == 1e-6
    # measured: in 20 s the load rings down after the first breakaway (t = 2.5 s) while the
    # motor sticks again, so the detector reports a decay ('equilibrium'); the stick-slip
    # cycle (period ~66 s) needs t_final ~ 3000 s (see the report of this change)
    assert out["simulation_status"] == "equilibrium" and out["simulated"] is None


def test_help_has_example(capsys):
    assert main(["limit-cycle", "--help"]) == 0
    assert "example:" in capsys.readouterr().out

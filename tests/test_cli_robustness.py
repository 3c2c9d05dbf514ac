"""CLI robustness across subcommands: every bad input is one stderr line and exit 2, numerical
trouble exit 3, never a traceback; negative values after an option; warnings as one line."""

from __future__ import annotations

import json
import warnings

import matplotlib.figure
import pytest

from gtsctl.cli import build_parser, join_negative_values, main
from gtsctl.cli._common import MAX_POINTS
from gtsctl.cli.limit_cycle import MAX_T_FINAL

LOOP = ["--kp", "1", "--ki", "0.2", "--kd", "0.02"]
QUICK_SIM = ["--t-final", "1", "--t-eval", "11", "--json"]


def run(capsys, argv):
    """Exit status, stdout, stderr of ``gtsctl argv``."""
    status = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return status, out, err


def one_error(capsys, argv, status, *needles):
    """Assert ``argv`` fails with ``status`` and exactly one stderr line containing ``needles``."""
    code, out, err = run(capsys, argv)
    assert code == status, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    for needle in needles:
        assert needle in err, err
    return err


# ---- 1. --plot format and write errors -------------------------------------------------------

@pytest.mark.parametrize("argv", [
    ["simulate", "--plot", "x.txt"],
    ["limit-cycle", *LOOP, "--plot", "x.txt"],
])
def test_plot_unsupported_suffix_is_rejected_before_running(capsys, argv):
    err = one_error(capsys, argv, 2, "'x.txt'", "'txt' is not supported", "png")
    assert "error" in err


def test_plot_write_failure_names_the_path(capsys, tmp_path, monkeypatch):
    def refuse(self, *args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", refuse)
    target = tmp_path / "fig.png"
    one_error(capsys, ["simulate", *QUICK_SIM, "--plot", str(target)], 2, repr(str(target)), "Permission denied")


def test_plot_into_missing_folder_fails_before_the_run(capsys, tmp_path):
    target = str(tmp_path / "missing" / "fig.png")
    one_error(capsys, ["limit-cycle", *LOOP, "--plot", target], 2, repr(target), "cannot write")


def test_plot_supported_suffix_writes_a_file(capsys, tmp_path):
    target = tmp_path / "fig.svg"
    code, _, err = run(capsys, ["simulate", *QUICK_SIM, "--plot", str(target)])
    assert code == 0 and err == ""
    assert target.read_text().lstrip().startswith("<?xml")


# ---- 2. parameter files ----------------------------------------------------------------------

def test_params_file_not_utf8(capsys, tmp_path):
    bad = tmp_path / "b.toml"
    bad.write_bytes(b"\xff\xfe")
    one_error(capsys, ["params", "--params", str(bad)], 2, repr(str(bad)), "not UTF-8 text")


def test_params_empty_path(capsys):
    err = one_error(capsys, ["params", "--params", ""], 2, "''", "empty path")
    assert "'.'" not in err


# ---- 3. sizes that would hang or exhaust memory; empty output folder -----------------------

@pytest.mark.parametrize("sub", ["simulate", "bench"])
def test_points_capped(capsys, sub):
    one_error(capsys, [sub, "--t-eval", "100000000"], 2, "--t-eval", "'100000000'", "1_000_000")


def test_points_cap_is_inclusive():
    args = build_parser().parse_args(["simulate", "--t-eval", str(MAX_POINTS)])
    assert args.t_eval == MAX_POINTS


def test_limit_cycle_t_final_capped(capsys):
    one_error(capsys, ["limit-cycle", *LOOP, "--t-final", "1e9"], 2, "--t-final", "'1e9'", f"{MAX_T_FINAL:g}")
    args = build_parser().parse_args(["limit-cycle", *LOOP, "--t-final", str(MAX_T_FINAL)])
    assert args.t_final == MAX_T_FINAL


def test_limit_cycle_help_states_the_cap(capsys):
    assert main(["limit-cycle", "--help"]) == 0
    assert f"at most {MAX_T_FINAL:g}" in capsys.readouterr().out


@pytest.mark.parametrize("out", ["", "  "])
def test_reproduce_empty_out(capsys, tmp_path, monkeypatch, out):
    monkeypatch.chdir(tmp_path)
    one_error(capsys, ["reproduce", "--out", out, "--quick"], 2, "--out", repr(out), "empty")
    assert list(tmp_path.iterdir()) == []  # nothing written into the cwd


def test_simulate_empty_csv_is_rejected(capsys):
    one_error(capsys, ["simulate", *QUICK_SIM, "--csv", ""], 2, "--csv ''")


# ---- 4. negative values after an option ------------------------------------------------------

def _without_wall_time(obj):
    """The JSON minus its 'wall_time' entries (the only part of a run that is not deterministic)."""
    if isinstance(obj, dict):
        return {k: _without_wall_time(v) for k, v in obj.items() if k != "wall_time"}
    if isinstance(obj, list):
        return [_without_wall_time(v) for v in obj]
    return obj


@pytest.mark.parametrize("spaced, joined", [
    (["simulate", "--poles", "-1,-2,-3,-4", *QUICK_SIM], ["simulate", "--poles=-1,-2,-3,-4", *QUICK_SIM]),
    (["simulate", "--x0", "-1,0,0,0", *QUICK_SIM], ["simulate", "--x0=-1,0,0,0", *QUICK_SIM]),
    (["linearize", "--plant", "smooth", "--at", "-0.001,0,0,0", "--json"],
     ["linearize", "--plant", "smooth", "--at=-0.001,0,0,0", "--json"]),
    (["design", "--poles", "-2,-5,-1,-1", "--json"], ["design", "--poles=-2,-5,-1,-1", "--json"]),
    (["design", "--poles", "-2+1j,-2-1j,-5,-5", "--json"], ["design", "--poles=-2+1j,-2-1j,-5,-5", "--json"]),
])
def test_negative_value_without_equals_matches_the_equals_form(capsys, spaced, joined):
    # Reference: the '=' form, which argparse always parsed; the outputs must be identical.
    code, out, err = run(capsys, spaced)
    assert code == 0, err
    code_ref, out_ref, _ = run(capsys, joined)
    assert code_ref == 0
    assert _without_wall_time(json.loads(out)) == _without_wall_time(json.loads(out_ref))


def test_negative_values_reach_the_simulation(capsys):
    code, out, _ = run(capsys, ["simulate", "--x0", "-1,0,0,0", "--poles", "-1,-2,-3,-4", "--ref", "-0.5",
                                "--t-final", "0.1", "--t-eval", "3", "--json"])
    # the scenario echoed in the JSON is exactly what was typed
    summary = json.loads(out)
    assert code == 0 and summary["x0"] == [-1.0, 0.0, 0.0, 0.0] and summary["reference"] == -0.5
    assert summary["poles"] == [[-1.0, 0.0], [-2.0, 0.0], [-3.0, 0.0], [-4.0, 0.0]]


def test_negative_v_stick_reports_the_value_not_a_missing_argument(capsys):
    err = one_error(capsys, ["limit-cycle", *LOOP, "--v-stick", "-1e-6"], 2, "'-1e-6'", "must be >= 0")
    assert "expected one argument" not in err


def test_join_negative_values_only_touches_value_options():
    parser = build_parser()
    # --json takes no value: '-1' after it stays a separate token (argparse then rejects it)
    assert join_negative_values(parser, ["simulate", "--json", "-1"]) == ["simulate", "--json", "-1"]
    assert join_negative_values(parser, ["simulate", "--ref", "-.5"]) == ["simulate", "--ref=-.5"]
    assert join_negative_values(parser, ["simulate", "--ref", "-x"]) == ["simulate", "--ref", "-x"]
    assert join_negative_values(parser, ["simulate", "--", "--ref", "-1"]) == ["simulate", "--", "--ref", "-1"]
    assert join_negative_values(parser, ["linearize", "--tau", "-0.3"]) == ["linearize", "--tau=-0.3"]


def test_negative_inf_is_reported_as_not_finite(capsys):
    one_error(capsys, ["simulate", "--ref", "-inf"], 2, "'-inf'", "not a finite number")


# ---- 5. non-finite results are numerical trouble --------------------------------------------

def test_non_finite_json_is_exit_3(capsys, monkeypatch):
    import gtsctl.cli.design as design_cli

    class Fake:
        def to_dict(self):
            return {"k": [float("nan"), 1.0, 1.0, 1.0]}

    monkeypatch.setattr(design_cli, "design_outer_loop", lambda poles: Fake())
    one_error(capsys, ["design", "--json"], 3, "numerical failure", "not finite")


# ---- 6. warnings: one line each, dropped when an error follows ------------------------------

def test_simulate_unstable_poles_warn_once(capsys):
    code, out, err = run(capsys, ["simulate", "--poles", "1", *QUICK_SIM])
    assert code == 0 and json.loads(out)
    assert err.count("\n") == 1 and err.startswith("gtsctl simulate: warning:") and "Re >= 0" in err


def test_warnings_are_deduplicated_one_line_each(capsys, monkeypatch):
    import gtsctl.cli.design as design_cli

    real = design_cli.design_outer_loop

    def noisy(poles):
        for _ in range(3):
            warnings.warn("first line\n  second line", UserWarning)
        warnings.warn("overflow encountered in multiply", RuntimeWarning)
        return real(poles)

    monkeypatch.setattr(design_cli, "design_outer_loop", noisy)
    code, out, err = run(capsys, ["design", "--json"])
    assert code == 0 and json.loads(out)["M"] == pytest.approx(81.0)  # eq. 31: M = 3^4, exact
    assert err.splitlines() == ["gtsctl design: warning: first line",
                                "gtsctl design: warning: overflow encountered in multiply"]


def test_warnings_dropped_when_an_error_follows(capsys, monkeypatch):
    import gtsctl.cli.design as design_cli
    from gtsctl.errors import GtsctlNumericalError

    def fails(poles):
        warnings.warn("overflow encountered in exp", RuntimeWarning)
        raise GtsctlNumericalError("diverged")

    monkeypatch.setattr(design_cli, "design_outer_loop", fails)
    one_error(capsys, ["design"], 3, "gtsctl design: numerical failure: diverged")


def test_limit_cycle_huge_gain_is_one_line_exit_3(capsys):
    # Kp = 1e6: the former solve_ivp integrator gave up (step below spacing); the event engine
    # integrates it and finds the loop unstable (as for Kp = 3, README): simulation status
    # 'diverged', exit 0.  A spent evaluation budget is the numerical failure: one line, exit 3.
    code, out, err = run(capsys, ["limit-cycle", "--kp", "1e6", "--ki", "0.2", "--kd", "0.02", "--t-final", "10",
                                  "--json"])
    assert code == 0 and json.loads(out)["simulation_status"] == "diverged" and "RuntimeWarning" not in err
    err = one_error(capsys, ["limit-cycle", "--kp", "1", "--ki", "0.2", "--kd", "0.02", "--max-nfev", "1000"], 3,
                    "numerical failure", "max_nfev = 1000", "--max-nfev")
    assert "RuntimeWarning" not in err

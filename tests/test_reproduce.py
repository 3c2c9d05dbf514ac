"""Quick run of analysis/reproduce_paper.py (through ``gtsctl reproduce``) and its outputs."""

import csv
import importlib.util
import math
import sys
from pathlib import Path

import pytest

from gtsctl.cli import main

SCRIPT = Path(__file__).resolve().parents[1] / "analysis" / "reproduce_paper.py"


@pytest.fixture(scope="module")
def quick_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    assert main(["reproduce", "--out", str(out), "--quick"]) == 0
    return out


def test_figures_exist_and_are_png(quick_dir):
    for name in ("fig4_open_loop", "fig5_load_angle_fl", "fig6_control_torque", "fig7_four_rule"):
        data = (quick_dir / f"{name}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_metrics_are_finite_and_the_smooth_loop_tracks(quick_dir):
    with (quick_dir / "metrics.csv").open() as fh:
        rows = {row["run"]: row for row in csv.DictReader(fh)}
    assert {"smooth_fl", "hybrid4_fl", "physical_viscous_fl", "physical_stribeck_fl", "smooth_open_loop"} <= set(rows)
    for row in rows.values():
        for key in ("steady_state_error_rad", "load_angle_final_rad", "max_abs_tau_Nm"):
            assert math.isfinite(float(row[key]))
        assert int(row["mode_switches"]) >= 0
        if row["settling_time_s"]:
            assert math.isfinite(float(row["settling_time_s"]))
    # smooth plant = linear chain: |error| at 10 s ~ 1.5e-10 rad (test_simulate); tolerance 1e-8
    assert abs(float(rows["smooth_fl"]["steady_state_error_rad"])) < 1e-8
    assert rows["hybrid4_fl"]["switches_counted_on"] == "events"
    md = (quick_dir / "metrics.md").read_text()
    assert "| smooth (proposed), FL |" in md and "nan" not in md


def test_claims_have_verdicts(quick_dir):
    text = (quick_dir / "claims_vs_measured.md").read_text()
    assert text.count("**Verdict:") >= 6
    assert "steady-state error" in text and "Fig. 4 reading" in text
    assert "nan" not in text
    assert "2 a1" in text  # the standstill note


def test_bad_out_is_exit_2(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["reproduce", "--out", str(f)]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_script_has_reproduce_and_main():
    spec = importlib.util.spec_from_file_location("rp", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["rp"] = mod
    spec.loader.exec_module(mod)
    assert callable(mod.reproduce) and callable(mod.main)

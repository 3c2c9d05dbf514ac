"""Quick run of gtsctl.paper (through ``gtsctl reproduce``) and its outputs."""

import csv
import math

import pytest

from gtsctl import paper
from gtsctl.cli import main
from gtsctl.models.scenario import PAPER_REFERENCE, PAPER_T_FINAL, PAPER_X0
from gtsctl.simulation.events import fl_feedback, simulate_events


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
        if row["settling_time_s"]:
            assert math.isfinite(float(row["settling_time_s"]))
    # smooth plant = linear chain: |error| at 10 s ~ 1.5e-10 rad (test_simulate); tolerance 1e-8
    assert abs(float(rows["smooth_fl"]["steady_state_error_rad"])) < 1e-8
    assert rows["hybrid4_fl"]["switch_count_on"] == "events"
    # the switch count is read off the solution, not the 201 quick samples: the paper hybrid4 run
    # counted by the scipy back end of the event engine (DOP853, rtol 1e-10: a second
    # integrator, independent of the compiled RK45 that reproduce runs on)
    ref = simulate_events("hybrid4", fl_feedback(r=PAPER_REFERENCE), PAPER_X0, PAPER_T_FINAL, backend="scipy",
                          method="DOP853")
    assert int(rows["hybrid4_fl"]["switch_count"]) == ref.switch_count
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


def test_script_is_the_library_entry_point(load_analysis):
    """analysis/reproduce_paper.py runs gtsctl.paper's study itself, not a copy of it."""
    mod = load_analysis("reproduce_paper")
    assert mod.main is paper.main and mod.reproduce is paper.reproduce


# -- verdict functions: fed hand-made metrics, both outcomes (no simulation, fast) -----------
@pytest.fixture(scope="module")
def rp():
    return paper


def test_verdict_no_steady_state_error(rp):
    # tolerance SSE_TOL = 1e-6 rad (the claim is "no error"; the smooth run gives ~1.5e-10)
    others = {"hybrid4_fl": 1.4e-3, "physical_viscous_fl": -0.97}
    assert rp.verdict_no_steady_state_error(-1.5e-10, 3e-12, others) == "HOLDS on the smooth model only"
    assert rp.verdict_no_steady_state_error(1e-9, 1e-9, {"a": 1e-8}) == "HOLDS on every plant tested"
    assert rp.verdict_no_steady_state_error(1e-9, 1e-9, {"a": 1e-8, "b": 1.0}).startswith("HOLDS on the smooth model and on a")
    assert rp.verdict_no_steady_state_error(2e-3, 1e-12, others) == "DOES NOT HOLD"        # sse too big
    assert rp.verdict_no_steady_state_error(1e-10, 5e-5, others) == "DOES NOT HOLD"        # off the chain
    assert rp.verdict_no_steady_state_error(float("nan"), 0.0, others) == "DOES NOT HOLD"


def test_verdict_oscillation_and_open_loop(rp):
    assert rp.verdict_oscillation_eliminated(1, 11) == "HOLDS"
    assert rp.verdict_oscillation_eliminated(4, 11) == "DOES NOT HOLD"   # FL still oscillates
    assert rp.verdict_oscillation_eliminated(0, 1) == "DOES NOT HOLD"    # nothing to eliminate
    assert rp.verdict_open_loop_fluctuates(11, None).startswith("HOLDS")
    assert rp.verdict_open_loop_fluctuates(11, 2.0) == "PARTLY"
    assert rp.verdict_open_loop_fluctuates(0, 2.0) == "DOES NOT HOLD"


def test_verdict_fastest_fewest(rp):
    v, fast, few = rp.verdict_fastest_fewest({"smooth_fl": 3.3, "h": None, "p": None},
                                             {"smooth_fl": 3, "h": 4, "p": 19})
    assert (v, fast, few) == ("HOLDS as measured", "smooth_fl", "smooth_fl")
    v, fast, few = rp.verdict_fastest_fewest({"smooth_fl": 5.0, "h": 1.0}, {"smooth_fl": 9, "h": 4})
    assert (v, fast, few) == ("DOES NOT HOLD", "h", "h")
    assert rp.verdict_fastest_fewest({"smooth_fl": 5.0, "h": 1.0}, {"smooth_fl": 1, "h": 4})[0] == "PARTLY"
    # nobody settles: not "fastest" by default
    assert rp.verdict_fastest_fewest({"smooth_fl": None, "h": None}, {"smooth_fl": 9, "h": 4})[:2] == ("DOES NOT HOLD", None)


def test_verdict_four_rule_gains_standstill(rp):
    assert rp.verdict_four_rule(False, 40, 12) == "HOLDS"
    assert rp.verdict_four_rule(False, 4, 1) == "PARTLY"
    assert rp.verdict_four_rule(True, 40, 12) == "DOES NOT HOLD"
    # printed gains of eqs. 30-31; relative tolerance GAIN_RTOL = 1e-9
    assert rp.verdict_gains([81.0, 108.0, 54.0, 12.0], 81.0) == "HOLDS"
    assert rp.verdict_gains([81.0, 108.0, 54.0, 13.0], 81.0) == "DOES NOT HOLD"
    assert rp.verdict_gains([81.0, 108.0, 54.0, 12.0], 80.0) == "DOES NOT HOLD"
    assert rp.verdict_gains([81.0, 108.0, 54.0], 81.0) == "DOES NOT HOLD"
    assert rp.verdict_standstill(3.0, -0.143).startswith("A LIMITATION")
    assert rp.verdict_standstill(0.0, 1e-9).startswith("NO LIMITATION")


def test_measured_verdicts_match_the_functions(quick_dir, rp):
    # the verdict lines written in the quick run are the functions' outputs on its metrics
    with (quick_dir / "metrics.csv").open() as fh:
        rows = {row["run"]: row for row in csv.DictReader(fh)}
    text = (quick_dir / "claims_vs_measured.md").read_text()
    ext = {k: int(r["load_extrema"]) for k, r in rows.items()}
    assert f"**Verdict: {rp.verdict_oscillation_eliminated(ext['smooth_fl'], ext['smooth_open_loop'])}.**" in text
    assert "**Verdict: HOLDS.** Compared with the printed k" in text

"""analysis/robustness.py in quick mode: the table and figures are written, and the numbers
agree with what is known independently of the study."""

import csv
import math

import pytest


@pytest.fixture(scope="module")
def mod(load_analysis):
    return load_analysis("robustness")


@pytest.fixture(scope="module")
def quick(mod, tmp_path_factory):
    out = tmp_path_factory.mktemp("robustness")
    assert mod.main([str(out), "--quick"]) == 0
    with open(out / "robustness.csv") as fh:
        rows = list(csv.DictReader(fh))
    return out, rows


def test_files_written(quick):
    out, rows = quick
    for name in ("robustness.md", "robustness.csv", "robustness_traces.png", "robustness_errors.png"):
        assert (out / name).stat().st_size > 0, name
    md = (out / "robustness.md").read_text()
    assert "No steady-state error" in md and "Fewest switchings" in md and "sign(0)" in md
    assert len(rows) == len({(r["plant"], r["change"]) for r in rows}) == 3 * 5


def _row(rows, plant, change):
    (row,) = [r for r in rows if r["plant"] == plant and r["change"] == change]
    return row


def test_design_model_tracks_without_error(quick):
    # on the design model the closed loop is the linear chain (28)-(29) with unit dc gain
    # (eq. 30): the error at 10 s is e^{-3 t} polynomial terms, below 1e-6 rad
    _, rows = quick
    assert abs(float(_row(rows, "smooth", "nominal")["steady_state_error"])) < 1e-6


def test_physical_stribeck_sticks_short(quick):
    # the motor sticks with |tau| < F_s (sign(0) = 0 at rest, lab 6): the load stops short of r,
    # theta_l > r here since it starts at r and the motor at 10 rad pushes it past
    _, rows = quick
    e = float(_row(rows, "physical", "nominal")["steady_state_error"])
    assert e < -1e-3


def test_knife_edge_convention_lets_the_motor_break_away(quick):
    # sign_at_rest='torque' compensates a_i while the motor is held: above breakaway, so the
    # Stribeck motor moves on (tests/test_knife_edge.py) and the error shrinks by far
    _, rows = quick
    held = abs(float(_row(rows, "physical", "nominal")["steady_state_error"]))
    moved = abs(float(_row(rows, "physical", "sign(0)=torque")["steady_state_error"]))
    assert moved < 0.1 * held


def test_switch_counts_are_whole_and_smooth_is_fewest(quick):
    _, rows = quick
    counts = {r["plant"]: int(r["switch_count"]) for r in rows if r["change"] == "nominal"}
    # int() above checks "whole"; the order is the claim, and it is not vacuous: the hybrid4 plant
    # switches at the paper scenario's contact (4 switches on the scipy back end, README table)
    assert counts["smooth"] <= counts["hybrid4"] <= counts["physical"] and counts["hybrid4"] > 0


def test_standstill_time(mod):
    import numpy as np

    t = np.linspace(0.0, 1.0, 11)
    w = np.where(t < 0.45, 1.0, 0.0)
    assert mod.standstill_time(t, w, np.zeros_like(t)) == pytest.approx(0.5)
    assert mod.standstill_time(t, np.ones_like(t), np.zeros_like(t)) is None


def test_verdicts_on_hand_rows(mod):
    R = mod.Row
    ok = [R("smooth", "viscous", "nominal", 1e-9, 1.5, 3, 4.0, "equilibrium", None, None),
          R("hybrid4", "viscous", "nominal", 2e-3, 1.5, 5, 2.0, "equilibrium", None, None)]
    assert mod.verdict_no_steady_state_error(ok).startswith("holds only on smooth")
    bad = [R("smooth", "viscous", "nominal", 1e-3, 1.5, 3, 4.0, "equilibrium", None, None)]
    assert mod.verdict_no_steady_state_error(bad).startswith("holds on no plant")
    assert "fewest on smooth (3)" in mod.verdict_fewest_switchings(ok)
    swapped = [R("smooth", "viscous", "nominal", 0.0, 1.5, 7, None, "cycle", 0.1, 1.0),
               R("hybrid4", "viscous", "nominal", 0.0, 1.5, 4, None, "equilibrium", None, None)]
    assert "fewest on hybrid4 (4)" in mod.verdict_fewest_switchings(swapped)
    nan = [R("physical", "stribeck", "nominal", math.nan, math.nan, -1, None, "failed", None, None, "x")]
    assert mod.verdict_no_steady_state_error(nan + ok).startswith("holds only on smooth")

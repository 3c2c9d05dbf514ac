"""The labs' explorers, headless: a changed control re-simulates and changes the figure's data."""

import math

import numpy as np
import pytest

from gtsctl.labs import explore as E


def _changed(ex, line, **change):
    before = ex.line_data(line).copy()
    ex.update(**change)
    after = ex.line_data(line)
    return before.shape != after.shape or not np.array_equal(before, after)


def test_backlash_explorer_rho_and_gap():
    ex = E.BacklashExplorer()
    assert _changed(ex, "Ts", rho=5.0)
    assert not _changed(ex, "Dead", rho=50.0), "Dead(q) does not depend on rho"
    assert _changed(ex, "Dead", gap=2.0)
    # eq. 12's bound |Ts - Dead| < ln(2)/rho (backlash.smooth_dead_zone docstring)
    assert ex.info["max_error"] < math.log(2.0) / 50.0
    assert ex.info["bound"] == pytest.approx(math.log(2.0) / 50.0, rel=1e-12)


def test_friction_explorer_lines_meet_at_v_sw():
    ex = E.FrictionExplorer()
    assert _changed(ex, "stribeck", F_s=2.0)
    i = ex.info
    # the lines meet at v_sw (eq. 6): a1 + b1 v = a2 + b2 v
    assert i["a1"] + i["b1"] * i["v_sw"] == pytest.approx(i["a2"] + i["b2"] * i["v_sw"], rel=1e-9)
    assert i["a1"] == pytest.approx(2.0, rel=1e-12), "d1 is the tangent at 0+, value F_s"


def test_pole_explorer_faster_poles_more_torque():
    ex = E.PoleExplorer()
    slow = dict(ex.info)
    assert _changed(ex, "theta_l", pole=6.0)
    assert _changed(ex, "tau", pole=8.0)
    ex.update(pole=6.0)
    # the smooth loop is the linear chain; poles at -6 are faster and ask more torque than at -3
    assert ex.info["settling_time"] < slow["settling_time"]
    assert ex.info["peak_torque"] > slow["peak_torque"]
    assert "poles at -6" in ex.fig._suptitle.get_text()


def test_gap_explorer_resimulates_events():
    ex = E.GapExplorer(points=101)
    assert ex.info["hybrid4_switches"] == 4  # README table: hybrid4, 4 switches (event-driven)
    assert _changed(ex, "q", gap=2.0)
    assert ex.line_data("gap_r")[1, 0] == pytest.approx(2.0 * 0.001, rel=1e-12)


def test_stiffness_explorer_moves_the_resonance():
    ex = E.StiffnessExplorer()
    assert _changed(ex, "contact", stiffness=10.0)
    # omega_n = sqrt(k (1/J_m + k_g^2/J_l)) = sqrt(10 * 150)
    assert ex.info["omega_n"] == pytest.approx(math.sqrt(1500.0), rel=1e-12)
    assert not _changed(ex, "rigid", stiffness=3.0), "the rigid-contact reference does not depend on k"


def test_pid_explorer_gains_and_friction():
    ex = E.PIDExplorer(t_final=30.0)
    assert _changed(ex, "q", kp=2.0)
    assert _changed(ex, "q", friction="stribeck")


def test_robustness_explorer_plant_and_errors():
    ex = E.RobustnessExplorer(points=101, plant="smooth")
    assert abs(ex.info["error"]) < 1e-6  # the design model: no steady-state error (linear chain)
    assert _changed(ex, "theta_l", plant="hybrid4")
    assert _changed(ex, "theta_l", J_l_error=20.0)


def test_unknown_control_is_an_error():
    with pytest.raises(TypeError, match="unknown controls"):
        E.PoleExplorer(poles=3.0)


def test_widget_builds_and_a_change_redraws():
    pytest.importorskip("ipywidgets")
    ex = E.BacklashExplorer()
    box = ex.widget()
    before = ex.line_data("Ts").copy()
    ex.boxes["rho"].value = 5.0  # what moving the slider does
    assert ex.values["rho"] == pytest.approx(5.0)
    assert not np.array_equal(before, ex.line_data("Ts"))
    assert "rho = 5 " in ex.fig._suptitle.get_text()
    assert box.children[1] is ex.image
    png = ex.image.value
    ex.boxes["gap"].value = 2.0
    assert ex.image.value != png and ex.image.value[:8] == b"\x89PNG\r\n\x1a\n"  # a new picture

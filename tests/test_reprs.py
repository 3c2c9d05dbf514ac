"""Reprs for the shell and Jupyter: one screen of text, and an HTML table (issue 11)."""

import numpy as np
import pytest

from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.limit_cycles.detection import compare, simulate_pid_loop
from gtsctl.limit_cycles.pid_prediction import predict_pid_loop
from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop, linear_part
from gtsctl.linearization.gap_contact import gap_vs_contact
from gtsctl.linearization.linearize import linearize
from gtsctl.params import TABLE1
from gtsctl.reprs import html_summary
from gtsctl.simulation.simulator import simulate

SYM = TABLE1.replace(alpha_r=0.05, alpha_l=0.05, k_r=0.3, k_l=0.3)  # README limit-cycle table, row 1


@pytest.fixture(scope="module")
def objects():
    loop = PIDLoop(SYM, PIDGains(1.0, 0.2, 0.02), r=1.0)
    pred = predict_pid_loop(loop)
    sim = simulate_pid_loop(loop, t_final=60.0)
    return {
        "design": design_outer_loop(-3),
        "simulation": simulate(points=101),
        "linearization": linearize("smooth", [0, 0, 0, 1.0], 0.0),
        "gap_contact": gap_vs_contact("physical", TABLE1),
        "params": TABLE1,
        "loop": loop,
        "linear_part": linear_part(SYM, PIDGains(1.0, 0.2, 0.02)),
        "prediction": pred,
        "cycle": pred.cycles[0],
        "loop_simulation": sim,
        "comparison": compare(pred, sim),
    }


@pytest.mark.parametrize("name", ["design", "simulation", "linearization", "gap_contact", "params", "loop",
                                  "linear_part", "prediction", "cycle", "loop_simulation", "comparison"])
def test_every_result_has_a_short_repr_and_an_html_table(objects, name):
    obj = objects[name]
    text = repr(obj)
    lines = text.splitlines()
    assert len(lines) <= 25 and max(len(line) for line in lines) <= 240, text
    page = obj._repr_html_()
    assert page.startswith('<div class="gtsctl-summary">') and page.count("<tr>") >= 1
    assert "<script" not in page


def test_html_summary_escapes():
    page = html_summary("a<b", {"x & y": "<i>"})
    assert "a&lt;b" in page and "x &amp; y" in page and "&lt;i&gt;" in page and "<i>" not in page


def test_linear_part_repr_names_the_signal_and_the_poles(objects):
    lp = objects["linear_part"]
    assert lp.G.input_labels == ["u"] and lp.G.output_labels == ["minus_q"] and lp.G.name == "G"
    assert "poles [" in repr(lp) and len(repr(lp).splitlines()) == 1
    assert np.isfinite(lp(1j))

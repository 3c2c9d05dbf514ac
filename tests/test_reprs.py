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
        "simulation": simulate(t_eval=101),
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


# --------------------------------------------------------------------------------------
# the time results of the fast path, the event engine, the batch; the benchmark and the sweep
# --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def time_results():
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.bench import BenchResult
    from gtsctl.simulation.events import fl_feedback, simulate_events
    from gtsctl.simulation.fastpath import FastClosedLoop
    from gtsctl.sweep.run import SweepRun

    grid = np.linspace(0.0, 10.0, 101)
    table = np.zeros(20, dtype=[("index", int), ("J_l", float), ("final_error", float), ("status", int)])
    # a recorded benchmark (values as in tests/test_cli_bench.py: formatting only)
    bench = BenchResult(baseline_s=0.25, fast_s=0.0005, reference_s=0.0003, max_abs_diff=2e-15,
                        reference_max_abs_diff=3e-15, first_call_s=0.4, first_call_source="disk cache", repeat=5,
                        rtol=1e-8, atol=1e-10, n_points=1001, nfev_fast=986, backend="numba",
                        machine={"cpu": "Test CPU", "cpu_count": 2, "python": "3.11"}, batch_n=50,
                        batch_per_run_s=0.0006, batch_single_per_run_s=0.0008)
    summary = {"n_points": 20, "computed_now": 12, "resumed_from": 8, "failed": 1, "invalid": 0, "elapsed_s": 0.5,
               "points_per_s": 24.0, "executor": "serial", "workers": 1, "chunk_size": 8}
    return {
        "fast": FastClosedLoop(plant="hybrid4").simulate(t_eval=grid),
        "events": simulate_events("hybrid4", fl_feedback(r=2.0), [2.0, 0.5, 10.0, 1.0], 10.0, t_eval=101),
        "batch": run_batch(FastClosedLoop(), r=np.linspace(1.0, 3.0, 40), t_eval=grid),
        "bench": bench,
        "sweep": SweepRun(table=table, summary=summary, folder=None),
    }


@pytest.mark.parametrize("name", ["fast", "events", "batch", "bench", "sweep"])
def test_time_results_bench_and_sweep_have_a_short_repr_and_an_html_table(time_results, name):
    obj = time_results[name]
    text = repr(obj)
    lines = text.splitlines()
    assert len(lines) <= 25 and max(len(line) for line in lines) <= 240, text
    page = obj._repr_html_()
    assert page.startswith('<div class="gtsctl-summary">') and 4 <= page.count("<tr>") <= 25
    assert "<script" not in page and len(page) < 4000


def test_html_rows_carry_the_numbers(time_results):
    fast, ev, batch = time_results["fast"], time_results["events"], time_results["batch"]
    assert f"{fast.switch_count} / {len(fast.events)}" in fast._repr_html_()  # switches / events
    assert f"{ev.switch_count} / {len(ev.events)}" in ev._repr_html_()  # the one class: switches / events
    assert "40 (0 failed)" in batch._repr_html_() and "r = 1 .. 3 rad" in batch._repr_html_()
    page = time_results["bench"]._repr_html_()
    assert "500x faster" in page and "fast/reference = 1.67" in page  # 0.25 / 0.0005, 0.0005 / 0.0003
    sweep = time_results["sweep"]
    assert "20 (12 computed now, 8 resumed)" in sweep._repr_html_() and "4 columns" in repr(sweep)

"""Tests of ``gtsctl bench`` through main([...]) (no timing assertions: speed is the benchmark's job)."""

import json
import statistics

import pytest

from gtsctl.simulation import bench as bench_mod
from gtsctl.cli import main

pytest.importorskip("numba")


def test_bench_json(capsys):
    assert main(["bench", "--json", "--repeat", "5"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ["baseline_s", "fast_s", "ratio", "max_abs_diff", "reference_s", "reference_ratio",
                "reference_max_abs_diff", "first_call_s", "first_call_source", "warm_call_s", "cold_compile_s",
                "cached_compile_s", "batch_per_run_s", "batch_single_per_run_s", "batch_vs_single", "machine",
                "runs"]:
        assert key in d
    for key in ["platform", "cpu_count", "python", "numba", "control"]:
        assert key in d["machine"]
    # the agreement requirement: fast path vs input_output_response within 1e-6 rad
    assert d["max_abs_diff"] <= 1e-6
    # hand-written reference: same integrator, equations typed independently -> rounding only
    assert d["reference_max_abs_diff"] <= 1e-10
    assert len(d["runs"]["baseline_s"]) == 5 and len(d["runs"]["fast_s"]) == 5
    assert d["ratio"] == pytest.approx(d["baseline_s"] / d["fast_s"])
    assert d["reference_ratio"] == pytest.approx(d["fast_s"] / d["reference_s"])
    assert d["repeat"] == 5 and d["rtol"] == 1e-8 and d["batch_n"] == 50
    assert d["cold_compile_s"] is None  # only measured with --cold
    # the entry points against the engine (issue 18): positive times, ratios of the medians of the
    # runs reported in this one measurement (structure only; the goals are the benchmark's to show)
    assert d["entry_plant"] == "hybrid4"
    for way in ("engine", "simulate", "fastclosedloop"):
        runs = d["runs"][f"{way}_s"]
        assert len(runs) == 5 and all(t > 0.0 for t in runs)
        assert d[f"{way}_s"] == statistics.median(runs)
    assert d["simulate_over_engine"] == d["simulate_s"] / d["engine_s"] > 0.0
    assert d["fastclosedloop_over_engine"] == d["fastclosedloop_s"] / d["engine_s"] > 0.0


def test_bench_text_output(capsys, monkeypatch):
    """Formatting only: run_bench is replaced by a recorded result (the real run is tested above)."""
    machine = {"platform": "Linux-x", "cpu": "Test CPU", "cpu_count": 2, "python": "3.11", "numba": "0.68",
               "control": "0.10.2", "numpy": "2", "scipy": "1"}
    fake = bench_mod.BenchResult(
        baseline_s=0.25, fast_s=0.0005, reference_s=0.0003, max_abs_diff=2e-15, reference_max_abs_diff=3e-15,
        first_call_s=0.4, first_call_source="disk cache", repeat=5, rtol=1e-8, atol=1e-10, n_points=1001,
        nfev_fast=986, backend="numba", machine=machine, batch_n=50, batch_per_run_s=0.0006,
        batch_single_per_run_s=0.0008, entry_plant="hybrid4", engine_s=0.002, simulate_s=0.005,
        fastclosedloop_s=0.0024)
    seen = {}

    def fake_run_bench(**kw):
        seen.update(kw)
        return fake

    monkeypatch.setattr("gtsctl.cli.bench.run_bench", fake_run_bench)
    assert main(["bench", "--repeat", "6", "--rtol", "1e-9"]) == 0
    out = capsys.readouterr().out
    assert seen["repeat"] == 6 and seen["rtol"] == 1e-9 and "startup" not in seen  # --cold is its own bench
    assert "500x faster" in out  # 0.25 / 0.0005
    assert "fast/reference = 1.67" in out  # 0.0005 / 0.0003
    assert "2.00e-15 rad" in out
    assert "Test CPU (2 cpus)" in out
    assert "within 2x of reference: met" in out
    assert "0.75 x one-by-one" in out  # 0.0006 / 0.0008
    assert "2.50 x engine (goal <= 3)" in out and "1.20 x engine (goal <= 1.5)" in out  # 5/2, 2.4/2 ms


@pytest.mark.parametrize("argv,match", [
    (["bench", "--repeat", "4"], "must be an integer >= 5"),
    (["bench", "--repeat", "x"], "not an integer"),
    (["bench", "--rtol", "0"], "must be in"),
    (["bench", "--batch", "-1"], ">= 0"),
])
def test_bench_bad_arguments(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1


def test_bench_help_has_example(capsys):
    assert main(["bench", "--help"]) == 0
    assert "example: gtsctl bench" in capsys.readouterr().out


def test_bench_without_numba_exits_2_with_the_install_command(capsys, monkeypatch):
    # A missing optional extra is not numerical trouble: one line, exit 2, the pip command.
    monkeypatch.setattr("gtsctl.simulation.fastpath.numba_available", lambda: False)
    assert main(["bench", "--json"]) == 2
    err = capsys.readouterr().err
    assert "needs numba" in err and "gtsctl[fast]" in err and err.count("\n") == 1


def test_bench_events_json(capsys):
    # the event-exact engine on hybrid4: both back ends see the same switches (the scipy
    # back end as the independent implementation; same RK45 method, rtol 1e-8: agreement to
    # the event-location rounding, bound 1e-6), every random start of the batch finishes
    assert main(["bench", "--plant", "hybrid4", "--json", "--repeat", "5", "--t-eval", "101",
                 "--events-batch", "10"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ["iop_s", "events_scipy_s", "events_fast_s", "ivp_fast_s", "events_ratio", "events_vs_ivp",
                "events_max_abs_diff", "switch_count_scipy", "switch_count_fast", "events_batch_per_run_s",
                "machine", "runs"]:
        assert key in d
    assert d["switch_count_scipy"] == d["switch_count_fast"] > 0
    assert d["events_max_abs_diff"] <= 1e-6
    assert d["events_ratio"] == pytest.approx(d["events_scipy_s"] / d["events_fast_s"])
    assert d["events_batch_n"] == 10 and d["events_batch_ok"] == 10
    assert len(d["runs"]["events_fast_s"]) == 5


def test_bench_friction_needs_plant(capsys):
    assert main(["bench", "--friction", "stribeck"]) == 2
    err = capsys.readouterr().err
    assert "--friction stribeck" in err and err.count("\n") == 1

"""benchmarks/sweep_throughput.py in quick mode: the README's throughput table can be re-measured."""

import importlib.util
import json
from pathlib import Path

import pytest

pytest.importorskip("numba")

PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "sweep_throughput.py"


def test_quick_mode_writes_the_table_and_checks_identity(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("sweep_throughput", PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--quick", "--no-dask", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| sweep 2 workers, 1001 samples | 250 |" in out and "| sweep 2 workers, 101 samples | 250 |" in out
    assert "theta_l(10 s) =" in out
    res = json.loads((tmp_path / "throughput.json").read_text())
    assert res["workers_identical"] is True
    assert {r["way"] for r in res["rows"]} >= {"sweep 1 worker, 1001 samples", "sweep 2 workers, 101 samples",
                                             "loop of simulate(), 1001 samples"}
    assert all(r["points_per_s"] > 0 for r in res["rows"])
    # the probe is one of the two known outcomes of the paper scenario (README: events vs plain RK45)
    assert abs(res["theta_l_10"] - 1.998579) < 1e-5 or abs(res["theta_l_10"] - 3.7535) < 1e-4

"""benchmarks/sweep_throughput.py runs: the README's throughput table can be re-measured."""

import importlib.util
import json
from pathlib import Path

import pytest

from gtsctl.models.scenario import PAPER_REFERENCE, PAPER_T_FINAL, PAPER_X0
from gtsctl.simulation.events import fl_feedback, simulate_events

pytest.importorskip("numba")

PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "sweep_throughput.py"


def test_the_benchmark_writes_the_table_and_checks_identity(tmp_path, capsys):
    """The script runs end to end on a small sweep (40 points: 10 gaps x 4 draws, one grid, no Dask; the README's
    figures come from its full run): the table, the 1- vs 2-worker identity, and its probe.
    No speed is checked (a benchmark, not a timed test)."""
    spec = importlib.util.spec_from_file_location("sweep_throughput", PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--points", "40", "--singles", "2", "--samples", "101", "--no-dask", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| sweep 1 worker, 101 samples | 40 |" in out and "| sweep 2 workers, 101 samples | 40 |" in out
    res = json.loads((tmp_path / "throughput.json").read_text())
    assert res["workers_identical"] is True and res["dask_identical"] is None
    assert [r["way"] for r in res["rows"]] == ["sweep 1 worker, 101 samples", "sweep 2 workers, 101 samples",
                                               "loop of simulate(), 101 samples",
                                               "loop of FastClosedLoop.simulate(), 101 samples"]
    # the probe is event-exact: theta_l(10 s) of the paper hybrid4 run from the scipy back end of the
    # event engine (DOP853, an independent integrator), within the engine-agreement bound 1e-7 rad
    ref = simulate_events("hybrid4", fl_feedback(r=PAPER_REFERENCE), PAPER_X0, PAPER_T_FINAL, method="DOP853",
                          backend="scipy")
    assert res["event_exact"] is True and abs(res["theta_l_10"] - ref.x[0, -1]) <= 1e-7

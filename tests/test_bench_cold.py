"""``gtsctl bench --cold``: the first call measured in fresh processes.

One configuration end to end (a cold compile in a fresh process: about half a minute on
2 cores), plus the table's formatting and the refusals.  Never a speed threshold: the
figures are the README's, measured by the command; here their structure and their
consistency (a cold process compiles and says so, a cached one does not).
"""

from __future__ import annotations

import os

import pytest

from gtsctl.cli import main
from gtsctl.errors import GtsctlInputError
from gtsctl.simulation import bench_cold

pytest.importorskip("numba")


@pytest.mark.slow
def test_one_configuration_cold_then_cached():
    lines = []
    d = bench_cold.run_cold_bench(["hybrid4"], cli=False, progress=lines.append)
    assert len(lines) == 1 and lines[0].startswith("hybrid4: cold first call ")  # never minutes in silence
    cold, cached = d["configs"]["hybrid4"]["cold"], d["configs"]["hybrid4"]["cached"]
    assert cold["notice"] and not cached["notice"]       # the compile is announced, the load is silent
    assert cold["first_call_s"] > cached["first_call_s"] > cached["warm_call_s"] > 0.0
    assert cold["maxrss_mb"] > 0 and cached["process_s"] > cached["first_call_s"]
    assert d["machine"]["cpu_count"] == os.cpu_count() and isinstance(d["load_before"], float)
    assert "| hybrid4 |" in bench_cold.cold_table(d)


def test_unknown_configuration_is_refused():
    with pytest.raises(GtsctlInputError, match="'gpu'"):
        bench_cold.run_cold_bench(["gpu"])


def test_cold_with_plant_is_refused_in_one_line(capsys):
    assert main(["bench", "--cold", "--plant", "hybrid4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--cold" in err[0]

"""Quick run of analysis/identify_coverage.py (issue 20, item 5): seeded round trips, a few trials.

References: the truth of each trial is drawn by the script, independently of the fit's start
(Table 1); the gap bound (relative error <= 5 %) is the issue's.  With 3 trials a coverage
fraction says little: the test checks that every interval of these trials holds the truth
and that the table is written; the 100-trial table is in the README.
"""

import pytest

pytest.importorskip("numba")


@pytest.fixture(scope="module")
def quick(load_analysis, tmp_path_factory):
    out = tmp_path_factory.mktemp("coverage")
    return out, load_analysis("identify_coverage").run(out, quick=True)


def test_quick_round_trips_cover_the_truth(quick):
    out, result = quick
    rows = result["rows"]
    assert len(rows) == 3 and not any(r["failed"] for r in rows)
    for name, s in result["summary"].items():
        assert s["coverage"] == 1.0, name
    assert result["gap_within_5pct"] == 1.0


def test_the_table_is_written(quick):
    out, _ = quick
    md = (out / "coverage.md").read_text()
    assert "| alpha_l |" in md and "load average" in md and "nan" not in md
    assert (out / "coverage_trials.csv").read_text().startswith("seed,")

"""gtsctl.sweep.run / store / studies: values, failures, executors, resume, progress."""

import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from gtsctl.errors import GtsctlInputError
from gtsctl.params import TABLE1
from gtsctl.simulation.fastpath import FastClosedLoop
from gtsctl.simulation.metrics import settling_time
from gtsctl.sweep import load_results, run_sweep
from gtsctl.sweep.run import PLAIN_INTERVAL, Progress, execute
from gtsctl.sweep.store import chunk_files
from gtsctl.sweep.studies import STATUS_FAILED, STATUS_INVALID

pytest.importorskip("numba")

HYBRID = {
    "study": {"kind": "closed-loop", "plant": "hybrid4", "points": 201},
    "parameters": {"gap": [0.001, 0.004], "J_l_error": {"distribution": "uniform", "low": -0.2, "high": 0.2}},
    "sampling": {"seed": 5, "samples": 3},
}


def _columns(table):
    return {k: np.asarray(table[k]) for k in table.columns}


def assert_tables_identical(a, b):
    a, b = _columns(a), _columns(b)
    assert list(a) == list(b)
    for k in a:
        if a[k].dtype.kind == "f":
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)  # NaN == NaN here; values bit for bit
        else:
            assert (a[k] == b[k]).all(), k


def test_closed_loop_rows_are_the_single_runs():
    """Each row equals FastClosedLoop.simulate of that point (an independent call path: simulate_one)."""
    table = run_sweep(HYBRID, progress=False)
    assert len(table) == 6 and list(table["index"]) == list(range(6))
    t = np.linspace(0.0, 10.0, 201)
    for _, row in table.iterrows():
        prm = TABLE1.replace(alpha_r=row.gap, alpha_l=row.gap, J_l=0.5 * (1 + row.J_l_error))
        res = FastClosedLoop(plant="hybrid4", params=prm, design_params=TABLE1).simulate(t_eval=t, r=2.0)
        e = res.theta_l[-1] - 2.0
        assert row.status == 0 and row.reason == ""
        assert row.final_error == pytest.approx(e, abs=1e-12)  # same integrator, same steps
        assert row.abs_final_error == pytest.approx(abs(e), abs=1e-12)
        # peak_torque bounds every sample (it is read off the dense solution between them)
        assert np.max(np.abs(res.tau)) <= row.peak_torque + 1e-12
        assert row.final_omega_m == pytest.approx(res.x[3, -1], abs=1e-12)
        assert math.isnan(row.settling_time) and settling_time(t, res.theta_l, 2.0) is None  # hybrid4: never
        assert row.stuck == (abs(res.x[3, -1]) <= 1e-3 and abs(e) > 1e-3)  # the documented default thresholds
        assert row.nfev == res.nfev
        assert row.mode_changes == np.count_nonzero(np.diff(res.outputs["mode"]))


def test_switch_count_is_the_engines_or_minus_one():
    from gtsctl.simulation.batch import run_batch

    table = run_sweep(HYBRID, progress=False)
    plants = [TABLE1.replace(alpha_r=g, alpha_l=g, J_l=0.5 * (1 + e)) for g, e in zip(table.gap, table.J_l_error)]
    b = run_batch(FastClosedLoop(plant="hybrid4"), params=plants, t_eval=np.linspace(0.0, 10.0, 201))
    counts = getattr(b, "switch_count", None)  # the event-exact path counts; the state-decided one does not
    expected = np.full(len(plants), -1) if counts is None else np.asarray(counts)
    np.testing.assert_array_equal(table.switch_count, expected)


def test_event_count_is_the_single_event_runs():
    """event_count of a row equals len(simulate_events(...).events) of that point: the event
    front end, one run at a time with its own timeline (not run_batch), same law and tolerances."""
    from gtsctl.models.scenario import PAPER_X0
    from gtsctl.simulation.events import fl_feedback, simulate_events
    from gtsctl.simulation.fastpath import DEFAULT_ATOL, DEFAULT_RTOL

    table = run_sweep(HYBRID, progress=False)
    law = fl_feedback(-3, 2.0, params=TABLE1)  # design = "nominal": the controller is designed on Table 1
    want = []
    for _, row in table.iloc[[0, 2, 5]].iterrows():  # both gaps, three J_l draws
        prm = TABLE1.replace(alpha_r=row.gap, alpha_l=row.gap, J_l=0.5 * (1 + row.J_l_error))
        single = simulate_events("hybrid4", law, PAPER_X0, 10.0, params=prm, method="RK45", rtol=DEFAULT_RTOL,
                                 atol=DEFAULT_ATOL, t_eval=201)
        assert row.status == 0 and row.switch_count == single.switch_count
        want.append(len(single.events))
    assert table.event_count.iloc[[0, 2, 5]].tolist() == want
    assert min(want) > 0  # not vacuous: the hybrid4 loop has events at every point
    assert (table.event_count >= table.switch_count).all()  # every switch is an event


def test_an_old_folder_without_event_count_is_refused_on_resume_and_still_reads(tmp_path):
    """A sweep begun before event_count was a default metric: --resume names the real cause in
    one line (the code changed, not the spec), and load_results reads the folder without it."""
    from gtsctl.sweep.options import METRICS

    old_metrics = [m for m in METRICS["closed-loop"] if m != "event_count"]  # the default list before
    old = {**HYBRID, "study": {**HYBRID["study"], "metrics": old_metrics}}
    out = tmp_path / "s"
    run_sweep(old, out=out, progress=False)
    manifest = out / "manifest.json"
    data = json.loads(manifest.read_text())
    data["code"] = "0" * 64  # written by the gtsctl before this column
    manifest.write_text(json.dumps(data))
    with pytest.raises(GtsctlInputError, match="computing code changed") as err:
        run_sweep(HYBRID, out=out, resume=True, progress=False)
    assert "\n" not in str(err.value) and "spec changed" not in str(err.value)
    table = load_results(out)
    assert "event_count" not in table.columns and "switch_count" in table.columns
    assert_tables_identical(table, run_sweep(old, progress=False))


def test_failed_and_invalid_points_are_rows_with_a_reason():
    spec = {"study": {"kind": "closed-loop", "plant": "smooth", "design": "matched", "points": 101},
            "parameters": {"rho": [20.0, 1e8], "b1": [-2.2, 0.05], "b2": [0.1, 0.0]}}
    table = run_sweep(spec, progress=False)
    assert len(table) == 8
    invalid = (table.b1 == 0.05) & (table.b2 == 0.0)  # v_sw = (a1 - a2)/(b2 - b1) < 0: eq. 6 refuses it
    assert (table.status[invalid] == STATUS_INVALID).all()
    assert table.reason[invalid].str.contains("v_sw").all()
    valid = ~invalid
    # rho = 1e8: the smooth dead zone is nearly flat in the gap, the FL law (designed on it) blows up
    bad = valid & (table.rho == 1e8)
    # a non-zero code of the engine (1-3 for the state-decided RK45; the event engine has its own codes)
    assert bad.sum() == 3 and (table.status[bad] != 0).all() and (table.status[bad] != STATUS_INVALID).all()
    assert (table.reason[bad].str.len() > 20).all()
    assert table.final_error[bad | invalid].isna().all()
    good = valid & (table.rho == 20.0)
    assert (table.status[good] == 0).all() and np.isfinite(table.final_error[good]).all()


def test_folder_memory_and_structured_array_agree(tmp_path):
    mem = run_sweep(HYBRID, progress=False)
    arr = run_sweep(HYBRID, out=tmp_path / "s", progress=False, chunk_size=4, as_frame=False)
    assert isinstance(arr, np.ndarray) and arr.dtype.names[0] == "index"
    assert sorted(chunk_files(tmp_path / "s")) == [0, 1]  # 6 points in chunks of 4
    for k in mem.columns:
        np.testing.assert_array_equal(np.asarray(mem[k]), arr[k], err_msg=k)
    assert_tables_identical(load_results(tmp_path / "s"), mem)
    assert (tmp_path / "s" / "summary.json").exists()


def test_two_workers_give_the_serial_table():
    assert_tables_identical(run_sweep(HYBRID, workers=2, chunk_size=2, progress=False),
                            run_sweep(HYBRID, progress=False))


def test_resume_recomputes_only_missing_chunks(tmp_path):
    out = tmp_path / "s"
    full = run_sweep(HYBRID, out=out, chunk_size=2, progress=False)
    files = chunk_files(out)
    files[0].unlink()
    files[2].unlink()
    with pytest.raises(GtsctlInputError, match="2 of 3 chunks missing|chunks missing"):
        load_results(out)
    res = execute(HYBRID, out, resume=True, chunk_size=2, progress=False)
    assert res.summary["computed_now"] == 4 and res.summary["resumed_from"] == 2
    assert_tables_identical(res.table, full)


def test_a_folder_with_a_sweep_needs_resume_and_the_same_spec(tmp_path):
    out = tmp_path / "s"
    run_sweep(HYBRID, out=out, progress=False)
    with pytest.raises(GtsctlInputError, match="already holds a sweep"):
        run_sweep(HYBRID, out=out, progress=False)
    changed = {**HYBRID, "sampling": {"seed": 6, "samples": 3}}
    with pytest.raises(GtsctlInputError, match=r"spec changed .*sampling\.seed"):
        run_sweep(changed, out=out, resume=True, progress=False)
    with pytest.raises(GtsctlInputError, match="chunk_size"):
        run_sweep(HYBRID, out=out, resume=True, chunk_size=5, progress=False)


def test_dask_local_cluster_gives_the_local_table():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        via_dask = run_sweep(HYBRID, dask=cluster.scheduler_address, chunk_size=2, progress=False)
    assert_tables_identical(via_dask, run_sweep(HYBRID, progress=False))


def test_dask_address_that_does_not_answer_is_an_input_error(monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr("gtsctl.sweep.run.DASK_CONNECT_TIMEOUT", 1.0)
    with pytest.raises(GtsctlInputError, match="cannot connect"):
        run_sweep(HYBRID, dask="tcp://127.0.0.1:9", progress=False)  # port 9 (discard): nothing listens


def test_limit_cycle_study_matches_the_direct_prediction():
    from gtsctl.limit_cycles.pid_prediction import predict_pid_loop
    from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop

    spec = {"study": {"kind": "limit-cycle", "ki": 0.2, "kd": 0.02, "r": 1.0},
            "parameters": {"kp": [1.0, 3.0], "gap": [0.05], "stiffness": [0.3]}}
    table = run_sweep(spec, progress=False)
    prm = TABLE1.replace(alpha_r=0.05, alpha_l=0.05, k_r=0.3, k_l=0.3)
    direct = predict_pid_loop(PIDLoop(prm, PIDGains(1.0, 0.2, 0.02), r=1.0))
    c = max((c for c in direct.cycles if c.stable), key=lambda c: c.amplitude)
    row = table.iloc[0]
    assert row.pred_amplitude == c.amplitude and row.pred_omega == c.omega
    # README limit-cycle table: symmetric gap 0.05 rad, k = 0.3, Kp = 1, Ki = 0.2 -> A = 0.1479 rad, 2.917 rad/s
    assert row.pred_amplitude == pytest.approx(0.1479, abs=5e-5) and row.pred_omega == pytest.approx(2.917, abs=5e-4)
    assert bool(row.pred_stable)
    assert not table.iloc[1].pred_stable  # README: Kp = 3 -> no cycle (the contact loop is unstable)


def test_a_failing_limit_cycle_simulation_is_recorded():
    spec = {"study": {"kind": "limit-cycle", "kp": 1.0, "ki": 0.2, "kd": 0.02, "friction": "viscous",
                      "simulate": True, "predict": False, "t_final": 5000.0},
            "parameters": {"gap": [0.05]}}
    row = run_sweep(spec, progress=False).iloc[0]
    # the cycle costs ~1300 evaluations per simulated second: the default budget of 2e6 is spent
    # near t = 1500 s (eq. 7 without a stick phase no longer chatters: the engine sticks exactly)
    assert row.status == STATUS_FAILED and "budget" in row.reason and math.isnan(row.sim_omega)


class _Stream(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


def test_progress_is_plain_lines_off_a_terminal(monkeypatch):
    clock = iter([0.0, 10.0, 10.5, 20.0])
    monkeypatch.setattr("gtsctl.sweep.run.time.perf_counter", lambda: next(clock))
    s = _Stream(tty=False)
    p = Progress(total=4000, initial=1000, stream=s)  # t0 = 0
    p.update(1000)  # t = 10: 1000 new points in 10 s -> 100 points/s, 2000 left -> ETA 20 s
    p.update(500)   # t = 10.5: within PLAIN_INTERVAL of the last line, no line
    p.close()       # t = 20: 1500 in 20 s = 75 points/s, 1500 left -> 20 s
    lines = s.getvalue().splitlines()
    assert PLAIN_INTERVAL > 0.5
    assert lines == ["sweep: 2000/4000 points (50.0 %), 100 points/s, elapsed 0:00:10, ETA 0:00:20",
                     "sweep: 2500/4000 points (62.5 %), 75 points/s, elapsed 0:00:20, ETA 0:00:20"]


def test_progress_is_a_tqdm_bar_on_a_terminal():
    pytest.importorskip("tqdm")
    s = _Stream(tty=True)
    p = Progress(total=100, stream=s)
    p.update(40)
    p.close()
    out = s.getvalue()
    assert "\r" in out and "100/100" not in out and "40/100" in out and "pt" in out


def test_resume_refuses_a_changed_engine(tmp_path, monkeypatch):
    """A sweep begun with one version of the computing code is not finished with another."""
    out = tmp_path / "s"
    run_sweep(HYBRID, out=out, progress=False)
    monkeypatch.setattr("gtsctl.sweep.run.code_fingerprint", lambda: "0" * 64)
    with pytest.raises(GtsctlInputError, match="computing code changed"):
        run_sweep(HYBRID, out=out, resume=True, progress=False)


def test_code_fingerprint_follows_the_simulation_sources_only(tmp_path, monkeypatch):
    import shutil

    import gtsctl
    from gtsctl.sweep import store

    root = tmp_path / "gtsctl"
    shutil.copytree(Path(gtsctl.__file__).resolve().parent, root, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(gtsctl, "__file__", str(root / "__init__.py"))
    before = store.code_fingerprint()
    (root / "cli" / "sweep.py").write_text("# the CLI does not compute values\n")
    assert store.code_fingerprint() == before
    batch = root / "simulation" / "batch.py"
    text = batch.read_text()
    batch.write_text("\n\n# a comment and two blank lines: no change of meaning\n" + text.replace('"""', '"""Edited. ', 1))
    assert store.code_fingerprint() == before  # docstrings, comments and line numbers do not count
    batch.write_text(text + "\nCHANGED = 1\n")
    assert store.code_fingerprint() != before


def test_code_fingerprint_digest_cache_changes_nothing(tmp_path, monkeypatch):
    """The digests kept on disk (by the sha256 of each module's bytes) give the fingerprint the sources give;
    a corrupt or missing cache file is recomputed, not trusted."""
    from gtsctl.simulation import kernel_cache
    from gtsctl.sweep import fingerprint as store

    monkeypatch.setenv(kernel_cache.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(kernel_cache, "_ROOT", [])
    monkeypatch.setattr(store, "_DIGESTS", {})
    fresh = store.code_fingerprint()  # no cache file: every module parsed
    path = store._digest_file()
    assert path.parent == tmp_path and len(json.loads(path.read_text())) > 10
    store._DIGESTS.clear()
    assert store.code_fingerprint() == fresh  # from the file
    path.write_text("{not json")
    store._DIGESTS.clear()
    assert store.code_fingerprint() == fresh
    assert json.loads(path.read_text())  # rewritten


def test_without_pandas_the_table_is_a_structured_array(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    table = run_sweep(HYBRID, progress=False)
    assert isinstance(table, np.ndarray) and table.dtype.names[:3] == ("index", "gap", "J_l_error")
    assert table.shape == (6,) and table["status"].tolist() == [0] * 6


def _die(job):  # a pool worker that dies mid-chunk (as under the OOM killer)
    import os

    os._exit(9)


def test_a_dead_pool_worker_is_a_one_line_failure(tmp_path, monkeypatch):
    from gtsctl.errors import GtsctlNumericalError

    monkeypatch.setattr("gtsctl.sweep.run._run_chunk", _die)
    with pytest.raises(GtsctlNumericalError, match="worker process died.*--resume"):
        run_sweep(HYBRID, out=tmp_path / "s", workers=2, chunk_size=2, progress=False)


# ---- issue 21 -------------------------------------------------------------------------------

SMOOTH_2 = {"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
            "parameters": {"J_l_error": [-0.1, 0.1]}}


def test_dask_without_dask_installed_is_one_line_before_anything_is_written(tmp_path, monkeypatch):
    """Issue 21: a raw ModuleNotFoundError before, and a manifest left behind."""
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)  # `import distributed` raises ImportError
    from gtsctl.errors import MissingDependencyError

    with pytest.raises(MissingDependencyError) as exc:
        run_sweep(SMOOTH_2, tmp_path / "o", dask="tcp://127.0.0.1:8786", progress=False)
    text = str(exc.value)
    assert "\n" not in text and "dask.distributed" in text and "pip install 'gtsctl[dask]'" in text
    assert not (tmp_path / "o").exists()


def test_workers_are_bounded_as_at_the_command_line():
    """Issue 21: run_sweep(workers=1000) had no upper bound; the CLI caps --workers at 256."""
    from gtsctl.cli.sweep import _workers
    from gtsctl.sweep.run import MAX_WORKERS

    assert MAX_WORKERS == 256 and _workers("256") == 256
    with pytest.raises(GtsctlInputError, match=r"workers = 1000 must be an integer <= 256"):
        run_sweep(SMOOTH_2, workers=1000, progress=False)


def test_sweep_files_follow_the_umask(tmp_path):
    """Issue 21: mkstemp's 0600 was kept; a file gets 0666 less the umask, as open() gives."""
    import os

    old = os.umask(0o022)
    try:
        run_sweep(SMOOTH_2, tmp_path / "o", progress=False)
        (tmp_path / "plain").write_text("x")
    finally:
        os.umask(old)
    expected = (tmp_path / "plain").stat().st_mode & 0o777
    assert expected == 0o644
    files = [p for p in (tmp_path / "o").rglob("*") if p.is_file()]
    assert sorted(p.name for p in files) == ["c000000.npz", "manifest.json", "summary.json"]
    for p in files:
        assert p.stat().st_mode & 0o777 == expected, p


def test_the_last_progress_line_is_printed_once():
    """Issue 21: every sweep printed its last line twice (update, then close, at the same count)."""
    s = _Stream(tty=False)
    run = execute(SMOOTH_2, progress=True, stream=s, as_frame=False)
    lines = s.getvalue().splitlines()
    assert run.summary["n_points"] == 2
    assert len(lines) == 1 and lines[0].startswith("sweep: 2/2 points (100.0 %)"), lines


def test_an_interrupt_before_the_first_chunk_leaves_no_folder(tmp_path, monkeypatch):
    """A failure before any chunk is written removes what the run created (manifest, chunks/, folder)."""
    def boom(job):
        raise KeyboardInterrupt

    monkeypatch.setattr("gtsctl.sweep.run._run_chunk", boom)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(SMOOTH_2, tmp_path / "new" / "o", progress=False)
    assert list(tmp_path.iterdir()) == []


def test_a_spent_budget_names_the_spec_key_not_a_cli_option():
    """Issue 21: limit-cycle rows advised --max-nfev, which gtsctl sweep has no option for."""
    spec = {"study": {"kind": "limit-cycle", "kp": 1.0, "ki": 0.2, "kd": 0.02, "simulate": True, "predict": False,
                      "t_final": 100.0, "max_nfev": 1000},
            "parameters": {"gap": [0.05]}}
    row = run_sweep(spec, progress=False).iloc[0]
    # 1000 evaluations are spent within the first seconds (the cycle costs ~1300 per simulated second)
    assert row.status == STATUS_FAILED and "max_nfev = 1000 spent" in row.reason
    assert "study.max_nfev" in row.reason and "study.t_final" in row.reason and "--" not in row.reason
    with pytest.raises(GtsctlInputError, match="study.max_nfev"):
        run_sweep({**spec, "study": {**spec["study"], "max_nfev": 0}}, progress=False)


DENSE_CASES = [
    # plant, friction; issue 21: simulate() gives max |tau| = 1.4477 (Stribeck; 1.622 until stop 28, a parabola
    # across a jump) and 1.539 (hybrid4) N m at any grid, the sweep gave 1.189 / 1.446 / 1.448 and
    # 1.500 / 1.522 / 1.539 at 101 / 1001 / 100000 points
    ("physical", "stribeck"),
    ("hybrid4", "two-line"),
    ("smooth", "two-line"),  # settles: README 3.26 s
]


@pytest.mark.parametrize("plant, friction", DENSE_CASES, ids=[c[0] for c in DENSE_CASES])
def test_peak_torque_and_settling_time_do_not_depend_on_points(plant, friction):
    """Issue 21: the sweep's extrema and crossings come from the dense solution, as simulate()'s do.

    With simulate()'s tolerances (SolverOptions: rtol 1e-8, atol 1e-10) the sweep's row is the same
    solution as simulate(): equal to 1e-12 (an independent call path: simulate_events, its own law).
    """
    from gtsctl.simulation.simulator import SolverOptions, simulate

    ref = simulate(plant=plant, friction=friction, solver=SolverOptions(rtol=1e-8, atol=1e-10)).summary()
    rows = []
    for points in (101, 1001, 100000):
        spec = {"study": {"kind": "closed-loop", "plant": plant, "friction": friction, "points": points,
                          "rtol": 1e-8, "atol": 1e-10, "metrics": ["peak_torque", "settling_time"]},
                "parameters": {"J_l_error": [0.0]}}
        rows.append(run_sweep(spec, progress=False, as_frame=False)[0])
    peaks = [float(r["peak_torque"]) for r in rows]
    settle = [float(r["settling_time"]) for r in rows]
    assert all(r["status"] == 0 for r in rows)
    assert peaks[0] == peaks[1] == peaks[2]  # the samples play no part: bit for bit
    np.testing.assert_array_equal(settle[0], settle)
    assert peaks[0] == pytest.approx(ref["max_abs_tau"], rel=1e-12, abs=1e-12)
    ts = ref["settling_time"]
    assert (ts is None and math.isnan(settle[0])) or settle[0] == pytest.approx(ts, abs=1e-9)
    # issue 21 (hybrid4 1.539; smooth: bad-inputs.md 1.5713); physical/Stribeck 1.4477, the left limit at its
    # omega_m = 0 event (test_dense_metrics.py::test_the_stribeck_peak_is_the_solution_s: scipy's own samples;
    # issue 21 said 1.622, the parabola across that jump, fixed on stop 28)
    issue = {"physical": 1.4477, "hybrid4": 1.539, "smooth": 1.571}[plant]
    assert peaks[0] == pytest.approx(issue, abs=5e-4)
    if plant == "smooth":
        assert settle[0] == pytest.approx(3.26, abs=5e-3)  # README table: settles in 3.26 s

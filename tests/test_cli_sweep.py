"""``gtsctl sweep``: one-line errors, the README example, kill -9 then --resume, Ctrl-C."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gtsctl.cli import main
from gtsctl.sweep import load_results, run_sweep
from gtsctl.sweep.store import chunk_files

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-c", "import sys; from gtsctl.cli import main; sys.exit(main())"]

SMALL = """\
[study]
kind = "closed-loop"
plant = "hybrid4"
points = 201
[parameters]
gap = [0.001, 0.003]
J_l_error = { distribution = "uniform", low = -0.2, high = 0.2 }
[sampling]
seed = 11
samples = 4
[plot]
x = "gap"
y = "J_l_error"
"""


def _write(tmp_path, text, name="spec.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


BAD = [
    ("unknown key", SMALL.replace("points = 201", "point = 201"), "study.point"),
    ("empty grid", SMALL.replace("gap = [0.001, 0.003]", "gap = []"), "parameters.gap.grid"),
    ("bad seed", SMALL.replace("seed = 11", "seed = -3"), "sampling.seed"),
    ("distribution outside the range", SMALL.replace('gap = [0.001, 0.003]',
                                                     'J_m = { distribution = "uniform", low = -0.01, high = 0.02 }'),
     "parameters.J_m.low"),
    ("TOML syntax", SMALL.replace("[study]", "[study"), "TOML syntax error"),
]


@pytest.mark.parametrize("what, text, key", BAD, ids=[b[0] for b in BAD])
def test_bad_spec_is_exit_2_and_one_line_naming_the_key(tmp_path, capsys, what, text, key):
    status = main(["sweep", _write(tmp_path, text), "--out", str(tmp_path / "o"), "--no-progress"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and key in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()  # nothing written for a spec that does not parse


def test_bad_options_are_exit_2(tmp_path, capsys):
    spec = _write(tmp_path, SMALL)
    assert main(["sweep", str(tmp_path / "missing.toml")]) == 2
    assert main(["sweep", spec, "--workers", "0"]) == 2
    assert main(["sweep", spec, "--workers", "2", "--dask", "tcp://127.0.0.1:9"]) == 2
    errs = capsys.readouterr().err.splitlines()
    assert len(errs) == 3 and "missing.toml" in errs[0] and "'0'" in errs[1] and "exclude" in errs[2]


def test_run_writes_table_summary_and_plot(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["sweep", _write(tmp_path, SMALL), "--out", str(out), "--json", "--no-progress"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n_points"] == 8 and summary["failed"] == 0
    assert (out / "sweep.png").stat().st_size > 10_000
    assert len(load_results(out)) == 8


def test_changed_spec_on_resume_and_a_used_folder_are_refused(tmp_path, capsys):
    out = str(tmp_path / "o")
    spec = _write(tmp_path, SMALL)
    assert main(["sweep", spec, "--out", out, "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["sweep", spec, "--out", out, "--no-progress"]) == 2
    assert "--resume" in capsys.readouterr().err
    changed = _write(tmp_path, SMALL.replace("high = 0.2", "high = 0.25"), "changed.toml")
    assert main(["sweep", changed, "--out", out, "--resume", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "parameters.J_l_error" in err and "refused" in err
    # a change of the plot only is not a change of the sweep
    replot = _write(tmp_path, SMALL.replace('y = "J_l_error"', ""), "replot.toml")
    assert main(["sweep", replot, "--out", out, "--resume", "--no-progress"]) == 0


def _readme_spec() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"```toml\n(# examples/sweep_gap_jl.toml\n.*?)```", text, re.S)
    assert m, "README has no example sweep spec block"
    return m.group(1)


def test_the_readme_example_spec_runs_as_given(tmp_path, capsys):
    text = _readme_spec()
    assert text == (ROOT / "examples" / "sweep_gap_jl.toml").read_text(encoding="utf-8")
    out = tmp_path / "o"
    assert main(["sweep", _write(tmp_path, text), "--out", str(out), "--no-progress"]) == 0
    assert "420 points" in capsys.readouterr().out
    assert len(load_results(out)) == 420 and (out / "sweep.png").exists()


KILL = """\
[study]
kind = "closed-loop"
plant = "hybrid4"
[parameters]
gap = { linspace = [0.0005, 0.005, 10] }
J_l_error = { distribution = "uniform", low = -0.3, high = 0.3 }
[sampling]
seed = 99
samples = 200
"""


def _start(args, tmp_path):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(CLI + args, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def _wait_for_chunks(out: Path, proc, n=1, timeout=120.0):
    t0 = time.monotonic()
    while len(chunk_files(out)) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout, "no chunk written"
        time.sleep(0.005)


def test_kill_9_then_resume_gives_exactly_the_uninterrupted_table(tmp_path):
    spec = _write(tmp_path, KILL)
    out = tmp_path / "o"
    proc = _start(["sweep", spec, "--out", str(out)], tmp_path)
    try:
        _wait_for_chunks(out, proc)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    written = len(chunk_files(out))
    assert 1 <= written < 32, written  # 2000 points in chunks of 64: killed mid-run
    resumed = subprocess.run(CLI + ["sweep", spec, "--out", str(out), "--resume", "--json"], cwd=tmp_path,
                             capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads(resumed.stdout)
    assert summary["resumed_from"] == 64 * written and summary["computed_now"] == 2000 - 64 * written
    table = load_results(out)
    assert len(table) == 2000 and list(table["index"]) == list(range(2000))
    reference = run_sweep(spec, progress=False)  # uninterrupted, same seed
    for k in reference.columns:
        np.testing.assert_array_equal(np.asarray(table[k]), np.asarray(reference[k]), err_msg=k)
    assert "points/s" in resumed.stderr and "ETA" in resumed.stderr  # plain progress lines off a terminal


def test_ctrl_c_is_one_line_and_exit_130(tmp_path):
    spec = _write(tmp_path, KILL)
    out = tmp_path / "o"
    proc = _start(["sweep", spec, "--out", str(out), "--no-progress"], tmp_path)
    try:
        _wait_for_chunks(out, proc)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "interrupted" in lines[0] and "--resume" in lines[0]


def test_plot_option_without_a_plot_table(tmp_path, capsys):
    text = SMALL[: SMALL.index("[plot]")]
    assert main(["sweep", _write(tmp_path, text), "--out", str(tmp_path / "o"), "--no-progress",
                 "--plot", str(tmp_path / "p.png")]) == 0
    assert (tmp_path / "p.png").stat().st_size > 10_000 and not (tmp_path / "o" / "sweep.png").exists()
    assert main(["sweep", _write(tmp_path, text), "--out", str(tmp_path / "o2"), "--no-progress",
                 "--plot", str(tmp_path / "missing" / "p.png")]) == 2
    assert "cannot write" in capsys.readouterr().err and not (tmp_path / "o2").exists()

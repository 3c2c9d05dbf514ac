"""``gtsctl`` as a process: signals, full disks, read-only folders, special files, extreme numbers.

Each case runs the command in a fresh Python process (what a user's shell does) and asserts
the exit status, a single stderr line that names the cause, no traceback, and that no output
file was left behind or changed (the folder is compared byte for byte before and after).
The table of these classes and their answers is ``docs/bad-inputs.md``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from gtsctl.cli import EXIT_INTERRUPTED, main

DRIVER = "import sys; from gtsctl.cli import main; sys.exit(main(sys.argv[1:]))"
"""What the ``gtsctl`` console script runs (pyproject's entry point is gtsctl.cli:main)."""
QUICK = ["--t-final", "1", "--t-eval", "11"]
TIMEOUT = 300  # [s] a case that needs longer has hung (generous: the machine may be loaded)


def _cmd(args, driver=DRIVER):
    return [sys.executable, "-c", driver, *map(str, args)]


def gtsctl(args, cwd, driver=DRIVER, timeout=TIMEOUT):
    """Run ``gtsctl args`` in ``cwd``; the CompletedProcess (text)."""
    return subprocess.run(_cmd(args, driver), cwd=cwd, capture_output=True, text=True, timeout=timeout)


def snapshot(folder: Path) -> dict:
    """Every entry under ``folder``: relative path -> bytes (files) or 'dir'."""
    out = {}
    for p in sorted(folder.rglob("*")):
        out[str(p.relative_to(folder))] = "dir" if p.is_dir() else p.read_bytes()
    return out


def assert_fails(proc, status, *needles):
    """Exit ``status``, nothing on stdout, exactly one stderr line containing every needle."""
    err = proc.stderr
    assert proc.returncode == status, (proc.returncode, err)
    assert "Traceback" not in err, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    for needle in needles:
        assert needle in err, (needle, err)
    assert proc.stdout == "", proc.stdout
    return err


@pytest.fixture
def work(tmp_path):
    """A working folder holding one old output file, ``old.csv``."""
    (tmp_path / "old.csv").write_text("old contents\n")
    return tmp_path


# ---- 1. Ctrl-C and SIGTERM --------------------------------------------------------------------

def _wait_for(predicate, proc, what, timeout=240.0):
    t0 = time.monotonic()
    while not predicate():
        if proc.poll() is not None:
            pytest.fail(f"the process ended (status {proc.returncode}) before {what}: {proc.stderr.read()}")
        if time.monotonic() - t0 > timeout:
            proc.kill()
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.02)


SOLVE_MARKER = textwrap.dedent("""
    import pathlib, sys
    import gtsctl.simulation.simulator as sim
    marker = pathlib.Path(sys.argv.pop(1))
    long = "--long" in sys.argv        # past the CLI's 1e5 s cap: a solve of minutes, whatever the engine's speed
    if long:
        sys.argv.remove("--long")
    _real = sim.simulate
    def simulate(*args, **kwargs):
        marker.write_text("solving")   # the solve has started
        if long:
            kwargs["t_final"] = 1e7
        return _real(*args, **kwargs)
    import gtsctl.cli.simulate as cli_sim
    cli_sim.simulate = simulate
    from gtsctl.cli import main
    sys.exit(main(sys.argv[1:]))
""")
"""The console script plus one marker file written when the simulation starts, so the
signal lands inside the solve, not in the imports."""

SLOW_WRITE = textwrap.dedent("""
    import pathlib, sys, time
    from gtsctl.simulation import output
    marker = pathlib.Path(sys.argv.pop(1))
    output.CSV_BLOCK_ROWS = 1               # one write per row ...
    _write_rows = output._write_rows
    class SlowFile:                         # ... 10 ms a write after the first 10: the write takes ~20 s
        def __init__(self, fh):
            self.fh, self.n = fh, 0
        def write(self, text):
            self.fh.write(text)
            self.n += 1
            if self.n == 10:
                self.fh.flush()
                marker.write_text("writing")
            elif self.n > 10:
                time.sleep(0.01)
    output._write_rows = lambda result, fh: _write_rows(result, SlowFile(fh))
    from gtsctl.cli import main
    sys.exit(main(sys.argv[1:]))
""")
"""The console script with a CSV writer slowed down, so a signal lands during the write."""


@pytest.fixture(scope="module")
def compiled_engine(tmp_path_factory):
    """Compile the event engine once (numba's disk cache) before a signal is sent mid-solve.

    Without it the first subprocess compiles the engine (35-45 s, longer under load) and the
    signal lands inside numba's compiler, where an exception unwinding through LLVM has crashed
    the process (SIGSEGV, seen once in CI): that is numba's internals, not the solve.
    """
    res = gtsctl(["simulate", "--plant", "hybrid4", "--t-eval", "11"], tmp_path_factory.mktemp("warm"), timeout=1800)
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_during_a_solve(work, tmp_path_factory, sig, compiled_engine):
    marker = tmp_path_factory.mktemp("marker") / "started"
    before = snapshot(work)
    # hybrid4 over 1e7 s (the hook's --long; the CLI caps --t-final at 1e5 s, which the engine now solves in
    # about 1.5 s, so the signal came after the solve): more than 60 s measured, the signal arrives mid-solve
    proc = subprocess.Popen(_cmd([marker, "simulate", "--plant", "hybrid4", "--t-final", "1e5", "--csv", "old.csv",
                                  "--plot", "new.png", "--long"], SOLVE_MARKER),
                            cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for(marker.exists, proc, "the solve started")
    time.sleep(3.0)  # past loading the compiled engine from the cache: inside the ~40 s compiled run
    proc.send_signal(sig)
    # A signal that lands inside the one compiled call of the event engine is handled when that
    # call returns (Python runs signal handlers between bytecodes): up to the rest of the run,
    # ~40 s idle, minutes on a loaded machine.  The output must still be clean, so wait for it.
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == EXIT_INTERRUPTED, err
    assert err == "gtsctl simulate: interrupted\n" and out == ""
    assert snapshot(work) == before  # old.csv untouched, no new.png, no temporary file


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_during_a_write(work, tmp_path_factory, sig):
    marker = tmp_path_factory.mktemp("marker") / "writing"
    before = snapshot(work)
    proc = subprocess.Popen(_cmd([marker, "simulate", "--t-final", "10", "--t-eval", "2001", "--csv", "old.csv"],
                                 SLOW_WRITE),
                            cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for(marker.exists, proc, "the CSV write started")
    assert any(p.name.startswith(".old.csv.") for p in work.iterdir())  # the write goes to a temporary file
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == EXIT_INTERRUPTED, err
    assert err == "gtsctl simulate: interrupted\n" and out == ""
    assert snapshot(work) == before  # old.csv has its old contents, the temporary file is gone


# ---- 2. output paths --------------------------------------------------------------------------

@pytest.mark.parametrize("plot", ["/proc/x.png", "missing/x.png"])
def test_bad_second_output_path_writes_nothing(work, plot):
    before = snapshot(work)
    assert_fails(gtsctl(["simulate", *QUICK, "--csv", "old.csv", "--plot", plot], work), 2, "--plot", repr(plot))
    assert snapshot(work) == before


def test_bad_first_output_path_writes_nothing(work):
    before = snapshot(work)
    assert_fails(gtsctl(["simulate", *QUICK, "--csv", "missing/a.csv", "--plot", "new.png"], work), 2,
                 "--csv", "'missing/a.csv'")
    assert snapshot(work) == before


def test_csv_dash_is_standard_output(work):
    proc = gtsctl(["simulate", *QUICK, "--csv", "-"], work)
    assert proc.returncode == 0 and proc.stderr == ""
    lines = proc.stdout.splitlines()
    # header + one row per point (--t-eval 11)
    assert lines[0] == "t,theta_l,omega_l,theta_m,omega_m,tau,mode" and len(lines) == 12
    assert lines[1].startswith("0.0,2.0,0.5,10.0,1.0,")  # x0 of the paper, t = 0
    assert not (work / "-").exists()


def test_csv_dash_with_json_is_refused(work, capsys, monkeypatch):
    # in-process (argument checks only; the process cases above cover the wiring)
    monkeypatch.chdir(work)
    before = snapshot(work)
    assert main(["simulate", *QUICK, "--csv", "-", "--json"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "--csv - and --json" in err and "standard output" in err
    assert snapshot(work) == before


@pytest.mark.parametrize("args, needles", [
    (["--csv", "."], ["--csv '.'", "a folder"]),
    (["--csv", "/dev/null"], ["--csv '/dev/null'", "not a regular file"]),
    (["--csv", "a.png", "--plot", "a.png"], ["--plot 'a.png'", "--csv writes"]),
])
def test_output_paths_checked_in_process(work, capsys, monkeypatch, args, needles):
    monkeypatch.chdir(work)
    before = snapshot(work)
    assert main(["simulate", *QUICK, *args]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err
    for needle in needles:
        assert needle in err, err
    assert snapshot(work) == before


# ---- 3. full disk (a 64 KiB tmpfs) and read-only folders -------------------------------------

def _mount_tmpfs(path: Path, options: str) -> None:
    if os.geteuid() != 0:
        pytest.skip("needs root to mount a small tmpfs")
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")


def _umount(path: Path) -> None:
    subprocess.run(["umount", str(path)], check=False)


@pytest.fixture
def full_disk(tmp_path):
    """A folder on a 64 KiB tmpfs (root only), holding an old file of 40 KiB: ~24 KiB are left."""
    disk = tmp_path / "disk"
    disk.mkdir()
    _mount_tmpfs(disk, "size=64k")
    try:
        (disk / "old.csv").write_bytes(b"x" * 40_000)
        yield disk
    finally:
        _umount(disk)


@pytest.fixture
def read_only(tmp_path):
    """A read-only folder holding old.csv: a read-only tmpfs for root (permissions do not stop root), mode 0555 otherwise."""
    folder = tmp_path / "ro"
    folder.mkdir()
    (folder / "old.csv").write_text("old contents\n")
    if os.geteuid() != 0:
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    _mount_tmpfs(folder, "size=1m")
    try:
        (folder / "old.csv").write_text("old contents\n")
        subprocess.run(["mount", "-o", "remount,ro", str(folder)], check=True)
        yield folder
    finally:
        _umount(folder)


def test_full_disk_csv(full_disk):
    before = snapshot(full_disk)
    # 2001 rows of 7 numbers are ~250 kB: more than the 24 KiB left
    assert_fails(gtsctl(["simulate", "--t-eval", "2001", "--csv", full_disk / "old.csv"], full_disk), 2,
                 "--csv", "old.csv", "No space left on device")
    assert snapshot(full_disk) == before


def test_full_disk_plot_and_csv_together(full_disk):
    before = snapshot(full_disk)
    # the CSV of 11 points fits; the SVG of the figure (~60 kB) does not: neither may appear
    assert_fails(gtsctl(["simulate", *QUICK, "--csv", full_disk / "new.csv", "--plot", full_disk / "new.svg"],
                        full_disk), 2, "--plot", "new.svg", "No space left on device")
    assert snapshot(full_disk) == before


@pytest.mark.parametrize("sub", ["", "small/out"])
def test_full_disk_reproduce(full_disk, sub):
    # issue 21: with --out small/out the folders it created were left behind (empty) after "nothing was written"
    before = snapshot(full_disk)
    assert_fails(gtsctl(["reproduce", "--quick", "--out", full_disk / sub if sub else full_disk], full_disk), 2,
                 "--out", "No space left on device")
    assert snapshot(full_disk) == before


def test_read_only_folder_csv(read_only):
    before = snapshot(read_only)
    err = assert_fails(gtsctl(["simulate", *QUICK, "--csv", read_only / "old.csv"], read_only), 2, "--csv", "old.csv")
    assert "Read-only file system" in err or "Permission denied" in err
    assert snapshot(read_only) == before


@pytest.mark.parametrize("sub", ["", "new"])
def test_read_only_folder_reproduce(read_only, sub):
    before = snapshot(read_only)
    out = read_only / sub if sub else read_only
    err = assert_fails(gtsctl(["reproduce", "--quick", "--out", out], read_only), 2, "--out", "cannot")
    assert "Read-only file system" in err or "Permission denied" in err
    assert snapshot(read_only) == before


def test_reproduce_folder_named_like_an_output(work):
    (work / "d" / "fig4_open_loop.png").mkdir(parents=True)
    before = snapshot(work)
    assert_fails(gtsctl(["reproduce", "--quick", "--out", "d"], work), 2, "fig4_open_loop.png", "a folder")
    assert snapshot(work) == before


# ---- 4. special files and encodings as --params ----------------------------------------------

def test_fifo_as_params_is_refused_without_blocking(work):
    fifo = work / "p.toml"
    os.mkfifo(fifo)
    names = sorted(p.name for p in work.iterdir())  # snapshot() would block reading the FIFO
    assert_fails(gtsctl(["params", "--params", fifo], work, timeout=30), 2, repr(str(fifo)), "a FIFO")
    assert sorted(p.name for p in work.iterdir()) == names


@pytest.mark.parametrize("path, kind", [("/dev/zero", "a character device")])
def test_device_as_params_is_refused(work, path, kind):
    assert_fails(gtsctl(["simulate", *QUICK, "--params", path, "--csv", "new.csv"], work, timeout=30), 2,
                 repr(path), kind)
    assert not (work / "new.csv").exists()


def test_oversized_params_file(work):
    big = work / "big.toml"
    big.write_bytes(b"# " + b"x" * (1 << 20) + b"\n")
    assert_fails(gtsctl(["params", "--params", big], work), 2, "big.toml", "1048576")


def test_utf8_bom_is_accepted(work):
    bom = work / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbfJ_m = 0.02\n")
    proc = gtsctl(["params", "--params", bom, "--json"], work)
    assert proc.returncode == 0 and proc.stderr == ""
    assert '"J_m": 0.02' in proc.stdout


# ---- 5. extreme numbers ----------------------------------------------------------------------

def test_huge_integer_in_toml(work):
    f = work / "huge.toml"
    f.write_text("J_m = 1" + "0" * 400 + "\n")
    assert_fails(gtsctl(["simulate", *QUICK, "--params", f, "--csv", "new.csv"], work), 2, "J_m", "401 digits",
                 "out of range")
    assert not (work / "new.csv").exists()


@pytest.mark.parametrize("args, needles", [
    (["simulate", "--t-final", "1" + "0" * 400], ["--t-final", "not a finite number"]),
    (["simulate", "--t-eval", "1" + "0" * 400], ["--t-eval", "too many points"]),
    (["simulate", "--x0", "1" + "0" * 400 + ",0,0,0"], ["--x0", "not a finite number"]),
    (["limit-cycle", "--kp", "1" + "0" * 400, "--ki", "0", "--kd", "0"], ["--kp", "not a finite number"]),
])
def test_huge_integers_on_the_command_line(capsys, args, needles):
    # in-process: argparse answers before anything runs
    assert main(args) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err
    for needle in needles:
        assert needle in err, err


def test_t_final_1e300_is_refused_at_once(work):
    t0 = time.monotonic()
    assert_fails(gtsctl(["simulate", "--t-final", "1e300", "--csv", "new.csv"], work), 2,
                 "--t-final", "'1e300'", "at most 100000 s")
    assert time.monotonic() - t0 < 60  # the old behaviour: never finished
    assert not (work / "new.csv").exists()


@pytest.mark.parametrize("fmt", [[], ["--json"]], ids=["text", "json"])
def test_linearize_overflowing_torque_is_exit_3_in_every_format(work, fmt):
    for jacobian in ("analytic", "numeric"):
        assert_fails(gtsctl(["linearize", "--plant", "smooth", "--at", "0,0,0,0", "--tau", "1e308",
                             "--jacobian", jacobian, *fmt], work), 3, "numerical failure")


# ---- 6. bench and limit-cycle as processes ---------------------------------------------------

RUN_MARKER = textwrap.dedent("""
    import importlib, pathlib, sys
    marker = pathlib.Path(sys.argv.pop(1))
    module = importlib.import_module(sys.argv.pop(1))
    name = sys.argv.pop(1)
    _real = getattr(module, name)
    def wrapped(*args, **kwargs):
        marker.write_text("running")   # the command's computation has started
        return _real(*args, **kwargs)
    setattr(module, name, wrapped)
    from gtsctl.cli import main
    sys.exit(main(sys.argv[1:]))
""")
"""The console script with one library function wrapped to write a marker file when it starts
(the subcommand imports it from its module at run time, so the wrapper is what runs)."""

LIMIT_CYCLE = ["limit-cycle", "--kp", "1", "--ki", "0.2", "--kd", "0.02", "--gap", "0.05", "--stiffness", "0.3"]
"""The README's limit-cycle example (predicted A = 0.1479)."""

LONG_RUNS = {
    # command, the function whose start marks "the run is on", extra arguments making it long
    "bench": (["bench", "--repeat", "200"], "gtsctl.simulation.bench", "run_bench"),
    "limit-cycle": ([*LIMIT_CYCLE, "--t-final", "1e5", "--max-nfev", "1000000000", "--plot", "new.png"],
                    "gtsctl.limit_cycles.detection", "simulate_pid_loop"),
}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("command", sorted(LONG_RUNS))
def test_signal_during_bench_and_limit_cycle(work, tmp_path_factory, command, sig):
    args, module, function = LONG_RUNS[command]
    marker = tmp_path_factory.mktemp("marker") / "started"
    before = snapshot(work)
    proc = subprocess.Popen(_cmd([marker, module, function, *args], RUN_MARKER),
                            cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for(marker.exists, proc, f"the {command} run started")
    time.sleep(1.0)  # inside the run (bench: 200 repeats take minutes; limit-cycle: 1e5 s of simulated time)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == EXIT_INTERRUPTED, err
    assert err == f"gtsctl {command}: interrupted\n" and out == ""
    assert snapshot(work) == before  # no figure, no temporary file, old.csv untouched


@pytest.mark.parametrize("plot", ["/proc/x.png", "missing/x.png", "."])
def test_limit_cycle_bad_plot_path_writes_nothing(work, plot):
    before = snapshot(work)
    assert_fails(gtsctl([*LIMIT_CYCLE, "--json", "--plot", plot], work), 2, "--plot", repr(plot))
    assert snapshot(work) == before


def test_limit_cycle_plot_refused_before_the_run(work):
    """The path is checked before the run: a bad one answers at once (the run takes seconds)."""
    t0 = time.monotonic()
    assert_fails(gtsctl([*LIMIT_CYCLE, "--t-final", "1e5", "--max-nfev", "1000000000", "--plot", "missing/x.png"],
                        work), 2, "--plot")
    assert time.monotonic() - t0 < 120  # 1e5 s of simulated time would take minutes


def test_limit_cycle_read_only_folder(read_only):
    before = snapshot(read_only)
    err = assert_fails(gtsctl([*LIMIT_CYCLE, "--plot", read_only / "cycle.png"], read_only), 2, "--plot", "cycle.png")
    assert "Read-only file system" in err or "Permission denied" in err
    assert snapshot(read_only) == before


def test_limit_cycle_full_disk_plot(full_disk):
    before = snapshot(full_disk)
    # an SVG of the Nyquist figure is larger than the ~24 KiB left on the disk
    assert_fails(gtsctl([*LIMIT_CYCLE, "--plot", full_disk / "cycle.svg"], full_disk), 2,
                 "--plot", "cycle.svg", "No space left on device")
    assert snapshot(full_disk) == before


def test_bench_in_a_read_only_folder_writes_nothing(read_only):
    """bench has no output file: it runs in a folder it cannot write and leaves it unchanged."""
    before = snapshot(read_only)
    proc = gtsctl(["bench", "--repeat", "5", "--t-eval", "101", "--batch", "2", "--json"], read_only, timeout=1800)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout.lstrip().startswith("{")
    assert snapshot(read_only) == before


# ---- 7. gtsctl sweep as a process (issue 21) -------------------------------------------------

SWEEP_128 = """\
[study]
kind = "closed-loop"
plant = "smooth"
points = 101
t_final = 1.0
[parameters]
J_l_error = { linspace = [-0.1, 0.1, 128] }
"""
"""Two chunks of 64 points; one chunk file is ~70 kB (the reason column alone is 64 x 240 x 4 bytes)."""


def test_fifo_or_device_as_sweep_spec_is_refused_without_blocking(work):
    """Issue 21: a FIFO blocked forever, /dev/zero read until MemoryError; refused as --params is."""
    fifo = work / "spec.toml"
    os.mkfifo(fifo)
    names = sorted(p.name for p in work.iterdir())
    assert_fails(gtsctl(["sweep", fifo, "--out", "o"], work, timeout=30), 2, "sweep spec", repr(str(fifo)), "a FIFO")
    assert_fails(gtsctl(["sweep", "/dev/zero", "--out", "o"], work, timeout=30), 2, "sweep spec",
                 "'/dev/zero'", "a character device")
    assert sorted(p.name for p in work.iterdir()) == names


def test_full_disk_sweep_leaves_nothing(full_disk):
    """Issue 21: three chained tracebacks and a manifest with an empty chunks/ before."""
    (full_disk.parent / "spec.toml").write_text(SWEEP_128)
    before = snapshot(full_disk)
    assert_fails(gtsctl(["sweep", full_disk.parent / "spec.toml", "--out", full_disk / "s", "--no-progress"],
                        full_disk, timeout=900), 2, "--out", "c000000.npz", "No space left on device")
    assert snapshot(full_disk) == before  # no manifest, no chunks/, no folder s


def test_full_disk_sweep_resume_keeps_the_old_chunks(tmp_path):
    """--resume on a full disk: one line, exit 2; the chunks and the manifest from before unchanged."""
    disk = tmp_path / "disk"
    disk.mkdir()
    _mount_tmpfs(disk, "size=1m")
    try:
        spec = tmp_path / "spec.toml"
        spec.write_text(SWEEP_128)
        done = gtsctl(["sweep", spec, "--out", disk / "s", "--no-progress"], tmp_path, timeout=900)
        assert done.returncode == 0, done.stderr
        (disk / "s" / "chunks" / "c000001.npz").unlink()  # as after a kill -9 in the second chunk
        (disk / "s" / "summary.json").unlink()
        free = os.statvfs(disk).f_bavail * os.statvfs(disk).f_frsize
        (disk / "filler").write_bytes(b"x" * (free - 16384))  # 16 KiB left: less than one chunk
        before = snapshot(disk)
        assert_fails(gtsctl(["sweep", spec, "--out", disk / "s", "--resume", "--no-progress"], tmp_path,
                            timeout=900), 2, "--out", "c000001.npz", "No space left on device")
        assert snapshot(disk) == before
    finally:
        _umount(disk)


NO_DASK = "import sys; sys.modules['distributed'] = None; from gtsctl.cli import main; sys.exit(main(sys.argv[1:]))"
"""The console script on a machine without dask.distributed (the import raises ImportError)."""


def test_dask_without_dask_installed_writes_nothing(work):
    """Issue 21: a raw ModuleNotFoundError and a manifest left behind (a retry needed --resume)."""
    (work / "spec.toml").write_text(SWEEP_128)
    before = snapshot(work)
    assert_fails(gtsctl(["sweep", "spec.toml", "--out", "o", "--dask", "tcp://127.0.0.1:8786"], work, NO_DASK),
                 2, "--dask", "dask.distributed", "not installed", "pip install")
    assert snapshot(work) == before


# ---- issue 21: matplotlib's own warnings ----------------------------------------------------------

@pytest.mark.parametrize("plot, status", [("out.png", 0), ("out.xyz", 2)])
def test_an_unusable_mplconfigdir_adds_no_lines(tmp_path, plot, status):
    """MPLCONFIGDIR=/proc/nonexistent: matplotlib's two warnings ("mkdir -p failed ...", "Matplotlib created
    a temporary cache directory ...") leaked; now stderr is empty on success, the one error line on failure."""
    env = {**os.environ, "MPLCONFIGDIR": "/proc/nonexistent"}
    proc = subprocess.run(_cmd(["simulate", *QUICK, "--plot", plot]), cwd=tmp_path, capture_output=True,
                          text=True, timeout=TIMEOUT, env=env)
    assert proc.returncode == status, proc.stderr
    if status == 0:
        assert proc.stderr == "" and (tmp_path / plot).stat().st_size > 0
    else:
        assert_fails(proc, 2, "--plot", "out.xyz")
        assert not (tmp_path / plot).exists()


def test_python_dash_m_is_the_command(tmp_path):
    """``python -m gtsctl`` runs the same command line as the ``gtsctl`` script (hand: eq. 31, poles -3 give
    k = [81, 108, 54, 12], M = 81), and bad input is still exit 2 with one line."""
    ok = subprocess.run([sys.executable, "-m", "gtsctl", "design", "--poles", "-3", "--json"], capture_output=True,
                        text=True, timeout=120, cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    import json

    out = json.loads(ok.stdout)
    assert out["k"] == [81.0, 108.0, 54.0, 12.0] and out["M"] == 81.0
    bad = subprocess.run([sys.executable, "-m", "gtsctl", "design", "--poles", "abc"], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr

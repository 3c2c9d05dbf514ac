"""A 6000-point hybrid4 sweep as a new process, this tree against an older one, side by side in one run.

Run:  python benchmarks/sweep_metrics_only.py --before DIR [--points 6000] [--workers 2] [--repeat 3]

``DIR`` is a source tree of the older gtsctl (the folder that holds its ``gtsctl`` package),
for example ``git archive main | tar -x -C DIR``.  Each way runs the same command,
``gtsctl sweep SPEC --out FOLDER --workers 2 --no-progress``, as a fresh Python process with
``PYTHONPATH`` set to its tree; the wall time counts everything from the process's start to its
exit (imports, loading the compiled kernels, the pool's start, the writes).  The ways alternate
(A B A B ...) so that a change in the machine's load hits both; a first untimed round warms the
file cache and loads (or compiles) each tree's kernels.  Printed: the load average before and
after, each run, the medians as points/s and their ratio, and whether the two sweeps' tables are
identical (they should be: the metrics are read off the same solution; where the trees sample
it differently, within :data:`TABLE_TOLERANCE`).

The sweep (issue 18 item 5): the paper's FL loop on hybrid4 (x0 = [2, 0.5, 10, 1], r = 2, 10 s,
rtol 1e-10), 10 gaps times 600 draws of a load-inertia error, metrics final_error,
settling_time, peak_torque, stuck and nfev, ``points = 1001`` (which a metrics-only study does
not use).  Goal: >= 1000 points/s on 2 workers counting the process start.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SPEC = """[study]
kind = "closed-loop"
plant = "hybrid4"
points = 1001
metrics = ["final_error", "settling_time", "peak_torque", "stuck", "nfev"]

[parameters]
gap = {{ linspace = [0.0005, 0.005, 10] }}
J_l_error = {{ distribution = "uniform", low = -0.3, high = 0.3 }}

[sampling]
seed = 2026
samples = {samples}
"""
TABLE_TOLERANCE = 1e-8
"""Largest difference between the two trees' tables in a float column (seconds, N m, rad)."""
MAIN = "import sys; from gtsctl.cli import main; sys.exit(main())"


def _run(tree: Path, spec: Path, out: Path, workers: int) -> float:
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", MAIN, "sweep", str(spec), "--out", str(out), "--workers", str(workers),
                    "--no-progress"], check=True, env=env, stdout=subprocess.DEVNULL, cwd=out.parent)
    return time.perf_counter() - t0


def _table(folder: Path) -> dict:
    chunks = sorted((folder / "chunks").glob("c*.npz"))
    parts = [dict(np.load(c)) for c in chunks]
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True, help="source tree of the older gtsctl")
    ap.add_argument("--after", default=str(Path(__file__).resolve().parents[1]), help="default: this tree")
    ap.add_argument("--points", type=int, default=6000, help="a multiple of 10")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    trees = {"before": Path(args.before).resolve(), "after": Path(args.after).resolve()}
    work = Path(tempfile.mkdtemp(prefix="sweep-metrics-only-"))
    spec = work / "hybrid4.toml"
    spec.write_text(SPEC.format(samples=max(1, args.points // 10)))
    n = 10 * max(1, args.points // 10)
    load0 = os.getloadavg()
    print(f"load average at the start: {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} ({os.cpu_count()} CPUs)")
    for way, tree in trees.items():  # untimed: file cache, kernels loaded (or compiled) once
        _run(tree, spec, work / f"warm-{way}", args.workers)
    times: dict[str, list[float]] = {w: [] for w in trees}
    for r in range(args.repeat):
        for way in (trees if r % 2 == 0 else reversed(list(trees))):
            dt = _run(trees[way], spec, work / f"{way}-{r}", args.workers)
            times[way].append(dt)
            print(f"  round {r + 1} {way}: {dt:.2f} s = {n / dt:.0f} points/s", flush=True)
    load1 = os.getloadavg()
    med = {w: statistics.median(v) for w, v in times.items()}
    print(f"\n{n} points, {args.workers} workers, wall time of the whole process, median of {args.repeat}:")
    print("| way | tree | wall [s] | points/s |\n|---|---|---|---|")
    for w in trees:
        print(f"| {w} | {trees[w]} | {med[w]:.2f} | {n / med[w]:.0f} |")
    print(f"\nratio before/after: {med['before'] / med['after']:.2f}x")
    print(f"load average at the end: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    a, b = _table(work / "before-0"), _table(work / "after-0")
    cols = []
    worst = 0.0
    for k in (k for k in a if k in b):
        if np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f"):
            cols.append(f"{k} identical")
            continue
        if a[k].dtype.kind != "f" or not np.array_equal(np.isnan(a[k]), np.isnan(b[k])):
            cols.append(f"{k} DIFFERENT")
            worst = np.inf
            continue
        d = float(np.nanmax(np.abs(a[k] - b[k])))
        worst = max(worst, d)
        cols.append(f"{k} max |diff| {d:.1e}")
    print("tables column by column: " + ", ".join(cols))
    # the metrics are read off the same solution: identical, or (a change of the metric's samples,
    # SAMPLES_PER_STEP 8 -> 4 on stop 28) within the refinement's accuracy, 1e-8 in the metric's unit
    return 0 if worst <= TABLE_TOLERANCE else 1


if __name__ == "__main__":
    sys.exit(main())

"""Sweep throughput, side by side in one run: 1 vs 2 workers, batch vs single calls, Dask vs the pool.

    python benchmarks/sweep_throughput.py [--points 10000] [--out DIR] [--quick]

The sweep is the paper's FL loop on the hybrid4 plant (x0 = [2, 0.5, 10, 1], r = 2, 10 s,
rtol 1e-10), over the gap and a load-inertia error, with 1001 output samples per run (the
paper's grid) and with 101 (enough for the final error; settling time on a 0.1 s grid).  Printed: whether
run_batch is event-exact on this build (theta_l(10 s) of the paper scenario: 1.998579 rad with
the plastic impact, 3.7535 rad without it), then a markdown table of wall time and points/s:

* ``gtsctl sweep`` with 1 worker and with 2 workers (a process pool), results written to disk;
* the same sweeps on a Dask ``LocalCluster`` of 2 worker processes on loopback (if installed),
  and whether their tables are identical to the pool's;
* a loop of single ``simulate(plant='hybrid4')`` calls and a loop of single
  ``FastClosedLoop.simulate`` calls, on a sample of the points.

Wall times include the pool start (fork) and the writes; the numba kernels are compiled (or
loaded from the disk cache) once before timing, in this process and in each Dask worker.  ``--quick`` (256 points, 4 single calls) is
what the test suite runs.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def spec_dict(n_points: int, samples: int = 1001) -> dict:
    gaps = 10 if n_points >= 10 else 1
    return {
        "study": {"kind": "closed-loop", "plant": "hybrid4", "points": samples,
                  "metrics": ["final_error", "settling_time", "peak_torque", "stuck", "nfev"]},
        "parameters": {"gap": {"linspace": [0.0005, 0.005, gaps]},
                       "J_l_error": {"distribution": "uniform", "low": -0.3, "high": 0.3}},
        "sampling": {"seed": 2026, "samples": max(1, n_points // gaps)},
    }


def event_exact_probe() -> float:
    """theta_l(10 s) of the paper scenario through run_batch on hybrid4 [rad]."""
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.fastpath import FastClosedLoop

    return float(run_batch(FastClosedLoop(plant="hybrid4")).theta_l[0, -1])


def _identical(a, b) -> bool:
    return all(np.array_equal(np.asarray(a[k]), np.asarray(b[k]), equal_nan=np.asarray(a[k]).dtype.kind == "f")
               for k in a.columns)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=10_000)
    ap.add_argument("--singles", type=int, default=20, help="points timed as single calls")
    ap.add_argument("--out", default=None, help="folder for the sweep folders and throughput.json")
    ap.add_argument("--samples", default="1001,101",
                    help="output samples per run, comma-separated: one sweep configuration each (default 1001,101)")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-dask", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.points, args.singles = 256, 4
    from gtsctl.params import TABLE1
    from gtsctl.simulation.hybrid.compiled import compile_model
    from gtsctl.simulation.hybrid.state_decided import STATE_DECIDED
    from gtsctl.simulation.fastpath import FastClosedLoop
    from gtsctl.simulation.simulator import simulate
    from gtsctl.sweep import parse_spec
    from gtsctl.sweep.run import execute, warm_up

    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="sweep-bench-"))
    out.mkdir(parents=True, exist_ok=True)
    samples = [int(v) for v in args.samples.split(",")]
    specs = {n: parse_spec(spec_dict(args.points, n)) for n in samples}
    spec = specs[samples[0]]
    compile_model(STATE_DECIDED)
    for sp in specs.values():
        warm_up(sp)
    theta = event_exact_probe()
    exact = abs(theta - 1.998579) < 1e-5
    print(f"run_batch on hybrid4, paper scenario: theta_l(10 s) = {theta:.6f} rad -> "
          f"{'event-exact (impact kept)' if exact else 'NOT event-exact (impact lost; 1.998579 expected)'}")
    rows, tables = [], {}

    def timed(label, sp, **kw):
        folder = out / label.replace(" ", "_").replace(",", "")
        t0 = time.perf_counter()
        res = execute(sp, folder, progress=False, **kw)
        dt = time.perf_counter() - t0
        tables[label] = res.table
        rows.append((label, sp.n_points, dt, sp.n_points / dt))
        print(f"  {label}: {sp.n_points} points in {dt:.2f} s", file=sys.stderr)

    for n, sp in specs.items():
        timed(f"sweep 1 worker, {n} samples", sp, workers=1)
        timed(f"sweep 2 workers, {n} samples", sp, workers=2)
    dask_same = None
    if not args.no_dask:
        try:
            import distributed
        except ImportError:
            distributed = None
        if distributed is not None:
            dask_same = True
            with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                          dashboard_address=None) as cluster:
                with distributed.Client(cluster.scheduler_address) as client:  # workers up and warm before timing
                    client.wait_for_workers(2)
                    t0 = time.perf_counter()
                    for sp in specs.values():
                        client.run(warm_up, sp)
                    print(f"  dask workers: kernels loaded in {time.perf_counter() - t0:.2f} s", file=sys.stderr)
                for n, sp in specs.items():
                    label = f"sweep dask LocalCluster 2 workers, {n} samples"
                    timed(label, sp, dask=cluster.scheduler_address)
                    dask_same &= _identical(tables[label], tables[f"sweep 2 workers, {n} samples"])

    pts = spec.points()
    t = np.linspace(0.0, 10.0, samples[0])
    sample = np.linspace(0, spec.n_points - 1, args.singles).astype(int)
    plants = [TABLE1.replace(alpha_r=pts["gap"][i], alpha_l=pts["gap"][i], J_l=TABLE1.J_l * (1 + pts["J_l_error"][i]))
              for i in sample]
    t0 = time.perf_counter()
    for prm in plants:
        simulate(plant="hybrid4", params=prm, design_params=TABLE1, t_eval=samples[0])
    dt = time.perf_counter() - t0
    rows.append((f"loop of simulate(), {samples[0]} samples", len(plants), dt, len(plants) / dt))
    t0 = time.perf_counter()
    for prm in plants:
        FastClosedLoop(plant="hybrid4", params=prm, design_params=TABLE1).simulate(t_eval=t)
    dt = time.perf_counter() - t0
    rows.append((f"loop of FastClosedLoop.simulate(), {samples[0]} samples", len(plants), dt, len(plants) / dt))

    print(f"\nmachine: {platform.processor() or platform.machine()}, python {platform.python_version()}; "
          f"points event-exact: {'yes' if exact else 'no'}")
    print("\n| way | points | wall time [s] | points/s |\n|---|---|---|---|")
    for label, n, dt, rate in rows:
        print(f"| {label} | {n} | {dt:.2f} | {rate:.0f} |")
    if dask_same is not None:
        print(f"\nDask table identical to the pool's: {dask_same}")
    same_12 = all(_identical(tables[f"sweep 1 worker, {n} samples"], tables[f"sweep 2 workers, {n} samples"])
                  for n in samples)
    print(f"1-worker table identical to the 2-worker table: {same_12}")
    (out / "throughput.json").write_text(json.dumps({
        "event_exact": exact, "theta_l_10": theta, "dask_identical": dask_same, "workers_identical": same_12,
        "rows": [{"way": r[0], "points": r[1], "seconds": r[2], "points_per_s": r[3]} for r in rows]}, indent=1))
    return 0 if same_12 and dask_same is not False else 1


if __name__ == "__main__":
    sys.exit(main())

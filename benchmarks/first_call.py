"""First call of FastClosedLoop.simulate, engine 'ivp' and engine 'events', cold and cached, per checkout.

For each checkout (a folder put first on PYTHONPATH) and each method, in fresh processes:

* ``cold``: empty ``GTSCTL_CACHE_DIR`` and ``NUMBA_CACHE_DIR`` (new folders): the first call
  compiles; its wall time [s] and the process's peak memory [MB];
* ``cached``: a second process on the same folders: the first call loads the compiled code;
* ``warm``: the median of 20 further calls in that process [ms];
* ``ivp_then_events``: one cold process that calls 'ivp' first, then 'events': whether the
  second call finds the first one's compiled code (one compile for both) or compiles again.

Paper scenario (x0 = [2, 0.5, 10, 1], r = 2, 10 s, 1001 points), smooth plant, the default
tolerances (rtol 1e-10, atol 1e-12).  ``uptime`` is printed before and after.  Usage::

    python benchmarks/first_call.py /work/main /work/wt-oneint
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

SCRIPT = r"""
import json, resource, statistics, sys, time
methods = sys.argv[1].split(",")
t0 = time.perf_counter()
from gtsctl.simulation.fastpath import FastClosedLoop
loop = FastClosedLoop("smooth")
out = {"import_s": time.perf_counter() - t0}
import inspect
key = "engine" if "engine" in inspect.signature(loop.simulate).parameters else "method"  # before issue 23: method=
for m in methods:
    t1 = time.perf_counter()
    res = loop.simulate(**{key: m})
    out[m + "_first_s"] = time.perf_counter() - t1
    ts = []
    for _ in range(20):
        t2 = time.perf_counter()
        loop.simulate(**{key: m})
        ts.append(time.perf_counter() - t2)
    out[m + "_warm_ms"] = 1e3 * statistics.median(ts)
    out[m + "_theta_l_end"] = float(res.theta_l[-1])
out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def _run(tree: str, methods: str, cache: str) -> dict:
    env = dict(os.environ, PYTHONPATH=tree, GTSCTL_CACHE_DIR=os.path.join(cache, "gtsctl"),
               NUMBA_CACHE_DIR=os.path.join(cache, "numba"))
    proc = subprocess.run([sys.executable, "-c", SCRIPT, methods], env=env, capture_output=True, text=True,
                          timeout=1800, cwd=tempfile.gettempdir())
    if proc.returncode != 0:
        raise SystemExit(f"{tree} {methods}: {proc.stderr.strip().splitlines()[-1:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    trees = (argv if argv is not None else sys.argv[1:]) or [os.getcwd()]
    print("uptime:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    rows = {}
    for method in ("ivp", "events"):
        for tree in trees:
            with tempfile.TemporaryDirectory(prefix="first-call-") as cache:
                cold = _run(tree, method, cache)
                cached = _run(tree, method, cache)
            rows[f"{tree} {method}"] = {"cold_first_s": round(cold[f"{method}_first_s"], 2),
                                        "cold_peak_mb": round(cold["peak_mb"]),
                                        "cached_first_s": round(cached[f"{method}_first_s"], 3),
                                        "cached_import_s": round(cached["import_s"], 2),
                                        "warm_ms": round(cached[f"{method}_warm_ms"], 3),
                                        "theta_l_end": cached[f"{method}_theta_l_end"]}
            print(json.dumps({f"{tree} {method}": rows[f"{tree} {method}"]}), flush=True)
    for tree in trees:
        with tempfile.TemporaryDirectory(prefix="first-call-") as cache:
            both = _run(tree, "ivp,events", cache)
        rows[f"{tree} ivp_then_events"] = {"ivp_first_s": round(both["ivp_first_s"], 2),
                                           "events_first_s": round(both["events_first_s"], 2),
                                           "peak_mb": round(both["peak_mb"])}
        print(json.dumps({f"{tree} ivp_then_events": rows[f"{tree} ivp_then_events"]}), flush=True)
    print("uptime:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

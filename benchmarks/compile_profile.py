"""Where the event engine's cold compile goes: per kernel, inclusive and exclusive, with LLVM's share.

Runs one configuration of :data:`gtsctl.simulation.bench_cold.CONFIGS` in a fresh Python process
with empty caches (new ``GTSCTL_CACHE_DIR`` and ``NUMBA_CACHE_DIR``), records numba's event API
(``numba.core.event``, kinds ``numba:compile`` and ``numba:llvm_lock``) around the first call,
and prints:

* the first call's wall time (compile + first answer) [s], the import time [s], the process's peak
  memory (``ru_maxrss``) [MB] and ``uptime`` before and after;
* the warm run: median of 30 calls of the compiled engine on the paper hybrid4 scenario
  (``run_gts``, t_final 10 s, 1001 points, default tolerances), its theta_l(10 s) and switches;
* per compiled function (grouped by name, the clone's hash stripped): compiles, inclusive and
  exclusive seconds (exclusive = inclusive minus the compiles nested in it) and the LLVM seconds
  spent directly under it (``numba:llvm_lock`` events nested in it and in none of its callees).

Usage::

    python benchmarks/compile_profile.py [--config hybrid4] [--top 25] [--json] [--tree PATH]

``--tree`` is put first on the child's PYTHONPATH (default: this checkout).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

_CHILD = r"""
import json, re, resource, statistics, sys, time
from numba.core import event

calls = []   # [kind, name, t_start, t_end, depth, innermost enclosing compile, inside another llvm_lock]
stack = []

class L(event.Listener):
    def __init__(self, kind):
        self.kind = kind
    def on_start(self, ev):
        name = ""
        if self.kind == "numba:compile":
            disp = ev.data.get("dispatcher")
            py = getattr(disp, "py_func", None)
            name = getattr(py, "__qualname__", None) or str(disp)
            name = re.sub(r"_[0-9a-f]{8,}$", "", name)
        parent = next((r for r in reversed(stack) if r[0] == "numba:compile"), None)
        nested = any(r[0] == self.kind for r in stack)
        stack.append([self.kind, name, time.perf_counter(), None, len(stack), parent, nested])
    def on_end(self, ev):
        rec = stack.pop()
        rec[3] = time.perf_counter()
        calls.append(rec)

event.register("numba:compile", L("numba:compile"))
event.register("numba:llvm_lock", L("numba:llvm_lock"))

config = sys.argv[1]
t0 = time.perf_counter()
import gtsctl
import control as ct
from gtsctl.simulation.bench_cold import CONFIGS
t1 = time.perf_counter()
c1 = time.process_time()
eval(CONFIGS[config])
t2 = time.perf_counter()
c2 = time.process_time()
peak_first = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

# per-function table: inclusive, exclusive, LLVM directly under it
comp = [c for c in calls if c[0] == "numba:compile"]
llvm = [c for c in calls if c[0] == "numba:llvm_lock"]
rows = {}
for c in comp:
    r = rows.setdefault(c[1], {"n": 0, "incl": 0.0, "excl": 0.0, "llvm": 0.0})
    r["n"] += 1
    r["incl"] += c[3] - c[2]
    r["excl"] += c[3] - c[2]
for c in comp:
    if c[5] is not None:
        rows[c[5][1]]["excl"] -= c[3] - c[2]
for c in llvm:
    if c[5] is not None and not c[6]:
        rows[c[5][1]]["llvm"] += c[3] - c[2]
top = [c for c in comp if c[5] is None]
llvm_total = sum(c[3] - c[2] for c in llvm if not c[6])
n_first = len(calls)

# the warm run: the compiled engine on the paper hybrid4 scenario
import numpy as np
from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.params import TABLE1
from gtsctl.simulation.hybrid.gts import gts_config, gts_data, gts_model, run_gts
model = gts_model("hybrid4")
d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("hybrid4", "two-line", design=design_outer_loop(-3.0), r=2.0))
t_eval = np.linspace(0.0, 10.0, 1001)
t3 = time.perf_counter()
raw = run_gts(model, d, [2.0, 0.5, 10.0, 1.0], t_eval, 0.0, 10.0, backend="numba")
t4 = time.perf_counter()
ts = []
for _ in range(30):
    a = time.perf_counter()
    raw = run_gts(model, d, [2.0, 0.5, 10.0, 1.0], t_eval, 0.0, 10.0, backend="numba")
    ts.append(time.perf_counter() - a)
print(json.dumps({
    "config": config, "import_s": t1 - t0, "first_call_s": t2 - t1, "first_call_cpu_s": c2 - c1, "peak_mb": peak_first,
    "peak_mb_end": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    "compile_s": sum(c[3] - c[2] for c in top), "llvm_s": llvm_total, "n_compiles": len(comp),
    "hybrid4_first_run_s": t4 - t3,
    "warm_run_ms": 1e3 * statistics.median(ts),
    "theta_l_10": float(raw.x[0, -1]), "switches": sum(1 for e in raw.events if e[1] != e[2]),
    "compiles_after_first": [(c[1], c[3] - c[2]) for c in calls[n_first:] if c[0] == "numba:compile" and c[5] is None],
    "rows": rows,
}))
"""


def _uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def profile(config: str = "hybrid4", tree: str | None = None) -> dict:
    """The child's measurements for ``config`` in a fresh process with empty caches."""
    tree = tree or os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with tempfile.TemporaryDirectory(prefix="compile-profile-") as cache:
        env = dict(os.environ, PYTHONPATH=tree, GTSCTL_CACHE_DIR=os.path.join(cache, "gts"),
                   NUMBA_CACHE_DIR=os.path.join(cache, "numba"))
        before = _uptime()
        proc = subprocess.run([sys.executable, "-c", _CHILD, config], env=env, capture_output=True, text=True,
                              timeout=3600, cwd=tempfile.gettempdir())
        after = _uptime()
    if proc.returncode != 0:
        raise SystemExit(proc.stderr)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["uptime_before"], out["uptime_after"] = before, after
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="hybrid4")
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--tree", default=None)
    a = ap.parse_args(argv)
    out = profile(a.config, a.tree)
    if a.json:
        print(json.dumps(out))
        return 0
    with open(os.path.join(tempfile.gettempdir(), f"compile-profile-{a.config}.json"), "w") as fh:
        json.dump(out, fh)
    print(out["uptime_before"])
    print(f"{a.config}: first call {out['first_call_s']:.1f} s wall, {out['first_call_cpu_s']:.1f} s CPU (import {out['import_s']:.1f} s), peak "
          f"{out['peak_mb']:.0f} MB; compile {out['compile_s']:.1f} s, LLVM {out['llvm_s']:.1f} s, "
          f"{out['n_compiles']} compiles; warm hybrid4 run {out['warm_run_ms']:.2f} ms "
          f"(theta_l(10) = {out['theta_l_10']:.7f}, {out['switches']} switches)")
    rows = sorted(out["rows"].items(), key=lambda kv: -kv[1]["excl"])
    print(f"{'function':40s} {'n':>3s} {'excl s':>7s} {'incl s':>7s} {'llvm s':>7s}")
    for name, r in rows[:a.top]:
        print(f"{name[:40]:40s} {r['n']:3d} {r['excl']:7.2f} {r['incl']:7.2f} {r['llvm']:7.2f}")
    rest = rows[a.top:]
    if rest:
        print(f"{len(rest)} more: {sum(r['excl'] for _, r in rest):.2f} s exclusive")
    if out["compiles_after_first"]:
        print("compiled after the first call:", out["compiles_after_first"])
    print(f"first run_gts call after it: {out['hybrid4_first_run_s']:.2f} s; peak at the end {out['peak_mb_end']:.0f} MB")
    print(out["uptime_after"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

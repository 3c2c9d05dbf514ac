"""The PID-loop prediction with G(jw) point by point (python-control) and vectorized, side by side.

Run:  python benchmarks/pid_prediction.py [--repeat 7]

The case is row 1 of the README limit-cycle table (symmetric gap 0.05 rad, k = 0.3,
Kp = 1, Ki = 0.2, Kd = 0.02, viscous: A = 0.1479 rad, omega = 2.917 rad/s).  In one run,
alternated, ``--repeat`` times each:

* old: :func:`~gtsctl.limit_cycles.harmonic_balance.harmonic_balance` of ``G`` given as a
  scalar callable through python-control, ``complex(np.squeeze(lp.G_ss(s)))`` -- what
  ``LinearPart.__call__`` was before issue 12: one ``StateSpace.__call__`` per frequency of
  the 2000-point Nyquist scan, each re-trying ``import slycot``;
* new: :func:`gtsctl.predict_pid_loop` as it is (``LinearPart`` evaluates the whole scan in
  one batched solve).

Both include the loop breaking (``linear_part``).  Medians in ms, the ratio old / new, and the
two predictions (they must agree: same equations, same root finder).  The second table times
the 2000-point scan ``G(1j * w)`` alone.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import gtsctl
from gtsctl.limit_cycles.harmonic_balance import harmonic_balance
from gtsctl.limit_cycles.pid_prediction import default_amplitudes
from gtsctl.params import TABLE1


def old_way(loop):
    """The prediction with G evaluated through python-control one frequency at a time."""
    lp = loop.linear_part()
    return harmonic_balance(lambda s: complex(np.squeeze(lp.G_ss(s))), loop.dead_zone_df(),
                            default_amplitudes(loop), None, mean_target=0.0, integrator=True, tol=1e-8)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args(argv)
    sym = TABLE1.replace(alpha_r=0.05, alpha_l=0.05, k_r=0.3, k_l=0.3)
    loop = gtsctl.PIDLoop(sym, gtsctl.PIDGains(1.0, 0.2, 0.02))
    ways = {"old (ct per frequency)": lambda: old_way(loop), "new (vectorized)": lambda: gtsctl.predict_pid_loop(loop)}
    for f in ways.values():  # warm-up: imports, first calls
        f()
    times = {k: [] for k in ways}
    results = {}
    for _ in range(args.repeat):
        for name, f in ways.items():
            t0 = time.perf_counter()
            results[name] = f()
            times[name].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) * 1e3 for k, v in times.items()}
    print(f"predict_pid_loop, README limit-cycle row 1, median of {args.repeat} (alternated):")
    for k in ways:
        c = results[k].cycles[0]
        print(f"  {k:24s} {med[k]:8.1f} ms   A = {c.amplitude:.10g} rad, omega = {c.omega:.10g} rad/s")
    (a, b) = (results[k].cycles[0] for k in ways)
    print(f"  ratio old / new {med['old (ct per frequency)'] / med['new (vectorized)']:.1f};  "
          f"|dA|/A = {abs(a.amplitude - b.amplitude) / b.amplitude:.1e}, |domega|/omega = {abs(a.omega - b.omega) / b.omega:.1e}")

    lp = loop.linear_part()
    s = 1j * np.geomspace(1e-3, 1e3, 2000)
    scan = {"old (ct per frequency)": lambda: np.array([complex(np.squeeze(lp.G_ss(x))) for x in s]),
            "new (vectorized)": lambda: lp(s)}
    t = {k: [] for k in scan}
    vals = {}
    for _ in range(args.repeat):
        for name, f in scan.items():
            t0 = time.perf_counter()
            vals[name] = f()
            t[name].append(time.perf_counter() - t0)
    m = {k: statistics.median(v) * 1e3 for k, v in t.items()}
    old, new = vals.values()
    print("the 2000-point Nyquist scan G(1j w) alone:")
    for k in scan:
        print(f"  {k:24s} {m[k]:8.2f} ms")
    print(f"  ratio old / new {m['old (ct per frequency)'] / m['new (vectorized)']:.0f};  "
          f"max relative difference {np.max(np.abs(old - new) / np.abs(old)):.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

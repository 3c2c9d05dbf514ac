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

The third table times the crossings of the Nyquist curve with the ``-1/N(A)`` locus (1500
amplitudes x 2000 frequencies): before, ``segment_crossings_loop`` below (the loop of
``harmonic_balance._segment_crossings`` before it was vectorized, one numpy pass over b per
segment of a), against the vectorized ``_segment_crossings``; both alone and inside
``predict_pid_loop`` (the loop patched in), with the crossings and predictions compared.
"""

from __future__ import annotations

import argparse
import statistics
import time
from unittest import mock

import numpy as np

import gtsctl
from gtsctl.limit_cycles import harmonic_balance as hb
from gtsctl.limit_cycles.harmonic_balance import harmonic_balance
from gtsctl.limit_cycles.pid_prediction import default_amplitudes
from gtsctl.params import TABLE1


def old_way(loop):
    """The prediction with G evaluated through python-control one frequency at a time."""
    lp = loop.linear_part()
    return harmonic_balance(lambda s: complex(np.squeeze(lp.G_ss(s))), loop.dead_zone_df(),
                            default_amplitudes(loop), None, mean_target=0.0, integrator=True, tol=1e-8)


def segment_crossings_loop(a: np.ndarray, b: np.ndarray):
    """The "before" twin: ``_segment_crossings`` as it was, a Python loop over the segments of a.

    (It reports a crossing at a vertex shared by two segments twice; the Nyquist scan of the
    benchmark case has none, so the rows must be equal.)
    """
    out = []
    for i in range(len(a) - 1):
        p, r = a[i], a[i + 1] - a[i]
        if not (np.isfinite(p) and np.isfinite(r)):
            continue
        qs, ss = b[:-1], b[1:] - b[:-1]
        cross = r.real * ss.imag - r.imag * ss.real
        d = qs - p
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (d.real * ss.imag - d.imag * ss.real) / cross
            t = (d.real * r.imag - d.imag * r.real) / cross
        ok = np.isfinite(s) & np.isfinite(t) & (np.abs(cross) > 0) & (s >= 0) & (s <= 1) & (t >= 0) & (t <= 1)
        for j in np.nonzero(ok)[0]:
            out.append((i, float(s[j]), int(j), float(t[j])))
    return out


def timed(ways: dict, repeat: int):
    """Median times [ms] and last results of the callables in ``ways``, alternated ``repeat`` times."""
    times, results = {k: [] for k in ways}, {}
    for _ in range(repeat):
        for name, f in ways.items():
            t0 = time.perf_counter()
            results[name] = f()
            times[name].append(time.perf_counter() - t0)
    return {k: statistics.median(v) * 1e3 for k, v in times.items()}, results


def crossings_table(loop, repeat: int) -> None:
    """The third table: the crossing finder before and now, alone and inside predict_pid_loop."""
    F, amps = loop.dead_zone_df(), default_amplitudes(loop)
    Nv = np.array([complex(F.describing_function(A)) for A in amps])
    with np.errstate(divide="ignore"):
        locus = np.where(Nv != 0, -1.0 / Nv, np.nan + 0j)
    nyq = loop.linear_part()(1j * np.geomspace(1e-3, 1e3, 2000))
    alone = {"before (loop)": lambda: segment_crossings_loop(locus, nyq),
             "now (vectorized)": lambda: hb._segment_crossings(locus, nyq)}

    def predict_before():
        with mock.patch.object(hb, "_segment_crossings", segment_crossings_loop):
            return gtsctl.predict_pid_loop(loop)

    whole = {"before (loop)": predict_before, "now (vectorized)": lambda: gtsctl.predict_pid_loop(loop)}
    for f in (*alone.values(), *whole.values()):  # warm-up
        f()
    m1, rows = timed(alone, repeat)
    m2, res = timed(whole, repeat)
    before, now = rows.values()
    print(f"the crossings ({len(amps) - 1} locus x {len(nyq) - 1} Nyquist segments), median of {repeat}:")
    for k in alone:
        print(f"  {k:24s} {m1[k]:8.2f} ms alone, {m2[k]:8.1f} ms in predict_pid_loop")
    (a, b) = (r.cycles[0] for r in res.values())
    print(f"  ratio before / now {m1['before (loop)'] / m1['now (vectorized)']:.0f} alone, "
          f"{m2['before (loop)'] / m2['now (vectorized)']:.1f} in predict_pid_loop;  same rows: {before == now} "
          f"({len(now)}), same cycle: {(a.amplitude, a.omega) == (b.amplitude, b.omega)}")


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
    crossings_table(loop, args.repeat)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Round trips of the fit: do the 95 % intervals cover the truth? (issue 20, item 5)

Run ``python analysis/identify_coverage.py OUT_DIR [--trials N] [--t-final T] [--quick]``.
Each seeded trial draws true parameters uniformly within :data:`RANGES` (independently of
the fit's start, Table 1), synthesizes the default chirp record of that rig (16-bit encoders,
0.005 N m torque noise, 1 kHz; :func:`gtsctl.identify.design.synthesize`), fits the 8
default free parameters from Table 1 and records, per parameter, whether the 95 % interval
holds the truth, and the gap's relative error.  Writes ``coverage_trials.csv`` and
``coverage.md`` (the table: coverage per parameter against the 90-99 % target, median
relative error, failed fits, wall time, machine load).
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from pathlib import Path

import numpy as np

from gtsctl.errors import GtsctlNumericalError
from gtsctl.identify import default_free, excitation, fit_record, synthesize
from gtsctl.params import TABLE1

RANGES = {"J_l": (0.4, 0.6), "c_l": (0.08, 0.16), "k_r": (0.24, 0.36), "k_l": (0.16, 0.24),
          "alpha_r": (0.0007, 0.0015), "alpha_l": (0.0014, 0.003), "F_c": (0.45, 0.65), "F_s": (1.3, 1.7)}
"""The documented ranges of the true parameters (Table 1 within each; about +-20 % and +-50 % on the gap)."""
TARGET = (0.90, 0.99)
"""The coverage an identifiable parameter's 95 % interval should reach over the trials (the issue's band)."""


def trial(seed: int, t_final: float) -> dict:
    """One seeded round trip: truth drawn, record synthesized, fit from Table 1; a row of the table."""
    rng = np.random.default_rng(seed)
    truth = TABLE1.replace(**{k: float(rng.uniform(*v)) for k, v in RANGES.items()})
    t, tau = excitation("chirp", t_final=t_final)
    rec = synthesize(t, tau, truth, rng=rng)
    row = {"seed": seed}
    start = time.perf_counter()
    try:
        res = fit_record(rec)
    except GtsctlNumericalError as exc:
        row.update(failed=1, message=str(exc)[:120], wall_s=time.perf_counter() - start)
        return row
    row.update(failed=0, message="", wall_s=time.perf_counter() - start, simulations=res.evaluations[1],
               rms_theta_m=res.rms["theta_m"], notes=len(res.notes))
    for i, name in enumerate(res.free):
        true = getattr(truth, name)
        row[f"{name}_covered"] = int(res.ci_low[i] <= true <= res.ci_high[i])
        row[f"{name}_relerr"] = float((res.estimate[i] - true) / true)
        row[f"{name}_relse"] = float(res.stderr[i] / abs(res.estimate[i]))
    return row


def run(out_dir, trials: int = 100, t_final: float = 2.0, quick: bool = False) -> dict:
    """All trials; writes the CSV and the markdown table into ``out_dir``; returns the summary per parameter.

    Parameters
    ----------
    out_dir : path
        Folder for ``coverage_trials.csv`` and ``coverage.md``.
    trials : int
        Number of seeded trials (seeds 0 .. trials - 1).
    t_final : float
        Length of each record [s].
    quick : bool
        3 trials of 1.5 s (the test suite's run).
    """
    if quick:
        trials, t_final = 3, 1.5
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    load = os.getloadavg()
    start = time.perf_counter()
    rows = [trial(seed, t_final) for seed in range(trials)]
    wall = time.perf_counter() - start
    names = default_free("physical", "stribeck")
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k != "seed", k))
    with (out / "coverage_trials.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    ok = [r for r in rows if not r["failed"]]
    summary = {}
    for name in names:
        cov = float(np.mean([r[f"{name}_covered"] for r in ok])) if ok else float("nan")
        err = float(np.median([abs(r[f"{name}_relerr"]) for r in ok])) if ok else float("nan")
        summary[name] = {"coverage": cov, "median_abs_relerr": err}
    gap = [max(abs(r["alpha_r_relerr"]), abs(r["alpha_l_relerr"])) for r in ok]
    lines = [f"Round trips: {trials} seeded trials, {t_final:g} s chirp at 1 kHz, 16-bit encoders, 0.005 N m torque "
             f"noise; {len(rows) - len(ok)} fits failed; {wall:.0f} s wall ({wall / max(trials, 1):.1f} s per trial), "
             f"load average at start {load[0]:.2f} (2 cores)" + (" (quick mode)" if quick else ""), "",
             "| parameter | coverage of the 95 % interval | median abs. relative error | target 90-99 % |",
             "|---|---|---|---|"]
    for name, s in summary.items():
        verdict = "met" if TARGET[0] <= s["coverage"] <= TARGET[1] else "missed"
        lines.append(f"| {name} | {100 * s['coverage']:.0f} % | {s['median_abs_relerr']:.2e} | {verdict} |")
    if gap:
        lines += ["", f"Gap: max(|relative error|) of alpha_r, alpha_l <= 5 % in {100 * np.mean(np.array(gap) <= 0.05):.0f} % "
                      f"of the fits (median {np.median(gap):.2e})."]
    (out / "coverage.md").write_text("\n".join(lines) + "\n")
    return {"summary": summary, "rows": rows, "wall_s": wall, "gap_within_5pct": float(np.mean(np.array(gap) <= 0.05))
            if gap else float("nan")}


def main() -> None:
    """Command line: ``identify_coverage.py OUT_DIR [--trials N] [--t-final T] [--quick]``; prints the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir")
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--t-final", type=float, default=2.0)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    run(args.out_dir, trials=args.trials, t_final=args.t_final, quick=args.quick)
    print((Path(args.out_dir) / "coverage.md").read_text())


if __name__ == "__main__":
    main()

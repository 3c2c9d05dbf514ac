"""Where the PID loop hunts: limit cycles over (Kp, Ki) and gap width, DF prediction vs simulation.

For each gap configuration and each (Kp, Ki) on a grid (Kd fixed), the study

1. predicts the limit cycles of the mesh angle q by harmonic balance
   (:func:`gtsctl.limit_cycles.pid_prediction.predict_pid_loop`, dual-input dead zone, dc balance);
2. simulates the loop from rest with a unit step of the reference until the orbit is
   periodic (:func:`gtsctl.limit_cycles.detection.simulate_pid_loop`), and measures it;
3. records both and the relative errors of the prediction (not tuned).

Gap configurations: symmetric (k_r = k_l = 0.3 N m/rad, alpha_r = alpha_l = g) and
asymmetric (Table 1 slopes k_r = 0.3, k_l = 0.2 and alpha_l = 2 alpha_r = 2g), for
several g.  With viscous friction the loop is homogeneous in the gap (Dead(q; g) =
g Dead(q/g; 1) and G is linear), so A/g and omega do not depend on g: the gap-width
axis of the map is a check of that scaling, in the prediction and in the simulation.
The full run adds one Stribeck-friction case (stick-slip) to show where the single
describing-function picture fails.

Outputs in ``--out`` (default ``analysis/out/limit_cycles``): ``limit_cycles.csv``,
``limit_cycles.md`` (the table) and ``limit_cycles.png`` (one map per gap
configuration: marker = simulated outcome, colour = relative amplitude error).

Run: ``python analysis/limit_cycles.py [--out DIR] [--quick]`` (quick: 3 loops, a few seconds).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

from gtsctl.limit_cycles.pid_prediction import predict_pid_loop
from gtsctl.limit_cycles.detection import compare, simulate_pid_loop
from gtsctl.params import TABLE1
from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop

KD = 0.02
KP_FULL = (0.1, 0.3, 1.0, 2.0, 3.0)
KI_FULL = (0.0, 0.1, 0.2, 0.5, 1.0)
GAPS_FULL = (0.01, 0.05)
COLUMNS = ("config", "friction", "gap", "kp", "ki", "kd", "n_pred", "A_pred", "omega_pred", "bias_pred", "stable_pred",
           "residual", "sim_status", "A_sim", "omega_sim", "mean_sim", "err_A", "err_omega", "err_mean_over_A",
           "A_pred_over_gap", "A_sim_over_gap", "seconds")


def gap_params(config: str, g: float):
    """Gearbox parameters of a gap configuration ('symmetric' or 'asymmetric') with half-gap g [rad]."""
    if config == "symmetric":
        return TABLE1.replace(k_r=0.3, k_l=0.3, alpha_r=g, alpha_l=g)
    return TABLE1.replace(k_r=0.3, k_l=0.2, alpha_r=g, alpha_l=2 * g)


def run_case(config: str, g: float, kp: float, ki: float, kd: float = KD, friction: str = "viscous",
             t_final: float | None = None) -> dict:
    """One row of the table."""
    t0 = time.perf_counter()
    loop = PIDLoop(gap_params(config, g), PIDGains(kp, ki, kd), friction=friction, r=1.0)
    pred = predict_pid_loop(loop)
    stable = [c for c in pred.cycles if c.stable]
    if t_final is None:  # ~40 predicted periods, at least 100 s
        t_final = max(100.0, 40 * stable[0].period) if stable else 100.0
    # stick-slip: long periods, 20 samples/s (the engine sticks exactly); viscous: the default grid
    n = None if friction == "viscous" else int(math.ceil(t_final * 20.0)) + 1
    sim = simulate_pid_loop(loop, t_final=t_final, t_eval=n)
    cmp = compare(pred, sim)
    c = stable[0] if stable else (pred.cycles[0] if pred.cycles else None)
    s = sim.cycle
    nan = math.nan
    return {
        "config": config, "friction": friction, "gap": g, "kp": kp, "ki": ki, "kd": kd, "n_pred": len(pred.cycles),
        "A_pred": c.amplitude if c else nan, "omega_pred": c.omega if c else nan, "bias_pred": c.bias if c else nan,
        "stable_pred": (c.stable if c else ""), "residual": c.residual if c else nan,
        "sim_status": sim.detection.status, "A_sim": s.amplitude if s else nan, "omega_sim": s.omega if s else nan,
        "mean_sim": s.mean if s else nan,
        "err_A": cmp.rel_err_amplitude if cmp.rel_err_amplitude is not None else nan,
        "err_omega": cmp.rel_err_omega if cmp.rel_err_omega is not None else nan,
        "err_mean_over_A": cmp.rel_err_mean if cmp.rel_err_mean is not None else nan,
        "A_pred_over_gap": (c.amplitude / g) if c else nan, "A_sim_over_gap": (s.amplitude / g) if s else nan,
        "seconds": time.perf_counter() - t0,
    }


def cases(quick: bool):
    """The (config, gap, kp, ki, friction, t_final) list of the study."""
    if quick:
        return [("symmetric", 0.05, 1.0, 0.2, "viscous", 60.0), ("asymmetric", 0.001, 1.0, 0.2, "viscous", 60.0),
                ("symmetric", 0.05, 0.1, 0.0, "viscous", 60.0)]
    out = [(cfg, g, kp, ki, "viscous", None) for cfg in ("symmetric", "asymmetric") for g in GAPS_FULL
           for kp in KP_FULL for ki in KI_FULL]
    out.append(("symmetric", 0.05, 1.0, 0.2, "stribeck", 4000.0))
    return out


def _fmt(v) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def write_table(rows: list[dict], out: Path) -> None:
    with open(out / "limit_cycles.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    cols = [c for c in COLUMNS if c not in ("kd", "seconds")]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_fmt(r[c]) for c in cols) + " |" for r in rows]
    errs = np.array([abs(r["err_A"]) for r in rows if not math.isnan(r["err_A"]) and r["friction"] == "viscous"])
    errw = np.array([abs(r["err_omega"]) for r in rows if not math.isnan(r["err_omega"]) and r["friction"] == "viscous"])
    agree = sum((r["n_pred"] > 0) == (r["sim_status"] == "cycle") for r in rows if r["friction"] == "viscous")
    n_visc = sum(r["friction"] == "viscous" for r in rows)
    summary = [f"Kd = {KD}; reference step r = 1 rad from rest; A, bias, mean of q [rad], omega [rad/s].", ""]
    if errs.size:
        summary.append(f"viscous friction: prediction of 'cycle / no cycle' agrees with simulation in {agree}/{n_visc} "
                       f"loops; |err A| median {np.median(errs):.3g}, max {errs.max():.3g}; |err omega| median "
                       f"{np.median(errw):.3g}, max {errw.max():.3g} (over {errs.size} loops with both).")
    (out / "limit_cycles.md").write_text("# Limit cycles of the PID loop: prediction vs simulation\n\n"
                                         + "\n".join(summary) + "\n\n" + "\n".join(lines) + "\n")


def plot_maps(rows: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = sorted({(r["config"], r["gap"]) for r in rows if r["friction"] == "viscous"})
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.8), squeeze=False)
    markers = {"cycle": "o", "equilibrium": "v", "diverged": "x", "not converged": "s"}
    for ax, (cfg, g) in zip(axes[0], keys):
        sel = [r for r in rows if r["config"] == cfg and r["gap"] == g and r["friction"] == "viscous"]
        for status, m in markers.items():
            pts = [r for r in sel if r["sim_status"] == status]
            if not pts:
                continue
            col = [abs(r["err_A"]) if not math.isnan(r["err_A"]) else 0.0 for r in pts]
            sc = ax.scatter([r["kp"] for r in pts], [r["ki"] for r in pts], c=col, marker=m, cmap="viridis",
                            vmin=0, vmax=0.2, s=70, label=f"sim: {status}")
        for r in sel:
            if r["n_pred"]:
                ax.annotate("HB", (r["kp"], r["ki"]), textcoords="offset points", xytext=(5, 5), fontsize=6)
        ax.set_xscale("log")
        ax.set_xlabel("Kp [N m/rad]")
        ax.set_ylabel("Ki [N m/(rad s)]")
        ax.set_title(f"{cfg}, gap {g:g} rad", fontsize=9)
        ax.legend(fontsize=6)
    fig.colorbar(sc, ax=axes[0].tolist(), label="|relative error of A|")
    fig.savefig(out / "limit_cycles.png", dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "limit_cycles"))
    ap.add_argument("--quick", action="store_true", help="3 loops (for the test suite)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for cfg, g, kp, ki, fr, tf in cases(args.quick):
        rows.append(run_case(cfg, g, kp, ki, friction=fr, t_final=tf))
        r = rows[-1]
        print(f"{cfg:10s} {fr:8s} g={g:<6g} Kp={kp:<4g} Ki={ki:<4g} pred={r['n_pred']} A={_fmt(r['A_pred']):>9s} "
              f"w={_fmt(r['omega_pred']):>7s} | sim {r['sim_status']:13s} A={_fmt(r['A_sim']):>9s} "
              f"w={_fmt(r['omega_sim']):>7s} errA={_fmt(r['err_A'])} errw={_fmt(r['err_omega'])} ({r['seconds']:.1f}s)",
              flush=True)
    write_table(rows, out)
    plot_maps(rows, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())

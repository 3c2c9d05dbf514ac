"""What the soft degree rho does to the smooth model's small-signal stiffness inside the gap.

The smooth dead zone Ts (eq. 12) replaces the corners of Dead (eq. 2) by softplus curves of
width ~ 1/(rho k).  Its slope at q = 0, from eq. 22's logistic terms, is

    Ts'(0) = k_r / (1 + e^{rho k_r alpha_r}) + k_l / (1 + e^{rho k_l alpha_l}),

which tends to 0 (a real gap) only when rho k alpha >> 1.  With Table 1 (rho = 20,
alpha = 0.001 / 0.002 rad) rho k alpha ~ 0.006-0.008: Ts'(0) ~ (k_r + k_l)/2, the smoothing
width 1/(rho k) ~ 0.17-0.25 rad is ~100 times the 0.003 rad gap, and the smooth model has
practically no gap.

For each rho the study writes one row of ``gap_stiffness.csv`` / ``gap_stiffness.md``:

* ``Ts_d1_0``: Ts'(0) from the linearization of the smooth plant (``mesh_stiffness``, the
  T_mesh row of C), and ``Ts_d1_0_closed`` from the closed form above;
* ``ratio_to_mean_k``: Ts'(0) / ((k_r + k_l)/2);
* ``width_r, width_l``: smoothing widths 1/(rho k_r), 1/(rho k_l) [rad];
* ``min_Ts_d1`` and ``q_at_min``: the smallest slope and where it is;
* ``gap_width_eff``: the length of {q : Ts'(q) < min(k_r, k_l)/2} [rad] -- 0 when the slope
  never drops that low (no gap), -> alpha_r + alpha_l as rho -> inf (for Dead it is exactly the gap);
* ``max_err``: max over q of |Ts - Dead| [N m] (grid of 200001 points over the range where
  they differ, plus the two corners); below the bound ln 2/rho.  For small rho the two softplus terms of eq. 12
  nearly cancel in the gap, so the error is largest on the flanks, where Ts' ~ (k_r + k_l)/2
  instead of k_r or k_l;
* ``omega_load``: the load's small-signal natural frequency sqrt(k_g^2 Ts'(0)/J_l) [rad/s]
  (0 for the exact dead zone in the gap).

and ``gap_stiffness.png``: Ts and Dead near the gap, Ts' near the gap, and Ts'(0) vs rho.

Run: ``python analysis/gap_stiffness.py [--out DIR] [--quick]`` (quick: 3 rho values, coarse grids).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from gtsctl.models.backlash import dead_zone, smooth_dead_zone, smooth_dead_zone_d1
from gtsctl.linearization.linearize import linearize
from gtsctl.params import TABLE1, GearboxParams

RHOS_FULL = (2.0, 20.0, 200.0, 2e3, 2e4, 2e5, 2e6)
RHOS_QUICK = (20.0, 2e3, 2e5)
COLUMNS = ("rho", "width_r", "width_l", "Ts_d1_0", "Ts_d1_0_closed", "ratio_to_mean_k", "min_Ts_d1",
           "q_at_min", "gap_width_eff", "max_err", "ln2_over_rho", "omega_load")


def ts_d1_0_closed(p: GearboxParams) -> float:
    """Closed form of Ts'(0) [N m/rad] (eq. 12 differentiated at q = 0)."""
    def tail(k, u):  # k/(1 + e^u) for u >= 0, written as k e^-u/(1 + e^-u): no overflow
        return k * math.exp(-u) / (1.0 + math.exp(-u))

    return tail(p.k_r, p.rho * p.k_r * p.alpha_r) + tail(p.k_l, p.rho * p.k_l * p.alpha_l)


def effective_gap(p: GearboxParams) -> tuple[float, float, float]:
    """(min Ts' [N m/rad], q at the min [rad], length of {q: Ts'(q) < min(k)/2} [rad])."""
    def d1(q):
        return float(smooth_dead_zone_d1(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho))

    kmin = min(p.k_r, p.k_l)
    reach = p.alpha_r + p.alpha_l + 40.0 / (p.rho * kmin)  # Ts' is within e^-40 of its flank values beyond
    res = minimize_scalar(d1, bounds=(-p.alpha_l - reach, p.alpha_r + reach), method="bounded",
                          options={"xatol": 1e-12 * reach})
    q_min, s_min = float(res.x), float(res.fun)
    thr = 0.5 * kmin
    if s_min >= thr:
        return s_min, q_min, 0.0
    left = brentq(lambda q: d1(q) - thr, q_min - reach, q_min, xtol=1e-15)
    right = brentq(lambda q: d1(q) - thr, q_min, q_min + reach, xtol=1e-15)
    return s_min, q_min, right - left


def stiffness_row(p: GearboxParams) -> dict[str, float]:
    """One table row for the parameters ``p`` (see the module docstring)."""
    # w_m = 1 rad/s: away from the friction switching speeds, so the linearization exists.
    lin = linearize("smooth", [0.0, 0.0, 0.0, 1.0], 0.6567, params=p)
    k0 = lin.mesh_stiffness
    s_min, q_min, width = effective_gap(p)
    # |Ts - Dead| -> 0 far from the gap (beyond ~40/(rho k) it is < e^-40/rho); grid over that range.
    reach = p.alpha_r + p.alpha_l + 40.0 / (p.rho * min(p.k_r, p.k_l))
    q = np.concatenate([np.linspace(-p.alpha_l - reach, p.alpha_r + reach, 200001), [-p.alpha_l, p.alpha_r]])
    err = float(np.max(np.abs(smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
                              - dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l))))
    return {
        "rho": p.rho, "width_r": 1 / (p.rho * p.k_r), "width_l": 1 / (p.rho * p.k_l),
        "Ts_d1_0": k0, "Ts_d1_0_closed": ts_d1_0_closed(p), "ratio_to_mean_k": k0 / (0.5 * (p.k_r + p.k_l)),
        "min_Ts_d1": s_min, "q_at_min": q_min, "gap_width_eff": width, "max_err": err,
        "ln2_over_rho": math.log(2.0) / p.rho,
        "omega_load": math.sqrt(p.k_g**2 * k0 / p.J_l),
    }


def _write_tables(rows: list[dict], out: Path) -> None:
    with open(out / "gap_stiffness.csv", "w", encoding="utf-8") as fh:
        fh.write(",".join(COLUMNS) + "\n")
        for r in rows:
            fh.write(",".join(f"{r[c]:.10g}" for c in COLUMNS) + "\n")
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(f"{r[c]:.4g}" for c in COLUMNS) + " |" for r in rows]
    (out / "gap_stiffness.md").write_text(
        "Smooth dead zone Ts (eq. 12) near the gap, Table 1 except rho "
        f"(true gap alpha_r + alpha_l = {TABLE1.alpha_r + TABLE1.alpha_l:g} rad).\n\n" + "\n".join(lines) + "\n",
        encoding="utf-8")


def _plot(params: GearboxParams, rhos, rows, out: Path, n: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = params
    q = np.linspace(-0.01, 0.01, n)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for rho in rhos:
        axes[0].plot(q, smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, rho), label=f"Ts, rho={rho:g}")
        axes[1].plot(q, smooth_dead_zone_d1(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, rho), label=f"rho={rho:g}")
    axes[0].plot(q, dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l), "k--", lw=1.5, label="Dead (eq. 2)")
    axes[1].plot(q, np.where(q > p.alpha_r, p.k_r, 0.0) + np.where(q < -p.alpha_l, p.k_l, 0.0), "k--", lw=1.5,
                 label="Dead'")
    for ax in axes[:2]:
        ax.axvspan(-p.alpha_l, p.alpha_r, color="0.85", label="gap")
        ax.set_xlabel("q [rad]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    axes[0].set_ylabel("mesh torque [N m]")
    axes[0].set_title("Ts and Dead near the gap")
    axes[1].set_ylabel("Ts'(q) [N m/rad]")
    axes[1].set_title("small-signal stiffness Ts'(q)")
    r = np.array([row["rho"] for row in rows])
    k0 = np.array([row["Ts_d1_0"] for row in rows])
    axes[2].loglog(r, np.maximum(k0, 1e-300), "o-", label="Ts'(0) (linearization)")
    axes[2].axhline(0.5 * (p.k_r + p.k_l), color="k", ls="--", label="(k_r + k_l)/2")
    axes[2].axvline(p.rho, color="r", ls=":", label=f"Table 1 rho = {p.rho:g}")
    axes[2].set_ylim(1e-12, 1.0)
    axes[2].set_xlabel("rho [1/(N m)]")
    axes[2].set_ylabel("Ts'(0) [N m/rad]")
    axes[2].set_title("stiffness mid-gap vs rho")
    axes[2].grid(alpha=0.3, which="both")
    axes[2].legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(out / "gap_stiffness.png", dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Write gap_stiffness.{csv,md,png} into ``--out``; return 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "out" / "gap_stiffness"),
                    help="output folder (created)")
    ap.add_argument("--quick", action="store_true", help="3 rho values and coarse grids (for the test suite)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rhos = RHOS_QUICK if args.quick else RHOS_FULL
    rows = [stiffness_row(TABLE1.replace(rho=rho)) for rho in rhos]
    _write_tables(rows, out)
    _plot(TABLE1, rhos, rows, out, n=401 if args.quick else 4001)
    for r in rows:
        print(f"rho={r['rho']:<8g} Ts'(0)={r['Ts_d1_0']:.4g} N m/rad ({100 * r['ratio_to_mean_k']:.3g}% of mean k), "
              f"1/(rho k_r)={r['width_r']:.3g} rad, effective gap {r['gap_width_eff']:.4g} rad, "
              f"max|Ts-Dead|={r['max_err']:.3g} N m, load omega_n={r['omega_load']:.3g} rad/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

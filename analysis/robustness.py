"""Robustness of the paper's FL design when the plant is not the model it was designed on.

Run ``python analysis/robustness.py OUT_DIR [--quick]``.  Writes into OUT_DIR
``robustness.csv``, ``robustness.md`` (the table and what it says about the paper's claims),
``robustness_traces.png`` and ``robustness_errors.png``.

The controller is always the paper's: the FL law of the smooth two-rule model with the Table 1
parameters (eqs. 19-27) and the outer loop with all poles at -3 (eqs. 29-31), reference
r = 2 rad from x0 = [2, 0.5, 10, 1].  It drives

* ``smooth``: the design model itself (the reference case);
* ``hybrid4``: the four-rule model (exact dead zone, two-line friction, plastic impact);
* ``physical/stribeck``: eq. 1 with the exact dead zone, Stribeck friction with stiction
  and the reaction torque,

all simulated event-exact on the compiled engine (:class:`gtsctl.FastClosedLoop`,
``engine='events'``: exact switch counts, stiction as a stuck mode).  One change at a time
from the nominal case:

* ``rho``: the softness of Ts that the *law* uses (the exact-dead-zone plants have none);
* ``J_l``: the plant's load inertia +-20 % (the law keeps Table 1's);
* ``gap``: the plant's alpha_r and alpha_l +-20 %;
* ``sign(0)=torque``: the law's friction compensation a_i sign(omega_m) with the motor held at
  omega_m = 0 takes the sign of the commanded torque (``sign_at_rest='torque'``) instead of
  sign(0) = 0 (the default, ``'zero'``): the knife edge of lab 6.

Measured on the output samples: the steady-state error r - theta_l(t_final), max |tau|, the
time to standstill (after which |omega_l| and |omega_m| stay below STANDSTILL_SPEED), a limit
cycle of theta_l in the second half of the run (:func:`gtsctl.limit_cycles.detection.detect_cycle`);
and the mode switch count of the event engine (independent of the samples).
"""

from __future__ import annotations

import csv
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

import gtsctl
from gtsctl.errors import GtsctlNumericalError
from gtsctl.limit_cycles.detection import detect_cycle
from gtsctl.params import TABLE1, GearboxParams

STANDSTILL_SPEED = 1e-4
"""|omega_l| and |omega_m| below this [rad/s] count as standing still."""
NO_ERROR = 1e-6
"""|r - theta_l(t_final)| below this [rad] counts as "no steady-state error"."""
PLANTS = (("smooth", "viscous"), ("hybrid4", "viscous"), ("physical", "stribeck"))
R = 2.0
"""The paper's reference [rad] (FastClosedLoop's default)."""


@dataclasses.dataclass(frozen=True)
class Case:
    """One run: the plant, its parameters, and the parameters the law is designed on."""

    plant: str
    friction: str
    change: str  # 'nominal', 'rho=5', 'J_l+20%', ...
    params: GearboxParams
    design: GearboxParams
    sign_at_rest: str = "zero"


@dataclasses.dataclass(frozen=True)
class Row:
    plant: str
    friction: str
    change: str
    steady_state_error: float  # [rad]
    peak_torque: float  # [N m]
    switch_count: int
    standstill_time: float | None  # [s]
    cycle: str  # of theta_l: 'cycle', 'equilibrium', 'decaying' (dies out), 'not converged', ...
    cycle_amplitude: float | None  # [rad]
    cycle_omega: float | None  # [rad/s]
    message: str = ""


def cases(quick: bool) -> list[Case]:
    """The runs: each plant nominal, then one change at a time (fewer in quick mode)."""
    changes: list[tuple[str, GearboxParams, GearboxParams]] = [("nominal", TABLE1, TABLE1)]
    rhos = (5.0,) if quick else (5.0, 80.0)
    for rho in rhos:
        changes.append((f"rho={rho:g}", TABLE1, TABLE1.replace(rho=rho)))
    for e in ((+0.2,) if quick else (-0.2, +0.2)):
        changes.append((f"J_l{e:+.0%}", TABLE1.replace(J_l=TABLE1.J_l * (1 + e)), TABLE1))
    for e in ((-0.2,) if quick else (-0.2, +0.2)):
        changes.append((f"gap{e:+.0%}", TABLE1.replace(alpha_r=TABLE1.alpha_r * (1 + e),
                                                       alpha_l=TABLE1.alpha_l * (1 + e)), TABLE1))
    out = []
    for plant, friction in PLANTS:
        for name, params, design in changes:
            out.append(Case(plant, friction, name, params, design))
        out.append(Case(plant, friction, "sign(0)=torque", TABLE1, TABLE1, "torque"))
    return out


def standstill_time(t: np.ndarray, omega_l: np.ndarray, omega_m: np.ndarray,
                    speed: float = STANDSTILL_SPEED) -> float | None:
    """First sample time after which both speeds stay below ``speed``; None if they never do.

    >>> t = np.arange(5.0)
    >>> standstill_time(t, np.array([1, 1, 0, 0, 0.0]), np.zeros(5))
    2.0
    >>> standstill_time(t, np.array([1, 0, 0, 0, 1.0]), np.zeros(5)) is None
    True
    """
    moving = np.nonzero((np.abs(omega_l) > speed) | (np.abs(omega_m) > speed))[0]
    if moving.size == 0:
        return float(t[0])
    if moving[-1] == t.size - 1:
        return None
    return float(t[moving[-1] + 1])


def run_case(case: Case, t_final: float, points: int) -> tuple[Row, object | None]:
    """Simulate one case; returns its row and the result (None if the run failed)."""
    t = np.linspace(0.0, t_final, points)
    try:
        loop = gtsctl.FastClosedLoop(case.plant, params=case.params, design_params=case.design,
                                     friction=case.friction, sign_at_rest=case.sign_at_rest)
        res = loop.simulate(t_eval=t)
    except GtsctlNumericalError as exc:
        return Row(case.plant, case.friction, case.change, math.nan, math.nan, -1, None, "failed",
                   None, None, str(exc).splitlines()[0]), None
    det = detect_cycle(res.t, res.theta_l, settle_fraction=0.5, n_periods=3, rel_tol=0.02,
                       amplitude_floor=1e-6)
    cyc = det.cycle
    status = "decaying" if det.status == "equilibrium" and "decays" in det.message else det.status
    return Row(case.plant, case.friction, case.change, float(R - res.theta_l[-1]),
               float(np.max(np.abs(res.tau))), int(res.switch_count),
               standstill_time(res.t, res.x[1], res.x[3]), status,
               None if cyc is None else float(cyc.amplitude), None if cyc is None else float(cyc.omega)), res


# -- what the numbers say about the claims -----------------------------------------------------
def verdict_no_steady_state_error(rows: list[Row]) -> str:
    """The claim "complete tracking without steady-state error", against every run.

    >>> rows = [Row("smooth", "viscous", "nominal", 1e-10, 1.5, 3, 4.0, "equilibrium", None, None),
    ...         Row("hybrid4", "viscous", "nominal", 1.4e-3, 1.5, 4, 2.0, "equilibrium", None, None)]
    >>> verdict_no_steady_state_error(rows).startswith("holds only on smooth")
    True
    """
    by_plant: dict[str, list[float]] = {}
    for r in rows:
        if math.isfinite(r.steady_state_error):
            by_plant.setdefault(f"{r.plant}" + (f"/{r.friction}" if r.plant == "physical" else ""), []).append(
                abs(r.steady_state_error))
    holds = [p for p, e in by_plant.items() if max(e) < NO_ERROR]
    parts = [f"{p}: max |r - theta_l| = {max(e):.2g} rad over {len(e)} runs" for p, e in by_plant.items()]
    head = (f"holds only on {', '.join(holds)}" if holds else "holds on no plant") + \
        f" (criterion |r - theta_l(t_final)| < {NO_ERROR:g} rad)"
    return head + "; " + "; ".join(parts)


def verdict_fewest_switchings(rows: list[Row]) -> str:
    """The claim "tracking by the minimum switching number": switch counts of the nominal runs.

    >>> rows = [Row("smooth", "viscous", "nominal", 0.0, 1.5, 3, 4.0, "equilibrium", None, None),
    ...         Row("hybrid4", "viscous", "nominal", 0.0, 1.5, 4, 2.0, "equilibrium", None, None)]
    >>> verdict_fewest_switchings(rows)
    'nominal switch counts: smooth 3, hybrid4 4; fewest on smooth (3); range over all changes: smooth 3-3, hybrid4 4-4'
    """
    nominal = {r.plant: r.switch_count for r in rows if r.change == "nominal" and r.switch_count >= 0}
    ranges = {}
    for r in rows:
        if r.switch_count >= 0:
            lo, hi = ranges.get(r.plant, (r.switch_count, r.switch_count))
            ranges[r.plant] = (min(lo, r.switch_count), max(hi, r.switch_count))
    best = min(nominal, key=nominal.get)
    return ("nominal switch counts: " + ", ".join(f"{p} {n}" for p, n in nominal.items())
            + f"; fewest on {best} ({nominal[best]}); range over all changes: "
            + ", ".join(f"{p} {lo}-{hi}" for p, (lo, hi) in ranges.items()))


# -- output ------------------------------------------------------------------------------------
def _fmt(v, spec=".3g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return "nan"
    return format(v, spec)


def write_table(rows: list[Row], out: Path, t_final: float, quick: bool) -> None:
    with open(out / "robustness.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([f.name for f in dataclasses.fields(Row)])
        for r in rows:
            w.writerow(dataclasses.astuple(r))
    lines = [
        "# Robustness of the paper's FL design" + (" (quick run)" if quick else ""),
        "",
        f"Law: FL on the smooth Table 1 model, poles -3, r = 2 rad, x0 = [2, 0.5, 10, 1], {t_final:g} s, "
        "event-exact simulation (`analysis/robustness.py`).",
        "",
        "| plant | change | r - theta_l(end) [rad] | max abs tau [N m] | switches | standstill [s] | theta_l cycle | A [rad] | omega [rad/s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        plant = r.plant + (f"/{r.friction}" if r.plant == "physical" else "")
        lines.append(f"| {plant} | {r.change} | {_fmt(r.steady_state_error, '+.3e')} | {_fmt(r.peak_torque)} | "
                     f"{r.switch_count if r.switch_count >= 0 else 'failed'} | {_fmt(r.standstill_time, '.2f')} | {r.cycle} | "
                     f"{_fmt(r.cycle_amplitude)} | {_fmt(r.cycle_omega)} |")
    lines += [
        "",
        "## What it says about the paper's claims",
        "",
        f"* \"No steady-state error\": {verdict_no_steady_state_error(rows)}.",
        f"* \"Fewest switchings\": {verdict_fewest_switchings(rows)}.",
        "",
        "Notes: 'rho' changes the law's Ts only (the exact-dead-zone plants have no rho); 'J_l' and 'gap' change "
        "the plant only; 'sign(0)=torque' is the law's sign_at_rest='torque' (every other row: sign(0) = 0).  "
        "Standstill: |omega_l|, |omega_m| < "
        f"{STANDSTILL_SPEED:g} rad/s to the end of the run; '-' = still moving at the end.",
    ]
    (out / "robustness.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def plot(rows: list[Row], results: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(8, 6), layout="constrained")
    for (plant, change), res in results.items():
        if res is None or change not in ("nominal", "J_l+20%"):
            continue
        ls = "-" if change == "nominal" else "--"
        ax[0].plot(res.t, res.theta_l, ls, label=f"{plant} {change}")
        ax[1].plot(res.t, res.tau, ls)
    ax[0].axhline(2.0, color="0.6", lw=0.8)
    ax[0].set_ylabel("theta_l [rad]")
    ax[0].legend(fontsize="small", ncol=2)
    ax[1].set_ylabel("tau [N m]")
    ax[1].set_xlabel("t [s]")
    fig.suptitle("the paper's FL law on plants that differ from its model")
    fig.savefig(out / "robustness_traces.png", dpi=100)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 4), layout="constrained")
    labels = [f"{r.plant}\n{r.change}" for r in rows]
    err = [max(abs(r.steady_state_error), 1e-12) if math.isfinite(r.steady_state_error) else np.nan for r in rows]
    colours = {"smooth": "C2", "hybrid4": "C0", "physical": "C3"}
    ax.bar(range(len(rows)), err, color=[colours[r.plant] for r in rows])
    ax.set_yscale("log")
    ax.axhline(NO_ERROR, color="k", lw=0.8, ls=":")
    ax.set_xticks(range(len(rows)), labels, fontsize=7, rotation=90)
    ax.set_ylabel("|r - theta_l(end)| [rad]")
    ax.set_title("steady-state error per case (dotted: the 'no error' criterion)")
    fig.savefig(out / "robustness_errors.png", dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    quick = "--quick" in argv
    args = [a for a in argv if a != "--quick"]
    if len(args) != 1:
        print("usage: python analysis/robustness.py OUT_DIR [--quick]", file=sys.stderr)
        return 2
    out = Path(args[0])
    out.mkdir(parents=True, exist_ok=True)
    t_final, points = (10.0, 401) if quick else (20.0, 2001)
    rows, results = [], {}
    for case in cases(quick):
        row, res = run_case(case, t_final, points)
        rows.append(row)
        results[case.plant + ("/" + case.friction if case.plant == "physical" else ""), case.change] = res
        print(f"{case.plant:8s} {case.change:9s} e = {row.steady_state_error:+.3e} rad, {row.switch_count} switches",
              flush=True)
    write_table(rows, out, t_final, quick)
    plot(rows, results, out)
    print(f"wrote {out / 'robustness.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

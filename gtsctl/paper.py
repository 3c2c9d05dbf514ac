"""Reproduce Sec. 5 of the paper: Figs. 4-7, a metrics table, and its claims vs what we measure.

Longer than 500 lines: the study, the figures, the claims and their verdicts are one
reproduction, and its public functions carry numpydoc sections and examples.

Run ``gtsctl reproduce --out DIR [--quick]`` (or ``python analysis/reproduce_paper.py OUT_DIR``
from a checkout).  Part of the package, so it runs from a wheel install too.
Writes into OUT_DIR:

* ``fig4_open_loop.png``, ``fig5_load_angle_fl.png``, ``fig6_control_torque.png``,
  ``fig7_four_rule.png``;
* ``metrics.csv`` and ``metrics.md`` (settling time, steady-state error, max torque, mode
  switches for each plant under the same FL law, and the open loop);
* ``claims_vs_measured.md``: each claim of the paper next to the measured numbers, with a
  verdict (HOLDS / DOES NOT HOLD / PARTLY / NOT TESTABLE).

Reading of Fig. 4 (the paper's setup is ambiguous: "the reference input which is defined as
the difference between the angle of load and the motor shaft is set to 2"): we take it as
the open loop *without any control signal* (tau = 0, the caption), from the same x0 =
[2, 0.5, 10, 1] as Figs. 5-6, with r = 2 only the line the load angle should stay on (it
starts on it: theta_l(0) = 2).  The alternative reading, a constant torque tau = r = 2 N m,
is drawn in a second panel.  The initial backlash angle q(0) = 10 - 5 * 2 = 0 is in the gap.

All runs share one scenario (Table 1, x0, r = 2, 10 s, poles -3).  The smooth plant is
integrated by ``input_output_response`` (engine 'ivp', tight tolerances) and checked
against the linear chain; the hybrid4 and physical plants, whose right-hand sides switch,
by the event-driven method (exact switch counts, plastic impact for hybrid4).
"""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path

import numpy as np

from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.models.fl_law import fl_torque, fl_transform, outer_loop_input
from gtsctl.params import TABLE1
from gtsctl.simulation.simulator import SolverOptions, simulate
from gtsctl.models.scenario import PAPER_REFERENCE, PAPER_X0

__all__ = ["reproduce", "OUTPUT_FILES", "Reproduction", "SCENARIOS", "verdict_no_steady_state_error",
           "verdict_oscillation_eliminated", "verdict_open_loop_fluctuates", "verdict_fastest_fewest",
           "verdict_four_rule", "verdict_gains", "verdict_standstill"]

TIGHT = SolverOptions(rtol=1e-10, atol=1e-12)

SCENARIOS = {
    # name: (label, simulate keywords)
    "smooth_fl": ("smooth (proposed), FL", dict(plant="smooth", engine="ivp", solver=TIGHT)),
    "hybrid4_fl": ("hybrid4 (four-rule), FL, events + plastic impact",
                   dict(plant="hybrid4", engine="events")),
    "hybrid4_fl_noimpact": ("hybrid4, FL, input_output_response (no impact reset)",
                            dict(plant="hybrid4", engine="ivp")),
    "physical_viscous_fl": ("physical (exact dead zone), viscous motor friction, FL",
                            dict(plant="physical", friction="viscous", engine="events")),
    "physical_stribeck_fl": ("physical, Stribeck + exact stiction, FL",
                             dict(plant="physical", friction="stribeck", engine="events")),
    "physical_stribeck_fl_karnopp": ("physical, Stribeck, Karnopp band 1e-6 rad/s (ivp), FL",
                                     dict(plant="physical", friction="stribeck", engine="ivp")),
    "smooth_open_loop": ("smooth, open loop tau = 0 (Fig. 4)",
                         dict(plant="smooth", controller="none", engine="events")),
}


SLOW_COMPARISONS = ("hybrid4_fl_noimpact", "physical_stribeck_fl_karnopp")
"""Comparison runs skipped in quick mode (the Karnopp band makes the solver take ~10 s)."""


@dataclasses.dataclass
class Reproduction:
    """What :func:`reproduce` produced: file paths, the metrics rows and the claims.

    Attributes
    ----------
    out_dir : Path
        The output folder.
    figures : dict
        Figure name -> file.
    metrics : list of dict
        One row per run (settling time [s], steady-state error [rad], peak |tau| [N m], switches).
    claims : list of dict
        Each claim of the paper with the measured numbers and a verdict.
    files : dict
        Every file written.

    See Also
    --------
    reproduce : builds it.

    Examples
    --------
    >>> import tempfile
    >>> rep = reproduce(tempfile.mkdtemp(), quick=True)
    >>> sorted(rep.figures)[:2], len(rep.claims) > 0
    (['fig4', 'fig5'], True)
    """

    out_dir: Path
    figures: dict
    metrics: list
    claims: list
    files: dict

    def __repr__(self) -> str:
        return (f"Reproduction(out_dir={str(self.out_dir)!r}, {len(self.figures)} figures, "
                f"{len(self.metrics)} metric rows, {len(self.claims)} claims)")


def _oscillations(t, y):
    """Number of sign changes of dy/dt on the samples (local extrema of y)."""
    d = np.diff(y)
    d = d[np.abs(d) > 1e-12 * max(1.0, np.max(np.abs(y)))]
    return int(np.count_nonzero(np.diff(np.sign(d)) != 0))


def _fmt(v, spec=".4g"):
    if v is None:
        return "never"
    return format(v, spec)


OUTPUT_FILES = ("fig4_open_loop.png", "fig5_load_angle_fl.png", "fig6_control_torque.png", "fig7_four_rule.png",
                "metrics.csv", "metrics.md", "claims_vs_measured.md")
"""The files :func:`reproduce` writes into its folder (the CLI checks them before the run)."""


def reproduce(out_dir, quick: bool = False) -> Reproduction:
    """Regenerate Figs. 4-7, the metrics table and claims_vs_measured.md in ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Output folder (created if missing).
    quick : bool
        Fewer output points (201 instead of 2001) and without the two slow comparison runs
        (:data:`SLOW_COMPARISONS`); same scenario and length (10 s), so the numbers are the
        same up to the sampling of the metrics.

    Returns
    -------
    Reproduction

    See Also
    --------
    verdict_no_steady_state_error : one of the verdicts, computed from the numbers.

    Examples
    --------
    >>> import tempfile
    >>> rep = reproduce(tempfile.mkdtemp(), quick=True)          # ~5 s: the paper's runs at 201 points
    >>> row = next(r for r in rep.metrics if r["run"] == "smooth_fl")
    >>> abs(row["steady_state_error_rad"]) < 1e-6              # README: -1.5e-10 rad
    True
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    points = 201 if quick else 2001
    p = TABLE1
    r = PAPER_REFERENCE

    runs = {name: simulate(t_eval=points, **kw) for name, (label, kw) in SCENARIOS.items()
            if not (quick and name in SLOW_COMPARISONS)}
    runs["smooth_open_loop_2Nm"] = simulate(plant="smooth", controller="none", open_loop_torque=2.0,
                                            engine="events", t_eval=points)

    # linear chain from z(0) = T(x0): the exact answer for the smooth plant
    import control as ct

    sm = runs["smooth_fl"]
    z0 = np.array(fl_transform(PAPER_X0, p.vector()))
    lin = ct.forced_response(design_outer_loop(-3).closed_loop(), sm.t, np.full(sm.t.size, r), X0=z0)
    chain_err = float(np.max(np.abs(sm.theta_l - lin.outputs)))

    # -- figures ----------------------------------------------------------------------
    figures = {}
    ol, ol2 = runs["smooth_open_loop"], runs["smooth_open_loop_2Nm"]
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(ol.t, ol.theta_l, label=r"$\theta_l$, $\tau = 0$")
    ax[0].axhline(r, color="k", ls="--", lw=0.8, label="r = 2")
    ax[0].set_ylabel("load angle [rad]")
    ax[0].set_title("Fig. 4: proposed (smooth) model without control signal")
    ax[0].legend()
    ax[1].plot(ol2.t, ol2.theta_l, color="C1", label=r"alternative reading: $\tau = 2$ N m")
    ax[1].axhline(r, color="k", ls="--", lw=0.8)
    ax[1].set_ylabel("load angle [rad]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend()
    fig.tight_layout()
    figures["fig4"] = out / "fig4_open_loop.png"
    fig.savefig(figures["fig4"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(sm.t, sm.theta_l, label=r"$\theta_l$ (smooth plant, FL)")
    ax.plot(sm.t, lin.outputs, ":", color="k", label=f"linear chain (28)+(29) from T(x0); max diff {chain_err:.1e} rad")
    ax.axhline(r, color="0.5", ls="--", lw=0.8, label="r = 2")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("load angle [rad]")
    ax.set_title("Fig. 5: load angle under feedback linearization")
    ax.legend()
    fig.tight_layout()
    figures["fig5"] = out / "fig5_load_angle_fl.png"
    fig.savefig(figures["fig5"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(sm.t, sm.tau)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\tau$ [N m]")
    ax.set_title("Fig. 6: control torque (smooth plant, FL)")
    fig.tight_layout()
    figures["fig6"] = out / "fig6_control_torque.png"
    fig.savefig(figures["fig6"], dpi=110)
    plt.close(fig)

    h4 = runs["hybrid4_fl"]
    fig, ax = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    ax[0].plot(h4.t, h4.theta_l, label=r"$\theta_l$")
    ax[0].plot(h4.t, h4.theta_m / p.k_g, "--", label=r"$\theta_m / k_g$")
    ax[0].axhline(r, color="0.5", ls=":", lw=0.8)
    ax[0].set_ylabel("angle [rad]")
    ax[0].legend()
    ax[0].set_title("Fig. 7: four-rule model, same FL law and scenario (event-driven)")
    ax[1].plot(h4.t, h4.omega_m)
    ax[1].axhline(p.v_sw, color="0.6", lw=0.6)
    ax[1].axhline(-p.v_sw, color="0.6", lw=0.6)
    ax[1].set_ylabel(r"$\omega_m$ [rad/s]")
    ax[2].step(h4.t, h4.mode & 1, where="post")
    ax[2].set_yticks([0, 1], ["backlash", "contact"])
    ax[2].set_ylabel("mode")
    ax[3].plot(h4.t, h4.tau)
    ax[3].set_ylabel(r"$\tau$ [N m]")
    ax[3].set_xlabel("t [s]")
    fig.tight_layout()
    figures["fig7"] = out / "fig7_four_rule.png"
    fig.savefig(figures["fig7"], dpi=110)
    plt.close(fig)

    # -- metrics ------------------------------------------------------------------------
    rows = []
    for name, res in runs.items():
        s = res.summary()
        label = SCENARIOS[name][0] if name in SCENARIOS else "smooth, open loop tau = 2 N m (Fig. 4, alt.)"
        rows.append({
            "run": name, "description": label, "engine": res.engine,
            "settling_time_s": s["settling_time"], "steady_state_error_rad": s["steady_state_error"],
            "load_angle_final_rad": s["load_angle_final"], "max_abs_tau_Nm": s["max_abs_tau"],
            "switch_count": s["switch_count"], "switch_count_on": s["switch_count_on"],
            "load_extrema": _oscillations(res.t, res.theta_l),
        })
    keys = list(rows[0])
    with (out / "metrics.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if v is None else v) for k, v in row.items()})
    md = ["| run | engine | settling time [s] | steady-state error [rad] | final theta_l [rad] | "
          "max abs tau [N m] | mode switches | load-angle extrema |", "|" + "---|" * 8]
    for row in rows:
        md.append(f"| {row['description']} | {row['engine']} | {_fmt(row['settling_time_s'])} | "
                  f"{row['steady_state_error_rad']:.3e} | {row['load_angle_final_rad']:.6g} | "
                  f"{row['max_abs_tau_Nm']:.4g} | {row['switch_count']} ({row['switch_count_on']}) | "
                  f"{row['load_extrema']} |")
    (out / "metrics.md").write_text(
        "# Metrics, paper scenario (Table 1, x0 = [2, 0.5, 10, 1], r = 2, 10 s, poles -3)\n\n"
        "Settling time: 2 % band of the largest deviation |theta_l - r| (theta_l(0) = r here, the step is 0).\n"
        "Steady-state error: r - theta_l(10 s).  Mode switches: exact for engine 'events', on the\n"
        "output grid otherwise.  Load-angle extrema: sign changes of d theta_l/dt on the grid.\n\n"
        + "\n".join(md) + "\n")

    # -- standstill: the friction-compensation jump --------------------------------------
    pv = p.vector()
    x_stop = np.array([2.0, 0.0, 10.0, 0.0])
    d = design_outer_loop(-3)
    jumps = []
    for side in (+1e-9, -1e-9):
        xs = x_stop.copy()
        xs[3] = side
        v = outer_loop_input(*fl_transform(xs, pv), *d.k, d.M, r)
        jumps.append(fl_torque(xs, v, pv, math.inf)[0])
    tau_jump = jumps[0] - jumps[1]
    xs = x_stop.copy()
    v0 = outer_loop_input(*fl_transform(xs, pv), *d.k, d.M, r)
    tau_at_zero = fl_torque(xs, v0, pv, math.inf)[0]

    claims = _claims(runs, rows, chain_err, tau_jump, tau_at_zero, p)
    lines = ["# The paper's claims vs what we measured", "",
             "Scenario: Table 1, x0 = [2, 0.5, 10, 1], r = 2 rad, 10 s, outer-loop poles all at -3; the FL law is "
             "always the one designed on the smooth (proposed) model." + (" (quick run: 201 samples)" if quick else ""),
             "", "Fig. 4 reading: open loop *without any control signal* (tau = 0) from the same x0; r = 2 is only "
             "the line to stay on (theta_l(0) = 2). Alternative reading tau = 2 N m in the lower panel.", ""]
    for c in claims:
        lines += [f"## {c['claim']}", f"*Source:* {c['source']}", "", f"*Measured:* {c['measured']}", "",
                  f"**Verdict: {c['verdict']}.** {c['note']}", ""]
    (out / "claims_vs_measured.md").write_text("\n".join(lines))
    files = {"metrics_csv": out / "metrics.csv", "metrics_md": out / "metrics.md",
             "claims": out / "claims_vs_measured.md"}
    return Reproduction(out_dir=out, figures=figures, metrics=rows, claims=claims, files=files)


# -- verdicts: pure functions of the measured numbers (tests feed them failing/passing metrics) --
HOLDS, FAILS, PARTLY = "HOLDS", "DOES NOT HOLD", "PARTLY"
SSE_TOL = 1e-6
"""[rad] |r - theta_l(10 s)| and max |theta_l - linear chain| below which "no steady-state error" holds."""
PRINTED_K, PRINTED_M = (81.0, 108.0, 54.0, 12.0), 81.0
"""Gains printed in Sec. 4-3 (eqs. 30-31) for poles all at -3."""
GAIN_RTOL = 1e-9
"""Relative tolerance on the gains (they are integers; design_outer_loop computes them in floats)."""
MANY_SWITCHES, FLUCTUATING_EXTREMA = 20, 5
"""What "many switchings" and "constantly fluctuates" mean in 10 s (our reading of Sec. 5)."""


def _small(v, tol):
    return v is not None and math.isfinite(v) and abs(v) < tol


def verdict_no_steady_state_error(sse_smooth, chain_err, others: dict, tol: float = SSE_TOL) -> str:
    """'No steady-state error': |sse| < tol and |theta_l - linear chain| < tol on the smooth model.

    ``others`` maps run name -> r - theta_l(10 s) [rad] of the same law on other plants; they
    are reported in the verdict (which plants also meet ``tol``), not required.

    Parameters
    ----------
    sse_smooth : float
        r - theta_l(10 s) on the smooth model [rad].
    chain_err : float
        max |theta_l - linear chain| [rad].
    others : dict of str to float
        The same error on other plants [rad].
    tol : float
        Tolerance [rad].

    Returns
    -------
    str
        ``HOLDS``, ``PARTLY`` or ``DOES NOT HOLD`` (with a qualifier).

    See Also
    --------
    reproduce : computes the inputs from the paper's runs.

    Examples
    --------
    >>> verdict_no_steady_state_error(-1.5e-10, 2e-9, {"hybrid4": 1.4e-3})   # README values
    'HOLDS on the smooth model only'
    """
    if not (_small(sse_smooth, tol) and _small(chain_err, tol)):
        return FAILS
    ok = [name for name, v in others.items() if _small(v, tol)]
    if not ok:
        return f"{HOLDS} on the smooth model only"
    if len(ok) == len(others):
        return f"{HOLDS} on every plant tested"
    return f"{HOLDS} on the smooth model and on {', '.join(ok)} only"


def verdict_oscillation_eliminated(extrema_fl: int, extrema_open_loop: int) -> str:
    """'Oscillation eliminated': at most one extremum of theta_l under FL, more than one open loop.

    Parameters
    ----------
    extrema_fl : int
        Extrema of theta_l under the FL law.
    extrema_open_loop : int
        Extrema without control.

    Returns
    -------
    str
        ``HOLDS``, ``PARTLY`` or ``DOES NOT HOLD`` (with a qualifier).

    See Also
    --------
    reproduce : computes the inputs from the paper's runs.

    Examples
    --------
    >>> verdict_oscillation_eliminated(0, 7), verdict_oscillation_eliminated(3, 7)
    ('HOLDS', 'DOES NOT HOLD')
    """
    return HOLDS if extrema_fl <= 1 < extrema_open_loop else FAILS


def verdict_open_loop_fluctuates(extrema_open_loop: int, settling_open_loop, fluct: int = 3) -> str:
    """'Without control the output fluctuates (>= fluct extrema) and does not follow r (never settles)'.

    Parameters
    ----------
    extrema_open_loop : int
        Extrema of theta_l without control.
    settling_open_loop : float or None
        Its settling time [s] (None: never).
    fluct : int
        Extrema that count as fluctuating.

    Returns
    -------
    str
        ``HOLDS``, ``PARTLY`` or ``DOES NOT HOLD`` (with a qualifier).

    See Also
    --------
    reproduce : computes the inputs from the paper's runs.

    Examples
    --------
    >>> verdict_open_loop_fluctuates(2, 4.0)
    'DOES NOT HOLD'
    """
    fluctuates = extrema_open_loop >= fluct
    not_following = settling_open_loop is None
    if fluctuates and not_following:
        return f"{HOLDS} (qualitatively; the printed figure cannot be compared numerically)"
    return PARTLY if (fluctuates or not_following) else FAILS


def verdict_fastest_fewest(settling: dict, switches: dict, proposed: str = "smooth_fl"):
    """'Lowest time and minimum switching' for ``proposed`` among the runs in ``settling``/``switches``.

    settling: name -> 2 % settling time [s] or None (never); switches: name -> count.
    Returns (verdict, fastest name or None if none settles, fewest-switches name).

    Parameters
    ----------
    settling : dict of str to float or None
        Run -> 2 % settling time [s] (None: never).
    switches : dict of str to int
        Run -> mode switches.
    proposed : str
        The run the claim is about.

    Returns
    -------
    verdict : str
    fastest : str or None
    fewest : str

    See Also
    --------
    reproduce

    Examples
    --------
    >>> verdict_fastest_fewest({"smooth_fl": 3.26, "hybrid4_fl": None}, {"smooth_fl": 3, "hybrid4_fl": 4})
    ('HOLDS as measured', 'smooth_fl', 'smooth_fl')
    """
    inf = math.inf
    t = {k: inf if v is None else float(v) for k, v in settling.items()}
    fastest = min(t, key=t.get) if min(t.values()) < inf else None
    fewest = min(switches, key=switches.get)
    is_fast = t[proposed] < inf and all(t[proposed] <= v for v in t.values())
    is_few = all(switches[proposed] <= v for v in switches.values())
    verdict = f"{HOLDS} as measured" if (is_fast and is_few) else PARTLY if (is_fast or is_few) else FAILS
    return verdict, fastest, fewest


def verdict_four_rule(settled: bool, switches: int, extrema: int,
                      many: int = MANY_SWITCHES, fluct: int = FLUCTUATING_EXTREMA) -> str:
    """'Never reaches steady state, many switchings, constantly fluctuates' (Fig. 7).

    Parameters
    ----------
    settled : bool
        Whether the four-rule run settles.
    switches : int
        Its mode switches.
    extrema : int
        Extrema of its theta_l.
    many, fluct : int
        What counts as many switchings and as fluctuating.

    Returns
    -------
    str
        ``HOLDS``, ``PARTLY`` or ``DOES NOT HOLD`` (with a qualifier).

    See Also
    --------
    reproduce : computes the inputs from the paper's runs.

    Examples
    --------
    >>> verdict_four_rule(False, 4, 2)                      # README: hybrid4 never settles, 4 switches
    'PARTLY'
    """
    if not settled and switches >= many and extrema >= fluct:
        return HOLDS
    return PARTLY if not settled else FAILS


def verdict_gains(k, M, printed_k=PRINTED_K, printed_M=PRINTED_M, rtol: float = GAIN_RTOL) -> str:
    """Computed outer-loop gains vs the printed ones (eqs. 30-31).

    Parameters
    ----------
    k : sequence of 4 float
        Computed gains [1/s^4 .. 1/s].
    M : float
        Computed forward gain [1/s^4].
    printed_k, printed_M
        The paper's values (eqs. 30-31).
    rtol : float
        Relative tolerance.

    Returns
    -------
    str
        ``HOLDS``, ``PARTLY`` or ``DOES NOT HOLD`` (with a qualifier).

    See Also
    --------
    reproduce : computes the inputs from the paper's runs.

    Examples
    --------
    >>> verdict_gains([81, 108, 54, 12], 81), verdict_gains([81, 108, 54, 13], 81)
    ('HOLDS', 'DOES NOT HOLD')
    """
    k = np.asarray(k, dtype=float)
    ok = (k.shape == np.shape(printed_k) and np.allclose(k, printed_k, rtol=rtol, atol=0.0)
          and math.isclose(float(M), printed_M, rel_tol=rtol))
    return HOLDS if ok else FAILS


def verdict_standstill(tau_jump: float, sse_stiction: float, tol_jump: float = 1e-6,
                       tol_sse: float = SSE_TOL) -> str:
    """The unclaimed standstill check: a torque jump at omega_m = 0 or an error under stiction.

    Parameters
    ----------
    tau_jump : float
        Jump of the FL torque across omega_m = 0 [N m].
    sse_stiction : float
        Steady-state error on the stiction plant [rad].
    tol_jump : float
        [N m].
    tol_sse : float
        [rad].

    Returns
    -------
    str

    See Also
    --------
    reproduce

    Examples
    --------
    >>> verdict_standstill(3.0, -0.143)                    # README: the jump 2 a1 = 3 N m, 0.143 rad short
    'A LIMITATION the paper does not discuss'
    """
    if abs(tau_jump) > tol_jump or not _small(sse_stiction, tol_sse):
        return "A LIMITATION the paper does not discuss"
    return "NO LIMITATION FOUND at standstill"


def _claims(runs, rows, chain_err, tau_jump, tau_at_zero, p):
    by = {row["run"]: row for row in rows}
    missing = {}
    sm, h4, h4n = by["smooth_fl"], by["hybrid4_fl"], by.get("hybrid4_fl_noimpact", missing)
    pv, ps, pk, ol = (by["physical_viscous_fl"], by["physical_stribeck_fl"],
                      by.get("physical_stribeck_fl_karnopp", missing), by["smooth_open_loop"])
    sse_verdict = verdict_no_steady_state_error(
        sm["steady_state_error_rad"], chain_err,
        {name: by[name]["steady_state_error_rad"] for name in ("hybrid4_fl", "physical_viscous_fl",
                                                               "physical_stribeck_fl")})
    d3 = design_outer_loop(-3)
    c = []
    c.append(dict(
        claim="Complete tracking without steady-state error",
        source="Abstract; Sec. 5 (Fig. 5); Conclusion",
        measured=(f"smooth plant: r - theta_l(10 s) = {sm['steady_state_error_rad']:.2e} rad, theta_l equals the "
                  f"linear chain to {chain_err:.1e} rad. Same law on hybrid4 (events): {h4['steady_state_error_rad']:.3e} rad; "
                  f"physical/viscous: {pv['steady_state_error_rad']:.3e} rad; physical/Stribeck (exact stiction): "
                  f"{ps['steady_state_error_rad']:.3e} rad"),
        verdict=sse_verdict,
        note=(f"Criterion: |r - theta_l(10 s)| < {SSE_TOL:g} rad and |theta_l - linear chain| < {SSE_TOL:g} rad on "
              "the smooth model; the other plants are reported against the same tolerance. On the model it was "
              "designed on, the FL law cancels the nonlinearity exactly, so this is the linear chain's response "
              "(residual e^{-3t}-type). It is not a robustness result: on the other models the same law leaves "
              "the errors listed."),
    ))
    c.append(dict(
        claim="The oscillating behaviour is eliminated (Fig. 5 vs Fig. 4)",
        source="Sec. 5, text after Fig. 5",
        measured=(f"open loop (tau = 0): {ol['load_extrema']} extrema of theta_l in 10 s, 2 % settling: "
                  f"{_fmt(ol['settling_time_s'])}; smooth FL: {sm['load_extrema']} extremum/extrema "
                  f"{'(one overshoot caused by omega_l(0) = 0.5)' if sm['load_extrema'] == 1 else ''}, settles in {_fmt(sm['settling_time_s'])} s"),
        verdict=verdict_oscillation_eliminated(sm["load_extrema"], ol["load_extrema"]),
        note=("Criterion: at most 1 extremum of theta_l under FL and more than 1 open loop. Four real poles at -3 "
              "give a non-oscillatory chain; a single extremum is the initial velocity being braked."),
    ))
    c.append(dict(
        claim="Without control the output fluctuates and does not follow the desired input (Fig. 4)",
        source="Sec. 5, text before Table 1",
        measured=(f"tau = 0: the motor stops after ~0.04 s (Filippov sliding on omega_m = 0, since |tau| < a1) and the "
                  f"load rings on the soft dead zone, {ol['load_extrema']} extrema, theta_l(10 s) = "
                  f"{ol['load_angle_final_rad']:.5g} rad; with tau = 2 N m the load runs away to "
                  f"{by['smooth_open_loop_2Nm']['load_angle_final_rad']:.4g} rad"),
        verdict=verdict_open_loop_fluctuates(ol["load_extrema"], ol["settling_time_s"]),
        note=("Criterion: >= 3 extrema of theta_l (fluctuates) and no 2 % settling within 10 s (does not follow). "
              f"Under our tau = 0 reading the load ends {abs(ol['steady_state_error_rad']):.2g} rad from r = 2 "
              "(lightly damped, c_l = 0.12)."),
    ))
    cmp_rows = {row["run"]: row for row in (sm, h4, pv)}
    ff_verdict, fast, fewest = verdict_fastest_fewest(
        {k: row["settling_time_s"] for k, row in cmp_rows.items()},
        {k: row["switch_count"] for k, row in cmp_rows.items()}, proposed="smooth_fl")
    c.append(dict(
        claim="With the proposed model, position tracking is performed in the lowest time and with the minimum switching",
        source="Abstract; Conclusion",
        measured=(f"settling time [s]: smooth {_fmt(sm['settling_time_s'])}, hybrid4 {_fmt(h4['settling_time_s'])}, "
                  f"physical {_fmt(pv['settling_time_s'])}; mode switches (smooth on the output grid, the others exact): smooth {sm['switch_count']}, "
                  f"hybrid4 {h4['switch_count']}, physical {pv['switch_count']}; fastest: {fast or 'none settles'}, fewest "
                  f"switches: {fewest}"),
        verdict=ff_verdict,
        note=("The comparison is between plants under one law designed on the smooth model, so the smooth plant "
              "is favoured by construction (it is the design model). The smooth model's only 'modes' are the "
              "friction lines (|omega_m| vs v_sw), while hybrid4 also counts contact/backlash, so switch counts "
              "are not like for like."),
    ))
    h4_res = runs["hybrid4_fl"]
    late = h4_res.t >= 5.0
    creep = float(np.max(np.abs(h4_res.omega_m[late])))
    many = h4["switch_count"] >= 20
    fluctuating = h4["load_extrema"] >= 5
    settled_h4 = h4["settling_time_s"] is not None
    c.append(dict(
        claim="Four-rule model (Fig. 7): the load angle never reaches steady state because of many switchings "
              "between contact and backlash; it constantly fluctuates",
        source="Sec. 5, text on Fig. 7 (a figure taken from ref. [8], unit step, |omega_m| > v_sw)",
        measured=(f"same FL law on hybrid4, event-driven with plastic impacts: {h4['switch_count']} mode switches in "
                  f"10 s, theta_l(10 s) = {h4['load_angle_final_rad']:.6g} rad (error {h4['steady_state_error_rad']:.2e}), "
                  f"2 % settling: {_fmt(h4['settling_time_s'])}, {h4['load_extrema']} extrema of theta_l, "
                  f"max |omega_m| after 5 s = {creep:.2e} rad/s"
                  f"{' (fluctuating)' if fluctuating else ' (no oscillation)'}. "
                  f"Without impact reset (input_output_response): " + (
                      f"theta_l(10 s) = {h4n['load_angle_final_rad']:.5g} rad, {h4n['switch_count']} switches on "
                      f"the grid" if h4n is not missing else "not run (quick mode)")),
        verdict=verdict_four_rule(settled_h4, h4["switch_count"], h4["load_extrema"]),
        note=(f"Criterion: no 2 % settling, >= {MANY_SWITCHES} switches and >= {FLUCTUATING_EXTREMA} extrema in 10 s. "
              f"Settled: {'yes' if settled_h4 else 'no'}; many switchings: {'yes' if many else 'no'}; "
              f"fluctuating: {'yes' if fluctuating else 'no'}. "
              "Fig. 7 of the paper is a figure of ref. [8] with its own controller and a unit step, so it is not "
              "the same experiment; ours is the paper's FL law on the four-rule model. How hybrid4 is simulated "
              "matters a lot: without the impact reset the closing speed persists in contact and the load drifts "
              "far from r."),
    ))
    c.append(dict(
        claim="Gains k = [81, 108, 54, 12], M = 81 for poles at -3 (eqs. 30-31)",
        source="Sec. 4-3",
        measured=f"design_outer_loop(-3): k = {d3.k.tolist()}, M = {d3.M}",
        verdict=verdict_gains(d3.k, d3.M),
        note=f"Compared with the printed k = {list(PRINTED_K)}, M = {PRINTED_M:g} to relative {GAIN_RTOL:g}.",
    ))
    c.append(dict(
        claim="(Not claimed by the paper) What the FL law does at standstill, and on a plant with real stiction",
        source="eqs. 24-27: the term (k_r s1 + k_l s2) k_g (b_i x4 + a_i sign(x4)) / (J_l B), i.e. tau contains +a_i sign(x4) + b_i x4",
        measured=(f"at x = [2, 0, 10, 0+/-1e-9] the FL torque jumps by {tau_jump:.6g} N m (= 2 a1 = {2 * p.a1:g}); at "
                  f"omega_m = 0 exactly sign(0) = 0 gives tau = {tau_at_zero:.4g} N m. Physical plant, Stribeck with "
                  f"exact stiction (events): theta_l(10 s) = {ps['load_angle_final_rad']:.5g} rad, error "
                  f"{ps['steady_state_error_rad']:.3e} rad, {ps['switch_count']} switches, {ps['load_extrema']} extrema "
                  f"(stick-slip hunting); with a Karnopp band 1e-6 rad/s (ivp): " + (
                      f"theta_l(10 s) = {pk['load_angle_final_rad']:.5g} rad, settling {_fmt(pk['settling_time_s'])} s"
                      if pk is not missing else "not run (quick mode)")),
        verdict=verdict_standstill(tau_jump, ps["steady_state_error_rad"]),
        note=("The law compensates the model's friction a_i sign(x4) exactly, so it is discontinuous at zero "
              "motor speed: a 3 N m torque step whenever omega_m crosses 0 (here larger than the whole torque "
              "of Fig. 6). On a plant with real stiction the motor can stop where the uncompensated torque "
              "(sign(0) = 0) is below breakaway F_s, and stays stuck with a steady-state error; with a "
              "regularized stiction model (Karnopp band) the result depends on the band. With measurement noise "
              "on omega_m the sign term would chatter at standstill."),
    ))
    return c


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description="Reproduce Figs. 4-7 and the claims of the paper.")
    ap.add_argument("out_dir")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    rep = reproduce(args.out_dir, quick=args.quick)
    print(rep)
    for path in list(rep.figures.values()) + list(rep.files.values()):
        print(path)
    return 0



"""Event-driven hybrid4 vs plain ``solve_ivp`` with a small ``max_step``: accuracy lost, cost.

Run ``python analysis/events_vs_steps.py OUT_DIR [--quick]``.  Writes into OUT_DIR
``events_vs_steps.csv`` and ``events_vs_steps.md``.

Scenario (the paper's closed loop): Table 1, x0 = [2, 0.5, 10, 1], r = 2 rad, 10 s, the FL
law designed on the smooth model with outer-loop poles all at -3
(:func:`gtsctl.simulation.events.fl_feedback`), applied to the four-rule model hybrid4.

* ``events``: :func:`gtsctl.simulation.events.simulate_events` (guards located by root finding,
  plastic impact at each gap closing; DOP853, rtol 1e-10, atol 1e-12, its defaults).
* ``plain``: :func:`scipy.integrate.solve_ivp` RK45 (rtol 1e-8, atol 1e-10) on the
  state-decided kernel :func:`gtsctl.models.dynamics.hybrid4_rhs` closed by the same controller
  callback, with ``max_step`` in :data:`MAX_STEPS_QUICK` / :data:`MAX_STEPS_FULL`.  The
  mode is decided from the state at every right-hand-side call, so the solver sees a
  switch only between its steps and there is no impact reset.  Its switch count and
  contact instants are read from the mode code (:func:`gtsctl.models.dynamics.hybrid4_out`) at
  the solver's own accepted steps (``sol.t``), not on an output grid.

Wall time is the solve only (``time.perf_counter`` around the call, one run each, on
whatever machine runs it: a comparison within one run, not a benchmark).
"""

from __future__ import annotations

import csv
import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from gtsctl.models.dynamics import MODE_CONTACT, hybrid4_out, hybrid4_rhs
from gtsctl.errors import GtsctlNumericalError
from gtsctl.simulation.events import fl_feedback, simulate_events
from gtsctl.params import TABLE1

__all__ = ["MAX_STEPS_QUICK", "MAX_STEPS_FULL", "X0", "R", "T_FINAL", "RunRow", "Comparison",
           "contact_entries", "switch_times", "loss_verdict", "run", "main"]

X0 = (2.0, 0.5, 10.0, 1.0)
"""Initial state [rad, rad/s, rad, rad/s] (Sec. 5)."""
R = 2.0
"""Reference theta_l [rad]."""
T_FINAL = 10.0
"""Simulated time [s]."""
POLES = -3.0
"""Outer-loop poles (eq. 31)."""
MAX_STEPS_QUICK = (1e-2, 1e-3)
MAX_STEPS_FULL = (1e-2, 1e-3, 1e-4)
PLAIN_RTOL, PLAIN_ATOL = 1e-8, 1e-10


@dataclasses.dataclass
class RunRow:
    """One line of the table.

    Attributes
    ----------
    method : str
        'events' or 'plain RK45'.
    max_step : float
        solve_ivp max_step [s] (inf for the event run).
    wall_s : float
        Wall time of the solve [s].
    switch_count : int
        Changes of the mode code (events: ``GtsResponse.switch_count``; plain: at sol.t).
    contacts : tuple of float
        Instants [s] at which the contact bit turns on.
    theta_l_final : float
        theta_l(10 s) [rad].
    nfev : int
        Right-hand-side evaluations.
    t : ndarray
        Time samples [s] (events: output grid; plain: solver steps), for plotting.
    theta_l : ndarray
        theta_l [rad] at ``t``.
    """

    method: str
    max_step: float
    wall_s: float
    switch_count: int
    contacts: tuple
    theta_l_final: float
    nfev: int
    t: np.ndarray = dataclasses.field(repr=False)
    theta_l: np.ndarray = dataclasses.field(repr=False)


@dataclasses.dataclass
class Comparison:
    """Result of :func:`run`: the rows, the verdict and the files written."""

    rows: list
    verdict: str
    files: dict

    def plot(self, ax=None):
        """theta_l(t) of every run on one axis; returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4))
        for row in self.rows:
            lab = row.method if row.method == "events" else f"{row.method}, max_step {row.max_step:g}"
            ax.plot(row.t, row.theta_l, label=lab)
        ax.axhline(R, color="0.5", ls=":", lw=0.8)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("theta_l [rad]")
        ax.legend()
        return ax

    def __repr__(self) -> str:
        body = "; ".join(f"{r.method} {r.max_step:g}: {r.wall_s:.3g} s, {r.switch_count} sw, "
                         f"theta_l(10) = {r.theta_l_final:.6g}" for r in self.rows)
        return f"Comparison({body})"


def switch_times(t: np.ndarray, mode: np.ndarray) -> np.ndarray:
    """Times [s] (the later sample) at which the integer mode code changes between samples."""
    mode = np.asarray(mode)
    return np.asarray(t)[np.flatnonzero(np.diff(mode) != 0) + 1]


def contact_entries(t: np.ndarray, mode: np.ndarray) -> np.ndarray:
    """Times [s] (the later sample) at which the contact bit (MODE_CONTACT) turns on."""
    c = (np.asarray(mode) & MODE_CONTACT) != 0
    return np.asarray(t)[np.flatnonzero(~c[:-1] & c[1:]) + 1]


def loss_verdict(event_row: RunRow, plain_rows: list, theta_tol: float = 1e-3) -> str:
    """What is lost without events, from the measured rows (a pure function of them).

    A plain run "matches" when it has the event run's switch count and number of contacts,
    each contact within its max_step of the event run's, and |theta_l(10) difference| <=
    ``theta_tol`` [rad].
    """
    lost = []
    for row in plain_rows:
        problems = []
        if len(row.contacts) < len(event_row.contacts):
            problems.append(f"finds {len(row.contacts)} of {len(event_row.contacts)} contacts")
        elif len(row.contacts) > len(event_row.contacts):
            problems.append(f"finds {len(row.contacts)} contacts instead of {len(event_row.contacts)}")
        else:
            off = [abs(a - b) for a, b in zip(row.contacts, event_row.contacts)]
            if off and max(off) > row.max_step:
                problems.append(f"contact instants off by up to {max(off):.3g} s")
        if row.switch_count != event_row.switch_count:
            problems.append(f"{row.switch_count} switches instead of {event_row.switch_count}")
        d = row.theta_l_final - event_row.theta_l_final
        if not abs(d) <= theta_tol:
            problems.append(f"theta_l(10) off by {d:+.4g} rad")
        cost = row.wall_s / event_row.wall_s if event_row.wall_s > 0 else math.inf
        tag = f"max_step {row.max_step:g} ({cost:.3g}x the event run's wall time)"
        lost.append(f"{tag}: " + (", ".join(problems) if problems else "matches the event run"))
    n_bad = sum(not s.endswith("matches the event run") for s in lost)
    head = ("Without events, every plain run loses accuracy" if n_bad == len(lost)
            else "Without events, some plain runs lose accuracy" if n_bad
            else "Without events, no accuracy lost at these step sizes")
    return head + ": " + "; ".join(lost) + "."


def _event_row(ctrl) -> RunRow:
    t0 = time.perf_counter()
    ev = simulate_events("hybrid4", ctrl, X0, T_FINAL, params=TABLE1, t_eval=1001)
    wall = time.perf_counter() - t0
    contacts = tuple(float(e.t) for e in ev.events
                     if not (e.old_mode & MODE_CONTACT) and (e.new_mode & MODE_CONTACT))
    return RunRow("events", math.inf, wall, int(ev.switch_count), contacts, float(ev.x[0, -1]),
                  int(ev.nfev), ev.t, ev.x[0])


def _plain_row(ctrl, max_step: float) -> RunRow:
    pv = TABLE1.vector()

    def f(t, x):
        return hybrid4_rhs(x, ctrl(t, x), pv)

    t0 = time.perf_counter()
    sol = solve_ivp(f, (0.0, T_FINAL), list(X0), method="RK45", max_step=max_step,
                    rtol=PLAIN_RTOL, atol=PLAIN_ATOL)
    wall = time.perf_counter() - t0
    if sol.status != 0:
        raise GtsctlNumericalError(f"plain solve_ivp failed at max_step = {max_step!r}: {sol.message}")
    mode = np.array([hybrid4_out(sol.y[:, i], ctrl(sol.t[i], sol.y[:, i]), pv)[2]
                     for i in range(sol.t.size)], dtype=int)
    return RunRow("plain RK45", float(max_step), wall, int(switch_times(sol.t, mode).size),
                  tuple(float(v) for v in contact_entries(sol.t, mode)), float(sol.y[0, -1]),
                  int(sol.nfev), sol.t, sol.y[0])


def run(out_dir, quick: bool = False) -> Comparison:
    """Run the event-driven and the plain runs, write the CSV and markdown tables.

    Parameters
    ----------
    out_dir : str or Path
        Output folder (created if missing).
    quick : bool
        max_step in :data:`MAX_STEPS_QUICK` (a few seconds) instead of :data:`MAX_STEPS_FULL`
        (about a minute, dominated by max_step 1e-4).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctrl = fl_feedback(POLES, r=R, params=TABLE1)
    ev = _event_row(ctrl)
    plain = [_plain_row(ctrl, h) for h in (MAX_STEPS_QUICK if quick else MAX_STEPS_FULL)]
    rows = [ev] + plain
    verdict = loss_verdict(ev, plain)

    keys = ("method", "max_step_s", "wall_time_s", "switch_count", "contact_instants_s",
            "theta_l_10s_rad", "nfev")
    csv_path = out / "events_vs_steps.csv"
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for r in rows:
            w.writerow([r.method, "" if math.isinf(r.max_step) else repr(r.max_step), f"{r.wall_s:.6g}",
                        r.switch_count, " ".join(f"{c:.9f}" for c in r.contacts),
                        repr(r.theta_l_final), r.nfev])
    md = ["# hybrid4 closed loop: event-driven vs plain solve_ivp with max_step", "",
          f"Scenario: Table 1, x0 = {list(X0)}, r = {R:g} rad, {T_FINAL:g} s, FL law (smooth model), "
          f"poles {POLES:g}. Events: simulate_events (DOP853, rtol 1e-10, plastic impact). "
          f"Plain: solve_ivp RK45 rtol {PLAIN_RTOL:g}, atol {PLAIN_ATOL:g} on dynamics.hybrid4_rhs "
          "(state-decided mode, no impact reset); switches and contacts read at the solver's steps."
          + (" (quick mode)" if quick else ""), "",
          "| method | max_step [s] | wall time [s] | switches | contact instants [s] | theta_l(10) [rad] | nfev |",
          "|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r.method} | {'-' if math.isinf(r.max_step) else format(r.max_step, 'g')} | "
                  f"{r.wall_s:.3g} | {r.switch_count} | {', '.join(f'{c:.9f}' for c in r.contacts) or 'none'} | "
                  f"{r.theta_l_final:.7g} | {r.nfev} |")
    md += ["", f"**Verdict:** {verdict}", ""]
    md_path = out / "events_vs_steps.md"
    md_path.write_text("\n".join(md))
    return Comparison(rows=rows, verdict=verdict, files={"csv": csv_path, "md": md_path})


def main(argv=None) -> int:
    """Command line: ``events_vs_steps.py OUT_DIR [--quick]``; prints the markdown table."""
    import argparse

    ap = argparse.ArgumentParser(description="Event-driven hybrid4 vs plain solve_ivp with max_step.")
    ap.add_argument("out_dir")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    comp = run(args.out_dir, quick=args.quick)
    print(comp.files["md"].read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())

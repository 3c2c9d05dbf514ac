"""Slider change to redrawn figure in the labs' explorers: full redraw and blit side by side.

Run:  python benchmarks/lab_latency.py [--steps 12] [--only PoleExplorer]

For each explorer of :mod:`gtsctl.labs.explore`, two instances take the same changes in
turn in one run: the reference redraws the whole figure and encodes matplotlib's default PNG
(``render(blit=False)``, what the widget did before), the other blits the lines on its cached
background and encodes at zlib level 1 (``render()``, what the widget does now).  The changes
are a slider drag (``--steps`` moves of one slider step, as a continuous slider sends them)
and jumps between two far values (the background is redrawn when the limits change).  Each
time is ``update(...)`` (re-simulate, new line data) plus the render; medians in ms, the ratio
reference / blit, and how many of the blitted changes had to redraw the background.  An
explorer with a slow ``refine()`` part (the PID explorer's DF prediction) shows its blitted
first picture without it, as the widget does, and the time to the second picture is printed
below the table.  Goal
(issue 12): <= 50 ms from a change to the redrawn figure.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from gtsctl.labs import explore as E  # noqa: E402

# explorer, constructor kwargs, control, (jump values), re-simulation
CASES = [
    ("BacklashExplorer", {}, "rho", (5.0, 50.0), "closed-form Dead and Ts"),
    ("FrictionExplorer", {}, "F_s", (1.5, 2.0), "closed-form Stribeck and the two-line fit"),
    ("PoleExplorer", {}, "pole", (3.0, 5.0), "FastClosedLoop, smooth plant (compiled)"),
    ("StiffnessExplorer", {}, "stiffness", (0.3, 3.0), "trim + analytic linearization"),
    ("GapExplorer", {}, "gap", (1.0, 2.0), "FastClosedLoop (events), hybrid4 + smooth"),
    ("RobustnessExplorer", {}, "J_l_error", (0.0, 20.0), "FastClosedLoop (events), physical"),
    ("PIDExplorer", {"t_final": 60.0}, "kp", (1.0, 2.0), "simulate_pid_loop 60 s (+ harmonic balance after)"),
]


def drag(cls, control: str, steps: int) -> list:
    """``steps`` moves of one slider step up from the initial value (down where the range ends)."""
    c = next(c for c in cls.controls if c.name == control)
    out, v = [], c.value
    for _ in range(steps):
        up = v * 10.0 ** c.step if c.log else v + c.step
        if up > c.high:
            up = v / 10.0 ** c.step if c.log else v - c.step
        out.append(up)
        v = up
    return out


def timed(ex, change: dict, blit: bool, later: list) -> float:
    """Change to picture [s].  Blitted, as the widget does it: the first picture without the
    explorer's slow refine() part; that part and its second picture are appended to ``later``."""
    t0 = time.perf_counter()
    ex.update(_refine=not blit, **change)
    ex.render(blit=blit)
    t1 = time.perf_counter()
    if blit and ex.refine_now():
        ex.render(blit=blit)
        later.append(time.perf_counter() - t1)
    return t1 - t0


def measure(name: str, kwargs: dict, control: str, values: list) -> dict:
    """Reference and blitted explorer take the same changes in turn; medians in s."""
    cls = getattr(E, name)
    ref, new = cls(**kwargs), cls(**kwargs)
    for ex, blit in ((ref, False), (new, True)):  # warm-up: compiled kernels, fonts, background
        ex.update(**{control: values[-1]})
        ex.render(blit=blit)
    r0 = new.redraws
    t_ref, t_new, later = [], [], []
    for v in values:
        t_ref.append(timed(ref, {control: v}, False, later))
        t_new.append(timed(new, {control: v}, True, later))
    plt.close(ref.fig)
    plt.close(new.fig)
    return {"ref": statistics.median(t_ref), "new": statistics.median(t_new),
            "new_max": max(t_new), "redraws": new.redraws - r0, "n": len(values),
            "later": statistics.median(later) if later else None}


def pid_parts(repeat: int = 3) -> tuple[float, float]:
    """Medians [s] of the PID explorer's two computations: the simulation and the DF prediction."""
    import gtsctl

    ex = E.PIDExplorer()
    plt.close(ex.fig)
    loop = gtsctl.PIDLoop(ex.params, gtsctl.PIDGains(1.5, 0.2, 0.02), friction="viscous", r=1.0)
    sim, pred = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        gtsctl.simulate_pid_loop(loop, t_final=ex.t_final, t_eval=int(math.ceil(ex.t_final * 100.0)) + 1)
        t1 = time.perf_counter()
        gtsctl.predict_pid_loop(loop)
        t2 = time.perf_counter()
        sim.append(t1 - t0)
        pred.append(t2 - t1)
    return statistics.median(sim), statistics.median(pred)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=12, help="moves of one slider step in the drag")
    ap.add_argument("--only", default=None, help="one explorer class name")
    args = ap.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    print(f"load average {load:.1f} on {os.cpu_count()} cpus")
    print("| explorer | re-simulation | changes | full redraw [ms] | blit [ms] | ratio | blit, slowest [ms] "
          "| background redrawn |")
    print("|---|---|---|---|---|---|---|---|")
    seconds = []
    for name, kwargs, control, jump, what in CASES:
        if args.only and name != args.only:
            continue
        slow = name == "PIDExplorer"
        cls = getattr(E, name)
        plans = [(f"drag {control}", drag(cls, control, 3 if slow else args.steps)),
                 (f"jump {control}", [jump[0], jump[1]] * (1 if slow else 4))]
        for label, values in plans:
            m = measure(name, kwargs, control, values)
            print(f"| {name} | {what} | {label} x{m['n']} | {1e3 * m['ref']:.1f} | {1e3 * m['new']:.1f} "
                  f"| {m['ref'] / m['new']:.1f} | {1e3 * m['new_max']:.1f} | {m['redraws']} of {m['n']} |",
                  flush=True)
            if m["later"] is not None:
                seconds.append(f"{name}, {label}: the second picture (refine(), the DF prediction) "
                               f"{1e3 * m['later']:.0f} ms after the first (median)")
    for line in seconds:
        print(line)
    if not args.only or args.only == "PIDExplorer":
        sim, pred = pid_parts()
        print(f"PIDExplorer's update: simulate_pid_loop (60 s) {1e3 * sim:.0f} ms, predict_pid_loop {1e3 * pred:.0f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

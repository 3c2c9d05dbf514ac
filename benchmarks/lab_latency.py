"""Value change to new picture in the labs' explorers, as the widget does it, at 1x or 2x resolution.

Run:  python benchmarks/lab_latency.py [--steps 12] [--only PIDExplorer] [--scale 2 1]

Each explorer of :mod:`gtsctl.labs.explore` builds its widget (:meth:`Explorer.widget`, the
ipywidgets controls and Image of the labs; no kernel is needed, the widget messages go
nowhere).  A change sets a control's ``value`` as the browser does; the time runs from there
to each new PNG the widget puts in its Image (an observer on ``image.value`` stamps them):
"first" is the first picture (:meth:`Explorer.compute`), "last" the last one (after
:meth:`Explorer.refine`, the PID explorer's describing-function prediction; the same as
first elsewhere).  The changes are a slider drag (``--steps`` moves of one slider step, as a
continuous slider sends them), jumps between two far values (the background is redrawn when
the axis limits change) and, for a dropdown, every option in turn, twice.  Medians in ms,
the slowest last picture, and how many changes drew the background again.  A "fresh" case
times a dropdown's option with nothing kept for it: before each change, untimed, the dropdown
goes back to its initial option and a slider (``FRESH``) to a value not seen yet, then a pause
of 0 s (the option chosen at once) or 1 s (a learner looking at the picture first: the PID
explorer computes the other frictions in the background meanwhile, :meth:`PIDExplorer.prefetch`).
``PYTHONPATH=<other tree> python benchmarks/lab_latency.py`` times another tree's explorers
with the same plans (side by side: alternate the two).  ``--scale``
renders at that many pixels per CSS pixel (:attr:`Explorer.scale`; 2 is the labs' default,
a sharp picture on a high-density screen); several scales run side by side, explorer by
explorer.  Goal (issue 19 item 7): <= 50 ms (median) to the first picture and <= 100 ms to
the last, at 2x.  The widget's message to the browser and the decode there are not measured.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import matplotlib

matplotlib.use("Agg")

from gtsctl.labs import explore as E  # noqa: E402

# explorer, control, (jump values) or None for a dropdown ("fresh": see FRESH), re-simulation[, initial values]
CASES = [
    ("BacklashExplorer", "rho", (5.0, 50.0), "closed-form Dead and Ts"),
    ("FrictionExplorer", "F_s", (1.5, 2.0), "closed-form Stribeck and the two-line fit"),
    ("PoleExplorer", "pole", (3.0, 5.0), "FastClosedLoop, smooth plant (compiled)"),
    ("StiffnessExplorer", "stiffness", (0.3, 3.0), "trim + analytic linearization"),
    ("GapExplorer", "gap", (1.0, 2.0), "FastClosedLoop (events), hybrid4 + smooth"),
    ("RobustnessExplorer", "J_l_error", (0.0, 20.0), "FastClosedLoop (events), physical"),
    ("RobustnessExplorer", "plant", None, "FastClosedLoop (events)"),
    ("RobustnessExplorer", "friction", None, "FastClosedLoop (events), physical"),
    ("PIDExplorer", "kp", (1.0, 2.0), "simulate_pid_loop, then the DF prediction"),
    ("PIDExplorer", "kp", (1.0, 1.5), "stribeck: simulate_pid_loop (1000 s), then the DF prediction",
     {"friction": "stribeck"}),
    ("PIDExplorer", "friction", None, "simulate_pid_loop (1000 s for stick-slip), then the DF prediction"),
    ("PIDExplorer", "friction", "fresh", "simulate_pid_loop (1000 s for stick-slip), then the DF prediction"),
    ("PlanExplorer", "tau_max", (2.0, 3.0), "simulate_record: a 2 s record, 2000 sample instants (events)"),
    ("PlanExplorer", "kind", None, "simulate_record: a 2 s record, 2000 sample instants (events)"),
]


def drag(cls, control: str, steps: int) -> list:
    """``steps`` moves of one slider step up from the initial value (down where the range ends)."""
    c = next(c for c in cls.controls if c.name == control)
    out, v = [], c.value
    for _ in range(steps):
        up = v * 10.0 ** c.step if c.log else v + c.step
        if up > c.high:
            up = v / 10.0 ** c.step if c.log else v - c.step
        out.append(round(up, 10))
        v = up
    return out


#: a "fresh" case: before each timed change of the dropdown, this slider moves to a value not seen yet
#: (untimed), so nothing of the explorer's is kept for the dropdown's option; then PAUSES [s] pass
FRESH = {"PIDExplorer": ("kp", [1.05, 1.15, 1.25, 1.35, 0.95, 0.85])}
PAUSES = (0.0, 1.0)


def plans(cls, control: str, jump, steps: int) -> list:
    """(label, values) of the changes to time for one control."""
    c = next(c for c in cls.controls if c.name == control)
    if jump == "fresh":
        seq = [o for o in c.options if o != c.value]
        slider, values = FRESH[cls.__name__]
        return [(f"options {control}, new {slider}, {pause:g} s pause",
                 [(slider, v, pause, seq[i % len(seq)]) for i, v in enumerate(values)]) for pause in PAUSES]
    if c.options is not None:
        seq = [o for o in c.options if o != c.value] + [c.value]
        return [(f"options {control}", seq * 2)]
    return [(f"drag {control}", drag(cls, control, steps)), (f"jump {control}", [jump[0], jump[1]] * 4)]


def measure(name: str, control: str, values: list, scale: float, initial: dict | None = None) -> dict:
    """Time each change of ``control`` through the widget, from the ``initial`` control values; medians [s]."""
    cls = getattr(E, name)
    ex = cls(scale=scale, **(initial or {}))
    ex.widget()
    box = ex.boxes[control]
    stamps: list[float] = []
    ex.image.observe(lambda change: stamps.append(time.perf_counter()), names="value")
    values_at_start = box.value
    if isinstance(values[0], tuple):  # warm-up: every option at the initial values, then back
        for o in [*box.options, values_at_start]:
            box.value = o
    else:
        box.value = values[-1]  # warm-up: compiled kernels, fonts, this value's background
        box.value = values[0] if values[0] != values[-1] else values[1]
    r0 = ex.redraws
    first, last = [], []
    for v in values:
        if isinstance(v, tuple):  # a fresh case, untimed: the dropdown back, the slider to a new value, a pause
            slider, sv, pause, v = v
            box.value = values_at_start
            ex.boxes[slider].value = sv
            time.sleep(pause)
        stamps.clear()
        t0 = time.perf_counter()
        box.value = v
        if not stamps:  # the same value again: no change
            continue
        first.append(stamps[0] - t0)
        last.append(stamps[-1] - t0)
    px = ex.image.value
    size = (int.from_bytes(px[16:20], "big"), int.from_bytes(px[20:24], "big"))
    ex.close()
    return {"first": statistics.median(first), "last": statistics.median(last), "last_max": max(last),
            "redraws": ex.redraws - r0, "n": len(first), "size": size}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=12, help="moves of one slider step in the drag")
    ap.add_argument("--only", default=None, help="one explorer class name")
    ap.add_argument("--scale", type=float, nargs="+", default=[2.0], help="pixels per CSS pixel (several: side by side)")
    args = ap.parse_args(argv)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cpus; "
          f"explorers of {os.path.dirname(os.path.abspath(E.__file__))}")
    print("| explorer | re-simulation | changes | scale, picture [px] | first picture [ms] | last picture [ms] "
          "| last, slowest [ms] | background redrawn |")
    print("|---|---|---|---|---|---|---|---|")
    for name, control, jump, what, *initial in CASES:
        if args.only and name != args.only:
            continue
        cls = getattr(E, name)
        for label, values in plans(cls, control, jump, args.steps):
            for scale in args.scale:
                m = measure(name, control, values, scale, *initial)
                print(f"| {name} | {what} | {label} x{m['n']} | {scale:g}x, {m['size'][0]}x{m['size'][1]} "
                      f"| {1e3 * m['first']:.1f} | {1e3 * m['last']:.1f} | {1e3 * m['last_max']:.1f} "
                      f"| {m['redraws']} of {m['n']} |", flush=True)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    print(f"load average at the end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Slider change to redrawn figure in the labs' explorers, side by side.

Run:  python benchmarks/lab_latency.py [--repeat 15] [--only PoleExplorer]

For each explorer of :mod:`gtsctl.labs.explore`, alternately between two values of one
control, the time of ``update(...)`` (re-simulate and set the lines' data) and of ``render()`` (the
figure drawn to the PNG that the widget's Image shows, i.e. what the browser receives), after one warm-up change.  Medians in milliseconds.  Goal (issue 12): <= 50 ms
from a change to the redrawn figure where the re-simulation is the compiled fast path.
"""

from __future__ import annotations

import argparse
import statistics
import time

import matplotlib

matplotlib.use("Agg")

from gtsctl.labs import explore as E  # noqa: E402

CASES = [
    ("BacklashExplorer", {}, "rho", (5.0, 50.0), "closed-form Dead and Ts"),
    ("FrictionExplorer", {}, "F_s", (1.5, 2.0), "closed-form Stribeck and the two-line fit"),
    ("PoleExplorer", {}, "pole", (3.0, 5.0), "FastClosedLoop, smooth plant (compiled)"),
    ("StiffnessExplorer", {}, "stiffness", (0.3, 3.0), "trim + analytic linearization"),
    ("GapExplorer", {}, "gap", (1.0, 2.0), "FastClosedLoop (events), hybrid4 + smooth"),
    ("RobustnessExplorer", {}, "J_l_error", (0.0, 20.0), "FastClosedLoop (events), physical"),
    ("PIDExplorer", {"t_final": 60.0}, "kp", (1.0, 2.0), "simulate_pid_loop 60 s + harmonic balance"),
]


def _png(ex) -> None:
    ex.render()  # what the widget does after update(): a new PNG for its Image


def measure(name: str, kwargs: dict, control: str, values: tuple, repeat: int) -> tuple[float, float]:
    ex = getattr(E, name)(**kwargs)
    ex.update(**{control: values[1]})
    _png(ex)  # warm-up: compiled kernels, fonts
    upd, draw = [], []
    for i in range(repeat):
        t0 = time.perf_counter()
        ex.update(**{control: values[i % 2]})
        t1 = time.perf_counter()
        _png(ex)
        t2 = time.perf_counter()
        upd.append(t1 - t0)
        draw.append(t2 - t1)
    return statistics.median(upd), statistics.median(draw)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--only", default=None, help="one explorer class name")
    args = ap.parse_args(argv)
    print(f"| explorer | control | re-simulation | update [ms] | redraw + PNG [ms] | total [ms] |")
    print("|---|---|---|---|---|---|")
    for name, kwargs, control, values, what in CASES:
        if args.only and name != args.only:
            continue
        rep = args.repeat if name != "PIDExplorer" else max(3, args.repeat // 5)
        u, d = measure(name, kwargs, control, values, rep)
        print(f"| {name} | {control} | {what} | {1e3 * u:.1f} | {1e3 * d:.1f} | {1e3 * (u + d):.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

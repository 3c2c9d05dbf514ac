"""``gtsctl bench``: time the paper's closed loop, fast path vs python-control, side by side."""

from __future__ import annotations

import argparse
import sys

from gtsctl.errors import GtsctlInputError
from gtsctl.models.registry import FRICTION_MODELS, PLANT_KINDS
from gtsctl.simulation.bench_events import EVENTS_BATCH
from gtsctl.simulation.bench import BENCH_ATOL, BENCH_BATCH, BENCH_POINTS, BENCH_RTOL, MIN_REPEAT, run_bench
from ._common import MAX_POINTS, finite_float, points_int, print_json

__all__ = ["add_parser", "run"]

EPILOG = """\
example: gtsctl bench --repeat 7
         gtsctl bench --cold --json        # the first call: per configuration, empty cache (minutes)
         gtsctl bench --plant hybrid4 --json                 # the event-exact engine on hybrid4
         gtsctl bench --plant physical --friction stribeck --json

Scenario: Table 1, FL law with poles -3, x0 = [2, 0.5, 10, 1], r = 2, 10 s on 1001 points;
smooth plant unless --plant.  Times are medians of --repeat runs each, after one warm-up.
With --plant: input_output_response, the event engine's scipy and compiled back ends and
the compiled state-decided loop, side by side (events_ratio = scipy / compiled), plus a
batch of --events-batch event-exact runs from random initial states.
"""


def _repeat(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < MIN_REPEAT:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer >= {MIN_REPEAT}")
    return value


def _tolerance(text: str) -> float:
    value = finite_float(text)
    if not 1e-14 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be in [1e-14, 1)")
    return value


def _batch(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer >= 0")
    return value


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="time the fast path against control.input_output_response",
        description="Time the paper's closed-loop scenario with the compiled fast path, with "
                    "control.input_output_response on the same interconnected system (same tolerances), "
                    "and with a hand-written compiled reference; print the times, their ratios and the "
                    "largest deviation between the trajectories.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--repeat", type=_repeat, default=MIN_REPEAT, metavar="N",
                   help=f"timed runs of each way, median reported (>= {MIN_REPEAT}; default {MIN_REPEAT})")
    p.add_argument("--rtol", type=_tolerance, default=BENCH_RTOL, help=f"relative tolerance, both sides (default {BENCH_RTOL:g})")
    p.add_argument("--atol", type=_tolerance, default=BENCH_ATOL, help=f"absolute tolerance, both sides (default {BENCH_ATOL:g})")
    p.add_argument("--t-eval", type=points_int, default=BENCH_POINTS, metavar="N",
                   help=f"number of output times on [0, 10] s, 2 to {MAX_POINTS:_} (default {BENCH_POINTS})")
    p.add_argument("--batch", type=_batch, default=BENCH_BATCH, metavar="N",
                   help=f"also time N Monte Carlo runs in one batch (0: skip; default {BENCH_BATCH})")
    p.add_argument("--plant", choices=PLANT_KINDS, default=None,
                   help="time the event-exact engine on this plant (smooth, hybrid4, physical) instead")
    p.add_argument("--friction", choices=FRICTION_MODELS, default=None,
                   help="motor friction of the physical plant (default viscous; with --plant)")
    p.add_argument("--events-batch", type=_batch, default=EVENTS_BATCH, metavar="N",
                   help=f"with --plant: event-exact runs from random x0 in one batch (0: skip; default {EVENTS_BATCH})")
    p.add_argument("--cold", action="store_true",
                   help="measure the first call instead: per configuration, fresh processes, an empty kernel cache "
                        "(compile time, peak memory), then a warm cache, then a warm call (minutes)")
    p.set_defaults(func=run)


def _run_events(args: argparse.Namespace) -> int:
    from gtsctl.simulation.bench import machine_info
    from gtsctl.simulation.bench_events import run_events_bench

    d = run_events_bench(args.plant, args.friction, repeat=args.repeat, rtol=args.rtol, atol=args.atol,
                         n_points=args.t_eval, batch=args.events_batch)
    d["machine"] = machine_info()
    if args.json:
        print_json(d)
        return 0
    print(f"gtsctl bench --plant {d['plant']} (friction {d['friction']}): paper scenario, rtol={d['rtol']:g}, "
          f"atol={d['atol']:g}, {d['n_points']} points, median of {args.repeat} runs")
    rows = [("control.input_output_response (state-decided)", d["iop_s"]),
            ("event engine, scipy back end (RK45)", d["events_scipy_s"]),
            ("event engine, compiled back end", d["events_fast_s"]),
            ("compiled state-decided loop (engine='ivp')", d["ivp_fast_s"])]
    for name, t in rows:
        print(f"  {name:48s} {t * 1e3:10.3f} ms")
    print(f"events_ratio (scipy/compiled) = {d['events_ratio']:.0f}; compiled events / compiled ivp = "
          f"{d['events_vs_ivp']:.2f}; max |x scipy - x compiled| = {d['events_max_abs_diff']:.1e}; "
          f"switches {d['switch_count_scipy']} / {d['switch_count_fast']}")
    if "events_batch_n" in d:
        print(f"batch of {d['events_batch_n']} event-exact runs from random x0: "
              f"{d['events_batch_per_run_s'] * 1e3:.3f} ms per run, {d['events_batch_ok']} ok")
    return 0


def _run_cold(args: argparse.Namespace) -> int:
    from gtsctl.simulation.bench_cold import CONFIGS, cold_table, run_cold_bench

    print(f"gtsctl bench --cold: {len(CONFIGS)} configurations and the CLI, each compiled in a fresh process "
          "(minutes)", file=sys.stderr)
    d = run_cold_bench(progress=lambda line: print(f"  {line}", file=sys.stderr, flush=True))
    if args.json:
        print_json(d)
        return 0
    m = d["machine"]
    print(f"gtsctl bench --cold: fresh processes per configuration, empty kernel cache, then warm; "
          f"machine: {m['cpu']} ({m['cpu_count']} cpus), load {d['load_before']:.2f} -> {d['load_after']:.2f}")
    print()
    print(cold_table(d))
    return 0


def run(args: argparse.Namespace) -> int:
    if args.cold:
        if args.plant is not None or args.friction is not None:
            raise GtsctlInputError("--cold measures every configuration in fresh processes; drop --plant/--friction")
        return _run_cold(args)
    if args.plant is not None:
        return _run_events(args)
    if args.friction is not None:
        raise GtsctlInputError(f"--friction {args.friction}: give --plant too (the friction of the physical plant)")
    res = run_bench(repeat=args.repeat, rtol=args.rtol, atol=args.atol, n_points=args.t_eval, batch=args.batch)
    if args.json:
        print_json(res.to_dict())
        return 0
    m = res.machine
    print(f"gtsctl bench: paper scenario, rtol={res.rtol:g}, atol={res.atol:g}, {res.n_points} points, "
          f"median of {res.repeat} runs")
    print(f"machine: {m['cpu']} ({m['cpu_count']} cpus), {m['platform']}; python {m['python']}, "
          f"numba {m['numba']}, control {m['control']}")
    print()
    print(res.table())
    print()
    print(f"max |theta_l fast - theta_l input_output_response| = {res.max_abs_diff:.2e} rad")
    print(f"max |theta_l fast - theta_l reference|             = {res.reference_max_abs_diff:.2e} rad")
    print(f"targets: fast >= 100x input_output_response: {'met' if res.ratio >= 100 else 'NOT met'} "
          f"({res.ratio:.0f}x); fast within 2x of reference: "
          f"{'met' if res.reference_ratio <= 2 else 'NOT met'} ({res.reference_ratio:.2f})")
    return 0

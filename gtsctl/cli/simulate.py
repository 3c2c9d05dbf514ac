"""``gtsctl simulate``: run a plant open loop or closed by the FL law; summary, CSV, plot."""

from __future__ import annotations

import argparse
import math
import sys

from gtsctl.models.registry import CONTROLLERS, FRICTION_MODELS, PLANT_KINDS
from gtsctl.models.registry import ENGINES
from gtsctl.simulation.simulator import simulate
from gtsctl.models.scenario import PAPER_REFERENCE, PAPER_T_FINAL, PAPER_X0
from gtsctl.errors import GtsctlInputError

from ._common import MAX_POINTS, add_params_option, finite_float, float_vector, params_from_args, plot_file, \
    points_int, positive_float, print_json
from ._output import OutputTransaction, check_outputs

__all__ = ["add_parser", "run", "MAX_T_FINAL"]

EPILOG = """\
examples:
  gtsctl simulate --json
      the paper's scenario (Figs. 5-6): smooth plant, FL, x0 = 2,0.5,10,1, r = 2, 10 s, poles -3
  gtsctl simulate --plant hybrid4 --engine events --csv fig7.csv --plot fig7.png
      the same FL law on the four-rule model, exact switch count
  gtsctl simulate --controller none --plot fig4.png
      open loop, no torque (Fig. 4); 'ivp' would chatter on sign(omega_m) and is stopped
  gtsctl simulate --poles=-2+1j,-2-1j,-5,-5 --ref 1 --x0 0,0,0,0

JSON keys: t_final, final_state, load_angle_final, steady_state_error, settling_time
(2 % band, null if it never settles), max_abs_tau, switch_count, and the scenario.
Exit status: 0 ok, 2 bad input, 3 numerical failure (solver, chattering, singular law),
130 interrupted (Ctrl-C, SIGTERM; no output file is left behind).
"""


MAX_T_FINAL = 1e5
"""Longest --t-final [s].  The paper's loop needs ~7 right-hand-side evaluations per simulated
second once at rest: 1e4 s takes ~4 s and 1e5 s ~40 s (2-core machine, 2026-12); the run also has a
wall-clock budget (see :class:`gtsctl.simulation.simulator.SolverOptions`)."""


def t_final_float(text: str) -> float:
    """argparse type: a run length in (0, :data:`MAX_T_FINAL`] [s]."""
    value = positive_float(text)
    if value > MAX_T_FINAL:
        raise argparse.ArgumentTypeError(f"{text!r} is too long (at most {MAX_T_FINAL:g} s)")
    return value


def pole_list(text: str) -> list[complex]:
    """argparse type: one pole (all four) or four comma-separated, possibly complex, poles."""
    parts = [s.strip() for s in text.split(",")]
    try:
        poles = [complex(s.replace(" ", "")) for s in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not 1 or 4 comma-separated (complex) numbers") from None
    if len(poles) not in (1, 4):
        raise argparse.ArgumentTypeError(f"{text!r}: give 1 pole (all four) or 4 poles, not {len(poles)}")
    if not all(math.isfinite(p.real) and math.isfinite(p.imag) for p in poles):
        raise argparse.ArgumentTypeError(f"{text!r}: poles must be finite")
    return poles


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate a plant open loop or under the FL controller",
        description="Simulate the smooth, four-rule (hybrid4) or physical plant, closed by the "
                    "feedback-linearizing law designed on the smooth model (eqs. 19-31), or open "
                    "loop.  Defaults are the paper's Sec. 5 scenario.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--plant", choices=PLANT_KINDS, default="smooth", help="plant model (default smooth)")
    p.add_argument("--controller", choices=CONTROLLERS, default="fl",
                   help="fl: feedback linearization + pole placement; none: open loop (default fl)")
    p.add_argument("--x0", type=float_vector(4), default=list(PAPER_X0), metavar="A,B,C,D",
                   help="initial theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s] "
                        "(default 2,0.5,10,1)")
    p.add_argument("--ref", type=finite_float, default=PAPER_REFERENCE, metavar="R",
                   help="reference load angle [rad] (default 2)")
    p.add_argument("--t-final", type=t_final_float, default=PAPER_T_FINAL, metavar="T",
                   help=f"length of the run [s], at most {MAX_T_FINAL:g} (default 10)")
    p.add_argument("--poles", type=pole_list, default=[-3.0], metavar="P",
                   help="outer-loop poles: one value (all four) or four, e.g. --poles=-2+1j,-2-1j,-5,-5 "
                        "(default -3)")
    add_params_option(p)
    p.add_argument("--t-eval", type=points_int, default=1001, metavar="N",
                   help=f"number of output times on [0, t_final], 2 to {MAX_POINTS:_} (default 1001)")
    p.add_argument("--points", default=None, help=argparse.SUPPRESS)  # the old name of --t-eval: one line
    p.add_argument("--friction", choices=FRICTION_MODELS, default="viscous",
                   help="motor friction of the physical plant (default viscous)")
    p.add_argument("--tau-max", type=positive_float, default=math.inf, metavar="TMAX",
                   help="torque limit of the FL law [N m] (default none)")
    p.add_argument("--open-loop-torque", type=finite_float, default=0.0, metavar="TAU",
                   help="constant motor torque with --controller none [N m] (default 0)")
    p.add_argument("--engine", choices=ENGINES, default="events",
                   help="events: event-driven, exact switch counts and hybrid4 impacts (default); "
                        "ivp: input_output_response (state-decided)")
    p.add_argument("--method", default=None, help=argparse.SUPPRESS)  # the old name of --engine: one line
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--csv", metavar="FILE", default=None,
                   help="write t, theta_l, omega_l, theta_m, omega_m, tau, mode ('-': standard output, "
                        "instead of the summary)")
    p.add_argument("--plot", type=plot_file, metavar="FILE.png", default=None,
                   help="save a plot (format from the suffix: png, pdf, svg, ...)")
    p.set_defaults(func=run)


def _progress(t_final: float, shown: list):
    """Progress callback of a long run: one rewritten line on stderr, when it is a terminal."""
    if not sys.stderr.isatty():
        return None

    def show(t, nfev, elapsed):
        if elapsed >= 1.0:
            shown.append(t)
            sys.stderr.write(f"\rgtsctl simulate: t = {t:.6g} of {t_final:g} s ({100.0 * t / t_final:.0f} %), "
                             f"{elapsed:.0f} s\033[K")
            sys.stderr.flush()
    return show


def run(args: argparse.Namespace) -> int:
    outputs = check_outputs((args.csv, "--csv"), (args.plot, "--plot"), allow_stdout=("--csv",))
    csv_to_stdout = "--csv" in outputs and outputs["--csv"] is None
    if csv_to_stdout and args.json:
        raise GtsctlInputError("--csv - and --json both write to standard output; give --csv a file name")
    if args.points is not None:
        raise GtsctlInputError(f"--points {args.points} is an old form: the new form is --t-eval {args.points} "
                               "(docs/vocabulary.md)")
    if args.method is not None:
        raise GtsctlInputError(f"--method {args.method} is an old form: the engine is --engine {{events,ivp}} "
                               "(method names the integrator; docs/vocabulary.md)")
    params = params_from_args(args)
    poles = args.poles[0] if len(args.poles) == 1 else args.poles
    from gtsctl.simulation.hybrid.worker import engine_limits

    shown = []
    with engine_limits(progress=_progress(args.t_final, shown)):  # on a terminal only
        res = simulate(
            plant=args.plant, controller=args.controller, x0=args.x0, r=args.ref, t_final=args.t_final,
            poles=poles, params=params, t_eval=args.t_eval, friction=args.friction, tau_max=args.tau_max,
            open_loop_torque=args.open_loop_torque, engine=args.engine,
        )
    if shown:
        sys.stderr.write("\r\033[K")  # clear the progress line
        sys.stderr.flush()
    with OutputTransaction() as tx:  # both files appear, or neither
        if args.csv is not None and not csv_to_stdout:
            with tx.open(outputs["--csv"], "--csv", newline="", encoding="utf-8") as fh:
                res.to_csv(fh)
        if args.plot is not None:
            from matplotlib.figure import Figure

            fig = Figure(figsize=(7, 7))
            axes = fig.subplots(3, 1, sharex=True, height_ratios=[3, 2, 1])
            res.plot(ax=axes)
            fig.tight_layout()
            tx.save_figure(fig, outputs["--plot"], "--plot")
    if csv_to_stdout:  # the CSV is the output; the summary would garble it
        res.to_csv(sys.stdout)
        sys.stdout.flush()
        return 0
    summary = res.summary()
    if args.json:
        print_json(summary)
        return 0
    ts = summary["settling_time"]
    print(repr(res))
    print(f"load angle at t_final   {summary['load_angle_final']:.10g} rad (r = {res.r:g})")
    print(f"steady-state error      {summary['steady_state_error']:.3e} rad")
    print(f"settling time (2 %)     {'never settles' if ts is None else f'{ts:.4g} s'}")
    print(f"max |tau|               {summary['max_abs_tau']:.4g} N m")
    print(f"mode switches           {summary['switch_count']} (counted on {summary['switch_count_on']})")
    print("final state             " + ", ".join(f"{v:.6g}" for v in summary["final_state"]))
    return 0

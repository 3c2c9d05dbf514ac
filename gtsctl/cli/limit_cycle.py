"""``gtsctl limit-cycle``: predict the backlash limit cycle of a PID loop and check it by simulation."""

from __future__ import annotations

import argparse

from gtsctl.errors import GtsctlInputError
from gtsctl.limit_cycles.detection import DEFAULT_MAX_NFEV, MAX_NFEV_LIMIT
from gtsctl.systems.plants import DEFAULT_V_STICK
from ._common import add_params_option, finite_float, float_vector, params_from_args, plot_file, positive_float, \
    print_json, save_figure, writable_path

__all__ = ["add_parser", "run", "MAX_T_FINAL", "MAX_NFEV_LIMIT"]

MAX_T_FINAL = 1e5
"""Longest --t-final [s]: the simulation keeps at least 20 samples/s of 5 states (plus t), so
1e5 s is ~2e6 samples, ~0.1 GB of arrays; 1e9 s would be 2e10 samples (~150 GiB for t alone)."""


def t_final_float(text: str) -> float:
    """argparse type: a simulated time in (0, :data:`MAX_T_FINAL`] [s]."""
    value = positive_float(text)
    if value > MAX_T_FINAL:
        raise argparse.ArgumentTypeError(f"{text!r} is too long (at most {MAX_T_FINAL:g} s: the run keeps "
                                         f">= 20 samples/s in memory)")
    return value


def nonnegative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value




def nfev_int(text: str) -> int:
    """argparse type: an evaluation budget, an integer in [1, :data:`MAX_NFEV_LIMIT`]."""
    try:
        value = int(text.replace("_", ""))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 1 <= value <= MAX_NFEV_LIMIT:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer in [1, {MAX_NFEV_LIMIT:_}]")
    return value


EPILOG = """\
example:
  # symmetric gap alpha = 0.05 rad, k = 0.3 N m/rad on both flanks (README limit-cycle table, row 1)
  gtsctl limit-cycle --kp 1.0 --ki 0.2 --kd 0.02 --gap 0.05 --stiffness 0.3 --t-final 200 --json
  gtsctl limit-cycle --kp 1.0 --ki 0.2 --kd 0.02 --gap 0.05 --friction two-line --t-final 4000

Amplitude and bias/mean refer to the mesh angle q = theta_m - k_g theta_l [rad].
'predicted' lists the harmonic-balance solutions (empty if none); 'simulated' is the
periodic orbit found by simulation, or null (settled, diverged or not converged).
"""


def add_parser(sub) -> None:
    p = sub.add_parser(
        "limit-cycle",
        help="describing-function prediction of the backlash limit cycle, verified by simulation",
        description="PID on the load angle, tau = Kp e + Ki int(e) - Kd omega_m, around the physical plant: "
                    "harmonic balance of the dead zone (and friction), then a simulation to the periodic orbit.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--kp", type=finite_float, required=True, help="proportional gain [N m/rad]")
    p.add_argument("--ki", type=finite_float, required=True, help="integral gain [N m/(rad s)]")
    p.add_argument("--kd", type=finite_float, required=True, help="motor-speed damping [N m s/rad]")
    add_params_option(p)
    p.add_argument("--friction", choices=["viscous", "stribeck", "two-line"], default="viscous",
                   help="motor friction ('two-line' = the model of eq. 7, with the stick phase of eq. 3, "
                        "breakaway a1); default viscous")
    p.add_argument("--v-stick", type=nonnegative_float, default=DEFAULT_V_STICK, metavar="V",
                   help="Karnopp stick band of the stribeck/two-line friction in the python-control view "
                        f"of the loop [rad/s] (default {DEFAULT_V_STICK:g}); the simulation is event-exact and "
                        "holds the motor at omega_m = 0 exactly, without a band")
    p.add_argument("--gap", type=finite_float, default=None, metavar="ALPHA",
                   help="set both half-gaps alpha_r = alpha_l = ALPHA [rad] (overrides the parameter file)")
    p.add_argument("--stiffness", type=finite_float, default=None, metavar="K",
                   help="set both mesh stiffnesses k_r = k_l = K > 0 [N m/rad] (overrides the parameter file)")
    p.add_argument("--ref", type=finite_float, default=1.0, help="constant load-angle reference r [rad] (default 1)")
    p.add_argument("--x0", type=float_vector(4), default=None, metavar="TL,WL,TM,WM",
                   help="initial theta_l, omega_l, theta_m, omega_m (default at rest at 0)")
    p.add_argument("--t-final", type=t_final_float, default=200.0, metavar="T",
                   help=f"simulated time [s], at most {MAX_T_FINAL:g} (>= 20 samples/s are kept in memory; "
                        "default 200)")
    p.add_argument("--max-nfev", type=nfev_int, default=DEFAULT_MAX_NFEV, metavar="N",
                   help=f"budget of right-hand-side evaluations of the simulation (default {DEFAULT_MAX_NFEV:_}; "
                        "long --t-final with a slow loop needs more)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", type=plot_file, metavar="FILE.png", default=None,
                   help="write the Nyquist plot of G with the -1/N(A) locus and the simulated point")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gtsctl.limit_cycles.pid_prediction import predict_pid_loop
    from gtsctl.limit_cycles.detection import compare, simulate_pid_loop
    from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop

    if args.plot:
        writable_path(args.plot, "--plot")  # checked before the run; written atomically by save_figure
    prm = params_from_args(args)
    if args.gap is not None:
        if args.gap < 0:
            raise GtsctlInputError(f"--gap {args.gap!r} must be >= 0 [rad]")
        prm = prm.replace(alpha_r=args.gap, alpha_l=args.gap)
    if args.stiffness is not None:
        if not args.stiffness > 0:
            raise GtsctlInputError(f"--stiffness {args.stiffness!r} must be > 0 [N m/rad]")
        prm = prm.replace(k_r=args.stiffness, k_l=args.stiffness)
    loop = PIDLoop(prm, PIDGains(args.kp, args.ki, args.kd), friction=args.friction, r=args.ref,
                   v_stick=args.v_stick)
    prediction = predict_pid_loop(loop)
    sim = simulate_pid_loop(loop, x0=args.x0, t_final=args.t_final, max_nfev=args.max_nfev)
    cmp = compare(prediction, sim)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 5))
        simulated = (sim.cycle.amplitude, sim.cycle.omega) if sim.cycle is not None else None
        prediction.plot(ax=ax, simulated=simulated)
        try:
            save_figure(fig, args.plot, dpi=120)
        finally:
            plt.close(fig)
    if args.json:
        out = cmp.to_dict()
        out["gains"] = {"kp": args.kp, "ki": args.ki, "kd": args.kd}
        out["friction"] = args.friction
        out["v_stick"] = args.v_stick
        out["simulation_message"] = sim.detection.message
        print_json(out)
        return 0
    print(f"loop: {loop!r}")
    if not prediction.cycles:
        print("predicted: no limit cycle (harmonic balance has no root)")
    for c in prediction.cycles:
        extra = "".join(f", {k}={v:.4g}" for k, v in c.extra.items())
        print(f"predicted: A={c.amplitude:.6g} rad, omega={c.omega:.6g} rad/s, bias={c.bias:.4g} rad, "
              f"{'stable' if c.stable else 'unstable'}, |1+GN|={c.residual:.1e}{extra}")
    if sim.cycle is None:
        print(f"simulated: no cycle ({sim.detection.status}: {sim.detection.message})")
    else:
        s = sim.cycle
        print(f"simulated: A={s.amplitude:.6g} rad, omega={s.omega:.6g} rad/s, mean={s.mean:.4g} rad "
              f"({s.n_periods} periods, spread {max(s.period_spread, s.amplitude_spread):.1e})")
    if cmp.rel_err_omega is not None:
        print(f"relative error of the prediction: omega {cmp.rel_err_omega:+.2%}, amplitude {cmp.rel_err_amplitude:+.2%}, "
              f"bias-mean {cmp.rel_err_mean:+.2%} of A")
    return 0

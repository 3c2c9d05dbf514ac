"""``gtsctl fit DATA.csv``: fit the gearbox's parameters to a measured record."""

from __future__ import annotations

import argparse

from gtsctl.errors import GtsctlInputError
from gtsctl.models.registry import FRICTION_MODELS, PLANT_KINDS

from ._common import add_params_option, finite_float, params_from_args, plot_file, print_json
from ._output import OutputTransaction, check_outputs

__all__ = ["add_parser", "run", "name_list", "bound_list", "column_map"]

EPILOG = """\
examples:
  gtsctl experiment --kind chirp --t-final 5 --out rig.csv --simulate
  gtsctl fit rig.csv --out fitted.toml --plot fit.png
  gtsctl fit rig.csv --free alpha_r,alpha_l,F_s --bounds alpha_l=0.0005:0.01 --json
  gtsctl fit log.csv --column t=time --column tau=torque_Nm --column theta_m=enc1

The record: a CSV with a header; columns t [s], tau [N m] and at least one of theta_l,
theta_m [rad], omega_l, omega_m [rad/s] (other names: --column). The plant starts from the
first sample (speeds 0 where not measured), driven open loop by tau (--hold zoh|linear).
JSON keys: parameters (estimate, stderr, ci95 per free parameter), rms, correlation,
singular_values, identifiability (plain notes), dof, simulations, starts.
Exit status: 0 ok, 2 bad input (a missing column, a time that does not increase, a NaN, a
record too short), 3 the fit did not converge, 130 interrupted.
"""


def name_list(text: str) -> list[str]:
    """argparse type: comma-separated parameter names."""
    names = [s.strip() for s in text.split(",") if s.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"{text!r}: give comma-separated parameter names")
    return names


def bound_list(text: str) -> tuple[str, float, float]:
    """argparse type: NAME=LOW:HIGH."""
    try:
        name, rng = text.split("=", 1)
        lo, hi = rng.split(":", 1)
        return name.strip(), finite_float(lo), finite_float(hi)
    except (ValueError, argparse.ArgumentTypeError):
        raise argparse.ArgumentTypeError(f"{text!r}: write NAME=LOW:HIGH, e.g. alpha_l=0.0005:0.01") from None


def column_map(text: str) -> tuple[str, str]:
    """argparse type: SIGNAL=COLUMN."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"{text!r}: write SIGNAL=COLUMN, e.g. tau=torque_Nm")
    sig, col = text.split("=", 1)
    return sig.strip(), col.strip()


def add_parser(sub) -> None:
    p = sub.add_parser("fit", help="fit the gearbox parameters to a measured record (CSV)",
                       description="Grey-box identification: scipy least_squares on the event-exact simulation "
                                   "driven by the record's torque; estimates, 95 % intervals, correlations and "
                                   "what the record does not determine.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("data", metavar="DATA.csv", help="the measured record")
    p.add_argument("--plant", choices=PLANT_KINDS, default="physical", help="model fitted (default physical)")
    p.add_argument("--friction", choices=FRICTION_MODELS, default="stribeck",
                   help="motor friction of the physical plant (default stribeck)")
    p.add_argument("--free", type=name_list, default=None, metavar="A,B,...",
                   help="parameters to fit (default: the plant's and friction's, J_m, F_v and v_s kept)")
    p.add_argument("--bounds", type=bound_list, action="append", default=[], metavar="NAME=LO:HI",
                   help="bounds of a free parameter (repeat; default a factor 10 around the start)")
    add_params_option(p)
    p.add_argument("--column", type=column_map, action="append", default=[], metavar="SIGNAL=COLUMN",
                   help="the file's column for a signal (repeat), e.g. tau=torque_Nm")
    p.add_argument("--hold", choices=("zoh", "linear"), default="zoh", help="torque between samples (default zoh)")
    p.add_argument("--starts", type=int, default=1, metavar="N", help="number of starts (default 1)")
    p.add_argument("--seed", type=int, default=0, help="seed of the extra starts (default 0)")
    p.add_argument("--max-nfev", type=int, default=60, metavar="N",
                   help="residual evaluations per start (default 60)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="threads for the Jacobian's simulations (default: the cores, at most 4)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--out", metavar="FILE.toml", default=None, help="write the fitted parameters (TOML)")
    p.add_argument("--plot", type=plot_file, metavar="FILE.png", default=None, help="save data, fit and residuals")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gtsctl.identify import fit_record, load_record

    outputs = check_outputs((args.out, "--out"), (args.plot, "--plot"))
    if args.starts < 1 or args.max_nfev < 1:
        raise GtsctlInputError(f"--starts {args.starts} and --max-nfev {args.max_nfev} must be >= 1")
    if args.workers is not None and args.workers < 1:
        raise GtsctlInputError(f"--workers {args.workers} must be >= 1")
    record = load_record(args.data, columns=dict(args.column))
    bounds = {}
    for name, lo, hi in args.bounds:
        bounds[name] = (lo, hi)
    res = fit_record(record, plant=args.plant, friction=args.friction, free=args.free, start=params_from_args(args),
                     bounds=bounds, n_starts=args.starts, hold=args.hold, seed=args.seed, max_nfev=args.max_nfev,
                     workers=args.workers)
    with OutputTransaction() as tx:
        if args.out is not None:
            with tx.open(outputs["--out"], "--out", encoding="utf-8") as fh:
                fh.write(res.to_toml())
        if args.plot is not None:
            cp = res.plot()
            cp.figure.tight_layout()
            tx.save_figure(cp.figure, outputs["--plot"], "--plot")
    if args.json:
        print_json(res.to_dict())
    else:
        print(repr(res))
    return 0

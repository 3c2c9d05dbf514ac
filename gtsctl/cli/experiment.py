"""``gtsctl experiment``: write an excitation for the rig, optionally a synthetic measured record."""

from __future__ import annotations

import argparse
import csv

from gtsctl.models.registry import FRICTION_MODELS, PLANT_KINDS

from ._common import add_params_option, params_from_args, positive_float, print_json
from ._output import OutputTransaction, check_outputs

__all__ = ["add_parser", "run"]

EPILOG = """\
examples:
  gtsctl experiment --kind chirp --t-final 20 --tau-max 3 --out input.csv
      the torque to apply (columns t, tau), 1 kHz
  gtsctl experiment --kind prbs --out rig.csv --simulate --params true.toml --counts 4096
      a synthetic measured record (t, tau, theta_l, theta_m) of the rig with true.toml's parameters
  gtsctl experiment --kind steps --expected --json
      the 95 % intervals to expect from this input at the nominal (--params) parameters

Exit status: 0 ok, 2 bad input, 3 the synthetic rig's run failed, 130 interrupted.
"""


def add_parser(sub) -> None:
    p = sub.add_parser("experiment", help="write an excitation (and a synthetic record) for identification",
                       description="An excitation for `gtsctl fit`: chirp, PRBS or steps; with --simulate the "
                                   "record a rig would give (encoder quantization, torque noise, sample rate).",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--kind", choices=("chirp", "prbs", "steps"), default="chirp", help="excitation (default chirp)")
    p.add_argument("--t-final", type=positive_float, default=20.0, metavar="T", help="length [s] (default 20)")
    p.add_argument("--tau-max", type=positive_float, default=3.0, metavar="A", help="amplitude [N m] (default 3)")
    p.add_argument("--rate", type=positive_float, default=1000.0, metavar="HZ", help="sample rate [Hz] (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the PRBS and of the noise (default 0)")
    p.add_argument("--out", metavar="FILE.csv", default=None, help="write the excitation or the record (CSV)")
    p.add_argument("--simulate", action="store_true",
                   help="write the rig's synthetic record (t, tau, theta_l, theta_m) instead of the input only")
    add_params_option(p)
    p.add_argument("--plant", choices=PLANT_KINDS, default="physical", help="the rig's model (default physical)")
    p.add_argument("--friction", choices=FRICTION_MODELS, default="stribeck",
                   help="motor friction of the physical plant (default stribeck)")
    p.add_argument("--counts", type=int, default=2 ** 16, metavar="N",
                   help="encoder counts per revolution (default 65536)")
    p.add_argument("--torque-noise", type=float, default=0.005, metavar="SIGMA",
                   help="torque noise standard deviation [N m] (default 0.005)")
    p.add_argument("--expected", action="store_true",
                   help="also report the 95 %% intervals to expect at the nominal parameters (before measuring)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from gtsctl.errors import GtsctlInputError
    from gtsctl.identify import excitation, expected_intervals, synthesize

    outputs = check_outputs((args.out, "--out"))
    if args.counts < 2 or not args.torque_noise >= 0.0:
        raise GtsctlInputError(f"--counts {args.counts} must be >= 2 and --torque-noise {args.torque_noise} >= 0")
    params = params_from_args(args)
    t, tau = excitation(args.kind, args.t_final, args.tau_max, args.rate, seed=args.seed)
    columns = {"t": t, "tau": tau}
    if args.simulate:
        rec = synthesize(t, tau, params, plant=args.plant, friction=args.friction, counts=args.counts,
                         torque_noise=args.torque_noise, rng=np.random.default_rng(args.seed))
        columns = {"t": rec.t, "tau": rec.tau, **rec.measured}
    summary = {"kind": args.kind, "samples": int(t.size), "t_final": float(t[-1]), "rate": args.rate,
               "tau_max": args.tau_max, "columns": list(columns)}
    if args.expected:
        summary["expected"] = expected_intervals(t, tau, params, plant=args.plant, friction=args.friction,
                                                 counts=args.counts)
    if args.out is not None:
        with OutputTransaction() as tx:
            with tx.open(outputs["--out"], "--out", newline="", encoding="utf-8") as fh:
                w = csv.writer(fh)
                w.writerow(list(columns))
                for row in zip(*columns.values()):
                    w.writerow([repr(float(v)) for v in row])
    if args.json:
        print_json(summary)
        return 0
    print(f"{args.kind}: {t.size} samples at {args.rate:g} Hz, {t[-1]:g} s, |tau| <= {args.tau_max:g} N m; "
          f"columns {', '.join(columns)}" + (f" -> {args.out}" if args.out else ""))
    for name, e in summary.get("expected", {}).items():
        print(f"  expected 95 % interval of {name:<8} +- {e['ci95_halfwidth']:.3g} ({100 * e['relative']:.2g} %)")
    return 0

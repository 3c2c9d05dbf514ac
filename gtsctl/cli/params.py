"""``gtsctl params``: show the (validated) gearbox parameters."""

from __future__ import annotations

import argparse

from ._common import add_params_option, params_from_args, print_json

__all__ = ["add_parser", "run"]


def add_parser(sub) -> None:
    p = sub.add_parser(
        "params",
        help="show the gearbox parameters (Table 1, or a TOML file)",
        description="Print the gearbox parameters after validation.",
        epilog="example: gtsctl params --params my_gearbox.toml --json",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_params_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    prm = params_from_args(args)
    values = prm.to_dict()
    if args.json:
        print_json({**values, "v_sw": prm.v_sw, "J_reflected": prm.J_reflected})
        return 0
    for key, value in values.items():
        print(f"{key:8s} = {value:.10g}")
    print(f"{'v_sw':8s} = {prm.v_sw:.10g}   (eq. 6)")
    print(f"{'J_refl':8s} = {prm.J_reflected:.10g}   (J_m + J_l/k_g^2)")
    return 0

"""``gtsctl design``: outer-loop gains k and M for four closed-loop poles (eqs. 29-31)."""

from __future__ import annotations

import argparse
import math

from gtsctl.design.outer_loop import CHECK_TOL, design_outer_loop, format_pole
from gtsctl.models.scenario import PAPER_POLES
from ._common import print_json

__all__ = ["add_parser", "run"]

EPILOG = """\
examples:
  gtsctl design --poles -3                      the paper's design (eq. 31): all four at -3
  gtsctl design --poles -2 -3 -4 -5             four real poles, space-separated
  gtsctl design --poles=-2+1j,-2-1j,-5,-5 --json
"--poles -2,-5,-1,-1" and "--poles -2+1j -2-1j -5 -5" work too.
"""


def pole_list(text: str) -> list[complex]:
    """argparse type: one pole or comma-separated poles, real or complex (``-2+1j``)."""
    parts = [s.strip().replace(" ", "") for s in text.split(",")]
    poles = []
    for s in parts:
        try:
            p = complex(s)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{s!r} is not a number (poles look like -3, -2.5 or -2+1j)") from None
        if not (math.isfinite(p.real) and math.isfinite(p.imag)):  # '-1e400' reads as -inf: say what was typed
            why = "" if ("inf" in s.lower() or "nan" in s.lower()) else " (beyond the float range, |x| < 1.8e308)"
            raise argparse.ArgumentTypeError(f"{s!r} is not finite{why}")
        poles.append(p)
    return poles


def add_parser(sub) -> None:
    p = sub.add_parser(
        "design",
        help="outer-loop gains k, M for given closed-loop poles",
        description="Gains k and forward gain M of the outer loop v = -k z + M r (eqs. 29-31) that put "
                    "the poles of the linearized chain (eq. 28) at the given poles, checked through the closed-loop "
                    "characteristic polynomial det(sI - A + b k).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--poles", type=pole_list, nargs="+", default=[list(PAPER_POLES)], metavar="P",
                   help="one pole (all four) or four poles, space- or comma-separated, complex ones in "
                        "conjugate pairs, e.g. --poles -2 -3 -4 -5 or --poles=-2+1j,-2-1j,-5,-5 (default: -3, eq. 31)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    poles = [p for group in args.poles for p in group]  # --poles -2 -3 and --poles=-2,-3 alike
    d = design_outer_loop(poles)  # a warning (e.g. Re >= 0) is printed as one line by main()
    if args.json:
        print_json(d.to_dict())
        return 0
    print(f"poles    : {', '.join(format_pole(p) for p in d.poles)}")
    print(f"k        : [{', '.join(f'{v:.10g}' for v in d.k)}]   (v = -k z + M r, eq. 29)")
    print(f"M        : {d.M:.10g}   (unit dc gain r -> theta_l, eq. 30)")
    print(f"charpoly : {d.charpoly_text()}")
    print(f"check    : max |det(sI - A + b k) - prod(s - p_i)| / |prod(s - p_i)| = "
          f"{d.check_residual:.1e} <= {CHECK_TOL:.0e}  ok")
    return 0

"""``gtsctl reproduce``: run :mod:`gtsctl.paper` (Figs. 4-7, metrics, claims)."""

from __future__ import annotations

import argparse
from pathlib import Path

from gtsctl.errors import GtsctlInputError

__all__ = ["add_parser", "run"]

EPILOG = """\
examples:
  gtsctl reproduce --out paper_figs
      Figs. 4-7 as PNG, metrics.csv / metrics.md, claims_vs_measured.md (about a minute)
  gtsctl reproduce --out /tmp/quick --quick
      fewer samples, without the two slow comparison runs
"""

def add_parser(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's Figs. 4-7, a metrics table and its claims vs measured",
        description="Regenerate Figs. 4-7 of the paper, a metrics table (smooth vs hybrid4 vs physical "
                    "under the same FL law) and claims_vs_measured.md in a folder.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    p.add_argument("--quick", action="store_true", help="fewer samples, skip the slow comparison runs")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not args.out.strip():
        raise GtsctlInputError(f"--out {args.out!r} is empty: name an output folder")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise GtsctlInputError(f"--out {args.out!r} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise GtsctlInputError(f"--out {args.out!r}: cannot create the folder ({exc.strerror})") from None
    from gtsctl.paper import reproduce

    rep = reproduce(out, quick=args.quick)
    print(repr(rep))
    for path in list(rep.figures.values()) + list(rep.files.values()):
        print(path)
    return 0

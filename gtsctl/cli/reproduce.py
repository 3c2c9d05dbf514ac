"""``gtsctl reproduce``: run :mod:`gtsctl.paper` (Figs. 4-7, metrics, claims)."""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

from gtsctl.errors import GtsctlInputError

from ._output import replace_into

__all__ = ["add_parser", "run"]

EPILOG = """\
examples:
  gtsctl reproduce --out paper_figs
      Figs. 4-7 as PNG, metrics.csv / metrics.md, claims_vs_measured.md (about a minute)
  gtsctl reproduce --out /tmp/quick --quick
      fewer samples, without the two slow comparison runs

The files appear in DIR only once all of them are complete: a write error (full disk,
read-only folder, a folder named like an output) or an interrupt leaves DIR as it was
(exit 2 or 130); the folders the run created for DIR are removed.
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
    """Run the study into a hidden staging folder inside ``--out``, then move each file into place.

    The outputs are complete or absent: a write error (full disk, a read-only folder, a
    folder named like an output) or an interrupt removes the staging folder and leaves
    ``--out`` as it was (the folders it created for it, still empty, are removed); a file
    already there is replaced only by a complete one.
    """
    if not args.out.strip():
        raise GtsctlInputError(f"--out {args.out!r} is empty: name an output folder")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise GtsctlInputError(f"--out {args.out!r} exists and is not a folder")
    from gtsctl.paper import OUTPUT_FILES, reproduce

    for name in OUTPUT_FILES:  # before the run: a folder named like an output would fail at the end
        dest = out / name
        if dest.is_dir() or (dest.exists() and not dest.is_file()):
            raise GtsctlInputError(f"--out {args.out!r}: cannot write {str(dest)!r} (it exists and is "
                                   f"{'a folder' if dest.is_dir() else 'not a regular file'}); nothing was written")
    created = [d for d in (out.absolute(), *out.absolute().parents) if not d.exists()]  # innermost first
    try:
        try:
            out.mkdir(parents=True, exist_ok=True)
            staging = Path(tempfile.mkdtemp(prefix=".gtsctl-reproduce.", dir=out))
        except OSError as exc:
            raise GtsctlInputError(f"--out {args.out!r}: cannot write there ({exc.strerror or exc})") from None
        try:
            try:
                rep = reproduce(staging, quick=args.quick)
            except OSError as exc:  # a figure or table could not be written: full disk, quota, ...
                raise GtsctlInputError(f"--out {args.out!r}: cannot write the outputs ({exc.strerror or exc}); "
                                       f"nothing was written") from None
            staged = {out / p.name: p for p in sorted(staging.iterdir()) if p.is_file()}
            replace_into(staged, "--out")
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    except BaseException:  # an error or an interrupt: the folders this run created go too (issue 21)
        _remove_empty(created)
        raise
    print(repr(rep).replace(repr(str(staging)), repr(str(out))))
    for path in list(rep.figures.values()) + list(rep.files.values()):
        print(out / Path(path).name)
    return 0


def _remove_empty(folders: list[Path]) -> None:
    """Remove ``folders`` (innermost first) that are still empty; a folder holding anything stays."""
    for d in folders:
        try:
            d.rmdir()
        except OSError:  # not empty (a file moved in before the failure), or already gone
            return

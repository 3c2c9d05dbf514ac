"""``gtsctl warmup``: compile every compiled configuration now (a lab server, a container image)."""

from __future__ import annotations

import argparse

from ._common import print_json

__all__ = ["add_parser", "run"]


def add_parser(sub) -> None:
    p = sub.add_parser(
        "warmup",
        help="compile the event engine and the fast path ahead of time (once per install)",
        description="Compile (or load from gtsctl's kernel cache) every compiled root: the event engine, its batch "
                    "kernel, the fast path and its batch.  Run it once on a lab server or in a container image; "
                    "every later process, student or sweep worker then starts in seconds.  The cache folder is "
                    "$GTSCTL_CACHE_DIR, else $NUMBA_CACHE_DIR/gtsctl, else ~/.cache/gtsctl.",
        epilog="example: GTSCTL_CACHE_DIR=/srv/gtsctl-cache gtsctl warmup",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gtsctl.simulation.kernel_cache import cache_root
    from gtsctl.simulation.warmup import warmup

    done = warmup()
    folder = cache_root()
    if args.json:
        print_json({"cache": None if folder is None else str(folder),
                    "targets": [{"what": w.what, "seconds": w.seconds, "compiled": w.compiled} for w in done]})
        return 0
    for w in done:
        verb = "compiled" if w.compiled else "loaded from the cache"
        print(f"{w.what:26s} {verb} in {w.seconds:.1f} s")
    print(f"cache folder: {folder if folder is not None else 'none writable (set GTSCTL_CACHE_DIR)'}")
    return 0

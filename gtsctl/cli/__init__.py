"""The ``gtsctl`` command line.  It parses arguments and calls the library, nothing more.

Each subcommand lives in its own module of this package and provides
``add_parser(subparsers)``, which registers the subcommand and sets ``func(args) -> int``.
Errors: a :class:`~gtsctl.errors.GtsctlInputError` becomes a one-line message and exit
status 2; a :class:`~gtsctl.errors.GtsctlNumericalError` a one-line message and status 3.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from ..errors import GtsctlInputError, GtsctlNumericalError

__all__ = ["main", "build_parser", "SUBCOMMANDS"]

SUBCOMMANDS = ("params", "design", "simulate", "reproduce", "bench", "linearize", "limit_cycle")
"""Modules of :mod:`gtsctl.cli`, one per subcommand, in ``--help`` order."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line (usage is left to ``--help``)."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full parser with every available subcommand."""
    parser = _Parser(prog="gtsctl", description="Geared transmission system toolkit (backlash and friction).")
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"gtsctl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in SUBCOMMANDS:
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:  # a subcommand not built yet
            if exc.name == f"{__name__}.{name}":
                continue
            raise
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``gtsctl`` with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0)
    try:
        return int(args.func(args) or 0)
    except GtsctlInputError as exc:
        print(f"gtsctl {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except GtsctlNumericalError as exc:
        print(f"gtsctl {args.command}: numerical failure: {exc}", file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""The ``gtsctl`` command line.  It parses arguments and calls the library, nothing more.

Each subcommand lives in its own module of this package and provides
``add_parser(subparsers)``, which registers the subcommand and sets ``func(args) -> int``.
Errors: a :class:`~gtsctl.errors.GtsctlInputError` becomes a one-line message and exit
status 2; a :class:`~gtsctl.errors.GtsctlNumericalError` a one-line message and status 3.
Warnings raised while a subcommand runs are printed once each, one line
(``gtsctl <cmd>: warning: ...``), and dropped when the command fails.
A negative value may follow its option without '=' (``--x0 -1,0,0,0``), see :func:`join_negative_values`.
An interrupt (Ctrl-C, SIGINT) or SIGTERM ends a command with one line, ``gtsctl <cmd>:
interrupted``, and exit status 130; output files are written atomically
(:mod:`gtsctl.cli._output`), so an interrupted command leaves none behind, half-written or not.
A closed standard output (``gtsctl simulate --csv - | head``) ends it quietly with status 141.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import re
import signal
import sys
import threading
import warnings

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError

from ._mplconfig import quiet_config_warnings

__all__ = ["main", "build_parser", "join_negative_values", "SUBCOMMANDS", "EXIT_INTERRUPTED"]

EXIT_INTERRUPTED = 130
"""Exit status after SIGINT or SIGTERM (128 + SIGINT, the shell's convention for Ctrl-C)."""
EXIT_BROKEN_PIPE = 141
"""Exit status when standard output is closed by its reader (128 + SIGPIPE)."""

SUBCOMMANDS = ("params", "design", "simulate", "reproduce", "bench", "linearize", "limit_cycle", "sweep", "warmup",
               "experiment", "fit")
"""Modules of :mod:`gtsctl.cli`, one per subcommand, in ``--help`` order (the command is the
module name with '-' for '_': ``limit-cycle``)."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line (usage is left to ``--help``)."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def _command_module(argv: list[str] | None) -> str | None:
    """The subcommand module ``argv`` asks for (its first token), or None."""
    if not argv:
        return None
    name = argv[0].replace("-", "_")
    return name if name in SUBCOMMANDS else None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser; with ``argv`` naming a subcommand, only that subcommand's module is imported.

    Each subcommand module imports the part of the library it needs, and python-control
    and scipy take a second or two to import; ``gtsctl design`` needs neither.  Without a
    recognised subcommand (``--help``, a typo) every subcommand is registered.
    """
    parser = _Parser(prog="gtsctl", description="Geared transmission system toolkit (backlash and friction).")
    from gtsctl import __version__

    parser.add_argument("--version", action="version", version=f"gtsctl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    wanted = _command_module(argv)
    for name in SUBCOMMANDS if wanted is None else (wanted,):
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:  # a subcommand not built yet
            if exc.name == f"{__name__}.{name}":
                continue
            raise
        module.add_parser(sub)
    return parser


_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)
"""A token that is a negative number or a list starting with one (``-1,0,0,0``, ``-1e-6``, ``-2+1j``)."""


def _value_options(parser: argparse.ArgumentParser) -> set[str]:
    """Option strings of ``parser`` that take exactly one value (``nargs`` None, e.g. ``--x0``)."""
    return {opt for action in parser._actions if action.option_strings and action.nargs is None
            for opt in action.option_strings}


def _list_options(parser: argparse.ArgumentParser) -> set[str]:
    """Option strings of ``parser`` that take one or more values (``nargs='+'``, e.g. ``--poles``)."""
    return {opt for action in parser._actions if action.option_strings and action.nargs == "+"
            for opt in action.option_strings}


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def join_negative_values(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """Rewrite ``--opt -1,0`` as ``--opt=-1,0`` for options that take one value, and
    ``--poles -2+1j -2-1j -5 -5`` as ``--poles=-2+1j,-2-1j,-5,-5`` for list options.

    argparse reads a token starting with '-' as an option unless it is a plain negative
    number, so ``--x0 -1,0,0,0`` or ``--v-stick -1e-6`` fail with "expected one argument".
    The value options are taken from the parser (per subcommand), not hard-coded.
    """
    subs = _subparsers(parser)
    options = _value_options(parser)
    lists: set[str] = set()
    out: list[str] = []
    i = 0
    in_sub = False
    while i < len(argv):
        tok = argv[i]
        if tok == "--":
            out.extend(argv[i:])
            break
        if not in_sub and tok in subs:
            options = _value_options(subs[tok])
            lists = _list_options(subs[tok])
            in_sub = True
        if tok in lists:
            j = i + 1
            while j < len(argv) and (_NEGATIVE_VALUE.match(argv[j]) or not argv[j].startswith("-")):
                j += 1
            if j > i + 1:
                out.append(f"{tok}=" + ",".join(argv[i + 1:j]))
                i = j
                continue
        if tok in options and i + 1 < len(argv) and _NEGATIVE_VALUE.match(argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


_COMMAND = ["gtsctl"]
"""The running command's name, for the one-line interrupt message."""


def _raise_interrupt(signum, frame):
    """SIGINT/SIGTERM: while outputs are being written, unwind (KeyboardInterrupt: the writer
    removes its temporary files); otherwise say so and exit at once.

    Exiting at once matters inside the compiled event engine: a KeyboardInterrupt raised when
    the numba call returns and unwound through it crashed the process (SIGSEGV) here, and
    there is nothing to clean up before the outputs are written.
    """
    from gtsctl.cli._output import WRITING

    if WRITING[0] > 0 or _COMMAND[0] == "gtsctl reproduce":  # reproduce stages its outputs as it runs
        raise KeyboardInterrupt
    sys.stderr.write(f"{_COMMAND[0]}: interrupted\n")
    sys.stderr.flush()
    os._exit(EXIT_INTERRUPTED)


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises KeyboardInterrupt (like SIGINT) while the command runs; restored afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    previous_int = signal.signal(signal.SIGINT, _raise_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)


def main(argv: list[str] | None = None) -> int:
    """Run ``gtsctl`` with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    command = "gtsctl"
    quiet_config_warnings()  # matplotlib's two lines on an unusable MPLCONFIGDIR as one (issue 21)
    try:
        with _sigterm_as_interrupt():
            argv = list(sys.argv[1:] if argv is None else argv)
            parser = build_parser(argv)
            argv = join_negative_values(parser, argv)
            try:
                args = parser.parse_args(argv)
            except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
                return int(exc.code or 0)
            command = f"gtsctl {args.command}"
            _COMMAND[0] = command
            return _run(args, command)
    except KeyboardInterrupt:
        print(f"{command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader of stdout went away (``| head``): nothing to report to it; keep Python's
        # final flush of sys.stdout from raising again at exit
        with contextlib.suppress(OSError, ValueError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


def _run(args: argparse.Namespace, command: str) -> int:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            status = int(args.func(args) or 0)
        except GtsctlInputError as exc:  # warnings that led here are noise next to the error
            print(f"{command}: error: {exc}", file=sys.stderr)
            return 2
        except GtsctlNumericalError as exc:
            print(f"{command}: numerical failure: {exc}", file=sys.stderr)
            return 3
    seen = set()
    for w in caught:
        lines = str(w.message).strip().splitlines()
        text = lines[0] if lines else w.category.__name__
        if text not in seen:
            seen.add(text)
            print(f"{command}: warning: {text}", file=sys.stderr)
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

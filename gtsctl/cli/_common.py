"""Argument parsers shared by several subcommands (floats, vectors, parameter files)."""

from __future__ import annotations

import argparse
import json
import math
import sys

from pathlib import Path

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.params import GearboxParams, load_params

from ._output import check_output, save_figure_atomic

__all__ = ["finite_float", "positive_float", "positive_int", "points_int", "MAX_POINTS", "float_vector",
           "add_params_option", "params_from_args", "print_json", "plot_file", "save_figure",
           "writable_path"]

MAX_POINTS = 1_000_000
"""Largest number of output samples a command accepts (7 arrays of 8 MB each at most)."""


def finite_float(text: str) -> float:
    """argparse type: a finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite float > 0."""
    value = finite_float(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 2."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 2:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer >= 2")
    return value


def points_int(text: str) -> int:
    """argparse type: a number of output samples, an integer in [2, :data:`MAX_POINTS`]."""
    value = positive_int(text)
    if value > MAX_POINTS:
        raise argparse.ArgumentTypeError(f"{text!r} is too many points (at most {MAX_POINTS:_})")
    return value


def plot_file(text: str) -> str:
    """argparse type: a figure file name whose suffix matplotlib can write (no suffix: png)."""
    if not text:
        raise argparse.ArgumentTypeError("'' is not a file name")
    suffix = Path(text).suffix.lower().lstrip(".")
    if suffix:
        from matplotlib.figure import Figure

        formats = Figure().canvas.get_supported_filetypes()
        if suffix not in formats:
            raise argparse.ArgumentTypeError(
                f"{text!r}: format {suffix!r} is not supported (use one of {', '.join(sorted(formats))})")
    return text


def writable_path(path: str, option: str) -> Path:
    """Fail before a run if ``path`` cannot be written (see :func:`gtsctl.cli._output.check_output`)."""
    return check_output(path, option)


def save_figure(fig, path, option: str = "--plot", **kwargs) -> None:
    """``fig.savefig(path)``, atomically; a failure to write becomes a one-line :class:`GtsctlInputError`."""
    save_figure_atomic(fig, path, option, **kwargs)


def float_vector(n: int):
    """argparse type factory: ``n`` comma-separated finite floats, e.g. ``2,0.5,10,1``."""

    def parse(text: str) -> list[float]:
        parts = [s.strip() for s in text.split(",")]
        if len(parts) != n:
            raise argparse.ArgumentTypeError(f"{text!r} must be {n} comma-separated numbers")
        return [finite_float(s) for s in parts]

    return parse


def add_params_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--params FILE.toml`` (keys the file omits keep the Table 1 values)."""
    parser.add_argument("--params", metavar="FILE.toml", default=None,
                        help="gearbox parameters; keys the file omits keep the Table 1 values")


def params_from_args(args: argparse.Namespace) -> GearboxParams:
    """The parameters selected by ``--params`` (Table 1 without it)."""
    return load_params(args.params)


def print_json(obj) -> None:
    """Print one JSON object; a NaN/inf in it is numerical trouble (:class:`GtsctlNumericalError`)."""
    try:
        text = json.dumps(obj, allow_nan=False)
    except ValueError as exc:
        raise GtsctlNumericalError(f"result is not finite and cannot be printed as JSON: {exc}") from None
    sys.stdout.write(text + "\n")

"""Argument parsers shared by several subcommands (floats, vectors, parameter files)."""

from __future__ import annotations

import argparse
import json
import math
import sys

from ..errors import GtsctlInputError
from ..params import GearboxParams, load_params

__all__ = ["finite_float", "positive_float", "positive_int", "float_vector", "add_params_option",
           "params_from_args", "print_json"]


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
    """Print one JSON object; refuses NaN/inf (a non-finite number is a bug, not output)."""
    try:
        text = json.dumps(obj, allow_nan=False)
    except ValueError as exc:
        raise GtsctlInputError(f"result is not finite and cannot be printed as JSON: {exc}") from None
    sys.stdout.write(text + "\n")

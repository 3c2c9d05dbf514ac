"""Checks of the arguments of the public entry points: one place, one wording.

Numbers are Python or numpy scalars (``np.float32(0.01)``, ``np.int64(3)``); ``True`` and
``False`` are not numbers, nor are strings (``simulate(t_final='10')`` is refused, not
converted).  Each check raises :class:`~gtsctl.errors.GtsctlInputError` (a ``ValueError``)
whose message names the argument and the value.
"""

from __future__ import annotations

import math

import numpy as np

from gtsctl.errors import GtsctlInputError

__all__ = ["is_real_number", "real_scalar", "real_vector", "integer"]


def is_real_number(value) -> bool:
    """True for an int/float or numpy integer/floating scalar (not bool, not str, not complex)."""
    return (not isinstance(value, (bool, np.bool_))
            and isinstance(value, (int, float, np.integer, np.floating)))


def real_scalar(name: str, value, *, positive: bool = False, allow_inf: bool = False, unit: str = "") -> float:
    """``value`` as a float: a real number, finite (or +inf with ``allow_inf``), > 0 with ``positive``."""
    unit = f" {unit}" if unit else ""
    if not is_real_number(value):
        raise GtsctlInputError(f"{name} = {value!r} is not a number{unit and ' [' + unit.strip() + ']'}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond the float range
        raise GtsctlInputError(f"{name} = an integer of {len(str(abs(int(value))))} digits is beyond the "
                               f"float range") from None
    if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
        raise GtsctlInputError(f"{name} = {value!r} must be finite")
    if positive and not v > 0.0:
        raise GtsctlInputError(f"{name} = {value!r} must be > 0")
    return v


def real_vector(name: str, value, n: int) -> tuple[float, ...]:
    """``value`` as ``n`` finite floats: a flat sequence or 1-D array of real numbers."""
    if isinstance(value, (str, bytes)) or value is None:
        raise GtsctlInputError(f"{name} = {value!r} must be {n} numbers")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise GtsctlInputError(f"{name} = {value!r} must be {n} numbers") from None
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            if isinstance(v, (bool, np.bool_)):
                raise GtsctlInputError(f"{name}[{i}] = {v!r} is not a number")
    if arr.ndim != 1 or arr.size != n:
        raise GtsctlInputError(f"{name} = {value!r} must be {n} numbers (a flat sequence), "
                               f"not shape {arr.shape}")
    if arr.dtype == object:
        items = list(arr)
        if not all(is_real_number(v) for v in items):
            raise GtsctlInputError(f"{name} = {value!r} must be {n} numbers")
        return tuple(real_scalar(f"{name}[{i}]", v) for i, v in enumerate(items))
    if arr.dtype.kind not in "iuf":
        raise GtsctlInputError(f"{name} = {value!r} must be {n} real numbers (dtype {arr.dtype})")
    out = arr.astype(float)
    if not np.all(np.isfinite(out)):
        raise GtsctlInputError(f"{name} = {out.tolist()!r} must be finite")
    return tuple(float(v) for v in out)


def integer(name: str, value, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an int (Python or numpy integer, not bool) within [minimum, maximum]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise GtsctlInputError(f"{name} = {value!r} must be an integer")
    v = int(value)
    if minimum is not None and v < minimum:
        raise GtsctlInputError(f"{name} = {value!r} must be an integer >= {minimum}")
    if maximum is not None and v > maximum:
        raise GtsctlInputError(f"{name} = {value!r} must be an integer <= {maximum}")
    return v

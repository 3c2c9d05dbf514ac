"""Checks of the arguments of the public entry points: one place, one wording.

Longer than 500 lines: a numpydoc docstring with runnable examples for each check (the code is
under 250 lines).

Numbers are Python or numpy scalars (``np.float32(0.01)``, ``np.int64(3)``); ``True`` and
``False`` are not numbers, nor are strings (``simulate(t_final='10')`` is refused, not
converted).  A value of the wrong type raises :class:`~gtsctl.errors.GtsctlTypeError` (a
``TypeError`` and a :class:`~gtsctl.errors.GtsctlInputError`); a value of the right type
outside its range raises :class:`~gtsctl.errors.GtsctlInputError` (a ``ValueError``).  Each
message names the argument and the value (and, for a type error, the type it got).
"""

from __future__ import annotations

import math
from typing import Any, Iterable

import numpy as np

from gtsctl.errors import GtsctlInputError, GtsctlTypeError

__all__ = ["shown", "is_real_number", "real_scalar", "real_vector", "integer", "instance", "choice",
           "plant_friction", "output_times"]


def _got(value) -> str:
    return type(value).__name__


_SHOWN_ITEMS = 16
"""An array or sequence longer than this is shown by its first items and '...'."""


class _More:
    """Stands for the items left out of a long array or sequence (its repr is '...')."""

    def __repr__(self) -> str:
        return "..."


def _plain(value, depth: int = 0):
    """``value`` with numpy scalars as Python numbers and arrays as (short) lists."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        if value.ndim == 0:
            return _plain(value.item(), depth)
        if value.size > _SHOWN_ITEMS:  # the first items, flat
            return [_plain(v, 3) for v in value.ravel()[:_SHOWN_ITEMS].tolist()] + [_More()]
        return _plain(value.tolist(), depth)
    if isinstance(value, (list, tuple)) and depth < 3:
        items = [_plain(v, depth + 1) for v in value[:_SHOWN_ITEMS]] + ([_More()] if len(value) > _SHOWN_ITEMS else [])
        return tuple(items) if isinstance(value, tuple) else items
    return value


def shown(value, width: int = 100) -> str:
    """``value`` as a message shows it: its repr on one line, numpy numbers as plain numbers.

    ``np.float64(-1.0)`` is shown ``-1.0``, an array as a list (``[[-1.0, -1.0], [-1.0, -1.0]]``,
    not numpy's two-line ``array(...)``); at most ``width`` characters.

    Parameters
    ----------
    value : object
        Anything.
    width : int
        Longest text [characters]; a longer one is cut and ends with '...'.

    Returns
    -------
    str

    See Also
    --------
    real_scalar, real_vector : their messages show the value this way.

    Examples
    --------
    >>> import numpy as np
    >>> shown(np.float64(-1.0)), shown([np.array(1e300), np.int64(0)]), shown(np.full((2, 2), -1.0))
    ('-1.0', '[1e+300, 0]', '[[-1.0, -1.0], [-1.0, -1.0]]')
    """
    try:
        text = " ".join(repr(_plain(value)).split())
    except Exception:  # an object whose repr or conversion fails: its type
        text = f"<{_got(value)}>"
    return text if len(text) <= width else text[:width - 3] + "..."


def is_real_number(value) -> bool:
    """Whether ``value`` is a real number: an int/float or a numpy integer/floating scalar.

    Parameters
    ----------
    value : object
        Anything.

    Returns
    -------
    bool
        False for bool, str, complex and None.

    See Also
    --------
    real_scalar : the check that raises.

    Examples
    --------
    >>> import numpy as np
    >>> is_real_number(np.float32(0.5)), is_real_number(True), is_real_number("1")
    (True, False, False)
    """
    return (not isinstance(value, (bool, np.bool_))
            and isinstance(value, (int, float, np.integer, np.floating)))


def real_scalar(name: str, value, *, positive: bool = False, allow_inf: bool = False, unit: str = "") -> float:
    """``value`` as a float: a real number, finite (or +inf with ``allow_inf``), > 0 with ``positive``.

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : object
        The value to check.
    positive : bool
        Require ``value > 0``.
    allow_inf : bool
        Accept ``+inf`` (e.g. "no torque limit").
    unit : str
        Unit shown in the message (e.g. ``'s'``).

    Returns
    -------
    float

    Raises
    ------
    GtsctlTypeError
        Not a real number (bool, str, None, complex, ...).
    GtsctlInputError
        NaN, infinite, beyond the float range, or not > 0 with ``positive``.

    See Also
    --------
    real_vector, integer

    Examples
    --------
    >>> real_scalar("t_final", 10)
    10.0
    >>> real_scalar("t_final", "10")
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlTypeError: t_final = '10' is not a number (got str)
    """
    unit = f" [{unit.strip()}]" if unit.strip() else ""
    if not is_real_number(value):
        raise GtsctlTypeError(f"{name} = {shown(value)} is not a number{unit} (got {_got(value)})")
    try:
        v = float(value)
    except OverflowError:  # an int beyond the float range
        raise GtsctlInputError(f"{name} = an integer of {len(str(abs(int(value))))} digits is beyond the "
                               f"float range") from None
    if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
        raise GtsctlInputError(f"{name} = {shown(value)} must be finite")
    if positive and not v > 0.0:
        raise GtsctlInputError(f"{name} = {shown(value)} must be > 0")
    return v


def real_vector(name: str, value, n: int) -> tuple[float, ...]:
    """``value`` as ``n`` finite floats: a flat sequence or 1-D array of real numbers.

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : sequence or ndarray
        The values to check.
    n : int
        Required length.

    Returns
    -------
    tuple of float

    Raises
    ------
    GtsctlTypeError
        A string, None, a non-sequence, or an element that is not a real number.
    GtsctlInputError
        Wrong length or shape, or a non-finite element.

    See Also
    --------
    real_scalar

    Examples
    --------
    >>> real_vector("x0", [2, 0.5, 10, 1], 4)
    (2.0, 0.5, 10.0, 1.0)
    """
    if isinstance(value, (str, bytes)) or value is None or not hasattr(value, "__len__") and np.ndim(value) == 0:
        raise GtsctlTypeError(f"{name} = {shown(value)} must be {n} numbers (got {_got(value)})")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise GtsctlInputError(f"{name} = {shown(value)} must be {n} numbers") from None
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            if isinstance(v, (bool, np.bool_)):
                raise GtsctlTypeError(f"{name}[{i}] = {shown(v)} is not a number (got bool)")
    if arr.ndim != 1 or arr.size != n:
        raise GtsctlInputError(f"{name} = {shown(value)} must be {n} numbers (a flat sequence), "
                               f"not shape {arr.shape}")
    if arr.dtype == object:
        items = list(arr)
        for i, v in enumerate(items):
            if not is_real_number(v):
                raise GtsctlTypeError(f"{name}[{i}] = {shown(v)} is not a number (got {_got(v)})")
        return tuple(real_scalar(f"{name}[{i}]", v) for i, v in enumerate(items))
    if arr.dtype.kind not in "iuf":
        raise GtsctlTypeError(f"{name} = {shown(value)} must be {n} real numbers (dtype {arr.dtype})")
    out = arr.astype(float)
    if not np.all(np.isfinite(out)):
        raise GtsctlInputError(f"{name} = {shown(out)} must be finite")
    return tuple(float(v) for v in out)


def integer(name: str, value, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an int (Python or numpy integer, not bool) within [minimum, maximum].

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : object
        The value to check.
    minimum, maximum : int, optional
        Inclusive bounds.

    Returns
    -------
    int

    Raises
    ------
    GtsctlTypeError
        Not an integer (a float such as ``11.0``, a bool, a string).
    GtsctlInputError
        Outside the bounds.

    See Also
    --------
    real_scalar

    Examples
    --------
    >>> import numpy as np
    >>> integer("points", np.int64(11), minimum=2)
    11
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise GtsctlTypeError(f"{name} = {shown(value)} must be an integer (got {_got(value)})")
    v = int(value)
    if minimum is not None and v < minimum:
        raise GtsctlInputError(f"{name} = {shown(value)} must be an integer >= {minimum}")
    if maximum is not None and v > maximum:
        raise GtsctlInputError(f"{name} = {shown(value)} must be an integer <= {maximum}")
    return v


def instance(name: str, value, cls: type | tuple[type, ...], *, allow_none: bool = False) -> Any:
    """``value`` itself when it is an instance of ``cls`` (or None with ``allow_none``).

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : object
        The value to check.
    cls : type or tuple of type
        Accepted class(es).
    allow_none : bool
        Accept ``None`` too.

    Returns
    -------
    object
        ``value``, unchanged.

    Raises
    ------
    GtsctlTypeError
        ``value`` is not an instance of ``cls``.

    See Also
    --------
    choice

    Examples
    --------
    >>> from gtsctl.params import TABLE1, GearboxParams
    >>> instance("params", TABLE1, GearboxParams) is TABLE1
    True
    >>> instance("params", 3, GearboxParams)
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlTypeError: params = 3 must be a GearboxParams (got int)
    """
    if (allow_none and value is None) or isinstance(value, cls):
        return value
    names = " or ".join(c.__name__ for c in (cls if isinstance(cls, tuple) else (cls,)))
    names += " or None" if allow_none else ""
    raise GtsctlTypeError(f"{name} = {_short(value)} must be a {names} (got {_got(value)})")


def choice(name: str, value, options: Iterable[str]) -> str:
    """``value`` when it is one of the strings ``options``.

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : object
        The value to check.
    options : iterable of str
        The accepted names.

    Returns
    -------
    str
        ``value``, unchanged.

    Raises
    ------
    GtsctlTypeError
        ``value`` is not a string.
    GtsctlInputError
        ``value`` is a string but not one of ``options``.

    See Also
    --------
    instance

    Examples
    --------
    >>> choice("plant", "smooth", ("smooth", "hybrid4", "physical"))
    'smooth'
    >>> choice("plant", "rigid", ("smooth", "hybrid4", "physical"))
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: plant = 'rigid'; choose one of smooth, hybrid4, physical
    """
    options = tuple(options)
    if not isinstance(value, str):
        raise GtsctlTypeError(f"{name} = {_short(value)} must be a string, one of {', '.join(options)} "
                              f"(got {_got(value)})")
    if value not in options:
        raise GtsctlInputError(f"{name} = {shown(value)}; choose one of {', '.join(options)}")
    return value


def plant_friction(plant: str, friction: str) -> str:
    """``friction`` when the ``plant`` can have it: any model on 'physical', the built-in two lines elsewhere.

    The smooth and hybrid4 models have the two-line friction of eq. 7 built in; they accept
    'viscous' (the default name, which then means nothing) and 'two-line'.  Check both names
    with :func:`choice` first.

    Parameters
    ----------
    plant : str
        Plant name ('smooth', 'hybrid4', 'physical').
    friction : str
        Friction name ('viscous', 'stribeck', 'two-line').

    Returns
    -------
    str
        ``friction``, unchanged.

    Raises
    ------
    GtsctlInputError
        Another friction on a plant other than 'physical'.

    See Also
    --------
    choice

    Examples
    --------
    >>> plant_friction("physical", "stribeck")
    'stribeck'
    >>> plant_friction("smooth", "stribeck")
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: friction = 'stribeck' applies to the physical plant only; the smooth model has the two-line friction of eq. 7
    """
    if plant != "physical" and friction not in ("viscous", "two-line"):
        raise GtsctlInputError(f"friction = {friction!r} applies to the physical plant only; "
                               f"the {plant} model has the two-line friction of eq. 7")
    return friction


def output_times(t_eval, t_final: float | None, *, default: int = 1001, start: str = "zero") -> np.ndarray:
    """The output times of a run from ``t_eval``: None, a number of times, or the times themselves.

    One keyword for the time grid at every entry point (``docs/vocabulary.md``; scipy's and
    python-control's ``t_eval``).

    Parameters
    ----------
    t_eval : None, int or array_like
        None: ``default`` times evenly spaced on [0, t_final]; an integer n >= 2: n such times;
        a sequence: those times [s], strictly increasing and finite.
    t_final : float or None
        End of the run [s] (checked by the caller); None: the sequence ends the run.
    default : int
        The number of times for ``t_eval=None``.
    start : {'zero', 'any'}
        'zero': the times lie in [0, t_final] (the run starts at t = 0); 'any': the run starts
        at ``t_eval[0]`` (the fast path), and only ``t_eval[-1] <= t_final`` is asked.

    Returns
    -------
    ndarray
        A new float array of at least 2 times.

    Raises
    ------
    GtsctlTypeError
        Not a number of times nor a sequence of numbers (``t_eval='0:10'``, ``t_eval=10.0``).
    GtsctlInputError
        Fewer than 2 times, a non-finite or decreasing time, or a time outside the run.

    See Also
    --------
    integer

    Examples
    --------
    >>> output_times(None, 10.0, default=3).tolist(), output_times(5, 1.0).tolist()
    ([0.0, 5.0, 10.0], [0.0, 0.25, 0.5, 0.75, 1.0])
    >>> output_times([0.0, 2.0, 1.0], 10.0)
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: t_eval = [0.0, 2.0, 1.0] must be strictly increasing times [s]
    """
    if t_eval is None or (is_real_number(t_eval) and isinstance(t_eval, (int, np.integer))):
        n = default if t_eval is None else integer("t_eval", t_eval, minimum=2)
        if t_final is None:
            raise GtsctlInputError(f"t_eval = {t_eval!r} (a number of times) needs a t_final")
        return np.linspace(0.0, float(t_final), n)
    if isinstance(t_eval, (str, bytes)) or np.ndim(t_eval) != 1 or np.asarray(t_eval).dtype.kind not in "iuf":
        raise GtsctlTypeError(f"t_eval = {_short(t_eval)} must be a number of output times or the times in seconds "
                              f"(got {_got(t_eval)})")
    arr = np.array(t_eval, dtype=float)
    if arr.size < 2:
        raise GtsctlInputError(f"t_eval = {shown(t_eval)}: give at least 2 output times")
    if not np.isfinite(arr).all():
        raise GtsctlInputError(f"t_eval = {shown(t_eval)} contains a non-finite time")
    if not (arr[1:] > arr[:-1]).all():
        raise GtsctlInputError(f"t_eval = {shown(t_eval)} must be strictly increasing times [s]")
    if (start == "zero" and arr[0] < 0.0) or (t_final is not None and arr[-1] > t_final):
        lo = "0" if start == "zero" else "t_eval[0]"
        raise GtsctlInputError(f"t_eval = {shown(t_eval)} must lie in [{lo}, t_final = {t_final!r}] s")
    return arr


def _short(value) -> str:
    """``repr(value)`` cut to one short line (an object's repr can be many lines)."""
    return shown(value, 60)


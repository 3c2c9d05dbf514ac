"""Gearbox parameters: one frozen dataclass, the paper's Table 1 preset, TOML I/O.

Every parameter carries its unit in :class:`GearboxParams`.  Defaults live here and
nowhere else: plants, controllers and the CLI all start from :data:`TABLE1`.

The Stribeck values (``F_c, F_s, F_v, v_s``) are not printed in Table 1.  We use the
unique Stribeck curve whose tangent at v = 0+ is the paper's line d1 (a1, b1) and
whose high-speed asymptote is the line d2 (a2, b2); see ``docs/errata.md``, E2.
"""

from __future__ import annotations

import codecs
import dataclasses
import math
import os
import stat
import tomllib
from pathlib import Path
from typing import Any, Mapping, NamedTuple

import numpy as np

from gtsctl.errors import GtsctlInputError, GtsctlTypeError
from gtsctl.models.dynamics import rigid_pair_inertia
from gtsctl.models.friction import stribeck_curve, stribeck_curve_d1, switching_speed, two_line_friction

__all__ = ["GearboxParams", "ParamVector", "TABLE1", "PRESETS", "load_params",
           "TwoLineFriction", "two_line_from_stribeck", "PAPER_TWO_LINE"]


class ParamVector(NamedTuple):
    """The parameters as a plain tuple of floats, in :data:`FIELDS` order.

    This is what the equation kernels in :mod:`gtsctl.models.dynamics` read: a NamedTuple
    of floats is understood both by Python and by numba (the compiled fast path).

    Attributes
    ----------
    J_m, J_l, k_g, c_m, c_l, k_r, k_l, alpha_r, alpha_l, rho, a1, b1, a2, b2, F_c, F_s, F_v, v_s : float
        The fields of :class:`GearboxParams`, same units.

    See Also
    --------
    GearboxParams.vector : builds it.

    Examples
    --------
    >>> v = TABLE1.vector()
    >>> v.J_m, v.k_g, len(v)                 # Table 1: J_m = 0.01 kg m^2, k_g = 5; 18 fields
    (0.01, 5.0, 18)
    """

    J_m: float
    J_l: float
    k_g: float
    c_m: float
    c_l: float
    k_r: float
    k_l: float
    alpha_r: float
    alpha_l: float
    rho: float
    a1: float
    b1: float
    a2: float
    b2: float
    F_c: float
    F_s: float
    F_v: float
    v_s: float


FIELDS: tuple[str, ...] = ParamVector._fields

# field -> (rule, description with unit).  Rules: 'pos' > 0, 'nonneg' >= 0, 'any' finite.
_RULES: dict[str, tuple[str, str]] = {
    "J_m": ("pos", "motor inertia [kg m^2]"),
    "J_l": ("pos", "load inertia [kg m^2]"),
    "k_g": ("pos", "gear ratio, motor angle per load angle [-]"),
    "c_m": ("nonneg", "motor viscous friction [N m s/rad]"),
    "c_l": ("nonneg", "load viscous friction [N m s/rad]"),
    "k_r": ("pos", "right-flank stiffness of the dead zone [N m/rad]"),
    "k_l": ("pos", "left-flank stiffness of the dead zone [N m/rad]"),
    "alpha_r": ("nonneg", "right half-gap of the backlash [rad]"),
    "alpha_l": ("nonneg", "left half-gap of the backlash [rad]"),
    "rho": ("pos", "soft degree of the smooth dead zone, eq. 12 [1/(N m)]"),
    "a1": ("any", "intercept of friction line d1, eq. 4 [N m]"),
    "b1": ("any", "slope of friction line d1, eq. 4 [N m s/rad]"),
    "a2": ("any", "intercept of friction line d2, eq. 5 [N m]"),
    "b2": ("any", "slope of friction line d2, eq. 5 [N m s/rad]"),
    "F_c": ("nonneg", "Coulomb friction torque, eq. 3 [N m]"),
    "F_s": ("nonneg", "static (breakaway) friction torque, eq. 3 [N m]"),
    "F_v": ("nonneg", "viscous friction coefficient, eq. 3 [N m s/rad]"),
    "v_s": ("pos", "Stribeck velocity, eq. 3 [rad/s]"),
}
_RANGE_TEXT = {"pos": "> 0", "nonneg": ">= 0", "any": "finite"}


@dataclasses.dataclass(frozen=True)
class GearboxParams:
    """Parameters of the geared transmission system (motor, gearbox, load).

    Attributes
    ----------
    J_m, J_l : float
        Motor and load inertia [kg m^2].
    k_g : float
        Gear ratio [-]; ``q = theta_m - k_g * theta_l`` is the backlash angle.
    c_m, c_l : float
        Motor and load viscous friction [N m s/rad].
    k_r, k_l : float
        Right and left flank stiffness of the dead zone, eq. 2 [N m/rad].
    alpha_r, alpha_l : float
        Right and left half-gaps, eq. 2 [rad]; the gap is ``-alpha_l <= q <= alpha_r``.
    rho : float
        Soft degree of the smooth dead zone Ts, eq. 12 [1/(N m)].
    a1, b1, a2, b2 : float
        Two-line friction model, eqs. 4-7: ``a_i`` [N m], ``b_i`` [N m s/rad].
    F_c, F_s, F_v, v_s : float
        Stribeck friction, eq. 3: Coulomb and static torque [N m], viscous
        coefficient [N m s/rad] and Stribeck velocity [rad/s].

    Raises
    ------
    GtsctlInputError
        On construction, for any value outside its range (the message names the
        field and the allowed range).

    See Also
    --------
    load_params : the same from a TOML file; TABLE1 : the paper's values.

    Examples
    --------
    >>> p = GearboxParams(J_l=0.8)          # Table 1 with a heavier load
    >>> p.J_l, round(p.J_reflected, 4)      # J_m + J_l/k_g^2 = 0.01 + 0.8/25
    (0.8, 0.042)
    >>> round(p.v_sw, 5)                    # eq. 6: (1.5 - 0.5567)/(0.1 + 2.2)
    0.41013
    """

    J_m: float = 0.01
    J_l: float = 0.5
    k_g: float = 5.0
    c_m: float = 0.1
    c_l: float = 0.12
    k_r: float = 0.3
    k_l: float = 0.2
    alpha_r: float = 0.001
    alpha_l: float = 0.002
    rho: float = 20.0
    a1: float = 1.5
    b1: float = -2.2
    a2: float = 0.5567
    b2: float = 0.1
    F_c: float = 0.5567
    F_s: float = 1.5
    F_v: float = 0.1
    v_s: float = (1.5 - 0.5567) / (0.1 - -2.2)

    def __post_init__(self) -> None:
        for name in FIELDS:
            object.__setattr__(self, name, _check_field(name, getattr(self, name)))
        if not self.v_sw > 0.0 or not math.isfinite(self.v_sw):
            raise GtsctlInputError(
                f"a1={self.a1!r}, b1={self.b1!r}, a2={self.a2!r}, b2={self.b2!r} give "
                f"v_sw = (a1 - a2)/(b2 - b1) = {self.v_sw!r}: eq. 6 needs a finite v_sw > 0 [rad/s]"
            )

    # -- derived quantities -------------------------------------------------------
    @property
    def v_sw(self) -> float:
        """Switching speed of the two-line friction model, eq. 6 [rad/s]."""
        if self.b2 == self.b1:
            return math.inf
        return switching_speed(self.a1, self.b1, self.a2, self.b2)

    @property
    def J_reflected(self) -> float:
        """Inertia seen by the motor in contact, J_m + J_l/k_g^2 [kg m^2] (erratum E4)."""
        return rigid_pair_inertia(self)

    # -- conversions --------------------------------------------------------------
    def _repr_html_(self) -> str:
        from gtsctl.reprs import html_summary

        rows = {f"{name} [{_RULES[name][1].rsplit('[', 1)[-1].rstrip(']')}]": f"{getattr(self, name):.6g}" for name in FIELDS}
        rows["v_sw [rad/s] (eq. 6)"] = f"{self.v_sw:.6g}"
        return html_summary("Gearbox parameters", rows)

    def vector(self) -> ParamVector:
        """The parameters as a :class:`ParamVector` (for the equation kernels)."""
        return ParamVector(*(getattr(self, n) for n in FIELDS))

    def to_dict(self) -> dict[str, float]:
        """The python-control ``params`` dict (field name -> float)."""
        return {n: getattr(self, n) for n in FIELDS}

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], base: "GearboxParams | None" = None) -> "GearboxParams":
        """Build from a mapping; omitted keys keep the values of ``base`` (Table 1).

        Raises
        ------
        GtsctlInputError
            For an unknown key or a bad value.
        """
        base = TABLE1 if base is None else base
        if not isinstance(values, Mapping):
            raise GtsctlTypeError(f"values = {values!r:.60} must be a mapping of field names to numbers "
                                  f"(got {type(values).__name__})")
        if not isinstance(base, GearboxParams):
            raise GtsctlTypeError(f"base = {base!r:.60} must be a GearboxParams (got {type(base).__name__})")
        unknown = sorted(set(values) - set(FIELDS))
        if unknown:
            raise GtsctlInputError(
                f"unknown gearbox parameter {unknown[0]!r}; known keys: {', '.join(FIELDS)}"
            )
        return dataclasses.replace(base, **dict(values))

    def replace(self, **changes: float) -> "GearboxParams":
        """A copy with some fields changed (validated like the constructor)."""
        return self.from_dict(changes, base=self)


def _check_field(name: str, value: Any) -> float:
    rule, desc = _RULES[name]
    # numpy scalars (np.float32(0.01), np.int64(1)) are numbers; bools (also np.bool_) are not
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise GtsctlTypeError(f"{name} = {value!r} is not a number: {desc} must be {_RANGE_TEXT[rule]}")
    try:
        value = float(value)
    except OverflowError:  # an int beyond the float range, e.g. 10**400
        digits = len(str(abs(int(value))))
        raise GtsctlInputError(f"{name} = an integer of {digits} digits is out of range: {desc} must be "
                               f"{_RANGE_TEXT[rule]} and below 1.8e308") from None
    ok = math.isfinite(value) and (
        rule == "any" or (rule == "pos" and value > 0.0) or (rule == "nonneg" and value >= 0.0)
    )
    if not ok:
        raise GtsctlInputError(f"{name} = {value!r} is out of range: {desc} must be {_RANGE_TEXT[rule]}")
    return value


TABLE1 = GearboxParams()
"""Table 1 of the paper (plus the Stribeck values of erratum E2). The default."""

PRESETS: dict[str, GearboxParams] = {"table1": TABLE1}
"""Named parameter sets."""


def load_params(path: str | Path | None = None, preset: str = "table1") -> GearboxParams:
    """Load parameters from a TOML file; keys the file omits keep the preset's value.

    Parameters
    ----------
    path : str or Path, optional
        A TOML file with top-level keys among :data:`FIELDS`. ``None`` returns the preset.
    preset : str
        Name of the base preset in :data:`PRESETS`.

    Returns
    -------
    GearboxParams
        The preset with the file's values (units as in :class:`GearboxParams`).

    Raises
    ------
    GtsctlTypeError
        ``path`` is not a path or ``preset`` not a string.
    GtsctlInputError
        Unknown preset, empty path, unreadable or non-UTF-8 file, TOML syntax error, unknown key or bad value.

    See Also
    --------
    GearboxParams.from_dict : the same from a mapping.
    GearboxParams.replace : change fields in Python.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "heavy_load.toml"
    >>> _ = path.write_text("J_l = 0.6\\n")
    >>> p = load_params(path)
    >>> p.J_l, p.J_m == TABLE1.J_m        # the file's value; the others stay Table 1's
    (0.6, True)
    >>> load_params() is TABLE1
    True
    """
    if not isinstance(preset, str):
        raise GtsctlTypeError(f"preset = {preset!r:.60} must be a preset name, one of {', '.join(PRESETS)} "
                              f"(got {type(preset).__name__})")
    if preset not in PRESETS:
        raise GtsctlInputError(f"unknown preset {preset!r}; known: {', '.join(PRESETS)}")
    if path is not None and not isinstance(path, (str, os.PathLike)):
        raise GtsctlTypeError(f"path = {path!r:.60} must be a file path (got {type(path).__name__})")
    base = PRESETS[preset]
    if path is None:
        return base
    if str(path) == "":
        raise GtsctlInputError("parameter file '' is an empty path")
    path = Path(path)
    text = read_param_file(path)
    try:
        values = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise GtsctlInputError(f"TOML syntax error in {str(path)!r}: {str(exc).splitlines()[0]}") from None
    return GearboxParams.from_dict(values, base=base)


MAX_PARAM_FILE_BYTES = 1 << 20
"""Largest parameter file or sweep spec read [bytes] (1 MiB; Table 1 as TOML is ~300 bytes)."""


def read_param_file(path: Path, what: str = "parameter file") -> str:
    """The text of a small input file: a regular file of at most :data:`MAX_PARAM_FILE_BYTES`, UTF-8.

    A FIFO would block the read and ``/dev/zero`` never ends, so only regular files are
    opened (checked with ``stat`` first, and again on the open file).  A UTF-8 byte-order
    mark, as some Windows editors write, is skipped.  ``what`` names the file's role in the
    messages (``'parameter file'``, ``'sweep spec'``): every small input file is read here.
    """
    name = str(path)
    try:
        st = path.stat()
    except OSError as exc:
        raise GtsctlInputError(f"cannot read {what} {name!r}: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise GtsctlInputError(f"{what} {name!r} is a folder, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise GtsctlInputError(f"{what} {name!r} is not a regular file "
                               f"({_file_kind(st.st_mode)}): give a .toml file")
    if st.st_size > MAX_PARAM_FILE_BYTES:
        raise GtsctlInputError(f"{what} {name!r} is {st.st_size} bytes, more than the "
                               f"{MAX_PARAM_FILE_BYTES} a {what} may have")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):  # swapped since the stat above
                raise GtsctlInputError(f"{what} {name!r} is not a regular file")
            data = fh.read(MAX_PARAM_FILE_BYTES + 1)
    except OSError as exc:
        raise GtsctlInputError(f"cannot read {what} {name!r}: {exc.strerror}") from None
    if len(data) > MAX_PARAM_FILE_BYTES:
        raise GtsctlInputError(f"{what} {name!r} is more than {MAX_PARAM_FILE_BYTES} bytes")
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        hint = " (UTF-16, by its byte-order mark: save it as UTF-8)" if data[:2] in (codecs.BOM_UTF16_LE,
                                                                                   codecs.BOM_UTF16_BE) else ""
        raise GtsctlInputError(f"{what} {name!r} is not UTF-8 text (byte {exc.start}){hint}") from None


def _file_kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


# --------------------------------------------------------------------------------------
# the two lines of eqs. 4-6 fitted to a Stribeck curve
# --------------------------------------------------------------------------------------
class TwoLineFriction(NamedTuple):
    """The lines d1 (a1 + b1 v) and d2 (a2 + b2 v) of eqs. 4-5, for v > 0; odd for v < 0.

    Attributes
    ----------
    a1, a2 : float
        Intercepts of d1 and d2 [N m].
    b1, b2 : float
        Slopes of d1 and d2 [N m s/rad].

    See Also
    --------
    two_line_from_stribeck : the lines fitted to a Stribeck curve.
    gtsctl.models.friction.two_line_friction : the kernel it calls.

    Examples
    --------
    >>> round(PAPER_TWO_LINE.v_sw, 5)        # eq. 6: (1.5 - 0.5567)/(0.1 + 2.2) [rad/s]
    0.41013
    >>> round(float(PAPER_TWO_LINE(1.0)), 4) # beyond v_sw, line d2: 0.5567 + 0.1 * 1 [N m]
    0.6567
    """

    a1: float
    b1: float
    a2: float
    b2: float

    @property
    def v_sw(self) -> float:
        """Speed where the lines meet, eq. 6 [rad/s]."""
        return switching_speed(self.a1, self.b1, self.a2, self.b2)

    def __call__(self, v):
        """Friction torque at speed ``v`` [N m]."""
        return two_line_friction(v, *self)


PAPER_TWO_LINE = TwoLineFriction(a1=1.5, b1=-2.2, a2=0.5567, b2=0.1)
"""The (a1, b1, a2, b2) of Table 1; v_sw = 0.9433/2.3 = 0.41013 rad/s (erratum E5)."""


def two_line_from_stribeck(F_c: float, F_s: float, F_v: float, v_s: float, v_max: float) -> TwoLineFriction:
    """Tangent lines of the Stribeck curve at v = 0+ and at v = v_max (eqs. 4-6).

    d1 touches the curve at (0+, F_s): a1 = F_s, b1 = F_v - (F_s - F_c)/v_s.
    d2 touches it at v_max: b2 = curve'(v_max), a2 = curve(v_max) - b2 v_max.

    Parameters
    ----------
    F_c, F_s : float
        Coulomb and static friction torque [N m].
    F_v : float
        Viscous coefficient [N m s/rad].
    v_s : float
        Stribeck velocity [rad/s].
    v_max : float
        Speed where d2 touches the curve [rad/s], > 0.

    Returns
    -------
    TwoLineFriction

    Raises
    ------
    GtsctlInputError
        If ``v_max`` is not a finite positive speed, or the lines do not meet at a
        positive speed (no Stribeck dip: F_s <= F_c).

    See Also
    --------
    TwoLineFriction, gtsctl.models.friction.stribeck_curve

    Examples
    --------
    >>> p = TABLE1
    >>> lines = two_line_from_stribeck(p.F_c, p.F_s, p.F_v, p.v_s, v_max=10 * p.v_s)
    >>> lines.a1, lines.b1                   # d1 is Table 1's line exactly (erratum E2)
    (1.5, -2.2)
    >>> round(lines.a2, 3), round(lines.b2, 3)   # d2 within 5e-4 of Table 1's (0.5567, 0.1)
    (0.557, 0.1)
    """
    if not (math.isfinite(v_max) and v_max > 0.0):
        raise GtsctlInputError(f"v_max = {v_max!r} must be a finite speed > 0 [rad/s]")
    a1 = float(F_s)
    b1 = float(stribeck_curve_d1(0.0, F_c, F_s, F_v, v_s))
    b2 = float(stribeck_curve_d1(v_max, F_c, F_s, F_v, v_s))
    a2 = float(stribeck_curve(v_max, F_c, F_s, F_v, v_s)) - b2 * v_max
    lines = TwoLineFriction(a1, b1, a2, b2)
    if not (b2 > b1 and a1 > a2):
        raise GtsctlInputError(
            f"F_s = {F_s!r}, F_c = {F_c!r}: the tangents at 0+ and v_max meet at v_sw = {lines.v_sw!r}; "
            "a two-line model needs F_s > F_c (a Stribeck dip)"
        )
    return lines

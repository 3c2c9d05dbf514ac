"""The sweep specification: a TOML file (or a dict) read into a validated :class:`SweepSpec`.

Longer than 500 lines: the numpydoc sections and examples of its public names (the code
is under 410 lines).

A spec names the study, the parameters (grids or seeded distributions) and the metrics::

    [study]
    kind = "closed-loop"          # or "limit-cycle"
    plant = "hybrid4"             # closed-loop: smooth | hybrid4 | physical
    design = "nominal"            # the controller is designed on [base]; "matched": on each point's plant

    [parameters]
    gap = { linspace = [0.0005, 0.01, 20] }                            # alpha_r = alpha_l [rad]
    J_l_error = { distribution = "uniform", low = -0.2, high = 0.2 }   # plant J_l = base J_l (1 + e)

    [sampling]
    seed = 1
    samples = 25                  # draws per grid point

    metrics = ...                 # (inside [study]) the columns to record; default: all of the study's

Points are the Cartesian product of the grids (in the order given) times ``samples`` draws
of the distributions.  All draws come from one ``numpy.random.default_rng(seed)``, one
parameter after the other in the order given, so a spec and its seed fix every value.

Every error is a :class:`~gtsctl.errors.GtsctlInputError` of one line that names the key
(``parameters.J_l.low``, ``sampling.seed``, ...).  Parameter ranges are those of
:class:`~gtsctl.params.GearboxParams` (the spec is checked by building parameter sets from it).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.params import FIELDS, TABLE1, GearboxParams, read_param_file
# private: spec.py and options.py are one TOML parser, split in two files for length; these are its own helpers
from gtsctl.sweep.options import (EXTRA_PARAMETERS, METRICS, STUDIES, STUDY_KEYS, _err, _metrics, _number,
                                  _study_options, _unknown)

__all__ = ["SweepSpec", "Parameter", "load_spec", "parse_spec", "apply_parameters", "first_difference", "STUDIES", "METRICS", "MAX_POINTS_TOTAL"]

_TOP_KEYS = ("study", "base", "parameters", "sampling", "plot")
MAX_POINTS_TOTAL = 10_000_000
"""Largest sweep accepted (the point table of 10^7 points and a few parameters is ~0.5 GB)."""
SEED_MAX = 2**63 - 1

_DISTRIBUTIONS = {"uniform": ("low", "high"), "loguniform": ("low", "high"), "normal": ("mean", "std", "low", "high")}


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One swept parameter: a grid of values, or a distribution.

    ``kind`` is ``'grid'`` (``values``) or one of ``uniform``, ``loguniform``, ``normal``
    (``args``: low/high, or mean/std with optional truncation low/high).

    Attributes
    ----------
    name : str
        A GearboxParams field, ``gap``, ``stiffness``, ``<field>_error``, ``r`` or a gain.
    kind : {'grid', 'uniform', 'loguniform', 'normal'}
    values : tuple of float
        The grid.
    args : tuple of float
        The distribution's arguments.

    See Also
    --------
    SweepSpec : holds them.

    Examples
    --------
    >>> spec = parse_spec({"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...                    "parameters": {"J_l_error": [-0.1, 0.1]}})
    >>> spec.parameters[0]
    Parameter(name='J_l_error', kind='grid', values=(-0.1, 0.1), args=())
    """

    name: str
    kind: str
    values: tuple = ()
    args: tuple = ()

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` draws (a distribution) from ``rng``."""
        if self.kind == "uniform":
            return rng.uniform(self.args[0], self.args[1], n)
        if self.kind == "loguniform":
            return np.exp(rng.uniform(math.log(self.args[0]), math.log(self.args[1]), n))
        mean, std, lo, hi = self.args
        if std == 0.0:
            return np.full(n, mean)
        if lo == -math.inf and hi == math.inf:
            return rng.normal(mean, std, n)
        from scipy.stats import truncnorm

        return truncnorm.rvs((lo - mean) / std, (hi - mean) / std, loc=mean, scale=std, size=n, random_state=rng)


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the study options, the base parameters, the parameters and the metrics.

    Use :func:`load_spec` (a TOML file) or :func:`parse_spec` (a dict); :meth:`points` gives
    the value of every parameter at every point, :attr:`digest` identifies the spec
    (everything but ``[plot]``) for ``--resume``.

    Attributes
    ----------
    study : dict
        Study options with their defaults filled in.
    base : GearboxParams
        Parameters no point changes.
    parameters : tuple of Parameter
    seed : int or None
        Seed of the sampled parameters.
    samples : int
        Draws per grid point.
    metrics : tuple of str
        Columns computed per point.
    plot : dict
        The ``[plot]`` table.

    See Also
    --------
    load_spec, parse_spec : build it.
    gtsctl.sweep.run.run_sweep : runs it.

    Examples
    --------
    >>> spec = parse_spec({"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...                    "parameters": {"J_l_error": [-0.1, 0.1]}})
    >>> spec.study["plant"], spec.samples, spec.points()["J_l_error"].tolist()
    ('smooth', 1, [-0.1, 0.1])
    """

    study: dict
    base: GearboxParams
    parameters: tuple
    seed: int | None
    samples: int
    metrics: tuple
    plot: dict

    @property
    def kind(self) -> str:
        return self.study["kind"]

    @property
    def n_points(self) -> int:
        n = self.samples
        for p in self.parameters:
            if p.kind == "grid":
                n *= len(p.values)
        return n

    @property
    def names(self) -> tuple:
        return tuple(p.name for p in self.parameters)

    def canonical(self) -> dict:
        """The spec with every default filled in, as JSON data, without ``[plot]``: what a resume must match."""
        params = {}
        for p in self.parameters:
            params[p.name] = {"grid": list(p.values)} if p.kind == "grid" else {"distribution": p.kind,
                                                                                   "args": list(p.args)}
        data = {"study": {**self.study, "metrics": list(self.metrics)}, "base": self.base.to_dict(),
                "parameters": params, "sampling": {"seed": self.seed, "samples": self.samples}}
        return json.loads(json.dumps(data, allow_nan=True))

    @property
    def digest(self) -> str:
        """SHA-256 of :meth:`canonical`."""
        text = json.dumps(self.canonical(), sort_keys=True, allow_nan=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def points(self) -> dict[str, np.ndarray]:
        """Every parameter's value at every point, shape (n_points,) each, in point order.

        Grid parameters vary slowest in the order given (``numpy.meshgrid(..., indexing='ij')``);
        the ``samples`` draws of the distributions vary fastest.
        """
        grids = [p for p in self.parameters if p.kind == "grid"]
        dists = [p for p in self.parameters if p.kind != "grid"]
        out: dict[str, np.ndarray] = {}
        if grids:
            mesh = np.meshgrid(*[np.asarray(p.values, dtype=float) for p in grids], indexing="ij")
            for p, m in zip(grids, mesh):
                out[p.name] = np.repeat(m.ravel(), self.samples)
        rng = np.random.default_rng(self.seed)
        for p in dists:
            out[p.name] = np.asarray(p.draw(rng, self.n_points), dtype=float)
        return {p.name: out[p.name] for p in self.parameters}


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec from a TOML file.

    Parameters
    ----------
    path : str or Path
        A TOML file (see ``examples/sweep_gap_jl.toml``).

    Returns
    -------
    SweepSpec

    Raises
    ------
    GtsctlInputError
        Unreadable file, not a regular file (a FIFO, a device: refused without reading),
        more than ``gtsctl.params.MAX_PARAM_FILE_BYTES``, TOML syntax error, or any invalid
        key (the message names it).

    See Also
    --------
    parse_spec : the same from a dict.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "spec.toml"
    >>> _ = path.write_text('[study]\\nkind = "closed-loop"\\n[parameters]\\ngap = [0.001, 0.002]\\n')
    >>> load_spec(path).points()["gap"].tolist()
    [0.001, 0.002]
    """
    if str(path) == "":
        raise GtsctlInputError("sweep spec '' is an empty path")
    path = Path(path)
    text = read_param_file(path, "sweep spec")  # a regular file of <= 1 MiB: not a FIFO, not /dev/zero
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise GtsctlInputError(f"TOML syntax error in {str(path)!r}: {str(exc).splitlines()[0]}") from None
    return parse_spec(data)


def _parameter(study: str, name: str, value: Any, base: GearboxParams, before: int = 1) -> Parameter:
    """One parameter of the spec; a grid that would make the sweep too large is refused before it is built.

    ``before`` is the product of the grids before this one, so the point count is known from
    the spec's numbers (a count, a list's length) before any grid is allocated.
    """
    key = f"parameters.{name}"
    if isinstance(value, list):
        value = {"grid": value}
    if not isinstance(value, dict):
        raise _err(key, f"{value!r} must be a list of values or a table (grid, linspace, geomspace, distribution)")
    forms = [k for k in ("grid", "linspace", "geomspace", "distribution") if k in value]
    if len(forms) != 1:
        raise _err(key, "give exactly one of grid, linspace, geomspace, distribution")
    form = forms[0]
    if form == "distribution":
        dist = value["distribution"]
        if dist not in _DISTRIBUTIONS:
            raise _err(f"{key}.distribution", f"{dist!r}; choose one of {', '.join(_DISTRIBUTIONS)}")
        _unknown(key, value, ("distribution",) + _DISTRIBUTIONS[dist])
        args = {k: _number(f"{key}.{k}", value[k]) for k in _DISTRIBUTIONS[dist] if k in value}
        if dist == "normal":
            for k in ("mean", "std"):
                if k not in args:
                    raise _err(f"{key}.{k}", "missing")
            if args["std"] < 0:
                raise _err(f"{key}.std", f"{args['std']!r} must be >= 0")
            lo, hi = args.get("low", -math.inf), args.get("high", math.inf)
            if not lo <= args["mean"] <= hi or lo == hi:
                raise _err(key, f"needs low < high with low <= mean <= high (got {lo!r}, {args['mean']!r}, {hi!r})")
            # an unbounded side must be valid for every value: probe far out
            for side, v in (("low", lo if math.isfinite(lo) else -1e300), ("high", hi if math.isfinite(hi) else 1e300)):
                _check_value(study, name, v, base, f"{key}.{side}",
                             "" if math.isfinite(lo if side == "low" else hi) else
                             f" (a normal distribution reaches every value: give {key}.{side} inside the valid range)")
            return Parameter(name, dist, args=(args["mean"], args["std"], lo, hi))
        for k in ("low", "high"):
            if k not in args:
                raise _err(f"{key}.{k}", "missing")
        lo, hi = args["low"], args["high"]
        if not lo < hi:
            raise _err(key, f"low = {lo!r} must be < high = {hi!r}")
        if dist == "loguniform" and not lo > 0:
            raise _err(f"{key}.low", f"{lo!r} must be > 0 for a loguniform distribution")
        _check_value(study, name, lo, base, f"{key}.low")
        _check_value(study, name, hi, base, f"{key}.high")
        return Parameter(name, dist, args=(lo, hi))
    _unknown(key, value, (form,))
    raw = value[form]
    if form == "grid":
        if not isinstance(raw, list):
            raise _err(f"{key}.grid", f"{raw!r} must be a list of numbers")
        _check_count(f"{key}.grid", len(raw), before)
        values = [_number(f"{key}.grid", v) for v in raw]
    else:
        if not (isinstance(raw, list) and len(raw) == 3):
            raise _err(f"{key}.{form}", f"{raw!r} must be [first, last, count]")
        first, last = _number(f"{key}.{form}", raw[0]), _number(f"{key}.{form}", raw[1])
        count = _number(f"{key}.{form}", raw[2], integer=True)
        if count < 0:
            raise _err(f"{key}.{form}", f"count {count!r} must be >= 0")
        if form == "geomspace" and not (first > 0 and last > 0):
            raise _err(f"{key}.geomspace", "first and last must be > 0")
        _check_count(f"{key}.{form}", count, before)
        if count == 0:
            raise _err(f"{key}.{form}", "the grid is empty")
        # the valid values of one parameter, the others fixed, are an interval (box bounds and
        # v_sw > 0 of eq. 6 are linear in each field), and a linspace or geomspace lies between
        # its ends: checking the ends checks every value, in O(1) instead of a GearboxParams per value
        for v in (first, last):
            _check_value(study, name, float(v), base, f"{key}.{form}")
        values = (np.linspace if form == "linspace" else np.geomspace)(first, last, int(count))
        return Parameter(name, "grid", values=tuple(values.tolist()))
    if not values:
        raise _err(f"{key}.{form}", "the grid is empty")
    for v in values:
        _check_value(study, name, float(v), base, f"{key}.{form}")
    return Parameter(name, "grid", values=tuple(float(v) for v in values))


def _check_count(key: str, count: int, before: int) -> None:
    """Refuse a grid of ``count`` values after grids of ``before`` points if the product is too large."""
    if count * before > MAX_POINTS_TOTAL:
        with_others = f" ({before:_} points of the grids before it times {count:_})" if before > 1 else ""
        raise _err(key, f"{count:_} values give at least {count * before:_} points{with_others}; "
                        f"a sweep has at most {MAX_POINTS_TOTAL:_}")


def first_difference(a: Any, b: Any, key: str = "") -> str | None:
    """The first key (dotted) at which two canonical specs differ, or None if they are equal.

    Parameters
    ----------
    a, b : object
        Canonical specs (nested dicts).
    key : str
        Prefix of the keys (for the recursion).

    Returns
    -------
    str or None

    See Also
    --------
    gtsctl.sweep.store.SweepStore : refuses a resume naming this key.

    Examples
    --------
    >>> first_difference({"study": {"r": 1.0}}, {"study": {"r": 2.0}})
    'study.r'
    """
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            d = first_difference(a.get(k), b.get(k), f"{key}.{k}" if key else k)
            if d:
                return d
        return None
    return None if a == b else (key or "<spec>")


def _check_value(study: str, name: str, value: float, base: GearboxParams, key: str, hint: str = "") -> None:
    """Raise if ``value`` of parameter ``name`` is outside its valid range (GearboxParams decides)."""
    try:
        apply_parameters(study, base, {name: value})
    except GtsctlInputError as exc:
        raise _err(key, f"{value!r} is outside the valid range ({exc}){hint}") from None


def apply_parameters(study: str, base: GearboxParams, values: Mapping[str, float]) -> tuple[GearboxParams, dict]:
    """The plant parameters of one point, and its non-gearbox values (r, gains, ...).

    ``gap`` sets alpha_r = alpha_l, ``stiffness`` k_r = k_l, ``<field>_error`` the field to
    base (1 + e); a gearbox field is set as it is.  Raises GtsctlInputError (GearboxParams
    validation) for a value out of range.

    Parameters
    ----------
    study : {'closed-loop', 'limit-cycle'}
    base : GearboxParams
    values : mapping
        Parameter name -> value at this point.

    Returns
    -------
    params : GearboxParams
    other : dict
        The values that are not gearbox fields.

    See Also
    --------
    SweepSpec.points

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> p, other = apply_parameters("closed-loop", TABLE1, {"gap": 0.01})
    >>> (p.alpha_r, p.alpha_l), other                 # gap sets both half-gaps
    ((0.01, 0.01), {})
    """
    changes: dict[str, float] = {}
    other: dict[str, float] = {}
    for name, v in values.items():
        v = float(v)
        if name in FIELDS:
            changes[name] = v
        elif name == "gap":
            changes["alpha_r"] = changes["alpha_l"] = v
        elif name == "stiffness":
            changes["k_r"] = changes["k_l"] = v
        elif name.endswith("_error") and name[: -len("_error")] in FIELDS:
            field = name[: -len("_error")]
            changes[field] = getattr(base, field) * (1.0 + v)
        else:
            other[name] = v
    return (base.replace(**changes) if changes else base), other


def _targets(name: str) -> tuple:
    if name == "gap":
        return ("alpha_r", "alpha_l")
    if name == "stiffness":
        return ("k_r", "k_l")
    if name.endswith("_error") and name[: -len("_error")] in FIELDS:
        return (name[: -len("_error")],)
    return (name,)


def parse_spec(data: Mapping[str, Any]) -> SweepSpec:
    """Validate a spec given as a dict (the parsed TOML); see the module docstring.

    Parameters
    ----------
    data : mapping
        The tables ``study``, ``parameters`` and optionally ``base``, ``sampling``, ``plot``.

    Returns
    -------
    SweepSpec

    Raises
    ------
    GtsctlInputError
        One line naming the first bad key.

    See Also
    --------
    load_spec : the same from a TOML file.
    gtsctl.sweep.run.run_sweep : runs it.

    Examples
    --------
    >>> spec = parse_spec({"study": {"kind": "closed-loop"}, "parameters": {"gap": [0.001, 0.002]},
    ...                    "sampling": {}})
    >>> spec.n_points, spec.study["plant"]
    (2, 'hybrid4')
    >>> parse_spec({"study": {"kind": "closed-loop"}, "parameters": {"gap": []}})
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: parameters.gap.grid: the grid is empty
    """
    if not isinstance(data, Mapping):
        raise GtsctlInputError(f"the sweep spec must be a table, not {type(data).__name__}")
    _unknown("", data, _TOP_KEYS)
    study = data.get("study")
    if not isinstance(study, Mapping):
        raise _err("study", "missing table [study] (with kind = 'closed-loop' or 'limit-cycle')")
    kind = study.get("kind")
    if kind not in STUDIES:
        raise _err("study.kind", f"{kind!r}; choose one of {', '.join(STUDIES)}")
    _unknown("study", study, STUDY_KEYS[kind])
    opts = _study_options(kind, study)

    base_raw = data.get("base", {})
    if not isinstance(base_raw, Mapping):
        raise _err("base", "must be a table of gearbox parameters")
    _unknown("base", base_raw, FIELDS)
    try:
        base = GearboxParams.from_dict(dict(base_raw), base=TABLE1)
    except GtsctlInputError as exc:
        raise _err("base", str(exc)) from None

    params_raw = data.get("parameters")
    if not isinstance(params_raw, Mapping) or not params_raw:
        raise _err("parameters", "missing or empty: give at least one parameter to sweep")
    known = set(FIELDS) | set(EXTRA_PARAMETERS[kind]) | {f"{f}_error" for f in FIELDS}
    taken: dict[str, str] = {}
    parameters = []
    size = 1  # points of the grids so far: each grid is checked against what is left before it is built
    for name, value in params_raw.items():
        if name not in known:
            raise _err(f"parameters.{name}", f"unknown parameter; known: {', '.join(FIELDS)}, "
                                             f"{', '.join(EXTRA_PARAMETERS[kind])}, <field>_error")
        for t in _targets(name):
            if t in taken:
                raise _err(f"parameters.{name}", f"sets {t}, which parameters.{taken[t]} sets too")
            taken[t] = name
        parameters.append(_parameter(kind, name, value, base, before=size))
        if parameters[-1].kind == "grid":
            size *= len(parameters[-1].values)
    if kind == "limit-cycle":
        for g in ("kp", "ki", "kd"):
            if g not in opts and g not in taken:
                raise _err(f"study.{g}", "missing: give the gain in [study] or sweep it in [parameters]")

    sampling = data.get("sampling", {})
    if not isinstance(sampling, Mapping):
        raise _err("sampling", "must be a table (seed, samples)")
    _unknown("sampling", sampling, ("seed", "samples"))
    has_dist = any(p.kind != "grid" for p in parameters)
    seed = sampling.get("seed")
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_MAX:
            raise _err("sampling.seed", f"{seed!r} must be an integer in [0, 2**63 - 1]")
    elif has_dist:
        raise _err("sampling.seed", "missing: distributions need a seed (an integer >= 0)")
    samples = sampling.get("samples", 1 if not has_dist else None)
    if samples is None:
        raise _err("sampling.samples", "missing: how many draws of the distributions (per grid point)")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise _err("sampling.samples", f"{samples!r} must be an integer >= 1")
    if samples > 1 and not has_dist:
        raise _err("sampling.samples", f"{samples!r} draws but no parameter has a distribution")

    metrics = _metrics(kind, study, opts)
    plot = data.get("plot", {})
    if not isinstance(plot, Mapping):
        raise _err("plot", "must be a table (x, y, value)")
    _unknown("plot", plot, ("x", "y", "value", "file"))
    names = [p.name for p in parameters]
    for k in ("x", "y"):
        if k in plot and plot[k] not in names:
            raise _err(f"plot.{k}", f"{plot[k]!r} is not a swept parameter ({', '.join(names)})")
    if "value" in plot and plot["value"] not in metrics:
        raise _err("plot.value", f"{plot['value']!r} is not a recorded metric ({', '.join(metrics)})")
    if plot.get("value") == "sim_status":
        raise _err("plot.value", "'sim_status' is text; plot a numeric metric")
    if "file" in plot and not (isinstance(plot["file"], str) and plot["file"]):
        raise _err("plot.file", f"{plot['file']!r} must be a file name")
    spec = SweepSpec(study={"kind": kind, **opts}, base=base, parameters=tuple(parameters), seed=seed,
                     samples=int(samples), metrics=metrics, plot=dict(plot))
    if spec.n_points > MAX_POINTS_TOTAL:
        raise _err("parameters", f"{spec.n_points:_} points; at most {MAX_POINTS_TOTAL:_}")
    return spec

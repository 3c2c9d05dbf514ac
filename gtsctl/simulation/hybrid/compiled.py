"""Compiling the generic engine against a model's declaration (numba, globals rewired).

The engine (:mod:`gtsctl.simulation.hybrid.engine`) calls ``decl_field``, ``decl_guard``,
... by name.  ``_clone_graph`` walks the call graph from the engine's entry points,
resolving those names to the declaration's kernels, and makes a copy of every reachable
kernel function (``types.FunctionType(fn.__code__, g)``) whose globals ``g`` point to the
copies; :func:`compile_model` jits the copies (with the numba helpers of
:mod:`gtsctl.simulation.compile`).  It is the one cloning of the package: every compiled run
(the event-exact declarations, the state-decided loop of ``engine='ivp'``, the benchmark's
hand-written yardstick) is the engine compiled for a declaration.  The same walk without
jitting gives a plain-Python copy of the
declaration with one name rebound (the scipy back end uses it to plug a Python
controller callback into the declaration's ``gts_controller_torque``).

The key of the reachable graph (:func:`gtsctl.simulation.kernel_cache.graph_key`: syntax
trees without docstrings, the constants they read, the rebound names) names the numba
cache entries, so a changed kernel or another declaration never runs stale code, and a
docstring edit recompiles nothing.
"""

from __future__ import annotations

import collections
import dis
import math
import types
import warnings
from typing import Any, Callable, Mapping

import numpy as _np

from gtsctl.simulation import compile as _compile
from gtsctl.simulation import kernel_cache

__all__ = ["compile_model", "plain_copy"]

_COMPILED: dict = {}

INLINE_MAX_INSTRUCTIONS = 40
"""Kernels of at most this many byte-code instructions are inlined by numba (``inline='always'``).

Measured on the paper hybrid4 run, fresh process, empty cache (docs/compile-time.md): 0 (no
inlining) 33 s; 40: 25 s; 80: 38 s; 130: 410 s and 1.8 GB (IR-level inlining multiplies the
large kernels: the field's call graph holds ``smooth_fl_terms`` 8 times).  Small leaves
(``mode_unpack``, ``logistic``, ``switching_speed``, ...) are cheaper inlined than compiled
as separate functions; so are the kernels called from one place, whatever their size
(:func:`_single_site`).
"""


SINGLE_SITE_MAX = 100
"""Kernels called from one place are inlined by numba up to this many byte-code instructions.

Inlined, the large ones (``_brentq``, ``_refine``, ``_transition``, ``_select_at_zero``, 200-300
instructions each) made ``engine_dense`` a function of ~3000 instructions whose typing and SSA
cost more than their own compiles (cold hybrid4, CPU time at load 3.5: no limit 23-28 s; 60:
24-25 s; 100 with link-only callees: 17.5-19.7 s; docs/compile-time.md).
"""


def _single_site(graph, overrides) -> set:
    """ids of the kernels called from exactly one place in ``graph`` (roots excluded): inlined
    by numba, they cost no copy of code, and save a compile pipeline and an LLVM module that
    would hold their whole call graph (21 % less compile CPU time: docs/compile-time.md)."""
    ids = {id(f): f for f in graph}
    sites = collections.Counter()
    for f in graph:
        for ins in dis.get_instructions(f):
            if ins.opname == "LOAD_GLOBAL":
                tgt = overrides.get(ins.argval, f.__globals__.get(ins.argval))
                if id(tgt) in ids:
                    sites[id(tgt)] += 1
    return {k for k, v in sites.items() if v == 1}


def _instructions(fn) -> int:
    """Number of byte-code instructions of ``fn`` (its size, for the inlining rule)."""
    return sum(1 for _ in dis.get_instructions(fn))


def _is_kernel(obj) -> bool:
    """Plain functions of gtsctl's model layer and of the simulation kernels."""
    return isinstance(obj, types.FunctionType) and (
        obj.__module__.startswith("gtsctl.models.")
        or obj.__module__ in ("gtsctl.simulation.hybrid.engine", "gtsctl.simulation.hybrid.stepper",
                              "gtsctl.simulation.hybrid.gts", "gtsctl.simulation.hybrid.dense_metrics",
                              "gtsctl.simulation.hybrid.state_decided", "gtsctl.simulation.bench_reference")
    )


def _graph(roots, overrides) -> list:
    """All kernel functions reachable from ``roots`` (names in ``overrides`` rebound), stable order
    (:func:`gtsctl.simulation.compile.call_graph` with this kernel test)."""
    return _compile.call_graph(roots, overrides, _is_kernel)


def _clone_graph(roots, overrides: Mapping[str, Any], wrap: Callable | None = None, np_shim=None,
                 cache_label: str | None = None) -> dict:
    """Copies of every kernel reachable from ``roots`` with the names in ``overrides`` rebound.

    ``overrides`` maps a global name to a kernel function (followed and copied) or to a
    value (a constant, or a plain callable that is not a kernel, used as is).  ``wrap``
    turns each copy into its final form (``numba.njit``; default: the plain copy);
    ``cache_label`` anchors the copies to gtsctl's kernel cache before they are wrapped
    (:func:`gtsctl.simulation.kernel_cache.anchor`).
    Returns {original function id: copy}.  Private: the one walk behind the two public
    forms, :func:`compile_model` (jitted) and :func:`plain_copy` (plain Python).
    """
    graph = _graph(roots, overrides)
    tag = kernel_cache.graph_key(graph, overrides, extra=[_compile.scalar_where])
    plain: dict[int, Any] = {}
    namespaces = []
    for fn in graph:
        g = dict(fn.__globals__)
        if np_shim is not None:
            g["np"] = np_shim
        g.update(overrides)
        copy = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
        copy.__qualname__ = f"{fn.__qualname__}_{tag}"
        copy.__module__ = fn.__module__
        copy.__doc__ = fn.__doc__
        plain[id(fn)] = copy
        namespaces.append(g)
    if wrap is not None and cache_label is not None:
        kernel_cache.anchor(plain, graph, tag, cache_label)  # numba's cache keyed on the meaning, not the text
    copies = {id(fn): (wrap(plain[id(fn)], fn) if wrap is not None else plain[id(fn)]) for fn in graph}
    for g in namespaces:
        for name, value in list(g.items()):
            if _is_kernel(value) and id(value) in copies:
                g[name] = copies[id(value)]
    return copies


def _py_sign(v):
    """``np.sign`` of a scalar, in Python: -1.0, 0.0 or 1.0 (NaN stays NaN)."""
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return 0.0 if v == 0.0 else v  # +0.0 for both zeros (as np.sign), NaN for NaN


def _py_maximum(a, b):
    """``np.maximum`` of scalars (a NaN on either side is the answer; of equal ones, b)."""
    return a if (a > b or a != a) else b


def _py_minimum(a, b):
    """``np.minimum`` of scalars (a NaN on either side is the answer; of equal ones, b)."""
    return a if (a < b or a != a) else b


def _py_exp(u):
    """``np.exp`` of a scalar: inf on overflow, as numpy (math.exp raises)."""
    try:
        return math.exp(u)
    except OverflowError:
        return math.inf


def _py_log1p(u):
    """``np.log1p`` of a scalar: -inf at -1 and NaN below, as numpy (math.log1p raises)."""
    if u > -1.0:
        return math.log1p(u)
    return -math.inf if u == -1.0 else math.nan


def _py_sqrt(u):
    """``np.sqrt`` of a scalar: NaN below 0, as numpy (math.sqrt raises)."""
    return math.sqrt(u) if u >= 0.0 else math.nan


SCALAR_NUMPY = {"where": None, "abs": abs, "sign": _py_sign, "maximum": _py_maximum, "minimum": _py_minimum,
                "exp": _py_exp, "log1p": _py_log1p, "sqrt": _py_sqrt}
"""The numpy functions a plain-Python scalar copy (``plain_copy(scalar=True)``) replaces; each
gives numpy's value on every float, NaN, inf and -0.0 (tests/test_scipy_backend_scalars.py)."""
SCALAR_NUMPY["where"] = _compile.scalar_where


def _python_numpy_shim():
    """numpy for plain-Python kernels on scalars: :data:`SCALAR_NUMPY` in place of numpy's
    ufuncs, which cost ~1-5 us a call on a Python float; every other name is numpy's."""
    shim = types.ModuleType("numpy")
    shim.__dict__.update({name: v for name, v in vars(_np).items() if not name.startswith("__")})
    shim.__getattr__ = lambda name: getattr(_np, name)  # numpy's lazily loaded names (PEP 562)
    shim.__dict__.update(SCALAR_NUMPY)
    return shim


_PY_SHIM = None


def plain_copy(fn, overrides: Mapping[str, Any], *, scalar: bool = False):
    """A plain-Python copy of kernel ``fn`` (and everything it calls) with names rebound.

    The copy is what the compiler would jit, left in Python: step into it with a debugger,
    or print inside a declaration's kernel, on the same code path as the compiled run.  The
    scipy back end uses it to plug a Python controller into a declaration
    (:meth:`~gtsctl.simulation.hybrid.model.HybridModel.rebound`).

    Parameters
    ----------
    fn : function
        A kernel (a plain function of :mod:`gtsctl.models` or of the engine modules).
    overrides : mapping of str to object
        Global names to rebind in ``fn`` and in every kernel it reaches: a kernel (followed
        and copied), or any other value (used as is), e.g.
        :meth:`~gtsctl.simulation.hybrid.model.HybridModel.overrides` for the engine.
    scalar : bool
        The kernels take scalars only (as compiled): their ``np.where``, ``np.abs`` and
        ``np.sign`` become the Python scalar forms (the scipy back end: a paper hybrid4 run
        spends most of its time in them otherwise).

    Returns
    -------
    function
        The copy of ``fn``; the originals are not touched.

    See Also
    --------
    compile_model : the same copies, jitted.
    gtsctl.simulation.hybrid.model.HybridModel.rebound

    Examples
    --------
    The engine as plain Python, bound to the physical plant's declaration: the free motor
    closing the gap (the ``simulate_events`` example: Table 1 gap, q starts at -0.0005 rad
    with omega_m = 0.3 rad/s) has its one event at the corner q = alpha_r:

    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.engine import engine_run
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data, gts_model
    >>> model = gts_model("physical")
    >>> run = plain_copy(engine_run, model.overrides())
    >>> d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("physical", "viscous"))
    >>> Y, OUT, CODES, EV_T, EV_META, INFO, KNOTS = run(np.array([0.0, 0.0, -0.0005, 0.3]), np.linspace(0.0, 0.01, 3),
    ...     0.0, 0.01, d, 1e-10, 1e-12, np.inf, 10**6, 1000.0, 50, 1e8, True, np.zeros(3))
    >>> int(INFO[0]), [model.guard_names[g] for g in EV_META[:, 2]], round(float(EV_T[0]), 4)
    (0, ['corner q = alpha_r'], 0.0051)
    """
    global _PY_SHIM
    if scalar and _PY_SHIM is None:
        _PY_SHIM = _python_numpy_shim()
    return _clone_graph([fn], overrides, np_shim=_PY_SHIM if scalar else None)[id(fn)]


def compile_model(model, cache: bool = True) -> types.SimpleNamespace:
    """The engine compiled for ``model`` (a :class:`~gtsctl.simulation.hybrid.model.HybridModel`).

    Returns a namespace with ``run`` (the compiled ``engine_run``) and ``many`` (the
    model's batch kernel, if it has one).  Compiled once per process and declaration
    (numba's disk cache keeps it between processes).

    Parameters
    ----------
    model : HybridModel
        The declaration (e.g. :func:`~gtsctl.simulation.hybrid.gts.gts_model`); models with
        the same kernels (``model.key``) share one compiled engine.
    cache : bool
        Keep the compiled code in numba's disk cache (``__pycache__``).

    Returns
    -------
    types.SimpleNamespace
        ``run``: :func:`~gtsctl.simulation.hybrid.engine.engine_run` compiled for ``model``
        (same arguments and results); ``many``: the compiled batch kernel, or None.

    Raises
    ------
    ImportError
        If numba is not installed.

    See Also
    --------
    plain_copy : the same code path in plain Python.
    gtsctl.simulation.hybrid.state_decided.STATE_DECIDED : the declaration of ``engine='ivp'``.

    Examples
    --------
    The three GTS plants share their kernels (only the guard names differ), so they share
    one compiled engine (the first call compiles, minutes; later processes load numba's
    disk cache):

    >>> from gtsctl.simulation.hybrid.gts import gts_model
    >>> compile_model(gts_model("hybrid4")) is compile_model(gts_model("physical"))
    True
    >>> callable(compile_model(gts_model("smooth")).many)
    True
    """
    key = model.key

    if key in _COMPILED:
        return _COMPILED[key]
    import numba

    from gtsctl.simulation.hybrid import engine

    shim = _compile.numpy_shim(numba)

    roots = [engine.engine_run] + ([model.many] if model.many is not None else [])
    once = _single_site(_graph(roots, model.overrides()), model.overrides())

    root_ids = {id(r) for r in roots}
    link_only = _compile.link_only_supported(numba)
    if not link_only:
        warnings.warn(f"gtsctl: numba {numba.__version__} is not a series the compile's link-only patch was tested "
                      f"for ({', '.join(_compile.LINK_ONLY_NUMBA)}x): compiling the standard way (slower, same code)",
                      RuntimeWarning, stacklevel=2)

    def jit(copy, fn):
        n = _instructions(fn)
        inline = "always" if (n <= INLINE_MAX_INSTRUCTIONS or (id(fn) in once and n <= SINGLE_SITE_MAX)) else "never"
        # only the roots are called from Python: the callees get no CPython/C wrappers
        root = id(fn) in root_ids
        if not root and link_only:  # run only linked into a root: no machine code of its own (cached as bitcode)
            _compile.mark_link_only(numba, copy.__qualname__)
        return _compile.nonliteral(numba, _compile.njit_copy(numba, copy, cache, inline, wrappers=root))

    # one copy of every kernel, one specialization each (integer constants are not compiled as
    # literal types); the small ones and those called from one place inlined by numba, the
    # others called (LLVM still inlines across the compiled functions): see INLINE_MAX_INSTRUCTIONS
    overrides = model.overrides()
    copies = _clone_graph(roots, overrides, wrap=jit, np_shim=shim, cache_label="engine")
    ns = types.SimpleNamespace(run=copies[id(engine.engine_run)],
                               many=copies[id(model.many)] if model.many is not None else None)
    _COMPILED[key] = ns
    return ns

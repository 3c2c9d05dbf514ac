"""Numba copies of the kernels: the fast path compiles the very same functions.

Nothing is re-typed for the compiler.  :func:`compile_kernels` walks the call graph of the
plain-Python kernels of :mod:`gtsctl.models` and of :mod:`gtsctl.simulation.rk45`, and
compiles *copies of the very same function objects* with ``numba.njit``.  Numba resolves
a called global from the function's module dictionary at compile time, so each copy is
``types.FunctionType(fn.__code__, g, ...)`` with its own globals ``g`` (a copy of the
module's) in which every kernel name points to the compiled copy, and ``np`` points to
a numpy namespace whose ``where`` is a scalar select (numba's ``np.where`` on scalars
returns a 0-d array, which breaks the scalar kernels).  A change to any kernel changes
the hash that names the numba cache entries, so a stale cache can never run old
equations.
"""

from __future__ import annotations

import types
import warnings
from typing import Any

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.models import backlash, dynamics, fl_law, friction, loop
from gtsctl.simulation import kernel_cache, rk45

__all__ = ["numba_available", "compile_kernels", "KERNEL_MODULES"]

KERNEL_MODULES = (backlash, friction, dynamics, fl_law, loop, rk45)
"""The modules whose plain functions are compiled (numpy and math only)."""
_ROOT_FUNCTIONS = (rk45._simulate_one, rk45._simulate_many, loop.closed_loop_rhs, loop.closed_loop_outputs,
                   loop.fl_feedback_torque)
_NOT_INLINED = ("_simulate_one", "_simulate_many", "_rk45", "_outputs", "_eval_rhs")
_COMPILED: "types.SimpleNamespace | None" = None
_NO_NUMBA = False  # set once the import failed (or was disabled)


def numba_available() -> bool:
    """True if numba can be imported (the fast path compiles); False means the scipy fallback.

    Returns
    -------
    bool

    See Also
    --------
    compile_kernels : what numba compiles.
    gtsctl.simulation.hybrid.gts.resolve_backend : the event engine's choice of back end.

    Examples
    --------
    >>> import importlib.util
    >>> numba_available() == (importlib.util.find_spec("numba") is not None)   # the 'fast' extra
    True
    """
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _is_kernel(obj) -> bool:
    """Plain Python functions of the kernel modules."""
    return isinstance(obj, types.FunctionType) and obj.__module__ in {m.__name__ for m in KERNEL_MODULES}


def _code_names(code) -> set:
    """Global names a code object (and its nested code objects) refers to."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _code_names(const)
    return names


def _called_kernels(fn, overrides=None, is_kernel=None) -> list:
    """Kernel functions referenced by name in ``fn`` (including nested code objects); a name
    in ``overrides`` resolves there instead of ``fn``'s globals."""
    is_kernel = _is_kernel if is_kernel is None else is_kernel
    overrides = {} if overrides is None else overrides
    out = []
    for n in sorted(_code_names(fn.__code__)):
        target = overrides[n] if n in overrides else fn.__globals__.get(n)
        if is_kernel(target):
            out.append(target)
    return out


def _call_graph(roots, overrides=None, is_kernel=None) -> list:
    """All kernel functions reachable from ``roots``, in a stable order (also the graph walk of
    :mod:`gtsctl.simulation.hybrid.compiled`, with its names rebound and its kernel test)."""
    seen: dict[int, Any] = {}
    stack = list(roots)
    while stack:
        fn = stack.pop()
        if id(fn) in seen:
            continue
        seen[id(fn)] = fn
        stack.extend(_called_kernels(fn, overrides, is_kernel))
    return sorted(seen.values(), key=lambda f: (f.__module__, f.__qualname__))


def _graph_hash(fn, graph_of) -> str:
    """Key of ``fn`` and everything it calls (names the cache entries): byte code without
    docstrings or line numbers and the constants read (:func:`kernel_cache.graph_key`)."""
    return kernel_cache.graph_key(graph_of(fn), extra=[_scalar_where])


def _scalar_where(cond, a, b):
    """``np.where`` for scalars inside compiled kernels: ``a if cond else b``."""
    if cond:
        return a
    return b


def _numpy_shim(numba):
    """A numpy namespace for compiled kernels: numpy itself, with a scalar ``where``."""
    shim = types.ModuleType("numpy")
    shim.where = numba.njit(cache=True, nogil=True)(_scalar_where)
    shim.__getattr__ = lambda name: getattr(np, name)  # everything else: numpy itself (PEP 562)
    return shim


def _njit(numba, fn, cache: bool, inline: str = "never"):
    """``numba.njit`` with disk caching when a cache directory is writable."""
    if cache:
        try:
            return numba.njit(cache=True, nogil=True, inline=inline, error_model="numpy")(fn)
        except RuntimeError as exc:  # no writable cache location (read-only install)
            warnings.warn(f"gtsctl.simulation.compile: numba cache disabled ({exc}); set NUMBA_CACHE_DIR "
                          "to a writable folder to keep compiled code between sessions",
                          RuntimeWarning, stacklevel=3)
    return numba.njit(cache=False, nogil=True, inline=inline, error_model="numpy")(fn)


def _nonliteral(numba, dispatcher):
    """``dispatcher``, compiled once per argument type rather than once per constant.

    Numba types an integer constant passed from compiled code as a literal type
    (``Literal[int](1)``), so ``net_acceleration(t, x, region, 1, d)`` and ``(..., -1, d)``
    would be two compilations of the same kernel: the event engine's declaration compiled
    208 specializations of 66 functions that way.  The call template here sees the
    arguments' plain types (``int64``) and the constant is cast at the call.
    """
    from numba.core import types as nbtypes

    template = dispatcher.get_call_template

    def get_call_template(args, kws):
        return template(tuple(nbtypes.unliteral(a) for a in args), {k: nbtypes.unliteral(v) for k, v in kws.items()})

    dispatcher.get_call_template = get_call_template
    return dispatcher


def compile_kernels(cache: bool = True) -> types.SimpleNamespace:
    """Compile the closed-loop kernels (lazily, once per process) and return them.

    Each reachable kernel ``fn`` gets a copy ``FunctionType(fn.__code__, g)`` whose
    globals ``g`` map every kernel name to its compiled copy; the copies are jitted.
    Compilation itself happens at the first call (or is loaded from numba's disk cache).

    Parameters
    ----------
    cache : bool
        Keep the compiled code in numba's disk cache (``__pycache__``; if no cache folder is
        writable, a warning and no cache).

    Returns
    -------
    types.SimpleNamespace
        ``simulate_one``, ``simulate_many``, ``rhs``, ``outputs``, ``torque`` (numba
        dispatchers) and ``dispatchers`` (name -> dispatcher, every compiled copy).

    Raises
    ------
    ImportError
        If numba is not installed (callers use the scipy fallback).

    See Also
    --------
    gtsctl.simulation.fastpath.FastClosedLoop : the compiled path's front end.
    gtsctl.simulation.hybrid.compiled.compile_model : the same cloning for the event engine.

    Examples
    --------
    The compiled right-hand side is the plain kernel's copy: the same numbers.

    >>> from gtsctl.models.loop import closed_loop_rhs
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.fastpath import FastClosedLoop
    >>> k = compile_kernels()
    >>> c, p, x = FastClosedLoop("smooth").config(2.0), TABLE1.vector(), (2.0, 0.5, 10.0, 1.0)
    >>> k.rhs(x, p, p, c) == closed_loop_rhs(x, p, p, c)     # bit for bit (same equations)
    True
    >>> "gtsctl.models.loop.closed_loop_rhs" in k.dispatchers
    True
    """
    global _COMPILED
    if _COMPILED is not None:
        return _COMPILED
    import numba

    graph = _call_graph(_ROOT_FUNCTIONS)
    graphs: dict[int, list] = {}

    def graph_of(fn):
        if id(fn) not in graphs:
            graphs[id(fn)] = _call_graph([fn])
        return graphs[id(fn)]

    shim = _numpy_shim(numba)
    plain: dict[int, Any] = {}
    namespaces: list[tuple[dict, Any]] = []
    for fn in graph:
        g = dict(fn.__globals__)
        g["np"] = shim
        copy = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
        # the hash of the call graph in the qualname: a changed kernel gets a new cache entry
        copy.__qualname__ = f"{fn.__qualname__}_{_graph_hash(fn, graph_of)}"
        copy.__module__ = fn.__module__
        copy.__doc__ = fn.__doc__
        plain[id(fn)] = copy
        namespaces.append((g, fn))
    if cache:  # numba's cache keyed on the code's meaning, in gtsctl's cache folder (kernel_cache)
        kernel_cache.anchor(plain, graph, kernel_cache.graph_key(graph, extra=[_scalar_where]), "fastpath")
    # inline the model kernels into the glue: one function per root, so the compiler shares the
    # subexpressions that plant, z = T(x) and the FL law have in common
    copies = {id(fn): _njit(numba, plain[id(fn)], cache, "never" if fn.__name__ in _NOT_INLINED else "always")
              for fn in graph}
    for g, fn in namespaces:
        for name, value in list(g.items()):
            if _is_kernel(value) and id(value) in copies:
                g[name] = copies[id(value)]
    by_name = {f"{fn.__module__}.{fn.__name__}": copies[id(fn)] for fn in graph}
    _COMPILED = types.SimpleNamespace(
        simulate_one=copies[id(rk45._simulate_one)],
        simulate_many=copies[id(rk45._simulate_many)],
        rhs=copies[id(loop.closed_loop_rhs)],
        outputs=copies[id(loop.closed_loop_outputs)],
        torque=copies[id(loop.fl_feedback_torque)],
        dispatchers=by_name,
    )
    return _COMPILED


def _backend(requested: str) -> str:
    """'numba' or 'scipy' for a requested backend 'auto' / 'numba' / 'scipy': the one resolver
    of every compiled path (:func:`gtsctl.simulation.hybrid.gts.resolve_backend`)."""
    from gtsctl.simulation.hybrid.gts import resolve_backend

    return resolve_backend(requested)


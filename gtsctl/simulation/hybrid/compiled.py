"""Compiling the generic engine against a model's declaration (numba, globals rewired).

The engine (:mod:`gtsctl.simulation.hybrid.engine`) calls ``decl_field``, ``decl_guard``,
... by name.  :func:`clone_graph` walks the call graph from the engine's entry points,
resolving those names to the declaration's kernels, and makes a copy of every reachable
kernel function (``types.FunctionType(fn.__code__, g)``) whose globals ``g`` point to the
copies; :func:`compile_model` jits the copies, as
(:mod:`gtsctl.simulation.compile`) compiles its kernels.  The same walk without jitting gives a plain-Python copy of the
declaration with one name rebound (the scipy back end uses it to plug a Python
controller callback into the declaration's ``controller_torque``).

The hash of every reachable function's byte code names the numba cache entries, so a
changed kernel or another declaration never runs stale code.
"""

from __future__ import annotations

import hashlib
import marshal
import types
from typing import Any, Callable, Mapping

from gtsctl.simulation import compile as _compile

__all__ = ["clone_graph", "compile_model", "plain_copy"]

_COMPILED: dict = {}


def _is_kernel(obj) -> bool:
    """Plain functions of gtsctl's model layer and of the simulation kernels."""
    return isinstance(obj, types.FunctionType) and (
        obj.__module__.startswith("gtsctl.models.")
        or obj.__module__ in ("gtsctl.simulation.hybrid.engine", "gtsctl.simulation.hybrid.stepper",
                              "gtsctl.simulation.hybrid.gts", "gtsctl.simulation.rk45")
    )


def _graph(roots, overrides) -> list:
    """All kernel functions reachable from ``roots`` (names in ``overrides`` rebound), stable order:
    the fast path's graph walk (:func:`gtsctl.simulation.compile._call_graph`) with this kernel test."""
    return _compile._call_graph(roots, overrides, _is_kernel)


def _hash(graph, overrides) -> str:
    h = hashlib.sha256()
    for g in graph:
        h.update(g.__module__.encode())
        h.update(g.__qualname__.encode())
        h.update(marshal.dumps(g.__code__))
    for k in sorted(overrides):
        v = getattr(overrides[k], "py_func", overrides[k])  # a numba dispatcher: its Python function
        h.update(k.encode())
        h.update((f"{v.__module__}.{v.__qualname__}" if callable(v) else repr(v)).encode())
    h.update(marshal.dumps(_compile._scalar_where.__code__))
    return h.hexdigest()[:12]


def clone_graph(roots, overrides: Mapping[str, Any], wrap: Callable | None = None, np_shim=None) -> dict:
    """Copies of every kernel reachable from ``roots`` with the names in ``overrides`` rebound.

    ``overrides`` maps a global name to a kernel function (followed and copied) or to a
    value (a constant, or a plain callable that is not a kernel, used as is).  ``wrap``
    turns each copy into its final form (``numba.njit``; default: the plain copy).
    Returns {original function id: copy}, plus the originals' names under ``'by_name'``.
    """
    graph = _graph(roots, overrides)
    tag = _hash(graph, overrides)
    copies: dict[int, Any] = {}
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
        copies[id(fn)] = wrap(copy, fn) if wrap is not None else copy
        namespaces.append(g)
    for g in namespaces:
        for name, value in list(g.items()):
            if _is_kernel(value) and id(value) in copies:
                g[name] = copies[id(value)]
    return copies


def plain_copy(fn, overrides: Mapping[str, Any]):
    """A plain-Python copy of kernel ``fn`` (and everything it calls) with names rebound."""
    return clone_graph([fn], overrides)[id(fn)]


def compile_model(model, cache: bool = True) -> types.SimpleNamespace:
    """The engine compiled for ``model`` (a :class:`~gtsctl.simulation.hybrid.model.HybridModel`).

    Returns a namespace with ``run`` (the compiled ``engine_run``) and ``many`` (the
    model's batch kernel, if it has one).  Compiled once per process and declaration
    (numba's disk cache keeps it between processes).

    Raises
    ------
    ImportError
        If numba is not installed.
    """
    key = model.key
    if key in _COMPILED:
        return _COMPILED[key]
    import numba

    from gtsctl.simulation.hybrid import engine

    shim = _compile._numpy_shim(numba)
    def jit(copy, fn):
        return _compile._njit(numba, copy, cache, "never")

    def jit_inline(copy, fn):
        return _compile._njit(numba, copy, cache, "always")

    # the field (every stage) and the outputs (every grid point) are the hot paths: a copy of
    # each one's call graph is inlined into the engine's one call site, so the compiler shares
    # the subexpressions of plant and controller (as the fast path does); everything else is
    # called (inlining all of it compiles for minutes)
    overrides = model.overrides()
    for slot, fn in (("decl_field", model.field), ("decl_outputs", model.outputs)):  # sampled at every grid point
        overrides[slot] = clone_graph([fn], model.overrides(), wrap=jit_inline, np_shim=shim)[id(fn)]
    roots = [engine.engine_run] + ([model.many] if model.many is not None else [])
    copies = clone_graph(roots, overrides, wrap=jit, np_shim=shim)
    ns = types.SimpleNamespace(run=copies[id(engine.engine_run)],
                               many=copies[id(model.many)] if model.many is not None else None)
    _COMPILED[key] = ns
    return ns

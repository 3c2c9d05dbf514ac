"""The numba helpers of the one compiled engine: is numba there, and how a kernel copy is jitted.

:func:`gtsctl.simulation.hybrid.compiled.compile_model` compiles *copies of the very same
function objects* the Python paths call (the engine, its stepper and a declaration's
kernels), with nothing re-typed for the compiler; this module holds what it needs from
numba: :func:`numba_available` (and the process-wide "numba is missing" state that
:func:`gtsctl.simulation.hybrid.gts.resolve_backend`, the one back-end resolver, reads), the
graph walk over the kernels' global names (:func:`call_graph`), a numpy namespace whose
``where`` is a scalar select (numba's ``np.where`` on scalars returns a 0-d array, which
breaks the scalar kernels), ``numba.njit`` with the cache fallback (:func:`njit_copy`) and one
specialization per argument type (:func:`nonliteral`).  The state-decided loop
(``engine='ivp'``) has no compiler of its own any more: it is a declaration on the same
engine (:mod:`gtsctl.simulation.hybrid.state_decided`).
"""

from __future__ import annotations

import types
import warnings
from typing import Any

import numpy as np

__all__ = ["numba_available", "numba_missing"]

_NO_NUMBA = False  # set once the import failed (or was disabled)


def numba_available() -> bool:
    """True if numba can be imported (the fast path compiles); False means the scipy fallback.

    Returns
    -------
    bool

    See Also
    --------
    gtsctl.simulation.hybrid.compiled.compile_model : what numba compiles.
    gtsctl.simulation.hybrid.gts.resolve_backend : the one choice of back end.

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


def numba_missing() -> tuple[bool, bool]:
    """(numba is missing, this call is the first to find it missing): the back-end resolver warns once.

    Returns
    -------
    tuple of (bool, bool)

    See Also
    --------
    numba_available, gtsctl.simulation.hybrid.gts.resolve_backend

    Examples
    --------
    >>> missing, first = numba_missing()
    >>> missing == (not numba_available()), numba_missing()[1]   # found missing (if at all) only once
    (True, False)
    """
    global _NO_NUMBA
    if _NO_NUMBA:
        return True, False
    if numba_available():
        return False, False
    _NO_NUMBA = True
    return True, True


def _code_names(code) -> set:
    """Global names a code object (and its nested code objects) refers to."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _code_names(const)
    return names


def _called_kernels(fn, overrides, is_kernel) -> list:
    """Kernel functions (``is_kernel``) referenced by name in ``fn`` (including nested code
    objects); a name in ``overrides`` resolves there instead of ``fn``'s globals."""
    overrides = {} if overrides is None else overrides
    out = []
    for n in sorted(_code_names(fn.__code__)):
        target = overrides[n] if n in overrides else fn.__globals__.get(n)
        if is_kernel(target):
            out.append(target)
    return out


def call_graph(roots, overrides, is_kernel) -> list:
    """All kernel functions (``is_kernel``) reachable from ``roots`` with the names in ``overrides``
    rebound, in a stable order (the graph walk of :mod:`gtsctl.simulation.hybrid.compiled`)."""
    seen: dict[int, Any] = {}
    stack = list(roots)
    while stack:
        fn = stack.pop()
        if id(fn) in seen:
            continue
        seen[id(fn)] = fn
        stack.extend(_called_kernels(fn, overrides, is_kernel))
    return sorted(seen.values(), key=lambda f: (f.__module__, f.__qualname__))


def scalar_where(cond, a, b):
    """``np.where`` for scalars inside compiled kernels: ``a if cond else b``."""
    if cond:
        return a
    return b


def numpy_shim(numba):
    """A numpy namespace for compiled kernels: numpy itself, with a scalar ``where``."""
    shim = types.ModuleType("numpy")
    shim.where = numba.njit(cache=True, nogil=True, inline="always")(scalar_where)  # a select: inlined, no compile of its own
    shim.__getattr__ = lambda name: getattr(np, name)  # everything else: numpy itself (PEP 562)
    return shim


def njit_copy(numba, fn, cache: bool, inline: str = "never", wrappers: bool = True):
    """``numba.njit`` with disk caching when a cache directory is writable.

    ``wrappers=False`` compiles no CPython and no C wrapper: the function is callable from
    compiled code only (a callee of the engine), and numba neither builds nor optimizes the
    code that unboxes its arguments from Python objects (for the GTS data, 5 arrays and 49
    scalars in nested tuples: a large share of every callee's LLVM module).
    """
    opts = {} if wrappers else {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}
    if cache:
        try:
            return numba.njit(cache=True, nogil=True, inline=inline, error_model="numpy", **opts)(fn)
        except RuntimeError as exc:  # no writable cache location (read-only install)
            warnings.warn(f"gtsctl.simulation.compile: numba cache disabled ({exc}); set NUMBA_CACHE_DIR "
                          "to a writable folder to keep compiled code between sessions",
                          RuntimeWarning, stacklevel=3)
    return numba.njit(cache=False, nogil=True, inline=inline, error_model="numpy", **opts)(fn)


_LINK_ONLY: set = set()
"""Qualified names of the functions whose code numba links into a caller but never runs on its own."""


LINK_ONLY_NUMBA = ("0.68.",)
"""numba series :func:`mark_link_only`'s patch of numba's code library was written and tested for."""


def link_only_supported(numba) -> bool:
    """Whether this numba is a series :func:`mark_link_only` knows (:data:`LINK_ONLY_NUMBA`).

    Another numba compiles every callee the standard way: correct, about 1.5x slower to
    compile cold (docs/compile-time.md), and said once as a warning.

    Examples
    --------
    >>> from types import SimpleNamespace as numba_of
    >>> link_only_supported(numba_of(__version__="0.68.1")), link_only_supported(numba_of(__version__="0.70.0"))
    (True, False)
    """
    return str(numba.__version__).startswith(LINK_ONLY_NUMBA)


def mark_link_only(numba, qualname: str) -> None:
    """Compile the function named ``qualname`` to function-optimized LLVM IR only, for linking.

    numba finalizes every compiled function's library: it links the callees' IR in, runs the
    module passes (O3, inlining) over that whole call graph and emits machine code for it.  A
    callee of the engine only ever runs linked into the root's module, which is optimized and
    emitted once more, so at every level of the call graph that work was repeated for nothing
    (docs/compile-time.md: the cold compile's LLVM time 9.5 -> 3.5-3.8 s).  A link-only library
    keeps numba's function passes, skips the module passes and the machine code, and goes to
    numba's disk cache as bitcode (numba's ``'bitcode'`` serialization), so that another root
    compiled later (the batch kernel after the engine's run) links it without compiling it.  The
    root's one O3 pass inlines less deeply than the repeated ones did: the warm paper hybrid4
    run is ~10 % slower (0.90 -> 1.00 ms), still 2.4x faster than before the flat data.
    """
    from numba.core import codegen

    _LINK_ONLY.add(qualname)
    cls = codegen.JITCodeLibrary
    if getattr(cls, "_gtsctl_link_only", False):
        return
    finalize, optimize, set_env = cls._finalize_final_module, cls._optimize_final_module, codegen.JITCPUCodegen.set_env

    def _optimize_final_module(self):
        if self.name not in _LINK_ONLY:
            optimize(self)

    def _finalize_final_module(self):
        if self.name not in _LINK_ONLY:
            return finalize(self)
        self._finalize_dynamic_globals()
        self._verify_declare_only_symbols()
        self._finalized = True

    def _set_env(self, env_name, env):
        if self._engine.get_global_value_address(env_name):  # 0: a link-only library, never run on its own
            set_env(self, env_name, env)

    serialize = cls.serialize_using_object_code

    def serialize_using_object_code(self):
        # numba's disk cache keeps a link-only library as its bitcode (numba's own 'bitcode' kind):
        # loaded, it is linked into a new root without being compiled again
        if self.name in _LINK_ONLY:
            return self.serialize_using_bitcode()
        return serialize(self)

    cls._optimize_final_module = _optimize_final_module
    cls._finalize_final_module = _finalize_final_module
    cls.serialize_using_object_code = serialize_using_object_code
    codegen.JITCPUCodegen.set_env = _set_env
    cls._gtsctl_link_only = True


def nonliteral(numba, dispatcher):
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

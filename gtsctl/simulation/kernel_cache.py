"""Where the compiled kernels live, the key that names them, and the line a user sees while they compile.

numba caches a compiled function next to its source file (``__pycache__``) and keys it on
the *text* of that file: a docstring edit recompiles everything, and a read-only install
falls back to a cache the user cannot see.  gtsctl compiles copies of its kernels
(:mod:`gtsctl.simulation.hybrid.compiled`); each copy is
*anchored* here to a source file of its own, written once into gtsctl's cache folder and
named by :func:`graph_key`, the hash of what the code means:

* the byte code of every function in the call graph, without docstrings and line
  numbers (so comments, blank lines, docstrings and line numbers do not count);
* the values of the constants the functions read (numba freezes them into the machine
  code: ``TINY_SPEED``, the Runge-Kutta tableau, guard indices);
* the names rebound by the compiler (``overrides``).

The cache folder (:func:`cache_root`) is ``$GTSCTL_CACHE_DIR``, else ``$NUMBA_CACHE_DIR``,
else the user's cache folder (``$XDG_CACHE_HOME`` or ``~/.cache``), else the temporary
folder: the first that is writable.  The package folder is never written, so a read-only
install (a system site-packages, a container image) caches as well as an editable one.

While a kernel compiles, :func:`compile_notice` prints one line to stderr (a terminal or a
notebook): what compiles, that it happens once per install, and about how long it takes.
"""

from __future__ import annotations

import ast
import contextlib
import hashlib
import inspect
import marshal
import os
import sys
import tempfile
import textwrap
import time
import types
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

__all__ = ["CACHE_ENV", "ABOUT_SECONDS", "cache_root", "graph_key", "source_key", "anchor", "compile_notice",
           "ensure_compiled"]

CACHE_ENV = "GTSCTL_CACHE_DIR"
"""Environment variable naming gtsctl's folder for compiled kernels (a lab server, a container)."""

ABOUT_SECONDS = {"event engine": 15, "event engine batch kernel": 20, "fast path": 12}
"""What the notice announces [s]: measured cold compiles on a 2-core machine (README, Speed)."""

_ROOT: list = []  # the resolved cache folder (None: nothing writable), once per process
_ENSURED: set = set()  # ids of the dispatchers ensure_compiled has compiled or loaded


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError:
        return False
    return True


def cache_root() -> Path | None:
    """gtsctl's folder for compiled kernels, or None if no candidate is writable.

    Returns
    -------
    pathlib.Path or None
        The first writable of ``$GTSCTL_CACHE_DIR``, ``$NUMBA_CACHE_DIR/gtsctl``,
        ``$XDG_CACHE_HOME/gtsctl`` (default ``~/.cache/gtsctl``) and
        ``<tmp>/gtsctl-<uid>``; None when none is (the kernels then compile in every process).

    See Also
    --------
    anchor : puts a kernel's copy there.

    Examples
    --------
    >>> import os, tempfile
    >>> from gtsctl.simulation import kernel_cache
    >>> folder = tempfile.mkdtemp()
    >>> os.environ[kernel_cache.CACHE_ENV] = folder; kernel_cache._ROOT.clear()
    >>> str(cache_root()) == folder
    True
    >>> del os.environ[kernel_cache.CACHE_ENV]; kernel_cache._ROOT.clear()
    """
    if _ROOT:
        return _ROOT[0]
    candidates = []
    if os.environ.get(CACHE_ENV):
        candidates.append(Path(os.environ[CACHE_ENV]))
    if os.environ.get("NUMBA_CACHE_DIR"):
        candidates.append(Path(os.environ["NUMBA_CACHE_DIR"]) / "gtsctl")
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    candidates.append(Path(xdg) / "gtsctl")
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    candidates.append(Path(tempfile.gettempdir()) / f"gtsctl-{uid}")
    root = next((c for c in candidates if _writable(c)), None)
    _ROOT.append(root)
    return root


def _strip_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Module)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


def _normalized_tree(fn) -> ast.AST | None:
    try:
        source = textwrap.dedent(inspect.getsource(fn))
        return _strip_docstrings(ast.parse(source))
    except (OSError, TypeError, SyntaxError):  # no source (exec'd, a doctest): the byte code below
        return None


def source_key(fn) -> bytes:
    """What a function means, as bytes: its byte code without docstring and line numbers.

    Comments, blank lines, docstrings and line numbers are not in it; a change of any
    expression, name or constant is.  It is read off the code object that numba compiles
    (not the file), so it cannot disagree with what runs.

    Parameters
    ----------
    fn : function

    Returns
    -------
    bytes

    See Also
    --------
    graph_key : the key of a whole call graph.

    Examples
    --------
    Two definitions that differ in docstring, comment and first line, and a third that
    differs in one constant:

    >>> a, b, c = {}, {}, {}
    >>> exec("def f(x):\\n    'one docstring'\\n    return x + 1", a)
    >>> exec("\\n\\n# a comment\\ndef f(x):\\n    'another'\\n    return x + 1", b)
    >>> exec("def f(x):\\n    return x + 2", c)
    >>> source_key(a["f"]) == source_key(b["f"]), source_key(a["f"]) == source_key(c["f"])
    (True, False)
    """
    return _code_key(fn.__code__)


def _code_key(code) -> bytes:
    consts = tuple(_code_key(c) if isinstance(c, types.CodeType) else c for c in code.co_consts)
    if consts and isinstance(consts[0], str) and code.co_flags & inspect.CO_NEWLOCALS:
        consts = (None,) + consts[1:]  # the docstring slot of a function
    stripped = code.replace(co_firstlineno=1, co_linetable=b"", co_filename="", co_consts=())
    return marshal.dumps(stripped) + repr(consts).encode()


def _value_key(value) -> bytes | None:
    """The part of a global's value the compiled code depends on (None: not a constant)."""
    if isinstance(value, (types.ModuleType, types.FunctionType)):
        return None  # modules: numpy/math themselves; kernels: in the graph
    if isinstance(value, np.ndarray):
        return f"ndarray {value.dtype} {value.shape}".encode() + value.tobytes()
    if isinstance(value, (bool, int, float, complex, str, bytes, type(None))):
        return repr(value).encode()
    if isinstance(value, tuple):
        parts = [_value_key(v) for v in value]
        return b"(" + b",".join(p if p is not None else b"?" for p in parts) + b")"
    if isinstance(value, type):
        return f"class {value.__module__}.{value.__qualname__} {getattr(value, '_fields', '')}".encode()
    py_func = getattr(value, "py_func", None)
    if py_func is not None:  # a numba dispatcher (the scalar np.where of the shim)
        return b"dispatcher " + source_key(py_func)
    return f"object {type(value).__module__}.{type(value).__qualname__}".encode()


def _global_names(code) -> set:
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _global_names(const)
    return names


def graph_key(graph: Iterable, overrides: Mapping[str, Any] | None = None, extra: Iterable = ()) -> str:
    """The key of a call graph's compiled code: 12 hexadecimal digits.

    Parameters
    ----------
    graph : iterable of function
        Every function the compiler will see (e.g. ``compile.call_graph(roots)``).
    overrides : mapping of str to object, optional
        Global names rebound in the copies; a value rebound to a kernel counts by that
        kernel's name (the kernel itself is in ``graph``), any other by its value.
    extra : iterable of function
        Helpers compiled alongside (the numpy shim's scalar ``where``).

    Returns
    -------
    str

    See Also
    --------
    source_key : one function's part.

    Examples
    --------
    The engine's key does not change with a docstring; it changes with a constant it reads:

    >>> from gtsctl.simulation.hybrid import compiled, engine
    >>> from gtsctl.simulation.hybrid.gts import gts_model
    >>> model = gts_model("hybrid4")
    >>> graph = compiled._graph([engine.engine_run], model.overrides())
    >>> key = graph_key(graph, model.overrides())
    >>> len(key), key == graph_key(graph, model.overrides())
    (12, True)
    >>> key == graph_key(graph, dict(model.overrides(), DECL_N_GUARDS=3))
    False
    """
    overrides = dict(overrides or {})
    h = hashlib.sha256()
    for fn in list(graph) + list(extra):
        h.update(f"{fn.__module__}.{fn.__qualname__}\0".encode())
        h.update(source_key(fn))
        for name in sorted(_global_names(fn.__code__)):
            if name in overrides:
                value = overrides[name]
            elif name in fn.__globals__:
                value = fn.__globals__[name]
            else:
                continue
            if isinstance(value, types.FunctionType):
                h.update(f"{name}->{value.__module__}.{value.__qualname__}\0".encode())
                continue
            part = _value_key(value)
            if part is not None:
                h.update(name.encode() + b"=" + part + b"\0")
    return h.hexdigest()[:12]


def _source_text(graph) -> str:
    parts = ["# gtsctl: the kernels compiled under this key, without docstrings (read-only; written once).\n"]
    for fn in graph:
        tree = _normalized_tree(fn)
        body = ast.unparse(tree) if tree is not None else "# (no source)"
        parts.append(f"\n# ---- {fn.__module__}.{fn.__qualname__}\n{body}\n")
    return "".join(parts)


def anchor(copies: Mapping[int, Any], graph: list, key: str, label: str) -> bool:
    """Point each copy's code at a source file of its own, so numba caches it by ``key``.

    The file ``<cache_root>/<label>-<key>/kernels.py`` holds the normalized source of
    ``graph``; it is written once and never changed, so numba's cache index (keyed on that
    file's contents and on each function's first line) stays valid across docstring edits,
    reinstalls and read-only package folders.  Each copy's first line becomes its place
    in ``graph``.

    Parameters
    ----------
    copies : mapping of int to function
        ``id(original) -> plain copy`` (before jitting), for the originals in ``graph``.
    graph : list of function
        The originals, in the stable order of the graph walk.
    key : str
        :func:`graph_key` of the graph.
    label : str
        A readable prefix of the folder name (``engine``, ``fastpath``).

    Returns
    -------
    bool
        False when no cache folder is writable (the copies are left as they are).

    See Also
    --------
    cache_root, graph_key

    Examples
    --------
    >>> import os, tempfile, types
    >>> from gtsctl.simulation import kernel_cache
    >>> from gtsctl.models.friction import switching_speed
    >>> os.environ[kernel_cache.CACHE_ENV] = tempfile.mkdtemp(); kernel_cache._ROOT.clear()
    >>> copy = types.FunctionType(switching_speed.__code__, {})
    >>> anchor({id(switching_speed): copy}, [switching_speed], "0123456789ab", "demo")
    True
    >>> os.path.basename(os.path.dirname(copy.__code__.co_filename)), copy.__code__.co_firstlineno
    ('demo-0123456789ab', 1)
    >>> del os.environ[kernel_cache.CACHE_ENV]; kernel_cache._ROOT.clear()
    """
    root = cache_root()
    if root is None:
        return False
    folder = root / f"{label}-{key}"
    path = folder / "kernels.py"
    try:
        if not path.exists():
            folder.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=folder, prefix=".kernels-", suffix=".py")
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(_source_text(graph))
            os.replace(tmp, path)  # a concurrent writer writes the same text
    except OSError:
        return False
    for line, fn in enumerate(graph, start=1):
        copy = copies[id(fn)]
        copy.__code__ = copy.__code__.replace(co_filename=str(path), co_firstlineno=line)
    return True


def is_cached(dispatcher) -> bool:
    """True if numba's disk cache holds an entry for ``dispatcher`` (it loads, not compiles)."""
    try:
        return os.path.exists(dispatcher._cache._cache_file._index_path)
    except AttributeError:  # another numba's internals, or no cache: say it compiles
        return False


@contextlib.contextmanager
def compile_notice(dispatcher, what: str, stream=None):
    """One line on stderr while ``dispatcher`` compiles; silent when it loads from the cache.

    Parameters
    ----------
    dispatcher : numba dispatcher
        The root about to be compiled (or loaded).
    what : str
        What compiles, a key of :data:`ABOUT_SECONDS` (the line says about how long).
    stream : file, optional
        Where the line goes (default ``sys.stderr``: the terminal, or the notebook's cell).

    Returns
    -------
    contextlib.AbstractContextManager
        Around the compile; the line is finished (``done in N s``) when the block ends.

    See Also
    --------
    gtsctl.simulation.hybrid.worker.call_interruptible : compiles through it.

    Examples
    --------
    >>> import io
    >>> class Fresh: pass                     # not a dispatcher with a cache: announced
    >>> out = io.StringIO()
    >>> with compile_notice(Fresh(), "event engine", stream=out):
    ...     pass
    >>> out.getvalue().startswith("gtsctl: compiling the event engine (once per install, about 15 s")
    True
    """
    if is_cached(dispatcher):
        yield
        return
    stream = sys.stderr if stream is None else stream
    about = ABOUT_SECONDS.get(what)
    when = f"about {about} s" if about else "a while"
    stream.write(f"gtsctl: compiling the {what} (once per install, {when}; `gtsctl warmup` does it ahead) ...")
    stream.flush()
    t0 = time.perf_counter()
    try:
        yield
    except BaseException:
        stream.write(" stopped\n")
        stream.flush()
        raise
    stream.write(f" done in {time.perf_counter() - t0:.0f} s\n")
    stream.flush()


def ensure_compiled(dispatcher, args: tuple, what: str) -> None:
    """Compile (or load) ``dispatcher`` for the types of ``args`` now, with the notice.

    A plain function (the scipy back end, a plain-Python copy) is left alone.

    Parameters
    ----------
    dispatcher : numba dispatcher or function
        The compiled root about to be called with ``args``.
    args : tuple
        The call's arguments (only their numba types are used).
    what : str
        What compiles (:data:`ABOUT_SECONDS`).

    Returns
    -------
    None

    See Also
    --------
    compile_notice

    Examples
    --------
    >>> ensure_compiled(len, ([1, 2],), "fast path")   # not a dispatcher: nothing to do
    """
    compile_ = getattr(dispatcher, "compile", None)
    typeof = getattr(dispatcher, "typeof_pyval", None)
    if compile_ is None or typeof is None or id(dispatcher) in _ENSURED:
        return  # typing the arguments costs ~0.1 ms: once per dispatcher and process
    sig = tuple(typeof(a) for a in args)
    if sig not in dispatcher.overloads:
        with compile_notice(dispatcher, what):
            compile_(sig)
    _ENSURED.add(id(dispatcher))

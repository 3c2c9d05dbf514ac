"""The code fingerprint of a sweep's manifest: which version of the computing sources made its values.

:func:`code_fingerprint` hashes the syntax trees (without docstrings and positions) of the
modules that compute a sweep's values; ``gtsctl sweep --resume`` refuses to mix two of them.
"""

from __future__ import annotations

import ast
import contextlib
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

__all__ = ["code_fingerprint"]

_NOT_COMPUTING = ("cli/", "reprs.py", "paper.py", "linearization/", "sweep/run.py", "sweep/store.py",
                  "sweep/plot.py", "sweep/__init__.py", "sweep/fingerprint.py")


def code_fingerprint() -> str:
    """SHA-256 of the gtsctl sources that compute a sweep's values (models, simulation, limit
    cycles, parameters, the spec's point generation, ...; not the CLI, the store or the plot).

    A resumed sweep must run the same code as its first part, or its table would mix two
    versions (say, before and after an engine change).  What counts is each module's syntax
    tree without docstrings: a docstring, a comment, a blank line or a moved line does not
    change the fingerprint, so a documentation release does not refuse a sweep begun before it.
    The normalized trees' digests are kept by the sha256 of each module's bytes (in this process
    and in a small JSON file of the kernel cache folder): parsing the sources costs ~0.8 s, once
    per version of them.

    Returns
    -------
    str
        64 hexadecimal digits.

    See Also
    --------
    SweepStore : keeps it in the manifest.

    Examples
    --------
    >>> fp = code_fingerprint()
    >>> len(fp), fp == code_fingerprint()
    (64, True)
    """
    import gtsctl

    root = Path(gtsctl.__file__).resolve().parent
    known = _digest_cache()
    h = hashlib.sha256()
    used = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel.startswith(_NOT_COMPUTING):
            continue
        source = path.read_bytes()
        raw = hashlib.sha256(source).hexdigest()
        digest = _DIGESTS.get(raw) or known.get(raw) or hashlib.sha256(_normalized_module(source)).hexdigest()
        _DIGESTS[raw] = used[raw] = digest
        h.update(rel.encode() + b"\0" + digest.encode() + b"\0")
    if any(k not in known for k in used):
        _save_digest_cache(known, used)
    return h.hexdigest()


_DIGESTS: dict[str, str] = {}
"""sha256 of a module's bytes -> sha256 of its normalized tree (this process)."""
_DIGEST_CACHE_SIZE = 2000
"""Entries kept in the on-disk digest cache (several checkouts share it)."""


def _digest_file() -> Path | None:
    from gtsctl.simulation.kernel_cache import cache_root

    root = cache_root()
    # ast.dump's text depends on the Python version: one file per version
    return None if root is None else root / f"fingerprint-py{sys.version_info[0]}{sys.version_info[1]}.json"


def _digest_cache() -> dict[str, str]:
    """The on-disk map of :data:`_DIGESTS` (parsing and dumping ~60 modules costs ~0.8 s, a sha256 of their
    bytes ~1 ms: a sweep's start reads the digests of sources it has seen); {} if none or unreadable."""
    try:
        path = _digest_file()
        data = json.loads(path.read_text()) if path is not None and path.is_file() else {}
    except (OSError, ValueError):
        return {}
    return {k: v for k, v in data.items() if isinstance(k, str) and isinstance(v, str)} if isinstance(data, dict) else {}


def _save_digest_cache(known: dict[str, str], used: dict[str, str]) -> None:
    """Write ``used`` and the newest of ``known`` back (atomically; a failure only costs the next start)."""
    path = _digest_file()
    if path is None:
        return
    rest = [(k, v) for k, v in known.items() if k not in used]
    merged = dict(rest[max(0, len(rest) - (_DIGEST_CACHE_SIZE - len(used))):])
    merged.update(used)
    try:
        fd, tmp = tempfile.mkstemp(prefix=".fingerprint-", dir=path.parent)
        try:
            with os.fdopen(fd, "w") as f:
                json.dump(merged, f)
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
    except OSError:
        pass


def _normalized_module(source: bytes) -> bytes:
    """A module's syntax tree without docstrings and positions (its bytes, if it does not parse)."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return source
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body \
                and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant) \
                and isinstance(node.body[0].value.value, str):
            node.body = node.body[1:] or [ast.Pass()]
    return ast.dump(tree, include_attributes=False).encode()

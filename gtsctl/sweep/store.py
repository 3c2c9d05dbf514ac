"""Where a sweep's results live: a folder of per-chunk ``.npz`` files and a ``manifest.json``.

Layout of ``DIR``::

    manifest.json          the canonical spec, its SHA-256, the point count, chunk size and columns
    chunks/c000000.npz     one file per finished chunk: one array per column (index, parameters,
                           metrics, status, reason), numpy's own format, no pickle
    summary.json           written when the sweep is complete (time, points/s, failures)

Every file is written to a temporary name in its folder, flushed, fsync'ed and renamed over
its final name with :func:`os.replace` (atomic on POSIX and Windows): a reader -- or a
resumed sweep after ``kill -9`` -- sees a chunk whole or not at all.  Only the process that
runs the sweep writes; workers return their columns to it.

Why ``.npz`` + a manifest and not Parquet: it needs nothing beyond numpy (pyarrow is a
~40 MB wheel), a chunk is a plain dict of arrays that ``numpy.load`` reads without pickle,
and :func:`load_results` gives a pandas DataFrame (or a structured array) in one call; Dask
users can wrap :func:`chunk_files` + :func:`read_chunk` in ``dask.delayed``
(``docs/sweeps.md``).
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.sweep.fingerprint import code_fingerprint  # the manifest's "code" (API here too)

__all__ = ["SweepStore", "atomic_write_bytes", "load_results", "read_chunk", "chunk_files", "to_table",
           "code_fingerprint", "FORMAT"]

FORMAT = "gtsctl-sweep/1"
_CHUNK = re.compile(r"^c(\d{6,})\.npz$")


def _file_mode() -> int:
    """Mode of a new file under the current umask (``mkstemp`` alone would leave 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def atomic_write_bytes(path: Path, write) -> None:
    """Write a file atomically: ``write(fileobj)`` into a temporary file beside ``path``, fsync, rename.

    The file gets the usual permissions (0666 less the umask, as ``open`` gives), not the
    0600 of the temporary file.  On any error (a full disk, an interrupt) the temporary file
    is removed and ``path`` is left as it was.

    (A sweep-local helper: the CLI hardening work may grow a shared one; this module needs
    only this.)

    Parameters
    ----------
    path : Path
        The final file.
    write : callable
        ``write(fileobj)`` writes the contents (binary).

    See Also
    --------
    SweepStore : writes every chunk and the manifest with it.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "a.bin"
    >>> atomic_write_bytes(path, lambda fh: fh.write(b"abc"))
    >>> path.read_bytes(), sorted(p.name for p in path.parent.iterdir())   # no temporary file left
    (b'abc', ['a.bin'])
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            os.fchmod(f.fileno(), _file_mode())
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _json_bytes(obj: Any) -> bytes:
    return (json.dumps(obj, indent=1, allow_nan=True) + "\n").encode()


def chunk_files(folder: str | Path) -> dict[int, Path]:
    """Finished chunk files of a sweep folder, by chunk number.

    Parameters
    ----------
    folder : str or Path
        A sweep folder.

    Returns
    -------
    dict of int to Path

    See Also
    --------
    read_chunk, load_results

    Examples
    --------
    >>> from gtsctl.sweep.run import run_sweep
    >>> spec = {"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...         "parameters": {"J_l_error": [-0.1, 0.1]}}
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp()) / "sweep"
    >>> _ = run_sweep(spec, folder, progress=False)
    >>> [p.name for p in chunk_files(folder).values()]   # two points: one chunk of 64
    ['c000000.npz']
    """
    d = Path(folder) / "chunks"
    if not d.is_dir():
        return {}
    out = {}
    for p in d.iterdir():
        m = _CHUNK.match(p.name)
        if m:
            out[int(m.group(1))] = p
    return dict(sorted(out.items()))


def read_chunk(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of one chunk file.

    Parameters
    ----------
    path : str or Path
        A chunk file.

    Returns
    -------
    dict of str to ndarray

    See Also
    --------
    chunk_files

    Examples
    --------
    >>> from gtsctl.sweep.run import run_sweep
    >>> spec = {"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...         "parameters": {"J_l_error": [-0.1, 0.1]}}
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp()) / "sweep"
    >>> _ = run_sweep(spec, folder, progress=False)
    >>> chunk = read_chunk(chunk_files(folder)[0])
    >>> chunk["J_l_error"].tolist(), chunk["status"].tolist()
    ([-0.1, 0.1], [0, 0])
    """
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


class SweepStore:
    """A sweep folder: create it for a spec, or open it to resume; write chunks atomically.

    Parameters
    ----------
    folder : path
    manifest : dict
        What the folder must describe: ``spec`` (canonical), ``digest``, ``n_points``,
        ``chunk_size``, ``columns``, ``code`` (:func:`code_fingerprint`).
    resume : bool
        Continue a sweep already in ``folder`` (its manifest must match); without it a
        folder that holds a sweep is refused.

    Raises
    ------
    GtsctlInputError
        The folder holds another sweep (or one to resume with a changed spec), or cannot be
        written.

    See Also
    --------
    gtsctl.sweep.run.run_sweep : creates it for ``out``.
    load_results : reads the folder back.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> store = SweepStore(pathlib.Path(tempfile.mkdtemp()) / "s", {"n_points": 0})
    >>> store.folder.name
    's'
    """

    def __init__(self, folder: str | Path, manifest: dict, resume: bool = False):
        from gtsctl.sweep.spec import first_difference

        self.folder = Path(folder)
        self._created: list[Path] = []
        self.written_now = 0  # chunks written by this process: a failure before the first leaves no trace
        self.manifest_path = self.folder / "manifest.json"
        self.chunk_dir = self.folder / "chunks"
        if self.folder.exists() and not self.folder.is_dir():
            raise GtsctlInputError(f"--out {str(self.folder)!r} is a file, not a folder")
        if self.manifest_path.exists():
            if not resume:
                raise GtsctlInputError(f"--out {str(self.folder)!r} already holds a sweep (manifest.json): "
                                       "pass --resume to finish it, or choose another folder")
            try:
                old = json.loads(self.manifest_path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise GtsctlInputError(f"--resume: cannot read {str(self.manifest_path)!r} ({exc})") from None
            if old.get("format") != FORMAT:
                raise GtsctlInputError(f"--resume: {str(self.manifest_path)!r} is not a {FORMAT} manifest")
            # the code first: a changed default (a metric added to a study's list) changes the
            # canonical spec too, and the message must name the cause, not blame the spec
            if "code" in manifest and old.get("code") != manifest["code"]:
                raise GtsctlInputError(f"--resume refused: gtsctl's computing code changed since the sweep in "
                                       f"{str(self.folder)!r} began (the table would mix two versions); "
                                       "run it again in another folder")
            if old.get("digest") != manifest["digest"]:
                key = first_difference(old.get("spec"), manifest["spec"]) or "the spec"
                raise GtsctlInputError(f"--resume refused: the spec changed since the sweep in "
                                       f"{str(self.folder)!r} began (first difference at {key}); "
                                       "use the original spec or another --out")
            for k in ("n_points", "chunk_size"):
                if old.get(k) != manifest[k]:
                    raise GtsctlInputError(f"--resume refused: {k} = {manifest[k]} differs from the sweep's "
                                           f"{old.get(k)} in {str(self.folder)!r}")
            self.manifest = old
        else:
            # what this run creates, removed again by discard() if it writes no chunk
            self._created = [d for d in reversed((self.chunk_dir, *self.chunk_dir.parents)) if not d.exists()]
            try:
                self.chunk_dir.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                self._remove_created()
                raise GtsctlInputError(f"--out {str(self.folder)!r}: cannot create the folder "
                                       f"({exc.strerror or exc})") from None
            if not os.access(self.folder, os.W_OK):
                self._remove_created()
                raise GtsctlInputError(f"--out {str(self.folder)!r} is not writable")
            self.manifest = {"format": FORMAT, **manifest}
            self._created.append(self.manifest_path)
            try:
                self._write(self.manifest_path, lambda f: f.write(_json_bytes(self.manifest)))
            except BaseException:
                self._remove_created()
                raise
        self.chunk_dir.mkdir(exist_ok=True)
        for p in self.chunk_dir.glob(".*.tmp"):  # left by a process killed mid-write
            p.unlink(missing_ok=True)

    def _write(self, path: Path, write) -> None:
        """:func:`atomic_write_bytes`, with an OSError (a full disk, a read-only folder) as one line."""
        try:
            atomic_write_bytes(path, write)
        except OSError as exc:
            raise GtsctlInputError(f"--out {str(self.folder)!r}: cannot write {path.relative_to(self.folder)} "
                                   f"({exc.strerror or exc})") from None

    def _remove_created(self) -> None:
        for p in reversed(self._created):  # the manifest, then the folders, innermost first
            try:
                p.unlink() if p == self.manifest_path else p.rmdir()
            except OSError:
                pass
        self._created = []

    def discard(self) -> bool:
        """After a failure: remove what creating this store made (the manifest, ``chunks/``, the
        folder if it was new), if no chunk was written since; return whether it did.  A resumed
        folder, or one with chunks of this run, is kept (``--resume`` finishes it)."""
        if self.written_now or not self._created:
            return False
        self._remove_created()
        return True

    def done(self) -> set[int]:
        """Numbers of the chunks already written."""
        return set(chunk_files(self.folder))

    def write_chunk(self, chunk: int, columns: dict[str, np.ndarray]) -> None:
        """Write one chunk's columns atomically (``chunks/c{chunk:06d}.npz``)."""
        path = self.chunk_dir / f"c{chunk:06d}.npz"
        self._write(path, lambda f: np.savez(f, **columns))
        self.written_now += 1

    def write_summary(self, summary: dict) -> None:
        """Write ``summary.json`` atomically."""
        self._write(self.folder / "summary.json", lambda f: f.write(_json_bytes(summary)))


def to_table(columns: dict[str, np.ndarray], as_frame: bool | None = None):
    """A pandas DataFrame of the columns (if pandas is installed and ``as_frame`` is not False),
    else a numpy structured array with the same fields.

    Parameters
    ----------
    columns : dict of str to ndarray
        Equal-length columns.
    as_frame : bool, optional
        True: a DataFrame (pandas needed); False: a structured array; None: a DataFrame if
        pandas is installed.

    Returns
    -------
    pandas.DataFrame or numpy structured array

    See Also
    --------
    load_results

    Examples
    --------
    >>> import numpy as np
    >>> to_table({"gap": np.array([0.001, 0.002])}, as_frame=False)["gap"].tolist()
    [0.001, 0.002]
    """
    if as_frame is not False:
        try:
            import pandas as pd
        except ImportError:
            if as_frame:
                from gtsctl.errors import MissingDependencyError

                raise MissingDependencyError("as_frame=True needs pandas (pip install pandas)") from None
        else:
            return pd.DataFrame({k: v for k, v in columns.items()})
    names = list(columns)
    n = len(next(iter(columns.values()))) if columns else 0
    arr = np.empty(n, dtype=[(k, columns[k].dtype) for k in names])
    for k in names:
        arr[k] = columns[k]
    return arr


def load_results(folder: str | Path, as_frame: bool | None = None, partial: bool = False):
    """The table of a sweep folder, one row per point in point order.

    Parameters
    ----------
    folder : path
        A folder written by :func:`gtsctl.sweep.run_sweep` / ``gtsctl sweep``.
    as_frame : bool, optional
        None: a DataFrame if pandas is installed, else a structured array; True / False force it.
    partial : bool
        Accept an unfinished sweep (the rows written so far).

    Returns
    -------
    pandas.DataFrame or numpy structured array
        Columns as :func:`gtsctl.sweep.studies.column_dtypes`.

    Raises
    ------
    GtsctlInputError
        Not a sweep folder, a chunk missing (and not ``partial``), or rows that do not
        number the points exactly once.

    See Also
    --------
    gtsctl.sweep.run.run_sweep : writes the folder.

    Examples
    --------
    >>> from gtsctl.sweep.run import run_sweep
    >>> spec = {"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...         "parameters": {"J_l_error": [-0.1, 0.1]}}
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp()) / "sweep"
    >>> _ = run_sweep(spec, folder, progress=False)
    >>> load_results(folder, as_frame=False)["J_l_error"].tolist()
    [-0.1, 0.1]
    """
    folder = Path(folder)
    try:
        manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise GtsctlInputError(f"{str(folder)!r} is not a sweep folder (no readable manifest.json)") from None
    files = chunk_files(folder)
    n_chunks = -(-manifest["n_points"] // manifest["chunk_size"])
    missing = sorted(set(range(n_chunks)) - set(files))
    if missing and not partial:
        raise GtsctlInputError(f"{str(folder)!r}: {len(missing)} of {n_chunks} chunks missing (first: {missing[0]}); "
                               "finish it with --resume, or load with partial=True")
    names = [c[0] for c in manifest["columns"]]
    parts = [read_chunk(files[k]) for k in sorted(files)]
    if parts:
        columns = {k: np.concatenate([p[k] for p in parts]) for k in names}
    else:
        columns = {k: np.zeros(0, dtype=dt) for k, dt in manifest["columns"]}
    index = columns["index"]
    if np.any(np.diff(index) <= 0) or (not partial and not np.array_equal(index, np.arange(manifest["n_points"]))):
        raise GtsctlInputError(f"{str(folder)!r}: the rows do not number the points 0..{manifest['n_points'] - 1} "
                               "exactly once")
    return to_table(columns, as_frame)

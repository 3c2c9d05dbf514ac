"""Output files of the CLI: checked before a run, written atomically, or not at all.

Every file a subcommand writes goes through :func:`atomic_output`: the data go to a
temporary file in the same folder (``.NAME.XXXXXXXX.tmp``), which replaces ``NAME`` with
:func:`os.replace` only once it is complete.  On an error, a full disk or an interrupt
(Ctrl-C, SIGTERM) the temporary file is removed and an existing ``NAME`` is left as it
was: a reader sees the old file or the new one, never half of one.

:func:`check_outputs` validates every output path of a command *before* the run, so a
bad second path (``--csv ok.csv --plot /proc/x.png``) fails without writing the first.
The name ``-`` stands for standard output where a command allows it (``--csv -``).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import IO, Iterator

from gtsctl.errors import GtsctlInputError

__all__ = ["STDOUT", "check_output", "check_outputs", "OutputTransaction", "atomic_output", "save_figure_atomic",
           "replace_into"]

STDOUT = "-"
"""The output name that means standard output (only where a command says so)."""

_TMP_PREFIX = "."
_TMP_SUFFIX = ".tmp"


def _describe(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def check_output(path: str, option: str, *, allow_stdout: bool = False) -> Path | None:
    """Fail now, before a run, if ``path`` cannot be written; ``None`` for ``-`` (stdout).

    The folder must exist and accept a new file there: this is tried (a temporary file is
    created and removed), because permission bits do not tell the truth for root, a
    read-only mount or a full disk.  An existing ``path`` must be a regular file (a
    folder, a device or a FIFO is refused: replacing it would be a surprise).

    Raises
    ------
    GtsctlInputError
        With the option and the path in the message.
    """
    if allow_stdout and path == STDOUT:
        return None
    if not path or not path.strip():
        raise GtsctlInputError(f"{option} {path!r}: cannot write there (an empty file name)")
    p = Path(path)
    if p.exists() or p.is_symlink():
        if p.is_dir():
            raise GtsctlInputError(f"{option} {path!r}: cannot write there (it is a folder)")
        if not p.is_file():
            raise GtsctlInputError(f"{option} {path!r}: cannot write there (it exists and is not a regular file)")
    parent = p.parent
    if not parent.is_dir():
        raise GtsctlInputError(f"{option} {path!r}: cannot write there (folder {str(parent)!r} missing)")
    try:
        fd, probe = tempfile.mkstemp(prefix=f"{_TMP_PREFIX}{p.name}.", suffix=_TMP_SUFFIX, dir=parent)
    except OSError as exc:
        raise GtsctlInputError(f"{option} {path!r}: cannot write there (creating a file in folder "
                               f"{str(parent)!r} failed: {_describe(exc)})") from None
    os.close(fd)
    os.unlink(probe)
    return p


def check_outputs(*outputs: tuple[str | None, str], allow_stdout: tuple[str, ...] = ()) -> dict[str, Path | None]:
    """:func:`check_output` for each ``(path, option)`` whose path is not None.

    Returns ``option -> Path`` (``None`` for stdout).  Two options naming the same file,
    or two asking for standard output, are refused too.
    """
    checked: dict[str, Path | None] = {}
    seen: dict[str, str] = {}
    for path, option in outputs:
        if path is None:
            continue
        p = check_output(path, option, allow_stdout=option in allow_stdout)
        key = STDOUT if p is None else os.path.realpath(p)
        if key in seen:
            what = "standard output" if p is None else repr(path)
            raise GtsctlInputError(f"{option} {path!r}: {seen[key]} writes to {what} already")
        seen[key] = option
        checked[option] = p
    return checked


def _final_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


WRITING = [0]
"""Open :class:`OutputTransaction` blocks: while > 0 an interrupt must unwind (to remove the
temporary files); otherwise the CLI may exit at once (see ``gtsctl.cli._interrupt``)."""


class OutputTransaction:
    """Several output files that appear together or not at all.

    ``with OutputTransaction() as tx:`` then ``with tx.open(path, option) as fh: ...`` for
    each file (or :meth:`save_figure`); each goes to a temporary file next to its
    destination.  Leaving the ``with`` block normally moves them all into place
    (``os.replace``); an exception (a full disk on the second file, Ctrl-C, ...) removes
    every temporary file and leaves every destination as it was.
    """

    def __init__(self) -> None:
        self._staged: list[tuple[str, Path, str]] = []  # (temporary, destination, option)

    def __enter__(self) -> "OutputTransaction":
        WRITING[0] += 1
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                self.commit()
        finally:
            self.discard()
            WRITING[0] -= 1

    @contextlib.contextmanager
    def open(self, path: str | Path, option: str, *, mode: str = "w", **open_kwargs) -> Iterator[IO]:
        """A temporary file for ``path``; an :class:`OSError` becomes a one-line :class:`GtsctlInputError`."""
        path = Path(path)
        try:
            fd, tmp = tempfile.mkstemp(prefix=f"{_TMP_PREFIX}{path.name}.", suffix=_TMP_SUFFIX, dir=path.parent)
            self._staged.append((tmp, path, option))
            os.fchmod(fd, _final_mode())
            with os.fdopen(fd, mode, **open_kwargs) as fh:
                yield fh
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as exc:
            raise GtsctlInputError(f"{option} {str(path)!r}: cannot write the file ({_describe(exc)}); "
                                   f"nothing was written") from None

    def save_figure(self, fig, path: str | Path, option: str = "--plot", **savefig_kwargs) -> None:
        """``fig.savefig`` into a temporary file (format from the suffix, png without one)."""
        path = Path(path)
        fmt = path.suffix.lower().lstrip(".") or "png"
        try:
            with self.open(path, option, mode="wb") as fh:
                fig.savefig(fh, format=fmt, **savefig_kwargs)
        except GtsctlInputError:
            raise
        except ValueError as exc:  # a format matplotlib refuses
            raise GtsctlInputError(f"{option} {str(path)!r}: {str(exc).splitlines()[0]}") from None

    def commit(self) -> None:
        """Move every staged file onto its destination."""
        while self._staged:
            tmp, dest, option = self._staged[0]
            try:
                os.replace(tmp, dest)
            except OSError as exc:
                raise GtsctlInputError(f"{option} {str(dest)!r}: cannot write the file ({_describe(exc)})") from None
            self._staged.pop(0)

    def discard(self) -> None:
        """Remove the temporary files not moved yet."""
        for tmp, _, _ in self._staged:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        self._staged.clear()


@contextlib.contextmanager
def atomic_output(path: str | Path, option: str, *, mode: str = "w", **open_kwargs) -> Iterator[IO]:
    """Open a temporary file next to ``path``; on success it replaces ``path`` atomically.

    ``with atomic_output('a.csv', '--csv') as fh: fh.write(...)``.  Any exception,
    including :class:`KeyboardInterrupt`, removes the temporary file and leaves ``path``
    untouched.  An :class:`OSError` (full disk, read-only folder, ...) becomes a one-line
    :class:`GtsctlInputError` naming ``option`` and ``path``.  One file of an
    :class:`OutputTransaction`.
    """
    with OutputTransaction() as tx, tx.open(path, option, mode=mode, **open_kwargs) as fh:
        yield fh


def save_figure_atomic(fig, path: str | Path, option: str = "--plot", **savefig_kwargs) -> None:
    """``fig.savefig(path)`` atomically (:meth:`OutputTransaction.save_figure`).

    Raises
    ------
    GtsctlInputError
        The file cannot be written (full disk, ...), or matplotlib refuses the format.
    """
    with OutputTransaction() as tx:
        tx.save_figure(fig, path, option, **savefig_kwargs)


def replace_into(staged: dict[Path, Path], option: str) -> None:
    """Move staged complete files onto their destinations (``os.replace``), checked first.

    Every destination is checked before the first move (none may be a folder or a
    non-regular file), so a bad one leaves all of them as they were.

    Parameters
    ----------
    staged : dict
        Destination -> complete temporary file in the same file system.
    """
    for dest in staged:
        if dest.is_dir():
            raise GtsctlInputError(f"{option}: cannot write {str(dest)!r} (a folder of that name is in the way); "
                                   f"nothing was written")
        if dest.exists() and not dest.is_file():
            raise GtsctlInputError(f"{option}: cannot write {str(dest)!r} (it exists and is not a regular file); "
                                   f"nothing was written")
    for dest, src in staged.items():
        try:
            os.replace(src, dest)
        except OSError as exc:
            raise GtsctlInputError(f"{option}: cannot write {str(dest)!r} ({_describe(exc)})") from None

"""CSV export of a simulation result (plots: :mod:`gtsctl.simulation.response`)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import TextIO

import numpy as np

from gtsctl.errors import GtsctlInputError

__all__ = ["CSV_COLUMNS", "write_csv"]

CSV_COLUMNS = ("t", "theta_l", "omega_l", "theta_m", "omega_m", "tau", "mode")
"""Columns of :func:`write_csv`."""


def write_csv(result, path: str | Path | TextIO) -> Path | TextIO:
    """Write a :class:`~gtsctl.simulation.response.GtsResponse` as columns ``t, theta_l, omega_l, theta_m, omega_m, tau, mode``.

    Parameters
    ----------
    result : GtsResponse
    path : str, Path or text stream
        A file name: written atomically (a temporary file in the same folder replaces
        ``path`` once complete; on any error or interrupt ``path`` is left as it was).
        A text stream (``sys.stdout``, an open file): written to it.

    Returns
    -------
    Path or text stream
        Where it was written.

    Raises
    ------
    GtsctlInputError
        If the file cannot be written (the message names the path).

    See Also
    --------
    gtsctl.simulation.response.GtsResponse.to_csv

    Examples
    --------
    >>> import io
    >>> from gtsctl.simulation.simulator import simulate
    >>> buf = io.StringIO()
    >>> _ = write_csv(simulate(t_final=1.0, t_eval=11), buf)
    >>> buf.getvalue().splitlines()[0], len(buf.getvalue().splitlines())   # header + 11 rows
    ('t,theta_l,omega_l,theta_m,omega_m,tau,mode', 12)
    """
    if hasattr(path, "write"):
        _write_rows(result, path)
        return path
    path = Path(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as fh:
            _write_rows(result, fh)
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise GtsctlInputError(f"cannot write CSV file {str(path)!r}: {exc.strerror or exc}") from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    return path


CSV_BLOCK_ROWS = 65_536
"""Rows formatted per write: one ``%`` operation on a block's numbers (about 5 MB of text)."""


def _write_rows(result, fh: TextIO) -> None:
    """The header and the rows, block by block; the text ``csv.writer`` gives (``repr`` of each float, the
    mode as an integer, CRLF line ends), formatted in C: one ``%`` per block, no Python loop per row."""
    rows = np.column_stack([result.t, np.asarray(result.states)[:4].T, result.tau, result.mode])
    line = ",".join(["%r"] * (len(CSV_COLUMNS) - 1) + ["%d"]) + "\r\n"
    fh.write(",".join(CSV_COLUMNS) + "\r\n")
    for start in range(0, rows.shape[0], CSV_BLOCK_ROWS):
        block = rows[start:start + CSV_BLOCK_ROWS]
        fh.write((line * block.shape[0]) % tuple(block.ravel().tolist()))

"""Compact summaries of result and design objects: one HTML table for Jupyter (``_repr_html_``)."""

from __future__ import annotations

import html
from typing import Mapping

__all__ = ["html_summary"]


def html_summary(title: str, rows: Mapping[str, object]) -> str:
    """A two-column HTML table headed ``title``: one row per item of ``rows`` (escaped).

    Parameters
    ----------
    title : str
        Heading.
    rows : mapping
        Label -> value (shown with ``str``).

    Returns
    -------
    str
        HTML.

    See Also
    --------
    gtsctl.simulation.response.GtsResponse._repr_html_ : one of its users.

    Examples
    --------
    >>> html_summary("Design", {"k": "[81, 108, 54, 12]", "M": 81})[:30]
    '<div class="gtsctl-summary"><s'
    """
    cells = "".join(
        f"<tr><th style='text-align:left'>{html.escape(str(k))}</th>"
        f"<td style='text-align:left'>{html.escape(str(v))}</td></tr>"
        for k, v in rows.items()
    )
    return f'<div class="gtsctl-summary"><strong>{html.escape(title)}</strong><table>{cells}</table></div>'

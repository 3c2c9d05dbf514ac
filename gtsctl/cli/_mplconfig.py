"""matplotlib's complaint about an unusable MPLCONFIGDIR, kept off the CLI's stderr.

With ``MPLCONFIGDIR=/proc/nonexistent`` matplotlib logs two warnings at its import ("mkdir -p
failed ...", "Matplotlib created a temporary cache directory ...") and goes on with a temporary
folder: the figure is written all the same.  Two foreign lines would break the CLI's rule of
one line per message (an error after them would be the third), so the CLI drops them (issue 21).
"""

from __future__ import annotations

import logging

__all__ = ["quiet_config_warnings"]

_CONFIG_WARNINGS = ("mkdir -p failed for path", "is not a writable directory",
                    "Matplotlib created a temporary cache directory")
"""The starts of matplotlib's config-folder warnings (matplotlib/__init__.py, _get_config_or_cache_dir)."""


class _ConfigDirFilter(logging.Filter):
    """Drops matplotlib's config-folder warnings; any other record passes."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not any(w in str(record.msg) for w in _CONFIG_WARNINGS)


def quiet_config_warnings() -> None:
    """Drop matplotlib's warnings about an unusable config folder (once per process; idempotent).

    Examples
    --------
    >>> quiet_config_warnings(); quiet_config_warnings()     # before matplotlib is imported
    >>> sum(isinstance(f, _ConfigDirFilter) for f in logging.getLogger("matplotlib").filters)
    1
    """
    logger = logging.getLogger("matplotlib")
    if not any(isinstance(f, _ConfigDirFilter) for f in logger.filters):
        logger.addFilter(_ConfigDirFilter())

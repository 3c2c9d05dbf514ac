"""Plot one metric of a sweep over one or two swept parameters, the sticking region and failures marked."""

from __future__ import annotations

import numpy as np

from gtsctl.errors import GtsctlInputError

__all__ = ["plot_sweep"]


def _column(table, name: str) -> np.ndarray:
    names = list(table.columns) if hasattr(table, "columns") else list(table.dtype.names)
    if name not in names:
        raise GtsctlInputError(f"the sweep table has no column {name!r} (columns: {', '.join(names)})")
    return np.asarray(table[name])


def plot_sweep(table, x: str, y: str | None = None, value: str = "final_error", ax=None, stuck: str = "stuck"):
    """Scatter ``value`` over the parameters ``x`` (and ``y``): colour = value, or value against x.

    Points whose ``stuck`` column is true (at rest off target) carry a black dot; failed
    points (``status`` != 0) are red crosses; the colour scale spans the 1st to 99th
    percentile.  Returns the axes.

    Parameters
    ----------
    table : pandas.DataFrame or numpy structured array
        A sweep table (:func:`gtsctl.sweep.run_sweep`).
    x, y : str
        Swept parameters on the axes (``y`` None: ``value`` on the vertical axis).
    value : str
        The metric shown.
    ax : matplotlib Axes, optional
    stuck : str
        Boolean column that marks the sticking region (ignored if absent).

    Returns
    -------
    matplotlib.axes.Axes

    See Also
    --------
    gtsctl.sweep.run.run_sweep : the table.

    Examples
    --------
    >>> from gtsctl.sweep.run import run_sweep
    >>> table = run_sweep({"study": {"kind": "closed-loop", "plant": "smooth", "points": 101},
    ...                    "parameters": {"J_l_error": [-0.1, 0.1]}}, progress=False)
    >>> ax = plot_sweep(table, "J_l_error")                       # doctest: +SKIP
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize, TwoSlopeNorm

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 5))
    xs, v = _column(table, x), _column(table, value).astype(float)
    status = _column(table, "status")
    ok = status == 0
    names = list(table.columns) if hasattr(table, "columns") else list(table.dtype.names)
    st = np.asarray(table[stuck]).astype(bool) & ok if stuck in names else np.zeros(xs.size, bool)
    size = max(4.0, min(40.0, 4e4 / max(xs.size, 1)))
    if y is None:
        ax.scatter(xs[ok], v[ok], s=size, c="C0", label=value)
        ax.set_ylabel(value)
        ys = v
    else:
        ys = _column(table, y)
        vals = v[ok]
        finite = vals[np.isfinite(vals)]
        norm, cmap = None, "viridis"
        if finite.size:
            lo, hi = np.percentile(finite, [1, 99])  # a few outliers do not wash out the map
            if lo < 0 < hi:
                norm, cmap = TwoSlopeNorm(0.0, lo, hi), "coolwarm"
            elif lo < hi:
                norm = Normalize(lo, hi)
        sc = ax.scatter(xs[ok], ys[ok], c=vals, s=size, cmap=cmap, norm=norm, marker="s", linewidths=0)
        ax.figure.colorbar(sc, ax=ax, label=value, extend="both" if norm is not None else "neither")
        ax.set_ylabel(y)
    if st.any():
        ax.scatter(xs[st], ys[st], s=max(1.0, size / 8), c="k", marker="o", linewidths=0,
                   label=f"{stuck}: at rest off target ({int(st.sum())} of {xs.size})")
    if (~ok).any():
        ax.scatter(xs[~ok], ys[~ok], s=size * 1.6, c="r", marker="x", label=f"failed ({int((~ok).sum())})")
    ax.set_xlabel(x)
    ax.set_title(f"{value} over {x}" + (f" and {y}" if y else "") + f" ({xs.size} points)")
    if st.any() or (~ok).any():
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize="small", frameon=False)
    return ax

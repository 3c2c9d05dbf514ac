"""The machinery of the labs' explorers: controls, a figure recomputed on change, and its fast redraw.

:class:`Explorer` owns one matplotlib figure with named lines; subclasses in
:mod:`gtsctl.labs.explore` say what to compute.  :meth:`Explorer.update` recomputes and
replaces the lines' data; :meth:`Explorer.widget` wraps it in ipywidgets controls.

Redrawing is the costly part (a full matplotlib draw is 40-110 ms, mostly text), so
:meth:`Explorer.render` blits: the axes, ticks, labels and legends are drawn once into a
cached background, and a change only restores it, draws the lines and encodes the PNG
with zlib level 1 (:func:`_png_rgba`).  A background is drawn only for axis limits not seen among the last
``BACKGROUNDS``, and
:meth:`Explorer.update` keeps the limits while the new data fit inside them and fill at
least ``KEEP_FILL`` of each axis.  The changing text (the title with the metrics) is an
ipywidgets HTML label in :meth:`Explorer.widget`, not in the picture.
"""

from __future__ import annotations

import dataclasses
import io
import math
import struct
import zlib
from typing import Any

import numpy as np

__all__ = ["Control", "Explorer", "envelope"]


@dataclasses.dataclass(frozen=True)
class Control:
    """One control of an explorer: a slider (``options`` None) or a dropdown.

    Attributes
    ----------
    name : str
        Keyword of :meth:`Explorer.update`.
    value : float or str
        Initial value.
    low, high, step : float
        Slider range and step (ignored for a dropdown).
    options : tuple of str, optional
        Choices of a dropdown.
    description : str
        Label next to the control.
    log : bool
        A logarithmic slider (``low``, ``high`` are the values, not exponents).

    See Also
    --------
    Explorer : the figure whose ``update`` a control calls.

    Examples
    --------
    >>> c = Control("rho", 10.0, 1.0, 1000.0, 0.05, description="rho [1/(N m)]", log=True)
    >>> c.name, c.options is None
    ('rho', True)
    """

    name: str
    value: Any
    low: float = 0.0
    high: float = 1.0
    step: float = 0.01
    options: tuple | None = None
    description: str = ""
    log: bool = False

    def make(self, continuous: bool = False, value: Any = None):
        """The ipywidgets control at ``value`` (default :attr:`value`); ``continuous`` re-simulates
        while a slider is dragged."""
        import ipywidgets as w

        value = self.value if value is None else value
        desc = self.description or self.name
        style = {"description_width": "initial"}
        if self.options is not None:
            return w.Dropdown(options=list(self.options), value=value, description=desc, style=style)
        if self.log:
            return w.FloatLogSlider(value=value, base=10, min=math.log10(self.low), max=math.log10(self.high),
                                    step=self.step, description=desc, continuous_update=continuous, style=style)
        return w.FloatSlider(value=value, min=self.low, max=self.high, step=self.step, description=desc,
                             continuous_update=continuous, readout_format=".3g", style=style)


class Explorer:
    """A figure whose lines are recomputed from control values.

    Subclasses set :attr:`controls`, build their axes and lines in :meth:`_layout` (lines
    registered in ``self.lines`` by name) and return ``{line name: (x, y)}`` and a title
    from :meth:`compute`.

    Parameters
    ----------
    scale : float, optional
        Pixels of the picture per CSS pixel (default :attr:`scale`, 2: sharp on a
        high-density screen); the widget shows it ``figsize * dpi`` CSS pixels wide.
    **values
        Initial control values by name (see ``controls``); an unknown name is a TypeError.

    See Also
    --------
    gtsctl.labs.explore.BacklashExplorer : the simplest explorer (lab 1).

    Examples
    --------
    A change recomputes the lines and redraws only what changed (one full draw for the
    first picture):

    >>> from gtsctl.labs.explore import BacklashExplorer
    >>> ex = BacklashExplorer()
    >>> png = ex.update(rho=5.0).render()
    >>> png[:8] == b"\\x89PNG\\r\\n\\x1a\\n"
    True
    >>> ex.close()
    """

    controls: tuple[Control, ...] = ()
    figsize = (8.0, 4.0)
    #: CSS pixels per inch of the picture as the widget shows it
    dpi = 80
    #: picture pixels per CSS pixel: the figure is drawn at ``dpi * scale``
    scale = 2.0
    #: re-simulate while a slider moves (False where one change takes longer than ~50 ms)
    continuous = True
    #: keep an axis' limits while the new data fill at least this fraction of it
    KEEP_FILL = 0.4
    #: backgrounds kept, the most recently used (jumping back to earlier limits redraws nothing)
    BACKGROUNDS = 8
    margins = {"left": 0.1, "right": 0.97, "bottom": 0.13, "top": 0.9, "wspace": 0.3, "hspace": 0.15}

    def __init__(self, *, scale: float | None = None, **values):
        if scale is not None:
            if not (isinstance(scale, (int, float)) and 0.5 <= scale <= 4.0):
                raise ValueError(f"{type(self).__name__}: scale must be a number in [0.5, 4], not {scale!r}")
            self.scale = float(scale)
        self.values = {c.name: c.value for c in self.controls}
        unknown = set(values) - set(self.values)
        if unknown:
            raise TypeError(f"{type(self).__name__}: unknown controls {sorted(unknown)}")
        self.values.update(values)
        self.lines: dict[str, Any] = {}
        self.info: dict[str, Any] = {}
        self.title = ""
        # {(renderer, figure box, axis limits): (saved picture, saved legends)}, see render()
        self._backgrounds: dict = {}
        self.redraws = 0  # full draws done by render() (the benchmark reports them)
        self.fig = _own_figure(self.figsize, self.dpi * self.scale)
        self._layout()
        # a fixed layout: constrained layout re-solves on every redraw (half the redraw time)
        self.fig.subplots_adjust(**self.margins)
        for leg in self._legends():
            leg.get_frame().set_alpha(1.0)  # opaque: render() puts their pixels back over the lines
        self.update()

    # -- to override -------------------------------------------------------------------
    def _layout(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def compute(self, **values) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], str]:  # pragma: no cover
        raise NotImplementedError

    def refine(self, **values) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], str] | None:
        """The slow part of a change, if any (lines and a new title), done after the first picture.

        None (the default): everything is in :meth:`compute`.
        """
        return None

    def prefetch(self) -> None:
        """Start computing, in the background, what the next change is likely to ask (default: nothing).

        The widget calls it once it has shown a change's last picture (and once when it is
        built); an explorer whose change is slow computes the other options of a dropdown
        here, so that choosing one shows a computed answer (:class:`~gtsctl.labs.explore.PIDExplorer`).
        """

    # -- machinery ---------------------------------------------------------------------
    def update(self, _refine: bool = True, **changes) -> "Explorer":
        """Set control values, recompute and redraw the lines; returns self.

        ``_refine=False`` leaves out :meth:`refine` (the widget shows the picture first, then
        calls :meth:`refine_now`).
        """
        unknown = set(changes) - set(self.values)
        if unknown:
            raise TypeError(f"{type(self).__name__}: unknown controls {sorted(unknown)}")
        self.values.update(changes)
        self._apply(*self.compute(**self.values))
        if _refine:
            self.refine_now()
        return self

    def set(self, **values) -> "Explorer":
        """Move the controls to ``values``, as a learner would; returns self.

        With a widget (:meth:`widget`) its controls move and its picture is redrawn, so a
        lab cell can show a setting without a second, static copy of the figure; without
        one this is :meth:`update`.
        """
        unknown = set(values) - set(self.values)
        if unknown:
            raise TypeError(f"{type(self).__name__}: unknown controls {sorted(unknown)}")
        boxes = getattr(self, "boxes", None)
        if boxes is None:
            return self.update(**values)
        for name, value in values.items():
            boxes[name].value = value  # the control's observer updates and redraws
        if any(self.values[n] != boxes[n].value for n in values):  # a control that did not change
            self.update(**{n: boxes[n].value for n in values})
            self._show()
            self.prefetch()
        return self

    def __repr__(self) -> str:
        values = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v!r}" for k, v in self.values.items())
        return f"{type(self).__name__}({values}): {self.title}"

    def close(self) -> None:
        """Release the figure's cached pictures (the figure is not pyplot's: nothing else holds it)."""
        self._backgrounds.clear()

    def refine_now(self) -> bool:
        """Apply :meth:`refine` for the current values; False when there is nothing to refine."""
        extra = self.refine(**self.values)
        if extra is None:
            return False
        self._apply(*extra)
        return True

    def _apply(self, data, title) -> None:
        for name, (x, y) in data.items():
            self.lines[name].set_data(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        for ax in self.fig.axes:
            old = (ax.get_xlim(), ax.get_ylim())
            ax.relim()
            ax.autoscale_view()
            if self.title:  # not the first update
                _keep_limits(ax, old, self.KEEP_FILL)
        self.title = title
        # the title stays in the figure for a static display (``ex.fig``); the widget shows
        # it as an HTML label and render() leaves it out of the picture
        self.fig.suptitle(title, fontsize="medium")
        # no draw here: the widget (render()) or a static display (ex.fig) draws it when shown

    def line_data(self, name: str) -> np.ndarray:
        """The (2, n) data of one line, (x; y)."""
        x, y = self.lines[name].get_data()
        return np.vstack([np.asarray(x, dtype=float), np.asarray(y, dtype=float)])

    def render(self, blit: bool = True) -> bytes:
        """The figure as PNG bytes, what the widget shows (fixed margins, no tight bounding box).

        ``blit=True``: the lines drawn on the cached background of the current axis limits
        (drawn when they are new; the last ``BACKGROUNDS`` are kept), without the title, PNG
        at zlib level 1.
        ``blit=False``: a full draw with the title, matplotlib's default PNG (the
        benchmark's reference).
        """
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        canvas = self.fig.canvas
        if not blit or not isinstance(canvas, FigureCanvasAgg):
            buf = io.BytesIO()
            canvas.print_figure(buf, format="png", dpi=self.dpi * self.scale)
            return buf.getvalue()
        if self.fig.dpi != self.dpi * self.scale:
            self.fig.set_dpi(self.dpi * self.scale)
        renderer = canvas.get_renderer()
        key = (id(renderer), tuple(self.fig.bbox.bounds),
               tuple((ax.get_xlim(), ax.get_ylim()) for ax in self.fig.axes))
        if key not in self._backgrounds:
            # what the blit draws must not be in the background too (antialiased edges drawn
            # twice darken): the lines, what lies over them, and the title
            moving = [*self._blit_order(), *([self.fig._suptitle] if self.fig._suptitle else [])]
            shown = [a.get_visible() for a in moving]
            for a in moving:
                a.set_visible(False)
            try:
                canvas.draw()
            finally:
                for a, v in zip(moving, shown):
                    a.set_visible(v)
            renderer = canvas.get_renderer()
            key = (id(renderer),) + key[1:]
            # the legends (opaque, the top zorder) stay in the background, and their pixels are
            # put back over the lines: drawing their text on every change costs ~25 ms
            legends = [canvas.copy_from_bbox(_pixel_box(leg.get_window_extent(renderer)))
                       for leg in self._legends()]
            if len(self._backgrounds) >= self.BACKGROUNDS:
                self._backgrounds.pop(next(iter(self._backgrounds)))
            self._backgrounds[key] = (canvas.copy_from_bbox(self.fig.bbox), legends)
            self.redraws += 1
        else:
            self._backgrounds[key] = self._backgrounds.pop(key)  # most recently used last
            canvas.restore_region(self._backgrounds[key][0])
        background = self._backgrounds[key]
        for artist in self._blit_order():
            artist.axes.draw_artist(artist)
        for region in background[1]:
            canvas.restore_region(region)
        return _png_rgba(canvas.buffer_rgba(), *canvas.get_width_height())

    def _legends(self) -> list:
        return [ax.get_legend() for ax in self.fig.axes if ax.get_legend() is not None
                and ax.get_legend().get_visible()]

    def _blit_order(self) -> list:
        """The lines and every visible artist that a full draw puts over them (spines, a
        reference line added later; not the legends), in the full draw's order: by zorder,
        then as added."""
        mine = {id(a) for a in self.lines.values()}
        legends = {id(a) for a in self._legends()}
        out = []
        for ax in self.fig.axes:
            kids = [a for a in ax.get_children() if a is not ax.patch and a.get_visible() and id(a) not in legends]
            first = min((i for i, a in enumerate(kids) if id(a) in mine), default=None)
            if first is None:
                continue
            z0 = min(a.get_zorder() for a in kids if id(a) in mine)
            out += sorted((a for i, a in enumerate(kids)
                           if id(a) in mine or a.get_zorder() > z0 or (a.get_zorder() == z0 and i > first)),
                          key=lambda a: a.get_zorder())
        return out

    def widget(self):
        """ipywidgets controls, the title as an HTML label, the figure; a change calls :meth:`update`.

        The figure is an ``ipywidgets.Image`` whose PNG (:meth:`render`, blitted) is replaced on
        every change (no output area cleared and re-filled, no flicker); the title with the
        metrics is ``self.label``, an ``ipywidgets.HTML``.  An explorer with a slow
        :meth:`refine` part sends two pictures per change: without it, then with it.
        """
        import html

        import ipywidgets as w

        boxes = {c.name: c.make(continuous=self.continuous, value=self.values[c.name]) for c in self.controls}
        label = w.HTML(value=html.escape(self.title))
        # the picture has ``scale`` pixels per CSS pixel: shown at figsize * dpi CSS pixels
        image = w.Image(value=self.render(), format="png", width=str(round(self.figsize[0] * self.dpi)),
                        layout=w.Layout(max_width="100%", height="auto"))

        def show():
            label.value = html.escape(self.title)
            image.value = self.render()

        def on_change(change, name):
            # the picture of compute() goes to the browser at once (a widget message per
            # change of value), the slow refine() part follows in a second picture
            self.update(_refine=False, **{name: change["new"]})
            show()
            if self.refine_now():
                show()
            self.prefetch()

        for name, box in boxes.items():
            box.observe(lambda change, _n=name: on_change(change, _n), names="value")
        self.boxes, self.label, self.image, self._show = boxes, label, image, show
        self.prefetch()
        return w.VBox([w.HBox(list(boxes.values()), layout=w.Layout(flex_flow="row wrap")), label, image])


def _own_figure(figsize, dpi):
    """A figure of the explorer's own, on an Agg canvas, that pyplot does not manage.

    pyplot's figures are shown by the notebook's inline backend at the end of every cell
    that draws anything; a figure of pyplot's would be shown again under every later ``plt``
    figure.  This one is shown only where the lab displays it (``ex.fig``, or the widget's
    picture).  pyplot's backend is loaded first, outside any ``plt.ioff()``: the inline
    backend turns interactive mode on when it loads, and a lab whose first figure is an
    explorer's must keep it on, or its later ``plt`` figures are never shown.
    """
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    plt._get_backend_mod()  # load the backend now (the inline one also registers the figure display)
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def envelope(x, y, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """At most four samples per pixel column of a line drawn ``columns`` pixels wide: first, min, max, last.

    The line through them covers the same pixels as the line through all samples (the
    "M4" reduction of Jugel et al., VLDB 2014), so a 1000 s signal at 50 samples/s (50001
    samples) is drawn from a few thousand.  The columns split ``x[0] .. x[-1]`` evenly;
    data of at most four samples per column are returned as they are.

    Parameters
    ----------
    x, y : array_like
        The line's samples, ``x`` increasing.
    columns : int
        Pixel columns the line spans.

    Returns
    -------
    x, y : numpy.ndarray
        The kept samples, in their order.

    See Also
    --------
    gtsctl.labs.explore.PIDExplorer : draws its 1000 s runs from the envelope.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 10001)
    >>> xs, ys = envelope(t, np.sin(40 * t), 100)
    >>> len(xs) <= 400, bool(ys.max() == np.sin(40 * t).max()), bool(xs[-1] == 1.0)
    (True, True, True)
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n, columns = len(x), max(int(columns), 1)
    if n <= 4 * columns or not x[-1] > x[0]:
        return x, y
    col = np.minimum(((x - x[0]) * (columns / (x[-1] - x[0]))).astype(np.int64), columns - 1)
    starts = np.flatnonzero(np.concatenate([[True], col[1:] != col[:-1]]))
    ends = np.concatenate([starts[1:], [n]]) - 1
    # sorted by column, then by value: the first of each column's run is its min (NaN sort last)
    lo = np.lexsort((y, col))[starts]
    hi = np.lexsort((-y, col))[starts]
    idx = np.sort(np.column_stack([starts, lo, hi, ends]), axis=1).ravel()
    idx = idx[np.concatenate([[True], idx[1:] != idx[:-1]])]
    return x[idx], y[idx]


def _png_rgba(buffer, width: int, height: int) -> bytes:
    """The RGBA pixels of ``buffer`` (rows top-down) as a PNG: no row filter, zlib level 1, run-length.

    Encoding is most of a blitted change at 2x (1280 x 640 pixels): Pillow's PNG at zlib
    level 1, with its adaptive row filters and the RGB conversion, took 20-35 ms; the rows as
    they lie in the canvas, each behind filter byte 0, deflated with ``Z_RLE`` (the picture is
    mostly runs of white), 8-15 ms, about 40 % larger (70 kB for a 1280 x 720 picture).
    """
    mv = memoryview(buffer).cast("B")
    stride = 4 * width
    z = zlib.compressobj(1, zlib.DEFLATED, 15, 8, zlib.Z_RLE)
    parts = [z.compress(b"\0" + mv[i * stride:(i + 1) * stride]) for i in range(height)]
    parts.append(z.flush())

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    # IHDR: 8 bits per sample, colour type 6 (RGBA), deflate, filter method 0, no interlace
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", b"".join(parts)) + chunk(b"IEND", b""))


def _pixel_box(bbox):
    """``bbox`` (display units) grown to whole pixels and one more on each side (antialiased frame)."""
    from matplotlib.transforms import Bbox

    return Bbox.from_extents(math.floor(bbox.x0) - 1, math.floor(bbox.y0) - 1,
                             math.ceil(bbox.x1) + 1, math.ceil(bbox.y1) + 1)


def _keep_limits(ax, old, fill: float, grow: float = 0.25) -> None:
    """Keep the background of :meth:`Explorer.render` valid while a slider moves.

    On each axis of ``ax``, in the axis' scale (decades on a log axis): where the new
    autoscaled limits lie inside the previous ones ``old`` = (xlim, ylim) and span at least
    ``fill`` of them, put the previous limits back; where they reach outside, take the union
    widened by ``grow`` of the new span on the side that reached out, so that a drag in one direction redraws the axes
    about every ``grow`` of growth, not on every step.
    """
    for axis, lim, new, setter in ((ax.xaxis, old[0], ax.get_xlim(), ax.set_xlim),
                                   (ax.yaxis, old[1], ax.get_ylim(), ax.set_ylim)):
        tr = axis.get_transform()
        (a, b), (c, d) = tr.transform(np.asarray(lim)), tr.transform(np.asarray(new))
        if not np.all(np.isfinite([a, b, c, d])) or b <= a or d <= c:
            continue
        if a <= c and d <= b:
            if (d - c) >= fill * (b - a):
                setter(lim, auto=None)  # auto=None leaves autoscaling on
        else:
            span = d - c
            c, d = (c - grow * span if c < a else a), (d + grow * span if d > b else b)
            lo, hi = tr.inverted().transform(np.array([c, d]))
            setter((float(lo), float(hi)), auto=None)

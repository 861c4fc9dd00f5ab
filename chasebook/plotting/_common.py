"""Helpers shared by the plotting modules: figure sizes and the smallest font.

The book's text column is 752 px wide; a cell's output area in it is 688 px and a captioned
figure 672 px.  matplotlib's inline display renders figures at ``figure.dpi`` = 100 (with the
bounding box tightened to what is drawn), so a figure at most :data:`COLUMN_WIDTH` inches wide
is shown at its natural size, unscaled, and a font of :data:`MIN_FONT_SIZE` points stays 9 pt
(12.5 px) on the page.  Figures with more panels than fit side by side stack them in rows
instead of growing wider.  Animations and the explorer's frames, shown as cell output, fill
the output area: :data:`FRAME_WIDTH` inches, 688 px.
"""

from __future__ import annotations

import functools

import numpy as np
from matplotlib.figure import Figure
from matplotlib.text import Text

__all__ = ["COLUMN_WIDTH", "FRAME_WIDTH", "MIN_FONT_SIZE", "DISPLAY_DPI", "fig_ax",
           "legible", "panel_grid", "smallest_font_size"]

#: Widest figure, in inches, that the book shows at 100 %: 650 px at 100 dpi, plus the
#: 0.1-inch pad of the tightened bounding box on each side, 670 px (a captioned figure has 672).
COLUMN_WIDTH = 6.5
#: Width, in inches, of animation frames and explorer frames: the 688 px output area.
FRAME_WIDTH = 6.88
#: Smallest font, in points, of any text the plotting functions draw.
MIN_FONT_SIZE = 9.0
#: Resolution at which the notebooks and the book show figures (matplotlib's default).
DISPLAY_DPI = 100


def fig_ax(ax, size):
    """``(figure, axes)``: a new constrained-layout Figure of ``size`` when ``ax`` is None,
    else ``ax`` and its figure."""
    if ax is None:
        fig = Figure(figsize=size, layout="constrained")
        return fig, fig.add_subplot()
    return ax.figure, ax


def panel_grid(n_panels: int, panel_height: float, panel_width: float = 3.25,
               max_cols: int = 2):
    """A constrained-layout figure of ``n_panels`` small multiples, ``max_cols`` per row (two
    panels of 3.25 in fill the column), and its first ``n_panels`` axes; the grid's spare
    axes are hidden."""
    cols = min(n_panels, max_cols)
    rows = -(-n_panels // cols)
    fig = Figure(figsize=(panel_width * cols, panel_height * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax in axes[n_panels:]:
        ax.set_visible(False)
    return fig, axes[:n_panels]


def _texts(fig):
    return [t for t in fig.findobj(Text) if t.get_text()]


def smallest_font_size(fig) -> float:
    """The smallest font size (points) among the non-empty texts of ``fig``."""
    sizes = [t.get_fontsize() for t in _texts(fig)]
    return min(sizes) if sizes else float("inf")


def enforce_min_font(fig, minimum: float = MIN_FONT_SIZE):
    """Raise every text of ``fig`` smaller than ``minimum`` points to ``minimum``; return fig.

    Applied by every public plotting function (see :func:`legible`), so that no text leaves
    the plotting modules smaller than :data:`MIN_FONT_SIZE`, whatever sizes a caller's
    matplotlib settings would give.
    """
    for text in _texts(fig):
        if text.get_fontsize() < minimum:
            text.set_fontsize(minimum)
    for ax in fig.axes:                       # tick labels made later (on zoom, per frame)
        for axis in (ax.xaxis, ax.yaxis):
            for which in ("major", "minor"):
                ticks = axis.get_major_ticks() if which == "major" else axis.get_minor_ticks()
                if ticks and ticks[0].label1.get_fontsize() < minimum:
                    ax.tick_params(axis="x" if axis is ax.xaxis else "y", which=which,
                                   labelsize=minimum)
    return fig


def legible(function):
    """Decorator of a plotting function: its Figure (or its animation's figure) gets
    :func:`enforce_min_font` before it is returned."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        out = function(*args, **kwargs)
        fig = out if isinstance(out, Figure) or hasattr(out, "findobj") else None
        if fig is None:
            fig = getattr(out, "_fig", None)           # a matplotlib animation
        if fig is not None and hasattr(fig, "findobj"):
            enforce_min_font(fig)
        return out
    return wrapper

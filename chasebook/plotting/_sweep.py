"""Sweeps: a heat map of a measure over a two-axis grid.

It takes the plain data of :mod:`chasebook.study.sweep` (a :func:`~chasebook.study.sweep.summarize`
table) and computes nothing itself.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from chasebook.plotting._common import COLUMN_WIDTH
from chasebook.plotting._common import fig_ax as _fig_ax
from chasebook.plotting._common import legible

__all__ = ["plot_sweep_heatmap"]


def _labels(summary, columns) -> list[str]:
    if isinstance(columns, str):
        columns = [columns]
    for c in columns:
        if c not in summary.columns:
            raise ValueError(f"the summary has no column {c!r}")
    return [" ".join(f"{c}={_fmt(v)}" for c, v in zip(columns, values)) if len(columns) > 1
            else _fmt(values[0])
            for values in summary[list(columns)].itertuples(index=False, name=None)]


def _fmt(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


@legible
def plot_sweep_heatmap(summary, x: str, y, *, annotate: str = "ci", value: str = "mean",
                       label: str | None = None, cmap: str = "viridis_r",
                       title: str | None = None, ax=None) -> Figure:
    """A heat map of one per-cell value over two axes of a sweep, each cell annotated.

    Parameters
    ----------
    summary : pandas.DataFrame
        A per-cell summary from :func:`chasebook.study.sweep.summarize`.
    x : str
        The axis column along the horizontal axis.
    y : str or list of str
        The axis column(s) along the vertical axis; several columns make one row per
        combination present (e.g. ``["anneal", "gamma"]`` for a grid in which gamma varies only
        for annealed cells).  Combinations absent from the summary stay blank.
    annotate : {"ci", "collapse", "both", None}
        Text in each cell under the value: the interval ``[ci_low, ci_high]``, the collapse
        rate, or both.
    value : str
        The column coloured (default ``"mean"``, the mean of the summarised measure).
    label : str, optional
        Colour-bar label (default: the summary's measure).
    """
    if annotate not in ("ci", "collapse", "both", None):
        raise ValueError(f"annotate must be 'ci', 'collapse', 'both' or None, got {annotate!r}")
    if value not in summary.columns:
        raise ValueError(f"the summary has no column {value!r}")
    if len(summary) == 0:
        raise ValueError("the summary is empty")
    xs = _labels(summary, x)
    ys = _labels(summary, y)
    x_order = list(dict.fromkeys(_labels(summary.sort_values(x, kind="stable"), x)))
    y_order = list(dict.fromkeys(ys))
    grid = np.full((len(y_order), len(x_order)), np.nan)
    text = [["" for _ in x_order] for _ in y_order]
    for k, row in enumerate(summary.itertuples(index=False)):
        i, j = y_order.index(ys[k]), x_order.index(xs[k])
        if not np.isnan(grid[i, j]):
            raise ValueError(f"two cells at {x}={xs[k]}, {y}={ys[k]}: give more y columns")
        v = float(getattr(row, value))
        grid[i, j] = v
        lines = [f"{v:.1f}"]
        if annotate in ("ci", "both"):
            lines.append(f"[{row.ci_low:.1f}, {row.ci_high:.1f}]")
        if annotate in ("collapse", "both"):
            lines.append(f"collapse {row.collapse_rate:.0%}")
        text[i][j] = "\n".join(lines)
    width = min(COLUMN_WIDTH, max(5.0, 1.2 * len(x_order) + 2.5))   # the book's column
    height = max(2.5, 0.75 * len(y_order) + 1.5)
    fig, ax = _fig_ax(ax, (width, height))
    image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, aspect="auto")
    finite = grid[np.isfinite(grid)]
    middle = (finite.min() + finite.max()) / 2
    for i in range(len(y_order)):
        for j in range(len(x_order)):
            if text[i][j]:
                dark = (grid[i, j] > middle) == cmap.endswith("_r")
                ax.text(j, i, text[i][j], ha="center", va="center", fontsize=9,
                        color="white" if dark else "black")
    ax.set_xticks(range(len(x_order)), x_order)
    ax.set_yticks(range(len(y_order)), y_order)
    ax.set_xlabel(x)
    ax.set_ylabel(y if isinstance(y, str) else " / ".join(y))
    measure = summary.attrs.get("measure", value)
    conf = summary.attrs.get("confidence")
    fig.colorbar(image, ax=ax, label=label or measure)
    default = f"{measure}: mean over seeds"
    if annotate in ("ci", "both") and conf is not None:
        default += f", {conf:.0%} bootstrap interval"
    ax.set_title(title or default, fontsize=10)
    return fig

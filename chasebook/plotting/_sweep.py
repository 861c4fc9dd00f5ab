"""Sweeps: a heat map of a measure over a two-axis grid, and learning curves per cell.

Both take the plain data of :mod:`chasebook.sweep` (a :func:`~chasebook.sweep.summarize` table,
the curves of :func:`~chasebook.sweep.load_curves`) and compute nothing themselves.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from chasebook.plotting._common import COLUMN_WIDTH, legible
from chasebook.plotting._common import fig_ax as _fig_ax

__all__ = ["plot_sweep_heatmap", "plot_sweep_curves"]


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
        A per-cell summary from :func:`chasebook.sweep.summarize`.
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


@legible
def plot_sweep_curves(curves, names, *, window: int = 10, band: str | None = "minmax",
                      ylabel: str | None = None, title: str | None = None, ax=None) -> Figure:
    """Windowed learning curves of several cells: the mean over seeds, shaded spread.

    Parameters
    ----------
    curves : dict
        ``{cell: array (seeds, windows)}`` from :func:`chasebook.sweep.load_curves`.
    names : dict or sequence
        Legend label of each cell (``{cell: name}`` or indexable by cell, e.g.
        ``grid.names``).
    window : int
        Episodes per window (the x coordinate of a window is the episode count at its end).
    band : {"minmax", "std", None}
        Spread across seeds.
    """
    if band not in ("minmax", "std", None):
        raise ValueError(f"band must be 'minmax', 'std' or None, got {band!r}")
    if not curves:
        raise ValueError("no curves to plot")
    fig, ax = _fig_ax(ax, (COLUMN_WIDTH, 4.4))
    for k, (cell, c) in enumerate(curves.items()):
        c = np.asarray(c, dtype=float)
        if c.ndim != 2:
            raise ValueError(f"curves of cell {cell} must be (seeds, windows), got {c.shape}")
        episodes = (np.arange(c.shape[1]) + 1) * window
        mean = c.mean(axis=0)
        color = f"C{k % 10}"
        ax.plot(episodes, mean, lw=1.8, color=color,
                label=f"{names[cell]} ({c.shape[0]} seeds)")
        if band == "minmax":
            ax.fill_between(episodes, c.min(axis=0), c.max(axis=0), color=color, alpha=0.12,
                            lw=0)
        elif band == "std":
            sd = c.std(axis=0)
            ax.fill_between(episodes, mean - sd, mean + sd, color=color, alpha=0.12, lw=0)
    ax.set_xlabel("episode")
    ax.set_ylabel(ylabel or f"steps to the goal (mean of {window} episodes)")
    ax.set_ylim(bottom=0)
    ax.set_title(title or f"Learning curves per cell (mean over seeds, band: {band})")
    ax.legend(fontsize=9, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2,
              frameon=False)                     # below the axes, off the data
    return fig

"""The annealing map: heat maps over eta_0 x schedule, relapses at three thresholds, and the
learning curves of chosen cells (data from :mod:`chasebook.study`)."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

__all__ = ["plot_annealing_map", "plot_relapse_maps", "plot_cell_curves"]


def _grid(summary, column):
    """(etas, gammas, values (eta, gamma)) of one summary column."""
    etas = sorted(set(summary["eta"]))
    gammas = sorted(set(summary["gamma"]))
    values = np.full((len(etas), len(gammas)), np.nan)
    for _, row in summary.iterrows():
        values[etas.index(row["eta"]), gammas.index(row["gamma"])] = row[column]
    return etas, gammas, values


def _schedule_ticks(ax, gammas) -> None:
    ax.set_xticks(range(len(gammas)))
    ax.set_xticklabels(["constant" if g == 1.0 else f"γ = {g:g}" for g in gammas])
    ax.set_xlabel("schedule of the learning coefficient")


def _eta_ticks(ax, etas) -> None:
    ax.set_yticks(range(len(etas)))
    ax.set_yticklabels([f"{e:g}" for e in etas])
    ax.set_ylabel(r"$\eta_0$")


def _text_colour(image, value) -> str:
    r, g, b, _ = image.cmap(image.norm(value))
    return "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"


def plot_annealing_map(summary, *, title: str | None = None, max_steps: float = 200.0,
                       heuristic: float | None = None) -> Figure:
    """The map: mean evaluated steps per cell (colour, log scale) with its 95 % interval
    written in, and the number of collapsed trials per cell.

    ``summary`` is :func:`chasebook.study.map_summary` (columns ``eta``, ``gamma``, ``mean``,
    ``ci_low``, ``ci_high``, ``collapses``, ``n``).
    """
    etas, gammas, mean = _grid(summary, "mean")
    _, _, low = _grid(summary, "ci_low")
    _, _, high = _grid(summary, "ci_high")
    _, _, collapses = _grid(summary, "collapses")
    _, _, n = _grid(summary, "n")
    fig = Figure(figsize=(10.5, 0.55 * len(etas) + 2.2), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2, width_ratios=[1.35, 1])
    lowest = max(1.0, float(np.nanmin(low)) * 0.9)
    image = ax1.imshow(mean, cmap="viridis_r", norm=LogNorm(vmin=lowest, vmax=max_steps),
                       origin="lower", aspect="auto")
    for i in range(len(etas)):
        for j in range(len(gammas)):
            if np.isfinite(mean[i, j]):
                ax1.text(j, i, f"{mean[i, j]:.1f}\n[{low[i, j]:.1f}, {high[i, j]:.1f}]",
                         ha="center", va="center", fontsize=8,
                         color=_text_colour(image, mean[i, j]))
    bar = fig.colorbar(image, ax=ax1, shrink=0.9)
    bar.set_label("evaluated steps to capture (mean of trials)")
    if heuristic is not None:
        bar.ax.axhline(heuristic, color="white", lw=2)
    _schedule_ticks(ax1, gammas)
    _eta_ticks(ax1, etas)
    ax1.set_title("evaluated steps, mean [95 % bootstrap interval]")
    image2 = ax2.imshow(collapses / n, cmap="Reds", vmin=0, vmax=1, origin="lower",
                        aspect="auto")
    for i in range(len(etas)):
        for j in range(len(gammas)):
            if np.isfinite(collapses[i, j]):
                ax2.text(j, i, f"{int(collapses[i, j])}/{int(n[i, j])}", ha="center",
                         va="center", fontsize=9,
                         color=_text_colour(image2, collapses[i, j] / n[i, j]))
    _schedule_ticks(ax2, gammas)
    _eta_ticks(ax2, etas)
    ax2.set_title("collapsed trials (last window > 2 × best)")
    for ax in (ax1, ax2):
        ax.tick_params(axis="x", labelsize=8)
    if title:
        fig.suptitle(title)
    return fig


def plot_relapse_maps(summary, *, title: str | None = None) -> Figure:
    """Relapses per trial at 1.5x, 2x and 3x the best window so far (one panel each, a shared
    colour scale)."""
    columns = {"relapses_1_5x_per_trial": "1.5 ×", "relapses_2x_per_trial": "2 ×",
               "relapses_3x_per_trial": "3 ×"}
    grids = {c: _grid(summary, c) for c in columns}
    top = max(float(np.nanmax(g[2])) for g in grids.values()) or 1.0
    etas, gammas, _ = grids["relapses_2x_per_trial"]
    fig = Figure(figsize=(11, 0.45 * len(etas) + 2.0), layout="constrained")
    axes = fig.subplots(1, 3, sharey=True)
    image = None
    for ax, (col, label) in zip(axes, columns.items()):
        _, _, values = grids[col]
        image = ax.imshow(values, cmap="Oranges", vmin=0, vmax=top, origin="lower",
                          aspect="auto")
        for i in range(len(etas)):
            for j in range(len(gammas)):
                if np.isfinite(values[i, j]):
                    ax.text(j, i, f"{values[i, j]:.1f}", ha="center", va="center",
                            fontsize=8, color=_text_colour(image, values[i, j]))
        _schedule_ticks(ax, gammas)
        ax.tick_params(axis="x", labelsize=7, rotation=20)
        ax.set_title(f"relapses above {label} the best so far")
    _eta_ticks(axes[0], etas)
    fig.colorbar(image, ax=axes, shrink=0.9).set_label("relapses per trial (mean)")
    if title:
        fig.suptitle(title)
    return fig


def plot_cell_curves(curves: dict, *, window: int = 10, title: str | None = None,
                     baselines: dict | None = None, max_steps: float | None = None) -> Figure:
    """Learning curves of a few cells: one panel per cell, every trial thin, their mean thick.

    ``curves`` maps a panel title to an array (trials, windows) of windowed steps;
    ``baselines`` maps a label to a number of steps drawn as a dotted line.
    """
    count = len(curves)
    cols = min(count, 2)
    rows = int(np.ceil(count / cols))
    fig = Figure(figsize=(5.2 * cols, 3.3 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False)
                         ).ravel()
    for ax, (label, c) in zip(axes, curves.items()):
        c = np.asarray(c, dtype=float)
        x = (np.arange(c.shape[1]) + 1) * window
        for trial in c:
            ax.plot(x, trial, color="0.6", lw=0.7, alpha=0.8)
        ax.plot(x, c.mean(axis=0), color="C0", lw=2, label=f"mean of {c.shape[0]} trials")
        for (name, value), style in zip((baselines or {}).items(), (":", "-.")):
            ax.axhline(value, color="k", ls=style, lw=1, label=name)
        ax.set_title(label, fontsize=10)
        ax.set_ylim(0, max_steps or None)
    for ax in axes[count:]:
        ax.set_visible(False)
    for ax in axes[(rows - 1) * cols:]:
        ax.set_xlabel("episode")
    for ax in axes[::cols]:
        ax.set_ylabel(f"steps (mean of {window} episodes)")
    axes[0].legend(loc="upper right", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig

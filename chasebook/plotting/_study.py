"""The annealing map: heat maps over eta_0 x schedule, relapses at three thresholds, and the
learning curves of chosen cells (data from :mod:`chasebook.study.annealing`)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from chasebook.plotting._common import COLUMN_WIDTH, legible
from chasebook.plotting._sweep import plot_sweep_heatmap

__all__ = ["plot_annealing_map", "plot_cell_trials", "plot_verdict_map", "plot_forest",
           "plot_relapse_maps", "plot_cell_curves"]

WIDTH = COLUMN_WIDTH
"""inches: every figure of this module fits the book's text column"""


def _grid(summary, column):
    """(etas, schedules, values (eta, schedule)) of one summary column, in the order
    :func:`plot_sweep_heatmap` draws them (eta as it comes, schedules sorted by name)."""
    etas = list(dict.fromkeys(summary["eta"]))
    schedules = sorted(set(summary["schedule"]))
    values = np.full((len(etas), len(schedules)), np.nan)
    for _, row in summary.iterrows():
        values[etas.index(row["eta"]), schedules.index(row["schedule"])] = row[column]
    return etas, schedules, values


def _schedule_ticks(ax, schedules) -> None:
    ax.set_xticks(range(len(schedules)))
    ax.set_xticklabels(schedules)
    ax.set_xlabel("schedule of the learning coefficient")


def _eta_ticks(ax, etas) -> None:
    ax.set_yticks(range(len(etas)))
    ax.set_yticklabels([f"{e:g}" for e in etas])
    ax.set_ylabel(r"$\eta_0$")


def _text_colour(image, value) -> str:
    r, g, b, _ = image.cmap(image.norm(value))
    return "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"


@legible
def plot_annealing_map(summary, *, title: str | None = None) -> Figure:
    """The map: mean evaluated steps per cell with its 95 % interval written in
    (:func:`plot_sweep_heatmap`), and the number of collapsed trials per cell.

    ``summary`` is :func:`chasebook.study.annealing.map_summary` (columns ``eta``, ``schedule``,
    ``gamma``, ``mean``, ``ci_low``, ``ci_high``, ``collapses``, ``n``).
    """
    rows = len(set(summary["eta"]))
    fig = Figure(figsize=(WIDTH, 2 * (0.5 * rows + 1.0)), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1)
    plot_sweep_heatmap(summary, "schedule", "eta", annotate="ci", ax=ax1,
                       label="evaluated steps to capture (mean of trials)",
                       title="evaluated steps, mean [95 % interval]")
    etas, gammas, collapses = _grid(summary, "collapses")
    _, _, n = _grid(summary, "n")
    learned = _grid(summary, "learned")[2] if "learned" in summary else n
    image = ax2.imshow(collapses / n, cmap="Reds", vmin=0, vmax=1, aspect="auto")
    for i in range(len(etas)):
        for j in range(len(gammas)):
            if np.isfinite(collapses[i, j]):
                note = "\nnever learned" if learned[i, j] == 0 else ""
                ax2.text(j, i, f"{int(collapses[i, j])}/{int(n[i, j])}{note}", ha="center",
                         va="center", fontsize=9,
                         color=_text_colour(image, collapses[i, j] / n[i, j]))
    _schedule_ticks(ax2, gammas)
    _eta_ticks(ax2, etas)
    ax2.set_title("collapsed trials (had learned, then lost it)")
    for ax in (ax1, ax2):
        ax.tick_params(axis="x", labelsize=8)
    ax1.set_xlabel("schedule of the learning coefficient")
    ax1.set_ylabel(r"$\eta_0$")
    if title:
        fig.suptitle(title)
    return fig


@legible
def plot_relapse_maps(summary, *, title: str | None = None) -> Figure:
    """Relapses per trial at 1.5x, 2x and 3x the best window so far, one heat map each
    (:func:`plot_sweep_heatmap`)."""
    columns = {"relapses_1_5x_per_trial": "1.5 ×", "relapses_2x_per_trial": "2 ×",
               "relapses_3x_per_trial": "3 ×"}
    rows = len(set(summary["eta"]))
    fig = Figure(figsize=(WIDTH, 3 * (0.38 * rows + 0.9)), layout="constrained")
    for ax, (col, label) in zip(fig.subplots(3, 1, sharex=True), columns.items()):
        plot_sweep_heatmap(summary, "schedule", "eta", value=col, annotate=None, ax=ax,
                           cmap="viridis_r", label="relapses per trial (mean)",
                           title=f"relapses above {label} the best so far")
        ax.set_xlabel("")
        ax.set_ylabel(r"$\eta_0$")
    if title:
        fig.suptitle(title)
    return fig


@legible
def plot_cell_curves(curves: dict, *, window: int = 10, title: str | None = None,
                     baselines: dict | None = None, max_steps: float | None = None) -> Figure:
    """Learning curves of a few cells: one panel per cell, every trial thin, their mean thick.

    ``curves`` maps a panel title to an array (trials, windows) of windowed steps;
    ``baselines`` maps a label to a number of steps drawn as a dotted line.
    """
    count = len(curves)
    cols = min(count, 2)
    rows = int(np.ceil(count / cols))
    fig = Figure(figsize=(WIDTH, 2.9 * rows), layout="constrained")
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
        ax.set_title(label, fontsize=9)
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


@legible
def plot_cell_trials(table, summary, *, cap: float = 200, title: str | None = None) -> Figure:
    """Every trial of the map: its evaluated steps, one panel per schedule, eta_0 along x,
    collapsed trials marked; cells whose trials split between learning and failing (class
    ``bimodal`` of ``summary``) are shaded, since their mean describes no trial.

    ``table`` is the per-trial map table (``eta``, ``gamma``, ``seed``, ``eval_mean_steps``,
    ``collapsed``), ``summary`` its :func:`chasebook.study.annealing.map_summary`.
    """
    schedules = sorted(set(summary["schedule"]))
    etas = sorted(set(summary["eta"]))
    fig = Figure(figsize=(WIDTH, 3.2), layout="constrained")
    axes = fig.subplots(1, len(schedules), sharey=True)
    axes = np.atleast_1d(axes)
    by_schedule = {s: g for s, g in summary.groupby("schedule")}
    for ax, schedule in zip(axes, schedules):
        cells = by_schedule[schedule]
        for _, cell in cells.iterrows():
            x0 = etas.index(cell["eta"])
            rows = table[(table["eta"] == cell["eta"]) & (table["gamma"] == cell["gamma"])]
            rows = rows.sort_values("seed")
            k = len(rows)
            xs = x0 + (np.arange(k) - (k - 1) / 2) * (0.6 / max(k, 1))
            ys = rows["eval_mean_steps"].to_numpy(dtype=float)
            lost = rows["collapsed"].to_numpy(dtype=bool)
            if cell["class"] == "bimodal":
                ax.axvspan(x0 - 0.45, x0 + 0.45, color="0.9", zorder=0)
            ax.scatter(xs[~lost], ys[~lost], s=9, color="C0", zorder=2)
            ax.scatter(xs[lost], ys[lost], s=16, marker="x", color="C3", zorder=3)
        ax.set_xticks(range(len(etas)))
        ax.set_xticklabels([f"{e:g}" for e in etas], fontsize=7, rotation=90)
        ax.set_xlabel(r"$\eta_0$")
        ax.set_title(schedule, fontsize=9)
        ax.set_ylim(0, cap * 1.04)
    axes[0].set_ylabel("evaluated steps (each trial)")
    handles = [axes[0].scatter([], [], s=9, color="C0", label="trial"),
               axes[0].scatter([], [], s=16, marker="x", color="C3", label="collapsed")]
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


_PERFORMANCE = {"better": 0, "no clear difference": 1, "worse": 2}
_STABILITY = {"more stable": 0, "no clear difference": 1, "mixed": 1, "less stable": 2,
              "not comparable": 3}


@legible
def plot_verdict_map(effects, *, title: str | None = None) -> Figure:
    """The verdicts of :func:`chasebook.study.annealing.annealing_effects` as two maps over eta_0 x
    schedule: the evaluated steps (better / no clear difference / worse with annealing, the
    paired difference written in) and the stability (more stable / no clear difference /
    less stable / not comparable), each after the adjustment for the family."""
    from matplotlib.colors import ListedColormap

    etas = sorted(set(effects["eta"]))
    gammas = sorted(set(effects["gamma"]))
    perf = np.full((len(etas), len(gammas)), np.nan)
    stab = np.full_like(perf, np.nan)
    diff = np.full_like(perf, np.nan)
    words = {}
    for _, e in effects.iterrows():
        i, j = etas.index(e["eta"]), gammas.index(e["gamma"])
        perf[i, j] = _PERFORMANCE[e["performance"]]
        stab[i, j] = _STABILITY[e["stability"]]
        diff[i, j] = e["steps_diff"]
        words[i, j] = e["stability"]
    fig = Figure(figsize=(WIDTH, 0.45 * len(etas) + 1.6), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2, sharey=True)
    green, grey, red, white = "#7fbf7f", "#e6e6e6", "#e08080", "#ffffff"
    ax1.imshow(perf, cmap=ListedColormap([green, grey, red]), vmin=-0.5, vmax=2.5,
               aspect="auto")
    ax2.imshow(stab, cmap=ListedColormap([green, grey, red, white]), vmin=-0.5, vmax=3.5,
               aspect="auto")
    short = {"more stable": "more", "no clear difference": "–", "mixed": "mixed",
             "less stable": "less", "not comparable": "n/c"}
    for (i, j), word in words.items():
        d = float(np.round(diff[i, j]))
        ax1.text(j, i, f"{d:+.0f}" if d else "0", ha="center", va="center", fontsize=8)
        ax2.text(j, i, short[word], ha="center", va="center", fontsize=8)
    for ax in (ax1, ax2):
        ax.set_xticks(range(len(gammas)))
        ax.set_xticklabels([f"γ = {g:g}" for g in gammas], fontsize=8)
        ax.set_xlabel("annealing schedule")
    _eta_ticks(ax1, etas)
    ax1.set_title("evaluated steps, annealed − constant\n(green: fewer, red: more)", fontsize=9)
    ax2.set_title("stability with annealing\n(more / – / less; n/c: constant never learned)",
                  fontsize=9)
    if title:
        fig.suptitle(title)
    return fig


@legible
def plot_forest(summary, *, title: str | None = None) -> Figure:
    """The open-choice flips of :func:`chasebook.study.annealing.sensitivity_summary` as a forest
    plot: per flip, the paired change of the evaluated steps with its 95 % interval, filled where
    the change matters after the adjustment for the family, open where it does not; the axis is
    linear within ±10 steps and logarithmic beyond, so one large change does not hide the rest.
    """
    rows = summary.sort_values("diff", key=np.abs).reset_index(drop=True)
    fig = Figure(figsize=(WIDTH, 0.32 * len(rows) + 1.2), layout="constrained")
    ax = fig.subplots()
    y = np.arange(len(rows))
    ax.axvline(0.0, color="0.4", lw=0.8)
    for k, r in rows.iterrows():
        ax.plot([r["diff_low"], r["diff_high"]], [k, k], color="C0", lw=1.5)
        ax.plot([r["diff"]], [k], "o", color="C0",
                markerfacecolor="C0" if r["matters"] else "white", markersize=6)
    ax.set_yticks(y)
    ax.set_yticklabels(rows["field"], fontsize=8)
    ax.set_xscale("symlog", linthresh=10)
    ax.set_xlabel("change of the evaluated steps, flipped − headline (95 % interval)")
    handles = [ax.plot([], [], "o", color="C0", label="matters after the adjustment")[0],
               ax.plot([], [], "o", color="C0", markerfacecolor="white", label="does not")[0]]
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    if title:
        ax.set_title(title)
    return fig

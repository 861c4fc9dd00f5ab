"""Figures 3 and 4: learning curves with and without annealing, and the evaluation summary."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from chasebook.plotting._chase import plot_trajectories
from chasebook.plotting._common import COLUMN_WIDTH, legible, panel_grid
from chasebook.plotting._common import fig_ax as _fig_ax

__all__ = ["plot_learning_curves", "plot_single_trials", "plot_evaluation",
           "plot_diagnostics", "plot_trajectory_examples"]

_STYLE = {"annealed": dict(color="C0", ls="-", label="with annealing"),
          "constant": dict(color="C3", ls="--", label="without annealing")}


@legible
def plot_learning_curves(ablation, *, band: str = "minmax", baselines=None,
                         title: str | None = None, ax=None) -> Figure:
    """Fig. 3: steps to the goal (windows of 10 episodes), mean of the trials, both arms.

    Parameters
    ----------
    ablation : chasebook.experiments.AblationResult
    band : {"minmax", "std", None}
        Shaded spread across trials.
    baselines : TrialEvaluation or dict, optional
        Draws horizontal lines at the heuristic and random mean steps.
    """
    fig, ax = _fig_ax(ax, (COLUMN_WIDTH, 3.8))
    x = ablation.episodes
    for condition in ("annealed", "constant"):
        curves = ablation.curves(condition)
        mean = curves.mean(axis=0)
        style = _STYLE[condition]
        ax.plot(x, mean, lw=2, **style)
        if band == "minmax":
            ax.fill_between(x, curves.min(axis=0), curves.max(axis=0), color=style["color"],
                            alpha=0.15, lw=0)
        elif band == "std":
            sd = curves.std(axis=0)
            ax.fill_between(x, mean - sd, mean + sd, color=style["color"], alpha=0.15, lw=0)
    _baseline_lines(ax, baselines)
    ax.set_xlabel("episode")
    ax.set_ylabel(f"steps to the goal (mean of {ablation.window} episodes)")
    ax.set_title(title or f"Learning with and without annealing ({len(ablation.annealed)} "
                          f"trials, band: {band})")
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper right")
    return fig


@legible
def plot_single_trials(ablation, condition: str = "constant", *, title: str | None = None,
                       ax=None) -> Figure:
    """Fig. 4: every single trial of one arm (default: without annealing)."""
    fig, ax = _fig_ax(ax, (COLUMN_WIDTH, 3.8))
    curves = ablation.curves(condition)
    for k, curve in enumerate(curves):
        ax.plot(ablation.episodes, curve, lw=1.2, label=f"trial {k}")
    ax.set_xlabel("episode")
    ax.set_ylabel(f"steps to the goal (mean of {ablation.window} episodes)")
    ax.set_title(title or f"Single learning trials, {_STYLE[condition]['label']}")
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper right", fontsize=9, ncol=2)
    return fig


@legible
def plot_evaluation(evaluations: dict, *, title: str | None = None, ax=None) -> Figure:
    """Mean steps to capture of learned trials (one dot each) beside the baselines.

    ``evaluations`` maps a label (e.g. configuration name) to a TrialEvaluation.
    """
    fig, ax = _fig_ax(ax, (COLUMN_WIDTH, 3.5))
    labels = list(evaluations)
    first = evaluations[labels[0]]
    for k, label in enumerate(labels):
        means = evaluations[label].learned_means
        ax.scatter(np.full(means.shape, k), means, color="C0", zorder=3,
                   label="learned trials" if k == 0 else None)
        ax.hlines(means.mean(), k - 0.25, k + 0.25, color="C0", lw=2)
    _baseline_lines(ax, first)
    ax.set_xticks(range(len(labels)), labels)
    ax.set_xlim(-0.6, len(labels) - 0.4)
    ax.set_yscale("log")
    ax.set_ylabel("mean steps to capture (capped at max_steps)")
    ax.set_title(title or "Greedy chasers on fresh episodes")
    ax.legend(loc="best", fontsize=9)
    return fig


@legible
def plot_diagnostics(named: dict) -> Figure:
    """Why a configuration learns, or not: for each labelled list of
    :class:`chasebook.diagnostics.Diagnostics` (one per trial), the median angle between the
    chasers' greedy moves and the direction to the prey at each snapshot (90 degrees is a
    direction-blind policy), and the effective step eta_t * rho of the NGnet output."""
    fig = Figure(figsize=(COLUMN_WIDTH, 3.2), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    for (label, diags), colour in zip(named.items(), ("0.5", "C3", "C0", "C2", "C4")):
        for k, d in enumerate(diags):
            ax1.plot(d.episodes, d.approach_error.mean(axis=1), color=colour, alpha=0.7,
                     label=label if k == 0 else None)
            ax2.plot(d.effective_step, color=colour, label=label if k == 0 else None)
    ax1.axhline(90, color="0.5", ls=":", lw=1)
    ax1.set_xlabel("episode")
    ax1.set_ylabel("median direction error (deg)")
    ax1.set_title("greedy move vs direction to the prey", fontsize=10)
    ax1.legend(fontsize=9)
    ax2.set_yscale("log")
    ax2.set_xlabel("episode")
    ax2.set_ylabel(r"$\rho\,\eta_t$")
    ax2.set_title("effective step of the NGnet output", fontsize=10)
    ax2.legend(fontsize=9)
    return fig


def _baseline_lines(ax, baselines) -> None:
    if baselines is None:
        return
    heur = getattr(baselines, "heuristic", None)
    rand = getattr(baselines, "random", None)
    if isinstance(baselines, dict):
        heur, rand = baselines.get("heuristic"), baselines.get("random")
    for result, colour, name in ((heur, "C2", "heuristic"), (rand, "0.4", "random")):
        if result is not None:
            value = result if np.isscalar(result) else result.mean_steps
            ax.axhline(value, color=colour, lw=1, ls=":", label=f"{name} ({value:.1f})")


@legible
def plot_trajectory_examples(tracks, config, *, title: str | None = None) -> Figure:
    """Fig. 5: trajectories of prey (thin), A (medium) and B (thick), one panel per episode,
    drawn across the wrap-around edges, the capture marked by two arcs."""
    fig, axes = panel_grid(len(tracks), 3.6)
    for k, (ax, track) in enumerate(zip(axes, tracks)):
        plot_trajectories(track, config, ax=ax)
        ax.set_title(f"episode {k + 1}: {len(track) - 1} steps", fontsize=9)
    if title:
        fig.suptitle(title)
    return fig

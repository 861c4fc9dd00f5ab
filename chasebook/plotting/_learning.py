"""Figures 3 to 5: learning curves with and without annealing, the evaluation summary, the
diagnostics and the trajectories after learning."""

from __future__ import annotations

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from chasebook.plotting._chase import (AGENT_STYLE, _capture_arcs, _infer_captured,
                                       plot_trajectories)
from chasebook.plotting._common import COLUMN_WIDTH
from chasebook.plotting._common import fig_ax as _fig_ax
from chasebook.plotting._common import legible, panel_grid
from chasebook.task.chase import CHASER_A, CHASER_B, PREY, minimal_image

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
    ablation : chasebook.study.experiments.AblationResult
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
    :class:`chasebook.study.diagnostics.Diagnostics` (one per trial), the median angle between the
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


def _unwrapped(track, world_size: float) -> np.ndarray:
    """The tracks (T + 1, 3, 2) of one episode lifted off the torus: every move is the
    minimal image of its step, and the chasers start at the minimal image of their offset
    from the prey, so no path jumps at an edge and the three stay as close as they were."""
    track = np.asarray(track, dtype=np.float64)
    start = track[0].copy()
    start[1:] = track[0, PREY] + minimal_image(track[0, 1:] - track[0, PREY], world_size)
    moves = minimal_image(np.diff(track, axis=0), world_size)
    return np.concatenate([start[None], start + np.cumsum(moves, axis=0)])


def _faded_path(ax, points, style, *, every: int) -> None:
    """One agent's unwrapped path, faint at the start and full at the end, a dot every
    ``every`` steps, an open marker where it starts and a filled one where it ends."""
    rgba = np.array(to_rgba(style["color"]))
    n = len(points) - 1
    if n > 0:
        colours = np.tile(rgba, (n, 1))
        colours[:, 3] = np.linspace(0.2, 1.0, n + 1)[1:]
        segments = np.stack([points[:-1], points[1:]], axis=1)
        ax.add_collection(LineCollection(segments, colors=colours, linewidths=style["lw"],
                                         capstyle="round", zorder=3, gid="track"))
    marks = points[every:n:every]
    ax.plot(marks[:, 0], marks[:, 1], "o", ms=2.5, color=style["color"], zorder=4)
    ax.plot(*points[0], marker=style["marker"], ms=style["ms"] + 1, mfc="white",
            mec=style["color"], mew=1.2, ls="none", zorder=5)
    ax.plot(*points[-1], marker=style["marker"], ms=style["ms"] + 1, color=style["color"],
            ls="none", zorder=5)


def _trajectory_key(every: int, captured: bool) -> list:
    """Legend handles of Fig. 5: the three agents, start and end, the time dots, capture."""
    handles = [Line2D([], [], color=AGENT_STYLE[row]["color"], lw=AGENT_STYLE[row]["lw"],
                      label=AGENT_STYLE[row]["label"]) for row in (PREY, CHASER_A, CHASER_B)]
    handles += [Line2D([], [], marker="o", mfc="white", mec="0.2", ls="none", ms=6,
                       label="start (faint line)"),
                Line2D([], [], marker="o", color="0.2", ls="none", ms=6,
                       label="end (strong line)"),
                Line2D([], [], marker="o", color="0.2", ls="none", ms=2.5,
                       label=f"a dot every {every} steps")]
    if captured:
        handles.append(Line2D([], [], color="k", lw=0, marker="$()$", ms=11,
                              label="capture"))
    return handles


@legible
def plot_trajectory_examples(tracks, config, *, title: str | None = None,
                             unwrap: bool = True, every: int = 5) -> Figure:
    """Fig. 5: trajectories of prey (thin), A (medium) and B (thick), one panel per episode,
    the capture marked by two arcs.

    With ``unwrap`` (the default) each episode is drawn lifted off the torus: a path that
    crosses an edge of the world (the grey lines) goes on across it instead of reappearing at
    the opposite edge; each line grows from faint (the start, an open marker) to strong (the
    end, a filled marker), with a dot every ``every`` steps, all panels at one scale, and the
    key in the spare panel (or below the panels when there is none).  ``unwrap=False`` draws
    the panels on the square world, cut at the edges, as :func:`plot_trajectories` does.
    """
    if not unwrap:
        fig, axes = panel_grid(len(tracks), 3.6)
        for k, (ax, track) in enumerate(zip(axes, tracks)):
            plot_trajectories(track, config, ax=ax)
            ax.set_title(f"episode {k + 1}: {len(track) - 1} steps", fontsize=9)
        if title:
            fig.suptitle(title)
        return fig
    n = len(tracks)
    spare = n % 2 == 1 and n > 1
    fig, axes = panel_grid(n + spare, 3.4)
    lifted = [_unwrapped(t, config.world_size) for t in tracks]
    half = max(1.5, max(float(np.ptp(p.reshape(-1, 2), axis=0).max()) for p in lifted) / 2
               + 0.6)
    length = config.world_size
    any_capture = False
    for k, (ax, track, points) in enumerate(zip(axes, tracks, lifted)):
        captured = _infer_captured(np.asarray(track, dtype=np.float64), config)
        any_capture |= captured
        centre = (points.reshape(-1, 2).min(axis=0) + points.reshape(-1, 2).max(axis=0)) / 2
        lo, hi = centre - half, centre + half
        for c, (a, b) in enumerate(zip(lo, hi)):
            for edge in np.arange(np.ceil(a / length), np.floor(b / length) + 1) * length:
                line = ax.axvline if c == 0 else ax.axhline
                line(edge, color="0.6", lw=0.8, zorder=1)
        for row in (PREY, CHASER_A, CHASER_B):
            _faded_path(ax, points[:, row], AGENT_STYLE[row], every=every)
        if captured:
            _capture_arcs(ax, points[-1, PREY], max(0.3, half / 10), lw=1.8)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_title(f"episode {k + 1}: {len(track) - 1} steps"
                     + ("" if captured else " (no capture)"), fontsize=9)
    handles = _trajectory_key(every, any_capture)
    if spare:
        key = axes[-1]
        key.set_axis_off()
        key.legend(handles=handles, loc="center", fontsize=9, frameon=False,
                   title="grey lines: edges of the world,\ncrossed, not wrapped",
                   title_fontsize=9)
    else:
        fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=9,
                   frameon=False)
    if title:
        fig.suptitle(title)
    return fig

"""Figures 6 and 7: the situations B-1..B-3 and chaser B's Q over its action disc; the frames of
the Q-explorer (:mod:`chasebook.widgets`) and Q across training snapshots."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from chasebook.plotting._common import FRAME_WIDTH, legible, panel_grid
from chasebook.task.situations import A_OFFSET, PAPER_DIRECTIONS, SITUATIONS

__all__ = ["plot_situations", "plot_q_snapshots", "draw_q_snapshot", "compass_name",
           "explorer_half_width", "draw_explorer_world", "plot_explorer_frame",
           "plot_q_over_training"]


@legible
def plot_situations(snapshots=None, *, ax=None) -> Figure:
    """Fig. 6 redrawn: the unit circle around the prey, A 0.5 south, B's three positions."""
    if ax is None:
        fig = Figure(figsize=(4.2, 4.2), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    ax.add_patch(Circle((0, 0), 1.0, fill=False, color="k", lw=1))
    ax.plot(0, 0, "ko", ms=8, label="prey")
    ax.plot(*A_OFFSET, "s", color="C0", ms=8, label="chaser A")
    for name, (bx, by) in SITUATIONS.items():
        ax.plot(bx, by, "^", color="C3", ms=9)
        ax.annotate(name, (bx, by), textcoords="offset points", xytext=(6, 6))
        d = PAPER_DIRECTIONS[name]
        ax.annotate("", xy=(bx + 0.45 * np.cos(d), by + 0.45 * np.sin(d)), xytext=(bx, by),
                    arrowprops=dict(arrowstyle="->", color="0.5", ls="--"))
    if snapshots is not None:
        for snap in snapshots:
            bx, by = snap.chaser_b
            ax.annotate("", xy=(bx + snap.action[0], by + snap.action[1]), xytext=(bx, by),
                        arrowprops=dict(arrowstyle="->", color="C3", lw=2))
    ax.plot([], [], "^", color="C3", label="chaser B (B-1, B-2, B-3)")
    ax.plot([], [], "--", color="0.5", label="best move reported in the paper")
    if snapshots is not None:
        ax.plot([], [], "-", color="C3", lw=2, label="learned greedy move")
    ax.set_aspect("equal")
    ax.set_xlim(-1.6, 1.6)
    ax.set_ylim(-1.2, 2.3)
    ax.set_xlabel("x (east)")
    ax.set_ylabel("y (north)")
    ax.set_title("Situations for the Q-function snapshots")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=9, frameon=False)
    return fig


def draw_q_snapshot(ax, snap, *, vmin=None, vmax=None, show_path: bool = True):
    """Heat map of one QSnapshot on ``ax`` with the greedy action (and search path) marked."""
    g = snap.grid
    extent = (g[0], g[-1], g[0], g[-1])
    image = ax.imshow(snap.q.T, origin="lower", extent=extent, cmap="viridis", vmin=vmin,
                      vmax=vmax, interpolation="nearest")
    ax.add_patch(Circle((0, 0), 1.0, fill=False, color="w", lw=0.8))
    if show_path and snap.path:
        path = np.array(snap.path)
        ax.plot(path[:, 0], path[:, 1], "-o", color="w", ms=2.5, lw=0.8)
    ax.plot(*snap.action, "*", color="red", ms=12, mec="k", label="argmax (mesh search)")
    d = PAPER_DIRECTIONS.get(snap.name)
    if d is not None:
        ax.annotate("", xy=(0.9 * np.cos(d), 0.9 * np.sin(d)), xytext=(0, 0),
                    arrowprops=dict(arrowstyle="->", color="w", ls="--"))
    ax.set_aspect("equal")
    ax.set_xlabel("action x (east)")
    ax.set_ylabel("action y (north)")
    error = getattr(snap, "direction_error", None)
    ax.set_title(f"{snap.name}\n{np.degrees(error):.0f}° off the paper's move"
                 if error is not None else snap.name, fontsize=9)
    return image


@legible
def plot_q_snapshots(snapshots, *, title: str | None = None) -> Figure:
    """Fig. 7: chaser B's Q over its action disc for B-1, B-2 and B-3."""
    snapshots = list(snapshots)
    fig, axes = panel_grid(len(snapshots), 3.2)  # two per row: legible at the column width
    for ax, snap in zip(axes, snapshots):
        image = draw_q_snapshot(ax, snap)
        fig.colorbar(image, ax=ax, shrink=0.8, label="Q")
    if title:
        fig.suptitle(title)
    return fig


# ------------------------------------------------------------------- the Q-explorer's frames
_COMPASS = ("east", "north-east", "north", "north-west", "west", "south-west", "south",
            "south-east")


def compass_name(angle: float) -> str:
    """The nearest of the eight compass directions to ``angle`` (radians, east = 0,
    north = pi/2)."""
    k = int(np.round(float(angle) / (np.pi / 4))) % 8
    return _COMPASS[k]


def explorer_half_width(frames) -> float:
    """Half side of a world window that shows every agent and B's landing point of ``frames``:
    the smallest of 2, 2.5, 3, ... that fits (with a margin of 0.4), at most ``world_size / 2``."""
    reach, half = 0.0, np.inf
    for frame in frames:
        snap = frame.snap
        b = np.asarray(snap.chaser_b)
        points = np.concatenate([np.asarray(snap.chaser_a), b, b + np.asarray(snap.action)])
        reach = max(reach, float(np.max(np.abs(points))) + 0.4)
        half = min(half, 0.5 * frame.world_size)
    return float(min(half, max(2.0, np.ceil(reach * 2.0) / 2.0)))


def draw_explorer_world(ax, frame, *, half_width: float | None = None, legend: bool = True):
    """The world around the prey for one explorer frame: the capture zone, Fig. 2's case-1
    region for the frame's chaser A, the prey, A, B and B's greedy move.

    ``frame`` is a :class:`chasebook.widgets.ExplorerFrame` (any object with its fields works).
    ``half_width`` is half the side of the window shown; by default the smallest of 2, 2.5, ...
    that holds every agent and B's landing point (:func:`explorer_half_width`).
    """
    snap = frame.snap
    a, b = np.asarray(snap.chaser_a), np.asarray(snap.chaser_b)
    landing = b + np.asarray(snap.action)
    if half_width is None:
        half_width = explorer_half_width([frame])
    g = frame.world_grid
    if np.any(frame.case1):
        ax.contourf(g, g, frame.case1.T.astype(float), levels=[0.5, 1.5], colors=["#5a5a5a"],
                    alpha=0.35)
    ax.add_patch(Circle((0, 0), frame.capture_radius, fill=False, color="k", lw=1))
    ax.plot(0, 0, "o", color="0.1", ms=7, label="prey")
    ax.plot(*a, "s", color="C0", ms=7, label="chaser A")
    ax.plot(*b, "^", color="C3", ms=8, label="chaser B")
    ax.annotate("", xy=tuple(landing), xytext=tuple(b),
                arrowprops=dict(arrowstyle="->", color="C3", lw=1.8))
    ax.plot(*landing, "^", color="C3", mfc="none", ms=8, label="B after its greedy move")
    ax.fill([], [], color="#5a5a5a", alpha=0.35, label="case 1 for B (given A)")
    ax.set_xlim(-half_width, half_width)
    ax.set_ylim(-half_width, half_width)
    ax.set_aspect("equal")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_xlabel("x relative to the prey (east)")
    ax.set_ylabel("y (north)")
    ax.set_title("the world around the prey", fontsize=9)
    if legend:
        ax.legend(loc="lower left", fontsize=9, framealpha=0.8)
    return ax


@legible
def plot_explorer_frame(frame, *, fig: Figure | None = None, vmin=None, vmax=None,
                        show_path: bool = True, half_width: float | None = None,
                        figsize=(FRAME_WIDTH, 4.3)) -> Figure:
    """One view of the Q-explorer: chaser B's Q over its action disc (heat map, search path,
    argmax) beside the world positions of the prey, A and B.

    Parameters
    ----------
    frame : chasebook.widgets.ExplorerFrame
    fig : Figure, optional
        Drawn into (after clearing it), e.g. a frame of an animation; by default a new Figure.
    vmin, vmax : float, optional
        Colour limits of the heat map (default: this frame's range).
    show_path : bool
        Draw the centres of the §3.3 search circles.
    half_width : float, optional
        Half side of the world window (see :func:`draw_explorer_world`).
    """
    if fig is None:
        fig = Figure(figsize=figsize, layout="constrained")
    else:
        fig.clear()
    ax_q, ax_w = fig.subplots(1, 2, width_ratios=[1.2, 1.0])
    image = draw_q_snapshot(ax_q, frame.snap, vmin=vmin, vmax=vmax, show_path=show_path)
    fig.colorbar(image, ax=ax_q, shrink=0.85, label="Q(s, a)")
    draw_explorer_world(ax_w, frame, half_width=half_width, legend=False)
    if show_path:
        ax_q.plot([], [], "-o", color="0.6", ms=2.5, lw=0.8, label="search path (circle centres)")
    if frame.snap.name in PAPER_DIRECTIONS:
        ax_q.plot([], [], "--", color="0.6", label="best move reported in the paper")
    handles, labels = [], []
    for ax in (ax_q, ax_w):
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    fig.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=9, frameon=False)
    snap = frame.snap
    fig.suptitle(f"after {frame.episodes} episodes (snapshot {frame.snapshot}): greedy move "
                 f"{np.degrees(snap.direction):.0f}° ({compass_name(snap.direction)}), "
                 f"|a| = {np.hypot(*snap.action):.2f}, Q = {snap.value:.3f}", fontsize=9)
    return fig


@legible
def plot_q_over_training(snapshots, episodes, *, title: str | None = None) -> Figure:
    """Small multiples: one situation's Q over B's action disc at successive training snapshots.

    Parameters
    ----------
    snapshots : sequence of QSnapshot
        The same situation, one per training snapshot.
    episodes : sequence of int
        Episodes completed at each snapshot (panel titles).

    Each panel has its own colour scale (printed under its title): early Q-functions are much
    flatter than late ones.
    """
    snapshots = list(snapshots)
    episodes = list(episodes)
    if not snapshots or len(snapshots) != len(episodes):
        raise ValueError(f"need one episode count per snapshot, got {len(snapshots)} "
                         f"snapshots and {len(episodes)} episode counts")
    n = len(snapshots)
    cols = min(n, 3)                             # three per row: legible at the column width
    rows = int(np.ceil(n / cols))
    fig = Figure(figsize=(2.15 * cols, 2.45 * rows + 0.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, snap, ep in zip(axes, snapshots, episodes):
        draw_q_snapshot(ax, snap, show_path=False)
        finite = snap.q[np.isfinite(snap.q)]
        ax.set_title(f"{ep} episodes\nQ in [{finite.min():.2f}, {finite.max():.2f}]",
                     fontsize=9)
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.set_xticks([-1, 0, 1])                # few ticks: the panels are small
        ax.set_yticks([-1, 0, 1])
        ax.tick_params(labelsize=9)
    for ax in axes[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig

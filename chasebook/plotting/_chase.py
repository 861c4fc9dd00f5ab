"""The chase task of §3.1-3.2 drawn: Fig. 1 (the problem on the torus), trajectories on the
torus, episodes animated, Fig. 2's capture zone and case-1 region, the reward cases, the minimal
image, the prey's rule, the noisy moves and the baselines' steps to capture.

Trajectories live on a torus: a move that leaves the square ``[0, L)^2`` through one edge
re-enters through the opposite one.  :func:`wrap_segments` cuts a track where it crosses an
edge, so a line is drawn to the edge and continued from the opposite edge, never straight
across the whole square.  Line widths follow Fig. 5 of Tamakoshi & Ishii (2002): thin for the
prey, medium for chaser A, thick for chaser B; a capture is marked by two arcs whose centre is
the position where the prey was captured.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import Animation, FuncAnimation
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Arc, Circle, FancyArrowPatch, Patch, Rectangle

from chasebook.base.checks import check_int
from chasebook.base.config import ChaseConfig
from chasebook.plotting._common import COLUMN_WIDTH, FRAME_WIDTH
from chasebook.plotting._common import fig_ax as _fig_ax
from chasebook.plotting._common import legible
from chasebook.task.chase import (CASE_1, CASE_NAMES, CHASER_A, CHASER_B, PREY, minimal_image,
                                  reward_case)

__all__ = [
    "FIG1_POSITIONS",
    "plot_chase_problem",
    "AGENT_STYLE",
    "CASE_COLORS",
    "wrap_segments",
    "plot_trajectories",
    "animate_episode",
    "animation_html",
    "plot_reward_regions",
    "plot_reward_cases",
    "plot_minimal_image",
    "plot_prey_rule",
    "plot_move_noise",
    "plot_capture_within",
]

AGENT_STYLE: dict[int, dict] = {
    PREY: dict(label="prey", color="0.1", lw=0.9, marker="o", ms=4),
    CHASER_A: dict(label="chaser A", color="C0", lw=1.9, marker="s", ms=5),
    CHASER_B: dict(label="chaser B", color="C3", lw=3.2, marker="^", ms=6),
}
"""colour, line width (Fig. 5: thin prey, medium A, thick B) and marker of each agent row"""

CASE_COLORS: tuple[str, ...] = ("#ffffff", "#e3e3e3", "#b5b5b5", "#5a5a5a")
"""fill of the reward cases 0-3 (neither, one in zone, case 2, case 1: Fig. 2's gray area)"""


_AGENT_COLOURS: dict[str, str] = {"prey": "black", "A": "tab:blue", "B": "tab:orange"}
"""colour of each agent in every chase figure of the book"""

FIG1_POSITIONS = np.array([[0.7, 3.6],    # prey, near the west edge
                           [1.5, 3.2],    # A, inside the capture zone
                           [6.4, 3.3]])   # B, across the edge from the prey
"""positions ``[prey, A, B]`` drawn by :func:`plot_chase_problem` by default: the prey's capture
zone and B's move circle both cross the world's edge, and B sees the prey through it"""

# ------------------------------------------------------------------------------ Fig. 1
def _torus_images(centre, radius, world_size):
    """Copies of a circle shifted by multiples of L that reach into the square [0, L]^2."""
    for dx, dy in itertools.product((-world_size, 0.0, world_size), repeat=2):
        cx, cy = centre[0] + dx, centre[1] + dy
        if -radius < cx < world_size + radius and -radius < cy < world_size + radius:
            yield (cx, cy), (dx, dy)


@legible
def plot_chase_problem(positions=None, config: ChaseConfig | None = None, *,
                       show_observation: bool = True) -> Figure:
    """Fig. 1 of Tamakoshi & Ishii (2002) redrawn: the chase problem on a torus.

    The square world of side ``L`` with joined edges (drawn as matching arrow marks on opposite
    edges), the prey and its capture zone (a circle of radius ``capture_radius``), chasers A and
    B and the circles of radius ``max_move`` within which each may move in one step.  A circle
    that crosses an edge reappears on the opposite side.

    Parameters
    ----------
    positions : array_like (3, 2), optional
        Rows ``[prey, A, B]`` in ``[0, L)``; :data:`FIG1_POSITIONS` if omitted.
    config : ChaseConfig, optional
        Uses ``world_size``, ``capture_radius`` and ``max_move``; ``ChaseConfig()`` if omitted.
    show_observation : bool
        Draw chaser A's observation ``s = {s^p, s^c}``: the minimal-image vectors from A to the
        prey and from A to B (computed by :func:`chasebook.task.chase.minimal_image`).

    Returns
    -------
    matplotlib.figure.Figure
        One axes, titled, with a legend.
    """
    config = ChaseConfig() if config is None else config
    p = np.array(FIG1_POSITIONS if positions is None else positions, dtype=float)
    if p.shape != (3, 2):
        raise ValueError(f"positions must have shape (3, 2) with rows [prey, A, B], "
                         f"got {p.shape}")
    L = float(config.world_size)
    fig, ax = plt.subplots(figsize=(6.2, 6.2))
    ax.set_xlim(0, L)
    ax.set_ylim(0, L)
    ax.set_aspect("equal")
    ax.set_xticks(np.arange(0, L + 1e-9, 1.0))
    ax.set_yticks(np.arange(0, L + 1e-9, 1.0))
    ax.grid(True, color="0.9", lw=0.6)
    ax.set_axisbelow(True)

    # the capture zone around the prey, and each chaser's move circle, with their torus copies
    for centre, _ in _torus_images(p[PREY], config.capture_radius, L):
        ax.add_patch(Circle(centre, config.capture_radius, facecolor="tab:red", alpha=0.12,
                            edgecolor="tab:red", lw=1.2))
    for row, name in ((CHASER_A, "A"), (CHASER_B, "B")):
        for centre, _ in _torus_images(p[row], config.max_move, L):
            ax.add_patch(Circle(centre, config.max_move, fill=False, ls="--", lw=1.3,
                                edgecolor=_AGENT_COLOURS[name]))

    if show_observation:
        to_prey = minimal_image(p[PREY] - p[CHASER_A], L)
        to_b = minimal_image(p[CHASER_B] - p[CHASER_A], L)
        for vec, colour, style in ((to_prey, _AGENT_COLOURS["prey"], "-"),
                                   (to_b, _AGENT_COLOURS["B"], ":")):
            # an arrow that leaves the square re-enters from the opposite side
            for dx, dy in itertools.product((-L, 0.0, L), repeat=2):
                start = p[CHASER_A] + (dx, dy)
                ax.add_patch(FancyArrowPatch(start, start + vec, arrowstyle="-|>",
                                             mutation_scale=12, color=colour, lw=1.1,
                                             ls=style, shrinkA=4, shrinkB=4))

    ax.plot(*p[PREY], "o", color=_AGENT_COLOURS["prey"], ms=8, zorder=5)
    ax.plot(*p[CHASER_A], "s", color=_AGENT_COLOURS["A"], ms=9, zorder=5)
    ax.plot(*p[CHASER_B], "^", color=_AGENT_COLOURS["B"], ms=10, zorder=5)
    for row, label in ((PREY, "prey"), (CHASER_A, "A"), (CHASER_B, "B")):
        ax.annotate(label, p[row], xytext=(7, 7), textcoords="offset points", fontsize=11,
                    color=_AGENT_COLOURS["prey" if row == PREY else label], zorder=6)

    # joined edges: one arrowhead on the west and east edges, two on the south and north
    kw = dict(color="0.35", ms=9, clip_on=False, zorder=6)
    for x in (0.0, L):
        ax.plot(x, L / 2, "^", **kw)
    for y in (0.0, L):
        ax.plot(L / 2 - 0.15, y, ">", **kw)
        ax.plot(L / 2 + 0.15, y, ">", **kw)

    handles = [
        Line2D([], [], marker="o", ls="", color=_AGENT_COLOURS["prey"], label="prey"),
        Line2D([], [], marker="s", ls="", color=_AGENT_COLOURS["A"], label="chaser A"),
        Line2D([], [], marker="^", ls="", color=_AGENT_COLOURS["B"], label="chaser B"),
        Patch(facecolor="tab:red", alpha=0.25, edgecolor="tab:red",
              label=f"capture zone (radius {config.capture_radius:g})"),
        Line2D([], [], ls="--", color="0.3",
               label=f"move circle, |a| $\\leq$ {config.max_move:g}"),
    ]
    if show_observation:
        handles += [Line2D([], [], color=_AGENT_COLOURS["prey"], label="A's $s^p$: A to prey"),
                    Line2D([], [], color=_AGENT_COLOURS["B"], ls=":",
                           label="A's $s^c$: A to B")]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=3,
              fontsize=9, frameon=False)
    ax.set_title(f"The chase problem on a {L:g} x {L:g} torus (after Fig. 1)")
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------- geometry
def wrap_segments(track, world_size: float) -> list[np.ndarray]:
    """Cut a track on the torus into polylines that never jump across the square.

    Each move from ``track[t]`` to ``track[t + 1]`` is taken to be the minimal image of their
    difference (every move is shorter than ``L / 2``).  Where the move leaves ``[0, L)^2``,
    the line is drawn to the edge and a new polyline starts at the matching point of the
    opposite edge (through a corner, a move crosses two edges).

    Parameters
    ----------
    track : array_like, shape (T + 1, 2)
        Positions of one agent, each in ``[0, L)^2``.
    world_size : float
        Side ``L`` of the square world.

    Returns
    -------
    list of numpy.ndarray, each (k, 2)
        Polylines inside ``[0, L]^2``, in the order travelled; the points of ``track`` appear
        in them in order, and each edge crossing adds one point on the edge to the polyline it
        ends and one on the opposite edge to the polyline it starts.  A single position gives
        one polyline of one point; an empty track gives no polyline.
    """
    p = np.asarray(track, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"track must have shape (T + 1, 2), got {p.shape}")
    if len(p) == 0:
        return []
    length = float(world_size)
    polylines: list[list[np.ndarray]] = [[p[0].copy()]]
    moves = minimal_image(np.diff(p, axis=0), length)
    for t, move in enumerate(moves):
        start = p[t]
        end = start + move
        crossings = []                       # (fraction of the move, coordinate, edge value)
        for c in (0, 1):
            if end[c] < 0.0:
                crossings.append(((0.0 - start[c]) / move[c], c, 0.0))
            elif end[c] >= length:
                crossings.append(((length - start[c]) / move[c], c, length))
        crossings.sort()
        offset = np.zeros(2)                 # cell of the current piece, in units of L
        for s, c, edge in crossings:
            point = start + s * move - offset * length
            point[c] = edge                  # exactly on the edge it leaves through
            polylines[-1].append(point)
            offset[c] += 1.0 if edge > 0 else -1.0
            entry = point.copy()
            entry[c] = length - edge         # the opposite edge
            polylines.append([entry])
        polylines[-1].append(p[t + 1].copy())
    return [np.array(line) for line in polylines]


def _periodic_copies(centre, radius: float, world_size: float) -> list[np.ndarray]:
    """Centres of the copies of a disc that show inside the square (a disc near an edge
    reappears at the opposite edge)."""
    out = []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            c = np.asarray(centre, dtype=float) + world_size * np.array([dx, dy])
            if (-radius < c[0] < world_size + radius) and (-radius < c[1] < world_size + radius):
                out.append(c)
    return out


def _check_tracks(tracks) -> np.ndarray:
    tracks = np.asarray(tracks, dtype=np.float64)
    if tracks.ndim != 3 or tracks.shape[1:] != (3, 2):
        raise ValueError(f"tracks must have shape (T + 1, 3, 2) with rows [prey, A, B], "
                         f"got {tracks.shape}")
    if len(tracks) == 0:
        raise ValueError("tracks must hold at least the start positions")
    return tracks


def _infer_captured(tracks: np.ndarray, config) -> bool:
    """An episode ended in a capture if its last positions are case 1 and it stopped before
    the step cap (a capture leaves the prey where it was assessed)."""
    steps = len(tracks) - 1
    return bool(steps > 0 and steps < config.max_steps
                and int(reward_case(tracks[-1], config)) == CASE_1)


def _capture_arcs(ax, centre, radius: float, color="k", lw=1.4) -> list:
    """Two arcs, '( )', whose centre is the capture position (Fig. 5 of the paper)."""
    arcs = [Arc(tuple(centre), 2 * radius, 2 * radius, theta1=115, theta2=245, color=color,
                lw=lw, zorder=6, gid="capture"),
            Arc(tuple(centre), 2 * radius, 2 * radius, theta1=-65, theta2=65, color=color,
                lw=lw, zorder=6, gid="capture")]
    for arc in arcs:
        ax.add_patch(arc)
    return arcs


def _draw_episode(ax, tracks: np.ndarray, config, *, captured: bool, zone: bool,
                  show_start: bool, arc_radius: float, legend: bool) -> list:
    """Draw the tracks on ``ax``; return every artist added (the animation removes them)."""
    length = config.world_size
    artists = []
    for row in (PREY, CHASER_A, CHASER_B):
        style = AGENT_STYLE[row]
        for k, line in enumerate(wrap_segments(tracks[:, row], length)):
            (art,) = ax.plot(line[:, 0], line[:, 1], color=style["color"], lw=style["lw"],
                             solid_capstyle="round", zorder=3 + (row == PREY),
                             label=style["label"] if (k == 0 and legend) else "_nolegend_",
                             gid=f"track-{style['label']}")
            artists.append(art)
        if show_start and len(tracks) > 1:
            (art,) = ax.plot(*tracks[0, row], marker=style["marker"], ms=style["ms"],
                             mfc="white", mec=style["color"], mew=1.2, ls="none", zorder=5,
                             label="_nolegend_", gid="start")
            artists.append(art)
        (art,) = ax.plot(*tracks[-1, row], marker=style["marker"], ms=style["ms"],
                         color=style["color"], ls="none", zorder=5, label="_nolegend_",
                         gid="now")
        artists.append(art)
    if zone:
        for c in _periodic_copies(tracks[-1, PREY], config.capture_radius, length):
            art = Circle(tuple(c), config.capture_radius, fill=False, ls="--", lw=0.8,
                         color="0.45", zorder=2, gid="zone")
            ax.add_patch(art)
            artists.append(art)
    if captured:
        artists += _capture_arcs(ax, tracks[-1, PREY], arc_radius)
    return artists


def _torus_axes(ax, length: float) -> None:
    ax.set_xlim(0, length)
    ax.set_ylim(0, length)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")


# ---------------------------------------------------------------------------- trajectories
@legible
def plot_trajectories(tracks, config, ax=None, *, captured: bool | None = None,
                      zone: bool = False, show_start: bool = True, legend: bool = True,
                      arc_radius: float = 0.3, title: str | None = None) -> Figure:
    """One episode's trajectories on the torus, drawn across the wrap-around edges (Fig. 5).

    Parameters
    ----------
    tracks : array_like, shape (T + 1, 3, 2)
        Positions of ``[prey, A, B]`` at every step, e.g. ``evaluate_policy(...,
        record=True).tracks[k]``.
    config : ChaseConfig
        Uses ``world_size`` (and ``capture_radius``, ``max_steps`` and the case-1 rule).
    ax : matplotlib.axes.Axes, optional
        Draw here; by default on a new figure.
    captured : bool, optional
        Mark the prey's last position with two arcs (the paper: "the center of the two arcs
        denotes the position where the prey is captured").  By default inferred: the episode
        stopped before ``max_steps`` with its last positions in case 1.
    zone : bool
        Also draw the capture zone around the prey's last position.
    show_start : bool
        Open markers at the start positions (filled markers are the last positions).
    legend : bool
        Label the three tracks (thin prey, medium A, thick B).
    arc_radius : float
        Radius of the two capture arcs.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    tracks = _check_tracks(tracks)
    if captured is None:
        captured = _infer_captured(tracks, config)
    fig, ax = _fig_ax(ax, (4.2, 4.2))
    _draw_episode(ax, tracks, config, captured=bool(captured), zone=zone,
                  show_start=show_start, arc_radius=arc_radius, legend=legend)
    _torus_axes(ax, config.world_size)
    if legend:
        handles, labels = ax.get_legend_handles_labels()
        if captured:
            handles.append(Line2D([], [], color="k", lw=0, marker="$()$", ms=11))
            labels.append("capture")
        ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
                  fontsize=9, frameon=False, handlelength=1.6, columnspacing=1.0)
    if title:
        ax.set_title(title)
    return fig


@legible
def animate_episode(tracks, config, *, captured: bool | None = None, max_frames: int = 60,
                    interval: int = 350, figsize=(FRAME_WIDTH, 5.2), dpi: int = 100,
                    zone: bool = True,
                    title: str | None = None, close: bool = True) -> FuncAnimation:
    """An episode as a matplotlib animation: the agents move, leaving their tracks behind.

    Frame ``i`` shows the positions after step ``t_i`` and the tracks up to it, drawn across
    the wrap-around edges as in :func:`plot_trajectories`, the capture zone around the prey
    (dashed, with its copy across an edge) and, on the last frame of a captured episode, the
    two arcs.  Embed it in a page with ``HTML(animation_html(anim))`` (:func:`animation_html`).

    Parameters
    ----------
    tracks : array_like, shape (T + 1, 3, 2)
    config : ChaseConfig
    captured : bool, optional
        As in :func:`plot_trajectories` (inferred by default).
    max_frames : int
        At most this many frames: with more than ``max_frames`` positions, every ``k``-th is
        shown (``k`` the smallest stride that fits), always including the first and last.
        Slice ``tracks`` to show only part of a long episode step by step.
    interval : int
        Milliseconds between frames.
    figsize, dpi
        Size of the frames: the width of the book's output area at 100 dpi by default, so
        they are shown unscaled (every frame is one embedded PNG).
    zone : bool
        Draw the capture zone.
    title : str, optional
        Prefix of each frame's title ("step t" is appended).
    close : bool
        Detach the figure from pyplot (no stray static copy under the animation in a notebook).

    Returns
    -------
    matplotlib.animation.FuncAnimation
        ``anim.frame_steps`` lists the step shown by each frame.
    """
    tracks = _check_tracks(tracks)
    max_frames = check_int("max_frames", max_frames, 2)
    if captured is None:
        captured = _infer_captured(tracks, config)
    last = len(tracks) - 1
    stride = max(1, math.ceil(len(tracks) / max_frames))
    frame_steps = list(range(0, last + 1, stride))
    if frame_steps[-1] != last:
        if len(frame_steps) == max_frames:
            frame_steps[-1] = last
        else:
            frame_steps.append(last)

    fig = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    ax = fig.add_subplot()
    _torus_axes(ax, config.world_size)
    ax.set_xticks([0, config.world_size / 2, config.world_size])   # few tick labels: every
    ax.set_yticks([0, config.world_size / 2, config.world_size])   # frame lays them out anew
    ax.tick_params(labelsize=9)
    ax.xaxis.label.set_size(9)
    ax.yaxis.label.set_size(9)
    handles = [Line2D([], [], color=AGENT_STYLE[r]["color"], lw=AGENT_STYLE[r]["lw"],
                      marker=AGENT_STYLE[r]["marker"], ms=4, label=AGENT_STYLE[r]["label"])
               for r in (PREY, CHASER_A, CHASER_B)]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.03, 1.0), fontsize=9,
              frameon=False)                # beside the torus, never over the agents
    drawn: list = []

    def update(i):
        for art in drawn:
            art.remove()
        drawn.clear()
        t = frame_steps[i]
        end = bool(captured) and t == last
        drawn.extend(_draw_episode(ax, tracks[:t + 1], config, captured=end, zone=zone,
                                   show_start=True, arc_radius=0.3, legend=False))
        text = f"step {t}" + (" — captured" if end else "")
        ax.set_title(f"{title}: {text}" if title else text, fontsize=9)
        return drawn

    anim = FuncAnimation(fig, update, frames=len(frame_steps), interval=interval, blit=False,
                         repeat=True)
    anim.frame_steps = frame_steps
    update(len(frame_steps) - 1)     # lay the figure out once, on the fullest frame, then
    fig.draw_without_rendering()     # freeze it: a constrained layout per frame would
    fig.set_layout_engine("none")    # double the time it takes to render the animation
    update(0)
    if close:
        import matplotlib.pyplot as plt
        plt.close(fig)
    return anim


# ------------------------------------------------------------------- offline animation HTML
_SVG_OPEN = ('<svg class="chasebook-anim-icon" viewBox="0 0 16 16" width="1em" height="1em" '
             'fill="currentColor" aria-hidden="true" focusable="false" '
             'style="vertical-align:-0.125em">')
_ANIMATION_ICONS: dict[str, str] = {
    # the shapes of the Font Awesome icons matplotlib's buttons name, drawn on a 16 x 16 grid
    "fa-minus": '<rect x="2" y="7" width="12" height="2"/>',
    "fa-plus": '<path d="M7 2h2v5h5v2H9v5H7V9H2V7h5z"/>',
    "fa-play": '<path d="M4 2l10 6-10 6z"/>',
    "fa-play fa-flip-horizontal": '<path d="M12 2L2 8l10 6z"/>',
    "fa-pause": '<path d="M3 2h4v12H3zM9 2h4v12H9z"/>',
    "fa-step-backward": '<path d="M2 2h2v12H2zM14 2L5 8l9 6z"/>',
    "fa-step-forward": '<path d="M12 2h2v12h-2zM2 2l9 6-9 6z"/>',
    "fa-fast-backward": '<path d="M1 2h2v12H1zM9 2L3 8l6 6zM15 2L9 8l6 6z"/>',
    "fa-fast-forward": '<path d="M13 2h2v12h-2zM7 2l6 6-6 6zM1 2l6 6-6 6z"/>',
}
_FA_LINK = re.compile(r'<link\b[^>]*\bhref="[^"]*font-awesome[^"]*"[^>]*>\s*', re.IGNORECASE)
_FA_ICON = re.compile(r'<i\s+class="fa\s+([^"]*)"\s*>\s*</i>')


def animation_html(anim: Animation, **kwargs) -> str:
    """``anim.to_jshtml(**kwargs)`` made to work offline: the same player, with no web link.

    matplotlib's JavaScript player links a Font Awesome stylesheet on a CDN and draws its
    buttons with that icon font, so without a network the buttons are blank.  This returns
    the same HTML with the ``<link>`` removed and each icon replaced by an inline SVG of the
    same shape (in the text colour); every button keeps its ``title`` and ``aria-label``
    ("Play", "Next frame", ...).  Show it in a notebook with ``IPython.display.HTML``.

    Parameters
    ----------
    anim : matplotlib.animation.Animation
    **kwargs
        Passed to :meth:`matplotlib.animation.Animation.to_jshtml` (``fps``, ``embed_frames``,
        ``default_mode``).

    Returns
    -------
    str

    Raises
    ------
    TypeError
        ``anim`` is not a matplotlib animation.
    RuntimeError
        The player names an icon this function has no drawing for, or still links a web
        address (a matplotlib whose player markup changed).
    """
    if not isinstance(anim, Animation):
        raise TypeError(f"anim must be a matplotlib.animation.Animation, got "
                        f"{type(anim).__name__}")
    html = _FA_LINK.sub("", anim.to_jshtml(**kwargs))

    def icon(match: re.Match) -> str:
        name = " ".join(match.group(1).split())
        if name not in _ANIMATION_ICONS:
            raise RuntimeError(f"matplotlib's animation player uses the icon {name!r}, which "
                               f"animation_html has no drawing for")
        return _SVG_OPEN + _ANIMATION_ICONS[name] + "</svg>"

    html = _FA_ICON.sub(icon, html)
    leftover = re.search(r'<i\s+class="fa\b|\bhref="https?:|\bsrc="https?:', html)
    if leftover:
        raise RuntimeError(f"animation_html could not make matplotlib's player offline: it "
                           f"still holds {html[leftover.start():leftover.start() + 60]!r}")
    return html


# --------------------------------------------------------------------- the reward (Fig. 2)
@legible
def plot_reward_regions(xs, ys, cases, positions, config, ax=None, *,
                        title: str | None = None, legend: bool = True) -> Figure:
    """Fig. 2: the capture zone and the case each position of chaser B would produce.

    Parameters
    ----------
    xs, ys : arrays (nx,), (ny,)
        Grid of B's positions.
    cases : int array (ny, nx)
        ``reward_case`` with B at ``(xs[j], ys[i])`` (codes of
        :data:`chasebook.task.chase.CASE_NAMES`).
    positions : array_like (3, 2)
        Rows ``[prey, A, B]``; the prey and A are drawn, B's row is ignored.
    config : ChaseConfig
        Uses ``capture_radius``.
    """
    p = np.asarray(positions, dtype=float)
    fig, ax = _fig_ax(ax, (4.4, 4.4))
    cmap = ListedColormap(CASE_COLORS)
    norm = BoundaryNorm(np.arange(-0.5, len(CASE_COLORS)), cmap.N)
    ax.pcolormesh(xs, ys, np.asarray(cases), cmap=cmap, norm=norm, shading="nearest",
                  rasterized=True)
    ax.add_patch(Circle(tuple(p[PREY]), config.capture_radius, fill=False, lw=1.2, color="k",
                        gid="zone"))
    for row, name in ((PREY, "prey"), (CHASER_A, "A")):
        style = AGENT_STYLE[row]
        ax.plot(*p[row], marker=style["marker"], color=style["color"], ms=7, ls="none",
                label=name)
        ax.annotate(name, p[row], xytext=(6, -10), textcoords="offset points", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(ys[0], ys[-1])
    ax.set_xlabel("x of chaser B")
    ax.set_ylabel("y of chaser B")
    if legend:
        patches = [Patch(facecolor=c, edgecolor="0.4", label=CASE_NAMES[k])
                   for k, c in enumerate(CASE_COLORS)]
        ax.legend(handles=patches, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2,
                  fontsize=9, frameon=False)          # below the axes, off the data
    if title:
        ax.set_title(title, fontsize=10)
    return fig


@legible
def plot_reward_cases(examples: Sequence, config, *, titles: Sequence[str] | None = None,
                      half_width: float = 1.6, ncols: int | None = None) -> Figure:
    """Hand-built positions, one small panel each: the zone, the three agents and the two
    vectors of the case-1 test (A -> prey, A -> B).

    Positions are drawn as minimal images around the prey, so an example that straddles an
    edge of the torus is drawn as the agents see it.

    Parameters
    ----------
    examples : sequence of array_like (3, 2)
    config : ChaseConfig
    titles : sequence of str, optional
    half_width : float
        Each panel shows at least the square of this half-width around the prey, and more if
        an agent lies outside it.
    """
    n = len(examples)
    ncols = n if ncols is None else ncols
    nrows = math.ceil(n / ncols)
    ncols = min(ncols, 3)                        # wider rows would not fit the column
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(2.15 * ncols, 2.35 * nrows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols)).ravel()
    for k, ax in enumerate(axes):
        if k >= n:
            ax.set_axis_off()
            continue
        p = np.asarray(examples[k], dtype=float)
        prey = p[PREY]
        rel = prey + minimal_image(p - prey, config.world_size)
        ax.add_patch(Circle(tuple(prey), config.capture_radius, fill=True, fc="0.93",
                            ec="0.3", lw=1, gid="zone"))
        for target in (PREY, CHASER_B):
            ax.add_patch(FancyArrowPatch(tuple(rel[CHASER_A]), tuple(rel[target]),
                                         arrowstyle="->", mutation_scale=10, color="0.35",
                                         lw=0.9, shrinkA=3, shrinkB=4, gid="case1-vector"))
        for row, name in ((PREY, "prey"), (CHASER_A, "A"), (CHASER_B, "B")):
            style = AGENT_STYLE[row]
            ax.plot(*rel[row], marker=style["marker"], color=style["color"], ms=6, ls="none")
            ax.annotate(name, rel[row], xytext=(4, 4), textcoords="offset points", fontsize=9)
        half = max(half_width, 1.15 * float(np.max(np.abs(rel - prey))))
        ax.set_xlim(prey[0] - half, prey[0] + half)
        ax.set_ylim(prey[1] - half, prey[1] + half)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        if titles is not None:
            ax.set_title(titles[k], fontsize=9)
    return fig


# ----------------------------------------------------------------------- torus and moves
@legible
def plot_minimal_image(positions, config, *, ax=None, title: str | None = None) -> Figure:
    """The wrap-around world and the minimal image: what chaser A sees of the prey and of B.

    The square is drawn with its eight neighbouring copies (faint); the solid arrows from A
    are the minimal-image vectors ``s^p`` and ``s^c`` (to the nearest copy of the prey and of
    B), the dotted ones the naive differences inside the square.
    """
    p = np.asarray(positions, dtype=float)
    length = config.world_size
    fig, ax = _fig_ax(ax, (5.2, 5.2))
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            home = dx == 0 and dy == 0
            ax.add_patch(Rectangle((dx * length, dy * length), length, length, fill=home,
                                   fc="0.97", ec="0.2" if home else "0.75",
                                   lw=1.4 if home else 0.8, zorder=0))
            for row in (PREY, CHASER_A, CHASER_B):
                style = AGENT_STYLE[row]
                ax.plot(*(p[row] + length * np.array([dx, dy])), marker=style["marker"],
                        color=style["color"], ms=6 if home else 4, alpha=1 if home else 0.35,
                        ls="none", label=style["label"] if home else "_nolegend_")
    a = p[CHASER_A]
    for row in (PREY, CHASER_B):
        color = AGENT_STYLE[row]["color"]
        naive = p[row] - a
        image = minimal_image(naive, length)
        ax.annotate("", a + naive, a, arrowprops=dict(arrowstyle="->", color=color, lw=1,
                                                       ls=":"))
        ax.annotate("", a + image, a, arrowprops=dict(arrowstyle="->", color=color, lw=2))
    ax.plot([], [], color="0.3", lw=2, label="minimal image (what A perceives)")
    ax.plot([], [], color="0.3", lw=1, ls=":", label="naive difference")
    ax.set_xlim(-0.45 * length, 1.45 * length)
    ax.set_ylim(-0.45 * length, 1.45 * length)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=9,
              frameon=False)                          # below the axes, off the data
    if title:
        ax.set_title(title, fontsize=10)
    return fig


@legible
def plot_prey_rule(positions, candidates, acceptable, chosen, config, *, ax=None,
                   half_width: float = 1.9, title: str | None = None) -> Figure:
    """The prey's rule for one position: its candidate moves, accepted or rejected.

    Parameters
    ----------
    positions : array_like (3, 2)
        Rows ``[prey, A, B]``.
    candidates : array_like (K, 2)
        The candidate points, in the order they are tried.
    acceptable : bool array (K,)
        Whether each brings the prey closer to neither chaser.
    chosen : array_like (2,)
        The prey's new position (the first acceptable candidate, or the prey's own position).
    config : ChaseConfig
        Uses ``prey_max_move`` and ``world_size``.

    Notes
    -----
    A candidate is rejected when it lies inside either dashed circle: centred on a chaser,
    through the prey, the set of points closer to that chaser than the prey is now.
    """
    p = np.asarray(positions, dtype=float)
    prey = p[PREY]
    rel = prey + minimal_image(p - prey, config.world_size)
    cand = prey + minimal_image(np.asarray(candidates, dtype=float) - prey, config.world_size)
    chosen = prey + minimal_image(np.asarray(chosen, dtype=float) - prey, config.world_size)
    acceptable = np.asarray(acceptable, dtype=bool)
    fig, ax = _fig_ax(ax, (4.6, 4.6))
    ax.add_patch(Circle(tuple(prey), config.prey_max_move, fill=True, fc="0.95", ec="0.5",
                        lw=0.8, zorder=0, gid="prey-disc"))
    for row in (CHASER_A, CHASER_B):
        r = float(np.hypot(*(rel[row] - prey)))
        ax.add_patch(Circle(tuple(rel[row]), r, fill=False, ls="--", lw=1,
                            color=AGENT_STYLE[row]["color"], gid="closer-region"))
    for row, name in ((PREY, "prey"), (CHASER_A, "A"), (CHASER_B, "B")):
        style = AGENT_STYLE[row]
        ax.plot(*rel[row], marker=style["marker"], color=style["color"], ms=7, ls="none",
                zorder=4)
        ax.annotate(name, rel[row], xytext=(5, -11), textcoords="offset points", fontsize=9)
    ax.plot(*cand[acceptable].T, "o", mfc="#2ca02c", mec="k", ms=7, ls="none", zorder=5,
            label="accepted")
    ax.plot(*cand[~acceptable].T, "X", color="#d62728", ms=7, ls="none", zorder=5,
            label="rejected")
    for k, c in enumerate(cand):
        ax.annotate(str(k + 1), c, xytext=(5, 3), textcoords="offset points", fontsize=9)
    if not np.allclose(chosen, prey):
        ax.annotate("", chosen, prey, arrowprops=dict(arrowstyle="->", lw=1.8, color="k"),
                    zorder=6)
    ax.plot(*chosen, "*", ms=16, mfc="none", mec="k", mew=1.3, ls="none", zorder=6,
            label="taken")
    ax.set_xlim(prey[0] - half_width, prey[0] + half_width)
    ax.set_ylim(prey[1] - half_width, prey[1] + half_width)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=9,
              frameon=False)                          # below the axes, off the data
    if title:
        ax.set_title(title, fontsize=10)
    return fig


@legible
def plot_move_noise(position, actions, endpoints, config, *, ax=None,
                    title: str | None = None) -> Figure:
    """Where chosen moves actually land: the radial noise of §3.1.

    Parameters
    ----------
    position : array_like (2,)
        The chaser's position (the centre of its unit circle).
    actions : array_like (n, 2)
        The chosen moves.
    endpoints : array_like (n, k, 2)
        ``k`` noisy outcomes of each move (e.g. :func:`chasebook.task.chase.apply_move`).
    config : ChaseConfig
        Uses ``max_move`` and ``world_size``.
    """
    position = np.asarray(position, dtype=float)
    actions = np.asarray(actions, dtype=float)
    ends = position + minimal_image(np.asarray(endpoints, dtype=float) - position,
                                    config.world_size)
    fig, ax = _fig_ax(ax, (4.2, 4.2))
    ax.add_patch(Circle(tuple(position), config.max_move, fill=False, lw=1, color="0.3",
                        gid="move-disc"))
    for k, a in enumerate(actions):
        color = f"C{k}"
        # the arrow (the chosen move) under its landing points, thin, so they stay visible
        ax.annotate("", position + a, position, arrowprops=dict(arrowstyle="->", color=color,
                                                                lw=1.0, alpha=0.8), zorder=2)
        ax.plot(*ends[k].T, ".", ms=3, alpha=0.5, color=color, zorder=3)
    ax.plot(*position, "ko", ms=5)
    r = 1.15 * config.max_move
    ax.set_xlim(position[0] - r, position[0] + r)
    ax.set_ylim(position[1] - r, position[1] + r)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if title:
        ax.set_title(title, fontsize=10)
    return fig


# ------------------------------------------------------------------------------ baselines
@legible
def plot_capture_within(results: Mapping, *, ax=None, title: str | None = None) -> Figure:
    """Fraction of episodes captured within t steps, one curve per policy (log t axis).

    Parameters
    ----------
    results : mapping of str to EvalResult
        Each with ``steps``, ``captured`` and ``max_steps`` (e.g. from
        :func:`chasebook.evaluate_policy`); a policy that never captures stays at 0.
    """
    fig, ax = _fig_ax(ax, (6, 3.4))
    cap = None
    for k, (label, res) in enumerate(results.items()):
        steps = np.asarray(res.steps)
        captured = np.asarray(res.captured, dtype=bool)
        cap = int(res.max_steps)
        t = np.arange(1, cap + 1)
        within = np.array([np.mean(captured & (steps <= s)) for s in t])
        ax.step(t, within, where="post", lw=2, color=f"C{k}",
                label=f"{label} ({captured.mean():.0%} captured)")
    if cap is not None:
        ax.axvline(cap, color="0.5", ls=":", lw=1)
        ax.annotate("step cap", (cap, 0.5), xytext=(-4, 0), textcoords="offset points",
                    ha="right", fontsize=9, color="0.4")
    ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("steps t")
    ax.set_ylabel("fraction captured within t steps")
    ax.legend(loc="upper left", fontsize=9)
    if title:
        ax.set_title(title)
    return fig

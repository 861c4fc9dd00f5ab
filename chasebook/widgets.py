"""The Q-explorer: chaser B's learned Q(s, a) in any situation (Figs. 6-7 of Tamakoshi & Ishii
(2002)).

The paper shows B's Q-function over its action disc in three situations only (Fig. 6: chaser A
0.5 south of the prey, B at B-1, B-2 or B-3; Fig. 7: the three heat maps).  The explorer lets a
reader put A and B anywhere around the prey and pick any training snapshot:

* :func:`explorer_frame` computes one view: B's Q on a grid over its action disc, the §3.3 mesh
  search's argmax and the centres of its search circles, and Fig. 2's case-1 region for that
  position of A.  It is plain data (:class:`ExplorerFrame`), computed by
  :func:`chasebook.study.experiments.q_snapshot`, as Figs. 6-7 are;
* :func:`q_explorer` wires sliders to it -- an ipywidgets box for a live kernel (JupyterLab,
  ``%matplotlib inline`` is enough, no ipympl);
* :func:`static_explorer` is the fallback for the static book: the same frames for a sequence
  of situations (B going round the prey, or one situation across training), pre-rendered into a
  matplotlib JS-HTML animation whose slider and buttons play without a kernel.

ipywidgets and IPython (the optional extra ``[widgets]``) and matplotlib are imported inside
the functions that need them: :func:`explorer_frame` needs none of them.

References
----------
§3.4, Figs. 6-7 of Tamakoshi & Ishii (2002).
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np

from chasebook.base.checks import check_int, check_real
from chasebook.learning.training import TrainResult
from chasebook.study.experiments import QSnapshot, q_snapshot
from chasebook.task.chase import CASE_1, minimal_image, reward_case
from chasebook.task.situations import A_OFFSET, SITUATIONS

__all__ = [
    "ExplorerFrame", "position_snapshot", "explorer_frame",
    "circle_situations", "q_explorer", "static_explorer", "MAX_STATIC_FRAMES",
]

MAX_STATIC_FRAMES = 36
"""most frames :func:`static_explorer` renders (each is a PNG inside the page)"""

WORLD_RESOLUTION = 121
"""points per axis of the grid on which the case-1 region is drawn"""


# ----------------------------------------------------------------------------- the data
@dataclass
class ExplorerFrame:
    """One view of the Q-explorer."""

    snap: QSnapshot
    """B's Q over its action disc, the greedy action and the search path"""
    snapshot: int
    """index of the training snapshot (0 = the initial networks)"""
    episodes: int
    """training episodes completed at that snapshot"""
    world_grid: np.ndarray
    """coordinates (relative to the prey) of the grid of ``case1``, (n,)"""
    case1: np.ndarray
    """where B would be in case 1 (Fig. 2's gray area) with A where it is, (n, n) [x, y]"""
    world_size: float
    capture_radius: float


# ------------------------------------------------------------------------------ checking
def _check_result(result) -> TrainResult:
    if not isinstance(result, TrainResult):
        raise TypeError(f"result must be a TrainResult, got {type(result).__name__}")
    return result


def _check_snapshot(result: TrainResult, snapshot) -> int:
    """The snapshot index, counted from 0; negative values count from the end."""
    count = len(result.snapshot_episodes)
    snapshot = check_int("snapshot", snapshot)
    if not -count <= snapshot < count:
        raise ValueError(f"snapshot must lie in 0 .. {count - 1} (or -{count} .. -1), "
                         f"got {snapshot}")
    return int(snapshot) % count


def _check_offset(name: str, offset, world_size: float) -> np.ndarray:
    """A position relative to the prey: two finite numbers in [-L/2, L/2]."""
    try:
        value = np.asarray(offset, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be two numbers (x, y), got {offset!r}") from None
    if value.shape != (2,):
        raise ValueError(f"{name} must be two numbers (x, y), got shape {value.shape}")
    if not np.all(np.isfinite(value)):
        raise ValueError(f"{name} must be finite, got {offset!r}")
    half = 0.5 * world_size
    if np.any(np.abs(value) > half + 1e-12):
        raise ValueError(f"{name} must lie in [-{half:g}, {half:g}]^2 (positions relative to "
                         f"the prey on the {world_size:g} x {world_size:g} torus), "
                         f"got {offset!r}")
    return value


def _check_resolution(resolution) -> int:
    return check_int("resolution", resolution, 5)


def _situation_name(offset_b: np.ndarray, offset_a: np.ndarray) -> str:
    if np.allclose(offset_a, A_OFFSET, atol=1e-9):
        for name, position in SITUATIONS.items():
            if np.allclose(offset_b, position, atol=1e-9):
                return name
    return f"B at ({offset_b[0]:+.2f}, {offset_b[1]:+.2f})"


# --------------------------------------------------------------------------- computation
def position_snapshot(agent_b, offset_b, offset_a=A_OFFSET, *, resolution: int = 41,
                      name: str | None = None) -> QSnapshot:
    """Chaser B's Q over its action disc with B and A at ``offset_b``, ``offset_a`` from the prey.

    The computation of :func:`chasebook.study.experiments.q_snapshots`
    (:func:`~chasebook.study.experiments.q_snapshot`) for any positions:
    B's observation is (prey - B, A - B), each the minimal image on the torus; Q is evaluated
    on a ``resolution x resolution`` grid (NaN outside the disc |a| <= max_move); the greedy
    action and the centres of the search circles come from the §3.3 mesh search.

    Parameters
    ----------
    agent_b : chasebook.learner.qlearning.QAgent
    offset_b, offset_a : pairs of float
        Positions of B and A relative to the prey, each coordinate in [-L/2, L/2].
    resolution : int
        Grid points per axis of the heat map.
    name : str, optional
        Defaults to the Fig. 6 situation when A and B stand exactly there, else B's position.
    """
    config = agent_b.config
    offset_b = _check_offset("offset_b", offset_b, config.world_size)
    offset_a = _check_offset("offset_a", offset_a, config.world_size)
    resolution = _check_resolution(resolution)
    obs = minimal_image(np.concatenate([-offset_b, offset_a - offset_b]), config.world_size)
    return q_snapshot(agent_b, obs, _situation_name(offset_b, offset_a) if name is None else name,
                      offset_b, offset_a, resolution)


def _case1_region(offset_a: np.ndarray, config, resolution: int = WORLD_RESOLUTION):
    """Where B would be in case 1 with the prey at the origin and A at ``offset_a``."""
    half = 0.5 * config.world_size
    grid = np.linspace(-half, half, resolution)
    xx, yy = np.meshgrid(grid, grid, indexing="ij")
    positions = np.zeros(xx.shape + (3, 2))
    positions[..., 1, :] = offset_a
    positions[..., 2, 0] = xx
    positions[..., 2, 1] = yy
    return grid, reward_case(positions, config) == CASE_1


def explorer_frame(result: TrainResult, offset_b=SITUATIONS["B-2"], offset_a=A_OFFSET,
                   snapshot: int = -1, *, resolution: int = 41) -> ExplorerFrame:
    """One view of the explorer: chaser B of ``result`` at training snapshot ``snapshot``.

    Parameters
    ----------
    result : TrainResult
        A training trial with its snapshots (:attr:`TrainResult.snapshot_episodes`).
    offset_b, offset_a : pairs of float
        Positions of B and A relative to the prey (default: situation B-2 of Fig. 6).
    snapshot : int
        Index into the snapshots, 0 .. S - 1 (negative counts from the end; default: after
        training).
    resolution : int
        Grid points per axis of the heat map.

    Raises
    ------
    ValueError
        Naming the argument: a snapshot index out of range, a position that is not two finite
        numbers in [-L/2, L/2], a resolution below 5.
    """
    result = _check_result(result)
    k = _check_snapshot(result, snapshot)
    config = result.config
    _, agent_b = result.agents(k)
    snap = position_snapshot(agent_b, offset_b, offset_a, resolution=resolution)
    grid, case1 = _case1_region(snap.chaser_a, config)
    return ExplorerFrame(snap=snap, snapshot=k, episodes=int(result.snapshot_episodes[k]),
                         world_grid=grid, case1=case1, world_size=float(config.world_size),
                         capture_radius=float(config.capture_radius))


def circle_situations(count: int = 24, radius: float = 0.9, start: float = np.pi / 2
                      ) -> list[tuple[float, float]]:
    """``count`` positions on a circle of ``radius`` around the prey, counter-clockwise from
    angle ``start`` (radians, east = 0; default north, where B-2 lies)."""
    count = check_int("count", count, 1)
    radius = check_real("radius", radius, 0)
    angles = start + 2 * np.pi * np.arange(count) / count
    return [(float(radius * np.cos(t)), float(radius * np.sin(t))) for t in angles]


# -------------------------------------------------------------------------- live widget
def q_explorer(result: TrainResult, *, offset_b=SITUATIONS["B-2"], offset_a=A_OFFSET,
               snapshot: int = -1, resolution: int = 41, dpi: int = 100):
    """A live explorer of chaser B's Q-function (ipywidgets; needs a running kernel).

    Sliders move chaser A and chaser B (positions relative to the prey, over the whole torus)
    and pick the training snapshot; buttons put A and B in the situations of Fig. 6.  Every
    change redraws :func:`chasebook.plotting.plot_explorer_frame`: B's Q over its action disc
    with the argmax and the search path, beside the world positions and Fig. 2's case-1 region.
    Sliders update when released (``continuous_update=False``).

    Parameters
    ----------
    result : TrainResult
    offset_b, offset_a : pairs of float
        Initial positions of B and A relative to the prey (default: situation B-2).
    snapshot : int
        Initial snapshot index (default: after training).
    resolution : int
        Grid points per axis of the heat map.
    dpi : int
        Resolution of the rendered image.

    Returns
    -------
    ipywidgets.VBox
        With extra attributes for programmatic use: ``sliders`` (dict of the five sliders:
        ``a_x``, ``a_y``, ``b_x``, ``b_y``, ``snapshot``), ``image`` (the ipywidgets.Image
        shown), ``render()`` (redraw now; returns the :class:`ExplorerFrame`) and ``frame``
        (the frame shown last).
    """
    import ipywidgets as widgets  # optional dependency: the [widgets] extra

    # import cost: matplotlib, only when a frame is drawn (explorer_frame needs none)
    from chasebook.plotting import plot_explorer_frame

    result = _check_result(result)
    config = result.config
    k0 = _check_snapshot(result, snapshot)
    b0 = _check_offset("offset_b", offset_b, config.world_size)
    a0 = _check_offset("offset_a", offset_a, config.world_size)
    resolution = _check_resolution(resolution)
    half = 0.5 * config.world_size
    episodes = [int(e) for e in result.snapshot_episodes]

    sliders = _explorer_sliders(widgets, a0, b0, k0, half, len(episodes))
    episode_label = widgets.HTML()
    presets = [widgets.Button(description=f"situation {name}", tooltip=(
        f"A at {A_OFFSET}, B at {position} from the prey (Fig. 6)"),
        layout=widgets.Layout(width="9.5em")) for name, position in SITUATIONS.items()]
    image = widgets.Image(format="png")
    status = widgets.HTML()
    state = {"hold": False}

    def render():
        s = sliders
        frame = explorer_frame(result, (s["b_x"].value, s["b_y"].value),
                               (s["a_x"].value, s["a_y"].value), s["snapshot"].value,
                               resolution=resolution)
        fig = plot_explorer_frame(frame)
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=dpi)
        image.value = buffer.getvalue()
        episode_label.value = (f"after <b>{frame.episodes}</b> training episodes "
                               f"(snapshot {frame.snapshot} of 0 .. {len(episodes) - 1})")
        snap = frame.snap
        status.value = (f"B's greedy move a = ({snap.action[0]:+.3f}, {snap.action[1]:+.3f}), "
                        f"direction {np.degrees(snap.direction):.1f}°, "
                        f"Q(s, a) = {snap.value:.4f}")
        box.frame = frame
        return frame

    def on_change(_change=None):
        if state["hold"]:
            return
        try:
            render()
        except Exception as err:  # shown in the widget, not lost in the kernel's log
            status.value = f"<span style='color:#b00'>{type(err).__name__}: {err}</span>"

    def preset(name):
        def click(_button):
            state["hold"] = True
            try:
                sliders["a_x"].value, sliders["a_y"].value = A_OFFSET
                sliders["b_x"].value, sliders["b_y"].value = SITUATIONS[name]
            finally:
                state["hold"] = False
            on_change()
        return click

    for slider in sliders.values():
        slider.observe(on_change, names="value")
    for button, name in zip(presets, SITUATIONS):
        button.on_click(preset(name))

    box = _explorer_box(widgets, sliders, episode_label, presets, image, status)
    box.add_class("chasebook-q-explorer")
    box.sliders = sliders
    box.image = image
    box.render = render
    box.frame = None
    render()
    return box



def _explorer_sliders(widgets, a0, b0, k0: int, half: float, n_snapshots: int) -> dict:
    """The explorer's five sliders: A's and B's positions from the prey, and the snapshot."""
    def position_slider(description, value):
        return widgets.FloatSlider(value=float(value), min=-half, max=half, step=0.05,
                                   description=description, continuous_update=False,
                                   readout_format=".2f",
                                   style={"description_width": "2.5em"},
                                   layout=widgets.Layout(width="19em"))

    return {
        "a_x": position_slider("x", a0[0]), "a_y": position_slider("y", a0[1]),
        "b_x": position_slider("x", b0[0]), "b_y": position_slider("y", b0[1]),
        "snapshot": widgets.IntSlider(value=k0, min=0, max=n_snapshots - 1, step=1,
                                      description="snapshot", continuous_update=False,
                                      style={"description_width": "5em"},
                                      layout=widgets.Layout(width="26em")),
    }


def _explorer_box(widgets, sliders, episode_label, presets, image, status):
    """The explorer's layout: A's and B's sliders side by side, the snapshot, the situation
    buttons, the frame and the status line."""
    column = widgets.Layout(margin="0 1.5em 0 0")
    controls = widgets.HBox([
        widgets.VBox([widgets.HTML("<b>chaser A</b> (from the prey)"), sliders["a_x"],
                      sliders["a_y"]], layout=column),
        widgets.VBox([widgets.HTML("<b>chaser B</b> (from the prey)"), sliders["b_x"],
                      sliders["b_y"]], layout=column),
    ])
    return widgets.VBox([
        controls,
        widgets.HBox([sliders["snapshot"], episode_label]),
        widgets.HBox(presets),
        image,
        status,
    ])

# ------------------------------------------------------------------------ static fallback
def static_explorer(result: TrainResult, *, mode: str = "circle", snapshot: int = -1,
                    frames: int = 24, radius: float = 0.9, offset_a=A_OFFSET,
                    situation: str = "B-2", resolution: int = 31, dpi: int = 100,
                    interval: int = 500, shared_scale: bool = False):
    """The explorer for the static book: pre-rendered frames with a slider (no kernel needed).

    Parameters
    ----------
    result : TrainResult
    mode : {'circle', 'training'}
        ``'circle'``: B goes round the prey on a circle of ``radius`` in ``frames`` steps
        (counter-clockwise from north) with A at ``offset_a``, at training snapshot
        ``snapshot``.  ``'training'``: situation ``situation`` of Fig. 6 at every training
        snapshot (at most ``frames`` of them, evenly spaced, first and last included).
    frames : int
        Number of frames, 2 .. :data:`MAX_STATIC_FRAMES`.
    resolution, dpi : int
        Heat-map grid points per axis; resolution of each frame.  Together with ``frames``
        they set the size of the HTML (about 85 kB per frame at the defaults).
    interval : int
        Milliseconds between frames when playing.
    shared_scale : bool
        One colour scale for all frames (default: each frame its own, which shows the shape of
        Q in every situation; the colour bar gives the values).

    Returns
    -------
    IPython.display.HTML
        ``<div class="chasebook-explorer">`` around matplotlib's JS-HTML animation (a slider,
        play buttons and the frames as PNG data); ``.frames`` holds the
        :class:`ExplorerFrame` of each image.
    """
    from IPython.display import HTML  # optional dependency: IPython (with the [widgets] extra)
    # import cost: matplotlib, only when frames are drawn (explorer_frame needs none)
    from matplotlib import rc_context
    from matplotlib.animation import FuncAnimation
    from matplotlib.figure import Figure

    from chasebook.plotting import (FRAME_WIDTH, animation_html, explorer_half_width,
                                    plot_explorer_frame)

    result = _check_result(result)
    config = result.config
    if mode not in ("circle", "training"):
        raise ValueError(f"mode must be 'circle' or 'training', got {mode!r}")
    frames = check_int("frames", frames, 2, MAX_STATIC_FRAMES)
    dpi = check_int("dpi", dpi, 20, 200)
    offset_a = _check_offset("offset_a", offset_a, config.world_size)
    resolution = _check_resolution(resolution)

    if mode == "circle":
        k = _check_snapshot(result, snapshot)
        try:
            positions = circle_situations(int(frames), float(radius))
        except (TypeError, ValueError):
            raise ValueError(f"radius must be a finite number >= 0, got {radius!r}") from None
        for position in positions:
            _check_offset("radius", position, config.world_size)
        views = [explorer_frame(result, p, offset_a, k, resolution=resolution)
                 for p in positions]
        default_mode = "loop"
    else:
        if situation not in SITUATIONS:
            raise ValueError(f"situation must be one of {sorted(SITUATIONS)}, got {situation!r}")
        count = len(result.snapshot_episodes)
        picks = np.unique(np.round(np.linspace(0, count - 1, min(count, int(frames)))).astype(int))
        views = [explorer_frame(result, SITUATIONS[situation], offset_a, int(i),
                                resolution=resolution) for i in picks]
        default_mode = "once"

    vmin = vmax = None
    if shared_scale:
        values = np.concatenate([v.snap.q[np.isfinite(v.snap.q)] for v in views])
        vmin, vmax = float(values.min()), float(values.max())
    half_width = explorer_half_width(views)  # one world window for every frame
    fig = Figure(figsize=(FRAME_WIDTH, 4.3), dpi=dpi, layout="constrained")

    def draw(i):
        plot_explorer_frame(views[i], fig=fig, vmin=vmin, vmax=vmax, half_width=half_width)
        return []

    animation = FuncAnimation(fig, draw, frames=len(views), interval=interval, blit=False,
                              repeat=True)
    with rc_context({"savefig.dpi": dpi, "animation.frame_format": "png"}):
        html = animation_html(animation, default_mode=default_mode)
    out = HTML(f'<div class="chasebook-explorer">{html}</div>')
    out.frames = views
    return out

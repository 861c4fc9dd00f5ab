"""Frames of the chase task for video: ``rgb_array`` images, a live window, GIF and MP4 files.

The environments' ``render_mode="rgb_array"``
(:class:`chasebook.envs.pettingzoo_env.ChaseParallelEnv`,
:class:`chasebook.envs.gym_env.ChaseSingleAgentEnv`) returns the image that
:class:`FrameRenderer` draws: the ``L x L`` torus of §3.1 of Tamakoshi & Ishii (2002), seen from
above, with the prey, the two chasers and the prey's capture zone (the unit circle of §3.2) in
the colours and markers of the book's chase figures (:data:`FRAME_STYLE`).

The frame is drawn with matplotlib's Agg canvas on an axes that fills the whole image, so a
position maps to a known pixel (:meth:`FrameRenderer.pixel`): the world ``[0, L)^2`` fills the
``size x size`` image with ``x`` to the right and ``y`` up.  The world wraps around: anything
within reach of an edge (the capture zone, a marker, a trail) is drawn on both sides, as on the
torus itself.

matplotlib is imported inside the functions that draw, so importing the environments costs
nothing until a frame is asked for.

:func:`record_episode` plays one episode and writes it as an animated GIF (matplotlib's
``PillowWriter``) or MP4 (``FFMpegWriter``, when ``ffmpeg`` is installed): both chasers by one
policy (a baseline, two trained agents, one shared model such as a Stable-Baselines3 model
trained through SuperSuit), or one chaser by a model trained in the single-agent view and its
partner, with the views' options (``out_of_disc``, ``dtype``); :func:`write_video` writes
frames a user collected.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from chasebook.base.checks import check_int
from chasebook.base.config import ChaseConfig
from chasebook.envs.options import DEFAULT_OUT_OF_DISC, check_out_of_disc, space_dtype
from chasebook.envs.policies import episode_actor
from chasebook.task.chase import AGENTS, CHASER_A, CHASER_B, PREY, minimal_image
from chasebook.task.env import ChaseEnv

__all__ = [
    "FRAME_SIZE", "FRAME_DPI", "BACKGROUND_COLOR", "ZONE_COLOR", "ZONE_EDGE_COLOR",
    "FRAME_STYLE", "TRAIL_STEPS",
    "FrameRenderer", "EpisodeFrames", "HumanWindow", "RenderModes",
    "Recording", "record_episode", "write_video", "video_writer_available",
]

FRAME_SIZE = 400
"""side of a frame in pixels (frames are square, as the world is)"""

FRAME_DPI = 100
"""dots per inch of the Agg canvas; with :data:`FRAME_SIZE` it fixes the figure's size"""

BACKGROUND_COLOR = "0.97"
"""fill of the torus (the light grey of the book's torus figures)"""

ZONE_COLOR = "#e3e3e3"
"""fill of the capture zone (the book's colour for 'one chaser in the zone')"""

ZONE_EDGE_COLOR = "0.45"
"""dashed outline of the capture zone, as in the book's trajectory figures"""

FRAME_STYLE: dict[int, dict] = {
    PREY: dict(color="0.1", marker="o", ms=9.0, lw=0.9),
    CHASER_A: dict(color="C0", marker="s", ms=10.0, lw=1.9),
    CHASER_B: dict(color="C3", marker="^", ms=11.0, lw=3.2),
}
"""colour, marker, marker size (points) and trail width of each agent row in a frame: the
colours, markers and line widths of the book's chase figures (``chasebook.plotting.AGENT_STYLE``; a
test holds the two together), with markers large enough
for a video (at 400 px one world unit is about 57 px)"""

TRAIL_STEPS = 8
"""steps of recent movement the environments draw behind each agent"""

_ROWS = (CHASER_B, CHASER_A, PREY)          # drawing order: the prey on top


def _check_size(size: Any) -> int:
    return check_int("size", size, 32, reason="a number of pixels")


def _check_frame_positions(positions: Any) -> np.ndarray:
    try:
        p = np.array(positions, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"positions is not a numeric array: {exc}") from None
    if p.shape != (3, 2):
        raise ValueError(f"positions must have shape (3, 2) with rows [prey, A, B], "
                         f"got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"positions must be finite, got {p.tolist()}")
    return p


def _copies(centre: np.ndarray, reach: float, world_size: float) -> np.ndarray:
    """The periodic copies ``centre + L (i, j)`` whose ``reach``-neighbourhood meets the
    square ``[0, L]^2``: an object near an edge shows on both sides of it."""
    shifts = world_size * np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)], float)
    c = np.asarray(centre, dtype=np.float64) + shifts
    inside = np.all((c > -reach) & (c < world_size + reach), axis=1)
    return c[inside]


class FrameRenderer:
    """Draws frames of the chase: ``(size, size, 3)`` uint8 RGB images of the torus.

    One matplotlib ``Figure`` on an Agg canvas is kept and redrawn for every frame, so a long
    episode renders quickly (a few milliseconds a frame).

    Parameters
    ----------
    config : ChaseConfig, optional
        Uses ``world_size`` and ``capture_radius``; ``ChaseConfig()`` if omitted.
    size : int
        Side of the frame in pixels (:data:`FRAME_SIZE`).

    Notes
    -----
    **Where things land.** The axes fill the figure, with limits ``[0, L]`` on both axes, so the
    world point ``(x, y)`` is the pixel at row ``(1 - y / L) * size`` and column
    ``x / L * size`` (:meth:`pixel`).

    **What is drawn**, bottom to top: the torus (:data:`BACKGROUND_COLOR`); the capture zone,
    the disc of radius ``capture_radius`` around the prey (:data:`ZONE_COLOR`, dashed outline);
    the trails, if given, with the line widths of Fig. 5 of the paper (thin prey, medium A,
    thick B); chaser B, chaser A and the prey as the markers of the book's figures (blue square
    A, red triangle B, dark circle prey); on a capture the two arcs ``( )`` around the prey of
    the book's trajectory figures; the caption, if given, in the top-left corner.  Every one of
    them is repeated at its periodic copies, so what crosses an edge shows on both sides.
    """

    def __init__(self, config: ChaseConfig | None = None, size: int = FRAME_SIZE) -> None:
        # import cost: no matplotlib in the numerical core's imports (ARCHITECTURE.md)
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.config = ChaseConfig() if config is None else config
        if not isinstance(self.config, ChaseConfig):
            raise TypeError(f"config must be a ChaseConfig, got {type(self.config).__name__}")
        self.size = _check_size(size)
        inches = self.size / FRAME_DPI
        self.figure = Figure(figsize=(inches, inches), dpi=FRAME_DPI,
                             facecolor=BACKGROUND_COLOR)
        self.canvas = FigureCanvasAgg(self.figure)
        length = self.config.world_size
        self.axes = self.figure.add_axes((0.0, 0.0, 1.0, 1.0))
        self.axes.set_xlim(0.0, length)
        self.axes.set_ylim(0.0, length)
        self.axes.set_facecolor(BACKGROUND_COLOR)
        self.axes.set_axis_off()
        self._artists: list[Any] = []

    # ---------------------------------------------------------------------------- geometry
    def pixel(self, xy: Any) -> tuple[int, int]:
        """``(row, column)`` of the pixel that contains the world point ``xy`` (wrapped)."""
        x, y = np.mod(np.asarray(xy, dtype=np.float64), self.config.world_size)
        scale = self.size / self.config.world_size
        row = min(int((self.config.world_size - y) * scale), self.size - 1)
        col = min(int(x * scale), self.size - 1)
        return row, col

    def marker_radius(self, row: int) -> float:
        """Half the marker size of agent ``row`` in world units."""
        pixels = FRAME_STYLE[row]["ms"] * FRAME_DPI / 72.0 / 2.0
        return pixels * self.config.world_size / self.size

    # ----------------------------------------------------------------------------- drawing
    def render(self, positions: Any, *, trails: Any = None, captured: bool = False,
               caption: str | None = None) -> np.ndarray:
        """One frame of the positions ``[prey, A, B]``.

        Parameters
        ----------
        positions : array_like (3, 2)
            Rows ``[prey, A, B]``, any real coordinates (wrapped onto the torus).
        trails : array_like (T, 3, 2), optional
            Recent positions, oldest first (the last row need not equal ``positions``); each
            agent's trail is drawn as a line that is cut where it crosses an edge.
        captured : bool
            Draw the capture arcs around the prey.
        caption : str, optional
            Text in the top-left corner (e.g. the step).

        Returns
        -------
        numpy.ndarray, shape (size, size, 3), uint8
        """
        # import cost: no matplotlib in the numerical core's imports (ARCHITECTURE.md)
        from matplotlib.lines import Line2D
        from matplotlib.patches import Arc, Circle

        length = self.config.world_size
        p = np.mod(_check_frame_positions(positions), length)
        for artist in self._artists:
            artist.remove()
        self._artists = []
        ax = self.axes
        radius = self.config.capture_radius
        for c in _copies(p[PREY], radius, length):
            self._add(Circle(tuple(c), radius, fc=ZONE_COLOR, ec=ZONE_EDGE_COLOR, ls="--",
                             lw=0.8, zorder=1))
        if trails is not None:
            self._draw_trails(trails, p)
        for row in _ROWS:
            style = FRAME_STYLE[row]
            copies = _copies(p[row], self.marker_radius(row), length)
            self._add(Line2D(copies[:, 0], copies[:, 1], ls="none", marker=style["marker"],
                             ms=style["ms"], color=style["color"], mec=style["color"],
                             zorder=5 + (row == PREY)))
        if captured:
            for c in _copies(p[PREY], 0.3, length):
                for theta1, theta2 in ((115, 245), (-65, 65)):
                    self._add(Arc(tuple(c), 0.6, 0.6, theta1=theta1, theta2=theta2,
                                  color="k", lw=1.4, zorder=7))
        if caption:
            self._artists.append(ax.text(0.015, 0.985, caption, transform=ax.transAxes,
                                         ha="left", va="top", fontsize=8, color="0.25",
                                         zorder=8))
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()

    def _add(self, artist: Any) -> None:
        self.axes.add_artist(artist)
        self._artists.append(artist)

    def _draw_trails(self, trails: Any, positions: np.ndarray) -> None:
        # import cost: no matplotlib in the numerical core's imports (ARCHITECTURE.md)
        from matplotlib.lines import Line2D

        length = self.config.world_size
        t = np.asarray(trails, dtype=np.float64)
        if t.ndim != 3 or t.shape[1:] != (3, 2) or not np.all(np.isfinite(t)):
            raise ValueError(f"trails must be a finite array of shape (T, 3, 2), "
                             f"got shape {t.shape}")
        track = np.concatenate([t, positions[None]])
        for row in _ROWS:
            style = FRAME_STYLE[row]
            # unwrapped path: each move the minimal image of the difference
            moves = minimal_image(np.diff(track[:, row], axis=0), length)
            path = track[-1, row] - np.concatenate([np.cumsum(moves[::-1], axis=0)[::-1],
                                                    np.zeros((1, 2))])
            # the path ends at the current position (in [0, L)); shift copies over the square
            span = float(np.max(np.abs(path - path[-1]))) if len(path) else 0.0
            for c in _copies(path[-1], span + 1e-9, length):
                shifted = path + (c - path[-1])
                self._add(Line2D(shifted[:, 0], shifted[:, 1], color=style["color"],
                                 lw=style["lw"], alpha=0.55, solid_capstyle="round",
                                 zorder=3 + (row == PREY)))

    def close(self) -> None:
        """Release the figure."""
        self._artists = []
        self.figure.clear()


class EpisodeFrames:
    """The frames of one episode as an environment renders them: the current positions, a
    trail of the last :data:`TRAIL_STEPS` steps, the capture arcs and a ``step t`` caption.

    Parameters
    ----------
    config : ChaseConfig
    size : int, optional
        Side of the frames in pixels (:data:`FRAME_SIZE` if omitted).
    trail : int
        Steps of recent movement drawn behind each agent.
    """

    def __init__(self, config: ChaseConfig, size: int | None = None,
                 trail: int = TRAIL_STEPS) -> None:
        check_int("trail", trail, 0)
        self.config = config
        self.size = FRAME_SIZE if size is None else _check_size(size)
        self.trail = int(trail)
        self.track: list[np.ndarray] = []
        self.captured = False
        self._renderer: FrameRenderer | None = None

    def start(self, positions: Any) -> None:
        """A new episode from ``positions``."""
        self.track = [np.array(positions, dtype=np.float64)]
        self.captured = False

    def add(self, positions: Any, captured: bool) -> None:
        """The positions after a step, and whether it ended in a capture."""
        self.track.append(np.array(positions, dtype=np.float64))
        self.captured = bool(captured)

    def frame(self) -> np.ndarray:
        """The current frame, ``(size, size, 3)`` uint8."""
        if not self.track:
            raise RuntimeError("nothing to render yet: call reset() first")
        if self._renderer is None:
            self._renderer = FrameRenderer(self.config, self.size)
        past = self.track[-1 - self.trail:-1] if self.trail else []
        return self._renderer.render(self.track[-1], trails=np.array(past) if past else None,
                                     captured=self.captured,
                                     caption=f"step {len(self.track) - 1}")

    def close(self) -> None:
        """Release the renderer's figure."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


# -------------------------------------------------------------------------- live window
class HumanWindow:
    """A matplotlib window showing frames as they come (``render_mode="human"``).

    Uses ``matplotlib.pyplot`` with whatever backend is active; with a non-interactive backend
    (``Agg``) matplotlib warns that the figure cannot be shown and nothing appears.

    Parameters
    ----------
    fps : float
        Frames per second: each :meth:`show` pauses ``1 / fps`` seconds.
    """

    def __init__(self, fps: float = 10.0) -> None:
        if not fps > 0:
            raise ValueError(f"fps must be positive, got {fps!r}")
        self.fps = float(fps)
        self.figure = None
        self.image = None

    def show(self, frame: np.ndarray) -> None:
        """Display ``frame`` (an ``(H, W, 3)`` uint8 image), opening the window if needed."""
        # import cost: no matplotlib in the numerical core's imports (ARCHITECTURE.md)
        import matplotlib.pyplot as plt

        frame = np.asarray(frame)
        if self.figure is None or not plt.fignum_exists(self.figure.number):
            height, width = frame.shape[:2]
            self.figure = plt.figure(figsize=(width / FRAME_DPI, height / FRAME_DPI),
                                     dpi=FRAME_DPI)
            manager = self.figure.canvas.manager
            if manager is not None:
                manager.set_window_title("chasebook")
            ax = self.figure.add_axes((0.0, 0.0, 1.0, 1.0))
            ax.set_axis_off()
            self.image = ax.imshow(frame, interpolation="nearest")
        else:
            self.image.set_data(frame)
            plt.figure(self.figure.number)
        plt.pause(1.0 / self.fps)

    def close(self) -> None:
        """Close the window."""
        if self.figure is not None:
            # import cost: no matplotlib in the numerical core's imports (ARCHITECTURE.md)
            import matplotlib.pyplot as plt

            plt.close(self.figure)
            self.figure = None
            self.image = None


class RenderModes:
    """``render``, ``close`` and ``state`` of the Gymnasium-style environments over
    :class:`~chasebook.task.env.ChaseEnv` (one copy for the PettingZoo and the single-agent env).

    The environment provides ``render_mode``, ``metadata["render_fps"]``, ``chase_env``,
    ``_frames`` (an :class:`EpisodeFrames`) and ``_window`` (None until a ``"human"`` render).
    """

    def render(self) -> str | np.ndarray | None:
        """Text (``"ansi"``), a frame (``"rgb_array"``) or a window update (``"human"``)."""
        if self.render_mode is None:
            import gymnasium  # optional dependency: the [gymnasium] extra

            gymnasium.logger.warn("You are calling render method without specifying any "
                                  "render mode.")
            return None
        if self.render_mode == "ansi":
            return self.chase_env.render()
        frame = self._frames.frame()
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            self._window = HumanWindow(self.metadata["render_fps"])
        self._window.show(frame)
        return None

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
        self._frames.close()
        self.chase_env.close()

    def state(self) -> np.ndarray:
        """Positions ``(3, 2)`` of ``[prey, A, B]``."""
        return self.chase_env.state()


# ---------------------------------------------------------------------------- recording
def video_writer_available(path: str | os.PathLike) -> bool:
    """Whether a video can be written to ``path``: always for ``.gif`` (Pillow), for ``.mp4``
    only when matplotlib finds ``ffmpeg``."""
    # import cost: no matplotlib in the numerical core's imports (ARCHITECTURE.md)
    from matplotlib import animation

    suffix = Path(path).suffix.lower()
    if suffix == ".gif":
        return True
    if suffix == ".mp4":
        return animation.writers.is_available("ffmpeg")
    return False


def write_video(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: float = 10.0
                ) -> Path:
    """Write frames (each ``(H, W, 3)`` uint8) to an animated GIF or an MP4 file.

    ``.gif`` uses matplotlib's ``PillowWriter`` (Pillow comes with matplotlib); ``.mp4`` uses
    ``FFMpegWriter`` and needs the ``ffmpeg`` program.  The frames are copied pixel for pixel.

    Raises
    ------
    ValueError
        No frames, frames of different shapes or not ``(H, W, 3)`` uint8, a suffix other than
        ``.gif`` or ``.mp4``, or ``fps`` not positive.
    RuntimeError
        ``.mp4`` without ``ffmpeg`` on the PATH.
    """
    # import cost: no matplotlib in the numerical core's imports (ARCHITECTURE.md)
    from matplotlib import animation
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"video path must end in .gif or .mp4, got {str(path)!r}")
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps!r}")
    frames = list(frames)
    if not frames:
        raise ValueError("write_video needs at least one frame")
    first = np.asarray(frames[0])
    for k, frame in enumerate(frames):
        frame = np.asarray(frame)
        if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(f"frame {k} must be an (H, W, 3) uint8 array, got "
                             f"{frame.dtype} {frame.shape}")
        if frame.shape != first.shape:
            raise ValueError(f"frame {k} has shape {frame.shape}, frame 0 {first.shape}: "
                             f"every frame must have the same shape")
    if suffix == ".gif":
        writer = animation.PillowWriter(fps=fps)
    else:
        if not animation.writers.is_available("ffmpeg"):
            raise RuntimeError(f"writing {str(path)!r} needs ffmpeg, which matplotlib cannot "
                               f"find; install ffmpeg or write a .gif instead")
        writer = animation.FFMpegWriter(fps=fps)
    height, width = first.shape[:2]
    fig = Figure(figsize=(width / FRAME_DPI, height / FRAME_DPI), dpi=FRAME_DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    image = ax.imshow(first, interpolation="nearest")
    path.parent.mkdir(parents=True, exist_ok=True)
    with writer.saving(fig, str(path), FRAME_DPI):
        for frame in frames:
            image.set_data(np.asarray(frame))
            writer.grab_frame()
    return path


class Recording(NamedTuple):
    """What :func:`record_episode` wrote."""

    path: Path
    """the video file"""
    steps: int
    """steps the episode took"""
    captured: bool
    """whether it ended in a capture"""
    tracks: np.ndarray
    """positions ``(steps + 1, 3, 2)`` of ``[prey, A, B]`` at every step"""
    projections: int = 0
    """actions projected onto the rim of the disc (``out_of_disc="project"``), both chasers'"""


def record_episode(path: str | os.PathLike, policy: Any = "heuristic",
                   config: ChaseConfig | None = None, *, seed: int = 0,
                   max_steps: int | None = None, fps: float = 10.0, size: int = FRAME_SIZE,
                   trail: int = TRAIL_STEPS, learner: str | None = None,
                   partner: Any = "heuristic", out_of_disc: str = DEFAULT_OUT_OF_DISC,
                   dtype: Any = np.float64, deterministic: bool = True) -> Recording:
    """Play one episode of :class:`chasebook.ChaseEnv` and write it as a GIF or MP4.

    Parameters
    ----------
    path : str or path-like
        ``.gif`` or ``.mp4`` (the latter needs ``ffmpeg``, see :func:`write_video`).
    policy : "heuristic", "random", pair, model or callable
        With ``learner=None`` (the default) the policy acts for both chasers: a baseline of
        :mod:`chasebook.task.baselines`, two trained agents (e.g. the :class:`chasebook.QAgent`
        pair of ``train(...).agents()``, acting greedily) or two models with ``predict``, one model
        with ``predict(observations)`` shared by both chasers (a Stable-Baselines3 model trained
        on :func:`chasebook.envs.sb3_support.shared_policy_vec_env`: fed the rows ``(2, 4)``, A's
        then B's), or a function ``observations dict -> actions dict`` keyed by
        ``chasebook.AGENTS``.  With ``learner="A"`` or ``"B"`` it acts for that chaser only,
        as in :class:`chasebook.envs.gym_env.ChaseSingleAgentEnv`: a model with ``predict`` (SB3's
        returns ``(action, state)``), an agent with ``greedy``, a baseline's row, or a function
        ``observation (4,) -> action``.  See :mod:`chasebook.envs.policies`.
    config : ChaseConfig, optional
    seed : int
        Seed of the environment (and of the random policy, from a second stream; with
        ``learner``, the partner draws from the partner stream of
        ``ChaseSingleAgentEnv(seed=seed)``, so the recording is that environment's episode).
    max_steps : int, optional
        Stop the recording after this many steps (the episode may go on to ``config.max_steps``).
    fps : float
        Frames per second of the video.
    size : int
        Side of the frames in pixels.
    trail : int
        Steps of recent movement drawn behind each agent (0 for none).
    learner : {None, "A", "B"}
        ``None``: the policy acts for both chasers; ``"A"``/``"B"``: for that chaser, the other
        following ``partner``.
    partner : "heuristic", "random", agent, model or callable
        The other chaser when ``learner`` is given, as the single-agent view's ``partner``.
    out_of_disc : {"project", "error"}
        What a policy's action outside the disc does, as in the views (the partner's is not
        projected, as in the single-agent view): projected onto the rim and counted in
        :attr:`Recording.projections` (the default: a model trained on the views' Box acts in
        it), or ``ValueError``.
    dtype : {"float64", "float32"} or numpy dtype
        The observations a ``predict`` model is fed (the ``dtype`` of the view it was trained
        in); the other policies get float64.
    deterministic : bool
        Passed to ``predict`` where it takes it (SB3's models: the mean action, not a sample).

    Returns
    -------
    Recording
        ``(path, steps, captured, tracks, projections)``; the video has ``steps + 1`` frames.
    """
    config = ChaseConfig() if config is None else config
    check_out_of_disc(out_of_disc)
    dtype = space_dtype(dtype)
    if max_steps is not None:
        check_int("max_steps", max_steps, 1, reason="or None")
    suffix = Path(path).suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"video path must end in .gif or .mp4, got {str(path)!r}")
    if not video_writer_available(path):
        raise RuntimeError(f"writing {str(path)!r} needs ffmpeg, which matplotlib cannot find; "
                           f"install ffmpeg or write a .gif instead")
    act = episode_actor(policy, config, seed, learner=learner, partner=partner,
                        out_of_disc=out_of_disc, dtype=dtype, deterministic=deterministic)
    env = ChaseEnv(config, seed=seed)
    obs, _ = env.reset(seed=seed)
    episode = EpisodeFrames(config, size, trail)
    episode.start(env.state())
    limit = config.max_steps if max_steps is None else min(max_steps, config.max_steps)
    projections = 0
    try:
        frames = [episode.frame()]
        while env.steps < limit and not env.done:
            actions, projected = act(obs)
            projections += projected
            obs, _, terms, _, _ = env.step(actions)
            episode.add(env.state(), terms[AGENTS[0]])
            frames.append(episode.frame())
    finally:
        episode.close()
    written = write_video(frames, path, fps=fps)
    return Recording(written, env.steps, episode.captured, np.array(episode.track), projections)

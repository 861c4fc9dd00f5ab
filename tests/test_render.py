"""Frames of the torus: pixels where the positions say, across the wrap-around edges too;
the live window (Agg, no display) and GIF / MP4 recording."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402
from PIL import Image  # noqa: E402

from chasebook.base.config import ChaseConfig  # noqa: E402
from chasebook.envs.render import (BACKGROUND_COLOR, FRAME_SIZE, FRAME_STYLE,  # noqa: E402
                                   ZONE_COLOR, FrameRenderer, HumanWindow, record_episode,
                                   write_video)
from chasebook.plotting import AGENT_STYLE  # noqa: E402
from chasebook.task.baselines import heuristic_policy  # noqa: E402
from chasebook.task.chase import CHASER_A, CHASER_B, PREY  # noqa: E402
from chasebook.task.env import ChaseEnv  # noqa: E402

CONFIG = ChaseConfig()          # L = 7, capture radius 1
L = CONFIG.world_size
SIZE = FRAME_SIZE


def render_frame(positions, config=None, *, size=FRAME_SIZE, **options):
    """One frame from a fresh :class:`FrameRenderer` (what the environments' renderers do for
    each frame, keeping theirs)."""
    renderer = FrameRenderer(config, size)
    try:
        return renderer.render(positions, **options)
    finally:
        renderer.close()


def rgb255(color) -> np.ndarray:
    return np.round(255 * np.array(to_rgb(color))).astype(int)


PREY_RGB = rgb255(AGENT_STYLE[PREY]["color"])
A_RGB = rgb255(AGENT_STYLE[CHASER_A]["color"])
B_RGB = rgb255(AGENT_STYLE[CHASER_B]["color"])
ZONE_RGB = rgb255(ZONE_COLOR)
BACKGROUND_RGB = rgb255(BACKGROUND_COLOR)


def at(frame: np.ndarray, x: float, y: float) -> np.ndarray:
    """The colour of the frame at world point (x, y): x to the right, y up, [0, L)^2 filling
    the frame (computed here, independently of the renderer)."""
    row = int((L - y) / L * frame.shape[0])
    col = int(x / L * frame.shape[1])
    return frame[row, col].astype(int)


def close_to(pixel, rgb, tol=3) -> bool:
    return bool(np.all(np.abs(np.asarray(pixel) - rgb) <= tol))


# prey just right of the left edge, A just left of the right edge, B just above the bottom edge
WRAP_POSITIONS = np.array([[0.15, 3.5], [6.97, 5.5], [3.5, 0.04]])


@pytest.fixture(scope="module")
def wrap_frame() -> np.ndarray:
    return render_frame(WRAP_POSITIONS, CONFIG)


def test_frames_use_the_style_of_the_book_figures():
    for row in (PREY, CHASER_A, CHASER_B):
        for key in ("color", "marker", "lw"):
            assert FRAME_STYLE[row][key] == AGENT_STYLE[row][key], (row, key)


def test_frame_shape_and_type(wrap_frame):
    assert wrap_frame.shape == (SIZE, SIZE, 3) and wrap_frame.dtype == np.uint8
    small = render_frame(WRAP_POSITIONS, CONFIG, size=96)
    assert small.shape == (96, 96, 3)


def test_agents_are_drawn_where_their_positions_are(wrap_frame):
    assert close_to(at(wrap_frame, *WRAP_POSITIONS[PREY]), PREY_RGB)
    assert close_to(at(wrap_frame, *WRAP_POSITIONS[CHASER_A]), A_RGB)
    assert close_to(at(wrap_frame, *WRAP_POSITIONS[CHASER_B]), B_RGB)
    # far from everything: the torus background
    assert close_to(at(wrap_frame, 5.0, 1.5), BACKGROUND_RGB)


def test_markers_near_an_edge_show_on_both_sides(wrap_frame):
    # A at x = 6.97: its square marker (half-width ~0.12) reappears at the left edge
    assert close_to(at(wrap_frame, 0.03, 5.5), A_RGB)
    # B at y = 0.04: the wide base of its triangle reappears at the top edge
    assert close_to(at(wrap_frame, 3.5, 6.98), B_RGB)
    # nothing of A or B halfway across
    assert close_to(at(wrap_frame, 3.5, 5.5), BACKGROUND_RGB)


def test_capture_zone_wraps_around_the_edge(wrap_frame):
    prey_x, prey_y = WRAP_POSITIONS[PREY]
    # inside the zone on the prey's own side
    assert close_to(at(wrap_frame, prey_x + 0.6, prey_y), ZONE_RGB)
    # inside the zone across the left edge: x = 6.6 is 0.55 from the prey on the torus
    assert close_to(at(wrap_frame, 6.6, prey_y), ZONE_RGB)
    assert close_to(at(wrap_frame, 6.6, prey_y + 0.4), ZONE_RGB)
    # outside it on both sides: 1.35 and 1.15 away
    assert close_to(at(wrap_frame, prey_x + 1.35, prey_y), BACKGROUND_RGB)
    assert close_to(at(wrap_frame, 6.0, prey_y), BACKGROUND_RGB)


def test_zone_around_a_corner_shows_in_all_four_corners():
    frame = render_frame([[0.1, 0.1], [3.0, 3.0], [4.0, 4.0]], CONFIG)
    for x, y in ((0.5, 0.5), (6.8, 0.5), (0.5, 6.8), (6.8, 6.8)):
        assert close_to(at(frame, x, y), ZONE_RGB), (x, y)
    assert close_to(at(frame, 3.5, 0.5), BACKGROUND_RGB)


def test_positions_outside_the_square_are_wrapped():
    inside = render_frame(WRAP_POSITIONS, CONFIG)
    shifted = render_frame(WRAP_POSITIONS + np.array([L, -2 * L]), CONFIG)
    assert np.array_equal(inside, shifted)


def test_capture_arcs_and_renderer_pixel_mapping():
    renderer = FrameRenderer(CONFIG)
    positions = np.array([[3.5, 3.5], [3.0, 3.5], [4.5, 3.5]])
    plain = renderer.render(positions)
    captured = renderer.render(positions, captured=True)
    # the arc ')' crosses the horizontal through the prey 0.3 to its right
    row, col = renderer.pixel((3.5 + 0.3, 3.5))
    window = captured[row - 2:row + 3, col - 2:col + 3].astype(int)
    assert window.sum(axis=-1).min() < 3 * 120
    assert close_to(at(plain, 3.8, 3.5), ZONE_RGB)
    # pixel() agrees with the mapping above, and wraps
    assert renderer.pixel((0.0, 0.0)) == (SIZE - 1, 0)
    assert renderer.pixel((L + 1.75, 5.25)) == (int(1.75 / L * SIZE), int(1.75 / L * SIZE))
    # redrawing leaves nothing behind
    assert np.array_equal(renderer.render(positions), plain)
    renderer.close()


def test_trail_is_drawn_behind_an_agent():
    renderer = FrameRenderer(CONFIG)
    now = np.array([[3.5, 1.0], [1.0, 6.0], [6.0, 6.0]])
    past = np.array([now + [[0.0, 0.0], [0.0, -2.0], [0.0, 0.0]],
                     now + [[0.0, 0.0], [0.0, -1.0], [0.0, 0.0]]])
    frame = renderer.render(now, trails=past)
    assert not close_to(at(frame, 1.0, 4.5), BACKGROUND_RGB)        # A came from below
    assert close_to(at(frame, 1.7, 4.5), BACKGROUND_RGB)
    with pytest.raises(ValueError, match="trails"):
        renderer.render(now, trails=np.zeros((2, 2, 2)))
    renderer.close()


@pytest.mark.parametrize("positions, match", [
    (np.zeros((2, 2)), "shape"),
    ([[np.nan, 0.0], [1.0, 1.0], [2.0, 2.0]], "finite"),
    ([["a", "b"], [1, 1], [2, 2]], "numeric"),
])
def test_bad_positions_are_rejected(positions, match):
    with pytest.raises(ValueError, match=match):
        render_frame(positions, CONFIG)


@pytest.mark.parametrize("size, error", [(0, ValueError), (10, ValueError), (2.5, TypeError),
                                         (True, TypeError), ("400", TypeError)])
def test_bad_size_is_rejected(size, error):
    with pytest.raises(error, match="size"):
        FrameRenderer(CONFIG, size)


def test_human_window_shows_the_frames(monkeypatch):
    pauses = []
    monkeypatch.setattr(plt, "pause", lambda interval: pauses.append(interval))
    frame = render_frame(WRAP_POSITIONS, CONFIG)
    window = HumanWindow(fps=20)
    window.show(frame)
    figure = window.figure
    assert plt.fignum_exists(figure.number)
    assert np.array_equal(np.asarray(window.image.get_array()), frame)
    other = render_frame(WRAP_POSITIONS[::-1], CONFIG)
    window.show(other)
    assert window.figure is figure
    assert np.array_equal(np.asarray(window.image.get_array()), other)
    assert pauses == [0.05, 0.05]
    window.close()
    assert not plt.fignum_exists(figure.number)
    with pytest.raises(ValueError, match="fps"):
        HumanWindow(fps=0)


def test_record_episode_writes_a_gif_of_the_episode(tmp_path):
    recording = record_episode(tmp_path / "heuristic.gif", "heuristic", CONFIG, seed=1,
                               max_steps=6, size=120)
    assert recording.path.exists() and recording.steps <= 6
    assert recording.tracks.shape == (recording.steps + 1, 3, 2)
    env = ChaseEnv(CONFIG, seed=1)
    env.reset(seed=1)
    np.testing.assert_array_equal(recording.tracks[0], env.state())
    with Image.open(recording.path) as gif:
        assert gif.n_frames == recording.steps + 1
        assert gif.size == (120, 120)
        gif.seek(0)
        first = np.asarray(gif.convert("RGB")).astype(int)
    expected = render_frame(recording.tracks[0], CONFIG, size=120, caption="step 0")
    # GIF frames go through a palette: close, not bitwise
    assert np.mean(np.abs(first - expected)) < 4


def test_record_episode_with_a_random_policy_and_a_callable(tmp_path):
    rec = record_episode(tmp_path / "random.gif", "random", CONFIG, seed=3, max_steps=3,
                         size=64)
    assert rec.steps == 3 and not rec.captured
    still = record_episode(tmp_path / "still.gif",
                           lambda obs: {name: np.zeros(2) for name in obs}, CONFIG, seed=3,
                           max_steps=2, size=64, trail=0)
    assert still.steps == 2
    np.testing.assert_array_equal(still.tracks[1, 1:], still.tracks[0, 1:])  # chasers stay
    with pytest.raises(ValueError, match="policy"):
        record_episode(tmp_path / "x.gif", "greedy", CONFIG)
    with pytest.raises(TypeError, match="policy"):
        record_episode(tmp_path / "x.gif", 3, CONFIG)


def _heuristic_tracks(seed: int, config: ChaseConfig = CONFIG) -> np.ndarray:
    env = ChaseEnv(config, seed=seed)
    obs, _ = env.reset(seed=seed)
    tracks = [env.state()]
    while not env.done:
        obs, *_ = env.step(heuristic_policy(obs, config))
        tracks.append(env.state())
    return np.array(tracks)


def test_the_default_recording_is_the_heuristic_episode_of_chase_env(tmp_path):
    rec = record_episode(tmp_path / "h.gif", "heuristic", CONFIG, seed=4, size=48, trail=0)
    np.testing.assert_array_equal(rec.tracks, _heuristic_tracks(4))
    assert rec.projections == 0 and rec.captured


class SharedModel:
    """A stand-in for a Stable-Baselines3 model trained on SuperSuit's rows: predict takes the
    rows (n, 4) and returns (actions (n, 2), state); this one plays the heuristic."""

    def __init__(self, scale: float = 1.0):
        self.scale = scale
        self.calls = []

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        self.calls.append((observation.shape, observation.dtype, deterministic))
        rows = np.asarray(observation, dtype=np.float64).reshape(-1, 2, 4)
        return (self.scale * heuristic_policy(rows, CONFIG)).reshape(-1, 2), None


def test_record_episode_with_a_shared_model(tmp_path):
    model = SharedModel()
    rec = record_episode(tmp_path / "shared.gif", model, CONFIG, seed=4, size=48,
                         dtype="float32")
    assert set(model.calls) == {((2, 4), np.dtype(np.float32), True)}  # rows A, B; greedy
    # the float32 observations round the heuristic's inputs: the same episode, up to rounding
    reference = _heuristic_tracks(4)
    assert rec.steps == len(reference) - 1
    np.testing.assert_allclose(rec.tracks, reference, atol=1e-5)
    exact = record_episode(tmp_path / "shared64.gif", SharedModel(), CONFIG, seed=4, size=48)
    np.testing.assert_array_equal(exact.tracks, reference)
    # actions outside the disc are projected and counted (the default), or refused
    far = record_episode(tmp_path / "far.gif", SharedModel(scale=5.0), CONFIG, seed=4,
                         max_steps=3, size=48)
    assert far.projections > 0
    with pytest.raises(ValueError, match="out_of_disc='project'"):
        record_episode(tmp_path / "x.gif", SharedModel(scale=5.0), CONFIG, seed=4,
                       max_steps=3, size=48, out_of_disc="error")


def test_record_episode_with_a_pair_of_models_and_plain_predict(tmp_path):
    class Plain:                        # predict(obs) -> action, nothing else
        def __init__(self, row):
            self.row = row

        def predict(self, observation):
            rows = np.zeros((2, 4))
            rows[self.row] = observation
            return heuristic_policy(rows, CONFIG)[self.row]

    rec = record_episode(tmp_path / "pair.gif", (Plain(0), Plain(1)), CONFIG, seed=2, size=48)
    np.testing.assert_array_equal(rec.tracks[:, :2], _heuristic_tracks(2)[:, :2])  # prey, A


def test_record_episode_of_a_single_agent_model_is_the_single_agent_episode(tmp_path):
    pytest.importorskip("gymnasium", reason="needs the pettingzoo extra")
    from chasebook.envs.gym_env import ChaseSingleAgentEnv

    class Outward:                      # always beyond the rim: projected every step
        def predict(self, observation, deterministic=False):
            assert observation.shape == (4,)
            return np.array([3.0, 4.0], dtype=np.float32), None

    config = ChaseConfig(max_steps=25)
    rec = record_episode(tmp_path / "single.gif", Outward(), config, seed=7, size=48,
                         learner="B", partner="random", dtype="float32")
    env = ChaseSingleAgentEnv(config, learner="B", partner="random", dtype="float32")
    env.reset(seed=7)
    tracks, done = [env.state()], False
    while not done:
        *_, terminated, truncated, info = env.step(np.array([3.0, 4.0], dtype=np.float32))
        tracks.append(env.state())
        done = terminated or truncated
    np.testing.assert_array_equal(rec.tracks, np.array(tracks))
    assert rec.projections == info["projections"] == rec.steps
    with pytest.raises(ValueError, match=r"learner \(chaser B\)"):
        record_episode(tmp_path / "x.gif", Outward(), config, seed=7, size=48, learner="B",
                       out_of_disc="error")
    with pytest.raises(ValueError, match="learner"):
        record_episode(tmp_path / "x.gif", Outward(), config, learner="C")
    with pytest.raises(ValueError, match="out_of_disc"):
        record_episode(tmp_path / "x.gif", Outward(), config, out_of_disc="clip")


def test_write_video_checks_its_input(tmp_path):
    frame = np.zeros((40, 40, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match=".gif or .mp4"):
        write_video([frame], tmp_path / "x.avi")
    with pytest.raises(ValueError, match="at least one frame"):
        write_video([], tmp_path / "x.gif")
    with pytest.raises(ValueError, match="same shape"):
        write_video([frame, np.zeros((40, 41, 3), np.uint8)], tmp_path / "x.gif")
    with pytest.raises(ValueError, match="uint8"):
        write_video([frame.astype(float)], tmp_path / "x.gif")
    with pytest.raises(ValueError, match="fps"):
        write_video([frame], tmp_path / "x.gif", fps=0)


def test_mp4_without_ffmpeg_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    frame = np.zeros((40, 40, 3), dtype=np.uint8)
    with pytest.raises(RuntimeError, match="ffmpeg"):
        write_video([frame], tmp_path / "x.mp4")
    with pytest.raises(RuntimeError, match="ffmpeg"):
        record_episode(tmp_path / "x.mp4", "heuristic", CONFIG, max_steps=2)
    assert not (tmp_path / "x.mp4").exists()


@pytest.mark.skipif(not animation.writers.is_available("ffmpeg"),
                    reason="ffmpeg is not installed: MP4 recording is optional")
def test_record_episode_writes_an_mp4(tmp_path):
    rec = record_episode(tmp_path / "episode.mp4", "heuristic", CONFIG, seed=1, max_steps=4,
                         size=64)
    assert rec.path.stat().st_size > 0


def test_two_windows_are_two_figures(monkeypatch):
    monkeypatch.setattr(plt, "pause", lambda interval: None)
    frame = render_frame(WRAP_POSITIONS, CONFIG, size=64)
    first, second = HumanWindow(), HumanWindow()
    first.show(frame)
    second.show(frame[::-1])
    assert first.figure is not second.figure
    assert np.array_equal(np.asarray(first.image.get_array()), frame)
    first.close()
    second.close()


coordinate = st.floats(0.0, L, allow_nan=False, exclude_max=True)
point = st.tuples(coordinate, coordinate)


def torus_distance(p, q) -> float:
    d = np.abs(np.asarray(p) - np.asarray(q))
    d = np.minimum(d, L - d)
    return float(np.hypot(*d))


@settings(max_examples=30, deadline=None, derandomize=True)
@given(prey=point, a=point, b=point)
def test_every_agent_is_at_its_computed_pixel(prey, a, b):
    renderer = _PROPERTY_RENDERER
    frame = renderer.render([prey, a, b])
    # the prey is drawn on top: its pixel always shows it, at an edge or not
    assert close_to(frame[renderer.pixel(prey)], PREY_RGB)
    # a chaser shows at its pixel unless an agent drawn above it covers that pixel: at 200 px
    # the largest marker above B, A's square, reaches 0.34 from its centre (its half-diagonal)
    if torus_distance(a, prey) > CLEAR:
        assert close_to(frame[renderer.pixel(a)], A_RGB)
    if torus_distance(b, prey) > CLEAR and torus_distance(b, a) > CLEAR:
        assert close_to(frame[renderer.pixel(b)], B_RGB)


_PROPERTY_RENDERER = FrameRenderer(CONFIG, 200)
CLEAR = 0.45
"""distance (world units) beyond which no marker above covers a chaser's centre pixel"""
assert CLEAR > 1.05 * np.sqrt(2) * _PROPERTY_RENDERER.marker_radius(CHASER_A) + L / 200

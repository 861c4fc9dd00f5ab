"""Tests of the Q-explorer (:mod:`chasebook.widgets`): the frames it computes, the live
ipywidgets explorer and the static JS-HTML fallback of the chapter *Inside the Q-function*."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest

from chasebook.base.config import ChaseConfig
from chasebook.learning.engine import train_batch
from chasebook.study.experiments import q_snapshots
from chasebook.task.situations import A_OFFSET, SITUATIONS
from chasebook.widgets import (MAX_STATIC_FRAMES, circle_situations, explorer_frame,
                               position_snapshot, q_explorer, static_explorer)

TINY = ChaseConfig(max_steps=20, n_units=10, snapshot_every=1)
FRAME_DATA = re.compile(r'frames\[(\d+)\] = "data:image/png;base64,')


@pytest.fixture(scope="module")
def result():
    """A tiny trained trial: 2 episodes, snapshots after 0, 1 and 2 episodes."""
    return train_batch(TINY, [0], n_episodes=2)[0]


def _walk(widget):
    """Every widget inside ``widget`` (depth first), ``widget`` included."""
    yield widget
    for child in getattr(widget, "children", ()):
        yield from _walk(child)


# ---------------------------------------------------------------------------- the frames
def test_frame_at_a_paper_situation_equals_q_snapshots(result):
    """At B-1..B-3 the explorer computes what experiments.q_snapshots computes."""
    _, agent_b = result.agents()
    for reference in q_snapshots(agent_b, resolution=21):
        frame = explorer_frame(result, SITUATIONS[reference.name], A_OFFSET, -1, resolution=21)
        snap = frame.snap
        assert snap.name == reference.name
        np.testing.assert_array_equal(snap.grid, reference.grid)
        # equal up to the last bits (the minimal image rounds B's observation)
        np.testing.assert_allclose(snap.q, reference.q, rtol=1e-12)  # NaN outside the disc
        np.testing.assert_allclose(snap.action, reference.action, atol=1e-12)
        assert snap.value == pytest.approx(reference.value, rel=1e-12)
        assert len(snap.path) == len(reference.path) == TINY.search_levels + 1
        assert snap.direction_error == reference.direction_error


def test_frame_fields(result):
    frame = explorer_frame(result, (0.3, -1.2), (0.6, 0.3), 1, resolution=15)
    snap = frame.snap
    assert frame.snapshot == 1 and frame.episodes == result.snapshot_episodes[1] == 1
    assert snap.name.startswith("B at") and snap.direction_error is None
    inside = snap.grid[:, None] ** 2 + snap.grid[None, :] ** 2 <= TINY.max_move ** 2
    assert np.all(np.isfinite(snap.q[inside])) and np.all(np.isnan(snap.q[~inside]))
    assert np.hypot(*snap.action) <= TINY.max_move + 1e-12
    # the value reported is Q at the action found, and no grid point beats the search by much
    _, agent_b = result.agents(1)
    obs = np.concatenate([-snap.chaser_b, snap.chaser_a - snap.chaser_b])
    assert agent_b.q_values(obs, snap.action[None])[0] == pytest.approx(snap.value, rel=1e-9)
    np.testing.assert_array_equal(snap.path[0], [0.0, 0.0])
    np.testing.assert_array_equal(snap.path[-1], snap.action)
    # Fig. 2's case-1 region for A at (0.6, 0.3): B in the zone, farther from A than the prey
    # and within 30 degrees of the line from A through the prey
    g = frame.world_grid
    xx, yy = np.meshgrid(g, g, indexing="ij")
    assert frame.case1.shape == xx.shape and frame.case1.any()
    bx, by = xx[frame.case1], yy[frame.case1]
    assert np.all(bx ** 2 + by ** 2 < TINY.capture_radius ** 2)
    assert np.all(np.hypot(bx - 0.6, by - 0.3) > np.hypot(0.6, 0.3))
    to_prey, to_b = -np.array([0.6, 0.3]), np.stack([bx - 0.6, by - 0.3], axis=-1)
    cos = to_b @ to_prey / (np.linalg.norm(to_b, axis=-1) * np.linalg.norm(to_prey))
    assert np.all(cos > np.cos(TINY.case1_angle))


def test_positions_are_minimal_images(result):
    """B and A on opposite edges of the torus are 0.2 apart (the minimal image), not 6.8."""
    _, agent_b = result.agents()
    snap = position_snapshot(agent_b, (3.4, 0.0), (-3.4, 0.0), resolution=11)
    inside = np.isfinite(snap.q)
    xx, yy = np.meshgrid(snap.grid, snap.grid, indexing="ij")
    direct = agent_b.q_values([-3.4, 0.0, 0.2, 0.0], np.stack([xx[inside], yy[inside]], -1))
    np.testing.assert_allclose(snap.q[inside], direct, rtol=1e-12)


def test_circle_situations():
    points = np.array(circle_situations(8, 0.9))
    np.testing.assert_allclose(np.hypot(points[:, 0], points[:, 1]), 0.9)
    np.testing.assert_allclose(points[0], [0.0, 0.9], atol=1e-12)    # starts north (B-2's side)
    np.testing.assert_allclose(points[2], [-0.9, 0.0], atol=1e-12)   # counter-clockwise


# ------------------------------------------------------------------------- live explorer
def test_q_explorer_builds_with_the_right_sliders(result):
    widgets = pytest.importorskip("ipywidgets")
    box = q_explorer(result, resolution=11, dpi=40)
    assert isinstance(box, widgets.VBox)
    inside = list(_walk(box))
    sliders = box.sliders
    assert set(sliders) == {"a_x", "a_y", "b_x", "b_y", "snapshot"}
    for name in ("a_x", "a_y", "b_x", "b_y"):
        s = sliders[name]
        assert isinstance(s, widgets.FloatSlider) and s in inside
        assert (s.min, s.max) == (-TINY.world_size / 2, TINY.world_size / 2)
    snap = sliders["snapshot"]
    assert isinstance(snap, widgets.IntSlider) and snap in inside
    assert (snap.min, snap.max) == (0, len(result.snapshot_episodes) - 1) == (0, 2)
    assert snap.value == 2  # the default: after training
    assert (sliders["a_x"].value, sliders["a_y"].value) == A_OFFSET
    assert (sliders["b_x"].value, sliders["b_y"].value) == SITUATIONS["B-2"]
    assert box.image in inside and bytes(box.image.value).startswith(b"\x89PNG")
    labels = " ".join(w.value for w in inside if isinstance(w, widgets.HTML))
    assert "after <b>2</b> training episodes" in labels


@pytest.mark.slow
def test_q_explorer_rerenders_on_change(result):
    pytest.importorskip("ipywidgets")
    box = q_explorer(result, resolution=11, dpi=40)
    first = bytes(box.image.value)
    box.sliders["b_x"].value = -0.75
    assert box.frame.snap.chaser_b[0] == -0.75
    assert bytes(box.image.value) != first
    box.sliders["a_y"].value = 0.5
    np.testing.assert_allclose(box.frame.snap.chaser_a, [0.0, 0.5])
    box.sliders["snapshot"].value = 0
    assert box.frame.snapshot == 0 and box.frame.episodes == 0
    # a preset button puts A and B in situation B-1 of Fig. 6, with one redraw
    button = next(w for w in _walk(box) if getattr(w, "description", "") == "situation B-1")
    button.click()
    assert box.frame.snap.name == "B-1"
    assert tuple(box.frame.snap.chaser_b) == SITUATIONS["B-1"]
    assert tuple(box.frame.snap.chaser_a) == A_OFFSET
    assert box.render().snap.name == "B-1"


# ------------------------------------------------------------------------ static fallback
def _frame_indices(html: str) -> list[int]:
    return [int(k) for k in FRAME_DATA.findall(html)]


def test_static_explorer_circle(result):
    pytest.importorskip("IPython")
    out = static_explorer(result, frames=3, resolution=11, dpi=30)
    html = out.data
    assert html.startswith('<div class="chasebook-explorer">') and html.endswith("</div>")
    assert _frame_indices(html) == [0, 1, 2]
    assert 'type="range"' in html
    # plays offline: no web address (matplotlib's icon stylesheet), the buttons drawn inline
    assert "http://" not in html and "https://" not in html and 'class="fa' not in html
    assert html.count("<button") == html.count("<svg") == 9
    assert len(out.frames) == 3
    np.testing.assert_allclose([np.hypot(*f.snap.chaser_b) for f in out.frames], 0.9)
    assert len(html) < 3_000_000


def test_static_explorer_training(result):
    pytest.importorskip("IPython")
    out = static_explorer(result, mode="training", situation="B-3", resolution=11, dpi=30)
    assert _frame_indices(out.data) == [0, 1, 2]
    assert [f.episodes for f in out.frames] == [0, 1, 2]
    assert all(f.snap.name == "B-3" for f in out.frames)


# ------------------------------------------------------------------------------ bad input
def test_a_snapshot_that_is_not_an_integer_is_a_type_error(result):
    with pytest.raises(TypeError, match="snapshot"):
        explorer_frame(result, snapshot=1.0)
    with pytest.raises(TypeError, match="snapshot"):
        static_explorer(result, snapshot=1.0)


@pytest.mark.parametrize("kwargs, argument", [
    ({"snapshot": 3}, "snapshot"),
    ({"snapshot": -4}, "snapshot"),
    ({"offset_b": (np.nan, 0.0)}, "offset_b"),
    ({"offset_b": (0.0, np.inf)}, "offset_b"),
    ({"offset_b": (3.6, 0.0)}, "offset_b"),
    ({"offset_b": (1.0, 2.0, 3.0)}, "offset_b"),
    ({"offset_a": (-np.inf, 0.0)}, "offset_a"),
    ({"offset_a": "south"}, "offset_a"),
    ({"resolution": 2}, "resolution"),
])
def test_bad_inputs(result, kwargs, argument):
    with pytest.raises(ValueError, match=argument):
        explorer_frame(result, **kwargs)
    if "ipywidgets" in sys.modules or _has("ipywidgets"):
        with pytest.raises(ValueError, match=argument):
            q_explorer(result, **kwargs)
    if argument in ("snapshot", "offset_a", "resolution"):
        with pytest.raises(ValueError, match=argument):
            static_explorer(result, **kwargs)


@pytest.mark.parametrize("kwargs, argument", [
    ({"frames": 1}, "frames"),
    ({"frames": MAX_STATIC_FRAMES + 1}, "frames"),
    ({"mode": "orbit"}, "mode"),
    ({"mode": "training", "situation": "B-4"}, "situation"),
    ({"radius": np.nan}, "radius"),
    ({"radius": 4.0}, "radius"),
    ({"dpi": 5}, "dpi"),
])
def test_static_explorer_bad_inputs(result, kwargs, argument):
    with pytest.raises(ValueError, match=argument):
        static_explorer(result, **kwargs)


def test_not_a_train_result():
    with pytest.raises(TypeError, match="TrainResult"):
        explorer_frame("trained chasers")


def _has(module: str) -> bool:
    try:
        __import__(module)
    except ImportError:
        return False
    return True


def test_core_and_widgets_module_do_not_import_ipywidgets():
    """ipywidgets is imported only when a live explorer is built."""
    code = ("import sys, chasebook, chasebook.study.experiments, chasebook.widgets; "
            "print('ipywidgets' in sys.modules, 'matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False"]

"""Tests of the plotting functions of the chapters *Choosing a continuous action* and *The chase
task*: the torus trajectory splitting (:func:`wrap_segments`), and that every figure and
animation has the axes, lines and labels it promises."""

from __future__ import annotations

from html.parser import HTMLParser

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from matplotlib.animation import FuncAnimation  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import chasebook as cb  # noqa: E402
from chasebook.plotting import (animate_episode, animation_html, plot_capture_within,  # noqa: E402
                                plot_mesh_coverage, plot_mesh_search, plot_minimal_image,
                                plot_move_noise, plot_prey_rule, plot_q_disc, plot_regret_curves,
                                plot_reward_cases, plot_reward_regions, plot_trajectories,
                                wrap_segments)
from chasebook.task.chase import (CASE_NAMES, minimal_image, reward_case,  # noqa: E402
                                  wrap_position)

# animations built only to inspect their frames are never rendered; matplotlib warns when they
# are garbage-collected, whichever test happens to be running then
pytestmark = pytest.mark.filterwarnings("ignore:Animation was deleted without rendering")

CONFIG = cb.ChaseConfig()
L = CONFIG.world_size


def gids(ax, prefix):
    return [line for line in ax.get_lines() if (line.get_gid() or "").startswith(prefix)]


def patches(ax, gid):
    return [p for p in ax.patches if p.get_gid() == gid]


# ------------------------------------------------------------------------------ wrap_segments
def test_a_track_inside_the_square_is_one_polyline():
    track = np.array([[1.0, 1.0], [1.5, 1.2], [2.0, 2.0]])
    lines = wrap_segments(track, L)
    assert len(lines) == 1
    np.testing.assert_array_equal(lines[0], track)


def test_crossing_the_right_edge_draws_to_the_edge_and_continues_from_the_left():
    track = np.array([[6.8, 3.0], [0.2, 3.1]])                 # a move of (+0.4, +0.1)
    first, second = wrap_segments(track, L)
    np.testing.assert_allclose(first, [[6.8, 3.0], [7.0, 3.05]])
    np.testing.assert_allclose(second, [[0.0, 3.05], [0.2, 3.1]])


def test_crossing_the_bottom_edge():
    track = np.array([[2.0, 0.3], [2.4, 6.7]])                 # a move of (+0.4, -0.6)
    first, second = wrap_segments(track, L)
    np.testing.assert_allclose(first[-1], [2.2, 0.0])
    np.testing.assert_allclose(second[0], [2.2, 7.0])
    np.testing.assert_allclose(second[-1], [2.4, 6.7])


def test_a_move_through_a_corner_crosses_both_edges_in_order():
    track = np.array([[0.1, 0.1], [6.9, 6.8]])                 # a move of (-0.2, -0.3)
    lines = wrap_segments(track, L)
    assert len(lines) == 3
    # y reaches 0 first (at a third of the move), then x (at half of it)
    np.testing.assert_allclose(lines[0], [[0.1, 0.1], [0.1 - 0.2 / 3, 0.0]])
    np.testing.assert_allclose(lines[1], [[0.1 - 0.2 / 3, 7.0], [0.0, 6.95]])
    np.testing.assert_allclose(lines[2], [[7.0, 6.95], [6.9, 6.8]])


def test_degenerate_tracks():
    assert wrap_segments(np.zeros((0, 2)), L) == []
    (single,) = wrap_segments(np.array([[1.0, 2.0]]), L)
    np.testing.assert_array_equal(single, [[1.0, 2.0]])
    with pytest.raises(ValueError):
        wrap_segments(np.zeros((3, 3)), L)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), steps=st.integers(1, 60),
       world=st.sampled_from([7.0, 3.0, 2.5]))
def test_wrap_segments_properties_on_random_walks(seed, steps, world):
    rng = np.random.default_rng(seed)
    radius = np.sqrt(rng.random(steps))
    angle = 2 * np.pi * rng.random(steps)
    moves = np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=-1)  # |move| <= 1
    start = rng.random(2) * world
    unwrapped = start + np.concatenate([np.zeros((1, 2)), np.cumsum(moves, axis=0)])
    track = wrap_position(unwrapped, world)
    lines = wrap_segments(track, world)
    points = np.concatenate(lines)
    # everything is drawn inside the closed square, never across it
    assert np.all(points >= -1e-9) and np.all(points <= world + 1e-9)
    for line in lines:
        assert np.all(np.hypot(*np.diff(line, axis=0).T) <= 1 + 1e-9)
    # the drawn length is the length travelled
    drawn = sum(np.hypot(*np.diff(line, axis=0).T).sum() for line in lines)
    assert drawn == pytest.approx(np.hypot(*moves.T).sum(), rel=1e-9, abs=1e-9)
    # one new polyline per edge crossing (cells of the unwrapped walk visited in turn)
    cells = np.floor(unwrapped / world)
    crossings = int(np.sum(np.abs(np.diff(cells, axis=0))))
    assert len(lines) == 1 + crossings
    # a polyline that ends on an edge is continued from the opposite edge at the same point
    for end, begin in zip((line[-1] for line in lines[:-1]), (line[0] for line in lines[1:])):
        jump = np.abs(end - begin)
        assert np.any(np.isclose(jump, world)) and np.all(np.isclose(jump, world)
                                                          | np.isclose(jump, 0.0))
    # the recorded positions appear in order
    np.testing.assert_allclose(lines[0][0], track[0])
    np.testing.assert_allclose(lines[-1][-1], track[-1])


# --------------------------------------------------------------------------- trajectories
@pytest.fixture(scope="module")
def heuristic():
    return cb.evaluate_policy("heuristic", CONFIG, 12, 2002, record=True)


@pytest.fixture(scope="module")
def crossing_track(heuristic):
    for track in heuristic.tracks:
        if any(len(wrap_segments(track[:, row], L)) > 1 for row in range(3)):
            return track
    pytest.fail("no heuristic episode crosses an edge")


def test_plot_trajectories_draws_each_agent_split_at_the_edges(crossing_track):
    fig = plot_trajectories(crossing_track, CONFIG)
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    ax = fig.axes[0]
    widths = {}
    for row, name in enumerate(["prey", "chaser A", "chaser B"]):
        lines = gids(ax, f"track-{name}")
        assert len(lines) == len(wrap_segments(crossing_track[:, row], L))
        widths[name] = {line.get_linewidth() for line in lines}
        assert len(widths[name]) == 1
    # Fig. 5: thin prey, medium A, thick B
    assert max(widths["prey"]) < min(widths["chaser A"]) < min(widths["chaser B"])
    labels = ax.get_legend().get_texts()
    assert [t.get_text() for t in labels] == ["prey", "chaser A", "chaser B", "capture"]
    assert ax.get_xlim() == (0.0, L) and ax.get_ylim() == (0.0, L)
    # a captured episode (inferred) is marked by two arcs centred on the prey's last position
    arcs = patches(ax, "capture")
    assert len(arcs) == 2
    for arc in arcs:
        np.testing.assert_allclose(arc.center, crossing_track[-1, 0])
    # every drawn point lies in the square
    for line in ax.get_lines():
        xy = line.get_xydata()
        assert np.all(xy >= -1e-9) and np.all(xy <= L + 1e-9)


def test_plot_trajectories_capture_flag_and_given_axes(heuristic):
    track = heuristic.tracks[0]
    assert int(reward_case(track[-1], CONFIG)) == 3
    fig = Figure()
    ax = fig.add_subplot()
    assert plot_trajectories(track, CONFIG, ax=ax, legend=False) is fig
    assert ax.get_legend() is None
    assert len(patches(ax, "capture")) == 2
    # part of an episode, or an explicit flag: no arcs
    assert patches(plot_trajectories(track[:3], CONFIG).axes[0], "capture") == []
    assert patches(plot_trajectories(track, CONFIG, captured=False).axes[0], "capture") == []
    with pytest.raises(ValueError):
        plot_trajectories(track[:, :2], CONFIG)


def test_plot_trajectories_zone_wraps_with_the_prey():
    track = np.array([[[0.2, 3.5], [2.0, 2.0], [4.0, 4.0]]] * 2)
    ax = plot_trajectories(track, CONFIG, zone=True, captured=False).axes[0]
    centres = sorted(tuple(np.round(p.center, 6)) for p in patches(ax, "zone"))
    assert centres == [(0.2, 3.5), (7.2, 3.5)]                 # the zone's copy across the edge


def test_animate_episode_frames_and_last_frame(heuristic, crossing_track):
    anim = animate_episode(crossing_track, CONFIG, max_frames=60)
    assert isinstance(anim, FuncAnimation)
    steps = anim.frame_steps
    assert steps == list(range(len(crossing_track)))
    fig = anim._fig
    assert len(fig.axes) == 1 and fig.dpi * fig.get_figwidth() <= 688  # output width
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["prey", "chaser A", "chaser B"]
    anim._func(0)
    assert ax.get_title() == "step 0" and patches(ax, "capture") == []
    anim._func(len(steps) - 1)
    assert "captured" in ax.get_title() and len(patches(ax, "capture")) == 2
    # the tracks of the last frame are those of the whole episode, split at the edges
    assert len(gids(ax, "track-chaser B")) == len(wrap_segments(crossing_track[:, 2], L))
    # a long episode is strided to at most max_frames, keeping its first and last step
    long_track = np.repeat(crossing_track, 20, axis=0)
    strided = animate_episode(long_track, CONFIG, captured=False, max_frames=25)
    assert len(strided.frame_steps) <= 25
    assert strided.frame_steps[0] == 0 and strided.frame_steps[-1] == len(long_track) - 1
    assert np.all(np.diff(strided.frame_steps) > 0)
    with pytest.raises(ValueError):
        animate_episode(crossing_track, CONFIG, max_frames=1)


def test_animate_episode_embeds_as_javascript_html(heuristic):
    anim = animate_episode(heuristic.tracks[0][:3], CONFIG, figsize=(2, 2), dpi=40)
    html = anim.to_jshtml()
    assert html.count("data:image/png;base64") == 3


class _Buttons(HTMLParser):
    """The player's buttons: (title, aria-label, what is drawn inside) for each."""

    def __init__(self):
        super().__init__()
        self.buttons, self.inside, self.links = [], None, []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "link":
            self.links.append(attrs)
        if tag == "button":
            self.inside = dict(title=attrs.get("title"), label=attrs.get("aria-label"),
                               drawn=[], text="")
            self.buttons.append(self.inside)
        elif self.inside is not None and tag in ("svg", "path", "rect", "i"):
            self.inside["drawn"].append((tag, attrs))

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)

    def handle_data(self, data):
        if self.inside is not None:
            self.inside["text"] += data.strip()

    def handle_endtag(self, tag):
        if tag == "button":
            self.inside = None


def test_animation_html_is_offline_with_visible_button_icons(heuristic):
    anim = animate_episode(heuristic.tracks[0][:3], CONFIG, figsize=(2, 2), dpi=40)
    original = anim.to_jshtml()
    assert "https://" in original and 'class="fa ' in original  # what there is to replace
    html = animation_html(anim, default_mode="once")
    assert "http://" not in html and "https://" not in html and "<link" not in html
    assert 'class="fa' not in html
    assert html.count("data:image/png;base64") == 3      # the frames are all still there
    assert 'value="once"' in html and 'id="_anim_slider' in html
    parser = _Buttons()
    parser.feed(html)
    assert [b["title"] for b in parser.buttons] == [
        "Decrease speed", "First frame", "Previous frame", "Play backwards", "Pause", "Play",
        "Next frame", "Last frame", "Increase speed"]
    shapes = set()
    for button in parser.buttons:
        assert button["label"] == button["title"]           # the accessible name is kept
        tags = [tag for tag, _ in button["drawn"]]
        assert tags[0] == "svg" and "i" not in tags, button
        svg = button["drawn"][0][1]
        assert svg["fill"] == "currentColor" and svg["viewbox"] == "0 0 16 16"
        drawing = [attrs.get("d") or str(sorted(attrs.items())) for tag, attrs in
                   button["drawn"][1:]]
        assert drawing, f"the {button['title']!r} button draws nothing"
        shapes.add(tuple(drawing))
    assert len(shapes) == len(parser.buttons)                  # every button looks different


def test_animation_html_refuses_what_it_cannot_make_offline(heuristic, monkeypatch):
    with pytest.raises(TypeError, match="matplotlib.animation.Animation"):
        animation_html("<div></div>")
    anim = animate_episode(heuristic.tracks[0][:2], CONFIG, figsize=(2, 2), dpi=40)
    real = anim.to_jshtml
    monkeypatch.setattr(anim, "to_jshtml",
                        lambda **kw: real(**kw).replace("fa-pause", "fa-stop"))
    with pytest.raises(RuntimeError, match="fa-stop"):
        animation_html(anim)
    monkeypatch.setattr(anim, "to_jshtml",
                        lambda **kw: real(**kw) + '<script src="https://example.org/x.js">')
    with pytest.raises(RuntimeError, match="example.org"):
        animation_html(anim)


# ------------------------------------------------------------------------ reward and rules
def test_plot_reward_regions_colours_every_case():
    xs = np.linspace(2.2, 4.8, 41)
    bx, by = np.meshgrid(xs, xs)
    grid = np.empty(bx.shape + (3, 2))
    grid[..., 0, :], grid[..., 1, :] = (3.5, 3.5), (3.5, 3.0)
    grid[..., 2, 0], grid[..., 2, 1] = bx, by
    cases = reward_case(grid, CONFIG)
    fig = plot_reward_regions(xs, xs, cases, grid[0, 0], CONFIG, title="Fig. 2")
    ax = fig.axes[0]
    (mesh,) = ax.collections
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(cases.shape), cases)
    assert [t.get_text() for t in ax.get_legend().get_texts()] == list(CASE_NAMES.values())
    assert len(patches(ax, "zone")) == 1 and ax.get_title() == "Fig. 2"
    assert ax.get_xlabel() == "x of chaser B"


def test_plot_reward_cases_one_panel_per_example():
    examples = [np.array([[3.5, 3.5], [3.5, 3.0], [3.6, 4.2]]),
                np.array([[0.1, 3.5], [6.7, 3.5], [0.6, 3.6]]),      # across the edge
                np.array([[3.5, 3.5], [1.0, 1.0], [6.0, 5.5]])]
    fig = plot_reward_cases(examples, CONFIG, titles=["a", "b", "c"], ncols=2)
    visible = [ax for ax in fig.axes if ax.axison]
    assert [ax.get_title() for ax in visible] == ["a", "b", "c"]
    # the example across the edge is drawn as the agents see it: A just left of the prey
    a_marker = visible[1].get_lines()[1]
    np.testing.assert_allclose(a_marker.get_xydata()[0], [-0.3, 3.5])
    # a far-away agent widens its panel so that every agent is in it
    far = visible[2]
    (x0, x1), (y0, y1) = far.get_xlim(), far.get_ylim()
    assert x1 - x0 > 2 * 1.6
    for line in far.get_lines():
        x, y = line.get_xydata()[0]
        assert x0 < x < x1 and y0 < y < y1


def test_plot_minimal_image_arrows_point_to_the_nearest_image():
    positions = np.array([[0.3, 6.2], [6.6, 6.5], [6.0, 0.4]])
    fig = plot_minimal_image(positions, CONFIG)
    ax = fig.axes[0]
    heads = [np.array(t.xy) for t in ax.texts]
    expected = positions[1] + minimal_image(positions[[0, 2]] - positions[1], L)
    for target in expected:
        assert any(np.allclose(h, target) for h in heads)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[:3] == ["prey", "chaser A", "chaser B"]


def test_plot_prey_rule_marks_accepted_rejected_and_taken():
    positions = np.array([[3.5, 3.5], [2.9, 3.0], [4.3, 3.3]])
    candidates = np.array([[3.0, 3.2], [3.4, 4.3], [3.9, 3.1]])
    acceptable = np.array([False, True, False])
    fig = plot_prey_rule(positions, candidates, acceptable, candidates[1], CONFIG)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["accepted", "rejected", "taken"]
    accepted, rejected, taken = (line for line in ax.get_lines() if line.get_label() in labels)
    np.testing.assert_allclose(accepted.get_xydata(), candidates[acceptable])
    np.testing.assert_allclose(rejected.get_xydata(), candidates[~acceptable])
    np.testing.assert_allclose(taken.get_xydata()[0], candidates[1])
    assert len(patches(ax, "closer-region")) == 2


def test_plot_move_noise_and_capture_within(heuristic):
    ends = np.array([[[4.0, 3.5], [4.1, 3.5]]])
    fig = plot_move_noise(np.array([3.5, 3.5]), np.array([[0.55, 0.0]]), ends, CONFIG)
    assert len(patches(fig.axes[0], "move-disc")) == 1
    random = cb.evaluate_policy("random", CONFIG.replace(max_steps=20), 4, 2002)
    fig = plot_capture_within({"random": random, "heuristic": heuristic})
    ax = fig.axes[0]
    assert ax.get_xscale() == "log"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0].startswith("random") and labels[1] == "heuristic (100% captured)"
    heuristic_line = ax.get_lines()[1]
    assert heuristic_line.get_ydata()[-1] == 1.0


# ------------------------------------------------------------------------------ the search
@pytest.fixture(scope="module")
def q_function():
    rng = np.random.default_rng(3)
    agent = cb.QAgent(CONFIG, rng=rng)
    agent.net.weights[:] = rng.normal(size=agent.net.weights.shape)
    obs = rng.uniform(-L / 2, L / 2, size=4)
    return lambda a: agent.q_values(obs, a)


def test_plot_mesh_search_one_panel_per_level(q_function):
    mesh = cb.Mesh.from_config(CONFIG)
    result = cb.mesh_search(q_function, mesh)
    fig = plot_mesh_search(q_function, mesh, result, resolution=21, true_max=result.action)
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == len(mesh.radii) and len(fig.axes) == 2 * len(mesh.radii)
    evaluations = 0
    for n, ax in enumerate(panels):
        assert f"level {n}" in ax.get_title()
        (candidates,) = gids(ax, "candidates")
        xs, ys, valid = mesh.level_points(result.path[n], n)
        assert len(candidates.get_xdata()) == valid.sum()
        evaluations += int(valid.sum())
        (best,) = gids(ax, "best")
        np.testing.assert_allclose(best.get_xydata()[0], result.path[n + 1])
        circle = [p for p in ax.patches if p.get_gid() == "search-circle"][0]
        assert circle.radius == pytest.approx(mesh.radii[n])
        assert len(ax.get_images()) == 1
    assert evaluations == result.evaluations
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "candidates" in legend and "true max" in legend
    with pytest.raises(ValueError):
        short = cb.mesh_search(q_function, cb.Mesh(radii=(0.95, 0.2)))
        plot_mesh_search(q_function, mesh, short)


def test_plot_q_disc(q_function):
    fig = plot_q_disc(q_function, resolution=31, marks={"found": [0.1, 0.2]}, title="Q")
    ax = fig.axes[0]
    image = ax.get_images()[0].get_array()
    assert image.shape == (31, 31)
    assert np.ma.count_masked(image) > 0 or np.isnan(np.asarray(image.filled(np.nan))).any()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["found"]


def test_plot_regret_curves_axes_and_curves():
    rng = np.random.default_rng(0)
    curves = {"method": (np.array([10, 100, 1000]), rng.random((3, 20)) * [[1], [0.1], [0.0]]),
              "single": (np.full((1, 20), 50.0), rng.random((1, 20)))}
    fig = plot_regret_curves(curves, floor=1e-8, success=1e-3)
    ax, ax_ok = fig.axes
    assert ax.get_xscale() == ax.get_yscale() == "log" and ax_ok.get_xscale() == "log"
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["method", "single"]
    line = ax.get_lines()[0]
    np.testing.assert_allclose(line.get_xdata(), [10, 100, 1000])
    assert line.get_ydata()[-1] == 1e-8                      # exact hits sit on the floor
    solved = ax_ok.get_lines()[0].get_ydata()
    assert solved[-1] == 1.0
    with pytest.raises(ValueError):
        plot_regret_curves({"bad": (np.array([1, 2]), rng.random((3, 5)))})


def test_plot_mesh_coverage_draws_one_reach_disc_per_first_point():
    meshes = {"default": cb.Mesh.from_config(CONFIG),
              "as printed": cb.Mesh.from_config(CONFIG.replace(search_shrink=0.05))}
    fig = plot_mesh_coverage(meshes)
    assert len(fig.axes) == 2
    for ax, mesh in zip(fig.axes, meshes.values()):
        (discs,) = [c for c in ax.collections if c.get_gid() == "reach"]
        assert len(discs.get_paths()) == mesh.candidates_per_level
        assert f"{sum(mesh.radii[1:]):.3g}" in ax.get_title()

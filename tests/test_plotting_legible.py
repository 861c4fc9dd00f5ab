"""Every figure of the plotting modules is legible in the book's text column.

The book shows a figure at its natural size (100 dpi, bounding box tightened) in a column
752 px wide, where a captioned figure has 672 px and a cell's output 688 px.  Each public
plotting function must return a figure whose PNG is at most 672 px wide (animations: frames of
688 px) and whose smallest text is at least ``MIN_FONT_SIZE`` points, so that nothing is
scaled down and no text is smaller than 9 pt on the page.
"""

from __future__ import annotations

import base64
import io
import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import PIL.Image  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import chasebook as cb  # noqa: E402
import chasebook.plotting as plotting  # noqa: E402
from chasebook.learning.engine import train_batch  # noqa: E402
from chasebook.plotting import COLUMN_WIDTH, MIN_FONT_SIZE, smallest_font_size  # noqa: E402
from chasebook.plotting._common import enforce_min_font, legible  # noqa: E402
from chasebook.study.diagnostics import diagnostics  # noqa: E402
from chasebook.study.experiments import AblationResult, evaluate_trials, q_snapshots  # noqa: E402
from chasebook.task.chase import reward_case  # noqa: E402
from chasebook.widgets import explorer_frame  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore:Animation was deleted without rendering")

CONFIG = cb.ChaseConfig()
TINY = cb.ChaseConfig(max_steps=20, n_units=10, snapshot_every=1)
FIGURE_PX = 672      # a captioned figure in the book's 752 px column
OUTPUT_PX = 688      # a cell's output area (animations, explorer frames)


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def trained():
    return train_batch(TINY, [0, 1], n_episodes=2)


def _q_function():
    rng = np.random.default_rng(3)
    agent = cb.QAgent(CONFIG, rng=rng)
    agent.net.weights[:] = rng.normal(size=agent.net.weights.shape)
    obs = rng.uniform(-3.5, 3.5, size=4)
    return lambda a: agent.q_values(obs, a)


def _tracks():
    return cb.evaluate_policy("heuristic", CONFIG, 3, 2002, record=True)


def _regions():
    xs = np.linspace(2.2, 4.8, 21)
    bx, by = np.meshgrid(xs, xs)
    grid = np.empty(bx.shape + (3, 2))
    grid[..., 0, :], grid[..., 1, :] = (3.5, 3.5), (3.5, 3.0)
    grid[..., 2, 0], grid[..., 2, 1] = bx, by
    return xs, xs, reward_case(grid, CONFIG), grid[0, 0], CONFIG


def _line_net():
    return cb.NGnet(np.linspace(-2, 2, 5)[:, None], np.full(5, 4.0), np.ones((5, 1)))


def _plane_net():
    rng = np.random.default_rng(0)
    return cb.NGnet(rng.uniform(-1, 1, (4, 2)), np.full(4, 4.0), rng.normal(size=(4, 1)))


def _sweep_summary():
    pd = pytest.importorskip("pandas")      # the sweep extra

    rows = [dict(eta=eta, anneal=anneal, mean=m, ci_low=m - 5, ci_high=m + 5,
                 collapse_rate=0.2)
            for (eta, anneal), m in zip([(0.1, False), (0.1, True), (1.0, False), (1.0, True)],
                                        [40.0, 35.0, 80.0, 60.0])]
    summary = pd.DataFrame(rows)
    summary.attrs.update(measure="final steps", confidence=0.95)
    return summary


def _mesh_search():
    f = _q_function()
    mesh = cb.Mesh.from_config(CONFIG)
    return plotting.plot_mesh_search(f, mesh, cb.mesh_search(f, mesh), resolution=21)


# one call per public plotting function, with the layout the book uses (e.g. three panels)
BUILDERS = {
    "plot_chase_problem": lambda t: plotting.plot_chase_problem(),
    "plot_units_1d": lambda t: plotting.plot_units_1d(_line_net(), np.linspace(-3, 3, 61)),
    "plot_units_2d": lambda t: plotting.plot_units_2d(_plane_net(), resolution=31),
    "plot_gradient_check": lambda t: plotting.plot_gradient_check(
        {name: {"w": (np.ones(3), np.ones(3)), "mu": (np.ones(3), np.ones(3))}
         for name in ("correct", "misprint", "third")}),
    "plot_regression": lambda t: plotting.plot_regression(
        np.linspace(-3, 3, 41), np.sin(np.linspace(-3, 3, 41)), _line_net(), _line_net(),
        samples=(np.zeros(5), np.zeros(5))),
    "plot_learning_curve": lambda t: plotting.plot_learning_curve(
        np.arange(10), [np.linspace(1, 0.1, 10)] * 2, labels=["a", "b"]),
    "plot_parameter_paths": lambda t: plotting.plot_parameter_paths(
        np.arange(4), np.zeros((4, 3)), np.ones((4, 3))),
    "plot_q_disc": lambda t: plotting.plot_q_disc(_q_function(), resolution=21, title="Q"),
    "plot_mesh_search": lambda t: _mesh_search(),
    "plot_regret_curves": lambda t: plotting.plot_regret_curves(
        {"a": (np.array([10, 100]), np.full((2, 5), 0.1)),
         "b": (np.full((1, 5), 50.0), np.full((1, 5), 0.01))}, title="regret"),
    "plot_mesh_coverage": lambda t: plotting.plot_mesh_coverage(
        {"default": cb.Mesh.from_config(CONFIG), "paper": cb.Mesh.from_config(CONFIG.replace(search_shrink=0.05)),
         "third": cb.Mesh.from_config(CONFIG)}, title="coverage"),
    "plot_trajectories": lambda t: plotting.plot_trajectories(_tracks().tracks[0], CONFIG),
    "animate_episode": lambda t: plotting.animate_episode(_tracks().tracks[0], CONFIG,
                                                          title="heuristic"),
    "plot_reward_regions": lambda t: plotting.plot_reward_regions(*_regions(), title="Fig. 2"),
    "plot_reward_cases": lambda t: plotting.plot_reward_cases(
        [np.array([[3.5, 3.5], [3.5, 3.0], [3.6, 4.2]])] * 6, CONFIG, titles=list("abcdef")),
    "plot_minimal_image": lambda t: plotting.plot_minimal_image(
        np.array([[0.3, 6.2], [6.6, 6.5], [6.0, 0.4]]), CONFIG, title="minimal image"),
    "plot_prey_rule": lambda t: plotting.plot_prey_rule(
        np.array([[3.5, 3.5], [2.9, 3.0], [4.3, 3.3]]),
        np.array([[3.0, 3.2], [3.4, 4.3], [3.9, 3.1]]), np.array([False, True, False]),
        np.array([3.4, 4.3]), CONFIG, title="prey"),
    "plot_move_noise": lambda t: plotting.plot_move_noise(
        np.array([3.5, 3.5]), np.array([[0.55, 0.0]]), np.array([[[4.0, 3.5], [4.1, 3.5]]]),
        CONFIG, title="noise"),
    "plot_capture_within": lambda t: plotting.plot_capture_within({"heuristic": _tracks()}),
    "plot_learning_curves": lambda t: plotting.plot_learning_curves(
        AblationResult(TINY, t, t, window=1)),
    "plot_single_trials": lambda t: plotting.plot_single_trials(
        AblationResult(TINY, t, t, window=1)),
    "plot_evaluation": lambda t: plotting.plot_evaluation(
        {"tiny": evaluate_trials(t, episodes=2)}),
    "plot_diagnostics": lambda t: plotting.plot_diagnostics(
        {"tiny": [diagnostics(r, states=5) for r in t], "again": [diagnostics(t[0], states=5)]}),
    "plot_trajectory_examples": lambda t: plotting.plot_trajectory_examples(
        _tracks().tracks, CONFIG, title="examples"),
    "plot_situations": lambda t: plotting.plot_situations(
        q_snapshots(t[0].agents()[1], resolution=11)),
    "plot_q_snapshots": lambda t: plotting.plot_q_snapshots(
        q_snapshots(t[0].agents()[1], resolution=11), title="Fig. 7"),
    "plot_q_over_training": lambda t: plotting.plot_q_over_training(
        [q_snapshots(t[0].agents(k)[1], resolution=11)[1] for k in (0, 1, 2)] * 2,
        [0, 1, 2] * 2, title="over training"),
    "plot_sweep_heatmap": lambda t: plotting.plot_sweep_heatmap(
        _sweep_summary(), "eta", "anneal", annotate="both"),
    "plot_annealing_map": lambda t: plotting.plot_annealing_map(_map_summary(), title="map"),
    "plot_cell_trials": lambda t: plotting.plot_cell_trials(_map_table(), _map_summary(),
                                                            title="trials"),
    "plot_forest": lambda t: plotting.plot_forest(_sensitivity(), title="flips"),
    "plot_verdict_map": lambda t: plotting.plot_verdict_map(
        __import__("chasebook.study.annealing", fromlist=["x"]).annealing_effects(_map_table()),
        title="verdicts"),
    "plot_relapse_maps": lambda t: plotting.plot_relapse_maps(_map_summary(), title="relapses"),
    "plot_cell_curves": lambda t: plotting.plot_cell_curves(
        {"constant step, headline η₀\nη₀ = 0.1, constant": np.full((3, 20), 20.0),
         "b": np.ones((3, 20)), "c": np.zeros((2, 20))},
        baselines={"heuristic": 6.5}, max_steps=200),
    "plot_explorer_frame": lambda t: plotting.plot_explorer_frame(
        explorer_frame(t[0], resolution=11)),
}


def _sensitivity():
    from chasebook.study import annealing as study

    table = _map_table()
    reference = table[(table["eta"] == 0.1) & (table["gamma"] == 1.0)]
    return study.sensitivity_summary(reference, {f: study.load_table(f"sensitivity_{f}")
                                                 for f in ("state_scale", "search_shrink")})


def _map_table():
    from chasebook.study import annealing as study

    return study.load_table("annealing_map")


def _map_summary():
    from chasebook.study import annealing as study

    return study.map_summary(_map_table())


def test_every_public_plotting_function_is_checked():
    public = {n for n in dir(plotting) if n.startswith(("plot_", "animate_"))}
    assert public == set(BUILDERS)


@pytest.mark.parametrize("name", sorted(BUILDERS))
def test_figure_fits_the_column_and_no_text_is_below_the_minimum(name, trained):
    out = BUILDERS[name](trained)
    if name == "plot_explorer_frame":            # the explorer's frame: the output area
        fig = out
        assert OUTPUT_PX - 1 <= fig.get_figwidth() * 100 <= OUTPUT_PX
    elif isinstance(out, Figure):
        # as the notebook shows it: PNG at 100 dpi, bounding box tightened to what is drawn
        buffer = io.BytesIO()
        out.savefig(buffer, format="png", dpi=100, bbox_inches="tight")
        width_px = PIL.Image.open(buffer).size[0]
        assert width_px <= FIGURE_PX, f"{name}: {width_px} px is wider than a figure"
        fig = out
    else:                                        # an animation: frames of the figure's size
        fig = out._fig
        width_px = fig.get_figwidth() * fig.dpi
        assert OUTPUT_PX - 1 <= width_px <= OUTPUT_PX, f"{name}: frames of {width_px} px"
    fig.draw_without_rendering()                 # tick labels exist only once drawn
    assert smallest_font_size(fig) >= MIN_FONT_SIZE, name


def test_explorer_frames_fill_the_output_area(trained):
    from chasebook.widgets import static_explorer

    html = static_explorer(trained[0], frames=2, resolution=5).data
    frame = re.search(r'data:image/png;base64,([^"]+)"', html).group(1)
    width = PIL.Image.open(io.BytesIO(base64.b64decode(frame))).size[0]
    assert OUTPUT_PX - 1 <= width <= OUTPUT_PX


def test_enforce_min_font_raises_small_texts_and_ticks():
    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    ax.plot([0, 1], [0, 1], label="line")
    ax.legend(fontsize="xx-small")
    ax.set_title("tiny", fontsize=4)
    ax.annotate("note", (0.5, 0.5), fontsize=6)
    ax.tick_params(labelsize=5)
    fig.draw_without_rendering()
    assert smallest_font_size(fig) < MIN_FONT_SIZE
    enforce_min_font(fig)
    fig.draw_without_rendering()
    assert smallest_font_size(fig) == MIN_FONT_SIZE
    assert ax.title.get_fontsize() == MIN_FONT_SIZE
    big = Figure()
    big.add_subplot().set_title("large", fontsize=14)
    enforce_min_font(big)
    assert big.axes[0].title.get_fontsize() == 14          # larger text is left alone


def test_legible_decorator_applies_the_minimum():
    @legible
    def tiny_figure():
        fig = Figure(figsize=(COLUMN_WIDTH, 2))
        fig.add_subplot().set_xlabel("x", fontsize=3)
        return fig

    assert tiny_figure().axes[0].xaxis.label.get_fontsize() == MIN_FONT_SIZE
    assert tiny_figure.__name__ == "tiny_figure"

"""The figures of the chapters *Introduction* and *The normalized Gaussian network*.

Each plotting function must return a Figure with the axes, lines and labels the chapter's text
describes, and must refuse inputs it cannot draw.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

import chasebook.plotting as plotting  # noqa: E402
from chasebook import ChaseConfig, NGnet  # noqa: E402
from chasebook.plotting import (FIG1_POSITIONS, plot_chase_problem,  # noqa: E402
                                plot_gradient_check, plot_learning_curve, plot_parameter_paths,
                                plot_regression, plot_units_1d, plot_units_2d)
from chasebook.task.chase import distances, minimal_image  # noqa: E402


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def line_net(m=5) -> NGnet:
    centres = np.linspace(-2, 2, m)[:, None]
    return NGnet(centres, np.linspace(0.3, 0.8, m) ** -2.0, np.arange(m, dtype=float)[:, None])


def plane_net(m=4) -> NGnet:
    rng = np.random.default_rng(0)
    return NGnet(rng.uniform(-1, 1, (m, 2)), np.full(m, 4.0), rng.normal(size=(m, 1)))


def test_all_names_are_exported_by_the_package():
    for name in ("FIG1_POSITIONS", "plot_chase_problem", "plot_units_1d", "plot_units_2d",
                 "plot_gradient_check", "plot_regression", "plot_learning_curve",
                 "plot_parameter_paths"):
        assert name in plotting.__all__ and hasattr(plotting, name), name


# ----------------------------------------------------------------------------------- Fig. 1
def test_chase_problem_draws_the_torus_agents_and_circles():
    config = ChaseConfig()
    fig = plot_chase_problem()
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    assert ax.get_xlim() == (0.0, config.world_size)
    assert ax.get_ylim() == (0.0, config.world_size)
    assert "torus" in ax.get_title()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    for expected in ("prey", "chaser A", "chaser B", "capture zone", "move circle"):
        assert any(expected in label for label in labels), (expected, labels)
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    # the capture zone and B's move circle of the default positions cross the west/east edge,
    # so they are drawn twice; A's move circle once
    zone = [c for c in circles if c.get_fill()]
    assert len(zone) == 2
    assert all(c.radius == config.capture_radius for c in zone)
    moves = [c for c in circles if not c.get_fill()]
    assert len(moves) == 3 and all(c.radius == config.max_move for c in moves)
    # the three agents are marked where the positions say
    marked = [tuple(np.ravel(line.get_xydata())) for line in ax.lines if line.get_marker() in "os^"
              and len(line.get_xdata()) == 1]
    for row in FIG1_POSITIONS:
        assert tuple(row) in marked


def test_chase_problem_circles_wrap_around_an_edge_only_when_they_cross_it():
    config = ChaseConfig()
    centred = np.array([[3.5, 3.5], [3.5, 2.8], [3.5, 4.3]])
    fig = plot_chase_problem(centred, config, show_observation=False)
    (ax,) = fig.axes
    assert len([p for p in ax.patches if isinstance(p, Circle)]) == 3
    assert len(ax.get_legend().get_texts()) == 5      # no observation arrows in the legend
    corner = np.array([[0.2, 0.2], [3.5, 3.5], [5.0, 5.0]])
    fig = plot_chase_problem(corner, config, show_observation=False)
    zone = [p for p in fig.axes[0].patches if isinstance(p, Circle) and p.get_fill()]
    assert len(zone) == 4                              # a zone at a corner shows in all four


def test_chase_problem_observation_arrows_are_the_minimal_images():
    config = ChaseConfig()
    fig = plot_chase_problem(FIG1_POSITIONS, config)
    ax = fig.axes[0]
    arrows = [p for p in ax.patches if not isinstance(p, Circle)]
    assert len(arrows) == 2 * 9                        # two vectors, nine torus copies each
    start = FIG1_POSITIONS[1]
    expected = minimal_image(FIG1_POSITIONS[0] - start, config.world_size)
    assert np.hypot(*expected) == pytest.approx(float(distances(FIG1_POSITIONS,
                                                                config.world_size)[0]))
    ends = [np.array(a._posA_posB[1]) - np.array(a._posA_posB[0]) for a in arrows]
    assert any(np.allclose(e, expected) for e in ends)


def test_chase_problem_rejects_bad_positions():
    with pytest.raises(ValueError, match="shape"):
        plot_chase_problem(np.zeros((2, 2)))


# ------------------------------------------------------------------------------ units
def test_units_1d_has_gaussians_above_normalized_units():
    net = line_net()
    x = np.linspace(-4, 4, 101)
    fig = plot_units_1d(net, x)
    top, bottom = fig.axes
    assert "g_i" in top.get_ylabel() and "N_i" in bottom.get_ylabel()
    assert bottom.get_xlabel() == "input $x$"
    top_curves = [line for line in top.lines if len(line.get_xdata()) == x.size]
    bottom_curves = [line for line in bottom.lines if len(line.get_xdata()) == x.size]
    assert len(top_curves) == net.n_units + 1          # every g_i and their sum
    assert len(bottom_curves) == net.n_units
    # the lower panel shows the normalized units: they sum to one at every input
    total = np.sum([line.get_ydata() for line in bottom_curves], axis=0)
    assert np.allclose(total, 1.0)
    assert np.allclose(top_curves[-1].get_ydata(),
                       np.sum([line.get_ydata() for line in top_curves[:-1]], axis=0))
    assert len(top.get_legend().get_texts()) == net.n_units + 1


def test_units_1d_rejects_a_2d_network():
    with pytest.raises(ValueError, match="1-D"):
        plot_units_1d(plane_net(), np.linspace(0, 1, 5))
    with pytest.raises(TypeError):
        plot_units_1d("not a network", np.linspace(0, 1, 5))


def test_units_2d_shows_dominant_units_and_output():
    net = plane_net()
    fig = plot_units_2d(net, extent=(-2, 2, -2, 2), resolution=41)
    left, right, colourbar = fig.axes
    assert "arg" in left.get_title() and "y(x)" in right.get_title()
    assert len(left.images) == 1 and len(right.images) == 1
    assert left.images[0].get_array().shape == (41, 41, 3)
    assert right.images[0].get_array().shape == (41, 41)
    assert colourbar.get_ylabel() == "$y$"
    centre_marks = [line for line in left.lines if line.get_marker() == "o"]
    assert len(centre_marks) == net.n_units
    assert len([p for p in left.patches if isinstance(p, Circle)]) == net.n_units
    # the output image is the network's output on the grid
    y = right.images[0].get_array()
    assert y[20, 20] == pytest.approx(float(net.predict(np.array([0.0, 0.0]))[0]))


def test_units_2d_rejects_wrong_networks():
    with pytest.raises(ValueError, match="2-D"):
        plot_units_2d(line_net())
    rng = np.random.default_rng(0)
    many = NGnet(rng.uniform(-1, 1, (11, 2)), np.ones(11), np.zeros((11, 1)))
    with pytest.raises(ValueError, match="at most"):
        plot_units_2d(many)


# ------------------------------------------------------------------------ gradient check
def test_gradient_check_has_one_panel_per_model_and_the_diagonal():
    a = np.array([0.1, -0.2, 0.3])
    fig = plot_gradient_check({"right": {"w": (a, a), "mu": (a, a)},
                               "wrong": {"w": (a, 2 * a)}})
    left, right = fig.axes
    assert left.get_title() == "right" and right.get_title() == "wrong"
    assert "finite difference" in left.get_ylabel()
    assert [t.get_text() for t in left.get_legend().get_texts()] == ["w", "mu", "$y = x$"]
    diagonal = left.lines[-1]
    assert np.allclose(diagonal.get_xdata(), diagonal.get_ydata())
    np.testing.assert_allclose(right.lines[0].get_ydata(), 2 * a)
    with pytest.raises(ValueError):
        plot_gradient_check({})


# ---------------------------------------------------------------------------- regression
def test_regression_draws_target_fits_and_units():
    rng = np.random.default_rng(0)
    before = NGnet.random(4, 1, 1, rng=rng, low=-3, high=3, sigma=1.0)
    after = before.copy()
    after.weights[:] = 1.0
    x = np.linspace(-3, 3, 50)
    samples = (rng.uniform(-3, 3, (20, 1)), np.zeros((20, 1)))
    fig = plot_regression(x, np.sin(x), before, after, samples=samples)
    top, bottom = fig.axes
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    assert labels == ["training samples", "target", "before training", "after training"]
    fitted = {line.get_label(): line for line in top.lines}
    np.testing.assert_allclose(fitted["after training"].get_ydata(), 1.0)
    np.testing.assert_allclose(fitted["target"].get_ydata(), np.sin(x))
    unit_curves = [line for line in bottom.lines if len(line.get_xdata()) == x.size]
    assert len(unit_curves) == 2 * before.n_units      # before (dashed) and after (solid)
    assert bottom.get_xlabel() == "input $x$"
    with pytest.raises(ValueError):
        plot_regression(x, np.sin(x), plane_net(), after)


def test_learning_curve_one_line_per_run_and_diverged_runs_are_cut():
    steps = np.arange(5) * 10
    good = np.array([1.0, 0.5, 0.2, 0.1, 0.05])
    bad = np.array([1.0, 10.0, 1e200, np.inf, np.nan])
    fig = plot_learning_curve(steps, [good, bad], labels=["good", "bad"])
    (ax,) = fig.axes
    assert ax.get_yscale() == "log"
    assert [line.get_label() for line in ax.lines] == ["good", "bad"]
    assert np.isnan(ax.lines[1].get_ydata()[3:]).all()      # inf and nan are left out
    assert ax.get_ylim()[1] <= 1e3                          # the axis is not stretched to 1e200
    assert ax.get_ylim()[0] < 0.05
    fig = plot_learning_curve(steps, good)
    assert len(fig.axes[0].lines) == 1 and fig.axes[0].get_legend() is None
    with pytest.raises(ValueError):
        plot_learning_curve(steps, good[:3])
    with pytest.raises(ValueError):
        plot_learning_curve(steps, [good, good], labels=["one"])


def test_parameter_paths_draws_every_centre_and_width():
    steps = np.arange(4)
    centres = np.tile(np.linspace(-1, 1, 3), (4, 1))
    sigmas = np.ones((4, 3))
    fig = plot_parameter_paths(steps, centres, sigmas)
    left, right = fig.axes
    assert len(left.lines) == 3 and len(right.lines) == 3
    assert len(left.collections) == 3                  # the +- sigma bands
    assert "centre" in left.get_ylabel() and "sigma" in right.get_ylabel()
    assert "eq. 6" in left.get_title() and "eq. 7" in right.get_title()
    with pytest.raises(ValueError):
        plot_parameter_paths(steps, centres, sigmas[:, :2])

"""Tests of the coarse-to-fine argmax search of §3.3 of Tamakoshi & Ishii (2002)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _stacks import underflow_cluster
from hypothesis import given, settings
from hypothesis import strategies as st

from chasebook.base.config import ChaseConfig
from chasebook.learner.argmax import (Mesh, brute_force_argmax, disc_grid, mesh_search,
                                      ngnet_mesh_search)
from chasebook.model.ngnet import log_gaussians, predict

HYP = settings(max_examples=40, deadline=None)

DEFAULT = Mesh()
PAPER = Mesh(points=9, radii=tuple(0.95 * 0.05 ** n for n in range(4)))   # I_1 = 0.05 I_0
SMALL_MOVE = Mesh(points=9, radii=(0.45, 0.1125, 0.028), max_move=0.5)
EVEN = Mesh(points=8, radii=(0.95, 0.25, 0.06))


def final_spacing(mesh: Mesh) -> float:
    """Distance between neighbouring points of the last mesh."""
    return 2 * mesh.radii[-1] / (mesh.points - 1)


def quadratic(target):
    target = np.asarray(target, dtype=float)
    return lambda a: -np.sum((a - target) ** 2, axis=-1)


def gaussian_bump(target, width):
    target = np.asarray(target, dtype=float)
    return lambda a: np.exp(-np.sum((a - target) ** 2, axis=-1) / (2 * width ** 2))


in_disc = st.tuples(st.floats(0.0, 0.9), st.floats(0.0, 2 * math.pi)).map(
    lambda p: np.array([p[0] * math.cos(p[1]), p[0] * math.sin(p[1])]))


# ---------------------------------------------------------------------------- the mesh
def test_default_mesh_is_the_config_mesh():
    cfg = ChaseConfig()
    mesh = Mesh.from_config(cfg)
    assert mesh == DEFAULT
    assert mesh.radii == pytest.approx(cfg.search_radii)
    assert mesh.radii[0] == 0.95                    # I_0 of §3.3
    assert mesh.candidates_per_level == int(mesh.inside.sum())
    assert mesh.candidates == mesh.candidates_per_level * 4
    # the odd mesh contains the centre of each circle
    assert mesh.inside[mesh.points // 2, mesh.points // 2]


@pytest.mark.parametrize("kwargs, match, error", [
    (dict(points=1), "points", ValueError), (dict(points=0), "points", ValueError),
    (dict(points=2.5), "points", TypeError),
    (dict(radii=()), "radii", ValueError), (dict(radii=(0.5, -0.1)), "radii", ValueError),
    (dict(radii=(float("nan"),)), "radii", ValueError),
    (dict(max_move=0.0), "max_move", ValueError),
])
def test_mesh_validation(kwargs, match, error):
    with pytest.raises(error, match=match):
        Mesh(**kwargs)


def test_disc_grid_lies_in_the_disc():
    pts = disc_grid(31, radius=0.7)
    assert np.all(np.sum(pts ** 2, axis=1) <= 0.49 + 1e-12)
    assert pts.shape[0] > 0.7 * 31 ** 2 * math.pi / 4       # about pi/4 of the square
    with pytest.raises(ValueError):
        disc_grid(1)


# ------------------------------------------------------------- known smooth unimodal maxima
@HYP
@given(target=in_disc)
def test_mesh_search_finds_an_interior_maximum_within_the_final_resolution(target):
    """For a function decreasing with |a - a*|, each level's best point is the mesh point
    nearest a* (at most h/sqrt(2) away), which lies inside the next circle (radius = one
    spacing with shrink 0.25 and 9 points); so the result is within one final spacing."""
    for f in (quadratic(target), gaussian_bump(target, 0.3)):
        res = mesh_search(f, DEFAULT)
        assert np.linalg.norm(res.action - target) <= final_spacing(DEFAULT)
        assert res.value == pytest.approx(float(f(res.action[None])[0]), rel=1e-15)
        assert len(res.path) == len(DEFAULT.radii) + 1
        np.testing.assert_array_equal(res.path[0], [0.0, 0.0])     # a_0 = (0, 0)
        np.testing.assert_array_equal(res.path[-1], res.action)
        assert 0 < res.evaluations <= DEFAULT.candidates


def angle_between(a, b) -> float:
    return abs((math.atan2(a[1], a[0]) - math.atan2(b[1], b[0]) + math.pi) % (2 * math.pi)
               - math.pi)


@HYP
@given(angle=st.floats(0.0, 2 * math.pi), distance=st.floats(1.2, 5.0))
def test_maximum_outside_the_disc_gives_the_boundary_point_in_its_direction(angle, distance):
    """max of -|a - a*|^2 over |a| <= 1 with |a*| > 1 is a* / |a*|.

    The result lies on the circle to within one final spacing, but its *direction* is only
    good to about 0.2 rad, not to the final mesh resolution: at a boundary maximum f falls
    linearly inward and only quadratically along the circle, and the mesh rows that would
    reach the circle in the target's direction lie outside the disc and are dropped, so a
    level may prefer a point nearer the circle at the wrong angle; the next circle (one
    spacing wide) cannot come back.  The drift is bounded by the second circle, about
    atan(I_1 / I_0) = atan(0.25) = 0.245 rad; the worst case measured over 20 000 directions
    of a linear f is 0.202 rad (a target on an axis; see the next test).
    """
    direction = np.array([math.cos(angle), math.sin(angle)])
    f = quadratic(distance * direction)
    res = mesh_search(f, DEFAULT)
    assert 1.0 - final_spacing(DEFAULT) <= np.linalg.norm(res.action) <= 1.0
    assert angle_between(res.action, direction) <= math.atan(0.25)
    # the value lost is first order in the drift e = |a - a*/|a*||: |a - a*| <= (d - 1) + e
    loss = -(distance - 1) ** 2 - float(res.value)
    e = np.linalg.norm(res.action - direction)
    assert 0 <= loss <= 2 * (distance - 1) * e + e ** 2 + 1e-12


def test_boundary_maximum_on_an_axis_is_found_only_to_about_0_2_rad():
    """Documents the "locally optimal action" of §3.3 at the edge of the action disc: for
    Q = a_x (best move: full speed along +x) the first level picks (0.95, 0); every second-level
    point further right lies outside |a| <= 1, the column x = 0.95 ties, and the tie goes to the
    lowest y; later circles only partly recover.  Brute force finds (1, 0)."""
    f = lambda a: a[..., 0]                                       # noqa: E731
    res = mesh_search(f, DEFAULT)
    brute = brute_force_argmax(f, resolution=201)
    np.testing.assert_array_equal(res.path[1], [0.95, 0.0])
    assert 0.15 < angle_between(res.action, np.array([1.0, 0.0])) < math.atan(0.25)
    np.testing.assert_allclose(brute.action, [1.0, 0.0], atol=1e-12)
    assert float(brute.value) - float(res.value) > 0.015   # 4 final spacings worse than 1.0


@HYP
@given(target=in_disc)
def test_mesh_search_agrees_with_brute_force_for_unimodal_functions(target):
    """Both return the grid point nearest a*: brute force with spacing 2/200 = 0.01 is within
    0.01/sqrt(2) of a*, the mesh search within one final spacing (0.0037), so they agree to
    the sum of the two."""
    f = gaussian_bump(target, 0.4)
    res = mesh_search(f, DEFAULT)
    brute = brute_force_argmax(f, resolution=201)
    tol = 0.01 / math.sqrt(2) + final_spacing(DEFAULT)
    assert np.linalg.norm(res.action - brute.action) <= tol
    assert res.value == pytest.approx(float(brute.value), abs=1e-3)


@HYP
@given(target=st.tuples(st.floats(-3, 3), st.floats(-3, 3)).map(np.array),
       kind=st.sampled_from(["max", "min", "linear"]),
       mesh=st.sampled_from([DEFAULT, PAPER, SMALL_MOVE, EVEN]))
def test_search_never_leaves_the_action_disc(target, kind, mesh):
    """|a| <= max_move for any function (minima, maxima, linear ramps pointing anywhere),
    including the paper's shrink 0.05 and max_move < 1."""
    if kind == "max":
        f = quadratic(target)
    elif kind == "min":
        f = lambda a: np.sum((a - target) ** 2, axis=-1)          # noqa: E731
    else:
        f = lambda a: a @ target                                  # noqa: E731
    res = mesh_search(f, mesh)
    assert np.linalg.norm(res.action) <= mesh.max_move + 1e-12
    for centre in res.path:
        assert np.linalg.norm(centre) <= mesh.max_move + 1e-12


def test_paper_shrink_leaves_gaps_that_the_default_shrink_closes():
    """The config's reason for shrink 0.25 (open choice 9): with I_1 = 0.05 I_0 the second
    circle cannot reach a maximum that lies between first-level mesh points."""
    target = np.array([0.12, 0.12])              # half-way between grid points 0 and 0.2375
    paper = mesh_search(quadratic(target), PAPER)
    default = mesh_search(quadratic(target), DEFAULT)
    assert np.linalg.norm(paper.action - target) > 0.1
    assert np.linalg.norm(default.action - target) <= final_spacing(DEFAULT)


def test_two_bumps_coarse_mesh_finds_only_a_local_optimum():
    """§3.3: "this method only obtains a locally optimal action".  A broad bump of height 1
    and a narrow bump of height 2 placed half-way between first-level mesh points (distance
    0.168 to the nearest, where the narrow bump is exp(-35) of its peak): the first level
    picks the broad bump and the search never comes back, while brute force finds the higher
    one."""
    broad, narrow = np.array([-0.4, 0.3]), np.array([0.59375, -0.59375])

    def f(a):
        return gaussian_bump(broad, 0.3)(a) + 2.0 * gaussian_bump(narrow, 0.02)(a)

    res = mesh_search(f, DEFAULT)
    brute = brute_force_argmax(f, resolution=201)
    assert np.linalg.norm(res.action - broad) < 0.01
    assert res.value == pytest.approx(1.0, abs=1e-3)
    assert np.linalg.norm(brute.action - narrow) < 0.01
    assert brute.value > 1.5 > res.value + 0.4


def test_ties_go_to_the_first_point_in_row_major_order():
    res = mesh_search(lambda a: np.zeros(len(a)), DEFAULT)
    # a constant: every level keeps its first valid candidate (smallest x, then smallest y)
    first = mesh_search(lambda a: np.zeros(len(a)), Mesh(points=9, radii=(0.95,)))
    xs, ys, valid = DEFAULT.level_points(np.zeros(2), 0)
    i, j = np.argwhere(valid)[0]
    np.testing.assert_array_equal(first.action, [xs[i], ys[j]])
    assert res.path[1][0] == xs[i]


def test_mesh_search_rejects_functions_with_the_wrong_output_shape():
    with pytest.raises(ValueError, match="one value per action"):
        mesh_search(lambda a: np.zeros(3), DEFAULT)


# ------------------------------------------------------------------ the fast NGnet search
def random_stack(seed: int, p: int, m: int = 12, alpha_range=(1.0, 12.0)):
    rng = np.random.default_rng(seed)
    centres = np.concatenate([rng.uniform(-1, 1, (p, m, 4)), rng.uniform(-0.9, 0.9, (p, m, 2))],
                             axis=-1)
    alphas = rng.uniform(*alpha_range, (p, m))
    weights = rng.normal(size=(p, m))
    state = rng.uniform(-1, 1, (p, 4))
    return state, centres, alphas, weights


def direct_q(state, centres, alphas, weights):
    """Q(s, .) of one network, evaluated by chasebook.model.ngnet.predict (log domain)."""
    def f(actions):
        x = np.concatenate([np.broadcast_to(state, (len(actions), 4)), actions], axis=-1)
        return predict(x, centres, alphas, weights[:, None])[:, 0]
    return f


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("mesh", [DEFAULT, PAPER, SMALL_MOVE], ids=["default", "paper",
                                                                     "small-move"])
def test_ngnet_search_equals_generic_search_on_the_direct_network(seed, mesh):
    p = 8
    state, centres, alphas, weights = random_stack(seed, p)
    actions, values, path = ngnet_mesh_search(state, centres, alphas, weights, mesh)
    assert actions.shape == (p, 2) and values.shape == (p,)
    for k in range(p):
        ref = mesh_search(direct_q(state[k], centres[k], alphas[k], weights[k]), mesh)
        assert np.array_equal(actions[k], ref.action), k
        for level, centre in enumerate(path):
            assert np.array_equal(centre[k], ref.path[level])
        assert values[k] == pytest.approx(float(ref.value), rel=1e-9)
        assert np.linalg.norm(actions[k]) <= mesh.max_move + 1e-12


@pytest.mark.parametrize("seed", range(3))
def test_ngnet_search_is_independent_of_the_stack_size(seed):
    state, centres, alphas, weights = random_stack(seed, 20)
    stacked_a, stacked_v, _ = ngnet_mesh_search(state, centres, alphas, weights, DEFAULT)
    for k in (0, 7, 19):
        alone_a, alone_v, _ = ngnet_mesh_search(state[k:k + 1], centres[k:k + 1],
                                             alphas[k:k + 1], weights[k:k + 1], DEFAULT)
        assert np.array_equal(alone_a[0], stacked_a[k])
        assert np.array_equal(alone_v[0], stacked_v[k])
    # and of the other members of the stack
    shuffled = np.random.default_rng(seed).permutation(20)
    sa, sv, _ = ngnet_mesh_search(state[shuffled], centres[shuffled], alphas[shuffled],
                               weights[shuffled], DEFAULT)
    assert np.array_equal(sa, stacked_a[shuffled]) and np.array_equal(sv, stacked_v[shuffled])


def test_state_far_from_every_centre_matches_the_log_domain_evaluation():
    """A state far from every centre with large alphas: every g_i underflows to 0 (a naive
    ratio is 0/0), yet the search returns finite values equal to the log-domain direct
    evaluation.  All units share their state coordinates so that Q(s, .) still varies with
    the action and the comparison of actions is meaningful.  (Here the per-level shift of the
    factorised sums absorbs the common state exponent; the next test makes the shifted sums
    themselves vanish, which needs the log-domain fallback.)"""
    p, m = 3, 10
    rng = np.random.default_rng(4)
    centres = np.zeros((p, m, 6))
    centres[..., 4:] = rng.uniform(-0.8, 0.8, (p, m, 2))
    alphas = np.full((p, m), 20.0)
    weights = rng.normal(size=(p, m))
    state = np.full((p, 4), 20.0)
    x = np.concatenate([state[0], [0.0, 0.0]])[None]
    with np.errstate(under="ignore"):
        assert np.all(np.exp(log_gaussians(x, centres[0], alphas[0])) == 0.0)
    with np.errstate(over="raise", divide="raise", invalid="raise"):
        actions, values, _ = ngnet_mesh_search(state, centres, alphas, weights, DEFAULT)
    assert np.all(np.isfinite(values)) and np.all(np.isfinite(actions))
    spread = []
    for k in range(p):
        f = direct_q(state[k], centres[k], alphas[k], weights[k])
        ref = mesh_search(f, DEFAULT)
        assert np.array_equal(actions[k], ref.action)
        assert values[k] == pytest.approx(float(ref.value), rel=1e-9)
        grid_values = f(disc_grid(21))
        spread.append(np.ptp(grid_values))
    assert min(spread) > 0.1, "Q(s, .) should vary with the action in this set-up"


@pytest.mark.parametrize("seed", range(3))
def test_fallback_where_the_factorised_sums_underflow(seed):
    """Sharp units (alpha = 1000) clustered around a = (0, 0.8): at candidates far below the
    cluster every y factor exp(-alpha dy^2 / 2) underflows to exactly 0 even after the x
    shift, so the factorised ratio would be 0/0 (and np.argmax picks a NaN).  The search must
    redo those networks in the log domain and agree with the direct evaluation.  The weights
    peak inside the cluster, so the maximum lies where Q varies smoothly (no exact plateaus
    whose ties could be broken differently by rounding)."""
    from chasebook.learner.argmax import level_values, state_exponents
    from chasebook.model.mesh import UNDERFLOW

    state, centres, alphas, weights = underflow_cluster(seed)
    # set-up check: the level-0 factorised denominators vanish at some valid candidates
    xs, ys, valid = DEFAULT.level_points(np.zeros((1, 2)), 0)
    _, den = level_values(state_exponents(state, centres, alphas), centres, alphas, weights,
                          xs, ys)
    assert np.any(valid & (den == 0.0)) and np.any(valid & (den < UNDERFLOW))

    with np.errstate(over="raise", divide="raise", invalid="raise"):
        actions, values, _ = ngnet_mesh_search(state, centres, alphas, weights, DEFAULT)
    ref = mesh_search(direct_q(state[0], centres[0], alphas[0], weights[0]), DEFAULT)
    assert np.isfinite(values[0])
    assert np.array_equal(actions[0], ref.action)
    assert values[0] == pytest.approx(float(ref.value), rel=1e-9)
    assert np.linalg.norm(ref.action - [0.0, 0.8]) < 0.05     # found the peak of the cluster


def test_partial_underflow_mixed_stack():
    """One network in the stack underflows, the others do not: all match the direct search."""
    state, centres, alphas, weights = random_stack(9, 4)
    state[2] = 40.0
    centres[2, :, :4] = 0.0
    alphas[2] = 30.0
    actions, values, _ = ngnet_mesh_search(state, centres, alphas, weights, DEFAULT)
    for k in range(4):
        ref = mesh_search(direct_q(state[k], centres[k], alphas[k], weights[k]), DEFAULT)
        assert np.array_equal(actions[k], ref.action)
        assert values[k] == pytest.approx(float(ref.value), rel=1e-9)


MESH2_BUG = ("Mesh(points=2) has no candidate inside the circle (its 4 points are the corners "
             "of the square, at distance sqrt(2) r); it is accepted, mesh_search then fails in "
             "np.argmax of an empty array and ngnet_mesh_search returns an action (the first "
             "grid corner of every level) outside the disc, with value -inf")


def test_config_mesh_points_two_is_rejected_or_searchable():
    try:
        cfg = ChaseConfig(mesh_points=2)       # the docstring: 'mesh_points must be >= 2'
        mesh = Mesh.from_config(cfg)
    except ValueError:
        return                                  # rejecting it is a valid fix
    assert mesh.candidates_per_level > 0


def test_ngnet_search_with_a_two_point_mesh_stays_in_the_disc():
    try:
        mesh = Mesh(points=2)
    except ValueError:
        return
    state, centres, alphas, weights = random_stack(0, 2)
    actions, values, _ = ngnet_mesh_search(state, centres, alphas, weights, mesh)
    assert np.all(np.linalg.norm(actions, axis=1) <= mesh.max_move)
    assert np.all(np.isfinite(values))

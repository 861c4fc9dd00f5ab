"""Tests of the numba kernel for the NGnet mesh search (chasebook.kernels.search).

The kernel must return the same actions as :func:`chasebook.learner.argmax.ngnet_mesh_search` (bit
for bit), values within 1e-12 of it, and the same tie-breaking.  One caveat is tested explicitly
instead of assumed away: where Q(s, .) is flat to rounding (one unit dominates every candidate
-- large alphas, or a state far from all but one centre), the "maximum" is decided by the last
bit of each implementation's rounding; the NumPy version then disagrees with the direct
evaluation (`mesh_search` over `predict`) as well.  In those regimes the tests accept a
different candidate only if, at the first level where the paths part, the two candidates have
direct values equal to 1e-13 relative (a tie at the level of rounding).
"""

from __future__ import annotations

import numpy as np
import pytest
from _stacks import underflow_cluster
from hypothesis import given, settings
from hypothesis import strategies as st

from chasebook.kernels import search as nbs
from chasebook.learner.argmax import Mesh, mesh_search
from chasebook.learner.argmax import ngnet_mesh_search_numpy as ngnet_mesh_search
from chasebook.model.ngnet import LOG_2PI, predict

DEFAULT = Mesh()
PAPER = Mesh(points=9, radii=tuple(0.95 * 0.05 ** n for n in range(4)))
SMALL_MOVE = Mesh(points=9, radii=(0.45, 0.1125, 0.028), max_move=0.5)
EVEN = Mesh(points=8, radii=(0.95, 0.25, 0.06))
FINE = Mesh(points=13, radii=(0.95, 0.2, 0.04))
MESHES = [DEFAULT, PAPER, SMALL_MOVE, EVEN, FINE]
MESH_IDS = ["default", "paper", "small-move", "even", "fine"]

RTOL = 1e-12
TIE = 1e-13


# --------------------------------------------------------------------------------- helpers
def random_stack(rng, p, m=50, ns=4, alpha_range=(1.0, 30.0), state_scale=1.0):
    """P networks with centres in the box, log-uniform alphas, normal weights."""
    centres = np.concatenate([rng.uniform(-1, 1, (p, m, ns)),
                              rng.uniform(-1, 1, (p, m, 2))], axis=-1)
    lo, hi = np.log(alpha_range[0]), np.log(alpha_range[1])
    alphas = np.exp(rng.uniform(lo, hi, (p, m)))
    weights = rng.normal(size=(p, m))
    state = rng.uniform(-1, 1, (p, ns)) * state_scale
    return state, centres, alphas, weights


def direct_q(state, centres, alphas, weights):
    """Q(s, .) of one network by chasebook.model.ngnet.predict (log domain)."""
    ns = state.shape[0]

    def f(actions):
        x = np.concatenate([np.broadcast_to(state, (len(actions), ns)), actions], axis=-1)
        return predict(x, centres, alphas, weights[:, None])[:, 0]
    return f


def numba_search(*stack, mesh=DEFAULT):
    return nbs.ngnet_mesh_search_numba(*stack, mesh)


def run_kernel(state, centres, alphas, weights, mesh):
    """The buffered kernel call: ``path`` (levels + 1, P, 2) and ``info`` (2, P) = (values,
    levels redone in the log domain)."""
    kmesh = nbs.kernel_mesh(mesh)
    p = state.shape[0]
    path = np.empty((len(mesh.radii) + 1, p, 2))
    info = np.empty((2, p))
    args = [np.ascontiguousarray(a, dtype=np.float64) for a in (state, centres, alphas, weights)]
    nbs.search_into(*args, kmesh, path, info)
    return path, info


def assert_values_close(got, ref, weights, c=None):
    """Relative 1e-12, with the weight scale as the floor (Q is a convex combination of the
    weights, so a value near 0 can come from cancellation).

    ``c`` (the state exponents c_i of the network) widens the tolerance where the exponents
    themselves are large: an exponent of size |c| is only known to |c| * eps in float64, in
    every implementation (NumPy factorised, log-domain direct, this kernel), so for |c| above
    about 2000 agreement to 1e-12 is not possible; the tolerance is then 4 eps max|c|.
    """
    rtol = RTOL if c is None else max(RTOL, 4 * np.finfo(float).eps * float(np.max(np.abs(c))))
    scale = np.maximum(np.abs(ref), np.max(np.abs(weights), axis=-1))
    err = np.abs(np.asarray(got) - np.asarray(ref))
    assert np.all(err <= rtol * scale), (float(np.max(err / scale)), rtol)


def compare(stack, mesh, *, strict):
    """Compare the kernel with the NumPy search network by network.

    With ``strict`` every path must be bitwise equal; otherwise a network may part at a level
    whose two candidates are tied to rounding (checked with the direct evaluation).  Returns
    the number of networks whose paths parted.
    """
    state, centres, alphas, weights = stack
    ra, rv, rpath = ngnet_mesh_search(state, centres, alphas, weights, mesh)
    ga, gv, gpath = numba_search(*stack, mesh=mesh)
    c = state_exponents(state, centres, alphas)
    assert ga.shape == ra.shape and gv.shape == rv.shape and len(gpath) == len(rpath)
    parted = 0
    for k in range(state.shape[0]):
        levels = [lv for lv in range(1, len(rpath)) if not np.array_equal(rpath[lv][k],
                                                                         gpath[lv][k])]
        if not levels:
            assert np.array_equal(ga[k], ra[k])
            assert_values_close(gv[k], rv[k], weights[k], c[k])
            continue
        assert not strict, (k, levels[0], rpath[levels[0]][k], gpath[levels[0]][k])
        parted += 1
        lv = levels[0]
        assert np.array_equal(rpath[lv - 1][k], gpath[lv - 1][k])
        f = direct_q(state[k], centres[k], alphas[k], weights[k])
        a, b = f(np.stack([rpath[lv][k], gpath[lv][k]]))
        assert abs(a - b) <= TIE * max(abs(a), abs(b), 1e-300), (k, lv, a, b)
        # the kernel's candidate is a candidate of the NumPy level (bitwise on its grid)
        xs, ys, valid = mesh.level_points(rpath[lv - 1][k], lv - 1)
        i = np.flatnonzero(xs == gpath[lv][k][0])
        j = np.flatnonzero(ys == gpath[lv][k][1])
        assert len(i) == 1 and len(j) == 1 and valid[i[0], j[0]]
    return parted


def state_exponents(state, centres, alphas):
    n_in = centres.shape[-1]
    diff = state[:, None, :] - centres[..., :state.shape[-1]]
    return 0.5 * n_in * (np.log(alphas) - LOG_2PI) - 0.5 * alphas * np.sum(diff ** 2, -1)


# ----------------------------------------------------------------------------- the module

# --------------------------------------------------------------- agreement, benign regime
@pytest.mark.parametrize("mesh", MESHES, ids=MESH_IDS)
@pytest.mark.parametrize("ns", [4, 6, 9])
def test_same_actions_and_values_as_numpy(mesh, ns):
    rng = np.random.default_rng(ns * 100 + len(mesh.radii))
    for _ in range(4):
        stack = random_stack(rng, 10, m=int(rng.integers(5, 60)), ns=ns,
                             alpha_range=(0.01, 30.0))
        compare(stack, mesh, strict=True)


@pytest.mark.parametrize("mesh", [DEFAULT, SMALL_MOVE, EVEN], ids=["default", "small-move",
                                                                   "even"])
def test_same_actions_and_values_as_the_direct_search(mesh):
    rng = np.random.default_rng(7)
    stack = random_stack(rng, 12, m=50)
    ga, gv, gpath = numba_search(*stack, mesh=mesh)
    for k in range(12):
        ref = mesh_search(direct_q(*(a[k] for a in stack)), mesh)
        assert np.array_equal(ga[k], ref.action)
        for level, centre in enumerate(gpath):
            assert np.array_equal(centre[k], ref.path[level])
        assert_values_close(gv[k], ref.value, stack[3][k])
        assert np.linalg.norm(ga[k]) <= mesh.max_move


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), p=st.integers(1, 6), m=st.integers(10, 40),
       log_alpha=st.floats(-3.0, 2.0), mesh=st.sampled_from(MESHES))
def test_agreement_property(seed, p, m, log_alpha, mesh):
    """Benign regime (alpha <= e^2 = 7.4, at least 10 units): bitwise the same actions.

    The regime is measured, not proven: rounding ties (a flat Q, one unit dominating every
    candidate) parted 62 of 6000 networks with 5-7 units and alpha up to e^3.5 = 33 (for
    instance ``seed=0, p=4, m=5, log_alpha=3.5``), 4 of 6000 up to e^3, 5 of 6000 with 10-14
    units up to e^3.5, and none of 24000 in this regime.  Beyond it,
    ``test_agreement_property_any_regime`` accepts a parting only at a rounding tie."""
    rng = np.random.default_rng(seed)
    stack = random_stack(rng, p, m=m, alpha_range=(np.exp(log_alpha - 1), np.exp(log_alpha)))
    compare(stack, mesh, strict=True)


def test_a_rounding_tie_outside_the_benign_regime():
    """The case that made the strict property fail at random when its regime reached 5 units
    and alpha = e^3.5: the paths part, at a candidate tied to rounding (checked by compare)."""
    rng = np.random.default_rng(0)
    stack = random_stack(rng, 4, m=5, alpha_range=(np.exp(2.5), np.exp(3.5)))
    assert compare(stack, DEFAULT, strict=False) >= 1


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), p=st.integers(1, 6), m=st.integers(1, 60),
       log_alpha=st.floats(-4.0, 9.0), state_scale=st.sampled_from([1.0, 3.0, 30.0]),
       mesh=st.sampled_from(MESHES))
def test_agreement_property_any_regime(seed, p, m, log_alpha, state_scale, mesh):
    """Any regime (one unit, alpha up to 8000, far states): the same actions except between
    candidates tied to rounding, values within 1e-12 where the paths agree."""
    rng = np.random.default_rng(seed)
    stack = random_stack(rng, p, m=m, alpha_range=(np.exp(log_alpha - 1), np.exp(log_alpha)),
                         state_scale=state_scale)
    compare(stack, mesh, strict=False)


def test_centres_exactly_on_grid_points():
    """Unit centres on mesh points of the first two levels (the recurrence then starts at the
    peak itself, d0 = 0) and exactly half-way between two points (d0 = +-h/2)."""
    rng = np.random.default_rng(3)
    p, m = 8, 30
    state, centres, alphas, weights = random_stack(rng, p, m=m)
    xs, ys, _ = DEFAULT.level_points(np.zeros(2), 0)
    h = xs[1] - xs[0]
    pick = rng.integers(0, 9, (p, m, 2))
    centres[..., 4] = xs[pick[..., 0]]
    centres[..., 5] = ys[pick[..., 1]]
    centres[:, ::3, 4] += h / 2                     # half-way along x for a third of them
    compare((state, centres, alphas, weights), DEFAULT, strict=True)
    # centres on the points of the second level around the first network's level-1 centre
    ra, _, rpath = ngnet_mesh_search(state, centres, alphas, weights, DEFAULT)
    xs1, ys1, _ = DEFAULT.level_points(rpath[1], 1)
    centres2 = centres.copy()
    centres2[:, :10, 4] = xs1[:, rng.integers(0, 9, 10)]
    centres2[:, :10, 5] = ys1[:, rng.integers(0, 9, 10)]
    compare((state, centres2, alphas, weights), DEFAULT, strict=True)


def test_far_state_every_unit_underflows():
    """A state far from every centre: every exp(c_i) underflows (c_i < -745), which the shift by
    the largest exponent absorbs.  All units share their state coordinates and alpha, so Q(s, .)
    still varies with the action and the comparison is strict."""
    rng = np.random.default_rng(11)
    p, m = 6, 40
    centres = np.zeros((p, m, 6))
    centres[..., 4:] = rng.uniform(-1, 1, (p, m, 2))
    alphas = np.repeat(rng.uniform(12, 20, (p, 1)), m, axis=1)
    weights = rng.normal(size=(p, m))
    state = np.full((p, 4), 6.0)
    c = state_exponents(state, centres, alphas)
    assert np.all(c < -745) and np.all(c > -2000)  # every exp(c_i) is 0 in float64
    compare((state, centres, alphas, weights), DEFAULT, strict=True)
    ga, gv, _ = numba_search(state, centres, alphas, weights)
    assert np.all(np.isfinite(gv))
    for k in range(p):
        ref = mesh_search(direct_q(state[k], centres[k], alphas[k], weights[k]), DEFAULT)
        assert np.array_equal(ga[k], ref.action)
        assert_values_close(gv[k], ref.value, weights[k])


@pytest.mark.parametrize("seed", range(3))
def test_fallback_where_the_factorised_sums_underflow(seed):
    """The set-up of the NumPy version's fallback test (sharp units clustered around (0, 0.8),
    state far away): the factorised sums vanish at some candidates, the kernel redoes those
    levels in the log domain and agrees with both searches."""
    state, centres, alphas, weights = underflow_cluster(seed)
    path, info = run_kernel(state, centres, alphas, weights, DEFAULT)
    assert info[1, 0] >= 1                          # at least one level fell back
    compare((state, centres, alphas, weights), DEFAULT, strict=True)
    ref = mesh_search(direct_q(state[0], centres[0], alphas[0], weights[0]), DEFAULT)
    assert np.array_equal(path[-1][0], ref.action)
    assert_values_close(info[0, :1], ref.value, weights)


def test_fallback_with_smoothly_varying_q():
    """Two close sharp units: far from both, every factorised sum underflows, but their ratio
    (and so Q) still varies smoothly across the mesh -- no plateau, strict agreement."""
    rng = np.random.default_rng(5)
    p = 8
    centres = np.zeros((p, 2, 6))
    base = rng.uniform(-0.6, 0.6, (p, 1, 2))
    centres[..., 4:] = base + rng.uniform(-5e-4, 5e-4, (p, 2, 2))
    alphas = np.repeat(rng.uniform(1500, 3000, (p, 1)), 2, axis=1)
    weights = rng.normal(size=(p, 2))
    state = np.zeros((p, 4))
    path, info = run_kernel(state, centres, alphas, weights, DEFAULT)
    assert np.all(info[1] >= 1)
    compare((state, centres, alphas, weights), DEFAULT, strict=True)


# ------------------------------------------------------------- agreement, flat regimes
@pytest.mark.parametrize("alpha_range", [(1e2, 1e3), (1e3, 1e4)])
def test_large_alphas_agree_up_to_rounding_ties(alpha_range):
    """Sharp units: Q is flat to rounding over much of the disc, and (alpha >= 1e3) some
    levels fall back to the log domain.  Where the kernel's path parts from NumPy's, the
    candidates must be tied to rounding (checked by ``compare``)."""
    rng = np.random.default_rng(int(alpha_range[0]))
    fallbacks = 0
    for _ in range(5):
        stack = random_stack(rng, 20, m=50, alpha_range=alpha_range)
        compare(stack, DEFAULT, strict=False)
        fallbacks += int(np.sum(run_kernel(*stack, DEFAULT)[1][1]))
    if alpha_range[0] >= 1e3:
        assert fallbacks > 0                        # the log-domain path was exercised


def test_far_states_agree_up_to_rounding_ties():
    """States far from every centre with independent state centres: one unit dominates
    everywhere, Q is flat to rounding, and every exp(c_i) underflows."""
    rng = np.random.default_rng(12)
    for shift in (0.0, 8.0):
        stack = random_stack(rng, 20, m=50, alpha_range=(20.0, 30.0), state_scale=1.0)
        stack[0][:] += shift
        if shift:
            assert np.all(state_exponents(*stack[:3]) < -745)
        compare(stack, DEFAULT, strict=False)
        _, gv, _ = numba_search(*stack)
        assert np.all(np.isfinite(gv))


# -------------------------------------------------------------------------- determinism
@pytest.mark.parametrize("alpha_range", [(1.0, 30.0), (1e2, 1e4)])
def test_results_do_not_depend_on_the_stack(alpha_range):
    rng = np.random.default_rng(21)
    stack = random_stack(rng, 24, m=50, alpha_range=alpha_range)
    sa, sv, sp = numba_search(*stack)
    for k in (0, 5, 23):
        aa, av, ap = numba_search(*(a[k:k + 1] for a in stack))
        assert np.array_equal(aa[0], sa[k]) and np.array_equal(av[0], sv[k])
        for level in range(len(sp)):
            assert np.array_equal(ap[level][0], sp[level][k])
    perm = rng.permutation(24)
    pa, pv, _ = numba_search(*(a[perm] for a in stack))
    assert np.array_equal(pa, sa[perm]) and np.array_equal(pv, sv[perm])


# ----------------------------------------------------------------------------- interface
def test_interface_matches_the_numpy_version():
    rng = np.random.default_rng(1)
    state, centres, alphas, weights = random_stack(rng, 3, m=7)
    a, v, path = nbs.ngnet_mesh_search_numba(state, centres, alphas, weights, DEFAULT)
    assert a.shape == (3, 2) and v.shape == (3,) and a.dtype == v.dtype == np.float64
    ref = ngnet_mesh_search(state, centres, alphas, weights, DEFAULT)
    assert type(ref) is type(nbs.ngnet_mesh_search_numba(state, centres, alphas, weights,
                                                         DEFAULT))
    assert len(path) == len(DEFAULT.radii) + 1 and all(c.shape == (3, 2) for c in path)
    assert np.array_equal(path[0], np.zeros((3, 2))) and np.array_equal(path[-1], a)
    # weights as (P, M, 1), non-contiguous and integer-typed inputs are accepted
    a3, v3, _ = nbs.ngnet_mesh_search_numba(state, np.asfortranarray(centres), alphas,
                                            weights[..., None], DEFAULT)
    assert np.array_equal(a3, a) and np.array_equal(v3, v)
    with pytest.raises(ValueError, match="state_x"):
        nbs.ngnet_mesh_search_numba(state[:, :3], centres, alphas, weights, DEFAULT)
    with pytest.raises(ValueError, match="alphas"):
        nbs.ngnet_mesh_search_numba(state, centres, alphas[:, :3], weights, DEFAULT)



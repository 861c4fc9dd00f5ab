"""Tests of the compiled world step and Q-learning update (chasebook.kernels.world,
chasebook.kernels.update), of the compiled loop of the batched engine and of the backend switch.

* The world step must be *bitwise* the reference :func:`chasebook.task.chase.step_positions` (every
  field of the StepOutcome, on any input, including the wrap-around edge cases): it performs
  only correctly rounded operations in the reference's order and leaves cos, sin and exp to
  NumPy.
* The update must agree with the reference (predict, td_target, blended_target,
  ngnet.sgd_step) to 1e-12 relative, with the same alpha-floor counts, and each network's
  result must not depend on the other networks of the stack.
* The engine's compiled loop must give bitwise the results of the one-trial path under every
  backend setting, and results close to the engine with the NumPy update.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from chasebook.base.backends import step_backend
from chasebook.base.config import ChaseConfig
from chasebook.kernels import jitmath as nmath
from chasebook.kernels import search as nsearch
from chasebook.kernels import update as nupdate
from chasebook.kernels import world as nworld
from chasebook.learner.qlearning import blended_target, init_q_networks, q_learning_step, td_target
from chasebook.learning import engine
from chasebook.learning.engine import train_batch
from chasebook.learning.training import train
from chasebook.model.mesh import Mesh
from chasebook.model.ngnet import predict, sgd_step
from chasebook.task.chase import (observations, step_positions, uniform_disc_from_uniforms,
                                  wrap_position)

CONFIG = ChaseConfig()
L = CONFIG.world_size
CONFIGS = {
    "default": CONFIG,
    "symmetric": CONFIG.replace(case1_symmetric=True),
    "small-world": CONFIG.replace(world_size=3.0, prey_candidates=3),
    "one-candidate": CONFIG.replace(prey_candidates=1, action_noise=0.0),
    "short-moves": CONFIG.replace(max_move=0.5, search_radius=0.45, prey_max_move=0.3,
                                  capture_radius=1.5,
                                  case1_angle=1.0, reward_one_in_zone=-0.15),
}
RTOL = 1e-12
HYP = settings(max_examples=60, deadline=None)
# edge values built, not written as literals: Hypothesis feeds the literals of local modules
# into every strategy, and a subnormal there would reach other modules' tests
EPS = np.finfo(np.float64).eps
SMALLEST_NORMAL = np.finfo(np.float64).tiny
HUGE = np.finfo(np.float64).max / 4
SUBNORMAL = np.nextafter(0.0, 1.0)


# ------------------------------------------------------------------------------- helpers
def random_batch(n, config, seed=0):
    """Positions (clusters near the prey, so that case 1 and captures happen, some far apart,
    some on the edges of the world), actions (zero, tiny, on the rim) and draws."""
    rng = np.random.default_rng(seed)
    world = config.world_size
    k = config.prey_candidates
    prey = rng.random((n, 2)) * world
    near = prey[:, None, :] + uniform_disc_from_uniforms(rng.random((n, 2)), rng.random((n, 2)),
                                                         1.3)
    positions = wrap_position(np.concatenate([prey[:, None, :], near], axis=1), world)
    positions[: n // 5] = rng.random((n // 5, 3, 2)) * world
    edge = slice(n // 5, n // 5 + n // 10)
    positions[edge] = rng.choice([0.0, EPS / 16, world * (1 - EPS), 0.5 * world],
                                 positions[edge].shape)
    actions = uniform_disc_from_uniforms(rng.random((n, 2)), rng.random((n, 2)),
                                         config.max_move)
    rim = actions[5::13]
    actions[5::13] = config.max_move * rim / np.linalg.norm(rim, axis=-1, keepdims=True)
    actions[::7] = 0.0
    actions[3::11] = SMALLEST_NORMAL
    z = rng.standard_normal((n, 2))
    z[::17] = 50.0                                     # radius clipped at max_move
    z[1::17] = -50.0                                   # radius clipped at 0
    u = rng.random((n, 1 + 2 * k))
    return positions, actions, z, u


def assert_outcomes_bitwise(got, want):
    for name in want._fields:
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and a.shape == b.shape, name
        assert np.array_equal(a, b), name


def random_networks(rng, p, m=50, alpha_range=(0.5, 300.0), state_scale=1.5):
    centres = rng.uniform(-1, 1, (p, m, 6))
    alphas = np.exp(rng.uniform(*np.log(alpha_range), (p, m)))
    weights = rng.normal(size=(p, m, 1))
    x = rng.uniform(-1, 1, (p, 6)) * np.array([state_scale] * 4 + [1, 1])
    rewards = rng.choice([-0.2, -0.1, 0.0, 1.0], p)
    next_value = rng.normal(size=p)
    terminated = rng.random(p) < 0.3
    eta = rng.uniform(0.01, 1.0, p)
    return x, rewards, next_value, terminated, eta, centres, alphas, weights


def reference_update(x, rewards, next_value, terminated, eta, centres, alphas, weights, config):
    """The NumPy update of q_learning_step on copies: (q, target, floored, c, a, w)."""
    c, a, w = centres.copy(), alphas.copy(), weights.copy()
    q = predict(x[:, None, :], c, a, w)[:, 0, 0]
    target = td_target(rewards, next_value, terminated, config.beta)
    d = blended_target(q, target, eta)
    _, floored = sgd_step(x, d[:, None], c, a, w, config.rho, alpha_floor=config.alpha_floor,
                          learn_centres=config.learn_centres, learn_alphas=config.learn_alphas)
    return q, target, floored, c, a, w


def assert_close(got, want, rtol=RTOL):
    """Within rtol of the reference, relative to the array's scale (updates can cancel a
    parameter to near zero, where a relative test per element would be meaningless)."""
    scale = np.max(np.abs(want)) if want.size else 0.0
    np.testing.assert_allclose(got, want, rtol=rtol, atol=rtol * scale)


# ------------------------------------------------------------------------- the world step
@pytest.mark.parametrize("name", list(CONFIGS))
def test_compiled_step_is_bitwise_the_reference(name):
    config = CONFIGS[name]
    positions, actions, z, u = random_batch(3000, config, seed=len(name))
    want = step_positions(positions, actions, z, u, config)
    got = nworld.step_positions(positions, actions, z, u, config)
    assert_outcomes_bitwise(got, want)
    # the set-up reaches every case and some captures
    assert set(np.unique(want.case)) == {0, 1, 2, 3}
    assert want.captured.any() and not want.captured.all()


def test_compiled_step_keeps_the_leading_shape():
    positions, actions, z, u = random_batch(6, CONFIG, seed=3)
    for lead in [(), (1,), (2, 3)]:
        n = int(np.prod(lead))
        args = [a[:n].reshape(lead + a.shape[1:]) for a in (positions, actions, z, u)]
        assert_outcomes_bitwise(nworld.step_positions(*args, CONFIG),
                                step_positions(*args, CONFIG))


def test_compiled_step_on_non_contiguous_inputs():
    positions, actions, z, u = random_batch(40, CONFIG, seed=4)
    f = [np.asfortranarray(a) for a in (positions, actions, z, u)]
    assert_outcomes_bitwise(nworld.step_positions(*f, CONFIG),
                            step_positions(positions, actions, z, u, CONFIG))


def test_compiled_step_rejects_mismatched_shapes():
    positions, actions, z, u = random_batch(4, CONFIG)
    with pytest.raises(ValueError, match="shapes"):
        nworld.step_positions(positions, actions[:3], z, u, CONFIG)
    with pytest.raises(ValueError, match="shapes"):
        nworld.step_positions(positions, actions, z, u[:, :5], CONFIG)
    with pytest.raises(ValueError, match="shapes"):
        nworld.step_positions(positions[..., :1], actions, z, u, CONFIG)


coordinate = st.floats(-2 * L, 3 * L, allow_nan=False)


@HYP
@given(arrays(np.float64, (8, 3, 2), elements=coordinate),
       arrays(np.float64, (8, 2, 2), elements=st.floats(-0.7, 0.7)),
       arrays(np.float64, (8, 2), elements=st.floats(-5, 5)),
       arrays(np.float64, (8, 17), elements=st.floats(0.0, 1.0, exclude_max=True)))
def test_compiled_step_bitwise_on_arbitrary_input(positions, actions, z, u):
    assert_outcomes_bitwise(nworld.step_positions(positions, actions, z, u, CONFIG),
                            step_positions(positions, actions, z, u, CONFIG))


def test_compiled_observations_are_bitwise_the_reference():
    positions, _, _, _ = random_batch(500, CONFIG, seed=9)
    edges = np.array([0.0, -0.0, L, -L, 2 * L, EPS / 16, -EPS / 16, -SUBNORMAL, L * (1 - EPS),
                      L * (1 + EPS), -L * (1 - EPS), 0.5 * L, -0.5 * L, HUGE, -HUGE, np.nan,
                      np.inf, -np.inf])
    odd = np.zeros((len(edges), 3, 2))
    odd[:, 0, 0] = edges
    odd[:, 1, 1] = -edges
    odd[:, 2, 0] = 0.5 * edges
    for p in (positions, odd):
        with np.errstate(invalid="ignore"):
            want = observations(p, L).reshape(-1, 4) * CONFIG.input_scale
        got = nworld.observations(p, CONFIG)
        assert np.array_equal(got, want, equal_nan=True)
        assert np.array_equal(np.signbit(got), np.signbit(want))


def test_out_draws_follow_the_stream_contract():
    """The engine draws into buffers (out=); the numbers are those of draw_step_randomness."""
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    z, u = np.empty(2), np.empty(17)
    for _ in range(2000):
        b.standard_normal(out=z)
        b.random(out=u)
        assert np.array_equal(z, a.standard_normal(2)) and np.array_equal(u, a.random(17))


# ---------------------------------------------------------------------------- the update
@pytest.mark.parametrize("regime", ["typical", "wide", "sharp", "far", "flooring"])
@pytest.mark.parametrize("flags", [(True, True), (False, True), (True, False)])
def test_compiled_update_agrees_with_the_reference(regime, flags):
    rng = np.random.default_rng([len(regime), flags[0], flags[1]])
    config = CONFIG.replace(learn_centres=flags[0], learn_alphas=flags[1])
    kwargs = {"typical": {}, "wide": {"alpha_range": (0.011, 2.0)},
              "sharp": {"alpha_range": (1e2, 1e4)}, "far": {"state_scale": 30.0},
              "flooring": {"alpha_range": (0.0101, 0.03)}}[regime]
    if regime == "flooring":
        config = config.replace(rho=50.0)
    for _ in range(20):
        args = random_networks(rng, 9, **kwargs)
        q, target, floored, c, a, w = reference_update(*args, config)
        centres, alphas, weights = (v.copy() for v in args[5:])
        q2, target2, floored2 = nupdate.q_update(*args[:5], centres, alphas, weights, config)
        np.testing.assert_array_equal(floored2, floored)
        assert floored2.dtype == floored.dtype
        for got, want in ((q2, q), (target2, target), (centres, c), (alphas, a),
                          (weights, w)):
            assert_close(got, want)
        if not flags[0]:
            assert np.array_equal(centres, args[5])
        if not flags[1]:
            assert np.array_equal(alphas, args[6]) and not floored2.any()
        if regime == "flooring" and flags[1]:
            assert floored.any()


def test_update_of_a_network_does_not_depend_on_the_stack():
    rng = np.random.default_rng(5)
    args = random_networks(rng, 12)
    stacked = [v.copy() for v in args[5:]]
    out = nupdate.q_update(*args[:5], *stacked, CONFIG)
    for p in range(12):
        one = [v[p:p + 1].copy() for v in args[5:]]
        q, target, floored = nupdate.q_update(*(v[p:p + 1] for v in args[:5]), *one, CONFIG)
        assert q[0] == out[0][p] and target[0] == out[1][p] and floored[0] == out[2][p]
        for a, b in zip(one, stacked):
            assert np.array_equal(a[0], b[p])


def test_engine_update_kernel_equals_q_update_bitwise():
    """The engine's update (x assembled from state and action, accumulators) is the update
    QAgent runs."""
    rng = np.random.default_rng(6)
    b = 5
    x, _, next_value, _, _, centres, alphas, weights = random_networks(rng, 2 * b)
    reward = rng.choice([-0.2, 1.0], b)
    final = rng.random(b) < 0.5
    eta = rng.uniform(0.05, 0.5, b)
    mine = [v.copy() for v in (centres, alphas, weights)]
    td = np.full(b, 0.25)
    hits = np.zeros(b, dtype=np.int64)
    nupdate.engine_update(np.ascontiguousarray(x[:, :4]), np.ascontiguousarray(x[:, 4:]), reward,
                        next_value, final, eta, *mine, nupdate.params(CONFIG), td, hits)
    ref = [v.copy() for v in (centres, alphas, weights)]
    q, target, floored = nupdate.q_update(x, np.repeat(reward, 2), next_value, np.repeat(final, 2),
                                        np.repeat(eta, 2), *ref, CONFIG)
    for a, b_ in zip(mine, ref):
        assert np.array_equal(a, b_)
    abs_td = np.abs(target - q).reshape(b, 2)
    assert np.array_equal(td, (0.25 + abs_td[:, 0]) + abs_td[:, 1])
    assert np.array_equal(hits, floored.reshape(b, 2).sum(axis=1))


def test_q_learning_step_backends_agree_and_update_in_place():
    config = CONFIG.replace(n_units=20)
    mesh = Mesh.from_config(config)
    rng = np.random.default_rng(8)
    centres, alphas, weights = init_q_networks(config, rng, 6)
    weights[:] = rng.normal(size=weights.shape)
    obs, next_obs = rng.uniform(-3.5, 3.5, (2, 6, 4))
    actions = uniform_disc_from_uniforms(rng.random(6), rng.random(6), 1.0)
    rewards = np.full(6, -0.2)
    term = np.array([0, 1, 0, 0, 1, 0], dtype=bool)
    out = {}
    for backend in ("numpy", "numba"):
        params = [v.copy() for v in (centres, alphas, weights)]
        res = q_learning_step(obs, actions, rewards, next_obs, term, 0.3, *params, config,
                              mesh, backend=backend)
        out[backend] = res, params
    (r_np, p_np), (r_nb, p_nb) = out["numpy"], out["numba"]
    for key in ("q", "target", "next_value"):
        assert_close(getattr(r_nb, key), getattr(r_np, key))
    np.testing.assert_array_equal(r_nb.floored, r_np.floored)
    for got, want in zip(p_nb, p_np):
        assert_close(got, want)
    # non-contiguous parameter views are updated in place, with the same numbers
    big = [np.concatenate([v, v], axis=-1) for v in (centres, alphas, weights)]
    views = [v[..., : v.shape[-1] // 2] for v in big]
    assert not views[0].flags.c_contiguous
    q_learning_step(obs, actions, rewards, next_obs, term, 0.3, *views, config, mesh,
                    backend="numba")
    for got, want in zip(views, p_nb):
        assert np.array_equal(got, want)
    with pytest.raises(ValueError, match="backend"):
        q_learning_step(obs, actions, rewards, next_obs, term, 0.3, centres, alphas, weights,
                        config, mesh, backend="fortran")
    # a stack that does not fit is an error under either backend, never a silent fallback
    for backend in ("numpy", "numba"):
        with pytest.raises(ValueError, match="alphas"):
            q_learning_step(obs, actions, rewards, next_obs, term, 0.3, centres, alphas[:, :3],
                            weights, config, mesh, backend=backend)
        with pytest.raises(TypeError, match="float64"):
            q_learning_step(obs, actions, rewards, next_obs, term, 0.3, centres,
                            alphas.astype(np.float32), weights, config, mesh, backend=backend)


# ------------------------------------------------------------------------------ backends
def test_step_backend_switches(monkeypatch):
    monkeypatch.delenv("CHASEBOOK_STEP_BACKEND", raising=False)
    monkeypatch.delenv("CHASEBOOK_SEARCH_BACKEND", raising=False)
    assert step_backend() == "numba"
    monkeypatch.setenv("CHASEBOOK_STEP_BACKEND", "numpy")
    assert step_backend() == "numpy"
    monkeypatch.setenv("CHASEBOOK_STEP_BACKEND", "numba")
    assert step_backend() == "numba"
    monkeypatch.setenv("CHASEBOOK_SEARCH_BACKEND", "numpy")
    with pytest.raises(ValueError, match="needs the numba search"):
        step_backend()
    monkeypatch.delenv("CHASEBOOK_STEP_BACKEND")
    assert step_backend() == "numpy"                   # the all-NumPy path
    monkeypatch.setenv("CHASEBOOK_STEP_BACKEND", "cuda")
    with pytest.raises(ValueError, match="CHASEBOOK_STEP_BACKEND"):
        step_backend()


TINY = ChaseConfig(max_steps=25, n_units=8, snapshot_every=1, world_size=3.0)


@pytest.mark.parametrize("choices", [{}, {"update_action": "executed"},
                                     {"decision_order": "a_then_b", "update_action": "executed"}],
                         ids=["defaults", "executed-action", "b-sees-a"])
@pytest.mark.parametrize("env", [{}, {"CHASEBOOK_STEP_BACKEND": "numpy"},
                                 {"CHASEBOOK_SEARCH_BACKEND": "numpy"}],
                         ids=["numba", "numpy-step", "all-numpy"])
def test_engine_equals_one_trial_path_under_every_backend(env, choices, monkeypatch):
    for key in ("CHASEBOOK_STEP_BACKEND", "CHASEBOOK_SEARCH_BACKEND"):
        monkeypatch.delenv(key, raising=False)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    config = TINY.replace(**choices)
    seeds = [3, 4]
    batched = train_batch(config, seeds, n_episodes=3)
    for r in batched:
        assert r.equal(train(config, r.seed, n_episodes=3))


def test_compiled_loop_runs_the_simultaneous_order_only(monkeypatch):
    """'a_then_b' is not in the compiled loop: the engine runs its NumPy loop for it."""
    assert engine.compiled_loop_supports(TINY)
    assert engine.compiled_loop_supports(TINY.replace(update_action="executed"))
    assert not engine.compiled_loop_supports(TINY.replace(decision_order="a_then_b"))
    ran = []
    monkeypatch.setattr(engine, "_run_compiled", lambda *a: ran.append("compiled"))
    original = engine._run_numpy
    monkeypatch.setattr(engine, "_run_numpy", lambda *a: (ran.append("numpy"), original(*a)))
    train_batch(TINY.replace(decision_order="a_then_b"), [0], n_episodes=1)
    assert ran == ["numpy"]


def test_compiled_loop_compacts_and_matches_one_trial_path(monkeypatch):
    """Trials that finish at different steps leave the packed state one by one."""
    calls = []
    original = engine._Compact.without

    def counting(self, drop, *args):
        calls.append(list(drop))
        return original(self, drop, *args)

    monkeypatch.setattr(engine._Compact, "without", counting)
    seeds = list(range(7))
    batched = train_batch(TINY, seeds, n_episodes=3)
    assert len(calls) >= 2                              # the active set changed several times
    assert sum(len(c) for c in calls) == len(seeds)
    for r in batched:
        assert r.equal(train(TINY, r.seed, n_episodes=3)), r.seed
    assert any(r.captured.any() for r in batched)


def test_compiled_loop_close_to_the_numpy_update(monkeypatch):
    monkeypatch.delenv("CHASEBOOK_STEP_BACKEND", raising=False)
    compiled = train_batch(TINY, [0, 1, 2], n_episodes=3)
    monkeypatch.setenv("CHASEBOOK_STEP_BACKEND", "numpy")
    reference = train_batch(TINY, [0, 1, 2], n_episodes=3)
    for a, b in zip(compiled, reference):
        np.testing.assert_array_equal(a.steps, b.steps)
        np.testing.assert_array_equal(a.captured, b.captured)
        np.testing.assert_array_equal(a.alpha_floor_hits, b.alpha_floor_hits)
        for name in ("returns", "mean_abs_td", "snapshot_centres", "snapshot_alphas",
                     "snapshot_weights"):
            assert_close(getattr(a, name), getattr(b, name), rtol=1e-9)



def test_evaluation_is_the_same_with_either_world_step(monkeypatch):
    from chasebook.learning.evaluation import evaluate_policy

    config = ChaseConfig(max_steps=60, world_size=4.0)
    monkeypatch.delenv("CHASEBOOK_STEP_BACKEND", raising=False)
    compiled = evaluate_policy("heuristic", config, episodes=12, seed=5, record=True)
    monkeypatch.setenv("CHASEBOOK_STEP_BACKEND", "numpy")
    reference = evaluate_policy("heuristic", config, episodes=12, seed=5, record=True)
    assert np.array_equal(compiled.steps, reference.steps)
    assert compiled.captured.any()
    for a, b in zip(compiled.tracks, reference.tracks):
        assert np.array_equal(a, b)


def test_reset_is_initial_positions_and_observations_bitwise():
    from chasebook.task.chase import initial_positions

    config = CONFIG.replace(world_size=3.0)
    b = 50
    raw = np.empty((b, 3, 2))
    want = np.empty((b, 3, 2))
    for k in range(b):
        np.random.default_rng(k).random(out=raw[k])
        want[k] = initial_positions(np.random.default_rng(k), config)
    pos = np.full((b, 3, 2), np.nan)
    state = np.full((2 * b, 4), np.nan)
    rows = np.arange(0, b, 2)
    nworld.reset_trials(rows, raw, nworld.params(config), pos, state)
    assert np.array_equal(pos[rows], want[rows])
    assert np.isnan(pos[1::2]).all()
    want_state = observations(want[rows], config.world_size) * config.input_scale
    assert np.array_equal(state.reshape(b, 2, 4)[rows], want_state)


# ----------------------------------------------------------------- the shared pairwise sum
@pytest.mark.parametrize("n", list(range(0, 300)) + [511, 512, 513, 1000, 1024, 1031, 2049,
                                                     4096 + 17, 20000])
def test_pairwise_sum_is_np_sum(n):
    """The kernels' pairwise sum (chasebook.kernels.jitmath) is bitwise ``np.sum`` of a contiguous
    row, below and beyond NumPy's block of 128 terms."""
    rng = np.random.default_rng(n)
    a = rng.standard_normal(n + 7) * np.exp(rng.uniform(-20, 20, n + 7))
    for lo in (0, 7):
        want = np.sum(a[lo:lo + n])
        got = nmath.pairwise_sum(a, lo, n)
        assert got == want, (n, lo, got, want)

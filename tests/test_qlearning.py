"""Tests of Q-learning with an NGnet Q-function (§2.2, §2.4, eq. 1 and eqs. 5-8 of
Tamakoshi & Ishii (2002)), checked against hand calculations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from chasebook.base.config import ChaseConfig
from chasebook.learner.argmax import mesh_search
from chasebook.learner.qlearning import QAgent, blended_target, init_q_networks, td_target
from chasebook.model.ngnet import NGnet

HYP = settings(max_examples=40, deadline=None)
TINY = ChaseConfig(n_units=10)


def random_agent(seed: int, config: ChaseConfig = TINY) -> QAgent:
    rng = np.random.default_rng(seed)
    agent = QAgent(config, rng=rng)
    agent.net.weights[:] = rng.normal(size=agent.net.weights.shape)   # non-zero Q surface
    return agent


# ------------------------------------------------------------------------- eq. 1 pieces
def test_td_target_terminal_is_the_reward_alone():
    r = np.array([1.0, -0.2, -0.1, 0.0])
    v = np.array([5.0, 2.0, -1.0, 0.3])
    term = np.array([True, False, False, True])
    np.testing.assert_allclose(td_target(r, v, term, 0.9), [1.0, -0.2 + 1.8, -0.1 - 0.9, 0.0],
                               rtol=1e-15)
    assert td_target(-0.2, 3.0, False, 0.5) == pytest.approx(1.3)
    assert td_target(-0.2, 3.0, True, 0.5) == -0.2


@given(q=st.floats(-10, 10), t=st.floats(-10, 10), eta=st.floats(1e-6, 1.0))
@HYP
def test_blended_target_is_the_convex_step_of_eq_1(q, t, eta):
    d = float(blended_target(q, t, eta))
    assert d == pytest.approx((1 - eta) * q + eta * t, rel=1e-12, abs=1e-12)
    assert min(q, t) - 1e-12 <= d <= max(q, t) + 1e-12
    assert float(blended_target(q, t, 1.0)) == pytest.approx(t, abs=1e-14)


# --------------------------------------------------------------- one update by hand
def hand_gaussian(x, mu, alpha):
    """(2 pi)^(-N/2) sigma^-N exp(-|x - mu|^2 / 2 sigma^2) with alpha = sigma^-2, N = 6."""
    sq = sum((a - b) ** 2 for a, b in zip(x, mu))
    return (2 * math.pi) ** -3 * alpha ** 3 * math.exp(-alpha * sq / 2), sq


def test_one_terminal_update_of_a_two_unit_network_by_hand():
    """A capture step (T = r) on a 2-unit network, every number worked out with math.exp."""
    cfg = ChaseConfig(n_units=2, rho=0.1, beta=0.9, alpha_floor=1e-6, state_scale=None)
    mu = [[0.1, -0.2, 0.3, 0.0, 0.2, -0.1], [-0.3, 0.1, 0.0, 0.2, -0.2, 0.3]]
    alpha = [2.0, 3.0]
    w = [0.5, -0.3]
    agent = QAgent(cfg, NGnet(mu, alpha, w))
    obs = [0.7, -0.35, 0.0, 1.05]                 # scaled by 2/7: (0.2, -0.1, 0, 0.3)
    action = [0.25, -0.5]
    reward, eta = 1.0, 0.4

    x = [o * 2 / 7 for o in obs] + action
    (g1, sq1), (g2, sq2) = hand_gaussian(x, mu[0], alpha[0]), hand_gaussian(x, mu[1], alpha[1])
    n1, n2 = g1 / (g1 + g2), g2 / (g1 + g2)
    q = n1 * w[0] + n2 * w[1]
    target = reward                               # terminal: no bootstrap
    d = q + eta * (target - q)                    # (1 - eta) Q + eta T
    err = q - d                                   # y - d
    s = [err * (w[0] - q), err * (w[1] - q)]      # sum_j (y_j - d_j)(w_ij - y_j)
    n_act, sq = [n1, n2], [sq1, sq2]
    new_w = [w[i] - cfg.rho * err * n_act[i] for i in range(2)]                       # eq. 8
    new_mu = [[mu[i][k] - cfg.rho * alpha[i] * (x[k] - mu[i][k]) * n_act[i] * s[i]
               for k in range(6)] for i in range(2)]                                   # eq. 6
    new_alpha = [alpha[i] - cfg.rho * (n_act[i] / 2) * (sq[i] - 6 / alpha[i]) * (-s[i])
                 for i in range(2)]                                                    # eq. 7

    out = agent.update(obs, action, reward, obs, True, eta)
    assert out.q == pytest.approx(q, rel=1e-13)
    assert out.target == target
    assert int(out.floored) == 0
    np.testing.assert_allclose(agent.net.weights[:, 0], new_w, rtol=1e-13)
    np.testing.assert_allclose(agent.net.centres, new_mu, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(agent.net.alphas, new_alpha, rtol=1e-13)
    # and the weight change is -rho (y - d) N_i with d - y = eta (T - Q)
    np.testing.assert_allclose(np.array(new_w) - w,
                               cfg.rho * eta * (target - q) * np.array(n_act), rtol=1e-12)


def test_one_bootstrapped_update_of_a_one_unit_network_by_hand():
    """One unit: N_1 = 1, so Q(s, a) = w for every (s, a), max_a' Q(s', a') = w, and
    T = r + beta w, d = w + eta (T - w); the weight moves by rho eta (T - w) while the centre
    and alpha gradients (proportional to w_1 - y = 0) vanish exactly."""
    cfg = ChaseConfig(n_units=1, rho=0.1, beta=0.9)
    w = 0.7
    agent = QAgent(cfg, NGnet([[0.1, 0.2, -0.3, 0.4, 0.1, -0.2]], [4.0], [w]))
    c0, a0 = agent.net.centres.copy(), agent.net.alphas.copy()
    reward, eta = -0.2, 0.1
    out = agent.update([1.0, 2.0, -1.0, 0.5], [0.3, 0.3], reward, [0.5, -2.0, 3.0, 1.0],
                       False, eta)
    target = reward + 0.9 * w
    assert out.q == w
    assert out.next_value == pytest.approx(w, rel=1e-15)
    assert out.target == pytest.approx(target, rel=1e-15)
    assert agent.net.weights[0, 0] == pytest.approx(w + 0.1 * eta * (target - w), rel=1e-15)
    assert np.array_equal(agent.net.centres, c0) and np.array_equal(agent.net.alphas, a0)


def test_eta_one_replaces_q_by_the_target():
    cfg = ChaseConfig(n_units=1, rho=1.0)
    agent = QAgent(cfg, NGnet([[0.0] * 6], [1.0], [0.3]))
    agent.update(np.zeros(4), np.zeros(2), 1.0, np.zeros(4), True, 1.0)
    # d = T = 1 and rho = 1: one step of eq. 8 with N_1 = 1 lands on the target
    assert agent.net.weights[0, 0] == pytest.approx(1.0, rel=1e-15)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("terminated", [False, True])
def test_update_of_a_random_network_follows_eq_1_and_eq_8(seed, terminated):
    agent = random_agent(seed)
    rng = np.random.default_rng(seed + 100)
    obs, next_obs = rng.uniform(-3.5, 3.5, 4), rng.uniform(-3.5, 3.5, 4)
    action = np.array([0.3, -0.4])
    reward, eta = -0.1, 0.3
    x = np.concatenate([obs * agent.config.input_scale, action])
    n_i = agent.net.activations(x)
    q_before = float(agent.q_values(obs, action[None])[0])
    _, next_best = agent.greedy(next_obs)
    w0 = agent.net.weights[:, 0].copy()

    out = agent.update(obs, action, reward, next_obs, terminated, eta)
    assert out.q == pytest.approx(q_before, rel=1e-13)
    if terminated:
        assert out.target == reward
    else:
        assert out.next_value == next_best          # the same §3.3 search, bitwise
        assert out.target == pytest.approx(reward + agent.config.beta * next_best, rel=1e-14)
    d = out.q + eta * (out.target - out.q)
    np.testing.assert_allclose(agent.net.weights[:, 0] - w0,
                               -agent.config.rho * (out.q - d) * n_i, rtol=1e-9, atol=1e-15)


def test_update_moves_q_toward_the_target():
    agent = random_agent(3)
    obs, action = np.array([1.0, 0.5, -2.0, 0.0]), np.array([0.2, 0.1])
    q0 = float(agent.q_values(obs, action[None])[0])
    out = agent.update(obs, action, 1.0, obs, True, 0.5)
    q1 = float(agent.q_values(obs, action[None])[0])
    assert abs(q1 - out.target) < abs(q0 - out.target)


# ------------------------------------------------------------------------- greedy action
@HYP
@given(seed=st.integers(0, 10_000),
       obs=arrays(np.float64, (4,), elements=st.floats(-3.5, 3.5)))
def test_greedy_action_is_in_the_unit_disc(seed, obs):
    agent = random_agent(seed)
    action, value = agent.greedy(obs)
    assert action.shape == (2,)
    assert np.linalg.norm(action) <= 1.0
    assert np.isfinite(value)
    assert value == pytest.approx(float(agent.q_values(obs, action[None])[0]), rel=1e-9)


def test_greedy_respects_a_smaller_max_move():
    cfg = ChaseConfig(n_units=10, max_move=0.5, search_radius=0.45)
    for seed in range(10):
        agent = random_agent(seed, cfg)
        action, _ = agent.greedy(np.random.default_rng(seed).uniform(-3.5, 3.5, 4))
        assert np.linalg.norm(action) <= 0.5


@pytest.mark.parametrize("seed", range(3))
def test_greedy_is_the_mesh_search_of_q_values(seed):
    """The fast path (scaled state, factorised search) equals §3.3's search on Q(s, .)."""
    agent = random_agent(seed)
    obs = np.random.default_rng(seed).uniform(-3.5, 3.5, 4)
    action, value = agent.greedy(obs)
    ref = mesh_search(lambda a: agent.q_values(obs, a), agent.mesh)
    assert np.array_equal(action, ref.action)
    assert value == pytest.approx(float(ref.value), rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_search_is_greedy_with_the_path_of_the_generic_search(seed):
    """QAgent.search: the action and value of greedy, and the circle centres and evaluation
    count of mesh_search on Q(s, .); with another mesh it searches the same Q."""
    agent = random_agent(seed)
    obs = np.random.default_rng(seed).uniform(-3.5, 3.5, 4)
    found = agent.search(obs)
    action, value = agent.greedy(obs)
    assert np.array_equal(found.action, action) and float(found.value) == value
    ref = mesh_search(lambda a: agent.q_values(obs, a), agent.mesh)
    assert len(found.path) == len(ref.path)
    for got, want in zip(found.path, ref.path):
        assert np.array_equal(got, want)
    assert found.evaluations == ref.evaluations
    from chasebook.model.mesh import Mesh

    fine = Mesh(points=21, radii=(0.95, 0.2, 0.05, 0.01, 0.002))
    ref_fine = mesh_search(lambda a: agent.q_values(obs, a), fine)
    assert np.array_equal(agent.search(obs, fine).action, ref_fine.action)


def test_q_over_disc_is_q_values_inside_and_nan_outside():
    agent = random_agent(4)
    obs = np.array([0.5, -1.0, 2.0, 0.3])
    disc = agent.q_over_disc(obs, resolution=15)
    assert disc.grid.shape == (15,) and disc.q.shape == (15, 15)
    xx, yy = np.meshgrid(disc.grid, disc.grid, indexing="ij")
    inside = xx ** 2 + yy ** 2 <= agent.config.max_move ** 2
    assert np.isnan(disc.q[~inside]).all() and not np.isnan(disc.q[inside]).any()
    np.testing.assert_array_equal(
        disc.q[inside], agent.q_values(obs, np.stack([xx[inside], yy[inside]], axis=-1)))
    with pytest.raises(ValueError, match="resolution"):
        agent.q_over_disc(obs, resolution=1)


# --------------------------------------------------------------------- initial networks
def test_init_q_networks_follow_the_documented_distribution():
    cfg = ChaseConfig(n_units=200, init_sigma=0.4, init_weight=-0.5)
    c, a, w = init_q_networks(cfg, np.random.default_rng(0), 3)
    assert c.shape == (3, 200, 6) and a.shape == (3, 200) and w.shape == (3, 200, 1)
    assert np.all(np.abs(c[..., :4]) <= 1.0)
    assert np.all(np.linalg.norm(c[..., 4:], axis=-1) <= 1.0)
    np.testing.assert_allclose(a, 0.4 ** -2)
    assert np.all(w == -0.5)
    # drawn in order: the first network does not depend on how many follow
    c1, _, _ = init_q_networks(cfg, np.random.default_rng(0), 1)
    assert np.array_equal(c1[0], c[0])
    assert not np.array_equal(c[0], c[1])


def test_copy_is_independent():
    agent = random_agent(0)
    clone = agent.copy()
    agent.update(np.zeros(4), np.zeros(2), 1.0, np.zeros(4), True, 0.5)
    assert not np.array_equal(agent.net.weights, clone.net.weights)


# ------------------------------------------------------------------------------ errors
def test_agent_construction_errors():
    with pytest.raises(ValueError, match="rng"):
        QAgent(TINY)
    with pytest.raises(ValueError, match="6 inputs"):
        QAgent(TINY, NGnet(np.zeros((3, 5)), np.ones(3), np.zeros(3)))
    with pytest.raises(ValueError, match="6 inputs"):
        QAgent(TINY, NGnet(np.zeros((3, 6)), np.ones(3), np.zeros((3, 2))))


GOOD = dict(obs=np.zeros(4), action=np.zeros(2), reward=0.0, next_obs=np.zeros(4),
            terminated=False, eta=0.1)


@pytest.mark.parametrize("changes, match", [
    (dict(obs=np.zeros(3)), "obs"), (dict(obs=np.zeros((2, 4))), "obs"),
    (dict(obs=np.array([0.0, np.nan, 0.0, 0.0])), "obs"),
    (dict(next_obs=np.zeros(5)), "next_obs"),
    (dict(next_obs=np.array([np.inf, 0, 0, 0])), "next_obs"),
    (dict(action=np.zeros(3)), "action"), (dict(action=np.array([np.nan, 0.0])), "action"),
    (dict(reward=float("nan")), "reward"), (dict(reward=float("inf")), "reward"),
    (dict(eta=1.5), "eta"), (dict(eta=-0.1), "eta"),
    (dict(eta=float("nan")), "eta"),
])
def test_update_rejects_bad_inputs(changes, match):
    agent = random_agent(0)
    before = agent.net.state_dict()
    with pytest.raises(ValueError, match=match):
        agent.update(**{**GOOD, **changes})
    after = agent.net.state_dict()
    assert all(np.array_equal(before[k], after[k]) for k in before)    # nothing was changed


def test_greedy_and_q_values_reject_bad_inputs():
    agent = random_agent(0)
    for bad in (np.zeros(3), np.zeros((1, 4)), np.array([np.nan, 0, 0, 0])):
        with pytest.raises(ValueError, match="obs"):
            agent.greedy(bad)
    with pytest.raises(ValueError, match="actions"):
        agent.q_values(np.zeros(4), np.zeros(2))
    with pytest.raises(ValueError, match="actions"):
        agent.q_values(np.zeros(4), np.zeros((3, 3)))


def test_an_annealed_eta_that_underflowed_to_zero_leaves_the_network_unchanged():
    """eta_t = eta * gamma**t reaches 0.0 in float64 for a small gamma (or many episodes);
    the update is then a zero step, not an error (the batched engine does the same)."""
    cfg = ChaseConfig(n_units=4, gamma=1e-300)
    assert cfg.learning_rate(2) == 0.0
    agent = QAgent(cfg, rng=np.random.default_rng(0))
    before = agent.net.state_dict()
    agent.update(np.zeros(4), np.array([0.1, 0.0]), -0.2, np.ones(4), False, eta=0.0)
    for key, value in agent.net.state_dict().items():
        assert np.array_equal(value, before[key]), key

"""Tests of the random and heuristic baseline chasers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from chasebook.base.config import ChaseConfig
from chasebook.task.baselines import (HEURISTIC_NEAR, PARALLEL_AGENTS, heuristic_policy,
                                      random_policy)
from chasebook.task.chase import AGENTS, CASE_1, distances, observations, reward_case, vector_norm
from chasebook.task.env import ChaseEnv

CONFIG = ChaseConfig()
L = CONFIG.world_size


def pos(prey, a, b) -> np.ndarray:
    return np.array([prey, a, b], dtype=np.float64)


def as_dict(obs: np.ndarray) -> dict[str, np.ndarray]:
    return {agent: obs[i] for i, agent in enumerate(AGENTS)}


def test_random_actions_lie_in_the_disc_and_fill_it():
    obs = np.zeros((5000, 2, 4))
    actions = random_policy(obs, np.random.default_rng(0), CONFIG)
    assert actions.shape == (5000, 2, 2)
    r = vector_norm(actions)
    assert np.all(r <= CONFIG.max_move + 1e-12)
    assert np.mean(r) == pytest.approx(2 / 3, abs=0.01)             # E|a| = 2/3 in a unit disc
    assert np.all(np.abs(actions.mean(axis=0)) < 0.03)
    small = random_policy(obs[:10], np.random.default_rng(0),
                          CONFIG.replace(max_move=0.5, search_radius=0.45))
    assert np.all(vector_norm(small) <= 0.5 + 1e-12)


def test_random_policy_single_draw_contract():
    env = ChaseEnv(seed=0)
    obs, _ = env.reset()
    actions = random_policy(obs, np.random.default_rng(4), CONFIG)
    assert set(actions) == set(AGENTS) and all(a.shape == (2,) for a in actions.values())
    u = np.random.default_rng(4).random((2, 2))                      # one call per step
    for i, agent in enumerate(AGENTS):
        r, t = math.sqrt(u[i, 0]), 2 * math.pi * u[i, 1]
        np.testing.assert_allclose(actions[agent], [r * math.cos(t), r * math.sin(t)],
                                   atol=1e-15)
    env.step(actions)                                               # valid for the env


def test_heuristic_moves_to_both_sides_of_the_prey():
    # prey at the centre, A 0.8 west, B 0.5 north: both targets are within one move
    p = pos([3.5, 3.5], [2.7, 3.5], [3.5, 4.0])
    actions = heuristic_policy(observations(p, L), CONFIG)
    np.testing.assert_allclose(p[1] + actions[0], [3.5 - HEURISTIC_NEAR, 3.5], atol=1e-12)
    np.testing.assert_allclose(p[2] + actions[1], [3.5 + HEURISTIC_NEAR, 3.5], atol=1e-12)
    arrived = p.copy()
    arrived[1:] += actions
    assert reward_case(arrived, CONFIG) == CASE_1
    d_pa, d_pb, d_ab = distances(arrived, L)
    assert (d_pa, d_pb, d_ab) == pytest.approx((0.3, 0.3, 0.6))
    # on target: no move
    np.testing.assert_allclose(heuristic_policy(observations(arrived, L), CONFIG), 0,
                               atol=1e-12)


def test_heuristic_moves_at_most_max_move_and_works_across_the_edge():
    # A at x = 5.5 is 1.7 west of the prey across the edge (5.3 the other way): it heads east,
    # its move clipped to max_move; B at x = 6.8, between A and the prey, goes through to the
    # far side, x = 0.2 + 0.3 = 0.5, a move of +0.7 across the edge
    p = pos([0.2, 3.5], [5.5, 3.5], [6.8, 3.5])
    actions = heuristic_policy(observations(p, L), CONFIG)
    np.testing.assert_allclose(actions[0], [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(actions[1], [0.7, 0.0], atol=1e-12)
    batch = observations(np.random.default_rng(1).random((500, 3, 2)) * L, L)
    assert np.all(vector_norm(heuristic_policy(batch, CONFIG)) <= CONFIG.max_move + 1e-12)


def test_policies_accept_dicts_and_batches_alike():
    positions = np.random.default_rng(2).random((40, 3, 2)) * L
    obs = observations(positions, L)
    batched = heuristic_policy(obs, CONFIG)
    for i in range(len(obs)):
        single = heuristic_policy(as_dict(obs[i]), CONFIG)
        assert np.array_equal(np.stack([single[a] for a in AGENTS]), batched[i])
    with pytest.raises(ValueError):
        heuristic_policy(np.zeros((2, 3)), CONFIG)
    with pytest.raises(ValueError):
        random_policy({"chaser_A": np.zeros(4)}, np.random.default_rng(0), CONFIG)


def test_heuristic_uses_only_each_chasers_own_observation():
    obs = observations(pos([3.5, 3.5], [2.7, 3.5], [3.5, 4.0]), L)
    base = heuristic_policy(obs, CONFIG)
    tampered = obs.copy()
    tampered[0, 2:] = [9.9, 9.9]                                    # A's view of B: unused
    assert np.array_equal(heuristic_policy(tampered, CONFIG)[0], base[0])
    tampered = obs.copy()
    tampered[0, :2] += 0.1                                          # A's view: B ignores it
    assert np.array_equal(heuristic_policy(tampered, CONFIG)[1], base[1])


def _steps_to_capture(policy, n_episodes, config, seed0):
    env = ChaseEnv(config)
    steps = []
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=seed0 + episode)
        while not env.done:
            obs, _, _, _, infos = env.step(policy(obs))
        steps.append(env.steps)                                     # a truncation counts max_steps
    return np.array(steps)


@pytest.mark.slow
def test_heuristic_beats_random():
    """Mean steps to capture over 30 seeded episodes with max_steps = 200."""
    config = CONFIG.replace(max_steps=200)
    rng = np.random.default_rng(5)
    heuristic = _steps_to_capture(lambda o: heuristic_policy(o, config), 30, config, 1000)
    random = _steps_to_capture(lambda o: random_policy(o, rng, config), 30, config, 1000)
    assert heuristic.mean() < 0.5 * random.mean()
    assert np.all(heuristic < 200)                                  # the heuristic always captures
    assert heuristic.mean() < 20


def test_policies_take_the_pettingzoo_names_and_answer_in_them():
    """The PettingZoo view's observations dict (chaser_0 = A, chaser_1 = B) gives the same
    actions, keyed the same way; the random policy makes the same draws."""
    positions = np.random.default_rng(5).random((20, 3, 2)) * L
    for obs in observations(positions, L):
        package = heuristic_policy(as_dict(obs), CONFIG)
        parallel = heuristic_policy({"chaser_0": obs[0], "chaser_1": obs[1]}, CONFIG)
        assert list(parallel) == list(PARALLEL_AGENTS) == ["chaser_0", "chaser_1"]
        for name, agent in zip(PARALLEL_AGENTS, AGENTS):
            assert np.array_equal(parallel[name], package[agent])
        drawn = random_policy({"chaser_1": obs[1], "chaser_0": obs[0]},
                              np.random.default_rng(1), CONFIG)
        expected = random_policy(as_dict(obs), np.random.default_rng(1), CONFIG)
        for name, agent in zip(PARALLEL_AGENTS, AGENTS):
            assert np.array_equal(drawn[name], expected[agent])


def test_a_dict_must_name_one_pair_of_chasers():
    with pytest.raises(ValueError, match=r"chaser_A.*chaser_B.*chaser_0.*chaser_1"):
        heuristic_policy({"chaser_0": np.zeros(4)}, CONFIG)
    with pytest.raises(ValueError, match="ambiguous"):
        heuristic_policy({name: np.zeros(4) for name in AGENTS + PARALLEL_AGENTS}, CONFIG)
    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        heuristic_policy({"chaser_0": np.zeros(3), "chaser_1": np.zeros(3)}, CONFIG)


def test_the_pettingzoo_view_uses_these_names():
    pytest.importorskip("pettingzoo")
    from chasebook.envs.pettingzoo_env import AGENT_NAMES

    assert AGENT_NAMES is PARALLEL_AGENTS

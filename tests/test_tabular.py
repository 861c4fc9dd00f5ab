"""Tests of chasebook.learner.tabular: eq. (1) by hand, the grid rules on hand-built positions,
determinism, learning on a small budget, the table-size count, and input validation."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chasebook.learner.tabular import (ACTIONS, MOVES, GridPursuit, TabularConfig, TabularQ,
                                       continuous_table_size, evaluate_policy, greedy_episode,
                                       q_update, state_index, train_tabular)

STAY, N, S, E, W = range(5)


def _placed(env: GridPursuit, hunter_a, hunter_b, prey, seed=0) -> GridPursuit:
    """Start an episode with the three agents on given cells."""
    env.reset(seed=seed, options={"positions": [hunter_a, hunter_b, prey]})
    return env


# ---------------------------------------------------------------------------- eq. (1)
def test_q_update_matches_hand_calculation():
    table = np.zeros((3, 5))
    table[0, 2] = 0.5
    table[1] = [0.2, -1.0, 0.8, 0.0, 0.0]
    # (1 - 0.1) * 0.5 + 0.1 * (-0.1 + 0.9 * 0.8) = 0.45 + 0.062
    assert q_update(table, 0, 2, -0.1, 1, False, 0.1, 0.9) == pytest.approx(0.512, abs=1e-12)


def test_q_update_terminal_uses_reward_alone():
    table = np.zeros((3, 5))
    table[0, 2] = 0.5
    table[1] = 100.0  # must be ignored at a terminal step
    # (1 - 0.1) * 0.5 + 0.1 * 1.0
    assert q_update(table, 0, 2, 1.0, 1, True, 0.1, 0.9) == pytest.approx(0.55, abs=1e-12)
    table[1] = -100.0
    assert q_update(table, 0, 2, 1.0, 1, True, 0.1, 0.9) == pytest.approx(0.55, abs=1e-12)


def test_q_update_is_pure_and_eta_limits():
    rng = np.random.default_rng(1)
    table = rng.normal(size=(4, 5))
    before = table.copy()
    assert q_update(table, 2, 3, 0.3, 1, False, 0.0, 0.9) == table[2, 3]  # eta = 0: no change
    target = 0.3 + 0.9 * table[1].max()
    assert q_update(table, 2, 3, 0.3, 1, False, 1.0, 0.9) == pytest.approx(target)
    np.testing.assert_array_equal(table, before)


@settings(max_examples=200, deadline=None)
@given(old=st.floats(-10, 10), r=st.floats(-1, 1), eta=st.floats(0, 1), beta=st.floats(0, 1),
       nxt=st.lists(st.floats(-10, 10), min_size=5, max_size=5), done=st.booleans())
def test_q_update_is_a_convex_step_towards_the_target(old, r, eta, beta, nxt, done):
    table = np.zeros((2, 5))
    table[0, 1] = old
    table[1] = nxt
    target = r if done else r + beta * max(nxt)
    new = q_update(table, 0, 1, r, 1, done, eta, beta)
    assert min(old, target) - 1e-9 <= new <= max(old, target) + 1e-9
    assert new == pytest.approx((1 - eta) * old + eta * target, abs=1e-9)


def test_tabular_q_update_writes_entry_and_counts_visit():
    learner = TabularQ(3, 5, rng=0)
    learner.table[1] = [0.0, 0.0, 0.0, 0.4, 0.0]
    value = learner.update(0, 2, -0.1, 1, False, 0.5, 0.9)
    assert value == pytest.approx(0.5 * (-0.1 + 0.9 * 0.4))
    assert learner.table[0, 2] == value
    assert learner.visits[0, 2] == 1 and learner.visits.sum() == 1


def test_greedy_breaks_ties_at_random_and_otherwise_takes_the_max():
    learner = TabularQ(2, 5, rng=0)
    assert {learner.greedy(0) for _ in range(200)} == set(range(5))
    learner.table[1, 3] = 0.1
    assert all(learner.act(1, epsilon=0.0) == 3 for _ in range(50))
    assert {learner.act(1, epsilon=1.0) for _ in range(200)} == set(range(5))


# ---------------------------------------------------------------------------- the grid
def test_reset_is_seeded_distinct_and_not_a_capture():
    env = GridPursuit(5)
    for seed in range(50):
        obs, info = env.reset(seed=seed)
        obs2, info2 = GridPursuit(5).reset(seed=seed)
        np.testing.assert_array_equal(info["positions"], info2["positions"])
        np.testing.assert_array_equal(obs, obs2)
        assert len({tuple(p) for p in info["positions"]}) == 3
        assert not env.captured


def test_step_api_and_observations_are_minimal_image_offsets():
    env = GridPursuit(5)
    obs, _ = env.reset(options={"positions": [(0, 0), (4, 4), (1, 3)]})
    # A at (0,0): prey at (+1, -2), B at (-1, -1); B at (4,4): prey at (+2, -1), A at (+1, +1)
    np.testing.assert_array_equal(obs, [[1, -2, -1, -1], [2, -1, 1, 1]])
    assert env.state_indices() == (state_index(obs[0], 5), state_index(obs[1], 5))
    obs, rewards, terminated, truncated, info = env.step([STAY, STAY])
    assert obs.shape == (2, 4) and rewards.shape == (2,)
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    assert info["t"] == 1 and info["positions"].shape == (3, 2)


def test_state_index_numbers_every_observation_once():
    n = 5
    offsets = range(-(n // 2), n // 2 + 1)
    indices = {state_index(o, n) for o in itertools.product(offsets, repeat=4)}
    assert indices == set(range(n ** 4))


def test_moves_wrap_around_and_are_blocked_by_occupied_cells():
    assert ACTIONS == ("stay", "N", "S", "E", "W")
    np.testing.assert_array_equal(MOVES[N], [0, 1])
    # the prey moves first, but from (0, 2) it cannot reach A's targets (0, 4) and (0, 0) of the
    # two wrapping moves below in one move, nor B's cell
    env = _placed(GridPursuit(5), (4, 4), (2, 2), (0, 2))
    _, _, _, _, info = env.step([E, STAY])
    assert info["positions"][0].tolist() == [0, 4]  # wrapped east
    env = _placed(GridPursuit(5), (0, 4), (2, 2), (0, 2))
    _, _, _, _, info = env.step([N, STAY])
    assert info["positions"][0].tolist() == [0, 0]  # wrapped north
    # A's move north is into the prey's cell: blocked where the prey stayed there, else free
    outcomes = set()
    for seed in range(60):
        env = _placed(GridPursuit(5), (0, 1), (2, 2), (0, 2), seed=seed)
        _, _, _, _, info = env.step([N, STAY])
        prey_stayed = info["positions"][2].tolist() == [0, 2]
        assert info["positions"][0].tolist() == ([0, 1] if prey_stayed else [0, 2])
        outcomes.add(prey_stayed)
    assert outcomes == {True, False}


@pytest.mark.parametrize("hunter_a, hunter_b, opposite, adjacent", [
    ((1, 2), (3, 2), True, True),     # west and east of the prey at (2, 2)
    ((2, 3), (2, 1), True, True),     # north and south
    ((1, 2), (2, 3), False, True),    # west and north: adjacent, not opposite
    ((1, 2), (0, 2), False, False),   # B two cells away
    ((1, 1), (3, 3), False, False),   # diagonal neighbours are not in the 4-neighbourhood
    ((4, 0), (1, 0), True, True),     # prey at (0, 0) in the wrapped corner
])
def test_capture_rules_on_hand_built_positions(hunter_a, hunter_b, opposite, adjacent):
    prey = (0, 0) if hunter_a == (4, 0) else (2, 2)
    assert _placed(GridPursuit(5, capture="opposite"), hunter_a, hunter_b, prey).captured \
        is opposite
    assert _placed(GridPursuit(5, capture="adjacent"), hunter_a, hunter_b, prey).captured \
        is adjacent


def test_rewards_terminal_and_truncation():
    cfg = TabularConfig(max_steps=3)
    env = cfg.make_env()
    # diagonal neighbours are never on opposite sides of one cell: standing still, no capture
    env.reset(seed=0, options={"positions": [[0, 0], [1, 1], [3, 3]]})
    seen = []
    for _ in range(3):
        _, rewards, terminated, truncated, info = env.step([STAY, STAY])
        seen.append((float(rewards[0]), terminated, truncated))
        if terminated:
            break
    assert seen[-1] == (-0.1, False, True)
    assert [s[2] for s in seen] == [False, False, True]
    with pytest.raises(RuntimeError):
        env.step([STAY, STAY])


def test_a_capturing_round_pays_the_capture_reward():
    # the prey at (2, 2), A west of it, B north of the east cell.  The prey moves first; if it
    # stays, B's move south closes the trap A-prey-B.  Try seeds until the prey stays.
    for seed in range(200):
        env = _placed(GridPursuit(5), (1, 2), (3, 3), (2, 2), seed=seed)
        _, rewards, terminated, truncated, info = env.step([STAY, S])
        if info["positions"][2].tolist() == [2, 2]:
            assert terminated and not truncated and info["captured"]
            np.testing.assert_array_equal(rewards, [1.0, 1.0])
            return
    pytest.fail("the random prey never stayed in 200 seeds")


def test_evasive_prey_never_approaches_a_hunter():
    env = GridPursuit(5, prey="evasive")
    for seed in range(300):
        _, info = env.reset(seed=seed)
        start = info["positions"].tolist()
        before = [env.distance(start[2], h) for h in start[:2]]
        _, _, terminated, _, info = env.step([STAY, STAY])     # only the prey moves
        moved = info["positions"].tolist()
        assert moved[:2] == start[:2]
        after = [env.distance(moved[2], h) for h in moved[:2]]
        assert all(a >= b for a, b in zip(after, before))
        assert len({tuple(p) for p in moved}) == 3


def test_reset_options_are_checked():
    env = GridPursuit(5)
    with pytest.raises(ValueError, match="distinct"):
        env.reset(options={"positions": [(0, 0), (0, 0), (1, 1)]})
    with pytest.raises(ValueError, match="range"):
        env.reset(options={"positions": [(0, 0), (5, 0), (1, 1)]})
    with pytest.raises(ValueError, match="integers"):
        env.reset(options={"positions": [(0, 0.5), (2, 0), (1, 1)]})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"cells": []})
    with pytest.raises(TypeError, match="options"):
        env.reset(options=[(0, 0)])


# ---------------------------------------------------------------------------- training
def test_training_is_deterministic_by_seed():
    a = train_tabular(seed=3, n_episodes=60)
    b = train_tabular(seed=3, n_episodes=60)
    c = train_tabular(seed=4, n_episodes=60)
    np.testing.assert_array_equal(a.steps, b.steps)
    np.testing.assert_array_equal(a.tables, b.tables)
    assert not np.array_equal(a.steps, c.steps)
    e1 = evaluate_policy(a.tables, seed=5, n_episodes=20)
    np.testing.assert_array_equal(e1, evaluate_policy(a.tables, seed=5, n_episodes=20))
    t1, t2 = greedy_episode(a.tables, seed=2), greedy_episode(a.tables, seed=2)
    np.testing.assert_array_equal(t1.positions, t2.positions)


def test_result_shapes_and_table_size():
    res = train_tabular(seed=0, n_episodes=20)
    assert res.table_size == 5 ** 4 * 5 == TabularConfig().table_size
    assert res.tables.shape == res.visits.shape == (2, 625, 5)
    assert res.steps.shape == res.captured.shape == (20,)
    assert res.visits.sum() == 2 * res.steps.sum()  # one update per hunter per round
    assert 0 < res.visited_fraction <= 1


def test_hunters_learn_to_capture_on_a_small_budget():
    res = train_tabular(seed=0, n_episodes=1500)
    first, last = res.head_tail_means(0.1)
    assert last < 0.35 * first, (first, last)  # observed about 0.2
    assert res.captured[-150:].all()
    random_steps = evaluate_policy(None, seed=1, n_episodes=100).mean()
    greedy_steps = evaluate_policy(res.tables, seed=1, n_episodes=100).mean()
    assert greedy_steps < 0.2 * random_steps, (greedy_steps, random_steps)


def test_greedy_episode_trace_is_consistent():
    res = train_tabular(seed=0, n_episodes=800)
    trace = greedy_episode(res.tables, seed=11)
    assert trace.positions.shape == (trace.steps + 1, 3, 2)
    assert trace.actions.shape == (trace.steps, 2)
    assert trace.captured
    env = GridPursuit(5)
    env.reset(options={"positions": trace.positions[-1]})
    assert env.captured


# ---------------------------------------------------------------------------- table sizes
def test_continuous_table_at_unit_cells_is_the_7x7_grid():
    size = continuous_table_size(1.0)
    assert (size.bins_per_axis, size.n_states, size.n_actions) == (7, 7 ** 4, 5)
    assert size.n_entries == TabularConfig(size=7).table_size == 12005
    assert size.bytes_float64 == 8 * 12005


def test_continuous_table_counts_by_hand():
    half = continuous_table_size(0.5)
    assert half.bins_per_axis == 14
    assert half.n_actions == 13  # i^2 + j^2 <= 4: 1 + 4 + 4 + 4
    tenth = continuous_table_size(0.1)
    assert tenth.bins_per_axis == 70  # not 71: 7 / 0.1 is 70.00000000000001 in floats
    assert tenth.n_actions == 317  # lattice points in a disc of radius 10
    assert tenth.n_entries == 70 ** 4 * 317
    sizes = [continuous_table_size(h).n_entries for h in (1.0, 0.5, 0.25, 0.1, 0.05)]
    assert sizes == sorted(sizes)
    assert math.isclose(continuous_table_size(0.01).n_actions / 1e4, math.pi, rel_tol=1e-3)


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, name, error", [
    (dict(size=2), "size", ValueError),
    (dict(size=5.0), "size", TypeError),
    (dict(capture="both"), "capture", ValueError),
    (dict(prey="smart"), "prey", ValueError),
    (dict(max_steps=0), "max_steps", ValueError),
    (dict(eta=1.5), "eta", ValueError),
    (dict(beta=-0.1), "beta", ValueError),
    (dict(epsilon=2), "epsilon", ValueError),
    (dict(eta_decay=0.0), "eta_decay", ValueError),
    (dict(step_reward=float("nan")), "step_reward", ValueError),
    (dict(initial_q="0"), "initial_q", TypeError),
])
def test_config_rejects_bad_values_naming_the_field(kwargs, name, error):
    with pytest.raises(error, match=name):
        TabularConfig(**kwargs)


def test_functions_reject_bad_input_naming_the_argument():
    table = np.zeros((3, 5))
    with pytest.raises(ValueError, match="eta"):
        q_update(table, 0, 0, 0.0, 1, False, 1.2, 0.9)
    with pytest.raises(ValueError, match="beta"):
        q_update(table, 0, 0, 0.0, 1, False, 0.1, 1.5)
    with pytest.raises(ValueError, match="table"):
        q_update(np.zeros(5), 0, 0, 0.0, 1, False, 0.1, 0.9)
    with pytest.raises(ValueError, match="size"):
        GridPursuit(1)
    with pytest.raises(ValueError, match="capture"):
        GridPursuit(5, capture="x")
    with pytest.raises(ValueError, match="seed"):
        GridPursuit(5).reset(seed=-1)
    env = GridPursuit(5)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions"):
        env.step([0])
    with pytest.raises(ValueError, match="actions"):
        env.step([0, 5])
    with pytest.raises(ValueError, match="n_episodes"):
        train_tabular(n_episodes=0)
    with pytest.raises(TypeError, match="seed"):
        train_tabular(seed=None, n_episodes=1)
    with pytest.raises(TypeError, match="config"):
        train_tabular({"size": 5}, n_episodes=1)
    with pytest.raises(ValueError, match="tables"):
        evaluate_policy(np.zeros((2, 10, 5)))
    with pytest.raises(ValueError, match="n_states"):
        TabularQ(0)
    with pytest.raises(ValueError, match="epsilon"):
        TabularQ(4, epsilon=-1)
    with pytest.raises(ValueError, match="cell_size"):
        continuous_table_size(0.0)
    with pytest.raises(ValueError, match="cell_size"):
        continuous_table_size(8.0)
    with pytest.raises(ValueError, match="world_size"):
        continuous_table_size(0.5, world_size=-1)
    with pytest.raises(ValueError, match="fraction"):
        train_tabular(n_episodes=2).head_tail_means(0.0)

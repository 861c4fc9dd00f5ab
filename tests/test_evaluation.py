"""Tests of evaluation without learning (:mod:`chasebook.learning.evaluation`): learned greedy
chasers and the random / heuristic baselines on shared, seeded episodes."""

from __future__ import annotations

import numpy as np
import pytest

from chasebook.base.config import ChaseConfig
from chasebook.learner.qlearning import QAgent, init_q_networks
from chasebook.learning.evaluation import (EvalResult, episode_generators, evaluate,
                                           evaluate_policy, run_episodes)
from chasebook.learning.training import trial_generators
from chasebook.model.ngnet import NGnet
from chasebook.task.chase import AGENTS, initial_positions
from chasebook.task.env import ChaseEnv

CFG = ChaseConfig(max_steps=20, n_units=10)


@pytest.fixture(scope="module")
def agents():
    """Two chasers with random (non-flat) Q-functions."""
    rng = np.random.default_rng(0)
    c, a, w = init_q_networks(CFG, rng, 2)
    w = rng.normal(size=w.shape)
    return tuple(QAgent(CFG, NGnet(c[k], a[k], w[k])) for k in range(2))


# ------------------------------------------------------------------ shared seeded episodes
def test_every_policy_starts_from_the_same_positions(agents):
    n, seed = 6, 11
    learned = evaluate(agents, episodes=n, seed=seed, record=True)
    rand = evaluate_policy("random", CFG, episodes=n, seed=seed, record=True)
    heur = evaluate_policy("heuristic", CFG, episodes=n, seed=seed, record=True)
    starts = [initial_positions(rng, CFG) for rng in episode_generators(seed, n)]
    for k in range(n):
        for res in (learned, rand, heur):
            assert np.array_equal(res.tracks[k][0], starts[k])
    # the episodes themselves differ from one another
    assert not np.array_equal(starts[0], starts[1])
    # the policies do behave differently after the start
    assert not np.array_equal(rand.tracks[0][1], heur.tracks[0][1])


def test_evaluation_episodes_are_not_training_episodes():
    env_rng, _ = trial_generators(5)
    train_start = initial_positions(env_rng, CFG)
    eval_start = initial_positions(episode_generators(5, 1)[0], CFG)
    assert not np.array_equal(train_start, eval_start)


def test_evaluation_is_deterministic(agents):
    a = evaluate(agents, episodes=4, seed=3, record=True)
    b = evaluate(agents, episodes=4, seed=3, record=True)
    assert np.array_equal(a.steps, b.steps) and np.array_equal(a.captured, b.captured)
    assert all(np.array_equal(x, y) for x, y in zip(a.tracks, b.tracks))
    r1 = evaluate_policy("random", CFG, episodes=4, seed=3, record=True)
    r2 = evaluate_policy("random", CFG, episodes=4, seed=3, record=True)
    assert all(np.array_equal(x, y) for x, y in zip(r1.tracks, r2.tracks))
    other = evaluate_policy("random", CFG, episodes=4, seed=4, record=True)
    assert not np.array_equal(other.tracks[0][0], r1.tracks[0][0])


def test_batched_learned_evaluation_equals_the_environment_step_by_step(agents):
    """The batched greedy evaluation is the same game as ChaseEnv driven by QAgent.greedy
    one episode at a time (bitwise: the same draws, the same search)."""
    n, seed = 3, 21
    batched = evaluate(agents, episodes=n, seed=seed, record=True)
    for k, rng in enumerate(episode_generators(seed, n)):
        env = ChaseEnv(CFG)
        env.np_random = rng
        obs, _ = env.reset()
        track = [env.positions]
        captured = False
        while not env.done:
            actions = {name: agent.greedy(obs[name])[0] for name, agent in zip(AGENTS, agents)}
            obs, _, terms, _, _ = env.step(actions)
            track.append(env.positions)
            captured = terms[AGENTS[0]]
        assert np.array_equal(np.array(track), batched.tracks[k])
        assert batched.steps[k] == env.steps and batched.captured[k] == captured


# ------------------------------------------------------------------------- baselines
def test_heuristic_captures_far_faster_than_random():
    cfg = ChaseConfig(max_steps=100)
    rand = evaluate_policy("random", cfg, episodes=30)
    heur = evaluate_policy("heuristic", cfg, episodes=30)
    assert heur.capture_rate >= 0.9
    assert heur.capture_rate > rand.capture_rate
    assert heur.mean_steps * 4 < rand.mean_steps
    assert heur.median_steps < 20


def test_result_fields_are_consistent(agents):
    res = evaluate_policy("heuristic", CFG, episodes=8, seed=1, record=True)
    assert isinstance(res, EvalResult) and res.policy == "heuristic"
    assert res.max_steps == CFG.max_steps
    assert np.all((res.steps >= 1) & (res.steps <= CFG.max_steps))
    assert np.all(res.steps[~res.captured] == CFG.max_steps)
    for steps, track in zip(res.steps, res.tracks):
        assert track.shape == (steps + 1, 3, 2)
        assert np.all((track >= 0) & (track < CFG.world_size))
    summary = res.summary()
    assert summary["episodes"] == 8
    assert summary["mean_steps"] == pytest.approx(res.steps.mean())
    assert summary["median_steps"] == pytest.approx(np.median(res.steps))
    assert summary["capture_rate"] == pytest.approx(res.captured.mean())
    learned = evaluate(agents, episodes=2, seed=1, config=CFG.replace(max_steps=5))
    assert learned.max_steps == 5 and np.all(learned.steps <= 5)
    assert not hasattr(learned, "tracks")


# ---------------------------------------------------------------------------- errors
@pytest.mark.parametrize("name", ["greedy", "Random", "", "learned"])
def test_unknown_policy_name(name):
    with pytest.raises(ValueError, match="'random' or 'heuristic'"):
        evaluate_policy(name, CFG, episodes=1)


def test_bad_arguments(agents):
    with pytest.raises(ValueError, match="two agents"):
        evaluate(agents[:1], episodes=1)
    with pytest.raises(ValueError, match="episodes"):
        evaluate(agents, episodes=0)
    with pytest.raises(ValueError, match="seed"):
        evaluate_policy("random", CFG, episodes=1, seed=-1)
    with pytest.raises(TypeError, match="seed"):
        episode_generators(True, 1)


def test_run_episodes_rejects_invalid_actions():
    rngs = episode_generators(0, 2)
    with pytest.raises(ValueError, match="max_move"):
        run_episodes(CFG, lambda obs, idx: np.full((len(idx), 2, 2), 0.9), rngs)
    with pytest.raises(ValueError, match="max_move"):
        run_episodes(CFG, lambda obs, idx: np.full((len(idx), 2, 2), np.nan), rngs)
    with pytest.raises(ValueError, match="shape"):
        run_episodes(CFG, lambda obs, idx: np.zeros((len(idx), 2)), rngs)


def test_b_sees_a_in_evaluation_asks_the_policy_again_after_a_s_move():
    """Under decision_order 'a_then_b' each step calls the policy twice: A's action from the
    first call, B's from the observations after A's move (its view of the prey unchanged)."""
    from chasebook.learning.evaluation import episode_generators, run_episodes
    from chasebook.task.baselines import heuristic_policy

    config = ChaseConfig(max_steps=15, decision_order="a_then_b")
    seen = []

    def act(obs, idx):
        seen.append(obs.copy())
        return heuristic_policy(obs, config)

    steps, captured, tracks = run_episodes(config, act, episode_generators(0, 3), record=True)
    assert len(seen) == 2 * int(steps.max())
    first, second = seen[0], seen[1]
    assert np.array_equal(first[:, 1, :2], second[:, 1, :2])
    assert not np.array_equal(first[:, 1, 2:], second[:, 1, 2:])
    together = run_episodes(config.replace(decision_order="simultaneous"), act,
                            episode_generators(0, 3), record=True)[2]
    # the same start, then B's moves differ: it reacted to where A went
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(tracks, together))
    assert not all(np.array_equal(a, b) for a, b in zip(tracks, together))


# ------------------------------------------------------------------ one loop, two purposes
@pytest.mark.parametrize("order", ["simultaneous", "a_then_b"])
def test_evaluation_and_the_numpy_engine_step_through_the_same_rollout(order, monkeypatch):
    """Evaluation and the engine's NumPy loop run one episode loop
    (:func:`chasebook.learner.rollout.run_rollouts`): one ``rollout_step`` per step of the
    batch, learning switched on in one, off in the other."""
    from chasebook.learner import rollout
    from chasebook.learning.engine import train_batch
    from chasebook.learning.training import train

    monkeypatch.setenv("CHASEBOOK_STEP_BACKEND", "numpy")
    calls = []
    original = rollout.rollout_step

    def counting(config, positions, rngs, rows, decide, step=None):
        calls.append(len(rows))
        return original(config, positions, rngs, rows, decide, step)

    monkeypatch.setattr(rollout, "rollout_step", counting)
    config = CFG.replace(decision_order=order)
    heur = evaluate_policy("heuristic", config, episodes=5, seed=4)
    assert len(calls) == heur.steps.max() and sum(calls) == heur.steps.sum()
    calls.clear()
    trained = train_batch(config, [6], n_episodes=3)[0]
    assert len(calls) == trained.steps.sum() and set(calls) == {1}
    monkeypatch.undo()
    assert trained.equal(train(config, 6, n_episodes=3))

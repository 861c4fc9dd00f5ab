"""Tests of the training loop (§2.4, §3.4 of Tamakoshi & Ishii (2002)): the one-trial path
:func:`chasebook.learning.training.train` and the batched engine
:func:`chasebook.learning.engine.train_batch`."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from chasebook.base.config import ChaseConfig
from chasebook.learner.qlearning import init_q_networks
from chasebook.learning.engine import train_batch, train_many
from chasebook.learning.training import (TrainResult, snapshot_schedule, train, trial_generators,
                                         windowed_mean)

TINY = ChaseConfig(max_steps=30, n_units=10, snapshot_every=1)
# a 2.5 x 2.5 world: captures happen within a few episodes, so episodes end at different steps
# in different trials and the engine's per-trial resets and masking are exercised
CAPTURING = TINY.replace(world_size=2.5)
SEEDS = [0, 1, 2]
EPISODES = 2
VARIANTS = {"no-anneal": TINY.replace(anneal=False),
            "no-bootstrap-at-cap": TINY.replace(bootstrap_truncated=False),
            "capturing": CAPTURING,
            # open choice 14: Q trained at the noisy move made; open choice 6: B sees A's move
            "executed-action": TINY.replace(update_action="executed"),
            "b-sees-a": TINY.replace(decision_order="a_then_b"),
            "b-sees-a-capturing": CAPTURING.replace(decision_order="a_then_b"),
            "b-sees-a-executed-no-bootstrap": CAPTURING.replace(
                decision_order="a_then_b", update_action="executed",
                bootstrap_truncated=False)}


@pytest.fixture(scope="module")
def tiny_results():
    return {s: train(TINY, s, n_episodes=EPISODES) for s in SEEDS}


@pytest.fixture(scope="module")
def variant_results():
    """The one-trial path for every variant and seed, computed once."""
    return {name: [train(cfg, s, n_episodes=EPISODES) for s in SEEDS]
            for name, cfg in VARIANTS.items()}


# ------------------------------------------------------------------------- determinism
def test_same_seed_same_result(tiny_results):
    again = train(TINY, 0, n_episodes=EPISODES)
    assert again.equal(tiny_results[0])
    assert again.wall_time > 0


def test_different_seeds_differ(tiny_results):
    assert not tiny_results[0].equal(tiny_results[1])
    assert not tiny_results[1].equal(tiny_results[2])
    # not only the seed field: the networks themselves differ
    assert not np.array_equal(tiny_results[0].snapshot_centres, tiny_results[1].snapshot_centres)


def test_equal_detects_any_changed_array(tiny_results):
    r = tiny_results[0]
    for name in ("steps", "eta", "snapshot_weights"):
        arr = getattr(r, name).copy()
        arr.flat[-1] = arr.flat[-1] + 1
        assert not r.equal(dataclasses.replace(r, **{name: arr}))
    assert r.equal(dataclasses.replace(r, wall_time=123.0))       # wall time is not identity


# ------------------------------------------------------------------ engine == one-trial path
@pytest.mark.parametrize("name", list(VARIANTS))
def test_train_batch_equals_train_bitwise(name, variant_results):
    config = VARIANTS[name]
    batched = train_batch(config, SEEDS, n_episodes=EPISODES)
    singles = variant_results[name]
    assert [r.seed for r in batched] == SEEDS
    for b, s in zip(batched, singles):
        assert b.equal(s), f"seed {s.seed}"
    if name == "no-anneal":
        assert all(np.all(r.eta == config.eta) for r in singles)
    if name in ("capturing", "b-sees-a-capturing"):
        steps = np.array([r.steps for r in singles])
        assert np.any([r.captured for r in singles]), "set-up should produce captures"
        assert len(np.unique(steps)) > 1, "episodes should end at different steps"


def test_train_batch_equals_train_bitwise_default_variant(tiny_results):
    batched = train_batch(TINY, SEEDS, n_episodes=EPISODES)
    for b in batched:
        assert b.equal(tiny_results[b.seed])


def test_variants_change_the_result(tiny_results, variant_results):
    """The flags have an effect (so the equality tests above compare different code paths)."""
    no_anneal = variant_results["no-anneal"][0]
    no_boot = variant_results["no-bootstrap-at-cap"][0]
    assert not no_anneal.equal(dataclasses.replace(tiny_results[0], config=no_anneal.config))
    assert not np.array_equal(no_boot.snapshot_weights, tiny_results[0].snapshot_weights)
    for name in ("executed-action", "b-sees-a"):
        other = variant_results[name][0]
        assert not np.array_equal(other.snapshot_weights, tiny_results[0].snapshot_weights), name


def test_executed_action_without_noise_is_the_chosen_action():
    """With no radial noise the move made is the action chosen (up to rounding of |a| a/|a|),
    so training at it gives the chosen-action result to rounding."""
    quiet = TINY.replace(action_noise=0.0)
    chosen = train(quiet, 0, n_episodes=EPISODES)
    executed = train(quiet.replace(update_action="executed"), 0, n_episodes=EPISODES)
    np.testing.assert_array_equal(chosen.steps, executed.steps)
    np.testing.assert_allclose(executed.snapshot_weights, chosen.snapshot_weights,
                               rtol=1e-9, atol=1e-12)


def test_b_sees_a_updates_each_chaser_once_per_step():
    """B's update waits for its next decision, but every step still trains both chasers once:
    the per-episode mean |T - Q| is over 2 x steps updates, and the last one is made at the
    episode's end (the networks after training differ from those before)."""
    config = CAPTURING.replace(decision_order="a_then_b")
    result = train(config, 1, n_episodes=3)
    assert np.all(np.isfinite(result.mean_abs_td)) and np.all(result.mean_abs_td > 0)
    assert not np.array_equal(result.snapshot_weights[0, 1], result.snapshot_weights[-1, 1])
    assert result.captured.any()


def test_batch_order_and_subsets_do_not_matter(tiny_results):
    """A trial's result does not depend on which other trials share the batch."""
    (alone,) = train_batch(TINY, [2], n_episodes=EPISODES)
    assert alone.equal(tiny_results[2])
    reordered = train_batch(TINY, [2, 0], n_episodes=EPISODES)
    assert reordered[0].equal(tiny_results[2]) and reordered[1].equal(tiny_results[0])


def test_two_workers_give_the_same_results_as_one():
    one = train_batch(CAPTURING, SEEDS, n_episodes=1, workers=1)
    two = train_batch(CAPTURING, SEEDS, n_episodes=1, workers=2)
    assert [r.seed for r in two] == SEEDS
    assert all(a.equal(b) for a, b in zip(one, two))


def test_train_many_runs_each_job_like_train(tiny_results):
    other = TINY.replace(gamma=0.5)
    out = train_many([(TINY, [0]), (other, [1])], n_episodes=EPISODES, workers=1)
    assert len(out) == 2
    assert out[0][0].equal(tiny_results[0])
    assert out[1][0].equal(train(other, 1, n_episodes=EPISODES))


# ----------------------------------------------------------------- snapshots and annealing
def test_snapshots_follow_the_schedule_and_start_from_the_initial_networks(tiny_results):
    r = tiny_results[1]
    np.testing.assert_array_equal(r.snapshot_episodes, [0, 1, 2])
    assert r.snapshot_centres.shape == (3, 2, TINY.n_units, 6)
    assert r.snapshot_alphas.shape == (3, 2, TINY.n_units)
    assert r.snapshot_weights.shape == (3, 2, TINY.n_units, 1)
    _, init_rng = trial_generators(1)
    c, a, w = init_q_networks(TINY, init_rng, 2)
    assert np.array_equal(r.snapshot_centres[0], c)
    assert np.array_equal(r.snapshot_alphas[0], a)
    assert np.array_equal(r.snapshot_weights[0], w)
    # every snapshot after the first differs from the one before (the networks learn)
    for k in range(1, 3):
        assert not np.array_equal(r.snapshot_weights[k], r.snapshot_weights[k - 1])
    final_a, final_b = r.agents()
    assert np.array_equal(final_a.net.centres, r.snapshot_centres[-1, 0])
    assert np.array_equal(final_b.net.weights, r.snapshot_weights[-1, 1])
    first_a, _ = r.agents(0)
    assert np.array_equal(first_a.net.centres, c[0])


def test_snapshot_k_is_the_state_after_k_episodes(tiny_results):
    """A shorter run is a prefix of a longer one: snapshot 1 of a 2-episode run equals the
    final networks of a 1-episode run with the same seed."""
    short = train(TINY, 0, n_episodes=1)
    full = tiny_results[0]
    assert np.array_equal(short.snapshot_centres[-1], full.snapshot_centres[1])
    assert np.array_equal(short.snapshot_weights[-1], full.snapshot_weights[1])
    np.testing.assert_array_equal(short.steps, full.steps[:1])


def test_sparser_snapshot_schedule_keeps_the_end(tiny_results):
    cfg = TINY.replace(snapshot_every=5)
    r = train(cfg, 0, n_episodes=EPISODES)
    np.testing.assert_array_equal(r.snapshot_episodes, [0, 2])     # 0, then the end
    full = tiny_results[0]                       # snapshot_every=1 has every episode
    for k, e in enumerate([0, 2]):
        assert np.array_equal(r.snapshot_centres[k], full.snapshot_centres[e])
        assert np.array_equal(r.snapshot_weights[k], full.snapshot_weights[e])
    (b,) = train_batch(cfg, [0], n_episodes=EPISODES)
    assert b.equal(r)


@pytest.mark.parametrize("every, n, expected", [(2, 5, [0, 2, 4, 5]), (2, 4, [0, 2, 4]),
                                                (1, 3, [0, 1, 2, 3]), (10, 1, [0, 1])])
def test_snapshot_schedule(every, n, expected):
    assert snapshot_schedule(TINY.replace(snapshot_every=every), n) == expected


def test_eta_per_episode_follows_the_annealing():
    cfg = TINY.replace(gamma=0.5, eta=0.2, max_steps=10)
    r = train(cfg, 0, n_episodes=3)
    np.testing.assert_array_equal(r.eta, [0.2, 0.1, 0.05])        # eta_t = gamma eta_{t-1}
    (b,) = train_batch(cfg, [0], n_episodes=3)
    np.testing.assert_array_equal(b.eta, r.eta)
    assert b.equal(r)


def test_per_episode_records_are_consistent(variant_results):
    for r in variant_results["capturing"]:
        assert r.steps.dtype.kind == "i" and r.captured.dtype == bool
        assert np.all((r.steps >= 1) & (r.steps <= CAPTURING.max_steps))
        assert np.all(r.steps[~r.captured] == CAPTURING.max_steps)   # uncaptured = capped
        # rewards per step are in {-0.2, -0.1, 0} and 1 at a capture
        lower = -0.2 * r.steps
        upper = np.where(r.captured, CAPTURING.reward_capture, 0.0)
        assert np.all(r.returns >= lower - 1e-12) and np.all(r.returns <= upper + 1e-12)
        assert np.all(np.isfinite(r.mean_abs_td)) and np.all(r.mean_abs_td > 0)
        assert np.all(r.alpha_floor_hits >= 0)
        assert r.n_episodes == EPISODES


# -------------------------------------------------------------------------------- smoke
def test_smoke_default_config_one_episode():
    """The default configuration (M = 50, 9-point mesh, 4 levels) through the real code path,
    one episode capped at 20 steps, in both implementations."""
    cfg = ChaseConfig(max_steps=20)
    r = train(cfg, 0, n_episodes=1)
    assert r.steps.shape == (1,) and 1 <= r.steps[0] <= 20
    assert r.eta[0] == cfg.eta
    assert r.snapshot_centres.shape == (2, 2, 50, 6)
    assert not np.array_equal(r.snapshot_weights[0], r.snapshot_weights[1])   # it learned
    assert np.all(np.isfinite(r.snapshot_centres)) and np.all(r.snapshot_alphas > 0)
    (b,) = train_batch(cfg, [0], n_episodes=1)
    assert b.equal(r)


# ------------------------------------------------------------------------------ windows
def test_windowed_mean_of_fig_3():
    values = np.arange(1, 26)                  # 25 episodes: two full windows of ten
    np.testing.assert_allclose(windowed_mean(values, 10), [5.5, 15.5])
    np.testing.assert_allclose(windowed_mean(np.stack([values, 2 * values]), 5)[1],
                               [6, 16, 26, 36, 46])
    assert windowed_mean(values[:5], 10).shape == (0,)
    for bad, error in ((0, ValueError), (-1, ValueError), (2.5, TypeError)):
        with pytest.raises(error, match="window"):
            windowed_mean(values, bad)


# ------------------------------------------------------------------------------- errors
@pytest.mark.parametrize("n_episodes, error", [(0, ValueError), (-1, ValueError),
                                               (2.5, TypeError), ("3", TypeError)])
def test_bad_n_episodes_raise(n_episodes, error):
    with pytest.raises(error, match="n_episodes"):
        train(TINY, 0, n_episodes=n_episodes)
    with pytest.raises(error, match="n_episodes"):
        train_batch(TINY, [0], n_episodes=n_episodes)


@pytest.mark.parametrize("seed, error", [(-1, ValueError), (1.5, TypeError), (True, TypeError),
                                         ("0", TypeError), (None, TypeError)])
def test_bad_seeds_raise(seed, error):
    with pytest.raises(error, match="seed"):
        train(TINY, seed, n_episodes=1)
    with pytest.raises(error, match="seed"):
        train_batch(TINY, [0, seed], n_episodes=1)


def test_bad_batch_arguments_raise():
    with pytest.raises(ValueError, match="empty"):
        train_batch(TINY, [], n_episodes=1)
    with pytest.raises(ValueError, match="workers"):
        train_batch(TINY, [0], n_episodes=1, workers=0)


def test_train_result_is_the_public_type(tiny_results):
    assert all(isinstance(r, TrainResult) for r in tiny_results.values())

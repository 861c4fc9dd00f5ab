"""chasebook.study.cooperation: the angle A-prey-B on hand-placed positions, the independent
pursuers, the episode measures on a hand-made track, and a small run of the whole comparison
on two committed trials (its reuse of the package's evaluation, determinism, bad input)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from chasebook import ChaseConfig, QAgent, evaluate, evaluate_policy, load_agents
from chasebook.study import cooperation as co
from chasebook.study.annealing import committed_agent_paths

L = 7.0
CFG = ChaseConfig.headline()
EPISODES = 6
"""episodes per unit of the small run"""


def positions(prey, a, b):
    return np.array([prey, a, b], dtype=float)


@pytest.fixture(scope="module")
def paths():
    return committed_agent_paths("headline")[:2]


@pytest.fixture(scope="module")
def small(paths):
    return co.cooperation_tables(paths, episodes=EPISODES, n_boot=200)


# ------------------------------------------------------------------------------------ angle
@pytest.mark.parametrize("prey, a, b, expected", [
    ((3.5, 3.5), (2.0, 3.5), (5.0, 3.5), 180.0),        # opposite sides
    ((3.5, 3.5), (2.0, 3.5), (1.0, 3.5), 0.0),          # same side, B behind A
    ((3.5, 3.5), (4.5, 3.5), (3.5, 5.5), 90.0),         # at a right angle
    ((3.5, 3.5), (4.5, 4.5), (2.5, 2.5), 180.0),        # opposite on a diagonal
    # across the seam: A at +0.3 through x = 0, B at -0.4; raw differences say 'same side'
    ((6.9, 3.5), (0.2, 3.5), (6.5, 3.5), 180.0),
    # across the seam on the same side: A at -0.3, B at -0.6 (both through x = 0)
    ((0.1, 0.1), (6.8, 0.1), (6.5, 0.1), 0.0),
    # across both seams: A at (+0.2, +0.2) through the corner, B at (-0.5, -0.5)
    ((6.9, 6.9), (0.1, 0.1), (6.4, 6.4), 180.0),
])
def test_angle_of_hand_placed_positions(prey, a, b, expected):
    assert co.chaser_angle(positions(prey, a, b), L) == pytest.approx(expected, abs=1e-9)


def test_angle_is_batched_symmetric_and_undefined_on_the_prey():
    batch = np.stack([positions((1, 1), (2, 1), (1, 3)), positions((1, 1), (0, 1), (2, 1))])
    assert co.chaser_angle(batch, L) == pytest.approx([90.0, 180.0])
    swapped = batch[:, [0, 2, 1]]
    assert np.array_equal(co.chaser_angle(swapped, L), co.chaser_angle(batch, L))
    assert math.isnan(co.chaser_angle(positions((1, 1), (1, 1), (2, 2)), L))


def test_pursuit_moves_at_the_prey_at_full_speed_and_ignores_the_partner():
    obs = np.array([[3.0, 4.0, 9.0, 9.0],       # A: prey 5 away -> full move toward it
                    [0.3, -0.4, 1.0, 2.0]])     # B: prey 0.5 away -> onto the prey
    act = co.pursuit_policy(obs, CFG)
    assert act == pytest.approx(np.array([[0.6, 0.8], [0.3, -0.4]]))
    other = obs.copy()
    other[:, 2:] = [[-1.0, 0.5], [3.0, -3.0]]
    assert np.array_equal(co.pursuit_policy(other, CFG), act)
    assert np.array_equal(co.pursuit_policy(np.zeros((4, 2, 4)), CFG), np.zeros((4, 2, 2)))


def test_episode_measures_of_a_hand_made_track():
    prey = (3.5, 3.5)
    track = np.array([
        positions(prey, (0.5, 3.5), (6.5, 3.5)),   # start (drawn, not counted): 180
        positions(prey, (1.5, 3.5), (3.5, 6.0)),   # both outside: 90; A at exactly 2: not near
        positions(prey, (2.0, 3.5), (5.0, 3.5)),   # both outside: 180; both within 2: near
        positions(prey, (3.0, 3.5), (5.0, 3.5)),   # A in the zone: not an approach position
        positions(prey, (2.5, 3.5), (3.5, 2.0)),   # both outside (A at exactly 1): 90
        positions(prey, (3.0, 3.5), (4.0, 3.5)),   # both in the zone: the capture
    ])
    m = co.episode_measures(track, 5, CFG, approach_steps=5)
    assert m["approach_angle"] == pytest.approx((90 + 180 + 90) / 3)
    assert m["approach_positions"] == 3
    assert m["time_to_surround"] == 5 - 2
    last_two = co.episode_measures(track, 5, CFG, approach_steps=2)
    assert last_two["approach_angle"] == pytest.approx((180 + 90) / 2)
    never = co.episode_measures(track[:2], 1, CFG)
    assert math.isnan(never["time_to_surround"]) and never["approach_positions"] == 1


# ------------------------------------------------------------------------- the small run
def test_the_run_reuses_the_package_evaluation(paths, small):
    """Unit 0 plays the package's usual evaluation episodes, learned and heuristic alike."""
    ep = small.episodes
    agents, _ = load_agents(paths[0])
    learned = evaluate(agents, EPISODES, co.EVAL_SEED)
    heuristic = evaluate_policy("heuristic", CFG, EPISODES, co.EVAL_SEED)
    for kind, result in (("learned", learned), ("heuristic", heuristic)):
        unit0 = ep[(ep["kind"] == kind) & (ep["unit"] == 0)]
        assert unit0["steps"].tolist() == result.steps.tolist()
        assert unit0["captured"].tolist() == result.captured.tolist()
    assert sorted(set(ep["episode"])) == list(range(2 * EPISODES))


def test_baselines_give_the_expected_kinds_of_values(small):
    ep, units, summary, comp = small
    assert list(units["kind"].unique()) == list(co.KINDS)
    assert units["trial_seed"].tolist()[:2] == [0, 1]
    assert units["trial_seed"].iloc[2:].isna().all()
    assert ep["approach_positions"].between(0, co.APPROACH_STEPS).all()
    angles = ep["approach_angle"].dropna()
    assert angles.between(0, 180).all()
    assert ep["time_to_surround"].dropna().ge(1).all()
    assert (ep["time_to_surround"].dropna() <= ep.loc[ep["time_to_surround"].notna(),
                                                      "steps"]).all()
    for kind in co.KINDS[1:]:
        # both baselines close in at once: nearly every episode captured, and within a few
        # steps once both chasers are near the prey
        of_kind = ep[ep["kind"] == kind]
        assert of_kind["captured"].mean() >= 0.9
        assert of_kind["time_to_surround"].mean() < 10
    assert len(summary) == 3 * 4
    assert (summary["low"] <= summary["mean"]).all() and (summary["mean"] <= summary["high"]).all()
    assert comp["comparison"].tolist() == ["learned - independent pursuers",
                                           "learned - heuristic"] * 2
    assert comp["primary"].tolist() == [True, True, False, False]
    assert (comp["p_holm"] >= comp["p"]).all() and comp["p_holm"].le(1).all()
    assert (comp["low"] <= comp["mean"]).all() and (comp["mean"] <= comp["high"]).all()
    for verdict, comparison in zip(comp["verdict"], comp["comparison"]):
        other = comparison.split(" - ")[1]
        assert verdict in (f"more coordinated than {other}", f"less coordinated than {other}",
                           f"no clear difference from {other}")


def test_welch_verdict_directions():
    """A shorter time to surround is more coordinated; a wider angle too."""
    assert co._verdict(0.01, -3.0, "time_to_surround", "x", 0.05) == "more coordinated than x"
    assert co._verdict(0.01, -3.0, "approach_angle", "x", 0.05) == "less coordinated than x"
    assert co._verdict(0.2, 3.0, "approach_angle", "x", 0.05) == "no clear difference from x"
    r = co._welch(np.array([1.0, 2.0, 3.0]), np.array([1.0, 1.0, 1.0]), 0.95)
    assert r["mean"] == pytest.approx(1.0) and r["df"] == pytest.approx(2.0)
    assert r["low"] < 1.0 < r["high"] and 0 < r["p"] < 1


def test_same_seed_same_tables_other_seed_other_episodes(paths, small):
    again = co.cooperation_tables(paths, episodes=EPISODES, n_boot=200)
    for a, b in zip(small, again):
        pd.testing.assert_frame_equal(a, b)
    other = co.cooperation_tables(paths, episodes=EPISODES, seed=7, n_boot=200)
    assert not other.episodes["steps"].equals(small.episodes["steps"])


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, match, error", [
    ({"episodes": 0}, "episodes", ValueError),
    ({"episodes": 2.5}, "episodes", TypeError),
    ({"seed": -1}, "seed", ValueError),
    ({"interval_seed": "a"}, "interval_seed", TypeError),
    ({"approach_steps": 0}, "approach_steps", ValueError),
    ({"level": 1.5}, "level", ValueError),
    ({"level": True}, "level", TypeError),
    ({"n_boot": 1}, "n_boot", ValueError),
])
def test_bad_arguments_raise(paths, kwargs, match, error):
    with pytest.raises(error, match=match):
        co.cooperation_tables(paths, **kwargs)


def test_bad_trials_raise(paths):
    agents, _ = load_agents(paths[0])
    with pytest.raises(ValueError, match="at least two"):
        co.cooperation_tables(paths[:1])
    with pytest.raises(TypeError, match="trials must be"):
        co.cooperation_tables(str(paths[0]))
    with pytest.raises(ValueError, match=r"trials\[1\]"):
        co.cooperation_tables([agents, 3])
    other = tuple(QAgent(CFG.replace(max_steps=50), a.net) for a in agents)
    with pytest.raises(ValueError, match="same configuration"):
        co.cooperation_tables([agents, other])


def test_bad_geometry_inputs_raise():
    with pytest.raises(ValueError, match="positions"):
        co.chaser_angle(np.zeros((2, 2)), L)
    with pytest.raises(ValueError, match="world_size"):
        co.chaser_angle(np.zeros((3, 2)), 0.0)
    with pytest.raises(ValueError, match="observations"):
        co.pursuit_policy(np.zeros((2, 2)), CFG)
    with pytest.raises(TypeError, match="config"):
        co.pursuit_policy(np.zeros((2, 4)), None)
    with pytest.raises(ValueError, match="track"):
        co.episode_measures(np.zeros((3, 3, 2)), 5, CFG)
    with pytest.raises(ValueError, match="steps"):
        co.episode_measures(np.zeros((1, 3, 2)), 0, CFG)

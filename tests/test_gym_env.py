"""The single-agent Gymnasium view of the chase: Gymnasium's env checker, the partner policies,
the random streams and the out-of-disc options (optional extra ``chasebook[pettingzoo]``)."""

from __future__ import annotations

import warnings

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

gymnasium = pytest.importorskip("gymnasium", reason="needs the pettingzoo extra: "
                                "pip install chasebook[pettingzoo]")

import matplotlib.pyplot as plt  # noqa: E402
from gymnasium.spaces.utils import flatdim, flatten_space  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

from chasebook.baselines import heuristic_policy  # noqa: E402
from chasebook.chase import ChaseEnv  # noqa: E402
from chasebook.config import ChaseConfig  # noqa: E402
from chasebook.pettingzoo_env import Disc  # noqa: E402
from chasebook.qlearning import QAgent  # noqa: E402
from chasebook.gym_env import ENV_ID, ChaseSingleAgentEnv  # noqa: E402

SHORT = ChaseConfig(max_steps=60)


@pytest.fixture
def no_pause(monkeypatch):
    pauses = []
    monkeypatch.setattr(plt, "pause", lambda interval: pauses.append(interval))
    return pauses


@pytest.mark.parametrize("kwargs", [
    dict(out_of_disc="project"),
    dict(action_space="disc"),
    dict(learner="B", partner="random", out_of_disc="project"),
])
def test_check_env_passes_with_every_render_mode(kwargs, no_pause):
    # made through the registry so that check_env also builds it in every render mode
    env = gymnasium.make(ENV_ID, config=SHORT, **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not [str(w.message) for w in caught if "WARN" in str(w.message)
                and "render" in str(w.message)]
    assert no_pause                                     # the "human" mode was exercised
    env.close()


@pytest.mark.filterwarnings("ignore:.*environment not having a spec")
def test_check_env_on_a_directly_built_env():
    check_env(ChaseSingleAgentEnv(SHORT, out_of_disc="project", render_mode="rgb_array"),
              skip_render_check=False)


@pytest.mark.parametrize("action_space", ["box", "disc"])
def test_spaces_flatten(action_space):
    env = ChaseSingleAgentEnv(SHORT, action_space=action_space)
    for space in (env.observation_space, env.action_space):
        assert flatten_space(space).shape == (flatdim(space),)
    assert isinstance(env.action_space, Disc if action_space == "disc" else
                      gymnasium.spaces.Box)


@pytest.mark.parametrize("learner", ["A", "B"])
def test_heuristic_learner_and_partner_replay_the_package_environment(learner):
    env = ChaseSingleAgentEnv(SHORT, learner=learner, partner="heuristic")
    reference = ChaseEnv(SHORT, seed=5)
    me = "chaser_A" if learner == "A" else "chaser_B"
    obs, info = env.reset(seed=5)
    ref_obs, _ = reference.reset(seed=5)
    np.testing.assert_array_equal(obs, ref_obs[me])
    done = False
    while not done:
        ref_actions = heuristic_policy(ref_obs, SHORT)
        obs, reward, terminated, truncated, info = env.step(ref_actions[me])
        ref_obs, ref_rewards, ref_terms, ref_truncs, _ = reference.step(ref_actions)
        np.testing.assert_array_equal(obs, ref_obs[me])
        np.testing.assert_array_equal(env.state(), reference.state())
        assert reward == ref_rewards[me] and terminated == ref_terms[me]
        assert truncated == ref_truncs[me]
        done = terminated or truncated
    assert terminated                          # the heuristic pair catches the prey


def test_random_partner_is_seeded_and_a_second_stream():
    def actions(seed):
        env = ChaseSingleAgentEnv(SHORT, partner="random")
        env.reset(seed=seed)
        return np.array([env.step(np.zeros(2))[4]["partner_action"] for _ in range(10)])

    first = actions(3)
    np.testing.assert_array_equal(first, actions(3))
    assert not np.array_equal(first, actions(4))
    assert np.all(np.hypot(first[:, 0], first[:, 1]) <= 1.0)
    # reset() without a seed continues both streams
    env = ChaseSingleAgentEnv(SHORT, partner="random", seed=3)
    env.reset()
    np.testing.assert_array_equal(env.step(np.zeros(2))[4]["partner_action"], first[0])


def test_trained_agent_as_partner_acts_greedily():
    agent = QAgent(SHORT, rng=np.random.default_rng(0))
    env = ChaseSingleAgentEnv(SHORT, partner=agent)
    env.reset(seed=0)
    partner_obs = ChaseEnv(SHORT, seed=0).reset(seed=0)[0]["chaser_B"]
    info = env.step(np.zeros(2))[4]
    np.testing.assert_array_equal(info["partner_action"], agent.greedy(partner_obs)[0])


def test_callable_partner_gets_its_observation_and_the_partner_generator():
    seen = []

    def partner(observation, rng):
        seen.append((observation.copy(), rng))
        return np.array([0.1, 0.0])

    env = ChaseSingleAgentEnv(SHORT, learner="B", partner=partner)
    env.reset(seed=1)
    reference = ChaseEnv(SHORT, seed=1).reset(seed=1)[0]
    info = env.step(np.zeros(2))[4]
    np.testing.assert_array_equal(seen[0][0], reference["chaser_A"])
    assert seen[0][1] is env.partner_rng
    np.testing.assert_array_equal(info["partner_action"], [0.1, 0.0])


def test_out_of_disc_options():
    strict = ChaseSingleAgentEnv(SHORT)
    strict.reset(seed=0)
    with pytest.raises(ValueError, match=r"learner \(chaser A\).*out_of_disc='project'"):
        strict.step(np.array([1.0, 1.0]))
    with pytest.raises(ValueError, match="finite"):
        strict.step(np.array([np.nan, 0.0]))
    projecting = ChaseSingleAgentEnv(SHORT, out_of_disc="project")
    reference = ChaseSingleAgentEnv(SHORT)
    projecting.reset(seed=0)
    reference.reset(seed=0)
    obs, _, _, _, info = projecting.step(np.array([-2.0, 0.0]))
    ref_obs, *_ = reference.step(np.array([-1.0, 0.0]))
    np.testing.assert_array_equal(obs, ref_obs)
    assert info["projected"] is True and info["projections"] == 1
    info = projecting.step(np.zeros(2))[4]
    assert info["projected"] is False and info["projections"] == 1


@pytest.mark.parametrize("kwargs, error, match", [
    (dict(learner="C"), ValueError, "learner"),
    (dict(partner="greedy"), ValueError, "partner"),
    (dict(partner=3), TypeError, "partner"),
    (dict(out_of_disc="clip"), ValueError, "out_of_disc"),
    (dict(action_space="square"), ValueError, "action_space"),
    (dict(render_mode="video"), ValueError, "render_mode"),
])
def test_bad_arguments_are_rejected(kwargs, error, match):
    with pytest.raises(error, match=match):
        ChaseSingleAgentEnv(SHORT, **kwargs)


def test_step_before_reset_is_an_error():
    with pytest.raises(RuntimeError, match="reset"):
        ChaseSingleAgentEnv(SHORT).step(np.zeros(2))


def test_rgb_array_frame():
    env = ChaseSingleAgentEnv(SHORT, render_mode="rgb_array", frame_size=70)
    env.reset(seed=0, options={"positions": [[3.5, 3.5], [1.0, 1.0], [6.0, 6.0]]})
    frame = env.render()
    assert frame.shape == (70, 70, 3) and frame.dtype == np.uint8
    assert np.abs(frame[35, 35].astype(int) - 26).max() <= 3          # the prey
    env.close()

"""The single-agent Gymnasium view of the chase: Gymnasium's env checker (and SB3's, where it is
installed) on the defaults, the registered id and its episode cap, the dtype option, the partner
policies, the random streams and the out-of-disc options (optional extra
``chasebook[gymnasium]``; the view works without PettingZoo)."""

from __future__ import annotations

import subprocess
import sys
import tomllib
import warnings
from importlib.metadata import entry_points
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

gymnasium = pytest.importorskip("gymnasium", reason="needs the gymnasium extra: "
                                "pip install chasebook[gymnasium]")

import matplotlib.pyplot as plt  # noqa: E402
from gymnasium.spaces.utils import flatdim, flatten_space  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

from chasebook.base.config import ChaseConfig  # noqa: E402
from chasebook.envs.gym_env import (ENV_ID, CaptureAwareTimeLimit,  # noqa: E402
                                    ChaseSingleAgentEnv, make_single_agent_env)
from chasebook.envs.spaces import Disc  # noqa: E402
from chasebook.learner.qlearning import QAgent  # noqa: E402
from chasebook.task.baselines import heuristic_policy  # noqa: E402
from chasebook.task.env import ChaseEnv  # noqa: E402

SHORT = ChaseConfig(max_steps=60)
ROOT = Path(__file__).resolve().parent.parent


# An episode of the single-agent view in a fresh interpreter; with "block", PettingZoo and
# SuperSuit cannot be imported there (a meta-path finder refuses them, as if they were not
# installed).  The view, its Disc space and the registered id need Gymnasium only.
EPISODE = """
import importlib.abc, sys

class Refuse(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("pettingzoo", "supersuit"):
            raise ImportError(f"{name} is blocked for this test")
        return None

if sys.argv[1:] == ["block"]:
    sys.meta_path.insert(0, Refuse())
import gymnasium
from chasebook.base.config import ChaseConfig
from chasebook.envs.gym_env import ENV_ID
from chasebook.envs.spaces import Disc

if sys.argv[1:] == ["block"]:
    try:
        import chasebook.envs.pettingzoo_env
    except ImportError as exc:
        assert "pip install chasebook[pettingzoo]" in str(exc), exc
    else:
        raise AssertionError("chasebook.envs.pettingzoo_env imported without PettingZoo")
    assert not any(m.split(".")[0] in ("pettingzoo", "supersuit") for m in sys.modules)

env = gymnasium.make(ENV_ID, config=ChaseConfig(max_steps=60), action_space="disc")
assert isinstance(env.action_space, Disc)
env.action_space.seed(5)
obs, info = env.reset(seed=3)
rewards = []
for _ in range(20):
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    rewards.append(reward)
    if terminated or truncated:
        break
print(repr(obs.tolist()), repr(rewards))
"""


def test_the_single_agent_view_works_without_pettingzoo():
    runs = [subprocess.run([sys.executable, "-c", EPISODE, *how], capture_output=True,
                           text=True, cwd=ROOT, timeout=300) for how in (["block"], [])]
    for done in runs:
        assert done.returncode == 0, done.stderr
    # the same episode as where PettingZoo may be imported
    assert runs[0].stdout == runs[1].stdout and runs[0].stdout.strip()


@pytest.fixture
def no_pause(monkeypatch):
    pauses = []
    monkeypatch.setattr(plt, "pause", lambda interval: pauses.append(interval))
    return pauses


@pytest.mark.parametrize("kwargs", [
    dict(),                                             # the defaults
    dict(dtype="float32"),
    dict(action_space="disc"),
    dict(action_space="disc", dtype=np.float32, out_of_disc="error"),
    dict(learner="B", partner="random"),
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
    check_env(ChaseSingleAgentEnv(SHORT, render_mode="rgb_array"), skip_render_check=False)


def test_check_env_on_the_default_registered_env():
    env = gymnasium.make(ENV_ID)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not [str(w.message) for w in caught if "WARN" in str(w.message)]
    env.close()


@pytest.mark.parametrize("dtype", [None, "float32"])
def test_stable_baselines3_check_env_passes_on_the_defaults(dtype):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker",
                                      reason="needs the drl extra: pip install chasebook[drl]")
    options = {} if dtype is None else {"dtype": dtype}
    env = gymnasium.make(ENV_ID, **options)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(env)
        sb3_checker.check_env(env.unwrapped)
    messages = {str(w.message) for w in caught}
    # float64 (the package's numbers bit for bit) draws SB3's one recommendation; float32 none
    expected = (set() if dtype == "float32" else
                {"Your action space has dtype float64, we recommend using np.float32 to avoid "
                 "cast errors."})
    assert messages == expected
    env.close()


# ------------------------------------------------------------------ the defaults and the Box
BOX_ELEMENTS = st.tuples(st.floats(-1.0, 1.0, width=64), st.floats(-1.0, 1.0, width=64))


@settings(max_examples=200, deadline=None)
@given(BOX_ELEMENTS, st.sampled_from([np.float64, np.float32]))
def test_every_element_of_the_declared_box_is_a_valid_action(a, dtype):
    env = ChaseSingleAgentEnv(SHORT, dtype=dtype)
    action = np.array(a, dtype=dtype)
    assert env.action_space.contains(action)
    env.reset(seed=0)
    _, _, _, _, info = env.step(action)
    length = float(np.hypot(*action.astype(np.float64)))
    assert info["projected"] is (length > 1.0 + 1e-9)
    assert info["projections"] == int(info["projected"])


def test_the_defaults_project_and_report_the_corners():
    env = ChaseSingleAgentEnv(SHORT)
    assert env.out_of_disc == "project" and env.dtype == np.float64
    env.reset(seed=3)
    corners = [[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]]
    for k, corner in enumerate(corners, 1):
        info = env.step(np.array(corner))[4]
        assert info["projected"] is True and info["projections"] == k
    env.action_space.seed(0)
    projected = 0
    env.reset(seed=4)
    for _ in range(SHORT.max_steps):
        *_, terminated, truncated, info = env.step(env.action_space.sample())
        projected += info["projected"]
        if terminated or truncated:
            break
    assert info["projections"] == projected > 0


# ------------------------------------------------------------------- registry and the cap
def test_the_registered_id_declares_the_episode_cap():
    env = gymnasium.make(ENV_ID)
    assert env.spec.max_episode_steps == ChaseConfig().max_steps == 200
    assert isinstance(env.env.env, CaptureAwareTimeLimit)
    assert isinstance(env.env.env, gymnasium.wrappers.TimeLimit)
    short = gymnasium.make(ENV_ID, config=SHORT)
    assert short.spec.max_episode_steps == SHORT.max_steps
    # a random learner beside a random partner rarely captures: the cap truncates the episode
    short.reset(seed=2)
    short.action_space.seed(2)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = short.step(short.action_space.sample())
        steps += 1
    assert (steps, terminated, truncated) == (SHORT.max_steps, False, True)
    assert gymnasium.spec(ENV_ID).max_episode_steps is None   # the cap follows the config


def test_a_capture_on_the_last_step_is_not_a_truncation():
    # capture zone covering the small torus, one step per episode: most episodes capture
    config = ChaseConfig(world_size=3.0, capture_radius=2.2, case1_symmetric=True,
                         case1_angle=np.pi, max_steps=1)
    outcomes = set()
    for seed in range(20):
        env = make_single_agent_env(config, partner="heuristic")
        env.reset(seed=seed)
        _, _, terminated, truncated, _ = env.step(np.zeros(2))
        outcomes.add((terminated, truncated))
        bare = ChaseSingleAgentEnv(config, partner="heuristic")
        bare.reset(seed=seed)
        assert bare.step(np.zeros(2))[2:4] == (terminated, truncated)
    assert outcomes == {(True, False), (False, True)}


def test_gymnasium_make_works_in_a_fresh_interpreter():
    code = ("import gymnasium\n"
            "env = gymnasium.make('chasebook.envs.gym_env:chasebook/Chase-v0')\n"
            "assert env.spec.max_episode_steps == 200\n"
            "import chasebook.envs.gym_env\n"
            "gymnasium.make('chasebook/Chase-v0', dtype='float32').reset(seed=0)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr


def test_the_gymnasium_entry_point_registers_the_id():
    """What Gymnasium 0.26-0.29's load_plugin_envs does with the entry point (Gymnasium 1.x
    no longer reads it): the name is a namespace, the value a function that registers."""
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())
    value = declared["project"]["entry-points"]["gymnasium.envs"]["chasebook"]
    assert value == "chasebook.envs.options:register_envs"
    installed = {ep.name: ep for ep in entry_points(group="gymnasium.envs")}
    if "chasebook" not in installed:
        pytest.skip("the installed metadata predates the entry point: pip install -e .")
    assert installed["chasebook"].value == value
    code = ("from importlib.metadata import entry_points\n"
            "import gymnasium\n"
            "(ep,) = [e for e in entry_points(group='gymnasium.envs') if e.name == 'chasebook']\n"
            "ep.load()()\n"
            "import sys\n"
            "assert 'chasebook.envs.gym_env' not in sys.modules\n"
            "env = gymnasium.make('chasebook/Chase-v0')\n"
            "assert env.spec.max_episode_steps == 200\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr


# -------------------------------------------------------------------------------- dtype
def test_float32_spaces_and_float64_steps():
    single = ChaseSingleAgentEnv(SHORT, dtype="float32")
    double = ChaseSingleAgentEnv(SHORT)
    assert single.observation_space.dtype == single.action_space.dtype == np.float32
    assert double.observation_space.dtype == double.action_space.dtype == np.float64
    obs32, _ = single.reset(seed=6)
    obs64, _ = double.reset(seed=6)
    rng = np.random.default_rng(0)
    for _ in range(30):
        assert obs32.dtype == np.float32 and single.observation_space.contains(obs32)
        np.testing.assert_array_equal(obs32, obs64.astype(np.float32))
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        obs32, r32, t32, tr32, info32 = single.step(action)
        # the same action, widened: the same float64 step, bit for bit
        obs64, r64, t64, tr64, info64 = double.step(action.astype(np.float64))
        np.testing.assert_array_equal(single.state(), double.state())
        assert (r32, t32, tr32) == (r64, t64, tr64)
        assert info32["projected"] == info64["projected"]
        if t32 or tr32:
            break


@pytest.mark.parametrize("dtype", ["float16", np.int64, "double precision", None])
def test_other_dtypes_are_refused(dtype):
    with pytest.raises(ValueError, match="dtype must be one of"):
        ChaseSingleAgentEnv(SHORT, dtype=dtype)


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


def test_a_model_with_predict_as_partner():
    class Model:                       # Stable-Baselines3's signature: (action, state)
        def __init__(self):
            self.seen = []

        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            self.seen.append((observation.copy(), deterministic))
            return np.array([0.25, -0.5], dtype=np.float32), None

    model = Model()
    env = ChaseSingleAgentEnv(SHORT, learner="A", partner=model, dtype="float32")
    env.reset(seed=1)
    reference = ChaseEnv(SHORT, seed=1).reset(seed=1)[0]
    info = env.step(np.zeros(2, dtype=np.float32))[4]
    observation, deterministic = model.seen[0]
    assert observation.dtype == np.float32 and deterministic is True
    np.testing.assert_array_equal(observation, reference["chaser_B"].astype(np.float32))
    np.testing.assert_array_equal(info["partner_action"], [0.25, -0.5])
    assert info["partner_action"].dtype == np.float64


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
    strict = ChaseSingleAgentEnv(SHORT, out_of_disc="error")
    strict.reset(seed=0)
    with pytest.raises(ValueError, match=r"learner \(chaser A\).*out_of_disc='project'"):
        strict.step(np.array([1.0, 1.0]))
    with pytest.raises(ValueError, match="finite"):
        strict.step(np.array([np.nan, 0.0]))
    projecting = ChaseSingleAgentEnv(SHORT)                  # the default
    reference = ChaseSingleAgentEnv(SHORT, out_of_disc="error")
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

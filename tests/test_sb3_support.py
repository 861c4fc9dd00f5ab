"""Stable-Baselines3 on the chase (optional extra ``chasebook[drl]``): the vector environments of
``chasebook.envs.sb3_support`` seed as SB3 expects, keep truncation apart from termination and keep
the last step's infos; a tiny PPO run on each route.  Everything but the first test skips
where SB3 is not installed (``make test`` does not install the extra)."""

from __future__ import annotations

import math
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from chasebook.base.config import ChaseConfig  # noqa: E402
from chasebook.task.chase import AGENTS  # noqa: E402
from chasebook.task.env import ChaseEnv  # noqa: E402

SHORT = ChaseConfig(max_steps=40)
# a small torus inside the capture zone, 5 steps an episode: captures and cut-offs both common
CAPTURING = ChaseConfig(world_size=3.0, capture_radius=2.2, case1_symmetric=True,
                        case1_angle=math.pi, max_steps=5)


def test_the_module_imports_without_sb3_and_names_the_extra():
    code = ("import sys\n"
            "sys.modules['stable_baselines3'] = None\n"      # as if it were not installed
            "import chasebook.envs.sb3_support as m\n"
            "assert not m.sb3_available()\n"
            "for make in (m.shared_policy_vec_env, m.single_agent_vec_env,\n"
            "             lambda: m.ChaseVecEnv(None)):\n"
            "    try:\n"
            "        make()\n"
            "    except ImportError as e:\n"
            "        assert 'chasebook[drl]' in str(e) and 'stable_baselines3' in str(e), e\n"
            "    else:\n"
            "        raise AssertionError('no ImportError')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr


try:
    import supersuit  # noqa: F401
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecEnv, VecMonitor
except ImportError:
    HAVE_SB3 = False
else:
    HAVE_SB3 = True

    from chasebook.envs.gym_env import ChaseSingleAgentEnv
    from chasebook.envs.sb3_support import RESET_INFO, shared_policy_vec_env, single_agent_vec_env

from chasebook.envs.render import record_episode  # noqa: E402
from chasebook.task.baselines import heuristic_policy  # noqa: E402

needs_sb3 = pytest.mark.skipif(not HAVE_SB3, reason="needs the drl extra: "
                               "pip install chasebook[drl]")


# ---------------------------------------------------------------------- shared policy
@needs_sb3
def test_shared_vector_is_an_sb3_vec_env_of_float32_rows():
    vec = shared_policy_vec_env(3, SHORT, seed=0)
    assert isinstance(vec, VecMonitor) and isinstance(vec.venv, VecEnv)
    assert vec.num_envs == 6
    assert vec.observation_space.dtype == vec.action_space.dtype == np.float32
    assert vec.get_attr("render_mode") == [None] * 6
    vec.reset()
    states = vec.env_method("state", indices=[0, 1, 2])
    assert states[0] is states[1] and states[0].shape == (3, 2)     # rows 0, 1: one chase
    assert not np.array_equal(states[1], states[2])
    vec.close()


@needs_sb3
def test_shared_vector_seeds_each_copy_and_reseeds_through_seed():
    vec = shared_policy_vec_env(3, SHORT, seed=5, monitor=False)
    obs = vec.reset()
    for i in range(3):
        ref, _ = ChaseEnv(SHORT, seed=5 + i).reset(seed=5 + i)
        np.testing.assert_array_equal(obs[2 * i:2 * i + 2],
                                      np.stack([ref[a] for a in AGENTS]).astype(np.float32))
    assert vec.reset_infos[0]["step"] == 0 and RESET_INFO not in vec.reset_infos[0]
    assert list(vec.seed(11)) == [11, 11, 12, 12, 13, 13]           # each row's copy
    again = vec.reset()
    ref, _ = ChaseEnv(SHORT, seed=12).reset(seed=12)
    np.testing.assert_array_equal(again[2:4], np.stack([ref[a] for a in AGENTS]).astype(np.float32))
    # a reset without a new seed goes on with the streams, as SB3's vector environments do
    assert not np.array_equal(vec.reset(), again)
    vec.close()


@needs_sb3
def test_shared_vector_keeps_truncation_apart_and_the_last_infos():
    copies, seed = 2, 3
    vec = shared_policy_vec_env(copies, CAPTURING, seed=seed)
    refs = [ChaseEnv(CAPTURING, seed=seed + i) for i in range(copies)]
    ref_obs = [ref.reset(seed=seed + i)[0] for i, ref in enumerate(refs)]
    obs = vec.reset()
    captures = truncations = 0
    for _ in range(200):
        # float32 actions inside the disc: the vector (float32) and ChaseEnv get the same moves
        actions = (0.999 * heuristic_policy(obs.reshape(copies, 2, 4).astype(np.float64),
                                            CAPTURING).reshape(-1, 2)).astype(np.float32)
        obs, rewards, dones, infos = vec.step(actions)
        for i, ref in enumerate(refs):
            o, r, t, tr, ref_infos = ref.step({agent: actions[2 * i + k].astype(np.float64)
                                               for k, agent in enumerate(AGENTS)})
            for k, agent in enumerate(AGENTS):
                row = 2 * i + k
                info = infos[row]
                assert rewards[row] == np.float32(r[agent])
                assert dones[row] == (t[agent] or tr[agent])
                # the last step's infos, not the restart's (SuperSuit would overwrite them)
                assert info["captured"] == ref_infos[agent]["captured"]
                assert info["step"] == ref_infos[agent]["step"]
                assert info["projected"] is False
                if dones[row]:
                    assert info["TimeLimit.truncated"] is bool(tr[agent])
                    assert info["TimeLimit.truncated"] is not info["captured"]
                    np.testing.assert_array_equal(info["terminal_observation"],
                                                  o[agent].astype(np.float32))
                    assert "episode" in info and info["episode"]["l"] == info["step"]
                    assert vec.venv.reset_infos[row]["step"] == 0
                else:
                    assert info["TimeLimit.truncated"] is False
                    assert "terminal_observation" not in info
            if ref.done:
                captures += t[AGENTS[0]]
                truncations += tr[AGENTS[0]]
                o, _ = ref.reset()
            ref_obs[i] = o
        np.testing.assert_array_equal(
            obs, np.concatenate([[o[a] for a in AGENTS] for o in ref_obs]).astype(np.float32))
    assert captures > 5 and truncations > 5
    vec.close()


@needs_sb3
def test_sb3_refuses_the_disc_by_name():
    with pytest.raises(ValueError, match="Box action spaces only"):
        shared_policy_vec_env(1, SHORT, action_space="disc")
    with pytest.raises(ValueError, match="Box action spaces only"):
        single_agent_vec_env(1, SHORT, action_space="disc")
    with pytest.raises(ValueError, match="copies"):
        shared_policy_vec_env(0, SHORT)


# ----------------------------------------------------------------------- single agent
@needs_sb3
def test_single_agent_vector_seeds_and_truncates_as_sb3_expects():
    vec = single_agent_vec_env(2, SHORT, seed=8, partner="random")
    assert vec.observation_space.dtype == vec.action_space.dtype == np.float32
    obs = vec.reset()
    for i in range(2):
        ref, _ = ChaseSingleAgentEnv(SHORT, partner="random").reset(seed=8 + i)
        np.testing.assert_array_equal(obs[i], ref.astype(np.float32))
    truncated = 0
    for _ in range(SHORT.max_steps):
        obs, rewards, dones, infos = vec.step(np.zeros((2, 2), dtype=np.float32))
        for info, done in zip(infos, dones):
            if done:
                assert info["TimeLimit.truncated"] is (not info["captured"])
                truncated += info["TimeLimit.truncated"]
    assert truncated >= 1            # standing still beside a random partner: cut off at 40
    vec.close()


# ---------------------------------------------------------------------------- PPO smoke
@needs_sb3
def test_ppo_smoke_on_the_default_env_and_its_recording(tmp_path):
    vec = single_agent_vec_env(1, seed=0)                  # the default env, float32
    model = PPO("MlpPolicy", vec, seed=0, n_steps=128, batch_size=64, n_epochs=1,
                device="cpu")
    model.learn(256)
    assert model.num_timesteps == 256
    action, _ = model.predict(vec.reset()[0], deterministic=True)
    assert action.shape == (2,)
    rec = record_episode(tmp_path / "ppo.gif", model, seed=0, max_steps=5, size=48,
                         learner="A", dtype="float32")
    assert rec.steps == 5 and rec.path.stat().st_size > 0
    vec.close()


@needs_sb3
def test_ppo_seeded_on_the_shared_vector_is_reproducible(tmp_path):
    def run():
        vec = shared_policy_vec_env(2, SHORT)
        model = PPO("MlpPolicy", vec, seed=0, n_steps=32, batch_size=64, n_epochs=1,
                    device="cpu")                          # seeds the vector: no AttributeError
        model.learn(128)
        vec.close()
        return model

    first, second = run(), run()
    for a, b in zip(first.policy.parameters(), second.policy.parameters()):
        assert bool((a == b).all())
    rec = record_episode(tmp_path / "shared.gif", first, SHORT, seed=1, max_steps=4, size=48,
                         dtype="float32")
    assert rec.steps == 4

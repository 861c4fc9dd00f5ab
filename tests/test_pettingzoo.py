"""The chase environment against PettingZoo's own API checks (on the defaults too), Gymnasium's
space utilities, SuperSuit's wrappers and vector environments, the dtype option and the
baselines on its observations (optional extra ``chasebook[pettingzoo]``)."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

pytest.importorskip("pettingzoo", reason="needs the pettingzoo extra: "
                    "pip install chasebook[pettingzoo]")
pytest.importorskip("gymnasium", reason="needs the pettingzoo extra")
ss = pytest.importorskip("supersuit", reason="needs the pettingzoo extra (SuperSuit)")

import matplotlib.pyplot as plt  # noqa: E402
from gymnasium import spaces  # noqa: E402
from gymnasium.spaces.utils import flatdim, flatten, flatten_space, unflatten  # noqa: E402
from gymnasium.vector.utils import (batch_space, concatenate, create_empty_array,  # noqa: E402
                                    iterate)
from pettingzoo.test import (api_test, parallel_api_test, parallel_seed_test,  # noqa: E402
                             render_test)
from pettingzoo.utils.conversions import parallel_to_aec  # noqa: E402

from chasebook.base.config import ChaseConfig  # noqa: E402
from chasebook.envs.pettingzoo_env import (AGENT_NAMES, CHASER_OF, PACKAGE_AGENT,  # noqa: E402
                                           ChaseParallelEnv, Disc, action_in_disc)
from chasebook.task.baselines import heuristic_policy  # noqa: E402
from chasebook.task.chase import AGENTS, uniform_disc_from_uniforms, vector_norm  # noqa: E402
from chasebook.task.env import ChaseEnv  # noqa: E402

SHORT = ChaseConfig(max_steps=100)
# a small torus inside the capture zone and case 1 at any angle from either side: captures
# (terminations) are common
CAPTURING = ChaseConfig(world_size=3.0, capture_radius=2.2, case1_symmetric=True,
                        case1_angle=math.pi, max_steps=100)


@pytest.fixture
def no_pause(monkeypatch):
    """``render_mode="human"`` under Agg: record the pauses instead of sleeping."""
    pauses = []
    monkeypatch.setattr(plt, "pause", lambda interval: pauses.append(interval))
    return pauses


# ------------------------------------------------------------------------- API tests
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_parallel_api_test_passes_on_the_defaults(dtype):
    # the declared Box's samples include its corners, which the default projects
    options = {} if dtype is np.float64 else {"dtype": dtype}
    env = _CountingProjections(ChaseConfig(max_steps=50), seed=0, **options)
    parallel_api_test(env, num_cycles=300)
    assert env.projected > 0
    parallel_seed_test(lambda: ChaseParallelEnv(SHORT, **options), num_cycles=100)


class _CountingProjections(ChaseParallelEnv):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.projected = 0

    def step(self, actions):
        result = super().step(actions)
        self.projected += sum(info["projected"] for info in result[4].values())
        return result


def test_parallel_api_test_passes_with_the_box_and_projection():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(ChaseParallelEnv(SHORT, seed=0, out_of_disc="project"),
                          num_cycles=300)
    messages = [str(w.message) for w in caught]
    assert not [m for m in messages if "descriptor" in m or "numbered" in m], messages
    assert not [m for m in messages if "should be gymnasium.spaces.box" in m], messages


class _CountingEnv(ChaseParallelEnv):
    """Records how each episode the API test plays ends."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.endings = []

    def step(self, actions):
        result = super().step(actions)
        if not self.agents:
            self.endings.append("captured" if result[2]["chaser_0"] else "truncated")
        return result


def test_parallel_api_test_passes_with_the_disc_and_captures():
    # Disc samples are valid actions, so the default out_of_disc="error" never fires
    env = _CountingEnv(CAPTURING, action_space="disc")
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(10 + i)
    parallel_api_test(env, num_cycles=200)
    assert "captured" in env.endings


def test_parallel_seed_test_passes():
    parallel_seed_test(lambda: ChaseParallelEnv(SHORT, out_of_disc="project"), num_cycles=100)
    parallel_seed_test(lambda: ChaseParallelEnv(SHORT, action_space="disc"), num_cycles=100)


def test_aec_conversion_passes_api_test():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        api_test(parallel_to_aec(ChaseParallelEnv(CAPTURING, out_of_disc="project")),
                 num_cycles=200)
    assert not [w for w in caught if "descriptor" in str(w.message)]


def test_aec_conversion_passes_render_test(no_pause):
    def env_fn(render_mode=None):
        return parallel_to_aec(ChaseParallelEnv(SHORT, render_mode=render_mode,
                                                out_of_disc="project", frame_size=96))

    render_test(env_fn)
    assert no_pause                      # the "human" mode drew its window


# --------------------------------------------------------------------- names and episodes
def test_agent_names_and_their_mapping_to_a_and_b():
    env = ChaseParallelEnv(SHORT, seed=4)
    assert env.possible_agents == ["chaser_0", "chaser_1"] == list(AGENT_NAMES)
    assert CHASER_OF == {"chaser_0": "A", "chaser_1": "B"}
    assert PACKAGE_AGENT == {"chaser_0": "chaser_A", "chaser_1": "chaser_B"}
    # the same seed gives the same episode as ChaseEnv, chaser_0 being A
    reference = ChaseEnv(SHORT, seed=4)
    obs, _ = env.reset(seed=4)
    ref_obs, _ = reference.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(30):
        for name in AGENT_NAMES:
            np.testing.assert_array_equal(obs[name], ref_obs[PACKAGE_AGENT[name]])
        if not env.agents:
            break
        moves = {name: 0.7 * rng.uniform(-1, 1, 2) for name in AGENT_NAMES}
        obs, rewards, terms, truncs, infos = env.step(moves)
        ref_obs, ref_rewards, *_ = reference.step({PACKAGE_AGENT[k]: v
                                                   for k, v in moves.items()})
        assert rewards == {name: ref_rewards[PACKAGE_AGENT[name]] for name in AGENT_NAMES}


def test_spaces_and_episode_end():
    env = ChaseParallelEnv(ChaseConfig(max_steps=20), seed=4, action_space="disc")
    assert env.agents == []
    obs, infos = env.reset(seed=4, options={"positions": [[1, 1], [2, 2], [3, 3]],
                                            "ignored": True})
    np.testing.assert_array_equal(env.state(), [[1, 1], [2, 2], [3, 3]])
    assert env.agents == list(AGENT_NAMES)
    assert infos["chaser_0"]["projected"] is False and infos["chaser_0"]["projections"] == 0
    steps = 0
    while env.agents:
        for agent in AGENT_NAMES:
            assert env.observation_space(agent).contains(obs[agent])
        obs, rewards, terms, truncs, infos = env.step(
            {a: env.action_space(a).sample() for a in env.agents})
        steps += 1
    assert steps <= 20 and (all(terms.values()) or all(truncs.values()))
    assert env.state_space.contains(env.state())
    assert env.action_space("chaser_1") is env.action_space("chaser_1")


def test_default_action_space_is_a_box_around_the_disc():
    env = ChaseParallelEnv()
    for agent in AGENT_NAMES:
        space = env.action_space(agent)
        assert isinstance(space, spaces.Box) and space.shape == (2,)
        np.testing.assert_array_equal(space.low, [-1.0, -1.0])
        np.testing.assert_array_equal(space.high, [1.0, 1.0])
        assert env.observation_space(agent) == spaces.Box(-3.5, 3.5, (4,), np.float64)
    assert env.out_of_disc == "project"          # every element of the Box is a valid action


@pytest.mark.parametrize("kwargs, match", [
    (dict(out_of_disc="clip"), "out_of_disc"),
    (dict(action_space="square"), "action_space"),
    (dict(render_mode="video"), "render_mode"),
    (dict(frame_size=8), "size"),
])
def test_bad_options_are_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ChaseParallelEnv(SHORT, **kwargs)


# ------------------------------------------------------------------- out-of-disc actions
def test_out_of_disc_error_names_the_agent_and_the_option():
    env = ChaseParallelEnv(SHORT, seed=1, out_of_disc="error")
    env.reset(seed=1)
    before = env.state()
    with pytest.raises(ValueError, match=r"chaser_1.*\|a\| = 1\.41.*out_of_disc='project'"):
        env.step({"chaser_0": np.zeros(2), "chaser_1": np.array([1.0, 1.0])})
    np.testing.assert_array_equal(env.state(), before)    # nothing happened
    # on the rim (within rounding) is inside
    env.step({"chaser_0": np.array([0.6, 0.8]), "chaser_1": np.array([1.0 + 5e-10, 0.0])})


def test_out_of_disc_project_scales_onto_the_rim_and_reports_it():
    projecting = ChaseParallelEnv(SHORT, seed=2, out_of_disc="project")
    reference = ChaseEnv(SHORT, seed=2)
    projecting.reset(seed=2)
    reference.reset(seed=2)
    outside = {"chaser_0": np.array([3.0, 4.0]), "chaser_1": np.array([0.3, -0.2])}
    obs, _, _, _, infos = projecting.step(outside)
    rim = np.array([3.0, 4.0]) * (1.0 / 5.0)          # a * max_move / |a|
    np.testing.assert_allclose(rim, [0.6, 0.8], rtol=0, atol=1e-15)
    ref_obs, *_ = reference.step({"chaser_A": rim,
                                  "chaser_B": np.array([0.3, -0.2])})
    for name in AGENT_NAMES:
        np.testing.assert_array_equal(obs[name], ref_obs[PACKAGE_AGENT[name]])
    assert infos["chaser_0"]["projected"] is True and infos["chaser_0"]["projections"] == 1
    assert infos["chaser_1"]["projected"] is False and infos["chaser_1"]["projections"] == 0
    _, _, _, _, infos = projecting.step({"chaser_0": np.array([-2.0, 0.0]),
                                         "chaser_1": np.array([0.0, 1.5])})
    assert [infos[n]["projections"] for n in AGENT_NAMES] == [2, 1]
    _, _, _, _, infos = projecting.step({n: np.zeros(2) for n in AGENT_NAMES})
    assert [infos[n]["projected"] for n in AGENT_NAMES] == [False, False]
    assert [infos[n]["projections"] for n in AGENT_NAMES] == [2, 1]
    _, infos = projecting.reset()
    assert infos["chaser_0"]["projections"] == 0


def test_huge_finite_actions_keep_their_direction_and_true_length():
    """x*x overflows beyond |a| ~ 1e154: the projection still points the right way, and the
    error states the true length, not inf."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")                    # no overflow warning escapes
        for a in ([3e200, 4e200], [-1e308, 1e308], [0.0, -1.7e308]):
            projected, was = action_in_disc(np.array(a), "chaser_0", 1.0, "project")
            assert was is True
            expected = np.array(a) / math.hypot(*a) if math.isfinite(math.hypot(*a)) else \
                np.array(a) / np.max(np.abs(a)) / math.hypot(*(np.array(a) / np.max(np.abs(a))))
            np.testing.assert_allclose(projected, expected, rtol=1e-15, atol=1e-300)
            assert abs(math.hypot(*projected) - 1.0) < 1e-15
        with pytest.raises(ValueError, match=r"\|a\| = 5e\+200 > max_move"):
            action_in_disc(np.array([3e200, 4e200]), "chaser_0", 1.0, "error")
        env = ChaseEnv(SHORT, seed=0)
        env.reset(seed=0)
        with pytest.raises(ValueError, match=r"\|a\| = 5e\+200 > max_move"):
            env.step({"chaser_A": np.array([3e200, 4e200]), "chaser_B": np.zeros(2)})


@pytest.mark.parametrize("out_of_disc", ["error", "project"])
@pytest.mark.parametrize("actions, match, error", [
    ({"chaser_0": [np.nan, 0.0], "chaser_1": np.zeros(2)}, "chaser_0 must be finite",
     ValueError),
    ({"chaser_0": np.zeros(2), "chaser_1": [np.inf, 0.0]}, "chaser_1 must be finite",
     ValueError),
    ({"chaser_0": np.zeros(3), "chaser_1": np.zeros(2)}, "shape", ValueError),
    ({"chaser_0": ["a", "b"], "chaser_1": np.zeros(2)}, "numeric", TypeError),
    # NumPy would turn these into floats (True -> 1.0, "0.1" -> 0.1, 0.5j -> 0.0): refused,
    # as entries of the wrong type
    ({"chaser_0": np.array([True, False]), "chaser_1": np.zeros(2)}, "chaser_0.*real numbers",
     TypeError),
    ({"chaser_0": np.zeros(2), "chaser_1": ["0.1", "0.2"]}, "chaser_1.*real numbers",
     TypeError),
    ({"chaser_0": np.array([0.5j, 0.0]), "chaser_1": np.zeros(2)}, "chaser_0.*real numbers",
     TypeError),
    ({"chaser_0": np.zeros(2)}, "no entry.*chaser_1", ValueError),
    ({"chaser_A": np.zeros(2), "chaser_B": np.zeros(2)}, "chaser_0 is A", ValueError),
])
def test_invalid_actions_are_errors_under_both_options(out_of_disc, actions, match, error):
    env = ChaseParallelEnv(SHORT, seed=0, out_of_disc=out_of_disc)
    env.reset(seed=0)
    with pytest.raises(error, match=match):
        env.step(actions)


# --------------------------------------------------------------------- the Disc space
def test_disc_space():
    disc = Disc(1.0, seed=3)
    samples = np.stack([disc.sample() for _ in range(2000)])
    assert samples.shape == (2000, 2) and samples.dtype == np.float64
    assert all(disc.contains(s) for s in samples)
    assert np.mean(vector_norm(samples)) == pytest.approx(2 / 3, abs=0.02)
    again = Disc(1.0, seed=3)
    assert np.array_equal(np.stack([again.sample() for _ in range(2000)]), samples)
    assert Disc(1.0) == disc and Disc(0.5) != disc and hash(Disc(1.0)) == hash(disc)
    with pytest.raises(ValueError):
        disc.sample(mask=np.ones(2, dtype=np.int8))


@pytest.mark.parametrize("x, inside", [
    ([0.6, 0.8], True), ([0.0, 0.0], True), (np.array([1, 0]), True),
    (np.array([0.5, 0.5], dtype=np.float32), True), ((0.1, -0.2), True),
    ([1.0 + 5e-10, 0.0], True),
    ([0.8, 0.8], False), ([np.nan, 0.0], False), ([np.inf, 0.0], False),
    ([0.0, 0.0, 0.0], False), (np.zeros((1, 2)), False), (0.5, False),
    ("ab", False), (["0.1", "0.2"], False), (np.array([0.1j, 0.0]), False),
    ([None, 0.0], False), ({"x": 0.1}, False),
    (np.array([True, False]), False), ([True, 0.0], False), ([np.bool_(True), 0.0], False),
    ([0.5 + 0j, 0.0], False), (np.array([b"0", b"1"]), False),
])
def test_disc_contains(x, inside):
    assert Disc(1.0).contains(x) is inside


def _step_accepts(action) -> bool:
    """Whether ``ChaseParallelEnv.step`` (out_of_disc="error") takes ``action`` for chaser_0."""
    env = ChaseParallelEnv(SHORT, seed=0, action_space="disc", out_of_disc="error")
    env.reset(seed=0)
    try:
        env.step({"chaser_0": action, "chaser_1": np.zeros(2)})
    except (TypeError, ValueError):
        return False
    return True


@settings(max_examples=150)
@given(x=hnp.arrays(dtype=st.one_of(hnp.scalar_dtypes(), st.just(np.dtype(object))),
                    shape=st.sampled_from([(2,), (2,), (2,), (), (1,), (3,), (1, 2), (2, 2)]),
                    elements=None)
       | st.lists(st.one_of(st.booleans(), st.integers(-2, 2), st.floats(-1.5, 1.5),
                            st.floats(allow_nan=True, allow_infinity=True), st.complex_numbers(),
                            st.text(max_size=3), st.none()), min_size=0, max_size=3))
def test_disc_contains_exactly_what_step_accepts(x):
    """Any dtype (bool, integer, float, complex, string, bytes, dates, objects), any shape."""
    contained = Disc(SHORT.max_move).contains(x)
    assert contained is _step_accepts(x)
    if contained:
        a = np.asarray(x)
        assert a.shape == (2,) and a.dtype.kind in "iufO"


def test_float32_disc_samples_are_float32_and_in_the_disc():
    disc32 = Disc(1.0, seed=3, dtype=np.float32)
    disc64 = Disc(1.0, seed=3)
    assert disc32 != disc64 and repr(disc32) == "Disc(radius=1.0, dtype=float32)"
    samples = np.stack([disc32.sample() for _ in range(5000)])
    reference = np.stack([disc64.sample() for _ in range(5000)])
    assert samples.dtype == np.float32
    assert all(disc32.contains(s) and disc64.contains(s) for s in samples)
    # the float64 draws rounded (an ulp or two inward only where rounding left the disc)
    np.testing.assert_allclose(samples, reference, rtol=0, atol=2e-7)
    # rounding to float32 can put a point of the rim outside: it is moved inward
    class OnTheRim:                     # radius draw just below 1: points on the rim
        def __init__(self):
            self.turns = iter(np.linspace(0.0, 1.0, 400, endpoint=False))
            self.last = None

        def random(self, n):
            self.last = np.array([np.nextafter(1.0, 0.0), next(self.turns)])
            return self.last

    rim = Disc(1.0, dtype=np.float32)
    rim._np_random = OnTheRim()
    rounded_out = 0
    for _ in range(400):
        a = rim.sample()
        exact = uniform_disc_from_uniforms(*rim._np_random.last, 1.0)
        rounded_out += float(vector_norm(exact.astype(np.float32).astype(np.float64))) > 1 + 1e-9
        assert a.dtype == np.float32 and rim.contains(a)
        np.testing.assert_allclose(a, exact, rtol=0, atol=3e-7)
    assert rounded_out > 0              # the inward step was needed, and taken
    box = flatten_space(disc32)
    assert box == spaces.Box(-1.0, 1.0, (2,), np.float32)
    assert flatten(disc32, samples[0]).dtype == np.float32
    assert batch_space(disc32, 3).dtype == np.float32
    assert create_empty_array(disc32, 3).dtype == np.float32
    assert disc32.low.dtype == disc32.high.dtype == np.float32


@pytest.mark.parametrize("radius", [0.0, -1.0, np.inf, np.nan])
def test_disc_radius_must_be_finite_and_positive(radius):
    with pytest.raises(ValueError, match="radius"):
        Disc(radius)


def test_disc_works_with_the_flattening_utilities():
    disc = Disc(0.5, seed=0)
    assert flatdim(disc) == 2
    box = flatten_space(disc)
    assert box == spaces.Box(-0.5, 0.5, (2,), np.float64)
    a = disc.sample()
    flat = flatten(disc, a)
    assert flat.shape == (2,) and box.contains(flat)
    np.testing.assert_array_equal(unflatten(disc, flat), a)
    # inside a composite space too
    composite = spaces.Dict({"move": disc, "obs": spaces.Box(-1, 1, (3,))})
    assert flatdim(composite) == 5 and flatten_space(composite).shape == (5,)
    # and with the vector utilities that SuperSuit's vector environments use
    batch = batch_space(disc, 3)
    assert batch.shape == (3, 2)
    out = create_empty_array(disc, 3)
    stacked = concatenate(disc, [disc.sample() for _ in range(3)], out)
    assert stacked.shape == (3, 2) and all(disc.contains(row) for row in iterate(disc, stacked))
    np.testing.assert_array_equal(disc.low, [-0.5, -0.5])
    np.testing.assert_array_equal(disc.high, [0.5, 0.5])


@pytest.mark.parametrize("action_space", ["box", "disc"])
def test_every_space_the_env_exposes_flattens(action_space):
    env = ChaseParallelEnv(SHORT, action_space=action_space)
    exposed = [env.state_space]
    for agent in AGENT_NAMES:
        exposed += [env.observation_space(agent), env.action_space(agent)]
    for space in exposed:
        flat = flatten_space(space)
        assert flat.shape == (flatdim(space),)
        sample = space.sample()
        np.testing.assert_array_equal(unflatten(space, flatten(space, sample)), sample)


# --------------------------------------------------------------------------- rendering
def test_rgb_array_frame_shows_the_positions():
    env = ChaseParallelEnv(SHORT, render_mode="rgb_array", frame_size=140)
    env.reset(seed=0, options={"positions": [[0.2, 3.5], [3.5, 3.5], [5.0, 1.0]]})
    frame = env.render()
    assert frame.shape == (140, 140, 3) and frame.dtype == np.uint8

    def at(x, y):
        return frame[int((7 - y) / 7 * 140), int(x / 7 * 140)].astype(int)

    assert np.abs(at(0.2, 3.5) - 26).max() <= 3                       # the prey, dark grey
    assert np.abs(at(3.5, 3.5) - [31, 119, 180]).max() <= 3          # A, blue square
    assert np.abs(at(5.0, 1.0) - [214, 39, 40]).max() <= 3           # B, red triangle
    assert np.abs(at(6.7, 3.5) - 227).max() <= 3                     # zone, across the edge
    env.step({n: np.zeros(2) for n in AGENT_NAMES})
    assert env.render().shape == (140, 140, 3)
    env.close()


def test_render_modes(no_pause):
    ansi = ChaseParallelEnv(SHORT, render_mode="ansi")
    ansi.reset(seed=0)
    assert ansi.render().startswith("step 0:")
    human = ChaseParallelEnv(SHORT, render_mode="human", frame_size=64)
    human.reset(seed=0)
    human.step({n: np.zeros(2) for n in AGENT_NAMES})
    assert len(no_pause) == 2 and human.render() is None and len(no_pause) == 3
    human.close()
    silent = ChaseParallelEnv(SHORT)
    silent.reset(seed=0)
    with pytest.warns(UserWarning, match="without specifying any render mode"):
        assert silent.render() is None
    with pytest.raises(RuntimeError, match="reset"):
        ChaseParallelEnv(SHORT, render_mode="rgb_array").render()


# ------------------------------------------------------------------------------ SuperSuit
def _vector_env(env_fn, copies=4):
    return ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env_fn()), copies,
                                 num_cpus=0, base_class="gymnasium")


@pytest.mark.slow
def test_supersuit_vector_rollout_matches_the_package_environment():
    # 4 copies x 2 chasers, heuristic actions, 300 steps; the vector env resets copy i with
    # seed 7 + i and resets a finished copy without a seed (its stream goes on)
    copies, seed, steps = 4, 7, 300
    vec = _vector_env(lambda: ChaseParallelEnv(SHORT), copies)
    assert vec.num_envs == 2 * copies
    obs, _ = vec.reset(seed=seed)
    refs = [ChaseEnv(SHORT, seed=seed + i) for i in range(copies)]
    ref_obs = [ref.reset(seed=seed + i)[0] for i, ref in enumerate(refs)]
    captures = 0
    for _ in range(steps):
        np.testing.assert_array_equal(
            obs, np.concatenate([[o[a] for a in AGENTS] for o in ref_obs]))
        actions = heuristic_policy(obs.reshape(copies, 2, 4), SHORT).reshape(2 * copies, 2)
        obs, rewards, terms, truncs, infos = vec.step(actions)
        for i, ref in enumerate(refs):
            o, r, t, tr, _ = ref.step(heuristic_policy(ref_obs[i], SHORT))
            assert rewards[2 * i] == np.float32(r["chaser_A"]) == rewards[2 * i + 1]
            assert bool(terms[2 * i]) == t["chaser_A"]
            captures += t["chaser_A"]
            ref_obs[i] = ref.reset()[0] if ref.done else o
    assert captures > 50          # the heuristic captures every few steps
    vec.close()


@pytest.mark.parametrize("action_space", ["box", "disc"])
def test_supersuit_vector_rollout_with_random_actions(action_space):
    # 300 sampled steps of the SuperSuit vector on the defaults (the Box and its projection)
    vec = _vector_env(lambda: ChaseParallelEnv(SHORT, action_space=action_space))
    vec.action_space.seed(0)
    obs, _ = vec.reset(seed=0)
    projected = 0
    for _ in range(300):
        actions = np.stack([vec.action_space.sample() for _ in range(vec.num_envs)])
        obs, rewards, terms, truncs, infos = vec.step(actions)
        assert obs.shape == (8, 4) and np.all(np.abs(obs) <= 3.5)
        table = [SHORT.reward_neither, SHORT.reward_one_in_zone, SHORT.reward_case2,
                 SHORT.reward_case1, SHORT.reward_capture]
        assert np.all(np.isin(rewards, np.float32(table)))
        projected += sum(info.get("projected", False) for info in infos)
    if action_space == "box":
        # a Box sample lies outside the disc with probability 1 - pi/4 = 0.21
        assert 0.15 < projected / (300 * 8) < 0.28
    else:
        assert projected == 0
    vec.close()


@pytest.mark.parametrize("action_space", ["box", "disc"])
def test_supersuit_observation_and_action_wrappers(action_space):
    def wrapped():
        env = ChaseParallelEnv(SHORT, action_space=action_space, out_of_disc="project")
        env = ss.clip_actions_v0(env)              # reads low/high: Box and Disc both have them
        env = ss.dtype_v0(env, np.float32)
        env = ss.normalize_obs_v0(env, env_min=-1.0, env_max=1.0)
        env = ss.pad_observations_v0(env)
        if action_space == "box":                  # SuperSuit pads only Box and Discrete
            env = ss.pad_action_space_v0(env)
        return ss.flatten_v0(env)

    vec = _vector_env(wrapped, 2)
    obs, _ = vec.reset(seed=1)
    assert obs.dtype == np.float32 and obs.shape == (4, 4)
    for _ in range(200):
        # far outside the square: clipped to it, then projected onto the disc
        actions = np.random.default_rng(0).normal(0, 3, (4, 2))
        obs, rewards, terms, truncs, infos = vec.step(actions)
        assert np.all(obs >= -1.0) and np.all(obs <= 1.0)
    vec.close()


@pytest.mark.parametrize("action_space", ["box", "disc"])
def test_supersuit_vector_of_float32_spaces(action_space):
    vec = _vector_env(lambda: ChaseParallelEnv(SHORT, action_space=action_space,
                                               dtype="float32"), 2)
    reference = _vector_env(lambda: ChaseParallelEnv(SHORT, action_space=action_space), 2)
    assert vec.observation_space.dtype == vec.action_space.dtype == np.float32
    vec.action_space.seed(0)
    obs, _ = vec.reset(seed=5)
    ref_obs, _ = reference.reset(seed=5)
    for _ in range(100):
        assert obs.dtype == np.float32
        np.testing.assert_array_equal(obs, ref_obs.astype(np.float32))
        actions = np.stack([vec.action_space.sample() for _ in range(vec.num_envs)])
        assert actions.dtype == np.float32
        obs, rewards, terms, truncs, _ = vec.step(actions)
        ref_obs, ref_rewards, ref_terms, ref_truncs, _ = reference.step(
            actions.astype(np.float64))
        np.testing.assert_array_equal(rewards, ref_rewards)
        np.testing.assert_array_equal(terms, ref_terms)
        np.testing.assert_array_equal(truncs, ref_truncs)
    vec.close()
    reference.close()


def test_heuristic_takes_the_pettingzoo_observations():
    # the package's heuristic on the PettingZoo view's own observations, keyed chaser_0/1
    env = ChaseParallelEnv(SHORT, seed=9)
    reference = ChaseEnv(SHORT, seed=9)
    obs, _ = env.reset(seed=9)
    ref_obs, _ = reference.reset(seed=9)
    captures = 0
    for episode in range(5):
        while env.agents:
            actions = heuristic_policy(obs, SHORT)
            assert sorted(actions) == list(AGENT_NAMES)
            obs, _, terms, _, infos = env.step(actions)
            ref_obs, *_ = reference.step(heuristic_policy(ref_obs, SHORT))
            for name in AGENT_NAMES:
                np.testing.assert_array_equal(obs[name], ref_obs[PACKAGE_AGENT[name]])
                assert infos[name]["projected"] is False
        captures += terms["chaser_0"]
        obs, _ = env.reset()
        ref_obs, _ = reference.reset()
    assert captures == 5


def test_supersuit_vector_env_renders_frames():
    vec = ss.pettingzoo_env_to_vec_env_v1(ChaseParallelEnv(SHORT, render_mode="rgb_array",
                                                           frame_size=64))
    vec.reset(seed=0)
    assert vec.render().shape == (64, 64, 3)


@pytest.mark.slow
def test_readme_example_runs(tmp_path, monkeypatch):
    # the README's "use the environment elsewhere" example, as a reader would paste it
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    start = readme.index("import supersuit as ss")
    block = readme[readme.rindex("```python\n", 0, start) + len("```python\n"):
                   readme.index("```", start)]
    monkeypatch.chdir(tmp_path)
    exec(compile(block, "README.md", "exec"), {})
    assert (tmp_path / "heuristic.gif").stat().st_size > 0

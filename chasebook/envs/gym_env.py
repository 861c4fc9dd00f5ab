"""The chase task as a single-agent Gymnasium ``Env``: one chaser learns, the other follows a
given policy (optional extra ``chasebook[gymnasium]``: Gymnasium, no PettingZoo).

Single-agent libraries (Stable-Baselines3, CleanRL's scripts, ...) expect one
``gymnasium.Env``.  :class:`ChaseSingleAgentEnv` is the chase of §3.1-3.2 of Tamakoshi & Ishii
(2002) seen by one chaser, the *learner* (A by default); the other chaser, the *partner*, is part
of the environment and acts by a fixed policy: the hand-written heuristic, the random policy, a
trained chasebook agent (:class:`chasebook.QAgent`, acting greedily), a trained model of
another library (an object with ``predict``, such as a Stable-Baselines3 model) or any function.

**The Gymnasium id.**  ``gymnasium.make("chasebook/Chase-v0", **options)`` (:data:`ENV_ID`,
registered by :func:`chasebook.envs.options.register_envs` when this module is imported) makes
the environment through :func:`make_single_agent_env`: inside a ``TimeLimit`` at
``config.max_steps`` (so ``env.spec.max_episode_steps`` is the episode cap), under
``gymnasium.make``'s passive checker and order enforcer.  Gymnasium 1.x loads no plugins, so
the id exists once this module is imported;
``gymnasium.make("chasebook.envs.gym_env:chasebook/Chase-v0")`` imports it itself.  For
Stable-Baselines3 pass ``dtype="float32"`` (or use :mod:`chasebook.envs.sb3_support`).

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("chasebook.envs.gym_env needs Gymnasium: "
                      "pip install chasebook[gymnasium]") from exc

from chasebook.base.config import ChaseConfig
from chasebook.envs.options import (DEFAULT_OUT_OF_DISC, ENV_ID, action_in_disc,
                                    check_action_space, check_out_of_disc, register_envs,
                                    space_dtype)
from chasebook.envs.policies import PARTNER_POLICIES, partner_function
from chasebook.envs.render import EpisodeFrames, HumanWindow, RenderModes
from chasebook.envs.spaces import Disc
from chasebook.task.actions import require_simultaneous
from chasebook.task.chase import AGENTS
from chasebook.task.env import ChaseEnv

__all__ = ["ChaseSingleAgentEnv", "CaptureAwareTimeLimit", "make_single_agent_env",
           "PARTNER_POLICIES", "ENV_ID"]

_INDEX = {"A": 0, "B": 1}


class ChaseSingleAgentEnv(RenderModes, gymnasium.Env):
    """One chaser learns; the other is part of the environment (a ``gymnasium.Env``).

    Parameters
    ----------
    config : ChaseConfig, optional
        Task parameters; ``ChaseConfig()`` if omitted.
    learner : {"A", "B"}
        Which chaser the agent controls.
    partner : "heuristic", "random", agent, model or callable
        The other chaser's policy: :func:`chasebook.heuristic_policy`,
        :func:`chasebook.random_policy`, an object with ``greedy(observation) -> (action,
        value)`` (a :class:`chasebook.QAgent`, e.g. ``train(...).agents()[1]``), an object with
        ``predict(observation)`` (a Stable-Baselines3 model, acting deterministically on its
        observation in ``dtype``), or a function ``partner(observation, rng) -> action`` of the
        partner's own observation ``(4,)`` and the environment's partner generator.  The
        partner's action is not projected: one outside the disc is an error of
        :class:`chasebook.ChaseEnv`.
    seed : int, optional
        Seed of the environment's generators (as ``reset(seed=...)``).
    render_mode : {None, "ansi", "rgb_array", "human"}, optional
        As :class:`chasebook.envs.pettingzoo_env.ChaseParallelEnv`.
    action_space : {"box", "disc"}
        ``Box(-max_move, max_move, (2,), dtype)`` (the default) or
        :class:`chasebook.envs.spaces.Disc`.
    out_of_disc : {"project", "error"}
        What a learner's action with ``|a| > max_move`` (a corner of the Box) does: scaled
        onto the rim and reported in ``info["projected"]`` / ``info["projections"]`` (the
        default, so that every element of the declared Box is a valid action), or
        ``ValueError``.  An action inside the disc is taken as it is.
    dtype : {"float64", "float32"} or numpy dtype
        Of the observation and action spaces and the observations (float64 by default, the
        package's observations bit for bit; ``"float32"`` for Stable-Baselines3).  Actions of
        either dtype are taken to float64 and the step is computed in float64.
    frame_size : int, optional
        Side of the rendered frames in pixels.

    Notes
    -----
    **Spaces.**  Observation: the learner's ``[prey - self, other - self]``, minimal images,
    ``Box(-L/2, L/2, (4,), dtype)``.  Action: the learner's move.  Reward: the learner's
    reward of §3.2 (the same as the partner's).  A capture terminates the episode; reaching
    ``config.max_steps`` truncates it (a capture on the last step is a termination only).

    **Random streams.**  ``reset(seed=s)`` re-seeds the task's generator as
    ``np.random.default_rng(s)``, the stream of :class:`chasebook.ChaseEnv` (the same start
    positions and noise for the same seed), which is also this environment's ``np_random``; the
    partner's generator (used by the random partner and passed to a callable one) is re-seeded
    from the second stream ``SeedSequence(s).spawn(1)[0]``.  ``reset()`` keeps both.

    **A step.**  The partner picks its action from its observation of the same positions the
    learner saw; then the step is that of :class:`chasebook.ChaseEnv`.  ``info`` holds the keys
    of :class:`chasebook.ChaseEnv`'s infos, ``partner_action``, ``projected`` and
    ``projections``.
    """

    metadata = {"render_modes": ["ansi", "rgb_array", "human"], "render_fps": 10}

    def __init__(self, config: ChaseConfig | None = None, *, learner: str = "A",
                 partner: Any = "heuristic", seed: int | None = None,
                 render_mode: str | None = None, action_space: str = "box",
                 out_of_disc: str = DEFAULT_OUT_OF_DISC, dtype: Any = np.float64,
                 frame_size: int | None = None) -> None:
        if learner not in _INDEX:
            raise ValueError(f"learner must be 'A' or 'B', got {learner!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        check_action_space(action_space)
        check_out_of_disc(out_of_disc)
        self.dtype = space_dtype(dtype)
        self.chase_env = ChaseEnv(config, seed=seed,
                                  render_mode="ansi" if render_mode == "ansi" else None)
        self.config = self.chase_env.config
        require_simultaneous(self.config, "ChaseSingleAgentEnv")
        self.learner = learner
        self.render_mode = render_mode
        self.out_of_disc = out_of_disc
        self._me = AGENTS[_INDEX[learner]]
        self._other = AGENTS[1 - _INDEX[learner]]
        self._partner = self._partner_function(partner)
        self.partner = partner
        half = 0.5 * self.config.world_size
        m = self.config.max_move
        self.observation_space = spaces.Box(-half, half, shape=(4,), dtype=self.dtype)
        self.action_space = (spaces.Box(-m, m, shape=(2,), dtype=self.dtype)
                             if action_space == "box" else Disc(m, dtype=self.dtype))
        self.partner_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        self._np_random = self.chase_env.np_random
        self._obs: dict[str, np.ndarray] | None = None
        self._projections = 0
        self._frames = EpisodeFrames(self.config, frame_size)
        self._window: HumanWindow | None = None

    def _partner_function(self, partner: Any) -> Callable[[dict[str, np.ndarray]], np.ndarray]:
        """``observations dict -> the partner's action (2,)``
        (:func:`chasebook.envs.policies.partner_function`, drawing from the current
        ``partner_rng``)."""
        return partner_function(partner, self._other, self.config, lambda: self.partner_rng,
                                dtype=self.dtype)

    # --------------------------------------------------------------------------------- API
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``options={"positions": (3, 2)}`` sets the start positions."""
        super().reset(seed=seed)
        if seed is not None:
            self.partner_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        obs, infos = self.chase_env.reset(seed=seed, options=options)
        self._np_random = self.chase_env.np_random
        self._obs = obs
        self._projections = 0
        self._frames.start(self.chase_env.state())
        if self.render_mode == "human":
            self.render()
        return obs[self._me].astype(self.dtype), dict(infos[self._me], partner_action=None,
                                                      projected=False, projections=0)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._obs is None:
            raise RuntimeError("ChaseSingleAgentEnv.step() called before reset(); "
                               "call reset() first")
        mine, projected = action_in_disc(action, f"the learner (chaser {self.learner})",
                                         self.config.max_move, self.out_of_disc)
        partner_action = np.array(self._partner(self._obs), dtype=np.float64)
        obs, rewards, terms, truncs, infos = self.chase_env.step(
            {self._me: mine, self._other: partner_action})
        self._obs = obs
        self._projections += int(projected)
        self._frames.add(self.chase_env.state(), terms[self._me])
        if self.render_mode == "human":
            self.render()
        info = dict(infos[self._me], partner_action=partner_action, projected=projected,
                    projections=self._projections)
        return (obs[self._me].astype(self.dtype), float(rewards[self._me]),
                bool(terms[self._me]), bool(truncs[self._me]), info)


class CaptureAwareTimeLimit(gymnasium.wrappers.TimeLimit):
    """Gymnasium's ``TimeLimit`` at the environment's ``config.max_steps``, which never marks a
    capture as truncated.

    The chase truncates itself at ``config.max_steps``; this wrapper declares that cap where
    Gymnasium's tools look for it (``env.spec.max_episode_steps``, ``isinstance(...,
    TimeLimit)``) and truncates at the same step, except that a capture on the last step stays
    a termination only, as in :class:`chasebook.ChaseEnv`.
    """

    def __init__(self, env: ChaseSingleAgentEnv) -> None:
        super().__init__(env, int(env.unwrapped.config.max_steps))

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        self._elapsed_steps += 1
        if self._elapsed_steps >= self._max_episode_steps and not terminated:
            truncated = True
        return observation, reward, terminated, truncated, info


def make_single_agent_env(config: ChaseConfig | None = None, **options: Any
                          ) -> CaptureAwareTimeLimit:
    """``ChaseSingleAgentEnv(config, **options)`` inside :class:`CaptureAwareTimeLimit`: what
    ``gymnasium.make(ENV_ID, ...)`` makes (before its checker and order enforcer).

    The cap follows ``config.max_steps`` (200 by default): for another cap, pass
    ``config=ChaseConfig(max_steps=...)``.  ``gymnasium.make``'s own ``max_episode_steps``
    adds a second, outer ``TimeLimit``, which ends episodes earlier than the task would.
    """
    return CaptureAwareTimeLimit(ChaseSingleAgentEnv(config, **options))


register_envs()

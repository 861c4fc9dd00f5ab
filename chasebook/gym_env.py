"""The chase task as a single-agent Gymnasium ``Env``: one chaser learns, the other follows a
given policy (optional extra ``chasebook[pettingzoo]``).

Single-agent libraries (Stable-Baselines3, CleanRL's scripts, ...) expect one
``gymnasium.Env``.  :class:`ChaseSingleAgentEnv` is the chase of §3.1-3.2 of Tamakoshi & Ishii
(2002) seen by one chaser, the *learner* (A by default); the other chaser, the *partner*, is part
of the environment and acts by a fixed policy: the hand-written heuristic, the random policy, a
trained chasebook agent (:class:`chasebook.QAgent`, acting greedily) or any function.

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
    raise ImportError("chasebook.gym_env needs Gymnasium: "
                      "pip install chasebook[pettingzoo]") from exc

from chasebook.baselines import heuristic_policy, random_policy
from chasebook.chase import AGENTS, ChaseEnv, require_simultaneous
from chasebook.config import ChaseConfig
from chasebook.pettingzoo_env import ACTION_SPACES, OUT_OF_DISC, Disc, action_in_disc
from chasebook.render import EpisodeFrames, HumanWindow, RenderModes

__all__ = ["ChaseSingleAgentEnv", "PARTNER_POLICIES", "ENV_ID"]

PARTNER_POLICIES: tuple[str, ...] = ("heuristic", "random")
"""the partner policies that can be named by a string"""

_INDEX = {"A": 0, "B": 1}


class ChaseSingleAgentEnv(RenderModes, gymnasium.Env):
    """One chaser learns; the other is part of the environment (a ``gymnasium.Env``).

    Parameters
    ----------
    config : ChaseConfig, optional
        Task parameters; ``ChaseConfig()`` if omitted.
    learner : {"A", "B"}
        Which chaser the agent controls.
    partner : "heuristic", "random", agent or callable
        The other chaser's policy: :func:`chasebook.heuristic_policy`,
        :func:`chasebook.random_policy`, an object with ``greedy(observation) -> (action,
        value)`` (a :class:`chasebook.QAgent`, e.g. ``train(...).agents()[1]``), or a function
        ``partner(observation, rng) -> action`` of the partner's own observation ``(4,)`` and
        the environment's partner generator.
    seed : int, optional
        Seed of the environment's generators (as ``reset(seed=...)``).
    render_mode : {None, "ansi", "rgb_array", "human"}, optional
        As :class:`chasebook.pettingzoo_env.ChaseParallelEnv`.
    action_space : {"box", "disc"}
        ``Box(-max_move, max_move, (2,), float64)`` (the default) or
        :class:`chasebook.pettingzoo_env.Disc`.
    out_of_disc : {"error", "project"}
        What a learner's action with ``|a| > max_move`` does: ``ValueError`` (the default), or
        scaled onto the rim and reported in ``info["projected"]`` / ``info["projections"]``.  A
        library that samples the Box (its corners lie outside the disc) needs ``"project"``.
    frame_size : int, optional
        Side of the rendered frames in pixels.

    Notes
    -----
    **Spaces.**  Observation: the learner's ``[prey - self, other - self]``, minimal images,
    ``Box(-L/2, L/2, (4,), float64)``.  Action: the learner's move.  Reward: the learner's
    reward of §3.2 (the same as the partner's).  A capture terminates the episode; reaching
    ``config.max_steps`` truncates it.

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
                 out_of_disc: str = "error", frame_size: int | None = None) -> None:
        if learner not in _INDEX:
            raise ValueError(f"learner must be 'A' or 'B', got {learner!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        if action_space not in ACTION_SPACES:
            raise ValueError(f"action_space must be one of {list(ACTION_SPACES)}, "
                             f"got {action_space!r}")
        if out_of_disc not in OUT_OF_DISC:
            raise ValueError(f"out_of_disc must be one of {list(OUT_OF_DISC)}, "
                             f"got {out_of_disc!r}")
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
        self.observation_space = spaces.Box(-half, half, shape=(4,), dtype=np.float64)
        self.action_space = (spaces.Box(-m, m, shape=(2,), dtype=np.float64)
                             if action_space == "box" else Disc(m))
        self.partner_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        self._np_random = self.chase_env.np_random
        self._obs: dict[str, np.ndarray] | None = None
        self._projections = 0
        self._frames = EpisodeFrames(self.config, frame_size)
        self._window: HumanWindow | None = None

    def _partner_function(self, partner: Any) -> Callable[[dict[str, np.ndarray]], np.ndarray]:
        """``observations dict -> the partner's action (2,)``."""
        other, config = self._other, self.config
        if isinstance(partner, str):
            if partner == "heuristic":
                return lambda obs: heuristic_policy(obs, config)[other]
            if partner == "random":
                return lambda obs: random_policy(obs, self.partner_rng, config)[other]
            raise ValueError(f"partner must be one of {list(PARTNER_POLICIES)}, an agent with "
                             f"greedy(obs) or a callable, got {partner!r}")
        if callable(getattr(partner, "greedy", None)):
            return lambda obs: partner.greedy(obs[other])[0]
        if callable(partner):
            return lambda obs: partner(obs[other].copy(), self.partner_rng)
        raise TypeError(f"partner must be one of {list(PARTNER_POLICIES)}, an agent with "
                        f"greedy(obs) (e.g. chasebook.QAgent) or a callable, "
                        f"got {type(partner).__name__}")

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
        return obs[self._me].copy(), dict(infos[self._me], partner_action=None,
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
        return (obs[self._me].copy(), float(rewards[self._me]), bool(terms[self._me]),
                bool(truncs[self._me]), info)



ENV_ID = "chasebook/Chase-v0"
"""Gymnasium id of :class:`ChaseSingleAgentEnv`, registered when this module is imported:
``gymnasium.make("chasebook.gym_env:chasebook/Chase-v0", partner="random")`` imports it
and makes the environment (it truncates itself at ``config.max_steps``, so no ``TimeLimit`` is
added)"""

if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point=ChaseSingleAgentEnv, disable_env_checker=False)

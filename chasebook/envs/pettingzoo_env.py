"""The chase task as a PettingZoo ``ParallelEnv`` (optional extra ``chasebook[pettingzoo]``).

:class:`ChaseParallelEnv` wraps :class:`chasebook.task.env.ChaseEnv` (§3.1-3.2 of Tamakoshi &
Ishii (2002)) with standard Gymnasium spaces, so that PettingZoo's own API tests pass and the
usual tools can drive it: SuperSuit's wrappers and vector environments, Gymnasium's flattening
utilities, ``render_mode="rgb_array"`` frames for video.

* **Agents** ``chaser_0`` (the paper's chaser A) and ``chaser_1`` (chaser B), PettingZoo's
  ``<descriptor>_<number>`` form; :data:`CHASER_OF` maps them to ``"A"``/``"B"`` and
  :data:`PACKAGE_AGENT` to the names :class:`chasebook.ChaseEnv` uses (``chaser_A``/``chaser_B``).
* **Observation space** ``Box(-L/2, L/2, (4,), dtype)``: the minimal-image relative positions
  ``[prey - self, other - self]`` of §3.1.
* **Action space** ``Box(-max_move, max_move, (2,), dtype)`` by default, a square around the
  disc ``|a| <= max_move`` of §3.1, which stays the rule of the task; ``action_space="disc"``
  gives :class:`Disc` instead, whose ``sample()`` draws uniformly in the disc.
* **An action outside the disc** (``|a| > max_move``, e.g. a corner of the Box) is handled as
  ``out_of_disc`` says, never silently: ``"project"`` (the default, so that every element of
  the declared Box is a valid action) scales it back onto the rim, ``a * max_move / |a|``, and
  reports it in ``infos[agent]["projected"]`` (this step) and ``infos[agent]["projections"]``
  (this episode so far); ``"error"`` (the rule of :class:`chasebook.ChaseEnv` and the training
  functions) raises ``ValueError`` naming the agent.  An action inside the disc is taken as it
  is, bit for bit.  A non-finite action or one of the wrong shape is always an error.
* **dtype** ``float64`` (the default) or ``float32`` (for Stable-Baselines3 and PyTorch): the
  dtype of the observation and action spaces and of the observations handed out.  Actions of
  either dtype are taken to float64, and the step is :class:`chasebook.ChaseEnv`'s, in float64;
  ``state()`` and ``state_space`` stay float64 (positions, not an input of the learners).

:class:`Disc` lives in :mod:`chasebook.envs.spaces` (it needs Gymnasium only) and is re-exported
here; it is registered with Gymnasium's ``flatten``/``unflatten``/``flatdim``/``flatten_space``
(it flattens to ``Box(-r, r, (2,))``) and with the vector utilities ``batch_space``/``iterate``/
``concatenate``/``create_empty_array``, so SuperSuit's vector environments accept it too.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("chasebook.envs.pettingzoo_env needs PettingZoo and Gymnasium: "
                      "pip install chasebook[pettingzoo]") from exc

from chasebook.base.config import ChaseConfig
from chasebook.envs.options import (ACTION_SPACES, DEFAULT_OUT_OF_DISC, DTYPES, OUT_OF_DISC,
                                    action_in_disc, check_action_space, check_out_of_disc,
                                    space_dtype)
from chasebook.envs.render import EpisodeFrames, RenderModes
from chasebook.envs.spaces import Disc
from chasebook.task.actions import require_simultaneous
from chasebook.task.baselines import PARALLEL_AGENTS
from chasebook.task.chase import AGENTS
from chasebook.task.env import ChaseEnv

__all__ = ["Disc", "ChaseParallelEnv", "AGENT_NAMES", "CHASER_OF", "PACKAGE_AGENT",
           "OUT_OF_DISC", "DEFAULT_OUT_OF_DISC", "ACTION_SPACES", "DTYPES", "action_in_disc"]

AGENT_NAMES: tuple[str, str] = PARALLEL_AGENTS
"""PettingZoo names of the two chasers: ``chaser_0`` is A, ``chaser_1`` is B (defined in
:mod:`chasebook.task.baselines`, whose policies take these keys too)"""

CHASER_OF: dict[str, str] = {"chaser_0": "A", "chaser_1": "B"}
"""which of the paper's chasers each PettingZoo agent is"""

PACKAGE_AGENT: dict[str, str] = dict(zip(AGENT_NAMES, AGENTS))
"""the name of each PettingZoo agent in :class:`chasebook.ChaseEnv` (``chaser_A``/``chaser_B``)"""


# -------------------------------------------------------------------------- environment
class ChaseParallelEnv(RenderModes, ParallelEnv):
    """PettingZoo parallel environment of the chase task (wraps :class:`ChaseEnv`).

    Parameters
    ----------
    config : ChaseConfig, optional
        Task parameters; ``ChaseConfig()`` if omitted.
    seed : int, optional
        Seed of the wrapped environment's generator.
    render_mode : {None, "ansi", "rgb_array", "human"}, optional
        ``"ansi"``: :meth:`render` returns a line of text; ``"rgb_array"``: an
        ``(frame_size, frame_size, 3)`` uint8 frame (:class:`chasebook.envs.render.FrameRenderer`);
        ``"human"``: the frame is shown in a matplotlib window after every reset and step.
    action_space : {"box", "disc"}
        ``Box(-max_move, max_move, (2,))`` (the default) or :class:`Disc`.
    out_of_disc : {"project", "error"}
        What an action with ``|a| > max_move`` does (see the module notes): projected onto the
        rim and reported in the infos (the default), or ``ValueError``.
    dtype : {"float64", "float32"} or numpy dtype
        Of the observation and action spaces and the observations (float64 by default;
        ``"float32"`` for Stable-Baselines3).  The step is computed in float64 either way.
    frame_size : int
        Side of the rendered frames in pixels.

    Notes
    -----
    ``chaser_0`` is the paper's chaser A and ``chaser_1`` chaser B (:data:`CHASER_OF`).  The
    random stream, the order of events in a step and the rewards are those of :class:`ChaseEnv`
    (the same seed gives the same episode).  Unlike :class:`ChaseEnv`, ``agents`` is emptied
    when an episode ends, as PettingZoo expects.  ``reset(options=...)`` forwards only the
    ``"positions"`` key and ignores any other (PettingZoo's API test passes arbitrary options);
    :class:`ChaseEnv` itself rejects unknown keys.  Infos carry the keys of :class:`ChaseEnv`'s
    infos plus ``projected`` and ``projections``.  The policies of :mod:`chasebook.task.baselines`
    take this environment's observations dict as it is (``heuristic_policy(obs, config)``
    returns actions keyed ``chaser_0``/``chaser_1``).
    """

    metadata = {"name": "chase_v1", "render_modes": ["ansi", "rgb_array", "human"],
                "render_fps": 10, "is_parallelizable": True}

    def __init__(self, config: ChaseConfig | None = None, seed: Any = None,
                 render_mode: str | None = None, *, action_space: str = "box",
                 out_of_disc: str = DEFAULT_OUT_OF_DISC, dtype: Any = np.float64,
                 frame_size: int | None = None) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        check_action_space(action_space)
        check_out_of_disc(out_of_disc)
        self.dtype = space_dtype(dtype)
        self.chase_env = ChaseEnv(config, seed=seed,
                                  render_mode="ansi" if render_mode == "ansi" else None)
        self.config = self.chase_env.config
        require_simultaneous(self.config, "ChaseParallelEnv")
        self.render_mode = render_mode
        self.out_of_disc = out_of_disc
        self.possible_agents = list(AGENT_NAMES)
        self.agents: list[str] = []
        half = 0.5 * self.config.world_size
        m = self.config.max_move
        self.observation_spaces = {
            agent: spaces.Box(-half, half, shape=(4,), dtype=self.dtype) for agent in AGENT_NAMES}
        if action_space == "box":
            self.action_spaces = {agent: spaces.Box(-m, m, shape=(2,), dtype=self.dtype)
                                  for agent in AGENT_NAMES}
        else:
            self.action_spaces = {agent: Disc(m, dtype=self.dtype) for agent in AGENT_NAMES}
        self.state_space = spaces.Box(0.0, self.config.world_size, shape=(3, 2),
                                      dtype=np.float64)
        self._frames = EpisodeFrames(self.config, frame_size)
        self._window = None
        self._projections = dict.fromkeys(AGENT_NAMES, 0)

    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        return self.action_spaces[agent]

    # --------------------------------------------------------------------------------- API
    def reset(self, seed: int | None = None, options: Mapping[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        forwarded = None
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"options must be a dict (such as {{'positions': array (3, 2)}}) "
                            f"or None, got {type(options).__name__} {options!r:.60}")
        if options is not None and "positions" in options:
            forwarded = {"positions": options["positions"]}
        obs, infos = self.chase_env.reset(seed=seed, options=forwarded)
        self.agents = list(AGENT_NAMES)
        self._projections = dict.fromkeys(AGENT_NAMES, 0)
        self._frames.start(self.chase_env.state())
        out_infos = {agent: dict(infos[PACKAGE_AGENT[agent]], projected=False, projections=0)
                     for agent in AGENT_NAMES}
        if self.render_mode == "human":
            self.render()
        return self._observations(obs), out_infos

    def step(self, actions: Mapping[str, Any]):
        if not isinstance(actions, Mapping):
            raise TypeError(f"actions must be a dict keyed by agent name {list(AGENT_NAMES)}, "
                            f"got {type(actions).__name__}")
        missing = [agent for agent in AGENT_NAMES if agent not in actions]
        extra = sorted(str(key) for key in actions if key not in AGENT_NAMES)
        if missing or extra:
            what = (f"no entry for agent(s) {missing}" if missing
                    else f"unknown agent key(s) {extra}")
            raise ValueError(f"actions has {what}; expected exactly the keys "
                             f"{list(AGENT_NAMES)} (chaser_0 is A, chaser_1 is B)")
        checked, projected = {}, {}
        for agent in AGENT_NAMES:
            checked[PACKAGE_AGENT[agent]], projected[agent] = action_in_disc(
                actions[agent], agent, self.config.max_move, self.out_of_disc)
        obs, rewards, terminations, truncations, infos = self.chase_env.step(checked)
        for agent in AGENT_NAMES:
            self._projections[agent] += int(projected[agent])
        self._frames.add(self.chase_env.state(), terminations[AGENTS[0]])
        if self.chase_env.done:
            self.agents = []
        out_infos = {agent: dict(infos[PACKAGE_AGENT[agent]], projected=projected[agent],
                                 projections=self._projections[agent])
                     for agent in AGENT_NAMES}
        if self.render_mode == "human":
            self.render()
        return (self._observations(obs), self._renamed(rewards), self._renamed(terminations),
                self._renamed(truncations), out_infos)

    def _observations(self, obs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The package's float64 observations, renamed and in the spaces' dtype (copies)."""
        return {agent: obs[PACKAGE_AGENT[agent]].astype(self.dtype) for agent in AGENT_NAMES}

    @staticmethod
    def _renamed(values: Mapping[str, Any]) -> dict[str, Any]:
        return {agent: values[PACKAGE_AGENT[agent]] for agent in AGENT_NAMES}

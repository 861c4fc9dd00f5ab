"""Two hand-made policies for the chase task, the yardsticks for the learned chasers.

* :func:`random_policy` moves each chaser uniformly within its unit disc of actions (§3.1 of
  Tamakoshi & Ishii (2002)): what the learners do before they have learned anything useful.
* :func:`heuristic_policy` is a hand-written cooperative strategy that aims for the case-1
  geometry of §3.2 ("two chasers ... attack a prey from both sides", §3.1): A closes in on the
  prey from its own side, B goes round to the far side.

Both take the chasers' observations only (each chaser uses its own row), in any form the
environments use: a dict ``{"chaser_A": (4,), "chaser_B": (4,)}`` of :class:`chasebook.ChaseEnv`,
a dict ``{"chaser_0": (4,), "chaser_1": (4,)}`` of the PettingZoo view
(:class:`chasebook.envs.pettingzoo_env.ChaseParallelEnv`, ``chaser_0`` being A), each returning a
dict of ``(2,)`` actions with the same keys, or an array ``(..., 2, 4)`` with rows A, B (returns
``(..., 2, 2)``; SuperSuit's vector rows ``(2 n, 4)`` are ``(n, 2, 4)`` once reshaped).

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from chasebook.base.config import ChaseConfig
from chasebook.task.chase import AGENTS, minimal_image, uniform_disc_from_uniforms, vector_norm

__all__ = ["random_policy", "heuristic_policy", "HEURISTIC_NEAR", "PARALLEL_AGENTS"]

HEURISTIC_NEAR = 0.3
"""distance from the prey at which the heuristic chasers aim to stand.  Both at 0.3 on opposite
sides is case 1 with capture probability exp(-0.6) = 0.55 per step"""


PARALLEL_AGENTS: tuple[str, str] = ("chaser_0", "chaser_1")
"""the PettingZoo view's names of chasers A and B
(:data:`chasebook.envs.pettingzoo_env.AGENT_NAMES`)"""


def _dict_keys(observations: Mapping) -> tuple[str, str]:
    """Which names a dict of observations uses: :data:`chasebook.AGENTS` or
    :data:`PARALLEL_AGENTS` (``ValueError`` if neither pair, or both, is complete)."""
    package = all(agent in observations for agent in AGENTS)
    parallel = all(agent in observations for agent in PARALLEL_AGENTS)
    if package and parallel:
        raise ValueError(f"observations has entries for both {list(AGENTS)} and "
                         f"{list(PARALLEL_AGENTS)}: which are A and B is ambiguous")
    if package:
        return AGENTS
    if parallel:
        return PARALLEL_AGENTS
    present = sorted(str(key) for key in observations)
    raise ValueError(f"observations has no entry for agent(s) "
                     f"{[agent for agent in AGENTS if agent not in observations]}: expected "
                     f"the keys {list(AGENTS)} (chasebook.ChaseEnv) or {list(PARALLEL_AGENTS)} "
                     f"(the PettingZoo view), got {present}")


def _as_array(observations: Any, config: ChaseConfig | None
              ) -> tuple[np.ndarray, tuple[str, str] | None, ChaseConfig]:
    """The observations as an array (..., 2, 4), the dict keys they came with (None for an
    array), and the config (``ChaseConfig()`` if None)."""
    config = ChaseConfig() if config is None else config
    if isinstance(observations, Mapping):
        keys = _dict_keys(observations)
        obs = np.stack([np.asarray(observations[agent], dtype=np.float64) for agent in keys])
        if obs.shape != (2, 4):
            raise ValueError(f"each observation must have shape (4,), got {obs.shape[1:]}")
        return obs, keys, config
    obs = np.asarray(observations, dtype=np.float64)
    if obs.shape[-2:] != (2, 4):
        raise ValueError(f"observations must be a dict of (4,) arrays or an array of shape "
                         f"(..., 2, 4), got shape {obs.shape}")
    return obs, None, config


def _as_output(actions: np.ndarray, keys: tuple[str, str] | None
               ) -> dict[str, np.ndarray] | np.ndarray:
    if keys is not None:
        return {agent: actions[i].copy() for i, agent in enumerate(keys)}
    return actions


def random_policy(observations: Any, rng: np.random.Generator,
                  config: ChaseConfig | None = None) -> dict[str, np.ndarray] | np.ndarray:
    """Actions uniform in the disc ``|a| <= max_move`` (§3.1 of Tamakoshi & Ishii (2002)).

    Parameters
    ----------
    observations : dict or array_like (..., 2, 4)
        Used only for its form and batch shape (a dict keyed ``chaser_A``/``chaser_B`` or
        ``chaser_0``/``chaser_1``).
    rng : numpy.random.Generator
        One call ``rng.random(batch_shape + (2, 2))`` per call (``(2, 2)`` for a dict): row ``i``
        is chaser ``i``'s ``(radius_u, angle_u)``, mapped by
        :func:`chasebook.task.chase.uniform_disc_from_uniforms` to
        ``max_move * sqrt(radius_u) * (cos, sin)(2 pi angle_u)``.
    config : ChaseConfig, optional
        Uses ``max_move``; ``ChaseConfig()`` if omitted.

    Returns
    -------
    dict of str to numpy.ndarray (2,), or numpy.ndarray (..., 2, 2)
        Same form as ``observations``.
    """
    obs, keys, config = _as_array(observations, config)
    u = rng.random(obs.shape[:-1] + (2,))
    return _as_output(uniform_disc_from_uniforms(u[..., 0], u[..., 1], config.max_move), keys)


def _unit(v: np.ndarray) -> np.ndarray:
    length = vector_norm(v)
    return np.where((length > 0)[..., None], v / np.where(length > 0, length, 1.0)[..., None],
                    0.0)


def _move_toward(offset: np.ndarray, max_move: float) -> np.ndarray:
    """The move of length ``min(max_move, |offset|)`` along ``offset`` (zero if ``offset`` is)."""
    length = vector_norm(offset)
    scale = np.where(length > 0, np.minimum(max_move, length) / np.where(length > 0, length, 1.0),
                     0.0)
    return offset * scale[..., None]


def heuristic_policy(observations: Any, config: ChaseConfig | None = None,
                     near: float = HEURISTIC_NEAR) -> dict[str, np.ndarray] | np.ndarray:
    """A hand-written cooperative strategy aiming for case 1 of §3.2 of Tamakoshi & Ishii (2002).

    Chaser A heads for the point ``prey + near * unit(A - prey)`` (``near`` from the prey on A's
    own side); chaser B heads for ``prey + near * unit(prey - A)`` (``near`` from the prey on the
    far side from A).  Each moves straight toward its target by ``min(max_move, distance)``, so
    it never overshoots; a chaser on its target (or on the prey, where the direction is
    undefined) does not move.  Reaching both targets puts A, prey and B on a line with
    ``D_pA = near < D_AB = 2 near``: case 1, capture probability ``exp(-2 near)``.

    Each chaser uses only its own observation: A's ``prey - A``; B's ``prey - B`` and ``A - B``
    (from which ``prey - A`` is the minimal image of their difference).

    Parameters
    ----------
    observations : dict or array_like (..., 2, 4)
        As returned by :class:`chasebook.task.env.ChaseEnv`, by the PettingZoo view (keys
        ``chaser_0``/``chaser_1``) or by :func:`chasebook.task.chase.observations`.
    config : ChaseConfig, optional
        Uses ``max_move`` and ``world_size``; ``ChaseConfig()`` if omitted.
    near : float
        Distance from the prey of both targets.

    Returns
    -------
    dict of str to numpy.ndarray (2,), or numpy.ndarray (..., 2, 2)
        Same form as ``observations``.
    """
    obs, keys, config = _as_array(observations, config)
    a_to_prey = obs[..., 0, 0:2]
    b_to_prey = obs[..., 1, 0:2]
    b_to_a = obs[..., 1, 2:4]
    # A's target relative to A: prey + near * unit(A - prey) - A
    target_a = a_to_prey - near * _unit(a_to_prey)
    # B's target relative to B: prey + near * unit(prey - A) - B
    a_to_prey_seen_by_b = minimal_image(b_to_prey - b_to_a, config.world_size)
    target_b = b_to_prey + near * _unit(a_to_prey_seen_by_b)
    actions = np.stack([_move_toward(target_a, config.max_move),
                        _move_toward(target_b, config.max_move)], axis=-2)
    return _as_output(actions, keys)

"""Potential-based reward shaping of the chase (Ng, Harada & Russell 1999), for deep-RL learners.

``F = beta Phi(s') - Phi(s)`` is added to each reward, with ``Phi(s) = -|prey - self| / L`` (the
learner's minimal-image distance to the prey over the side of the torus) and ``Phi = 0`` at a
capture (the absorbing state; a step cut by the cap keeps ``Phi(s')``, as it bootstraps).  With
the learner's own discount ``beta`` such an ``F`` leaves the optimal policies unchanged.
:func:`shaped_env` wraps the single-agent Gymnasium view (optional extra ``[gymnasium]``),
:func:`vec_shaping` an SB3 vector environment of either route (optional extra ``[drl]``); the
defaults are those of the book's headline configuration.

References
----------
Ng, A. Y., Harada, D. & Russell, S. (1999). Policy invariance under reward transformations:
theory and application to reward shaping. *ICML* 16, 278-287.
"""

from __future__ import annotations

import functools

import numpy as np

from chasebook.base.config import ChaseConfig
from chasebook.task.chase import vector_norm

__all__ = ["potential", "shaping_reward", "shaped_env", "vec_shaping"]

CONFIG = ChaseConfig.headline()
"""the configuration whose discount and world size are the defaults"""


def potential(obs, world_size: float = CONFIG.world_size) -> np.ndarray:
    """``Phi(s) = -|prey - self| / L`` of observations ``(..., 4)`` (``[prey - self, other -
    self]``, minimal images): in ``[-1/sqrt(2), 0]``."""
    obs = np.asarray(obs, dtype=np.float64)
    return -vector_norm(obs[..., :2]) / world_size


def shaping_reward(obs, next_obs, terminated, beta: float = CONFIG.beta,
                   world_size: float = CONFIG.world_size) -> np.ndarray:
    """``F = beta Phi(s') - Phi(s)``, with ``Phi(s') = 0`` where ``terminated`` (a capture:
    the absorbing state has potential 0, which keeps the optimal policies of the episodic task
    unchanged).  Over an episode the discounted sum of ``F`` telescopes to ``beta^T Phi(s_T) -
    Phi(s_0)`` (``Phi(s_T) = 0`` after a capture)."""
    after = np.where(np.asarray(terminated, dtype=bool), 0.0, potential(next_obs, world_size))
    return beta * after - potential(obs, world_size)


@functools.lru_cache(maxsize=None)
def _shaping_wrapper() -> type:
    import gymnasium  # optional extra [gymnasium]

    class PotentialShaping(gymnasium.Wrapper):
        """Adds :func:`shaping_reward` to each reward of the single-agent view;
        ``info["unshaped_reward"]`` and ``info["shaping"]`` keep the parts."""

        def __init__(self, env, beta: float | None = None) -> None:
            super().__init__(env)
            config = env.unwrapped.config
            self.beta = config.beta if beta is None else float(beta)
            self.world_size = config.world_size
            self._last = None

        def reset(self, **kwargs):
            obs, info = self.env.reset(**kwargs)
            self._last = obs
            return obs, info

        def step(self, action):
            obs, reward, terminated, truncated, info = self.env.step(action)
            f = float(shaping_reward(self._last, obs, terminated, self.beta, self.world_size))
            self._last = obs
            info = dict(info, unshaped_reward=reward, shaping=f)
            return obs, reward + f, terminated, truncated, info

    return PotentialShaping


def shaped_env(env, beta: float | None = None):
    """``env`` (the single-agent Gymnasium view, or a wrapper of it) with potential-based
    shaping (:func:`shaping_reward`; ``beta`` defaults to the env's ``config.beta``)."""
    return _shaping_wrapper()(env, beta)


@functools.lru_cache(maxsize=None)
def _vec_shaping_class() -> type:
    from stable_baselines3.common.vec_env import VecEnvWrapper  # optional extra [drl]

    def _next_and_terminated(obs, dones, infos):
        after, terminated = np.array(obs, dtype=np.float64), np.zeros(len(dones), dtype=bool)
        for i in np.flatnonzero(dones):
            after[i] = infos[i]["terminal_observation"]
            terminated[i] = not infos[i].get("TimeLimit.truncated", False)
        return after, terminated

    class VecPotentialShaping(VecEnvWrapper):
        """:func:`shaping_reward` on every row of an SB3 vector of the chase
        (each row's observation is its own chaser's); the last observation of an ending row
        is its ``info["terminal_observation"]``."""

        def __init__(self, venv, beta: float, world_size: float) -> None:
            super().__init__(venv)
            self.beta, self.world_size, self._last = float(beta), float(world_size), None

        def reset(self):
            obs = self.venv.reset()
            self._last = np.array(obs, dtype=np.float64)
            return obs

        def step_wait(self):
            obs, rewards, dones, infos = self.venv.step_wait()
            after, terminated = _next_and_terminated(obs, dones, infos)
            f = shaping_reward(self._last, after, terminated, self.beta, self.world_size)
            self._last = np.array(obs, dtype=np.float64)
            return obs, (rewards + f).astype(np.float32), dones, infos

    return VecPotentialShaping


def vec_shaping(venv, beta: float = CONFIG.beta, world_size: float = CONFIG.world_size):
    """An SB3 ``VecEnv`` of either route with potential-based shaping on every row."""
    return _vec_shaping_class()(venv, beta, world_size)

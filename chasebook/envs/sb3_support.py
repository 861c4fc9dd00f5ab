"""Stable-Baselines3 on the chase: vector environments that seed and truncate as SB3 expects
(optional extra ``chasebook[drl]``).

Two routes, one function each; both return a ``stable_baselines3.common.vec_env.VecEnv`` with
float32 spaces (SB3's recommendation; the steps are still computed in float64) and the
defaults of the views (:mod:`chasebook.envs.options`: the ``Box`` action space, actions outside
the disc projected onto its rim and reported in the infos):

* :func:`single_agent_vec_env`: one chaser learns, the other is a fixed partner
  (:class:`chasebook.envs.gym_env.ChaseSingleAgentEnv` through ``gymnasium.make`` and SB3's own
  ``make_vec_env``: copy ``i`` is reset with ``seed + i``, episode statistics by ``Monitor``);
* :func:`shared_policy_vec_env`: both chasers act by one shared policy, the route of
  SuperSuit's tutorials (``pettingzoo_env_to_vec_env_v1`` and ``concat_vec_envs_v1`` over
  :class:`chasebook.envs.pettingzoo_env.ChaseParallelEnv`), with SuperSuit's SB3 wrapper replaced
  by :class:`ChaseVecEnv`, because that wrapper breaks two of SB3's contracts: it has no
  ``seed`` (``PPO(..., seed=0)`` fails with ``'ConcatVecEnv' object has no attribute
  'seed'``), and it folds the truncation at ``config.max_steps`` into ``done`` without
  ``info["TimeLimit.truncated"]``, so SB3 would treat the cap as a true ending and not
  bootstrap from ``info["terminal_observation"]``.  A third trap is SuperSuit's own: when a
  copy restarts, the infos of its new episode's reset overwrite those of the step that ended
  the old one (``info["captured"]`` of the capturing step reads ``False``); the rows built here
  keep the reset's infos apart, in ``reset_infos``, as SB3's own vector environments do.

::

    from stable_baselines3 import PPO
    from chasebook.envs.sb3_support import shared_policy_vec_env

    vec = shared_policy_vec_env(copies=8, seed=0)      # 16 rows: (chaser_0, chaser_1) x 8
    model = PPO("MlpPolicy", vec, seed=0).learn(100_000)
    # record_episode("shared.gif", model, dtype="float32") plays both chasers by it

Importing this module needs none of SB3, PyTorch, PettingZoo or SuperSuit; each function
raises an ``ImportError`` naming the extra when what it needs is missing.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np

from chasebook.base.checks import check_int
from chasebook.base.config import ChaseConfig

__all__ = ["DRL_EXTRA", "RESET_INFO", "sb3_available", "single_agent_vec_env",
           "shared_policy_vec_env", "ChaseVecEnv"]

DRL_EXTRA = "pip install 'chasebook[drl]'"
"""how to install what this module needs (with a CPU build of torch, see ``pyproject.toml``)"""


def sb3_available() -> bool:
    """Whether Stable-Baselines3 (and so PyTorch) can be imported."""
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        return False
    return True


def _require(what: str) -> None:
    """``ImportError`` naming the extra unless SB3, PettingZoo, SuperSuit and Gymnasium import."""
    missing = []
    for module in ("stable_baselines3", "gymnasium", "pettingzoo", "supersuit"):
        try:
            __import__(module)
        except ImportError:
            missing.append(module)
    if missing:
        raise ImportError(f"chasebook.envs.sb3_support.{what} needs Stable-Baselines3 (with PyTorch), "
                          f"Gymnasium, PettingZoo and SuperSuit; missing: {', '.join(missing)}. "
                          f"Install the extra: {DRL_EXTRA}")


def _sb3_options(options: dict[str, Any]) -> None:
    if options.get("action_space", "box") != "box":
        raise ValueError(f"Stable-Baselines3 takes Box action spaces only; "
                         f"action_space={options['action_space']!r} is not one (leave the "
                         f"default 'box': its corners are projected onto the disc)")


RESET_INFO = "chasebook_reset_info"
"""the key under which the rows of :func:`shared_policy_vec_env` hand their reset infos to
SuperSuit, so that its auto-reset does not overwrite the last step's infos (:class:`ChaseVecEnv`
moves them to ``reset_infos``)"""


def single_agent_vec_env(n_envs: int = 1, config: ChaseConfig | None = None, *,
                         seed: int | None = None, dtype: Any = "float32", **options: Any):
    """``n_envs`` copies of the single-agent view as an SB3 ``DummyVecEnv``.

    Parameters
    ----------
    n_envs : int
        Copies.
    config : ChaseConfig, optional
    seed : int, optional
        Copy ``i`` is reset with ``seed + i`` at the first reset (its partner's generator
        follows, see :class:`chasebook.envs.gym_env.ChaseSingleAgentEnv`) and its action space is
        seeded with ``seed + i`` (SB3's ``make_vec_env``).  ``PPO(..., seed=s)`` re-seeds the
        same way.
    dtype : {"float32", "float64"}
        Of the spaces; float32 by default, as SB3 recommends.
    **options
        Of :class:`chasebook.envs.gym_env.ChaseSingleAgentEnv`: ``learner``, ``partner``,
        ``out_of_disc``, ...

    Notes
    -----
    Each copy is ``gymnasium.make("chasebook/Chase-v0", ...)`` in SB3's ``Monitor`` (episode
    returns and lengths): its ``TimeLimit`` declares the cap ``config.max_steps``, and SB3's
    ``DummyVecEnv`` writes ``info["TimeLimit.truncated"]`` (a cut-off episode, not a capture)
    and ``info["terminal_observation"]``.
    """
    _require("single_agent_vec_env")
    _sb3_options(options)
    from stable_baselines3.common.env_util import make_vec_env

    from chasebook.envs.options import ENV_ID, register_envs, space_dtype

    register_envs()
    kwargs = dict(options, config=config, dtype=space_dtype(dtype))
    return make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, env_kwargs=kwargs)


def shared_policy_vec_env(copies: int = 1, config: ChaseConfig | None = None, *,
                          seed: int | None = None, dtype: Any = "float32",
                          monitor: bool = True, **options: Any):
    """Both chasers of ``copies`` chases as the rows of one SB3 vector environment.

    Row ``2 i`` is copy ``i``'s ``chaser_0`` (A) and row ``2 i + 1`` its ``chaser_1`` (B): one
    policy acts for both, each on its own observation.  Built the SuperSuit way
    (``pettingzoo_env_to_vec_env_v1``, ``concat_vec_envs_v1(..., base_class="gymnasium")``)
    over :class:`chasebook.envs.pettingzoo_env.ChaseParallelEnv` (whose reset infos travel under
    :data:`RESET_INFO`) and wrapped in :class:`ChaseVecEnv`.

    Parameters
    ----------
    copies : int
        Chases; the vector has ``2 * copies`` rows.
    config : ChaseConfig, optional
    seed : int, optional
        Copy ``i`` is reset with ``seed + i`` at the first reset (SuperSuit's rule); a finished
        copy restarts without a seed, its stream going on.  ``PPO(..., seed=s)`` re-seeds the
        same way through :meth:`ChaseVecEnv.seed`.
    dtype : {"float32", "float64"}
        Of the spaces; float32 by default.
    monitor : bool
        Wrap the vector in SB3's ``VecMonitor`` (episode returns and lengths per row).
    **options
        Of :class:`chasebook.envs.pettingzoo_env.ChaseParallelEnv`: ``out_of_disc``,
        ``render_mode``, ...
    """
    _require("shared_policy_vec_env")
    _sb3_options(options)
    import supersuit as ss
    from stable_baselines3.common.vec_env import VecMonitor

    check_int("copies", copies, 1)
    parallel = _row_env_class()(config, dtype=dtype, **options)
    rows = ss.pettingzoo_env_to_vec_env_v1(parallel)
    venv = ss.concat_vec_envs_v1(rows, int(copies), num_cpus=0, base_class="gymnasium")
    vec = ChaseVecEnv(venv)
    if seed is not None:
        vec.seed(seed)
    return VecMonitor(vec) if monitor else vec


@functools.lru_cache(maxsize=None)
def _row_env_class() -> type:
    """:class:`chasebook.envs.pettingzoo_env.ChaseParallelEnv` whose ``reset`` hands each agent's
    infos over as ``{RESET_INFO: infos}`` (made on first use: PettingZoo is needed only
    then)."""
    from chasebook.envs.pettingzoo_env import ChaseParallelEnv

    class _ResetInfosApart(ChaseParallelEnv):
        def reset(self, seed: Any = None, options: Any = None):
            observations, infos = super().reset(seed=seed, options=options)
            return observations, {agent: {RESET_INFO: info} for agent, info in infos.items()}

    _ResetInfosApart.__name__ = _ResetInfosApart.__qualname__ = "ChaseParallelEnv"
    return _ResetInfosApart


@functools.lru_cache(maxsize=None)
def _vec_env_class() -> type:
    """The SB3 ``VecEnv`` subclass over SuperSuit's vector (made on first use: SB3 is needed
    only then)."""
    from stable_baselines3.common.vec_env import VecEnv

    class _ChaseVecEnv(VecEnv):
        __doc__ = ChaseVecEnv.__doc__

        def __init__(self, venv: Any) -> None:
            self.venv = venv
            self._base_seed: int | None = None
            self._actions: np.ndarray | None = None
            super().__init__(venv.num_envs, venv.observation_space, venv.action_space)

        # the chases behind the rows: SuperSuit's copies, each a MarkovVectorEnv of 2 rows
        def _copies(self, indices: Any) -> list[int]:
            rows = self._get_indices(indices)
            per_copy = self.num_envs // len(self.venv.vec_envs)
            return [row // per_copy for row in rows]

        def _chase(self, copy: int) -> Any:
            return self.venv.vec_envs[copy].par_env

        # seeding: SB3 hands the seed over before the reset that uses it
        def seed(self, seed: int | None = None) -> Sequence[int | None]:
            seeds = super().seed(seed)                 # draws one if None, as SB3 does
            self._base_seed = int(seeds[0])
            self.action_space.seed(self._base_seed)
            return [self._base_seed + c for c in self._copies(None)]

        def reset(self) -> np.ndarray:
            observations, infos = self.venv.reset(seed=self._base_seed)
            self.reset_infos = [dict(info.get(RESET_INFO, info)) for info in infos]
            self._base_seed = None
            self._reset_seeds()
            self._reset_options()
            return observations

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = actions

        def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
            observations, rewards, terminations, truncations, infos = self.venv.step(
                self._actions)
            terminated = np.asarray(terminations, dtype=bool)
            truncated = np.asarray(truncations, dtype=bool)
            dones = terminated | truncated
            out = []
            for i, info in enumerate(infos):
                info = dict(info)
                if RESET_INFO in info:                 # the copy restarted after this step
                    self.reset_infos[i] = info.pop(RESET_INFO)
                info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                if dones[i] and "terminal_observation" not in info:
                    raise RuntimeError(f"row {i} ended without a terminal_observation in its "
                                       f"info: SuperSuit's vector environment changed")
                out.append(info)
            return observations, np.asarray(rewards, dtype=np.float32), dones, out

        def close(self) -> None:
            self.venv.close()

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            return [getattr(self._chase(c), attr_name) for c in self._copies(indices)]

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            for c in sorted(set(self._copies(indices))):
                setattr(self._chase(c), attr_name, value)

        def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                       **method_kwargs: Any) -> list[Any]:
            copies = self._copies(indices)
            results = {c: getattr(self._chase(c), method_name)(*method_args, **method_kwargs)
                       for c in sorted(set(copies))}          # once per chase, not per row
            return [results[c] for c in copies]

        def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
            return [False for _ in self._get_indices(indices)]

        def get_images(self) -> list[Any]:
            return [self._chase(c).render() for c in self._copies(None)]

    _ChaseVecEnv.__name__ = _ChaseVecEnv.__qualname__ = "ChaseVecEnv"
    return _ChaseVecEnv


class ChaseVecEnv:
    """SB3 ``VecEnv`` over SuperSuit's vector of the PettingZoo view (use
    :func:`shared_policy_vec_env`; ``ChaseVecEnv(venv)`` wraps a vector made by
    ``concat_vec_envs_v1(..., base_class="gymnasium")``).

    * ``seed(s)``: SB3's contract, the seed is used at the next ``reset()``, where SuperSuit
      resets copy ``i`` with ``s + i``; the action space is seeded with ``s``.  Returns the
      seed of each row's copy.
    * ``step_wait()``: ``done = terminated or truncated``, and each row's info gets
      ``"TimeLimit.truncated"`` (``truncated and not terminated``: the cap at
      ``config.max_steps``, not a capture) beside SuperSuit's ``"terminal_observation"``, which
      SB3 bootstraps from.  A finished copy restarts by itself (SuperSuit); the infos of the
      restart go to ``reset_infos[row]`` where the rows hand them over under
      :data:`RESET_INFO` (those of :func:`shared_policy_vec_env` do), so the last step's infos
      stay the last step's; otherwise they are merged into the last step's, as SuperSuit does.
    * ``get_attr``/``set_attr``/``env_method`` reach the PettingZoo environment of each row's
      copy (a method runs once per copy).

    The class itself is SB3's subclass, made when first used (``ChaseVecEnv(venv)`` returns
    an instance of it); ``isinstance(x, stable_baselines3.common.vec_env.VecEnv)`` holds.
    """

    def __new__(cls, venv: Any) -> Any:
        _require("ChaseVecEnv")
        return _vec_env_class()(venv)

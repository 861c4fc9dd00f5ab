"""Policies in the forms users bring, as functions of the chasers' observations.

A recording (:func:`chasebook.envs.render.record_episode`) and the single-agent view
(:class:`chasebook.envs.gym_env.ChaseSingleAgentEnv`, for its partner) take a policy as

* a name: ``"heuristic"`` or ``"random"`` (:mod:`chasebook.task.baselines`);
* a trained chasebook agent: an object with ``greedy(observation) -> (action, value)``, such as
  :class:`chasebook.QAgent` (acting greedily);
* a model of another library: an object with ``predict(observation)``, such as a
  Stable-Baselines3 model, whose ``predict`` returns ``(action, state)`` (the state, for
  recurrent policies, is dropped: every call is a fresh observation); ``deterministic=True`` is
  passed where ``predict`` takes it;
* a function.

The functions made here take the observations dict of :class:`chasebook.ChaseEnv`
(``chasebook.AGENTS`` keys, float64) and return actions; an observation is cast to the
environment's ``dtype`` only where it goes to a ``predict`` model, which was trained on what
the environment hands out.  Only :func:`episode_actor` checks actions against the disc
(:func:`chasebook.envs.options.action_in_disc`), as the view the policy belongs to does.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from chasebook.base.config import ChaseConfig
from chasebook.envs.options import DEFAULT_OUT_OF_DISC, action_in_disc
from chasebook.task.baselines import heuristic_policy, random_policy
from chasebook.task.chase import AGENTS

__all__ = ["PARTNER_POLICIES", "has_predict", "has_greedy", "predict_action",
           "partner_function", "learner_function", "joint_function", "episode_actor"]

PARTNER_POLICIES: tuple[str, ...] = ("heuristic", "random")
"""the policies that can be named by a string"""

Observations = Mapping[str, np.ndarray]


def has_predict(policy: Any) -> bool:
    """Whether ``policy`` has a callable ``predict`` (a Stable-Baselines3 model, say)."""
    return callable(getattr(policy, "predict", None))


def has_greedy(policy: Any) -> bool:
    """Whether ``policy`` has a callable ``greedy`` (a :class:`chasebook.QAgent`, say)."""
    return callable(getattr(policy, "greedy", None))


def _takes_deterministic(predict: Callable) -> bool:
    try:
        parameters = inspect.signature(predict).parameters
    except (TypeError, ValueError):
        return False
    return "deterministic" in parameters or any(
        p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values())


def predict_action(model: Any, observation: np.ndarray, *, deterministic: bool = True
                   ) -> np.ndarray:
    """``model.predict(observation)`` as a float64 array.

    ``deterministic`` is passed if ``predict`` takes it (Stable-Baselines3's does; its default
    ``False`` samples the policy's distribution).  A tuple result ``(action, state)`` gives its
    action.  A batch of observations ``(n, 4)`` gives a batch of actions ``(n, 2)``.
    """
    predict = model.predict
    out = (predict(observation, deterministic=deterministic) if _takes_deterministic(predict)
           else predict(observation))
    if isinstance(out, tuple):
        out = out[0]
    return np.array(out, dtype=np.float64)


def partner_function(partner: Any, other: str, config: ChaseConfig,
                     rng: Callable[[], np.random.Generator], *,
                     dtype: np.dtype = np.dtype(np.float64)
                     ) -> Callable[[Observations], np.ndarray]:
    """The single-agent view's partner: ``observations dict -> the partner's action (2,)``.

    Parameters
    ----------
    partner : "heuristic", "random", agent or callable
        :func:`chasebook.heuristic_policy` or :func:`chasebook.random_policy` (their row for
        ``other``), an object with ``greedy(observation) -> (action, value)`` (acting greedily),
        an object with ``predict(observation)`` (a Stable-Baselines3 model: deterministic, fed
        the observation in ``dtype``), or a function ``partner(observation, rng) -> action`` of the
        partner's own observation ``(4,)`` and the partner's generator.
    other : str
        The partner's name in :data:`chasebook.AGENTS`.
    config : ChaseConfig
    rng : callable
        ``rng()`` is the partner's generator at the time of the call (the view re-seeds it on
        ``reset(seed=...)``).
    dtype : numpy.dtype
        What a ``predict`` model is fed (the view's ``dtype``); the others get float64.
    """
    if isinstance(partner, str):
        if partner == "heuristic":
            return lambda obs: heuristic_policy(obs, config)[other]
        if partner == "random":
            return lambda obs: random_policy(obs, rng(), config)[other]
        raise ValueError(f"partner must be one of {list(PARTNER_POLICIES)}, an agent with "
                         f"greedy(obs), a model with predict(obs) or a callable, "
                         f"got {partner!r}")
    if has_greedy(partner):
        return lambda obs: partner.greedy(obs[other])[0]
    if has_predict(partner):
        return lambda obs: predict_action(partner, obs[other].astype(dtype))
    if callable(partner):
        return lambda obs: partner(obs[other].copy(), rng())
    raise TypeError(f"partner must be one of {list(PARTNER_POLICIES)}, an agent with "
                    f"greedy(obs) (e.g. chasebook.QAgent), a model with predict(obs) or a "
                    f"callable, got {type(partner).__name__}")


def learner_function(policy: Any, me: str, config: ChaseConfig, rng: np.random.Generator, *,
                     dtype: np.dtype = np.dtype(np.float64), deterministic: bool = True
                     ) -> Callable[[Observations], np.ndarray]:
    """The single-agent view's learner: ``observations dict -> the learner's action (2,)``.

    ``policy`` is ``"heuristic"`` or ``"random"`` (the baseline's row for ``me``, the random
    one drawing from ``rng``), an agent with ``greedy``, a model with ``predict`` (fed the
    learner's observation ``(4,)`` in ``dtype``, as the view hands it out), or a function
    ``policy(observation) -> action`` of the learner's observation ``(4,)``.
    """
    if isinstance(policy, str):
        if policy == "heuristic":
            return lambda obs: heuristic_policy(obs, config)[me]
        if policy == "random":
            return lambda obs: random_policy(obs, rng, config)[me]
        raise ValueError(f"policy must be one of {list(PARTNER_POLICIES)}, an agent with "
                         f"greedy(obs), a model with predict(obs) or a callable, got {policy!r}")
    if has_greedy(policy):
        return lambda obs: np.asarray(policy.greedy(obs[me])[0], dtype=np.float64)
    if has_predict(policy):
        return lambda obs: predict_action(policy, obs[me].astype(dtype),
                                          deterministic=deterministic)
    if callable(policy):
        return lambda obs: policy(obs[me].copy())
    raise TypeError(f"policy must be one of {list(PARTNER_POLICIES)}, an agent with "
                    f"greedy(obs) (e.g. chasebook.QAgent), a model with predict(obs) or a "
                    f"callable, got {type(policy).__name__}")


def _one_of_a_pair(member: Any, name: str, dtype: np.dtype, deterministic: bool
                   ) -> Callable[[Observations], np.ndarray]:
    if has_greedy(member):
        return lambda obs: np.asarray(member.greedy(obs[name])[0], dtype=np.float64)
    return lambda obs: predict_action(member, obs[name].astype(dtype),
                                      deterministic=deterministic)


def joint_function(policy: Any, config: ChaseConfig, rng: np.random.Generator, *,
                   dtype: np.dtype = np.dtype(np.float64), deterministic: bool = True
                   ) -> Callable[[Observations], dict[str, np.ndarray]]:
    """Both chasers: ``observations dict -> actions dict`` (``chasebook.AGENTS`` keys).

    ``policy`` is

    * ``"heuristic"`` or ``"random"`` (the random one drawing from ``rng``);
    * a pair ``(A, B)`` of agents with ``greedy`` or models with ``predict``, each acting on
      its own observation;
    * one model with ``predict`` for both chasers, the shared-parameter policy of
      SuperSuit's vector environments: it is fed the observations as rows ``(2, 4)``, A's then
      B's (``chaser_0`` then ``chaser_1``, the rows of one copy in SuperSuit's vector), in
      ``dtype``, and returns the actions as rows ``(2, 2)``;
    * a function ``observations dict -> actions dict``.
    """
    if isinstance(policy, str):
        if policy == "heuristic":
            return lambda obs: heuristic_policy(obs, config)
        if policy == "random":
            return lambda obs: random_policy(obs, rng, config)
        raise ValueError(f"policy must be 'heuristic', 'random', a pair of agents with "
                         f"greedy(obs) or models with predict(obs), a model with predict(obs) "
                         f"or a callable, got {policy!r}")
    if (isinstance(policy, Sequence) and len(policy) == 2
            and all(has_greedy(m) or has_predict(m) for m in policy)):
        acts = [_one_of_a_pair(m, name, dtype, deterministic) for m, name in zip(policy, AGENTS)]
        return lambda obs: {name: act(obs) for name, act in zip(AGENTS, acts)}
    if has_predict(policy):
        def shared(obs: Observations) -> dict[str, np.ndarray]:
            rows = np.stack([obs[name] for name in AGENTS]).astype(dtype)
            actions = predict_action(policy, rows, deterministic=deterministic)
            if actions.shape != (2, 2):
                raise ValueError(f"a model with predict(obs) that acts for both chasers must "
                                 f"return actions of shape (2, 2) for observations (2, 4), got "
                                 f"shape {actions.shape}; for a single-agent model pass "
                                 f"learner='A' or 'B' (and its partner)")
            return {name: actions[i] for i, name in enumerate(AGENTS)}
        return shared
    if callable(policy):
        return policy
    raise TypeError(f"policy must be 'heuristic', 'random', a pair of agents with greedy(obs) "
                    f"(e.g. chasebook.QAgent) or models with predict(obs), a model with "
                    f"predict(obs) or a callable, got {type(policy).__name__}")


def episode_actor(policy: Any, config: ChaseConfig, seed: int, *, learner: str | None = None,
                  partner: Any = "heuristic", out_of_disc: str = DEFAULT_OUT_OF_DISC,
                  dtype: np.dtype = np.dtype(np.float64), deterministic: bool = True
                  ) -> Callable[[Observations], tuple[dict[str, np.ndarray], int]]:
    """What plays an episode of :func:`chasebook.envs.render.record_episode`: ``observations dict
    -> (actions dict, number of actions projected)``.

    With ``learner=None`` the policy acts for both chasers (:func:`joint_function`, its random
    policy drawing from ``default_rng([seed, 2])``) and each action is checked against the disc
    as :class:`chasebook.envs.pettingzoo_env.ChaseParallelEnv` checks it.  With ``learner="A"`` or
    ``"B"`` the policy acts for that chaser (:func:`learner_function`) and ``partner`` for the
    other (:func:`partner_function`, drawing from the partner stream of
    ``ChaseSingleAgentEnv(seed=seed)``), as in :class:`chasebook.envs.gym_env.ChaseSingleAgentEnv`:
    the learner's action goes through the ``out_of_disc`` rule, the partner's is passed on as
    it is (:class:`chasebook.ChaseEnv` refuses it outside the disc).
    """
    if learner is None:                       # both chasers: the PettingZoo view's rule
        act = joint_function(policy, config, np.random.default_rng([seed, 2]), dtype=dtype,
                             deterministic=deterministic)

        def joint(obs: Mapping[str, np.ndarray]) -> tuple[dict[str, np.ndarray], int]:
            actions = act(obs)
            if not isinstance(actions, Mapping):
                raise TypeError(f"a policy function must return a dict of actions keyed by "
                                f"{list(AGENTS)}, got {type(actions).__name__}")
            missing = [name for name in AGENTS if name not in actions]
            extra = sorted(str(key) for key in actions if key not in AGENTS)
            if missing or extra:
                what = (f"no entry for agent(s) {missing}" if missing
                        else f"unknown agent key(s) {extra}")
                raise ValueError(f"the policy's actions have {what}; expected exactly the "
                                 f"keys {list(AGENTS)}")
            checked, projected = {}, 0
            for name in AGENTS:
                checked[name], was = action_in_disc(actions[name], name, config.max_move,
                                                    out_of_disc)
                projected += was
            return checked, projected
        return joint
    if learner not in ("A", "B"):
        raise ValueError(f"learner must be None (the policy acts for both chasers), 'A' or "
                         f"'B', got {learner!r}")
    me, other = (AGENTS[0], AGENTS[1]) if learner == "A" else (AGENTS[1], AGENTS[0])
    mine = learner_function(policy, me, config, np.random.default_rng([seed, 2]), dtype=dtype,
                            deterministic=deterministic)
    # the partner's generator of ChaseSingleAgentEnv(seed=seed)
    partner_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
    theirs = partner_function(partner, other, config, lambda: partner_rng, dtype=dtype)

    def single(obs: Mapping[str, np.ndarray]) -> tuple[dict[str, np.ndarray], int]:
        # the single-agent view's rule: the learner's action projected, the partner's as given
        action, projected = action_in_disc(mine(obs), f"the learner (chaser {learner})",
                                           config.max_move, out_of_disc)
        return {me: action, other: np.array(theirs(obs), dtype=np.float64)}, int(projected)
    return single

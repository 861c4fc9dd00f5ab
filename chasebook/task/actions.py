"""The actions the chase task accepts (§3.1): one chaser's move, both moves of a step.

A move is an array of shape ``(2,)`` of finite real numbers whose length is at most
``max_move`` (1 in the paper) up to :data:`ACTION_TOLERANCE`; anything else is refused with an
error that names the agent.  Nothing is clipped here: the environment views that offer a wider
action space project onto the disc by a rule they document and report
(:mod:`chasebook.envs.options`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from chasebook.base.checks import real_array
from chasebook.base.config import ChaseConfig
from chasebook.task.chase import AGENTS, vector_norm

__all__ = ["ACTION_TOLERANCE", "checked_action", "validate_actions", "legal_action",
           "require_simultaneous"]

ACTION_TOLERANCE = 1e-9
"""slack allowed above ``max_move`` when an action's length is checked (rounding of |a|)"""


def checked_action(action: Any, agent: str) -> tuple[np.ndarray, float]:
    """One chaser's action checked: a fresh float64 array of shape ``(2,)`` of finite real
    numbers, and its length ``|a|`` (:func:`vector_norm`; ``inf`` where ``x*x`` overflows, beyond
    about 1e154).  Whether the length is allowed is the caller's rule.

    Raises
    ------
    ValueError
        Naming the agent: not real numbers (see :func:`~chasebook.base.checks.real_array`), not of
        shape ``(2,)``, or not finite.
    """
    a = np.array(real_array(action, f"action for {agent}"), dtype=np.float64)
    if a.shape != (2,):
        raise ValueError(f"action for {agent} must have shape (2,), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action for {agent} must be finite, got {a.tolist()}")
    with np.errstate(over="ignore"):
        length = float(vector_norm(a))
    return a, length


def validate_actions(actions: Any, config: ChaseConfig) -> np.ndarray:
    """Check a dict of actions and stack it as ``(2, 2)`` rows ``[a_A, a_B]``.

    Parameters
    ----------
    actions : dict of str to array_like (2,)
        Exactly one entry per agent of :data:`AGENTS`.
    config : ChaseConfig
        Uses ``max_move``.

    Returns
    -------
    numpy.ndarray, shape (2, 2)
        float64 rows ``[a_A, a_B]``.

    Raises
    ------
    TypeError
        If ``actions`` is not a mapping.
    ValueError
        Naming the agent: a missing or unknown key, an action that is not an array of shape
        ``(2,)`` of real numbers (strings, bools and complex numbers are refused, see
        :func:`~chasebook.base.checks.real_array`), a non-finite action, or ``|a| > max_move +
        ACTION_TOLERANCE`` (§3.1 restricts ``|a| <= 1``).  Actions are never clipped.
    """
    if not isinstance(actions, Mapping):
        raise TypeError(f"actions must be a dict keyed by agent name {list(AGENTS)}, "
                        f"got {type(actions).__name__}")
    missing = [agent for agent in AGENTS if agent not in actions]
    extra = sorted(str(key) for key in actions if key not in AGENTS)
    if missing:
        raise ValueError(f"actions has no entry for agent(s) {missing}; "
                         f"expected exactly the keys {list(AGENTS)}")
    if extra:
        raise ValueError(f"actions has unknown agent key(s) {extra}; "
                         f"expected exactly the keys {list(AGENTS)}")
    return np.stack([legal_action(actions[agent], agent, config) for agent in AGENTS])


def legal_action(action: Any, agent: str, config: ChaseConfig) -> np.ndarray:
    """One chaser's move checked by :func:`checked_action` and against ``max_move``, as a
    float64 array ``(2,)``; ``ValueError`` naming the agent otherwise (never clipped)."""
    a, length = checked_action(action, agent)
    if length > config.max_move + ACTION_TOLERANCE:
        raise ValueError(f"action for {agent} has length |a| = {math.hypot(*a):.12g} > "
                         f"max_move = {config.max_move:g} (§3.1: |a| <= 1); actions are "
                         f"not clipped")
    return a


def require_simultaneous(config: ChaseConfig, api: str) -> None:
    """``ValueError`` unless both chasers decide from one observation: an API that takes both
    actions in one call cannot give B the positions after A's move (open choice 6)."""
    if config.decision_order != "simultaneous":
        raise ValueError(f"{api} takes both chasers' actions in one call, so it cannot show B "
                         f"A's move: ChaseConfig.decision_order must be 'simultaneous', got "
                         f"{config.decision_order!r} (ChaseEnv.observe_after_a and the training "
                         f"functions run 'a_then_b')")

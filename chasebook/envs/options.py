"""What the environment views for other libraries share: their options, the out-of-disc rule
and the Gymnasium id.

The PettingZoo view (:class:`chasebook.envs.pettingzoo_env.ChaseParallelEnv`), the single-agent
Gymnasium view (:class:`chasebook.envs.gym_env.ChaseSingleAgentEnv`) and the recordings
(:func:`chasebook.envs.render.record_episode`) take the same options, checked here:

* ``action_space`` (:data:`ACTION_SPACES`): a Gymnasium ``Box(-max_move, max_move, (2,))``
  around the disc of allowed moves ``|a| <= max_move`` of §3.1 of Tamakoshi & Ishii (2002), or
  the exact :class:`chasebook.envs.spaces.Disc`;
* ``out_of_disc`` (:data:`OUT_OF_DISC`): what an action outside the disc (a corner of the Box)
  does.  ``"project"``, the default (:data:`DEFAULT_OUT_OF_DISC`), scales it onto the rim and
  reports it (:func:`action_in_disc` says so for each action; the views put it in their infos);
  ``"error"`` raises ``ValueError`` naming the agent;
* ``dtype`` (:data:`DTYPES`): the dtype of the observation and action spaces, ``float64`` (the
  default, the package's own numbers bit for bit) or ``float32`` (what Stable-Baselines3 and
  PyTorch expect).  Only what the environment hands out is cast: actions of either dtype are
  taken to float64 and every step is computed in float64, exactly as :class:`chasebook.ChaseEnv`
  computes it.

This module needs neither Gymnasium nor PettingZoo: :func:`register_envs` imports Gymnasium
only when it is called.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from chasebook.base.checks import check_choice
from chasebook.task.actions import ACTION_TOLERANCE, checked_action
from chasebook.task.chase import vector_norm

__all__ = ["OUT_OF_DISC", "DEFAULT_OUT_OF_DISC", "ACTION_SPACES", "DTYPES", "ENV_ID",
           "ENV_ENTRY_POINT", "action_in_disc", "check_out_of_disc", "check_action_space",
           "space_dtype", "register_envs"]

OUT_OF_DISC: tuple[str, ...] = ("project", "error")
"""what an action with ``|a| > max_move`` does: be scaled onto the rim (and reported), or raise
``ValueError``"""

DEFAULT_OUT_OF_DISC = "project"
"""the views' default: every element of their declared action space is a valid action"""

ACTION_SPACES: tuple[str, ...] = ("box", "disc")
"""the action spaces on offer: Gymnasium's ``Box`` around the disc, or the exact ``Disc``"""

DTYPES: tuple[str, ...] = ("float64", "float32")
"""the dtypes of the observation and action spaces on offer"""

ENV_ID = "chasebook/Chase-v0"
"""Gymnasium id of the single-agent view (:class:`chasebook.envs.gym_env.ChaseSingleAgentEnv`)"""

ENV_ENTRY_POINT = "chasebook.envs.gym_env:make_single_agent_env"
"""what :data:`ENV_ID` makes: the view inside a ``TimeLimit`` at ``config.max_steps``"""


def check_out_of_disc(out_of_disc: Any) -> str:
    """``out_of_disc`` if it is one of :data:`OUT_OF_DISC`, else ``ValueError``."""
    return check_choice("out_of_disc", out_of_disc, tuple(OUT_OF_DISC))


def check_action_space(action_space: Any) -> str:
    """``action_space`` if it is one of :data:`ACTION_SPACES`, else ``ValueError``."""
    return check_choice("action_space", action_space, tuple(ACTION_SPACES))


def space_dtype(dtype: Any) -> np.dtype:
    """The dtype of the spaces: ``numpy.float64`` or ``numpy.float32``, given as a NumPy type,
    a ``numpy.dtype`` or its name; anything else raises ``ValueError`` (no float16, no
    integers: an observation must keep the torus' relative positions)."""
    try:
        resolved = np.dtype(dtype) if dtype is not None else None
    except TypeError:
        resolved = None
    if resolved is None or resolved.name not in DTYPES:
        raise ValueError(f"dtype must be one of {list(DTYPES)} (numpy.float64 or "
                         f"numpy.float32), got {dtype!r}")
    return resolved


def action_in_disc(action: Any, agent: str, max_move: float, out_of_disc: str
                   ) -> tuple[np.ndarray, bool]:
    """Check one action and apply the ``out_of_disc`` rule.

    Parameters
    ----------
    action : array_like (2,)
        Of any real dtype (float32 included); taken to float64 first.
    agent : str
        Named in error messages.
    max_move : float
        Radius of the disc of allowed actions.
    out_of_disc : {"project", "error"}

    Returns
    -------
    (action, projected) : (numpy.ndarray (2,) float64, bool)
        The action to take (a fresh float64 array) and whether it was projected onto the rim,
        ``a * max_move / |a|``.  An action inside the disc (up to
        :data:`chasebook.task.actions.ACTION_TOLERANCE`) is returned unchanged.

    Raises
    ------
    ValueError
        Not an array of shape ``(2,)`` of real numbers (bools, strings, complex numbers and
        other objects are refused, as by :func:`chasebook.base.checks.real_array`), not finite, or
        ``|a| > max_move`` under ``"error"``.
    """
    a, length = checked_action(action, agent)          # a fresh float64 copy, and |a|
    if length <= max_move + ACTION_TOLERANCE:
        return a, False
    if out_of_disc == "error":
        raise ValueError(f"action for {agent} has length |a| = {math.hypot(*a):.12g} > "
                         f"max_move = {max_move:g} (§3.1: |a| <= 1); pass "
                         f"out_of_disc='project' to scale such actions onto the rim instead")
    if not math.isfinite(length):            # scale first, so that the direction survives
        a = a / np.max(np.abs(a))
        length = float(vector_norm(a))
    return a * (max_move / length), True


def register_envs() -> None:
    """Register :data:`ENV_ID` with Gymnasium (once; importing :mod:`chasebook.envs.gym_env` calls
    it too).

    ``gymnasium.make(ENV_ID, **options)`` then makes the single-agent view through
    :func:`chasebook.envs.gym_env.make_single_agent_env`: the environment inside a ``TimeLimit`` at
    its ``config.max_steps``, so ``env.spec.max_episode_steps`` is the episode cap and wrappers
    see truncation where the task truncates.  The registry's own spec has
    ``max_episode_steps=None``: the cap depends on the ``config`` passed to ``make``.

    This is also the function of the package's ``gymnasium.envs`` entry point
    (``pyproject.toml``), which Gymnasium 0.26-0.29 called on ``import gymnasium``; Gymnasium
    1.0 dropped that plugin mechanism, so there the id exists once this function has run:
    after ``import chasebook.envs.gym_env``, or through ``gymnasium.make("chasebook.envs.gym_env:"
    + ENV_ID)``.
    """
    try:
        # optional dependency: the [gymnasium] extra
        from gymnasium.envs.registration import register, registry
    except ImportError as exc:
        raise ImportError(f"registering {ENV_ID} needs Gymnasium: "
                          f"pip install chasebook[gymnasium]") from exc

    if ENV_ID not in registry:
        register(ENV_ID, entry_point=ENV_ENTRY_POINT, max_episode_steps=None,
                 disable_env_checker=False)

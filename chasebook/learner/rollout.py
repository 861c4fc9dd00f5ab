"""Many independent episodes stepped at once: the loop that training and evaluation share.

Each running episode (a training trial, or an evaluation episode) owns a random generator and
draws its step's randomness from it in the order of
:func:`chasebook.task.chase.draw_step_randomness`; the world of all of them then moves in one call
of the world step -- the NumPy reference :func:`chasebook.task.chase.step_positions` or its bitwise
compiled twin, as :func:`chasebook.base.backends.step_backend` says.

:func:`rollout_step` is one step of the task's dynamics for many episodes: what each chaser
sees, what it decides (the decision order), the draws and the world step.  :func:`run_rollouts`
is the episode loop around it: steps, termination and truncation, the end of an episode and a
new start.  The NumPy loop of the batched engine (:mod:`chasebook.learning.engine`, which hooks
its learning in) and the evaluation (:func:`chasebook.learning.evaluation.run_episodes`, without
learning) both run :func:`run_rollouts`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from chasebook.base.backends import step_backend
from chasebook.base.config import ChaseConfig
from chasebook.base.detmath import normal_from_uniforms
from chasebook.task.chase import (STEP_DRAWS_EXTRA, StepOutcome, after_a_move, initial_positions,
                                  observations, step_positions)

__all__ = ["draw_steps", "world_step", "Rollout", "rollout_step", "run_rollouts"]

BOTH, ONLY_A, ONLY_B = (0, 1), (0,), (1,)
"""The chasers a decision is asked for (indices into ``[A, B]``)."""


def draw_steps(rngs, rows, config: ChaseConfig) -> tuple[np.ndarray, np.ndarray]:
    """The step's draws of the episodes ``rows``, each from its own generator ``rngs[i]``:
    ``z`` (b, 2) and ``u`` (b, 1 + 2K), row by row those of
    :func:`chasebook.task.chase.draw_step_randomness` (the uniforms drawn per episode, the normal
    draws made from them in one call)."""
    w = np.empty((len(rows), STEP_DRAWS_EXTRA + 1 + 2 * config.prey_candidates))
    for k, i in enumerate(rows):
        rngs[i].random(out=w[k])
    z = np.stack(normal_from_uniforms(w[:, 0], w[:, 1]), axis=-1)
    return z, w[:, STEP_DRAWS_EXTRA:]


def world_step():
    """The world step of the current backend: :func:`chasebook.task.chase.step_positions` or the
    compiled :func:`chasebook.kernels.world.step_positions` (bitwise the same)."""
    if step_backend() == "numba":
        # import cost: the compiled kernels load only on the numba backend
        from chasebook.kernels.world import step_positions as compiled

        return compiled
    return step_positions


class Rollout(NamedTuple):
    """One step of many episodes: what the chasers decided from, what they chose, the world's
    outcome."""

    states: np.ndarray
    """(b, 2, 4): the observation each chaser decided from (B's is the one after A's move when
    it sees A's move)"""
    actions: np.ndarray
    """(b, 2, 2): the chosen moves (before the world's noise)"""
    outcome: StepOutcome
    """the world step's outcome (positions after the step, capture, reward, executed moves)"""


def rollout_step(config: ChaseConfig, positions: np.ndarray, rngs, rows, decide,
                 step=None) -> Rollout:
    """One step of the episodes ``rows`` of ``positions`` (n, 3, 2), each with its own draws.

    Parameters
    ----------
    config : ChaseConfig
    positions : numpy.ndarray, shape (n, 3, 2)
        Every episode's positions; only ``positions[rows]`` is read (and none is written).
    rngs : sequence of numpy.random.Generator
        One generator per episode.
    rows : numpy.ndarray of int, shape (b,)
        The running episodes.
    decide : callable
        ``decide(obs, rows, chasers) -> actions`` of shape (b, len(chasers), 2) for the
        observations ``obs`` (b, 2, 4) and the chasers ``chasers`` (:data:`BOTH`, or under
        ``decision_order='a_then_b'`` first :data:`ONLY_A`, then :data:`ONLY_B` on the
        observations after A's move, once the step's draws are made).
    step : callable, optional
        The world step; defaults to :func:`world_step`'s.

    Returns
    -------
    Rollout
    """
    pos = positions[rows]
    obs = observations(pos, config.world_size)                          # (b, 2, 4)
    if config.decision_order == "a_then_b":
        act_a = decide(obs, rows, ONLY_A)
        z, u = draw_steps(rngs, rows, config)
        seen = observations(after_a_move(pos, act_a[:, 0], z[:, 0], config), config.world_size)
        actions = np.concatenate([act_a, decide(seen, rows, ONLY_B)], axis=1)
        states = np.stack([obs[:, 0], seen[:, 1]], axis=1)
    else:
        actions = decide(obs, rows, BOTH)
        z, u = draw_steps(rngs, rows, config)
        states = obs
    out = (world_step() if step is None else step)(pos, actions, z, u, config)
    return Rollout(states, actions, out)


def run_rollouts(config: ChaseConfig, rngs, decide, end, *, after_step=None, positions=None,
                 step=None) -> None:
    """Run one episode per generator of ``rngs`` at once, and more while ``end`` asks for them.

    Every step is :func:`rollout_step`; an episode ends at a capture (terminated) or after
    ``config.max_steps`` steps (truncated).

    Parameters
    ----------
    config : ChaseConfig
    rngs : sequence of numpy.random.Generator
        One per episode: its start positions (:func:`chasebook.task.chase.initial_positions`)
        and its step draws.
    decide : callable
        The chasers' decisions, as :func:`rollout_step` calls them.
    end : callable
        ``end(rows, steps, captured)`` at the end of the episodes ``rows`` (with their steps
        and whether they ended in a capture); returns a bool per row (or one for all): True
        starts the row's next episode from new start positions, False retires it.
    after_step : callable, optional
        ``after_step(rows, rollout, terminated, truncated)`` after each step, before ``end``
        (the learning, the recording).
    positions : numpy.ndarray, shape (n, 3, 2), optional
        The first episodes' start positions, updated in place; drawn from ``rngs`` if None.
    step : callable, optional
        The world step; defaults to :func:`world_step`'s.
    """
    n = len(rngs)
    step = world_step() if step is None else step      # the backend's, chosen once per run
    if positions is None:
        positions = np.stack([initial_positions(r, config) for r in rngs])
    t = np.zeros(n, dtype=int)
    rows = np.arange(n)
    while rows.size:
        roll = rollout_step(config, positions, rngs, rows, decide, step)
        t[rows] += 1
        terminated = roll.outcome.captured
        truncated = (t[rows] >= config.max_steps) & ~terminated
        positions[rows] = roll.outcome.positions
        if after_step is not None:
            after_step(rows, roll, terminated, truncated)
        ended = terminated | truncated
        if not ended.any():
            continue
        done = rows[ended]
        again = np.broadcast_to(np.asarray(end(done, t[done], terminated[ended]), dtype=bool),
                                done.shape)
        t[done] = 0
        for i in done[again]:
            positions[i] = initial_positions(rngs[i], config)
        keep = ~ended
        keep[ended] = again
        rows = rows[keep]

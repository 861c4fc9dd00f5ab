"""One step of many independent episodes at once: the part training and evaluation share.

Each running episode (a training trial, or an evaluation episode) owns a random generator and
draws its step's randomness from it in the order of
:func:`chasebook.task.chase.draw_step_randomness`; the world of all of them then moves in one call
of the world step -- the NumPy reference :func:`chasebook.task.chase.step_positions` or its bitwise
compiled twin, as :func:`chasebook.base.backends.step_backend` says.  The NumPy loop of the batched
engine steps through :func:`advance`; it and :func:`chasebook.learning.evaluation.run_episodes`
(which needs the draws before B decides when B sees A's move) draw through :func:`draw_steps`.
"""

from __future__ import annotations

import numpy as np

from chasebook.base.backends import step_backend
from chasebook.base.config import ChaseConfig
from chasebook.base.detmath import normal_from_uniforms
from chasebook.task.chase import STEP_DRAWS_EXTRA, StepOutcome, step_positions

__all__ = ["draw_steps", "world_step", "advance"]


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


def advance(config: ChaseConfig, positions: np.ndarray, actions: np.ndarray, rngs, rows,
            step=None) -> StepOutcome:
    """Move the episodes ``rows`` (positions (b, 3, 2), actions (b, 2, 2)) by one step, each
    with its own draws; ``step`` defaults to :func:`world_step`'s."""
    z, u = draw_steps(rngs, rows, config)
    return (world_step() if step is None else step)(positions, actions, z, u, config)

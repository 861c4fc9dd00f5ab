"""Why a trial learns, or not: what the networks of a training trial do at each snapshot.

Used by the book's chapter *Learning to chase* to explain the paper's configuration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from chasebook.base import detmath
from chasebook.learning.training import TrainResult
from chasebook.task.situations import direction_error

__all__ = ["Diagnostics", "diagnostics", "approach_errors"]


@dataclass
class Diagnostics:
    """What the networks of one trial look like at each snapshot (why it learns, or not)."""

    episodes: np.ndarray
    """episodes completed at each snapshot, (S,)"""
    approach_error: np.ndarray
    """median angle (degrees) between each chaser's greedy move and the direction to the prey,
    over random states, (S, 2); 90 is what a direction-blind policy gives"""
    effective_step: np.ndarray
    """eta_t * rho in each episode, (E,)"""


def approach_errors(agents, states: int = 200, seed: int = 0) -> np.ndarray:
    """Median angle (degrees) between each chaser's greedy move and the direction to the prey."""
    rng = np.random.default_rng(seed)
    half = agents[0].config.world_size / 2
    obs = rng.uniform(-half, half, size=(states, 4))
    out = []
    for agent in agents:
        errors = []
        for o in obs:
            action, _ = agent.greedy(o)
            errors.append(direction_error(float(detmath.atan2(action[1], action[0])),
                                          float(detmath.atan2(o[1], o[0]))))
        out.append(np.degrees(np.median(errors)))
    return np.array(out)


def diagnostics(result: TrainResult, states: int = 200, seed: int = 0) -> Diagnostics:
    """:class:`Diagnostics` of every snapshot of a training trial (``states`` random states
    drawn from ``seed`` for the approach error)."""
    approach = [approach_errors(result.agents(s), states, seed)
                for s in range(len(result.snapshot_episodes))]
    return Diagnostics(episodes=result.snapshot_episodes.copy(),
                       approach_error=np.array(approach),
                       effective_step=result.eta * result.config.rho)

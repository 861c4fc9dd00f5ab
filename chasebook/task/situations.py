"""The geometry of Fig. 6 of Tamakoshi & Ishii (2002): where A and B stand in situations B-1..B-3.

Positions are relative to the prey, on the torus of :mod:`chasebook.task.chase`; the paper reports
a direction for B's best move in each situation (§3.4).  The Q-functions over these situations
are computed by :func:`chasebook.study.experiments.q_snapshots`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SITUATIONS", "A_OFFSET", "PAPER_DIRECTIONS", "direction_error",
           "situation_observation"]

SITUATIONS: dict[str, tuple[float, float]] = {
    "B-1": (0.7, 0.6),
    "B-2": (0.0, 1.6),
    "B-3": (-0.7, 0.6),
}
"""Chaser B's position relative to the prey in the three situations of Fig. 6 (open choice 12).

A is 0.5 south of the prey.  The text says B's best moves are west, south and east and that
moving west from B-1 puts B north of the prey: B-1 is north-east inside the unit circle, B-2
north outside it, B-3 north-west inside it."""

A_OFFSET = (0.0, -0.5)
"""Chaser A's position relative to the prey in Fig. 6: 0.5 south"""

PAPER_DIRECTIONS: dict[str, float] = {"B-1": np.pi, "B-2": -np.pi / 2, "B-3": 0.0}
"""Direction (radians, east = 0, north = pi/2) of B's best move reported in §3.4"""


def direction_error(angle: float, target: float) -> float:
    """Smallest absolute angle between two directions, in [0, pi]."""
    return float(abs((angle - target + np.pi) % (2 * np.pi) - np.pi))


def situation_observation(offset_b, offset_a=A_OFFSET) -> np.ndarray:
    """Chaser B's observation (s^p, s^c) = (prey - B, A - B) for positions relative to the prey."""
    b = np.asarray(offset_b, dtype=float)
    a = np.asarray(offset_a, dtype=float)
    return np.concatenate([-b, a - b])

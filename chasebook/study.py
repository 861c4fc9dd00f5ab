"""The book's studies beyond one run: the annealing map, the open-choice sensitivity table and
the paper's claims judged on them.

The per-trial tables are committed CSV files under ``chasebook/data/`` (:func:`load_table`),
each written by one ``chasebook sweep`` command (:data:`COMMANDS`), so the book loads them
instead of re-running thousands of trials.  This module names the grids, reads the tables and
computes what the chapters say about them: the headline rule (:func:`choose_headline`), the
Fig. 7 counts with binomial intervals (:func:`fig7_counts`) and the chance rate of the +-45
degree criterion (:data:`FIG7_CHANCE`).

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np

__all__ = [
    "DATA_DIR",
    "FIG7_WITHIN",
    "FIG7_CHANCE",
    "wilson_interval",
    "fig7_errors",
    "fig7_counts",
    "committed_agent_paths",
]

DATA_DIR = Path(str(resources.files("chasebook") / "data"))
"""Folder of the committed tables and agents (inside the installed package)."""

FIG7_WITHIN = 45.0
"""A greedy move counts as 'in the paper's direction' within this many degrees of it."""

FIG7_CHANCE = 2 * FIG7_WITHIN / 360.0
"""Probability that a direction drawn uniformly at random lies within +-45 degrees of a given
one: 90 of 360 degrees, 25 %."""


def wilson_interval(successes: int, trials: int, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion ``successes / trials``.

    Better behaved than the normal approximation for few trials and rates near 0 or 1 (it never
    leaves [0, 1] and is not empty at 0 or n successes).  ``level`` is 0.95 or 0.9 or 0.99.
    """
    if not isinstance(trials, (int, np.integer)) or trials <= 0:
        raise ValueError(f"trials must be a positive integer, got {trials!r}")
    if not isinstance(successes, (int, np.integer)) or not 0 <= successes <= trials:
        raise ValueError(f"successes must be an integer in [0, {trials}], got {successes!r}")
    z = {0.9: 1.6448536269514722, 0.95: 1.959963984540054, 0.99: 2.5758293035489004}.get(level)
    if z is None:
        raise ValueError(f"level must be 0.9, 0.95 or 0.99, got {level!r}")
    n, p = float(trials), successes / float(trials)
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def committed_agent_paths(config_name: str = "headline") -> list[Path]:
    """The committed trained agents of a configuration, in seed order."""
    paths = sorted(DATA_DIR.glob(f"{config_name}_agents_seed*.npz"),
                   key=lambda p: int(p.stem.rsplit("seed", 1)[1]))
    if not paths:
        raise FileNotFoundError(f"no committed agents '{config_name}_agents_seed*.npz' in "
                                f"{DATA_DIR}")
    return paths


def fig7_errors(agents_b, resolution: int = 21) -> dict[str, np.ndarray]:
    """Angle (degrees) between chaser B's greedy move and the paper's direction, per Fig. 6
    situation, for each of ``agents_b`` (one array per situation, in trial order)."""
    from chasebook.experiments import SITUATIONS, q_snapshots

    errors = {name: [] for name in SITUATIONS}
    for agent_b in agents_b:
        for snap in q_snapshots(agent_b, resolution=resolution):
            errors[snap.name].append(float(np.degrees(snap.direction_error)))
    return {name: np.array(v) for name, v in errors.items()}


def fig7_counts(errors: dict[str, np.ndarray], within: float = FIG7_WITHIN) -> dict[str, dict]:
    """Per situation: trials within ``within`` degrees, the rate, its 95 % Wilson interval and
    whether the interval lies above the chance rate :data:`FIG7_CHANCE`."""
    out = {}
    for name, e in errors.items():
        n = int(len(e))
        k = int(np.sum(np.asarray(e) <= within))
        low, high = wilson_interval(k, n)
        out[name] = {"within": k, "trials": n, "rate": k / n, "low": low, "high": high,
                     "above_chance": low > FIG7_CHANCE}
    return out

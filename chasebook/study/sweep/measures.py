"""What one trial of a sweep reports: the per-trial measures of the table, in table order (see
:mod:`chasebook.study.sweep`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from chasebook.learning.training import windowed_mean
from chasebook.study.experiments import relapse_count

__all__ = ["TABLE_WINDOW", "MEASURES", "RELAPSE_FACTORS", "COLLAPSE_LEARNED", "COLLAPSE_CAPTURE",
           "trial_measures"]

TABLE_WINDOW = 10
"""episodes per window of the training measures (Fig. 3 averages over ten episodes)"""

MEASURES = ("final_window_steps", "best_window_steps", "final_window_std", "eval_mean_steps",
            "eval_capture_rate", "relapses_1_5x", "relapses_2x", "relapses_3x", "collapsed",
            "alpha_floor_hits")
"""the per-trial measures, in table order (see :mod:`chasebook.study.sweep`)"""

RELAPSE_FACTORS = {"relapses_1_5x": 1.5, "relapses_2x": 2.0, "relapses_3x": 3.0}

COLLAPSE_LEARNED = 0.5
"""a trial *had learned* when a training window averaged at most this fraction of the cap"""

COLLAPSE_CAPTURE = 0.5
"""a trained pair *has collapsed* when it captures in fewer than this fraction of the
evaluation episodes (after having learned)"""


def trial_measures(result, evaluation, window: int = TABLE_WINDOW) -> dict[str, Any]:
    """The per-trial measures (:data:`MEASURES`) of a TrainResult and its EvalResult."""
    steps = np.asarray(result.steps)
    if steps.shape[0] < window:
        raise ValueError(f"a trial needs at least one window of {window} episodes, got "
                         f"{steps.shape[0]}")
    curve = windowed_mean(steps, window)
    final, best = float(curve[-1]), float(curve.min())
    last = steps[(curve.shape[0] - 1) * window: curve.shape[0] * window]
    row = {"final_window_steps": final, "best_window_steps": best,
           "final_window_std": float(np.std(last)),
           "eval_mean_steps": float(evaluation.mean_steps),
           "eval_capture_rate": float(evaluation.capture_rate)}
    for col, factor in RELAPSE_FACTORS.items():
        row[col] = int(relapse_count(curve, factor))
    learned = best <= COLLAPSE_LEARNED * result.config.max_steps
    row["collapsed"] = bool(learned and evaluation.capture_rate < COLLAPSE_CAPTURE)
    row["alpha_floor_hits"] = int(np.sum(result.alpha_floor_hits))
    return row

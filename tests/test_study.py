"""chasebook.study.annealing: the helpers of the annealing study, on small hand-made tables."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from chasebook import ChaseConfig, train_batch
from chasebook.study import annealing as study


# ------------------------------------------------------------------------------ binomial
@pytest.mark.parametrize("k, n, low, high", [
    # reference values of the Wilson score interval, z = 1.959964
    (0, 10, 0.0, 0.27754),
    (5, 10, 0.23659, 0.76341),
    (10, 10, 0.72246, 1.0),
    (3, 10, 0.10779, 0.60322),
])
def test_wilson_interval_matches_reference_values(k, n, low, high):
    lo, hi = study.wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=1e-4) and hi == pytest.approx(high, abs=1e-4)


def test_wilson_interval_contains_the_rate_and_narrows_with_n():
    for n in (5, 20, 80):
        lo, hi = study.wilson_interval(n // 4, n)
        assert lo <= (n // 4) / n <= hi
    assert np.diff([np.subtract(*study.wilson_interval(n // 2, n)[::-1])
                    for n in (10, 40, 160)]).max() < 0


@pytest.mark.parametrize("k, n, error", [(-1, 10, ValueError), (11, 10, ValueError),
                                         (1, 0, ValueError), (1.5, 10, TypeError)])
def test_wilson_interval_rejects_bad_counts(k, n, error):
    with pytest.raises(error):
        study.wilson_interval(k, n)


def test_fig7_chance_rate_is_a_quarter():
    assert study.FIG7_CHANCE == 0.25
    counts = study.fig7_counts({"B-1": np.array([10.0, 50.0, 44.9, 180.0])})
    assert counts["B-1"]["within"] == 2 and counts["B-1"]["trials"] == 4
    assert counts["B-1"]["above_chance"] == (counts["B-1"]["low"] > 0.25)


# ------------------------------------------------------------------------------- tables
def _table(values: dict[tuple[float, float], list[float]], relapses=None, collapsed=None):
    """A map-shaped table: cells (eta, gamma) -> evaluated steps per seed."""
    rows = []
    for cell, ((eta, gamma), steps) in enumerate(values.items()):
        for seed, v in enumerate(steps):
            r = (relapses or {}).get((eta, gamma), [0] * len(steps))[seed]
            rows.append({"cell": cell, "cell_name": f"eta={eta} gamma={gamma}", "anneal": True,
                         "eta": eta, "gamma": gamma, "seed": seed,
                         "final_window_steps": v, "best_window_steps": v / 2,
                         "final_window_std": 1.0, "eval_mean_steps": v,
                         "eval_capture_rate": 1.0, "relapses_1_5x": r, "relapses_2x": r,
                         "relapses_3x": r,
                         "collapsed": bool((collapsed or {}).get((eta, gamma), [False] *
                                                                   len(steps))[seed]),
                         "alpha_floor_hits": 0, "config_hash": "x"})
    return pd.DataFrame(rows)


def test_map_summary_counts_and_intervals():
    t = _table({(0.1, 0.99): [10, 12, 14], (0.1, 1.0): [20, 20, 20]},
               collapsed={(0.1, 1.0): [True, False, True]})
    s = study.map_summary(t)
    assert list(s["schedule"]) == ["γ = 0.99", "constant"]
    assert list(s["collapses"]) == [0, 2]
    assert s["mean"].tolist() == [12.0, 20.0]
    assert s.loc[0, "ci_low"] <= 12 <= s.loc[0, "ci_high"]
    assert s.loc[1, "ci_low"] == s.loc[1, "ci_high"] == 20.0


def test_annealing_effects_pairs_by_seed_and_adjusts_within_the_family():
    # annealing: 5 fewer steps in every one of 8 trials, fewer relapses in every trial
    steps = [10, 20, 30, 40, 12, 22, 32, 42]
    t = _table({(0.5, 0.99): steps, (0.5, 1.0): [v + 5 for v in steps]},
               relapses={(0.5, 0.99): [0, 1] * 4, (0.5, 1.0): [3, 4] * 4})
    e = study.annealing_effects(t).iloc[0]
    assert e["steps_diff"] == -5 and e["steps_diff_low"] == e["steps_diff_high"] == -5
    assert e["steps_p"] == e["steps_p_holm"] == 2 / 256     # a family of one
    assert e["performance"] == "better" and e["stability"] == "more stable"
    # a second pair with no effect doubles the smallest adjusted p (Holm over 2)
    t2 = _table({(0.5, 0.99): steps, (0.5, 1.0): [v + 5 for v in steps],
                 (0.8, 0.99): steps, (0.8, 1.0): steps},
                relapses={(0.5, 0.99): [0, 1] * 4, (0.5, 1.0): [3, 4] * 4})
    e2 = study.annealing_effects(t2).set_index("eta")
    assert e2.loc[0.5, "steps_p_holm"] == 2 * 2 / 256 and e2.attrs["family_size"] == 2
    assert e2.loc[0.8, "performance"] == "no clear difference"
    # four pairs are too few for any exact test to reach 0.05: no verdict from noise
    small = _table({(0.5, 0.99): [10, 20, 30, 40], (0.5, 1.0): [15, 25, 35, 45]})
    e3 = study.annealing_effects(small).iloc[0]
    assert e3["steps_p"] == 0.125 and e3["performance"] == "no clear difference"


def test_relapses_count_only_where_a_relapse_is_possible():
    """A collapsed trial sits at the cap and cannot relapse: it leaves the relapse measure."""
    steps = [10, 20, 30, 40, 12, 22, 32, 42]
    t = _table({(0.5, 0.99): steps, (0.5, 1.0): steps},
               relapses={(0.5, 0.99): [5] * 8, (0.5, 1.0): [0] * 8},
               collapsed={(0.5, 0.99): [True] * 8})
    t.loc[t["gamma"] == 0.99, "eval_capture_rate"] = 0.0     # learned, then lost it all
    e = study.annealing_effects(t).iloc[0]
    assert e["relapse_pairs"] == 0 and np.isnan(e["relapse_diff"])   # no relapse counted
    assert e["collapses_annealed"] == 8 and e["stability"] == "less stable"   # the collapses


def test_choose_headline_changes_only_on_evidence():
    close = _table({(0.1, 1.0): [15, 16, 17, 16], (0.2, 1.0): [14, 16, 15, 15]})
    choice = study.choose_headline(study.map_summary(close), 0.1, 1.0)
    assert choice["winner"]["eta"] == 0.2 and not choice["change"] and choice["eta"] == 0.1
    apart = _table({(0.1, 1.0): [30, 31, 32, 31], (0.2, 1.0): [14, 16, 15, 15]})
    choice = study.choose_headline(study.map_summary(apart), 0.1, 1.0)
    assert choice["change"] and choice["eta"] == 0.2 and choice["gamma"] == 1.0


def test_choose_headline_prefers_the_lowest_collapse_rate():
    t = _table({(0.1, 1.0): [15, 16, 17, 16], (0.8, 1.0): [5, 5, 5, 5]},
               collapsed={(0.8, 1.0): [True, False, False, False]})
    assert study.choose_headline(study.map_summary(t), 0.1, 1.0)["winner"]["eta"] == 0.1


def test_gamma_one_is_the_constant_step_bit_for_bit():
    """The map writes the constant eta as gamma = 1: the same numbers as anneal=False."""
    base = ChaseConfig.headline(max_steps=30)
    a = train_batch(base.replace(anneal=False), [0, 1], n_episodes=4)
    b = train_batch(base.replace(anneal=True, gamma=1.0), [0, 1], n_episodes=4)
    for x, y in zip(a, b):
        for name in ("steps", "eta", "mean_abs_td", "snapshot_weights", "snapshot_centres"):
            assert np.array_equal(getattr(x, name), getattr(y, name)), name


def test_commands_name_the_tables():
    assert set(study.TABLES) == {"annealing_map", "annealing_map_rho0.1",
                                 "annealing_map_heldout",
                                 *(f"sensitivity_{f}" for f in study.SENSITIVITY)}
    for name, command in study.TABLES.items():
        seeds = "--seeds 10-19" if name == "annealing_map_heldout" else "--seeds 0-9"
        assert command.startswith("chasebook sweep ") and seeds in command
    held = study.TABLES["annealing_map_heldout"]
    assert f"--eval-seed {study.HELDOUT_EVAL_SEED}" in held and study.HELDOUT_EVAL_SEED != 2002
    assert held.split("--seeds")[0] == study.TABLES["annealing_map"].split("--seeds")[0]
    assert math.isclose(study.MAP_GAMMAS[-1], 1.0)

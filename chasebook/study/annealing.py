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
import sys
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from chasebook.base.checks import check_int
from chasebook.study import stats
from chasebook.study.experiments import q_snapshots
from chasebook.study.sweep import load_curves, load_sweep, summarize
from chasebook.task.situations import SITUATIONS

__all__ = ["DATA_DIR", "FIG7_WITHIN", "FIG7_CHANCE", "wilson_interval", "fig7_errors",
           "fig7_counts", "committed_agent_paths"]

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
    trials = check_int("trials", trials, 1)
    successes = check_int("successes", successes, 0, trials)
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


# --------------------------------------------------------------------------- the tables
MAP_ETAS = (0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.0)
"""eta_0 of the annealing map"""

MAP_GAMMAS = (0.99, 0.996, 0.999, 1.0)
"""annealing schedules of the map: eta_t = eta_0 gamma^t; gamma = 1 is the constant eta
(eta_0 * 1^t = eta_0 exactly, the same floating-point numbers as ``anneal=False``)"""

MAP_SEEDS = "0-9"
"""training seeds of every committed table that choices are made on"""

HELDOUT_SEEDS = "10-19"
"""training seeds of the held-out copy of the map: no choice (the headline cell, the best cell,
the thresholds) was made on them"""

HELDOUT_EVAL_SEED = 2003
"""evaluation seed of the held-out copy (every other table is evaluated with seed 2002)"""

RHO_ROW_ETAS = (0.1, 0.3, 1.0)
"""eta_0 of the paper's rho = 0.1 row: the paper's 0.1, and two larger steps (with rho = 0.1
most trials of a small step run to the cap in most episodes, the costliest trials there are)"""

RHO_ROW_GAMMAS = (0.996, 1.0)
"""schedules of the paper's rho = 0.1 row: the paper's gamma and the constant eta"""


def _sweep(config: str, sets: dict[str, str], out: str, seeds: str = MAP_SEEDS,
           eval_seed: int | None = None) -> str:
    parts = [f"chasebook sweep --config {config}"]
    parts += [f"--set {k}={v}" for k, v in sets.items()]
    parts += [f"--seeds {seeds}"]
    if eval_seed is not None:
        parts += [f"--eval-seed {eval_seed}"]
    parts += [f"--out _build/sweeps/{out}"]
    return " ".join(parts)


def _values(values) -> str:
    return ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values)


TABLES: dict[str, str] = {
    "annealing_map": _sweep("headline", {"anneal": "True", "eta": _values(MAP_ETAS),
                                         "gamma": _values(MAP_GAMMAS)}, "annealing-map"),
    "annealing_map_rho0.1": _sweep("paper", {"eta": _values(RHO_ROW_ETAS),
                                             "gamma": _values(RHO_ROW_GAMMAS)},
                                   "annealing-map-rho0.1"),
    "annealing_map_heldout": _sweep("headline", {"anneal": "True", "eta": _values(MAP_ETAS),
                                                 "gamma": _values(MAP_GAMMAS)},
                                    "annealing-map-heldout", seeds=HELDOUT_SEEDS,
                                    eval_seed=HELDOUT_EVAL_SEED),
}

SENSITIVITY: dict[str, tuple[Any, str]] = {
    "prey_candidates": (64, "the prey draws 64 candidate moves instead of 8, so it almost "
                            "never stays put"),
    "action_noise": (0.2, "twice the noise on the length of each move"),
    "state_scale": (None, "relative positions scaled by 2/L into [-1, 1]"),
    "init_sigma": (1.0, "initial width of every unit 1 instead of 0.5"),
    "max_steps": (400, "episodes capped at 400 steps instead of 200 (a capped episode counts "
                       "the cap)"),
    "reward_one_in_zone": (-0.2, "exactly one chaser in the zone pays like neither (-0.2)"),
    "case1_symmetric": (True, "case 1 also with the roles of A and B swapped"),
    "search_shrink": (0.05, "the printed shrink factor of the mesh search, I_1 = 0.05 I_0"),
    "update_action": ("executed", "Q trained at the noisy move the chaser made, not at the "
                                  "action it chose"),
    "decision_order": ("a_then_b", "B decides after seeing A's move"),
}
"""The open choices flipped one at a time on the headline configuration: field -> (the
alternative, what it means).  Each is a table ``sensitivity_<field>`` of ten trials."""

for _field, (_value, _) in SENSITIVITY.items():
    TABLES[f"sensitivity_{_field}"] = _sweep(
        "headline", {_field: "None" if _value is None else str(_value)},
        f"sensitivity-{_field}")
del _field, _value

"""Every committed table (``chasebook/data/<name>.csv``) and the command that writes it: the
command leaves the table in ``<out>/trials.csv``, which is the committed file byte for byte."""


def table_path(name: str) -> Path:
    """Path of a committed table."""
    if name not in TABLES:
        raise ValueError(f"no committed table {name!r}; there are {sorted(TABLES)}")
    return DATA_DIR / f"{name}.csv"


def load_table(name: str):
    """A committed per-trial table as a pandas DataFrame (the columns of
    :mod:`chasebook.study.sweep`'s tidy table)."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    path = table_path(name)
    if not path.is_file():
        raise FileNotFoundError(f"committed table {path} is missing; regenerate it with: "
                                f"{TABLES[name]}")
    table = pd.read_csv(path)
    table["collapsed"] = table["collapsed"].astype(bool)
    return table


def schedule_label(gamma: float) -> str:
    """'constant' for gamma = 1, else 'gamma = 0.996' (the annealing schedule of a cell)."""
    return "constant" if float(gamma) == 1.0 else f"γ = {float(gamma):g}"


def map_summary(table, seed: int = 0, max_steps: int = 200):
    """One row per cell of a map table: its axes, ``schedule``, the evaluated steps' mean with
    its 95 % interval (:data:`chasebook.study.stats.RECOMMENDED`, bounded by 0 and the cap; the
    method the coverage simulation chose), the cell's shape (``class``,
    :func:`chasebook.study.stats.classify_cell`) and, for cells whose trials split, the collapse
    count with its exact interval and the mean over the trials that did not fail (``rest_*``,
    :func:`chasebook.study.stats.cell_summary`); the capture rate, the collapse count and rate, the
    number of trials that ever ``learned`` (a training window at or below half the cap
    ``max_steps``), relapses at 1.5x, 2x and 3x (summed over trials and per trial), the final
    window's mean and its spread across trials."""
    out = summarize(table, "eval_mean_steps", seed=seed, n_boot=2)
    shaped = stats.cell_summary(table, seed=seed, max_steps=max_steps).set_index("cell")
    for col in ("ci_low", "ci_high", "class", "collapse_low", "collapse_high", "failed",
                "rest_mean", "rest_low", "rest_high"):
        out[col] = shaped.loc[out["cell"], col].to_numpy()
    groups = table.groupby("cell", sort=True)
    out["schedule"] = [schedule_label(g) for g in out["gamma"]]
    out["capture_rate"] = groups["eval_capture_rate"].mean().to_numpy()
    out["collapses"] = groups["collapsed"].sum().astype(int).to_numpy()
    out["learned"] = groups["best_window_steps"].apply(
        lambda b: int(np.sum(b <= COLLAPSE_LEARNED * max_steps))).astype(int).to_numpy()
    out["final_mean"] = groups["final_window_steps"].mean().to_numpy()
    for col in ("relapses_1_5x", "relapses_2x", "relapses_3x"):
        out[col] = groups[col].sum().astype(int).to_numpy()
        out[col + "_per_trial"] = groups[col].mean().to_numpy()
    return out


def cell_of(summary, **values):
    """The one row of ``summary`` whose columns equal ``values`` (floats compared exactly)."""
    mask = np.ones(len(summary), dtype=bool)
    for k, v in values.items():
        mask &= summary[k].to_numpy() == v
    if mask.sum() != 1:
        raise ValueError(f"{int(mask.sum())} cells match {values}")
    return summary[mask].iloc[0]


HEADLINE_RULE = ("Among the cells of the ρ = 1 map with the lowest collapse rate (none "
                 "collapsed, if any such cell exists), take the one "
                 "with the lowest mean evaluated steps. The headline configuration changes to "
                 "that cell only if its 95 % interval lies entirely below the interval of the "
                 "current headline's cell; otherwise the current headline stays, because a "
                 "difference inside the intervals is not evidence.")
"""The rule by which the headline configuration is chosen from the annealing map (stated
before the map was computed)."""


def choose_headline(summary, current_eta: float, current_gamma: float) -> dict:
    """Apply :data:`HEADLINE_RULE` to a :func:`map_summary`.

    Returns the winner's row (``winner``), the current headline's row (``current``), whether the
    rule changes the headline (``change``) and the chosen ``eta`` and ``gamma``.
    """
    free = summary[summary["collapse_rate"] == summary["collapse_rate"].min()]
    winner = free.sort_values(["mean", "cell"], kind="stable").iloc[0]
    current = cell_of(summary, eta=current_eta, gamma=current_gamma)
    change = bool(winner["cell"] != current["cell"] and winner["ci_high"] < current["ci_low"])
    chosen = winner if change else current
    return {"winner": winner, "current": current, "change": change,
            "eta": float(chosen["eta"]), "gamma": float(chosen["gamma"])}


RELAPSE_COLUMNS = {"relapses_1_5x": 1.5, "relapses_2x": 2.0, "relapses_3x": 3.0}
"""relapse counts of the tables and their thresholds (times the best window so far)"""

COLLAPSE_LEARNED = 0.5
"""a trial *learned* when some training window averaged at most this fraction of the cap
(the sweep's collapse flag uses the same rule)"""


FAMILY_LEVEL = 0.05
"""family-wise error rate of every family of comparisons (Holm's procedure within it)"""


def _paired(table, column: str, eta: float, gamma: float, reference_gamma: float,
            seed: int, test: bool = False) -> dict:
    """Mean over seeds of (cell (eta, gamma) - cell (eta, reference_gamma)) of ``column``
    (booleans count 0 or 1), paired by seed (both cells start from the same networks and
    worlds), with its 95 % interval (:data:`chasebook.study.stats.RECOMMENDED`, the method the
    coverage simulation chose) and, with ``test``, the exact sign-flip p-value."""
    a = table[(table["eta"] == eta) & (table["gamma"] == gamma)].set_index("seed")[column]
    b = table[(table["eta"] == eta) & (table["gamma"] == reference_gamma)].set_index("seed")[
        column]
    if not len(a) or sorted(a.index) != sorted(b.index):
        raise ValueError(f"cells eta={eta} gamma={gamma} and gamma={reference_gamma} need the "
                         f"same seeds")
    diff = (a.astype(float) - b.loc[a.index].astype(float)).to_numpy()
    if np.all(diff == diff[0]):
        low = high = float(diff[0])
    else:
        low, high = stats.mean_interval(diff, seed=seed)
    out = {"mean": float(diff.mean()), "low": low, "high": high, "n": int(diff.size)}
    if test:
        out["p"] = stats.sign_flip_test(diff)
    return out


def annealing_effects(table, seed: int = 0, max_steps: int = 200):
    """Each annealed cell of a map table against the constant-eta cell of the same eta_0
    (gamma = 1), paired by seed; every verdict Holm-adjusted within its family (all the pairs
    of the table, one family per measure, at :data:`FAMILY_LEVEL`).

    One row per (eta, gamma < 1): the paired differences (annealed - constant) of the evaluated
    steps, of the relapses per trial at 1.5x, 2x and 3x and of the collapsed trials, each a
    mean with a 95 % interval (:data:`chasebook.study.stats.RECOMMENDED`); the collapse counts of
    both; the measures of :func:`chasebook.study.stats.stability_effects` (collapses, paired by
    seed, exact McNemar; relapses at 2x counted only among trials that learned and did not
    collapse, where a relapse can happen), with raw and adjusted p-values; and the verdicts:

    ``stability``
        ``"more stable"`` if annealing is lower on one of the two measures after adjustment
        and higher on none, ``"less stable"`` the other way, ``"mixed"`` if both,
        ``"not comparable"`` when no constant-step trial ever learned (no training window at
        or below half the cap ``max_steps``: a trial that never learned cannot relapse or
        collapse); else ``"no clear difference"``; ``stability_unadjusted`` the same rule on the
        raw p-values;
    ``performance``
        ``"better"`` / ``"worse"`` if the evaluated steps are lower / higher with annealing,
        Holm-adjusted sign-flip p at most :data:`FAMILY_LEVEL`, else ``"no clear difference"``;
        ``performance_unadjusted`` on the raw p.

    ``attrs["family_size"]`` is the number of pairs (each measure's family).
    """
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    rows = []
    etas = sorted(set(table["eta"]))
    gammas = sorted(g for g in set(table["gamma"]) if g != 1.0)
    for eta in etas:
        constant = table[(table["eta"] == eta) & (table["gamma"] == 1.0)]
        for gamma in gammas:
            annealed = table[(table["eta"] == eta) & (table["gamma"] == gamma)]
            if not len(constant) or not len(annealed):
                continue
            row = {"eta": eta, "gamma": gamma, "schedule": schedule_label(gamma)}
            steps = _paired(table, "eval_mean_steps", eta, gamma, 1.0, seed, test=True)
            row.update({"steps_diff": steps["mean"], "steps_diff_low": steps["low"],
                        "steps_diff_high": steps["high"], "steps_p": steps["p"],
                        "n": steps["n"]})
            for col in RELAPSE_COLUMNS:
                d = _paired(table, col, eta, gamma, 1.0, seed)
                row.update({f"{col}_diff": d["mean"], f"{col}_diff_low": d["low"],
                            f"{col}_diff_high": d["high"]})
            row["collapses_annealed"] = int(annealed["collapsed"].sum())
            row["collapses_constant"] = int(constant["collapsed"].sum())
            lost = _paired(table, "collapsed", eta, gamma, 1.0, seed)
            row.update({"collapsed_diff": lost["mean"], "collapsed_diff_low": lost["low"],
                        "collapsed_diff_high": lost["high"]})
            rows.append(row)
    out = pd.DataFrame(rows)
    if not len(out):
        return out
    learned = COLLAPSE_LEARNED * max_steps
    stab = stats.stability_effects(table, learned_steps=learned, level=FAMILY_LEVEL)
    raw = stats.stability_effects(table, learned_steps=learned, adjust=None,
                                  level=FAMILY_LEVEL)
    keep = ["collapse_p", "collapse_p_adj", "relapse_pairs", "relapse_diff", "relapse_p",
            "relapse_p_adj", "constant_learned", "stability"]
    out = out.merge(stab[["eta", "gamma"] + keep], on=["eta", "gamma"], how="left")
    out = out.merge(raw[["eta", "gamma", "stability"]].rename(
        columns={"stability": "stability_unadjusted"}), on=["eta", "gamma"], how="left")
    out["steps_p_holm"] = stats.holm(out["steps_p"].to_numpy())

    def perf(p, diff):
        return ("no clear difference" if p > FAMILY_LEVEL else
                "better" if diff < 0 else "worse")

    out["performance"] = [perf(p, d) for p, d in zip(out["steps_p_holm"], out["steps_diff"])]
    out["performance_unadjusted"] = [perf(p, d) for p, d in zip(out["steps_p"],
                                                                out["steps_diff"])]
    out.attrs["family_size"] = len(out)
    return out


def pooled_map(names=("annealing_map", "annealing_map_heldout")):
    """The committed map tables of the same grid stacked (seeds 0-9 and the held-out seeds
    10-19 by default), for comparisons fixed before either was run: twenty trials per cell."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    tables = [load_table(n) for n in names]
    cells = {tuple(sorted(set(zip(t["cell"], t["cell_name"])))) for t in tables}
    if len(cells) != 1:
        raise ValueError(f"tables {names} are not of the same grid")
    out = pd.concat(tables, ignore_index=True)
    if out.duplicated(["cell", "seed"]).any():
        raise ValueError(f"tables {names} share (cell, seed) pairs")
    return out.sort_values(["cell", "seed"], kind="stable").reset_index(drop=True)


# ------------------------------------------------------------------------- learning curves
def curves_table(store, table=None):
    """Windowed training steps (windows of 10 episodes, as in Fig. 3) of every trial of a
    sweep store, one row per trial: ``cell``, ``seed``, then ``w1``, ``w2``, ... (the window
    ending at episode 10, 20, ...)."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    table = load_sweep(store) if table is None else table
    curves = load_curves(store, table)
    rows = []
    for cell, seeds in table.groupby("cell", sort=True)["seed"]:
        for seed, curve in zip(seeds, curves[int(cell)]):
            rows.append({"cell": int(cell), "seed": int(seed),
                         **{f"w{k + 1}": float(v) for k, v in enumerate(curve)}})
    return pd.DataFrame(rows)


def write_curves(store, path) -> Path:
    """Write :func:`curves_table` of ``store`` as CSV (fixed format, the same bytes for the
    same store)."""
    path = Path(path)
    text = curves_table(store).to_csv(index=False, float_format="%.12g", lineterminator="\n")
    path.write_bytes(text.encode())
    return path


CURVES: dict[str, str] = {
    f"{name}_curves": f"python -m chasebook.study.annealing curves {TABLES[name].rsplit('--out ', 1)[1]}"
                      f" chasebook/data/{name}_curves.csv"
    for name in ("annealing_map", "annealing_map_rho0.1")
}
"""The committed learning curves of the map's trials and the command that writes each (from
the store the table's sweep left behind)."""

AGENTS: dict[str, str] = {
    "headline_agents": "chasebook train --config headline --trials 10 --seed 0 "
                       "--out chasebook/data",
}
"""The committed trained agents (``chasebook/data/<name>_seed<S>.npz``, one per seed) and the
command that writes them (:func:`committed_agent_paths`)."""


def load_curves_table(name: str):
    """Committed learning curves: ``{cell: array (seeds, windows)}`` in seed order."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    path = DATA_DIR / f"{name}_curves.csv"
    if not path.is_file():
        raise FileNotFoundError(f"committed curves {path} are missing; regenerate them with: "
                                f"{CURVES.get(name + '_curves', '?')}")
    return curves_by_cell(pd.read_csv(path))


def curves_by_cell(curves) -> dict[int, np.ndarray]:
    """``{cell: (seeds, windows)}`` from a :func:`curves_table`."""
    windows = [c for c in curves.columns if c.startswith("w")]
    return {int(cell): group.sort_values("seed")[windows].to_numpy(dtype=float)
            for cell, group in curves.groupby("cell", sort=True)}


# -------------------------------------------------------------------------------- verdicts
CAPTURE_CRITERION = 0.9
"""the book's criterion for 'learned to capture from both sides': the lower end of the 95 %
interval of the evaluated capture rate at least this"""


def cell_text(row) -> str:
    """A :func:`map_summary` row in words: the mean with its interval, or, for a cell whose
    trials split (class ``bimodal``), how many failed and the mean of the others, since no
    interval of the mean holds its coverage there (chapter 8)."""
    if row["class"] != "bimodal":
        return f"{row['mean']:.1f} [{row['ci_low']:.1f}, {row['ci_high']:.1f}] steps"
    text = f"{int(row['failed'])} of {int(row['n'])} trials fail"
    if row["failed"] < row["n"]:
        text += f", the others {row['rest_mean']:.1f} steps"
        if np.isfinite(row["rest_low"]):
            text += f" [{row['rest_low']:.1f}, {row['rest_high']:.1f}]"
    return text


# ----------------------------------------------------------------------------- sensitivity
def sensitivity_summary(reference, flipped: dict, seed: int = 0, max_steps: float = 200):
    """One row per flipped open choice against the reference trials (the headline cell of the
    map, the same seeds): the alternative's evaluated steps (mean, 95 % interval by
    :data:`chasebook.study.stats.RECOMMENDED`, bounded by 0 and the cap), the paired difference
    alternative - reference with its interval and exact sign-flip ``p``, ``p_holm`` adjusted
    by Holm's procedure over the family of all the flips (``family_size``), the collapse count,
    and ``matters``: the adjusted p at most :data:`FAMILY_LEVEL` (``matters_unadjusted``: the
    raw p).

    ``reference`` is the table of the reference trials; ``flipped`` maps a field name to the
    table of its one-cell sweep.
    """
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    ref = reference.set_index("seed")
    rows = []
    for field, table in flipped.items():
        alt = table.set_index("seed")
        if sorted(alt.index) != sorted(ref.index):
            raise ValueError(f"sensitivity table {field!r} has seeds {sorted(alt.index)}, the "
                             f"reference {sorted(ref.index)}")
        values = alt["eval_mean_steps"].to_numpy(dtype=float)
        base = ref.loc[alt.index, "eval_mean_steps"].to_numpy(dtype=float)
        low, high = stats.mean_interval(values, seed=seed, bounds=(0, max_steps))
        d = stats.paired_difference(values, base, seed=seed,
                                    bounds=(-max_steps, max_steps))
        value = SENSITIVITY[field][0] if field in SENSITIVITY else table[field].iloc[0]
        rows.append({"field": field, "alternative": value,
                     "meaning": SENSITIVITY.get(field, (None, ""))[1], "n": int(values.size),
                     "mean": float(values.mean()), "ci_low": low, "ci_high": high,
                     "diff": d["mean"], "diff_low": d["low"], "diff_high": d["high"],
                     "p": d["p"], "collapses": int(alt["collapsed"].sum()),
                     "capture_rate": float(alt["eval_capture_rate"].mean())})
    out = pd.DataFrame(rows)
    if len(out):
        out["p_holm"] = stats.holm(out["p"].to_numpy())
        out["family_size"] = len(out)
        out["matters"] = out["p_holm"] <= FAMILY_LEVEL
        out["matters_unadjusted"] = out["p"] <= FAMILY_LEVEL
    return out


def main(argv=None) -> int:
    """``python -m chasebook.study.annealing curves STORE OUT.csv``: write a store's learning
    curves."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if len(argv) != 3 or argv[0] != "curves":
        print("usage: python -m chasebook.study.annealing curves STORE OUT.csv", file=sys.stderr)
        return 2
    print(write_curves(argv[1], argv[2]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

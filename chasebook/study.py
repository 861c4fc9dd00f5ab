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
from typing import Any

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
    from chasebook.experiments import q_snapshots
    from chasebook.situations import SITUATIONS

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

RHO_ROW_ETAS = (0.1, 0.3, 1.0)
"""eta_0 of the paper's rho = 0.1 row: the paper's 0.1, and two larger steps (with rho = 0.1
most trials of a small step run to the cap in most episodes, the costliest trials there are)"""

RHO_ROW_GAMMAS = (0.996, 1.0)
"""schedules of the paper's rho = 0.1 row: the paper's gamma and the constant eta"""


def _sweep(config: str, sets: dict[str, str], out: str) -> str:
    parts = [f"chasebook sweep --config {config}"]
    parts += [f"--set {k}={v}" for k, v in sets.items()]
    parts += [f"--seeds {MAP_SEEDS}", f"--out _build/sweeps/{out}"]
    return " ".join(parts)


def _values(values) -> str:
    return ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values)


TABLES: dict[str, str] = {
    "annealing_map": _sweep("headline", {"anneal": "True", "eta": _values(MAP_ETAS),
                                         "gamma": _values(MAP_GAMMAS)}, "annealing-map"),
    "annealing_map_rho0.1": _sweep("paper", {"eta": _values(RHO_ROW_ETAS),
                                             "gamma": _values(RHO_ROW_GAMMAS)},
                                   "annealing-map-rho0.1"),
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
    :mod:`chasebook.sweep`'s tidy table)."""
    import pandas as pd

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
    a 95 % bootstrap interval (:func:`chasebook.sweep.summarize`, seeded), the capture rate,
    the collapse count and rate, the number of trials that ever ``learned`` (a training window
    at or below half the cap ``max_steps``), relapses at 1.5x, 2x and 3x (summed over trials and per
    trial), the final window's mean and its spread across trials."""
    from chasebook.sweep import summarize

    out = summarize(table, "eval_mean_steps", seed=seed)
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


def _paired(table, column: str, eta: float, gamma: float, reference_gamma: float,
            seed: int) -> dict:
    """Mean over seeds of (cell (eta, gamma) - cell (eta, reference_gamma)) of ``column``
    (booleans count 0 or 1),
    paired by seed (both cells start from the same networks and worlds), with its 95 %
    bootstrap interval (:func:`chasebook.sweep.bootstrap_ci`)."""
    from chasebook.sweep import bootstrap_ci

    a = table[(table["eta"] == eta) & (table["gamma"] == gamma)].set_index("seed")[column]
    b = table[(table["eta"] == eta) & (table["gamma"] == reference_gamma)].set_index("seed")[
        column]
    if not len(a) or sorted(a.index) != sorted(b.index):
        raise ValueError(f"cells eta={eta} gamma={gamma} and gamma={reference_gamma} need the "
                         f"same seeds")
    diff = (a.astype(float) - b.loc[a.index].astype(float)).to_numpy()
    low, high = bootstrap_ci(diff, seed=seed)
    return {"mean": float(diff.mean()), "low": low, "high": high, "n": int(diff.size)}


def _sign(interval: dict) -> int:
    """+1 if the interval lies above 0, -1 if below, 0 if it contains 0."""
    if interval["low"] > 0:
        return 1
    if interval["high"] < 0:
        return -1
    return 0


def annealing_effects(table, seed: int = 0, max_steps: int = 200):
    """Each annealed cell of a map table against the constant-eta cell of the same eta_0
    (gamma = 1), paired by seed.

    One row per (eta, gamma < 1): the paired difference (annealed - constant) of the evaluated
    steps and of the relapses per trial at 1.5x, 2x and 3x, each a mean with a 95 % bootstrap
    interval; the collapse counts of both; and two verdicts:

    ``stability``
        ``"more stable"`` if annealing has fewer collapsed trials (the paired difference's
        interval below 0), or fewer relapses with the interval below 0 at *every* threshold,
        and neither measure says the opposite; ``"less stable"`` the other way round;
        ``"not comparable"`` when no constant-step trial ever learned (no training window at
        or below half the cap ``max_steps``: a trial that never learned cannot relapse or
        collapse); else ``"no clear difference"`` (within the noise, a conclusion that flips
        with the threshold, or the two measures disagreeing);
    ``performance``
        ``"better"`` / ``"worse"`` if the evaluated steps' interval lies below / above 0
        (fewer / more steps to capture with annealing), else ``"no clear difference"``.
    """
    import pandas as pd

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
            steps = _paired(table, "eval_mean_steps", eta, gamma, 1.0, seed)
            row.update({f"steps_diff{k}": v for k, v in
                        (("", steps["mean"]), ("_low", steps["low"]),
                         ("_high", steps["high"]))})
            signs = []
            for col in RELAPSE_COLUMNS:
                d = _paired(table, col, eta, gamma, 1.0, seed)
                row.update({f"{col}_diff": d["mean"], f"{col}_diff_low": d["low"],
                            f"{col}_diff_high": d["high"]})
                signs.append(_sign(d))
            row["collapses_annealed"] = int(annealed["collapsed"].sum())
            row["collapses_constant"] = int(constant["collapsed"].sum())
            lost = _paired(table, "collapsed", eta, gamma, 1.0, seed)
            row.update({"collapsed_diff": lost["mean"], "collapsed_diff_low": lost["low"],
                        "collapsed_diff_high": lost["high"]})
            relapse = (-1 if all(s < 0 for s in signs) else 1 if all(s > 0 for s in signs)
                       else 0)
            votes = {relapse, _sign(lost)} - {0}
            row["stability"] = ("more stable" if votes == {-1} else
                                "less stable" if votes == {1} else "no clear difference")
            # a constant step that never learned has nothing to lose: no relapse, no collapse
            row["constant_learned"] = int(np.sum(constant["best_window_steps"]
                                                 <= COLLAPSE_LEARNED * max_steps))
            if row["constant_learned"] == 0:
                row["stability"] = "not comparable"
            row["performance"] = {-1: "better", 1: "worse", 0: "no clear difference"}[
                _sign(steps)]
            rows.append(row)
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------- learning curves
def curves_table(store, table=None):
    """Windowed training steps (windows of 10 episodes, as in Fig. 3) of every trial of a
    sweep store, one row per trial: ``cell``, ``seed``, then ``w1``, ``w2``, ... (the window
    ending at episode 10, 20, ...)."""
    import pandas as pd

    from chasebook.sweep import load_curves, load_sweep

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
    f"{name}_curves": f"python -m chasebook.study curves {TABLES[name].rsplit('--out ', 1)[1]}"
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
    import pandas as pd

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


def main(argv=None) -> int:
    """``python -m chasebook.study curves STORE OUT.csv``: write a store's learning curves."""
    import sys

    argv = sys.argv[1:] if argv is None else list(argv)
    if len(argv) != 3 or argv[0] != "curves":
        print("usage: python -m chasebook.study curves STORE OUT.csv", file=sys.stderr)
        return 2
    print(write_curves(argv[1], argv[2]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


# -------------------------------------------------------------------------------- verdicts
CAPTURE_CRITERION = 0.9
"""the book's criterion for 'learned to capture from both sides': the lower end of the 95 %
interval of the evaluated capture rate at least this"""


def _cells_text(frame) -> str:
    return ", ".join(f"η₀ = {r['eta']:g} {r['schedule']}" for _, r in frame.iterrows()) or "none"


def verdicts(table, cells, rho_cells, effects, *, heuristic: float, random_steps: float,
             fig7: dict, headline_eta: float, headline_gamma: float, paper_eta: float = 0.1,
             paper_gamma: float = 0.996, seed: int = 0) -> list[dict]:
    """A verdict on each claim of the paper, computed from the committed tables.

    Each entry: ``claim`` (the paper's words, paraphrased), ``criterion`` (the book's own
    criterion, not the paper's), ``evidence`` (the number with its interval), ``holds_for``
    (the cells or situations where the criterion is met) and ``verdict``: ``"reproduced"``,
    ``"partly"`` or ``"not reproduced"``.
    """
    from chasebook.sweep import bootstrap_ci

    out = []
    head = cell_of(cells, eta=headline_eta, gamma=headline_gamma)
    paper = cell_of(rho_cells, eta=paper_eta, gamma=paper_gamma)

    # 1. learning to capture
    def meets(frame):
        return frame[(frame["ci_high"] <= 3 * heuristic) & (10 * frame["ci_high"] <= random_steps)]

    ok1, ok01 = meets(cells), meets(rho_cells)
    head_ok = bool(head["cell"] in set(ok1["cell"]))
    paper_ok = bool(paper["cell"] in set(ok01["cell"]))
    out.append({
        "claim": "both chasers learn to capture the prey (§3.4, Fig. 3)",
        "criterion": "book's criterion: upper end of the 95 % interval of the evaluated steps "
                     "within 3 × the heuristic's and at most a tenth of the random chasers'",
        "evidence": f"headline cell {head['mean']:.1f} [{head['ci_low']:.1f}, "
                    f"{head['ci_high']:.1f}] steps; the paper's configuration "
                    f"{paper['mean']:.1f} [{paper['ci_low']:.1f}, {paper['ci_high']:.1f}]; "
                    f"heuristic {heuristic:.1f}, random {random_steps:.1f}",
        "holds_for": f"{len(ok1)} of {len(cells)} cells at ρ = 1; {len(ok01)} of "
                     f"{len(rho_cells)} at ρ = 0.1 ({_cells_text(ok01)})",
        "verdict": ("reproduced" if head_ok and paper_ok else "partly" if head_ok or len(ok01)
                    else "not reproduced"),
        "headline_ok": head_ok, "paper_ok": paper_ok,
    })

    # 2. cooperation from both sides
    rows = table[(table["eta"] == headline_eta) & (table["gamma"] == headline_gamma)]
    rate = rows["eval_capture_rate"].to_numpy(dtype=float)
    low, high = bootstrap_ci(rate, seed=seed)
    out.append({
        "claim": "the two chasers cooperate and attack the prey from both sides (§3.1, §3.4)",
        "criterion": "book's criterion: a capture needs both chasers in the zone, on opposite "
                     f"sides (case 1); lower end of the 95 % interval of the evaluated capture "
                     f"rate at least {CAPTURE_CRITERION:g}",
        "evidence": f"headline cell: capture rate {rate.mean():.3f} [{low:.3f}, {high:.3f}] "
                    f"over {rate.size} trials",
        "holds_for": "the headline configuration" if low >= CAPTURE_CRITERION else "—",
        "verdict": ("reproduced" if low >= CAPTURE_CRITERION else
                    "partly" if rate.mean() >= 0.5 else "not reproduced"),
        "capture_low": low,
    })

    # 3. annealing stabilises learning
    more = effects[effects["stability"] == "more stable"]
    less = effects[effects["stability"] == "less stable"]
    out.append({
        "claim": "annealing the learning coefficient stabilises learning (§2.4, Figs. 3-4)",
        "criterion": "book's criterion: against the constant step of the same η₀, paired by "
                     "seed, annealing has fewer collapsed trials, or fewer relapses at 1.5 ×, "
                     "2 × and 3 × alike, with the 95 % interval below 0, and neither measure "
                     "says the opposite",
        "evidence": f"more stable in {len(more)} of {len(effects)} (η₀, γ) pairs at ρ = 1, "
                    f"less stable in {len(less)}",
        "holds_for": _cells_text(more),
        "verdict": ("reproduced" if len(more) == len(effects) else "partly" if len(more)
                    else "not reproduced"),
        "n_more": len(more), "n_less": len(less), "n_pairs": len(effects),
    })

    # 4. Fig. 7 directions
    above = [name for name, c in fig7.items() if c["above_chance"]]
    out.append({
        "claim": "chaser B's best move is west, south and east in situations B-1, B-2, B-3 "
                 "(Figs. 6-7)",
        "criterion": f"book's criterion: the rate of trials whose greedy move lies within "
                     f"±{FIG7_WITHIN:.0f}° of the paper's direction has a 95 % Wilson interval "
                     f"above the chance rate {100 * FIG7_CHANCE:.0f} %",
        "evidence": "; ".join(f"{name}: {c['within']} of {c['trials']} "
                              f"[{100 * c['low']:.0f}, {100 * c['high']:.0f}] %"
                              for name, c in fig7.items()),
        "holds_for": ", ".join(above) or "none",
        "verdict": ("reproduced" if len(above) == len(fig7) else "partly" if above
                    else "not reproduced"),
        "situations_above": above,
    })
    return out


# ----------------------------------------------------------------------------- sensitivity
def sensitivity_summary(reference, flipped: dict, seed: int = 0):
    """One row per flipped open choice against the reference trials (the headline cell of the
    map, the same seeds): the alternative's evaluated steps (mean, 95 % bootstrap interval),
    the paired difference alternative - reference with its interval, the collapse count, and
    ``matters``: whether the difference's interval excludes 0.

    ``reference`` is the table of the reference trials; ``flipped`` maps a field name to the
    table of its one-cell sweep.
    """
    import pandas as pd

    from chasebook.sweep import bootstrap_ci

    ref = reference.set_index("seed")
    rows = []
    for field, table in flipped.items():
        alt = table.set_index("seed")
        if sorted(alt.index) != sorted(ref.index):
            raise ValueError(f"sensitivity table {field!r} has seeds {sorted(alt.index)}, the "
                             f"reference {sorted(ref.index)}")
        values = alt["eval_mean_steps"].to_numpy(dtype=float)
        diff = values - ref.loc[alt.index, "eval_mean_steps"].to_numpy(dtype=float)
        low, high = bootstrap_ci(values, seed=seed)
        dlow, dhigh = bootstrap_ci(diff, seed=seed)
        value = SENSITIVITY[field][0] if field in SENSITIVITY else table[field].iloc[0]
        rows.append({"field": field, "alternative": value,
                     "meaning": SENSITIVITY.get(field, (None, ""))[1], "n": int(values.size),
                     "mean": float(values.mean()), "ci_low": low, "ci_high": high,
                     "diff": float(diff.mean()), "diff_low": dlow, "diff_high": dhigh,
                     "collapses": int(alt["collapsed"].sum()),
                     "capture_rate": float(alt["eval_capture_rate"].mean()),
                     "matters": bool(dlow > 0 or dhigh < 0)})
    return pd.DataFrame(rows)

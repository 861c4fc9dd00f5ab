"""The tidy table of a sweep: read from its store, written byte-stable, its axis columns, the
learning curves, and bootstrap summaries per cell (see :mod:`chasebook.study.sweep`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from chasebook.base.checks import check_int, check_real
from chasebook.learning.io import load_result
from chasebook.learning.training import windowed_mean
from chasebook.study.sweep.grid import Grid
from chasebook.study.sweep.measures import MEASURES, TABLE_WINDOW
from chasebook.study.sweep.store import STORE_FORMAT, SweepStore, atomic_write

__all__ = ["load_sweep", "write_table", "axis_columns", "load_curves", "table_from_store",
           "bootstrap_ci", "summarize"]

_FLOAT_FORMAT = "%.12g"


def table_from_store(st: SweepStore, grid: Grid, seeds, mhash: str):
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    records = []
    for cell, (chash, cfg, name) in enumerate(zip(grid.hashes, grid.configs, grid.names)):
        for s in seeds:
            row = st.read_trial(chash, s, mhash)
            if row is None:
                continue
            rec = {"cell": cell, "cell_name": name}
            for axis in grid.axes:
                rec[axis] = getattr(cfg, axis)
            rec["seed"] = s
            rec.update({m: row["measures"][m] for m in MEASURES})
            rec["config_hash"] = chash
            rec["wall_time_s"] = row["wall_time_s"]
            records.append(rec)
    columns = ["cell", "cell_name", *grid.axes, "seed", *MEASURES, "config_hash",
               "wall_time_s"]
    table = pd.DataFrame.from_records(records, columns=columns)
    if len(table):
        table = table.sort_values(["cell", "seed"], kind="stable").reset_index(drop=True)
    for m in ("relapses_1_5x", "relapses_2x", "relapses_3x", "alpha_floor_hits", "cell",
              "seed"):
        table[m] = table[m].astype("int64")
    table["collapsed"] = table["collapsed"].astype(bool)
    return table


def load_sweep(store):
    """The table of the trials finished so far in ``store`` (also of an unfinished sweep)."""
    st = SweepStore(store)
    manifest = st.read_manifest()
    if manifest is None:
        raise ValueError(f"{st.path}: no sweep manifest (not a sweep store)")
    if manifest.get("format") != STORE_FORMAT:
        raise ValueError(f"{st.path}: a sweep store of format {manifest.get('format')!r}; this "
                         f"chasebook reads format {STORE_FORMAT} (rerun the sweep)")
    grid = Grid.from_dict(manifest["grid"])
    table = table_from_store(st, grid, manifest["seeds"], manifest["hash"])
    table.attrs.update(expected=len(grid) * len(manifest["seeds"]))
    return table


def write_table(table, directory) -> tuple[Path, Path]:
    """Write ``trials.csv`` (every column but ``wall_time_s``; deterministic bytes) and
    ``timings.csv`` (cell, seed, wall_time_s) into ``directory``."""
    directory = Path(directory)
    columns = [c for c in table.columns if c != "wall_time_s"]
    trials = directory / "trials.csv"
    timings = directory / "timings.csv"
    text = table[columns].to_csv(index=False, float_format=_FLOAT_FORMAT, lineterminator="\n")
    atomic_write(trials, text.encode())
    text = table[["cell", "seed", "wall_time_s"]].to_csv(index=False, float_format="%.4f",
                                                         lineterminator="\n")
    atomic_write(timings, text.encode())
    return trials, timings


def axis_columns(table) -> list[str]:
    """The axis columns of a sweep table (those between ``cell_name`` and ``seed``)."""
    cols = list(table.columns)
    try:
        return cols[cols.index("cell_name") + 1: cols.index("seed")]
    except ValueError:
        raise ValueError("not a sweep table: needs columns 'cell_name' and 'seed'") from None


def load_curves(store, table=None, window: int = TABLE_WINDOW) -> dict[int, np.ndarray]:
    """Windowed training steps of every trial of ``table`` (default: the store's), read
    from the store's result files: ``{cell: array (seeds, windows)}`` in table order."""
    st = SweepStore(store)
    table = load_sweep(store) if table is None else table
    curves: dict[int, list] = {}
    for cell, chash, seed in zip(table["cell"], table["config_hash"], table["seed"]):
        result = load_result(st.result_path(chash, int(seed)))
        curves.setdefault(int(cell), []).append(windowed_mean(result.steps, window))
    return {cell: np.array(c) for cell, c in curves.items()}


def bootstrap_ci(values, *, confidence: float = 0.95, n_boot: int = 10_000,
                 seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values``.

    ``n_boot`` resamples of ``len(values)`` values drawn with replacement by
    ``np.random.default_rng(seed).integers(0, n, size=(n_boot, n))``; the interval is the
    ``(1 - confidence) / 2`` and ``(1 + confidence) / 2`` quantiles (NumPy's default linear
    interpolation) of the resampled means.  A single value gives ``(value, value)``.
    """
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"values must be a non-empty 1-D sequence, got shape {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError("values must be finite")
    check_real("confidence", confidence, 0.0, 1.0, low_open=True, high_open=True)
    n_boot = check_int("n_boot", n_boot, 1)
    rng = np.random.default_rng(seed)
    n = values.size
    means = values[rng.integers(0, n, size=(n_boot, n))].mean(axis=1)
    lo, hi = np.quantile(means, [(1 - confidence) / 2, (1 + confidence) / 2])
    return float(lo), float(hi)


def summarize(table, measure: str = "eval_mean_steps", *, confidence: float = 0.95,
              n_boot: int = 10_000, seed: int = 0):
    """One row per cell: ``n`` trials, ``mean``, ``ci_low``/``ci_high`` (the bootstrap
    interval of the mean of ``measure``, :func:`bootstrap_ci` with ``seed`` for every cell),
    ``median``, ``collapse_rate`` (fraction of trials with ``collapsed``) and
    ``final_spread`` (standard deviation across trials of ``final_window_steps``)."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    if measure not in table.columns:
        raise ValueError(f"the table has no column {measure!r}")
    if len(table) == 0:
        raise ValueError("the table has no trials to summarize")
    axes = axis_columns(table)
    rows = []
    for cell, group in table.groupby("cell", sort=True):
        values = group[measure].to_numpy(dtype=float)
        lo, hi = bootstrap_ci(values, confidence=confidence, n_boot=n_boot, seed=seed)
        first = group.iloc[0]
        rows.append({"cell": int(cell), "cell_name": first["cell_name"],
                     **{a: first[a] for a in axes}, "n": int(values.size),
                     "mean": float(values.mean()), "ci_low": lo, "ci_high": hi,
                     "median": float(np.median(values)),
                     "collapse_rate": float(group["collapsed"].mean()),
                     "final_spread": float(np.std(group["final_window_steps"]))})
    out = pd.DataFrame(rows)
    out.attrs.update(measure=measure, confidence=confidence, n_boot=n_boot, seed=seed)
    return out

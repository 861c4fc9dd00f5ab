"""Sweeps: a grid of configurations times many seeds, resumable, on any executor.

A :class:`Grid` is a base :class:`~chasebook.config.ChaseConfig` and a list of *cells*, each a
set of field overrides (a product of named axes, or a union of products).  :func:`run_sweep`
trains every (cell, seed) *trial* with :func:`chasebook.train_batch`, evaluates the trained pair
greedily on fresh episodes with :func:`chasebook.evaluate` (evaluation seed 2002, 200 episodes,
the package's defaults), writes each finished trial to a *store* the moment it completes, and
returns a tidy :class:`pandas.DataFrame`, one row per trial.

A trial's result depends only on its cell's configuration and its seed (seeds of one cell run
together in one :func:`~chasebook.train_batch` call, which gives each seed exactly what training
it alone gives), so the table is bit-identical whatever the executor, the number of workers,
the batching and the order in which trials finish.

The table
---------
Columns, in this order (:data:`MEASURES` lists the measures):

``cell``
    index of the trial's cell in the grid (0, 1, ...);
``cell_name``
    the cell's overrides, ``"eta=0.1 anneal=True"`` (axis order);
one column per axis
    the value of that field in the cell's configuration (every axis of the grid, in the order
    first named; a cell that does not set an axis shows the base configuration's value);
``seed``
    the training seed;
``final_window_steps``
    mean steps to capture of the last window of ``window`` (10) training episodes;
``best_window_steps``
    the lowest windowed training steps reached;
``final_window_std``
    standard deviation of the steps of the episodes in that last window (the spread of the
    final performance within the trial; the spread *across* trials is in :func:`summarize`);
``eval_mean_steps``, ``eval_capture_rate``
    the trained chasers, greedy and without learning, on ``eval_episodes`` fresh episodes of
    evaluation seed ``eval_seed`` (a capped episode counts ``max_steps``);
``relapses_1_5x``, ``relapses_2x``, ``relapses_3x``
    how often the windowed training steps climb back above 1.5, 2 and 3 times the best window
    reached so far (:func:`chasebook.experiments.relapse_count`; chapter 6 uses 2);
``collapsed``
    the collapse flag: the trial had learned to capture -- some window of its training
    averaged at most half the step cap (``best_window_steps <= max_steps / 2``) -- and lost
    it: the trained pair, evaluated greedily, captures in fewer than half of the evaluation
    episodes (``eval_capture_rate < 0.5``).  The evaluation (200 fresh episodes) decides, not
    the last training window, whose ten episodes are too few to tell a collapse from noise
    (a final window twice the best one is common in trials that evaluate well).  A trial that
    never learned (no window at or below half the cap) is not counted as collapsed; its
    ``eval_mean_steps`` shows it;
``alpha_floor_hits``
    how often an alpha_i hit ``alpha_floor`` during training (both chasers, all episodes);
``config_hash``
    the first 16 hex digits of the SHA-256 of the cell configuration's JSON (the trial's key
    in the store, with the seed);
``wall_time_s``
    seconds of training and evaluation of the trial (its share of a batch).  It is the only
    column that is not a function of (cell, seed): it is written to ``timings.csv``, not to
    ``trials.csv``.

Rows are sorted by ``cell``, then ``seed``.  :func:`write_table` writes ``trials.csv`` with a
fixed column order, ``%.12g`` floats and ``\\n`` line ends, so the same sweep regenerates the
same bytes; ``timings.csv`` (cell, seed, wall_time_s) beside it.

The store
---------
One directory::

    manifest.json                 written first: grid, seeds, evaluation settings, package
                                  version, npz file format, a hash of all of it
    trials/<config_hash>/seed<S>.result.npz   the TrainResult (save_result's format)
    trials/<config_hash>/seed<S>.agents.npz   the trained chasers (save_agents' format)
    trials/<config_hash>/seed<S>.json         the row, with the SHA-256 of both npz files and
                                              of itself; written last, so it marks the trial done
    log.jsonl                     one line per trial computed (cell, seed, run), appended
    trials.csv, timings.csv       the table, when a run completes

Every file is written to a temporary name and moved into place with ``os.replace``, so a killed
run leaves either the old state or the complete new file.  On a rerun a trial is skipped only
if its row parses, its checksums match, it belongs to this grid and seed, and both npz files
exist with the recorded SHA-256; anything else is recomputed.  A store whose manifest differs
(another grid, seeds, evaluation, or package version) is refused with a ``ValueError`` naming
the difference.  Only the calling process writes the store (workers return their results), so
the workers of a cluster need no shared disk; run one sweep at a time per store.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
import time
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from chasebook._version import __version__
from chasebook.config import ChaseConfig
from chasebook.engine import train_batch
from chasebook.evaluation import evaluate
from chasebook.experiments import relapse_count
from chasebook.io import FORMAT_VERSION, load_result, save_agents, save_result
from chasebook.training import windowed_mean

__all__ = ["Grid", "MEASURES", "TABLE_WINDOW", "SweepStore", "run_sweep", "load_sweep",
           "write_table", "parse_axis", "parse_seeds", "trial_measures", "bootstrap_ci",
           "summarize", "axis_columns", "load_curves", "config_hash", "reference_grid",
           "STORE_FORMAT"]

STORE_FORMAT = 3
"""version of the store layout and of the measures (2: the collapse flag decided by the
evaluation; 3: the manifest keeps the axis order); a store of another version is refused"""

TABLE_WINDOW = 10
"""episodes per window of the training measures (Fig. 3 averages over ten episodes)"""

MEASURES = ("final_window_steps", "best_window_steps", "final_window_std", "eval_mean_steps",
            "eval_capture_rate", "relapses_1_5x", "relapses_2x", "relapses_3x", "collapsed",
            "alpha_floor_hits")
"""the per-trial measures, in table order (see the module docstring)"""

RELAPSE_FACTORS = {"relapses_1_5x": 1.5, "relapses_2x": 2.0, "relapses_3x": 3.0}

COLLAPSE_LEARNED = 0.5
"""a trial *had learned* when a training window averaged at most this fraction of the cap"""

COLLAPSE_CAPTURE = 0.5
"""a trained pair *has collapsed* when it captures in fewer than this fraction of the
evaluation episodes (after having learned)"""

_FLOAT_FORMAT = "%.12g"

_FIELDS = {f.name: f for f in dataclasses.fields(ChaseConfig)}


# ------------------------------------------------------------------------------------ grid
def config_hash(config: ChaseConfig) -> str:
    """First 16 hex digits of the SHA-256 of ``config.to_json()``."""
    return hashlib.sha256(config.to_json().encode()).hexdigest()[:16]


def _coerce(name: str, value: Any) -> Any:
    """A field value in its field's canonical type (so eta=1 and eta=1.0 are one cell)."""
    if name not in _FIELDS:
        raise ValueError(f"ChaseConfig has no field {name!r}")
    kind = str(_FIELDS[name].type)
    if isinstance(value, np.generic):
        value = value.item()
    if kind == "bool":
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be True or False, got {value!r}")
        return value
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{name} must be an integer, got {value!r}")
        return value
    if kind in ("float", "float | None"):
        if value is None and kind == "float | None":
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{name} must be a number, got {value!r}")
        return float(value)
    return value


def _format_value(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


class Grid:
    """A base configuration and its cells (field overrides), in a fixed order.

    Build one with :meth:`product` (every combination of the named axes) and join products
    with ``|`` (cells of the left, then the new cells of the right).  Every cell is validated
    when the grid is made: an unknown field or a bad value raises ``ValueError`` naming it.

    Examples
    --------
    >>> from chasebook import ChaseConfig
    >>> from chasebook.sweep import Grid
    >>> base = ChaseConfig.headline()
    >>> grid = (Grid.product(base, eta=[0.1, 0.5], anneal=[True], gamma=[0.99, 0.999])
    ...         | Grid.product(base, eta=[0.1, 0.5], anneal=[False]))
    >>> len(grid), grid.axes
    (6, ('eta', 'anneal', 'gamma'))
    >>> grid.names[0]
    'eta=0.1 anneal=True gamma=0.99'
    """

    def __init__(self, base: ChaseConfig, cells: Iterable[Mapping[str, Any]]):
        if not isinstance(base, ChaseConfig):
            raise ValueError(f"the base of a grid must be a ChaseConfig, got "
                             f"{type(base).__name__}")
        self.base = base
        cells = [dict(c) for c in cells]
        if not cells:
            raise ValueError("a grid needs at least one cell")
        axes: list[str] = []
        normal: list[dict[str, Any]] = []
        for cell in cells:
            fixed = {}
            for name, value in cell.items():
                if not isinstance(name, str) or name not in _FIELDS:
                    raise ValueError(f"unknown ChaseConfig field {name!r} in a grid axis")
                fixed[name] = _coerce(name, value)
                if name not in axes:
                    axes.append(name)
            normal.append(fixed)
        self.axes: tuple[str, ...] = tuple(axes)
        # cells keep their overrides in axis order
        self.cells: tuple[dict[str, Any], ...] = tuple(
            {a: c[a] for a in self.axes if a in c} for c in normal)
        self.names: tuple[str, ...] = tuple(
            " ".join(f"{k}={_format_value(v)}" for k, v in c.items()) or "base"
            for c in self.cells)
        configs = []
        for name, cell in zip(self.names, self.cells):
            try:
                configs.append(base.replace(**cell))
            except (ValueError, TypeError) as exc:
                raise ValueError(f"grid cell {name!r}: {exc}") from None
        self.configs: tuple[ChaseConfig, ...] = tuple(configs)
        self.hashes: tuple[str, ...] = tuple(config_hash(c) for c in configs)
        seen: dict[str, str] = {}
        for name, h in zip(self.names, self.hashes):
            if h in seen:
                raise ValueError(f"grid cells {seen[h]!r} and {name!r} are the same "
                                 f"configuration")
            seen[h] = name

    @classmethod
    def product(cls, base: ChaseConfig, axes: Mapping[str, Sequence] | None = None,
                **named: Sequence) -> "Grid":
        """Every combination of the axes' values (the first axis varies slowest)."""
        axes = {**(dict(axes) if axes else {}), **named}
        if not axes:
            return cls(base, [{}])
        for name, values in axes.items():
            if name not in _FIELDS:
                raise ValueError(f"unknown ChaseConfig field {name!r} in a grid axis")
            if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
                raise ValueError(f"axis {name!r} needs a sequence of values, got {values!r}")
            values = [_coerce(name, v) for v in values]
            if not values:
                raise ValueError(f"axis {name!r} has no values")
            if len(set(map(repr, values))) != len(values):
                raise ValueError(f"axis {name!r} repeats a value: {values!r}")
            axes[name] = values
        names = list(axes)
        return cls(base, [dict(zip(names, combo))
                          for combo in itertools.product(*(axes[n] for n in names))])

    def __or__(self, other: "Grid") -> "Grid":
        if not isinstance(other, Grid):
            return NotImplemented
        if other.base != self.base:
            raise ValueError("grids with different base configurations cannot be joined")
        return Grid(self.base, list(self.cells) + list(other.cells))

    def __len__(self) -> int:
        return len(self.cells)

    def __iter__(self):
        return iter(self.configs)

    def __eq__(self, other) -> bool:
        return (isinstance(other, Grid) and self.base == other.base
                and self.cells == other.cells)

    def __repr__(self) -> str:
        return f"Grid({len(self)} cells, axes {self.axes})"

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (base configuration, axes in order, cells)."""
        return {"base": self.base.to_dict(), "axes": list(self.axes),
                "cells": [dict(c) for c in self.cells]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Grid":
        """Rebuild a grid from :meth:`to_dict` (also after a JSON round trip that sorted the
        cells' keys: the axis order is kept in ``axes``)."""
        axes = list(data.get("axes", []))
        cells = [{**{a: c[a] for a in axes if a in c}, **c} for c in data["cells"]]
        return cls(ChaseConfig.from_dict(data["base"]), cells)


def reference_grid(base: ChaseConfig | None = None) -> Grid:
    """The 28-cell annealing grid: eta in {0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.0} x (annealed
    with gamma in {0.99, 0.996, 0.999}, or constant eta), on the headline configuration."""
    base = ChaseConfig.headline() if base is None else base
    etas = [0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.0]
    return (Grid.product(base, eta=etas, anneal=[True], gamma=[0.99, 0.996, 0.999])
            | Grid.product(base, eta=etas, anneal=[False]))


_KIND_WORDS = {"bool": "True or False", "int": "an integer", "float": "a finite number",
               "float | None": "a finite number or None"}


def parse_axis(text: str) -> tuple[str, list[Any]]:
    """``"FIELD=V1,V2,..."`` -> ``(field, [values])``, each value parsed to the field's type
    (booleans ``True``/``False``, ``None`` where the field allows it)."""
    if not isinstance(text, str) or "=" not in text:
        raise ValueError(f"expected FIELD=V1,V2,..., got {text!r}")
    name, _, raw = text.partition("=")
    name = name.strip()
    if name not in _FIELDS:
        raise ValueError(f"ChaseConfig has no field {name!r}")
    kind = str(_FIELDS[name].type)
    parts = [p.strip() for p in raw.split(",")]
    if not raw.strip() or any(p == "" for p in parts):
        raise ValueError(f"{name}: empty value in {raw!r}")
    values = []
    for p in parts:
        try:
            if kind == "bool":
                low = p.lower()
                if low not in ("true", "false"):
                    raise ValueError
                values.append(low == "true")
            elif kind == "int":
                values.append(int(p))
            elif kind in ("float", "float | None"):
                if kind == "float | None" and p.lower() == "none":
                    values.append(None)
                else:
                    v = float(p)
                    if not math.isfinite(v):
                        raise ValueError
                    values.append(v)
            else:
                values.append(p)
        except ValueError:
            raise ValueError(f"{name}: {p!r} is not {_KIND_WORDS.get(kind, kind)}") from None
    return name, values


def parse_seeds(text: str) -> list[int]:
    """``"A-B"`` (inclusive) or ``"A,B,C"`` -> sorted list of distinct non-negative seeds."""
    text = str(text).strip()
    try:
        if "-" in text and "," not in text:
            lo, _, hi = text.partition("-")
            lo, hi = int(lo), int(hi)
            if hi < lo:
                raise ValueError(f"seed range {text!r} is empty (B < A)")
            seeds = list(range(lo, hi + 1))
        else:
            seeds = [int(p) for p in text.split(",")]
    except ValueError as exc:
        if "empty" in str(exc):
            raise
        raise ValueError(f"seeds must be A-B or A,B,...: got {text!r}") from None
    if any(s < 0 for s in seeds):
        raise ValueError(f"seeds must be non-negative, got {text!r}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds repeat a value: {text!r}")
    return seeds


# -------------------------------------------------------------------------------- measures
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


def _run_task(config_dict: dict, seeds: list[int], eval_episodes: int, eval_seed: int,
              window: int):
    """One task on a worker: train ``seeds`` of one cell together, evaluate each trial.

    Returns ``[(measures, wall_time_s, TrainResult), ...]`` in the order of ``seeds``.
    """
    config = ChaseConfig.from_dict(config_dict)
    results = train_batch(config, seeds)
    out = []
    for r in results:
        start = time.perf_counter()
        evaluation = evaluate(r.agents(), eval_episodes, eval_seed, config)
        measures = trial_measures(r, evaluation, window)
        out.append((measures, r.wall_time + time.perf_counter() - start, r))
    return out


# ----------------------------------------------------------------------------------- store
def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _canonical(obj) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()


class SweepStore:
    """The directory of one sweep (see the module docstring for its layout)."""

    def __init__(self, path):
        self.path = Path(path)
        self.manifest_path = self.path / "manifest.json"
        self.log_path = self.path / "log.jsonl"

    # manifest ---------------------------------------------------------------------------
    @staticmethod
    def make_manifest(grid: Grid, seeds, eval_episodes: int, eval_seed: int,
                      window: int) -> dict[str, Any]:
        body = {"kind": "chasebook-sweep", "format": STORE_FORMAT, "chasebook": __version__,
                "npz_format": FORMAT_VERSION,
                "grid": grid.to_dict(), "cell_hashes": list(grid.hashes),
                "seeds": sorted(int(s) for s in seeds), "eval_episodes": int(eval_episodes),
                "eval_seed": int(eval_seed), "window": int(window)}
        body["hash"] = hashlib.sha256(_canonical(body)).hexdigest()
        return body

    def read_manifest(self) -> dict[str, Any] | None:
        if not self.manifest_path.exists():
            return None
        try:
            manifest = json.loads(self.manifest_path.read_text())
            if not isinstance(manifest, dict):
                raise ValueError("not a JSON object")
        except (ValueError, UnicodeDecodeError) as exc:
            raise ValueError(f"{self.manifest_path}: corrupted sweep manifest: {exc}") from None
        if manifest.get("kind") != "chasebook-sweep":
            raise ValueError(f"{self.manifest_path}: not a chasebook sweep manifest")
        return manifest

    def open(self, manifest: dict[str, Any]) -> None:
        """Create the store with ``manifest``, or check that an existing one matches it."""
        existing = self.read_manifest()
        if existing is None:
            if self.path.exists() and not self.path.is_dir():
                raise ValueError(f"{self.path}: exists and is not a directory")
            if self.path.is_dir() and any(self.path.iterdir()):
                raise ValueError(f"{self.path}: not empty and holds no sweep manifest; "
                                 f"refusing to use it as a sweep store")
            self.path.mkdir(parents=True, exist_ok=True)
            _atomic_write(self.manifest_path, json.dumps(manifest, indent=1,
                                                         sort_keys=True).encode() + b"\n")
            return
        if existing.get("hash") == manifest["hash"] and existing == manifest:
            return
        what = {"format": "store format", "chasebook": "package version",
                "npz_format": "npz file format",
                "grid": "grid", "cell_hashes": "grid", "seeds": "seeds",
                "eval_episodes": "evaluation episodes", "eval_seed": "evaluation seed",
                "window": "window"}
        differ = sorted({label for key, label in what.items()
                         if existing.get(key) != manifest.get(key)}) or ["manifest hash"]
        detail = ""
        if "package version" in differ:
            detail = (f" (store: chasebook {existing.get('chasebook')}, this is "
                      f"{manifest['chasebook']})")
        raise ValueError(f"{self.path}: the store was made for another sweep (different "
                         f"{', '.join(differ)}){detail}; use a new --out directory")

    # entries ----------------------------------------------------------------------------
    def _stem(self, chash: str, seed: int) -> Path:
        return self.path / "trials" / chash / f"seed{int(seed)}"

    def row_path(self, chash: str, seed: int) -> Path:
        return self._stem(chash, seed).with_suffix(".json")

    def result_path(self, chash: str, seed: int) -> Path:
        return self._stem(chash, seed).with_suffix(".result.npz")

    def agents_path(self, chash: str, seed: int) -> Path:
        return self._stem(chash, seed).with_suffix(".agents.npz")

    def write_trial(self, chash: str, seed: int, config: ChaseConfig, measures: dict,
                    wall_time: float, result, run: str, manifest_hash: str) -> dict:
        """Write one finished trial: both npz files, then its row (the completion mark)."""
        result_path = self.result_path(chash, seed)
        agents_path = self.agents_path(chash, seed)
        result_path.parent.mkdir(parents=True, exist_ok=True)
        save_result(result_path, result)
        save_agents(agents_path, result.agents(), config, seed=int(seed))
        row = {"format": STORE_FORMAT, "config_hash": chash, "seed": int(seed),
               "manifest": manifest_hash, "measures": measures,
               "wall_time_s": float(wall_time), "run": run,
               "files": {"result": [result_path.name, _sha256(result_path)],
                         "agents": [agents_path.name, _sha256(agents_path)]}}
        row["checksum"] = hashlib.sha256(_canonical(row)).hexdigest()
        _atomic_write(self.row_path(chash, seed), _canonical(row) + b"\n")
        return row

    def read_trial(self, chash: str, seed: int, manifest_hash: str) -> dict | None:
        """The row of a finished trial, or None if it is missing or cannot be trusted."""
        path = self.row_path(chash, seed)
        if not path.exists():
            return None
        try:
            row = json.loads(path.read_text())
            checksum = row.pop("checksum")
            if hashlib.sha256(_canonical(row)).hexdigest() != checksum:
                return None
            if (row["format"] != STORE_FORMAT or row["config_hash"] != chash
                    or row["seed"] != int(seed) or row["manifest"] != manifest_hash):
                return None
            for name, digest in row["files"].values():
                f = path.parent / name
                if not f.is_file() or _sha256(f) != digest:
                    return None
            if set(row["measures"]) != set(MEASURES):
                return None
        except (ValueError, KeyError, TypeError, AttributeError, UnicodeDecodeError, OSError):
            return None
        return row

    def discard_trial(self, chash: str, seed: int) -> None:
        for p in (self.row_path(chash, seed), self.result_path(chash, seed),
                  self.agents_path(chash, seed)):
            if p.exists():
                p.unlink()

    def log(self, entry: dict) -> None:
        with open(self.log_path, "a") as f:
            f.write(json.dumps(entry, sort_keys=True) + "\n")
            f.flush()
            os.fsync(f.fileno())


# ------------------------------------------------------------------------------- the sweep
def _check_seeds(seeds) -> list[int]:
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Iterable):
        raise ValueError(f"seeds must be a sequence of non-negative integers, got {seeds!r}")
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds must not be empty")
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0:
            raise ValueError(f"seeds must be non-negative integers, got {s!r}")
    seeds = [int(s) for s in seeds]
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds repeat a value: {seeds}")
    return seeds


def _positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def run_sweep(grid: Grid, seeds, *, store, executor: Executor | None = None,
              workers: int | None = None, progress: bool = False, eval_episodes: int = 200,
              eval_seed: int = 2002, batch: int | None = None, in_flight: int | None = None,
              window: int = TABLE_WINDOW):
    """Train and evaluate every (cell, seed) trial of ``grid``; return the tidy table.

    Parameters
    ----------
    grid : Grid
    seeds : sequence of int
        Training seeds; every cell runs every seed.
    store : path
        The sweep's directory (created; see the module docstring).  Trials already in it are
        not run again; a store of another sweep is refused.
    executor : concurrent.futures.Executor, optional
        Where tasks run, e.g. ``distributed.Client(...).get_executor()``; it is not shut
        down.  By default a local process pool of ``workers`` processes (``workers = 1`` runs
        the tasks in this process).
    workers : int, optional
        Processes of the default pool (default: the number of cores).
    progress : bool
        A tqdm bar over trials (with ETA).
    eval_episodes, eval_seed : int
        The greedy evaluation of each trained pair (:func:`chasebook.evaluate`'s defaults).
    batch : int, optional
        Seeds of one cell trained together in one task (one :func:`chasebook.train_batch`
        call; each still gets its own store entry).  Default: 5.  It changes no result.
    in_flight : int, optional
        Tasks submitted at a time (default: twice the workers); finished results are written
        and dropped, so memory does not grow with the number of trials.
    window : int
        Episodes per window of the training measures.

    Returns
    -------
    pandas.DataFrame
        One row per trial (columns in the module docstring), sorted by cell then seed.  Its
        ``attrs`` hold ``computed`` (trials run now), ``reused`` (taken from the store) and
        ``recomputed`` (store entries found corrupt or partial and run again).
    """
    if not isinstance(grid, Grid):
        raise ValueError(f"grid must be a chasebook.sweep.Grid, got {type(grid).__name__}")
    seeds = _check_seeds(seeds)
    eval_episodes = _positive_int("eval_episodes", eval_episodes)
    if isinstance(eval_seed, bool) or not isinstance(eval_seed, (int, np.integer)) \
            or eval_seed < 0:
        raise ValueError(f"eval_seed must be a non-negative integer, got {eval_seed!r}")
    window = _positive_int("window", window)
    for name, cfg in zip(grid.names, grid.configs):
        if cfg.n_episodes < window:
            raise ValueError(f"grid cell {name!r}: n_episodes ({cfg.n_episodes}) is shorter "
                             f"than one window ({window})")
    batch = 5 if batch is None else _positive_int("batch", batch)
    if workers is not None:
        workers = _positive_int("workers", workers)
    if executor is not None and not isinstance(executor, Executor):
        raise ValueError(f"executor must be a concurrent.futures.Executor, got "
                         f"{type(executor).__name__}")
    n_workers = workers or os.cpu_count() or 1
    in_flight = 2 * n_workers if in_flight is None else _positive_int("in_flight", in_flight)

    st = SweepStore(store)
    manifest = SweepStore.make_manifest(grid, seeds, eval_episodes, eval_seed, window)
    st.open(manifest)
    mhash = manifest["hash"]

    todo: list[tuple[int, list[int]]] = []
    reused = recomputed = 0
    for cell, chash in enumerate(grid.hashes):
        missing = []
        for s in seeds:
            if st.read_trial(chash, s, mhash) is not None:
                reused += 1
                continue
            if st.row_path(chash, s).exists() or st.result_path(chash, s).exists() \
                    or st.agents_path(chash, s).exists():
                recomputed += 1
                st.discard_trial(chash, s)
            missing.append(s)
        for k in range(0, len(missing), batch):
            todo.append((cell, missing[k:k + batch]))

    run_id = f"{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}"
    n_todo = sum(len(s) for _, s in todo)
    bar = None
    if progress and n_todo:
        from tqdm.auto import tqdm  # optional dependency: tqdm (the [progress] extra)

        bar = tqdm(total=n_todo, desc=f"sweep ({len(grid)} cells)", unit="trial")
    computed = 0

    def finish(cell, task_seeds, output):
        nonlocal computed
        chash = grid.hashes[cell]
        for s, (measures, wall, result) in zip(task_seeds, output):
            if result.seed != s or config_hash(result.config) != chash:
                raise RuntimeError(f"task returned trial seed {result.seed} of another cell")
            st.write_trial(chash, s, grid.configs[cell], measures, wall, result, run_id, mhash)
            st.log({"cell": cell, "config_hash": chash, "seed": s, "run": run_id})
            computed += 1
            if bar is not None:
                bar.update(1)

    # task arguments made as tasks are submitted (memory does not grow with the grid)
    args = ((cell, s, (grid.configs[cell].to_dict(), s, eval_episodes, int(eval_seed), window))
            for cell, s in todo)
    try:
        if executor is None and n_workers == 1:
            for cell, s, a in args:
                finish(cell, s, _run_task(*a))
        elif todo:
            own = executor is None
            pool = ProcessPoolExecutor(max_workers=n_workers) if own else executor
            try:
                _drive(pool, args, in_flight, finish)
            except BaseException:
                if own:
                    pool.shutdown(wait=False, cancel_futures=True)
                raise
            else:
                if own:
                    pool.shutdown(wait=True)
    finally:
        if bar is not None:
            bar.close()

    table = _table_from_store(st, grid, seeds, mhash)
    write_table(table, st.path)
    table.attrs.update(computed=computed, reused=reused, recomputed=recomputed)
    return table


def _drive(pool: Executor, args, in_flight: int, finish) -> None:
    """Submit tasks, at most ``in_flight`` at a time; write each as it completes."""
    pending = {}
    queue = iter(args)

    def top_up():
        for cell, s, a in queue:
            pending[pool.submit(_run_task, *a)] = (cell, s)
            if len(pending) >= in_flight:
                break

    top_up()
    try:
        while pending:
            done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            for fut in done:
                cell, s = pending.pop(fut)
                finish(cell, s, fut.result())
                del fut
            top_up()
    except BaseException:
        for fut in pending:
            fut.cancel()
        raise


def _table_from_store(st: SweepStore, grid: Grid, seeds, mhash: str):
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
    table = _table_from_store(st, grid, manifest["seeds"], manifest["hash"])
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
    _atomic_write(trials, text.encode())
    text = table[["cell", "seed", "wall_time_s"]].to_csv(index=False, float_format="%.4f",
                                                         lineterminator="\n")
    _atomic_write(timings, text.encode())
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


# ----------------------------------------------------------------------------- aggregation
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
    if not isinstance(confidence, (int, float)) or not 0 < confidence < 1:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")
    n_boot = _positive_int("n_boot", n_boot)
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

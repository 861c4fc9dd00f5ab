"""Running a sweep: every (cell, seed) trial of a grid on any executor, each written to the store
the moment it completes, and the tidy table at the end (see :mod:`chasebook.study.sweep`)."""

from __future__ import annotations

import os
import time
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait
from typing import Iterable

import numpy as np

from chasebook.base.config import ChaseConfig
from chasebook.learning.engine import train_batch
from chasebook.learning.evaluation import evaluate
from chasebook.study.sweep.grid import Grid, config_hash
from chasebook.study.sweep.measures import TABLE_WINDOW, trial_measures
from chasebook.study.sweep.store import SweepStore
from chasebook.study.sweep.table import table_from_store, write_table

__all__ = ["run_sweep"]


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
        raise ValueError(f"grid must be a chasebook.study.sweep.Grid, got {type(grid).__name__}")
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

    table = table_from_store(st, grid, seeds, mhash)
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

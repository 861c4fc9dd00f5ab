"""Running a sweep: every (cell, seed) trial of a grid on any executor, each written to the store
the moment it completes, and the tidy table at the end (see :mod:`chasebook.study.sweep`)."""

from __future__ import annotations

import os
import time
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait

from chasebook.base.checks import check_int, check_seed, check_seeds, check_type, progress_bar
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
    """The seeds of a sweep: :func:`chasebook.base.checks.check_seeds`, none repeated."""
    seeds = check_seeds(seeds)
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds repeat a value: {seeds}")
    return seeds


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
        The sweep's directory (created; see :mod:`chasebook.study.sweep`).  Trials already in
        it are not run again; a store of another sweep is refused.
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
        One row per trial (columns in :mod:`chasebook.study.sweep`), sorted by cell then seed.  Its
        ``attrs`` hold ``computed`` (trials run now), ``reused`` (taken from the store) and
        ``recomputed`` (store entries found corrupt or partial and run again).
    """
    seeds, eval_episodes, window, batch, n_workers, in_flight = _checked_arguments(
        grid, seeds, executor, workers, eval_episodes, eval_seed, batch, in_flight, window)
    st = SweepStore(store)
    manifest = SweepStore.make_manifest(grid, seeds, eval_episodes, eval_seed, window)
    st.open(manifest)
    mhash = manifest["hash"]
    todo, reused, recomputed = _pending_tasks(st, grid, seeds, mhash, batch)

    run_id = f"{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}"
    n_todo = sum(len(s) for _, s in todo)
    bar = progress_bar(n_todo, progress and n_todo > 0, f"sweep ({len(grid)} cells)",
                       unit="trial", leave=True)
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
        _run_tasks(args, executor, n_workers, in_flight, finish, bool(todo))
    finally:
        if bar is not None:
            bar.close()

    table = table_from_store(st, grid, seeds, mhash)
    write_table(table, st.path)
    table.attrs.update(computed=computed, reused=reused, recomputed=recomputed)
    return table


def _checked_arguments(grid, seeds, executor, workers, eval_episodes, eval_seed, batch,
                       in_flight, window):
    """:func:`run_sweep`'s arguments checked, before any work: (seeds, eval_episodes, window,
    batch, workers, in_flight) with the defaults filled in."""
    check_type("grid", grid, Grid, "a chasebook.study.sweep.Grid")
    seeds = _check_seeds(seeds)
    eval_episodes = check_int("eval_episodes", eval_episodes, 1)
    check_seed(eval_seed, "eval_seed")
    window = check_int("window", window, 1)
    for name, cfg in zip(grid.names, grid.configs):
        if cfg.n_episodes < window:
            raise ValueError(f"grid cell {name!r}: n_episodes ({cfg.n_episodes}) is shorter "
                             f"than one window ({window})")
    batch = 5 if batch is None else check_int("batch", batch, 1)
    if workers is not None:
        workers = check_int("workers", workers, 1)
    if executor is not None:
        check_type("executor", executor, Executor, "a concurrent.futures.Executor")
    n_workers = workers or os.cpu_count() or 1
    in_flight = 2 * n_workers if in_flight is None else check_int("in_flight", in_flight, 1)

    return seeds, eval_episodes, window, batch, n_workers, in_flight


def _pending_tasks(st: SweepStore, grid: Grid, seeds, mhash: str, batch: int):
    """The tasks still to run, ``[(cell, [seeds])]`` of at most ``batch`` seeds, and the
    counts of trials reused from the store and of partial entries discarded to run again."""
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
    return todo, reused, recomputed


def _run_tasks(args, executor, n_workers: int, in_flight: int, finish, any_task: bool) -> None:
    """Run the tasks here (one worker, no executor), on ``executor``, or on a process pool of
    ``n_workers`` that is shut down after (cancelled on an error or an interrupt)."""
    if executor is None and n_workers == 1:
        for cell, s, a in args:
            finish(cell, s, _run_task(*a))
    elif any_task:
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

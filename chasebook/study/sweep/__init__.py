"""Sweeps: a grid of configurations times many seeds, resumable, on any executor.

A :class:`Grid` is a base :class:`~chasebook.base.config.ChaseConfig` and a list of *cells*, each a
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
    reached so far (:func:`chasebook.study.experiments.relapse_count`; chapter 6 uses 2);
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

from chasebook.study.sweep.grid import Grid, config_hash, parse_axis, parse_seeds, reference_grid
from chasebook.study.sweep.measures import MEASURES, TABLE_WINDOW, trial_measures
from chasebook.study.sweep.runner import run_sweep
from chasebook.study.sweep.store import STORE_FORMAT, SweepStore
from chasebook.study.sweep.table import (axis_columns, bootstrap_ci, load_curves, load_sweep,
                                         summarize, write_table)

__all__ = ["Grid", "MEASURES", "TABLE_WINDOW", "SweepStore", "run_sweep",
           "load_sweep",
           "write_table", "parse_axis", "parse_seeds", "trial_measures",
           "bootstrap_ci",
           "summarize", "axis_columns", "load_curves", "config_hash",
           "reference_grid",
           "STORE_FORMAT"]

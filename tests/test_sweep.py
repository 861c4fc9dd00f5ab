"""Sweeps: the grid, the resumable store, the executors, the table, the aggregation."""

from __future__ import annotations

import json

import numpy as np
import pytest

pd = pytest.importorskip("pandas", reason="the sweep layer needs pandas (chasebook[sweep])")

from chasebook import ChaseConfig, evaluate, load_agents, load_result, train  # noqa: E402
from chasebook.study.sweep import (MEASURES, Grid, SweepStore, bootstrap_ci,  # noqa: E402
                                   config_hash, load_curves, load_sweep, parse_axis, parse_seeds,
                                   reference_grid, run_sweep, summarize, trial_measures)

TINY = ChaseConfig.headline(n_episodes=20, max_steps=40)
EVAL = dict(eval_episodes=10)


def tiny_grid():
    return Grid.product(TINY, eta=[0.3, 1.0], anneal=[True, False])


def read_log(store) -> list[dict]:
    """The entries of a store's ``log.jsonl`` (one per trial computed), skipping a line cut by
    a kill."""
    path = SweepStore(store).log_path
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:
            continue
    return out


def store_digests(path):
    """sha256 of each trial's files as recorded in its row: {(hash, seed): files}."""
    out = {}
    for row in (path / "trials").glob("*/seed*.json"):
        data = json.loads(row.read_text())
        out[(data["config_hash"], data["seed"])] = data["files"]
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny sweep run in this process, one seed per task."""
    store = tmp_path_factory.mktemp("sweep") / "ref"
    table = run_sweep(tiny_grid(), [0, 1, 2], store=store, workers=1, batch=1, **EVAL)
    return store, table


# ------------------------------------------------------------------------------------ grid
def test_product_expands_every_combination_in_order():
    grid = Grid.product(TINY, eta=[0.1, 0.2, 0.5], anneal=[True, False])
    assert len(grid) == 6 and grid.axes == ("eta", "anneal")
    assert grid.cells[0] == {"eta": 0.1, "anneal": True}
    assert grid.cells[1] == {"eta": 0.1, "anneal": False}
    assert grid.names[-1] == "eta=0.5 anneal=False"
    assert grid.configs[3] == TINY.replace(eta=0.2, anneal=False)
    assert len(set(grid.hashes)) == 6


def test_union_and_the_reference_grid():
    grid = reference_grid()
    assert len(grid) == 28 and grid.axes == ("eta", "anneal", "gamma")
    annealed = [c for c in grid.configs if c.anneal]
    assert len(annealed) == 21 and {c.gamma for c in annealed} == {0.99, 0.996, 0.999}
    constant = [c for c in grid.configs if not c.anneal]
    assert len(constant) == 7 and {c.eta for c in constant} == {0.05, 0.1, 0.2, 0.3, 0.5, 0.8,
                                                                 1.0}
    assert all(c.rho == 1.0 for c in grid.configs)      # the headline base
    assert grid.names[-1] == "eta=1.0 anneal=False"


def test_values_are_coerced_so_one_cell_has_one_name():
    a, b = Grid.product(TINY, eta=[1]), Grid.product(TINY, eta=[1.0])
    assert a == b and a.hashes == b.hashes and a.names == ("eta=1.0",)


@pytest.mark.parametrize("axes, match, error", [
    ({"etaa": [0.1]}, "etaa", ValueError),
    ({"eta": [2.0]}, "eta", ValueError),
    ({"eta": []}, "no values", ValueError),
    ({"eta": 0.1}, "sequence", TypeError),
    ({"eta": [0.1, 0.1]}, "repeats", ValueError),
    ({"anneal": [1]}, "anneal", TypeError),
    ({"n_units": [2.5]}, "n_units", TypeError),
    ({"search_radius": [0.99], "max_move": [0.5]}, "search_radius", ValueError),
])
def test_bad_axes_raise_naming_the_field(axes, match, error):
    with pytest.raises(error, match=match):
        Grid.product(TINY, axes)


def test_cells_with_the_same_configuration_are_refused():
    with pytest.raises(ValueError, match="same configuration"):
        Grid.product(TINY, eta=[0.1]) | Grid.product(TINY, eta=[0.1])
    with pytest.raises(ValueError, match="different base"):
        Grid.product(TINY, eta=[0.1]) | Grid.product(TINY.replace(rho=0.5), eta=[0.2])


def test_grid_round_trips_through_json():
    grid = reference_grid(TINY)
    again = Grid.from_dict(json.loads(json.dumps(grid.to_dict(), sort_keys=True)))
    assert again == grid and again.hashes == grid.hashes
    assert again.axes == grid.axes and again.names == grid.names


def test_a_loaded_store_keeps_the_axis_order(reference):
    store, table = reference
    loaded = load_sweep(store)
    assert list(loaded.columns) == list(table.columns)
    assert loaded.drop(columns="wall_time_s").equals(table.drop(columns="wall_time_s"))


def test_parse_axis_and_seeds():
    assert parse_axis("eta=0.1,0.5") == ("eta", [0.1, 0.5])
    assert parse_axis("anneal=True,false") == ("anneal", [True, False])
    assert parse_axis("prey_candidates=4,8") == ("prey_candidates", [4, 8])
    assert parse_axis("state_scale=None,1") == ("state_scale", [None, 1.0])
    for bad, match in [("eta", "FIELD="), ("etaa=1", "etaa"), ("eta=", "empty"),
                       ("eta=0.1,,0.2", "empty"), ("anneal=yes", "True or False"),
                       ("n_units=2.5", "integer"), ("eta=nan", "finite")]:
        with pytest.raises(ValueError, match=match):
            parse_axis(bad)
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("7") == [7] and parse_seeds("3,1") == [3, 1]
    for bad in ("4-2", "a-b", "1,1", "-1", ""):
        with pytest.raises(ValueError):
            parse_seeds(bad)


# ------------------------------------------------------------------------------- the table
def test_table_columns_rows_and_measures(reference):
    store, table = reference
    grid = tiny_grid()
    assert list(table.columns) == ["cell", "cell_name", "eta", "anneal", "seed", *MEASURES,
                                   "config_hash", "wall_time_s"]
    assert len(table) == 12
    assert table[["cell", "seed"]].values.tolist() == [[c, s] for c in range(4)
                                                       for s in range(3)]
    assert table.attrs == {"computed": 12, "reused": 0, "recomputed": 0}
    # one row recomputed by hand: train alone, evaluate, measure
    row = table.iloc[7]
    config = grid.configs[int(row["cell"])]
    result = train(config, int(row["seed"]))
    expected = trial_measures(result, evaluate(result.agents(), 10, 2002, config))
    assert {m: row[m] for m in MEASURES} == expected
    assert row["config_hash"] == config_hash(config)
    # the stored networks are that trial's, bit for bit
    stored = load_result(SweepStore(store).result_path(row["config_hash"], int(row["seed"])))
    assert stored.equal(result)
    (a, b), meta = load_agents(SweepStore(store).agents_path(row["config_hash"],
                                                             int(row["seed"])))
    assert meta["seed"] == int(row["seed"]) and meta["config"] == config
    assert np.array_equal(a.net.weights, result.snapshot_weights[-1, 0])


def test_measures_on_a_hand_made_curve():
    class Fake:
        config = ChaseConfig(max_steps=200)
        steps = np.array([100] * 10 + [20] * 10 + [50] * 10 + [10] * 10 + [35] * 10)
        alpha_floor_hits = np.array([1, 2] + [0] * 48)

    class Ev:
        def __init__(self, capture_rate):
            self.mean_steps, self.capture_rate = 12.5, capture_rate

    m = trial_measures(Fake(), Ev(0.75))
    # windows 100, 20, 50, 10, 35: best 10, final 35
    assert m["final_window_steps"] == 35 and m["best_window_steps"] == 10
    assert m["final_window_std"] == 0.0
    assert m["relapses_1_5x"] == 2 and m["relapses_2x"] == 2 and m["relapses_3x"] == 1
    assert m["alpha_floor_hits"] == 3
    assert m["eval_mean_steps"] == 12.5 and m["eval_capture_rate"] == 0.75
    # collapsed: learned (a window <= 100 = half the cap), then evaluates below 50 % capture
    assert m["collapsed"] is False
    assert trial_measures(Fake(), Ev(0.49))["collapsed"] is True
    Fake.steps = np.where(Fake.steps < 101, 101, Fake.steps)      # never learned
    assert trial_measures(Fake(), Ev(0.0))["collapsed"] is False


def test_csv_is_deterministic_and_excludes_wall_time(reference, tmp_path):
    store, table = reference
    text = (store / "trials.csv").read_text()
    assert "wall_time_s" not in text.splitlines()[0]
    assert text.splitlines()[0].split(",") == [c for c in table.columns if c != "wall_time_s"]
    back = pd.read_csv(store / "trials.csv")
    assert np.allclose(back["eval_mean_steps"], table["eval_mean_steps"])
    timings = pd.read_csv(store / "timings.csv")
    assert list(timings.columns) == ["cell", "seed", "wall_time_s"] and len(timings) == 12


def test_batching_and_two_processes_give_the_same_bytes(reference, tmp_path):
    store, table = reference
    other = tmp_path / "pool"
    again = run_sweep(tiny_grid(), [0, 1, 2], store=other, workers=2, batch=2, **EVAL)
    assert (other / "trials.csv").read_bytes() == (store / "trials.csv").read_bytes()
    assert store_digests(other) == store_digests(store)
    assert again.drop(columns="wall_time_s").equals(table.drop(columns="wall_time_s"))


# ------------------------------------------------------------------------------- the store
def test_rerun_skips_everything_and_changes_nothing(reference):
    store, table = reference
    before = (store / "trials.csv").read_bytes()
    again = run_sweep(tiny_grid(), [0, 1, 2], store=store, workers=1, **EVAL)
    assert again.attrs == {"computed": 0, "reused": 12, "recomputed": 0}
    assert (store / "trials.csv").read_bytes() == before
    log = read_log(store)
    assert len(log) == 12 and len({(e["config_hash"], e["seed"]) for e in log}) == 12


@pytest.mark.parametrize("change, match", [
    (dict(seeds=[0, 1]), "seeds"),
    (dict(grid=Grid.product(TINY, eta=[0.3])), "grid"),
    (dict(eval_episodes=11), "evaluation episodes"),
])
def test_a_store_of_another_sweep_is_refused(reference, change, match):
    store, _ = reference
    args = dict(grid=tiny_grid(), seeds=[0, 1, 2], eval_episodes=10)
    args.update(change)
    with pytest.raises(ValueError, match=match):
        run_sweep(args.pop("grid"), args.pop("seeds"), store=store, workers=1, **args)


def test_a_store_of_another_package_version_is_refused(tmp_path):
    store = tmp_path / "s"
    grid = Grid.product(TINY.replace(n_episodes=10, max_steps=5), eta=[0.2])
    run_sweep(grid, [0], store=store, workers=1, eval_episodes=2)
    manifest = json.loads((store / "manifest.json").read_text())
    manifest["chasebook"] = "0.0.1"
    (store / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match="package version.*0.0.1"):
        run_sweep(grid, [0], store=store, workers=1, eval_episodes=2)
    manifest["chasebook"], manifest["npz_format"] = SweepStore.make_manifest(
        grid, [0], 2, 2002, 10)["chasebook"], 1
    (store / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match="npz file format"):
        run_sweep(grid, [0], store=store, workers=1, eval_episodes=2)


def test_a_directory_that_is_not_a_store_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="not empty"):
        run_sweep(tiny_grid(), [0], store=tmp_path, workers=1, **EVAL)
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "manifest.json").write_text("{not json")
    with pytest.raises(ValueError, match="corrupted"):
        run_sweep(tiny_grid(), [0], store=tmp_path / "x", workers=1, **EVAL)


def _corrupt_row(path):
    data = json.loads(path.read_text())
    data["measures"]["eval_mean_steps"] = 1.0          # a changed value, checksum kept
    path.write_text(json.dumps(data))


def _truncate(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _flip_byte(path):
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    path.write_bytes(bytes(raw))


@pytest.mark.parametrize("damage", [
    lambda st, h, s: _corrupt_row(st.row_path(h, s)),
    lambda st, h, s: _truncate(st.row_path(h, s)),
    lambda st, h, s: _truncate(st.result_path(h, s)),
    lambda st, h, s: _flip_byte(st.agents_path(h, s)),
    lambda st, h, s: st.result_path(h, s).unlink(),
    lambda st, h, s: st.row_path(h, s).unlink(),        # npz written, row not yet: partial
], ids=["row-edited", "row-truncated", "result-truncated", "agents-flipped",
        "result-missing", "row-missing"])
def test_a_damaged_entry_is_detected_and_recomputed(reference, tmp_path, damage):
    import shutil

    store, table = reference
    copy = tmp_path / "copy"
    shutil.copytree(store, copy)
    st = SweepStore(copy)
    chash, seed = table.loc[5, "config_hash"], int(table.loc[5, "seed"])
    damage(st, chash, seed)
    loaded = load_sweep(copy)                       # the damaged trial is not trusted
    assert len(loaded) == 11 and loaded.attrs["expected"] == 12
    again = run_sweep(tiny_grid(), [0, 1, 2], store=copy, workers=1, **EVAL)
    assert again.attrs["computed"] == 1 and again.attrs["reused"] == 11
    assert (copy / "trials.csv").read_bytes() == (store / "trials.csv").read_bytes()
    assert store_digests(copy) == store_digests(store)


def test_a_leftover_temporary_file_is_ignored(reference, tmp_path):
    import shutil

    store, _ = reference
    copy = tmp_path / "copy"
    shutil.copytree(store, copy)
    row = next((copy / "trials").glob("*/seed0.json"))
    (row.parent / f".{row.name}.999.tmp").write_text("{half")
    again = run_sweep(tiny_grid(), [0, 1, 2], store=copy, workers=1, **EVAL)
    assert again.attrs["computed"] == 0


def test_bad_arguments_raise_before_anything_runs(tmp_path):
    grid = tiny_grid()
    for kwargs, match in [(dict(seeds=[]), "empty"), (dict(seeds=[-1]), "non-negative"),
                          (dict(seeds=[1, 1]), "repeat"), (dict(eval_episodes=0), "eval_"),
                          (dict(workers=0), "workers"), (dict(batch=0), "batch")]:
        args = dict(seeds=[0], eval_episodes=10)
        args.update(kwargs)
        with pytest.raises(ValueError, match=match):
            run_sweep(grid, args.pop("seeds"), store=tmp_path / "s", **args)
    with pytest.raises(TypeError, match="Executor"):
        run_sweep(grid, [0], store=tmp_path / "s", eval_episodes=10, executor="pool")
    with pytest.raises(ValueError, match="window"):
        run_sweep(Grid.product(TINY.replace(n_episodes=5), eta=[0.1]), [0],
                  store=tmp_path / "s")
    with pytest.raises(TypeError, match="Grid"):
        run_sweep([TINY], [0], store=tmp_path / "s")
    assert not (tmp_path / "s").exists()


def test_curves_come_from_the_store(reference):
    store, table = reference
    curves = load_curves(store)
    assert sorted(curves) == [0, 1, 2, 3] and curves[0].shape == (3, 2)
    assert np.allclose(curves[1][:, -1], table[table.cell == 1]["final_window_steps"])


# ----------------------------------------------------------------------------- aggregation
def test_bootstrap_ci_against_a_direct_computation():
    values = np.array([3.0, 7.5, 1.0, 12.0, 4.25, 9.0, 2.0])
    lo, hi = bootstrap_ci(values, confidence=0.9, n_boot=500, seed=11)
    rng = np.random.default_rng(11)
    means = []
    for _ in range(500):                       # one resample at a time, drawn in order
        idx = rng.integers(0, values.size, size=values.size)
        means.append(sum(values[i] for i in idx) / values.size)
    means = sorted(means)

    def quantile(q):                           # linear interpolation between order statistics
        pos = q * (len(means) - 1)
        k = int(np.floor(pos))
        return means[k] + (pos - k) * (means[min(k + 1, len(means) - 1)] - means[k])

    assert lo == pytest.approx(quantile(0.05), rel=1e-12)
    assert hi == pytest.approx(quantile(0.95), rel=1e-12)
    assert bootstrap_ci(values, seed=11) == bootstrap_ci(values, seed=11)
    assert bootstrap_ci(values, seed=11) != bootstrap_ci(values, seed=12)
    assert bootstrap_ci([4.0]) == (4.0, 4.0)
    for bad in ([], [[1.0]], [1.0, np.nan]):
        with pytest.raises(ValueError):
            bootstrap_ci(bad)
    with pytest.raises(ValueError, match="confidence"):
        bootstrap_ci(values, confidence=1.0)


def test_summarize_per_cell(reference):
    _, table = reference
    summary = summarize(table, n_boot=200, seed=3)
    assert list(summary["cell"]) == [0, 1, 2, 3]
    assert list(summary.columns[:4]) == ["cell", "cell_name", "eta", "anneal"]
    for r, (_, group) in zip(summary.itertuples(), table.groupby("cell")):
        values = group["eval_mean_steps"].to_numpy()
        assert r.n == 3 and r.mean == pytest.approx(values.mean())
        assert (r.ci_low, r.ci_high) == bootstrap_ci(values, n_boot=200, seed=3)
        assert r.ci_low <= r.mean <= r.ci_high
        assert r.collapse_rate == group["collapsed"].mean()
        assert r.final_spread == pytest.approx(np.std(group["final_window_steps"]))
    with pytest.raises(ValueError, match="column"):
        summarize(table, "nope")
    with pytest.raises(ValueError, match="no trials"):
        summarize(table.iloc[:0])


def test_load_sweep_refuses_a_store_of_another_format(reference, tmp_path):
    import shutil

    store, _ = reference
    copy = tmp_path / "old"
    shutil.copytree(store, copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["format"] = 1
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match="format 1"):
        load_sweep(copy)
    with pytest.raises(ValueError, match="no sweep manifest"):
        load_sweep(tmp_path)


# ---------------------------------------------------------------------------------- the CLI
@pytest.mark.slow
def test_cli_sweep_end_to_end(tmp_path, capsys):
    from chasebook.cli import main

    out = tmp_path / "cli"
    argv = ["sweep", "--config", "headline", "--set", "eta=0.3,1.0", "--set",
            "anneal=True,False", "--seeds", "0-2", "--episodes", "20", "--eval-episodes", "10",
            "--out", str(out), "--workers", "1", "--no-progress"]
    # max_steps is a field like any other: the tiny budget of the reference fixture
    argv += ["--set", "max_steps=40"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "4 cells x 3 seeds = 12 trials" in text
    assert "eta=0.3 anneal=True max_steps=40" in text and "12 trials run" in text
    table = pd.read_csv(out / "trials.csv")
    assert len(table) == 12 and list(table.columns[:6]) == ["cell", "cell_name", "eta",
                                                             "anneal", "max_steps", "seed"]
    # without --resume an existing sweep is not touched; with it nothing is rerun
    assert main(argv) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(argv + ["--resume"]) == 0
    assert "0 trials run, 12 taken from the store" in capsys.readouterr().out
    # the same trials as the library call
    lib = run_sweep(tiny_grid(), [0, 1, 2], store=tmp_path / "lib", workers=1, **EVAL)
    assert np.array_equal(table["eval_mean_steps"], lib["eval_mean_steps"])


def test_cli_sweep_parser_errors_are_one_line(capsys):
    from chasebook.cli import main

    for argv, message in [(["sweep"], "--out"), (["sweep", "--out", "x", "--bogus"], "--bogus"),
                          (["sweep", "--out", "x", "--config", "other"], "--config")]:
        with pytest.raises(SystemExit) as exit_info:
            main(argv)
        assert exit_info.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("chasebook") and message in err[0], err


@pytest.mark.parametrize("args, message", [
    (["--set", "etaa=0.1"], "no field 'etaa'"),
    (["--set", "eta=2"], "grid cell 'eta=2.0': ChaseConfig.eta"),
    (["--set", "eta=0.1", "--set", "eta=0.2"], "given twice"),
    (["--set", "anneal=maybe"], "True or False"),
    (["--seeds", "5-2"], "empty"),
    (["--episodes", "0"], "--episodes must be a positive integer"),
    (["--episodes", "5"], "window"),
    (["--workers", "x"], "--workers"),
    (["--workers", "1_0"], "--workers"),
    (["--eval-seed", "-1"], "--eval-seed"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "exclude"),
])
def test_cli_sweep_bad_arguments_are_one_line_errors(tmp_path, capsys, args, message):
    from chasebook.cli import main

    out = tmp_path / "never"
    assert main(["sweep", "--out", str(out), "--no-progress", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not out.exists()


# ------------------------------------------------------------------------------ executors
@pytest.mark.slow
def test_a_dask_local_cluster_gives_the_same_table(reference, tmp_path):
    distributed = pytest.importorskip(
        "distributed", reason="Dask's distributed is not installed (pip install "
        "'chasebook[dask]'; make install installs it)")
    store, _ = reference
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        executor = client.get_executor()
        table = run_sweep(tiny_grid(), [0, 1, 2], store=tmp_path / "dask", executor=executor,
                          batch=2, in_flight=4, **EVAL)
        # the command line on the same scheduler
        from chasebook.cli import main

        assert main(["sweep", "--set", "eta=0.3,1.0", "--set", "anneal=True,False", "--seeds",
                     "0-2", "--episodes", "20", "--eval-episodes", "10", "--set",
                     "max_steps=40", "--out", str(tmp_path / "cli"), "--no-progress",
                     "--scheduler", cluster.scheduler_address]) == 0
    cli = pd.read_csv(tmp_path / "cli" / "trials.csv")
    assert np.array_equal(cli["eval_mean_steps"], table["eval_mean_steps"])
    assert np.array_equal(cli["final_window_steps"], table["final_window_steps"])
    assert table.attrs["computed"] == 12
    assert (tmp_path / "dask" / "trials.csv").read_bytes() == (store / "trials.csv").read_bytes()
    assert store_digests(tmp_path / "dask") == store_digests(store)


def test_any_executor_works_and_finish_order_does_not_matter(reference, tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    store, _ = reference
    # threads finish in whatever order; batch 3 puts a whole cell in one task
    with ThreadPoolExecutor(max_workers=3) as pool:
        run_sweep(tiny_grid(), [2, 0, 1], store=tmp_path / "threads", executor=pool, batch=3,
                  **EVAL)
    a = pd.read_csv(tmp_path / "threads" / "trials.csv")
    b = pd.read_csv(store / "trials.csv")
    assert a.equals(b)


# ---------------------------------------------------------------------------- interruption
def _sweep_argv(out, *extra, seeds="0-5"):
    return ["sweep", "--set", "eta=0.3,1.0", "--set", "max_steps=60", "--seeds", seeds,
            "--episodes", "40", "--eval-episodes", "10", "--batch", "1", "--no-progress",
            "--out", str(out), *extra]


def _start_and_wait(argv, log, at_least):
    import os
    import signal
    import subprocess
    import sys
    import time

    # SIGINT as a program in a terminal's foreground gets it: a shell's background job (a CI
    # runner's, say) ignores SIGINT, its children inherit that, and Ctrl-C would do nothing
    proc = subprocess.Popen([sys.executable, "-m", "chasebook.cli", *argv],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if log.exists() and len(log.read_text().splitlines()) >= at_least:
            break
        time.sleep(0.01)
    return proc, os


@pytest.mark.slow
def test_a_killed_sweep_resumes_to_the_same_table_without_rerunning_a_trial(tmp_path):
    import signal

    from chasebook.cli import main

    out = tmp_path / "killed"
    log = out / "log.jsonl"
    proc, os = _start_and_wait(_sweep_argv(out, "--workers", "2"), log, 3)
    assert proc.poll() is None, "the sweep finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)              # the process and its workers, at once
    proc.wait(timeout=30)
    st = SweepStore(out)
    finished = {(e["config_hash"], e["seed"]) for e in read_log(st.path)}
    assert 3 <= len(finished) < 12
    rows_before = {key: st.row_path(*key).stat().st_mtime_ns for key in finished}

    assert main(_sweep_argv(out, "--workers", "2", "--resume")) == 0
    log_entries = read_log(st.path)
    keys = [(e["config_hash"], e["seed"]) for e in log_entries]
    assert len(keys) == 12 and len(set(keys)) == 12          # every trial ran exactly once
    assert {key: st.row_path(*key).stat().st_mtime_ns for key in finished} == rows_before
    assert load_sweep(out).attrs["expected"] == 12

    fresh = tmp_path / "fresh"
    assert main(_sweep_argv(fresh, "--workers", "1")) == 0
    assert (out / "trials.csv").read_bytes() == (fresh / "trials.csv").read_bytes()
    assert store_digests(out) == store_digests(fresh)


@pytest.mark.slow
def test_a_killed_worker_stops_the_sweep_with_one_line_and_resume_completes_it(tmp_path):
    import signal
    from pathlib import Path

    from chasebook.cli import main

    out = tmp_path / "worker"
    proc, os = _start_and_wait(_sweep_argv(out, "--workers", "2"), out / "log.jsonl", 2)
    assert proc.poll() is None, "the sweep finished before a worker could be killed"
    children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
    if not children.exists():
        proc.kill()
        pytest.skip("needs Linux's /proc to find the worker processes")
    workers = [int(pid) for pid in children.read_text().split()
               if "resource_tracker" not in Path(f"/proc/{pid}/cmdline").read_text()]
    os.kill(workers[0], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1
    err = stderr.strip().splitlines()
    assert len(err) == 1 and "a worker process died" in err[0] and "--resume" in err[0]
    done = len(read_log(out))
    assert main(_sweep_argv(out, "--workers", "2", "--resume")) == 0
    keys = [(e["config_hash"], e["seed"]) for e in read_log(out)]
    assert len(keys) == 12 and len(set(keys)) == 12 and done < 12


@pytest.mark.slow
def test_ctrl_c_stops_with_one_line_and_exit_130(tmp_path):
    import signal

    out = tmp_path / "interrupted"
    proc, os = _start_and_wait(_sweep_argv(out, "--workers", "2", seeds="0-39"),
                               out / "log.jsonl", 1)
    assert proc.poll() is None, "the sweep finished before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)               # what a terminal's Ctrl-C sends
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert stderr.strip().splitlines() == [
        f"chasebook: interrupted; finished trials are kept in {out} (rerun with --resume to "
        f"continue)"]
    assert len(load_sweep(out)) >= 1                 # what finished is kept


# ---------------------------------------------------------------------------------- plots
def test_heatmap_of_a_two_axis_grid_annotates_each_cell(reference):
    from chasebook.plotting import plot_sweep_heatmap

    _, table = reference
    summary = summarize(table, n_boot=200)
    fig = plot_sweep_heatmap(summary, "eta", "anneal", annotate="both")
    ax = fig.axes[0]
    image = ax.images[0].get_array()
    assert image.shape == (2, 2) and not np.ma.is_masked(image)
    texts = [t.get_text() for t in ax.texts]
    assert len(texts) == 4
    for r in summary.itertuples():
        assert f"{r.mean:.1f}\n[{r.ci_low:.1f}, {r.ci_high:.1f}]\ncollapse " \
               f"{r.collapse_rate:.0%}" in texts
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.3", "1"]
    # a grid where one axis exists only for some cells: absent combinations stay blank
    sub = summary[~((summary.eta == 1.0) & summary.anneal)]
    fig = plot_sweep_heatmap(sub, "eta", ["anneal"], annotate="collapse")
    assert np.ma.getmaskarray(fig.axes[0].images[0].get_array()).sum() == 1
    with pytest.raises(ValueError, match="two cells"):
        plot_sweep_heatmap(summary, "eta", "eta")
    with pytest.raises(ValueError, match="no column"):
        plot_sweep_heatmap(summary, "eta", "gamma")



"""The command line end to end: ``chasebook reproduce --quick``, ``evaluate``, ``train``."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from chasebook import ChaseConfig, load_agents, load_result, plotting
from chasebook.cli import main
from chasebook.study import experiments as ex
from chasebook.task.situations import SITUATIONS


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    code = main(["reproduce", "--quick", "--out", str(out), "--no-progress", "--workers", "1"])
    assert code == 0
    return out


@pytest.mark.slow
def test_reproduce_quick_writes_every_artefact(quick_run):
    summary = json.loads((quick_run / "summary.json").read_text())
    labels = list(summary["configs"])
    assert labels[0] in ("headline", "paper")
    for label in labels:
        for fig in ("fig3", "fig4", "fig5", "fig7"):
            for ext in ("png", "svg"):
                path = quick_run / f"{fig}_{label}.{ext}"
                assert path.is_file() and path.stat().st_size > 1000, path
        trials = summary["trials"]
        for k in range(trials):
            result = load_result(quick_run / f"{label}_annealed_seed{k}.npz")
            assert result.n_episodes == 12 and result.config.anneal is True
            assert load_result(quick_run / f"{label}_constant_seed{k}.npz").config.anneal is False
            (agent_a, agent_b), meta = load_agents(quick_run / f"{label}_agents_seed{k}.npz")
            assert meta["seed"] == k
        entry = summary["configs"][label]
        assert len(entry["learned_mean_steps"]) == trials
        assert set(entry["fig7_direction_error_deg"]) == set(SITUATIONS)
        assert set(entry["stability"]) == {"annealed", "constant"}
    for fig in ("fig6", "evaluation"):
        assert (quick_run / f"{fig}.png").is_file()
    assert set(summary["baselines"]) == {"random", "heuristic"}


@pytest.mark.slow
def test_reproduce_prints_a_summary_table(tmp_path, capsys):
    main(["reproduce", "--quick", "--trials", "1", "--out", str(tmp_path), "--no-progress",
          "--workers", "1"])
    text = capsys.readouterr().out
    assert "mean steps" in text and "heuristic" in text and "random" in text
    assert "trial 0" in text


def test_evaluate_command_on_saved_agents(quick_run, capsys):
    path = next(quick_run.glob("*_agents_seed0.npz"))
    assert main(["evaluate", str(path), "--episodes", "5"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == ["learned", "heuristic", "random"]


def test_evaluate_command_rejects_a_corrupted_file(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    assert main(["evaluate", str(bad)]) == 2
    assert "not a readable chasebook file" in capsys.readouterr().err


def test_console_script_help():
    out = subprocess.run([sys.executable, "-m", "chasebook.cli", "--help"], capture_output=True,
                         text=True, check=True).stdout
    for command in ("reproduce", "evaluate", "train"):
        assert command in out


def test_bad_arguments_are_refused(capsys):
    with pytest.raises(SystemExit):
        main(["reproduce", "--trials", "0"])
    assert "positive integer" in capsys.readouterr().err


def _tiny_ablation():
    config = ChaseConfig(max_steps=15, n_units=8, snapshot_every=2)
    return ex.annealing_ablation(config, trials=2, n_episodes=20, workers=1)


def test_figure_functions_have_the_expected_axes_and_lines():
    ablation = _tiny_ablation()
    fig3 = plotting.plot_learning_curves(ablation, baselines={"heuristic": 6.0, "random": 15.0})
    ax = fig3.axes[0]
    labels = [line.get_label() for line in ax.get_lines()]
    assert "with annealing" in labels and "without annealing" in labels
    assert any(label.startswith("heuristic") for label in labels)
    assert ax.get_xlabel() == "episode" and "steps" in ax.get_ylabel()
    mean_line = ax.get_lines()[0]
    assert np.allclose(mean_line.get_ydata(), ablation.curves("annealed").mean(axis=0))
    fig4 = plotting.plot_single_trials(ablation)
    assert len(fig4.axes[0].get_lines()) == 2
    snaps = ex.q_snapshots(ablation.annealed[0].agents()[1], resolution=21)
    fig7 = plotting.plot_q_snapshots(snaps)
    assert len([a for a in fig7.axes if a.get_label() != "<colorbar>"]) >= 3
    assert all(s.q.shape == (21, 21) for s in snaps)
    fig6 = plotting.plot_situations(snaps)
    assert fig6.axes[0].get_title().startswith("Situations")


def test_stability_counts_relapses():
    curves = np.array([[100, 50, 20, 10, 30, 9, 25, 8], [100, 90, 80, 70, 60, 50, 40, 30]])
    s = ex.stability(curves)
    assert s.relapses.tolist() == [2, 0]      # 30 > 2*10, then 25 > 2*9
    assert s.final_means.tolist() == [8, 30]
    assert s.final_spread == pytest.approx(11.0)
    with pytest.raises(ValueError):
        ex.stability(np.zeros(3))


@pytest.mark.slow
def test_ctrl_c_stops_with_one_line_and_keeps_finished_trials(tmp_path):
    """SIGINT while training: exit 130, one line on stderr, the trials saved so far load."""
    import signal
    import time

    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "chasebook.cli", "train", "--config", "paper", "--trials", "200",
         "--batch", "1", "--episodes", "5", "--out", str(out), "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list(out.glob("*.npz")):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert len(err.strip().splitlines()) == 1 and "interrupted" in err and "Traceback" not in err
    kept = sorted(out.glob("*.npz"))
    assert 1 <= len(kept) < 200 and f"{len(kept)} file(s)" in err
    for path in kept:
        load_agents(path)
    assert not [p for p in out.iterdir() if p.suffix != ".npz"]     # no temporary file


def test_out_is_checked_before_any_training(tmp_path, capsys, monkeypatch):
    import chasebook.learning.engine

    def no_training(*args, **kwargs):
        raise AssertionError("training started before --out was checked")

    monkeypatch.setattr(chasebook.learning.engine, "train_batch", no_training)
    (tmp_path / "file").write_text("x")
    for out in ("file", "file/sub"):
        assert main(["train", "--episodes", "5", "--out", str(tmp_path / out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("chasebook: error: --out") and len(err.strip().splitlines()) == 1

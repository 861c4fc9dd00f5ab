"""Command line: ``chasebook reproduce``, ``chasebook evaluate``, ``chasebook train``,
``chasebook sweep``, ``chasebook verify``.

``chasebook reproduce`` runs every experiment of the paper (Figs. 3-7, the baselines, the paper's
configuration beside the headline one), writes results (npz, JSON) and figures (PNG, SVG) to
``--out`` and prints a summary table.  ``--quick`` is a small budget for tests.

Conventions every subcommand follows (the functions below serve new subcommands too): arguments
and paths are checked before any work starts (:func:`output_dir`, :func:`input_file`); a bad
argument or an unusable file ends with one line ``chasebook: error: ...`` on stderr and exit
status 2, a file-system failure during the work with status 1, and Ctrl-C with one line
``chasebook: interrupted ...`` and status 130, keeping the files already written.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from concurrent.futures import BrokenExecutor
from pathlib import Path

import numpy as np

from chasebook.base.config import ChaseConfig, check_training_budget
from chasebook.learning.engine import train_batch
from chasebook.learning.evaluation import evaluate
from chasebook.learning.io import load_agents, save_agents, save_result
from chasebook.study import experiments as ex
from chasebook.study.sweep import (TABLE_WINDOW, Grid, SweepStore, parse_axis, parse_seeds,
                                   run_sweep, summarize)
from chasebook.study.verify import DEFAULT_SAMPLE, run_verify
from chasebook.task.situations import SITUATIONS

__all__ = ["main", "build_parser", "CommandError", "output_dir", "input_file", "run_command",
           "count_argument", "seed_argument", "EXIT_USAGE", "EXIT_FAILURE", "EXIT_INTERRUPTED"]

EXIT_FAILURE = 1
"""exit status of a file-system failure while working"""
EXIT_USAGE = 2
"""exit status of a bad argument or an unusable input (argparse's own convention)"""
EXIT_INTERRUPTED = 130
"""exit status after Ctrl-C (128 + SIGINT, the shell's convention)"""

DESCRIPTION = ("Reproduce Tamakoshi & Ishii (2002): two chasers learn by Q-learning with a "
               "normalized Gaussian network to catch a prey on a 7 x 7 torus.")


class CommandError(Exception):
    """A one-line error for the user; :func:`run_command` prints it and exits with ``code``."""

    def __init__(self, message: str, code: int = EXIT_USAGE):
        super().__init__(message)
        self.code = code


def output_dir(text: str, option: str = "--out") -> Path:
    """The output folder named by ``option``, created if needed and checked writable now.

    Raises :class:`CommandError` naming the option: a path that is a file, lies under a file,
    or cannot be created or written to.
    """
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise CommandError(f"{option} {text}: exists and is not a directory")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise CommandError(f"{option} {text}: {parent} is a file, not a directory")
            break
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise CommandError(f"{option} {text}: cannot write there ({exc.strerror or exc})") \
            from None
    return path


def input_file(text: str, what: str = "file") -> Path:
    """An existing, readable file; :class:`CommandError` saying what is wrong otherwise."""
    path = Path(text)
    if not path.exists():
        raise CommandError(f"{what} {text}: no such file")
    if path.is_dir():
        raise CommandError(f"{what} {text}: is a directory, not a file")
    try:
        with open(path, "rb") as fh:
            fh.read(1)
    except OSError as exc:
        raise CommandError(f"{what} {text}: cannot be read ({exc.strerror or exc})") from None
    return path


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def run_command(func, args) -> int:
    """Run ``func(args)`` with the error conventions of the module docstring."""
    try:
        return func(args)
    except CommandError as exc:
        print(f"chasebook: error: {_one_line(exc)}", file=sys.stderr)
        return exc.code
    except (ValueError, TypeError) as exc:
        print(f"chasebook: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"chasebook: error: {where}{_one_line(exc.strerror or exc)}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        done = getattr(args, "written", None)
        kept = (f"; {len(done)} file(s) already written are kept in {args.out}" if done
                else "; nothing was written")
        print(f"chasebook: interrupted{kept if done is not None else ''}", file=sys.stderr)
        return EXIT_INTERRUPTED


QUICK = dict(trials=2, episodes=12, eval_episodes=12, max_steps=40)


def _progress_enabled(args) -> bool:
    return not args.no_progress and sys.stderr.isatty()


def _save_figure(fig, out: Path, name: str, written: list) -> None:
    for ext in ("png", "svg"):
        path = out / f"{name}.{ext}"
        fig.savefig(path, dpi=110 if ext == "png" else None)
        written.append(path)


def cmd_reproduce(args) -> int:
    from chasebook import plotting  # import cost: matplotlib, for the one command that draws

    out = output_dir(args.out)
    budget = dict(QUICK) if args.quick else {}
    trials = args.trials or budget.get("trials", 5)
    episodes = args.episodes or budget.get("episodes")
    eval_episodes = args.eval_episodes or budget.get("eval_episodes", 200)
    extra = {"max_steps": budget["max_steps"]} if "max_steps" in budget else {}
    configs = {"headline": ChaseConfig.headline(**extra), "paper": ChaseConfig.paper(**extra)}
    if configs["headline"] == configs["paper"]:
        configs = {"paper": configs["paper"]}
    for config in configs.values():                 # before any work: the budget fits
        check_training_budget(config, episodes or config.n_episodes, "--episodes")
    progress = _progress_enabled(args)
    written: list[Path] = []
    args.written = written
    summary: dict = {"seed": args.seed, "trials": trials, "eval_episodes": eval_episodes,
                     "configs": {}}
    start = time.perf_counter()

    baseline = ex.baselines(next(iter(configs.values())), eval_episodes, args.eval_seed)
    summary["baselines"] = {b.policy: b.summary() for b in baseline}
    evaluations = {}
    ablations = {}
    for label, config in configs.items():
        ablation = ex.annealing_ablation(config, trials, n_episodes=episodes, seed=args.seed,
                                         workers=args.workers, progress=progress)
        ablations[label] = ablation
        for arm in ("annealed", "constant"):
            for result in getattr(ablation, arm):
                written.append(save_result(out / f"{label}_{arm}_seed{result.seed}.npz",
                                           result))
        for result in ablation.own:
            written.append(save_agents(out / f"{label}_agents_seed{result.seed}.npz",
                                       result.agents(), config, seed=result.seed))
        evaluation = ex.evaluate_trials(ablation.own, eval_episodes, args.eval_seed,
                                        baseline_results=baseline)
        evaluations[label] = evaluation
        stab = {arm: ablation.stability(arm) for arm in ("annealed", "constant")}
        snaps = [ex.q_snapshots(r.agents()[1], resolution=41) for r in ablation.own]
        errors = np.degrees([[s.direction_error for s in trial] for trial in snaps])
        summary["configs"][label] = {
            "config": config.to_dict(),
            "learned_mean_steps": evaluation.learned_means.tolist(),
            "learned_capture_rate": [e.capture_rate for e in evaluation.learned],
            "stability": {arm: {"final_means": s.final_means.tolist(),
                                "final_spread": s.final_spread,
                                "relapses": s.relapses.tolist()} for arm, s in stab.items()},
            "fig7_direction_error_deg": {name: errors[:, k].tolist()
                                         for k, name in enumerate(SITUATIONS)},
        }
        _save_figure(plotting.plot_learning_curves(ablation, baselines=evaluation,
                                                   title=f"Fig. 3 ({label} configuration)"),
                     out, f"fig3_{label}", written)
        _save_figure(plotting.plot_single_trials(ablation, "constant"), out, f"fig4_{label}",
                     written)
        _save_figure(plotting.plot_q_snapshots(snaps[0], title=f"Fig. 7 ({label}, trial 0)"),
                     out, f"fig7_{label}", written)
        best = int(np.argmin(evaluation.learned_means))
        tracks = ex.trajectory_examples(ablation.own[best].agents(), config, count=3)
        _save_figure(plotting.plot_trajectory_examples(tracks, config), out, f"fig5_{label}",
                     written)
    _save_figure(plotting.plot_situations(), out, "fig6", written)
    _save_figure(plotting.plot_evaluation(evaluations), out, "evaluation", written)
    summary["wall_time_s"] = time.perf_counter() - start
    summary_path = out / "summary.json"
    summary_path.write_text(json.dumps(summary, indent=2, sort_keys=True))
    written.append(summary_path)

    _print_table(summary)
    print(f"\nwrote {len(written)} files to {out} in {summary['wall_time_s']:.1f} s")
    return 0


def _print_table(summary: dict) -> None:
    rows = [("policy", "mean steps", "capture rate")]
    for label, entry in summary["configs"].items():
        means = entry["learned_mean_steps"]
        rates = entry["learned_capture_rate"]
        for k, (m, r) in enumerate(zip(means, rates)):
            rows.append((f"{label} trial {k}", f"{m:.1f}", f"{r:.2f}"))
    for name, b in summary["baselines"].items():
        rows.append((name, f"{b['mean_steps']:.1f}", f"{b['capture_rate']:.2f}"))
    width = [max(len(r[i]) for r in rows) for i in range(3)]
    for k, row in enumerate(rows):
        print("  ".join(cell.ljust(width[i]) for i, cell in enumerate(row)))
        if k == 0:
            print("  ".join("-" * w for w in width))


def cmd_evaluate(args) -> int:
    agents, meta = load_agents(input_file(args.path, "agents file"))
    config = meta["config"]
    result = evaluate(agents, args.episodes, args.seed, config)
    rand, heur = ex.baselines(config, args.episodes, args.seed)
    for r in (result, heur, rand):
        s = r.summary()
        print(f"{s['policy']:<10} mean steps {s['mean_steps']:7.2f}  median {s['median_steps']:6.1f}"
              f"  capture rate {s['capture_rate']:.2f}")
    return 0


def cmd_train(args) -> int:
    out = output_dir(args.out)
    config = ChaseConfig.headline() if args.config == "headline" else ChaseConfig.paper()
    check_training_budget(config, args.episodes or config.n_episodes, "--episodes")
    seeds = [args.seed + k for k in range(args.trials)]
    batch = args.batch or len(seeds)
    args.written = []
    for start in range(0, len(seeds), batch):
        results = train_batch(config, seeds[start:start + batch], n_episodes=args.episodes,
                              progress=_progress_enabled(args), workers=args.workers)
        for r in results:
            path = save_agents(out / f"{args.config}_agents_seed{r.seed}.npz", r.agents(),
                               config, seed=r.seed)
            args.written.append(path)
            print(f"seed {r.seed}: last-50 mean steps {r.steps[-50:].mean():.1f} -> {path}")
    return 0


def cmd_sweep(args) -> int:
    """Every argument is checked (one-line error, exit 2) before any trial runs."""
    if args.scheduler and args.workers:
        raise ValueError("--workers and --scheduler exclude each other (the scheduler's "
                         "workers run the trials)")
    axes: dict = {}
    for text in args.set or []:
        name, values = parse_axis(text)
        if name in axes:
            raise ValueError(f"--set {name} given twice")
        if name == "n_episodes":
            raise ValueError("--set n_episodes: use --episodes")
        axes[name] = values
    seeds = parse_seeds(args.seeds)
    episodes = _option_int("--episodes", args.episodes, 1)
    workers = _option_int("--workers", args.workers, 1)
    eval_episodes = _option_int("--eval-episodes", args.eval_episodes, 1)
    eval_seed = _option_int("--eval-seed", args.eval_seed, 0)
    batch = _option_int("--batch", args.batch, 1)
    maker = ChaseConfig.headline if args.config == "headline" else ChaseConfig.paper
    base = maker() if episodes is None else maker(n_episodes=episodes)
    grid = Grid.product(base, axes)
    if base.n_episodes < TABLE_WINDOW:
        raise ValueError(f"--episodes {base.n_episodes} is shorter than one window of "
                         f"{TABLE_WINDOW} episodes (the training measures need one)")
    out = output_dir(args.out)
    store = SweepStore(out)
    if store.read_manifest() is not None and not args.resume:
        raise ValueError(f"{out} already holds a sweep; pass --resume to continue it, or "
                         f"choose another --out")
    executor, client = None, None
    if args.scheduler:
        try:
            from distributed import Client  # optional dependency: the [dask] extra
        except ImportError:
            raise ValueError("--scheduler needs Dask's distributed (pip install "
                             "'chasebook[dask]')") from None
        try:
            client = Client(args.scheduler, timeout=10)
        except (OSError, TimeoutError) as exc:
            raise ValueError(f"cannot reach the Dask scheduler at {args.scheduler}: "
                             f"{exc}") from None
        executor = client.get_executor()
    n_trials = len(grid) * len(seeds)
    print(f"sweep: {len(grid)} cells x {len(seeds)} seeds = {n_trials} trials, "
          f"{base.n_episodes} episodes each -> {out}", flush=True)
    start = time.perf_counter()
    try:
        table = run_sweep(grid, seeds, store=out, executor=executor, workers=workers,
                          progress=_progress_enabled(args), eval_episodes=eval_episodes,
                          eval_seed=eval_seed, batch=batch,
                          in_flight=(2 * sum(client.nthreads().values()) if client else None))
    except KeyboardInterrupt:
        print(f"chasebook: interrupted; finished trials are kept in {out} (rerun with "
              f"--resume to continue)", file=sys.stderr)
        return 130
    except BrokenExecutor as exc:
        print(f"chasebook: error: a worker process died ({exc or type(exc).__name__}); "
              f"finished trials are kept in {out} (rerun with --resume to continue)",
              file=sys.stderr)
        return 1
    finally:
        if client is not None:
            client.close()
    summary = summarize(table)
    rows = [("cell", "trials", "eval steps (95% CI)", "capture", "collapse")]
    capture = table.groupby("cell")["eval_capture_rate"].mean()
    for r in summary.itertuples():
        rows.append((r.cell_name, str(r.n), f"{r.mean:.1f} [{r.ci_low:.1f}, {r.ci_high:.1f}]",
                     f"{capture[r.cell]:.2f}", f"{r.collapse_rate:.2f}"))
    width = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    for k, row in enumerate(rows):
        print("  ".join(cell.ljust(width[i]) for i, cell in enumerate(row)))
        if k == 0:
            print("  ".join("-" * w for w in width))
    a = table.attrs
    fixed = f", {a['recomputed']} corrupt entries recomputed" if a["recomputed"] else ""
    print(f"\n{a['computed']} trials run, {a['reused']} taken from the store{fixed} in "
          f"{time.perf_counter() - start:.1f} s; table: {out / 'trials.csv'}")
    return 0


def cmd_verify(args) -> int:
    """Every argument is checked (one-line error, exit 2) before any trial runs; exit 1 when
    a regenerated trial differs from the committed one."""
    seeds = None if args.seeds is None else parse_seeds(args.seeds)
    return run_verify(args.table, data_dir=args.data_dir, sample=args.sample, seeds=seeds,
                      all_tables=args.all_tables, workers=args.workers, list_only=args.list)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (the usage is one ``--help`` away)."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {_one_line(message)} "
                              f"(see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="chasebook", description=DESCRIPTION,
        epilog="Run 'chasebook COMMAND --help' for the options of a command.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    rep = sub.add_parser(
        "reproduce", help="run every experiment of the paper, write results and figures",
        description="Train the annealing ablation (Figs. 3-4) for the headline and the paper's "
                    "configurations, evaluate the chasers beside the random and heuristic "
                    "baselines, draw Figs. 3-7 and write everything to --out.")
    rep.add_argument("--quick", action="store_true",
                     help=f"a small budget for tests: {QUICK['trials']} trials of "
                          f"{QUICK['episodes']} episodes, {QUICK['eval_episodes']} evaluation "
                          f"episodes, at most {QUICK['max_steps']} steps (default: off)")
    rep.add_argument("--trials", type=count_argument("trials", 1000), metavar="N",
                     help="training trials per condition (default: 5, or 2 with --quick)")
    rep.add_argument("--episodes", type=count_argument("episodes", 10 ** 7), metavar="N",
                     help="training episodes per trial (default: the configuration's "
                          "n_episodes, 1000, or 12 with --quick)")
    rep.add_argument("--eval-episodes", type=count_argument("evaluation episodes", 10 ** 6),
                     metavar="N",
                     help="evaluation episodes per policy (default: 200, or 12 with --quick)")
    rep.add_argument("--out", default="results", metavar="DIR",
                     help="output folder, created if needed (default: results)")
    rep.add_argument("--seed", type=seed_argument, default=0,
                     help="seed of the first training trial; trial k uses seed + k (default: 0)")
    rep.add_argument("--eval-seed", type=seed_argument, default=2002,
                     help="seed of the evaluation episodes (default: 2002)")
    rep.add_argument("--workers", type=count_argument("workers", 1024), default=None,
                     metavar="N",
                     help="processes to train in (default: the number of cores)")
    rep.add_argument("--no-progress", action="store_true",
                     help="no progress bars (default: bars when stderr is a terminal)")
    rep.set_defaults(func=cmd_reproduce)

    ev = sub.add_parser(
        "evaluate", help="evaluate saved agents beside the baselines",
        description="Run the saved chasers greedily (no learning) on fresh episodes and print "
                    "their steps to capture beside the heuristic and random baselines.")
    ev.add_argument("path", help="an agents file written by chasebook train or save_agents")
    ev.add_argument("--episodes", type=count_argument("episodes", 10 ** 6), default=200,
                    metavar="N",
                    help="evaluation episodes per policy (default: 200)")
    ev.add_argument("--seed", type=seed_argument, default=2002,
                    help="seed of the evaluation episodes (default: 2002)")
    ev.set_defaults(func=cmd_evaluate)

    tr = sub.add_parser(
        "train", help="train chasers and save them",
        description="Train chasers A and B from scratch, one trial per seed, and save each "
                    "trial's pair to DIR/CONFIG_agents_seedS.npz.")
    tr.add_argument("--config", choices=("headline", "paper"), default="headline",
                    help="the book's headline configuration or the paper's as printed "
                         "(default: headline)")
    tr.add_argument("--trials", type=count_argument("trials", 1000), default=1, metavar="N",
                    help="number of trials, seeds SEED, SEED + 1, ... (default: 1)")
    tr.add_argument("--episodes", type=count_argument("episodes", 10 ** 7), default=None,
                    metavar="N",
                    help="training episodes per trial (default: the configuration's "
                         "n_episodes, 1000)")
    tr.add_argument("--seed", type=seed_argument, default=0,
                    help="seed of the first trial (default: 0)")
    tr.add_argument("--workers", type=count_argument("workers", 1024), default=1, metavar="N",
                    help="processes to train in; results are the same for any number "
                         "(default: 1)")
    tr.add_argument("--batch", type=count_argument("batch", 1000), default=None, metavar="N",
                    help="trials trained together; each batch is saved when it finishes, so "
                         "Ctrl-C keeps the finished batches (default: all trials at once)")
    tr.add_argument("--out", default="results", metavar="DIR",
                    help="output folder, created if needed (default: results)")
    tr.add_argument("--no-progress", action="store_true",
                    help="no progress bar (default: a bar when stderr is a terminal)")
    tr.set_defaults(func=cmd_train)

    sw = sub.add_parser("sweep", help="train and evaluate a grid of configurations x seeds",
                        description="Train and evaluate every (cell, seed) of a grid; each "
                        "finished trial is stored in --out at once, so an interrupted sweep "
                        "resumes with --resume.  Prints a summary per cell.")
    sw.add_argument("--config", choices=("headline", "paper"), default="headline",
                    help="the base configuration (default: headline)")
    sw.add_argument("--set", action="append", metavar="FIELD=V1,V2,...",
                    help="an axis of the grid: a ChaseConfig field and its values (repeat for "
                    "more axes; cells are every combination; default: none, one cell)")
    sw.add_argument("--seeds", default="0-4", help="training seeds, A-B or A,B,... "
                    "(default: 0-4)")
    sw.add_argument("--episodes", default=None, help="episodes per trial (default: the "
                    "configuration's, 1000)")
    sw.add_argument("--out", required=True, help="the sweep's store directory (required; no default)")
    sw.add_argument("--resume", action="store_true",
                    help="continue the sweep already in --out, skipping finished trials "
                         "(default: off, and an --out that holds a sweep is refused)")
    sw.add_argument("--workers", default=None, help="local processes (default: cores)")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="run on an existing Dask scheduler, e.g. tcp://host:8786 "
                         "(default: none, a local process pool)")
    sw.add_argument("--eval-episodes", default="200", help="evaluation episodes per trial (default: 200)")
    sw.add_argument("--eval-seed", default="2002", help="seed of the evaluation episodes (default: 2002)")
    sw.add_argument("--batch", default=None, help="seeds of a cell trained together in one task (default: 5)")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar (default: a bar when stderr is a terminal)")
    sw.set_defaults(func=cmd_sweep)

    ve = sub.add_parser(
        "verify", help="regenerate a sample of the committed trials here, compare bytes",
        description="Run a sample of the committed trials again on this machine, from their "
                    "seeds, and compare the results with the committed tables, learning "
                    "curves and agents files byte for byte.  Prints this machine and the one "
                    "that made the data, then per trial: equal or differs (with the first "
                    "differing field) and the time taken.  Exit status 0 if every trial is "
                    "equal, 1 if any differs, 2 for a bad argument.")
    ve.add_argument("--table", action="append", metavar="NAME[:FIELD=VALUE,...]",
                    help="a committed table (annealing_map, sensitivity_max_steps, ...) or "
                         "agents set (headline_agents), optionally narrowed to the cells "
                         "whose axes have these values (HEADLINE: the headline "
                         "configuration's value); repeat for more (default: the default "
                         "sample: " + "; ".join(DEFAULT_SAMPLE) + ")")
    ve.add_argument("--all-tables", action="store_true",
                    help="every committed table and agents set (default: off, the default "
                         "sample)")
    ve.add_argument("--sample", type=count_argument("sample", 1000), default=None,
                    metavar="N",
                    help="trials of each table or cell: the N cheapest by the committed "
                         "learning curves (default: 1)")
    ve.add_argument("--seeds", default=None, metavar="A-B|A,B,...",
                    help="these seeds of each table or cell instead of the cheapest "
                         "(default: none, the cheapest)")
    ve.add_argument("--workers", type=count_argument("workers", 1024), default=None,
                    metavar="N",
                    help="processes, one trial each at a time (default: the number of cores, "
                         "at most one per trial)")
    ve.add_argument("--data-dir", default=None, metavar="DIR",
                    help="the committed data to compare with (default: the package's "
                         "chasebook/data)")
    ve.add_argument("--list", action="store_true",
                    help="print the trials that would be regenerated, and their cost, and "
                         "stop (default: off)")
    ve.set_defaults(func=cmd_verify)
    return parser


def _option_int(option: str, text, lowest: int):
    """An integer option of ``chasebook sweep`` (None stays None), ValueError naming it."""
    if text is None:
        return None
    try:
        value = _integer(str(text), option)          # decimal digits only, as elsewhere
    except argparse.ArgumentTypeError:
        value = None
    if value is None or value < lowest:
        kind = "positive" if lowest > 0 else "non-negative"
        raise ValueError(f"{option} must be a {kind} integer, got {text!r}")
    return value


def _integer(text: str, what: str) -> int:
    """Decimal digits 0-9 only (``int`` would also take other scripts' digits, ``_`` and
    spaces)."""
    digits = text[1:] if text[:1] in "+-" else text
    if not (digits.isascii() and digits.isdigit()):
        raise argparse.ArgumentTypeError(f"{what} must be an integer, got {text!r}")
    return int(text)


def count_argument(what: str, high: int):
    """An argparse type: an integer in [1, high]."""
    def parse(text: str) -> int:
        value = _integer(text, what)
        if not 1 <= value <= high:
            raise argparse.ArgumentTypeError(f"{what} must be a positive integer of at most "
                                             f"{high}, got {text}")
        return value
    parse.__name__ = what
    return parse


def seed_argument(text: str) -> int:
    """An argparse type: a non-negative integer."""
    value = _integer(text, "seed")
    if value < 0:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer, got {text}")
    return value


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("chasebook: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return run_command(args.func, args)


if __name__ == "__main__":
    raise SystemExit(main())

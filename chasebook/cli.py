"""Command line: ``chasebook reproduce``, ``chasebook evaluate``, ``chasebook train``.

``chasebook reproduce`` runs every experiment of the paper (Figs. 3-7, the baselines, the paper's
configuration beside the headline one), writes results (npz, JSON) and figures (PNG, SVG) to
``--out`` and prints a summary table.  ``--quick`` is a small budget for tests.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

__all__ = ["main"]

QUICK = dict(trials=2, episodes=12, eval_episodes=12, max_steps=40)


def _progress_enabled(args) -> bool:
    return not args.no_progress and sys.stderr.isatty()


def _save_figure(fig, out: Path, name: str, written: list) -> None:
    for ext in ("png", "svg"):
        path = out / f"{name}.{ext}"
        fig.savefig(path, dpi=110 if ext == "png" else None)
        written.append(path)


def cmd_reproduce(args) -> int:
    from chasebook import experiments as ex
    from chasebook.situations import SITUATIONS
    from chasebook import plotting
    from chasebook.config import ChaseConfig
    from chasebook.io import save_agents, save_result

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    budget = dict(QUICK) if args.quick else {}
    trials = args.trials or budget.get("trials", 5)
    episodes = args.episodes or budget.get("episodes")
    eval_episodes = args.eval_episodes or budget.get("eval_episodes", 200)
    extra = {"max_steps": budget["max_steps"]} if "max_steps" in budget else {}
    configs = {"headline": ChaseConfig.headline(**extra), "paper": ChaseConfig.paper(**extra)}
    if configs["headline"] == configs["paper"]:
        configs = {"paper": configs["paper"]}
    progress = _progress_enabled(args)
    written: list[Path] = []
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
    from chasebook.evaluation import evaluate
    from chasebook.experiments import baselines
    from chasebook.io import load_agents

    agents, meta = load_agents(args.path)
    config = meta["config"]
    result = evaluate(agents, args.episodes, args.seed, config)
    rand, heur = baselines(config, args.episodes, args.seed)
    for r in (result, heur, rand):
        s = r.summary()
        print(f"{s['policy']:<10} mean steps {s['mean_steps']:7.2f}  median {s['median_steps']:6.1f}"
              f"  capture rate {s['capture_rate']:.2f}")
    return 0


def cmd_train(args) -> int:
    from chasebook.config import ChaseConfig
    from chasebook.engine import train_batch
    from chasebook.io import save_agents

    config = ChaseConfig.headline() if args.config == "headline" else ChaseConfig.paper()
    seeds = [args.seed + k for k in range(args.trials)]
    results = train_batch(config, seeds, n_episodes=args.episodes,
                          progress=_progress_enabled(args), workers=args.workers)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for r in results:
        path = save_agents(out / f"{args.config}_agents_seed{r.seed}.npz", r.agents(), config,
                           seed=r.seed)
        print(f"seed {r.seed}: last-50 mean steps {r.steps[-50:].mean():.1f} -> {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="chasebook", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    rep = sub.add_parser("reproduce", help="run every experiment, write results and figures")
    rep.add_argument("--quick", action="store_true", help="a small budget (for tests)")
    rep.add_argument("--trials", type=_positive, help="trials per condition (default 5)")
    rep.add_argument("--episodes", type=_positive, help="episodes per trial")
    rep.add_argument("--eval-episodes", type=_positive, help="evaluation episodes (200)")
    rep.add_argument("--out", default="results", help="output folder (default: results)")
    rep.add_argument("--seed", type=_non_negative, default=0, help="first training seed")
    rep.add_argument("--eval-seed", type=_non_negative, default=2002,
                     help="evaluation seed (default 2002)")
    rep.add_argument("--workers", type=_positive, default=None,
                     help="processes (default: number of cores)")
    rep.add_argument("--no-progress", action="store_true", help="no progress bars")
    rep.set_defaults(func=cmd_reproduce)

    ev = sub.add_parser("evaluate", help="evaluate saved agents beside the baselines")
    ev.add_argument("path", help="an agents file written by save_agents")
    ev.add_argument("--episodes", type=_positive, default=200)
    ev.add_argument("--seed", type=_non_negative, default=2002)
    ev.set_defaults(func=cmd_evaluate)

    tr = sub.add_parser("train", help="train chasers and save them")
    tr.add_argument("--config", choices=("headline", "paper"), default="headline")
    tr.add_argument("--trials", type=_positive, default=1)
    tr.add_argument("--episodes", type=_positive, default=None)
    tr.add_argument("--seed", type=_non_negative, default=0)
    tr.add_argument("--workers", type=_positive, default=1)
    tr.add_argument("--out", default="results")
    tr.add_argument("--no-progress", action="store_true")
    tr.set_defaults(func=cmd_train)
    return parser


def _positive(text: str) -> int:
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def _non_negative(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text}")
    return value


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"chasebook: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())

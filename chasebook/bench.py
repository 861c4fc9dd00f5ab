"""Benchmark of training speed: ``python -m chasebook.bench [--quick] [--steps N]``, and of
sweeps: ``python -m chasebook.bench --sweep [--quick | --full] [--store DIR]``.

Prints, at the paper's configuration and the book's default mesh, for a straightforward
per-step, per-chaser loop (kept here as the baseline) and for the batched engine with 1, 10 and
100 trials: env steps per second (trial-steps), ns per unit evaluation (median and best of the
repeats; on a machine shared with other jobs the best is the steadier figure), peak traced
memory, and the engine's speed-up over the baseline measured in the same run; then the
process's peak resident memory.  It asserts nothing about time.

The backends are those of :func:`chasebook.base.backends.search_backend` and
:func:`chasebook.base.backends.step_backend` (``CHASEBOOK_SEARCH_BACKEND``,
``CHASEBOOK_STEP_BACKEND``).

A *unit evaluation* is one candidate action of a search against one Gaussian unit: every env
step, each of the two chasers searches its Q once for its move and once for max_a' Q(s', a'),
each search visiting ``Mesh.candidates`` points, so one trial-step is ``2 * 2 * candidates * M``
unit evaluations whatever the method actually computes.

``--sweep`` times :func:`chasebook.study.sweep.run_sweep` on a fixed grid (the headline
configuration, eta in {0.1, 0.5} x anneal in {True, False}, 4 seeds, 200 episodes; ``--quick``:
2 cells x 2 seeds x 20 episodes) with 1, 2 and all cores, against the same trials trained by
:func:`chasebook.train_batch` and evaluated by :func:`chasebook.evaluate` directly (no store, no
executor): trials per minute, training trial-steps per second, the overhead, and the peak
memory the parent process traces for a sweep of 4x as many trials.  ``--sweep --full`` runs the
reference grid of :func:`chasebook.study.sweep.reference_grid` (28 cells x 10 seeds x 1000
episodes) on all cores and prints its wall time and the summary per cell.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import tempfile
import time
import tracemalloc

import numpy as np

from chasebook.base.backends import search_backend, step_backend
from chasebook.base.config import ChaseConfig
from chasebook.learner.argmax import mesh_search
from chasebook.learner.qlearning import init_q_networks
from chasebook.learning.engine import train_batch
from chasebook.learning.evaluation import evaluate
from chasebook.learning.io import load_result
from chasebook.learning.training import trial_generators
from chasebook.model.mesh import Mesh
from chasebook.model.ngnet import NGnet
from chasebook.study.sweep import Grid, SweepStore, reference_grid, run_sweep, summarize
from chasebook.task.chase import AGENTS
from chasebook.task.env import ChaseEnv

__all__ = ["main", "straightforward_trial", "unit_evaluations_per_step"]


def unit_evaluations_per_step(config: ChaseConfig) -> int:
    """Unit evaluations in one env step of one trial (two chasers, two searches each)."""
    return 2 * 2 * Mesh.from_config(config).candidates * config.n_units


def straightforward_trial(config: ChaseConfig, seed: int, n_episodes: int) -> int:
    """The baseline: one trial, a Python loop per step and per chaser, the generic
    :func:`mesh_search` over the directly evaluated NGnet, :meth:`NGnet.update`.

    Returns the number of env steps run.
    """
    env_rng, init_rng = trial_generators(seed)
    env = ChaseEnv(config)
    env.np_random = env_rng
    centres, alphas, weights = init_q_networks(config, init_rng, 2)
    nets = [NGnet(centres[k], alphas[k], weights[k]) for k in range(2)]
    mesh = Mesh.from_config(config)
    scale = config.input_scale

    def q_of(net, obs):
        def f(actions):
            x = np.concatenate([np.broadcast_to(obs * scale, (len(actions), 4)), actions], -1)
            return net.predict(x)[:, 0]
        return f

    total = 0
    for episode in range(n_episodes):
        eta = config.learning_rate(episode)
        obs, _ = env.reset()
        while True:
            actions = {n: mesh_search(q_of(net, obs[n]), mesh).action
                       for n, net in zip(AGENTS, nets)}
            nxt, rew, term, trunc, _ = env.step(actions)
            for n, net in zip(AGENTS, nets):
                best = mesh_search(q_of(net, nxt[n]), mesh).value
                target = rew[n] if term[n] else rew[n] + config.beta * best
                x = np.concatenate([obs[n] * scale, actions[n]])
                q = net.predict(x)[0]
                net.update(x, [q + eta * (target - q)], config.rho,
                           alpha_floor=config.alpha_floor)
            total += 1
            obs = nxt
            if term[AGENTS[0]] or trunc[AGENTS[0]]:
                break
    return total


def _measure(fn, repeats: int):
    """Median and best wall time, the value of the last call, and the peak traced memory."""
    times = []
    value = None
    for _ in range(repeats):
        t = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t)
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return statistics.median(times), min(times), value, peak


def _load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def _cpu_seconds() -> float:
    """User + system CPU seconds of this process and of its finished child processes."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _training_steps(store, table) -> int:
    st = SweepStore(store)
    return int(sum(load_result(st.result_path(h, int(s))).steps.sum()
                   for h, s in zip(table["config_hash"], table["seed"])))


def sweep_benchmark(quick: bool, full: bool, store: str | None) -> int:
    """``--sweep``: see the module docstring."""
    cores = os.cpu_count() or 1
    print(f"chasebook sweep benchmark -- {platform.machine()}, {cores} cores, numpy "
          f"{np.__version__}; load average before: {_load_average()}")
    if full:
        return _full_sweep_benchmark(cores, store)

    if quick:
        base = ChaseConfig.headline(n_episodes=20, max_steps=60)
        grid = Grid.product(base, eta=[0.1, 0.5])
        seeds = [0, 1]
    else:
        base = ChaseConfig.headline(n_episodes=200)
        grid = Grid.product(base, eta=[0.1, 0.5], anneal=[True, False])
        seeds = [0, 1, 2, 3]
    n_trials = len(grid) * len(seeds)
    print(f"grid: {len(grid)} cells ({', '.join(grid.names)}) x {len(seeds)} seeds = "
          f"{n_trials} trials of {base.n_episodes} episodes, 200 evaluation episodes each\n")
    # warm-up: compiled kernels load in this process
    train_batch(base, [0], n_episodes=10)
    rows = []
    cpu0 = _cpu_seconds()
    start = time.perf_counter()
    steps = 0
    for config in grid.configs:
        for result in train_batch(config, seeds):
            evaluate(result.agents(), 200, 2002, config)
            steps += int(result.steps.sum())
    direct, direct_cpu = time.perf_counter() - start, _cpu_seconds() - cpu0
    rows.append(("train_batch + evaluate, no store", direct, direct_cpu))
    for workers in sorted({1, 2, cores}):
        with tempfile.TemporaryDirectory() as tmp:
            cpu0 = _cpu_seconds()
            start = time.perf_counter()
            run_sweep(grid, seeds, store=os.path.join(tmp, "s"), workers=workers)
            rows.append((f"run_sweep, {workers} worker{'s' if workers > 1 else ''}",
                         time.perf_counter() - start, _cpu_seconds() - cpu0))
    header = (f"{'method':<34}{'wall s':>8}{'trials/min':>12}{'trial-steps/s':>15}"
              f"{'vs direct':>11}{'CPU s':>8}{'CPU vs direct':>15}")
    print(header)
    print("-" * len(header))
    for name, wall, cpu in rows:
        print(f"{name:<34}{wall:>8.2f}{n_trials / wall * 60:>12.1f}{steps / wall:>15.0f}"
              f"{wall / direct:>10.2f}x{cpu:>8.1f}{cpu / direct_cpu:>14.2f}x")
    print("\n'vs direct' compares with the direct one-process loop: the wall time (what a user "
          "waits; with several workers below 1 is the parallel gain) and the CPU time of the "
          "process and its workers (load-independent; above 1 is the cost of the store -- "
          "files, checksums -- and of the executor -- starting processes that load the "
          "compiled kernels, pickling results).  On a machine shared with other jobs the "
          "wall times vary from run to run; the CPU times much less.")

    _sweep_memory()
    print(f"\nload average after: {_load_average()}")
    return 0


def _full_sweep_benchmark(cores: int, store: str | None) -> int:
    """``--sweep --full``: the reference grid on every core, with its summary."""
    grid, seeds = reference_grid(), list(range(10))
    print(f"reference grid: {len(grid)} cells x {len(seeds)} seeds = "
          f"{len(grid) * len(seeds)} trials, {grid.base.n_episodes} episodes, "
          f"{cores} workers")
    with tempfile.TemporaryDirectory() as tmp:
        path = store or os.path.join(tmp, "reference")
        cpu0 = _cpu_seconds()
        start = time.perf_counter()
        table = run_sweep(grid, seeds, store=path, workers=cores, progress=True)
        wall = time.perf_counter() - start
        cpu = _cpu_seconds() - cpu0
        steps = _training_steps(path, table)
    a = table.attrs
    n = max(a["computed"], 1)
    print(f"\n{a['computed']} trials run ({a['reused']} from the store) in {wall:.1f} s "
          f"= {wall / 60:.2f} min: {a['computed'] / wall * 60:.1f} trials/min, "
          f"{steps / wall:.0f} training trial-steps/s ({steps} steps of all "
          f"{len(table)} trials); load average after: {_load_average()}")
    print(f"CPU time of this process and its workers: {cpu:.0f} s ({cpu / n:.2f} s per "
          f"trial); on {cores} otherwise idle cores the {len(grid) * len(seeds)} trials "
          f"would take about {cpu / n * len(grid) * len(seeds) / cores / 60:.1f} min")
    summary = summarize(table)
    print(summary[["cell_name", "n", "mean", "ci_low", "ci_high", "collapse_rate"]]
          .to_string(index=False, float_format=lambda x: f"{x:.2f}"))
    return 0


def _sweep_memory() -> None:
    """The parent's traced peak memory over sweeps of 8 to 128 tiny trials."""
    tiny = Grid.product(ChaseConfig.headline(n_episodes=10, max_steps=5),
                        eta=[0.1, 0.2, 0.3, 0.4])
    print("\npeak memory traced in the parent process (tiny trials, 2 workers):")
    for n_seeds in (2, 8, 32):
        with tempfile.TemporaryDirectory() as tmp:
            tracemalloc.start()
            run_sweep(tiny, list(range(n_seeds)), store=os.path.join(tmp, "m"), workers=2,
                      eval_episodes=2, batch=1)
            _, peak = tracemalloc.get_traced_memory()
            tracemalloc.stop()
        print(f"  {len(tiny) * n_seeds:>4} trials: {peak / 2 ** 20:6.2f} MiB")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m chasebook.bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="tiny budget (CI smoke run)")
    parser.add_argument("--sweep", action="store_true",
                        help="benchmark sweeps (run_sweep) instead of the engine")
    parser.add_argument("--full", action="store_true",
                        help="with --sweep: the 28-cell reference grid, 10 seeds, 1000 "
                        "episodes")
    parser.add_argument("--store", default=None,
                        help="with --sweep --full: keep (and resume) the store here")
    parser.add_argument("--steps", type=int, default=None, help="steps per episode")
    parser.add_argument("--repeats", type=int, default=None, help="timed repeats (median)")
    args = parser.parse_args(argv)
    if (args.full or args.store) and not args.sweep:
        parser.error("--full and --store go with --sweep")
    if args.full and args.quick:
        parser.error("--full and --quick exclude each other")
    if args.sweep:
        return sweep_benchmark(args.quick, args.full, args.store)
    steps = args.steps or (4 if args.quick else 40)
    repeats = args.repeats or (1 if args.quick else 3)
    big = 10 if args.quick else 100
    # the paper's configuration; a step cap makes every episode the same length (untrained
    # chasers essentially never capture), two episodes so resets are included
    config = ChaseConfig.paper(max_steps=steps)
    episodes = 2
    per_step = unit_evaluations_per_step(config)
    mesh = Mesh.from_config(config)
    rows = []

    def add(name, trials, fn):
        fn()  # warm-up: compiled kernels load, caches fill
        wall, best, n_steps, peak = _measure(fn, repeats)
        trial_steps = n_steps
        rows.append({"method": name, "trials": trials, "trial_steps": trial_steps,
                     "wall_s": wall, "steps_per_s": trial_steps / wall,
                     "ns_per_unit": wall * 1e9 / (trial_steps * per_step),
                     "best_ns_per_unit": best * 1e9 / (trial_steps * per_step),
                     "peak_mib": peak / 2 ** 20})

    add("straightforward loop", 1, lambda: straightforward_trial(config, 0, episodes))
    for trials in (1, 10, big):
        add("batched engine", trials,
            lambda t=trials: int(sum(r.steps.sum() for r in
                                     train_batch(config, list(range(t)), n_episodes=episodes))))

    print(f"chasebook benchmark -- paper configuration, M = {config.n_units}, mesh "
          f"{mesh.points}x{mesh.points} ({mesh.candidates_per_level} candidates x "
          f"{len(mesh.radii)} levels), {per_step} unit evaluations per trial-step")
    print(f"{platform.machine()}, numpy {np.__version__}, search backend {search_backend()}, "
          f"step backend {step_backend()}, median of {repeats}, "
          f"{episodes} episodes x {steps} steps per trial\n")
    header = (f"{'method':<22}{'trials':>7}{'trial-steps/s':>15}{'ns/unit-eval':>14}"
              f"{'best':>8}{'peak MiB':>10}{'speed-up':>10}")
    print(header)
    print("-" * len(header))
    base = rows[0]["ns_per_unit"]
    for r in rows:
        print(f"{r['method']:<22}{r['trials']:>7}{r['steps_per_s']:>15.1f}"
              f"{r['ns_per_unit']:>14.2f}{r['best_ns_per_unit']:>8.2f}{r['peak_mib']:>10.1f}"
              f"{base / r['ns_per_unit']:>9.1f}x")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 10     # KiB on Linux
    print(f"\npeak resident memory of the process: {rss:.0f} MiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark of training speed: ``python -m chasebook.bench [--quick] [--steps N]``.

Prints, at the paper's configuration and the book's default mesh, for a straightforward
per-step, per-chaser loop (kept here as the baseline) and for the batched engine with 1, 10 and
100 trials: env steps per second (trial-steps), ns per unit evaluation (median and best of the
repeats; on a machine shared with other jobs the best is the steadier figure), peak traced
memory, and the engine's speed-up over the baseline measured in the same run; then the
process's peak resident memory.  It asserts nothing about time.

The backends are those of :func:`chasebook.backends.search_backend` and
:func:`chasebook.backends.step_backend` (``CHASEBOOK_SEARCH_BACKEND``,
``CHASEBOOK_STEP_BACKEND``).

A *unit evaluation* is one candidate action of a search against one Gaussian unit: every env
step, each of the two chasers searches its Q once for its move and once for max_a' Q(s', a'),
each search visiting ``Mesh.candidates`` points, so one trial-step is
``2 * 2 * candidates * M`` unit evaluations whatever the method actually computes.
"""

from __future__ import annotations

import argparse
import platform
import resource
import statistics
import time
import tracemalloc

import numpy as np

from chasebook.argmax import mesh_search
from chasebook.backends import search_backend, step_backend
from chasebook.chase import AGENTS, ChaseEnv
from chasebook.config import ChaseConfig
from chasebook.engine import train_batch
from chasebook.mesh import Mesh
from chasebook.qlearning import init_q_networks
from chasebook.ngnet import NGnet
from chasebook.training import trial_generators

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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m chasebook.bench", description=__doc__)
    parser.add_argument("--quick", action="store_true", help="tiny budget (CI smoke run)")
    parser.add_argument("--steps", type=int, default=None, help="steps per episode")
    parser.add_argument("--repeats", type=int, default=None, help="timed repeats (median)")
    args = parser.parse_args(argv)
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

"""The batched training engine: many independent trials advanced as one set of array operations.

Each trial keeps its own random streams (:func:`chasebook.learning.training.trial_generators`),
episode count, resets and annealed eta_t; trials whose current episode has ended are reset at once,
and trials that have run all their episodes are masked out.  Per step, the greedy search of all 2B
chasers is one call of the search kernel, the world of all trials one world step, and the
Q-learning update of all 2B networks one update -- the same kernels the one-trial path
:func:`chasebook.learning.training.train` calls with a single network, so the results are identical
bit for bit (tested).

There are two step loops, chosen by :func:`chasebook.base.backends.step_backend`:

* ``"numba"`` (:func:`_run_compiled`): the compiled kernels of :mod:`chasebook.kernels.world`
  (world step bitwise :func:`chasebook.task.chase.step_positions`), :mod:`chasebook.kernels.update`
  (the update that
  :func:`chasebook.learner.qlearning.q_learning_step` runs for QAgent) and the compiled search, on
  the packed state of the active trials, with buffers reused from step to step and the state
  repacked only when a trial runs out of episodes.  What is left in Python per step is each
  trial's draw from its generator (the stream contract of
  :func:`chasebook.task.chase.draw_step_randomness`, drawn into a buffer) and five kernel calls.
* ``"numpy"`` (:func:`_run_numpy`): the reference functions on gathered stacks, in the episode
  loop evaluation runs too (:func:`chasebook.learner.rollout.run_rollouts`, which holds the
  decision order), with the learning hooked in.  When B sees A's move
  (``decision_order='a_then_b'``, which the compiled loop does not implement) B's update
  waits as in :func:`chasebook.learning.training.train`.

:func:`train_batch` also spreads independent chunks of trials over worker processes; the
results do not depend on the number of workers.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from chasebook.base.backends import step_backend
from chasebook.base.checks import check_int, check_seeds, progress_bar
from chasebook.base.config import ChaseConfig, check_config, check_training_budget
from chasebook.learner.qlearning import greedy_actions, init_q_networks, q_learning_step
from chasebook.learner.rollout import run_rollouts
from chasebook.learning.training import TrainResult, snapshot_schedule, trial_generators
from chasebook.model.mesh import Mesh
from chasebook.task.chase import STEP_DRAWS_EXTRA, initial_positions, observations, step_positions

__all__ = ["train_batch", "train_many", "compiled_loop_supports"]

MAX_WORKERS = 1024
"""Most worker processes a training call accepts."""


def train_batch(config: ChaseConfig, seeds, *, n_episodes: int | None = None,
                progress: bool = False, workers: int = 1) -> list[TrainResult]:
    """Train one trial per seed, all at once; equal to ``[train(config, s) for s in seeds]``.

    Parameters
    ----------
    config : ChaseConfig
    seeds : sequence of int
    n_episodes : int, optional
        Defaults to ``config.n_episodes``.
    progress : bool
        A tqdm bar over all episodes of all trials.
    workers : int
        Processes to spread the trials over (chunks of consecutive seeds); 1 runs in this
        process.  Results are the same for any number.

    Returns
    -------
    list of TrainResult, in the order of ``seeds``
    """
    check_config(config)
    seeds = check_seeds(seeds)
    workers = check_int("workers", workers, 1, MAX_WORKERS,
                        reason="more processes than any machine has cores")
    n_episodes = config.n_episodes if n_episodes is None else n_episodes
    n_episodes = check_training_budget(config, n_episodes)
    workers = min(int(workers), len(seeds))
    if workers == 1:
        return _train_chunk(config, seeds, int(n_episodes), progress)
    chunks = [list(c) for c in np.array_split(np.array(seeds, dtype=object), workers)]
    return train_many([(config, chunk) for chunk in chunks], n_episodes=int(n_episodes),
                      workers=workers, progress=progress, flatten=True)


def train_many(jobs, *, n_episodes: int | None = None, workers: int | None = None,
               progress: bool = False, flatten: bool = False):
    """Run several ``(config, seeds)`` jobs (e.g. the two arms of an ablation) in parallel.

    Returns one list of results per job (or one flat list if ``flatten``).  ``workers`` defaults
    to the number of cores.
    """
    checked = []
    for k, job in enumerate(jobs):
        try:
            cfg, seeds = job
        except (TypeError, ValueError):
            raise ValueError(f"jobs[{k}] must be a pair (config, seeds), got {job!r}") from None
        check_config(cfg, f"jobs[{k}] config")
        if n_episodes is not None:
            check_training_budget(cfg, n_episodes)
        checked.append((cfg, check_seeds(seeds, f"jobs[{k}] seeds")))
    jobs = checked
    if not jobs:
        raise ValueError("jobs must not be empty")
    workers = ((os.cpu_count() or 1) if workers is None
               else check_int("workers", workers, 1, MAX_WORKERS,
                              reason="more processes than any machine has cores"))
    workers = min(len(jobs), workers)
    if workers <= 1:
        out = [_train_chunk(cfg, seeds, n_episodes or cfg.n_episodes, progress)
               for cfg, seeds in jobs]
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(_train_chunk, cfg, seeds, n_episodes or cfg.n_episodes, False)
                       for cfg, seeds in jobs]
            bar = progress_bar(len(futures), progress, "training jobs")
            out = []
            for fut in futures:
                out.append(fut.result())
                if bar is not None:
                    bar.update(1)
            if bar is not None:
                bar.close()
    if flatten:
        return [r for chunk in out for r in chunk]
    return out


class _Records:
    """Per-trial, per-episode records of a chunk and the bookkeeping at an episode's end
    (shared by both step loops)."""

    def __init__(self, config, b_total, n_episodes, centres, alphas, weights):
        self.config = config
        self.n_episodes = n_episodes
        self.schedule = snapshot_schedule(config, n_episodes)
        self.snap_index = {e: k for k, e in enumerate(self.schedule)}
        n_snaps = len(self.schedule)
        self.snap_c = np.zeros((b_total, n_snaps) + centres.shape[1:])
        self.snap_a = np.zeros((b_total, n_snaps) + alphas.shape[1:])
        self.snap_w = np.zeros((b_total, n_snaps) + weights.shape[1:])
        self.snap_c[:, 0], self.snap_a[:, 0], self.snap_w[:, 0] = centres, alphas, weights
        self.steps = np.zeros((b_total, n_episodes), dtype=int)
        self.captured = np.zeros((b_total, n_episodes), dtype=bool)
        self.etas = np.zeros((b_total, n_episodes))
        self.returns = np.zeros((b_total, n_episodes))
        self.mean_abs_td = np.zeros((b_total, n_episodes))
        self.floor_hits = np.zeros((b_total, n_episodes), dtype=int)
        self.episode = np.zeros(b_total, dtype=int)

    def end_episode(self, i, t, terminated, eta, ret, td_sum, hits, centres, alphas,
                    weights) -> int:
        """Record trial i's finished episode (t steps) and return its episode count; the
        networks (2, ...) are snapshotted if the schedule says so."""
        e = self.episode[i]
        self.steps[i, e] = t
        self.captured[i, e] = bool(terminated)
        self.etas[i, e] = eta
        self.returns[i, e] = ret
        self.mean_abs_td[i, e] = td_sum / (2 * t)
        self.floor_hits[i, e] = hits
        self.episode[i] = e = e + 1
        if e in self.snap_index:
            s = self.snap_index[e]
            self.snap_c[i, s], self.snap_a[i, s], self.snap_w[i, s] = centres, alphas, weights
        return int(e)

    def results(self, seeds, elapsed) -> list[TrainResult]:
        b_total = len(seeds)
        return [TrainResult(config=self.config, seed=int(s), steps=self.steps[i],
                            captured=self.captured[i], eta=self.etas[i],
                            returns=self.returns[i], mean_abs_td=self.mean_abs_td[i],
                            alpha_floor_hits=self.floor_hits[i],
                            snapshot_episodes=np.array(self.schedule, dtype=int),
                            snapshot_centres=self.snap_c[i], snapshot_alphas=self.snap_a[i],
                            snapshot_weights=self.snap_w[i], wall_time=elapsed / b_total)
                for i, s in enumerate(seeds)]


def _train_chunk(config: ChaseConfig, seeds: list[int], n_episodes: int,
                 progress: bool) -> list[TrainResult]:
    start = time.perf_counter()
    b_total = len(seeds)
    env_rngs, centres, alphas, weights = [], [], [], []
    for s in seeds:
        env_rng, init_rng = trial_generators(s)
        env_rngs.append(env_rng)
        c, a, w = init_q_networks(config, init_rng, 2)
        centres.append(c)
        alphas.append(a)
        weights.append(w)
    centres = np.stack(centres)            # (B, 2, M, 6)
    alphas = np.stack(alphas)              # (B, 2, M)
    weights = np.stack(weights)            # (B, 2, M, 1)
    rec = _Records(config, b_total, n_episodes, centres, alphas, weights)
    positions = np.stack([initial_positions(r, config) for r in env_rngs])   # (B, 3, 2)
    bar = progress_bar(b_total * n_episodes, progress, f"train {b_total} trials")
    run = _run_compiled if step_backend() == "numba" and compiled_loop_supports(config) \
        else _run_numpy
    run(config, rec, env_rngs, centres, alphas, weights, positions, bar)
    if bar is not None:
        bar.close()
    return rec.results(seeds, time.perf_counter() - start)


def compiled_loop_supports(config: ChaseConfig) -> bool:
    """Whether the compiled step loop runs ``config``: it implements the simultaneous decision
    order only; ``decision_order='a_then_b'`` runs the NumPy loop (the same results, slower)."""
    return config.decision_order == "simultaneous"


def _run_numpy(config, rec, env_rngs, centres, alphas, weights, positions, bar):
    """The step loop with the reference kernels: the episode loop of
    :func:`chasebook.learner.rollout.run_rollouts` (the one evaluation runs), with the world step
    :func:`step_positions` and the learning of :class:`_NumpyLearning` hooked in."""
    learning = _NumpyLearning(config, centres, alphas, weights)

    def end(rows, steps, terminated):
        again = np.zeros(rows.size, dtype=bool)
        for k, i in enumerate(rows):
            e = rec.end_episode(i, steps[k], terminated[k], learning.eta[i], learning.ret[i],
                                learning.td_sum[i], learning.hits[i], centres[i], alphas[i],
                                weights[i])
            learning.td_sum[i], learning.ret[i], learning.hits[i] = 0.0, 0.0, 0
            again[k] = e < rec.n_episodes
            if again[k]:
                learning.eta[i] = config.learning_rate(e)
        if bar is not None:
            bar.update(int(rows.size))
        return again

    run_rollouts(config, env_rngs, learning.decide, end, after_step=learning.learn,
                 positions=positions, step=step_positions)


class _NumpyLearning:
    """The learning of the NumPy loop on the networks of all trials (B, 2, ...), updated in
    place: each chaser's greedy decision, and its Q-learning update once its transition is
    complete.

    A transition is complete after the world step, except B's when it sees A's move
    (``decision_order='a_then_b'``) and the episode goes on: then it ends at the positions
    after A's next move, from which B decides next, and B's update waits until then -- as
    :func:`chasebook.learning.training.train` runs it (open choice 6)."""

    def __init__(self, config, centres, alphas, weights):
        b_total = centres.shape[0]
        self.config = config
        self.mesh = Mesh.from_config(config)
        self.nets = (centres, alphas, weights)
        self.b_waits = config.decision_order == "a_then_b"
        self.executed = config.update_action == "executed"
        self.eta = np.array([config.learning_rate(0)] * b_total)
        self.ret = np.zeros(b_total)
        self.td_sum = np.zeros(b_total)
        self.hits = np.zeros(b_total, dtype=int)
        self.waiting = np.zeros(b_total, dtype=bool)     # B's transition waits
        self.wait_state = np.zeros((b_total, 4))
        self.wait_action = np.zeros((b_total, 2))
        self.wait_reward = np.zeros(b_total)

    def gather(self, rows, chasers):
        """The networks of ``chasers`` in the trials ``rows``, stacked (b * len(chasers), ...)."""
        cell = np.ix_(rows, chasers)
        n = rows.size * len(chasers)
        return tuple(x[cell].reshape((n,) + x.shape[2:]) for x in self.nets)

    def decide(self, obs, rows, chasers):
        """The greedy actions (b, len(chasers), 2); B's waiting transition ends here first."""
        if 1 in chasers and self.waiting[rows].any():
            due = self.waiting[rows]
            wait = rows[due]
            self.update(wait, (1,), self.wait_state[wait], self.wait_action[wait],
                        self.wait_reward[wait], obs[due, 1], np.zeros(wait.size, dtype=bool))
        c, a, w = self.gather(rows, chasers)
        state = np.ascontiguousarray(obs[:, list(chasers)]).reshape(c.shape[0], -1)
        found = greedy_actions(state, c, a, w, self.mesh, self.config.input_scale)
        return found.actions.reshape(rows.size, len(chasers), 2)

    def learn(self, rows, roll, terminated, truncated):
        """The updates of the step's complete transitions (the hook of ``run_rollouts``)."""
        config, out = self.config, roll.outcome
        final = terminated if config.bootstrap_truncated else terminated | truncated
        trained = out.executed if self.executed else roll.actions      # (b, 2, 2)
        next_obs = observations(out.positions, config.world_size)
        self.ret[rows] += out.reward
        b_due = terminated | truncated if self.b_waits else np.ones(rows.size, dtype=bool)
        if b_due.all():
            self.update(rows, (0, 1), roll.states, trained, out.reward, next_obs, final)
        else:
            self.update(rows, (0,), roll.states[:, 0], trained[:, 0], out.reward,
                        next_obs[:, 0], final)
            self.update(rows[b_due], (1,), roll.states[b_due, 1], trained[b_due, 1],
                        out.reward[b_due], next_obs[b_due, 1], final[b_due])
        self.waiting[rows] = ~b_due
        wait = rows[~b_due]
        self.wait_state[wait] = roll.states[~b_due, 1]
        self.wait_action[wait] = trained[~b_due, 1]
        self.wait_reward[wait] = out.reward[~b_due]

    def update(self, rows, chasers, state, action, reward, next_state, final):
        """One Q-learning step of the networks ``chasers`` of the trials ``rows`` (their
        transitions (b, len(chasers), ...) or (b, ...) for one chaser), in place."""
        k = len(chasers)
        n = rows.size * k
        if not n:
            return
        net = self.gather(rows, chasers)
        state, action, next_state = (np.ascontiguousarray(x).reshape(n, -1)
                                     for x in (state, action, next_state))
        upd = q_learning_step(state, action, np.repeat(reward, k), next_state,
                              np.repeat(final, k), np.repeat(self.eta[rows], k), *net,
                              self.config, self.mesh)
        cell = np.ix_(rows, chasers)
        for x, updated in zip(self.nets, net):
            x[cell] = updated.reshape((rows.size, k) + x.shape[2:])
        abs_td = np.abs(upd.target - upd.q).reshape(rows.size, k)
        for j in range(k):                    # A's |TD| summed before B's, as train sums them
            self.td_sum[rows] += abs_td[:, j]
        self.hits[rows] += upd.floored.reshape(rows.size, k).sum(axis=1)


class _Compact:
    """State of the active trials for the compiled loop, packed in trial order: trial k owns
    networks 2k (A) and 2k + 1 (B).  Rebuilt only when a trial runs out of episodes."""

    def __init__(self, config, trials, positions, centres, alphas, weights, t, td, ret, hits,
                 eta, state, env_rngs, n_levels):
        b = len(trials)
        k = config.prey_candidates
        m = config.n_units
        self.b = b
        self.trials = trials
        self.pos = np.ascontiguousarray(positions)                     # (b, 3, 2)
        self.centres = np.ascontiguousarray(centres).reshape(2 * b, m, centres.shape[-1])
        self.alphas = np.ascontiguousarray(alphas).reshape(2 * b, m)
        self.weights = np.ascontiguousarray(weights).reshape(2 * b, m, 1)
        self.weights2 = self.weights.reshape(2 * b, m)                  # a view, for the search
        self.t, self.td, self.ret, self.hits, self.eta = t, td, ret, hits, eta
        self.state = np.ascontiguousarray(state)                        # (2b, 4) scaled obs
        self.next_state = np.empty_like(self.state)
        # per-step buffers, reused
        self.z = np.empty((b, 2))
        self.w = np.empty((b, STEP_DRAWS_EXTRA + 1 + 2 * k))     # each trial's step draws
        self.path = np.empty((n_levels + 1, 2 * b, 2))
        self.info = np.empty((2, 2 * b))
        self.actions = self.path[-1]                                     # (2b, 2) view
        self.path2 = np.empty((n_levels + 1, 2 * b, 2))
        self.info2 = np.empty((2, 2 * b))
        self.next_value = self.info2[0]
        self.moved = np.empty((b, 3, 2))
        self.executed = np.empty((2 * b, 2))             # the moves made (update_action)
        self.geo = np.empty((b, 11))                     # kernels.world.GEOMETRY_SIZE
        self.reward = np.empty(b)
        self.final = np.empty(b, dtype=bool)
        self.status = np.empty(b, dtype=np.int8)
        self.raw = np.empty((b, 3, 2))                   # draws of new start positions
        # each trial's draws per step into its row of w (the stream contract of
        # chase.draw_step_randomness: random(3 + 2K), the normal noise made from w[:, :2])
        self.draws = [(env_rngs[i].random, self.w[j]) for j, i in enumerate(trials)]

    def without(self, drop, config, env_rngs, n_levels) -> "_Compact":
        keep = np.ones(self.b, dtype=bool)
        keep[drop] = False
        keep2 = np.repeat(keep, 2)
        return _Compact(config, self.trials[keep], self.pos[keep],
                        self.centres[keep2], self.alphas[keep2], self.weights[keep2],
                        self.t[keep], self.td[keep], self.ret[keep], self.hits[keep],
                        self.eta[keep], self.state[keep2], env_rngs, n_levels)


def _run_compiled(config, rec, env_rngs, centres, alphas, weights, positions, bar):
    """The step loop with the compiled kernels (:mod:`chasebook.kernels.search`,
    :mod:`chasebook.kernels.world`, :mod:`chasebook.kernels.update`) on packed
    active-trial state (no gather/scatter per step; buffers reused).

    Per step: each trial's draws; the search for the actions; the moves' normal noise and the
    chasers' moves; capture, reward, prey, next observations; the search for max_a' Q(s', a');
    the update of all 2b networks.  Every kernel computes each trial and network by the same
    operations as the one-trial path (the world step bitwise as ``chase.step_positions``, the
    update and the searches as QAgent's), so the results are the same bit for bit.  A new episode
    draws its start positions from the trial's generator as
    :func:`chasebook.task.chase.initial_positions` does (``rng.random((3, 2))``) and one kernel
    call places all trials that restart.
    """
    # import cost: the compiled kernels, loaded only by the compiled run
    from chasebook.kernels import update as nupdate
    from chasebook.kernels import world as nworld
    from chasebook.kernels.search import kernel_mesh, search_into

    b_total = len(env_rngs)
    kmesh = kernel_mesh(Mesh.from_config(config))
    n_levels = kmesh.radii.shape[0]
    prm = nworld.params(config)
    update_prm = nupdate.params(config)
    scale = config.input_scale
    executed = config.update_action == "executed"
    n_episodes = rec.n_episodes
    state = (observations(positions, config.world_size) * scale).reshape(2 * b_total, -1)
    st = _Compact(config, np.arange(b_total), positions, centres, alphas, weights,
                  np.zeros(b_total, dtype=np.int64), np.zeros(b_total), np.zeros(b_total),
                  np.zeros(b_total, dtype=np.int64),
                  np.array([config.learning_rate(0)] * b_total), state, env_rngs, n_levels)
    while st.b:
        for uniform, w_row in st.draws:
            uniform(out=w_row)
        search_into(st.state, st.centres, st.alphas, st.weights2, kmesh, st.path, st.info)
        nworld.engine_move(st.pos, st.actions, st.w, prm, st.z, st.moved, st.geo, st.executed)
        n_ended = nworld.engine_finish(st.moved, st.geo, st.w, prm, st.pos, st.t, st.ret,
                                       st.reward, st.final, st.status, st.next_state)
        search_into(st.next_state, st.centres, st.alphas, st.weights2, kmesh, st.path2, st.info2)
        nupdate.engine_update(st.state, st.executed if executed else st.actions, st.reward,
                              st.next_value, st.final, st.eta, st.centres, st.alphas,
                              st.weights, update_prm, st.td, st.hits)
        st.state, st.next_state = st.next_state, st.state
        if not n_ended:
            continue
        done, resets = [], []
        for k in np.flatnonzero(st.status):
            i = st.trials[k]
            pair = slice(2 * k, 2 * k + 2)
            e = rec.end_episode(i, st.t[k], st.status[k] == 1, st.eta[k], st.ret[k], st.td[k],
                                st.hits[k], st.centres[pair], st.alphas[pair],
                                st.weights[pair])
            st.t[k], st.td[k], st.ret[k], st.hits[k] = 0, 0.0, 0.0, 0
            if e == n_episodes:
                done.append(k)
            else:
                st.eta[k] = config.learning_rate(e)
                env_rngs[i].random(out=st.raw[k])      # initial_positions' draw
                resets.append(k)
        if resets:
            nworld.reset_trials(np.array(resets), st.raw, prm, st.pos, st.state)
        if bar is not None:
            bar.update(int(n_ended))
        if done:
            st = st.without(done, config, env_rngs, n_levels)

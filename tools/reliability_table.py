"""The bad-input table: what chasebook does with hostile input at each of its boundaries.

    python tools/reliability_table.py [--flips all|N] [--timeout SECONDS]

Tries, per category, a fixed list of bad inputs and classifies each outcome:

* **clear error** -- the documented exception (``ValueError``, ``TypeError`` for a wrong type,
  ``OSError`` for the file system; exit status 2 or 1 and one line on stderr for the command
  line) with a message naming what is wrong;
* **silently accepted** -- no error although the input is bad.  A configuration value that is
  accepted counts as bad only if a 2-episode training with it then fails, gives non-finite
  records or hangs; an accepted value that trains is reported as a valid value, not a bad one;
* **unrelated exception** -- any other exception, or a message that does not name the input;
* **hang** -- no answer within ``--timeout`` seconds (training runs in a worker process).

Then flips every bit (``--flips all``, the default; or N evenly spaced bits) of a saved agents
file and a saved result file, one at a time, and counts the loads that raise ``ValueError``
(detected), return identical data, return different data (wrong) or raise anything else.

Prints the table in Markdown.  Everything is seeded: the same tree gives the same numbers.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import contextlib
import dataclasses
import io
import json
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

from chasebook import (ChaseConfig, ChaseEnv, QAgent, evaluate, load_agents, load_result,
                       save_agents, save_result, train, train_batch, train_many)
from chasebook.base.config import FIELD_RULES
from chasebook.cli import main as cli_main
from chasebook.learning.io import _write_document

TINY = ChaseConfig(max_steps=12, n_units=6, snapshot_every=1)
FIELDS = [f.name for f in dataclasses.fields(ChaseConfig)]


class Tally:
    """Counts of outcomes for one category, with the first few examples of each bad outcome."""

    def __init__(self, name: str):
        self.name = name
        self.counts = {"clear": 0, "silent": 0, "unrelated": 0, "hang": 0, "valid": 0}
        self.examples: dict[str, list[str]] = {k: [] for k in self.counts}

    def add(self, outcome: str, what: str) -> None:
        self.counts[outcome] += 1
        if len(self.examples[outcome]) < 5:
            self.examples[outcome].append(what)

    @property
    def tried(self) -> int:
        return sum(v for k, v in self.counts.items() if k != "valid")


def classify(call, what: str, names: tuple[str, ...], tally: Tally,
             expected=(ValueError, TypeError)) -> None:
    """Call ``call()``; a clear error is an ``expected`` exception naming one of ``names``."""
    try:
        call()
    except expected as exc:
        message = str(exc)
        if any(n in message for n in names):
            tally.add("clear", what)
        else:
            tally.add("unrelated", f"{what}: {type(exc).__name__}: {message[:80]}")
    except Exception as exc:  # noqa: BLE001 -- counting them is the point
        tally.add("unrelated", f"{what}: {type(exc).__name__}: {str(exc)[:80]}")
    else:
        tally.add("silent", what)


# ----------------------------------------------------------------------------- configuration
GENERIC_BAD = [float("nan"), float("inf"), -float("inf"), 1e300, -1e300, 10 ** 12, -1, 0,
               True, False, "1", 1j, [1.0], None, np.float64("nan"), np.bool_(True), object()]


def config_candidates(name: str) -> list:
    rule = FIELD_RULES[name]
    values = list(GENERIC_BAD)
    if rule.kind in ("real", "integer"):
        if rule.low is not None:
            values += [rule.low - abs(rule.low) * 1e-6 - 1e-12, rule.low / 10 if rule.low > 0
                       else rule.low - 1, -abs(rule.low) - 1]
        if rule.high is not None:
            values += [rule.high * (1 + 1e-6) + 1e-12, rule.high * 10, rule.high + 1]
        values += [1e-200, 1e200, 5e-324]
        if rule.kind == "integer":
            values += [2.0, 2.5, np.float64(3.0)]
    if rule.kind == "choice":
        values += ["", "Uniform", b"uniform"]
    return values


def _train_two_episodes(config: ChaseConfig) -> str:
    result = train(config, 0, n_episodes=2)
    finite = all(np.all(np.isfinite(getattr(result, n))) for n in
                 ("eta", "returns", "mean_abs_td", "snapshot_centres", "snapshot_alphas",
                  "snapshot_weights"))
    return "ok" if finite else "non-finite records"


class Worker:
    """A one-process pool for runs that might hang; replaced after a timeout."""

    def __init__(self, timeout: float):
        self.timeout = timeout
        self.pool = cf.ProcessPoolExecutor(max_workers=1)

    def run(self, fn, *args):
        future = self.pool.submit(fn, *args)
        try:
            return future.result(timeout=self.timeout)
        except cf.TimeoutError:
            for process in list(self.pool._processes.values()):
                process.kill()
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = cf.ProcessPoolExecutor(max_workers=1)
            return "hang"
        except Exception as exc:  # noqa: BLE001
            return f"{type(exc).__name__}: {exc}"

    def close(self):
        self.pool.shutdown()


def config_table(worker: Worker) -> tuple[Tally, dict]:
    tally = Tally("configuration (ChaseConfig)")
    for name in FIELDS:
        for value in config_candidates(name):
            what = f"{name}={value!r}"
            try:
                config = TINY.replace(**{name: value})
            except (ValueError, TypeError) as exc:
                if f"ChaseConfig.{name}" in str(exc) or name in str(exc):
                    tally.add("clear", what)
                else:
                    tally.add("unrelated", f"{what}: {exc}")
                continue
            except Exception as exc:  # noqa: BLE001
                tally.add("unrelated", f"{what}: {type(exc).__name__}: {exc}")
                continue
            outcome = worker.run(_train_two_episodes, config)
            if outcome == "ok":
                tally.add("valid", what)
            elif outcome == "hang":
                tally.add("hang", what)
            else:
                tally.add("silent", f"{what}: {outcome[:80]}")
    # numpy scalars where Python numbers are accepted
    scalars = {"accepted": 0, "tried": 0}
    for name in FIELDS:
        rule, default = FIELD_RULES[name], getattr(TINY, name)
        if rule.kind == "integer":
            values = [np.int64(default), np.int32(default), np.uint16(default)]
        elif rule.kind == "real" and default is not None:
            values = [np.float64(default), np.float32(default)]
            if float(default).is_integer():
                values.append(np.int64(int(default)))
        elif rule.kind == "bool":
            values = [np.bool_(default)]
        else:
            continue
        for value in values:
            scalars["tried"] += 1
            try:
                TINY.replace(**{name: value})
                scalars["accepted"] += 1
            except (ValueError, TypeError):
                pass
    return tally, scalars


def api_table(worker: Worker) -> Tally:
    """The counts and seeds given to the training and evaluation functions."""
    tally = Tally("arguments of train, train_batch, train_many, evaluate")
    agents = train(TINY, 0, n_episodes=1).agents()
    bad_counts = [0, -1, True, 2.5, "3", None, float("nan"), 10 ** 12, np.float64(2.0)]
    bad_seeds = [-1, True, 2.5, "3", None, float("nan"), 1j]
    cases = []
    for n in bad_counts:
        if n is None:
            continue                                          # None means the config's own
        cases += [(f"train(n_episodes={n!r})", lambda n=n: train(TINY, 0, n_episodes=n),
                   ("n_episodes",)),
                  (f"train_batch(n_episodes={n!r})",
                   lambda n=n: train_batch(TINY, [0], n_episodes=n), ("n_episodes",)),
                  (f"train_many(n_episodes={n!r})",
                   lambda n=n: train_many([(TINY, [0])], n_episodes=n, workers=1),
                   ("n_episodes",)),
                  (f"evaluate(episodes={n!r})", lambda n=n: evaluate(agents, n, 0),
                   ("episodes",)),
                  (f"train_batch(workers={n!r})",
                   lambda n=n: train_batch(TINY, [0], n_episodes=1, workers=n), ("workers",))]
    for s in bad_seeds:
        cases += [(f"train(seed={s!r})", lambda s=s: train(TINY, s, n_episodes=1), ("seed",)),
                  (f"train_batch(seeds=[{s!r}])", lambda s=s: train_batch(TINY, [s], n_episodes=1),
                   ("seed",)),
                  (f"train_many(seeds=[{s!r}])",
                   lambda s=s: train_many([(TINY, [s])], n_episodes=1, workers=1), ("seed",)),
                  (f"evaluate(seed={s!r})", lambda s=s: evaluate(agents, 2, s), ("seed",))]
    cases += [("train(config=dict)", lambda: train(TINY.to_dict(), 0, n_episodes=1), ("config",)),
              ("train_batch(seeds=[])", lambda: train_batch(TINY, [], n_episodes=1), ("seeds",)),
              ("train_batch(seeds='01')", lambda: train_batch(TINY, "01", n_episodes=1),
               ("seeds",)),
              ("train_many(jobs=[TINY])", lambda: train_many([TINY], workers=1), ("jobs",)),
              ("train_many(jobs=[])", lambda: train_many([], workers=1), ("jobs",)),
              ("evaluate(one agent)", lambda: evaluate(agents[:1], 2, 0), ("agents",)),
              ("evaluate(config=dict)", lambda: evaluate(agents, 2, 0, TINY.to_dict()),
               ("config",)),
              ("evaluate(agents=(1, 2))", lambda: evaluate((1, 2), 2, 0), ("agent",)),
              ("train(n_episodes=10**7, snapshot_every=1)",
               lambda: train(TINY, 0, n_episodes=10 ** 7), ("snapshot",))]
    for what, call, names in cases:
        classify(call, what, names, tally)
    return tally


# ----------------------------------------------------------------------------- environment
def env_table() -> Tally:
    tally = Tally("environment (ChaseEnv)")
    bad_moves = ["ab", b"ab", ["a", "b"], np.array(["1", "0"]), [True, 0.1],
                 np.array([True, False]), [1j, 0.0], np.array([1 + 0j, 0.0]), None, [None, 0.0],
                 [[0.1], [0.2, 0.3]], [0.1], [0.1, 0.2, 0.3], np.zeros((2, 1)), [np.nan, 0.0],
                 [np.inf, 0.0], [0.9, 0.9], object(), {}, np.array([0.1, "x"], dtype=object),
                 [np.bool_(True), 0.0], [0.1, np.complex128(0.2)], [[0.1, 0.2]], 0.5, []]
    for move in bad_moves:
        for agent in ("chaser_A", "chaser_B"):
            def step(move=move, agent=agent):
                env = ChaseEnv(TINY, seed=0)
                env.reset()
                other = "chaser_B" if agent == "chaser_A" else "chaser_A"
                env.step({agent: move, other: np.zeros(2)})
            classify(step, f"step {agent}={move!r:.40}", (agent,), tally)
    for actions in ([np.zeros(2), np.zeros(2)], None, "chaser_A", {"chaser_A": np.zeros(2)},
                    {"chaser_A": np.zeros(2), "chaser_B": np.zeros(2), "prey": np.zeros(2)},
                    np.zeros((2, 2))):
        def step(actions=actions):
            env = ChaseEnv(TINY, seed=0)
            env.reset()
            env.step(actions)
        classify(step, f"step({actions!r:.40})", ("actions",), tally)
    good = np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])
    bad_positions = ["abc", good.astype(str), good.astype(complex), good > 1, good.tolist()[:2],
                     np.zeros((3, 3)), np.full((3, 2), np.nan), np.full((3, 2), np.inf), None,
                     [[1.0, 1.0], [2.0, "2"], [3.0, 3.0]], [[1.0, 1.0], [2.0, True], [3.0, 3.0]],
                     [[1.0, 1.0], [2.0], [3.0, 3.0]], 1.0]
    for positions in bad_positions:
        def reset(positions=positions):
            ChaseEnv(TINY, seed=0).reset(options={"positions": positions})
        classify(reset, f"reset positions={positions!r:.40}", ("positions",), tally)
    for options in ([], "positions", 5, [("positions", good)], {"position": good},
                    {"positions": good, "seed": 1}):
        classify(lambda options=options: ChaseEnv(TINY, seed=0).reset(options=options),
                 f"reset options={options!r:.40}", ("option",), tally)
    for seed in (True, -1, "a", 1.5, 1j, [1, 2], np.bool_(False)):
        classify(lambda seed=seed: ChaseEnv(TINY, seed=0).reset(seed=seed),
                 f"reset seed={seed!r}", ("seed",), tally)
        classify(lambda seed=seed: ChaseEnv(TINY, seed=seed), f"ChaseEnv(seed={seed!r})",
                 ("seed",), tally)
    for config in (TINY.to_dict(), "paper", 7.0):
        classify(lambda config=config: ChaseEnv(config), f"ChaseEnv(config={config!r:.30})",
                 ("config",), tally)

    try:
        from chasebook.envs.pettingzoo_env import ChaseParallelEnv
    except ImportError:                             # the optional pettingzoo extra
        ChaseParallelEnv = None
    if ChaseParallelEnv is not None:
        for options in ([], "positions", 5, [("positions", good)]):
            classify(lambda options=options: ChaseParallelEnv(TINY).reset(options=options),
                     f"PettingZoo reset options={options!r:.40}", ("option",), tally)

    def step_before_reset():
        ChaseEnv(TINY, seed=0).step({"chaser_A": np.zeros(2), "chaser_B": np.zeros(2)})
    classify(step_before_reset, "step before reset", ("reset",), tally, expected=(RuntimeError,))
    return tally


# ----------------------------------------------------------------------------------- files
def _saved_files(folder: Path):
    result = train(TINY, 3, n_episodes=3)
    agents_path = save_agents(folder / "agents.npz", result.agents(), TINY, seed=3)
    result_path = save_result(folder / "result.npz", result)
    return result, agents_path, result_path


def _read_raw(path: Path) -> tuple[dict, dict]:
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    return arrays, json.loads(arrays.pop("__meta__").tobytes())


def file_table(folder: Path) -> Tally:
    tally = Tally("files (load_agents, load_result, save_*)")
    result, agents_path, result_path = _saved_files(folder)
    a_arrays, a_meta = _read_raw(agents_path)
    r_arrays, r_meta = _read_raw(result_path)
    loaders = {"agents": load_agents, "result": load_result}
    cases: list[tuple[str, str, object]] = []       # (what, loader, writer(path))

    def raw(data: bytes):
        return lambda p: p.write_bytes(data)

    rng = np.random.default_rng(0)
    for kind in loaders:
        good = (agents_path if kind == "agents" else result_path).read_bytes()
        cases += [(f"{kind}: empty file", kind, raw(b"")),
                  (f"{kind}: random bytes", kind, raw(rng.integers(0, 256, 3000, np.uint8)
                                                      .tobytes())),
                  (f"{kind}: text", kind, raw(b"hello, world\n")),
                  (f"{kind}: PK header only", kind, raw(b"PK\x03\x04" + b"\0" * 40))]
        for frac in np.linspace(0.02, 0.98, 12):
            cases.append((f"{kind}: truncated to {frac:.2f}", kind, raw(good[:int(frac *
                                                                            len(good))])))
        cases.append((f"{kind}: trailing garbage", kind, raw(good + b"\0garbage")))

    def plain_npy(p):
        with open(p, "wb") as fh:
            np.save(fh, np.zeros(3))

    def savez_plain(p):
        with open(p, "wb") as fh:
            np.savez(fh, x=np.zeros(3))

    def savez_with_meta(arrays, meta):
        def write(p):
            payload = dict(arrays)
            payload["__meta__"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
            with open(p, "wb") as fh:
                np.savez(fh, **payload)
        return write

    def raw_meta_member(p):
        with zipfile.ZipFile(p, "w") as z:
            z.writestr("__meta__", json.dumps(a_meta))
            z.writestr("A_centres.npy", b"\x93NUMPY")

    for kind, (arrays, meta) in (("agents", (a_arrays, a_meta)), ("result", (r_arrays, r_meta))):
        cases += [(f"{kind}: plain .npy", kind, plain_npy),
                  (f"{kind}: np.savez without metadata", kind, savez_plain),
                  (f"{kind}: np.savez copy (no checksum)", kind, savez_with_meta(arrays, meta)),
                  (f"{kind}: format 1 file", kind,
                   savez_with_meta(arrays, {**meta, "format": 1})),
                  (f"{kind}: zip with a raw __meta__", kind, raw_meta_member)]

    def forged(arrays, meta):
        return lambda p: _write_document(p, arrays, meta)

    m = TINY.n_units
    agent_edits = {
        "NaN weights": {"A_weights": np.full((m, 1), np.nan)},
        "inf centres": {"B_centres": np.full((m, 6), np.inf)},
        "negative alphas": {"A_alphas": -np.ones(m)},
        "zero alphas": {"A_alphas": np.zeros(m)},
        "complex centres": {"A_centres": a_arrays["A_centres"].astype(complex)},
        "string centres": {"A_centres": a_arrays["A_centres"].astype(str)},
        "bool centres": {"A_centres": a_arrays["A_centres"] > 0},
        "int centres": {"A_centres": a_arrays["A_centres"].astype(np.int64)},
        "float32 weights": {"A_weights": a_arrays["A_weights"].astype(np.float32)},
        "centres of 5 columns": {"A_centres": np.zeros((m, 5))},
        "one unit too many": {"B_alphas": np.ones(m + 1)},
        "an extra array": {"C_weights": np.zeros((m, 1))},
    }
    for what, edit in agent_edits.items():
        cases.append((f"agents: {what}", "agents", forged({**a_arrays, **edit}, a_meta)))
    missing = dict(a_arrays)
    del missing["B_weights"]
    cases.append(("agents: missing array", "agents", forged(missing, a_meta)))
    config = a_meta["config"]
    meta_edits = {
        "config missing a field": {"config": {k: v for k, v in config.items() if k != "rho"}},
        "config with eta = 5": {"config": {**config, "eta": 5.0}},
        "config with an unknown field": {"config": {**config, "bogus": 1}},
        "config not a dict": {"config": [1, 2]},
        "config n_units changed": {"config": {**config, "n_units": m + 1}},
        "no config": None,
        "seed -1": {"seed": -1}, "seed 1.5": {"seed": 1.5}, "seed 'x'": {"seed": "x"},
        "seed true": {"seed": True}, "extra a list": {"extra": [1]},
        "kind train_result": {"kind": "train_result"}, "format 3": {"format": 3},
    }
    for what, edit in meta_edits.items():
        meta = ({k: v for k, v in a_meta.items() if k != "config"} if edit is None
                else {**a_meta, **edit})
        cases.append((f"agents: metadata {what}", "agents", forged(a_arrays, meta)))
    cases.append(("agents: metadata a JSON list", "agents", forged(a_arrays, [a_meta])))
    n = r_arrays["steps"].shape[0]
    result_edits = {
        "NaN returns": {"returns": np.full(n, np.nan)},
        "steps above the cap": {"steps": np.full(n, TINY.max_steps + 1)},
        "zero steps": {"steps": np.zeros(n, dtype=np.int64)},
        "float steps": {"steps": r_arrays["steps"].astype(float)},
        "int captured": {"captured": r_arrays["captured"].astype(np.int64)},
        "short eta": {"eta": r_arrays["eta"][:-1]},
        "negative eta": {"eta": -r_arrays["eta"]},
        "eta above config.eta": {"eta": r_arrays["eta"] * 2},
        "negative mean_abs_td": {"mean_abs_td": -np.ones(n)},
        "negative alpha_floor_hits": {"alpha_floor_hits": -np.ones(n, dtype=np.int64)},
        "wrong snapshot_episodes": {"snapshot_episodes": r_arrays["snapshot_episodes"] + 1},
        "negative snapshot alphas": {"snapshot_alphas": -r_arrays["snapshot_alphas"]},
        "NaN snapshot weights": {"snapshot_weights": r_arrays["snapshot_weights"] * np.nan},
        "snapshot centres of 2 agents x 5": {"snapshot_centres":
                                             r_arrays["snapshot_centres"][..., :5]},
        "uncaptured short episode": {"captured": np.zeros(n, bool),
                                     "steps": np.ones(n, dtype=np.int64)},
        "returns beyond steps x reward": {"returns": np.full(n, 1e9)},
    }
    for what, edit in result_edits.items():
        cases.append((f"result: {what}", "result", forged({**r_arrays, **edit}, r_meta)))
    for what, meta in (("no seed", {k: v for k, v in r_meta.items() if k != "seed"}),
                       ("seed null", {**r_meta, "seed": None}),
                       ("seed true", {**r_meta, "seed": True}),
                       ("config missing a field", {**r_meta, "config": {
                           k: v for k, v in r_meta["config"].items() if k != "beta"}})):
        cases.append((f"result: metadata {what}", "result", forged(r_arrays, meta)))
    cases.append(("result: an agents file", "result", raw(agents_path.read_bytes())))
    cases.append(("agents: a result file", "agents", raw(result_path.read_bytes())))

    target = folder / "case.npz"
    for what, kind, write in cases:
        if target.is_dir():
            target.rmdir()
        write(target)
        classify(lambda kind=kind: loaders[kind](target), what, (str(target),), tally,
                 expected=(ValueError,))
    classify(lambda: load_agents(folder / "missing.npz"), "agents: missing path",
             ("missing.npz",), tally, expected=(ValueError, OSError))
    classify(lambda: load_agents(folder), "agents: a directory", (str(folder),), tally,
             expected=(ValueError, OSError))

    # saving
    agents = result.agents()
    other = QAgent(TINY.replace(n_units=m + 1), rng=np.random.default_rng(0))
    nan_agent = agents[0].copy()
    nan_agent.net.weights[:] = np.nan
    save_cases = [
        ("save_agents: one agent", lambda: save_agents(folder / "s.npz", agents[:1], TINY),
         ("two agents",)),
        ("save_agents: agents of another config",
         lambda: save_agents(folder / "s.npz", (other, agents[1]), TINY), ("configuration",)),
        ("save_agents: config differs in rho",
         lambda: save_agents(folder / "s.npz", agents, TINY.replace(rho=0.5)), ("rho",)),
        ("save_agents: NaN weights",
         lambda: save_agents(folder / "s.npz", (nan_agent, agents[1]), TINY), ("finite",)),
        ("save_agents: not QAgents", lambda: save_agents(folder / "s.npz", (1, 2), TINY),
         ("QAgent",)),
        ("save_agents: config a dict",
         lambda: save_agents(folder / "s.npz", agents, TINY.to_dict()), ("config",)),
        ("save_agents: seed -1", lambda: save_agents(folder / "s.npz", agents, TINY, seed=-1),
         ("seed",)),
        ("save_agents: extra not JSON",
         lambda: save_agents(folder / "s.npz", agents, TINY, extra={"x": object()}),
         ("extra",)),
        ("save_result: not a result", lambda: save_result(folder / "s.npz", agents),
         ("TrainResult",)),
        ("save_result: NaN returns",
         lambda: save_result(folder / "s.npz", dataclasses.replace(
             result, returns=result.returns * np.nan)), ("returns",)),
    ]
    for what, call, names in save_cases:
        classify(call, what, names, tally)
    (folder / "a_dir.npz").mkdir()
    (folder / "a_file").write_text("x")
    for what, path in (("save onto a directory", folder / "a_dir.npz"),
                       ("save under a file", folder / "a_file" / "s.npz")):
        classify(lambda path=path: save_agents(path, agents, TINY), f"save_agents: {what}",
                 ("directory", str(path.parent), str(path)), tally, expected=(OSError,))
    leftovers = [p.name for p in folder.rglob("*.tmp")]
    if leftovers:
        tally.add("unrelated", f"temporary files left behind: {leftovers}")
    return tally


def flip_counts(path: Path, loader, reference, same, limit: int | None) -> dict:
    raw = path.read_bytes()
    bits = len(raw) * 8
    chosen = range(bits) if limit is None else np.linspace(0, bits - 1, limit).astype(int)
    target = path.with_name("flipped_" + path.name)
    counts = {"bits": bits, "tried": 0, "detected": 0, "identical": 0, "wrong": 0,
              "unrelated": 0}
    for bit in chosen:
        damaged = bytearray(raw)
        damaged[bit // 8] ^= 1 << (bit % 8)
        target.write_bytes(bytes(damaged))
        counts["tried"] += 1
        try:
            loaded = loader(target)
        except ValueError:
            counts["detected"] += 1
            continue
        except Exception:  # noqa: BLE001
            counts["unrelated"] += 1
            continue
        counts["identical" if same(loaded, reference) else "wrong"] += 1
    return counts


def _same_result(loaded, original) -> bool:
    names = [f.name for f in dataclasses.fields(original)
             if f.name not in ("config", "seed", "wall_time")]
    return (loaded.config == original.config and loaded.seed == original.seed
            and all(np.array_equal(getattr(loaded, n), getattr(original, n))
                    and getattr(loaded, n).dtype == getattr(original, n).dtype for n in names))


def _same_agents(loaded, original) -> bool:
    agents, meta = loaded
    return (meta["config"] == original.config and meta["seed"] == original.seed
            and meta["extra"] == {}
            and all(np.array_equal(getattr(a.net, k), getattr(b.net, k))
                    for a, b in zip(agents, original.agents())
                    for k in ("centres", "alphas", "weights")))


# ------------------------------------------------------------------------------ command line
def cli_table(folder: Path) -> Tally:
    tally = Tally("command line (chasebook ...)")
    (folder / "a_file").write_text("x")
    (folder / "a_dir").mkdir(exist_ok=True)
    (folder / "bad.npz").write_bytes(b"PK\x03\x04 broken")
    result = train(TINY, 0, n_episodes=1)
    save_result(folder / "result.npz", result)
    cases = [[], ["bogus"], ["--bogus"], ["train", "--frobnicate"],
             ["train", "--trials", "0"], ["train", "--trials", "-2"], ["train", "--trials", "x"],
             ["train", "--trials", "1.5"], ["train", "--trials", "1e3"], ["train", "--trials", ""],
             ["train", "--trials", "٣"], ["train", "--trials", "1_0"], ["train", "--trials"],
             ["train", "--episodes", "0"], ["train", "--episodes", "99999999999"],
             ["train", "--workers", "0"], ["train", "--seed", "-1"], ["train", "--seed", "x"],
             ["train", "--config", "nope"], ["train", "--batch", "0"],
             ["train", "--out", "a_file"], ["train", "--out", "a_file/sub"],
             ["train", "--out", "bad.npz/x/y"], ["train", "--out", "/proc/version/x"],
             ["train", "--out", "/proc/no_such_dir"],
             ["reproduce", "--trials", "0"], ["reproduce", "--episodes", "x"],
             ["reproduce", "--eval-episodes", "0"], ["reproduce", "--eval-seed", "-3"],
             ["reproduce", "--workers", "-1"], ["reproduce", "--out", "a_file"],
             ["reproduce", "--out", "a_file/deeper/still"],
             ["evaluate"], ["evaluate", "missing.npz"], ["evaluate", "a_dir"],
             ["evaluate", "a_file"], ["evaluate", "bad.npz"], ["evaluate", "result.npz"],
             ["evaluate", "/proc/self/mem"], ["evaluate", "bad.npz", "--episodes", "0"],
             ["evaluate", "bad.npz", "--seed", "-1"], ["evaluate", "bad.npz", "--episodes",
                                                        "10000001"]]
    with contextlib.chdir(folder):
        for argv in cases:
            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                try:
                    code = cli_main(argv)
                except SystemExit as exc:
                    code = exc.code
                except Exception as exc:  # noqa: BLE001
                    tally.add("unrelated", f"{argv}: {type(exc).__name__}: {exc}")
                    continue
            text = err.getvalue()
            lines = text.strip().splitlines()
            what = " ".join(argv) or "(no arguments)"
            if code == 0:
                tally.add("silent", what)
            elif "Traceback" in text or len(lines) != 1 or "error:" not in lines[0]:
                tally.add("unrelated", f"{what}: exit {code}, {len(lines)} lines")
            elif code in (1, 2):
                tally.add("clear", what)
            else:
                tally.add("unrelated", f"{what}: exit {code}")
    return tally


# ------------------------------------------------------------------------------------- main
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flips", default="all",
                        help="'all' bits of each saved file, or a number of evenly spaced bits "
                             "(default: all)")
    parser.add_argument("--timeout", type=float, default=60.0,
                        help="seconds before a training run counts as a hang (default: 60)")
    args = parser.parse_args(argv)
    limit = None if args.flips == "all" else int(args.flips)
    start = time.perf_counter()
    worker = Worker(args.timeout)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            for sub in ("files", "cli", "flips"):
                (tmp / sub).mkdir()
            config_tally, scalars = config_table(worker)
            tallies = [config_tally, api_table(worker), env_table(), file_table(tmp / "files"),
                       cli_table(tmp / "cli")]
            result, agents_path, result_path = _saved_files(tmp / "flips")
            flips = {"agents file": flip_counts(agents_path, load_agents, result, _same_agents,
                                                limit),
                     "result file": flip_counts(result_path, load_result, result, _same_result,
                                                limit)}
    finally:
        worker.close()
    print("| category | bad inputs tried | clear errors | silently accepted | "
          "unrelated exceptions | hangs |")
    print("|---|---:|---:|---:|---:|---:|")
    for t in tallies:
        c = t.counts
        print(f"| {t.name} | {t.tried} | {c['clear']} | {c['silent']} | {c['unrelated']} | "
              f"{c['hang']} |")
    print()
    print(f"Configuration values accepted that train normally (not counted as bad): "
          f"{config_tally.counts['valid']}; numpy scalars accepted where Python numbers are: "
          f"{scalars['accepted']} of {scalars['tried']}.")
    print()
    print("| single-bit flips | bits in file | flipped | detected (ValueError) | "
          "identical load | wrong data | other exception |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, c in flips.items():
        print(f"| {name} | {c['bits']} | {c['tried']} | {c['detected']} | {c['identical']} | "
              f"{c['wrong']} | {c['unrelated']} |")
    bad = [(t.name, k, t.examples[k]) for t in tallies for k in ("silent", "unrelated", "hang")
           if t.counts[k]]
    for name, kind, examples in bad:
        print(f"\n{name} -- {kind}: " + "; ".join(examples))
    print(f"\n({time.perf_counter() - start:.0f} s)")
    wrong = any(c["wrong"] or c["unrelated"] for c in flips.values())
    return 1 if bad or wrong else 0


if __name__ == "__main__":
    sys.exit(main())

"""``chasebook verify``: regenerate a sample of the committed trials here and compare them byte
for byte.

Every committed artefact under ``chasebook/data/`` is written by one documented command
(:data:`chasebook.study.annealing.TABLES`, :data:`~chasebook.study.annealing.CURVES`,
:data:`~chasebook.study.annealing.AGENTS`), and the package promises that the same seed and
configuration give the same bytes on any machine.  This module takes that promise at its word
on a few trials: each is run again from scratch, here, and its bytes are compared with the
committed ones.

A *check* is one trial:

* of a table: the one-cell, one-seed sweep of the trial's cell (the cell of the table's
  ``chasebook sweep`` command, at the trial's index), run into a temporary store with
  :func:`chasebook.study.sweep.run_sweep`; its line of ``trials.csv`` must equal the committed line
  (without the leading ``cell`` index, which counts the cells of the whole grid), and, where
  the table has committed learning curves, its row of the curves file too;
* of the committed agents: seed ``S`` trained again as ``chasebook train`` does it, saved, and
  the ``.npz`` bytes compared.

Which trials (:func:`plan`): by default :data:`DEFAULT_SAMPLE` -- a trial of the headline cell
of the annealing map (constant step), one annealed with the paper's gamma, one at the large step
eta_0 = 0.5 where annealing matters, one of a sensitivity table and one agents file -- each the
*cheapest* of its cell: the fewest training steps in the committed learning curves (tables
without curves and the agents take the cost of the same seed in the headline cell of the map,
whose configuration they share).  Every choice follows that rule, none is a stored number, so
the sample stays cheap and telling whatever the tables hold.
"""

from __future__ import annotations

import csv
import io as _stdio
import os
import shlex
import tempfile
import time
import zipfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from chasebook.base.checks import check_int
from chasebook.base.config import ChaseConfig
from chasebook.base.provenance import (file_sha256, machine_record, provenance_path,
                                       read_provenance, summary_line)
from chasebook.learning.engine import train_batch
from chasebook.learning.io import save_agents
from chasebook.study import annealing as study
from chasebook.study.sweep import TABLE_WINDOW, Grid, parse_axis, run_sweep

__all__ = ["Check", "Outcome", "DEFAULT_SAMPLE", "plan", "run_check", "verify", "run_verify",
           "committed_records", "table_command", "compare_lines", "compare_npz"]

DEFAULT_SAMPLE = ("annealing_map:eta=HEADLINE,gamma=1",
                  "annealing_map:eta=HEADLINE,gamma=0.996",
                  "annealing_map:eta=0.5,gamma=0.996",
                  "sensitivity_update_action",
                  "headline_agents")
"""The default checks, one trial each (``HEADLINE`` is the headline configuration's eta_0):
the headline cell of the map (constant step, gamma = 1), the same eta_0 annealed with the
paper's gamma = 0.996, the large step eta_0 = 0.5 annealed, the sensitivity table of the
executed-action update, and one headline agents file (a seed other than the headline cell's
check, whose trial it would repeat)."""


@dataclass(frozen=True)
class Check:
    """One committed trial to regenerate: ``kind`` is ``"table"`` or ``"agents"``; ``name``
    the table (``annealing_map``) or agents set (``headline_agents``); ``cell`` the trial's
    cell in the table's grid (None for agents); ``row`` its line index in the table (0 for
    the first trial; None for agents); ``label`` what it is, for people; ``cost`` the
    training steps it takes by the committed curves (None where unknown), or
    ``cost_estimated``: those of the same seed in the headline cell of the map."""

    kind: str
    name: str
    seed: int
    cell: int | None = None
    row: int | None = None
    label: str = ""
    cost: float | None = None
    cost_estimated: bool = False


@dataclass(frozen=True)
class Outcome:
    """The result of one :class:`Check`: ``equal``, the first difference (``detail``, empty
    when equal) and the seconds taken."""

    check: Check
    equal: bool
    detail: str
    seconds: float


# ---------------------------------------------------------------------------- commands
def _config(name: str):
    if name not in ("headline", "paper"):
        raise ValueError(f"unknown --config {name!r} in a committed command")
    return ChaseConfig.headline() if name == "headline" else ChaseConfig.paper()


def table_command(name: str) -> dict[str, Any]:
    """The grid and evaluation of a committed table, read from its ``chasebook sweep``
    command (:data:`chasebook.study.annealing.TABLES`): ``{"grid", "eval_episodes",
    "eval_seed"}``."""
    if name not in study.TABLES:
        raise ValueError(f"no committed table {name!r}; there are {sorted(study.TABLES)}")
    words = shlex.split(study.TABLES[name])
    if words[:2] != ["chasebook", "sweep"]:
        raise ValueError(f"the command of {name} is not a chasebook sweep: "
                         f"{study.TABLES[name]}")
    config, axes, episodes = "headline", {}, None
    evaluation = {"eval_episodes": 200, "eval_seed": 2002}
    words = iter(words[2:])
    for word in words:
        value = next(words, None)
        if value is None:
            raise ValueError(f"the command of {name} ends with {word} and no value")
        if word == "--config":
            config = value
        elif word == "--set":
            field, values = parse_axis(value)
            axes[field] = values
        elif word == "--episodes":
            episodes = int(value)
        elif word in ("--eval-episodes", "--eval-seed"):
            evaluation[word[2:].replace("-", "_")] = int(value)
        elif word not in ("--seeds", "--out", "--workers", "--batch"):
            raise ValueError(f"the command of {name} has an option verify does not know: "
                             f"{word}")
    base = _config(config)
    if episodes is not None:
        base = base.replace(n_episodes=episodes)
    return {"grid": Grid.product(base, axes), **evaluation}


def _agents_command(name: str) -> dict[str, Any]:
    """The configuration of a committed agents set, from its ``chasebook train`` command."""
    if name not in study.AGENTS:
        raise ValueError(f"no committed agents {name!r}; there are {sorted(study.AGENTS)}")
    words = shlex.split(study.AGENTS[name])
    if words[:2] != ["chasebook", "train"]:
        raise ValueError(f"the command of {name} is not a chasebook train: "
                         f"{study.AGENTS[name]}")
    options = dict(zip(words[2::2], words[3::2]))
    config = _config(options.get("--config", "headline"))
    if "--episodes" in options:
        config = config.replace(n_episodes=int(options["--episodes"]))
    return {"config": config, "prefix": f"{options.get('--config', 'headline')}_agents"}


# ------------------------------------------------------------------------------ sampling
def _read_table(data_dir: Path, name: str):
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    path = data_dir / f"{name}.csv"
    if not path.is_file():
        raise ValueError(f"--data-dir {data_dir}: no committed table {path.name}")
    return pd.read_csv(path)


def _costs(data_dir: Path, name: str) -> dict[tuple[int, int], float]:
    """(cell, seed) -> training steps, from the committed curves of table ``name`` ({} if it
    has none)."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    path = data_dir / f"{name}_curves.csv"
    if not path.is_file():
        return {}
    curves = pd.read_csv(path)
    windows = [c for c in curves.columns if c.startswith("w")]
    # windows of 10 episodes (chasebook.study.sweep.TABLE_WINDOW): steps = 10 x the window means
    steps = curves[windows].to_numpy(dtype=float).sum(axis=1) * 10
    return {(int(c), int(s)): float(v) for c, s, v in zip(curves["cell"], curves["seed"], steps)}


def _headline_costs(data_dir: Path) -> dict[int, float]:
    """seed -> training steps of the headline cell of the annealing map (the cost of the same
    seed in a table of the headline configuration without curves, and of the agents)."""
    if not (data_dir / "annealing_map.csv").is_file():
        return {}
    head = ChaseConfig.headline()
    table = _read_table(data_dir, "annealing_map")
    gamma = head.gamma if head.anneal else 1.0
    rows = table[(table["eta"] == head.eta) & (table["gamma"] == gamma)]
    costs = _costs(data_dir, "annealing_map")
    return {int(s): costs[(int(c), int(s))] for c, s in zip(rows["cell"], rows["seed"])
            if (int(c), int(s)) in costs}


def _parse_selector(text: str) -> tuple[str, dict[str, Any]]:
    """``"NAME"`` or ``"NAME:FIELD=VALUE,..."`` -> (name, {field: value}); ``HEADLINE`` as a
    value is the headline configuration's value of that field."""
    name, _, rest = text.partition(":")
    values: dict[str, Any] = {}
    if rest.strip():
        for part in rest.split(","):
            field, sep, raw = part.partition("=")
            field = field.strip()
            if not sep or not field or not raw.strip():
                raise ValueError(f"--table {text}: expected NAME:FIELD=VALUE,..., got "
                                 f"{part!r}")
            if raw.strip() == "HEADLINE":
                if not hasattr(ChaseConfig.headline(), field):
                    raise ValueError(f"--table {text}: ChaseConfig has no field {field!r}")
                values[field] = getattr(ChaseConfig.headline(), field)
                continue
            try:
                field, parsed = parse_axis(f"{field}={raw.strip()}")
            except ValueError as exc:
                raise ValueError(f"--table {text}: {exc}") from None
            if len(parsed) != 1:
                raise ValueError(f"--table {text}: one value per field, got {raw!r}")
            values[field] = parsed[0]
    elif rest or text.endswith(":"):
        raise ValueError(f"--table {text}: nothing after ':'")
    return name.strip(), values


def _pick(candidates: list[Check], sample: int | None, seeds: list[int] | None,
          what: str, avoid: set[int] = frozenset()) -> list[Check]:
    if seeds is not None:
        have = {c.seed for c in candidates}
        missing = [s for s in seeds if s not in have]
        if missing:
            raise ValueError(f"{what}: no committed trial of seed(s) {missing} (it has seeds "
                             f"{sorted(have)})")
        return [c for c in candidates if c.seed in seeds]
    inf = float("inf")
    ranked = sorted(candidates, key=lambda c: (c.seed in avoid,
                                               inf if c.cost is None else c.cost,
                                               c.cell or 0, c.seed))
    if sample > len(ranked):
        raise ValueError(f"{what}: --sample {sample} but it has {len(ranked)} trial(s)")
    return ranked[:sample]


def _table_checks(data_dir: Path, selector: str, sample: int | None,
                  seeds: list[int] | None) -> list[Check]:
    name, values = _parse_selector(selector)
    command = table_command(name)                   # ValueError for an unknown name
    table = _read_table(data_dir, name)
    mask = np.ones(len(table), dtype=bool)
    axes = list(command["grid"].axes)
    for field, value in values.items():
        if field not in table.columns or field not in axes:
            raise ValueError(f"--table {selector}: {name} has no axis {field!r} (its axes: "
                             f"{', '.join(axes) or 'none'})")
        column = table[field]
        mask &= column.isna().to_numpy() if value is None else (column == value).to_numpy()
    rows = np.flatnonzero(mask)
    if not len(rows):
        raise ValueError(f"--table {selector}: no trial of {name} has "
                         f"{', '.join(f'{k}={v!r}' for k, v in values.items())}")
    costs = _costs(data_dir, name)
    # a table without curves (the sensitivity tables: one flip of the headline cell, on its
    # seeds) takes the cost of the same seed in the headline cell of the map
    by_seed = {} if costs else _headline_costs(data_dir)
    candidates = []
    for r in rows:
        cell, seed = int(table["cell"].iloc[r]), int(table["seed"].iloc[r])
        cost = costs.get((cell, seed)) if costs else by_seed.get(seed)
        candidates.append(Check("table", name, seed, cell=cell, row=int(r),
                                label=f"{name} [{table['cell_name'].iloc[r]}] seed {seed}",
                                cost=cost, cost_estimated=not costs and cost is not None))
    return _pick(candidates, sample, seeds, f"--table {selector}")


def _agents_checks(data_dir: Path, selector: str, sample: int | None, seeds: list[int] | None,
                   avoid: set[int]) -> list[Check]:
    name, values = _parse_selector(selector)
    if values:
        raise ValueError(f"--table {selector}: the agents files have no cells to select")
    prefix = _agents_command(name)["prefix"]
    files = sorted(data_dir.glob(f"{prefix}_seed*.npz"))
    found = []
    for f in files:
        tail = f.stem.rsplit("seed", 1)[1]
        if tail.isdigit():
            found.append(int(tail))
    if not found:
        raise ValueError(f"--data-dir {data_dir}: no committed agents {prefix}_seed*.npz")
    costs = _headline_costs(data_dir)
    candidates = [Check("agents", name, s, label=f"{name} seed {s} ({prefix}_seed{s}.npz)",
                        cost=costs.get(s), cost_estimated=s in costs) for s in sorted(found)]
    return _pick(candidates, sample, seeds, f"--table {selector}", avoid)


def plan(selectors=None, *, data_dir=None, sample: int | None = None,
         seeds: list[int] | None = None, all_tables: bool = False) -> list[Check]:
    """The checks to run: for each selector (``NAME`` or ``NAME:FIELD=VALUE,...``, a
    committed table or agents set) the ``sample`` cheapest trials (default 1), or the trials
    of ``seeds``; ``all_tables`` selects every committed table and agents set; no selector
    and no ``all_tables`` is :data:`DEFAULT_SAMPLE`.  Raises ``ValueError`` naming what is
    wrong (an unknown table or field, a cell or seed the table does not have, a missing
    file), before any trial runs."""
    data_dir = Path(study.DATA_DIR if data_dir is None else data_dir)
    if not data_dir.is_dir():
        what = "is not a directory" if data_dir.exists() else "no such directory"
        raise ValueError(f"--data-dir {data_dir}: {what}")
    if sample is not None and seeds is not None:
        raise ValueError("--sample and --seeds exclude each other (the seeds are the sample)")
    if sample is not None:
        check_int("--sample", sample, 1)
    default = not selectors and not all_tables
    if all_tables:
        if selectors:
            raise ValueError("--all-tables and --table exclude each other")
        selectors = list(study.TABLES) + list(study.AGENTS)
    elif default:
        selectors = list(DEFAULT_SAMPLE)
    checks: list[Check] = []
    headline_seeds: set[int] = set()
    for k, selector in enumerate(selectors):
        name = selector.partition(":")[0].strip()
        if name in study.AGENTS:
            # in the default sample, the agents checks avoid the seeds of the headline cell's
            # checks (DEFAULT_SAMPLE[0]): the same configuration and seed, the same trial
            checks.extend(_agents_checks(data_dir, selector, sample or 1, seeds,
                                         headline_seeds if default else set()))
        elif name in study.TABLES:
            found = _table_checks(data_dir, selector, sample or 1, seeds)
            if k == 0:
                headline_seeds = {c.seed for c in found}
            checks.extend(found)
        else:
            raise ValueError(f"--table {selector}: no committed table or agents {name!r}; "
                             f"there are {sorted(study.TABLES) + sorted(study.AGENTS)}")
    seen, unique = set(), []
    for c in checks:                                  # two selectors may name one trial
        key = (c.kind, c.name, c.cell, c.seed)
        if key not in seen:
            seen.add(key)
            unique.append(c)
    return unique


# ---------------------------------------------------------------------------- comparing
def _fields(line: str) -> list[str]:
    return next(csv.reader([line]))


def compare_lines(header: str, committed: str, fresh: str,
                  skip: int = 1) -> tuple[str, str, str] | None:
    """None if the CSV lines are equal from field ``skip`` on, else the first differing
    field: ``(column, committed value, value here)``."""
    names = _fields(header)
    a, b = _fields(committed)[skip:], _fields(fresh)[skip:]
    if a == b:
        return None
    for k, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return names[skip + k], x, y
    return "number of fields", str(len(a)), str(len(b))


def _npy_members(raw: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(_stdio.BytesIO(raw)) as archive:
        return {info.filename: archive.read(info) for info in archive.infolist()}


def compare_npz(committed: bytes, fresh: bytes) -> str:
    """'' if the files are the same bytes, else where they first differ: the first member
    (in name order) whose content differs and, for an array, the first element that does."""
    if committed == fresh:
        return ""
    try:
        old, new = _npy_members(committed), _npy_members(fresh)
    except (zipfile.BadZipFile, OSError, ValueError) as exc:
        return f"the committed file is not a readable archive ({exc})"
    for member in sorted(set(old) | set(new)):
        if member not in old or member not in new:
            return f"member {member} only {'here' if member in new else 'in the committed file'}"
        if old[member] == new[member]:
            continue
        label = member[:-4] if member.endswith(".npy") else member
        try:
            a = np.lib.format.read_array(_stdio.BytesIO(old[member]), allow_pickle=False)
            b = np.lib.format.read_array(_stdio.BytesIO(new[member]), allow_pickle=False)
        except ValueError:
            return f"{label}: bytes differ"
        if a.shape != b.shape or a.dtype != b.dtype:
            return f"{label}: committed {a.dtype}{a.shape}, here {b.dtype}{b.shape}"
        if a.dtype == np.uint8 and a.ndim == 1:
            return f"{label} (metadata) differs"
        flat_a, flat_b = a.reshape(-1), b.reshape(-1)
        same = (flat_a.view(np.uint8).reshape(flat_a.size, -1)
                == flat_b.view(np.uint8).reshape(flat_b.size, -1)).all(axis=1)
        k = int(np.flatnonzero(~same)[0])
        index = np.unravel_index(k, a.shape) if a.ndim else ()
        where = f"[{', '.join(map(str, index))}]" if index else ""
        return (f"{label}{where}: committed {flat_a[k].item()!r}, here {flat_b[k].item()!r} "
                f"({int((~same).sum())} of {a.size} elements differ)")
    return "the archives differ outside their members"


# ----------------------------------------------------------------------------- running
def _check_table(check: Check, data_dir: Path, work: Path) -> str:
    command = table_command(check.name)
    grid = command["grid"]
    committed = (data_dir / f"{check.name}.csv").read_text().splitlines()
    header, line = committed[0], committed[1 + check.row]
    chash = _fields(header).index("config_hash")
    if _fields(line)[chash] != grid.hashes[check.cell]:
        return (f"config_hash: committed {_fields(line)[chash]}, the command's cell "
                f"{check.cell} is {grid.hashes[check.cell]} (table and command disagree)")
    one = Grid(grid.base, [grid.cells[check.cell]])
    store = work / "store"
    run_sweep(one, [check.seed], store=store, workers=1,
              eval_episodes=command["eval_episodes"], eval_seed=command["eval_seed"])
    fresh = (store / "trials.csv").read_text().splitlines()
    if fresh[0] != header:
        return f"the table's columns: committed {header!r}, here {fresh[0]!r}"
    first = compare_lines(header, line, fresh[1])
    table_diff = "" if first is None else f"{first[0]}: committed {first[1]}, here {first[2]}"
    curve_diff = ""
    curves_path = data_dir / f"{check.name}_curves.csv"
    if f"{check.name}_curves" in study.CURVES and curves_path.is_file():
        study.write_curves(store, work / "curves.csv")
        new = (work / "curves.csv").read_text().splitlines()
        old = curves_path.read_text().splitlines()
        key = [str(check.cell), str(check.seed)]
        match = [x for x in old[1:] if _fields(x)[:2] == key]
        if new[0] != old[0]:
            curve_diff = (f"curve columns: committed {len(_fields(old[0]))}, here "
                          f"{len(_fields(new[0]))}")
        elif len(match) != 1:
            curve_diff = (f"curve: {len(match)} committed rows of cell {check.cell} seed "
                          f"{check.seed}")
        else:
            first = compare_lines(old[0], match[0], new[1], skip=2)
            if first is not None:
                column, x, y = first
                if column[:1] == "w" and column[1:].isdigit():   # w3: episodes 21-30
                    k = int(column[1:])
                    column += f" (episodes {(k - 1) * TABLE_WINDOW + 1}-{k * TABLE_WINDOW})"
                curve_diff = f"curve {column}: committed {x}, here {y}"
    return "; ".join(d for d in (table_diff, curve_diff) if d)


def _check_agents(check: Check, data_dir: Path, work: Path) -> str:
    command = _agents_command(check.name)
    config, prefix = command["config"], command["prefix"]
    (result,) = train_batch(config, [check.seed])
    name = f"{prefix}_seed{check.seed}.npz"
    fresh = save_agents(work / name, result.agents(), config, seed=result.seed)
    return compare_npz((data_dir / name).read_bytes(), fresh.read_bytes())


def run_check(check: Check, data_dir=None) -> Outcome:
    """Regenerate one trial here (in a temporary folder, removed afterwards) and compare."""
    data_dir = Path(study.DATA_DIR if data_dir is None else data_dir)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="chasebook-verify-") as tmp:
        run = _check_table if check.kind == "table" else _check_agents
        detail = run(check, data_dir, Path(tmp))
    return Outcome(check, not detail, detail, time.perf_counter() - start)


def _run_in_worker(check: dict, data_dir: str) -> Outcome:
    return run_check(Check(**check), data_dir)


def verify(checks, *, data_dir=None, workers: int = 1, report=None) -> list[Outcome]:
    """Run every check (``workers`` processes; 1 runs them here, one after another) and
    return the outcomes in the order of ``checks``; ``report(outcome)`` is called for each,
    in that order, as soon as it and those before it are done."""
    checks = list(checks)
    outcomes: list[Outcome] = []
    if workers <= 1 or len(checks) <= 1:
        for check in checks:
            outcomes.append(run_check(check, data_dir))
            if report:
                report(outcomes[-1])
        return outcomes

    with ProcessPoolExecutor(max_workers=min(workers, len(checks))) as pool:
        futures = [pool.submit(_run_in_worker, asdict(c), None if data_dir is None
                               else str(data_dir)) for c in checks]
        try:
            for future in futures:
                outcomes.append(future.result())
                if report:
                    report(outcomes[-1])
        except BaseException:
            for future in futures:
                future.cancel()
            raise
    return outcomes


def committed_records(checks, data_dir=None) -> list[tuple[str, list[str], str]]:
    """The machines that made the sampled artefacts, from their provenance files:
    ``[(summary line, [artefact names], note), ...]`` grouped by machine; an artefact
    without a provenance file is listed with the summary ``""``; ``note`` says when a
    record's file digests are not those of the committed files."""
    data_dir = Path(study.DATA_DIR if data_dir is None else data_dir)
    groups: dict[str, tuple[list[str], list[str]]] = {}
    for name in dict.fromkeys(c.name for c in checks):
        artefact = data_dir / (f"{name}.csv" if name in study.TABLES else name)
        try:
            record = read_provenance(artefact)
        except ValueError as exc:
            groups.setdefault(f"unreadable provenance ({exc})", ([], []))[0].append(name)
            continue
        if record is None:
            groups.setdefault("", ([], []))[0].append(name)
            continue
        line = summary_line(record.get("machine", {}))
        names, notes = groups.setdefault(line, ([], []))
        names.append(name)
        stale = [f for f, digest in record.get("files", {}).items()
                 if not (data_dir / f).is_file() or file_sha256(data_dir / f) != digest]
        if stale:
            notes.append(f"{provenance_path(artefact).name} describes other versions of "
                         f"{', '.join(stale)}")
    return [(line, names, "; ".join(notes)) for line, (names, notes) in groups.items()]


def run_verify(selectors=None, *, data_dir=None, sample: int | None = None,
               seeds: list[int] | None = None, all_tables: bool = False,
               workers: int | None = None, list_only: bool = False, out=None) -> int:
    """``chasebook verify``: :func:`plan`, then (unless ``list_only``, which prints the plan)
    a header with this machine's record and the committed data's, one line per trial as it
    finishes and a summary, each line through ``out`` (default: printed at once); returns
    the exit status, 1 if any trial differs, else 0."""
    out = out or (lambda line: print(line, flush=True))
    checks = plan(selectors, data_dir=data_dir, sample=sample, seeds=seeds,
                  all_tables=all_tables)
    width = max(len(c.label) for c in checks)
    if list_only:
        for c in checks:
            cost = ("" if c.cost is None else
                    f"  (about {c.cost:,.0f} training steps, as the headline cell's seed "
                    f"{c.seed})" if c.cost_estimated else f"  ({c.cost:,.0f} training steps)")
            out(f"{c.label.ljust(width)}{cost}")
        return 0
    workers = min(workers or default_workers(), len(checks))
    out(f"chasebook verify: {len(checks)} committed trial(s) regenerated here from their "
        f"seeds, compared byte for byte ({workers} process{'es' if workers > 1 else ''})")
    out(f"this machine:    {summary_line(machine_record())}")
    for k, (line, names, note) in enumerate(committed_records(checks, data_dir)):
        lead = "committed data: " if k == 0 else " " * 16
        made = line or "no provenance record (made before provenance was recorded)"
        out(f"{lead}{made} [{', '.join(names)}]{f' ({note})' if note else ''}")

    def report(outcome: Outcome) -> None:
        word = "equal" if outcome.equal else "differs"
        detail = f"  {outcome.detail}" if outcome.detail else ""
        out(f"  {outcome.check.label.ljust(width)}  {word:<7}  {outcome.seconds:6.1f} s"
            f"{detail}")

    start = time.perf_counter()
    outcomes = verify(checks, data_dir=data_dir, workers=workers, report=report)
    differ = sum(not o.equal for o in outcomes)
    out(f"{len(outcomes)} trial(s): {len(outcomes) - differ} equal, {differ} "
        f"{'differs' if differ == 1 else 'differ'} ({time.perf_counter() - start:.1f} s)")
    if differ:
        out("a trial that differs computed other numbers here than on the machine that made "
            "the committed data (README, section Reproducibility)")
    return 1 if differ else 0


def default_workers() -> int:
    """Processes of ``chasebook verify`` by default: the number of cores."""
    return os.cpu_count() or 1

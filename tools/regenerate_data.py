"""Regenerate every committed artefact under ``chasebook/data/`` by its documented command
(``make data``).

Each committed table is written by one ``chasebook sweep`` command
(``chasebook.study.annealing.TABLES``),
the map's learning curves by ``python -m chasebook.study.annealing curves STORE OUT`` from that
sweep's store (``study.CURVES``), and the headline agents by one ``chasebook train`` command
(``study.AGENTS``).  This script runs each of them (the sweeps and the training with
``--workers N``, every core by default), copies what they leave into the data folder (a
sweep's ``<store>/trials.csv`` becomes ``data/<name>.csv``) and writes a provenance file beside
each artefact (``data/<name>.provenance.json``, :func:`chasebook.base.provenance.write_provenance`:
the command, the files' SHA-256, the machine and the versions).

It is resumable: the sweep stores stay in ``_build/sweeps/`` (as the commands name them) and a
rerun continues them with ``--resume``; agents files already trained are kept.  A store started
by other trial sources (a change to a file of the package that trials run, since the store was
started; :data:`NOT_IN_TRIALS` lists the files that do not count) is refused, naming the changed
files, since its trials would be mixed with new ones: ``--fresh`` starts the selected stores
again, ``--resume-changed`` continues them anyway.

    python tools/regenerate_data.py                       # everything (about half an hour
                                                          # or more on two cores)
    python tools/regenerate_data.py --only sensitivity_max_steps headline_agents
    python tools/regenerate_data.py --dry-run             # print the commands, run nothing
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from chasebook.base.provenance import write_provenance  # noqa: E402
from chasebook.study import annealing as study  # noqa: E402

SOURCES_SUFFIX = ".sources.json"
"""beside a store ``_build/sweeps/X``: ``X.sources.json``, the SHA-256 of each trial source file
when the store was started"""

NOT_IN_TRIALS = ("plotting/", "widgets.py", "envs/render.py", "envs/gym_env.py",
                 "envs/pettingzoo_env.py", "bench.py", "study/verify.py", "base/provenance.py",
                 "study/annealing.py", "booksupport.py", "study/diagnostics.py", "study/cache.py",
                 "task/grid_pursuit.py", "learner/tabular.py", "envs/options.py",
                 "envs/policies.py", "envs/sb3_support.py", "study/stats.py")
"""package files no trial of a sweep or of ``chasebook train`` runs (figures, environments for
other libraries, the studies over finished tables, this machinery): a change to them leaves a
store resumable.  Every other ``.py`` file of the package counts as a trial source."""


def trial_sources() -> dict[str, str]:
    """``{path inside chasebook/: SHA-256}`` of every trial source file, in sorted order."""
    package = ROOT / "chasebook"
    out = {}
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package).as_posix()
        if "__pycache__" in path.parts or any(rel == x or (x.endswith("/") and rel.startswith(x))
                                              for x in NOT_IN_TRIALS):
            continue
        out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def _option(words: list[str], option: str) -> str:
    try:
        return words[words.index(option) + 1]
    except (ValueError, IndexError):
        raise SystemExit(f"regenerate_data: error: the command {' '.join(words)!r} has no "
                         f"{option} VALUE") from None


def _replaced(words: list[str], option: str, value: str) -> list[str]:
    out = list(words)
    out[out.index(option) + 1] = value
    return out


def _shown(argv: list[str]) -> str:
    """A command as a person would type it (the interpreter as 'python', paths relative)."""
    shown = []
    for word in argv:
        if word == sys.executable:
            word = "python"
        else:
            try:
                word = str(Path(word).relative_to(ROOT)) if Path(word).is_absolute() else word
            except ValueError:
                pass
        shown.append(shlex.quote(word))
    return " ".join(shown)


class Job:
    """One artefact group: a table (and its curves) or an agents set."""

    def __init__(self, name: str, args):
        self.name = name
        self.args = args
        if name in study.TABLES:
            self.kind, self.command = "table", study.TABLES[name]
            self.curves = f"{name}_curves" if f"{name}_curves" in study.CURVES else None
            words = shlex.split(self.command)
            store = Path(_option(words, "--out"))
        else:
            self.kind, self.command = "agents", study.AGENTS[name]
            self.curves = None
            words = shlex.split(self.command)
            store = Path("_build/sweeps") / name.replace("_", "-")
        self.words = words
        self.store = (args.work_dir / store.name) if args.work_dir else ROOT / store

    # the source check -------------------------------------------------------------------
    def _sidecar(self) -> Path:
        return self.store.with_name(self.store.name + SOURCES_SUFFIX)

    def prepare(self, sources: dict[str, str]) -> None:
        """Refuse (or with --fresh, discard) a store started by other trial sources."""
        exists = self.store.exists() and any(self.store.iterdir())
        if exists and self.args.fresh:
            print(f"  --fresh: removing {_shown([str(self.store)])}", flush=True)
            shutil.rmtree(self.store)
            exists = False
        sidecar = self._sidecar()
        if exists:
            try:
                made = json.loads(sidecar.read_text())["files"] if sidecar.is_file() else None
            except (ValueError, KeyError, TypeError):
                made = None
            if made != sources:
                changed = ("no record of the sources that started it" if made is None else
                           "the trial sources changed since it was started: " + ", ".join(
                               f"chasebook/{f}" for f in sorted(set(made) | set(sources))
                               if made.get(f) != sources.get(f)))
                if not self.args.resume_changed:
                    raise SystemExit(
                        f"regenerate_data: error: {_shown([str(self.store)])}: {changed}; its "
                        f"finished trials may not be this code's.  --fresh starts it again; "
                        f"--resume-changed continues it anyway (only if the change cannot "
                        f"touch a trial).")
                print(f"  --resume-changed: continuing although {changed}", flush=True)
        self.store.parent.mkdir(parents=True, exist_ok=True)
        if not (exists and self.args.resume_changed and sidecar.is_file()):
            sidecar.write_text(json.dumps({"files": sources}, indent=1, sort_keys=True) + "\n")

    # the steps --------------------------------------------------------------------------
    def steps(self) -> list[tuple[str, list[str] | None]]:
        """``[(what, argv or None for a copy), ...]`` in order."""
        py = [sys.executable, "-m"]
        data = self.args.data_dir
        workers = str(self.args.workers)
        if self.kind == "table":
            argv = (py + ["chasebook.cli"] + _replaced(self.words, "--out", str(self.store))[1:]
                    + ["--workers", workers, "--resume"])
            out = [("sweep", argv),
                   (f"copy {_shown([str(self.store / 'trials.csv')])} -> "
                    f"{_shown([str(data / (self.name + '.csv'))])}", None)]
            if self.curves:
                out.append(("curves", py + ["chasebook.study.annealing", "curves", str(self.store),
                                            str(data / f"{self.curves}.csv")]))
            return out
        seeds = self._seeds()
        missing = [s for s in seeds if not self._agents_file(s).is_file()]
        out = []
        for start, count in _runs(missing):
            argv = _replaced(self.words, "--out", str(self.store))
            argv = _replaced(argv, "--seed", str(start)) if "--seed" in argv else argv
            argv = _replaced(argv, "--trials", str(count)) if "--trials" in argv else argv
            out.append(("train", py + ["chasebook.cli"] + argv[1:]
                        + ["--workers", workers, "--batch", workers]))
        out.append((f"copy {len(seeds)} agents files {_shown([str(self.store)])}/ -> "
                    f"{_shown([str(data)])}/", None))
        return out

    def _prefix(self) -> str:
        words = self.words
        return f"{words[words.index('--config') + 1] if '--config' in words else 'headline'}_agents"

    def _seeds(self) -> list[int]:
        first = int(_option(self.words, "--seed")) if "--seed" in self.words else 0
        trials = int(_option(self.words, "--trials")) if "--trials" in self.words else 1
        return list(range(first, first + trials))

    def _agents_file(self, seed: int) -> Path:
        return self.store / f"{self._prefix()}_seed{seed}.npz"

    def run(self) -> dict:
        """Run every step; return what the provenance records of how it was run."""
        start = time.perf_counter()
        for what, argv in self.steps():
            if argv is None:
                self._copy()
                continue
            print(f"  $ {_shown(argv)}", flush=True)
            code = subprocess.run(argv, cwd=ROOT).returncode
            if code:
                raise SystemExit(f"regenerate_data: error: {self.name}: {what} ended with exit "
                                 f"status {code}; finished trials are kept in "
                                 f"{_shown([str(self.store)])}, rerun to resume")
        elapsed = time.perf_counter() - start
        # elapsed_s: this run only (a resumed run counts what it still had to do)
        extra = {"regenerated_by": "tools/regenerate_data.py", "workers": self.args.workers,
                 "elapsed_s": round(elapsed, 1)}
        data = self.args.data_dir
        timings = self.store / "timings.csv"
        if self.kind == "table" and timings.is_file():
            # the trials' own seconds, summed over every run of the store
            seconds = [float(line.rsplit(",", 1)[1])
                       for line in timings.read_text().splitlines()[1:] if line.strip()]
            extra["trials_wall_s"] = round(sum(seconds), 1)
        if self.kind == "table":
            write_provenance(data / f"{self.name}.csv", self.command, extra)
            if self.curves:
                write_provenance(data / f"{self.curves}.csv", study.CURVES[self.curves],
                                 extra)
        else:
            files = [data / self._agents_file(s).name for s in self._seeds()]
            write_provenance(data / self.name, self.command, extra, files=files)
        return extra

    def _copy(self) -> None:
        data = self.args.data_dir
        data.mkdir(parents=True, exist_ok=True)
        pairs = ([(self.store / "trials.csv", data / f"{self.name}.csv")]
                 if self.kind == "table" else
                 [(self._agents_file(s), data / self._agents_file(s).name)
                  for s in self._seeds()])
        for source, target in pairs:
            if not source.is_file():
                raise SystemExit(f"regenerate_data: error: {self.name}: "
                                 f"{_shown([str(source)])} is missing after the run")
            tmp = target.with_name(f".{target.name}.tmp")
            shutil.copyfile(source, tmp)
            os.replace(tmp, target)
        print(f"  copied {len(pairs)} file(s) into {_shown([str(data)])}/", flush=True)


def _runs(seeds: list[int]) -> list[tuple[int, int]]:
    """Consecutive seeds as (first, count) runs: [0, 1, 2, 5] -> [(0, 3), (5, 1)]."""
    runs: list[list[int]] = []
    for s in seeds:
        if runs and s == runs[-1][0] + runs[-1][1]:
            runs[-1][1] += 1
        else:
            runs.append([s, 1])
    return [(a, b) for a, b in runs]


def names() -> list[str]:
    """Every artefact group, in the order they are made."""
    return list(study.TABLES) + list(study.AGENTS)


def parse(argv=None):
    parser = argparse.ArgumentParser(
        prog="regenerate_data.py",
        description="Regenerate every committed artefact of chasebook/data/ by its documented "
                    "command, with a provenance file beside each.")
    parser.add_argument("--only", nargs="+", metavar="NAME",
                        help=f"only these tables or agents sets (a table brings its curves); "
                             f"of: {', '.join(names())} (default: all)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, metavar="N",
                        help="processes of each sweep and of the training (default: the number "
                             f"of cores, {os.cpu_count() or 1} here)")
    parser.add_argument("--data-dir", type=Path, default=ROOT / "chasebook" / "data",
                        metavar="DIR",
                        help="where the artefacts and provenance files go (default: "
                             "chasebook/data)")
    parser.add_argument("--work-dir", type=Path, default=None, metavar="DIR",
                        help="where the sweep stores and trained agents are kept (default: "
                             "the folders the commands name, under _build/sweeps/)")
    parser.add_argument("--fresh", action="store_true",
                        help="discard the selected stores first instead of resuming them "
                             "(default: resume)")
    parser.add_argument("--resume-changed", action="store_true",
                        help="resume a store although the trial sources changed since it was "
                             "started (default: off, such a store is refused)")
    parser.add_argument("--dry-run", action="store_true",
                        help="print the commands and copies, run nothing (default: off)")
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers must be a positive integer, got {args.workers}")
    for name in args.only or []:
        if name in study.CURVES:
            table = name[:-len("_curves")]
            parser.error(f"{name} is made from its table's sweep: use --only {table}")
        if name not in names():
            parser.error(f"--only {name}: no such committed table or agents set; there are "
                         f"{', '.join(names())}")
    if args.work_dir is not None:
        args.work_dir = args.work_dir.resolve()
    args.data_dir = args.data_dir.resolve()
    return args


def main(argv=None) -> int:
    args = parse(argv)
    selected = [n for n in names() if not args.only or n in args.only]
    jobs = [Job(n, args) for n in selected]
    sources = trial_sources()
    print(f"regenerate_data: {len(jobs)} artefact group(s) into {_shown([str(args.data_dir)])}/ "
          f"with {args.workers} worker(s){' (dry run)' if args.dry_run else ''}", flush=True)
    total = time.perf_counter()
    done = []
    for k, job in enumerate(jobs, 1):
        print(f"[{k}/{len(jobs)}] {job.name}: {job.command}", flush=True)
        if args.dry_run:
            for what, argv in job.steps():
                print(f"  {'$ ' + _shown(argv) if argv else what}")
            continue
        job.prepare(sources)
        extra = job.run()
        done.append((job.name, extra["elapsed_s"]))
        print(f"[{k}/{len(jobs)}] {job.name}: done in {extra['elapsed_s']:.1f} s "
              f"({time.perf_counter() - total:.1f} s so far)", flush=True)
    if done:
        print("\nregenerated:")
        for name, seconds in done:
            print(f"  {name:<36} {seconds:8.1f} s")
        print(f"  {'total':<36} {time.perf_counter() - total:8.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

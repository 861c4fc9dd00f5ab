#!/usr/bin/env python3
"""Same seeds, same bytes, on emulated machines: short trials under a matrix of CPU targets.

Issue 17: a trial's floating-point results must be a function of its seed and configuration
alone, not of the CPU that runs it.  This script trains a few short trials in a subprocess per
*variant* -- the host, and the host pretending to be another machine -- and compares a SHA-256
digest per trial over every number the trial produced.  The layers it varies are the ones whose
choice of machine code depends on the CPU:

* numba's code generation (``NUMBA_CPU_NAME`` / ``NUMBA_CPU_FEATURES``): the host's target;
  Haswell-class code without AVX-512 (8-lane reductions become 4-lane ones); Nehalem-class code
  without AVX and FMA (2 lanes, no fused multiply-adds).  Numba keys its on-disk cache on the
  target, but each variant gets its own fresh ``NUMBA_CACHE_DIR`` anyway, so nothing compiled
  for one target is ever loaded by another (and the repository's ``__pycache__`` is untouched);
* NumPy's run-time dispatch of its SIMD loops (``NPY_DISABLE_CPU_FEATURES``): without its
  AVX-512 targets, then without its AVX2/FMA3 targets too.  The names are read from the NumPy
  being tested (``__cpu_dispatch__``), so the mask follows its version (NumPy 2.4 groups them as
  ``X86_V3``/``X86_V4``/``AVX512_ICL``...; older releases name ``AVX2``, ``FMA3``, ``AVX512F``,
  ``AVX512_SKX``...); names in its compiled-in baseline cannot be disabled and are left out;
* the C library's variants of ``exp``, ``sin``, ``pow``... (``GLIBC_TUNABLES=
  glibc.cpu.hwcaps=-FMA,-AVX2``), checked to take effect with ``ld.so --list-diagnostics``;
* with ``--extra``, everything at once: an x86-64-v2 machine (numba Nehalem, NumPy baseline,
  glibc without FMA).

With ``--qemu``, the interpreter instead runs under Debian's ``qemu-user`` on an emulated
Nehalem and Haswell (``qemu-x86_64 -cpu ...``): every layer then detects that CPU by itself.
That is slow (numba's compilation alone takes minutes under emulation), so it runs a tiny case
of its own (``QEMU_CASE``; ``make test-qemu``).

Every trial is a headline configuration with a few fields changed (``CELLS``): the constant step
of the annealing map (eta = 0.1, gamma = 1, as ``chasebook.study.annealing`` encodes it), the
paper's annealing (eta_0 = 0.1, gamma = 0.996) and a large annealed step (eta_0 = 0.5, gamma =
0.996), trained for ``--episodes`` episodes and then evaluated greedily on ``--eval-episodes``
episodes (seed 2002).  The training is chaotic: one last-bit difference in one Q value flips a
greedy choice and the trial goes elsewhere, so a hundred episodes are enough to expose a CPU
dependence anywhere in the search, the update, the world step or the schedule.

Usage::

    python tools/cross_machine.py                # the default matrix; exit 1 on a difference
    python tools/cross_machine.py --list         # the variants and their environments only
    python tools/cross_machine.py --qemu         # the tiny case under qemu-user (slow)
    python tools/cross_machine.py --episodes 50 --seeds 0-1 --cells eta0.5-g0.996

Exit status: 0 when every variant that ran gives the host's bytes for every trial, 1 when one
differs, 2 when a variant failed to run (crash, timeout) and none differs.  Variants that cannot
run here (not x86-64 Linux, no glibc, no qemu) are skipped with their reason.

The functions (``probe``, ``default_variants``, ``qemu_variants``, ``run_matrix``,
``differences``, ``format_table``) are what ``tests/test_cross_machine.py`` uses.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

# ------------------------------------------------------------------------------ the trials
CELLS: dict[str, dict] = {
    "eta0.1-constant": {"eta": 0.1, "anneal": True, "gamma": 1.0},
    "eta0.1-g0.996": {"eta": 0.1, "anneal": True, "gamma": 0.996},
    "eta0.5-g0.996": {"eta": 0.5, "anneal": True, "gamma": 0.996},
}
"""changes to ``ChaseConfig.headline()`` per cell.  The constant step is written as the
annealing map writes it (``anneal=True, gamma=1``: eta_0 * 1^t, the same numbers as the
headline's ``anneal=False``), so the schedule's power is evaluated in every cell"""

EVAL_SEED = 2002
"""seed of the greedy evaluation episodes (the package's default)"""


@dataclass(frozen=True)
class Case:
    """What every variant of one run computes: ``cells`` x ``seeds`` trials."""

    cells: tuple[str, ...] = tuple(CELLS)
    seeds: tuple[int, ...] = (0, 1, 2)
    episodes: int = 100
    eval_episodes: int = 20

    def trials(self) -> list[str]:
        return [f"{c}/{s}" for c in self.cells for s in self.seeds]

    def to_json(self) -> str:
        return json.dumps({"cells": list(self.cells), "seeds": list(self.seeds),
                           "episodes": self.episodes, "eval_episodes": self.eval_episodes})

    @classmethod
    def from_json(cls, text: str) -> "Case":
        d = json.loads(text)
        return cls(tuple(d["cells"]), tuple(int(s) for s in d["seeds"]), int(d["episodes"]),
                   int(d["eval_episodes"]))


DEFAULT_CASE = Case()
"""the default matrix's case: 3 cells x 3 seeds x 100 episodes, 20 evaluation episodes"""

QEMU_CASE = Case(cells=("eta0.5-g0.996",), seeds=(0,), episodes=60, eval_episodes=5)
"""the tiny case run under qemu-user: measured on a 2-core AMD EPYC, each emulated CPU took
7-15 minutes for it (numba compiling under emulation is most of it), against 1-2 natively"""

RESULT_MARK = "CROSS_MACHINE_RESULT "
"""prefix of the child's one line of JSON on stdout (anything else it prints is ignored)"""


# ------------------------------------------------------------------------------ the digest
def _canonical(array):
    """``array`` as little-endian bytes of a fixed dtype per kind (int64, uint8, float64)."""
    import numpy as np

    a = np.asarray(array)
    if a.dtype.kind == "b":
        a = a.astype(np.uint8)
    elif a.dtype.kind in "iu":
        a = a.astype("<i8")
    elif a.dtype.kind == "f":
        a = a.astype("<f8")
    else:
        raise TypeError(f"no canonical form for dtype {a.dtype}")
    return a.shape, np.ascontiguousarray(a).tobytes()


TRIAL_FIELDS = ("steps", "captured", "eta", "returns", "mean_abs_td", "alpha_floor_hits",
                "snapshot_episodes", "snapshot_centres", "snapshot_alphas", "snapshot_weights")
"""the arrays of a ``TrainResult`` that go into its digest (everything but the wall time)"""


def trial_digest(result, evaluation) -> str:
    """SHA-256 over every array of a trained trial and of its greedy evaluation.

    Each array is hashed with its name, shape and canonical bytes, so two digests are equal
    exactly when every number is equal bit for bit.
    """
    h = hashlib.sha256()
    items = [(name, getattr(result, name)) for name in TRIAL_FIELDS]
    items += [("eval_steps", evaluation.steps), ("eval_captured", evaluation.captured),
              ("eval_mean_steps", evaluation.mean_steps),
              ("eval_capture_rate", evaluation.capture_rate)]
    for name, value in items:
        shape, raw = _canonical(value)
        h.update(f"{name}{shape}".encode())
        h.update(raw)
    return h.hexdigest()


# ------------------------------------------------------------------------------ the child
def _numpy_cpu():
    """NumPy's CPU tables: (features, dispatch targets, baseline), for NumPy 1.x and 2.x."""
    try:
        from numpy._core import _multiarray_umath as mu
    except ImportError:                                  # NumPy < 2
        from numpy.core import _multiarray_umath as mu
    return (dict(mu.__cpu_features__), list(mu.__cpu_dispatch__), list(mu.__cpu_baseline__))


def _numba_isa(features: str) -> str:
    """Which vector registers numba's code uses here (an elementwise loop, which LLVM
    vectorises without any fast-math flag, compiled in this process so that its assembly can
    be read), and whether the target has FMA (from its features: the package's kernels never
    fuse, so the assembly cannot show it)."""
    import numpy as np
    from numba import njit

    @njit
    def scale(a, b, out):
        for i in range(a.size):
            out[i] = a[i] * b[i]

    x = np.ones(64)
    scale(x, x, np.empty(64))
    asm = scale.inspect_asm(scale.signatures[0])
    regs = next((r for r in ("zmm", "ymm", "xmm") if f"%{r}" in asm), "scalar")
    return regs + ("+fma" if "+fma" in features.split(",") else "")


def machine_info() -> dict:
    """What this process runs on, as every layer sees it."""
    import llvmlite.binding as llb
    import numba
    import numpy as np
    from numba.core import codegen
    from numba.core import config as numba_config

    features, dispatch, baseline = _numpy_cpu()
    try:
        import chasebook
        package = {"chasebook": chasebook.__version__,
                   "chasebook_path": str(Path(chasebook.__file__).resolve().parent)}
    except ImportError as exc:                           # reported, and the trials fail
        package = {"chasebook": f"not importable: {exc}", "chasebook_path": ""}
    return {
        "machine": platform.machine(), "system": platform.system(),
        "libc": " ".join(platform.libc_ver()).strip(), "python": platform.python_version(),
        "numpy": np.__version__, "numba": numba.__version__, **package,
        "llvm_host_cpu": llb.get_host_cpu_name(),
        "llvm_host_features": llb.get_host_cpu_features().flatten(),
        "numba_cpu": numba_config.CPU_NAME or llb.get_host_cpu_name(),
        "numba_features": (numba_config.CPU_FEATURES if numba_config.CPU_FEATURES is not None
                           else codegen.get_host_cpu_features()),
        "numpy_dispatch": dispatch, "numpy_baseline": baseline,
        "numpy_dispatch_on": [d for d in dispatch if features.get(d)],
        "numpy_features": features,
    }


def run_child(case: Case) -> dict:
    """Train and evaluate every trial of ``case`` in this process; digests and step curves."""
    from chasebook import ChaseConfig, evaluate, train_batch

    info = machine_info()
    info["numba_isa"] = _numba_isa(info["numba_features"])
    trials = []
    base = ChaseConfig.headline()
    for cell in case.cells:
        config = base.replace(n_episodes=case.episodes, **CELLS[cell])
        results = train_batch(config, list(case.seeds))
        for seed, result in zip(case.seeds, results):
            ev = evaluate(result.agents(), episodes=case.eval_episodes, seed=EVAL_SEED)
            trials.append({"trial": f"{cell}/{seed}", "digest": trial_digest(result, ev),
                           "steps": [int(s) for s in result.steps],
                           "eval_mean_steps": ev.mean_steps})
    return {"info": info, "trials": trials}


# ------------------------------------------------------------------------------ the variants
@dataclass(frozen=True)
class Variant:
    """One emulated machine: environment variables (and a command prefix) for the child."""

    name: str
    description: str
    env: dict = field(default_factory=dict)
    wrapper: tuple = ()
    """command before the interpreter, e.g. ``("qemu-x86_64", "-cpu", "Nehalem")``"""
    skip: str | None = None
    """why this variant cannot run here (None: it runs)"""
    expect_numpy_off: tuple = ()
    """NumPy dispatch targets the child must report disabled (a check that the mask worked)"""


MATRIX_VARIABLES = ("NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES", "NUMBA_ENABLE_AVX",
                    "NPY_DISABLE_CPU_FEATURES", "NPY_ENABLE_CPU_FEATURES", "GLIBC_TUNABLES",
                    "NUMBA_CACHE_DIR")
"""variables the matrix sets; removed from the inherited environment, so that 'host' is the
host whatever the caller's shell exports"""

AVX512_PREFIXES = ("avx512", "amx", "avx10")
"""LLVM features of the AVX-512 family (``avx10`` is AVX-512's successor)"""

AVX_PREFIXES = AVX512_PREFIXES + ("avx", "fma", "f16c", "vaes", "vpclmulqdq", "xop")
"""LLVM features that need the VEX/EVEX encodings (AVX and later): none on a Nehalem"""

GLIBC_HWCAPS = "glibc.cpu.hwcaps=-FMA,-AVX2"
"""the C library without its FMA/AVX2 variants of exp, log, pow, sin, cos..."""

LD_SO = "/lib64/ld-linux-x86-64.so.2"
"""the dynamic loader of x86-64 glibc (its path is fixed by the x86-64 psABI)"""


def features_without(flat: str, prefixes: tuple[str, ...]) -> tuple[str, int]:
    """LLVM feature string ``flat`` with every feature starting with one of ``prefixes``
    switched off; and how many were on before."""
    out, turned = [], 0
    for item in filter(None, flat.split(",")):
        sign, name = item[0], item[1:]
        if name.startswith(prefixes):
            turned += sign == "+"
            sign = "-"
        out.append(sign + name)
    return ",".join(out), turned


def numpy_mask(dispatch: list[str], baseline: list[str], level: str) -> list[str]:
    """NumPy dispatch targets to disable: ``level`` 'avx512' (the AVX-512 family and the
    x86-64-v4 group) or 'avx2' (those, and AVX/AVX2/FMA3 or the x86-64-v3 group).  Names in
    NumPy's baseline are left out: it refuses to disable them."""
    def family(name: str) -> str | None:
        if name.startswith("AVX512") or name == "X86_V4":
            return "avx512"
        if name in ("AVX", "F16C", "FMA3", "FMA4", "AVX2", "X86_V3", "XOP"):
            return "avx2"
        return None

    wanted = {"avx512": {"avx512"}, "avx2": {"avx512", "avx2"}}[level]
    return [d for d in dispatch if family(d) in wanted and d not in set(baseline)]


def glibc_tunable_effect(tunable: str = GLIBC_HWCAPS) -> str | None:
    """None when ``GLIBC_TUNABLES=tunable`` changes the loader's view of the CPU, else why not
    (no glibc loader here, a glibc without ``--list-diagnostics``, or no effect)."""
    if not os.access(LD_SO, os.X_OK):
        return f"no x86-64 glibc loader at {LD_SO}"

    def cpu_lines(extra: dict) -> list[str] | None:
        env = {k: v for k, v in os.environ.items() if k != "GLIBC_TUNABLES"} | extra
        try:
            out = subprocess.run([LD_SO, "--list-diagnostics"], env=env, capture_output=True,
                                 text=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired):
            return None
        if out.returncode != 0:
            return None
        return [ln for ln in out.stdout.splitlines()
                if ln.startswith(("x86.cpu_features", "dl_hwcaps_subdirs_active"))]

    plain, masked = cpu_lines({}), cpu_lines({"GLIBC_TUNABLES": tunable})
    if plain is None or masked is None:
        return "this glibc has no 'ld.so --list-diagnostics' (glibc < 2.33) to check the tunable"
    if plain == masked:
        return f"GLIBC_TUNABLES={tunable} changes nothing here (no FMA/AVX2, or unknown names)"
    return None


def probe(python: str = sys.executable, timeout: float = 120) -> dict:
    """``machine_info()`` of ``python`` run with the matrix's variables removed."""
    with tempfile.TemporaryDirectory(prefix="cross-machine-probe-") as cwd:
        out = subprocess.run([python, str(Path(__file__).resolve()), "--probe"],
                             env=base_env() | {"NUMBA_CACHE_DIR": cwd}, cwd=cwd,
                             capture_output=True, text=True, timeout=timeout)
    if out.returncode != 0:
        raise RuntimeError(f"probe of {python} failed:\n{out.stderr[-3000:]}")
    return _parse(out.stdout)


def _x86_linux(info: dict) -> str | None:
    """None on x86-64 Linux, else why the x86 variants cannot run."""
    if info["system"] != "Linux" or info["machine"] not in ("x86_64", "AMD64"):
        return (f"emulates x86-64 CPUs; this is {info['system']} on {info['machine']} (its "
                f"own math libraries are the real other machine)")
    return None


def default_variants(info: dict, *, extra: bool = False) -> list[Variant]:
    """The default matrix for the host described by ``info`` (from :func:`probe`): the host,
    two numba targets, two NumPy masks and the C library's variants; with ``extra`` also
    'x86-64-v2', every layer masked at once (it finds nothing the others miss, so it is kept
    out of the default run, which each variant lengthens by a numba compilation)."""
    not_x86 = _x86_linux(info)
    host_flat = info["llvm_host_features"]
    no512, n512 = features_without(host_flat, AVX512_PREFIXES)
    noavx, navx = features_without(host_flat, AVX_PREFIXES)
    mask512 = numpy_mask(info["numpy_dispatch"], info["numpy_baseline"], "avx512")
    mask2 = numpy_mask(info["numpy_dispatch"], info["numpy_baseline"], "avx2")
    glibc = not_x86 or (None if info["libc"].startswith("glibc") else
                        f"the C library is {info['libc'] or 'not glibc'}, not glibc")
    glibc = glibc or glibc_tunable_effect()

    def no_op(what: str, flag: bool) -> str:
        return "" if flag else f" (no effect: the host has no {what})"

    variants = [
        Variant("host", "the host as it is"),
        Variant("numba-haswell", "numba: Haswell target, host features minus AVX-512"
                + no_op("AVX-512", n512),
                {"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": no512}, skip=not_x86),
        Variant("numba-nehalem", "numba: Nehalem target, no AVX/FMA" + no_op("AVX", navx),
                {"NUMBA_CPU_NAME": "nehalem", "NUMBA_CPU_FEATURES": noavx}, skip=not_x86),
        Variant("numpy-no-avx512", "NumPy dispatch without AVX-512" + no_op(
                    "AVX-512 targets in this NumPy", mask512),
                {"NPY_DISABLE_CPU_FEATURES": " ".join(mask512)}, skip=not_x86,
                expect_numpy_off=tuple(mask512)),
        Variant("numpy-no-avx2", "NumPy dispatch without AVX-512, AVX2, FMA3" + no_op(
                    "AVX2 targets in this NumPy", mask2),
                {"NPY_DISABLE_CPU_FEATURES": " ".join(mask2)}, skip=not_x86,
                expect_numpy_off=tuple(mask2)),
        Variant("glibc-no-fma-avx2", "C library (libm) without its FMA/AVX2 variants",
                {"GLIBC_TUNABLES": GLIBC_HWCAPS}, skip=glibc),
    ]
    extras = [
        Variant("x86-64-v2", "all at once: numba Nehalem, NumPy without AVX*, libm without FMA",
                {"NUMBA_CPU_NAME": "nehalem", "NUMBA_CPU_FEATURES": noavx,
                 "NPY_DISABLE_CPU_FEATURES": " ".join(mask2),
                 **({} if glibc else {"GLIBC_TUNABLES": GLIBC_HWCAPS})},
                skip=not_x86, expect_numpy_off=tuple(mask2)),
    ]
    return variants + (extras if extra else [])


def qemu_variants(info: dict, qemu: str | None = None) -> list[Variant]:
    """The host, and the interpreter under ``qemu-x86_64 -cpu Nehalem`` and ``-cpu Haswell``."""
    not_x86 = _x86_linux(info)
    qemu = qemu or shutil.which("qemu-x86_64")
    missing = None if qemu else ("qemu-x86_64 not found (Debian: apt-get install qemu-user; "
                                 "or make test-qemu)")
    return [Variant("host", "the host as it is")] + [
        Variant(f"qemu-{cpu.lower()}", f"qemu-user TCG emulating an Intel {cpu}",
                wrapper=(qemu or "qemu-x86_64", "-cpu", cpu), skip=not_x86 or missing)
        for cpu in ("Nehalem", "Haswell")]


# ------------------------------------------------------------------------------ the runs
@dataclass
class Outcome:
    """What one variant gave: per-trial digests (or why it did not run)."""

    variant: Variant
    digests: dict = field(default_factory=dict)
    steps: dict = field(default_factory=dict)
    eval_mean: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    seconds: float = 0.0
    error: str | None = None

    @property
    def skipped(self) -> bool:
        return self.variant.skip is not None


def base_env() -> dict:
    """The inherited environment without the matrix's variables; ``PYTHONPATH`` made absolute
    (the children run in a temporary directory, so that they import chasebook the way the
    environment says, never from the caller's working directory)."""
    env = {k: v for k, v in os.environ.items() if k not in MATRIX_VARIABLES}
    if env.get("PYTHONPATH"):
        env["PYTHONPATH"] = os.pathsep.join(str(Path(p).resolve()) if p else p
                                            for p in env["PYTHONPATH"].split(os.pathsep))
    return env


def _parse(stdout: str) -> dict:
    for line in reversed(stdout.splitlines()):
        if line.startswith(RESULT_MARK):
            return json.loads(line[len(RESULT_MARK):])
    raise ValueError("the child printed no result line")


def run_variant(variant: Variant, case: Case, *, python: str = sys.executable,
                timeout: float = 900) -> Outcome:
    """Run ``case`` in a child process under ``variant``, with a fresh numba cache."""
    outcome = Outcome(variant)
    if variant.skip:
        return outcome
    with tempfile.TemporaryDirectory(prefix=f"cross-machine-{variant.name}-") as cache:
        env = base_env() | variant.env | {"NUMBA_CACHE_DIR": cache}
        cmd = [*variant.wrapper, python, str(Path(__file__).resolve()), "--child",
               case.to_json()]
        start = time.perf_counter()
        try:
            out = subprocess.run(cmd, env=env, cwd=cache, capture_output=True, text=True,
                                 timeout=timeout)
        except subprocess.TimeoutExpired:
            outcome.error = f"timed out after {timeout:g} s"
            return outcome
        except OSError as exc:
            outcome.error = f"cannot start {cmd[0]}: {exc}"
            return outcome
        finally:
            outcome.seconds = time.perf_counter() - start
    if out.returncode != 0:
        outcome.error = f"exit status {out.returncode}: {out.stderr.strip()[-2000:]}"
        return outcome
    try:
        result = _parse(out.stdout)
    except ValueError as exc:
        outcome.error = f"{exc}; stderr: {out.stderr.strip()[-2000:]}"
        return outcome
    outcome.info = result["info"]
    for t in result["trials"]:
        outcome.digests[t["trial"]] = t["digest"]
        outcome.steps[t["trial"]] = t["steps"]
        outcome.eval_mean[t["trial"]] = t["eval_mean_steps"]
    still_on = [d for d in variant.expect_numpy_off if d in outcome.info["numpy_dispatch_on"]]
    if still_on:
        outcome.error = (f"NPY_DISABLE_CPU_FEATURES did not take effect: {still_on} still on")
    return outcome


def run_matrix(variants: list[Variant], case: Case = DEFAULT_CASE, *, jobs: int = 2,
               python: str = sys.executable, timeout: float = 900) -> list[Outcome]:
    """Every variant on ``case``, ``jobs`` child processes at a time; in the given order."""
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = [pool.submit(run_variant, v, case, python=python, timeout=timeout)
                   for v in variants]
        outcomes = [f.result() for f in futures]
    # a comparison means something only between runs of the same package
    ref = outcomes[0].info
    for o in outcomes[1:]:
        if o.info and ref and ((o.info["chasebook"], o.info["chasebook_path"])
                               != (ref["chasebook"], ref["chasebook_path"])):
            o.error = (f"imports chasebook {o.info['chasebook']} from {o.info['chasebook_path']}"
                       f", the host {ref['chasebook']} from {ref['chasebook_path']}")
    return outcomes


def differences(outcomes: list[Outcome]) -> dict[str, list[str]]:
    """Per variant that ran, the trials whose digest differs from the first (host) outcome's."""
    ref = outcomes[0]
    out = {}
    for o in outcomes[1:]:
        if o.skipped or o.error or ref.error:
            continue
        differ = [t for t in ref.digests if o.digests.get(t) != ref.digests[t]]
        if differ:
            out[o.variant.name] = differ
    return out


def _first_parting(ref: list[int], other: list[int]) -> int | None:
    """First episode (1-based) whose step count differs, or None."""
    return next((i + 1 for i, (a, b) in enumerate(zip(ref, other)) if a != b), None)


def _env_text(variant: Variant, host_flat: str) -> str:
    parts = [" ".join(variant.wrapper)] if variant.wrapper else []
    for k, v in variant.env.items():
        if k == "NUMBA_CPU_FEATURES":
            off = sum(1 for a, b in zip(host_flat.split(","), v.split(",")) if a != b)
            v = f"<host's, {off} turned off>"
        parts.append(f"{k}={v}")
    return " ".join(parts) or "(none)"


def format_table(outcomes: list[Outcome], case: Case) -> str:
    """The matrix as text: one line per variant, then the digest of every trial."""
    ref = outcomes[0]
    host_flat = ref.info.get("llvm_host_features", "")
    lines = []
    if ref.info:
        i = ref.info
        lines.append(f"host: {i['machine']} {i['llvm_host_cpu']}, {i['libc']}, Python "
                     f"{i['python']}, numpy {i['numpy']}, numba {i['numba']}, chasebook "
                     f"{i['chasebook']} ({i['chasebook_path']})")
    lines.append(f"case: {len(case.cells)} cells x {len(case.seeds)} seeds, {case.episodes} "
                 f"training + {case.eval_episodes} evaluation episodes per trial "
                 f"(cells: {', '.join(case.cells)})")
    diff = differences(outcomes)
    rows = [("variant", "result", "time", "numba target", "numpy dispatch on", "environment")]
    for o in outcomes:
        if o.skipped:
            result = f"skipped: {o.variant.skip}"
        elif o.error:
            result = "ERROR"
        elif o is ref:
            result = "reference"
        elif o.variant.name in diff:
            result = f"DIFFERS {len(diff[o.variant.name])}/{len(ref.digests)}"
        else:
            result = "equal"
        numba = (f"{o.info['numba_cpu']} {o.info.get('numba_isa', '')}" if o.info else "")
        numpy = ",".join(o.info.get("numpy_dispatch_on", [])) or ("baseline" if o.info else "")
        rows.append((o.variant.name, result, f"{o.seconds:.0f}s" if o.seconds else "",
                     numba, numpy, _env_text(o.variant, host_flat)))
    lines += _columns(rows)
    for o in outcomes:
        if o.error:
            lines.append(f"  {o.variant.name}: {o.error}")
    ran = [o for o in outcomes if not o.skipped and not o.error]
    if ref in ran and len(ran) > 1:
        lines.append("")
        lines.append("per-trial digests (first 12 hex digits; '=' equal to the host's, else the "
                     "digest and the episode where the step counts part, or 'steps equal' when "
                     "only other numbers differ)")
        rows = [("trial",) + tuple(o.variant.name for o in ran)]
        for t in ref.digests:
            row = [t, ref.digests[t][:12]]
            for o in ran[1:]:
                d = o.digests.get(t)
                if d == ref.digests[t]:
                    row.append("=")
                else:
                    ep = _first_parting(ref.steps[t], o.steps.get(t, []))
                    row.append(f"{(d or 'missing')[:12]} " + (f"@ep{ep}" if ep else
                                                              "steps equal"))
            rows.append(tuple(row))
        lines += _columns(rows)
    return "\n".join(lines)


def _columns(rows) -> list[str]:
    width = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    out = ["  ".join(c.ljust(width[i]) for i, c in enumerate(r)).rstrip() for r in rows]
    out.insert(1, "  ".join("-" * w for w in width))
    return out


# ------------------------------------------------------------------------------ command line
def _seeds(text: str) -> tuple[int, ...]:
    if "-" in text:
        lo, hi = (int(x) for x in text.split("-", 1))
        return tuple(range(lo, hi + 1))
    return tuple(int(x) for x in text.split(","))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--qemu", action="store_true",
                        help="run the tiny case under qemu-user's Nehalem and Haswell instead "
                             "of the default matrix (slow)")
    parser.add_argument("--qemu-binary", default=None, help="qemu-x86_64 to use (default: PATH)")
    parser.add_argument("--cells", default=None,
                        help=f"comma-separated cells of {', '.join(CELLS)} (default: all; "
                             f"with --qemu: {','.join(QEMU_CASE.cells)})")
    parser.add_argument("--seeds", default=None, help="A-B or A,B,... (default: 0-2; --qemu: 0)")
    parser.add_argument("--episodes", type=int, default=None,
                        help="training episodes per trial (default: 100; --qemu: 60)")
    parser.add_argument("--eval-episodes", type=int, default=None,
                        help="greedy evaluation episodes per trial (default: 20; --qemu: 5)")
    parser.add_argument("--extra", action="store_true",
                        help="add the variant 'x86-64-v2' (every layer masked at once) to the "
                             "default matrix")
    parser.add_argument("--variants", default=None,
                        help="comma-separated variant names to run (default: all; the host "
                             "always runs, as the reference)")
    parser.add_argument("--jobs", type=int, default=2, help="variants run at once (default: 2)")
    parser.add_argument("--timeout", type=float, default=None,
                        help="seconds per variant (default: 900; --qemu: 3600)")
    parser.add_argument("--python", default=sys.executable,
                        help="interpreter of the children (default: this one)")
    parser.add_argument("--json", default=None, metavar="PATH",
                        help="also write every variant's environment, machine and digests")
    parser.add_argument("--list", action="store_true", help="print the variants and exit")
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--probe", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)

    if args.probe:
        print(RESULT_MARK + json.dumps(machine_info()), flush=True)
        return 0
    if args.child is not None:
        print(RESULT_MARK + json.dumps(run_child(Case.from_json(args.child))), flush=True)
        return 0

    base = QEMU_CASE if args.qemu else DEFAULT_CASE
    cells = tuple(args.cells.split(",")) if args.cells else base.cells
    unknown = [c for c in cells if c not in CELLS]
    if unknown:
        parser.error(f"unknown cells {unknown}; known: {', '.join(CELLS)}")
    case = Case(cells, _seeds(args.seeds) if args.seeds else base.seeds,
                args.episodes or base.episodes, args.eval_episodes or base.eval_episodes)
    info = probe(args.python)
    variants = (qemu_variants(info, args.qemu_binary) if args.qemu
                else default_variants(info, extra=args.extra))
    if args.variants:
        keep = set(args.variants.split(",")) | {"host"}
        missing = keep - {v.name for v in variants}
        if missing:
            parser.error(f"unknown variants {sorted(missing)}; known: "
                         f"{', '.join(v.name for v in variants)}")
        variants = [v for v in variants if v.name in keep]
    if args.list:
        for v in variants:
            print(f"{v.name}: {v.description}" + (f"  [skipped: {v.skip}]" if v.skip else ""))
            for k, val in v.env.items():
                print(f"    {k}={val}")
            if v.wrapper:
                print(f"    command prefix: {' '.join(v.wrapper)}")
        return 0
    timeout = args.timeout or (3600 if args.qemu else 900)
    start = time.perf_counter()
    outcomes = run_matrix(variants, case, jobs=args.jobs, python=args.python, timeout=timeout)
    print(format_table(outcomes, case))
    print(f"\n{len(variants)} variants in {time.perf_counter() - start:.0f} s "
          f"({args.jobs} at a time)")
    if args.json:
        Path(args.json).write_text(json.dumps(
            {"case": json.loads(case.to_json()),
             "variants": [{"name": o.variant.name, "description": o.variant.description,
                           "env": o.variant.env, "wrapper": list(o.variant.wrapper),
                           "skip": o.variant.skip, "error": o.error, "seconds": o.seconds,
                           "info": o.info, "digests": o.digests, "steps": o.steps,
                           "eval_mean_steps": o.eval_mean}
                          for o in outcomes]}, indent=1))
    diff = differences(outcomes)
    if outcomes[0].error:
        print("the host variant failed: nothing to compare against", file=sys.stderr)
        return 2
    if diff:
        print(f"DIFFERENT BYTES: {', '.join(f'{k} ({len(v)} trials)' for k, v in diff.items())}")
        return 1
    if any(o.error for o in outcomes):
        return 2
    print("every variant that ran gives the host's bytes for every trial")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Where and with what a result was made: the machine record and the provenance files.

Every committed artefact under ``chasebook/data/`` has a provenance file beside it,
``<artefact>.provenance.json`` (``annealing_map.provenance.json`` for ``annealing_map.csv``, one
``headline_agents.provenance.json`` for the ten agents files), written by
:func:`write_provenance`: the command that made the artefact, the SHA-256 of each file it
covers, the UTC time, and :func:`machine_record` -- the package and library versions, the
operating system, the CPU and its features, both as the kernel reports them and as numba
compiles for them.  ``chasebook verify`` prints this record beside its own machine's.

The record is for people reading about a result, not an input of any computation: nothing in
the package reads it back to decide a number.  It holds no host name, user name or path.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from chasebook.base.backends import search_backend, step_backend
from chasebook.base.checks import check_type
from chasebook.base.version import __version__

__all__ = ["machine_record", "write_provenance", "file_sha256", "read_provenance",
           "provenance_path", "summary_line", "NUMERIC_ENVIRONMENT", "SUFFIX"]

SUFFIX = ".provenance.json"
"""the provenance file of ``data/<name>.<ext>`` is ``data/<name>.provenance.json``"""

NUMERIC_ENVIRONMENT = ("NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES", "NUMBA_ENABLE_AVX", "NUMBA_OPT",
                       "NUMBA_DISABLE_JIT", "NPY_DISABLE_CPU_FEATURES",
                       "NPY_ENABLE_CPU_FEATURES", "GLIBC_TUNABLES", "OPENBLAS_CORETYPE",
                       "MKL_CBWR")
"""environment variables that change which machine code computes a number; the record lists
those that are set (and every ``CHASEBOOK_*`` variable, the package's own switches)"""


def _cpuinfo() -> dict[str, str]:
    """The first processor's block of ``/proc/cpuinfo`` (empty where there is none)."""
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return {}
    info: dict[str, str] = {}
    for line in text.splitlines():
        if not line.strip():
            if info:
                break
            continue
        key, sep, value = line.partition(":")
        if sep:
            info.setdefault(key.strip(), value.strip())
    return info


def _cpu_model(info: dict[str, str]) -> str:
    for key in ("model name", "Model", "Hardware", "cpu model", "Processor"):
        if info.get(key):
            return info[key]
    if sys.platform == "darwin":
        try:
            out = subprocess.run(["sysctl", "-n", "machdep.cpu.brand_string"],
                                 capture_output=True, text=True, timeout=5)
            if out.returncode == 0 and out.stdout.strip():
                return out.stdout.strip()
        except (OSError, subprocess.SubprocessError):
            pass
    return platform.processor() or "unknown"


def _enabled(features: str) -> list[str]:
    """``"+avx,-avx512f,+sse2"`` (LLVM's feature string) -> ``["avx", "sse2"]``, sorted."""
    return sorted(f[1:] for f in features.split(",") if f.startswith("+"))


def _numba_target() -> dict[str, Any]:
    """The CPU numba compiles for: its host CPU, unless ``NUMBA_CPU_NAME`` /
    ``NUMBA_CPU_FEATURES`` name another (numba's own rule, read from numba's config)."""
    import llvmlite  # import cost: numba and llvmlite, only when a record is made
    import llvmlite.binding as ll
    import numba
    from numba.core import config
    from numba.core.codegen import get_host_cpu_features

    host_name = ll.get_host_cpu_name()
    host_features = get_host_cpu_features()        # numba's view (NUMBA_ENABLE_AVX applied)
    name = config.CPU_NAME if config.CPU_NAME is not None else host_name
    features = config.CPU_FEATURES if config.CPU_FEATURES is not None else host_features
    return {"numba": numba.__version__, "llvmlite": llvmlite.__version__,
            "llvm": ".".join(map(str, ll.llvm_version_info)),
            "host_cpu_name": host_name, "host_cpu_features": _enabled(host_features),
            "target_cpu_name": name, "target_cpu_features": _enabled(features),
            "target_from_environment": config.CPU_NAME is not None
            or config.CPU_FEATURES is not None}


def _numpy_simd() -> dict[str, Any]:
    """NumPy's SIMD dispatch on this machine: the build's baseline and the features it found
    and uses at run time (after ``NPY_DISABLE_CPU_FEATURES``)."""
    try:
        # NumPy >= 2 names this private module so
        from numpy._core import _multiarray_umath as umath
    except ImportError:                              # NumPy < 2
        try:
            from numpy.core import _multiarray_umath as umath
        except ImportError:
            return {}
    found = getattr(umath, "__cpu_features__", {})
    return {"baseline": list(getattr(umath, "__cpu_baseline__", [])),
            "dispatch": list(getattr(umath, "__cpu_dispatch__", [])),
            "found": sorted(k for k, v in found.items() if v)}


def machine_record() -> dict[str, Any]:
    """This machine and software, as a JSON-serialisable dict.

    Keys: ``chasebook``, ``python`` (version, implementation), ``numpy``, ``numpy_simd``
    (NumPy's SIMD baseline, dispatch targets and the features found at run time), ``numba``
    (numba, llvmlite and LLVM versions; the host CPU and features as LLVM sees them; the
    ``target_cpu_name`` and ``target_cpu_features`` numba compiles for, which
    ``NUMBA_CPU_NAME`` / ``NUMBA_CPU_FEATURES`` override), ``platform`` (system,
    machine, C library), ``cpu`` (model name and the kernel's feature flags, from
    ``/proc/cpuinfo`` on Linux), ``backends`` (the package's compiled or NumPy paths) and
    ``environment`` (the variables of :data:`NUMERIC_ENVIRONMENT` and ``CHASEBOOK_*`` that
    are set).
    """
    info = _cpuinfo()
    flags = info.get("flags") or info.get("Features") or ""
    libc = platform.libc_ver()
    environment = {k: v for k, v in sorted(os.environ.items())
                   if k in NUMERIC_ENVIRONMENT or k.startswith("CHASEBOOK_")}
    try:
        backends = {"search": search_backend(), "step": step_backend()}
    except ValueError as exc:                        # a bad CHASEBOOK_*_BACKEND value
        backends = {"error": str(exc)}
    return {
        "chasebook": __version__,
        "python": {"version": platform.python_version(),
                   "implementation": platform.python_implementation()},
        "numpy": np.__version__,
        "numpy_simd": _numpy_simd(),
        "numba": _numba_target(),
        "platform": {"system": platform.system(), "machine": platform.machine(),
                     "libc": " ".join(p for p in libc if p) or "unknown"},
        "cpu": {"model": _cpu_model(info), "flags": sorted(set(flags.split())),
                "logical_cpus": os.cpu_count()},
        "backends": backends,
        "environment": environment,
    }


def summary_line(record: dict[str, Any]) -> str:
    """One line of a :func:`machine_record`: CPU model, numba's target, OS and versions."""
    def get(*keys, default="?"):
        value: Any = record
        for k in keys:
            if not isinstance(value, dict) or k not in value:
                return default
            value = value[k]
        return value

    features = get("numba", "target_cpu_features", default=[])
    avx512 = any(str(f).startswith("avx512") for f in features)
    widest = ("AVX-512" if avx512 else "AVX2" if "avx2" in features
              else "AVX" if "avx" in features else "NEON" if "neon" in features
              else "no AVX")
    env = get("environment", default={})
    masked = f", with {', '.join(sorted(env))}" if env else ""
    return (f"{get('cpu', 'model')}; numba target {get('numba', 'target_cpu_name')} "
            f"({widest}{', FMA' if 'fma' in features else ''}); "
            f"{get('platform', 'system')} {get('platform', 'machine')}; "
            f"chasebook {get('chasebook')}, Python {get('python', 'version')}, "
            f"numpy {get('numpy')}, numba {get('numba', 'numba')}, "
            f"llvmlite {get('numba', 'llvmlite')}{masked}")


def provenance_path(artefact) -> Path:
    """The provenance file of an artefact: ``data/x.csv`` -> ``data/x.provenance.json`` (a
    name without a suffix, such as ``data/headline_agents`` for a set of files, gets
    ``.provenance.json`` appended)."""
    artefact = Path(artefact)
    stem = artefact.name[:-len(artefact.suffix)] if artefact.suffix in (
        ".csv", ".npz", ".json") else artefact.name
    return artefact.with_name(stem + SUFFIX)


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes, as hex digits (read in blocks of 1 MiB)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_provenance(path, command: str, extra: dict[str, Any] | None = None, *,
                     files: Iterable | None = None) -> Path:
    """Write the provenance file of the artefact ``path`` and return its path.

    ``command`` is the command that made the artefact (as documented, e.g. the one of
    :data:`chasebook.study.annealing.TABLES`); ``extra`` any JSON object (how it was run: workers,
    elapsed time, ...); ``files`` the files the record covers (default: ``path`` itself),
    each recorded by name with its SHA-256.  The record holds the UTC time and
    :func:`machine_record`; keys are sorted.
    """
    path = Path(path)
    check_type("command", command, str, "a non-empty string")
    if not command.strip():
        raise ValueError(f"command must be a non-empty string, got {command!r}")
    extra = check_type("extra", {} if extra is None else extra, dict)
    files = [path] if files is None else [Path(f) for f in files]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise FileNotFoundError(f"provenance of {path.name}: no such file(s) {missing}")
    now = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0)
    record = {"kind": "chasebook-provenance", "artefact": provenance_path(path).name[
              :-len(SUFFIX)], "command": command,
              "created_utc": now.isoformat().replace("+00:00", "Z"),
              "files": {f.name: file_sha256(f) for f in files},
              "machine": machine_record(), "extra": extra}
    try:
        text = json.dumps(record, indent=1, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"extra must be JSON-serialisable: {exc}") from None
    out = provenance_path(path)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    tmp.write_text(text + "\n")
    os.replace(tmp, out)
    return out


def read_provenance(path) -> dict[str, Any] | None:
    """The provenance record of the artefact ``path`` (None if it has none); ``ValueError``
    if the file is there but is not a provenance record."""
    target = provenance_path(path)
    if not target.is_file():
        return None
    try:
        record = json.loads(target.read_text())
    except (ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"{target}: not a readable provenance record: {exc}") from None
    if not isinstance(record, dict) or record.get("kind") != "chasebook-provenance":
        raise ValueError(f"{target}: not a chasebook provenance record")
    return record

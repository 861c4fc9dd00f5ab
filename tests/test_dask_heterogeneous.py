"""A heterogeneous Dask cluster, emulated: the sweep's table must not depend on the workers' CPUs.

The README promises the same ``trials.csv`` bit for bit "whatever the executor".  On a real
cluster the workers may have different CPUs; here a ``dask scheduler`` on 127.0.0.1 gets two
``dask worker`` processes whose numba generates code for different CPUs (a Haswell-class target
without AVX-512, and a Nehalem-class target without AVX and FMA; each with its own fresh
``NUMBA_CACHE_DIR``).  A small ``chasebook sweep --scheduler`` on that cluster (one trial per
task, so both workers take trials) must write the same table, byte for byte, as the same sweep
run locally on the host's own target.

Both cluster workers differ from the host's target, so whichever worker runs a trial, the
comparison sees a CPU dependence of that trial; the test checks that both workers are up with
the targets they were given, and import the same chasebook as the host, before the sweep
starts.  Every process is started here, bound to 127.0.0.1, run in the test's temporary
directory and stopped in ``finally`` (terminate, then kill after a bounded wait); the scheduler
also stops itself when idle and the workers when the scheduler is gone.
"""

from __future__ import annotations

import importlib.util
import os
import platform
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed", reason="Dask's distributed is not installed "
                    "(pip install 'chasebook[dask]')")
pytest.importorskip("pandas", reason="the sweep needs pandas (pip install 'chasebook[sweep]')")

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not (sys.platform.startswith("linux")
                            and platform.machine() in ("x86_64", "AMD64")),
                       reason="the emulated CPU targets are x86-64 ones (Linux)"),
]

TOOL = Path(__file__).resolve().parent.parent / "tools" / "cross_machine.py"

SWEEP_ARGS = ["--config", "headline", "--set", "eta=0.1,0.5", "--set", "anneal=True",
              "--set", "gamma=0.996", "--seeds", "0-2", "--episodes", "100",
              "--eval-episodes", "20", "--batch", "1", "--no-progress"]
"""2 annealed cells (eta_0 = 0.1 and 0.5, gamma = 0.996) x 3 seeds, 100 episodes each: today's
CPU dependence parts trials within that (``tools/cross_machine.py``)"""

START_TIMEOUT = 120      # seconds for the scheduler to listen and both workers to register
SWEEP_TIMEOUT = 900      # seconds for one sweep (numba compiles in each worker first)


def _tool():
    """``tools/cross_machine.py`` as a module (loaded once per session)."""
    if "cross_machine" not in sys.modules:
        spec = importlib.util.spec_from_file_location("cross_machine", TOOL)
        module = importlib.util.module_from_spec(spec)
        sys.modules["cross_machine"] = module          # dataclasses look their module up
        spec.loader.exec_module(module)
    return sys.modules["cross_machine"]


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env(cm, tmp_path: Path, name: str, extra: dict) -> dict:
    """The inherited environment without the matrix's variables, plus ``extra`` and a fresh
    numba cache of its own."""
    cache = tmp_path / f"numba-cache-{name}"
    cache.mkdir()
    return cm.base_env() | extra | {"NUMBA_CACHE_DIR": str(cache)}


def _stop(procs) -> None:
    for p in procs:
        if p.poll() is None:
            p.terminate()
    deadline = time.monotonic() + 20
    for p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=10)


def _sweep(out: Path, env: dict, *extra) -> subprocess.CompletedProcess:
    done = subprocess.run([sys.executable, "-m", "chasebook.cli", "sweep", *SWEEP_ARGS,
                           "--out", str(out), *extra], env=env, cwd=out.parent,
                          capture_output=True, text=True, timeout=SWEEP_TIMEOUT)
    assert done.returncode == 0, f"sweep {extra} failed:\n{done.stdout}\n{done.stderr[-3000:]}"
    return done


def test_a_sweep_on_workers_with_different_cpus_writes_the_local_table(tmp_path):
    from distributed import Client

    cm = _tool()
    host = cm.probe()
    no512, _ = cm.features_without(host["llvm_host_features"], cm.AVX512_PREFIXES)
    noavx, _ = cm.features_without(host["llvm_host_features"], cm.AVX_PREFIXES)
    targets = {"haswell": {"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": no512},
               "nehalem": {"NUMBA_CPU_NAME": "nehalem", "NUMBA_CPU_FEATURES": noavx}}

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = []
    logs = []
    start = time.perf_counter()
    try:
        log = open(tmp_path / "scheduler.log", "w")
        logs.append(log)
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
             "--port", str(port), "--no-dashboard", "--idle-timeout", "1800"],
            env=_env(cm, tmp_path, "scheduler", {}), cwd=tmp_path, stdout=log,
            stderr=subprocess.STDOUT))
        for name, target in targets.items():
            log = open(tmp_path / f"worker-{name}.log", "w")
            logs.append(log)
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address,
                 "--name", name, "--host", "127.0.0.1", "--nthreads", "1", "--nworkers", "1",
                 "--no-nanny", "--no-dashboard", "--death-timeout", "60",
                 "--local-directory", str(tmp_path / f"dask-{name}")],
                env=_env(cm, tmp_path, name, target), cwd=tmp_path, stdout=log,
                stderr=subprocess.STDOUT))

        # the cluster is up, each worker runs with the target it was given and imports the
        # chasebook the host's probe imported (every process runs in tmp_path, so none picks
        # up a package from the caller's working directory)
        with Client(address, timeout=START_TIMEOUT) as client:
            client.wait_for_workers(len(targets), timeout=START_TIMEOUT)
            seen = client.run(lambda: (os.environ.get("NUMBA_CPU_NAME"), str(
                Path(__import__("chasebook").__file__).resolve().parent)))
        assert sorted(cpu for cpu, _ in seen.values()) == sorted(targets), seen
        assert {path for _, path in seen.values()} == {host["chasebook_path"]}, seen

        _sweep(tmp_path / "cluster", _env(cm, tmp_path, "client", {}), "--scheduler", address)
        cluster_s = time.perf_counter() - start
        _sweep(tmp_path / "local", _env(cm, tmp_path, "local", {}), "--workers", "2")
    finally:
        _stop(procs)
        for log in logs:
            log.close()
    print(f"cluster sweep (incl. start-up) {cluster_s:.0f} s, both sweeps "
          f"{time.perf_counter() - start:.0f} s")

    local = (tmp_path / "local" / "trials.csv").read_bytes()
    cluster = (tmp_path / "cluster" / "trials.csv").read_bytes()
    if local != cluster:
        import pandas as pd

        a = pd.read_csv(tmp_path / "local" / "trials.csv")
        b = pd.read_csv(tmp_path / "cluster" / "trials.csv")
        columns = [c for c in a.columns if c in b.columns and not a[c].equals(b[c])]
        differ = (a[columns] != b[columns]).any(axis=1) if columns else a["seed"] != a["seed"]
        trials = [f"{r.cell_name} seed {r.seed}" for r in a[differ].itertuples()]
        pytest.fail(f"the table of the heterogeneous cluster differs from the local one: "
                    f"{len(trials)} of {len(a)} trials ({'; '.join(trials)}), in the columns "
                    f"{columns}")

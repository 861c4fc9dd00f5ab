"""Same seeds, same bytes, on every emulated machine (issue 17, ``tools/cross_machine.py``).

Short trials (3 cells -- the map's constant eta = 0.1, the paper's annealing, eta_0 = 0.5
annealed -- x 3 seeds x 100 episodes, then 20 greedy evaluation episodes) run in a subprocess
per variant: the host; numba targeting a Haswell without AVX-512 and a Nehalem without AVX/FMA;
NumPy's dispatch without its AVX-512 targets, then without AVX2/FMA3 too; the C library without
its FMA/AVX2 variants.  Each variant has a fresh numba cache.  Every trial's SHA-256 over all its
numbers must be the host's under every variant.  ``make test-machines`` runs the same matrix
with a printed table; ``make test-qemu`` the qemu-user case.
"""

from __future__ import annotations

import importlib.util
import platform
import sys
import time
from pathlib import Path

import pytest

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not (sys.platform.startswith("linux")
                            and platform.machine() in ("x86_64", "AMD64")),
                       reason="the emulated machines are x86-64 CPUs (Linux); elsewhere the "
                              "host's own math libraries are the other machine"),
]

TOOL = Path(__file__).resolve().parent.parent / "tools" / "cross_machine.py"


def _tool():
    """``tools/cross_machine.py`` as a module (loaded once per session)."""
    if "cross_machine" not in sys.modules:
        spec = importlib.util.spec_from_file_location("cross_machine", TOOL)
        module = importlib.util.module_from_spec(spec)
        sys.modules["cross_machine"] = module          # dataclasses look their module up
        spec.loader.exec_module(module)
    return sys.modules["cross_machine"]


def test_every_emulated_machine_gives_the_hosts_bytes():
    cm = _tool()
    start = time.perf_counter()
    variants = cm.default_variants(cm.probe())
    outcomes = cm.run_matrix(variants, cm.DEFAULT_CASE, jobs=2)
    table = cm.format_table(outcomes, cm.DEFAULT_CASE)
    print(table)
    print(f"{len(variants)} variants in {time.perf_counter() - start:.0f} s")

    errors = {o.variant.name: o.error for o in outcomes if o.error}
    assert not errors, f"variants failed to run:\n{table}"
    # numba's and NumPy's variants run on every x86-64 Linux; the C library's needs glibc >= 2.33
    # (a tunable whose effect it can check) and is skipped elsewhere with its reason in the table
    skipped = {o.variant.name: o.variant.skip for o in outcomes
               if o.skipped and not o.variant.name.startswith("glibc")}
    assert not skipped, f"variants that must run on x86-64 Linux were skipped: {skipped}"
    assert len(outcomes[0].digests) == len(cm.DEFAULT_CASE.trials())
    differ = cm.differences(outcomes)
    assert not differ, ("results depend on the (emulated) CPU: "
                        + "; ".join(f"{k}: {len(v)} of {len(outcomes[0].digests)} trials"
                                    for k, v in differ.items())
                        + f"\n{table}")

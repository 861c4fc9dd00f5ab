"""The machine record and the provenance files beside the committed artefacts."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys

import pytest

from chasebook.base import provenance
from chasebook.base.provenance import (machine_record, provenance_path, read_provenance,
                                       summary_line, write_provenance)


def test_machine_record_is_json_and_names_versions_and_cpu():
    import numba
    import numpy

    record = machine_record()
    assert json.loads(json.dumps(record, allow_nan=False)) == record
    assert record["numpy"] == numpy.__version__
    assert record["numba"]["numba"] == numba.__version__
    for key in ("llvmlite", "host_cpu_name", "target_cpu_name", "target_cpu_features"):
        assert key in record["numba"]
    assert record["platform"]["machine"] and record["python"]["version"]
    assert record["cpu"]["model"]
    if sys.platform.startswith("linux") and record["platform"]["machine"] == "x86_64":
        assert "sse2" in record["cpu"]["flags"] and "sse2" in record["numba"]["host_cpu_features"]
    line = summary_line(record)
    assert record["cpu"]["model"] in line and record["numba"]["target_cpu_name"] in line


def test_record_reports_the_target_numba_is_told_to_compile_for():
    """NUMBA_CPU_NAME / NUMBA_CPU_FEATURES change the target numba compiles for: the record
    says so (and lists the variables), while the host stays the host."""
    env = dict(os.environ, NUMBA_CPU_NAME="haswell", NUMBA_CPU_FEATURES="+avx,+avx2,+fma,-avx512f")
    code = ("import json; from chasebook.base.provenance import machine_record; "
            "print(json.dumps(machine_record()))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout
    record = json.loads(out)
    assert record["numba"]["target_cpu_name"] == "haswell"
    assert record["numba"]["target_cpu_features"] == ["avx", "avx2", "fma"]
    assert record["numba"]["target_from_environment"] is True
    assert record["environment"]["NUMBA_CPU_NAME"] == "haswell"
    assert "haswell (AVX2, FMA)" in summary_line(record)
    here = machine_record()
    assert record["numba"]["host_cpu_name"] == here["numba"]["host_cpu_name"]


def test_write_provenance_beside_the_artefact(tmp_path):
    table = tmp_path / "annealing_map_rho0.1.csv"
    table.write_text("cell,seed\n0,0\n")
    path = write_provenance(table, "chasebook sweep --out x", {"workers": 2})
    assert path == tmp_path / "annealing_map_rho0.1.provenance.json"
    text = path.read_text()
    record = json.loads(text)
    assert text == json.dumps(record, indent=1, sort_keys=True) + "\n"      # sorted keys
    assert record["artefact"] == "annealing_map_rho0.1"
    assert record["command"] == "chasebook sweep --out x" and record["extra"] == {"workers": 2}
    assert record["created_utc"].endswith("Z") and "T" in record["created_utc"]
    assert record["files"] == {table.name: hashlib.sha256(table.read_bytes()).hexdigest()}
    assert record["machine"]["chasebook"] == machine_record()["chasebook"]
    assert read_provenance(table) == record
    assert str(tmp_path) not in text                                  # no machine paths


def test_one_record_for_a_set_of_files(tmp_path):
    files = [tmp_path / f"headline_agents_seed{s}.npz" for s in range(3)]
    for f in files:
        f.write_bytes(f.name.encode())
    path = write_provenance(tmp_path / "headline_agents", "chasebook train", files=files)
    assert path.name == "headline_agents.provenance.json"
    assert sorted(read_provenance(tmp_path / "headline_agents")["files"]) == [f.name for f in files]


def test_provenance_errors_name_what_is_wrong(tmp_path):
    table = tmp_path / "t.csv"
    table.write_text("x\n")
    with pytest.raises(ValueError, match="command must be a non-empty string"):
        write_provenance(table, " ")
    with pytest.raises(FileNotFoundError, match="missing.csv"):
        write_provenance(tmp_path / "missing.csv", "cmd")
    with pytest.raises(ValueError, match="JSON-serialisable"):
        write_provenance(table, "cmd", {"x": object()})
    assert read_provenance(table) is None
    provenance_path(table).write_text('{"kind": "other"}')
    with pytest.raises(ValueError, match="not a chasebook provenance record"):
        read_provenance(table)
    provenance_path(table).write_text("{")
    with pytest.raises(ValueError, match="not a readable provenance record"):
        read_provenance(table)


def test_environment_lists_only_the_numeric_switches(monkeypatch):
    monkeypatch.setenv("NPY_DISABLE_CPU_FEATURES", "AVX512F")
    monkeypatch.setenv("SOME_TOKEN", "secret")
    env = machine_record()["environment"]
    assert env["NPY_DISABLE_CPU_FEATURES"] == "AVX512F" and "SOME_TOKEN" not in env
    assert set(env) <= set(provenance.NUMERIC_ENVIRONMENT) | {
        k for k in env if k.startswith("CHASEBOOK_")}

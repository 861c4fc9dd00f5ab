"""The resumable store of a sweep: the manifest, the atomic per-trial entries with their
checksums (the layout is in :mod:`chasebook.study.sweep`)."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

from chasebook.base.config import ChaseConfig
from chasebook.base.provenance import file_sha256
from chasebook.base.version import __version__
from chasebook.learning.io import FORMAT_VERSION, save_agents, save_result
from chasebook.study.sweep.grid import Grid
from chasebook.study.sweep.measures import MEASURES

__all__ = ["STORE_FORMAT", "SweepStore", "atomic_write", "canonical_json"]

STORE_FORMAT = 3
"""version of the store layout and of the measures (2: the collapse flag decided by the
evaluation; 3: the manifest keeps the axis order); a store of another version is refused"""


def atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def canonical_json(obj) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()


class SweepStore:
    """The directory of one sweep (its layout is in :mod:`chasebook.study.sweep`)."""

    def __init__(self, path):
        self.path = Path(path)
        self.manifest_path = self.path / "manifest.json"
        self.log_path = self.path / "log.jsonl"

    # manifest ---------------------------------------------------------------------------
    @staticmethod
    def make_manifest(grid: Grid, seeds, eval_episodes: int, eval_seed: int,
                      window: int) -> dict[str, Any]:
        body = {"kind": "chasebook-sweep", "format": STORE_FORMAT, "chasebook": __version__,
                "npz_format": FORMAT_VERSION,
                "grid": grid.to_dict(), "cell_hashes": list(grid.hashes),
                "seeds": sorted(int(s) for s in seeds), "eval_episodes": int(eval_episodes),
                "eval_seed": int(eval_seed), "window": int(window)}
        body["hash"] = hashlib.sha256(canonical_json(body)).hexdigest()
        return body

    def read_manifest(self) -> dict[str, Any] | None:
        if not self.manifest_path.exists():
            return None
        try:
            manifest = json.loads(self.manifest_path.read_text())
            if not isinstance(manifest, dict):
                raise ValueError("not a JSON object")
        except (ValueError, UnicodeDecodeError) as exc:
            raise ValueError(f"{self.manifest_path}: corrupted sweep manifest: {exc}") from None
        if manifest.get("kind") != "chasebook-sweep":
            raise ValueError(f"{self.manifest_path}: not a chasebook sweep manifest")
        return manifest

    def open(self, manifest: dict[str, Any]) -> None:
        """Create the store with ``manifest``, or check that an existing one matches it."""
        existing = self.read_manifest()
        if existing is None:
            if self.path.exists() and not self.path.is_dir():
                raise ValueError(f"{self.path}: exists and is not a directory")
            if self.path.is_dir() and any(self.path.iterdir()):
                raise ValueError(f"{self.path}: not empty and holds no sweep manifest; "
                                 f"refusing to use it as a sweep store")
            self.path.mkdir(parents=True, exist_ok=True)
            atomic_write(self.manifest_path, json.dumps(manifest, indent=1,
                                                         sort_keys=True).encode() + b"\n")
            return
        if existing.get("hash") == manifest["hash"] and existing == manifest:
            return
        what = {"format": "store format", "chasebook": "package version",
                "npz_format": "npz file format",
                "grid": "grid", "cell_hashes": "grid", "seeds": "seeds",
                "eval_episodes": "evaluation episodes", "eval_seed": "evaluation seed",
                "window": "window"}
        differ = sorted({label for key, label in what.items()
                         if existing.get(key) != manifest.get(key)}) or ["manifest hash"]
        detail = ""
        if "package version" in differ:
            detail = (f" (store: chasebook {existing.get('chasebook')}, this is "
                      f"{manifest['chasebook']})")
        raise ValueError(f"{self.path}: the store was made for another sweep (different "
                         f"{', '.join(differ)}){detail}; use a new --out directory")

    # entries ----------------------------------------------------------------------------
    def _stem(self, chash: str, seed: int) -> Path:
        return self.path / "trials" / chash / f"seed{int(seed)}"

    def row_path(self, chash: str, seed: int) -> Path:
        return self._stem(chash, seed).with_suffix(".json")

    def result_path(self, chash: str, seed: int) -> Path:
        return self._stem(chash, seed).with_suffix(".result.npz")

    def agents_path(self, chash: str, seed: int) -> Path:
        return self._stem(chash, seed).with_suffix(".agents.npz")

    def write_trial(self, chash: str, seed: int, config: ChaseConfig, measures: dict,
                    wall_time: float, result, run: str, manifest_hash: str) -> dict:
        """Write one finished trial: both npz files, then its row (the completion mark)."""
        result_path = self.result_path(chash, seed)
        agents_path = self.agents_path(chash, seed)
        result_path.parent.mkdir(parents=True, exist_ok=True)
        save_result(result_path, result)
        save_agents(agents_path, result.agents(), config, seed=int(seed))
        row = {"format": STORE_FORMAT, "config_hash": chash, "seed": int(seed),
               "manifest": manifest_hash, "measures": measures,
               "wall_time_s": float(wall_time), "run": run,
               "files": {"result": [result_path.name, file_sha256(result_path)],
                         "agents": [agents_path.name, file_sha256(agents_path)]}}
        row["checksum"] = hashlib.sha256(canonical_json(row)).hexdigest()
        atomic_write(self.row_path(chash, seed), canonical_json(row) + b"\n")
        return row

    def read_trial(self, chash: str, seed: int, manifest_hash: str) -> dict | None:
        """The row of a finished trial, or None if it is missing or cannot be trusted."""
        path = self.row_path(chash, seed)
        if not path.exists():
            return None
        try:
            row = json.loads(path.read_text())
            checksum = row.pop("checksum")
            if hashlib.sha256(canonical_json(row)).hexdigest() != checksum:
                return None
            if (row["format"] != STORE_FORMAT or row["config_hash"] != chash
                    or row["seed"] != int(seed) or row["manifest"] != manifest_hash):
                return None
            for name, digest in row["files"].values():
                f = path.parent / name
                if not f.is_file() or file_sha256(f) != digest:
                    return None
            if set(row["measures"]) != set(MEASURES):
                return None
        except (ValueError, KeyError, TypeError, AttributeError, UnicodeDecodeError, OSError):
            return None
        return row

    def discard_trial(self, chash: str, seed: int) -> None:
        for p in (self.row_path(chash, seed), self.result_path(chash, seed),
                  self.agents_path(chash, seed)):
            if p.exists():
                p.unlink()

    def log(self, entry: dict) -> None:
        with open(self.log_path, "a") as f:
            f.write(json.dumps(entry, sort_keys=True) + "\n")
            f.flush()
            os.fsync(f.fileno())

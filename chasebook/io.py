"""Saving and loading trained agents and training results (npz with JSON metadata).

Every file holds numpy arrays plus one ``__meta__`` entry, a JSON document with the file's
``kind``, the chasebook ``format`` version, the package version, the configuration and the seed.
Loading checks all of it: a truncated, corrupted, foreign or mismatched file raises
``ValueError`` saying what is wrong.  Arrays are stored exactly (float64), so a round trip gives
the same Q values bit for bit.
"""

from __future__ import annotations

import io as _io
import json
import os
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from chasebook._version import __version__
from chasebook.config import ChaseConfig
from chasebook.ngnet import NGnet
from chasebook.qlearning import INPUT_DIM, QAgent
from chasebook.training import TrainResult

__all__ = ["save_agents", "load_agents", "save_result", "load_result", "FORMAT_VERSION"]

FORMAT_VERSION = 1

_RESULT_ARRAYS = ("steps", "captured", "eta", "returns", "mean_abs_td", "alpha_floor_hits",
                  "snapshot_episodes", "snapshot_centres", "snapshot_alphas", "snapshot_weights")


def _write(path, kind: str, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> Path:
    path = Path(path)
    document = {"kind": kind, "format": FORMAT_VERSION, "chasebook": __version__, **meta}
    payload = dict(arrays)
    payload["__meta__"] = np.frombuffer(json.dumps(document, sort_keys=True).encode(), np.uint8)
    # np.savez stamps each member with the current time; members written here carry a fixed
    # date, so the same content always gives the same bytes (committed artefacts are checked
    # byte for byte against a regeneration from their seeds).
    buffer = _io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(payload):
            member = _io.BytesIO()
            np.lib.format.write_array(member, np.ascontiguousarray(payload[name]),
                                      allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, member.getvalue())
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(buffer.getvalue())
    os.replace(tmp, path)
    return path


def _read(path, kind: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError,
            NotImplementedError, RuntimeError) as exc:
        raise ValueError(f"{path}: not a readable chasebook file (truncated or corrupted?): "
                         f"{exc}") from exc
    if "__meta__" not in arrays:
        raise ValueError(f"{path}: not a chasebook file (no __meta__ entry)")
    try:
        meta = json.loads(arrays.pop("__meta__").tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: corrupted metadata: {exc}") from exc
    if not isinstance(meta, dict):
        raise ValueError(f"{path}: corrupted metadata: expected a JSON object, got "
                         f"{type(meta).__name__}")
    if meta.get("kind") != kind:
        raise ValueError(f"{path}: holds {meta.get('kind')!r}, expected {kind!r}")
    if meta.get("format") != FORMAT_VERSION:
        raise ValueError(f"{path}: format version {meta.get('format')!r}, this chasebook reads "
                         f"version {FORMAT_VERSION}")
    return arrays, meta


def _config(meta, path) -> ChaseConfig:
    try:
        return ChaseConfig.from_dict(meta["config"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path}: invalid configuration in metadata: {exc}") from exc


def save_agents(path, agents, config: ChaseConfig, *, seed: int | None = None,
                extra: dict[str, Any] | None = None) -> Path:
    """Save chasers A and B (two :class:`QAgent`) with their configuration and seed."""
    agents = list(agents)
    if len(agents) != 2:
        raise ValueError(f"expected two agents (A, B), got {len(agents)}")
    arrays = {}
    for name, agent in zip("AB", agents):
        for key, value in agent.net.state_dict().items():
            arrays[f"{name}_{key}"] = value
    meta = {"config": config.to_dict(), "seed": seed, "extra": extra or {}}
    return _write(path, "agents", arrays, meta)


def load_agents(path) -> tuple[tuple[QAgent, QAgent], dict[str, Any]]:
    """Load what :func:`save_agents` wrote: ``((agent_A, agent_B), metadata)``."""
    arrays, meta = _read(path, "agents")
    config = _config(meta, path)
    agents = []
    for name in "AB":
        state = {key: arrays.get(f"{name}_{key}") for key in ("centres", "alphas", "weights")}
        missing = [k for k, v in state.items() if v is None]
        if missing:
            raise ValueError(f"{path}: agent {name} is missing {missing}")
        expected = {"centres": (config.n_units, INPUT_DIM), "alphas": (config.n_units,),
                    "weights": (config.n_units, 1)}
        for key, shape in expected.items():
            if state[key].shape != shape:
                raise ValueError(f"{path}: agent {name} {key} has shape {state[key].shape}, the "
                                 f"configuration needs {shape}")
        try:
            agents.append(QAgent(config, NGnet.from_state_dict(state)))
        except ValueError as exc:
            raise ValueError(f"{path}: agent {name}: {exc}") from exc
    meta["config"] = config
    return tuple(agents), meta


def save_result(path, result) -> Path:
    """Save a :class:`chasebook.training.TrainResult`."""
    arrays = {name: getattr(result, name) for name in _RESULT_ARRAYS}
    meta = {"config": result.config.to_dict(), "seed": int(result.seed)}
    return _write(path, "train_result", arrays, meta)


def load_result(path):
    """Load a :class:`chasebook.training.TrainResult` written by :func:`save_result`."""
    arrays, meta = _read(path, "train_result")
    missing = [name for name in _RESULT_ARRAYS if name not in arrays]
    if missing:
        raise ValueError(f"{path}: result is missing {missing}")
    config = _config(meta, path)
    n = arrays["steps"].shape
    for name in ("captured", "eta", "returns", "mean_abs_td", "alpha_floor_hits"):
        if arrays[name].shape != n:
            raise ValueError(f"{path}: {name} has shape {arrays[name].shape}, steps has {n}")
    snaps = arrays["snapshot_episodes"].shape
    m = config.n_units
    expected = {"snapshot_centres": snaps + (2, m, INPUT_DIM), "snapshot_alphas": snaps + (2, m),
                "snapshot_weights": snaps + (2, m, 1)}
    for name, shape in expected.items():
        if arrays[name].shape != shape:
            raise ValueError(f"{path}: {name} has shape {arrays[name].shape}, the configuration "
                             f"needs {shape}")
    try:
        seed = int(meta["seed"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path}: metadata has no valid seed: {exc!r}") from exc
    return TrainResult(config=config, seed=seed,
                       **{name: arrays[name] for name in _RESULT_ARRAYS})

"""Saving and loading trained agents and training results (npz with JSON metadata).

Every file is a zip of ``.npy`` members, as :func:`numpy.load` reads it: the arrays plus one
``__meta__`` member, a JSON document with the file's ``kind``, the chasebook ``format`` version,
the package version, the configuration (every field) and the seed.  The zip comment holds a
SHA-256 digest of every member's name and bytes, written at save and checked at load, so that any
corruption of the content (a single flipped bit included) is detected; a change to the zip
bookkeeping that leaves the content intact (a member's date, say) loads the same data.

Loading then validates the content: the right members, dtype float64 (int, bool where the data
are counts and flags), the shapes the configuration needs, finite values, positive inverse
variances, step counts within the configuration's cap.  Every failure is a ``ValueError`` saying
what is wrong (``OSError`` for the file system).  Saving checks the same, so that a file written
is a file that loads; it writes a temporary file beside the target and renames it, removing the
temporary file on any failure.  Arrays are stored exactly (float64), so a round trip gives the
same Q values bit for bit, and the same content always gives the same bytes.

Files of format version 1 (written before the digest existed) carry no checksum and are refused;
regenerate them from their seed (agents: ``chasebook train``).
"""

from __future__ import annotations

import hashlib
import io as _io
import json
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from chasebook.base.checks import check_seed, check_type, is_int
from chasebook.base.config import ChaseConfig, check_config
from chasebook.base.version import __version__
from chasebook.learner.qlearning import INPUT_DIM, QAgent
from chasebook.learning.training import TrainResult, snapshot_schedule
from chasebook.model.ngnet import NGnet

__all__ = ["save_agents", "load_agents", "save_result", "load_result", "FORMAT_VERSION"]

FORMAT_VERSION = 2
"""Version 2 added the SHA-256 digest of the content (the zip comment)."""

_DIGEST_PREFIX = b"chasebook-sha256:"
_META = "__meta__"
_AGENT_KEYS = ("centres", "alphas", "weights")
_RESULT_ARRAYS = ("steps", "captured", "eta", "returns", "mean_abs_td", "alpha_floor_hits",
                  "snapshot_episodes", "snapshot_centres", "snapshot_alphas", "snapshot_weights")
_FIXED_DATE = (1980, 1, 1, 0, 0, 0)


# ------------------------------------------------------------------------------- the archive
def _digest(members: dict[str, bytes]) -> str:
    """SHA-256 over every member's name and bytes, in name order."""
    sha = hashlib.sha256()
    for name in sorted(members):
        raw = members[name]
        sha.update(name.encode("utf-8") + b"\0" + len(raw).to_bytes(8, "little") + raw)
    return sha.hexdigest()


def _npy_bytes(array: np.ndarray) -> bytes:
    member = _io.BytesIO()
    np.lib.format.write_array(member, np.ascontiguousarray(array), allow_pickle=False)
    return member.getvalue()


def _write_document(path, arrays: dict[str, np.ndarray], document: Any) -> Path:
    """Write ``arrays`` and the JSON ``document`` as a chasebook file (no content checks)."""
    members = {f"{name}.npy": _npy_bytes(array) for name, array in arrays.items()}
    meta = json.dumps(document, sort_keys=True, allow_nan=False).encode()
    members[f"{_META}.npy"] = _npy_bytes(np.frombuffer(meta, np.uint8))
    return _write_members(path, members)


def _write_members(path, members: dict[str, bytes]) -> Path:
    """Write the members (name -> bytes) as a zip with their digest in the comment."""
    path = Path(path)
    # np.savez stamps each member with the current time; members written here carry a fixed
    # date, so the same content always gives the same bytes (committed artefacts are checked
    # byte for byte against a regeneration from their seeds).
    buffer = _io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(members):
            info = zipfile.ZipInfo(name, date_time=_FIXED_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, members[name])
        archive.comment = _DIGEST_PREFIX + _digest(members).encode()
    _replace_atomically(path, buffer.getvalue())
    return path


def _replace_atomically(path: Path, data: bytes) -> None:
    if path.is_dir():
        raise IsADirectoryError(f"{path}: is a directory, not a file name to save to")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _read_members(path: Path, raw: bytes) -> dict[str, bytes]:
    """Every member's bytes, read to the end (zip CRC checked) and verified against the digest."""
    if not raw:
        raise ValueError(f"{path}: not a readable chasebook file (truncated or corrupted?): "
                         f"the file is empty")
    if not raw.startswith(b"PK\x03\x04"):
        raise ValueError(f"{path}: not a readable chasebook file (not a zip archive; it starts "
                         f"with {raw[:8]!r})")
    try:
        with zipfile.ZipFile(_io.BytesIO(raw)) as archive:
            infos = archive.infolist()
            names = [info.filename for info in infos]
            if len(set(names)) != len(names):
                raise ValueError("a member name appears twice")
            members = {info.filename: archive.read(info) for info in infos}
            comment = archive.comment
    except ValueError as exc:
        raise ValueError(f"{path}: not a readable chasebook file (truncated or corrupted?): "
                         f"{exc}") from None
    except Exception as exc:  # noqa: BLE001 -- zipfile and zlib raise many kinds on bad bytes
        raise ValueError(f"{path}: not a readable chasebook file (truncated or corrupted?): "
                         f"{type(exc).__name__}: {exc}") from None
    end = len(raw) - 22 - len(comment)          # the end-of-archive record, then the comment
    if end < 0 or raw[end:end + 4] != b"PK\x05\x06":
        raise ValueError(f"{path}: not a readable chasebook file (truncated or corrupted?): "
                         f"bytes after the end of the archive")
    if not comment.startswith(_DIGEST_PREFIX):
        _refuse_unverified(path, members)
    stored = comment[len(_DIGEST_PREFIX):]
    if stored != _digest(members).encode():
        raise ValueError(f"{path}: corrupted: the content does not match its SHA-256 digest "
                         f"(a changed byte, or a file edited outside chasebook)")
    return members


def _refuse_unverified(path: Path, members: dict[str, bytes]):
    """A zip without a digest: say what it is, and refuse it."""
    if f"{_META}.npy" not in members:
        raise ValueError(f"{path}: not a chasebook file (no {_META} entry and no checksum)")
    try:
        document = json.loads(_parse_npy(path, f"{_META}.npy", members[f"{_META}.npy"])
                              .tobytes().decode())
        version = document.get("format") if isinstance(document, dict) else None
    except ValueError:
        version = None
    if version == 1:
        raise ValueError(f"{path}: chasebook file format version 1 carries no checksum, so its "
                         f"content cannot be verified; this chasebook reads version "
                         f"{FORMAT_VERSION}: regenerate the file from its seed")
    raise ValueError(f"{path}: not a chasebook file, or corrupted: no checksum")


def _parse_npy(path: Path, name: str, raw: bytes) -> np.ndarray:
    """One ``.npy`` member, which must be exactly one array (no pickles, no trailing bytes)."""
    stream = _io.BytesIO(raw)
    try:
        array = np.lib.format.read_array(stream, allow_pickle=False)
    except Exception as exc:  # noqa: BLE001 -- numpy's header parser raises many kinds
        raise ValueError(f"{path}: member {name} is not a readable array: "
                         f"{type(exc).__name__}: {exc}") from None
    if stream.tell() != len(raw):
        raise ValueError(f"{path}: member {name} has {len(raw) - stream.tell()} bytes after its "
                         f"array")
    return array


def _read(path, kind: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path}: no such file")
    if path.is_dir():
        raise ValueError(f"{path}: is a directory, not a chasebook file")
    raw = path.read_bytes()                       # OSError (permissions, ...) passes through
    members = _read_members(path, raw)
    bad = sorted(name for name in members if not name.endswith(".npy"))
    if bad:
        raise ValueError(f"{path}: unexpected member(s) {bad} (a chasebook file holds .npy "
                         f"arrays only)")
    arrays = {name[:-4]: _parse_npy(path, name, data) for name, data in members.items()}
    if _META not in arrays:
        raise ValueError(f"{path}: not a chasebook file (no {_META} entry)")
    meta_array = arrays.pop(_META)
    if meta_array.dtype != np.uint8 or meta_array.ndim != 1:
        raise ValueError(f"{path}: corrupted metadata: expected JSON bytes, got an array of "
                         f"dtype {meta_array.dtype} and shape {meta_array.shape}")
    try:
        meta = json.loads(meta_array.tobytes().decode(), parse_constant=_no_constant)
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ValueError(f"{path}: corrupted metadata: {exc}") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{path}: corrupted metadata: expected a JSON object, got "
                         f"{type(meta).__name__}")
    if meta.get("kind") != kind:
        raise ValueError(f"{path}: holds {meta.get('kind')!r}, expected {kind!r}")
    if meta.get("format") != FORMAT_VERSION:
        raise ValueError(f"{path}: format version {meta.get('format')!r}, this chasebook reads "
                         f"version {FORMAT_VERSION}")
    return arrays, meta


def _no_constant(name: str):
    raise ValueError(f"{name} is not a valid JSON value")


def _config(meta, path) -> ChaseConfig:
    if "config" not in meta:
        raise ValueError(f"{path}: invalid configuration in metadata: there is none")
    try:
        return ChaseConfig.from_dict(meta["config"], complete=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: invalid configuration in metadata: {exc}") from None


def _seed(meta, path, *, optional: bool) -> int | None:
    if "seed" not in meta:
        raise ValueError(f"{path}: metadata has no seed entry")
    seed = meta["seed"]
    if seed is None and optional:
        return None
    if not is_int(seed) or seed < 0:                 # a bad file: a wrong value, not a type
        raise ValueError(f"{path}: metadata seed must be a non-negative integer"
                         f"{' or null' if optional else ''}, got {seed!r}")
    return seed


def _expect_members(path, arrays: dict, expected) -> list[str]:
    """The expected names missing from ``arrays``; unexpected ones raise ``ValueError``."""
    missing = [name for name in expected if name not in arrays]
    unknown = sorted(set(arrays) - set(expected))
    if unknown:
        raise ValueError(f"{path}: unexpected array(s) {unknown}")
    return missing


def _check_array(where: str, name: str, array: np.ndarray, shape: tuple, kind: str) -> None:
    """dtype family (``"f"`` float64, ``"i"`` integer, ``"b"`` bool), shape and finiteness."""
    if kind == "f" and array.dtype != np.float64:
        raise ValueError(f"{where}{name} must be float64, got dtype {array.dtype}")
    if kind == "i" and array.dtype.kind not in "iu":
        raise ValueError(f"{where}{name} must be integers, got dtype {array.dtype}")
    if kind == "b" and array.dtype != np.bool_:
        raise ValueError(f"{where}{name} must be booleans, got dtype {array.dtype}")
    if array.shape != shape:
        raise ValueError(f"{where}{name} has shape {array.shape}, the configuration needs "
                         f"{shape}")
    if kind == "f" and not np.all(np.isfinite(array)):
        raise ValueError(f"{where}{name} must be finite, got {int(np.sum(~np.isfinite(array)))} "
                         f"non-finite value(s)")


# ------------------------------------------------------------------------------------ agents
def _agent_arrays(where: str, state: dict, config: ChaseConfig) -> None:
    m = config.n_units
    shapes = {"centres": (m, INPUT_DIM), "alphas": (m,), "weights": (m, 1)}
    for key, shape in shapes.items():
        _check_array(where, key, np.asarray(state[key]), shape, "f")
    if not np.all(state["alphas"] > 0):
        raise ValueError(f"{where}alphas must be positive (alpha = sigma^-2)")


def save_agents(path, agents, config: ChaseConfig, *, seed: int | None = None,
                extra: dict[str, Any] | None = None) -> Path:
    """Save chasers A and B (two :class:`QAgent`) with their configuration and seed.

    The agents must be the configuration's: the same ``config`` and networks of
    ``config.n_units`` units with finite parameters.  ``extra`` is any JSON object.
    """
    agents = list(agents)
    if len(agents) != 2:
        raise ValueError(f"expected two agents (A, B), got {len(agents)}")
    check_config(config)
    check_seed(seed, allow_none=True)
    extra = check_type("extra", {} if extra is None else extra, dict)
    arrays = {}
    for name, agent in zip("AB", agents):
        if not isinstance(agent, QAgent):
            raise TypeError(f"agent {name} must be a QAgent, got {type(agent).__name__}")
        if agent.config != config:
            changed = sorted(k for k, v in config.to_dict().items()
                             if agent.config.to_dict()[k] != v)
            raise ValueError(f"agent {name} was made for another configuration (it differs in "
                             f"{changed}); save it with its own, agent.config")
        state = agent.net.state_dict()
        _agent_arrays(f"agent {name} ", state, config)
        for key, value in state.items():
            arrays[f"{name}_{key}"] = value
    meta = {"config": config.to_dict(), "seed": None if seed is None else int(seed),
            "extra": extra}
    try:
        json.dumps(extra, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"extra must be JSON-serialisable: {exc}") from None
    return _write(path, "agents", arrays, meta)


def load_agents(path) -> tuple[tuple[QAgent, QAgent], dict[str, Any]]:
    """Load what :func:`save_agents` wrote: ``((agent_A, agent_B), metadata)``."""
    arrays, meta = _read(path, "agents")
    config = _config(meta, path)
    _seed(meta, path, optional=True)
    if not isinstance(meta.get("extra"), dict):
        raise ValueError(f"{path}: metadata extra must be a JSON object, got "
                         f"{meta.get('extra')!r}")
    _expect_members(path, arrays, [f"{n}_{k}" for n in "AB" for k in _AGENT_KEYS])
    agents = []
    for name in "AB":
        state = {key: arrays.get(f"{name}_{key}") for key in _AGENT_KEYS}
        missing = [k for k, v in state.items() if v is None]
        if missing:
            raise ValueError(f"{path}: agent {name} is missing {missing}")
        _agent_arrays(f"{path}: agent {name} ", state, config)
        try:
            agents.append(QAgent(config, NGnet.from_state_dict(state)))
        except ValueError as exc:
            raise ValueError(f"{path}: agent {name}: {exc}") from None
    meta["config"] = config
    return tuple(agents), meta


# ----------------------------------------------------------------------------------- results
def _result_arrays(where: str, arrays: dict, config: ChaseConfig) -> None:
    """Validate a training result's arrays against its configuration."""
    steps = np.asarray(arrays["steps"])
    if steps.ndim != 1 or steps.shape[0] < 1:
        raise ValueError(f"{where}steps must be a non-empty 1-D array, got shape {steps.shape}")
    n = steps.shape[0]
    for name, kind in (("steps", "i"), ("captured", "b"), ("eta", "f"), ("returns", "f"),
                       ("mean_abs_td", "f"), ("alpha_floor_hits", "i")):
        if arrays[name].shape != (n,):
            raise ValueError(f"{where}{name} has shape {arrays[name].shape}, steps has {(n,)}")
        _check_array(where, name, arrays[name], (n,), kind)
    captured = arrays["captured"]
    if np.any(steps < 1) or np.any(steps > config.max_steps):
        raise ValueError(f"{where}steps must lie in [1, max_steps = {config.max_steps}]")
    if np.any(~captured & (steps != config.max_steps)):
        raise ValueError(f"{where}an episode without a capture must last max_steps = "
                         f"{config.max_steps} steps")
    eta = arrays["eta"]
    if np.any(eta < 0) or np.any(eta > config.eta):
        raise ValueError(f"{where}eta must lie in [0, config.eta = {config.eta:g}]")
    largest = max(abs(getattr(config, f)) for f in ("reward_neither", "reward_one_in_zone",
                                                    "reward_case2", "reward_case1",
                                                    "reward_capture"))
    bound = steps * largest * (1 + 1e-9)
    if np.any(np.abs(arrays["returns"]) > bound):
        raise ValueError(f"{where}returns exceed steps x the largest reward {largest:g}")
    if np.any(arrays["mean_abs_td"] < 0):
        raise ValueError(f"{where}mean_abs_td must be non-negative")
    if np.any(arrays["alpha_floor_hits"] < 0):
        raise ValueError(f"{where}alpha_floor_hits must be non-negative")
    schedule = np.asarray(snapshot_schedule(config, n))
    snaps = arrays["snapshot_episodes"]
    if snaps.dtype.kind not in "iu" or not np.array_equal(snaps, schedule):
        raise ValueError(f"{where}snapshot_episodes must be {schedule.tolist()} for {n} "
                         f"episodes with snapshot_every = {config.snapshot_every}")
    s, m = schedule.shape[0], config.n_units
    _check_array(where, "snapshot_centres", arrays["snapshot_centres"], (s, 2, m, INPUT_DIM), "f")
    _check_array(where, "snapshot_alphas", arrays["snapshot_alphas"], (s, 2, m), "f")
    _check_array(where, "snapshot_weights", arrays["snapshot_weights"], (s, 2, m, 1), "f")
    if not np.all(arrays["snapshot_alphas"] > 0):
        raise ValueError(f"{where}snapshot_alphas must be positive (alpha = sigma^-2)")


def save_result(path, result) -> Path:
    """Save a :class:`chasebook.learning.training.TrainResult` (its arrays are validated first)."""
    if not isinstance(result, TrainResult):
        raise TypeError(f"result must be a TrainResult, got {type(result).__name__}")
    if not isinstance(result.config, ChaseConfig):
        raise TypeError(f"result.config must be a ChaseConfig, got "
                        f"{type(result.config).__name__}")
    arrays = {name: np.asarray(getattr(result, name)) for name in _RESULT_ARRAYS}
    _result_arrays("result ", arrays, result.config)
    seed = result.seed
    check_seed(seed, "result.seed")
    meta = {"config": result.config.to_dict(), "seed": int(seed)}
    return _write(path, "train_result", arrays, meta)


def load_result(path):
    """Load a :class:`chasebook.learning.training.TrainResult` written by :func:`save_result`."""
    arrays, meta = _read(path, "train_result")
    config = _config(meta, path)
    seed = _seed(meta, path, optional=False)
    missing = _expect_members(path, arrays, _RESULT_ARRAYS)
    if missing:
        raise ValueError(f"{path}: result is missing {missing}")
    _result_arrays(f"{path}: ", arrays, config)
    return TrainResult(config=config, seed=seed,
                       **{name: arrays[name] for name in _RESULT_ARRAYS})


def _write(path, kind: str, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> Path:
    document = {"kind": kind, "format": FORMAT_VERSION, "chasebook": __version__, **meta}
    return _write_document(path, arrays, document)


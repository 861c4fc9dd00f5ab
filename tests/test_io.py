"""Tests of saving and loading agents and training results (:mod:`chasebook.learning.io`)."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest

from chasebook.base.config import ChaseConfig
from chasebook.learner.qlearning import QAgent
from chasebook.learning.io import (FORMAT_VERSION, _npy_bytes, _write_document, _write_members,
                                   load_agents, load_result, save_agents, save_result)
from chasebook.learning.training import train

CFG = ChaseConfig(max_steps=15, n_units=10, snapshot_every=1)


@pytest.fixture(scope="module")
def result():
    return train(CFG, 4, n_episodes=2)


@pytest.fixture
def agents():
    rng = np.random.default_rng(0)
    pair = (QAgent(CFG, rng=rng), QAgent(CFG, rng=rng))
    for agent in pair:                       # trained-looking parameters, not the init values
        agent.net.weights[:] = rng.normal(size=agent.net.weights.shape)
        agent.net.alphas[:] = rng.uniform(0.5, 8.0, size=agent.net.alphas.shape)
    return pair


def read_npz(path) -> tuple[dict, dict]:
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(arrays.pop("__meta__").tobytes().decode())
    return arrays, meta


def write_npz(path, arrays, meta) -> None:
    """A file with these arrays and metadata and a valid checksum (as a deliberate edit would
    make), so that the content checks behind the checksum are tested."""
    _write_document(path, arrays, meta)


# ------------------------------------------------------------------------------ round trips
def test_agents_round_trip_exactly(tmp_path, agents):
    path = save_agents(tmp_path / "sub" / "agents.npz", agents, CFG, seed=7,
                       extra={"note": "test"})
    assert path.is_file()
    (a, b), meta = load_agents(path)
    assert meta["config"] == CFG
    assert meta["seed"] == 7 and meta["extra"] == {"note": "test"}
    assert meta["kind"] == "agents" and meta["format"] == FORMAT_VERSION
    rng = np.random.default_rng(1)
    obs = rng.uniform(-3.5, 3.5, (20, 4))
    actions = rng.uniform(-0.7, 0.7, (50, 2))
    for loaded, original in zip((a, b), agents):
        for key in ("centres", "alphas", "weights"):
            assert np.array_equal(getattr(loaded.net, key), getattr(original.net, key))
        for o in obs:
            assert np.array_equal(loaded.q_values(o, actions), original.q_values(o, actions))
        assert np.array_equal(loaded.greedy(obs[0])[0], original.greedy(obs[0])[0])
    assert not list(tmp_path.glob("**/*.tmp"))            # the temporary file was renamed


def test_result_round_trip_exactly(tmp_path, result):
    path = save_result(tmp_path / "result.npz", result)
    loaded = load_result(path)
    assert loaded.equal(result)
    assert loaded.config == result.config and loaded.seed == 4
    for name in ("steps", "captured", "alpha_floor_hits"):
        assert getattr(loaded, name).dtype == getattr(result, name).dtype
    la, _ = loaded.agents()
    ra, _ = result.agents()
    x = np.random.default_rng(2).uniform(-0.7, 0.7, (30, 2))
    assert np.array_equal(la.q_values(np.ones(4), x), ra.q_values(np.ones(4), x))


def test_same_content_gives_the_same_bytes(tmp_path, agents, result):
    """Files are reproducible byte for byte (io.py: members carry a fixed date)."""
    one = save_agents(tmp_path / "one.npz", agents, CFG, seed=3).read_bytes()
    two = save_agents(tmp_path / "two.npz", agents, CFG, seed=3).read_bytes()
    assert one == two
    assert (save_result(tmp_path / "r1.npz", result).read_bytes()
            == save_result(tmp_path / "r2.npz", result).read_bytes())
    three = save_agents(tmp_path / "three.npz", agents, CFG, seed=4).read_bytes()
    assert three != one


def test_overwrite_replaces_the_file(tmp_path, agents):
    path = tmp_path / "agents.npz"
    save_agents(path, agents, CFG, seed=1)
    save_agents(path, agents[::-1], CFG, seed=2)
    (a, _), meta = load_agents(path)
    assert meta["seed"] == 2
    assert np.array_equal(a.net.centres, agents[1].net.centres)


# ---------------------------------------------------------------------- damaged files
def test_missing_file(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        load_agents(tmp_path / "nothing.npz")
    with pytest.raises(ValueError, match="no such file"):
        load_result(tmp_path / "nothing.npz")
    with pytest.raises(ValueError, match="is a directory"):
        load_agents(tmp_path)                              # a directory is not a file


def test_truncated_file(tmp_path, agents, result):
    for path, loader in ((save_agents(tmp_path / "a.npz", agents, CFG), load_agents),
                         (save_result(tmp_path / "r.npz", result), load_result)):
        raw = path.read_bytes()
        path.write_bytes(raw[: len(raw) // 2])
        with pytest.raises(ValueError, match="truncated or corrupted"):
            loader(path)
        path.write_bytes(b"")
        with pytest.raises(ValueError, match="truncated or corrupted"):
            loader(path)


def test_garbage_bytes(tmp_path):
    path = tmp_path / "garbage.npz"
    path.write_bytes(np.random.default_rng(0).integers(0, 256, 5000, dtype=np.uint8).tobytes())
    with pytest.raises(ValueError, match="not a readable chasebook file"):
        load_agents(path)
    with pytest.raises(ValueError, match="not a readable chasebook file"):
        load_result(path)


FLIP_BUG = ("chasebook/learning/io.py _read does not catch zlib.error: the members are now "
            "ZIP_DEFLATED, and a corrupted byte in a compressed member makes the inflater "
            "raise zlib.error (about 30% of single-byte flips in the members), which escapes "
            "instead of ValueError")


def test_random_byte_flips_are_detected_or_harmless(tmp_path, agents):
    """Flip bytes in the array data and metadata: every load either raises ValueError or
    returns exactly the saved parameters (zip's CRC-32 catches corrupted members)."""
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    raw = path.read_bytes()
    central = raw.find(b"PK\x01\x02")                  # keep to the members, not the directory
    offsets = np.random.default_rng(0).choice(central, size=60, replace=False)
    target = tmp_path / "flipped.npz"
    detected = 0
    for off in offsets:
        damaged = bytearray(raw)
        damaged[off] ^= 0xFF
        target.write_bytes(bytes(damaged))
        try:
            (a, b), _ = load_agents(target)
        except ValueError:
            detected += 1
            continue
        for loaded, original in zip((a, b), agents):
            for key in ("centres", "alphas", "weights"):
                assert np.array_equal(getattr(loaded.net, key), getattr(original.net, key))
    assert detected > 40


def central_directory_entries(raw: bytes):
    pos = raw.find(b"PK\x01\x02")
    while pos != -1:
        yield pos
        pos = raw.find(b"PK\x01\x02", pos + 4)


IO_ZIP_BUG = ("chasebook/learning/io.py _read catches (BadZipFile, EOFError, OSError, ValueError, "
              "KeyError) only: a corrupted zip directory can make zipfile raise "
              "NotImplementedError (unknown compression method, version, flag bits 5-6) or "
              "RuntimeError (encryption flag), which escape instead of ValueError")


@pytest.mark.parametrize("field_offset, value", [
    (10, struct.pack("<H", 99)),        # compression method: unknown
    (8, struct.pack("<H", 1)),          # general-purpose flags: bit 0, 'encrypted'
    (6, struct.pack("<H", 255)),        # version needed to extract: 25.5
], ids=["compression", "encrypted-flag", "version"])
def test_corrupted_zip_directory_raises_value_error(tmp_path, agents, field_offset, value):
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    raw = bytearray(path.read_bytes())
    for entry in central_directory_entries(bytes(raw)):
        raw[entry + field_offset: entry + field_offset + 2] = value
    path.write_bytes(bytes(raw))
    with pytest.raises(ValueError, match="chasebook file"):
        load_agents(path)


# ------------------------------------------------------------------- foreign, mismatched
def test_wrong_kind(tmp_path, agents, result):
    r_path = save_result(tmp_path / "r.npz", result)
    a_path = save_agents(tmp_path / "a.npz", agents, CFG)
    with pytest.raises(ValueError, match="holds 'train_result', expected 'agents'"):
        load_agents(r_path)
    with pytest.raises(ValueError, match="holds 'agents', expected 'train_result'"):
        load_result(a_path)


def test_plain_npz_without_metadata(tmp_path):
    path = tmp_path / "plain.npz"
    np.savez(path, x=np.zeros(3))
    with pytest.raises(ValueError, match="no __meta__"):
        load_agents(path)


def test_a_file_without_checksum_is_refused(tmp_path, agents):
    """The same members written by np.savez (no digest): refused, not trusted."""
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    arrays, meta = read_npz(path)
    payload = dict(arrays)
    payload["__meta__"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    with open(path, "wb") as fh:
        np.savez(fh, **payload)
    with pytest.raises(ValueError, match="no checksum"):
        load_agents(path)
    payload["__meta__"] = np.frombuffer(json.dumps({**meta, "format": 1}).encode(), np.uint8)
    with open(path, "wb") as fh:
        np.savez(fh, **payload)
    with pytest.raises(ValueError, match="version 1 carries no checksum"):
        load_agents(path)


@pytest.mark.parametrize("meta_bytes", [b"{not json", b"\xff\xfe", b'{"kind": NaN}', b"[" * 5000],
                         ids=["not-json", "not-utf8", "nan-constant", "deep"])
def test_corrupted_metadata_text(tmp_path, agents, meta_bytes):
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    arrays, _ = read_npz(path)
    members = {f"{k}.npy": _npy_bytes(v) for k, v in arrays.items()}
    members["__meta__.npy"] = _npy_bytes(np.frombuffer(meta_bytes, np.uint8))
    _write_members(path, members)
    with pytest.raises(ValueError, match="corrupted metadata"):
        load_agents(path)


def test_other_format_version(tmp_path, agents):
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    arrays, meta = read_npz(path)
    write_npz(path, arrays, {**meta, "format": FORMAT_VERSION + 1})
    with pytest.raises(ValueError, match="format version"):
        load_agents(path)


def test_config_with_changed_n_units(tmp_path, agents):
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    arrays, meta = read_npz(path)
    write_npz(path, arrays, {**meta, "config": {**meta["config"], "n_units": 12}})
    with pytest.raises(ValueError, match=r"centres has shape \(10, 6\).*needs \(12, 6\)"):
        load_agents(path)


@pytest.mark.parametrize("key, array, match", [
    ("A_centres", np.zeros((10, 5)), r"agent A centres has shape \(10, 5\)"),
    ("B_alphas", np.ones(9), r"agent B alphas has shape \(9,\)"),
    ("B_weights", np.zeros((10, 2)), r"agent B weights has shape \(10, 2\)"),
    ("A_alphas", -np.ones(10), "agent A alphas must be positive"),    # right shape, not positive
    ("A_weights", np.full((10, 1), np.nan), "agent A weights must be finite"),
])
def test_arrays_that_do_not_fit_the_config(tmp_path, agents, key, array, match):
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    arrays, meta = read_npz(path)
    write_npz(path, {**arrays, key: array}, meta)
    with pytest.raises(ValueError, match=match):
        load_agents(path)


def test_missing_array(tmp_path, agents):
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    arrays, meta = read_npz(path)
    del arrays["B_centres"]
    write_npz(path, arrays, meta)
    with pytest.raises(ValueError, match=r"agent B is missing \['centres'\]"):
        load_agents(path)


def test_invalid_config_in_metadata(tmp_path, agents, result):
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    arrays, meta = read_npz(path)
    write_npz(path, arrays, {**meta, "config": {**meta["config"], "eta": 5.0}})
    with pytest.raises(ValueError, match="invalid configuration.*eta"):
        load_agents(path)
    write_npz(path, arrays, {**meta, "config": {**meta["config"], "bogus": 1}})
    with pytest.raises(ValueError, match="invalid configuration.*bogus"):
        load_agents(path)
    r_path = save_result(tmp_path / "r.npz", result)
    arrays, meta = read_npz(r_path)
    write_npz(r_path, arrays, {k: v for k, v in meta.items() if k != "config"})
    with pytest.raises(ValueError, match="invalid configuration"):
        load_result(r_path)


def test_result_with_inconsistent_arrays(tmp_path, result):
    path = save_result(tmp_path / "r.npz", result)
    arrays, meta = read_npz(path)
    write_npz(path, {**arrays, "eta": np.zeros(5)}, meta)
    with pytest.raises(ValueError, match=r"eta has shape \(5,\), steps has \(2,\)"):
        load_result(path)
    arrays2 = dict(arrays)
    del arrays2["returns"]
    write_npz(path, arrays2, meta)
    with pytest.raises(ValueError, match="missing.*returns"):
        load_result(path)


RESULT_CHECK_BUG = ("chasebook/learning/io.py load_result checks only the per-episode arrays against "
                    "steps: snapshot arrays are never checked against the configuration "
                    "(n_units) or against snapshot_episodes, so a mismatched result loads "
                    "silently and result.agents() builds networks of the wrong size")


def test_result_with_n_units_changed_in_metadata(tmp_path, result):
    path = save_result(tmp_path / "r.npz", result)
    arrays, meta = read_npz(path)
    write_npz(path, arrays, {**meta, "config": {**meta["config"], "n_units": 12}})
    with pytest.raises(ValueError, match="shape"):
        load_result(path)


META_BUG = ("chasebook/learning/io.py: metadata that is valid JSON but not the expected object "
            "escapes as KeyError (no 'seed' in load_result) or AttributeError (a JSON list: "
            "meta.get in _read) instead of ValueError")


@pytest.mark.parametrize("edit", ["drop-seed", "list"])
def test_metadata_of_the_wrong_structure(tmp_path, result, edit):
    path = save_result(tmp_path / "r.npz", result)
    arrays, meta = read_npz(path)
    if edit == "drop-seed":
        write_npz(path, arrays, {k: v for k, v in meta.items() if k != "seed"})
    else:
        write_npz(path, arrays, [meta])
    with pytest.raises(ValueError):
        load_result(path)


def test_save_agents_needs_two_agents(tmp_path, agents):
    with pytest.raises(ValueError, match="two agents"):
        save_agents(tmp_path / "a.npz", agents[:1], CFG)


# --------------------------------------------------------------- checksum and content checks
def test_single_bit_flips_of_the_metadata_member_are_detected_or_harmless(tmp_path, agents):
    """Flip each bit of the first 40 compressed bytes of a member (here __meta__): every load
    raises ValueError (zip CRC or the SHA-256 digest), except flips that leave the content
    intact -- bit 0 of the first byte is deflate's 'last block' flag, and a stream whose only
    block lost it still inflates to the same bytes."""
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    raw = path.read_bytes()
    start = raw.find(b"__meta__.npy") + len("__meta__.npy")
    target = tmp_path / "flipped.npz"
    detected = 0
    for offset in range(start, start + 40):
        for bit in range(8):
            damaged = bytearray(raw)
            damaged[offset] ^= 1 << bit
            target.write_bytes(bytes(damaged))
            try:
                (a, b), meta = load_agents(target)
            except ValueError:
                detected += 1
                continue
            assert meta["config"] == CFG and meta["seed"] is None
            for loaded, original in zip((a, b), agents):
                for key in ("centres", "alphas", "weights"):
                    assert np.array_equal(getattr(loaded.net, key), getattr(original.net, key))
    assert detected >= 300


def test_bytes_after_the_archive_are_refused(tmp_path, agents):
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    path.write_bytes(path.read_bytes() + b"\0")
    with pytest.raises(ValueError, match="after the end"):
        load_agents(path)


def test_a_config_with_missing_fields_is_refused(tmp_path, agents):
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    arrays, meta = read_npz(path)
    config = {k: v for k, v in meta["config"].items() if k != "rho"}
    write_npz(path, arrays, {**meta, "config": config})
    with pytest.raises(ValueError, match=r"\['rho'\] missing"):
        load_agents(path)


@pytest.mark.parametrize("key, make, match", [
    ("A_centres", lambda a: a.astype(complex), "float64"),
    ("A_centres", lambda a: a.astype(str), "float64"),
    ("A_centres", lambda a: a > 0, "float64"),
    ("B_weights", lambda a: a.astype(np.float32), "float64"),
])
def test_arrays_of_the_wrong_dtype_are_refused(tmp_path, agents, key, make, match):
    path = save_agents(tmp_path / "a.npz", agents, CFG)
    arrays, meta = read_npz(path)
    write_npz(path, {**arrays, key: make(arrays[key])}, meta)
    with pytest.raises(ValueError, match=match):
        load_agents(path)


@pytest.mark.parametrize("edit, match", [
    (lambda r: {"steps": np.full_like(r["steps"], CFG.max_steps + 1)}, "max_steps"),
    (lambda r: {"returns": np.full_like(r["returns"], np.nan)}, "returns must be finite"),
    (lambda r: {"eta": -r["eta"]}, "eta must lie"),
    (lambda r: {"snapshot_episodes": r["snapshot_episodes"] + 1}, "snapshot_episodes"),
    (lambda r: {"snapshot_alphas": -r["snapshot_alphas"]}, "positive"),
    (lambda r: {"captured": r["captured"].astype(int)}, "booleans"),
])
def test_result_contents_are_checked(tmp_path, result, edit, match):
    path = save_result(tmp_path / "r.npz", result)
    arrays, meta = read_npz(path)
    write_npz(path, {**arrays, **edit(arrays)}, meta)
    with pytest.raises(ValueError, match=match):
        load_result(path)


def test_result_seed_must_be_an_integer(tmp_path, result):
    path = save_result(tmp_path / "r.npz", result)
    arrays, meta = read_npz(path)
    for seed in (True, 1.5, "3", -1, None):
        write_npz(path, arrays, {**meta, "seed": seed})
        with pytest.raises(ValueError, match="seed"):
            load_result(path)


def test_save_agents_refuses_agents_that_do_not_match_the_config(tmp_path, agents):
    with pytest.raises(ValueError, match=r"another configuration.*\['rho'\]"):
        save_agents(tmp_path / "a.npz", agents, CFG.replace(rho=0.5))
    broken = agents[0].copy()
    broken.net.weights[0, 0] = np.nan
    with pytest.raises(ValueError, match="weights must be finite"):
        save_agents(tmp_path / "a.npz", (broken, agents[1]), CFG)
    assert not list(tmp_path.iterdir())                  # nothing written


def test_a_failed_save_leaves_no_temporary_file(tmp_path, agents):
    target = tmp_path / "taken.npz"
    target.mkdir()
    with pytest.raises(IsADirectoryError):
        save_agents(target, agents, CFG)
    (tmp_path / "file").write_text("x")
    with pytest.raises(OSError):
        save_agents(tmp_path / "file" / "a.npz", agents, CFG)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "taken.npz"]
    assert not list(target.iterdir())

"""Fuzz tests (Hypothesis) at the package's boundaries: saved files, configurations, the CLI.

* Files: a real training result and agent pair (2 episodes on a tiny configuration) are saved,
  then damaged -- bits flipped, bytes overwritten, the file cut short or extended.  Every load
  either returns exactly the saved data or raises ``ValueError``.
* Configurations: random values for every field.  Construction either raises ``ValueError``
  (``TypeError`` for a value of the wrong type) naming a field, or a 2-episode training runs
  and gives finite records.
* Command line: bad arguments end with exit status 2 and one line on stderr, never a traceback.

Each test takes seconds under the derandomised ``ci`` profile (``tests/conftest.py``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chasebook import ChaseConfig, load_agents, load_result, save_agents, save_result, train
from chasebook.base.config import FIELD_RULES
from chasebook.cli import main

TINY = ChaseConfig(max_steps=10, n_units=4, snapshot_every=1)
FIELDS = [f.name for f in dataclasses.fields(ChaseConfig)]


# ------------------------------------------------------------------------------------ files
@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A real result and agent pair on disk, with what loading them must give."""
    folder = tmp_path_factory.mktemp("fuzz_files")
    result = train(TINY, 3, n_episodes=2)
    result_path = save_result(folder / "result.npz", result)
    agents_path = save_agents(folder / "agents.npz", result.agents(), TINY, seed=3)
    return {"folder": folder, "result": result, "result_bytes": result_path.read_bytes(),
            "agents_bytes": agents_path.read_bytes()}


def same_result(loaded, original) -> bool:
    names = [f.name for f in dataclasses.fields(original) if f.name not in ("config", "seed",
                                                                           "wall_time")]
    return (loaded.config == original.config and loaded.seed == original.seed
            and all(np.array_equal(getattr(loaded, n), getattr(original, n))
                    and getattr(loaded, n).dtype == getattr(original, n).dtype for n in names))


def same_agents(loaded, original) -> bool:
    (agents, meta) = loaded
    return (meta["config"] == TINY and meta["seed"] == 3 and meta["extra"] == {}
            and all(np.array_equal(getattr(a.net, k), getattr(b.net, k))
                    for a, b in zip(agents, original.agents())
                    for k in ("centres", "alphas", "weights")))


@st.composite
def damage(draw, size: int):
    """One way of damaging a file of ``size`` bytes, as a function of its bytes."""
    kind = draw(st.sampled_from(["bits", "bytes", "truncate", "append"]))
    if kind == "bits":
        flips = draw(st.lists(st.tuples(st.integers(0, size - 1), st.integers(0, 7)),
                              min_size=1, max_size=3))

        def apply(raw):
            out = bytearray(raw)
            for offset, bit in flips:
                out[offset] ^= 1 << bit
            return bytes(out)
        return kind, flips, apply
    if kind == "bytes":
        offset = draw(st.integers(0, size - 1))
        new = draw(st.binary(min_size=1, max_size=16))
        return kind, (offset, new), lambda raw: raw[:offset] + new + raw[offset + len(new):]
    if kind == "truncate":
        length = draw(st.integers(0, size - 1))
        return kind, length, lambda raw: raw[:length]
    extra = draw(st.binary(min_size=1, max_size=64))
    return kind, extra, lambda raw: raw + extra


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_damaged_result_loads_identically_or_raises_value_error(saved, data):
    raw = saved["result_bytes"]
    kind, detail, apply = data.draw(damage(len(raw)))
    path = saved["folder"] / "damaged_result.npz"
    path.write_bytes(apply(raw))
    try:
        loaded = load_result(path)
    except ValueError:
        return
    assert same_result(loaded, saved["result"]), (kind, detail)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_damaged_agents_load_identically_or_raise_value_error(saved, data):
    raw = saved["agents_bytes"]
    kind, detail, apply = data.draw(damage(len(raw)))
    path = saved["folder"] / "damaged_agents.npz"
    path.write_bytes(apply(raw))
    try:
        loaded = load_agents(path)
    except ValueError:
        return
    assert same_agents(loaded, saved["result"]), (kind, detail)


def member_data_offsets(raw: bytes):
    """(name, first byte of the compressed data) of every zip member, from the local headers."""
    pos = raw.find(b"PK\x03\x04")
    while pos != -1 and raw[pos:pos + 4] == b"PK\x03\x04":
        size = int.from_bytes(raw[pos + 18:pos + 22], "little")
        name_len = int.from_bytes(raw[pos + 26:pos + 28], "little")
        extra_len = int.from_bytes(raw[pos + 28:pos + 30], "little")
        start = pos + 30 + name_len + extra_len
        yield raw[pos + 30:pos + 30 + name_len].decode(), start
        pos = start + size


def test_the_reported_silent_corruption_is_detected(tmp_path):
    """The case the loaders used to get wrong: 3 episodes of 10 steps, snapshots every episode,
    bit 1 of a byte at the start of a member, where its npy header lies (numpy used to stop
    early and zip's CRC was never checked): now every such flip is detected."""
    result = train(ChaseConfig(max_steps=10, snapshot_every=1), 0, n_episodes=3)
    path = save_result(tmp_path / "r.npz", result)
    raw = path.read_bytes()
    members = list(member_data_offsets(raw))
    assert len(members) == 11                                  # 10 arrays and __meta__
    for name, start in members:
        for offset in range(start, start + 24):
            damaged = bytearray(raw)
            damaged[offset] ^= 0b10
            path.write_bytes(bytes(damaged))
            with pytest.raises(ValueError, match="corrupted"):
                load_result(path)


# ------------------------------------------------------------------------------- configurations
WILD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10 ** 15, 10 ** 15),
    st.sampled_from([0, 1, -1, 2, 3, 10 ** 12, 1e-300, 1e300, 0.5, True, False, None, "1",
                     "uniform", 1j, [1.0], np.float64("nan"), np.int64(7), np.float32(0.5),
                     np.bool_(True)]),
)


def near_rule(name: str):
    """Values around a field's accepted range: inside, at and beyond its ends."""
    rule = FIELD_RULES[name]
    if rule.kind == "bool":
        return st.sampled_from([True, False, np.bool_(False)])
    if rule.kind == "choice":
        return st.sampled_from(rule.choices)
    low = rule.low if rule.low is not None else -1e6
    high = rule.high if rule.high is not None else 1e9
    if rule.kind == "integer":
        return st.integers(int(low) - 2, int(min(high, 10 ** 9)) + 2)
    return st.one_of(st.floats(low, high), st.sampled_from([low, high, low - 1e-9,
                                                            high * (1 + 1e-9)]))


def inside_rule(name: str):
    """Values a field's rule accepts (ignoring the rules that tie fields together)."""
    rule = FIELD_RULES[name]
    if rule.kind in ("bool", "choice"):
        return near_rule(name)
    low = rule.low if rule.low is not None else -1e6
    high = rule.high if rule.high is not None else 1e9
    if rule.kind == "integer":
        return st.integers(int(low), int(min(high, 10 ** 9)))
    values = st.floats(low, high, exclude_min=rule.low_open, exclude_max=rule.high_open)
    return st.one_of(values, st.just(None)) if rule.optional else values


@st.composite
def config_changes(draw, cheap: bool):
    """A dict of field changes: each field kept, drawn near its range, or drawn wild.

    ``cheap`` draws mostly accepted values (so that many configurations get to train) and keeps
    the fields that set the cost of a training step small (the rules bound them, and the
    construction test covers their whole range)."""
    modes = (["keep"] * 20 + ["inside"] * 20 + ["wild"]) if cheap else ["keep", "keep", "near",
                                                                        "wild"]
    changes = {}
    for name in FIELDS:
        mode = draw(st.sampled_from(modes))
        if mode == "near":
            changes[name] = draw(near_rule(name))
        elif mode == "inside":
            changes[name] = draw(inside_rule(name))
        elif mode == "wild":
            changes[name] = draw(WILD)
    if cheap:
        for name, high in (("max_steps", 12), ("n_units", 12), ("mesh_points", 11),
                           ("search_levels", 5), ("prey_candidates", 20), ("n_episodes", 4),
                           ("snapshot_every", 4)):
            value = changes.get(name)
            if isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)):
                changes[name] = max(min(int(value), high), -1)
    return changes


def names_a_field(message: str, changes: dict) -> bool:
    return any(name in message for name in changes)


@settings(max_examples=300, deadline=None)
@given(changes=config_changes(cheap=False))
def test_any_config_is_refused_naming_a_field_or_accepted(changes):
    try:
        config = ChaseConfig(**changes)
    except (TypeError, ValueError) as exc:       # TypeError: a value of the wrong type
        assert names_a_field(str(exc), changes), (str(exc), changes)
        return
    for name, value in config.to_dict().items():       # normalised to plain Python values
        assert value is None or type(value) in (bool, int, float, str), (name, value)
    assert ChaseConfig.from_dict(config.to_dict(), complete=True) == config


TRAINED = []


@settings(max_examples=60, deadline=None)
@given(changes=config_changes(cheap=True))
def test_an_accepted_config_trains(changes):
    try:
        config = ChaseConfig(max_steps=12, n_units=6, **{k: v for k, v in changes.items()
                                                         if k not in ("max_steps", "n_units")})
        if "max_steps" in changes or "n_units" in changes:
            config = config.replace(**{k: changes[k] for k in ("max_steps", "n_units")
                                       if k in changes})
    except (TypeError, ValueError) as exc:       # TypeError: a value of the wrong type
        assert names_a_field(str(exc), changes), (str(exc), changes)
        return
    result = train(config, 0, n_episodes=2)
    TRAINED.append(config)
    assert result.steps.shape == (2,)
    assert np.all((result.steps >= 1) & (result.steps <= config.max_steps))
    for name in ("eta", "returns", "snapshot_centres", "snapshot_alphas"):
        assert np.all(np.isfinite(getattr(result, name))), name


def test_the_training_fuzz_trained_some_configs():
    """The property above is not vacuous: part of its examples construct and train (it runs
    first, in file order)."""
    if not TRAINED:
        pytest.skip("run with test_an_accepted_config_trains")
    assert len(TRAINED) >= 10


# ---------------------------------------------------------------------------- command line
@pytest.fixture(scope="module")
def cli_paths(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz_cli")
    (folder / "a_file").write_text("not a folder")
    (folder / "bad.npz").write_bytes(b"PK\x03\x04 not really a zip")
    (folder / "a_dir").mkdir()
    return folder


BAD_NUMBER = st.one_of(st.sampled_from(["0", "-1", "-0", "1.5", "1e3", "", " ", "x", "nan",
                                        "inf", "0x10", "99999999999999999999", "--", "٣"]),
                       st.text(max_size=6).filter(lambda t: not t.strip().isdigit()))


@st.composite
def bad_argv(draw, folder):
    command = draw(st.sampled_from(["train", "reproduce", "evaluate"]))
    bad_path = str(folder / draw(st.sampled_from(["a_file", "a_file/under", "bad.npz",
                                                  "a_dir", "missing.npz"])))
    if command == "evaluate":
        options = {"--episodes": ["--episodes", draw(BAD_NUMBER)],
                   "--seed": ["--seed", draw(st.sampled_from(["-1", "x", "1.0", ""]))],
                   "path": [bad_path],
                   "unknown": ["--frobnicate"]}
    else:
        options = {"--trials": ["--trials", draw(BAD_NUMBER)],
                   "--episodes": ["--episodes", draw(BAD_NUMBER)],
                   "--workers": ["--workers", draw(BAD_NUMBER)],
                   "--seed": ["--seed", draw(st.sampled_from(["-1", "x", "1.0", ""]))],
                   "--out": ["--out", str(folder / draw(st.sampled_from(["a_file",
                                                                         "a_file/under",
                                                                         "bad.npz"])))],
                   "unknown": ["--frobnicate"]}
        if command == "train":
            options["--config"] = ["--config", draw(st.sampled_from(["", "Paper", "x"]))]
    bad = draw(st.lists(st.sampled_from(sorted(options)), min_size=1, max_size=3, unique=True))
    argv = [command]
    for key in bad:
        argv += options[key]
    if command == "evaluate" and "path" not in bad:
        argv.append(str(folder / "bad.npz"))
    return argv


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_bad_arguments_exit_2_with_one_line(cli_paths, data):
    argv = data.draw(bad_argv(cli_paths))
    err = io.StringIO()
    with (contextlib.chdir(cli_paths), contextlib.redirect_stderr(err),
          contextlib.redirect_stdout(io.StringIO())):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    text = err.getvalue()
    assert code == 2, (argv, code, text)
    assert "Traceback" not in text, (argv, text)
    lines = text.strip().splitlines()
    assert len(lines) == 1 and "error:" in lines[0], (argv, text)


def test_bad_arguments_through_the_real_entry_point(cli_paths):
    """The same conventions in a fresh interpreter (the console script's path)."""
    for argv in (["train", "--out", str(cli_paths / "a_file" / "under")],
                 ["evaluate", str(cli_paths / "bad.npz")],
                 ["train", "--trials", "zero"]):
        out = subprocess.run([sys.executable, "-m", "chasebook.cli", *argv], capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 2, (argv, out.stderr)
        assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_help_names_every_option_with_its_default():
    parser_help = {}
    for command in ("reproduce", "evaluate", "train"):
        err = io.StringIO()
        with contextlib.redirect_stdout(err), pytest.raises(SystemExit):
            main([command, "--help"])
        parser_help[command] = err.getvalue()
    from chasebook.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for command, subparser in sub.choices.items():
        for action in subparser._actions:
            if action.dest in ("help",):
                continue
            assert action.help, (command, action.dest)
            if action.option_strings:
                assert "default" in action.help, (command, action.dest, action.help)
    assert "``" not in parser.format_help()
    for command, text in parser_help.items():          # what the user sees
        assert "``" not in text and "(default:" in text, command

"""The book's exercises as a course: every exercise carries a difficulty label, its solution is
a dropdown, and the student edition (``make book-student``, every solution left out) is built
from a config that differs from ``_config.yml`` only where tools/student_book.py says.

The student book itself is not built here (it takes as long as ``make book``).
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
CHAPTERS = sorted(BOOK.glob("0*.md"))
LEVELS = {"★": "warm-up", "★★": "standard", "★★★": "project"}
EXERCISE = re.compile(r"^```\{exercise\}(.*)$", re.M)
LABEL = re.compile(r"^(★{1,3}) (warm-up|standard|project)\b")


def _student_book():
    spec = importlib.util.spec_from_file_location("student_book",
                                                  ROOT / "tools" / "student_book.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _exercises(text: str) -> list[tuple[str, str]]:
    """(title, label) of every exercise directive of a chapter."""
    out = []
    for match in EXERCISE.finditer(text):
        rest = text[match.end():].lstrip("\n")
        label = re.match(r":label: (\S+)", rest)
        out.append((match.group(1).strip(), label.group(1) if label else ""))
    return out


def test_there_are_exercises_and_projects():
    found = [title for path in CHAPTERS for title, _ in _exercises(path.read_text())]
    assert len(found) >= 20
    assert sum(title.startswith("★★★ ") for title in found) >= 3


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_every_exercise_has_a_difficulty_label(path):
    text = path.read_text(encoding="utf-8")
    for title, label in _exercises(text):
        assert label, f"{path.name}: an exercise without :label:"
        match = LABEL.match(title)
        assert match, (f"{path.name}, {label}: the title {title!r} does not start with a "
                       f"difficulty label ({', '.join(f'{k} {v}' for k, v in LEVELS.items())})")
        assert LEVELS[match.group(1)] == match.group(2), f"{path.name}, {label}: {title!r}"


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_every_solution_is_a_dropdown(path):
    text = path.read_text(encoding="utf-8")
    labels = [label for _, label in _exercises(text)]
    starts = re.findall(r"^```\{solution-start\} (\S+)\n:class: dropdown\n", text, re.M)
    assert len(starts) == len(re.findall(r"^```\{solution-start\}", text, re.M))
    assert starts == labels, f"{path.name}: one dropdown solution per exercise, in order"
    assert len(re.findall(r"^```\{solution-end\}", text, re.M)) == len(starts)


def test_the_intro_explains_the_levels_and_the_student_build():
    text = (BOOK / "intro.md").read_text(encoding="utf-8")
    for stars, name in LEVELS.items():
        assert f"**{stars} {name}**" in text
    assert "make book-student" in text


def _flatten(node, prefix=()):
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _flatten(value, (*prefix, key))
    else:
        yield prefix, node


def test_the_student_config_differs_only_in_its_changes(tmp_path):
    student_book = _student_book()
    path = student_book.write(tmp_path)
    assert path.parent == tmp_path
    original = dict(_flatten(yaml.safe_load((ROOT / "_config.yml").read_text())))
    student = dict(_flatten(yaml.safe_load(path.read_text())))
    differ = {key for key in original.keys() | student.keys()
              if original.get(key, object()) != student.get(key, object())}
    extensions = {key for key in student if key[:2] == ("sphinx", "local_extensions")}
    # the changes, and the local extensions' paths, which Jupyter Book resolves from the
    # config file's folder: rebased, they name the same folders
    listed = student_book.EXTENSIONS
    assert set(student_book.CHANGES) | {listed} <= differ
    assert differ <= set(student_book.CHANGES) | extensions | {listed}
    assert student[listed] == [*original[listed], student_book.EXTENSION]
    for key in extensions:
        wanted = student_book.CHANGES.get(key, original.get(key))
        assert (tmp_path / student[key]).resolve() == (ROOT / wanted).resolve()
    for key, value in student_book.CHANGES.items():
        if key not in extensions:
            assert student[key] == value
    assert student[("sphinx", "config", "hide_solutions")] is True
    # the extension it loads is tools/student_book.py, and the shared cache is make book's
    assert (tmp_path / student[("sphinx", "local_extensions", student_book.EXTENSION)]
            / f"{student_book.EXTENSION}.py").is_file()
    assert original[("execute", "cache")] == ""


def test_the_makefile_builds_the_student_book_apart():
    makefile = (ROOT / "Makefile").read_text()
    assert re.search(r"^\.PHONY:[^\n]*(\\\n[^\n]*)*\bbook-student\b", makefile, re.M)
    recipe = makefile.split("\nbook-student:", 1)[1].split("\n\n", 1)[0]
    assert "tools/student_book.py $(STUDENT_DIR)" in recipe
    assert "--config $(STUDENT_DIR)/_config.yml" in recipe
    assert "--path-output $(STUDENT_DIR)" in recipe

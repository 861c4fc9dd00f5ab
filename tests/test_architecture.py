"""The import rule of ARCHITECTURE.md, enforced.

The layers are defined once, as import-linter's ``layers`` contract in ``pyproject.toml``
(``[tool.importlinter]``); ARCHITECTURE.md's table is the prose that explains them and must agree
with it.  Two checks hold the package to the rule:

* ``lint-imports`` itself, on the package and on copies with a planted upward import, a planted
  cycle and a planted import between the two environment views (each must break its contract);
* a reading of every import with ``ast`` (those inside functions too), for what import-linter
  does not check: a private *name* imported from another module, and a heavy
  plotting/widget/progress library imported at module level by the numerical core; it checks
  the layers and cycles again, on its own.  Each of its checks is shown to fail on a planted
  violation.
"""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "chasebook"
ARCHITECTURE = ROOT / "ARCHITECTURE.md"
PYPROJECT = ROOT / "pyproject.toml"

HEAVY = ("matplotlib", "ipywidgets", "tqdm", "IPython")
"""libraries the numerical core may import only inside functions"""
CORE_TOP_LAYER = 6
"""layers 1..6 (base up to study) are the numerical core"""


# ---------------------------------------------------------------------------------- reading
def contract_layers(pyproject: dict) -> dict[str, int]:
    """module -> layer number (1 at the bottom), from the ``layers`` contract of
    ``[tool.importlinter]``; the package's ``__init__`` (``chasebook``, the contract's
    container) stands in the top layer, beside the interfaces, as in ARCHITECTURE.md."""
    (contract,) = [c for c in pyproject["tool"]["importlinter"]["contracts"]
                   if c["type"] == "layers"]
    layers: dict[str, int] = {}
    rows = contract["layers"]
    for index, row in enumerate(rows):
        for module in re.split(r"[|:]", row):
            module = module.strip()
            if module in layers:
                raise ValueError(f"{module} stands twice in the layers contract")
            layers[module] = len(rows) - index
    layers["chasebook"] = len(rows)
    return layers


def read_layers(text: str) -> dict[str, int]:
    """folder or module -> layer number, from the rows ``| <n> <name> | `folder` | ... |`` of
    the layer table."""
    layers = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 2:
            continue
        number = re.match(r"(\d+)\b", cells[0])
        module = re.fullmatch(r"`([A-Za-z_][\w.]*)`", cells[1])
        if number and module:
            if module.group(1) in layers:
                raise ValueError(f"{module.group(1)} stands twice in the layer table")
            layers[module.group(1)] = int(number.group(1))
    return layers


def unit_of(path: Path, package: Path) -> str:
    """The layer table's name of a source file: its folder (``learner`` for learner/argmax.py,
    ``plotting`` for anything in plotting/), the module's name for a top-level module
    (``cli``), ``chasebook`` for the package's ``__init__``."""
    rel = path.relative_to(package)
    if len(rel.parts) > 1:
        return rel.parts[0]
    return "chasebook" if rel.stem == "__init__" else rel.stem


def _target(name: str, package: Path) -> str | None:
    """The unit a dotted ``chasebook...`` name belongs to (None outside the package)."""
    parts = name.split(".")
    if parts[0] != "chasebook":
        return None
    if len(parts) == 1:
        return "chasebook"
    first = parts[1]
    if (package / f"{first}.py").is_file() or (package / first).is_dir():
        return first
    return "chasebook"                      # a name defined in the package's __init__


def read_module_table(text: str) -> list[str]:
    """The dotted names of the rows ``| `folder.module` | ... |`` of the table of modules."""
    return re.findall(r"^\| `([a-z_]+(?:\.[a-z_0-9]+)+)` \|", text, flags=re.M)


def module_names(package: Path) -> set[str]:
    """The dotted name of every module in the package's folders (``task.chase``), a package
    inside a folder by its own name (``study.sweep``); plotting/ counts as one unit."""
    names = set()
    for path in package.rglob("*.py"):
        parts = path.relative_to(package).with_suffix("").parts
        if len(parts) == 1 or parts[0] == "plotting":
            continue
        if parts[-1] == "__init__":
            parts = parts[:-1]
            if len(parts) == 1:                   # a layer folder's own __init__
                continue
        names.add(".".join(parts))
    return names


class Import:
    def __init__(self, source: str, target: str, names: list[str], line: int, top: bool,
                 file: Path):
        self.source, self.target, self.names, self.line, self.top, self.file = (
            source, target, names, line, top, file)

    def __repr__(self) -> str:
        return f"{self.file.name}:{self.line} {self.source} -> {self.target} {self.names}"


def read_imports(package: Path):
    """Every import of the package's files: (imports inside the package, heavy imports at
    module level as (unit, library, file, line))."""
    inside, heavy = [], []
    for path in sorted(package.rglob("*.py")):
        source = unit_of(path, package)
        tree = ast.parse(path.read_text(), filename=str(path))
        top_level = {id(node) for node in tree.body}
        for node in ast.walk(tree):
            top = id(node) in top_level
            if isinstance(node, ast.Import):
                for alias in node.names:
                    target = _target(alias.name, package)
                    if target is not None:
                        inside.append(Import(source, target, [], node.lineno, top, path))
                    elif top and alias.name.split(".")[0] in HEAVY:
                        heavy.append((source, alias.name, path, node.lineno))
            elif isinstance(node, ast.ImportFrom):
                if node.level:                # relative: resolve against the file's package
                    base = ["chasebook"] + list(path.relative_to(package).parts[:-1])
                    base = base[:len(base) - (node.level - 1)]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                names = [alias.name for alias in node.names]
                if module == "chasebook":     # `from chasebook import x`: x a module or a name
                    for name in names:
                        target = _target(f"chasebook.{name}", package)
                        picked = [] if target != "chasebook" else [name]
                        inside.append(Import(source, target, picked, node.lineno, top, path))
                    continue
                target = _target(module, package)
                if target is not None:
                    private_module = module.split(".")[-1].startswith("_")
                    # names taken from a private module of one's own unit are internal
                    inside.append(Import(source, target,
                                         [] if (target == source and private_module) else names,
                                         node.lineno, top, path))
                elif top and module.split(".")[0] in HEAVY:
                    heavy.append((source, module, path, node.lineno))
    return inside, heavy


# ---------------------------------------------------------------------------------- checking
def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the directed graph as a list of nodes (first == last), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if state.get(nxt) is None:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if state.get(node) is None:
            found = visit(node)
            if found:
                return found
    return None


def violations(package: Path, layers: dict[str, int]) -> list[str]:
    """Every breach of the rule in the package at ``package``, as readable lines."""
    out = []
    units = {unit_of(p, package) for p in package.rglob("*.py")}
    for unit in sorted(units - set(layers)):
        out.append(f"{unit}: not in the layers contract of pyproject.toml")
    inside, heavy = read_imports(package)
    edges: dict[str, set[str]] = {}
    for imp in inside:
        if imp.target == imp.source:
            continue
        edges.setdefault(imp.source, set()).add(imp.target)
        lo, hi = layers.get(imp.source), layers.get(imp.target)
        if lo is not None and hi is not None and hi > lo:
            out.append(f"{imp!r}: layer {lo} imports layer {hi} (upward)")
        private = [n for n in imp.names if n.startswith("_") and not n.startswith("__")]
        if private:
            out.append(f"{imp!r}: imports private name(s) {private} of another module")
    cycle = find_cycle(edges)
    if cycle:
        out.append("import cycle: " + " -> ".join(cycle))
    for unit, library, path, line in heavy:
        if layers.get(unit, CORE_TOP_LAYER + 1) <= CORE_TOP_LAYER:
            out.append(f"{path.name}:{line} {unit}: numerical core imports {library} at "
                       f"module level")
    return out


LAYERS = contract_layers(tomllib.loads(PYPROJECT.read_text()))


def lint_imports(where: Path, *contracts: str) -> subprocess.CompletedProcess:
    """``lint-imports`` on the package found first on ``sys.path`` when ``where`` is prepended
    to it, with the contracts of ``where/pyproject.toml`` (all, or the ones named)."""
    selected = [arg for c in contracts for arg in ("--contract", c)]
    env = dict(os.environ, PYTHONPATH=str(where), NO_COLOR="1", COLUMNS="200")
    return subprocess.run(
        [sys.executable, "-c", "from importlinter.cli import lint_imports_command as c; c()",
         "--no-cache", "--no-logo", *selected, str(where / "pyproject.toml")],
        cwd=where, env=env, capture_output=True, text=True, timeout=300)


# ------------------------------------------------------------------------------------ tests
def test_the_table_of_architecture_md_is_the_contract():
    assert read_layers(ARCHITECTURE.read_text()) == LAYERS


def test_the_table_of_modules_lists_every_module_once_in_its_folder():
    rows = read_module_table(ARCHITECTURE.read_text())
    assert len(rows) == len(set(rows)), sorted(r for r in rows if rows.count(r) > 1)
    assert set(rows) == module_names(PACKAGE)
    assert {row.split(".")[0] for row in rows} <= set(LAYERS)


def test_every_folder_states_its_job():
    for folder in sorted(p for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()):
        doc = ast.get_docstring(ast.parse((folder / "__init__.py").read_text()))
        assert doc and len(doc.split()) >= 12, folder.name


def test_the_import_linter_contracts_are_kept():
    done = lint_imports(ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout and "kept" in done.stdout


def _linted_copy(tmp_path: Path) -> Path:
    """A copy of the package under tmp_path/chasebook (root package name unchanged), beside a
    copy of pyproject.toml."""
    _copy(tmp_path)
    shutil.copy(PYPROJECT, tmp_path / "pyproject.toml")
    return tmp_path


def test_import_linter_fails_on_a_planted_upward_import(tmp_path):
    where = _linted_copy(tmp_path)
    with open(where / "chasebook" / "model" / "mesh.py", "a") as f:
        f.write("\n\ndef _planted():\n    from chasebook.cli import main\n    return main\n")
    done = lint_imports(where, "layers")
    assert done.returncode == 1, done.stdout + done.stderr
    assert "BROKEN" in done.stdout
    assert "chasebook.model is not allowed to import chasebook.cli" in done.stdout, done.stdout
    assert "chasebook.model.mesh -> chasebook.cli" in done.stdout, done.stdout


def test_import_linter_fails_on_a_planted_cycle_and_a_view_importing_the_other(tmp_path):
    where = _linted_copy(tmp_path)
    # config imports checks, inside the folder base: allowed by the layers, not as a cycle
    with open(where / "chasebook" / "base" / "checks.py", "a") as f:
        f.write("\n\ndef _planted():\n    import chasebook.base.config\n")
    with open(where / "chasebook" / "envs" / "gym_env.py", "a") as f:
        f.write("\n\ndef _planted():\n    import chasebook.envs.pettingzoo_env\n")
    assert lint_imports(where, "layers").returncode == 0
    done = lint_imports(where, "no-cycle", "views")
    assert done.returncode == 1, done.stdout + done.stderr
    assert done.stdout.count("BROKEN") == 2, done.stdout
    assert "No cycles are allowed in chasebook.base" in done.stdout, done.stdout
    assert "chasebook.envs.gym_env is not allowed to import chasebook.envs.pettingzoo_env" in done.stdout


def test_the_table_places_the_layers_in_order():
    assert LAYERS["base"] == 1 and LAYERS["chasebook"] == max(LAYERS.values())
    assert LAYERS["model"] == LAYERS["task"] < LAYERS["kernels"] < LAYERS["learner"]
    assert LAYERS["learner"] == LAYERS["envs"] < LAYERS["learning"] < LAYERS["study"]
    assert LAYERS["study"] < LAYERS["plotting"] < LAYERS["cli"] == LAYERS["bench"]


def test_the_package_follows_the_import_rule():
    assert violations(PACKAGE, LAYERS) == []


def test_imports_are_found_inside_functions_too():
    inside, _ = read_imports(PACKAGE)
    lazy = [(i.source, i.target) for i in inside if not i.top]
    assert ("learner", "kernels") in lazy               # the backend is imported on demand
    assert ("widgets", "plotting") in lazy


def _copy(tmp_path: Path) -> Path:
    copy = tmp_path / "chasebook"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__", "data"))
    return copy


def test_a_planted_upward_import_inside_a_function_fails(tmp_path):
    copy = _copy(tmp_path)
    with open(copy / "model" / "mesh.py", "a") as f:
        f.write("\n\ndef _planted():\n    from chasebook.cli import main\n    return main\n")
    found = violations(copy, LAYERS)
    assert any("model -> cli" in v and "upward" in v for v in found), found


def test_a_planted_cycle_fails(tmp_path):
    copy = _copy(tmp_path)
    # model and task share a layer: this check allows sideways imports, not a cycle
    for name, other in (("model/ngnet", "task.chase"), ("task/chase", "model.ngnet")):
        with open(copy / f"{name}.py", "a") as f:
            f.write(f"\n\ndef _planted():\n    import chasebook.{other}\n")
    found = violations(copy, LAYERS)
    assert any(v.startswith("import cycle:") and "model" in v and "task" in v
               for v in found), found
    assert not any("upward" in v for v in found)


def test_a_planted_private_import_and_an_unplaced_module_fail(tmp_path):
    copy = _copy(tmp_path)
    (copy / "stray.py").write_text("from chasebook.model.ngnet import _softmax\n")
    with open(copy / "learner" / "qlearning.py", "a") as f:
        f.write("\nimport matplotlib.pyplot\n")
    found = violations(copy, LAYERS)
    assert any("stray: not in the layers contract" in v for v in found), found
    assert any("private name(s) ['_softmax']" in v for v in found), found
    assert any("learner: numerical core imports matplotlib.pyplot" in v for v in found), found


def test_cycle_finder_on_synthetic_graphs():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"a"}}) == ["a", "a"]


def test_table_parser_rejects_a_module_placed_twice():
    text = "| 1 base | `a` | x | | |\n| 2 top | `a` | y | | |\n"
    with pytest.raises(ValueError, match="twice"):
        read_layers(text)

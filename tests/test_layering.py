"""The package layering, checked on the source: imports point down `tasks -> robots -> models ->
fg_engine` only, and neither fg_engine nor models imports mujoco (DESIGN.md section 2).

Every .py file of the four packages is parsed with `ast`; `import x.y`, `from x.y import z` and
relative imports (resolved against the file's own package) are checked, wherever they stand
(module level, functions, `if TYPE_CHECKING:` blocks).
"""
from __future__ import annotations

import ast
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: the packages, bottom first; a package may import those below it, never those above
STACK = ("fg_engine", "models", "robots", "tasks")
#: third-party packages a package may not import (the math and the agent stay simulator-free)
FORBIDDEN = {"fg_engine": ("mujoco",), "models": ("mujoco",)}


def _package_of(path: Path, root: Path) -> list[str]:
    """The dotted package of a module file, as a list: tasks/apartment/build.py -> [tasks, apartment]."""
    return list(path.relative_to(root).with_suffix("").parts[:-1])


def imported_modules(tree: ast.AST, package: list[str]):
    """(line, absolute module name) of every import in the tree. A relative import is resolved
    against `package` (the importing file's package parts); one that climbs above its top-level
    package (which Python refuses at run time) gives the name None."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            yield node.lineno, node.module or ""
        elif isinstance(node, ast.ImportFrom):
            if node.level > len(package):
                yield node.lineno, None
                continue
            base = ".".join(package[:len(package) - node.level + 1])
            yield node.lineno, f"{base}.{node.module}" if node.module else base


def layer_violations(root: Path) -> list[str]:
    """One line per import that breaks the layering (or a file that does not parse) under root."""
    rank = {name: k for k, name in enumerate(STACK)}
    problems = []
    for package in STACK:
        for path in sorted((root / package).rglob("*.py")):
            where = path.relative_to(root).as_posix()
            try:
                tree = ast.parse(path.read_text(encoding="utf-8"), filename=where)
            except SyntaxError as error:
                problems.append(f"{where}: does not parse ({error.msg})")
                continue
            for line, module in imported_modules(tree, _package_of(path, root)):
                if module is None:
                    problems.append(f"{where}:{line}: {package} has a relative import above its package")
                    continue
                top = module.split(".")[0]
                if top in rank and rank[top] > rank[package]:
                    problems.append(f"{where}:{line}: {package} imports {module} ({' -> '.join(reversed(STACK))})")
                if top in FORBIDDEN.get(package, ()):
                    problems.append(f"{where}:{line}: {package} imports {module} (only robots and tasks may)")
    return problems


def test_the_project_follows_the_layers():
    assert (REPO / "fg_engine").is_dir() and (REPO / "tasks").is_dir()
    assert layer_violations(REPO) == []


def test_one_bad_import_planted_in_a_copy_of_the_project_fails_the_check(tmp_path):
    for package in STACK:
        for path in (REPO / package).rglob("*.py"):
            copy = tmp_path / path.relative_to(REPO)
            copy.parent.mkdir(parents=True, exist_ok=True)
            copy.write_text(path.read_text(encoding="utf-8"), encoding="utf-8")
    assert layer_violations(tmp_path) == []
    planted = tmp_path / "models" / "__init__.py"
    lines = planted.read_text(encoding="utf-8").count("\n")
    planted.write_text(planted.read_text(encoding="utf-8") + "from robots.fetch import ARM_REST\n", encoding="utf-8")
    assert layer_violations(tmp_path) == [
        f"models/__init__.py:{lines + 1}: models imports robots.fetch (tasks -> robots -> models -> fg_engine)"]


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    """A small project tree: the four packages (each with an __init__.py) and `files`."""
    for package in STACK:
        (tmp_path / package).mkdir()
        (tmp_path / package / "__init__.py").write_text("")
    for name, text in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.parent / "__init__.py").touch()
        path.write_text(textwrap.dedent(text))
    return tmp_path


@pytest.mark.parametrize("path, source, line, module", [
    ("fg_engine/graph.py", "import numpy\nimport models.agent\n", 2, "models.agent"),
    ("fg_engine/graph.py", "def f():\n    from robots import fetch\n", 2, "robots"),
    ("fg_engine/graph.py", "from mujoco import MjModel\n", 1, "mujoco"),
    ("models/goals.py", "import tasks.env as env\n", 1, "tasks.env"),
    ("models/goals.py", "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import mujoco\n", 3, "mujoco"),
    ("robots/fetch.py", "import numpy as np\n\n\nclass Fetch:\n    import tasks.scene\n", 5, "tasks.scene"),
])
def test_a_planted_bad_import_is_named_with_its_file_and_line(tmp_path, path, source, line, module):
    root = _tree(tmp_path, {path: source})
    problems = layer_violations(root)
    assert len(problems) == 1
    assert problems[0].startswith(f"{path}:{line}: {path.split('/')[0]} imports {module} ")


@pytest.mark.parametrize("path, source", [("robots/sub/arm.py", "from ...tasks import env\n"),
                                          ("models/goals.py", "from .. import tasks\n")])
def test_a_relative_import_above_its_package_is_caught(tmp_path, path, source):
    assert layer_violations(_tree(tmp_path, {path: source})) == [
        f"{path}:1: {path.split('/')[0]} has a relative import above its package"]


def test_imports_down_the_stack_and_within_a_package_are_allowed(tmp_path):
    root = _tree(tmp_path, {
        "tasks/env.py": "import mujoco\nfrom robots.fetch import ARM_REST\nimport models.goals, fg_engine\n",
        "robots/fetch.py": "import mujoco\nfrom models import goals\nfrom . import grasp\nfrom .grasp import MagicGrasp\n",
        "robots/sub/arm.py": "from ..grasp import MagicGrasp\nfrom .. import fetch\n",
        "robots/grasp.py": "import numpy as np\n",
        "models/goals.py": "from fg_engine.graph import Graph\nfrom .agent import facts\n",
        "fg_engine/graph.py": "import numpy, scipy.sparse\nfrom . import gaussian\n",
    })
    assert layer_violations(root) == []


def test_a_file_that_does_not_parse_is_reported(tmp_path):
    root = _tree(tmp_path, {"models/broken.py": "def f(:\n"})
    assert layer_violations(root) == ["models/broken.py: does not parse (invalid syntax)"]

"""Every test module declares its kind in a module-level ``pytestmark`` (conftest.py's
docstring, CONTRIBUTING.md): exactly one of ``unit`` and ``graph``, and ``slow`` beside it for
a module that takes more than ~20 s, so that ``-m "not slow"`` is the quick loop."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

TEST_DIR = Path(__file__).resolve().parent


def module_marks(path: Path) -> set[str] | None:
    """The marker names of ``path``'s module-level ``pytestmark``; None without one."""
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "pytestmark" for t in node.targets):
            values = node.value.elts if isinstance(node.value, (ast.List, ast.Tuple)) else [
                node.value]
            return {v.attr for v in values if isinstance(v, ast.Attribute)}
    return None


@pytest.mark.parametrize("path", sorted(TEST_DIR.glob("test_*.py")), ids=lambda p: p.name)
def test_every_module_says_whether_it_is_unit_or_graph(path: Path) -> None:
    marks = module_marks(path)
    assert marks is not None, f"{path.name}: no module-level pytestmark"
    assert len(marks & {"unit", "graph"}) == 1 and marks <= {"unit", "graph", "slow"}, marks

"""``docs/interfaces.md`` lists every field of every named vector the code publishes (issue 28:
it listed 16 of the 26 fields of ``<ac>/situation``). Regenerate the table with
``python -m bvr_nodes.nodes.contract docs/interfaces.md``."""

from __future__ import annotations

from pathlib import Path

import pytest

from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.nodes import contract

pytestmark = pytest.mark.unit

PAGE = Path(__file__).resolve().parents[1] / "docs" / "interfaces.md"


def test_the_pages_fields_table_is_the_codes() -> None:
    text = PAGE.read_text(encoding="utf-8")
    assert contract.update_page(text) == text, (
        "docs/interfaces.md is out of date: run python -m bvr_nodes.nodes.contract "
        "docs/interfaces.md")


def test_the_table_names_every_situation_field() -> None:
    table = contract.fields_table()
    row = next(r for r in table.splitlines() if r.startswith("| `<ac>/situation`"))
    assert all(f"`{name}`" in row for name in Situation.field_names())
    assert f"| {len(Situation.field_names())} |" in row

"""docs/planning.md's settings and presets table is the one the dataclasses give."""

from __future__ import annotations

from pathlib import Path

from gcs_planner.planning.presets import settings_table

DOC = Path(__file__).resolve().parents[1] / "docs" / "planning.md"


def test_settings_table_in_the_doc_is_current() -> None:
    text = DOC.read_text(encoding="utf-8")
    table = text.split("<!-- BEGIN settings_table -->\n", 1)[1].split("<!-- END settings_table -->", 1)[0]
    assert table == settings_table(), "regenerate the table of docs/planning.md from presets.settings_table()"

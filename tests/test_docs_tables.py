"""Docs tables that name code are checked against the code (they drifted before)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_sim_readme_names_every_sim_module() -> None:
    text = (REPO / "gcs_planner" / "sim" / "README.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`(\w+)\.py`", text))
    modules = {p.stem for p in (REPO / "gcs_planner" / "sim").glob("*.py") if p.stem != "__init__"}
    assert modules - named == set(), f"sim/README.md leaves out {sorted(modules - named)}"
    assert named - modules == set(), f"sim/README.md names modules that do not exist: {sorted(named - modules)}"


def test_architecture_doc_names_every_package() -> None:
    text = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    pkg = REPO / "gcs_planner"
    tops = {p.name for p in pkg.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    tops |= {p.stem for p in pkg.glob("*.py") if p.stem != "__init__"}
    missing = sorted(t for t in tops if f"`{t}" not in text)
    assert not missing, f"docs/architecture.md leaves out {missing}"


@pytest.mark.parametrize("doc", ["README.md", "docs/site-format.md", "docs/planning.md"])
def test_docs_name_the_default_planner(doc: str) -> None:
    from gcs_planner.planning.params import PlannerParams
    from gcs_planner.planning.presets import DEFAULT

    assert PlannerParams().planner == DEFAULT
    text = (REPO / doc).read_text(encoding="utf-8")
    assert f"`{DEFAULT}`" in text, f"{doc} does not name the default planner {DEFAULT!r}"
    assert "layered-bridge` (the route's default)" not in text

"""The committed example mission of the single-tower site is what the code plans today."""

from __future__ import annotations

import importlib.util
import json

import pytest


def _make_missions(repo_root):
    spec = importlib.util.spec_from_file_location("make_missions", repo_root / "tools" / "make_missions.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_single_tower_mission_matches_the_golden_files(repo_root, tmp_path):
    golden = repo_root / "missions" / "single-tower"
    assert golden.is_dir(), "run `make missions` to create missions/single-tower"
    mm = _make_missions(repo_root)
    mm.make(repo_root / "configs" / "sites" / "single-tower.yaml", "ardupilot", tmp_path / "new")
    from gcs_planner.outdir import (
        MARKER,  # bookkeeping (output folders), not mission content
    )

    names = sorted(p.name for p in golden.iterdir() if p.name != MARKER)
    assert names == sorted(p.name for p in (tmp_path / "new").iterdir() if p.name != MARKER)
    for name in names:
        old = (golden / name).read_text()
        new = (tmp_path / "new" / name).read_text()
        if name.endswith((".json", ".plan", ".geojson")):
            assert json.loads(new) == json.loads(old), f"{name} differs: run `make missions` and review"
        assert new == old, f"{name} differs: run `make missions` and review the diff"

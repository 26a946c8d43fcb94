"""`gcs-planner plan`: files on success, exit 2 for bad config, exit 3 and nothing written on a planning failure."""

from __future__ import annotations

import json

import pytest
import yaml

from gcs_planner.cli import main

FILES = {"mission.plan", "mission.waypoints", "mission.geojson", "summary.json", "scene.json"}


def _site_file(repo_root, tmp_path, **changes):
    data = yaml.safe_load((repo_root / "configs" / "sites" / "single-tower.yaml").read_text())
    for section, values in changes.items():
        data.setdefault(section, {}).update(values)
    path = tmp_path / "site.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def test_plan_writes_the_four_files_and_the_report(repo_root, tmp_path, capsys):
    site = _site_file(repo_root, tmp_path, inspection={"targets": ["head"]})
    code, out, err = _run(["plan", str(site), "-o", str(tmp_path / "out"),
                           "--autopilot", "px4", "--planner", "layered-connect", "--seed", "3"], capsys)
    assert code == 0, err
    # issue 17: no silent stretch: bars for towers and legs, then a line for the report
    assert "legs" in err and f"writing {tmp_path / 'out' / 'report.html'} ..." in err
    assert {p.name for p in (tmp_path / "out").iterdir()} == FILES | {"report.html", "plotly.min.js", ".gcs-planner.json"}
    page = (tmp_path / "out" / "report.html").read_text()
    assert 'src="plotly.min.js"' in page
    # the page names the user's folder, not the staging folder it was written in
    assert f"<p>mission {tmp_path / 'out'}" in page and ".tmp-" not in page
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert (summary["autopilot"], summary["planner"], summary["seed"]) == ("px4", "layered-connect", 3)
    assert summary["recheck_passed"] is True
    assert "viewpoints on 1 tower," in out


def test_bad_config_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ntowers: []\n")
    code, _, err = _run(["plan", str(bad), "-o", str(tmp_path / "out")], capsys)
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1 and "bad.yaml" in err
    assert not (tmp_path / "out").exists()


def test_unknown_planner_exits_2(repo_root, tmp_path, capsys):
    site = _site_file(repo_root, tmp_path)
    code, _, err = _run(["plan", str(site), "-o", str(tmp_path / "out"), "--planner", "nope"], capsys)
    assert code == 2 and "--planner" in err and "layered" in err
    assert not (tmp_path / "out").exists()


def test_planning_failure_exits_3_and_writes_nothing(repo_root, tmp_path, capsys):
    # one target kind: the transit check fails the same, after a fraction of the ordering work
    site = _site_file(repo_root, tmp_path, safety={"max_altitude_agl": 30.0}, inspection={"targets": ["base"]})
    code, _, err = _run(["plan", str(site), "-o", str(tmp_path / "out"), "--no-progress"], capsys)
    assert code == 3
    assert err.startswith("error: T1: transit altitude") and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["site.yaml"]

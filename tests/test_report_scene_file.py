"""scene.json: a mission folder carries the geometry its reports draw (issue 17)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from report_samples import write_sample_mission_dir, write_sample_site

from gcs_planner.config import load_site
from gcs_planner.errors import MissionError
from gcs_planner.geo import GeoPoint, LocalFrame
from gcs_planner.mission.samples import DEFAULT_HOME
from gcs_planner.report.data import load_report_data
from gcs_planner.report.scene_file import SCENE_FILE, read_scene_file, write_scene_file
from gcs_planner.report.scene_geometry import scene_geometry

REPO = Path(__file__).resolve().parents[1]


def test_round_trip_and_another_frame(tmp_path):
    site = load_site(write_sample_site(tmp_path / "site.yaml"))
    frame = LocalFrame(DEFAULT_HOME)
    write_scene_file(scene_geometry(site, frame), frame, tmp_path)
    same = read_scene_file(tmp_path / SCENE_FILE, frame)
    direct = scene_geometry(site, frame)
    for a, b in zip(same.towers, direct.towers):
        np.testing.assert_allclose(a.segments, b.segments, atol=0.006)  # stored to 1 cm
    # a mission whose home moved 30 m east: the file's points carried over geodetically
    # agree with the site placed directly in the moved frame (an independent computation)
    p = frame.to_geodetic(np.array([30.0, 0.0, 0.0]))
    moved = LocalFrame(GeoPoint(p.lat, p.lon, DEFAULT_HOME.alt))
    got = read_scene_file(tmp_path / SCENE_FILE, moved)
    want = scene_geometry(site, moved)
    for a, b in zip(got.towers, want.towers):
        np.testing.assert_allclose(a.segments, b.segments, atol=0.01)
    np.testing.assert_allclose(got.towers[0].segments[..., 0], direct.towers[0].segments[..., 0] - 30.0, atol=0.05)
    np.testing.assert_allclose(got.wires[0].points, want.wires[0].points, atol=0.01)


def test_a_folder_with_scene_json_draws_towers_without_a_site(tmp_path):
    site = load_site(write_sample_site(tmp_path / "site.yaml"))
    folder = write_sample_mission_dir(tmp_path / "m")  # summary.json records no site
    assert load_report_data(folder).scene is None
    frame = LocalFrame(DEFAULT_HOME)
    write_scene_file(scene_geometry(site, frame), frame, folder)
    data = load_report_data(folder)
    assert data.scene is not None and [t.id for t in data.scene.towers] == ["T1", "T2"]
    assert not any("not drawn" in n for n in data.notes)


def test_the_example_missions_carry_their_scene(tmp_path):
    """Every committed example folder has one, and a fly-style copy (mission/) reads it."""
    for folder in sorted((REPO / "missions").iterdir()):
        assert (folder / SCENE_FILE).is_file(), f"{folder.name}: run `make missions`"
    fly_out = tmp_path / "fly"
    shutil.copytree(REPO / "missions" / "single-tower", fly_out / "mission")
    data = load_report_data(fly_out)
    assert data.scene is not None and data.scene.towers[0].inspected


def test_a_broken_scene_file_is_a_mission_error(tmp_path):
    (tmp_path / SCENE_FILE).write_text('{"format": "other"}')
    with pytest.raises(MissionError, match="scene.json: not a readable scene file"):
        read_scene_file(tmp_path / SCENE_FILE, LocalFrame(DEFAULT_HOME))

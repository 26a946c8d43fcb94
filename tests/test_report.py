"""Report: route rebuilt from mission files, figures' artists, tables, the HTML page, CLI."""

from __future__ import annotations

import json
from pathlib import Path
import re

import numpy as np
import pytest
from matplotlib.collections import PathCollection
from report_samples import (
    write_sample_flight,
    write_sample_mission_dir,
    write_sample_site,
    write_sample_tlog,
)

from gcs_planner.cli import main
from gcs_planner.errors import LinkError, MissionError
from gcs_planner.mission.samples import sample_route
from gcs_planner.report import figures as F
from gcs_planner.report.data import load_report_data, mission_folder
from gcs_planner.report.html import report_html, write_report
from gcs_planner.report.labels import readable
from gcs_planner.report.plot3d import scene_3d
from gcs_planner.report.tables import (
    legs_table,
    metrics_table,
    mission_items_tables,
    towers_table,
    viewpoints_table,
)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    site = write_sample_site(root / "site.yaml")
    mission_dir = write_sample_mission_dir(root / "mission", site_path=str(site))
    return mission_dir


@pytest.fixture(scope="module")
def data(folder):
    probe = load_report_data(folder)
    csv = write_sample_flight(folder.parent / "telemetry.csv", probe.mission)
    return load_report_data(folder, telemetry=csv)


def _gids(artists, gid):
    return [a for a in artists if a.get_gid() == gid]


# ------------------------------------------------------------------ loading
def test_route_from_files_matches_the_planned_route(data):
    planned = sample_route()
    assert [v.label for v in data.route.viewpoints] == [v.label for v in planned.viewpoints]
    got = np.array([w.position for w in data.route.waypoints])
    want = np.array([w.position for w in planned.waypoints])
    np.testing.assert_allclose(got, want, atol=0.02)  # MISSION_ITEM_INT: 1e-7 deg ~ 1 cm
    assert len(data.route.legs) == len(planned.legs)
    assert [v.standoff for v in data.route.viewpoints] == [v.standoff for v in planned.viewpoints]
    assert data.route.takeoff_alt == pytest.approx(planned.takeoff_alt)


def test_without_summary_legs_split_at_viewpoints(tmp_path):
    d = load_report_data(write_sample_mission_dir(tmp_path, with_summary=False))
    # vp, vp, transit, vp, vp: the transit vertex lies inside the second leg
    assert [len(leg.path) for leg in d.route.legs] == [2, 3, 2]
    assert d.scene is None and any("summary.json" in n for n in d.notes)
    assert any("towers and wires are not drawn" in n for n in d.notes)


def test_site_comes_from_summary_site_path(data):
    assert data.scene is not None
    assert [t.id for t in data.scene.towers] == ["T1", "T2"]
    base = np.array([t.base for t in data.scene.towers])
    np.testing.assert_allclose(base[:, :2], [[0.0, 20.0], [0.0, 80.0]], atol=0.01)


def test_fly_output_folder_is_accepted_and_missing_plan_is_an_error(tmp_path, folder):
    assert mission_folder(folder.parent) == folder.parent / "mission"
    with pytest.raises(MissionError, match="mission.plan"):
        mission_folder(tmp_path)


def test_flight_csv_is_compared_with_the_plan(data):
    f = data.flight
    assert f.track.enu.shape == f.planned_enu.shape
    assert 0.1 < f.report.cross_track_rms_m < 1.0  # the sample flight's 0.3 m noise per axis
    assert f.report.photos_taken == f.report.photos_planned - 1
    assert np.all(f.cross_track_m >= 0) and len(f.cross_track_m) == len(f.track.t)
    assert f.in_mission.any() and not f.in_mission.all()


def test_flight_tlog_reads_like_the_csv(folder, data, tmp_path):
    tlog = write_sample_tlog(tmp_path / "flight.tlog", data.mission)
    f = load_report_data(folder, telemetry=tlog).flight
    np.testing.assert_allclose(f.track.enu, data.flight.track.enu, atol=0.05)  # CSV: 1 cm digits
    assert f.report.photos_taken == data.flight.report.photos_taken
    assert f.report.cross_track_rms_m == pytest.approx(data.flight.report.cross_track_rms_m, abs=0.01)


def test_not_a_telemetry_csv_is_a_link_error(folder, tmp_path):
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(LinkError, match="missing columns"):
        load_report_data(folder, telemetry=bad)


# ------------------------------------------------------------------ figures
def test_scene_figure_artists(data):
    fig = F.scene_figure(data.route, data.scene, data.flight)
    ax = fig.axes[0]
    assert len(_gids(ax.lines, "leg")) == len(data.route.legs)
    assert len(_gids(ax.collections, "viewpoint")) == len(data.route.viewpoints)
    assert len(_gids(ax.collections, "tower")) == 2
    assert len(_gids(ax.lines, "wire")) == len(data.scene.wires)
    assert len(_gids(ax.lines, "fence")) == 2  # floor and ceiling rings
    assert len(_gids(ax.lines, "flown")) == 1
    photos = _gids(ax.collections, "photos")[0]
    assert isinstance(photos, PathCollection)
    assert len(photos.get_offsets()) == sum(v.photo for v in data.route.viewpoints)


def test_frustum_points_along_heading_and_pitch():
    vp = sample_route().viewpoints[0]  # heading 90 (east), pitch -21.8
    seg = F.frustum_segments(vp, depth=2.0)
    assert seg.shape == (8, 2, 3)
    np.testing.assert_allclose(seg[:4, 0], np.tile(vp.position, (4, 1)))
    mean_ray = (seg[:4, 1] - seg[:4, 0]).mean(axis=0)
    mean_ray /= np.linalg.norm(mean_ray)
    np.testing.assert_allclose(mean_ray, F.view_direction(90.0, -21.8), atol=1e-9)
    assert F.view_direction(90.0, -21.8)[0] > 0.9 and F.view_direction(0.0, 0.0)[1] == 1.0


def test_projection_and_profile_figures(data):
    proj = F.projections_figure(data.route, data.scene)
    assert len(proj.axes) == 3
    for ax, (i, j) in zip(proj.axes, ((0, 1), (0, 2), (1, 2))):
        drawn = [p for c in _gids(ax.collections, "leg") for p in c.get_segments()]  # a polyline a leg
        assert sorted(map(np.ndarray.tobytes, drawn)) == sorted(
            np.asarray(leg.path)[:, [i, j]].tobytes() for leg in data.route.legs)
        (marks,) = _gids(ax.lines, "viewpoint")
        assert len(marks.get_xdata()) == len(data.route.viewpoints)
    prof = F.altitude_profile_figure(data.route, data.scene).axes[0]
    legs = _gids(prof.lines, "leg")
    assert len(legs) == len(data.route.legs)
    assert max(legs[-1].get_xdata()) == pytest.approx(sum(leg.length_m for leg in data.route.legs), rel=1e-6)


def test_flight_figures(data):
    fig = F.flight_xyz_figure(data.flight)
    assert len(fig.axes) == 3
    for k, ax in enumerate(fig.axes):
        (flown,) = _gids(ax.lines, "flown")
        np.testing.assert_allclose(flown.get_ydata(), data.flight.track.enu[:, k])
        assert len(_gids(ax.lines, "planned")) == 1
        assert _gids(ax.patches, "outside_mission")
    (xte,) = _gids(F.cross_track_figure(data.flight).axes[0].lines, "cross_track")
    np.testing.assert_allclose(xte.get_ydata(), data.flight.cross_track_m)


def test_tree_path_figure():
    nodes = np.array([[0, 0, 0], [1, 0, 0.3], [2, 0, 0.6], [1, 1, 0.3]], float)
    fig = F.tree_path_figure(nodes, np.array([-1, 0, 1, 0]), nodes[:3], start=nodes[0], goal=nodes[2],
                             obstacles=[np.array([[0, 2, 0], [0, 2, 3]], float)])
    fig.canvas.draw()  # 3-D collections hold their projected segments after a draw
    ax3d = fig.axes[0]
    (tree,) = _gids(ax3d.collections, "tree")
    assert len(tree.get_segments()) == 3
    assert len(_gids(ax3d.lines, "path")) == 1 and len(_gids(ax3d.collections, "obstacle")) == 1
    assert [a.get_title() for a in fig.axes[1:]] == ["tree and path, east-up projection", "tree and path, north-up projection"]


# ------------------------------------------------------------------ tables
def test_mission_items_table_like_qgc(data):
    items, fence, rally = mission_items_tables(data)
    m = data.mission
    assert len(items.rows) == len(m.items) and len(fence.rows) == len(m.fence) and len(rally.rows) == len(m.rally)
    commands = [r[1] for r in items.rows]
    assert "NAV_WAYPOINT" in commands and "IMAGE_START_CAPTURE" in commands and commands[-1] == "NAV_RETURN_TO_LAUNCH"
    wp = next(r for r, i in zip(items.rows, m.items) if i.command == 16 and i.seq > 0)
    # the frame the mission.plan holds (QGC lists that), not the wire's _INT form
    from gcs_planner.mission.plan_file import plan_dict

    in_file = {it["doJumpId"]: it["frame"] for it in plan_dict(m)["mission"]["items"]}
    assert wp[2] == f"{in_file[int(wp[0])]} GLOBAL_RELATIVE_ALT" == "3 GLOBAL_RELATIVE_ALT"
    item = m.items[int(wp[0])]
    assert wp[7] == f"{item.lat:.7f}" and wp[8] == f"{item.lon:.7f}"


def test_viewpoints_table_says_which_photos_were_taken(data):
    t = viewpoints_table(data)
    taken = [r[t.headers.index("photo taken")] for r in t.rows]
    assert taken == ["yes", "yes", "yes", "no"]
    assert {r[t.headers.index("standoff (m)")] for r in t.rows} == {"5.00"}
    assert len(t.headers) == len(t.rows[0]) and t.headers[-1] == "pitch error (°)"
    metrics = dict(metrics_table(data).rows)
    # an older CSV ("photo N") came from CAMERA_IMAGE_CAPTURED
    assert metrics["flight: photos confirmed by"] == "CAMERA_IMAGE_CAPTURED"
    assert "flight: worst photo pitch error (°)" in metrics


def test_legs_towers_metrics_tables(data):
    legs = legs_table(data)
    assert len(legs.rows) == len(data.route.legs)
    assert all(float(r[legs.headers.index("flight time (s)")]) > 0 for r in legs.rows)
    assert [r[legs.headers.index("tree nodes")] for r in legs.rows] == ["10", "20", "30", "40"]
    towers = towers_table(data)
    assert [(r[0], r[1], r[-2]) for r in towers.rows] == [("T1", "ZM", "2"), ("T2", "ZM", "2")]
    metrics = dict(metrics_table(data).rows)
    assert metrics["flight: cross-track RMS (m)"] == f"{data.flight.report.cross_track_rms_m:.2f}"
    assert metrics["planner"] == "direct"
    from dataclasses import replace

    cut = replace(data, flight_info={**data.flight_info, "outages": [{"start_s": 42.0, "duration_s": 75.0}]})
    assert dict(metrics_table(cut).rows)["flight: link lost at 42.0 s (vehicle on its own)"] == "75.0 s"


# ------------------------------------------------------------------ page and CLI
def test_plotly_figure_has_one_trace_per_leg(data):
    fig = scene_3d(data.route, data.scene, data.flight)
    metas = [t.meta for t in fig.data]
    assert metas.count("leg") == len(data.route.legs)
    assert metas.count("tower") == 2 and "viewpoints" in metas and "flown" in metas and "ground" in metas


def test_page_is_self_contained(data):
    page = report_html(data, figures=False)
    # plotly.js holds URL strings (logo link, map tiles) it never loads for 3-D plots;
    # the browser test checks no request is made, here the markup outside scripts
    markup = re.sub(r"<script\b.*?</script>", "", page, flags=re.S)
    assert "<script src" not in page and "<link" not in markup
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", markup)
    assert "MathJax.Hub" not in page.split("<body>")[0]
    assert "window.reportReady = true" in page
    for key in ("towers", "viewpoints", "photo_quality", "legs", "metrics", "items", "fence", "rally"):
        assert f'id="table-{key}"' in page
    assert len(page) > 3_000_000  # plotly.js is inside


def test_report_command_and_write_report(folder, tmp_path, capsys):
    out = tmp_path / "r.html"
    with pytest.raises(SystemExit) as exc:
        main(["report", str(folder), "-o", str(out), "--png", str(tmp_path / "png")])
    assert exc.value.code == 0
    assert out.is_file() and out.read_text().count('<img alt=') == 3
    assert len(list((tmp_path / "png").glob("*.png"))) == 3
    again = write_report(folder, tmp_path / "w.html")
    assert again.read_text().count('id="table-') == 8  # with photo_quality


def test_report_command_bad_folder_is_one_line_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["report", str(tmp_path), "-o", str(tmp_path / "r.html")])
    assert exc.value.code == MissionError.exit_code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mission.plan" in err[0]
    assert not (tmp_path / "r.html").exists()


def test_summary_json_is_read_as_written(folder):
    summary = json.loads((folder / "summary.json").read_text())
    assert load_report_data(folder).summary == summary


def test_viewpoint_labels_are_words_with_the_code_beside(data):
    t = viewpoints_table(data)
    v = data.route.viewpoints[0]
    row = t.rows[0]
    assert row[t.headers.index("code (files)")] == v.label and "/" in v.label
    assert row[t.headers.index("viewpoint")] == readable(v.label) != v.label
    assert "_" not in row[t.headers.index("viewpoint")] and "#" not in row[t.headers.index("viewpoint")]


def test_the_3d_legend_shows_the_colours_drawn(data):
    from gcs_planner.report.plot3d import route_traces

    legs = [tr for tr in route_traces(data.route) if tr.meta == "leg"]
    by_group: dict = {}
    for tr in legs:
        by_group.setdefault(tr.legendgroup, set()).add(tr.line.color)
    assert all(len(colours) == 1 for colours in by_group.values())  # one colour per legend entry
    assert sum(bool(tr.showlegend) for tr in legs) == len(by_group)


@pytest.mark.parametrize("example", ["single-tower", "line-220kv", "line-220kv-px4"])
def test_the_legs_come_back_with_their_planners_from_a_mission_flown_on_the_move(example):
    # single-tower / line-220kv are ArduPilot move missions: braking points and the way
    # down the take-off column are waypoints the route has not (they once made every
    # leg 'unknown' in the report); line-220kv-px4 stops at every photo
    folder = Path(__file__).resolve().parents[1] / "missions" / example
    rows = json.loads((folder / "summary.json").read_text())["per_leg"]
    route = load_report_data(folder, None, None).route
    assert [(leg.start_label, leg.end_label, leg.planner) for leg in route.legs] == [
        (r["from"], r["to"], r["planner"]) for r in rows]
    assert [leg.min_clearance_m for leg in route.legs] == [r["min_clearance_m"] for r in rows]
    waypoints = [w.position for w in route.waypoints]
    assert [leg.path[0] for leg in route.legs] == waypoints[:1] + [leg.path[-1] for leg in route.legs][:-1]
    assert route.legs[-1].path[-1] == waypoints[-1]

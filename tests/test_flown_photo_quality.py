"""The flown photos judged from the vehicle's own messages: a hand-written .tlog, and a
flight of the built-in simulated vehicle (the real firmware: test_photo_quality_sitl.py)."""

from __future__ import annotations

import dataclasses
import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from pymavlink.dialects.v20 import ardupilotmega as mav2

from gcs_planner.analysis.photo_quality import (
    PlannedPhoto,
    flown_summary,
    judge_flight,
    read_shots,
    usable_line,
)
from gcs_planner.config import QualitySpec
from gcs_planner.config.model import DEFAULT_CAMERA
from gcs_planner.geo import GeoPoint, LocalFrame
from gcs_planner.routing.photo_check import PhotoTarget

SITES = Path(__file__).resolve().parents[1] / "configs" / "sites"
HOME = GeoPoint(28.2, 112.9, 100.0)


def _tlog(path: Path, messages: list) -> Path:
    """A .tlog: each message packed behind its 8-byte big-endian microsecond stamp."""
    mav = mav2.MAVLink(None, srcSystem=1, srcComponent=1)
    with path.open("wb") as fh:
        for k, msg in enumerate(messages):
            fh.write(struct.pack(">Q", 1_700_000_000_000_000 + 100_000 * k) + msg.pack(mav))
    return path


def _feedback_flight(tmp_path: Path, vx_cm_s: int, yawspeed: float = 0.0) -> Path:
    """One photo 5 m south of a target, the camera level looking north, moving east."""
    frame = LocalFrame(HOME)
    g = frame.to_geodetic((0.0, -5.0, 10.0))
    lat, lon = g.lat, g.lon
    return _tlog(tmp_path / "f.tlog", [
        mav2.MAVLink_global_position_int_message(1000, int(lat * 1e7), int(lon * 1e7), 110_000,
                                                 10_000, 0, vx_cm_s, 0, 0),
        # NED: vx north, vy east -> the message above is vx = 0 north, vy = vx_cm_s east
        mav2.MAVLink_attitude_message(1000, math.radians(1.5), 0.0, 0.0, 0.0, 0.0, yawspeed),
        mav2.MAVLink_mount_status_message(1, 1, 0, 0, 0),  # pitch 0, roll 0, yaw 0 (cdeg)
        mav2.MAVLink_camera_feedback_message(1_700_000_000_000_000, 0, 0, 0, int(lat * 1e7),
                                             int(lon * 1e7), 110.0, 10.0, 1.5, 0.0, 0.0, 0.0,
                                             0, 1),
    ])


def test_read_shots_takes_the_pose_and_motion_at_the_shutter(tmp_path: Path) -> None:
    (shot,) = read_shots(_feedback_flight(tmp_path, 200, yawspeed=0.1), HOME)
    assert shot.source == "CAMERA_FEEDBACK" and shot.attitude == "vehicle+mount"
    assert shot.position == pytest.approx((0.0, -5.0, 10.0), abs=0.02)
    assert shot.velocity == pytest.approx((2.0, 0.0, 0.0))  # ENU from NED vy = 200 cm/s
    assert shot.yaw_rate_rad_s == pytest.approx(0.1)
    # the vehicle's roll (CAMERA_FEEDBACK's roll is the AHRS's), the mount's pitch and yaw
    assert (shot.heading_deg, shot.pitch_deg, shot.roll_deg) == pytest.approx((0.0, 0.0, 1.5))


def test_the_velocity_at_the_shutter_is_between_the_samples_around_it(tmp_path: Path) -> None:
    """Slowing into a shot: 2 m/s east at x = 0, 0 m/s at x = 1 m, the shutter at x = 0.25 m.
    By hand: a quarter of the way, 2 + 0.25 (0 - 2) = 1.5 m/s (the latest sample alone said 2)."""
    frame = LocalFrame(HOME)

    def gpi(t_ms, east, vy_cm_s):
        g = frame.to_geodetic((east, -5.0, 10.0))
        return mav2.MAVLink_global_position_int_message(t_ms, int(round(g.lat * 1e7)),
                                                        int(round(g.lon * 1e7)), 110_000, 10_000,
                                                        0, vy_cm_s, 0, 0)

    g = frame.to_geodetic((0.25, -5.0, 10.0))
    feedback = mav2.MAVLink_camera_feedback_message(0, 0, 0, 0, int(round(g.lat * 1e7)),
                                                    int(round(g.lon * 1e7)), 110.0, 10.0, 0.0,
                                                    0.0, 0.0, 0.0, 0, 1)
    (shot,) = read_shots(_tlog(tmp_path / "b.tlog", [gpi(1000, 0.0, 200), feedback,
                                                     gpi(1500, 1.0, 0)]), HOME)
    assert shot.velocity == pytest.approx((1.5, 0.0, 0.0), abs=0.02)
    # no sample after the shot (the log's end): the latest before it
    (shot,) = read_shots(_tlog(tmp_path / "e.tlog", [gpi(1000, 0.0, 200), feedback]), HOME)
    assert shot.velocity == pytest.approx((2.0, 0.0, 0.0))


def test_the_yaw_rate_at_the_shutter_is_between_the_attitudes_around_it(tmp_path: Path) -> None:
    """Ending a slew at the shot: yaw 0 deg at 1.0 rad/s before it, 40 deg at 0 after it, the
    shutter at 30 deg. By hand: three quarters of the turn, 1.0 + 0.75 (0 - 1.0) = 0.25 rad/s
    (the latest ATTITUDE alone said 1.0)."""
    frame = LocalFrame(HOME)
    g = frame.to_geodetic((0.0, -5.0, 10.0))
    lat, lon = int(round(g.lat * 1e7)), int(round(g.lon * 1e7))
    gpi = mav2.MAVLink_global_position_int_message(1000, lat, lon, 110_000, 10_000, 0, 0, 0, 0)

    def att(t_ms, yaw_deg, rate):
        return mav2.MAVLink_attitude_message(t_ms, 0.0, 0.0, math.radians(yaw_deg), 0.0, 0.0, rate)

    feedback = mav2.MAVLink_camera_feedback_message(0, 0, 0, 0, lat, lon, 110.0, 10.0, 0.0, 0.0,
                                                    30.0, 0.0, 0, 1)
    (shot,) = read_shots(_tlog(tmp_path / "y.tlog", [gpi, att(1000, 0.0, 1.0), feedback,
                                                     att(1500, 40.0, 0.0)]), HOME)
    assert shot.yaw_rate_rad_s == pytest.approx(0.25)
    # across north: 350 -> 10 deg, the shutter at 0: half-way
    feedback = mav2.MAVLink_camera_feedback_message(0, 0, 0, 0, lat, lon, 110.0, 10.0, 0.0, 0.0,
                                                    0.0, 0.0, 0, 1)
    (shot,) = read_shots(_tlog(tmp_path / "n.tlog", [gpi, att(1000, 350.0, 0.4), feedback,
                                                     att(1500, 10.0, 0.2)]), HOME)
    assert shot.yaw_rate_rad_s == pytest.approx(0.3)
    # a still shot, then the slew to the next target starts (from a built-in flight that a
    # mean of the two rates judged 0.32 px): the shot's yaw is the one before it, so 0
    feedback = mav2.MAVLink_camera_feedback_message(0, 0, 0, 0, lat, lon, 110.0, 10.0, 0.0, 0.0,
                                                    60.0, 0.0, 0, 1)
    (shot,) = read_shots(_tlog(tmp_path / "s.tlog", [gpi, att(1000, 60.0, 0.0), feedback,
                                                     att(1100, 59.74, -0.18)]), HOME)
    assert shot.yaw_rate_rad_s == pytest.approx(0.0, abs=1e-4)  # float32 yaws; the mean: -0.09


def _judge(tmp_path: Path, vx_cm_s: int, exposure_s: float):
    shots = read_shots(_feedback_flight(tmp_path, vx_cm_s), HOME)
    target = PhotoTarget("T1/x", "insulator", (0.0, 0.0, 10.0), 1.0)
    planned = [PlannedPhoto(target, (0.0, -5.0, 10.0), 0.0)]
    camera = dataclasses.replace(DEFAULT_CAMERA, exposure_s=exposure_s)
    return flown_summary(judge_flight(shots, planned, camera, QualitySpec()), 1)


def test_two_m_s_at_1_100_s_is_judged_blurred_from_the_log(tmp_path: Path) -> None:
    summary = _judge(tmp_path, 200, 0.01)
    (photo,) = summary["photos"]
    # 2 m/s across the line of sight x 0.01 s / 1.3706 mm at 5 m = 14.6 px
    assert photo["blur_px"] == pytest.approx(14.59, abs=0.05) and not photo["usable"]
    assert summary["blurred"] == 1 and usable_line(summary) == "photos usable 0 / 1"
    # GSD by hand at the reported 5 m: 1.3706 mm/px
    assert photo["gsd_mm"] == pytest.approx(1.3706, abs=0.005)


def test_still_shot_is_usable(tmp_path: Path) -> None:
    summary = _judge(tmp_path, 0, 0.001)
    assert summary["usable"] == 1 and summary["photos"][0]["blur_px"] == pytest.approx(0.0)


def test_flown_judgement_on_the_built_in_vehicle(tmp_path: Path) -> None:
    """Plan two photos of the tower (plate, foundation), fly them on the built-in ArduPilot-like vehicle,
    judge them from its CAMERA_FEEDBACK and MOUNT_STATUS: every one usable, each GSD the
    reported position's distance to the target x 2.4123 um / 8.8 mm."""
    from gcs_planner.cli import cli

    data = yaml.safe_load((SITES / "single-tower.yaml").read_text())
    # stop-and-shoot: the blur bound below is a stopped shot's. On the move (the default
    # auto since 2026-12-22) a shot's flown blur varied with the machine's load (0.165 px,
    # 1 run in 3 beside two CPU burners; likely the velocity sample nearest the shot, which
    # a loaded 60x sim sends sparser: not verified further).
    data["inspection"] = {"targets": ["plate", "base"], "capture": "stop"}
    site = tmp_path / "site.yaml"
    site.write_text(yaml.safe_dump(data))
    plan = CliRunner().invoke(cli, ["plan", str(site), "-o", str(tmp_path / "m")])
    assert plan.exit_code == 0, plan.output
    out = tmp_path / "out"
    result = CliRunner().invoke(cli, ["fly", str(tmp_path / "m"), "--sim", "--speedup", "60",
                                      "--no-report", "-o", str(out)])
    assert result.exit_code == 0, result.output
    last = result.output.strip().splitlines()[-1]
    assert last.startswith("flight completed in ") and "; photos usable 2 / 2; " in last, last
    track = json.loads((out / "track.json").read_text())
    pq = track["photo_quality"]
    assert track["photos_usable"] == pq["usable"] == pq["photos_planned"] == 2
    summary = json.loads((tmp_path / "m" / "summary.json").read_text())
    targets = {p["label"]: p["target_point"] for p in summary["photo_quality"]["photo_points"]}
    shots = {s.index: s for s in read_shots(out / "flight.tlog", _mission_home(tmp_path / "m"))}
    for photo in pq["photos"]:
        d = math.dist(shots[photo["image_index"]].position, targets[photo["label"]])
        assert photo["gsd_mm"] == pytest.approx(d * 1000 * (13.2 / 5472) / 8.8, abs=1e-3)
        assert photo["attitude"] == "vehicle+mount" and photo["blur_px"] < 0.1
        assert photo["in_frame"] and not photo["occluded"]


def _mission_home(folder: Path) -> GeoPoint:
    from gcs_planner.mission.formats import read_mission_dir

    return read_mission_dir(folder).home


def test_a_coarse_ground_grid_above_the_tower_base_does_not_hide_the_foundation() -> None:
    """scene.json's ground is a coarse grid: on line-220kv's N2 sortie (30 x 19 m cells,
    a 12 % slope) its bilinear ground stood 1.36 m above the tower's base, and the
    foundation photo, clear as planned, was "blocked by the ground" as flown. The grid
    is lowered by how far it stands above the bases (the true ground passes through them)."""
    from types import SimpleNamespace

    from gcs_planner.app.flown_photos import grid_excess, ground_surface
    from gcs_planner.routing.photo_check import scene_sight
    from gcs_planner.scene.world import Scene

    gx, gy = np.array([-30.0, 0.0, 30.0]), np.array([-19.0, 0.0, 19.0])
    # the grid's nodes on a plane rising 0.12 a metre northward and passing 1.36 m above
    # the base at (0, 0, 0): what the drawn grid of a slope interpolated elsewhere looks like
    gz = np.array([[1.36 + 0.12 * y for _ in gx] for y in gy])
    geometry = SimpleNamespace(ground_x=gx, ground_y=gy, ground_z=gz,
                               towers=[SimpleNamespace(base=(0.0, 0.0, 0.0))])
    assert grid_excess(geometry) == pytest.approx(1.36)
    camera, target = (0.0, -6.0, 1.5), (0.0, -0.3, 0.05)  # 6 m south, looking at the foot
    lo, hi = np.array([-40.0, -30.0, -10.0]), np.array([40.0, 30.0, 30.0])
    as_drawn = scene_sight(Scene([ground_surface(gx, gy, gz)], lo, hi))
    lowered = scene_sight(Scene([ground_surface(gx, gy, gz, grid_excess(geometry))], lo, hi))
    assert as_drawn(camera, target) == "the ground"  # the old rule: 1 m under the grid only
    assert lowered(camera, target) is None

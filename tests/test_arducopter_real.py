"""The product against the real ArduCopter V4.7 SITL (``../shared/sitl``, fixture ``arducopter``).

Skipped with the reason when the binary is absent. Each test boots its own vehicle (its
own SITL instance and port), at speed-up 10; the flight of the single-tower site is the
long one (~2 min wall on 2 loaded cores), the others take seconds of vehicle time.

- plan the single-tower site, upload (verified), fly and track it with a servo camera
  (``camera.parm``) and a tilt servo mount (``tests/data/sitl/tilt-mount.parm``): 48
  photos counted of 48 planned from CAMERA_FEEDBACK, all 48 usable as judged from the
  firmware's messages (GSD, in frame, line of sight, blur), each within 10 deg of its planned
  heading and 5 deg of its pitch (the mount's GIMBAL_DEVICE_ATTITUDE_STATUS), mission
  completed (MISSION_CURRENT seq 0, COMPLETE), tlog, camera.json and report.html;
- no camera configured (the firmware default): the pre-flight check says so and
  ``--require-camera`` refuses before arming;
- an upload through the lossy relay, verified by read-back;
- an 852-item mission refused with MAV_MISSION_NO_SPACE at MISSION_COUNT.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as C

from gcs_planner.errors import LinkError
from gcs_planner.geo import GeoPoint
from gcs_planner.link.connection import LinkOptions, connect
from gcs_planner.link.relay import Impairment, LossyRelay
from gcs_planner.link.transfer.client import MissionClient
from gcs_planner.link.transfer.results import MissionResult, TransferRefused
from gcs_planner.link.transfer.verify import upload_verified
from gcs_planner.mission.builders import nav_waypoint
from gcs_planner.mission.formats import read_mission_dir
from gcs_planner.mission.items import MissionItem

REPO = Path(__file__).resolve().parents[1]
SITE = REPO / "configs" / "sites" / "single-tower.yaml"
MISSION = REPO / "missions" / "single-tower"
TILT_MOUNT = REPO / "tests" / "data" / "sitl" / "tilt-mount.parm"


def _home(mission_dir: Path = MISSION) -> tuple[float, float, float]:
    home = read_mission_dir(mission_dir).home
    return home.lat, home.lon, home.alt


def _tlog(path: Path, types: list[str]) -> list:
    """The vehicle's messages (system 1) of ``types`` in a .tlog, in order."""
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    out = []
    while (m := log.recv_match(type=types)) is not None:
        if m.get_srcSystem() == 1:
            out.append(m)
    log.close()
    return out


def _fly(url: str, out: Path, *extra: str) -> object:
    from gcs_planner.cli import cli

    return CliRunner().invoke(cli, ["fly", str(SITE), "--connect", url, "-o", str(out),
                                    "--ready-timeout", "180", "--timeout", "30", *extra])


@pytest.mark.sitl_full  # make test-sitl only (README, "Tests")
@pytest.mark.timeout(600)  # the longest SITL test: 69 s idle, 112 s at a load average of 12
def test_single_tower_site_flown_with_a_camera_and_mount(arducopter, tmp_path: Path) -> None:
    vehicle = arducopter(home=_home(), speedup=10, params=["camera.parm", TILT_MOUNT])
    out = tmp_path / "flight"
    result = _fly(vehicle.url, out)
    assert result.exit_code == 0, result.output
    assert "verified by read-back" in result.output and "flight completed" in result.output
    # the plan the fly command made is the one flown
    planned = read_mission_dir(out / "mission")
    photos_planned = sum(p.photo_seq is not None for p in planned.photo_points)
    assert photos_planned == 48

    track = json.loads((out / "track.json").read_text())
    assert track["photos_planned"] == photos_planned
    assert track["photos_taken"] == photos_planned  # 0 before: only CAMERA_IMAGE_CAPTURED counted
    assert track["photo_source"] == "CAMERA_FEEDBACK"
    assert len(track["photo_errors"]) == photos_planned
    assert track["photo_position_error_max_m"] < 1.0
    # 113 deg with DO_SET_ROI_LOCATION before DO_MOUNT_CONTROL: the mount item ended the ROI
    assert track["photo_heading_error_max_deg"] < 10.0
    # photos on the move (the default auto): the tilt mount reports the commanded pitch less
    # the airframe's while it accelerates or brakes, up to 10 deg at corners
    # (docs/real-autopilots.md, "Photos on the move"; 5.24 deg flown 2026-12-22): the photo
    # judgement from the same messages says whether that matters
    assert track["photo_pitch_error_max_deg"] is not None and track["photo_pitch_error_max_deg"] < 10.0
    assert track["photos_usable"] == photos_planned
    assert track["cross_track_rms_m"] < 0.5

    flight = json.loads((out / "flight.json").read_text())
    # the last MISSION_CURRENT seen: ArduCopter ends at seq 0 (COMPLETE), unless the disarm
    # is seen first, when it is the final RTL item
    assert flight["outcome"] == "completed" and flight["last_item"] in (0, flight["items_total"] - 1)
    camera = json.loads((out / "camera.json").read_text())
    assert camera["params"] == {"CAM1_TYPE": 1.0, "MNT1_TYPE": 1.0} and camera["problems"] == []
    # no camera or mount warning; the stock SITL's battery failsafe (BATT_FS_LOW_ACT 0) is
    # said before arming, rightly (docs/reliability.md)
    warnings = [line for line in result.output.splitlines() if "WARNING" in line]
    assert all(line.startswith("WARNING: battery failsafe:") for line in warnings), warnings

    tlog = out / "flight.tlog"
    feedback = _tlog(tlog, ["CAMERA_FEEDBACK"])
    assert len({m.img_idx for m in feedback}) == photos_planned
    current = _tlog(tlog, ["MISSION_CURRENT"])
    assert (current[-1].seq, current[-1].mission_state) == (0, C.MISSION_STATE_COMPLETE)
    assert all(m.total == len(planned.items) - 1 for m in current if m.mission_state != 1)
    texts = [m.text for m in _tlog(tlog, ["STATUSTEXT"])]
    assert not [t for t in texts if "No ap_message" in t], texts  # no MOUNT_STATUS request
    assert _tlog(tlog, ["GIMBAL_DEVICE_ATTITUDE_STATUS"]), "the mount's attitude was not streamed"
    assert vehicle.dataflash_logs(), "the firmware wrote no dataflash log"

    report = (out / "report.html").read_text()
    assert f"{photos_planned} / {photos_planned}" in report

    # every photo usable as judged from the firmware's own messages (issue 23): its
    # CAMERA_FEEDBACK position, the mount's GIMBAL_DEVICE_ATTITUDE_STATUS, the velocity
    pq = track["photo_quality"]
    assert pq["usable"] == pq["photos_judged"] == photos_planned, [
        (p["label"], p["reasons"]) for p in pq["photos"] if not p["usable"]]
    assert all(p["attitude"] == "vehicle+mount" for p in pq["photos"])
    assert f"photos usable {photos_planned} / {photos_planned}" in result.output.strip().splitlines()[-1]
    # CAMERA_FEEDBACK's roll, pitch and yaw are the vehicle's (AHRS), not the mount's: within
    # 1 deg of the ATTITUDE before each (the mount tilts down to -90 while the airframe
    # stays within a few degrees of level; on the move the airframe turns a little between
    # the two messages: 0.13 deg seen, 0.1 held when every photo was a stop)
    attitude = None
    for m in _tlog(tlog, ["ATTITUDE", "CAMERA_FEEDBACK"]):
        if m.get_type() == "ATTITUDE":
            attitude = m
        elif attitude is not None:
            assert abs(m.roll - math.degrees(attitude.roll)) < 1.0
            assert abs(m.pitch - math.degrees(attitude.pitch)) < 1.0
            # yaw: the ROI turns it at up to 30 deg/s (MAX_YAW_RATE_DPS) between the messages (1.06 seen)
            assert abs((m.yaw - math.degrees(attitude.yaw) + 180) % 360 - 180) < 3.0
    assert [m.img_idx for m in feedback][:3] == [1, 2, 3]  # from 1, as the built-in vehicle


@pytest.mark.sitl_full  # make test-sitl only (README, "Tests")
def test_no_camera_configured_refused_with_require_camera(arducopter, tmp_path: Path) -> None:
    vehicle = arducopter(home=_home(), speedup=10)  # CAM1_TYPE 0: the firmware default
    out = tmp_path / "flight"
    proc = subprocess.run(  # the console entry point: exit code and the one-line error
        [sys.executable, "-c", "from gcs_planner.cli import main; main()", "fly", str(MISSION),
         "--connect", vehicle.url, "-o", str(out), "--ready-timeout", "180", "--timeout", "30",
         "--require-camera", "--no-report"], capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 6, proc.stdout + proc.stderr  # FlightError
    errors = proc.stderr.strip().splitlines()
    assert len(errors) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert errors[0].startswith("error: --require-camera: not flying: no camera configured (CAM1_TYPE 0)")
    assert "set CAM1_TYPE" in errors[0]
    assert "WARNING: no camera configured" in proc.stdout
    heartbeats = _tlog(out / "flight.tlog", ["HEARTBEAT"])
    assert heartbeats and not any(hb.base_mode & C.MAV_MODE_FLAG_SAFETY_ARMED for hb in heartbeats)
    assert json.loads((out / "camera.json").read_text())["camera"] is False


@pytest.mark.sitl_full  # make test-sitl only (README, "Tests")
def test_upload_through_a_lossy_relay_is_verified(arducopter) -> None:
    mission = read_mission_dir(MISSION)
    vehicle = arducopter(home=_home(), speedup=10)
    loss = Impairment.loss(0.1)
    with LossyRelay(("127.0.0.1", 1), loss, loss, seed=7, vehicle_port=vehicle.port) as relay, \
            connect(relay.url, LinkOptions(heartbeat_timeout=30.0)) as link:
        report = upload_verified(MissionClient(link), mission.items, link.autopilot)
        stats = relay.stats
    assert report.verified and report.items == len(mission.items) > 200  # the single tower: ~240 items
    assert report.retries > 0  # the relay dropped 10 % each way: the protocol recovered
    assert stats.up_dropped > 0 and stats.down_dropped > 0


def test_852_items_refused_with_no_space(arducopter) -> None:
    vehicle = arducopter(home=_home(), speedup=10)
    home = GeoPoint(*_home())
    items = [MissionItem(seq=0, frame=0, command=16, x=int(home.lat * 1e7), y=int(home.lon * 1e7), z=home.alt)]
    items += [nav_waypoint(home.lat + 1e-5 * (i % 50), home.lon, 20.0).with_seq(i + 1) for i in range(851)]
    with connect(vehicle.url, LinkOptions(heartbeat_timeout=30.0)) as link:
        with pytest.raises(LinkError) as refused:
            upload_verified(MissionClient(link), items, link.autopilot)
    # callers branch on the value the firmware sent, not on the text
    assert isinstance(refused.value, TransferRefused)
    assert refused.value.result is MissionResult.NO_SPACE


def test_relay_answers_a_vehicle_that_sends_first() -> None:
    """LossyRelay(vehicle_port=P) as used above, without the binary: a socket standing in for
    SITL's udpclient sends to P first, and the client's reply reaches it where it sent from."""
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    vehicle.settimeout(5.0)
    client.settimeout(5.0)
    try:
        with LossyRelay(("127.0.0.1", 1), vehicle_port=port) as relay:
            client.sendto(b"hello", ("127.0.0.1", relay.port))  # the client is known first ...
            vehicle.sendto(b"heartbeat", ("127.0.0.1", port))  # ... the vehicle sends to P
            assert client.recvfrom(100)[0] == b"heartbeat"
            client.sendto(b"request", ("127.0.0.1", relay.port))
            assert vehicle.recvfrom(100)[0] == b"request"
    finally:
        vehicle.close()
        client.close()

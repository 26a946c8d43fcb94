"""Photos confirmed by CAMERA_FEEDBACK (ArduPilot's own cameras) or CAMERA_IMAGE_CAPTURED.

The real ArduCopter V4.7 answers each DO_DIGICAM_CONTROL with a CAMERA_FEEDBACK and sends
no CAMERA_IMAGE_CAPTURED (shared/sitl/README.md): the track must count those, once each,
and give every photo its position and attitude error against its viewpoint. The .tlogs
here are written message by message with pymavlink, as the link writes them.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.analysis.photos import (
    FEEDBACK,
    IMAGE_CAPTURED,
    PhotoRecord,
    choose_photos,
    gimbal_angles,
    photo_record,
)
from gcs_planner.analysis.tracking import track_report
from gcs_planner.geo import LocalFrame
from gcs_planner.link.telemetry import CsvRecorder, read_track
from gcs_planner.mission.samples import sample_mission
from gcs_planner.report.flight import read_csv_track
from gcs_planner.sim.telemetry import camera_quaternion


class _Writer:
    """A .tlog: each message behind its 8-byte big-endian microsecond timestamp."""

    def __init__(self, path: Path) -> None:
        self.fh = open(path, "wb")
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.t_us = 1_000_000

    def write(self, msg) -> None:  # noqa: ANN001
        self.t_us += 10_000
        self.fh.write(struct.pack(">Q", self.t_us) + msg.pack(self.mav))

    def close(self) -> None:
        self.fh.close()


def _viewpoints(mission):  # noqa: ANN001, ANN202
    """(planned point, ENU position, lat, lon, rel alt) of each photo viewpoint."""
    frame = LocalFrame(mission.home)
    out = []
    for p in mission.photo_points:
        if p.photo_seq is None:
            continue
        item = mission.items[p.nav_seq]
        enu = frame.to_enu(item.lat, item.lon, mission.home.alt + item.z)
        out.append((p, enu, item.lat, item.lon, item.z))
    return out


def _position(w: _Writer, t_ms: int, lat: float, lon: float, rel: float, home_alt: float) -> None:
    w.write(mavlink.MAVLink_global_position_int_message(
        t_ms, int(lat * 1e7), int(lon * 1e7), int((home_alt + rel) * 1e3), int(rel * 1e3), 0, 0, 0, 65535))


def _feedback(idx: int, lat: float, lon: float, rel: float, home_alt: float, yaw: float, flags: int = 0):
    return mavlink.MAVLink_camera_feedback_message(
        0, 0, 0, idx, int(lat * 1e7), int(lon * 1e7), home_alt + rel, rel, 1.0, -2.0, yaw, 0.0, flags, idx + 1)


def _captured(t_ms: int, idx: int, lat: float, lon: float, rel: float, home_alt: float,
              heading: float, pitch: float):
    return mavlink.MAVLink_camera_image_captured_message(
        t_ms, 0, 0, int(lat * 1e7), int(lon * 1e7), int((home_alt + rel) * 1e3), int(rel * 1e3),
        camera_quaternion(heading, pitch), idx, 1, b"")


def _flight_tlog(path: Path, mission, kinds: tuple[str, ...], offset_m: float = 0.0,  # noqa: ANN001
                 gimbal: bool = False, repeat_feedback: bool = False) -> None:
    """Fly over each viewpoint (``offset_m`` high) and photograph it with ``kinds``."""
    w = _Writer(path)
    home = mission.home
    t = 1000
    for n, (p, _, lat, lon, rel) in enumerate(_viewpoints(mission)):
        t += 500
        w.write(mavlink.MAVLink_attitude_message(t, 0.0, 0.0, math.radians(p.heading_deg), 0, 0, 0))
        if gimbal:
            flags = (mavlink.GIMBAL_DEVICE_FLAGS_ROLL_LOCK | mavlink.GIMBAL_DEVICE_FLAGS_PITCH_LOCK
                     | mavlink.GIMBAL_DEVICE_FLAGS_YAW_IN_VEHICLE_FRAME)
            w.write(mavlink.MAVLink_gimbal_device_attitude_status_message(
                0, 0, t, flags, camera_quaternion(0.0, p.gimbal_pitch_deg + 1.5), 0, 0, 0, 0, 0, 0, 1))
        _position(w, t, lat, lon, rel + offset_m, home.alt)
        if FEEDBACK in kinds:
            w.write(_feedback(n, lat, lon, rel + offset_m, home.alt, p.heading_deg + 3.0))
            if repeat_feedback:
                w.write(_feedback(n, lat, lon, rel + offset_m, home.alt, p.heading_deg + 3.0))
        if IMAGE_CAPTURED in kinds:
            w.write(_captured(t, n, lat, lon, rel + offset_m, home.alt, p.heading_deg + 3.0,
                              p.gimbal_pitch_deg + 1.5))
    w.close()


def test_camera_feedback_alone_counts_every_photo(tmp_path: Path) -> None:
    mission = sample_mission("ardupilot")
    _flight_tlog(tmp_path / "f.tlog", mission, (FEEDBACK,), offset_m=0.8)
    track = read_track(tmp_path / "f.tlog", mission.home)
    report = track_report(mission, track)
    assert report.photos_planned == 4
    assert report.photos_taken == 4  # 0 before: only CAMERA_IMAGE_CAPTURED was counted
    assert report.photo_source == FEEDBACK
    assert len(report.photo_errors) == 4
    for e in report.photo_errors:
        assert e.position_error_m == pytest.approx(0.8, abs=0.05)
        assert e.vertical_error_m == pytest.approx(0.8, abs=0.05)
        assert e.horizontal_error_m == pytest.approx(0.0, abs=0.05)
        assert e.heading_error_deg == pytest.approx(3.0, abs=0.01)
        assert e.pitch_error_deg is None  # the feedback's pitch is the airframe's, no mount report
    assert report.photo_pitch_error_max_deg is None


def test_feedback_with_a_mount_report_has_the_camera_pitch(tmp_path: Path) -> None:
    mission = sample_mission("ardupilot")
    _flight_tlog(tmp_path / "f.tlog", mission, (FEEDBACK,), gimbal=True)
    report = track_report(mission, read_track(tmp_path / "f.tlog", mission.home))
    assert report.photos_taken == 4
    assert [e.pitch_error_deg for e in report.photo_errors] == pytest.approx([1.5] * 4, abs=0.05)
    assert report.photo_pitch_error_max_deg == pytest.approx(1.5, abs=0.05)


def test_both_messages_and_repeats_are_counted_once(tmp_path: Path) -> None:
    mission = sample_mission("ardupilot")
    _flight_tlog(tmp_path / "f.tlog", mission, (FEEDBACK, IMAGE_CAPTURED), repeat_feedback=True)
    report = track_report(mission, read_track(tmp_path / "f.tlog", mission.home))
    assert report.photos_taken == 4  # not 8 (two messages per photo) nor 12 (a feedback re-sent)
    assert report.photo_source == IMAGE_CAPTURED  # a tie goes to the camera's own attitude
    assert [e.pitch_error_deg for e in report.photo_errors] == pytest.approx([1.5] * 4, abs=0.05)


def test_the_stream_with_more_photos_wins() -> None:
    def rec(source: str, index: int) -> PhotoRecord:
        return PhotoRecord(source, index, float(index), 0.0, 0.0, 10.0, 498.0, 0.0, math.nan)

    records = [rec(FEEDBACK, i) for i in range(5)] + [rec(IMAGE_CAPTURED, i) for i in (0, 3)]
    chosen = choose_photos(records)
    assert [(r.source, r.index) for r in chosen] == [(FEEDBACK, i) for i in range(5)]
    assert choose_photos([]) == []


def test_a_feedback_that_is_not_a_photo_is_ignored() -> None:
    video = _feedback(0, 47.0, 8.0, 10.0, 488.0, 90.0, flags=mavlink.CAMERA_FEEDBACK_VIDEO)
    assert photo_record(video, 1.0, 0.0) is None
    photo = photo_record(_feedback(2, 47.0, 8.0, 10.0, 488.0, 370.0), 12.5, 0.0, gimbal=(-30.0, 20.0))
    assert (photo.index, photo.time_s, photo.rel_alt, photo.alt_msl) == (2, 12.5, 10.0, 498.0)
    assert photo.heading_deg == pytest.approx(30.0) and photo.pitch_deg == -30.0  # 370 + 20


def test_gimbal_attitude_in_earth_frame_is_made_relative() -> None:
    flags = mavlink.GIMBAL_DEVICE_FLAGS_YAW_IN_EARTH_FRAME
    msg = mavlink.MAVLink_gimbal_device_attitude_status_message(
        0, 0, 0, flags, camera_quaternion(100.0, -45.0), 0, 0, 0, 0, 0, 0, 1)
    pitch, yaw = gimbal_angles(msg, vehicle_heading_deg=90.0)
    assert pitch == pytest.approx(-45.0) and yaw == pytest.approx(10.0)


class _FakeLink:
    """Just enough of VehicleLink for CsvRecorder: it hands every message to the callback."""

    def __init__(self) -> None:
        self.callback = None

    def subscribe(self, types, callback):  # noqa: ANN001, ANN201
        self.callback = callback
        return self

    def close(self) -> None:
        pass


def test_csv_counts_feedback_photos_once_and_reads_back(tmp_path: Path) -> None:
    mission = sample_mission("ardupilot")
    _flight_tlog(tmp_path / "f.tlog", mission, (FEEDBACK, IMAGE_CAPTURED), offset_m=0.5, gimbal=True,
                 repeat_feedback=True)
    link = _FakeLink()
    recorder = CsvRecorder(link, tmp_path / "telemetry.csv", mission.home)
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(str(tmp_path / "f.tlog"), dialect="ardupilotmega")
    while (msg := log.recv_match()) is not None:
        link.callback(msg)
    log.close()
    recorder.close()
    rows = (tmp_path / "telemetry.csv").read_text().splitlines()
    assert sum(",photo " in r for r in rows) == 12  # every message is logged ...
    csv_track = read_csv_track(tmp_path / "telemetry.csv")
    report = track_report(mission, csv_track)
    assert report.photos_taken == 4  # ... and counted once
    tlog_report = track_report(mission, read_track(tmp_path / "f.tlog", mission.home))
    assert report.photo_source == tlog_report.photo_source
    for a, b in zip(report.photo_errors, tlog_report.photo_errors):
        assert a.label == b.label
        assert a.position_error_m == pytest.approx(b.position_error_m, abs=0.02)
        assert a.heading_error_deg == pytest.approx(b.heading_error_deg, abs=0.2)
        assert a.pitch_error_deg == pytest.approx(b.pitch_error_deg, abs=0.2)
    assert np.isfinite(csv_track.photos_enu).all()

"""Telemetry: a CSV of the flight while it happens, and reading a .tlog back as a track.

The ``.tlog`` itself is written by the link's receive thread (every message, as
received). :class:`CsvRecorder` adds a flat CSV with one row per GLOBAL_POSITION_INT
and one per photo (CAMERA_IMAGE_CAPTURED), carrying the latest attitude, speed,
mission item and gimbal angles.
"""

from __future__ import annotations

import csv
import math
import os
import threading
from pathlib import Path
from typing import Any

import numpy as np

from gcs_planner.analysis.tracking import FlownTrack
from gcs_planner.errors import LinkError
from gcs_planner.geo import GeoPoint, LocalFrame

COLUMNS = (
    "time_s", "lat", "lon", "alt_amsl", "rel_alt", "east", "north", "up", "roll_deg",
    "pitch_deg", "yaw_deg", "ground_speed", "mission_seq", "gimbal_pitch_deg",
    "gimbal_yaw_deg", "event",
)
TYPES = ("GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD", "MISSION_CURRENT", "MOUNT_STATUS",
         "GIMBAL_DEVICE_ATTITUDE_STATUS", "CAMERA_IMAGE_CAPTURED")


class _State:
    """The latest values of everything a row needs."""

    def __init__(self) -> None:
        self.roll = self.pitch = self.yaw = math.nan
        self.speed = math.nan
        self.seq = -1
        self.gimbal_pitch = self.gimbal_yaw = math.nan

    def update(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "ATTITUDE":
            self.roll, self.pitch, self.yaw = (math.degrees(v) for v in (msg.roll, msg.pitch, msg.yaw))
        elif kind == "VFR_HUD":
            self.speed = msg.groundspeed
        elif kind == "MISSION_CURRENT":
            self.seq = msg.seq
        elif kind == "MOUNT_STATUS":
            self.gimbal_pitch, self.gimbal_yaw = msg.pointing_a / 100.0, msg.pointing_c / 100.0
        elif kind == "GIMBAL_DEVICE_ATTITUDE_STATUS":
            w, x, y, z = msg.q
            self.gimbal_pitch = math.degrees(math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x)))))
            self.gimbal_yaw = math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


class CsvRecorder:
    """Write telemetry rows as messages arrive (on the link's receive thread).

    Rows go to ``<path>.part`` and the file is renamed to ``path`` on :meth:`close`, so
    a finished CSV is always whole; the .tlog keeps everything even if we crash.
    """

    def __init__(self, link: Any, path: Path, home: GeoPoint) -> None:
        self.path = Path(path)
        self.frame = LocalFrame(home)
        self.state = _State()
        self.rows = 0
        self._part = self.path.with_name(self.path.name + ".part")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self._part, "w", newline="")
        self._writer = csv.writer(self._fh)
        self._writer.writerow(COLUMNS)
        self._lock = threading.Lock()
        self._sub = link.subscribe(TYPES, self._on_message)

    def _on_message(self, msg: Any) -> bool:
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            self._row(msg.time_boot_ms / 1e3, msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1e3, msg.relative_alt / 1e3, "")
        elif kind == "CAMERA_IMAGE_CAPTURED":
            self._row(msg.time_boot_ms / 1e3, msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1e3,
                      msg.relative_alt / 1e3, f"photo {msg.image_index}")
        else:
            self.state.update(msg)
        return True

    def _row(self, t: float, lat: float, lon: float, alt: float, rel: float, event: str) -> None:
        e, n, u = self.frame.to_enu(lat, lon, self.frame.origin.alt + rel)
        s = self.state
        row = (f"{t:.3f}", f"{lat:.7f}", f"{lon:.7f}", f"{alt:.2f}", f"{rel:.2f}", f"{e:.2f}",
               f"{n:.2f}", f"{u:.2f}", f"{s.roll:.1f}", f"{s.pitch:.1f}", f"{s.yaw:.1f}",
               f"{s.speed:.2f}", s.seq, f"{s.gimbal_pitch:.1f}", f"{s.gimbal_yaw:.1f}", event)
        with self._lock:
            if not self._fh.closed:
                self._writer.writerow(row)
                self.rows += 1

    def close(self) -> None:
        """Stop recording and move the CSV into place. Idempotent."""
        self._sub.close()
        with self._lock:
            if self._fh.closed:
                return
            self._fh.close()
        os.replace(self._part, self.path)


def read_track(tlog: Path, home: GeoPoint) -> FlownTrack:
    """Read a .tlog into a :class:`FlownTrack` in the ENU frame of ``home``."""
    from pymavlink import mavutil

    path = Path(tlog)
    if not path.is_file():
        raise LinkError(f"{path}: no such telemetry log")
    frame = LocalFrame(home)
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    t, enu, heading, seqs, photos = [], [], [], [], []
    yaw_deg, seq = math.nan, -1
    while (msg := log.recv_match(type=["GLOBAL_POSITION_INT", "ATTITUDE", "MISSION_CURRENT", "CAMERA_IMAGE_CAPTURED"])) is not None:
        if msg.get_srcSystem() == 255:
            continue  # our own messages
        kind = msg.get_type()
        if kind == "ATTITUDE":
            yaw_deg = math.degrees(msg.yaw) % 360.0
        elif kind == "MISSION_CURRENT":
            seq = msg.seq
        elif kind == "GLOBAL_POSITION_INT":
            t.append(msg.time_boot_ms / 1e3)
            enu.append(frame.to_enu(msg.lat / 1e7, msg.lon / 1e7, home.alt + msg.relative_alt / 1e3))
            heading.append(msg.hdg / 100.0 if msg.hdg != 65535 else yaw_deg)
            seqs.append(seq)
        else:
            pos = frame.to_enu(msg.lat / 1e7, msg.lon / 1e7, home.alt + msg.relative_alt / 1e3)
            photos.append((msg.time_boot_ms / 1e3, pos, _photo_heading(msg, yaw_deg)))
    log.close()
    return FlownTrack(
        t=np.array(t), enu=np.array(enu).reshape(-1, 3), heading_deg=np.array(heading),
        mission_seq=np.array(seqs, dtype=int),
        photos_t=np.array([p[0] for p in photos]),
        photos_enu=np.array([p[1] for p in photos]).reshape(-1, 3),
        photos_heading_deg=np.array([p[2] for p in photos]),
    )


def _photo_heading(msg: Any, fallback_deg: float) -> float:
    """Camera heading from CAMERA_IMAGE_CAPTURED.q (NED, w x y z); vehicle yaw if unset."""
    w, x, y, z = msg.q
    if abs(w) + abs(x) + abs(y) + abs(z) < 1e-6:
        return fallback_deg
    yaw_ned = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return math.degrees(yaw_ned) % 360.0  # NED yaw is already a heading (clockwise from north)


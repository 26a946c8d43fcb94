"""Telemetry: a CSV of the flight while it happens, and reading a .tlog back as a track.

The ``.tlog`` itself is written by the link's receive thread (every message, as
received: the raw record, never thinned). :class:`CsvRecorder` adds a flat CSV with one
row per GLOBAL_POSITION_INT at most every :data:`CSV_INTERVAL_S` of vehicle time (5 Hz of
the 10 Hz stream; every sample where the mission item changes is kept) and one per
photo message (CAMERA_FEEDBACK or CAMERA_IMAGE_CAPTURED: event ``photo N SOURCE``),
carrying the latest attitude, speed, mission item and gimbal angles (on a photo row:
the camera's pitch and yaw relative to the nose). Photos are counted from one stream,
once each (:mod:`gcs_planner.analysis.photos`).
"""

from __future__ import annotations

import csv
import math
import os
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gcs_planner.analysis.coverage import Coverage, position_coverage
from gcs_planner.analysis.photos import (
    PHOTO_TYPES,
    PhotoRecord,
    PhotoTally,
    choose_photos,
    gimbal_angles,
    photo_record,
    reconcile_photos,
    track_fields,
)
from gcs_planner.analysis.tracking import FlownTrack
from gcs_planner.geo import GeoPoint, LocalFrame, wrap_360, wrap_deg
from gcs_planner.tlog import AutopilotArmed, vehicle_messages

COLUMNS = (
    "time_s", "lat", "lon", "alt_amsl", "rel_alt", "east", "north", "up", "roll_deg",
    "pitch_deg", "yaw_deg", "ground_speed", "mission_seq", "gimbal_pitch_deg",
    "gimbal_yaw_deg", "event",
)
CSV_INTERVAL_S = 0.2  #: s of vehicle time between position rows (1 m at 5 m/s); the .tlog has all
_JITTER_S = 0.02  #: a 10 Hz stream's stamps wander by a few ms: 0.1 + 0.1 s must count as 0.2
TYPES = ("GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD", "MISSION_CURRENT", "MOUNT_STATUS",
         "GIMBAL_DEVICE_ATTITUDE_STATUS", *PHOTO_TYPES)


class _State:
    """The latest values of everything a row needs."""

    def __init__(self) -> None:
        self.roll = self.pitch = self.yaw = math.nan
        self.speed = math.nan
        self.seq = -1
        self.gimbal_pitch = self.gimbal_yaw = math.nan
        self.time_s = 0.0  #: of the latest position sample

    @property
    def gimbal(self) -> tuple[float, float] | None:
        """The mount's latest (pitch, relative yaw), None before any mount report."""
        return None if math.isnan(self.gimbal_pitch) else (self.gimbal_pitch, self.gimbal_yaw)

    def update(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "ATTITUDE":
            self.roll, self.pitch, self.yaw = (math.degrees(v) for v in (msg.roll, msg.pitch, msg.yaw))
        elif kind == "VFR_HUD":
            self.speed = msg.groundspeed
        elif kind == "MISSION_CURRENT":
            self.seq = msg.seq
        elif (angles := gimbal_angles(msg, wrap_360(self.yaw))) is not None:
            self.gimbal_pitch, self.gimbal_yaw = angles


class CsvRecorder:
    """Write telemetry rows as messages arrive (on the link's receive thread).

    Rows go to ``<path>.part`` and the file is renamed to ``path`` on :meth:`close`, so
    a finished CSV is always whole; the .tlog keeps everything even if we crash.
    """

    def __init__(self, link: Any, path: Path, home: GeoPoint, interval_s: float = CSV_INTERVAL_S) -> None:
        self.path = Path(path)
        self.interval_s = interval_s
        self._last: tuple[float, int] | None = None  #: (time_s, mission seq) of the last position row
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
        s = self.state
        if kind == "GLOBAL_POSITION_INT":
            s.time_s = msg.time_boot_ms / 1e3
            if self._due(s.time_s, s.seq):
                self._last = (s.time_s, s.seq)
                self._row(s.time_s, msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1e3, msg.relative_alt / 1e3, "",
                          (s.gimbal_pitch, s.gimbal_yaw))
        elif kind in PHOTO_TYPES:
            photo = photo_record(msg, s.time_s, wrap_360(s.yaw), s.gimbal)
            if photo is not None:
                rel_yaw = wrap_deg(photo.heading_deg - s.yaw) if math.isfinite(s.yaw) else math.nan
                self._row(photo.time_s, photo.lat, photo.lon, photo.alt_msl, photo.rel_alt,
                          f"photo {photo.index} {photo.source}", (photo.pitch_deg, rel_yaw))
        else:
            s.update(msg)
        return True

    def _due(self, t: float, seq: int) -> bool:
        """Whether a position sample at ``t`` gets a row: the first, one ``interval_s``
        after the last row (a vehicle reboot restarts the clock), or a new mission item."""
        if self._last is None:
            return True
        last_t, last_seq = self._last
        return seq != last_seq or not 0.0 <= t - last_t < self.interval_s - _JITTER_S

    def _row(self, t: float, lat: float, lon: float, alt: float, rel: float, event: str,
             gimbal: tuple[float, float]) -> None:
        e, n, u = self.frame.to_enu(lat, lon, self.frame.origin.alt + rel)
        s = self.state
        row = (f"{t:.3f}", f"{lat:.7f}", f"{lon:.7f}", f"{alt:.2f}", f"{rel:.2f}", f"{e:.2f}",
               f"{n:.2f}", f"{u:.2f}", f"{s.roll:.1f}", f"{s.pitch:.1f}", f"{s.yaw:.1f}",
               f"{s.speed:.2f}", s.seq, f"{gimbal[0]:.1f}", f"{gimbal[1]:.1f}", event)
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


@dataclass(frozen=True)
class FlightLog:
    """What a flight's .tlog holds: the track, how much of the flight it covers, the photos."""

    track: FlownTrack
    coverage: Coverage  #: position samples against the armed span (vehicle s)
    photos: tuple[PhotoRecord, ...]  #: one stream, once each (:func:`choose_photos`)
    image_count_before: int | None  #: CAMERA_CAPTURE_STATUS.image_count before arming
    image_count_after: int | None  #: ... after the last disarm

    def photo_tally(self, planned: int) -> PhotoTally:
        """Photos confirmed, inferred and missing (:func:`reconcile_photos`)."""
        return reconcile_photos(self.photos, planned, self.image_count_before, self.image_count_after)


class _ArmedSpan:
    """The vehicle's clock at arming and at disarming, from its heartbeats and stamps."""

    def __init__(self) -> None:
        self.clock: float | None = None
        self.first_clock: float | None = None
        self.start: float | None = None
        self.end: float | None = None
        self.armed = False
        self.ever_armed = False
        self._start_pending = False
        self._autopilot = AutopilotArmed()

    def stamp(self, t: float) -> None:
        if self.clock is not None and t + 5.0 < self.clock:  # a reboot: its clock restarts
            self.first_clock = self.start = self.end = None
            self.ever_armed = False
        self.clock = t
        self.first_clock = t if self.first_clock is None else self.first_clock
        if self._start_pending:
            self.start, self._start_pending = t, False
        if self.armed:
            self.end = t

    def heartbeat(self, msg: Any) -> None:
        if not self._autopilot.heartbeat(msg):
            return
        armed = self._autopilot.armed
        if armed and not self.ever_armed:
            self.ever_armed = True
            if self.clock is None:
                self._start_pending = True
            else:
                self.start = self.clock
        if armed or self.armed:
            self.end = self.clock if self.clock is not None else self.end
        self.armed = armed

    def bounds(self) -> tuple[float, float]:
        if self.ever_armed and self.start is not None and self.end is not None:
            return self.start, self.end
        if self.ever_armed or self.first_clock is None or self.clock is None:
            return math.nan, math.nan  # armed, but the vehicle's clock never came through
        return self.first_clock, self.clock  # never armed: the whole log


def read_flight_log(tlog: Path, home: GeoPoint) -> FlightLog:
    """Read a .tlog into a :class:`FlightLog` in the ENU frame of ``home``.

    Photos come from CAMERA_FEEDBACK or CAMERA_IMAGE_CAPTURED, whichever stream the
    vehicle sent (see :func:`gcs_planner.analysis.photos.choose_photos`); the coverage
    counts GLOBAL_POSITION_INT samples between arming and disarming.
    """
    frame = LocalFrame(home)
    t, enu, heading, seqs = [], [], [], []
    records: list[PhotoRecord] = []
    state = _State()
    span = _ArmedSpan()
    counts: list[tuple[str, int]] = []  #: ("before" / "during" / "after" the flight, image_count)
    wanted = ["GLOBAL_POSITION_INT", "ATTITUDE", "MISSION_CURRENT", "MOUNT_STATUS", "HEARTBEAT",
              "SYSTEM_TIME", "CAMERA_CAPTURE_STATUS", "GIMBAL_DEVICE_ATTITUDE_STATUS", *PHOTO_TYPES]
    for msg in vehicle_messages(tlog, wanted):
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            span.heartbeat(msg)
            continue
        if kind == "CAMERA_CAPTURE_STATUS":
            phase = "before" if not span.ever_armed else "during" if span.armed else "after"
            counts.append((phase, int(msg.image_count)))
            continue
        stamp = getattr(msg, "time_boot_ms", None)
        if stamp is not None and kind != "CAMERA_IMAGE_CAPTURED":
            span.stamp(stamp / 1e3)
        if kind == "GLOBAL_POSITION_INT":
            state.time_s = msg.time_boot_ms / 1e3
            t.append(state.time_s)
            enu.append(frame.to_enu(msg.lat / 1e7, msg.lon / 1e7, home.alt + msg.relative_alt / 1e3))
            heading.append(msg.hdg / 100.0 if msg.hdg != 65535 else wrap_360(state.yaw))
            seqs.append(state.seq)
        elif kind in PHOTO_TYPES:
            photo = photo_record(msg, state.time_s, wrap_360(state.yaw), state.gimbal)
            if photo is not None:
                records.append(photo)
        elif kind != "SYSTEM_TIME":
            state.update(msg)
    photos = choose_photos(records)
    track = FlownTrack(
        t=np.array(t), enu=np.array(enu).reshape(-1, 3), heading_deg=np.array(heading),
        mission_seq=np.array(seqs, dtype=int),
        **track_fields(photos, lambda p: frame.to_enu(p.lat, p.lon, home.alt + p.rel_alt)),
    )
    start, end = span.bounds()
    before = [c for phase, c in counts if phase == "before"]
    after = [c for phase, c in counts if phase == "after"]
    return FlightLog(track, position_coverage(track.t, start, end), tuple(photos),
                     before[-1] if before else None, after[-1] if after else None)


def read_track(tlog: Path, home: GeoPoint) -> FlownTrack:
    """Read a .tlog into a :class:`FlownTrack` in the ENU frame of ``home``
    (:func:`read_flight_log`'s track)."""
    return read_flight_log(tlog, home).track

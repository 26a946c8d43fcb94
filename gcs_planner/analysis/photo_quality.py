"""The photos as flown, judged: GSD, in frame, line of sight and blur from the vehicle's
own messages at each shot.

A flight's ``.tlog`` holds, for each photo, what the firmware reported at the shutter:

- **ArduPilot** (servo / relay camera, ``CAM1_TYPE`` 1-2): ``CAMERA_FEEDBACK`` with the
  position and the *vehicle's* roll, pitch and yaw (AP_Camera_Backend copies the AHRS
  attitude, not the mount's; checked on the real ArduCopter 4.7 SITL with a tilt mount:
  docs/real-autopilots.md, "CAMERA_FEEDBACK"). The camera's pitch and its yaw off the nose
  come from the mount's latest report (``MOUNT_STATUS`` or
  ``GIMBAL_DEVICE_ATTITUDE_STATUS``); without one, the plan's gimbal pitch stands in
  (``attitude`` says so). A tilt-only mount does not take out the vehicle's roll: the
  camera's roll is the vehicle's unless the gimbal reports its own.
- **PX4** (a MAVLink camera): ``CAMERA_IMAGE_CAPTURED`` with the camera's attitude
  quaternion.

The velocity is ``GLOBAL_POSITION_INT``'s (its ``vx, vy, vz``) at the shutter: interpolated
between the sample before the photo message and the one after it, by where the shot lies
between the two samples' positions (clock-free: the photo and position messages carry
different time bases, and a telemetry stream at 2-4 Hz is 0.25-0.5 s apart, in which a
vehicle slowing into a shot changes its speed by up to ~1 m/s); the latest sample alone
when none follows. The yaw rate is ``ATTITUDE.yawspeed`` at the shutter the same way:
between the ATTITUDE before the photo message and the one after it, by where the shot's
yaw lies between theirs (a loaded built-in vehicle at 60x sends ATTITUDE a vehicle second or
more apart, and the one before a passing shot could still be slewing to it at 60 deg/s).
The gimbal's pitch rate is the change between its last two reports (or
``GIMBAL_DEVICE_ATTITUDE_STATUS``'s own rate). Each photo is paired with the planned photo point nearest where it was taken
(one to one, as :mod:`gcs_planner.analysis.tracking` pairs them) and judged against that
point's target with :func:`gcs_planner.routing.photo_check.judge_photo`, the same
judgement as the plan's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from gcs_planner.config.model import CameraSpec, QualitySpec
from gcs_planner.geo import GeoPoint, LocalFrame, wrap_360, wrap_deg
from gcs_planner.routing.photo_check import (
    PhotoJudgement,
    PhotoTarget,
    ShotPose,
    Sight,
    judge_photo,
)
from gcs_planner.tlog import vehicle_messages

FEEDBACK = "CAMERA_FEEDBACK"
IMAGE_CAPTURED = "CAMERA_IMAGE_CAPTURED"
_MOUNTS = ("MOUNT_STATUS", "GIMBAL_DEVICE_ATTITUDE_STATUS")


@dataclass(frozen=True)
class FlownShot:
    """One photo as the vehicle reported it, in the mission's ENU frame."""

    source: str  #: CAMERA_FEEDBACK or CAMERA_IMAGE_CAPTURED
    index: int  #: the vehicle's image index
    time_s: float  #: vehicle seconds since boot (of the latest position sample)
    position: tuple[float, float, float]
    heading_deg: float  #: the camera's
    pitch_deg: float  #: the camera's (NaN: not reported)
    roll_deg: float  #: the camera's
    velocity: tuple[float, float, float]  #: ENU m/s
    yaw_rate_rad_s: float
    pitch_rate_rad_s: float
    #: where the attitude came from: "camera" (CAMERA_IMAGE_CAPTURED), "vehicle+mount"
    #: (CAMERA_FEEDBACK with a mount report), "vehicle" (no mount report)
    attitude: str


class _Latest:
    """The latest value of each message the judgement needs, as the log is read."""

    def __init__(self, frame: LocalFrame, home: GeoPoint) -> None:
        self._frame, self._home = frame, home
        self.time_s = 0.0
        self.velocity = (0.0, 0.0, 0.0)
        self._fix: tuple[float, float, float] | None = None  # the latest sample's lat, lon, alt
        self.yaw_rate = 0.0
        self.yaw_deg = math.nan
        self.mount: list[tuple[float, float, float, float]] = []  # (t, pitch, roll, rel yaw)
        self.mount_rate: float | None = None

    def update(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            self.time_s = msg.time_boot_ms / 1e3
            # NED cm/s -> ENU m/s
            self.velocity = (msg.vy / 100.0, msg.vx / 100.0, -msg.vz / 100.0)
            self._fix = (msg.lat / 1e7, msg.lon / 1e7, self._home.alt + msg.relative_alt / 1e3)
        elif kind == "ATTITUDE":
            self.yaw_rate = float(msg.yawspeed)
            self.yaw_deg = wrap_360(math.degrees(msg.yaw))
        elif kind in _MOUNTS:
            angles = _mount_angles(msg, self.yaw_deg)
            if angles is not None:
                self.mount = (self.mount + [(self.time_s, *angles)])[-2:]
                rate = getattr(msg, "angular_velocity_y", None) if kind == _MOUNTS[1] else None
                self.mount_rate = float(rate) if rate is not None and math.isfinite(rate) else None

    @property
    def position(self) -> tuple[float, float, float] | None:
        """The latest sample's position, ENU m (converted only where a shot needs it)."""
        return None if self._fix is None else tuple(float(v) for v in self._frame.to_enu(*self._fix))

    def pitch_rate(self) -> float:
        """rad/s: the gimbal's own rate, or the change between its last two reports."""
        if self.mount_rate is not None:
            return self.mount_rate
        if len(self.mount) < 2 or self.mount[1][0] - self.mount[0][0] <= 1e-3:
            return 0.0
        (t0, p0, _, _), (t1, p1, _, _) = self.mount
        return math.radians(p1 - p0) / (t1 - t0)


def _mount_angles(msg: Any, vehicle_yaw_deg: float) -> tuple[float, float, float] | None:
    """(pitch, roll, yaw relative to the nose) in degrees from a mount report."""
    if msg.get_type() == "MOUNT_STATUS":
        return msg.pointing_a / 100.0, msg.pointing_b / 100.0, msg.pointing_c / 100.0
    q = [float(v) for v in msg.q]
    if not all(math.isfinite(v) for v in q) or sum(abs(v) for v in q) < 1e-6:
        return None
    heading, pitch, roll = _quaternion_hpr(q)
    flags = int(msg.flags)
    earth = bool(flags & 64) or (bool(flags & 16) and not flags & 32)  # GIMBAL_DEVICE_FLAGS
    yaw = heading - vehicle_yaw_deg if earth and math.isfinite(vehicle_yaw_deg) else heading
    return pitch, roll, wrap_deg(yaw)


def _quaternion_hpr(q: list[float]) -> tuple[float, float, float]:
    """(heading, pitch, roll) in degrees of a NED attitude quaternion (w, x, y, z)."""
    w, x, y, z = q
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    return wrap_360(math.degrees(yaw)), math.degrees(pitch), math.degrees(roll)


def read_shots(tlog: str | Path, home: GeoPoint) -> list[FlownShot]:
    """Every photo of a ``.tlog`` with the pose and motion at its shutter (see the module
    docstring), one stream (the one with more image indices), each index once."""
    frame = LocalFrame(home)
    latest = _Latest(frame, home)
    streams: dict[str, dict[int, FlownShot]] = {}
    # shots waiting for the next position sample (velocity) and the next ATTITUDE (yaw rate)
    waiting_v: list[tuple[FlownShot, tuple | None, tuple]] = []
    waiting_r: list[tuple[FlownShot, float, float, float]] = []
    wanted = ["GLOBAL_POSITION_INT", "ATTITUDE", *_MOUNTS, FEEDBACK, IMAGE_CAPTURED]
    for msg in vehicle_messages(Path(tlog), wanted):
        kind = msg.get_type()
        if kind in (FEEDBACK, IMAGE_CAPTURED):
            shot = _shot(msg, latest, frame, home)
            if shot is not None and shot.index not in streams.setdefault(kind, {}):
                streams[kind][shot.index] = shot
                waiting_v.append((shot, latest.position, latest.velocity))
                vehicle_yaw = wrap_360(float(msg.yaw)) if kind == FEEDBACK else shot.heading_deg
                waiting_r.append((shot, vehicle_yaw, latest.yaw_deg, latest.yaw_rate))
        else:
            latest.update(msg)
            if kind == "GLOBAL_POSITION_INT" and waiting_v:
                for shot, p0, v0 in waiting_v:
                    now = streams[shot.source][shot.index]
                    streams[shot.source][shot.index] = replace(
                        now, velocity=_between(shot.position, p0, v0, latest.position,
                                               latest.velocity))
                waiting_v = []
            elif kind == "ATTITUDE" and waiting_r:
                for shot, yaw, y0, r0 in waiting_r:
                    now = streams[shot.source][shot.index]
                    streams[shot.source][shot.index] = replace(
                        now, yaw_rate_rad_s=_rate_between(yaw, y0, r0, latest.yaw_deg,
                                                          latest.yaw_rate))
                waiting_r = []
    if not streams:
        return []
    best = max(streams, key=lambda s: (len(streams[s]), s == IMAGE_CAPTURED))
    return list(streams[best].values())


def _rate_between(yaw: float, y0: float, r0: float, y1: float, r1: float) -> float:
    """The yaw rate at a shot of yaw ``yaw`` (deg) between ATTITUDE samples (y0, r0) and
    (y1, r1): linear in where ``yaw`` lies on the shorter turn y0 -> y1 (clamped). Where the
    two yaws are equal the smaller rate: a yaw that did not change agrees with it, and the
    other is a turn starting or ending beside the shot (a stopped shot, then the slew to the
    next target: a mean of the two judged 5 deg/s, 0.32 px, at a still shot)."""
    if not math.isfinite(y0):
        return r1
    turn = wrap_deg(y1 - y0)
    if abs(turn) < 1e-6:
        return min(r0, r1, key=abs)
    w = min(1.0, max(0.0, wrap_deg(yaw - y0) / turn))
    return r0 + w * (r1 - r0)


def _between(at: tuple, p0: tuple | None, v0: tuple, p1: tuple | None, v1: tuple) -> tuple:
    """The velocity at ``at`` between samples (p0, v0) and (p1, v1): linear in where ``at``
    projects onto the segment p0 -> p1 (clamped to it); where the two positions are equal
    the slower sample (as for the yaw rate in :func:`_rate_between`)."""
    if p0 is None or p1 is None:
        return v0 if p0 is not None else v1
    a, b, x = np.asarray(p0), np.asarray(p1), np.asarray(at)
    d = b - a
    n2 = float(d @ d)
    if n2 < 1e-12:
        return min(v0, v1, key=lambda v: float(np.linalg.norm(v)))
    w = min(1.0, max(0.0, float((x - a) @ d) / n2))
    return tuple(float(u + w * (v - u)) for u, v in zip(v0, v1))


def _shot(msg: Any, latest: _Latest, frame: LocalFrame, home: GeoPoint) -> FlownShot | None:
    if msg.get_type() == FEEDBACK:
        if msg.flags != 0:  # not a photo (CAMERA_FEEDBACK_PHOTO = 0)
            return None
        pos = frame.to_enu(msg.lat / 1e7, msg.lng / 1e7, home.alt + float(msg.alt_rel))
        heading, pitch, roll, attitude = wrap_360(float(msg.yaw)), math.nan, float(msg.roll), "vehicle"
        if latest.mount:
            _, m_pitch, _, m_yaw = latest.mount[-1]
            heading, pitch, attitude = wrap_360(float(msg.yaw) + m_yaw), m_pitch, "vehicle+mount"
        index = int(msg.img_idx)
    else:
        pos = frame.to_enu(msg.lat / 1e7, msg.lon / 1e7, home.alt + msg.relative_alt / 1e3)
        q = [float(v) for v in msg.q]
        if sum(abs(v) for v in q) < 1e-6:
            heading, pitch, roll, attitude = latest.yaw_deg, math.nan, 0.0, "vehicle"
        else:
            heading, pitch, roll = _quaternion_hpr(q)
            attitude = "camera"
        index = int(msg.image_index)
    return FlownShot(msg.get_type(), index, latest.time_s, tuple(float(v) for v in pos),
                     heading, pitch, roll, latest.velocity, latest.yaw_rate,
                     latest.pitch_rate(), attitude)


@dataclass(frozen=True)
class PlannedPhoto:
    """A planned photo point: where the camera should be and what it photographs."""

    target: PhotoTarget
    position: tuple[float, float, float]  #: planned camera position, ENU m
    gimbal_pitch_deg: float  #: planned, stands in when the vehicle reports none


@dataclass(frozen=True)
class FlownJudgement:
    """One flown photo judged, with the planned photo point it was paired with."""

    shot: FlownShot
    judgement: PhotoJudgement

    def to_dict(self) -> dict:
        d = self.judgement.to_dict()
        s = self.shot
        d.update({"image_index": s.index, "time_s": round(s.time_s, 3),
                  "speed_m_s": round(float(np.linalg.norm(s.velocity)), 3),
                  "yaw_rate_deg_s": round(math.degrees(s.yaw_rate_rad_s), 3),
                  "attitude": s.attitude})
        return d


def judge_flight(shots: list[FlownShot], planned: list[PlannedPhoto], camera: CameraSpec,
                 quality: QualitySpec, sight: Sight | None = None) -> list[FlownJudgement]:
    """Pair each shot with the nearest planned photo point (one to one) and judge it."""
    from scipy.optimize import linear_sum_assignment

    if not shots or not planned:
        return []
    here = np.array([s.position for s in shots], float)
    there = np.array([p.position for p in planned], float)
    cost = np.linalg.norm(there[:, None, :] - here[None, :, :], axis=2)
    rows, cols = linear_sum_assignment(cost)
    out = []
    for r, c in sorted(zip(rows, cols), key=lambda rc: rc[1]):
        shot, plan = shots[c], planned[r]
        pitch = shot.pitch_deg if math.isfinite(shot.pitch_deg) else plan.gimbal_pitch_deg
        if not math.isfinite(shot.pitch_deg):
            shot = replace(shot, attitude=shot.attitude + " (pitch as planned)")
        pose = ShotPose(shot.position, shot.heading_deg, pitch, shot.roll_deg, shot.velocity,
                        shot.yaw_rate_rad_s, shot.pitch_rate_rad_s)
        out.append(FlownJudgement(shot, judge_photo(camera, quality, plan.target, pose, sight)))
    return out


def flown_summary(judged: list[FlownJudgement], planned: int) -> dict:
    """track.json's ``photo_quality``: usable N of the M planned, each photo judged."""
    js = [j.judgement for j in judged]
    gsd = [j.gsd_mm for j in js]
    return {
        "photos_planned": planned,
        "photos_judged": len(js),
        "usable": sum(j.usable for j in js),
        "occluded": sum(j.occluded for j in js),
        "out_of_frame": sum(not j.in_frame for j in js),
        "blurred": sum(j.blur_px > j.max_blur_px for j in js),
        "gsd_mm_min": round(min(gsd), 3) if gsd else None,
        "gsd_mm_max": round(max(gsd), 3) if gsd else None,
        "blur_px_max": round(max(j.blur_px for j in js), 3) if js else None,
        "photos": [j.to_dict() for j in judged],
    }


def usable_line(summary: dict | None) -> str:
    """``photos usable N / M`` (M: the photos planned); "" without a judgement."""
    if not summary:
        return ""
    return f"photos usable {summary['usable']} / {summary['photos_planned']}"


__all__ = [
    "FlownJudgement",
    "FlownShot",
    "PlannedPhoto",
    "flown_summary",
    "judge_flight",
    "read_shots",
    "usable_line",
]

"""A two-axis gimbal with rate limits and a camera that records every photo's pose.

Gimbal angles are in degrees: pitch 0 = level, negative = down; yaw relative to the
vehicle's nose, positive clockwise (as MAVLink mount angles). Photos carry the time,
the position (geodetic), the vehicle heading and the gimbal angles at the shutter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs_planner.geo import GeoPoint


@dataclass(frozen=True)
class GimbalParams:
    """Mount limits (a typical 3-axis inspection gimbal used as pitch/yaw)."""

    enabled: bool = True  # a mount is configured (MNT1_TYPE != 0)
    pitch_min_deg: float = -90.0  # deg
    pitch_max_deg: float = 30.0  # deg
    yaw_min_deg: float = -180.0  # deg, relative to the nose
    yaw_max_deg: float = 180.0  # deg
    pitch_rate_dps: float = 90.0  # deg/s slew
    yaw_rate_dps: float = 90.0  # deg/s slew


@dataclass(frozen=True)
class PhotoCaptured:
    """One photo: ``index`` counts from 0 in the flight."""

    index: int
    time_s: float
    position: GeoPoint
    heading_deg: float
    gimbal_pitch_deg: float
    gimbal_yaw_deg: float


def _clamp(x: float, lo: float, hi: float) -> float:
    return max(lo, min(hi, x))


class Gimbal:
    """Pitch and yaw angles that slew toward their targets."""

    def __init__(self, params: GimbalParams) -> None:
        self.params = params
        self.pitch = 0.0
        self.yaw = 0.0
        self.pitch_target = 0.0
        self.yaw_target = 0.0
        self.roi: tuple[float, float, float] | None = None  #: ENU point tracked (ROI mode)
        self._pitch_rate = params.pitch_rate_dps
        self._yaw_rate = params.yaw_rate_dps

    def point(self, pitch_deg: float, yaw_deg: float, pitch_rate_dps: float = 0.0,
              yaw_rate_dps: float = 0.0) -> bool:
        """Set targets (clamped to the limits); False when no mount is configured.

        A rate of 0 (or NaN) means the mount's own slew rate; a NaN angle keeps that axis.
        Angles given this way end an ROI (as ArduPilot's MAVLink targeting mode does).
        """
        P = self.params
        if not P.enabled:
            return False
        self.roi = None
        return self._aim(pitch_deg, yaw_deg, pitch_rate_dps, yaw_rate_dps)

    def _aim(self, pitch_deg: float, yaw_deg: float, pitch_rate_dps: float = 0.0,
             yaw_rate_dps: float = 0.0) -> bool:
        P = self.params
        if math.isfinite(pitch_deg):  # NaN keeps the axis where it is
            self.pitch_target = _clamp(pitch_deg, P.pitch_min_deg, P.pitch_max_deg)
        if math.isfinite(yaw_deg):
            self.yaw_target = _clamp(yaw_deg, P.yaw_min_deg, P.yaw_max_deg)
        self._pitch_rate = _rate(pitch_rate_dps, P.pitch_rate_dps)
        self._yaw_rate = _rate(yaw_rate_dps, P.yaw_rate_dps)
        return True

    def step(self, dt: float) -> None:
        """Slew both axes toward their targets for ``dt`` s."""
        dp, dy = self._pitch_rate * dt, self._yaw_rate * dt
        self.pitch += _clamp(self.pitch_target - self.pitch, -dp, dp)
        self.yaw += _clamp(self.yaw_target - self.yaw, -dy, dy)

    def look_at(self, here: tuple[float, float, float],
                target: tuple[float, float, float]) -> bool:
        """Pitch toward ENU ``target`` from ``here``, yaw straight ahead (the vehicle yaws)."""
        if not self.params.enabled:
            return False
        dist = math.hypot(target[0] - here[0], target[1] - here[1])
        pitch = math.degrees(math.atan2(target[2] - here[2], max(dist, 1e-6)))
        return self._aim(pitch, 0.0)

    def track(self, target: tuple[float, float, float] | None) -> None:
        """ROI mode (ArduPilot's GPS point targeting): keep pitching toward ``target`` as
        the vehicle moves (:meth:`follow` each tick) until new angles or None."""
        self.roi = target if self.params.enabled else None

    def follow(self, here: tuple[float, float, float]) -> None:
        """Re-aim at the tracked ROI from ``here`` (no-op without one)."""
        if self.roi is not None:
            self.look_at(here, self.roi)

    @property
    def settled(self) -> bool:
        """True when both axes are at their targets (within 0.5 deg)."""
        return abs(self.pitch - self.pitch_target) < 0.5 and abs(self.yaw - self.yaw_target) < 0.5


def _rate(asked: float, default: float) -> float:
    if not asked == asked or asked <= 0.0:  # NaN or unset
        return default
    return min(asked, default)


class Camera:
    """Single photos on demand, timed series (IMAGE_START_CAPTURE) and distance
    triggering (DO_SET_CAM_TRIGG_DIST)."""

    def __init__(self) -> None:
        self.photos: list[PhotoCaptured] = []
        self._interval = 0.0
        self._remaining = 0  # photos left in a series; -1 = until stopped
        self._next_time = 0.0
        self._trigger_dist = 0.0  # m, 0 = off
        self._trigger_from: tuple[float, float, float] | None = None

    def set_trigger_distance(self, metres: float) -> None:
        """A photo every ``metres`` travelled while flying (0 stops)."""
        self._trigger_dist = max(0.0, metres)
        self._trigger_from = None

    def start_series(self, now: float, interval_s: float, count: int) -> None:
        """Photos every ``interval_s`` s, ``count`` of them (0 = until stopped)."""
        self._interval = max(interval_s, 0.1)
        self._remaining = count if count > 0 else -1
        self._next_time = now

    def stop_series(self) -> None:
        """Stop a timed series (IMAGE_STOP_CAPTURE)."""
        self._remaining = 0

    def due(self, now: float, here: tuple[float, float, float], flying: bool) -> bool:
        """True when a series or the distance trigger wants a photo now (and advances it)."""
        return self._series_due(now) | (flying and self._distance_due(here))

    def _series_due(self, now: float) -> bool:
        if self._remaining == 0 or now < self._next_time:
            return False
        self._next_time += self._interval
        if self._remaining > 0:
            self._remaining -= 1
        return True

    def _distance_due(self, here: tuple[float, float, float]) -> bool:
        if self._trigger_dist <= 0.0:
            return False
        if self._trigger_from is None:
            self._trigger_from = here
            return False
        if math.dist(here, self._trigger_from) < self._trigger_dist:
            return False
        self._trigger_from = here
        return True

    def capture(self, time_s: float, position: GeoPoint, heading_deg: float,
                gimbal: Gimbal) -> PhotoCaptured:
        """Record one photo and return it."""
        photo = PhotoCaptured(len(self.photos), time_s, position, heading_deg,
                              gimbal.pitch, gimbal.yaw)
        self.photos.append(photo)
        return photo

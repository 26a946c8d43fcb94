"""Photos as the vehicle confirms them: CAMERA_FEEDBACK or CAMERA_IMAGE_CAPTURED.

ArduPilot's own cameras (servo, relay: ``CAM1_TYPE`` 1, 2) answer each trigger with a
``CAMERA_FEEDBACK`` (msg 180, ardupilotmega dialect) carrying the vehicle's position and
attitude at the shutter; a MAVLink camera (PX4, or a camera component) sends
``CAMERA_IMAGE_CAPTURED`` (msg 263) with the camera's own attitude. A vehicle may send
both for one photo (an autopilot relaying a camera component), and either may arrive
twice (a re-sent message): :func:`choose_photos` keeps one stream, one record per
image index, so no photo is counted twice.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from gcs_planner.geo import wrap_360, wrap_deg

FEEDBACK = "CAMERA_FEEDBACK"
IMAGE_CAPTURED = "CAMERA_IMAGE_CAPTURED"
PHOTO_TYPES = (FEEDBACK, IMAGE_CAPTURED)
#: on a tie the richer message wins (its attitude is the camera's, not the airframe's)
_PREFERENCE = {IMAGE_CAPTURED: 1, FEEDBACK: 0}


@dataclass(frozen=True)
class PhotoRecord:
    """One confirmed photo, decoded from either message.

    Attributes
    ----------
    source : str
        ``"CAMERA_FEEDBACK"`` or ``"CAMERA_IMAGE_CAPTURED"``.
    index : int
        The vehicle's image index (img_idx / image_index).
    time_s : float
        Vehicle seconds since boot (CAMERA_FEEDBACK has none: the last position sample's).
    lat, lon : float
        Degrees.
    rel_alt : float
        Metres above home.
    alt_msl : float
        Metres AMSL, as the vehicle reports it.
    heading_deg : float
        Camera heading, clockwise from north (CAMERA_FEEDBACK: the vehicle's yaw plus the
        gimbal's yaw when a mount reports one).
    pitch_deg : float
        Camera pitch, negative down; NaN when unknown (CAMERA_FEEDBACK without a mount
        report: its pitch is the airframe's, not the camera's).
    """

    source: str
    index: int
    time_s: float
    lat: float
    lon: float
    rel_alt: float
    alt_msl: float
    heading_deg: float
    pitch_deg: float


def quaternion_heading_pitch(q: Iterable[float]) -> tuple[float, float] | None:
    """(heading, pitch) in degrees of a NED attitude quaternion (w, x, y, z); None if unset."""
    w, x, y, z = q
    if abs(w) + abs(x) + abs(y) + abs(z) < 1e-6:
        return None
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    return wrap_360(math.degrees(yaw)), math.degrees(pitch)


def photo_record(msg: Any, time_s: float, yaw_deg: float,
                 gimbal: tuple[float, float] | None = None) -> PhotoRecord | None:
    """A :class:`PhotoRecord` from a CAMERA_FEEDBACK or CAMERA_IMAGE_CAPTURED message.

    Parameters
    ----------
    msg
        The pymavlink message.
    time_s : float
        Vehicle time of the latest position sample (used by CAMERA_FEEDBACK).
    yaw_deg : float
        The vehicle's latest heading (used when CAMERA_IMAGE_CAPTURED has no attitude).
    gimbal : tuple of float, optional
        The mount's latest (pitch, yaw relative to the nose) in degrees, if it reports one.

    Returns None for anything else, and for a CAMERA_FEEDBACK that is not a photo
    (flags other than CAMERA_FEEDBACK_PHOTO = 0, e.g. a video frame or a bad capture).
    """
    kind = msg.get_type()
    if kind == FEEDBACK:
        if msg.flags != 0:
            return None
        heading, pitch = wrap_360(msg.yaw), math.nan
        if gimbal is not None:
            pitch, heading = gimbal[0], wrap_360(msg.yaw + gimbal[1])
        return PhotoRecord(FEEDBACK, int(msg.img_idx), time_s, msg.lat / 1e7, msg.lng / 1e7,
                           float(msg.alt_rel), float(msg.alt_msl), heading, pitch)
    if kind == IMAGE_CAPTURED:
        hp = quaternion_heading_pitch(msg.q)
        heading, pitch = hp if hp is not None else (yaw_deg, math.nan)
        return PhotoRecord(IMAGE_CAPTURED, int(msg.image_index), msg.time_boot_ms / 1e3,
                           msg.lat / 1e7, msg.lon / 1e7, msg.relative_alt / 1e3, msg.alt / 1e3,
                           heading, pitch)
    return None


def choose_photos(records: Iterable[PhotoRecord]) -> list[PhotoRecord]:
    """The photos of one stream, once each, in the order received.

    The stream with more distinct image indices wins (a tie goes to
    CAMERA_IMAGE_CAPTURED); within it a repeated image index is a re-sent message and
    only its first copy counts.
    """
    streams: dict[str, dict[int, PhotoRecord]] = {}
    for rec in records:
        streams.setdefault(rec.source, {}).setdefault(rec.index, rec)
    if not streams:
        return []
    best = max(streams, key=lambda s: (len(streams[s]), _PREFERENCE.get(s, -1)))
    return list(streams[best].values())


_YAW_LOCK, _YAW_IN_VEHICLE, _YAW_IN_EARTH = 16, 32, 64  # GIMBAL_DEVICE_FLAGS


def gimbal_angles(msg: Any, vehicle_heading_deg: float) -> tuple[float, float] | None:
    """(pitch, yaw relative to the nose) in degrees from a mount report; None otherwise.

    MOUNT_STATUS (msg 158, centidegrees, yaw relative) or GIMBAL_DEVICE_ATTITUDE_STATUS
    (msg 285: a quaternion whose yaw is earth-fixed when YAW_IN_EARTH_FRAME is set, or
    YAW_LOCK without YAW_IN_VEHICLE_FRAME, the message's legacy meaning).
    """
    kind = msg.get_type()
    if kind == "MOUNT_STATUS":
        return msg.pointing_a / 100.0, msg.pointing_c / 100.0
    if kind != "GIMBAL_DEVICE_ATTITUDE_STATUS":
        return None
    hp = quaternion_heading_pitch(msg.q)
    if hp is None:
        return None
    heading, pitch = hp
    flags = int(msg.flags)
    earth = bool(flags & _YAW_IN_EARTH) or (bool(flags & _YAW_LOCK) and not flags & _YAW_IN_VEHICLE)
    yaw = heading - vehicle_heading_deg if earth and math.isfinite(vehicle_heading_deg) else heading
    return pitch, wrap_deg(yaw)


def track_fields(photos: Sequence[PhotoRecord], enu: Callable[[PhotoRecord], Sequence[float]]) -> dict:
    """The photo fields of a :class:`~gcs_planner.analysis.tracking.FlownTrack`.

    ``enu`` places a record in the track's local frame (metres east, north, up).
    """
    return {
        "photos_t": np.array([p.time_s for p in photos], dtype=float),
        "photos_enu": np.array([enu(p) for p in photos], dtype=float).reshape(-1, 3),
        "photos_heading_deg": np.array([p.heading_deg for p in photos], dtype=float),
        "photos_pitch_deg": np.array([p.pitch_deg for p in photos], dtype=float),
        "photo_source": photos[0].source if photos else "",
    }


@dataclass(frozen=True)
class PhotoTally:
    """Photos planned against what the vehicle took: confirmed, inferred, missing.

    Attributes
    ----------
    planned : int
        Photo items of the mission.
    confirmed : int
        Photos whose message (CAMERA_FEEDBACK / CAMERA_IMAGE_CAPTURED) reached us: their
        position and attitude are known.
    inferred : int
        Photos the vehicle's own numbering says it took but whose message was lost (a
        gap in the image indices, or images counted by CAMERA_CAPTURE_STATUS before the
        first or after the last message received): taken, position unknown.
    taken : int
        ``confirmed + inferred``: what the vehicle took during the flight.
    missing : int
        Planned photos not accounted for (``planned - taken``, at least 0).
    counted_by : str
        How ``taken`` is known: ``"CAMERA_CAPTURE_STATUS"`` (the vehicle's image count
        before and after), ``"image indices"`` (first to last index received) or
        ``"messages"`` (nothing better than the messages themselves).
    inferred_indices : tuple of int
        The vehicle's image indices inferred (at most the first 50).
    source : str
        The photo message the confirmed ones came from ("" without any).
    """

    planned: int
    confirmed: int
    inferred: int
    taken: int
    missing: int
    counted_by: str
    inferred_indices: tuple[int, ...] = ()
    source: str = ""

    def line(self) -> str:
        """``photos 48 of 48 taken (45 confirmed by CAMERA_FEEDBACK, 3 inferred from ...)``."""
        parts = [f"{self.confirmed} confirmed" + (f" by {self.source}" if self.source else "")]
        if self.inferred:
            shown = ", ".join(f"#{i}" for i in self.inferred_indices[:5])
            more = ", ..." if len(self.inferred_indices) > 5 else ""
            parts.append(f"{self.inferred} inferred from the vehicle's {self.counted_by} "
                         f"(message lost: {shown}{more})")
        if self.missing:
            parts.append(f"{self.missing} missing")
        return f"photos {self.taken} of {self.planned} taken ({', '.join(parts)})"

    def to_dict(self) -> dict:
        out = asdict(self)
        out["inferred_indices"] = list(self.inferred_indices)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "PhotoTally":
        """The inverse of :meth:`to_dict` (track.json's ``photos``)."""
        fields = {k: data[k] for k in cls.__dataclass_fields__ if k in data}
        fields["inferred_indices"] = tuple(fields.get("inferred_indices", ()))
        return cls(**fields)


def reconcile_photos(photos: Sequence[PhotoRecord], planned: int, count_before: int | None = None,
                     count_after: int | None = None) -> PhotoTally:
    """Reconcile the photo messages received with the vehicle's own numbering.

    Parameters
    ----------
    photos : the photos of one stream, once each (:func:`choose_photos`).
    planned : photo items of the mission.
    count_before, count_after : the vehicle's image count (CAMERA_CAPTURE_STATUS.image_count)
        before the take-off and after the landing, when it answered.

    ArduPilot numbers its images from 1 and counts them, so the flight's photos are
    ``count_before + 1 .. count_after``; without both counts the first to the last index
    received bound them (photos lost before the first or after the last message are then
    missing, not inferred).
    """
    indices = sorted({p.index for p in photos})
    source = photos[0].source if photos else ""
    seen = set(indices)
    if count_before is not None and count_after is not None and count_after >= count_before:
        base = 0 if indices and indices[0] == count_before else 1  # 0-based numbering
        expected = range(count_before + base, count_after + base)
        if seen <= set(expected):
            gaps = [i for i in expected if i not in seen]
            return _tally(planned, len(seen), gaps, "CAMERA_CAPTURE_STATUS image count", source)
    if indices:
        gaps = [i for i in range(indices[0], indices[-1] + 1) if i not in seen]
        return _tally(planned, len(seen), gaps, "image indices", source)
    return _tally(planned, 0, [], "messages", source)


def _tally(planned: int, confirmed: int, gaps: list[int], counted_by: str, source: str) -> PhotoTally:
    taken = confirmed + len(gaps)
    return PhotoTally(planned, confirmed, len(gaps), taken, max(0, planned - taken), counted_by,
                      tuple(gaps[:50]), source)

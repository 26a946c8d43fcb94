"""How well a flight followed its plan: cross-track error, photo accuracy, duration.

Pure functions on arrays and the Mission: :func:`gcs_planner.link.telemetry.read_track`
turns a ``.tlog`` into a :class:`FlownTrack`; :func:`track_report` compares it with the
mission's NAV items (the planned route polyline) and photo points.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from gcs_planner.geo import LocalFrame, wrap_deg
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import NAV_COMMANDS, Mission

RELATIVE_FRAMES = frozenset({3, 6})
AMSL_FRAMES = frozenset({0, 5})
TAKEOFF, RTL, LAND = 22, 20, 21


def item_enu(item: MissionItem, frame: LocalFrame) -> np.ndarray:
    """ENU position (m) of a positional item, relative to the mission's home."""
    alt = item.z if item.frame in AMSL_FRAMES else frame.origin.alt + item.z
    return frame.to_enu(item.lat, item.lon, alt)


def planned_route(mission: Mission) -> tuple[list[int], np.ndarray]:
    """Seqs and ENU positions (N, 3) of the NAV items the vehicle flies through, in order.

    Take-off climbs vertically above home and RTL returns to home, so both are placed
    there; ArduPilot's seq 0 (home) is skipped.
    """
    frame = LocalFrame(mission.home)
    seqs, points = [], []
    for seq, item in enumerate(mission.items):
        if item.command not in NAV_COMMANDS or (seq == 0 and mission.flavour.has_home_item):
            continue
        if item.command == TAKEOFF:
            point = np.array([0.0, 0.0, item.z if item.frame not in AMSL_FRAMES else item.z - mission.home.alt])
        elif item.command == RTL:
            point = np.zeros(3)
        else:
            point = item_enu(item, frame)
        seqs.append(seq)
        points.append(point)
    return seqs, np.array(points).reshape(-1, 3)


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Shortest distance (m) of each point (M, 3) to a polyline (N, 3), vectorised."""
    pts = np.atleast_2d(points)[:, None, :]
    a, b = polyline[:-1][None], polyline[1:][None]
    ab = b - a
    denom = np.maximum((ab**2).sum(-1), 1e-12)
    t = np.clip(((pts - a) * ab).sum(-1) / denom, 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.sqrt(((pts - closest) ** 2).sum(-1)).min(axis=1)


@dataclass(frozen=True)
class FlownTrack:
    """Samples of a flight in the mission's ENU frame (time in vehicle seconds)."""

    t: np.ndarray  #: (M,) s
    enu: np.ndarray  #: (M, 3) m
    heading_deg: np.ndarray  #: (M,)
    mission_seq: np.ndarray  #: (M,) current mission item at each sample
    photos_t: np.ndarray  #: (P,) s, confirmed photos (CAMERA_FEEDBACK or CAMERA_IMAGE_CAPTURED)
    photos_enu: np.ndarray  #: (P, 3)
    photos_heading_deg: np.ndarray  #: (P,) camera heading at the photo
    photos_pitch_deg: np.ndarray | None = None  #: (P,) camera pitch, NaN where unknown
    photo_source: str = ""  #: the message the photos were counted from ("" when none)

    def photo_pitch(self) -> np.ndarray:
        """(P,) camera pitch at each photo (all NaN when the log did not say)."""
        if self.photos_pitch_deg is None:
            return np.full(len(self.photos_t), np.nan)
        return self.photos_pitch_deg


@dataclass(frozen=True)
class PhotoError:
    """One photo against the viewpoint it was paired with.

    ``pitch_error_deg`` is None when the vehicle did not report the camera's pitch
    (CAMERA_FEEDBACK without a mount attitude report).
    """

    label: str
    position_error_m: float
    heading_error_deg: float
    pitch_error_deg: float | None = None
    horizontal_error_m: float = 0.0
    vertical_error_m: float = 0.0  #: flown minus planned (positive: too high)
    time_s: float = 0.0  #: vehicle time of the photo


@dataclass(frozen=True)
class TrackReport:
    """The content of track.json."""

    cross_track_rms_m: float
    cross_track_max_m: float
    samples: int
    photos_planned: int
    photos_taken: int
    photo_errors: tuple[PhotoError, ...] = field(default=())
    duration_s: float = 0.0
    photo_position_error_max_m: float = 0.0
    photo_heading_error_max_deg: float = 0.0
    photo_pitch_error_max_deg: float | None = None  #: None when no photo's pitch is known
    photo_source: str = ""  #: CAMERA_FEEDBACK or CAMERA_IMAGE_CAPTURED ("" without photos)

    def to_dict(self) -> dict:
        return asdict(self)


def _angle_diff(a: float, b: float) -> float:
    return abs(wrap_deg(a - b))


def _photo_errors(mission: Mission, track: FlownTrack) -> tuple[PhotoError, ...]:
    """Pair photos taken with planned photo points by position (optimal, one-to-one).

    Pairing by position rather than by order keeps the pairs right when some
    CAMERA_IMAGE_CAPTURED messages were lost on the link.
    """
    from scipy.optimize import linear_sum_assignment

    frame = LocalFrame(mission.home)
    planned = [p for p in mission.photo_points if p.photo_seq is not None]
    if not planned or not len(track.photos_enu):
        return ()
    targets = np.array([item_enu(mission.items[p.nav_seq], frame) for p in planned])
    cost = np.linalg.norm(targets[:, None, :] - track.photos_enu[None, :, :], axis=2)
    rows, cols = linear_sum_assignment(cost)
    pitch = track.photo_pitch()
    errors = []
    for r, c in sorted(zip(rows, cols)):
        d = track.photos_enu[c] - targets[r]
        p = float(pitch[c])
        errors.append(PhotoError(
            planned[r].label, float(cost[r, c]),
            _angle_diff(float(track.photos_heading_deg[c]), planned[r].heading_deg),
            abs(p - planned[r].gimbal_pitch_deg) if math.isfinite(p) else None,
            float(math.hypot(d[0], d[1])), float(d[2]), float(track.photos_t[c])))
    return tuple(errors)


def track_report(mission: Mission, track: FlownTrack) -> TrackReport:
    """Cross-track error over the mission part of the flight, photo errors, duration."""
    seqs, points = planned_route(mission)
    # the inspection part: between the first and the last waypoint (take-off climbs and
    # RTL's climb to RTL_ALT are not on the planned polyline)
    wps = [i for i, s in enumerate(seqs) if mission.items[s].command in (16, 82)]
    route = points[wps[0]: wps[-1] + 1] if wps else points
    first, last = (seqs[wps[0]], seqs[wps[-1]]) if wps else (0, max(seqs, default=0))
    in_mission = (track.mission_seq > first) & (track.mission_seq <= last)
    flown = track.enu[in_mission] if in_mission.any() else track.enu
    xte = distance_to_polyline(flown, route) if len(route) >= 2 and len(flown) else np.zeros(1)
    errors = _photo_errors(mission, track)
    duration = float(track.t[-1] - track.t[0]) if len(track.t) > 1 else 0.0
    return TrackReport(
        cross_track_rms_m=float(math.sqrt(np.mean(xte**2))),
        cross_track_max_m=float(xte.max()),
        samples=int(len(flown)),
        photos_planned=sum(p.photo_seq is not None for p in mission.photo_points),
        photos_taken=int(len(track.photos_t)),
        photo_errors=errors,
        duration_s=duration,
        photo_position_error_max_m=max((e.position_error_m for e in errors), default=0.0),
        photo_heading_error_max_deg=max((e.heading_error_deg for e in errors), default=0.0),
        photo_pitch_error_max_deg=max((e.pitch_error_deg for e in errors if e.pitch_error_deg is not None),
                                      default=None),
        photo_source=track.photo_source if len(track.photos_t) else "",
    )

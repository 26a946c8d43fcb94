"""A flown track for the report: read from the CSV or .tlog the link writes, compared
with the plan by :mod:`gcs_planner.analysis.tracking` (the report computes no metric).

The CSV (:class:`gcs_planner.link.telemetry.CsvRecorder`) already holds ENU east,
north, up in the mission's home frame; photo rows carry ``event = "photo N"``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs_planner.analysis.photos import (
    IMAGE_CAPTURED,
    PhotoRecord,
    choose_photos,
    track_fields,
)
from gcs_planner.analysis.tracking import (
    RTL,
    FlownTrack,
    TrackReport,
    distance_to_polyline,
    planned_route,
    track_report,
)
from gcs_planner.errors import LinkError
from gcs_planner.geo import wrap_360
from gcs_planner.link.telemetry import read_track
from gcs_planner.mission.model import Mission

CHUNK = 2000  #: samples per distance batch (the batch is samples x segments x 3 floats)
CSV_NEEDS = ("time_s", "east", "north", "up", "yaw_deg", "mission_seq", "event")


@dataclass(frozen=True)
class FlightData:
    """A flight and how it compares with its plan."""

    source: Path
    track: FlownTrack
    report: TrackReport
    cross_track_m: np.ndarray  #: (M,) distance of every sample to the planned route
    planned_enu: np.ndarray  #: (M, 3) where the plan had the vehicle at each sample
    in_mission: np.ndarray  #: (M,) bool, sample in the inspection part (not take-off/return)


def _float(v: str) -> float:
    try:
        return float(v)
    except ValueError:
        return math.nan


def read_csv_track(path: Path) -> FlownTrack:
    """A :class:`FlownTrack` from the link's telemetry CSV (LinkError if it is not one)."""
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in CSV_NEEDS if c not in (reader.fieldnames or ())]
        if missing:
            raise LinkError(f"{path}: not a telemetry CSV (missing columns {', '.join(missing)})")
        rows = list(reader)
    pos = [r for r in rows if not r["event"].startswith("photo")]
    photos = [(_csv_photo(r), r) for r in rows if r["event"].startswith("photo")]
    where = {(p.source, p.index): r for p, r in photos}

    def enu(rs):
        return np.array([[_float(r[k]) for k in ("east", "north", "up")] for r in rs]).reshape(-1, 3)

    def heading(rs):
        return np.array([wrap_360(_float(r["yaw_deg"])) for r in rs])

    chosen = choose_photos(p for p, _ in photos)
    return FlownTrack(
        t=np.array([_float(r["time_s"]) for r in pos]), enu=enu(pos), heading_deg=heading(pos),
        mission_seq=np.array([int(r["mission_seq"] or -1) for r in pos], dtype=int),
        **track_fields(chosen, lambda p: enu([where[(p.source, p.index)]])[0]))


def _csv_photo(row: dict) -> PhotoRecord:
    """A photo row: event ``photo N SOURCE`` (older CSVs: ``photo N``, CAMERA_IMAGE_CAPTURED);
    the camera heading is the vehicle's yaw plus the row's gimbal yaw."""
    words = row["event"].split()
    index = int(words[1]) if len(words) > 1 and words[1].isdigit() else -1
    source = words[2] if len(words) > 2 else IMAGE_CAPTURED
    yaw, rel = _float(row["yaw_deg"]), _float(row.get("gimbal_yaw_deg", "nan"))
    heading = wrap_360(yaw + (rel if math.isfinite(rel) else 0.0))
    return PhotoRecord(source, index, _float(row["time_s"]), _float(row.get("lat", "nan")),
                       _float(row.get("lon", "nan")), _float(row.get("rel_alt", "nan")),
                       _float(row.get("alt_amsl", "nan")), heading,
                       _float(row.get("gimbal_pitch_deg", "nan")))


def read_flown_track(path: Path, mission: Mission) -> FlownTrack:
    """The track in a ``.csv`` (link CSV) or ``.tlog`` file, in the mission's frame."""
    path = Path(path)
    if not path.is_file():
        raise LinkError(f"{path}: no such telemetry log")
    if path.suffix.lower() == ".csv":
        return read_csv_track(path)

    return read_track(path, mission.home)


def reference_route(mission: Mission) -> tuple[np.ndarray, np.ndarray]:
    """The planned polyline as the vehicle flies it: (end seq of each vertex, (N, 3) ENU).

    Lift-off starts at home (seq -1); a final RETURN_TO_LAUNCH is drawn the way
    ArduCopter flies it from above RTL_ALT: level back over home, then straight down.
    """
    seqs, pts = planned_route(mission)
    seqs, pts = [-1, *seqs], np.vstack([np.zeros((1, 3)), pts])
    if len(seqs) > 2 and mission.items[seqs[-1]].command == RTL:
        over_home = np.array([0.0, 0.0, pts[-2][2]])
        seqs, pts = [*seqs[:-1], seqs[-1], seqs[-1]], np.vstack([pts[:-1], over_home, pts[-1:]])
    return np.asarray(seqs), pts


def _project(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab**2).sum(-1), 1e-12), 0.0, 1.0)
    return a + t[..., None] * ab


def planned_positions(mission: Mission, track: FlownTrack) -> np.ndarray:
    """Where the plan had the vehicle at each sample: the nearest point of the segment(s)
    it was flying, i.e. those ending at its current mission item."""
    seqs, pts = reference_route(mission)
    ends = seqs[1:]
    target = ends[np.clip(np.searchsorted(ends, track.mission_seq, side="left"), 0, len(ends) - 1)]
    out = np.empty_like(track.enu)
    for seq in np.unique(target):
        rows = np.flatnonzero(target == seq)
        segs = np.flatnonzero(ends == seq)
        cand = np.stack([_project(track.enu[rows], pts[k], pts[k + 1]) for k in segs])
        best = np.argmin(np.linalg.norm(cand - track.enu[rows][None], axis=-1), axis=0)
        out[rows] = cand[best, np.arange(len(rows))]
    return out


def mission_part(mission: Mission, track: FlownTrack) -> np.ndarray:
    """True for samples between the first and last NAV_WAYPOINT (the inspection part,
    the one :func:`track_report`'s cross-track numbers cover)."""
    wps = [s for s, it in enumerate(mission.items) if it.command in (16, 82)
           and not (s == 0 and mission.flavour.has_home_item)]
    if not wps:
        return np.ones(len(track.t), bool)
    return (track.mission_seq > wps[0]) & (track.mission_seq <= wps[-1])


def flight_data(path: Path, mission: Mission) -> FlightData:
    """Read ``path`` and compare it with ``mission``."""
    track = read_flown_track(path, mission)
    if len(track.t) == 0:
        raise LinkError(f"{path}: no position samples in the log")
    _, route = reference_route(mission)
    xte = np.concatenate([distance_to_polyline(track.enu[i:i + CHUNK], route)
                          for i in range(0, len(track.enu), CHUNK)])
    return FlightData(Path(path), track, track_report(mission, track), xte,
                      planned_positions(mission, track), mission_part(mission, track))

"""Rebuild the planned :class:`~gcs_planner.routing.route.Route` from a mission folder's files.

A mission folder holds ``mission.plan`` (items, fence, rally, photo points),
``mission.geojson`` (viewpoints with target point, standoff and kind) and
``summary.json`` (per-leg planner, length, vertex count). Every route vertex is one
NAV_WAYPOINT of the mission (:mod:`gcs_planner.mission.flavours`), so the vertices come
back from the items, and the legs from the summary's vertex counts (legs share their
end vertices). A mission flown on the move has waypoints the route has not (a braking
point before a stop, the way down the take-off column before the RTL): a leg that ends
at a viewpoint ends at that viewpoint's waypoint, so it takes the extra ones before it,
and the last leg takes those after the last viewpoint. Without a usable summary each
piece between two viewpoints is one leg.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.analysis.tracking import RELATIVE_FRAMES, item_enu
from gcs_planner.errors import MissionError
from gcs_planner.geo import LocalFrame
from gcs_planner.input_file import read_input_json
from gcs_planner.mission.model import Mission
from gcs_planner.routing.route import Leg, Route, RouteWaypoint, Viewpoint

_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
_TAKEOFF = mavlink.MAV_CMD_NAV_TAKEOFF


def read_json(path: Path) -> dict[str, Any] | None:
    """A JSON object from ``path``, None when the file is missing; MissionError if broken."""
    if not os.path.lexists(path):
        return None
    # the input guard: a regular file under the cap, finite numbers, at most 64 deep
    data = read_input_json(path, lambda reason: MissionError(f"{path}: {reason}"))
    if not isinstance(data, dict):
        raise MissionError(f"{path}: expected a JSON object")
    return data


def _enu(frame: LocalFrame, lon_lat: list[float], alt: Any) -> tuple[float, float, float]:
    """ENU of a GeoJSON position; the height is the AMSL property, else a legacy 3rd value
    (files written before heights moved out of the coordinates)."""
    height = alt if alt is not None else (lon_lat[2] if len(lon_lat) > 2 else frame.origin.alt)
    lon, lat = (float(v) for v in lon_lat[:2])
    return tuple(float(v) for v in frame.to_enu(lat, lon, float(height)))  # type: ignore[return-value]


def _viewpoint_from_feature(frame: LocalFrame, f: dict[str, Any]) -> tuple[int | None, Viewpoint]:
    p = f["properties"]
    pos = _enu(frame, f["geometry"]["coordinates"], p.get("alt_amsl_m"))
    target = (_enu(frame, p["target_point"], p.get("target_alt_amsl_m"))
              if p.get("target_point") else pos)
    tower, _, name = str(p["label"]).partition("/")
    vp = Viewpoint(
        tower_id=str(p.get("tower", tower)), target=str(p.get("target", name)),
        kind=str(p.get("target_kind", "")), position=pos, target_point=target,
        heading_deg=float(p["heading_deg"]), gimbal_pitch_deg=float(p["gimbal_pitch_deg"]),
        standoff=float(p["standoff_m"]) if p.get("standoff_m") is not None else math.nan,
        hold_s=float(p.get("hold_s", 0.0)), photo=bool(p.get("photo", True)))
    return p.get("nav_seq"), vp


def viewpoints_by_seq(mission: Mission, geojson: dict[str, Any] | None) -> dict[int, Viewpoint]:
    """Viewpoints keyed by the seq of their NAV_WAYPOINT (GeoJSON first, else the .plan)."""
    frame = LocalFrame(mission.home)
    points = mission.viewpoint_items()
    out: dict[int, Viewpoint] = {}
    for f in (geojson or {}).get("features", []):
        if f.get("properties", {}).get("kind") == "viewpoint":
            seq, vp = _viewpoint_from_feature(frame, f)
            if seq is None:
                seq = next((s for s, p in points.items() if p.label == vp.label), None)
            if seq is not None:
                out[int(seq)] = vp
    for seq, p in points.items():
        if seq not in out:
            out[seq] = _viewpoint_from_plan(mission, frame, seq, p)
    return out


def _viewpoint_from_plan(mission: Mission, frame: LocalFrame, seq: int, p: Any) -> Viewpoint:
    pos = tuple(float(v) for v in item_enu(mission.items[seq], frame))
    tower, _, name = p.label.partition("/")
    return Viewpoint(tower, name, "", pos, pos, p.heading_deg, p.gimbal_pitch_deg,  # type: ignore[arg-type]
                     math.nan, p.hold_s, p.photo_seq is not None)


def _leg_sizes(summary: dict[str, Any] | None, labels: list[str]) -> list[int] | None:
    """Vertex count of each leg from summary.json, aligned on the viewpoints (``labels``:
    each mission waypoint's, the viewpoint's label or ``#seq``; see the module
    docstring), or None where they do not fit the mission."""
    rows = (summary or {}).get("per_leg") or []
    sizes = [int(r.get("vertices", 0)) if isinstance(r, dict) else 0 for r in rows]
    if not sizes or any(s < 2 for s in sizes):
        return None
    at = {label: k for k, label in enumerate(labels)}
    out, start = [], 0
    for i, (row, size) in enumerate(zip(rows, sizes)):
        end = start + size - 1
        to = at.get(str(row.get("to")))
        if to is not None and to >= end:
            end = to  # extra waypoints before a viewpoint are its leg's
        if i == len(rows) - 1:
            end = max(end, len(labels) - 1)  # and those after the last one the last leg's
        if end >= len(labels) or (to is not None and to != end):
            return None
        out.append(end - start + 1)
        start = end
    return out if start == len(labels) - 1 else None


def _split_at_viewpoints(is_vp: list[bool]) -> list[int]:
    """Leg vertex counts when each stretch between viewpoints is taken as one leg."""
    sizes, run = [], 1
    for flag in is_vp[1:]:
        run += 1
        if flag:
            sizes.append(run)
            run = 1
    if run > 1:
        sizes.append(run)
    return sizes or [len(is_vp)]


def _legs(points: np.ndarray, labels: list[str], sizes: list[int],
          rows: list[dict[str, Any]]) -> tuple[Leg, ...]:
    legs, k = [], 0
    for i, size in enumerate(sizes):
        path = points[k:k + size]
        row = rows[i] if i < len(rows) else {}
        clear = row.get("min_clearance_m", math.nan)
        legs.append(Leg(
            index=i, start_label=str(row.get("from", labels[k])),
            end_label=str(row.get("to", labels[k + size - 1])),
            path=tuple(tuple(float(v) for v in q) for q in path),  # type: ignore[misc]
            length_m=float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()),
            planner=str(row.get("planner", "unknown")),
            planning_time_s=float(row.get("planning_time_s", math.nan)),
            min_clearance_m=math.inf if clear is None else float(clear),  # null: no obstacle
            min_clearance_to=str(row.get("min_clearance_to") or "")))
        k += size - 1
    return tuple(legs)


def route_from_files(mission: Mission, summary: dict[str, Any] | None,
                     geojson: dict[str, Any] | None) -> Route:
    """The Route behind ``mission`` (see the module docstring)."""
    frame = LocalFrame(mission.home)
    by_seq = viewpoints_by_seq(mission, geojson)
    seqs = [s for s, it in enumerate(mission.items) if it.command == _WAYPOINT
            and not (s == 0 and mission.flavour.has_home_item)]
    if not seqs:
        raise MissionError("the mission has no NAV_WAYPOINT to draw")
    points = np.array([item_enu(mission.items[s], frame) for s in seqs], float)
    vps = [by_seq.get(s) for s in seqs]
    labels = [vp.label if vp else f"#{s}" for s, vp in zip(seqs, vps)]
    sizes = _leg_sizes(summary, labels)
    rows = list((summary or {}).get("per_leg") or []) if sizes else []
    sizes = sizes or _split_at_viewpoints([v is not None for v in vps])
    legs = _legs(points, labels, sizes, rows)
    leg_of = np.repeat(np.arange(len(sizes)), [s - 1 for s in sizes])
    waypoints = tuple(RouteWaypoint(tuple(float(v) for v in points[i]), int(leg_of[i - 1]) if i else 0, vps[i])  # type: ignore[arg-type]
                      for i in range(len(seqs)))
    return Route(frame=frame, waypoints=waypoints, legs=legs, takeoff_alt=_takeoff_alt(mission),
                 cruise_speed=mission.cruise_speed, fence=_fence_xy(mission, frame),
                 fence_max_alt=float(mission.fence_max_alt or 0.0), rally=_rally(mission, frame),
                 ground_alt_spread=0.0, dropped=tuple((summary or {}).get("dropped", ())))


def _takeoff_alt(mission: Mission) -> float:
    for item in mission.items:
        if item.command == _TAKEOFF:
            return float(item.z if item.frame in RELATIVE_FRAMES else item.z - mission.home.alt)
    return 0.0


def _fence_xy(mission: Mission, frame: LocalFrame) -> tuple[tuple[float, float], ...]:
    pts = [frame.to_enu(i.lat, i.lon, mission.home.alt) for i in mission.fence
           if i.command == mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION]
    return tuple((float(p[0]), float(p[1])) for p in pts)


def _rally(mission: Mission, frame: LocalFrame) -> tuple[tuple[float, float, float], ...]:
    return tuple(tuple(float(v) for v in item_enu(i, frame)) for i in mission.rally)  # type: ignore[misc]

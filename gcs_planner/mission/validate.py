"""Checks a mission before it is written or uploaded, and compares two item lists."""

from __future__ import annotations

import math
from typing import Iterable, Sequence

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.errors import MissionError
from gcs_planner.mission.file_frames import same_meaning
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import NAN_PARAM4_OK, Mission, command_name, uses_lat_lon

#: frames ArduPilot refuses with MAV_MISSION_UNSUPPORTED_FRAME
REJECTED_FRAMES = frozenset({mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_LOCAL_OFFSET_NED})
_PARAMS = ("param1", "param2", "param3", "param4")


def item_problem(item: MissionItem) -> str | None:
    """Why an autopilot would refuse ``item`` (ArduPilot's rules), or None."""
    name = f"item {item.seq} ({command_name(item.command)})"
    for n, pname in enumerate(_PARAMS, start=1):
        value = getattr(item, pname)
        if math.isnan(value) and not (n == 4 and item.command in NAN_PARAM4_OK):
            return f"{name}: {pname} is NaN (only param4 of NAV_WAYPOINT/TAKEOFF/LAND/LOITER_UNLIM may be)"
        if math.isinf(value):
            return f"{name}: {pname} is infinite"
    if not math.isfinite(item.z):
        return f"{name}: z must be finite, got {item.z}"
    if item.frame in REJECTED_FRAMES:
        return f"{name}: frame {item.frame} (local NED) is not accepted by ArduPilot"
    positional = uses_lat_lon(item.frame, item.command)
    if positional and not -900_000_000 <= item.x <= 900_000_000:
        return f"{name}: latitude {item.x / 1e7} outside -90..90"
    if positional and not -1_800_000_000 <= item.y <= 1_800_000_000:
        return f"{name}: longitude {item.y / 1e7} outside -180..180"
    return None


def _check_list(items: Sequence[MissionItem], what: str, mission_type: int) -> None:
    for i, item in enumerate(items):
        if item.seq != i:
            raise MissionError(f"{what}: item {i} has seq {item.seq}, expected {i}")
        if item.mission_type != mission_type:
            raise MissionError(f"{what}: item {i} has mission_type {item.mission_type}, "
                               f"expected {mission_type}")
        problem = item_problem(item)
        if problem:
            raise MissionError(f"{what}: {problem}")


def validate_mission(mission: Mission) -> None:
    """Raise MissionError naming the first item an autopilot would refuse."""
    if not mission.items:
        raise MissionError("mission: no items")
    _check_list(mission.items, "mission", mavlink.MAV_MISSION_TYPE_MISSION)
    _check_list(mission.fence, "fence", mavlink.MAV_MISSION_TYPE_FENCE)
    _check_list(mission.rally, "rally", mavlink.MAV_MISSION_TYPE_RALLY)


def _close(a: float, b: float, tol: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def item_differences(expected: Iterable[MissionItem], actual: Iterable[MissionItem], *,
                     param_tol: float = 1e-6, z_tol: float = 1e-3, xy_tol: int = 1,
                     check_current: bool = True, skip_seq: Iterable[int] = (),
                     frames_by_meaning: bool = False) -> list[str]:
    """Field-by-field differences between two item lists ("item 3 param1: 2.0 != 2.5").

    Floats are compared relatively (``param_tol``, float32 noise is ~6e-8) and altitude
    absolutely (``z_tol`` m); x/y within ``xy_tol`` units (1e-7 deg, about 1 cm).
    Raw x/y (param5/param6 of commands without a position) must match exactly.
    ``skip_seq`` leaves out items whose content the vehicle owns (ArduPilot's home).
    ``frames_by_meaning`` takes a frame and its _INT form as equal (3 ~ 6: a file's
    frame against the wire's).
    """
    exp, act = list(expected), list(actual)
    out = [] if len(exp) == len(act) else [f"count: {len(exp)} != {len(act)}"]
    skip = set(skip_seq)
    for e, a in zip(exp, act):
        if e.seq in skip:
            continue
        ints = ["seq", "command", "autocontinue", "mission_type"]
        ints += ["current"] if check_current else []
        if not (frames_by_meaning and same_meaning(e.frame, a.frame)):
            ints.append("frame")
        out += [f"item {e.seq} {f}: {getattr(e, f)} != {getattr(a, f)}"
                for f in ints if int(getattr(e, f)) != int(getattr(a, f))]
        out += [f"item {e.seq} {f}: {getattr(e, f)} != {getattr(a, f)}"
                for f in _PARAMS if not _close(getattr(e, f), getattr(a, f), param_tol)]
        tol = xy_tol if uses_lat_lon(e.frame, e.command) else 0  # raw param5/6: exact
        out += [f"item {e.seq} {f}: {getattr(e, f)} != {getattr(a, f)}"
                for f in ("x", "y") if abs(int(getattr(e, f)) - int(getattr(a, f))) > tol]
        if abs(e.z - a.z) > z_tol:
            out.append(f"item {e.seq} z: {e.z} != {a.z}")
    return out

"""Which MAV_FRAME an item carries in a file, which on the wire, and what its altitude means.

Files (.plan, .waypoints) hold the plain global frames 0/3/10: QGroundControl edits
only those (``SimpleMissionItem::friendlyEditAllowed`` accepts MAV_FRAME_GLOBAL,
_RELATIVE_ALT and _TERRAIN_ALT), Mission Planner's altitude modes are those three, and
ArduPilot reports them on download. MISSION_ITEM_INT carries the _INT forms 5/6/11,
which mean the same altitude with integer latitude/longitude. A Mission in memory keeps
the wire form; the file writers and readers translate at their edge.
"""

from __future__ import annotations

import enum
from dataclasses import replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import uses_lat_lon

#: wire (_INT) frame -> the file frame of the same meaning
FILE_FRAME = {
    mavlink.MAV_FRAME_GLOBAL_INT: mavlink.MAV_FRAME_GLOBAL,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
}
#: file frame -> the wire (_INT) frame of the same meaning
WIRE_FRAME = {v: k for k, v in FILE_FRAME.items()}


class AltitudeReference(enum.Enum):
    """What an item's altitude is measured from."""

    AMSL = "amsl"
    HOME = "home"
    TERRAIN = "terrain"


_REFERENCE = {
    mavlink.MAV_FRAME_GLOBAL: AltitudeReference.AMSL,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT: AltitudeReference.HOME,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT: AltitudeReference.TERRAIN,
}

#: QGroundControlQmlGlobal::AltMode values a .plan stores as "AltitudeMode"
#: (AltitudeModeRelative = 1, AltitudeModeAbsolute = 2, AltitudeModeTerrainFrame = 4)
QGC_ALTITUDE_MODE = {AltitudeReference.HOME: 1, AltitudeReference.AMSL: 2,
                     AltitudeReference.TERRAIN: 4}


def altitude_reference(frame: int) -> AltitudeReference | None:
    """The reference of a global frame (either form), None for a non-global frame."""
    return _REFERENCE.get(FILE_FRAME.get(frame, frame))


def same_meaning(a: int, b: int) -> bool:
    """True when two frames give latitude, longitude and altitude the same meaning."""
    return FILE_FRAME.get(a, a) == FILE_FRAME.get(b, b)


def to_file(item: MissionItem) -> MissionItem:
    """``item`` with its frame as a file stores it (positional _INT frame -> 0/3/10)."""
    if uses_lat_lon(item.frame, item.command) and item.frame in FILE_FRAME:
        return replace(item, frame=FILE_FRAME[item.frame])
    return item


def to_wire(item: MissionItem) -> MissionItem:
    """``item`` with its frame as MISSION_ITEM_INT sends it (0/3/10 -> 5/6/11)."""
    if uses_lat_lon(item.frame, item.command) and item.frame in WIRE_FRAME:
        return replace(item, frame=WIRE_FRAME[item.frame])
    return item

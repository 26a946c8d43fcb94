"""A mission item that mirrors MAVLink's MISSION_ITEM_INT, field for field."""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace

from gcs_planner.autopilot import Autopilot


class MissionType(enum.IntEnum):
    """MAV_MISSION_TYPE: which of the vehicle's three lists an item belongs to."""

    MISSION = 0
    FENCE = 1
    RALLY = 2


#: mission items a vehicle stores, by autopilot: the real ArduCopter 4.7 SITL takes
#: MISSION_COUNT 650 and refuses 651 ("Only 650 items are supported",
#: tests/test_capacity_sitl.py); PX4 on a flight controller NUM_MISSIONS_SUPPORTED 2000
#: (navigator's navigation.h). plan warns above ArduPilot's; the sim holds these.
MISSION_CAPACITY: dict[Autopilot, int] = {Autopilot.ARDUPILOT: 650, Autopilot.PX4: 2000}


@dataclass(frozen=True)
class MissionItem:
    """One MISSION_ITEM_INT.

    ``x`` and ``y`` are latitude and longitude in degrees * 1e7 (integers) for global
    frames, as on the wire; ``z`` is altitude in metres in the item's ``frame``.
    ``command`` is a MAV_CMD and ``frame`` a MAV_FRAME value.
    """

    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = MissionType.MISSION

    @property
    def lat(self) -> float:
        """Latitude in degrees."""
        return self.x / 1e7

    @property
    def lon(self) -> float:
        """Longitude in degrees."""
        return self.y / 1e7

    def with_seq(self, seq: int) -> "MissionItem":
        """A copy renumbered to ``seq``."""
        return replace(self, seq=seq)

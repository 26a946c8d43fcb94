"""Flight modes and the events the simulated autopilot reports to its MAVLink server."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Union

from gcs_planner.sim.camera import PhotoCaptured


class FlightMode(enum.Enum):
    """ArduCopter flight modes; ``value`` is the copter custom mode number."""

    STABILIZE = 0
    AUTO = 3
    GUIDED = 4
    LOITER = 5
    RTL = 6
    LAND = 9

    @property
    def requires_position(self) -> bool:
        """True for modes that need a position estimate (ArduPilot's requires_GPS)."""
        return self in (FlightMode.AUTO, FlightMode.GUIDED, FlightMode.LOITER, FlightMode.RTL)

    @property
    def armable(self) -> bool:
        """True for modes ArduCopter lets you arm in."""
        return self in (FlightMode.STABILIZE, FlightMode.GUIDED, FlightMode.LOITER)

    @classmethod
    def from_custom_mode(cls, number: int) -> "FlightMode | None":
        """The mode for a copter custom mode number, or None if not simulated."""
        try:
            return cls(int(number))
        except ValueError:
            return None


#: MAV_SEVERITY values used in STATUSTEXT.
SEVERITY_CRITICAL = 2
SEVERITY_WARNING = 4
SEVERITY_NOTICE = 5
SEVERITY_INFO = 6


@dataclass(frozen=True)
class StatusText:
    """A STATUSTEXT: MAV_SEVERITY and at most 50 characters of text."""

    severity: int
    text: str


@dataclass(frozen=True)
class MissionItemReached:
    """MISSION_ITEM_REACHED: item ``seq`` completed."""

    seq: int


@dataclass(frozen=True)
class MissionCurrent:
    """MISSION_CURRENT changed: the active item and the mission's item count."""

    seq: int
    total: int


@dataclass(frozen=True)
class ModeChanged:
    """The flight mode changed."""

    mode: FlightMode


@dataclass(frozen=True)
class Armed:
    """The motors were armed (True) or disarmed (False)."""

    armed: bool


@dataclass(frozen=True)
class Landed:
    """The landing detector changed: on the ground (True) or flying (False)."""

    landed: bool


Event = Union[StatusText, MissionItemReached, MissionCurrent, PhotoCaptured, ModeChanged,
              Armed, Landed]

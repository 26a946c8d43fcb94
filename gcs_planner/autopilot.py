"""The autopilot family: ArduPilot or PX4 (and, on a link, a vehicle that is neither).

One enum for the three places that need it: the mission's encoding (``mission``), the
vehicle a link talks to (``link``) and the firmware the built-in vehicle pretends to be
(``sim``). It is a ``str`` enum, so ``Autopilot.PX4 == "px4"`` and tables keyed by it take
the command line's words too.
"""

from __future__ import annotations

import enum

from pymavlink.dialects.v20 import ardupilotmega as mavlink


class Autopilot(str, enum.Enum):
    """Which firmware family a vehicle runs, or a mission is encoded for."""

    ARDUPILOT = "ardupilot"
    PX4 = "px4"
    GENERIC = "generic"  #: a link's vehicle that says neither (never a mission's)

    @classmethod
    def from_heartbeat(cls, autopilot: int) -> Autopilot:
        """The family of HEARTBEAT.autopilot (MAV_AUTOPILOT); GENERIC for any other."""
        if autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA:
            return cls.ARDUPILOT
        if autopilot == mavlink.MAV_AUTOPILOT_PX4:
            return cls.PX4
        return cls.GENERIC

    @classmethod
    def planned(cls, value: str, name: str = "autopilot") -> Autopilot:
        """ARDUPILOT or PX4 from its word; ValueError ``name: expected ardupilot|px4, got ...``."""
        try:
            family = cls(value)
        except ValueError:
            family = cls.GENERIC
        if family is cls.GENERIC:
            raise ValueError(f"{name}: expected {'|'.join(a.value for a in PLANNED)}, got {value!r}")
        return family

    @property
    def firmware_type(self) -> int:
        """MAV_AUTOPILOT value (what QGroundControl stores as ``firmwareType``)."""
        if self is Autopilot.ARDUPILOT:
            return mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
        if self is Autopilot.PX4:
            return mavlink.MAV_AUTOPILOT_PX4
        return mavlink.MAV_AUTOPILOT_GENERIC

    @property
    def has_home_item(self) -> bool:
        """ArduPilot keeps home at seq 0 of the mission list; PX4 does not."""
        return self is Autopilot.ARDUPILOT

    @classmethod
    def from_firmware_type(cls, firmware_type: int) -> Autopilot:
        """ARDUPILOT or PX4 for a MAV_AUTOPILOT value; raises ValueError for others."""
        for family in PLANNED:
            if family.firmware_type == firmware_type:
                return family
        raise ValueError(f"firmwareType {mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA} (ArduPilot) or "
                         f"{mavlink.MAV_AUTOPILOT_PX4} (PX4) expected, got {firmware_type}")


def family_of(link: object, default: Autopilot = Autopilot.ARDUPILOT) -> Autopilot:
    """The family a link reports (its ``autopilot``); ``default`` when it reports none.

    Read by its word (``.value``), so a stand-in link that has only the word is read too;
    a word that is no family is GENERIC.
    """
    word = getattr(getattr(link, "autopilot", None), "value", None)
    if word is None:
        return default
    try:
        return Autopilot(word)
    except ValueError:
        return Autopilot.GENERIC


#: the families a mission is encoded for, and the built-in vehicle pretends to be
PLANNED = (Autopilot.ARDUPILOT, Autopilot.PX4)
#: their words, for the command line's choices
PLANNED_NAMES = tuple(a.value for a in PLANNED)

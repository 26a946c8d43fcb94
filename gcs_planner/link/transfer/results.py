"""MAV_MISSION_RESULT codes as messages a user can act on, and the transfer report."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from gcs_planner.errors import LinkError
from gcs_planner.wording import count


class TransferTimeout(LinkError):
    """A transfer broke off because the other side fell silent mid-way (retries spent).

    Worth restarting the whole transfer; a refusal (an error MISSION_ACK) is not.
    """


class MissionResult(enum.IntEnum):
    """MAV_MISSION_RESULT, the value of MISSION_ACK.type."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM1 = 6
    INVALID_PARAM2 = 7
    INVALID_PARAM3 = 8
    INVALID_PARAM4 = 9
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_PARAM7 = 12
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


_MESSAGES: dict[MissionResult, str] = {
    MissionResult.ACCEPTED: "accepted",
    MissionResult.ERROR: "the vehicle reported a generic error (see its STATUSTEXT messages)",
    MissionResult.UNSUPPORTED_FRAME: "the vehicle does not support this item's coordinate frame "
    "(ArduPilot rejects LOCAL_NED and LOCAL_OFFSET_NED; use a global frame)",
    MissionResult.UNSUPPORTED: "the vehicle does not support this command (e.g. NAV_ROI on ArduPilot: "
    "use DO_SET_ROI_LOCATION)",
    MissionResult.NO_SPACE: "the mission is larger than the vehicle can store: split it or use fewer items",
    MissionResult.INVALID: "an item is invalid (one of its parameters is out of range)",
    MissionResult.INVALID_PARAM1: "param1 of an item is invalid (NaN or out of range)",
    MissionResult.INVALID_PARAM2: "param2 of an item is invalid (NaN or out of range)",
    MissionResult.INVALID_PARAM3: "param3 of an item is invalid (NaN or out of range)",
    MissionResult.INVALID_PARAM4: "param4 of an item is invalid (NaN is allowed only as yaw of NAV items)",
    MissionResult.INVALID_PARAM5_X: "the latitude (x) of an item is invalid (outside -90..90 deg?)",
    MissionResult.INVALID_PARAM6_Y: "the longitude (y) of an item is invalid (outside -180..180 deg?)",
    MissionResult.INVALID_PARAM7: "the altitude (z) of an item is invalid",
    MissionResult.INVALID_SEQUENCE: "an item arrived out of sequence (a protocol error; retry the transfer)",
    MissionResult.DENIED: "the vehicle refused to take a mission now (busy, armed in AUTO, or read-only)",
    MissionResult.OPERATION_CANCELLED: "the transfer was cancelled by the other side",
}


class TransferRefused(LinkError):
    """The vehicle ended a transfer with an error MISSION_ACK.

    ``result`` is the MAV_MISSION_RESULT it sent (a :class:`MissionResult`, or the raw int
    when the code is unknown), so a caller branches on the value (NO_SPACE: split the
    mission; DENIED: retry later), never on the message text.
    """

    def __init__(self, message: str, result: int, before_any_item: bool = False) -> None:
        super().__init__(message)
        #: refused in answer to MISSION_COUNT: ArduPilot (MissionItemProtocol::handle_mission_count)
        #: and PX4 answer NO_SPACE there before they change their list
        self.before_any_item = before_any_item
        try:
            self.result: MissionResult | int = MissionResult(result)
        except ValueError:
            self.result = result


def describe_result(code: int) -> str:
    """A one-line explanation of a MAV_MISSION_RESULT code (unknown codes say so)."""
    try:
        result = MissionResult(code)
    except ValueError:
        return f"unknown MAV_MISSION_RESULT {code}"
    return f"{result.name}: {_MESSAGES[result]}"


class Backend(str, enum.Enum):
    """Which implementation performed a transfer."""

    NATIVE = "native"  #: our pymavlink mission client
    MAVSDK = "mavsdk"  #: MAVSDK-Python MissionRaw


@dataclass(frozen=True)
class TransferReport:
    """What happened in one upload or download.

    ``retries`` counts every re-sent message (COUNT, item, request, request list);
    ``resent_items`` the item numbers sent more than once; ``final_ack_missing`` is true
    when the upload ended without a MISSION_ACK and was accepted because the read-back
    matched what was sent.
    """

    operation: str  #: "upload", "download", "clear"
    mission_type: int
    items: int
    seconds: float
    retries: int = 0
    resent_items: tuple[int, ...] = ()
    verified: bool = False
    final_ack_missing: bool = False
    backend: Backend = Backend.NATIVE
    notes: tuple[str, ...] = field(default=())

    def summary(self) -> str:
        """One line for the console."""

        verified = ", verified by read-back" if self.verified else ""
        return (
            f"{self.operation} of {count(self.items, 'item')} in {self.seconds:.2f} s via {self.backend.value} "
            f"({count(self.retries, 'retry', 'retries')}, {count(len(self.resent_items), 'item')} re-sent{verified})"
        )

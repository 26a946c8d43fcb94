"""The vehicle side of the MAVLink mission protocol, for mission, fence and rally lists.

Upload: MISSION_COUNT -> the vehicle requests each item (legacy MISSION_REQUEST like
ArduCopter, or MISSION_REQUEST_INT like PX4), re-requests after a wall-clock timeout,
accepts MISSION_ITEM_INT or MISSION_ITEM, and ends with MISSION_ACK. As on ArduPilot the
upload is not atomic: MISSION_COUNT truncates the stored list at once and items are
stored as they arrive, so a failed upload leaves a partial list. Download:
MISSION_REQUEST_LIST -> MISSION_COUNT, then MISSION_REQUEST_INT -> MISSION_ITEM_INT (or
legacy MISSION_REQUEST -> MISSION_ITEM plus a warning). With a home item (ArduPilot)
seq 0 of the mission is ignored on upload and reads back as the current home.

Protocol timeouts count wall time (they are about the network); nothing here knows sim
time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.mission.items import MISSION_CAPACITY, MissionItem, MissionType
from gcs_planner.sim.mission_rules import CAPACITY, POSITIONAL, check_item
from gcs_planner.autopilot import Autopilot
from gcs_planner.sim.personality import Personality

#: wall seconds before an item is requested again, and how many times
RETRY_INTERVAL_S = 0.5
MAX_RETRIES = 8


@dataclass
class _Upload:
    """An upload in progress."""

    mission_type: int
    count: int
    peer: tuple[int, int]
    next_seq: int = 0
    last_request: float = 0.0
    retries: int = 0


@dataclass(frozen=True)
class MissionHooks:
    """What the server needs from the vehicle.

    Attributes
    ----------
    home_item : callable
        The current home as a MissionItem (all zeros until home is set).
    stored : callable
        Called with (mission_type, items) whenever a list changed.
    set_current : callable
        MISSION_SET_CURRENT: seq -> accepted.
    statustext : callable
        (severity, text) to tell the operator.
    """

    home_item: Callable[[], MissionItem]
    stored: Callable[[int, list[MissionItem]], None]
    set_current: Callable[[int], bool]
    statustext: Callable[[int, str], None]


def item_from_int(msg) -> MissionItem:
    """MISSION_ITEM_INT -> MissionItem."""
    return MissionItem(
        seq=msg.seq, frame=msg.frame, command=msg.command, current=msg.current,
        autocontinue=msg.autocontinue, param1=msg.param1, param2=msg.param2,
        param3=msg.param3, param4=msg.param4, x=msg.x, y=msg.y, z=msg.z,
        mission_type=getattr(msg, "mission_type", 0),
    )


def item_from_float(msg) -> MissionItem:
    """Legacy MISSION_ITEM -> MissionItem: degrees * 1e7 for positional commands.

    Non-positional commands carry plain numbers in x and y (e.g. DIGICAM_CONTROL's
    shoot flag), kept as integers as ArduPilot does. NaN becomes 0 here; the caller
    checks the float values separately.
    """
    scale = 1e7 if msg.command in POSITIONAL else 1.0
    x = 0 if math.isnan(msg.x) else int(round(msg.x * scale))
    y = 0 if math.isnan(msg.y) else int(round(msg.y * scale))
    return MissionItem(
        seq=msg.seq, frame=msg.frame, command=msg.command, current=msg.current,
        autocontinue=msg.autocontinue, param1=msg.param1, param2=msg.param2,
        param3=msg.param3, param4=msg.param4, x=x, y=y, z=msg.z,
        mission_type=getattr(msg, "mission_type", 0),
    )


class MissionServer:
    """Mission, fence and rally lists and the transfers that change them.

    Parameters
    ----------
    mav : pymavlink MAVLink
        Encoder used to send replies.
    personality : Personality
    hooks : MissionHooks
    wall : callable
        Monotonic wall clock (injectable for tests).
    """

    def __init__(self, mav, personality: Personality, hooks: MissionHooks,
                 wall: Callable[[], float] = time.monotonic) -> None:
        self.mav = mav
        self.personality = personality
        self.hooks = hooks
        self.wall = wall
        self.lists: dict[int, list[MissionItem]] = {int(t): [] for t in MissionType}
        self._upload: _Upload | None = None
        self._finished: tuple[_Upload, int] | None = None  # the last upload and its result
        self._reading: dict[int, int] = {}  # PX4 download: mission_type -> seq expected next
        self._px4 = personality.kind is Autopilot.PX4
        self.handlers: dict[str, Callable] = {
            "MISSION_COUNT": self._on_count,
            "MISSION_ITEM_INT": self._on_item,
            "MISSION_ITEM": self._on_item,
            "MISSION_REQUEST_LIST": self._on_request_list,
            "MISSION_REQUEST_INT": self._on_request,
            "MISSION_REQUEST": self._on_request,
            "MISSION_ACK": self._on_ack,
            "MISSION_CLEAR_ALL": self._on_clear_all,
            "MISSION_SET_CURRENT": self._on_set_current,
        }

    # ----------------------------------------------------------------- entry points
    def handle(self, msg) -> bool:
        """Process one incoming message; False when it is not a mission message."""
        handler = self.handlers.get(msg.get_type())
        if handler is None:
            return False
        handler(msg)
        return True

    def tick(self) -> None:
        """Re-request an overdue upload item, or give the upload up."""
        up = self._upload
        if up is None or self.wall() - up.last_request < RETRY_INTERVAL_S:
            return
        if up.retries >= MAX_RETRIES:
            self._upload = None
            self._ack(up.peer, up.mission_type, mavlink.MAV_MISSION_OPERATION_CANCELLED)
            self.hooks.statustext(mavlink.MAV_SEVERITY_WARNING, "Mission upload timeout")
            self._publish(up.mission_type)
            return
        up.retries += 1
        self._request(up)

    def count(self, mission_type: int) -> int:
        """Items a download of ``mission_type`` reports (home included on ArduPilot)."""
        n = len(self.lists[mission_type])
        if mission_type == MissionType.MISSION and self.personality.has_home_item:
            return max(n, 1)
        return n

    @property
    def uploading(self) -> bool:
        """Whether an upload is in progress."""
        return self._upload is not None

    # ----------------------------------------------------------------- upload
    def _on_count(self, msg) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        if mission_type not in self.lists:
            self._ack(peer, mission_type, mavlink.MAV_MISSION_UNSUPPORTED)
            return
        if self._upload is not None and self._upload.peer != peer:
            self._ack(peer, mission_type, mavlink.MAV_MISSION_DENIED)
            return
        capacity = (MISSION_CAPACITY[Autopilot.PX4 if self._px4 else Autopilot.ARDUPILOT]
                    if mission_type == MissionType.MISSION else CAPACITY[mission_type])
        if msg.count > capacity:
            self._ack(peer, mission_type, mavlink.MAV_MISSION_NO_SPACE)
            if not self._px4:  # ArduPilot says its capacity (MissionItemProtocol::handle_mission_count)
                self.hooks.statustext(mavlink.MAV_SEVERITY_WARNING, f"Only {capacity} items are supported")
            return
        self.lists[mission_type] = []  # not atomic: truncated at once, like ArduPilot
        self._publish(mission_type)
        if msg.count == 0:
            self._upload = None
            self._ack(peer, mission_type, mavlink.MAV_MISSION_ACCEPTED)
            return
        self._upload = _Upload(mission_type, msg.count, peer)
        self._finished = None
        self._request(self._upload)

    def _request(self, up: _Upload) -> None:
        up.last_request = self.wall()
        send = (self.mav.mission_request_send if self.personality.legacy_item_request
                else self.mav.mission_request_int_send)
        send(up.peer[0], up.peer[1], up.next_seq, up.mission_type)

    def _on_item(self, msg) -> None:
        up = self._upload
        mission_type = getattr(msg, "mission_type", 0)
        if up is None:
            self._ack_again(msg, mission_type)
            return
        if mission_type != up.mission_type:
            return  # not part of this transfer: ignore, as the spec says
        if msg.seq != up.next_seq:
            # a duplicate, late or early item: the transfer goes on and the pending
            # request is repeated on the timer only. ArduPilot answers INVALID_SEQUENCE
            # (MissionItemProtocol::handle_mission_item); PX4 drops it silently
            # (MavlinkMissionManager::handle_mission_item_both)
            if not self._px4:
                self._ack(up.peer, mission_type, mavlink.MAV_MISSION_INVALID_SEQUENCE)
            return
        legacy = msg.get_type() == "MISSION_ITEM"
        item = item_from_float(msg) if legacy else item_from_int(msg)
        result = self._check(item, msg, legacy)
        if result != mavlink.MAV_MISSION_ACCEPTED:
            self._finish(up, result)
            return
        self.lists[mission_type].append(self._normalise(item))
        up.next_seq += 1
        up.retries = 0
        if up.next_seq == up.count:
            self._finish(up, mavlink.MAV_MISSION_ACCEPTED)
        else:
            self._request(up)

    def _check(self, item: MissionItem, msg, legacy: bool) -> int:
        """The result for one item; seq 0 of an ArduPilot mission is home and not checked."""
        if self._is_home_slot(item.mission_type, item.seq):
            return mavlink.MAV_MISSION_ACCEPTED
        x = msg.x if legacy and item.command in POSITIONAL else None
        y = msg.y if legacy and item.command in POSITIONAL else None
        return check_item(item, item.mission_type, x, y)

    def _normalise(self, item: MissionItem) -> MissionItem:
        """What the vehicle keeps: copter discards NAV_WAYPOINT's acceptance radius."""
        item = replace(item, current=0)
        if self.personality.zero_waypoint_param2 and item.command == mavlink.MAV_CMD_NAV_WAYPOINT:
            item = replace(item, param2=0.0)
        return item

    def _ack_again(self, msg, mission_type: int) -> None:
        """An item with no upload running, typically the last one re-sent after our
        final ACK was lost. PX4 ACKs it again (handle_mission_item_both, IDLE state);
        ArduPilot answers any item while not receiving with MAV_MISSION_ERROR
        (GCS_MAVLINK::handle_mission_item), as PX4 does for any other item."""
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        if self._px4 and self._finished is not None:
            up, result = self._finished
            if (peer, mission_type, msg.seq) == (up.peer, up.mission_type, up.count - 1):
                self._ack(peer, mission_type, result)
                return
        self._ack(peer, mission_type, mavlink.MAV_MISSION_ERROR)

    def _finish(self, up: _Upload, result: int) -> None:
        self._upload = None
        self._finished = (up, result) if result == mavlink.MAV_MISSION_ACCEPTED else None
        self._publish(up.mission_type)
        self._ack(up.peer, up.mission_type, result)

    # ----------------------------------------------------------------- download
    def _on_request_list(self, msg) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        if mission_type not in self.lists:
            self._ack(peer, mission_type, mavlink.MAV_MISSION_UNSUPPORTED)
            return
        self._reading[mission_type] = 0
        self.mav.mission_count_send(peer[0], peer[1], self.count(mission_type), mission_type)

    def _px4_in_order(self, peer: tuple[int, int], mission_type: int, seq: int) -> bool:
        """PX4 serves a download strictly in order: the item it expects next or the one
        before (a re-request); anything else ends it with MAV_MISSION_ERROR, and a
        request with no download running is ignored
        (MavlinkMissionManager::handle_mission_request_both)."""
        expected = self._reading.get(mission_type)
        if expected is None:
            return False
        if seq in (expected, expected - 1):
            self._reading[mission_type] = max(expected, seq + 1)
            return True
        del self._reading[mission_type]
        self._ack(peer, mission_type, mavlink.MAV_MISSION_ERROR)
        return False

    def _on_request(self, msg) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        up = self._upload
        if up is not None and up.peer == peer:
            return  # a client confused about direction; the upload goes on
        if self._px4 and not self._px4_in_order(peer, mission_type, msg.seq):
            return
        if mission_type not in self.lists or not 0 <= msg.seq < self.count(mission_type):
            self._ack(peer, mission_type, mavlink.MAV_MISSION_INVALID_SEQUENCE)
            return
        item = self.item_at(mission_type, msg.seq)
        if msg.get_type() == "MISSION_REQUEST":
            if self.personality.warn_legacy_download:
                self.hooks.statustext(mavlink.MAV_SEVERITY_WARNING,
                                      "got MISSION_REQUEST; use MISSION_REQUEST_INT!")
            self._send_float(peer, item)
        else:
            self._send_int(peer, item)

    def item_at(self, mission_type: int, seq: int) -> MissionItem:
        """Stored item ``seq`` as a download returns it (home for ArduPilot's seq 0)."""
        if self._is_home_slot(mission_type, seq):
            return self.hooks.home_item()
        return self.lists[mission_type][seq]

    def _send_int(self, peer: tuple[int, int], it: MissionItem) -> None:
        self.mav.mission_item_int_send(
            peer[0], peer[1], it.seq, it.frame, it.command, it.current, it.autocontinue,
            it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, it.mission_type)

    def _send_float(self, peer: tuple[int, int], it: MissionItem) -> None:
        scale = 1e-7 if it.command in POSITIONAL else 1.0
        self.mav.mission_item_send(
            peer[0], peer[1], it.seq, it.frame, it.command, it.current, it.autocontinue,
            it.param1, it.param2, it.param3, it.param4, it.x * scale, it.y * scale, it.z,
            it.mission_type)

    # ----------------------------------------------------------------- the rest
    def _on_ack(self, msg) -> None:
        up = self._upload
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        if up is not None and up.peer == peer and msg.type != mavlink.MAV_MISSION_ACCEPTED:
            self._upload = None  # the client cancelled; what arrived so far stays
            self._publish(up.mission_type)

    def _on_clear_all(self, msg) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        types = list(self.lists) if mission_type == mavlink.MAV_MISSION_TYPE_ALL else [mission_type]
        if any(t not in self.lists for t in types):
            self._ack(peer, mission_type, mavlink.MAV_MISSION_UNSUPPORTED)
            return
        if self._upload is not None and self._upload.mission_type in types:
            self._upload = None
        for t in types:
            self.lists[t] = []
            self._publish(t)
        self._ack(peer, mission_type, mavlink.MAV_MISSION_ACCEPTED)

    def _on_set_current(self, msg) -> None:
        if not self.hooks.set_current(msg.seq):
            self.hooks.statustext(mavlink.MAV_SEVERITY_WARNING,
                                  f"Mission: set current {msg.seq} failed")

    def _is_home_slot(self, mission_type: int, seq: int) -> bool:
        return (seq == 0 and mission_type == MissionType.MISSION
                and self.personality.has_home_item)

    def _publish(self, mission_type: int) -> None:
        self.hooks.stored(mission_type, list(self.lists[mission_type]))

    def _ack(self, peer: tuple[int, int], mission_type: int, result: int) -> None:
        self.mav.mission_ack_send(peer[0], peer[1], result, mission_type)

"""A lean decoder for the one message an upload waits on, MISSION_REQUEST(_INT).

During an upload each item costs one request decode on the vehicle-to-us leg of the
round trip; pymavlink's general parser spends most of its time on buffering and table
lookups around the few bytes that matter. :func:`decode_request` handles only an
unsigned MAVLink 2 datagram that holds exactly one MISSION_REQUEST or
MISSION_REQUEST_INT with a good CRC, and returns None for anything else, which then
goes through pymavlink as before (so signing, bad data and every other message keep
pymavlink's handling).

Where the optional C extension :mod:`gcs_planner.link._fastreply` is built (setup.py;
it needs a C compiler), :func:`make_replier` gives the receive thread a replier that
answers those requests without entering the interpreter; without it, or with
``GCS_PLANNER_PURE_PYTHON=1``, the pure-Python path here does the same job.
"""

from __future__ import annotations

import os
import struct
import time
from collections.abc import Callable, Sequence
from typing import Any

from gcs_planner.link.dialect import mavlink

_HEADER = 10  # MAVLink 2 header length
_PAYLOAD = struct.Struct("<HBBB")  # seq, target_system, target_component, mission_type
_TYPES = {
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST: mavlink.MAVLink_mission_request_message,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT: mavlink.MAVLink_mission_request_int_message,
}
_CRC_EXTRA = {cls: bytes((cls.crc_extra,)) for cls in _TYPES.values()}
assert all(cls.unpacker.format == _PAYLOAD.format for cls in _TYPES.values())
_FAST_CRC = getattr(mavlink, "mcrf4xx", None)  # fastcrc's, as pymavlink's x25crc uses

try:
    from gcs_planner.link import _fastreply
except ImportError as exc:  # not built (no compiler at install time): the Python path
    _fastreply = None
    FASTREPLY_MISSING: str | None = f"gcs_planner.link._fastreply is not built ({exc})"
else:
    FASTREPLY_MISSING = None
#: False: answer requests in Python even where the C replier is built (A/B, tests)
USE_C = os.environ.get("GCS_PLANNER_PURE_PYTHON", "") in ("", "0")


def _crc(buf: bytes | bytearray) -> int:
    """MAVLink's CRC-16/MCRF4XX of ``buf`` (fastcrc called directly: no x25crc object)."""
    if _FAST_CRC is not None:
        return _FAST_CRC(bytes(buf), 0xFFFF)
    return mavlink.x25crc(buf).crc


def parse_request(data: bytes) -> tuple[Any, int, int, int, int] | None:
    """(message class, seq, target_system, target_component, mission_type) of the
    request in ``data``, or None when it is not exactly one good unsigned one."""
    n = len(data)
    if n < _HEADER + 2 or data[0] != 0xFD or data[2] != 0 or n != _HEADER + 2 + data[1]:
        return None  # not MAVLink 2, signed / unknown incompat flags, or not one frame
    cls = _TYPES.get(data[7] | data[8] << 8 | data[9] << 16)
    if cls is None or data[1] > _PAYLOAD.size:
        return None
    if _crc(data[1:-2] + _CRC_EXTRA[cls]) != data[-2] | data[-1] << 8:
        return None  # the full parser reports it as bad data
    payload = data[_HEADER:-2]
    # MAVLink 2 trims trailing zeros
    return (cls, *_PAYLOAD.unpack(payload + bytes(_PAYLOAD.size - len(payload))))


def decode_request(data: bytes) -> Any | None:
    """The request in ``data`` as a pymavlink message, or None (use the full parser)."""
    parsed = parse_request(data)
    if parsed is None:
        return None
    cls, seq, target_system, target_component, mission_type = parsed
    msg = cls(target_system, target_component, seq, mission_type)
    msg._signed = False
    msg._msgbuf = bytearray(data)
    msg._payload = msg._msgbuf[6:-2]  # as pymavlink's decode sets it
    msg._crc = data[-2] | data[-1] << 8
    msg._header = mavlink.MAVLink_header(cls.id, 0, data[3], data[1], data[4], data[5], data[6])
    return msg


_V2_HEADER = struct.Struct("<BBBBBBBHB")
_CRC = struct.Struct("<H")


class FrameTemplate:
    """A message packed once; :meth:`frame` stamps sequence and source per send.

    The bytes equal what pymavlink's unsigned MAVLink 2 ``send`` puts on the wire
    (payload zero-trimmed, CRC with CRC_EXTRA); a signed link sends :attr:`msg`
    through pymavlink instead. ``seq`` is the mission item's, for the upload's books.
    """

    __slots__ = ("seq", "payload", "_tail", "_msgid", "_make")

    def __init__(self, cls: Any, payload: bytes, make: Callable[[], Any], seq: int = -1) -> None:
        self.seq = seq
        self.payload = payload.rstrip(b"\x00") or payload[:1]  # as pymavlink trims MAVLink 2 payloads
        self._tail = self.payload + bytes((cls.crc_extra,))
        self._msgid = cls.id
        self._make = make

    @property
    def msg(self) -> Any:
        """The pymavlink message (built on demand: re-sends over a signed link)."""
        return self._make()

    def frame(self, seq: int, src_system: int, src_component: int) -> bytes:
        head = _V2_HEADER.pack(0xFD, len(self.payload), 0, 0, seq, src_system, src_component,
                               self._msgid & 0xFFFF, self._msgid >> 16)
        crc = _crc(head[1:] + self._tail)
        return head + self.payload + _CRC.pack(crc)


_ITEM_INT = mavlink.MAVLink_mission_item_int_message


def item_int_template(fields: tuple, make: Callable[[], Any]) -> FrameTemplate:
    """MISSION_ITEM_INT from its fields in the encoder's order (target_system,
    target_component, seq, frame, command, current, autocontinue, param1-4, x, y, z,
    mission_type), packed straight from them: the upload packs every item up front."""
    ts, tc, seq, frame, command, current, autocontinue, p1, p2, p3, p4, x, y, z, mtype = fields
    payload = _ITEM_INT.unpacker.pack(p1, p2, p3, p4, x, y, z, seq, command, ts, tc, frame,
                                      current, autocontinue, mtype)
    return FrameTemplate(_ITEM_INT, payload, make, seq)


def make_replier(templates: Sequence[FrameTemplate], mission_type: int, vehicle_sysid: int,
                 our_sysid: int) -> Any | None:
    """A C replier for an upload of ``templates`` (MISSION_ITEM_INT, by seq), or None
    where the extension is not built or :data:`USE_C` is off. The link decides whether
    it may use it (unsigned UDP only)."""
    if _fastreply is None or not USE_C:
        return None
    return _fastreply.Replier(
        [t.payload for t in templates], _ITEM_INT.id, _ITEM_INT.crc_extra,
        {cls.id: cls.crc_extra for cls in _TYPES.values()},
        vehicle_sysid, our_sysid, mission_type, time.monotonic,
    )

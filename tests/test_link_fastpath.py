"""The upload hot path's hand codec must equal pymavlink byte for byte, else defer to it."""

from __future__ import annotations

import time

import pytest

from gcs_planner.link.connection import TlogWriter, mavlink
from gcs_planner.link.fastpath import decode_request, item_int_template


class _Sink:
    def __init__(self) -> None:
        self.frames: list[bytes] = []

    def write(self, buf: bytes) -> None:
        self.frames.append(bytes(buf))


def _vehicle() -> mavlink.MAVLink:
    return mavlink.MAVLink(_Sink(), 1, 1)


def _packed(mav: mavlink.MAVLink, msg) -> bytes:  # noqa: ANN001
    mav.send(msg)
    return mav.file.frames[-1]


@pytest.mark.parametrize("seq", [0, 1, 255, 256, 999, 65535])
@pytest.mark.parametrize("kind", ["mission_request", "mission_request_int"])
@pytest.mark.parametrize("mission_type", [0, 1, 2])
def test_decode_request_matches_pymavlink(seq: int, kind: str, mission_type: int) -> None:
    vehicle = _vehicle()
    raw = _packed(vehicle, getattr(vehicle, f"{kind}_encode")(255, 190, seq, mission_type))
    ours = decode_request(raw)
    theirs = mavlink.MAVLink(_Sink(), 255, 190).parse_buffer(raw)[0]
    assert ours is not None
    assert ours.get_type() == theirs.get_type()
    for field in ("seq", "target_system", "target_component", "mission_type"):
        assert getattr(ours, field) == getattr(theirs, field)
    assert (ours.get_srcSystem(), ours.get_srcComponent(), ours.get_seq()) == (
        theirs.get_srcSystem(), theirs.get_srcComponent(), theirs.get_seq())
    assert ours.get_msgbuf() == theirs.get_msgbuf()


def test_decode_request_leaves_everything_else_to_pymavlink() -> None:
    vehicle = _vehicle()
    request = _packed(vehicle, vehicle.mission_request_encode(255, 190, 7, 0))
    bad_crc = bytearray(request)
    bad_crc[-1] ^= 0x01
    signed_flag = bytearray(request)
    signed_flag[2] = 0x01
    others = [
        bytes(bad_crc),
        bytes(signed_flag),
        request + request,  # two frames in one datagram
        request[:-1],  # truncated
        _packed(vehicle, vehicle.heartbeat_encode(2, 3, 0, 0, 4)),
        _packed(vehicle, vehicle.mission_ack_encode(255, 190, 0, 0)),
        b"",
    ]
    assert [decode_request(data) for data in others] == [None] * len(others)


@pytest.mark.parametrize(
    "fields",
    [
        (1, 1, 5, 6, 16, 0, 1, 1.0, 0.0, 0.0, 0.0, 473977420, 85455940, 20.0, 0),
        (1, 1, 0, 0, 0, 0, 0, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0, 0),  # all zero: payload trimmed to 1 byte
        (1, 1, 999, 2, 178, 1, 1, 1.0, 3.0, 0.0, 0.0, 0, 0, 0.0, 2),
    ],
)
def test_frame_template_equals_pymavlink_send(fields: tuple) -> None:
    gcs = mavlink.MAVLink(_Sink(), 255, 190)
    msg = gcs.mission_item_int_encode(*fields)
    template = item_int_template(fields, lambda: msg)
    assert template.msg is msg and template.seq == fields[2]
    for _ in range(3):
        frame = template.frame(gcs.seq, gcs.srcSystem, gcs.srcComponent)
        assert _packed(gcs, msg) == frame


def test_tlog_is_flushed_when_due_and_on_close(tmp_path) -> None:  # noqa: ANN001
    path = tmp_path / "flight.tlog"
    tlog = TlogWriter(path, flush_s=0.5)
    tlog.write(b"\xfd" * 20, when=1.0)
    tlog.flush_if_due(time.monotonic())  # not due yet: stays buffered
    assert path.stat().st_size == 0
    tlog.flush_if_due(time.monotonic() + 0.6)
    assert path.stat().st_size == 28  # 8-byte timestamp + frame
    tlog.write(b"\xfd" * 10)
    tlog.close()
    assert path.stat().st_size == 46

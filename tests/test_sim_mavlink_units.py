"""Unit tests of the MAVLink server's pure pieces: item rules, modes, pacing, addresses."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as C

from gcs_planner.errors import SimError
from gcs_planner.mission.items import MissionItem
from gcs_planner.sim.clock import Pacer
from gcs_planner.sim.mission_rules import check_item
from gcs_planner.sim.param_protocol import decode_value, encode_value
from gcs_planner.sim.personality import ARDUCOPTER_MODES, ARDUPILOT, PX4, PX4_MODES
from gcs_planner.sim.runner import load_signing_key
from gcs_planner.sim.streams import StreamSchedule
from gcs_planner.sim.transport import parse_listen


def item(command=C.MAV_CMD_NAV_WAYPOINT, frame=C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, **kw):
    base = dict(seq=1, frame=frame, command=command, x=473977420, y=85455940, z=10.0)
    base.update(kw)
    return MissionItem(**base)


@pytest.mark.parametrize("it, expected", [
    (item(), C.MAV_MISSION_ACCEPTED),
    (item(param4=math.nan), C.MAV_MISSION_ACCEPTED),  # NaN yaw is allowed on a waypoint
    (item(C.MAV_CMD_NAV_TAKEOFF, param4=math.nan), C.MAV_MISSION_ACCEPTED),
    (item(param1=math.nan), C.MAV_MISSION_INVALID_PARAM1),
    (item(param2=math.nan), C.MAV_MISSION_INVALID_PARAM2),
    (item(z=math.nan), C.MAV_MISSION_INVALID_PARAM7),
    (item(C.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW, frame=C.MAV_FRAME_MISSION, param3=math.nan),
     C.MAV_MISSION_INVALID_PARAM3),
    (item(C.MAV_CMD_DO_SET_ROI_LOCATION, param4=math.nan), C.MAV_MISSION_INVALID_PARAM4),
    (item(frame=C.MAV_FRAME_LOCAL_NED), C.MAV_MISSION_UNSUPPORTED_FRAME),
    (item(frame=C.MAV_FRAME_LOCAL_OFFSET_NED), C.MAV_MISSION_UNSUPPORTED_FRAME),
    (item(C.MAV_CMD_DO_CHANGE_SPEED, frame=C.MAV_FRAME_LOCAL_NED), C.MAV_MISSION_ACCEPTED),
    (item(C.MAV_CMD_NAV_ROI), C.MAV_MISSION_UNSUPPORTED),
    (item(x=910000000), C.MAV_MISSION_INVALID_PARAM5_X),
    (item(y=-1810000000), C.MAV_MISSION_INVALID_PARAM6_Y),
    (item(frame=C.MAV_FRAME_MISSION, command=C.MAV_CMD_DO_SET_ROI), C.MAV_MISSION_ACCEPTED),
])
def test_mission_item_rules(it, expected):
    assert check_item(it, 0) == expected


def test_item_lists_are_kept_apart():
    fence = item(C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, frame=C.MAV_FRAME_GLOBAL_INT)
    assert check_item(fence, 1) == C.MAV_MISSION_ACCEPTED
    assert check_item(fence, 0) == C.MAV_MISSION_UNSUPPORTED
    assert check_item(item(), 2) == C.MAV_MISSION_UNSUPPORTED
    assert check_item(item(x=0), 0, x=math.nan) == C.MAV_MISSION_INVALID_PARAM5_X


@pytest.mark.parametrize("name", sorted(ARDUCOPTER_MODES))
def test_modes_round_trip_through_custom_mode(name):
    assert ARDUPILOT.decode_mode(ARDUPILOT.encode_mode(name)) == name
    px4_name = PX4.decode_mode(PX4.encode_mode(name))
    assert px4_name == ("LOITER" if name == "GUIDED" else name)  # PX4 has no GUIDED
    main, sub = PX4_MODES[name]
    assert PX4.encode_mode(name) == (main << 16) | (sub << 24)
    assert PX4.decode_mode(main, sub) == px4_name


def test_px4_takeoff_and_unknown_modes():
    assert PX4.decode_mode(4, 2) == "TAKEOFF"
    assert PX4.decode_mode(6, 0) is None  # OFFBOARD is not simulated
    assert ARDUPILOT.decode_mode(2) is None  # ALT_HOLD neither


def test_bytewise_parameter_encoding_round_trips():
    wire = encode_value(1.0, C.MAV_PARAM_TYPE_INT32, bytewise=True)
    assert wire != 1.0 and decode_value(wire, C.MAV_PARAM_TYPE_INT32, True) == 1.0
    assert encode_value(2.5, C.MAV_PARAM_TYPE_REAL32, bytewise=True) == 2.5
    assert encode_value(7.0, C.MAV_PARAM_TYPE_INT8, bytewise=False) == 7.0


class FakeWall:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_pacer_scales_wall_time_and_forgives_backlog():
    wall = FakeWall()
    pacer = Pacer(speedup=20.0, max_backlog_s=0.5, wall=wall)
    pacer.start(0.0)
    wall.t += 0.01
    assert pacer.due(0.0) == pytest.approx(0.2)
    assert pacer.wall_until(0.4) == pytest.approx(0.01)
    wall.t += 1.0  # the physics fell 20 s behind: only 0.5 s of it is kept
    assert pacer.due(0.2) == pytest.approx(0.7)
    assert pacer.dropped_s == pytest.approx(19.5)


def test_stream_schedule_periods_and_interval_semantics():
    sched = StreamSchedule()
    seen = [name for t in range(100) for name in sched.due(t * 0.02) if name == "ATTITUDE"]
    assert len(seen) == 20  # 10 Hz over 2 s
    assert sched.set_interval_us(C.MAVLINK_MSG_ID_ATTITUDE, -1, 2.0)
    assert sched.interval_us(C.MAVLINK_MSG_ID_ATTITUDE) == -1
    assert "ATTITUDE" not in sched.due(5.0)
    assert sched.set_interval_us(C.MAVLINK_MSG_ID_ATTITUDE, 0, 5.0)
    assert sched.interval_us(C.MAVLINK_MSG_ID_ATTITUDE) == 100_000
    assert not sched.set_interval_us(C.MAVLINK_MSG_ID_PARAM_VALUE, 1000, 5.0)


@pytest.mark.parametrize("text", ["udp:0.0.0.0:14550", "tcp:192.168.1.2:5760",
                                  "udp:example.com:1", "serial:/dev/ttyUSB0:57600"])
def test_listen_refuses_anything_but_loopback(text):
    with pytest.raises(ValueError, match="127.0.0.1|expected udp"):
        parse_listen(text)


def test_listen_parses_loopback():
    assert parse_listen("tcp:localhost:5760").url() == "tcp:127.0.0.1:5760"
    with pytest.raises(ValueError, match="0..65535"):
        parse_listen("udp:127.0.0.1:70000")


def test_signing_key_file_raw_hex_and_bad(tmp_path):
    key = bytes(range(32))
    (tmp_path / "raw").write_bytes(key)
    (tmp_path / "hex").write_text(key.hex() + "\n")
    (tmp_path / "bad").write_text("too short")
    assert load_signing_key(tmp_path / "raw") == key
    assert load_signing_key(tmp_path / "hex") == key
    with pytest.raises(SimError, match="32 raw bytes or 64 hex"):
        load_signing_key(tmp_path / "bad")
    with pytest.raises(SimError, match="cannot read"):
        load_signing_key(tmp_path / "missing")


def test_camera_quaternion_points_the_optical_axis():
    import numpy as np

    from gcs_planner.sim.telemetry import camera_quaternion

    w, x, y, z = camera_quaternion(90.0, -30.0)  # east, 30 degrees down
    # rotate the body x axis (forward) by q: NED result should be (0, cos30, sin30)
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    assert r[:, 0] == pytest.approx([0.0, math.cos(math.radians(30)), math.sin(math.radians(30))],
                                    abs=1e-9)


def test_signing_timestamp_keeps_up_with_the_wall_clock():
    from gcs_planner.sim.transport import Endpoint, signing_timestamp

    endpoint = Endpoint(parse_listen("udp:127.0.0.1:0"), signing_key=bytes(32))
    try:
        endpoint.mav.signing.timestamp -= 100_000 * 120  # two minutes behind
        endpoint.poll(0.0)
        assert endpoint.mav.signing.timestamp >= signing_timestamp() - 100_000
    finally:
        endpoint.close()


def test_batch_packs_a_slice_into_few_datagrams_every_packet_intact():
    import socket

    from gcs_planner.sim.transport import MAX_DATAGRAM, Endpoint

    endpoint = Endpoint(parse_listen("udp:127.0.0.1:0"))
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        client.settimeout(2.0)
        gcs = C.MAVLink(None, 255, 190)
        client.sendto(gcs.heartbeat_encode(6, 8, 0, 0, 0).pack(gcs),
                      ("127.0.0.1", endpoint.address.port))
        endpoint.poll(1.0)  # learn the peer
        n = 60  # 60 ATTITUDE packets of 40 bytes: more than one datagram holds
        with endpoint.batch():
            for i in range(n):
                endpoint.mav.attitude_send(i, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)  # no zero trim
        parser = C.MAVLink(None)
        datagrams, got = [], []
        while len(got) < n:
            data = client.recv(65535)
            datagrams.append(len(data))
            got += parser.parse_buffer(data) or []
        assert [m.time_boot_ms for m in got] == list(range(n))
        assert 1 < len(datagrams) < n and max(datagrams) <= MAX_DATAGRAM
        endpoint.mav.attitude_send(99, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # unbatched: at once
        assert parser.parse_buffer(client.recv(65535))[0].time_boot_ms == 99
    finally:
        client.close()
        endpoint.close()

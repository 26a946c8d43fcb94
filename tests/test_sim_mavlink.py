"""Wire-level tests of the simulated vehicle's MAVLink server, against a stand-in autopilot.

The server runs in a thread on a free 127.0.0.1 port with ``tests/sim_standin.py`` in
place of the physics, and a bare pymavlink client talks to it. What is checked is the
protocol: identities, mission transfers and result codes, commands, parameters, stream
rates and time, signing.
"""

from __future__ import annotations

import math
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sim_helpers import DEFAULT_HOME, MavClient, start_sim
from sim_standin import StandinAutopilot

C = mavlink


@pytest.fixture
def make_sim():
    """Factory: (personality, speedup, key, ready_after_s) -> (handle, client, autopilot)."""
    started = []

    def make(personality="ardupilot", speedup=10.0, key=None, ready_after_s=1.0,
             client_key="same", transport="udp"):
        pilots = []

        def factory(config):
            pilots.append(StandinAutopilot(config.home, ready_after_s))
            return pilots[-1]

        handle = start_sim(personality, speedup, key, transport=transport, in_thread=True,
                           autopilot_factory=factory)
        client = MavClient(handle.url, key if client_key == "same" else client_key)
        started.append((handle, client))
        assert client.wait("HEARTBEAT", 3.0) is not None
        return handle, client, pilots[0]

    yield make
    for handle, client in started:
        client.close()
        assert handle.stop() == 0


def wp(seq, lat=47.3978, lon=8.5457, alt=10.0, command=C.MAV_CMD_NAV_WAYPOINT,
       frame=C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, p1=0.0, p2=0.0, p4=0.0, mission_type=0):
    """A MISSION_ITEM_INT argument tuple (without target ids)."""
    return (seq, frame, command, 0, 1, p1, p2, 0.0, p4, int(lat * 1e7), int(lon * 1e7), alt,
            mission_type)


def upload(client, items, mission_type=0, request_type=("MISSION_REQUEST", "MISSION_REQUEST_INT")):
    """Answer the vehicle's requests until its MISSION_ACK; returns (ack, request types)."""
    client.mav.mission_count_send(1, 1, len(items), mission_type)
    seen = []
    while True:
        msg = client.wait([*request_type, "MISSION_ACK"], 3.0)
        assert msg is not None, "vehicle went silent during upload"
        if msg.get_type() == "MISSION_ACK":
            return msg, seen
        seen.append(msg.get_type())
        client.mav.mission_item_int_send(1, 1, *items[msg.seq])


def download(client, mission_type=0, legacy=False):
    """MISSION_REQUEST_LIST and every item; returns the list of item messages."""
    client.mav.mission_request_list_send(1, 1, mission_type)
    count = client.wait("MISSION_COUNT", 3.0)
    assert count is not None
    items = []
    for seq in range(count.count):
        if legacy:
            client.mav.mission_request_send(1, 1, seq, mission_type)
            items.append(client.wait("MISSION_ITEM", 3.0, lambda m, s=seq: m.seq == s))
        else:
            client.mav.mission_request_int_send(1, 1, seq, mission_type)
            items.append(client.wait("MISSION_ITEM_INT", 3.0, lambda m, s=seq: m.seq == s))
    client.mav.mission_ack_send(1, 1, C.MAV_MISSION_ACCEPTED, mission_type)
    return items


def none_during(client, msg_type: str, vehicle_s: int) -> bool:
    """True when no ``msg_type`` comes in ``vehicle_s`` s of the vehicle's own time (its
    HEARTBEATs, 1 Hz of vehicle time, count them): a window that does not shrink when a
    loaded machine slows the vehicle down, as a wall-clock one does."""
    for _ in range(vehicle_s):
        msg = client.wait([msg_type, "HEARTBEAT"], 3.0)
        assert msg is not None, "the vehicle stopped sending heartbeats"
        if msg.get_type() == msg_type:
            return False
    return True


def test_heartbeat_identifies_arducopter(make_sim):
    _, client, _ = make_sim("ardupilot")
    hb = client.wait("HEARTBEAT", 3.0)
    assert (hb.type, hb.autopilot) == (C.MAV_TYPE_QUADROTOR, C.MAV_AUTOPILOT_ARDUPILOTMEGA)
    assert hb.base_mode & C.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert hb.custom_mode == 0  # STABILIZE
    assert client.conn.mavlink20()


def test_px4_personality_encodes_main_and_sub_mode(make_sim):
    _, client, pilot = make_sim("px4")
    hb = client.wait("HEARTBEAT", 3.0)
    assert hb.autopilot == C.MAV_AUTOPILOT_PX4
    client.wait("SYS_STATUS", 3.0, lambda m: m.onboard_control_sensors_health
                & C.MAV_SYS_STATUS_PREARM_CHECK)
    ack = client.command(C.MAV_CMD_DO_SET_MODE, C.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 3)
    assert ack.result == C.MAV_RESULT_ACCEPTED
    hb = client.wait("HEARTBEAT", 3.0, lambda m: m.custom_mode != hb.custom_mode)
    assert hb.custom_mode == (4 << 16) | (3 << 24)  # AUTO.LOITER
    assert pilot.state.mode.name == "LOITER"


def test_ardupilot_upload_uses_legacy_request_and_home_slot(make_sim):
    _, client, pilot = make_sim("ardupilot")
    items = [wp(0, 0, 0, 0), wp(1, p1=3.0, p2=5.0), wp(2, alt=20.0, p4=math.nan)]
    ack, requests = upload(client, items)
    assert ack.type == C.MAV_MISSION_ACCEPTED
    assert set(requests) == {"MISSION_REQUEST"}
    assert len(pilot.mission) == 3 and pilot.has_home_item
    client.wait("HOME_POSITION", 3.0)
    back = download(client)
    assert back[0].x == int(round(DEFAULT_HOME.lat * 1e7))  # seq 0 reads back as home
    assert (back[1].param1, back[1].param2) == (3.0, 0.0)  # copter drops the radius
    assert back[2].z == 20.0 and math.isnan(back[2].param4)


def test_px4_upload_requests_int_and_has_no_home(make_sim):
    _, client, pilot = make_sim("px4")
    items = [wp(0, alt=5.0), wp(1, alt=6.0)]
    ack, requests = upload(client, items)
    assert ack.type == C.MAV_MISSION_ACCEPTED and set(requests) == {"MISSION_REQUEST_INT"}
    assert [m.z for m in download(client)] == [5.0, 6.0]
    assert pilot.has_home_item is False


@pytest.mark.parametrize("bad, result", [
    (wp(1, frame=C.MAV_FRAME_LOCAL_NED), C.MAV_MISSION_UNSUPPORTED_FRAME),
    (wp(1, frame=C.MAV_FRAME_LOCAL_OFFSET_NED), C.MAV_MISSION_UNSUPPORTED_FRAME),
    (wp(1, command=C.MAV_CMD_NAV_ROI), C.MAV_MISSION_UNSUPPORTED),
    (wp(1, command=31999), C.MAV_MISSION_UNSUPPORTED),
    (wp(1, p1=math.nan), C.MAV_MISSION_INVALID_PARAM1),
    (wp(1, lat=91.0), C.MAV_MISSION_INVALID_PARAM5_X),
])
def test_rejected_item_ends_upload_and_leaves_partial_mission(make_sim, bad, result):
    _, client, _ = make_sim("ardupilot")
    ack, _ = upload(client, [wp(0), wp(1), wp(2)])
    assert ack.type == C.MAV_MISSION_ACCEPTED
    ack, _ = upload(client, [wp(0), bad, wp(2)])
    assert ack.type == result
    assert len(download(client)) == 1  # truncated at MISSION_COUNT, only home survives


def test_legacy_download_warns_and_sends_float_items(make_sim):
    _, client, _ = make_sim("ardupilot")
    upload(client, [wp(0), wp(1, lat=47.5, lon=8.25)])
    client.mav.mission_request_send(1, 1, 1, 0)
    got = {}
    while len(got) < 2:
        msg = client.wait(["MISSION_ITEM", "STATUSTEXT"], 3.0)
        assert msg is not None
        got[msg.get_type()] = msg
    assert "MISSION_REQUEST_INT" in got["STATUSTEXT"].text
    item = got["MISSION_ITEM"]
    assert item.x == pytest.approx(47.5) and item.y == pytest.approx(8.25)


def test_fence_and_rally_are_separate_lists(make_sim):
    _, client, pilot = make_sim("ardupilot")
    fence = [wp(i, command=C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, p1=3,
                frame=C.MAV_FRAME_GLOBAL_INT, mission_type=1) for i in range(3)]
    rally = [wp(0, command=C.MAV_CMD_NAV_RALLY_POINT, mission_type=2)]
    assert upload(client, fence, 1)[0].type == C.MAV_MISSION_ACCEPTED
    assert upload(client, rally, 2)[0].type == C.MAV_MISSION_ACCEPTED
    assert upload(client, [wp(0), wp(1, command=C.MAV_CMD_NAV_RALLY_POINT)], 0)[0].type \
        == C.MAV_MISSION_UNSUPPORTED
    assert [len(download(client, t)) for t in (0, 1, 2)] == [1, 3, 1]
    assert len(pilot.mission) == 1  # the partial upload's home: fence and rally stay apart
    client.mav.mission_clear_all_send(1, 1, 1)
    assert client.wait("MISSION_ACK", 3.0).type == C.MAV_MISSION_ACCEPTED
    assert [len(download(client, t)) for t in (1, 2)] == [0, 1]


def test_out_of_order_item_is_flagged_and_re_requested(make_sim):
    # ArduPilot flags it (PX4 drops it silently: tests/test_link_sim_protocol.py)
    _, client, _ = make_sim("ardupilot")
    client.mav.mission_count_send(1, 1, 2, 0)
    assert client.wait("MISSION_REQUEST", 3.0).seq == 0
    client.mav.mission_item_int_send(1, 1, *wp(1))
    assert client.wait("MISSION_ACK", 3.0).type == C.MAV_MISSION_INVALID_SEQUENCE
    assert client.wait("MISSION_REQUEST", 3.0).seq == 0
    client.mav.mission_item_int_send(1, 1, *wp(0))
    assert client.wait("MISSION_REQUEST", 3.0).seq == 1


def fast_protocol_clock(handle, factor: float) -> None:
    """Run the mission server's wall clock (its ``wall``, injectable for tests) ``factor``
    times faster: its re-requests and give-up come ``factor`` times sooner, in the same
    order and number."""
    t0 = time.monotonic()
    handle.runner.vehicle.missions.wall = lambda: t0 + (time.monotonic() - t0) * factor


def test_silent_client_is_re_requested_then_cancelled(make_sim):
    handle, client, _ = make_sim("ardupilot")
    # 8 re-requests 0.5 s apart took 4.5 s; here 0.05 s apart (no reply to race with)
    fast_protocol_clock(handle, 10.0)
    client.mav.mission_count_send(1, 1, 2, 0)
    first = client.wait("MISSION_REQUEST", 3.0)
    again = client.wait("MISSION_REQUEST", 3.0)
    assert (first.seq, again.seq) == (0, 0)
    ack = client.wait("MISSION_ACK", 8.0)
    assert ack.type == C.MAV_MISSION_OPERATION_CANCELLED


def test_arm_refused_with_reason_until_ready(make_sim):
    _, client, pilot = make_sim("ardupilot", speedup=10.0, ready_after_s=300.0)  # 30 s of wall
    ack = client.command(C.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == C.MAV_RESULT_FAILED
    text = client.wait("STATUSTEXT", 3.0, lambda m: m.text.startswith("Arm:"))
    assert text.text == "Arm: Need Position Estimate"
    ack = client.command(C.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196)
    assert ack.result == C.MAV_RESULT_ACCEPTED and pilot.state.armed
    assert ("arm", True) in pilot.calls
    hb = client.wait("HEARTBEAT", 3.0, lambda m: m.base_mode & C.MAV_MODE_FLAG_SAFETY_ARMED)
    assert hb is not None and hb.system_status == C.MAV_STATE_ACTIVE


def test_mode_refusal_and_unknown_command(make_sim):
    _, client, _ = make_sim("ardupilot", speedup=10.0, ready_after_s=300.0)  # 30 s of wall
    ack = client.command(C.MAV_CMD_DO_SET_MODE, C.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 3)
    assert ack.result == C.MAV_RESULT_FAILED
    text = client.wait("STATUSTEXT", 3.0, lambda m: m.text.startswith("Mode change"))
    assert text.text == "Mode change to AUTO failed: requires position"
    assert client.command(31010).result == C.MAV_RESULT_UNSUPPORTED
    client.mav.set_mode_send(1, C.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
    ack = client.wait("COMMAND_ACK", 3.0, lambda m: m.command == C.MAVLINK_MSG_ID_SET_MODE)
    assert ack.result == C.MAV_RESULT_ACCEPTED


def test_mission_start_flies_and_reports_progress(make_sim):
    _, client, pilot = make_sim("ardupilot", speedup=20.0)
    upload(client, [wp(0), wp(1), wp(2), wp(3)])
    client.wait("SYS_STATUS", 3.0, lambda m: m.onboard_control_sensors_health
                & C.MAV_SYS_STATUS_PREARM_CHECK)
    assert client.command(C.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == C.MAV_RESULT_ACCEPTED
    assert client.command(C.MAV_CMD_MISSION_START).result == C.MAV_RESULT_ACCEPTED
    reached = client.wait("MISSION_ITEM_REACHED", 5.0, lambda m: m.seq == 3)
    assert reached is not None
    current = client.wait("MISSION_CURRENT", 3.0)
    assert current.total == 3  # home is not counted


def test_message_interval_and_sim_time(make_sim):
    _, client, _ = make_sim("ardupilot", speedup=40.0)
    ack = client.command(C.MAV_CMD_SET_MESSAGE_INTERVAL, C.MAVLINK_MSG_ID_ATTITUDE, -1)
    assert ack.result == C.MAV_RESULT_ACCEPTED
    client.wait("HEARTBEAT", 1.0)
    assert none_during(client, "ATTITUDE", 20)  # 1 s of wall at 20x was 20 s of it
    ack = client.command(C.MAV_CMD_SET_MESSAGE_INTERVAL, C.MAVLINK_MSG_ID_ATTITUDE, 50_000)
    first = client.wait("ATTITUDE", 2.0)
    count, last = 0, first
    while last.time_boot_ms - first.time_boot_ms < 2000:
        last = client.wait("ATTITUDE", 2.0)
        count += 1
    assert 35 <= count <= 45  # 20 Hz of sim time, over 2 s of sim time
    assert client.command(C.MAV_CMD_SET_MESSAGE_INTERVAL, 999999, 1000).result \
        == C.MAV_RESULT_FAILED


def test_request_message_and_data_stream(make_sim):
    _, client, _ = make_sim("ardupilot", speedup=40.0)
    ack = client.command(C.MAV_CMD_REQUEST_MESSAGE, C.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == C.MAV_RESULT_ACCEPTED
    version = client.wait("AUTOPILOT_VERSION", 3.0)
    assert version.capabilities & C.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    client.mav.request_data_stream_send(1, 1, C.MAV_DATA_STREAM_ALL, 0, 0)
    client.wait("HEARTBEAT", 1.0)
    assert none_during(client, "GLOBAL_POSITION_INT", 10)  # 1 s of wall at 10x was 10 s of it
    assert client.wait("HEARTBEAT", 1.0) is not None  # heartbeat never stops


def test_parameters_read_set_and_list(make_sim):
    _, client, pilot = make_sim("ardupilot")
    client.mav.param_set_send(1, 1, b"WPNAV_SPEED", 500.0, C.MAV_PARAM_TYPE_REAL32)
    value = client.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == "WPNAV_SPEED")
    assert value.param_value == 500.0 and pilot.param_values["WPNAV_SPEED"] == 500.0
    client.mav.param_request_read_send(1, 1, b"SYSID_THISMAV", -1)
    sysid = client.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == "SYSID_THISMAV")
    assert sysid.param_value == 1.0
    client.mav.param_request_list_send(1, 1)
    names = set()
    first = client.wait("PARAM_VALUE", 3.0)
    names.add(first.param_id)
    while len(names) < first.param_count:
        names.add(client.wait("PARAM_VALUE", 3.0).param_id)
    assert {"WPNAV_SPEED", "WPNAV_RADIUS", "RTL_ALT", "DISARM_DELAY"} <= names


def test_px4_parameters_are_bytewise(make_sim):
    _, client, pilot = make_sim("px4")
    client.mav.param_request_read_send(1, 1, b"NAV_ACC_RAD", -1)
    assert client.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == "NAV_ACC_RAD").param_value == 2.0
    client.mav.param_request_read_send(1, 1, b"MAV_SYS_ID", -1)
    raw = client.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == "MAV_SYS_ID")
    import struct
    assert struct.unpack("<i", struct.pack("<f", raw.param_value))[0] == 1


def test_signing_ignores_unsigned_and_accepts_signed(make_sim):
    key = bytes(range(32))
    handle, signed, _ = make_sim("ardupilot", key=key)
    assert signed.command(C.MAV_CMD_REQUEST_MESSAGE, C.MAVLINK_MSG_ID_AUTOPILOT_VERSION) \
        .result == C.MAV_RESULT_ACCEPTED
    runner = handle.runner
    before = runner.endpoint.rejected_count
    plain = MavClient(handle.url)  # a second, unsigned client
    try:
        assert plain.command(C.MAV_CMD_REQUEST_MESSAGE, 148, timeout_s=1.0) is None
        assert runner.endpoint.rejected_count > before
    finally:
        plain.close()


def test_second_client_is_denied_during_an_upload(make_sim):
    handle, client, _ = make_sim("ardupilot")
    client.mav.mission_count_send(1, 1, 3, 0)
    assert client.wait("MISSION_REQUEST", 3.0).seq == 0
    other = MavClient(handle.url, sysid=254)
    try:
        other.mav.mission_count_send(1, 1, 2, 0)
        ack = other.wait("MISSION_ACK", 3.0)
        assert ack.type == C.MAV_MISSION_DENIED and ack.target_system == 254
    finally:
        other.close()


def test_command_int_do_command_and_foreign_component(make_sim):
    _, client, pilot = make_sim("ardupilot")
    client.mav.command_int_send(1, 1, C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                C.MAV_CMD_DO_SET_ROI_LOCATION, 0, 0, 0, 0, 0, 0,
                                473979000, 85457000, 25.0)
    ack = client.wait("COMMAND_ACK", 3.0, lambda m: m.command == C.MAV_CMD_DO_SET_ROI_LOCATION)
    assert ack.result == C.MAV_RESULT_ACCEPTED
    item = [c[1] for c in pilot.calls if c[0] == "do"][-1]
    assert (item.x, item.y, item.z, item.frame) == (473979000, 85457000, 25.0, 6)
    ack = client.command(C.MAV_CMD_DO_DIGICAM_CONTROL, 0, 0, 0, 0, 1)
    assert ack.result == C.MAV_RESULT_UNSUPPORTED  # the vehicle core said it did not know it
    client.mav.command_long_send(1, C.MAV_COMP_ID_CAMERA, C.MAV_CMD_COMPONENT_ARM_DISARM,
                                 0, 1, 0, 0, 0, 0, 0, 0)
    assert client.wait("COMMAND_ACK", 1.0) is None  # not addressed to the autopilot


def test_nan_params_do_not_stop_the_vehicle(make_sim):
    _, client, _ = make_sim("px4")
    nan = math.nan
    for command in (C.MAV_CMD_COMPONENT_ARM_DISARM, C.MAV_CMD_DO_SET_MODE,
                    C.MAV_CMD_REQUEST_MESSAGE, C.MAV_CMD_SET_MESSAGE_INTERVAL):
        assert client.command(command, nan, nan, nan, nan, nan, nan, nan) is not None
    assert client.wait("HEARTBEAT", 3.0) is not None


def test_lost_final_ack_is_sent_again_for_a_repeated_last_item(make_sim):
    _, client, _ = make_sim("px4")
    items = [wp(0), wp(1)]
    assert upload(client, items)[0].type == C.MAV_MISSION_ACCEPTED
    client.mav.mission_item_int_send(1, 1, *items[1])  # as if the ACK had been lost
    assert client.wait("MISSION_ACK", 3.0).type == C.MAV_MISSION_ACCEPTED
    client.mav.mission_item_int_send(1, 1, *items[0])  # not the last item: PX4 says ERROR
    assert client.wait("MISSION_ACK", 1.0).type == C.MAV_MISSION_ERROR


def test_set_current_by_message_and_by_command(make_sim):
    _, client, pilot = make_sim("ardupilot")
    upload(client, [wp(0), wp(1), wp(2), wp(3)])
    client.mav.mission_set_current_send(1, 1, 2)
    assert client.wait("MISSION_CURRENT", 3.0, lambda m: m.seq == 2) is not None
    ack = client.command(C.MAV_CMD_DO_SET_MISSION_CURRENT, 3)
    assert ack.result == C.MAV_RESULT_ACCEPTED and pilot.state.mission_seq == 3
    assert client.command(C.MAV_CMD_DO_SET_MISSION_CURRENT, 9).result == C.MAV_RESULT_FAILED


def test_gimbal_status_streams_on_request(make_sim):
    _, client, pilot = make_sim("ardupilot", speedup=40.0)
    pilot.state.gimbal_pitch_deg = -45.0
    assert none_during(client, "GIMBAL_DEVICE_ATTITUDE_STATUS", 5)  # off by default (0.5 s at 10x)
    mount = client.wait("MOUNT_STATUS", 3.0)
    assert mount.pointing_a == -4500  # centidegrees
    ack = client.command(C.MAV_CMD_SET_MESSAGE_INTERVAL,
                         C.MAVLINK_MSG_ID_GIMBAL_DEVICE_ATTITUDE_STATUS, 100_000)
    assert ack.result == C.MAV_RESULT_ACCEPTED
    status = client.wait("GIMBAL_DEVICE_ATTITUDE_STATUS", 3.0)
    w, _, y, _ = status.q
    assert math.degrees(2 * math.atan2(y, w)) == pytest.approx(-45.0, abs=0.01)


def test_tcp_serves_every_connected_client(make_sim):
    handle, first, _ = make_sim("ardupilot", transport="tcp")
    assert handle.url.startswith("tcp:127.0.0.1:")
    second = MavClient(handle.url, sysid=254)
    try:
        assert second.wait("HEARTBEAT", 3.0) is not None
        assert first.wait("HEARTBEAT", 3.0) is not None
        ack = second.command(C.MAV_CMD_REQUEST_MESSAGE, C.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
        assert ack.result == C.MAV_RESULT_ACCEPTED
    finally:
        second.close()
    assert first.wait("ATTITUDE", 3.0) is not None  # a client leaving does not stop others


def test_lost_item_is_re_requested_and_upload_completes(make_sim):
    _, client, pilot = make_sim("ardupilot")
    items = [wp(0), wp(1), wp(2, alt=30.0), wp(3)]
    client.mav.mission_count_send(1, 1, len(items), 0)
    dropped, requests = False, []
    while (msg := client.wait(["MISSION_REQUEST", "MISSION_ACK"], 3.0)).get_type() != "MISSION_ACK":
        requests.append(msg.seq)
        if msg.seq == 2 and not dropped:
            dropped = True  # this reply "gets lost"
            continue
        client.mav.mission_item_int_send(1, 1, *items[msg.seq])
    assert msg.type == C.MAV_MISSION_ACCEPTED
    assert requests == [0, 1, 2, 2, 3]
    assert [it.z for it in pilot.mission] == [10.0, 10.0, 30.0, 10.0]

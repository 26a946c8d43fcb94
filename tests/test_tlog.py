"""gcs_planner.tlog: the one way the tlog readers take the vehicle's messages and its
autopilot's armed state, and the readers agreeing on a tlog with other senders in it."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav2

from gcs_planner.errors import LinkError
from gcs_planner.geo import GeoPoint
from gcs_planner.link.battery_log import read_battery_log
from gcs_planner.link.position_log import read_positions
from gcs_planner.link.telemetry import read_flight_log
from gcs_planner.tlog import AutopilotArmed, is_vehicle_heartbeat, vehicle_messages

HOME = GeoPoint(28.2, 112.9, 100.0)
ARMED = mav2.MAV_MODE_FLAG_SAFETY_ARMED | mav2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
QUAD, GIMBAL = mav2.MAV_TYPE_QUADROTOR, mav2.MAV_TYPE_GIMBAL
APM, INVALID = mav2.MAV_AUTOPILOT_ARDUPILOTMEGA, mav2.MAV_AUTOPILOT_INVALID


def _write(path: Path, records: list[tuple[int, int, object]]) -> Path:
    """A .tlog of (system, component, message), 0.1 s apart on the wall clock."""
    with path.open("wb") as fh:
        for k, (system, component, msg) in enumerate(records):
            mav = mav2.MAVLink(None, srcSystem=system, srcComponent=component)
            fh.write(struct.pack(">Q", 1_700_000_000_000_000 + 100_000 * k) + msg.pack(mav))
    return path


def _sent_by(system: int, component: int, msg):  # noqa: ANN001, ANN202 - pymavlink messages
    """``msg`` as sent by (system, component): packing stamps its header."""
    msg.pack(mav2.MAVLink(None, srcSystem=system, srcComponent=component))
    return msg


def _heartbeat(kind: int, autopilot: int, armed: bool) -> mav2.MAVLink_heartbeat_message:
    return mav2.MAVLink_heartbeat_message(kind, autopilot, ARMED if armed else 0, 0, 4, 3)


def _position(ms: int) -> mav2.MAVLink_global_position_int_message:
    return mav2.MAVLink_global_position_int_message(ms, 282000000, 1129000000, 110000, 10000, 0, 0, 0, 65535)


def _battery() -> mav2.MAVLink_sys_status_message:
    return mav2.MAVLink_sys_status_message(0, 0, 0, 500, 16000, 1500, 80, 0, 0, 0, 0, 0, 0)


def _crowded_flight(path: Path) -> tuple[Path, list[bool]]:
    """The autopilot (1, 1) disarmed, armed for 20 samples, disarmed; beside it a gimbal
    (1, 154) and a second vehicle (2, 1) whose heartbeats say the opposite, and our own
    station's (255, 190). Returns the file and the armed state expected at each sample."""
    records: list[tuple[int, int, object]] = []
    expected = []
    for k in range(40):
        armed = 10 <= k < 30
        records += [(1, 1, _heartbeat(QUAD, APM, armed)),
                    (1, 154, _heartbeat(GIMBAL, INVALID, not armed)),
                    (2, 1, _heartbeat(QUAD, APM, not armed)),
                    (255, 190, _heartbeat(mav2.MAV_TYPE_GCS, INVALID, False)),
                    (1, 1, _position(1000 + 100 * k)), (1, 1, _battery())]
        expected.append(armed)
    return _write(path, records), expected


def test_vehicle_messages_leave_out_the_ground_stations_own(tmp_path: Path) -> None:
    f = _write(tmp_path / "f.tlog", [(1, 1, _position(1000)), (255, 190, _position(2000)),
                                     (1, 1, _position(3000))])
    assert [m.time_boot_ms for m in vehicle_messages(f, ["GLOBAL_POSITION_INT"])] == [1000, 3000]


def test_vehicle_messages_of_a_missing_log_name_it(tmp_path: Path) -> None:
    with pytest.raises(LinkError, match="missing.tlog: no such telemetry log"):
        list(vehicle_messages(tmp_path / "missing.tlog", ["HEARTBEAT"]))


def test_the_first_vehicle_heartbeat_names_the_autopilot() -> None:
    a = AutopilotArmed()
    gimbal = mav2.MAVLink_heartbeat_message(GIMBAL, INVALID, ARMED, 0, 4, 3)
    assert not is_vehicle_heartbeat(gimbal)
    assert not a.heartbeat(gimbal) and a.vehicle is None and not a.armed
    mine, other = _sent_by(1, 1, _heartbeat(QUAD, APM, True)), _sent_by(2, 1, _heartbeat(QUAD, APM, False))
    assert a.heartbeat(mine) and a.vehicle == (1, 1) and a.armed
    assert not a.heartbeat(other) and a.armed


def test_the_three_readers_agree_on_when_the_autopilot_was_armed(tmp_path: Path) -> None:
    f, expected = _crowded_flight(tmp_path / "crowded.tlog")
    positions = read_positions(f)
    assert positions.armed.tolist() == expected
    battery = read_battery_log(f)
    # a battery sample follows its position sample: the same heartbeat state
    assert battery.armed.tolist() == expected
    assert battery.armed_span() == (10, 29)
    flight = read_flight_log(f, HOME)
    assert len(flight.track.t) == 40
    # the coverage's armed span, on the vehicle's clock: from the sample before the arming
    # heartbeat (1.9 s) to the one before the disarming heartbeat (3.9 s)
    assert flight.coverage.span_s == pytest.approx(2.0)
    assert np.all(np.diff(positions.wall) > 0)

"""The real-firmware fixture itself: one SITL boots, talks MAVLink 2 to us and stops."""

from __future__ import annotations

import time

from gcs_planner.link.connection import LinkOptions, connect


def test_real_arducopter_boots_and_stops(arducopter) -> None:
    vehicle = arducopter(speedup=10)
    with connect(vehicle.url, LinkOptions(heartbeat_timeout=20.0)) as link:
        link.wait_heartbeat(20.0)
        hb = link.latest("HEARTBEAT")
        assert hb is not None and hb.autopilot == 3  # MAV_AUTOPILOT_ARDUPILOTMEGA
        assert hb.type == 2  # MAV_TYPE_QUADROTOR
    vehicle.stop()
    time.sleep(0.1)
    assert not vehicle.alive()

"""Before arming: the battery against the reserve, and what the vehicle does on a lost link."""

from __future__ import annotations

import pytest
from fake_vehicle import VehicleConfig, fake_vehicle

from gcs_planner.errors import FlightError
from gcs_planner.link import preflight
from gcs_planner.link.connection import connect
from gcs_planner.link.flight import FlightOptions, MissionFlight
from gcs_planner.mission.samples import sample_mission


def test_a_vehicle_at_0_percent_is_never_armed():
    lines: list[str] = []
    with fake_vehicle(VehicleConfig(battery_pct=0)) as vehicle, connect(vehicle.url) as link:
        flight = MissionFlight(link, sample_mission("ardupilot"), FlightOptions(ready_timeout=10), lines.append)
        with pytest.raises(FlightError, match="battery at 0 %, below the 30 % reserve: not arming"):
            flight.wait_ready()
    assert "armed" not in lines and vehicle.arm_refused == 0


def test_a_charged_vehicle_arms_and_the_battery_is_shown():
    lines: list[str] = []
    with fake_vehicle(VehicleConfig(battery_pct=87)) as vehicle, connect(vehicle.url) as link:
        MissionFlight(link, sample_mission("ardupilot"), FlightOptions(ready_timeout=10), lines.append).wait_ready()
    assert "battery 87 % (reserve 30 %)" in lines and lines[-1] == "armed"
    assert any(line.startswith("FS_GCS_ENABLE") for line in lines)


def test_the_reserve_is_an_option():
    assert preflight.check_battery(25, 20).startswith("battery 25 %")
    with pytest.raises(FlightError, match="below the 30 % reserve"):
        preflight.check_battery(29, 30)
    assert "no remaining charge" in preflight.check_battery(None, 30)  # -1: unknown, said so


@pytest.mark.parametrize("value, words", [(0, "keep listening until it lands"), (1, "RTL"),
                                          (5, "land"), (None, "unknown")])
def test_the_gcs_failsafe_is_described(value, words):
    assert words in preflight.gcs_failsafe_line(value)


def test_fs_gcs_enable_and_battery_are_read_from_the_real_firmware(arducopter):
    from gcs_planner.link.action import Commander
    from gcs_planner.link.connection import LinkOptions

    vehicle = arducopter(speedup=5)
    with connect(vehicle.url, LinkOptions(heartbeat_timeout=30.0)) as link:
        link.wait_heartbeat(30.0)
        Commander(link).request_streams()
        value = preflight.read_param(link, "FS_GCS_ENABLE", 5.0)
        pct = preflight.battery_percent(link, 15.0)
    assert value == 0  # ArduCopter's default: it flies on without a GCS
    print(f"real ArduCopter SITL: FS_GCS_ENABLE={value}, battery_remaining={pct}")
    assert pct is None or 0 <= pct <= 100

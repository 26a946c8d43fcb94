"""Issue 15 item 1: never arm a vehicle that is far from the mission's planned home,
never fly a mission with an item far from that home, and no silent default home in `sim`."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import pytest

from gcs_planner.errors import FlightError, MissionError
from gcs_planner.geo import GeoPoint
from gcs_planner.link.connection import connect
from gcs_planner.link.flight import FlightOptions, MissionFlight
from gcs_planner.link.home_check import (
    check_item_range,
    check_vehicle_home,
    distance_m,
    farthest_item,
)
from gcs_planner.mission.formats import read_mission_dir
from gcs_planner.mission.samples import sample_mission

REPO = Path(__file__).resolve().parents[1]
SINGLE = REPO / "missions" / "single-tower"
ZURICH = (47.397742, 8.545594)
CHANGSHA = (28.20111, 112.93851)


def _haversine(lat1: float, lon1: float, lat2: float, lon2: float, r: float = 6371008.8) -> float:
    """A second, independent distance (a sphere of the mean Earth radius)."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    a = math.sin((p2 - p1) / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(math.radians(lon2 - lon1) / 2) ** 2
    return 2 * r * math.asin(math.sqrt(a))


@pytest.mark.parametrize("a, b", [(ZURICH, CHANGSHA), (ZURICH, (47.3982, 8.5456)), (CHANGSHA, (28.2011, 112.9386))])
def test_distance_agrees_with_haversine(a, b) -> None:
    ours, sphere = distance_m(*a, *b), _haversine(*a, *b)
    assert ours == pytest.approx(sphere, rel=5e-3)  # the ellipsoid differs from a sphere by < 0.5 %
    assert distance_m(*a, *a) == 0.0


def _pos(lat: float, lon: float) -> SimpleNamespace:
    return SimpleNamespace(lat=int(lat * 1e7), lon=int(lon * 1e7))


def _home(lat: float, lon: float) -> SimpleNamespace:
    return SimpleNamespace(latitude=int(lat * 1e7), longitude=int(lon * 1e7))


def test_vehicle_home_far_from_planned_home_is_refused_with_both_positions() -> None:
    planned = GeoPoint(*CHANGSHA, 86.0)
    with pytest.raises(FlightError) as info:
        check_vehicle_home(planned, _home(*ZURICH), None, 50.0)
    text = str(info.value)
    assert "\n" not in text and "47.397742,8.545594" in text and "28.201110,112.938510" in text
    assert "--max-home-offset 50 m" in text and "home" in text


def test_vehicle_position_is_checked_too_and_the_tolerance_holds() -> None:
    planned = GeoPoint(*ZURICH, 488.0)
    north_40m, north_60m = ZURICH[0] + 40 / 111_200, ZURICH[0] + 60 / 111_200
    check_vehicle_home(planned, _home(*ZURICH), _pos(north_40m, ZURICH[1]), 50.0)
    with pytest.raises(FlightError, match="the vehicle's position .* is 60 m from"):
        check_vehicle_home(planned, _home(*ZURICH), _pos(north_60m, ZURICH[1]), 50.0)
    check_vehicle_home(planned, _home(*ZURICH), _pos(north_60m, ZURICH[1]), 100.0)
    check_vehicle_home(planned, _home(*CHANGSHA), None, math.inf)  # the check switched off


def test_items_far_from_home_are_refused() -> None:
    mission = sample_mission("ardupilot")
    check_item_range(mission, 10_000.0)
    far = farthest_item(mission)
    assert far is not None and 50 < far.distance_m < 200  # the sample spans ~110 m
    moved = list(mission.items)
    k = next(i for i, it in enumerate(moved) if it.seq > 0 and (it.x or it.y))
    moved[k] = replace(moved[k], x=int(CHANGSHA[0] * 1e7), y=int(CHANGSHA[1] * 1e7))
    bad = replace(mission, items=tuple(moved))
    with pytest.raises(MissionError, match=f"mission item {moved[k].seq} .* at 28.201110,112.938510 is "
                                           r"\d+ m from the planned home 47.397742,8.545594"):
        check_item_range(bad, 10_000.0)
    with pytest.raises(MissionError, match="--max-item-range 100 m"):
        check_item_range(mission, 100.0)


def test_fake_vehicle_elsewhere_is_never_armed() -> None:
    from fake_vehicle import VehicleConfig, fake_vehicle
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    mission = read_mission_dir(SINGLE)  # planned at Changsha; the fake boots at Zurich
    with fake_vehicle(VehicleConfig()) as vehicle, connect(vehicle.url) as link:
        flight = MissionFlight(link, mission, FlightOptions(ready_timeout=10), lambda _: None)
        with pytest.raises(FlightError, match=r"not arming: the vehicle's home 47.397742,8.545594 is 874\d{4} m from"):
            flight.wait_ready()
    assert mavlink.MAV_CMD_COMPONENT_ARM_DISARM not in vehicle.commands


def test_cli_fly_refuses_a_vehicle_elsewhere_in_one_line(tmp_path: Path, capsys) -> None:
    from fake_vehicle import VehicleConfig, fake_vehicle

    from gcs_planner.cli import main

    with fake_vehicle(VehicleConfig()) as vehicle, pytest.raises(SystemExit) as code:
        main(["fly", str(SINGLE), "--connect", vehicle.url, "-o", str(tmp_path / "out"), "--no-report"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code.value.code == 6
    assert len(err) == 1 and err[0].startswith("error: not arming: the vehicle's home 47.397742,8.545594"), err
    assert "planned home 28.201136,112.938528" in err[0]  # missions/single-tower/mission.plan


def test_cli_fly_refuses_a_far_item_before_connecting(tmp_path: Path, capsys) -> None:
    from gcs_planner.cli import main

    with pytest.raises(SystemExit) as code:  # port 9 (discard): nothing is ever contacted
        main(["fly", str(SINGLE), "--connect", "udpout:127.0.0.1:9", "--max-item-range", "20",
              "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code.value.code == 4 and len(err) == 1 and "--max-item-range 20 m" in err[0], err


def test_sim_home_from_a_mission_folder_and_said_in_the_ready_line() -> None:
    from gcs_planner.cli.sim import DEFAULT_SIM_HOME, resolve_home
    from gcs_planner.sim.runner import RunnerConfig, SimRunner

    home = resolve_home(str(SINGLE))
    assert home == read_mission_dir(SINGLE).home
    site_home = resolve_home(str(REPO / "configs" / "sites" / "single-tower.yaml"))
    assert distance_m(site_home.lat, site_home.lon, home.lat, home.lon) < 50.0  # the planner nudges home
    assert resolve_home(None) == DEFAULT_SIM_HOME
    assert resolve_home("1.5,2.5,3") == GeoPoint(1.5, 2.5, 3.0)
    runner = SimRunner(RunnerConfig(listen="udp:127.0.0.1:0", home=home))
    try:
        assert f"home {home.lat:.7f},{home.lon:.7f}," in runner.ready_line()
    finally:
        runner.endpoint.close()

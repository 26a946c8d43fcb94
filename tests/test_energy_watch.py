"""In the air: the energy used against the plan's, said early; the battery failsafe before arming;
the wind in the energy estimate.

The replayed flight is tests/data/flights/sitl-single-tower.tlog (the real ArduCopter SITL
flying missions/single-tower as it was planned then, kept beside it as
sitl-single-tower.plan); a plan priced at 1/1.2 of the vehicle's powers stands for
a vehicle that draws 20 % more than planned.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from gcs_planner.autopilot import Autopilot
from gcs_planner.app.calibrate import calibrate, profile_document
from gcs_planner.config import BatterySpec, UavSpec, WindSpec
from gcs_planner.config.profile import apply_profile
from gcs_planner.link import preflight
from gcs_planner.link.energy_watch import EnergyWatch
from gcs_planner.link.remaining import Progress
from gcs_planner.mission.energy_plan import EnergyPlan
from gcs_planner.mission.formats import read_mission_dir
from gcs_planner.mission.sortie_energy import energy_plan, mission_cost
from gcs_planner.mission.wind import airspeed

REPO = Path(__file__).resolve().parents[1]
TLOG = REPO / "tests" / "data" / "flights" / "sitl-single-tower.tlog"
#: the mission that flight flew (missions/single-tower as it was then: the shipped log
#: must be replayed against its own mission, not a later plan of the site)
MISSION = REPO / "tests" / "data" / "flights" / "sitl-single-tower.plan"


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory) -> UavSpec:
    import yaml

    path = tmp_path_factory.mktemp("v") / "vehicle.yaml"
    path.write_text(yaml.safe_dump(profile_document(calibrate([TLOG]))))
    return apply_profile(UavSpec(), path)


def _replay(plan: EnergyPlan) -> tuple[EnergyWatch, list[tuple[float, str]]]:
    """Feed the recorded flight to a watch, armed to disarm; its events with their times."""
    from pymavlink import mavutil

    said: list[tuple[float, str]] = []
    watch = EnergyWatch(plan, plan.reserve, lambda line: said.append((watch.elapsed_s, line)))
    log = mavutil.mavlink_connection(str(TLOG))
    armed = False
    while (m := log.recv_match(type=["HEARTBEAT", "SYS_STATUS", "GLOBAL_POSITION_INT", "MISSION_CURRENT"])) is not None:
        if m.get_type() == "HEARTBEAT":
            if m.get_srcComponent() == 1 and m.type != 6:
                was, armed = armed, bool(m.base_mode & 128)
                if was and not armed:
                    break
            continue
        if armed:
            watch.on_message(m)
    return watch, said


def _scaled(uav: UavSpec, factor: float) -> UavSpec:
    b = uav.battery
    return replace(uav, battery=replace(
        b, hover_power_w=b.hover_power_w * factor, cruise_power_w=b.cruise_power_w * factor,
        descent_power_w=b.descent_power_w * factor, landing_power_w=b.landing_power_w * factor,
        climb_wh_per_m=b.climb_wh_per_m * factor, power_curve=tuple((v, w * factor) for v, w in b.power_curve)))


def test_a_vehicle_drawing_as_planned_is_not_warned_about(calibrated):
    plan = energy_plan(read_mission_dir(MISSION), calibrated)
    watch, said = _replay(plan)
    assert said == []
    assert watch.used_wh == pytest.approx(plan.need_wh, rel=0.03)  # the plan priced that flight
    assert abs(watch.power_ratio() - 1) < 0.03


def test_a_vehicle_drawing_20_percent_more_is_reported_in_the_first_minute(calibrated):
    plan = energy_plan(read_mission_dir(MISSION), _scaled(calibrated, 1 / 1.2))
    watch, said = _replay(plan)
    assert said, "no warning"
    at, line = said[0]
    assert at <= 60.0, said[0]
    assert line.startswith("ENERGY: drawing ") and "more than planned" in line
    pct = int(line.split("drawing ")[1].split(" %")[0])
    assert 12 <= pct <= 30, line  # by how much: about 20 %
    assert "lands with" in line and "reserve" in line  # what it means at landing
    assert watch.power_ratio() == pytest.approx(1.2, abs=0.03)
    # the progress line carries it too
    assert "draw +" in watch.status() and "lands with ~" in watch.status()


def test_the_landing_projection_says_when_the_reserve_would_be_crossed(calibrated):
    plan = energy_plan(read_mission_dir(MISSION), _scaled(calibrated, 1 / 1.2))
    small = replace(plan, pack_wh=plan.need_wh * 1.45)  # fits on paper with 25 % (need 69 %)...
    _, said = _replay(small)
    assert "BELOW the 25 % reserve" in said[0][1]  # ...but not at 20 % more: say so, early


def test_the_progress_line_shows_the_energy(calibrated):
    mission = read_mission_dir(MISSION)
    plan = energy_plan(mission, calibrated)
    watch, _ = _replay(plan)
    progress = Progress(mission, None, watch)

    class Pos:
        lat, lon, relative_alt = int(mission.home.lat * 1e7), int(mission.home.lon * 1e7), 20000

    line = progress.line(5, Pos(), 100.0)
    assert "energy " in line and "Wh (plan " in line and "battery above the reserve for ~" in line


@pytest.mark.parametrize("values, words", [
    ({"BATT_CAPACITY": 17620, "BATT_LOW_MAH": 0, "BATT_CRT_MAH": 0, "BATT_FS_LOW_ACT": 0, "BATT_FS_CRT_ACT": 0,
      "BATT_LOW_VOLT": 10.5}, "WARNING: battery failsafe: nothing acts before the planned reserve of 4405 mAh"),
    ({"BATT_CAPACITY": 17620, "BATT_LOW_MAH": 2000, "BATT_CRT_MAH": 0, "BATT_FS_LOW_ACT": 2,
      "BATT_FS_CRT_ACT": 0}, "WARNING: battery failsafe: the low failsafe acts (RTL) only at BATT_LOW_MAH 2000"),
    ({"BATT_CAPACITY": 17620, "BATT_LOW_MAH": 4500, "BATT_CRT_MAH": 2000, "BATT_FS_LOW_ACT": 2,
      "BATT_FS_CRT_ACT": 1}, "battery failsafe: BATT_LOW_MAH 4500 mAh (RTL) acts before the planned reserve"),
    ({"BATT_CAPACITY": 17620, "BATT_LOW_MAH": 4500, "BATT_FS_LOW_ACT": 0}, "WARNING: battery failsafe: nothing"),
    ({}, "WARNING: battery failsafe: the vehicle did not say"),
])
def test_the_ardupilot_battery_failsafe_against_the_reserve(values, words):
    lines = preflight.battery_failsafe_lines(preflight.BatteryFailsafe(Autopilot.ARDUPILOT, values), 0.25)
    assert len(lines) == 1 and lines[0].startswith(words), lines


@pytest.mark.parametrize("values, words", [
    ({"COM_LOW_BAT_ACT": 3, "BAT_CRIT_THR": 0.07, "BAT_EMERGEN_THR": 0.05},
     "WARNING: battery failsafe: COM_LOW_BAT_ACT 3 (return) acts only at BAT_CRIT_THR 7 % left"),
    ({"COM_LOW_BAT_ACT": 1, "BAT_CRIT_THR": 0.3}, "battery failsafe: COM_LOW_BAT_ACT 1 (return) at BAT_CRIT_THR 30 %"),
    ({"COM_LOW_BAT_ACT": 0}, "WARNING: battery failsafe: COM_LOW_BAT_ACT 0 (warn only): nothing acts"),
])
def test_the_px4_battery_failsafe_against_the_reserve(values, words):
    lines = preflight.battery_failsafe_lines(preflight.BatteryFailsafe(Autopilot.PX4, values), 0.25)
    assert lines[0].startswith(words), lines


def test_a_head_wind_costs_more_than_a_tail_wind_and_the_time_is_unchanged():
    east, west = (1.0, 0.0), (-1.0, 0.0)
    wind = WindSpec(6.0, 90.0)  # from the east: the air moves west
    assert airspeed(5.0, east, wind) == pytest.approx(11.0)  # flying into it
    assert airspeed(5.0, west, wind) == pytest.approx(1.0)
    assert airspeed(0.0, None, wind) == pytest.approx(6.0)  # hovering in it
    mission = read_mission_dir(MISSION)
    # a curve rising with speed (drag): the wind makes hovering and head-wind legs dearer
    uav = UavSpec(battery=BatterySpec(hover_power_w=350.0, cruise_power_w=360.0, cruise_speed_ms=5.0))
    calm, windy = mission_cost(mission, uav), mission_cost(mission, uav, wind=wind)
    assert windy.time_s == calm.time_s  # WPNav holds the ground speed
    assert windy.energy_wh > calm.energy_wh
    # hovering in 6 m/s: beyond the curve's last point it rises as c v^2, c = 10 W / 25 m2/s2
    assert windy.phase_wh("hover") / calm.phase_wh("hover") == pytest.approx((360 + 0.4 * (36 - 25)) / 350)

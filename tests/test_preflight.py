"""Before arming: the battery against the reserve, and what the vehicle does on a lost link."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from fake_vehicle import VehicleConfig, fake_vehicle
from preflight_waits import FAKE

from gcs_planner.errors import FlightError
from gcs_planner.link import preflight
from gcs_planner.link.connection import connect
from gcs_planner.link.flight import FlightOptions, MissionFlight
from gcs_planner.mission.samples import sample_mission

REPO = Path(__file__).resolve().parents[1]


def test_a_vehicle_at_0_percent_is_never_armed():
    lines: list[str] = []
    with fake_vehicle(VehicleConfig(battery_pct=0)) as vehicle, connect(vehicle.url) as link:
        flight = MissionFlight(link, sample_mission("ardupilot"), FlightOptions(ready_timeout=10, preflight=FAKE),
                               lines.append)
        with pytest.raises(FlightError, match="battery at 0 %, below the 25 % reserve: not arming"):
            flight.wait_ready()
    assert "armed" not in lines and vehicle.arm_refused == 0


def test_a_charged_vehicle_arms_and_the_battery_is_shown():
    lines: list[str] = []
    with fake_vehicle(VehicleConfig(battery_pct=87)) as vehicle, connect(vehicle.url) as link:
        MissionFlight(link, sample_mission("ardupilot"), FlightOptions(ready_timeout=10, preflight=FAKE),
                      lines.append).wait_ready()
    # the fake gives no BATT_CAPACITY: the pack is the plan's (the defaults': 222 Wh)
    line = next(x for x in lines if x.startswith("battery:"))
    assert "the vehicle has 193.1 Wh (87 % of the planned pack 222.0 Wh (the vehicle gives no capacity))" in line
    assert "55.5 Wh reserve (25 %)" in line and "fits" in line and lines[-1] == "armed"
    assert any(line.startswith("FS_GCS_ENABLE") for line in lines)


def test_the_reserve_is_an_option():
    # one unit: a fraction of the pack (the command line's percent is converted at its edge)
    assert preflight.check_battery(25, 0.20).startswith("battery 25 %")
    with pytest.raises(FlightError, match="below the 30 % reserve"):
        preflight.check_battery(29, 0.30)
    assert "no remaining charge" in preflight.check_battery(None, 0.30)  # -1: unknown, said so


def test_the_mission_energy_and_the_reserve_against_the_pack_by_hand():
    from gcs_planner.mission.energy_plan import EnergyPlan

    need = EnergyPlan(pack_wh=222.0, reserve=0.25, need_wh=15.0, time_s=150.0, hover_w=550.0, cruise_w=520.0)
    # SITL's stock pack: 3300 mAh x 12.6 V = 41.58 Wh; reserve 30 % = 12.47 Wh
    full = preflight.BatteryReading(100, 12.6, 3300.0)
    line = preflight.check_battery_energy(full, need, 0.30)
    assert "15.0 Wh (150 s at 550 W hover / 520 W cruise) + 12.5 Wh reserve (30 %) = 27.5 Wh" in line
    assert "the vehicle has 41.6 Wh (100 % of 3300 mAh x 12.60 V = 41.6 Wh)" in line
    assert line.endswith("fits, 14.1 Wh to spare")
    # at 60 %: 24.9 Wh left < 27.5 Wh: refused with both numbers, although 60 % > 30 %
    with pytest.raises(FlightError, match=r"battery too low: the mission needs 15.0 Wh .* = 27.5 Wh;"
                                          r" the vehicle has 24.9 Wh \(60 % of 3300 mAh.*not arming"):
        preflight.check_battery_energy(preflight.BatteryReading(60, 12.6, 3300.0), need, 0.30)
    # a charged 6S 10 Ah pack reads 252 Wh at 25.2 V; its nominal 222 Wh is what counts
    line = preflight.check_battery_energy(preflight.BatteryReading(100, 25.2, 10000.0), need, 0.25)
    assert "the vehicle has 222.0 Wh (100 % of the planned pack 222.0 Wh; the vehicle's " \
           "10000 mAh x 25.20 V = 252.0 Wh at its present voltage is more)" in line
    # no capacity or no voltage from the vehicle: the planned pack stands in
    assert "80 % of the planned pack 222.0 Wh (the vehicle gives no voltage)" in \
        preflight.check_battery_energy(preflight.BatteryReading(80, None, 3300.0), need, 0.30)
    assert "no remaining charge" in preflight.check_battery_energy(
        preflight.BatteryReading(None, 12.6, None), need, 0.30)


def test_the_mission_energy_is_the_flight_time_model_s():
    from gcs_planner.mission.flight_time import estimate
    from gcs_planner.mission.sortie_energy import default_energy_plan

    mission = sample_mission("ardupilot")
    need = default_energy_plan(mission)
    assert need.time_s == pytest.approx(estimate(mission).total_s)
    assert 520 * need.time_s / 3600 < need.need_wh < 550 * need.time_s / 3600 + 0.027 * estimate(mission).climb_m + 1e-9


def _sim_flight(capacity_mah: float | None):
    """wait_ready on the built-in vehicle (optionally after PARAM_SET BATT_CAPACITY)."""
    from sim_helpers import start_sim

    from gcs_planner.link.params import ParamClient

    lines: list[str] = []
    mission = sample_mission("ardupilot")
    with start_sim(personality="ardupilot", speedup=20, home=mission.home) as sim, connect(sim.url) as link:
        if capacity_mah is not None:
            assert ParamClient(link).set("BATT_CAPACITY", capacity_mah).value == capacity_mah
        flight = MissionFlight(link, mission, FlightOptions(ready_timeout=60), lines.append)
        try:
            flight.wait_ready()
        except FlightError as exc:
            return lines, exc
    return lines, None


def test_the_built_in_vehicle_reports_its_pack_and_a_small_one_is_refused():
    lines, err = _sim_flight(None)
    assert err is None and lines[-1] == "armed"
    line = next(x for x in lines if x.startswith("battery:"))
    # 6S 10 Ah at 25.2 V full (less the 0.5 A avionics through 0.02 ohm) = 252 Wh, more than
    # the 222 Wh nominal pack (3.7 V a cell) the mission was sized with: that bounds it
    assert re.search(r"\b(100|99) % of the planned pack 222.0 Wh; the vehicle's 10000 mAh x "
                     r"25\.[12]\d V = 25[12]\.\d Wh at its present voltage is more", line), line
    assert "fits" in line
    lines, err = _sim_flight(1000.0)  # 25.2 Wh: less than the mission and its reserve
    assert err is not None and "armed" not in lines
    assert "battery too low" in str(err) and re.search(r"% of 1000 mAh x 25\.[12]\d V = 25\.[12] Wh", str(err)), err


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


def test_the_real_firmware_refuses_a_mission_its_battery_cannot_fly(arducopter, tmp_path):
    """SITL with a 500 mAh pack (small-battery.parm): 6.3 Wh, not arming; the fixture's
    default pack (uav-battery.parm, 17620 mAh) flies the same mission's check."""
    from pathlib import Path

    from gcs_planner.link.connection import LinkOptions
    from gcs_planner.link.transfer.client import MissionClient
    from gcs_planner.link.transport import upload_mission

    small = Path(__file__).parent / "data" / "sitl" / "small-battery.parm"
    mission = sample_mission("ardupilot")
    home = (mission.home.lat, mission.home.lon, mission.home.alt)
    for params, fits in ((["camera.parm", small], False), (["camera.parm"], True)):
        vehicle = arducopter(home=home, speedup=5, params=params)
        lines: list[str] = []
        with connect(vehicle.url, LinkOptions(heartbeat_timeout=30.0)) as link:
            upload_mission(MissionClient(link), mission, lambda _l: None)
            flight = MissionFlight(link, mission, FlightOptions(ready_timeout=180), lines.append)
            if fits:
                flight.wait_ready()
                line = next(x for x in lines if x.startswith("battery:"))
                print("real ArduCopter SITL:", line)
                assert "of 17620 mAh x 12.6" in line and "fits" in line and lines[-1] == "armed"
                assert flight.cmd.arm(False).accepted  # disarm: the check is all we wanted
            else:
                with pytest.raises(FlightError) as info:
                    flight.wait_ready()
                print("real ArduCopter SITL:", info.value)
                assert "battery too low" in str(info.value) and "of 500 mAh x " in str(info.value)
                assert "armed" not in lines


def test_fly_a_site_checks_with_its_own_uav_battery(tmp_path):
    """The site's uav.battery powers size the check: a 20 kW hover cannot fly on the
    built-in vehicle's 252 Wh, and fly says so before arming."""
    import yaml
    from click.testing import CliRunner

    from gcs_planner.cli import cli

    data = yaml.safe_load((REPO / "configs" / "sites" / "single-tower.yaml").read_text())
    data.setdefault("uav", {})["battery"] = {"hover_power_w": 20000.0, "cruise_power_w": 20000.0}
    site = tmp_path / "site.yaml"
    site.write_text(yaml.safe_dump(data))
    result = CliRunner().invoke(cli, ["fly", str(site), "--sim", "--speedup", "30", "-o", str(tmp_path / "f"),
                                      "--no-report"])
    assert isinstance(result.exception, FlightError), result.output  # main() prints it as one line
    said = str(result.exception)
    assert "battery too low" in said and "20000 W hover" in said and re.search(r"10000 mAh x 25\.[12]\d V", said)
    assert "\narmed" not in result.output


def test_the_built_in_px4_vehicle_gives_bat1_capacity():
    from sim_helpers import start_sim

    mission = sample_mission("px4")
    with start_sim(personality="px4", speedup=20, home=mission.home) as sim, connect(sim.url) as link:
        link.wait_heartbeat(10.0)
        reading = preflight.read_battery(link, wait_s=10.0, param_timeout=3.0)
    assert reading.capacity_mah == 10000.0 and reading.remaining_pct == 100
    assert reading.voltage_v is not None and 25.0 < reading.voltage_v <= 25.2


def test_fly_a_mission_folder_checks_with_the_energy_it_was_planned_with(tmp_path):
    """plan records the mission's energy in summary.json; `fly FOLDER` checks with those
    numbers (it used the default powers whatever the site said)."""
    import json
    import shutil

    from click.testing import CliRunner

    from gcs_planner.cli import cli

    folder = tmp_path / "mission"
    shutil.copytree(REPO / "missions" / "single-tower", folder)
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["energy"]["hover_w"] == 550.0  # plan wrote the site's (default) powers' energy
    summary["energy"].update(need_wh=3000.0, hover_w=20000.0, cruise_w=20000.0)
    (folder / "summary.json").write_text(json.dumps(summary))
    result = CliRunner().invoke(cli, ["fly", str(folder), "--sim", "--speedup", "30", "-o",
                                      str(tmp_path / "f"), "--no-report"])
    assert isinstance(result.exception, FlightError), result.output
    said = str(result.exception)
    assert "battery too low: the mission needs 3000.0 Wh" in said and "20000 W hover" in said
    assert "\narmed" not in result.output


def test_a_mission_folders_recorded_battery_is_checked(tmp_path):
    """A folder planned before summary.json recorded the energy: its uav_battery powers make it."""
    import json

    from gcs_planner.app.energy_record import recorded_battery, recorded_energy
    from gcs_planner.config import BatterySpec
    from gcs_planner.errors import MissionError

    mission = sample_mission("ardupilot")
    (tmp_path / "summary.json").write_text(json.dumps({"site": "x"}))
    assert recorded_energy(tmp_path, mission) is None  # planned before it was recorded: defaults
    assert recorded_energy(tmp_path / "mission.plan", mission) is None
    (tmp_path / "summary.json").write_text(json.dumps({"uav_battery": {"energy_wh": 500, "reserve": 0.3}}))
    plan = recorded_energy(tmp_path, mission)
    assert plan is not None and plan.pack_wh == 500.0 and plan.reserve == 0.3
    assert recorded_battery({"energy_wh": 500, "reserve": 0.3}, tmp_path) == BatterySpec(energy_wh=500.0, reserve=0.3)
    for bad in ({"energy_wh": "lots"}, {"energy_wh": -1}, {"volts": 22.2}, [1, 2]):
        (tmp_path / "summary.json").write_text(json.dumps({"uav_battery": bad}))
        with pytest.raises(MissionError, match=r"summary.json: uav_battery: expected numbers >= 0"):
            recorded_energy(tmp_path, mission)


def test_a_hand_edited_battery_outside_the_sites_rules_is_refused(tmp_path):
    """reserve 5 (500 %) or an empty pack were taken as they were: 'battery at 100 %, below
    the 500 % reserve' after the sim had started; refused like the site's uav.battery."""
    from gcs_planner.app.energy_record import recorded_energy
    from gcs_planner.errors import MissionError

    mission = sample_mission("ardupilot")
    for text, key in (('{"reserve": 5}', "reserve"), ('{"reserve": 1}', "reserve"),
                      ('{"energy_wh": 0}', "energy_wh"), ('{"hover_power_w": Infinity}', "hover_power_w"),
                      ('{"energy_wh": 1e9}', "energy_wh")):
        (tmp_path / "summary.json").write_text(f'{{"uav_battery": {text}}}')
        # Infinity is not JSON: the input guard refuses it before the battery's rules (issue 25)
        expected = "Infinity is not JSON" if "Infinity" in text else rf"uav_battery.{key}: got .*, expected a value in"
        with pytest.raises(MissionError, match=rf"summary.json: .*{expected}"):
            recorded_energy(tmp_path, mission)
    (tmp_path / "summary.json").write_text('{"uav_battery": {"reserve": 0, "climb_wh_per_m": 0}}')
    assert recorded_energy(tmp_path, mission).reserve == 0.0  # the rules' own edges still pass


def test_a_recorded_energy_plan_is_read_back_and_checked(tmp_path):
    """plan records the energy once (summary.json energy); fly reads those numbers back."""
    import json

    from gcs_planner.app.energy_record import recorded_energy
    from gcs_planner.errors import MissionError
    from gcs_planner.mission.sortie_energy import default_energy_plan

    mission = sample_mission("ardupilot")
    plan = default_energy_plan(mission)
    (tmp_path / "summary.json").write_text(json.dumps({"energy": plan.to_json()}))
    back = recorded_energy(tmp_path, mission)
    assert back.need_wh == pytest.approx(plan.need_wh, abs=1e-3) and back.reserve == 0.25
    assert back.planned_wh(10 ** 6) == pytest.approx(plan.need_wh, abs=1e-3)
    for key, value, words in (("reserve", 25, "expected a fraction"), ("pack_wh", 0, "expected > 0"),
                              ("need_wh", "x", "expected a finite number"), ("wind", {"speed": "x"}, "expected"),
                              ("hover_w", None, "expected a number")):
        (tmp_path / "summary.json").write_text(json.dumps({"energy": {**plan.to_json(), key: value}}))
        with pytest.raises(MissionError, match=rf"summary.json: energy.{key}: got .*{words}"):
            recorded_energy(tmp_path, mission)


def test_a_sortie_sized_to_its_reserve_is_not_refused_by_a_larger_default():
    """Sorties are sized to leave uav.battery.reserve (25 %); fly's reserve defaults to the
    same, so a sortie that uses 74 % of its pack arms (a fixed 30 % refused it)."""
    from dataclasses import replace

    from gcs_planner.mission.sortie_energy import default_energy_plan

    mission = sample_mission("ardupilot")
    plan = default_energy_plan(mission)
    plan = replace(plan, pack_wh=plan.need_wh / 0.74)  # the sortie uses 74 %: fits a 25 % reserve
    for reserve, arms in ((None, True), (0.30, False)):
        lines: list[str] = []
        with fake_vehicle(VehicleConfig(battery_pct=100)) as vehicle, connect(vehicle.url) as link:
            flight = MissionFlight(link, mission, FlightOptions(ready_timeout=10, preflight=FAKE, energy=plan,
                                                                battery_reserve=reserve), lines.append)
            if arms:
                flight.wait_ready()
                assert lines[-1] == "armed" and any("reserve (25 %)" in x for x in lines), lines
            else:
                with pytest.raises(FlightError, match=r"battery too low: .*reserve \(30 %\)"):
                    flight.wait_ready()

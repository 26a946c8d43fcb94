"""calibrate: a vehicle profile from its own logs, and how plan / a site use it.

The shipped logs (tests/data/flights/sitl-single-tower.tlog and .BIN, cut by
tools/cut_flight_log.py from one flight of configs/sites/single-tower.yaml on the real
ArduCopter 4.7 SITL) carry SITL's quad: about 354 W hovering whatever uav.battery says.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner
from small_site import small_site

from gcs_planner.app.calibrate import calibrate, profile_document
from gcs_planner.cli import cli
from gcs_planner.config import load_site
from gcs_planner.config.profile import apply_profile, parse_wind, read_profile
from gcs_planner.errors import ConfigError
from gcs_planner.link.battery_log import read_battery_log

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data" / "flights"
TLOG = DATA / "sitl-single-tower.tlog"
BIN = DATA / "sitl-single-tower.BIN"
SITE = REPO / "configs" / "sites" / "single-tower.yaml"


@pytest.fixture(scope="module")
def profile_file(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("profile") / "vehicle.yaml"
    result = CliRunner().invoke(cli, ["calibrate", str(TLOG), "-o", str(out)])
    assert result.exit_code == 0, result.output
    return out


def test_both_log_kinds_give_the_same_flight():
    tlog, binary = read_battery_log(TLOG), read_battery_log(BIN)
    spans = [log.armed_span() for log in (tlog, binary)]
    # the same 607 s armed and ~59.4 Wh, counted from SYS_STATUS (1 Hz) and from BAT records
    seconds = [log.t[b] - log.t[a] for log, (a, b) in zip((tlog, binary), spans)]
    energy = [log.energy_wh(a, b) for log, (a, b) in zip((tlog, binary), spans)]
    assert seconds[0] == pytest.approx(seconds[1], abs=1.5) and 600 < seconds[0] < 615
    assert energy[0] == pytest.approx(energy[1], rel=0.01) and 55 < energy[0] < 65
    assert tlog.params["WPNAV_SPEED"] == binary.params["WPNAV_SPEED"] == 1000.0


def test_the_fit_finds_the_sitl_quads_powers_not_the_defaults():
    cal = calibrate([TLOG])
    ph = cal.fit.phases
    # SITL's quad: ~354 W hovering, about the same cruising, more climbing, less descending
    assert 350 < ph["hover"].watts < 358 and ph["hover"].samples > 150
    assert abs(ph["cruise"].watts - ph["hover"].watts) < 5
    assert ph["climb"].watts > ph["hover"].watts > ph["descent"].watts
    assert cal.fit.climb_wh_per_m > 0
    # re-pricing the same samples at the fitted powers gives the energy back (in-sample only)
    assert cal.fit.check_wh == pytest.approx(cal.fit.measured_wh, rel=0.01)
    doc = profile_document(cal)
    assert doc["battery"]["energy_wh"] == pytest.approx(222.0, abs=0.5)  # 17620 mAh x 12.6 V
    assert doc["vehicle_params"]["WPNAV_SPEED"] == 1000.0


def test_many_flights_are_pooled_and_their_spread_reported():
    cal = calibrate([TLOG, BIN])
    assert len(cal.fit.per_flight) == 2
    spread = cal.fit.spread("hover")
    assert spread is not None and spread < 0.01  # the same flight, two logs: <1 % apart
    phases = profile_document(cal)["calibration"]["phases"]
    assert "spread" in phases["hover"]


def test_the_profile_file_reads_back_and_plan_uses_it(profile_file, tmp_path):
    profile = read_profile(profile_file)
    assert 350 < profile.parsed_battery["hover_power_w"] < 358
    out = tmp_path / "plan"
    site = small_site(tmp_path)  # the single tower, one target kind: the profile is the subject
    result = CliRunner().invoke(cli, ["plan", str(site), "--vehicle", str(profile_file), "-o", str(out),
                                      "--no-report", "--no-progress"])
    assert result.exit_code == 0, result.output
    energy = json.loads((out / "summary.json").read_text())["energy"]
    assert energy["source"] == "vehicle profile vehicle.yaml"
    assert 350 < energy["hover_w"] < 358
    # the profile's powers times the plan's seconds (the SITL flight it came from, a 594 s
    # stop-and-shoot plan, used 59.4 Wh, 360 W on average; the defaults said 93 Wh, 1.57x)
    assert energy["need_wh"] == pytest.approx(energy["time_s"] * energy["hover_w"] / 3600.0, rel=0.08)


def test_precedence_command_line_then_site_then_site_profile_then_defaults(profile_file, tmp_path):
    data = yaml.safe_load(SITE.read_text())
    data["uav"] = {"profile": str(profile_file), "battery": {"hover_power_w": 500.0}}
    site_file = tmp_path / "site.yaml"
    site_file.write_text(yaml.safe_dump(data))
    site = load_site(site_file)
    b = site.uav.battery
    assert b.hover_power_w == 500.0  # the site's own key wins over its profile
    assert 350 < b.cruise_power_w < 360 and b.power_curve  # the rest comes from the profile
    assert b.reserve == 0.25  # neither says: the default
    assert dict(site.uav.vehicle_params)["WPNAV_SPEED"] == 1000.0
    assert site.uav.profile == str(profile_file.resolve())
    # the command line's --vehicle wins over the site's own keys
    assert 350 < apply_profile(site.uav, profile_file).battery.hover_power_w < 358


def test_a_profile_path_is_relative_to_the_site_file(profile_file, tmp_path):
    (tmp_path / "v.yaml").write_text(profile_file.read_text())
    data = yaml.safe_load(SITE.read_text())
    data["uav"] = {"profile": "v.yaml"}
    (tmp_path / "site.yaml").write_text(yaml.safe_dump(data))
    assert load_site(tmp_path / "site.yaml").uav.profile == str((tmp_path / "v.yaml").resolve())


@pytest.mark.parametrize("text, key", [
    ("battery: {hover_power_w: -3}\n", "battery.hover_power_w"),
    ("battery: {hovr_power_w: 300}\n", "battery.hovr_power_w"),
    ("battery: {power_curve: [[5, 300], [2, 310]]}\n", "battery.power_curve"),
    ("battery: {power_curve: [[0, 300], [900, 310]]}\n", "battery.power_curve"),
    ("vehicle_params: {wpnav_speed: 500}\n", "vehicle_params.wpnav_speed"),
    ("vehicle_params: {WPNAV_SPEED: .inf}\n", "vehicle_params.WPNAV_SPEED"),
    ("batery: {}\n", "batery"),
])
def test_a_bad_profile_is_one_line_naming_the_file_and_key(tmp_path, text, key):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(ConfigError) as info:
        read_profile(bad)
    assert info.value.file == str(bad) and info.value.key == key, str(info.value)


def test_a_site_naming_a_missing_profile_is_refused(tmp_path):
    data = yaml.safe_load(SITE.read_text())
    data["uav"] = {"profile": "nowhere.yaml"}
    (tmp_path / "site.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"uav.profile: vehicle profile .*nowhere.yaml' not found"):
        load_site(tmp_path / "site.yaml")


def test_calibrate_refuses_what_is_not_a_flight(tmp_path, capsys):
    from gcs_planner.cli import main

    def run(path: Path) -> tuple[int, str]:
        with pytest.raises(SystemExit) as info:
            main(["calibrate", str(path), "-o", str(tmp_path / "v.yaml")])
        return info.value.code, capsys.readouterr().err

    (tmp_path / "x.csv").write_text("a,b\n")
    code, err = run(tmp_path / "x.csv")
    assert code == 2 and "x.csv: unknown log kind '.csv', expected .tlog or .BIN" in err
    (tmp_path / "empty.tlog").write_bytes(b"")
    code, err = run(tmp_path / "empty.tlog")
    assert code == 2 and "0 battery samples" in err
    assert not (tmp_path / "v.yaml").exists()  # nothing half-written


def test_the_wind_option_is_speed_and_the_direction_it_blows_from():
    wind = parse_wind("6,90")
    assert (wind.speed, wind.direction) == (6.0, 90.0)
    assert parse_wind("3, 450").direction == 90.0
    for bad in ("6", "fast,90", "-1,0", "80,0", "nan,0"):
        with pytest.raises(ConfigError, match="--wind: got .* expected SPEED,FROM"):
            parse_wind(bad)


def test_batch_jobs_take_the_command_lines_vehicle_and_wind(profile_file):
    from gcs_planner.batch.spec import BatchJob
    from gcs_planner.batch.worker import job_site

    job = BatchJob(name="x", site=str(SITE), vehicle=read_profile(profile_file), wind=parse_wind("6,90"))
    site = job_site(job)  # on a worker: the profile travels with the job, no shared disk
    assert 350 < site.uav.battery.hover_power_w < 358 and site.wind.speed == 6.0


def test_fly_refuses_vehicle_and_wind_for_a_mission_folder(tmp_path, profile_file):
    result = CliRunner().invoke(cli, ["fly", str(REPO / "missions" / "single-tower"), "--sim",
                                      "--vehicle", str(profile_file), "-o", str(tmp_path / "f")])
    assert result.exit_code == 2 and "re-plan it with plan --vehicle" in result.output

"""Planned energy against the real ArduCopter's battery monitor, held out: the powers are
calibrated on another flight, never on the one they predict.

The profile is fitted (``gcs-planner calibrate``) on tests/data/flights/sitl-single-tower.tlog,
a flight of configs/sites/single-tower.yaml on this SITL; each test plans a one-tower
sortie of configs/sites/line-100.yaml (head photos of T2) with it, flies it on a fresh
SITL and compares the sortie's planned energy (summary.json ``energy.need_wh``) with what
the firmware's battery monitor counted: SYS_STATUS volts x amps over the vehicle's clock,
arm to disarm. The whole line (every sortie of line-220kv.yaml, calm and in wind) is
``tools/energy_sitl.py``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / "tests" / "data" / "flights" / "sitl-single-tower.tlog"
#: draws 20 % more as the firmware counts it: its current sensor's amps per volt x 1.2
#: (17 -> 20.4). SIM_BATT_VOLTAGE does not change the SITL quad's power (354 W at 12.6 V
#: and at 10.5 V: the current rises), nor SIM_ENGINE_FAIL / SIM_ENGINE_MUL (the others
#: make up the thrust); a slung payload (SIM_SLUP_*) changed the phases unevenly
#: (climb +8 %, hover -3 %, cruise -18 %). docs/sorties.md, "In the air".
HEAVY_DRAW = {"BATT_AMP_PERVLT": 20.4}
WIND = {"SIM_WIND_SPD": 6.0, "SIM_WIND_DIR": 90.0, "SIM_WIND_TURB": 1.0}


def _profile(tmp_path: Path) -> Path:
    from click.testing import CliRunner

    from gcs_planner.cli import cli

    out = tmp_path / "vehicle.yaml"
    result = CliRunner().invoke(cli, ["calibrate", str(SHIPPED), "-o", str(out)])
    assert result.exit_code == 0, result.output
    return out


def _sortie(tmp_path: Path, profile: Path, wind: str | None) -> Path:
    """One planned sortie folder (T2's head photos) with the profile (and the wind)."""
    from gcs_planner.app.sortie_output import write_sorties
    from gcs_planner.app.sorties import plan_sorties
    from gcs_planner.config import load_site
    from gcs_planner.config.profile import parse_wind, with_command_line

    data = yaml.safe_load((REPO / "configs" / "sites" / "line-100.yaml").read_text())
    data["inspection"] = {"targets": ["head"], "towers": ["T2"]}
    path = tmp_path / "site.yaml"
    path.write_text(yaml.safe_dump(data))
    site = with_command_line(load_site(path), profile, parse_wind(wind) if wind else None)
    (sortie,) = plan_sorties(site)
    return write_sorties((sortie,), tmp_path / "sorties", report=False) / "sortie-01"


def _fly(arducopter, folder: Path, out: Path, params: dict[str, float]) -> tuple[list[str], list[str]]:
    """Fly a mission folder on a fresh SITL; (the lines fly said, the flight's events)."""
    from gcs_planner.app.fly import FlyRequest, fly
    from gcs_planner.link.transport import LinkSettings
    from gcs_planner.mission.formats import read_mission_dir

    home = read_mission_dir(folder).home
    extra = out.parent / f"{out.name}.parm"
    extra.write_text("".join(f"{k} {v:g}\n" for k, v in params.items()))
    vehicle = arducopter(home=(home.lat, home.lon, home.alt), speedup=10,
                         params=["camera.parm", extra])
    lines: list[str] = []
    result = fly(FlyRequest(target=folder, out_dir=out, settings=LinkSettings(url=vehicle.url), report=False),
                 echo=lines.append)
    return lines, list(result.events)


def _counted(flight: Path) -> tuple[float, float]:
    """(Wh, s) the firmware's battery monitor counted, arm to disarm (tlog SYS_STATUS)."""
    from gcs_planner.link.battery_log import read_battery_log

    log = read_battery_log(flight / "flight.tlog")
    a, b = log.armed_span()
    return log.energy_wh(a, b), float(log.t[b] - log.t[a])


@pytest.mark.sitl_full  # make test-sitl only (README, "Tests")
@pytest.mark.slow
@pytest.mark.timeout(600)  # calibrates, plans and flies one sortie
@pytest.mark.parametrize("wind", [None, "6,90"], ids=["calm", "wind-6"])
def test_energy_calibrated_on_another_flight_predicts_the_firmwares_count(arducopter, tmp_path, wind):
    from gcs_planner.app.calibrate import calibrate

    profile = _profile(tmp_path)
    folder = _sortie(tmp_path, profile, wind)
    energy = json.loads((folder / "summary.json").read_text())["energy"]
    flight = tmp_path / "flight"
    _fly(arducopter, folder, flight, WIND if wind else {})
    used, armed = _counted(flight)
    ratio, time_ratio = energy["need_wh"] / used, energy["time_s"] / armed
    record = {"wind": wind, "predicted_wh": energy["need_wh"], "counted_wh": used, "ratio": ratio,
              "predicted_s": energy["time_s"], "armed_s": armed, "time_ratio": time_ratio}
    print("held-out sortie energy vs SITL:", json.dumps(record))
    assert 0.95 <= ratio <= 1.05, record  # the target: within 5 %
    assert 0.97 < time_ratio < 1.03, record
    # the flight just flown calibrates end to end, and agrees with the shipped one
    again = calibrate([flight])
    shipped = calibrate([SHIPPED])
    assert again.fit.hover_w == pytest.approx(shipped.fit.hover_w, rel=0.02 if wind is None else 0.04)


@pytest.mark.sitl_full  # make test-sitl only (README, "Tests")
@pytest.mark.slow
@pytest.mark.timeout(300)
def test_a_vehicle_drawing_20_percent_more_is_reported_within_the_first_minute(arducopter, tmp_path):
    profile = _profile(tmp_path)
    folder = _sortie(tmp_path, profile, None)
    lines, events = _fly(arducopter, folder, tmp_path / "flight", HEAVY_DRAW)
    # before arming: the stock BATT_FS_LOW_ACT 0 acts on nothing before the 25 % reserve
    assert any(x.startswith("WARNING: battery failsafe: nothing acts before the planned reserve") for x in lines)
    warned = [e for e in events if e.startswith("ENERGY: drawing")]
    assert warned, events
    match = re.match(r"ENERGY: drawing (\d+) % more than planned after (\d+) s", warned[0])
    assert match, warned[0]
    pct, after = int(match.group(1)), int(match.group(2))
    print("real ArduCopter SITL, BATT_AMP_PERVLT x 1.2:", warned[0])
    assert after <= 60 and 12 <= pct <= 30, warned[0]
    used, _ = _counted(tmp_path / "flight")
    energy = json.loads((folder / "summary.json").read_text())["energy"]
    assert used / energy["need_wh"] == pytest.approx(1.2, abs=0.06)

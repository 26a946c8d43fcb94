"""The built-in vehicle answers the parameters `fly` reads by name (FS_GCS_ENABLE, the
WPNav set) and acts on FS_GCS_ENABLE as ArduCopter does (issue 19). Before, `fly --sim`
waited 1 s for FS_GCS_ENABLE and printed "unknown", and the vehicle flew on whatever the
value."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from enum import Enum

import pytest
from blackout import VehicleTimeBlackout, the_cut_outage
from sim_helpers import start_sim

from gcs_planner.link import preflight
from gcs_planner.link.connection import connect
from gcs_planner.link.flight import FlightOptions, FlightOutcome, MissionFlight
from gcs_planner.link.params import ParamClient
from gcs_planner.link.relay import LossyRelay
from gcs_planner.link.remaining import read_nav_params
from gcs_planner.link.transfer.client import MissionClient
from gcs_planner.link.transport import upload_mission
from gcs_planner.mission.flight_time import VEHICLE_PARAMS, WpNavParams
from gcs_planner.mission.samples import sample_mission
from gcs_planner.sim.airframe import ARDUPILOT_DEFAULTS
from gcs_planner.sim.gcs_failsafe import GcsFailsafe


class _Mode(Enum):
    AUTO = 3
    GUIDED = 4
    LOITER = 5
    RTL = 6
    LAND = 9


@dataclass
class _State:
    mode: _Mode = _Mode.AUTO
    armed: bool = True
    landed: bool = False


def _run(enable: int, state: _State, options: int = 16, silence_s: float = 6.0, heard: bool = True):
    """Drive a GcsFailsafe through ``silence_s`` of GCS silence; (texts, modes, disarms)."""
    params = {"FS_GCS_ENABLE": enable, "FS_GCS_TIMEOUT": 5.0, "FS_OPTIONS": options}
    texts: list[str] = []
    modes: list[str] = []
    disarms: list[bool] = []
    fs = GcsFailsafe()
    if heard:
        fs.heard(0.0)
    t = 0.0
    while t <= silence_s:
        fs.check(t, lambda: state, params.__getitem__, lambda _sev, text: texts.append(text),
                 modes.append, lambda: disarms.append(True))
        t += 0.1
    return fs, texts, modes, disarms


@pytest.mark.parametrize("enable,mode,options,text,new_mode", [
    (0, _Mode.AUTO, 16, None, None),  # the default: the vehicle flies on without us
    (1, _Mode.AUTO, 16, "GCS Failsafe", "RTL"),
    (2, _Mode.AUTO, 16, "GCS Failsafe", "RTL"),  # "continue mission" is RTL since 4.0
    (5, _Mode.AUTO, 16, "GCS Failsafe", "LAND"),
    (1, _Mode.AUTO, 2, "GCS Failsafe - Continuing Auto Mode", None),
    (1, _Mode.LOITER, 16, "GCS Failsafe - Continuing Pilot Control", None),
    (1, _Mode.LOITER, 0, "GCS Failsafe", "RTL"),
    (1, _Mode.LAND, 8, "GCS Failsafe - Continuing Landing", None),
    (1, _Mode.LAND, 16, "GCS Failsafe", None),  # RTL from LAND: ArduPilot lands on
    (9, _Mode.GUIDED, 16, "GCS Failsafe", "RTL"),  # an unknown value falls back to RTL
])
def test_the_action_follows_fs_gcs_enable_and_fs_options(enable, mode, options, text, new_mode) -> None:
    fs, texts, modes, disarms = _run(enable, _State(mode=mode), options)
    assert texts == ([text] if text else [])
    assert modes == ([new_mode] if new_mode else [])
    assert not disarms and fs.triggered == (1 if enable else 0)


def test_it_waits_for_the_timeout_and_a_first_heartbeat_and_clears() -> None:
    _, texts, modes, _ = _run(1, _State(), silence_s=4.9)
    assert texts == [] and modes == []  # 4.9 s < FS_GCS_TIMEOUT
    _, texts, _, _ = _run(1, _State(), heard=False)
    assert texts == []  # never heard a GCS: ArduCopter does not start the failsafe
    fs, texts, _, disarms = _run(1, _State(landed=True))
    assert texts == ["GCS Failsafe - Disarming"] and disarms == [True]
    fs.heard(7.0)
    cleared: list[str] = []
    fs.check(7.5, _State, {"FS_GCS_ENABLE": 1, "FS_GCS_TIMEOUT": 5.0, "FS_OPTIONS": 16}.__getitem__,
             lambda _s, text: cleared.append(text), lambda _m: None, lambda: None)
    assert cleared == ["GCS Failsafe Cleared"] and not fs.active


def test_the_sim_answers_what_fly_reads_by_name() -> None:
    with start_sim("ardupilot", speedup=20, in_thread=True) as sim, connect(sim.url) as link:
        value = preflight.read_param(link, "FS_GCS_ENABLE", 1.0)
        timeout = ParamClient(link).read("FS_GCS_TIMEOUT").value
        nav = read_nav_params(link)
    # ArduCopter V4.7's defaults (../shared/sitl); before, no answer: None, "FS_GCS_ENABLE unknown"
    assert value == 0.0 and timeout == 5.0
    # every WPNav name answered, with the sim's own values (the ones it flies with)
    expected = WpNavParams.from_vehicle({n: ARDUPILOT_DEFAULTS[n] for n in VEHICLE_PARAMS})
    assert asdict(nav) == pytest.approx(asdict(expected), rel=1e-6)  # float32 on the wire


def _fly_through_a_blackout(fs_gcs_enable: int, speedup: float = 10.0,  # noqa: ANN202
                            params: tuple[tuple[str, float], ...] = ()):
    mission = sample_mission("ardupilot")
    lines: list[str] = []
    # 30 s of the vehicle's time (> FS_GCS_TIMEOUT, 5 s) however loaded, and 3 s of wall
    # time at least (> the 1.5 s link timeout; 0.5 s saw 0.6 s gaps of a loaded machine).
    # The wall minimum makes the cut ``3 * speedup`` vehicle seconds at least: 30 at 10x
    cut = VehicleTimeBlackout(30.0, min_wall_s=3.0)
    with start_sim("ardupilot", speedup=speedup) as sim, LossyRelay(("127.0.0.1", sim.port), drop_if=cut) as relay:
        def echo(line: str) -> None:
            lines.append(line)
            if line == "mission started":
                cut.start(after_s=10.0)

        with connect(relay.url) as link:
            for name, value in (("FS_GCS_ENABLE", fs_gcs_enable), *params):
                ParamClient(link).set(name, value)
            upload_mission(MissionClient(link), mission, echo)
            flight = MissionFlight(link, mission, FlightOptions(link_timeout=1.5), echo)
            result = flight.fly()
    assert cut.ended.is_set(), "the blackout did not end during the flight"
    return result, lines, flight.texts, cut


def test_fs_gcs_enable_1_makes_the_sim_return_when_it_stops_hearing_us() -> None:
    result, lines, texts, _ = _fly_through_a_blackout(1)
    assert any(e.startswith("FS_GCS_ENABLE=1: on a lost link the vehicle will") for e in result.events), lines
    assert result.outcome is FlightOutcome.FAILSAFE, lines
    assert any("switched to RTL by itself" in e for e in result.events), result.events
    # "GCS Failsafe" went out during the blackout (lost); its end is heard
    assert "GCS Failsafe Cleared" in texts, texts


def test_fs_gcs_enable_0_flies_the_mission_on() -> None:
    # 20x, and the closing RTL landed as a user would shorten it (no 5 s loiter over home,
    # the last 10 m at 1.5 m/s): the whole mission is flown, 133 s of vehicle time -> ~110
    # (15 s of wall at 10x, 8 s here); the cut is 30 to 60 s of it (60 when the vehicle
    # keeps up), from 10 s on. enable_1 stays at 10x with the default landing: at 30x its
    # 90 s cut outlasted the vehicle's RTL and landing ("completed", not "failsafe")
    result, lines, texts, cut = _fly_through_a_blackout(
        0, speedup=20.0, params=(("RTL_LOIT_TIME", 0), ("LAND_SPEED", 150)))
    assert any(e.startswith("FS_GCS_ENABLE=0") for e in result.events), lines
    assert result.outcome is FlightOutcome.COMPLETED, lines
    the_cut_outage(result.outages, cut.wall_s)
    assert not any("GCS Failsafe" in t for t in texts)

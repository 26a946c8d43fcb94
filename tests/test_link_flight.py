"""Flights on the built-in simulated vehicle: signed, through a link that drops; CLI; Ctrl-C; failsafe."""

from __future__ import annotations

import json
import signal
import threading
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner
from blackout import VehicleTimeBlackout, the_cut_outage
from preflight_waits import FAKE_NO_BATTERY, SIM
from sim_helpers import start_sim

from gcs_planner.analysis.tracking import track_report
from gcs_planner.link.action import Commander, mode_name
from gcs_planner.link.connection import LinkOptions, connect
from gcs_planner.link.flight import FlightOptions, FlightOutcome, MissionFlight
from gcs_planner.link.relay import LossyRelay
from gcs_planner.link.telemetry import CsvRecorder, read_track
from gcs_planner.link.transfer.client import MissionClient
from gcs_planner.link.transport import upload_mission
from gcs_planner.mission.formats import write_mission_files
from gcs_planner.mission.samples import sample_mission

KEY = bytes(range(1, 33))


def test_signed_flight_survives_a_link_blackout(tmp_path: Path) -> None:
    mission = sample_mission("ardupilot")
    lines: list[str] = []
    tlog = tmp_path / "flight.tlog"
    # 30 s of the vehicle's time, 10 s of it after the start, and 2 s of wall time at least
    # (> the 1 s link timeout; 0.5 s saw 0.6 s gaps of a loaded machine as outages). At
    # speed-up 20 that is 30-40 s of the vehicle's time (40 s when it keeps up): the
    # first two photos (25 and 35 s after the start) are taken in the dark, the last two
    # (57 and 66 s) after it
    cut = VehicleTimeBlackout(30.0, min_wall_s=2.0)
    with start_sim("ardupilot", speedup=20, signing_key=KEY) as sim, \
            LossyRelay(("127.0.0.1", sim.port), drop_if=cut) as relay:

        def echo(line: str) -> None:
            lines.append(line)
            if line == "mission started":
                cut.start(after_s=10.0)

        with connect(relay.url, LinkOptions(signing_key=KEY, tlog=tlog)) as link:
            upload_mission(MissionClient(link), mission, echo)
            recorder = CsvRecorder(link, tmp_path / "telemetry.csv", mission.home)
            result = MissionFlight(link, mission, FlightOptions(link_timeout=1.0, preflight=SIM), echo).fly()
            recorder.close()
    assert result.outcome is FlightOutcome.COMPLETED, lines
    assert any(e.startswith("link lost") for e in result.events)
    assert any(e.startswith("link regained") for e in result.events)
    # the outage is recorded (for flight.json / track.json), and a lost link never ends the
    # flight by default: the vehicle flies on (FS_GCS_ENABLE=0), we listen until it lands
    assert cut.ended.is_set()
    the_cut_outage(result.outages, cut.wall_s)
    assert FlightOptions().reconnect_timeout is None
    track = read_track(tlog, mission.home)
    gaps = (track.t[1:] - track.t[:-1]).max()
    assert gaps > 25.0  # 10 Hz samples: the 30 s blackout is a hole in the log; everything around it is kept
    report = track_report(mission, track)
    # photo messages sent during the blackout are lost; those received pair up correctly
    assert report.photos_planned == 4 and 1 <= report.photos_taken <= 4
    assert len(report.photo_errors) == report.photos_taken and report.photo_position_error_max_m < 2.0
    assert report.cross_track_max_m < 5.0
    rows = (tmp_path / "telemetry.csv").read_text().splitlines()
    assert rows[0].startswith("time_s,lat,lon") and sum("photo" in r for r in rows) == report.photos_taken


def test_cli_fly_sim_px4_writes_logs_and_track(tmp_path: Path) -> None:
    from gcs_planner.cli import cli

    write_mission_files(sample_mission("px4"), tmp_path / "m")
    out = tmp_path / "out"
    result = CliRunner().invoke(cli, ["fly", str(tmp_path / "m"), "--sim", "--autopilot", "px4",
                                      "--speedup", "60", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "verified by read-back" in result.output and "flight completed" in result.output
    track = json.loads((out / "track.json").read_text())
    assert track["photos_taken"] == track["photos_planned"] == 4
    assert (out / "track.png").stat().st_size > 1000 and (out / "flight.tlog").stat().st_size > 1000
    again = CliRunner().invoke(cli, ["track", str(out / "flight.tlog"), "--plan", str(tmp_path / "m"),
                                     "-o", str(tmp_path / "t2")])
    assert again.exit_code == 0 and json.loads((tmp_path / "t2" / "track.json").read_text()) == track
    # the PX4 personality keeps CAMERA_IMAGE_CAPTURED, one a photo, and sends no
    # CAMERA_FEEDBACK (was test_sim_firmware_messages' own px4 flight of this mission)
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(str(out / "flight.tlog"), dialect="ardupilotmega")
    kinds = []
    while (m := log.recv_match(type=["CAMERA_IMAGE_CAPTURED", "CAMERA_FEEDBACK"])) is not None:
        if m.get_srcSystem() == 1:
            kinds.append(m.get_type())
    log.close()
    assert kinds.count("CAMERA_IMAGE_CAPTURED") == 4 and "CAMERA_FEEDBACK" not in kinds


def _fly_with(tmp_path: Path, during_flight, options: FlightOptions, again_on: str | None = None):  # noqa: ANN001, ANN202
    """Fly the sample mission on the sim; ``during_flight(link)`` 0.5 s after the start
    (and again 0.5 s after a line starting with ``again_on``)."""
    mission = sample_mission("ardupilot")
    with start_sim("ardupilot", speedup=40) as sim, connect(sim.url) as link:
        upload_mission(MissionClient(link), mission, lambda _: None)

        def echo(line: str) -> None:
            if line == "mission started" or (again_on is not None and line.startswith(again_on)):
                threading.Timer(0.5, during_flight, args=(link,)).start()

        result = MissionFlight(link, mission, replace(options, preflight=SIM), echo).fly()
        modes = []
        with link.subscribe(("HEARTBEAT",)) as sub:
            for _ in range(5):
                hb = sub.get(1.0)
                if hb is not None and hb.get_srcSystem() == 1:
                    modes.append(mode_name(link.autopilot, hb.custom_mode))
    return result, modes


def _ctrl_c(link) -> None:  # noqa: ANN001
    # to the main thread, as a terminal's Ctrl-C reaches a foreground program
    signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)


@pytest.fixture
def python_sigint():  # noqa: ANN201
    """SIGINT raising KeyboardInterrupt, as in the CLI. In full runs an earlier test of
    the session sometimes leaves SIGINT at SIG_IGN (seen in the failure message of
    these tests), and the flight then completed uninterrupted."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.mark.usefixtures("python_sigint")
def test_ctrl_c_requests_rtl_and_records_the_return_and_landing(tmp_path: Path) -> None:
    result, modes = _fly_with(tmp_path, _ctrl_c, FlightOptions())
    assert result.outcome is FlightOutcome.INTERRUPTED, (result.events, signal.getsignal(signal.SIGINT))
    assert "interrupted: RTL requested (ACCEPTED)" in result.events and "RTL" in modes
    # recorded until the vehicle was down: it is not left in the air, and the end is said
    assert not result.left_in_air and result.signal == signal.SIGINT, result.events
    assert result.events[-1] == "landed and disarmed: interrupted", result.events
    assert result.coverage is not None and result.coverage.fraction > 0.9, result.coverage


@pytest.mark.usefixtures("python_sigint")
def test_ctrl_c_hold_then_a_second_ctrl_c_says_the_vehicle_is_left_in_the_air(tmp_path: Path) -> None:
    result, modes = _fly_with(tmp_path, _ctrl_c, FlightOptions(on_interrupt="hold"),
                              again_on="interrupted by SIGINT")
    assert result.outcome is FlightOutcome.INTERRUPTED, (result.events, signal.getsignal(signal.SIGINT))
    assert "LOITER" in modes and result.left_in_air, result.events
    left = [e for e in result.events if "LEFT IN THE AIR" in e]
    assert left and "armed in LOITER" in left[0] and "m above home" in left[0], result.events


def test_mode_change_not_ours_is_a_failsafe(tmp_path: Path) -> None:
    result, _ = _fly_with(tmp_path, lambda link: Commander(link).set_mode("LAND"), FlightOptions())
    assert result.outcome is FlightOutcome.FAILSAFE
    assert any("FAILSAFE: the vehicle switched to LAND" in e for e in result.events)


@pytest.mark.parametrize("personality", ["ardupilot"])
def test_wrong_key_against_signing_sim(personality: str) -> None:
    from gcs_planner.errors import LinkError

    with start_sim(personality, speedup=20, signing_key=KEY) as sim:
        with pytest.raises(LinkError, match="does not answer signed traffic"):
            connect(sim.url, LinkOptions(signing_key=bytes(32), heartbeat_timeout=1.5))


def test_arming_is_retried_and_prearm_reasons_shown() -> None:
    from fake_vehicle import VehicleConfig, fake_vehicle

    lines: list[str] = []
    with fake_vehicle(VehicleConfig(arm_refusals=3)) as vehicle, connect(vehicle.url) as link:
        flight = MissionFlight(link, sample_mission("ardupilot"),
                               FlightOptions(ready_timeout=10, preflight=FAKE_NO_BATTERY), lines.append)
        flight.wait_ready()
    assert vehicle.arm_refused == 3 and lines[-1] == "armed"
    assert "vehicle CRITICAL: Arm: Need Position Estimate" in lines  # the firmware's words, by severity
    assert "vehicle CRITICAL: PreArm: Need Position Estimate" in lines


def test_never_ready_reports_the_vehicles_reasons() -> None:
    from fake_vehicle import VehicleConfig, fake_vehicle

    from gcs_planner.errors import FlightError

    with fake_vehicle(VehicleConfig(arm_refusals=1000)) as vehicle, connect(vehicle.url) as link:
        flight = MissionFlight(link, sample_mission("ardupilot"),
                               FlightOptions(ready_timeout=1.5, preflight=FAKE_NO_BATTERY), lambda _: None)
        with pytest.raises(FlightError, match="arming refused \\(FAILED\\) for 1.5 s: .*Arm: Need Position Estimate"):
            flight.wait_ready()

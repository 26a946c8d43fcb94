"""In the air (issue 29), on the built-in vehicle: a bad link, another hand, an interrupt.

- streams are asked for until they arrive; no arming without a position; a flight that
  never sees one ends ``blind``;
- another ground station on the link is named, a busy vehicle is refused an upload
  unless --take-over, and a mission changed under a flight ends it ``taken_over``;
- Ctrl-C / SIGTERM through the real command line: the landing is recorded, exit 130 /
  143, flight.json is strict JSON.
"""

from __future__ import annotations

import json
import signal
import struct
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from preflight_waits import SIM
from sim_helpers import start_sim

from gcs_planner.analysis.coverage import position_coverage
from gcs_planner.analysis.photos import PhotoRecord, reconcile_photos
from gcs_planner.errors import FlightError, LinkError
from gcs_planner.link.action import Commander
from gcs_planner.link.connection import connect
from gcs_planner.link.flight import FlightOptions, FlightOutcome, MissionFlight
from gcs_planner.link.relay import Impairment, LossyRelay, UdpHub
from gcs_planner.link.transfer.client import MissionClient
from gcs_planner.link.transport import LinkSettings, upload_mission
from gcs_planner.mission.formats import write_mission_files
from gcs_planner.mission.numbering import item_title
from gcs_planner.mission.samples import sample_mission

POSITION = 33  #: GLOBAL_POSITION_INT
COMMAND_LONG = 76


def _msgid(data: bytes) -> int:
    """The id of the first message of a datagram (ours hold one each)."""
    return int.from_bytes(data[7:10], "little") if data[:1] == b"\xfd" and len(data) >= 10 else -1


def _interval_request_for(data: bytes, msg_id: int) -> bool:
    """A COMMAND_LONG SET_MESSAGE_INTERVAL (511) asking for ``msg_id`` at some rate."""
    if _msgid(data) != COMMAND_LONG or len(data) < 40:
        return False
    param1, param2 = struct.unpack_from("<ff", data, 10)
    command = struct.unpack_from("<H", data, 38)[0]
    return command == 511 and int(param1) == msg_id and param2 > 0


def test_the_position_stream_is_asked_for_again_until_it_arrives() -> None:
    """As ArduCopter, the vehicle streams no position until asked; the first three
    requests are lost: the flight still sees (nearly) all of itself."""
    mission = sample_mission("ardupilot")
    lost = {"n": 0}

    def drop_if(direction: str, data: bytes) -> bool:
        if direction == "up" and _interval_request_for(data, POSITION) and lost["n"] < 3:
            lost["n"] += 1
            return True
        return False

    with start_sim("ardupilot", speedup=40) as sim, \
            LossyRelay(("127.0.0.1", sim.port), drop_if=drop_if) as relay, connect(relay.url) as link:
        link.send(link.mav.command_long_encode(1, 1, 511, 0, POSITION, -1, 0, 0, 0, 0, 0))  # stop it
        upload_mission(MissionClient(link), mission, lambda _: None)
        flight = MissionFlight(link, mission, FlightOptions(preflight=SIM), lambda _: None)
        result = flight.fly()
    assert lost["n"] == 3  # the wait_ready request and the keeper's first two
    assert result.outcome is FlightOutcome.COMPLETED, result.events
    assert flight.keeper.streams["GLOBAL_POSITION_INT"].asked >= 3  # the keeper asked until it came
    assert result.coverage is not None and result.coverage.fraction > 0.95, result.coverage


def _stop_position(link) -> None:  # noqa: ANN001
    link.send(link.mav.command_long_encode(1, 1, 511, 0, POSITION, -1, 0, 0, 0, 0, 0))


def test_no_arming_without_a_position_and_the_reason_named() -> None:
    """The vehicle streams no position and every request for one is lost (the sim packs
    its messages into shared datagrams, so the requests are what the relay drops)."""
    mission = sample_mission("ardupilot")
    with start_sim("ardupilot", speedup=20) as sim, \
            LossyRelay(("127.0.0.1", sim.port), drop_if=lambda d, data: d == "up" and _interval_request_for(
                data, POSITION)) as relay, connect(relay.url) as link:
        _stop_position(link)
        upload_mission(MissionClient(link), mission, lambda _: None)
        flight = MissionFlight(link, mission, FlightOptions(ready_timeout=3.0), lambda _: None)
        with pytest.raises(FlightError, match=r"GLOBAL_POSITION_INT never arrived \(asked \d+ times\)") as err:
            flight.wait_ready()
        assert "fix_type" not in str(err.value) and "GPS_RAW_INT" not in str(err.value), err.value  # GPS was fine
        assert not flight.state.armed_by_us


def test_a_flight_that_never_sees_its_position_ends_blind_not_completed() -> None:
    mission = sample_mission("ardupilot")
    flying = threading.Event()

    def drop_if(direction: str, data: bytes) -> bool:
        return flying.is_set() and direction == "up" and _interval_request_for(data, POSITION)

    with start_sim("ardupilot", speedup=40) as sim, \
            LossyRelay(("127.0.0.1", sim.port), drop_if=drop_if) as relay, connect(relay.url) as link:
        def echo(line: str) -> None:
            if line == "armed":  # from now on the vehicle sends no position, asked or not
                flying.set()
                _stop_position(link)

        upload_mission(MissionClient(link), mission, lambda _: None)
        result = MissionFlight(link, mission, FlightOptions(preflight=SIM), echo).fly()
    assert result.outcome is FlightOutcome.BLIND, result.events
    assert result.coverage is not None and result.coverage.blind
    assert "NO POSITION DATA" in result.coverage.line()
    assert any(e.startswith("no position from the vehicle for") for e in result.events), result.events


def test_another_ground_station_is_named_refused_a_busy_vehicle_and_its_upload_reported(tmp_path: Path) -> None:
    from gcs_planner.app.upload import upload_folder

    mission = sample_mission("ardupilot")
    write_mission_files(mission, tmp_path / "m")
    lines: list[str] = []
    second: dict = {}
    with start_sim("ardupilot", speedup=20) as sim, \
            UdpHub(vehicle=("127.0.0.1", sim.port)) as hub:
        ours, theirs = hub.add(), hub.add()

        def other_station() -> None:
            said: list[str] = []
            try:
                upload_folder(tmp_path / "m", LinkSettings(theirs.url), said.append)
            except LinkError as exc:
                second["refused"] = str(exc)
            upload_folder(tmp_path / "m", LinkSettings(theirs.url), said.append, take_over=True)
            second["said"] = said
            with connect(theirs.url) as link:  # and brings it home
                second["rtl"] = Commander(link).set_mode("RTL").name

        def echo(line: str) -> None:
            lines.append(line)
            if line == "mission started":
                threading.Timer(0.3, other_station).start()

        with connect(ours.url) as link:
            upload_mission(MissionClient(link), mission, lambda _: None)
            result = MissionFlight(link, mission, FlightOptions(preflight=SIM), echo).fly()
    assert "armed in AUTO" in second["refused"] and "ground station 255/190" in second["refused"], second
    assert any("--take-over" in s for s in second["said"]), second
    assert any("OTHER GCS: another ground station 255/190 is on the link" in e for e in result.events), lines
    assert any("started uploading a mission of 23 items" in e for e in result.events), lines
    assert any(e.startswith("MISSION CHANGED on the vehicle during the flight") for e in result.events), lines
    assert second["rtl"] == "ACCEPTED"
    assert any("TAKEN OVER: the vehicle switched to RTL, asked for by ground station 255/190" in e
               for e in result.events), lines
    assert result.outcome is FlightOutcome.TAKEN_OVER and result.other_stations == ("ground station 255/190",)


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_fly_interrupted_records_the_landing_and_exits_128_plus_the_signal(tmp_path: Path, sig, code) -> None:
    write_mission_files(sample_mission("ardupilot"), tmp_path / "m")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", "from gcs_planner.cli import main; main()", "fly",
                             str(tmp_path / "m"), "--sim", "--speedup", "40", "-o", str(out), "--no-report"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    assert proc.stdout is not None
    for line in proc.stdout:
        lines.append(line.rstrip())
        if line.startswith("item ") and int(line.split()[1]) >= 4:  # mid-mission
            proc.send_signal(sig)
            break
    lines += proc.stdout.read().splitlines()
    assert proc.wait(timeout=120) == code, lines
    flight = json.loads((out / "flight.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    assert flight["outcome"] == "interrupted" and flight["signal"] == sig.name and not flight["left_in_air"]
    assert flight["last_item"] >= 4 and flight["last_item_title"].startswith(f"item {flight['last_item']} of 22")
    assert "landed and disarmed: interrupted" in flight["events"], lines
    assert any("RTL requested (ACCEPTED)" in x for x in lines), lines
    assert lines[-1].startswith(f"error: flight interrupted by {sig.name}") and "down and disarmed" in lines[-1]
    track = json.loads((out / "track.json").read_text())
    assert track["position_coverage"]["fraction"] > 0.95, track["position_coverage"]


# ---------------------------------------------------------------------------- units
def _photo(index: int) -> PhotoRecord:
    return PhotoRecord("CAMERA_FEEDBACK", index, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def test_photos_lost_on_the_link_are_inferred_from_the_vehicle_numbering() -> None:
    got = [_photo(i) for i in (1, 2, 3, 7, 8)]  # 4-6 lost in a blackout
    by_index = reconcile_photos(got, planned=10)
    assert (by_index.confirmed, by_index.inferred, by_index.taken, by_index.missing) == (5, 3, 8, 2)
    assert by_index.inferred_indices == (4, 5, 6) and by_index.counted_by == "image indices"
    # the vehicle's image count before (0) and after (10): the last two were taken too
    by_count = reconcile_photos(got, planned=10, count_before=0, count_after=10)
    assert (by_count.taken, by_count.inferred, by_count.missing) == (10, 5, 0)
    assert "10 of 10 taken (5 confirmed by CAMERA_FEEDBACK, 5 inferred" in by_count.line()
    zero_based = reconcile_photos([_photo(i) for i in (0, 2)], planned=3, count_before=0, count_after=3)
    assert zero_based.inferred_indices == (1,) and zero_based.taken == 3


def test_coverage_counts_the_holes() -> None:
    t = [x / 10 for x in range(0, 1000)] + [x / 10 for x in range(1200, 2000)]  # 100..120 s missing
    cov = position_coverage(t, 0.0, 200.0)
    assert cov.fraction == pytest.approx(0.905, abs=0.01) and len(cov.gaps) == 1
    assert cov.gaps[0].start_s == pytest.approx(99.9) and cov.gaps[0].length_s == pytest.approx(20.1)
    assert "1 gap, longest 20.1 s at 100 s" in cov.line()
    assert position_coverage([], 0.0, 50.0).blind


def test_a_sample_or_two_of_a_long_flight_is_blind_not_coverage() -> None:
    # loaded make test (724814d): one sample slipped out after arming before the stream
    # stopped, and a 134 s flight seen for 1 s was called completed
    few = position_coverage([10.0], 0.0, 134.2)
    assert few.samples == 1 and few.blind
    assert "NO POSITION DATA: 1 position sample covered 0.7 % of the flight in 134 s" in few.line()
    seen = position_coverage([x / 10 for x in range(0, 100)], 0.0, 134.2)  # 10 of 134 s
    assert not seen.blind and "position coverage 8.1 % of 134 s" in seen.line()


def test_items_are_named_as_the_crew_numbers_them() -> None:
    ardupilot, px4 = sample_mission("ardupilot"), sample_mission("px4")
    assert item_title(ardupilot, 1) == "item 1 of 22 (NAV_TAKEOFF)"
    assert item_title(px4, 0) == f"item 1 of {len(px4.items)} (NAV_TAKEOFF)"  # PX4: no home, seq 0 is item 1
    assert item_title(ardupilot, -1) == "no item yet"
    point = ardupilot.photo_points[0]
    assert item_title(ardupilot, point.nav_seq).endswith(f"(NAV_WAYPOINT for {point.label})")


def test_flight_json_is_strict_even_without_a_vehicle_clock() -> None:
    from gcs_planner.app.fly import flight_document
    from gcs_planner.link.flight import FlightResult

    doc = flight_document(FlightResult(FlightOutcome.INTERRUPTED, 1.0, float("nan"), -1, 23, signal=2))
    assert json.loads(json.dumps(doc, allow_nan=False))["vehicle_seconds"] is None
    assert doc["signal"] == "SIGINT"


def test_a_lossy_hub_leg_drops_only_its_own_traffic() -> None:
    hub = UdpHub(seed=3)
    lossy, clean = hub.add(Impairment(drop=0.5)), hub.add()
    passed = sum(lossy.passes() for _ in range(2000))
    assert 800 < passed < 1200 and all(clean.passes() for _ in range(100))
    hub.stop()

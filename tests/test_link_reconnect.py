"""TCP and serial links that close are re-opened (issue 19): a pseudo-terminal pair that is
unplugged and plugged back, a TCP server that closes, resets and comes back, and a whole
flight of the built-in vehicle through a TCP bridge that drops. The real ArduCopter's
version is in tests/test_reliability_sitl.py."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from blackout import the_cut_outage
from preflight_waits import SIM
from sim_helpers import start_sim
from stream_peers import PtyVehicle, TcpUdpBridge, TcpVehicle

from gcs_planner.link.connection import LinkOptions, VehicleLink, connect
from gcs_planner.link.dialect import mavlink
from gcs_planner.link.flight import FlightOptions, FlightOutcome, MissionFlight
from gcs_planner.link.reconnect import Backoff
from gcs_planner.link.transfer.client import MissionClient
from gcs_planner.link.transport import upload_mission
from gcs_planner.mission.samples import sample_mission

FAST = LinkOptions(heartbeat_timeout=10.0, reopen=Backoff(first_s=0.05, max_s=0.2))


def _until(condition: Callable[[], bool], timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"not within {timeout} s: {what}")
        time.sleep(0.02)


def _heartbeat_fresh(link: VehicleLink) -> bool:
    return link.heartbeat_age() < 0.3


def _sends_do_not_block(link: VehicleLink) -> float:
    """Seconds one send takes while the link is down (pymavlink's own reconnect held the
    send lock for seconds per try)."""
    start = time.monotonic()
    link.send(link.mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0))
    return time.monotonic() - start


def test_a_serial_device_unplugged_and_plugged_back_is_reopened(tmp_path: Path, capfd) -> None:
    radio = PtyVehicle(tmp_path / "ttyRADIO")
    try:
        with connect(f"{radio.path},57600", FAST) as link:
            _until(lambda: _heartbeat_fresh(link), 5, "heartbeats over the pty")
            radio.unplug()
            _until(lambda: link.is_down, 5, "the link sees the device gone")
            assert _sends_do_not_block(link) < 1.0
            time.sleep(0.5)  # several failed re-opens: the device is absent
            assert link.is_down and link.heartbeat_age() > 0.4
            before = len(radio.received)
            radio.plug()
            _until(lambda: not link.is_down and _heartbeat_fresh(link), 10, "re-opened, heartbeats again")
            _until(lambda: radio.count("HEARTBEAT", before) >= 1, 5, "our heartbeats reach the new device")
            assert link.reconnects == 1
            notes = link.take_notes()
    finally:
        radio.close()
    assert len(notes) == 2 and "re-opening" in notes[0] and "re-opened after" in notes[1], notes
    assert capfd.readouterr().out == ""  # pymavlink's "Device ... is dead" / "reopened OK" prints


@pytest.mark.parametrize("reset", [False, True], ids=["closed", "reset"])
def test_a_tcp_peer_that_closes_and_comes_back_is_reconnected(reset: bool, capfd) -> None:
    vehicle = TcpVehicle()
    try:
        with connect(vehicle.url, FAST) as link:
            _until(lambda: _heartbeat_fresh(link), 5, "heartbeats over TCP")
            vehicle.cut(reset=reset)
            _until(lambda: link.is_down, 5, "the link sees the connection closed")
            assert _sends_do_not_block(link) < 1.0
            time.sleep(0.6)  # refused meanwhile: several tries with back-off
            assert link.is_down
            vehicle.restore()
            _until(lambda: not link.is_down and _heartbeat_fresh(link), 10, "reconnected, heartbeats again")
            assert link.reconnects == 1 and vehicle.accepted == 2
            vehicle.cut(reset=reset)  # and again: every closure, not just the first
            _until(lambda: link.is_down, 5, "closed a second time")
            vehicle.restore()
            _until(lambda: not link.is_down and _heartbeat_fresh(link), 10, "reconnected a second time")
            assert link.reconnects == 2
    finally:
        vehicle.close()
    assert capfd.readouterr().out == ""  # pymavlink prints "EOF on TCP socket", "sleeping"


def test_a_tcpin_link_takes_the_vehicle_back_after_it_closes() -> None:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    link = VehicleLink(f"tcpin:127.0.0.1:{port}", FAST)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)

    def vehicle_connects() -> socket.socket:
        sock = socket.create_connection(("127.0.0.1", port))
        for _ in range(3):
            sock.sendall(mav.heartbeat_encode(2, 3, 0, 0, 4).pack(mav))
        return sock

    try:
        first = vehicle_connects()
        _until(lambda: _heartbeat_fresh(link), 5, "first vehicle connection")
        first.close()
        _until(lambda: link.is_down, 5, "the vehicle's connection closed")
        second = vehicle_connects()
        _until(lambda: not link.is_down and _heartbeat_fresh(link), 5, "the vehicle connected again")
        second.close()
        assert link.reconnects == 1
    finally:
        link.close()


def test_a_flight_through_a_tcp_bridge_that_drops_is_followed_to_the_end(tmp_path: Path) -> None:
    """The built-in vehicle behind a TCP bridge; the bridge drops for ~1.5 s mid-flight:
    the flight goes on, the gap is one outage, the streams are asked for again."""
    mission = sample_mission("ardupilot")
    lines: list[str] = []
    with start_sim("ardupilot", speedup=40) as sim:
        bridge = TcpUdpBridge(vehicle=("127.0.0.1", sim.port))
        cut_at: list[float] = []  # when the bridge was cut, when it listened again
        try:
            def cut_and_restore() -> None:
                cut_at.append(time.monotonic())
                bridge.cut()
                time.sleep(1.5)
                bridge.restore()
                cut_at.append(time.monotonic())

            def echo(line: str) -> None:
                lines.append(line)
                if line == "mission started":
                    threading.Timer(0.8, cut_and_restore).start()

            with connect(bridge.url, FAST) as link:
                upload_mission(MissionClient(link), mission, echo)
                requests_before = [0]

                # the cut closes the connection (seen at once); a 0.5 s heartbeat timeout
                # also reported a loaded machine's 0.6 s gaps as outages
                flight = MissionFlight(link, mission, FlightOptions(link_timeout=1.5, preflight=SIM), echo)
                orig = flight.cmd.request_streams

                def counted(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
                    requests_before[0] += 1
                    return orig(*args, **kwargs)

                flight.cmd.request_streams = counted  # type: ignore[method-assign]
                result = flight.fly()
        finally:
            bridge.close()
    assert result.outcome is FlightOutcome.COMPLETED, lines
    assert link.reconnects == 1, lines
    assert any("link lost" in e and "the connection closed" in e for e in result.events), result.events
    assert any(e.startswith("link regained") for e in result.events), result.events
    assert any("re-opened after" in e for e in result.events), result.events
    assert len(cut_at) == 2, "the bridge was not cut and restored during the flight"
    the_cut_outage(result.outages, cut_at[1] - cut_at[0], cause="closed")
    assert requests_before[0] == 2  # at the start, and again after the re-open


def test_fly_over_tcp_logs_a_dropped_bridge_as_an_outage_in_every_output(tmp_path: Path) -> None:
    """`gcs-planner fly --connect tcp:...` through a TCP bridge to the built-in vehicle; the
    bridge drops for 2 s mid-flight: flight.json, track.json and the report show the gap."""
    import json

    from click.testing import CliRunner

    from gcs_planner.cli import cli
    from gcs_planner.mission.formats import write_mission_files

    write_mission_files(sample_mission("ardupilot"), tmp_path / "m")
    out = tmp_path / "out"
    # x20: fly's own re-open back-off (0.2 s doubling to 2 s) reaches the bridge about 1 s
    # after it listens again, 20 s of the vehicle's time; at x40 the vehicle had nearly
    # landed unseen by then
    with start_sim("ardupilot", speedup=20) as sim:
        bridge = TcpUdpBridge(vehicle=("127.0.0.1", sim.port))
        done = threading.Event()
        cut_at: list[float] = []

        def cut_after_the_start() -> None:
            while not done.is_set():
                if any(m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_MISSION_START
                       for m in list(bridge.received)):
                    time.sleep(0.5)
                    cut_at.append(time.monotonic())
                    bridge.cut()
                    time.sleep(2.0)
                    bridge.restore()
                    cut_at.append(time.monotonic())
                    return
                time.sleep(0.05)

        watcher = threading.Thread(target=cut_after_the_start, daemon=True)
        watcher.start()
        try:
            result = CliRunner().invoke(cli, ["fly", str(tmp_path / "m"), "--connect", bridge.url, "-o", str(out)])
        finally:
            done.set()
            watcher.join(5)
            bridge.close()
    assert result.exit_code == 0, result.output
    flight = json.loads((out / "flight.json").read_text())
    assert "re-opened after" in result.output, result.output
    assert f"link outages: {len(flight['outages'])}" in result.output, result.output  # 1 but on a loaded machine
    track = json.loads((out / "track.json").read_text())
    assert flight["outcome"] == "completed" and len(cut_at) == 2, (flight, cut_at)
    the_cut_outage(flight["outages"], cut_at[1] - cut_at[0])
    assert track["link_outages"] == flight["outages"]
    assert any("re-opened after" in e for e in flight["events"])
    assert "flight: link lost at" in (out / "report.html").read_text()  # the metrics table


def test_a_tcp_vehicle_that_is_not_listening_yet_is_waited_for_quietly(capfd) -> None:
    import socket

    from gcs_planner.errors import LinkError

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    # nobody listens: refused at every try, one line at the end (it gives up: the test's
    # time limit bounds a hang), nothing on stdout
    with pytest.raises(LinkError, match=rf"cannot open tcp:127.0.0.1:{port}: .*refused \(tried \d+ times"):
        connect(f"tcp:127.0.0.1:{port}", LinkOptions(heartbeat_timeout=1.5, reopen=Backoff(0.1, 2.0, 0.3)))
    # a vehicle that starts listening a moment after us (SITL still booting) is reached
    started: list[TcpVehicle] = []
    late = threading.Timer(0.6, lambda: started.append(TcpVehicle(port)))
    late.start()
    try:
        with connect(f"tcp:127.0.0.1:{port}", LinkOptions(heartbeat_timeout=10.0, reopen=Backoff(0.1, 2.0, 0.3))) as link:
            assert link.target_system == 1
    finally:
        late.join(5)
        for vehicle in started:
            vehicle.close()
    assert capfd.readouterr().out == ""  # pymavlink printed "[Errno 111] Connection refused sleeping"

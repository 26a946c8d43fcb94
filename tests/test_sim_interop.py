"""Interoperability: third-party clients against the real simulated vehicle (subprocess).

MAVSDK-Python (MissionRaw, Action, Telemetry, MavlinkDirect) flies a small mission on
both personalities; a pymavlink ``mavwp`` client and MAVProxy (headless, commands piped
to its stdin) upload a ``.waypoints`` file and read it back identical. Every vehicle and
client process is started here on a free loopback port and stopped in teardown.
"""

from __future__ import annotations

import json
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavwp
from pymavlink.dialects.v20 import ardupilotmega as C
from sim_helpers import DEFAULT_HOME, MavClient, start_sim

from gcs_planner.link.mavsdk_backend import first_autopilot

HOME = DEFAULT_HOME
LAT7, LON7 = int(round(HOME.lat * 1e7)), int(round(HOME.lon * 1e7))


def small_mission(with_home: bool) -> list[tuple]:
    """Take-off, two waypoints ~20 m apart, RTL, as MISSION_ITEM_INT field tuples."""
    rel = C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    rows = [(rel, C.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 10.0),
            (rel, C.MAV_CMD_NAV_WAYPOINT, LAT7 + 1800, LON7, 0, 10.0),
            (rel, C.MAV_CMD_NAV_WAYPOINT, LAT7 + 1800, LON7 + 2600, 1.0, 12.0),
            (rel, C.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0.0)]
    if with_home:
        rows.insert(0, (C.MAV_FRAME_GLOBAL, C.MAV_CMD_NAV_WAYPOINT, LAT7, LON7, 0, HOME.alt))
    return [(seq, frame, cmd, int(seq == 0), 1, p1, 0.0, 0.0, 0.0, x, y, z)
            for seq, (frame, cmd, x, y, p1, z) in enumerate(rows)]


# ---------------------------------------------------------------------------- MAVSDK
def _mavsdk_fly(url: str, personality: str) -> dict:
    """Connect, upload with MissionRaw, arm, start, and watch the mission end."""
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mavlink_direct import MavlinkDirect, MavlinkMessage
    from mavsdk.plugins.mission_raw import MissionItem, MissionRaw
    from mavsdk.plugins.param import Param
    from mavsdk.plugins.telemetry import Telemetry

    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        sdk.add_any_connection(url)
        system = first_autopilot(sdk, 10.0)
        assert system is not None, "MAVSDK found no autopilot"
        mission, action, telemetry = MissionRaw(system), Action(system), Telemetry(system)
        radius = "WPNAV_RADIUS" if personality == "ardupilot" else "NAV_ACC_RAD"
        radius_value = Param(system).get_param_float(radius)  # cm on ArduPilot, m on PX4
        items = [MissionItem(*row, 0) for row in small_mission(personality == "ardupilot")]
        mission.upload_mission(items)
        downloaded = mission.download_mission()
        # Armed and idle on the ground, the vehicle disarms after DISARM_DELAY (10 s, 0.5 s
        # wall at speedup 20): a loaded machine can spend that between MAVSDK's arm and its
        # mission start (CI, 2026-12-22: PX4 "never left the ground"). 0 turns the idle
        # disarm off; the RTL landing still disarms, on the firmware as here.
        # The RTL's landing as a user would shorten it (the 5 s loiter over home off, the
        # last 10 m at 1.5 m/s, not 0.5): 18 s of the vehicle's 60 in the air, 0.9 s of wall.
        if personality == "ardupilot":
            Param(system).set_param_int("DISARM_DELAY", 0)
            Param(system).set_param_int("RTL_LOIT_TIME", 0)
            Param(system).set_param_int("LAND_SPEED", 150)
        else:
            Param(system).set_param_float("COM_DISARM_LAND", 0.0)
            Param(system).set_param_float("MPC_LAND_SPEED", 1.5)
        _wait(lambda: telemetry.health().is_home_position_ok, 10.0, "home position")
        _retry(action.arm, 10.0)  # refused until the position estimate exists
        mission.start_mission()  # sets AUTO (ArduPilot) / AUTO.MISSION (PX4: takes off)
        if personality == "ardupilot":  # ArduCopter on the ground needs MISSION_START
            fields = {"target_system": 1, "target_component": 1, "command": 300,
                      "confirmation": 0, **{f"param{i}": 0 for i in range(1, 8)}}
            ack = MavlinkDirect(system).send_command(
                MavlinkMessage("COMMAND_LONG", 0, 0, 1, 1, json.dumps(fields)))
            assert json.loads(ack.fields_json)["result"] == C.MAV_RESULT_ACCEPTED
        # only ArduCopter is asked to call its mission finished (the test asserts it for
        # that personality alone): waiting for PX4's ran out the 10 s every time
        flown = _watch_mission(mission, telemetry, len(items), downloaded,
                               wait_finished=personality == "ardupilot")
        return {**flown, "radius": radius_value}
    finally:
        sdk.destroy()


def _watch_mission(mission, telemetry, total: int, downloaded, wait_finished: bool = True) -> dict:
    """Progress until the vehicle is disarmed on the ground again (or 60 s: a deadline
    for a loaded machine; a normal run ends in a few seconds); with ``wait_finished``,
    then until MAVSDK calls the mission finished (10 s at most)."""
    best, flew, deadline = -1, False, time.monotonic() + 60.0
    while time.monotonic() < deadline:
        best = max(best, mission.mission_progress().current)
        flew = flew or telemetry.in_air()
        if flew and best >= total - 1 and not telemetry.armed() and not telemetry.in_air():
            break
        time.sleep(0.05)
    # the real ArduCopter makes MAVSDK call its mission finished within a second of the
    # landing (MISSION_CURRENT seq 0, COMPLETE); 10 s wall allows for a loaded machine
    finished, until = mission.is_mission_finished(), time.monotonic() + (10.0 if wait_finished else 0.0)
    while not finished and time.monotonic() < until:
        time.sleep(0.05)
        finished = mission.is_mission_finished()
    return {"best": best, "flew": flew, "armed": telemetry.armed(), "finished": finished,
            "downloaded": len(downloaded), "total": total}



def _wait(predicate, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


def _retry(call, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            call()
            return
        except Exception:  # noqa: BLE001 - MAVSDK raises its ActionError while not ready
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


@pytest.mark.parametrize("personality", ["ardupilot", "px4"])
def test_mavsdk_flies_a_mission_raw_mission(personality):
    with start_sim(personality, speedup=20) as sim:
        result = _mavsdk_fly(sim.mavsdk_url, personality)
    assert result["downloaded"] == result["total"]
    assert result["radius"] == (200.0 if personality == "ardupilot" else 2.0)
    assert result["flew"], "the vehicle never left the ground"
    assert result["best"] >= result["total"] - 1, result  # the last item (RTL) ran
    assert result["armed"] is False  # landed and disarmed at home
    if personality == "ardupilot":  # as on ArduCopter V4.7 (MISSION_CURRENT seq 0, COMPLETE)
        assert result["finished"], result  # MissionRaw.is_mission_finished()
    assert sim.returncode == 0


# ---------------------------------------------------------------------------- mavwp
def write_waypoints(path: Path) -> None:
    """A small QGC WPL 110 file written by mavwp itself (home first, as MAVProxy saves)."""
    loader = mavwp.MAVWPLoader()
    for row in small_mission(with_home=True):
        seq, frame, cmd, _, auto, p1, p2, p3, p4, x, y, z = row
        loader.add(C.MAVLink_mission_item_message(
            1, 1, seq, frame, cmd, 0, auto, p1, p2, p3, p4, x / 1e7, y / 1e7, z, 0))
    loader.save(str(path))


def _mavwp_upload(client: MavClient, loader: mavwp.MAVWPLoader) -> int:
    """MAVProxy's way: every item as MISSION_ITEM_INT (degrees * 1e7) on request."""
    client.mav.mission_count_send(1, 1, loader.count(), 0)
    while True:
        msg = client.wait(["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], 5.0)
        assert msg is not None, "no request from the vehicle"
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        w = loader.wp(msg.seq)
        client.mav.mission_item_int_send(
            1, 1, w.seq, w.frame, w.command, w.current, w.autocontinue, w.param1, w.param2,
            w.param3, w.param4, int(round(w.x * 1e7)), int(round(w.y * 1e7)), w.z, 0)


def _mavwp_download(client: MavClient) -> mavwp.MAVWPLoader:
    client.mav.mission_request_list_send(1, 1, 0)
    count = client.wait("MISSION_COUNT", 5.0).count
    loader = mavwp.MAVWPLoader()
    for seq in range(count):
        client.mav.mission_request_int_send(1, 1, seq, 0)
        m = client.wait("MISSION_ITEM_INT", 5.0, lambda m, s=seq: m.seq == s)
        loader.add(C.MAVLink_mission_item_message(
            1, 1, m.seq, m.frame, m.command, m.current, m.autocontinue, m.param1, m.param2,
            m.param3, m.param4, m.x / 1e7, m.y / 1e7, m.z, 0))
    client.mav.mission_ack_send(1, 1, C.MAV_MISSION_ACCEPTED, 0)
    return loader


def test_mavwp_client_round_trips_a_waypoints_file(tmp_path):
    original, back = tmp_path / "up.waypoints", tmp_path / "down.waypoints"
    write_waypoints(original)
    loader = mavwp.MAVWPLoader()
    loader.load(str(original))
    with start_sim("ardupilot", speedup=20) as sim:
        client = MavClient(sim.url)
        try:
            assert client.wait("HOME_POSITION", 10.0) is not None  # seq 0 reads back as home
            assert _mavwp_upload(client, loader) == C.MAV_MISSION_ACCEPTED
            _mavwp_download(client).save(str(back))
        finally:
            client.close()
    assert back.read_text() == original.read_text()


# ---------------------------------------------------------------------------- MAVProxy
class _Lines:
    """A process's stdout lines, read by a thread, waited for by content."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.q: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._pump, args=(proc,), daemon=True).start()

    def _pump(self, proc: subprocess.Popen) -> None:
        for line in proc.stdout:
            self.q.put(line)

    def wait_for(self, text: str, timeout_s: float = 15.0) -> str:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                line = self.q.get(timeout=0.1)
            except queue.Empty:
                continue
            self.seen.append(line)
            if text in line:
                return line
        raise AssertionError(f"MAVProxy never printed {text!r}; last: {self.seen[-10:]}")


def test_mavproxy_wp_load_and_save_headless(tmp_path):
    mavproxy = Path(sys.executable).with_name("mavproxy.py")
    if not mavproxy.exists():
        pytest.skip(f"MAVProxy is not installed in this environment ({mavproxy} missing)")
    original, back = tmp_path / "up.waypoints", tmp_path / "down.waypoints"
    write_waypoints(original)
    with start_sim("ardupilot", speedup=10) as sim:
        proc = subprocess.Popen(
            [sys.executable, str(mavproxy), f"--master={sim.url}",
             f"--state-basedir={tmp_path}", "--nowait"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, bufsize=1, cwd=tmp_path)
        lines = _Lines(proc)
        try:
            lines.wait_for("online system 1")
            proc.stdin.write(f"wp load {original}\n")
            proc.stdin.flush()
            lines.wait_for("Got MISSION_ACK: TYPE_MISSION: ACCEPTED")
            proc.stdin.write("wp list\n")
            proc.stdin.flush()
            lines.wait_for("Saved 5 waypoints")
            proc.stdin.write(f"wp save {back}\n")
            proc.stdin.flush()
            lines.wait_for(f"Saved 5 waypoints to {back}")
        finally:
            # MAVProxy's own "exit" takes >15 s unloading its modules, and it does not end
            # on SIGTERM either (a terminate() then waited out its 5 s every run): the file
            # is saved (waited for above), so kill it
            proc.kill()
            proc.wait()
    assert back.read_text() == original.read_text()

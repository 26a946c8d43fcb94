"""The ``gcs-planner sim`` command: loopback only, one ready line, clean signals, the log.

One signed flight on the real vehicle (subprocess) checks what only the whole stack
shows: the photo a mission takes arrives as CAMERA_FEEDBACK (ArduPilot) and lands in
photos.json, unsigned input is counted in stats.json, and SIGINT exits 0.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys

import pytest
from pymavlink.dialects.v20 import ardupilotmega as C
from sim_helpers import DEFAULT_HOME, REPO, MavClient, start_sim

from gcs_planner.cli import main


@pytest.mark.parametrize("args, message", [
    (["--listen", "udp:0.0.0.0:14550"], "127.0.0.1 only"),
    (["--listen", "tcp:10.0.0.1:5760"], "127.0.0.1 only"),
    (["--listen", "udp:127.0.0.1"], "expected udp:HOST:PORT"),
    (["--home", "47.3,8.5"], "expected LAT,LON,ALT"),
    (["--home", "95,8.5,400"], "-90 <= latitude <= 90"),
    (["--speedup", "0"], "must be > 0"),
])
def test_bad_arguments_exit_2_with_one_line(args, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["sim", *args])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_signing_key_exits_7(tmp_path, capsys):
    bad = tmp_path / "key"
    bad.write_text("not a key")
    with pytest.raises(SystemExit) as exc:
        main(["sim", "--listen", "udp:127.0.0.1:0", "--signing-key", str(bad)])
    assert exc.value.code == 7
    assert "32 raw bytes or 64 hex" in capsys.readouterr().err


def test_ready_line_and_sigint_exit_cleanly(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-c", "from gcs_planner.cli import main; main()", "sim",
         "--listen", "tcp:127.0.0.1:0", "--speedup", "5", "--personality", "px4",
         "--log", str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
    try:
        line = proc.stdout.readline()
        assert line.startswith("gcs-planner sim: PX4 personality listening on tcp:127.0.0.1:")
        port = line.split("tcp:127.0.0.1:")[1].split()[0]
        assert line.rstrip().endswith(f"(speedup 5x, home 47.3977420,8.5455940,488; connect with tcp:127.0.0.1:{port})")
        client = MavClient("tcp:" + line.split("tcp:")[1].split()[0])  # TCP works too
        attitude = client.wait("ATTITUDE", 5.0, lambda m: m.time_boot_ms > 500)
        client.close()
        assert attitude is not None
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert out == ""  # exactly one line in all
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert stats["personality"] == "px4" and stats["sim_time_s"] > 0
    assert 0 < stats["cpu_time_s"] and stats["sim_per_cpu_s"] > 0
    assert json.loads((tmp_path / "photos.json").read_text()) == []


LAT7, LON7 = int(round(DEFAULT_HOME.lat * 1e7)), int(round(DEFAULT_HOME.lon * 1e7))


def _fly_photo_mission(client: MavClient) -> list:
    """Upload take-off / photo / waypoint / RTL, fly it, return the CAMERA_FEEDBACK messages
    (the ArduPilot personality confirms photos as ArduCopter's servo camera does)."""
    rel = C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    items = [(0, 0, 16, 0, 1, 0, 0, 0, 0, LAT7, LON7, 0.0, 0),
             (1, rel, 22, 0, 1, 0, 0, 0, 0, 0, 0, 8.0, 0),
             (2, 2, 203, 0, 1, 0, 0, 0, 0, 1, 0, 0.0, 0),  # DO_DIGICAM_CONTROL: shoot
             (3, rel, 16, 0, 1, 0, 0, 0, 0, LAT7 + 1000, LON7, 8.0, 0),
             (4, rel, 20, 0, 1, 0, 0, 0, 0, 0, 0, 0.0, 0)]
    client.mav.mission_count_send(1, 1, len(items), 0)
    while (msg := client.wait(["MISSION_REQUEST", "MISSION_ACK"], 5.0)).get_type() != "MISSION_ACK":
        client.mav.mission_item_int_send(1, 1, *items[msg.seq])
    assert msg.type == C.MAV_MISSION_ACCEPTED
    # the RTL's landing as a user would shorten it (no 5 s loiter over home, the last 10 m
    # at 1.5 m/s, not 0.5): 18 s less of the vehicle's time before "Mission complete"
    for name, value, kind in ((b"RTL_LOIT_TIME", 0.0, C.MAV_PARAM_TYPE_INT32),
                              (b"LAND_SPEED", 150.0, C.MAV_PARAM_TYPE_INT16)):
        client.mav.param_set_send(1, 1, name, value, kind)
        echo = client.wait("PARAM_VALUE", 5.0, lambda m, n=name.decode(): m.param_id == n)
        assert echo is not None and echo.param_value == value
    assert client.wait("GPS_RAW_INT", 10.0, lambda m: m.fix_type >= 3) is not None
    assert client.command(C.MAV_CMD_DO_SET_MODE, 1, 4).result == C.MAV_RESULT_ACCEPTED
    assert client.command(C.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == C.MAV_RESULT_ACCEPTED
    assert client.command(C.MAV_CMD_MISSION_START).result == C.MAV_RESULT_ACCEPTED
    photos = []
    while True:
        msg = client.wait(["CAMERA_FEEDBACK", "CAMERA_IMAGE_CAPTURED", "STATUSTEXT"], 20.0)
        assert msg is not None, "mission did not complete"
        if msg.get_type() != "STATUSTEXT":
            photos.append(msg)
        elif msg.text == "Mission complete":
            return photos


def test_signed_flight_logs_photos_and_counts_unsigned(tmp_path):
    key = bytes(range(100, 132))
    with start_sim("ardupilot", speedup=20, signing_key=key, log_dir=tmp_path) as sim:
        intruder = MavClient(sim.url)  # unsigned: everything it says is ignored
        assert intruder.command(C.MAV_CMD_COMPONENT_ARM_DISARM, 1, timeout_s=0.5) is None
        intruder.close()
        client = MavClient(sim.url, signing_key=key)
        try:
            photos = _fly_photo_mission(client)
        finally:
            client.close()
    assert sim.returncode == 0
    assert [m.get_type() for m in photos] == ["CAMERA_FEEDBACK"] and photos[0].img_idx == 1
    assert abs(photos[0].alt_rel - 8.0) < 1.5  # taken at the take-off altitude, m
    logged = json.loads((tmp_path / "photos.json").read_text())
    assert [p["index"] for p in logged] == [0]
    assert logged[0]["lat"] == pytest.approx(photos[0].lat / 1e7, abs=1e-7)
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert stats["rejected_unsigned"] >= 2  # the intruder's heartbeat and its command
    assert stats["photos"] == 1

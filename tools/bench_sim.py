#!/usr/bin/env python3
"""Benchmark the simulated vehicle: physics speed with and without the MAVLink server, and
the round trip of a COMMAND_LONG.

* ``physics``: the SimCopter alone (400 Hz RK4 + control) flying a square mission with
  gusts, advanced in the runner's 8-step slices: simulated seconds per wall second, and
  per CPU second of this process.
* ``served``: the same flight in a ``gcs-planner sim`` subprocess asked to run 1000x
  (so it runs flat out), with every default stream on and a pymavlink client in this
  process draining them; the rates are the vehicle's own stats.json figures (sim
  seconds per wall second, and per CPU second of the vehicle process).
* ``server cost``: the served loop in this process (the SimCopter, the MAVLink vehicle
  and its socket, a silent UDP peer): CPU ms per sim second spent in the physics and in
  serving (events, streams, sockets), the split the two rates above can only hint at.
* ``rtt``: 200 COMMAND_LONG (GET_MESSAGE_INTERVAL) -> COMMAND_ACK round trips on
  loopback UDP, at speedup 1 and 20: median and 90th percentile, ms.

Medians over seeds; the served rate is also given as a ratio to the physics-only rate
measured in the same run. Per CPU second is the figure to compare between runs on a
shared machine ("x real time on one core"): wall rates swing 2x with the other load.
Prints a table and writes docs/bench/sim.json.

Usage: ``.venv/bin/python tools/bench_sim.py [--seeds 3] [--sim-seconds 60]``
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
sys.path.insert(0, str(REPO))

from pymavlink.dialects.v20 import ardupilotmega as C  # noqa: E402
from sim_helpers import DEFAULT_HOME, MavClient, start_sim  # noqa: E402

from gcs_planner.mission.items import MissionItem  # noqa: E402
from gcs_planner.fileio import write_atomic  # noqa: E402

HOME = DEFAULT_HOME
WIND = 3.0  # m/s gust strength: exercises the seeded wind model
SLICE_STEPS = 8


def square_mission() -> list[MissionItem]:
    """Home, take-off to 15 m, a 40 m square, RTL (ArduPilot numbering, seq 0 = home)."""
    lat7, lon7 = int(round(HOME.lat * 1e7)), int(round(HOME.lon * 1e7))
    d_lat, d_lon = 3600, 5300  # ~40 m at this latitude
    rel = C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    corners = [(d_lat, 0), (d_lat, d_lon), (0, d_lon), (0, 0)]
    items = [MissionItem(0, C.MAV_FRAME_GLOBAL, C.MAV_CMD_NAV_WAYPOINT, x=lat7, y=lon7,
                         z=HOME.alt),
             MissionItem(1, rel, C.MAV_CMD_NAV_TAKEOFF, z=15.0)]
    items += [MissionItem(2 + i, rel, C.MAV_CMD_NAV_WAYPOINT, x=lat7 + a, y=lon7 + b, z=15.0)
              for i, (a, b) in enumerate(corners)]
    items.append(MissionItem(len(items), rel, C.MAV_CMD_NAV_RETURN_TO_LAUNCH))
    return items


def _flying_autopilot(seed: int):
    """The bench SimCopter with gusts, airborne in its square mission."""
    from dataclasses import replace

    from gcs_planner.sim.autopilot import SimCopter, FlightMode, SimConfig
    from gcs_planner.sim.wind import WindParams

    ap = SimCopter(HOME, replace(SimConfig(), wind=WindParams.gusts(WIND)), seed=seed)
    ap.set_mission(square_mission(), has_home_item=True)
    ap.advance(SimConfig().ekf_ready_after_s + 1.0)
    ap.set_mode(FlightMode.GUIDED)
    assert ap.arm()[0] and ap.start_mission()[0], "the vehicle refused the bench mission"
    ap.drain_events()
    return ap


def bench_physics(seed: int, sim_seconds: float) -> tuple[float, float]:
    """Sim seconds per wall second and per CPU second of the SimCopter alone."""
    ap = _flying_autopilot(seed)
    dt = SLICE_STEPS / ap.config.physics_rate_hz
    start_sim_t, t0, c0 = ap.time_s, time.perf_counter(), time.process_time()
    while ap.time_s - start_sim_t < sim_seconds:
        ap.advance(dt)
        ap.drain_events()
    sim = ap.time_s - start_sim_t
    return sim / (time.perf_counter() - t0), sim / (time.process_time() - c0)


def _upload(client: MavClient, items: list[MissionItem]) -> None:
    client.mav.mission_count_send(1, 1, len(items), 0)
    while True:
        msg = client.wait(["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], 5.0)
        if msg.get_type() == "MISSION_ACK":
            assert msg.type == C.MAV_MISSION_ACCEPTED
            return
        it = items[msg.seq]
        client.mav.mission_item_int_send(1, 1, it.seq, it.frame, it.command, 0, 1, it.param1,
                                         it.param2, it.param3, it.param4, it.x, it.y, it.z, 0)


def bench_served(seed: int, sim_seconds: float) -> tuple[float, float]:
    """Sim seconds per wall and per CPU second of ``gcs-planner sim`` flat out, serving."""
    with tempfile.TemporaryDirectory() as log:
        with start_sim("ardupilot", speedup=1000, seed=seed, wind=WIND, log_dir=Path(log)) as sim:
            client = MavClient(sim.url)
            _upload(client, square_mission())
            client.wait("GPS_RAW_INT", 10.0, lambda m: m.fix_type >= 3)
            client.command(C.MAV_CMD_DO_SET_MODE, 1, 4)
            client.command(C.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            start = client.command(C.MAV_CMD_MISSION_START)
            assert start is not None and start.result == C.MAV_RESULT_ACCEPTED
            t_start = client.wait("ATTITUDE", 5.0).time_boot_ms
            while client.wait("ATTITUDE", 5.0).time_boot_ms - t_start < sim_seconds * 1000:
                pass
            client.close()
        stats = json.loads((Path(log) / "stats.json").read_text())
    return float(stats["achieved_speedup"]), float(stats["sim_per_cpu_s"])


def bench_server_cost(seed: int, sim_seconds: float) -> tuple[float, float]:
    """CPU ms per sim second in the physics and in serving, the runner's loop in-process."""
    from gcs_planner.sim.mavlink_vehicle import MavlinkVehicle
    from gcs_planner.sim.personality import get_personality
    from gcs_planner.sim.transport import Endpoint, parse_listen

    ap = _flying_autopilot(seed)
    endpoint = Endpoint(parse_listen("udp:127.0.0.1:0"))
    vehicle = MavlinkVehicle(ap, endpoint, get_personality("ardupilot"), sysid=1)
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.setblocking(False)
    gcs = C.MAVLink(None, 255, 190)
    peer.sendto(gcs.heartbeat_encode(6, 8, 0, 0, 0).pack(gcs), ("127.0.0.1", endpoint.address.port))
    endpoint.poll(1.0)  # learns the peer
    physics = serving = 0.0
    for i in range(int(round(sim_seconds * ap.config.physics_rate_hz / SLICE_STEPS))):
        c0 = time.process_time()
        ap.advance(SLICE_STEPS / ap.config.physics_rate_hz)
        c1 = time.process_time()
        endpoint.hold()  # as SimRunner does: a slice's output in one datagram
        vehicle.after_slice()
        endpoint.release()
        for msg in endpoint.poll(0.0):
            vehicle.handle(msg)
        vehicle.tick()
        physics, serving = physics + c1 - c0, serving + time.process_time() - c1
        _drain(peer)
    endpoint.close()
    peer.close()
    return physics * 1e3 / sim_seconds, serving * 1e3 / sim_seconds


def _drain(sock: socket.socket) -> None:
    try:
        while sock.recv(65535):
            pass
    except BlockingIOError:
        pass


def bench_rtt(speedup: float, n: int = 200) -> dict[str, float]:
    """COMMAND_LONG -> COMMAND_ACK round trip on loopback UDP, ms."""
    with start_sim("ardupilot", speedup=speedup) as sim:
        client = MavClient(sim.url)
        client.wait("HEARTBEAT", 5.0)
        times = []
        for _ in range(n):
            t0 = time.perf_counter()
            ack = client.command(C.MAV_CMD_GET_MESSAGE_INTERVAL, C.MAVLINK_MSG_ID_ATTITUDE)
            times.append((time.perf_counter() - t0) * 1000.0)
            assert ack is not None and ack.result == C.MAV_RESULT_ACCEPTED
        client.close()
    times.sort()
    return {"median_ms": statistics.median(times), "p90_ms": times[int(0.9 * len(times)) - 1],
            "n": n}


def _median(runs: list[tuple[float, float]], k: int) -> float:
    return statistics.median(r[k] for r in runs)


def _rates(name: str, runs: list[tuple[float, float]]) -> dict:
    """``NAME_x`` (sim s per wall s) and ``NAME_per_cpu_x`` (per CPU s): median and runs."""
    return {f"{name}_x": {"median": _median(runs, 0), "runs": [r[0] for r in runs]},
            f"{name}_per_cpu_x": {"median": _median(runs, 1), "runs": [r[1] for r in runs]}}


def _print_table(r: dict) -> None:
    print(f"{'case':40s} {'median':>9s}  runs")
    for key, label in (("physics_only_x", "physics only, sim s / wall s"),
                       ("physics_only_per_cpu_x", "physics only, sim s / CPU s"),
                       ("served_x", "served, streams on, sim s / wall s"),
                       ("served_per_cpu_x", "served, streams on, sim s / CPU s")):
        runs = " ".join(f"{v:.1f}" for v in r[key]["runs"])
        print(f"{label:40s} {r[key]['median']:8.1f}x  {runs}")
    print(f"{'served / physics (wall; CPU)':40s} {r['served_over_physics']:9.2f}"
          f"  {r['served_over_physics_cpu']:.2f}")
    c = r["server_cost_cpu_ms_per_sim_s"]
    print(f"{'CPU ms per sim s: physics; serving':40s} {c['physics']:9.2f}  {c['serving']:.2f}"
          f"  (serving / physics {c['serving_over_physics']:.2f})")
    for name, v in r["command_long_rtt"].items():
        print(f"{'COMMAND_LONG RTT ' + name:40s} {v['median_ms']:7.2f}ms  p90 {v['p90_ms']:.2f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--sim-seconds", type=float, default=60.0)
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "bench" / "sim.json")
    args = parser.parse_args()
    seeds = list(range(args.seeds))
    physics = [bench_physics(s, args.sim_seconds) for s in seeds]
    served = [bench_served(s, args.sim_seconds) for s in seeds]
    cost = [bench_server_cost(s, args.sim_seconds) for s in seeds]
    rtt = {f"speedup_{k:g}": bench_rtt(k) for k in (1.0, 20.0)}
    result = {
        "physics_rate_hz": 400, "sim_seconds_per_run": args.sim_seconds, "seeds": seeds,
        "wind_gusts_ms": WIND, "cpu_count": os.cpu_count(),
        **_rates("physics_only", physics), **_rates("served", served),
        "served_over_physics": _median(served, 0) / _median(physics, 0),
        "served_over_physics_cpu": _median(served, 1) / _median(physics, 1),
        "server_cost_cpu_ms_per_sim_s": {
            "physics": _median(cost, 0), "serving": _median(cost, 1),
            "serving_over_physics": _median(cost, 1) / _median(cost, 0),
            "runs": [list(c) for c in cost]},
        "target_x": 50.0, "command_long_rtt": rtt,
    }
    _print_table(result)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out, json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.out.relative_to(REPO) if args.out.is_relative_to(REPO) else args.out}")


if __name__ == "__main__":
    main()

"""Push a vehicle out of its fence (GUIDED take-off, then DO_REPOSITION outside) and watch
what it does: the same steps for the built-in vehicle and the real ArduCopter SITL."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.geo import LocalFrame
from gcs_planner.link.action import Commander, is_armed, mode_name
from gcs_planner.link.connection import VehicleLink
from gcs_planner.mission.model import Mission


@dataclass
class BreachRun:
    """What was seen after the push."""

    modes: list[str] = field(default_factory=list)  #: HEARTBEAT modes, changes only
    texts: list[str] = field(default_factory=list)  #: every STATUSTEXT
    fence_status: list[tuple[int, int]] = field(default_factory=list)  #: (breach_status, breach_type)
    max_alt_m: float = 0.0
    farthest_m: float = 0.0  #: largest horizontal distance from home seen
    reposition: str = ""  #: the DO_REPOSITION's COMMAND_ACK result


def _texts(link: VehicleLink, run: BreachRun):
    def keep(msg) -> bool:
        run.texts.append(msg.text.rstrip("\x00"))
        return True

    return link.subscribe(("STATUSTEXT",), keep)


def arm_and_take_off(link: VehicleLink, alt_m: float, run: BreachRun, timeout: float) -> None:
    """GUIDED, arm (retried while the vehicle is not ready), NAV_TAKEOFF to ``alt_m``."""
    cmd = Commander(link)
    hb = link.latest("HEARTBEAT")
    pos = link.latest("GLOBAL_POSITION_INT")
    if hb is not None and is_armed(hb) and pos is not None and pos.relative_alt > (alt_m - 1.5) * 1000:
        return  # flying already (a second push)
    cmd.request_streams()
    deadline = time.monotonic() + timeout
    while True:
        cmd.set_mode("GUIDED")
        if cmd.arm().accepted:
            break
        if time.monotonic() > deadline:
            raise AssertionError(f"not armed within {timeout} s: {run.texts[-5:]}")
        time.sleep(0.25)  # try again soon (1 s here was mostly waited after the built-in vehicle was ready)
    result = cmd.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt_m)
    assert result.accepted, (result.name, run.texts[-5:])
    while (pos := link.latest("GLOBAL_POSITION_INT")) is None or pos.relative_alt < (alt_m - 1.5) * 1000:
        if time.monotonic() > deadline + 60:
            raise AssertionError(f"take-off to {alt_m} m not reached: {run.texts[-5:]}")
        time.sleep(0.1)


def _velocity(link: VehicleLink, east: float, north: float) -> None:
    # SET_POSITION_TARGET_LOCAL_NED, velocity only (type_mask: ignore position, accel, yaw)
    link.send(link.mav.set_position_target_local_ned_encode(
        0, link.target_system, link.target_component, mavlink.MAV_FRAME_LOCAL_NED, 0b0000_1101_1100_0111,
        0, 0, 0, north, east, 0, 0, 0, 0, 0, 0))


def reposition(link: VehicleLink, frame: LocalFrame, enu: tuple[float, float, float]) -> str:
    """MAV_CMD_DO_REPOSITION (COMMAND_INT) to ``enu``; the MAV_RESULT name of its ACK."""
    target = frame.to_geodetic(enu)
    with link.subscribe(("COMMAND_ACK",)) as acks:
        link.send(link.mav.command_int_encode(
            link.target_system, link.target_component, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            mavlink.MAV_CMD_DO_REPOSITION, 0, 0, -1, mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0,
            float("nan"), int(round(target.lat * 1e7)), int(round(target.lon * 1e7)), float(enu[2])))
        end = time.monotonic() + 5.0
        while (ack := acks.get(end - time.monotonic())) is not None:
            if ack.command == mavlink.MAV_CMD_DO_REPOSITION:
                return mavlink.enums["MAV_RESULT"][ack.result].name
    return "no ACK"


def push_outside(link: VehicleLink, mission: Mission, east_north_up: tuple[float, float, float],
                 timeout: float = 90.0, velocity: tuple[float, float] | None = None,
                 ready_timeout: float = 90.0) -> BreachRun:
    """Take off, fly to ``east_north_up`` (m from the mission's home) and record until the
    vehicle leaves GUIDED (or ``timeout`` s wall).

    With ``velocity`` (east, north m/s) the push is a GUIDED velocity target re-sent at
    4 Hz instead: ArduCopter refuses a GUIDED *destination* outside an enabled fence
    (DO_REPOSITION is answered FAILED), so only a velocity (or the wind) can take it out.
    """
    run = BreachRun()
    frame = LocalFrame(mission.home)
    with _texts(link, run), link.subscribe(("HEARTBEAT", "FENCE_STATUS", "GLOBAL_POSITION_INT")) as sub:
        arm_and_take_off(link, 10.0, run, ready_timeout)
        if velocity is None:
            run.reposition = reposition(link, frame, east_north_up)
        deadline = time.monotonic() + timeout
        pushed = 0.0
        while time.monotonic() < deadline:
            if velocity is not None and time.monotonic() - pushed > 0.25 and run.modes[-1:] == ["GUIDED"]:
                pushed = time.monotonic()
                _velocity(link, *velocity)
            msg = sub.get(0.1)
            if msg is None or msg.get_srcSystem() != link.target_system:
                continue
            kind = msg.get_type()
            if kind == "HEARTBEAT" and msg.type not in (mavlink.MAV_TYPE_GCS,):
                mode = mode_name(link.autopilot, msg.custom_mode)
                if not run.modes or run.modes[-1] != mode:
                    run.modes.append(mode)
                if mode not in ("GUIDED",) and is_armed(msg) and len(run.modes) > 1:
                    # the STATUSTEXTs of the change (a wait on them, not a fixed sleep: they
                    # came later than 0.5 s on a loaded machine); 30 s bounds a failure only
                    until = time.monotonic() + 30.0
                    while not any("breach" in t.lower() for t in run.texts) and time.monotonic() < until:
                        time.sleep(0.05)
                    break
            elif kind == "FENCE_STATUS":
                run.fence_status.append((msg.breach_status, msg.breach_type))
            elif kind == "GLOBAL_POSITION_INT":
                run.max_alt_m = max(run.max_alt_m, msg.relative_alt / 1e3)
                east, north, _ = frame.to_enu(msg.lat / 1e7, msg.lon / 1e7, mission.home.alt)
                run.farthest_m = max(run.farthest_m, float((east**2 + north**2) ** 0.5))
    return run

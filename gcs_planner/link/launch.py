"""Before the flight: wait until the vehicle is ready, check its home and its energy,
arm and start the mission.

The sequence is the one ArduCopter needs from the ground (shared/ARDUPILOT.md) and
PX4 accepts too: GUIDED (PX4: Hold), arm (retried while the vehicle refuses, showing
its "PreArm:" / "Arm:" reasons), MAV_CMD_MISSION_START.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from typing import Any

from gcs_planner.errors import FlightError, LinkError
from gcs_planner.link import preflight
from gcs_planner.link.action import Commander, is_armed, mode_name
from gcs_planner.link.connection import VehicleLink, mavlink
from gcs_planner.link.crew_log import CrewLog
from gcs_planner.link.flight_state import FlightState
from gcs_planner.link.flight_types import FlightOptions
from gcs_planner.link.home_check import check_vehicle_home
from gcs_planner.link.streams import StreamKeeper, loss_note
from gcs_planner.mission.energy_plan import EnergyPlan
from gcs_planner.mission.model import Mission


def request_message(link: VehicleLink, msg_id: int) -> None:
    """MAV_CMD_REQUEST_MESSAGE for ``msg_id``, once (no ACK awaited)."""
    link.send(link.mav.command_long_encode(
        link.target_system, link.target_component, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
        msg_id, 0, 0, 0, 0, 0, 0))


def image_count(link: VehicleLink, wait_s: float = 3.0) -> int | None:
    """The vehicle's CAMERA_CAPTURE_STATUS.image_count, asked for until it answers (or
    refuses: no camera) within ``wait_s``; None without an answer. The tlog keeps the
    answer for the photo count."""
    msg_id = mavlink.MAVLINK_MSG_ID_CAMERA_CAPTURE_STATUS
    deadline = time.monotonic() + wait_s
    with link.subscribe(("CAMERA_CAPTURE_STATUS", "COMMAND_ACK")) as sub:
        while time.monotonic() < deadline:
            request_message(link, msg_id)
            until = min(deadline, time.monotonic() + 0.5)
            while (msg := sub.get(until - time.monotonic())) is not None:
                if msg.get_type() == "CAMERA_CAPTURE_STATUS":
                    return int(msg.image_count)
                if msg.command == mavlink.MAV_CMD_REQUEST_MESSAGE and msg.result not in (
                        mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_IN_PROGRESS):
                    return None  # no camera to count with
    return None


class Launch:
    """Ready, arm and start one flight.

    Parameters
    ----------
    link, mission, options, cmd, log, keeper, state
        The flight's link, mission, options, commander, crew log, stream keeper and
        shared state.
    energy
        The mission's energy plan and the reserve (a fraction of the pack).
    """

    def __init__(self, link: VehicleLink, mission: Mission, options: FlightOptions, cmd: Commander,
                 log: CrewLog, keeper: StreamKeeper, state: FlightState,
                 energy: Callable[[], tuple[EnergyPlan, float]]) -> None:
        self.link, self.mission, self.options, self.cmd = link, mission, options, cmd
        self.log, self.keeper, self.state, self.energy = log, keeper, state, energy
        self._deadline: float | None = None

    def wait_ready(self) -> None:
        """GPS 3-D fix, home and position received, the vehicle within ``max_home_offset``
        of the planned home (:func:`~gcs_planner.link.home_check.check_vehicle_home`),
        the energy checked, then arm (retried until ``ready_timeout``)."""
        deadline = time.monotonic() + self.options.ready_timeout
        self.cmd.request_streams()
        asked_home = 0.0
        while reasons := self._not_ready():
            self.state.raise_asked()
            self.keeper.tick()
            if time.monotonic() > deadline:
                raise FlightError(f"vehicle not ready within {self.options.ready_timeout:g} s: "
                                  f"{'; '.join(reasons)}{loss_note(self.link)}; "
                                  f"last messages: {self.log.texts[-3:]}")
            if self.link.latest("HOME_POSITION") is None and time.monotonic() - asked_home >= 1.0:
                asked_home = time.monotonic()
                request_message(self.link, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
            time.sleep(0.1)
        check_vehicle_home(self.mission.home, self.link.latest("HOME_POSITION"),
                           self.link.latest("GLOBAL_POSITION_INT"), self.options.max_home_offset,
                           require_position=True)
        self._check_energy()
        waits = self.options.preflight
        self.state.fs_gcs = preflight.read_param(self.link, "FS_GCS_ENABLE", waits.param_s)
        self.log.event(preflight.gcs_failsafe_line(self.state.fs_gcs))
        image_count(self.link, waits.image_count_s)  # photos so far: the tlog keeps the answer for the photo count
        self._deadline = deadline
        self.arm(deadline)

    def arm(self, deadline: float) -> None:
        """GUIDED, then arm, retried while the vehicle refuses (until ``deadline``)."""
        self.set_mode("GUIDED")
        while not (result := self.cmd.arm()).accepted:
            if time.monotonic() > deadline:
                reasons = [t for t in self.log.texts if t.startswith(("PreArm:", "Arm:"))][-3:]
                raise FlightError(f"arming refused ({result.name}) for {self.options.ready_timeout:g} s: "
                                  f"{'; '.join(reasons) or 'no reason given'}{loss_note(self.link)}")
            time.sleep(self.options.preflight.arm_retry_s)
        self.state.armed_by_us = True
        self.log.event("armed")

    def _not_ready(self) -> list[str]:
        """What the vehicle has not shown yet, in words (empty: ready)."""
        reasons = []
        gps = self.link.latest("GPS_RAW_INT")
        if gps is None:
            reasons.append(self.keeper.describe("GPS_RAW_INT"))
        elif gps.fix_type < 3:
            reasons.append(f"GPS fix_type {gps.fix_type} (no 3-D fix yet; {gps.satellites_visible} satellites)")
        if self.link.latest("HOME_POSITION") is None:
            reasons.append(self.keeper.describe("HOME_POSITION") + " (no home set yet, or the request was lost)")
        if not self.keeper.arrived("GLOBAL_POSITION_INT", within_s=5.0):
            reasons.append(self.keeper.describe("GLOBAL_POSITION_INT"))
        return reasons

    def _check_energy(self) -> None:
        """Refuse to arm unless the mission's planned energy and the reserve fit the battery;
        say whether the vehicle's own battery failsafe acts before the reserve is crossed."""
        waits = self.options.preflight
        reading = preflight.read_battery(self.link, waits.battery_s, waits.param_s)
        plan, reserve = self.energy()
        preflight.check_battery(reading.remaining_pct, reserve)  # below the reserve alone: refuse
        self.log.event(preflight.check_battery_energy(reading, plan, reserve))
        failsafe = preflight.read_battery_failsafe(self.link, waits.param_s)
        for line in preflight.battery_failsafe_lines(failsafe, reserve):
            self.log.event(line)

    def set_mode(self, name: str) -> None:
        """Ask for mode ``name`` as ours; raise FlightError when refused."""
        self.state.our_mode = name
        result = self.cmd.set_mode(name)
        if not result.accepted:
            raise FlightError(f"mode {name} refused ({result.name}): {self.log.texts[-1:] or ''}")

    def start(self) -> None:
        """MAV_CMD_MISSION_START; the vehicle switches to AUTO and takes off."""
        if self.state.started:
            return
        deadline = self._deadline if self._deadline is not None else time.monotonic() + self.options.ready_timeout
        while True:
            self.state.our_mode = "AUTO"
            result = self.cmd.mission_start()
            if not result.accepted:
                raise FlightError(f"mission start refused ({result.name}): {self.log.texts[-2:]}")
            try:
                self._wait_heartbeat(lambda hb: is_armed(hb) and self.mode(hb) == "AUTO", "armed in AUTO",
                                     give_up=lambda hb: not is_armed(hb))
                break
            except FlightError:
                # ArduCopter disarms by itself DISARM_DELAY (10 s) after arming on the ground:
                # a start whose acknowledgement was lost (re-sent after 1.5 s, 15 s of vehicle
                # time at speed-up 10) can come after that; arm again and start again
                hb = self.link.latest("HEARTBEAT")
                if hb is None or is_armed(hb) or time.monotonic() > deadline:
                    raise
                self.log.event(f"the vehicle disarmed itself before the mission started ({self.log.texts[-1:]}, "
                               f"its DISARM_DELAY){loss_note(self.link)}; arming again")
                self.arm(deadline)
        self.state.started = True
        self.log.event("mission started")

    def command_mode(self, name: str, timeout: float = 5.0) -> bool:
        """Ask for a mode as ours, in the air (a fleet's hold, BRAKE or LOITER, and the AUTO
        that resumes the mission): not taken for a failsafe. True if the vehicle accepted
        it; then it waits (up to ``timeout`` s) for a heartbeat in that mode, so that the
        heartbeat of before the switch is not read as the vehicle leaving it."""
        previous, self.state.our_mode = self.state.our_mode, name
        try:
            accepted = self.cmd.set_mode(name).accepted
        except LinkError:
            accepted = False
        if not accepted:
            self.state.our_mode = previous
            return False
        with contextlib.suppress(FlightError):  # accepted: the look after will see the mode
            self._wait_heartbeat(lambda hb: self.mode(hb) == name, f"mode {name}", timeout)
        return True

    def mode(self, hb: Any) -> str:
        """The flight mode a HEARTBEAT says, by name."""
        return mode_name(self.link.autopilot, hb.custom_mode)

    def _wait_heartbeat(self, condition: Callable[[Any], bool], what: str, timeout: float = 10.0,
                        give_up: Callable[[Any], bool] | None = None) -> None:
        """Wait for a fresh HEARTBEAT meeting ``condition`` (the latest one may be stale);
        ``give_up``: a heartbeat that ends the wait at once (two in a row)."""
        bad = 0
        with self.link.subscribe(("HEARTBEAT",)) as sub:
            deadline = time.monotonic() + timeout
            while (hb := sub.get(deadline - time.monotonic())) is not None:
                if (hb.get_srcSystem(), hb.get_srcComponent()) != (self.link.target_system,
                                                                   self.link.target_component):
                    continue
                if condition(hb):
                    return
                bad = bad + 1 if give_up is not None and give_up(hb) else 0
                if bad >= 2:
                    break
        raise FlightError(f"the vehicle did not report {what} within {timeout:g} s: {self.log.texts[-2:]}"
                          f"{loss_note(self.link)}")

"""Fly an uploaded mission: wait until ready, arm, start, follow, detect the end.

The sequence is the one ArduCopter needs from the ground (shared/ARDUPILOT.md) and
PX4 accepts too: GUIDED (PX4: Hold), arm (retried while the vehicle refuses, showing
its "PreArm:" / "Arm:" reasons), MAV_CMD_MISSION_START. The flight ends when the
vehicle has disarmed after flying (landed, or RTL done).

What the crew is told is what the link showed (issue 29):

- the telemetry streams are asked for until they arrive and again after any gap
  (:class:`~gcs_planner.link.streams.StreamKeeper`); arming needs the vehicle's
  position, and a flight with no position sample (or under 5 % covered) ends ``blind``, never
  ``completed``; the result carries its position coverage;
- the firmware's STATUSTEXT is shown by severity (WARNING and above, and every fence,
  EKF, failsafe and mission text) in the vehicle's own words;
- a mode change we did not ask for is named: by another ground station on the link
  (:class:`~gcs_planner.link.others.OtherStations`), or by the vehicle itself (a
  failsafe); a mission changed under us (MISSION_CURRENT's total, the firmware's
  "mission changed" text, another station's upload) is said at once and the flight
  ends ``taken_over``;
- Ctrl-C or SIGTERM asks for RTL or hold and keeps recording until the vehicle
  disarms; a second one stops listening and says plainly that the vehicle is left in
  the air, where and in which mode.

Items are named by the mission's own numbering and their viewpoint
(:func:`~gcs_planner.mission.numbering.item_title`).

:class:`MissionFlight` is the one way in (``MissionFlight(link, mission, options,
echo).fly() -> FlightResult``); its parts, each with one job: :mod:`.launch` (ready,
arm, start), :mod:`.flight_monitor` (in the air), :mod:`.flight_interrupt` (Ctrl-C,
SIGTERM), :mod:`.crew_log` (what the crew is told), sharing :mod:`.flight_state`;
:mod:`.flight_types` holds the options and the result.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable
from dataclasses import replace

from gcs_planner.autopilot import Autopilot
from gcs_planner.link.action import Commander
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.crew_log import CrewLog
from gcs_planner.link.flight_interrupt import FlightInterrupts
from gcs_planner.link.flight_monitor import FlightMonitor
from gcs_planner.link.flight_state import FlightState, VehicleClock, Watch
from gcs_planner.link.flight_types import (  # noqa: F401  (the flight's API, imported from here)
    FlightInterrupted,
    FlightOptions,
    FlightOutcome,
    FlightResult,
    PreflightWaits,
)
from gcs_planner.link.launch import Launch
from gcs_planner.link.others import OtherStations
from gcs_planner.link.remaining import Progress, read_nav_params
from gcs_planner.link.streams import StreamKeeper
from gcs_planner.mission.energy_plan import EnergyPlan
from gcs_planner.mission.flight_time import WpNavParams
from gcs_planner.mission.model import Mission
from gcs_planner.mission.sortie_energy import default_energy_plan


class MissionFlight:
    """Fly the mission already uploaded (and verified) on ``link``'s vehicle."""

    def __init__(self, link: VehicleLink, mission: Mission, options: FlightOptions | None = None,
                 echo: Callable[[str], None] = print) -> None:
        self.link, self.mission = link, mission
        self.options = options or FlightOptions()
        self.echo = echo
        self.cmd = Commander(link, retries=self.options.command_retries)
        self.nav_params: WpNavParams | None = None  #: the vehicle's, read by fly()
        self.state = FlightState()
        self.log = CrewLog(echo, self.state)
        #: called with (flight, watch) at every look while the vehicle is armed and heard;
        #: the place for monitors of the flight (they report through ``flight.log.event``)
        self.step_hooks: list[Callable[[MissionFlight, Watch], None]] = []
        self.keeper = StreamKeeper(link)
        self.clock = VehicleClock(link)
        self.others = OtherStations(link, self.log.on_other)
        self._texts = link.subscribe(("STATUSTEXT",), self.log.on_text)
        self.launch = Launch(link, mission, self.options, self.cmd, self.log, self.keeper, self.state,
                             self._energy)
        self.monitor_part = FlightMonitor(link, mission, self.options, self.cmd, self.log, self.keeper,
                                          self.clock, self.others, self.state, self._energy,
                                          lambda: self.nav_params, self.step_hooks, self)
        self.interrupts = FlightInterrupts(link, mission, self.options, self.cmd, self.log, self.state,
                                           self.monitor_part)

    @property
    def events(self) -> list[str]:
        """What the crew was told of the flight so far (flight.json's events)."""
        return self.log.events

    @property
    def texts(self) -> list[str]:
        """Every STATUSTEXT of the vehicle so far, whole."""
        return self.log.texts

    @property
    def energy_plan(self) -> EnergyPlan:
        """The plan's energy (the default powers' for a mission planned without one)."""
        if self.options.energy is None:
            self.options = replace(self.options, energy=default_energy_plan(self.mission, self.nav_params))
        assert self.options.energy is not None
        return self.options.energy

    @property
    def reserve(self) -> float:
        """The reserve, a fraction of the pack: the option, else the plan's."""
        r = self.options.battery_reserve
        return self.energy_plan.reserve if r is None else r

    def _energy(self) -> tuple[EnergyPlan, float]:
        return self.energy_plan, self.reserve

    def wait_ready(self) -> None:
        """GPS fix, home, position, the home and energy checks, then arm (:class:`Launch`)."""
        self.launch.wait_ready()

    def start(self) -> None:
        """MAV_CMD_MISSION_START; the vehicle switches to AUTO and takes off."""
        self.launch.start()

    def monitor(self) -> FlightResult:
        """Follow the flight until the vehicle disarms (or the link is lost for good)."""
        return self.monitor_part.run()

    def request_interrupt(self, signum: int = signal.SIGINT) -> None:
        """From another thread (a fleet's Ctrl-C): the flight's own thread acts at its next
        look as on a Ctrl-C of its own (RTL or hold, recorded to the landing)."""
        self.state.asked_interrupts.append(signum)

    def command_mode(self, name: str, timeout: float = 5.0) -> bool:
        """Ask for a mode as ours in the air (:meth:`Launch.command_mode`)."""
        return self.launch.command_mode(name, timeout)

    def interrupt(self) -> bool:
        """Ask for RTL or hold per ``on_interrupt``; True if acknowledged."""
        return self.interrupts.request()

    def fly(self) -> FlightResult:
        """wait_ready, start and monitor; Ctrl-C / SIGTERM requests RTL or hold and records
        until the vehicle disarms (a second one stops at once), returning INTERRUPTED."""
        start = time.monotonic()
        try:
            try:
                self.nav_params = read_nav_params(self.link)
                est = Progress(self.mission, self.nav_params).estimate.total_s
                source = ("the vehicle's WPNAV parameters" if self.link.autopilot is Autopilot.ARDUPILOT
                          else "ArduCopter's default WPNAV parameters")
                self.echo(f"estimated flight time {est:.0f} s (vehicle time, from {source})")
                self.wait_ready()
                self.start()
                self.monitor_part.new_watch()
                return self.monitor()
            except KeyboardInterrupt as exc:
                return self.interrupts.after(exc, start)
        finally:
            self.close()

    def close(self) -> None:
        """Stop listening (idempotent)."""
        for part in (self._texts, self.keeper, self.clock, self.others):
            part.close()



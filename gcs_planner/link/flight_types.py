"""What a flight is asked to do and how it ended: :class:`FlightOptions`,
:class:`FlightOutcome`, :class:`FlightResult` (flight.json), :class:`FlightInterrupted`.

Imported from :mod:`gcs_planner.link.flight`, which re-exports them.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from gcs_planner.analysis.coverage import Coverage
from gcs_planner.errors import FlightError
from gcs_planner.mission.energy_plan import EnergyPlan


class FlightOutcome(str, enum.Enum):
    """How a flight ended."""

    COMPLETED = "completed"  #: flew the mission, landed and disarmed, seen throughout
    FAILSAFE = "failsafe"  #: the vehicle changed mode by itself and landed
    INTERRUPTED = "interrupted"  #: Ctrl-C / SIGTERM: RTL or hold was requested
    LINK_LOST = "link_lost"  #: no heartbeat for longer than reconnect_timeout
    TIMEOUT = "timeout"  #: the flight took longer than max_duration
    TAKEN_OVER = "taken_over"  #: another ground station changed the mode or the mission
    BLIND = "blind"  #: landed and disarmed, seen for under 5 % of the flight (analysis.coverage.MIN_SEEN)


@dataclass(frozen=True)
class PreflightWaits:
    """How long the pre-arm checks wait for answers a vehicle may never give (wall s).

    A vehicle without a battery monitor sends no SYS_STATUS, ArduPilot stays silent about
    a parameter it does not have and about CAMERA_CAPTURE_STATUS without a camera, so
    each of these waits runs out on such a vehicle before it is armed.
    """

    battery_s: float = 3.0  #: SYS_STATUS (the remaining charge)
    param_s: float = 1.0  #: each parameter read (BATT_CAPACITY, the battery failsafe's, FS_GCS_ENABLE)
    image_count_s: float = 3.0  #: CAMERA_CAPTURE_STATUS (the photo count before the flight)
    arm_retry_s: float = 0.5  #: between arm commands the vehicle refused


@dataclass(frozen=True)
class FlightOptions:
    """Flight behaviour; times in wall seconds."""

    on_interrupt: str = "rtl"  #: "rtl" or "hold"
    ready_timeout: float = 120.0  #: until GPS fix, home, position and a successful arm
    link_timeout: float = 3.0  #: heartbeat silence reported as a lost link
    #: give up after this much silence; None: listen until the vehicle is seen landed and
    #: disarmed (with FS_GCS_ENABLE=0 it flies its mission on without us)
    reconnect_timeout: float | None = None
    max_duration: float = 3600.0
    battery_low_pct: int = 20
    #: fraction of the pack kept unused at landing (refuse to arm below); None: the plan's,
    #: the reserve the mission (and its sorties) were sized with
    battery_reserve: float | None = None
    #: the mission's energy as ``plan`` recorded it (the pack when the vehicle does not give
    #: BATT_CAPACITY and its voltage); None: the default powers' (a bare mission file)
    energy: EnergyPlan | None = None
    progress_period: float = 1.0
    max_home_offset: float = 50.0  #: m, vehicle home/position vs the planned home (inf: off)
    #: COMMAND_LONG re-sends (mode, arm, start, RTL): at 30 % loss each way a command and
    #: its ACK get through with p = 0.49, so 3 re-sends failed one flight in 15
    command_retries: int = 8
    #: the pre-arm checks' waits for answers (:class:`PreflightWaits`)
    preflight: PreflightWaits = PreflightWaits()


@dataclass(frozen=True)
class FlightResult:
    """The end of a flight (flight.json)."""

    outcome: FlightOutcome
    wall_seconds: float
    vehicle_seconds: float  #: NaN when the vehicle's clock never reached us
    last_item: int  #: wire seq of the last item the vehicle was seen flying (-1: none)
    items_total: int  #: items on the wire (ArduPilot's home included)
    events: tuple[str, ...] = field(default=())
    #: link outages: start (flight vehicle time, s, when known), duration (wall s), cause
    #: ("closed": the connection went down; "silent": no heartbeat for the link timeout)
    outages: tuple[dict, ...] = field(default=())
    last_item_title: str = ""  #: the last item in the mission's own numbering, e.g. "item 12 of 243 (...)"
    mission_complete: bool = False  #: the vehicle said its mission was complete
    coverage: Coverage | None = None  #: position samples against the flight's span
    signal: int | None = None  #: the signal that interrupted the flight
    left_in_air: bool = False  #: we stopped listening while the vehicle was still armed
    other_stations: tuple[str, ...] = field(default=())  #: other ground stations heard


class FlightInterrupted(FlightError):
    """Ctrl-C / SIGTERM during ``fly``: exit 128 + the signal (130, 143), after the logs."""

    def __init__(self, message: str, signum: int) -> None:
        super().__init__(message)
        self.exit_code = 128 + signum

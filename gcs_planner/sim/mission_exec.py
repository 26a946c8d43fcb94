"""Mission execution as ArduCopter's AP_Mission and ModeAuto do it.

One NAV command is active at a time. When it starts, the first DO command between the
previous NAV command and it starts too, and the rest of those DO commands follow one
per tick, each once the one before it is verified (CONDITION_YAW and CONDITION_DELAY
hold back later DO items, never the NAV item). Unknown commands are reported with a
STATUSTEXT and skipped. Each completed item emits :class:`MissionItemReached`, except
NAV_LAND (the vehicle disarms, as ArduCopter does); a change of the active NAV item
emits :class:`MissionCurrent`; each started item a "Mission: N Name" STATUSTEXT.

Altitude frames: relative (3, 6) as is; AMSL (0, 5, and 2 for positional items) minus
the home altitude; terrain (11) is treated as relative (the simulated world is flat).
Latitude and longitude 0 mean "here", altitude 0 means "the current altitude".
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from typing import Sequence

from gcs_planner.geo import heading_to_yaw, wrap_360, yaw_to_heading
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.scurve import axis_limit, leg
from gcs_planner.sim.body import Body
from gcs_planner.sim.events import (
    SEVERITY_INFO,
    SEVERITY_WARNING,
    MissionCurrent,
    MissionItemReached,
    StatusText,
)
from gcs_planner.sim.guidance import Task, YawMode
from gcs_planner.sim.wpnav import Vec


class Cmd(enum.IntEnum):
    """MAV_CMD values the simulated copter executes."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    NAV_SPLINE_WAYPOINT = 82
    CONDITION_DELAY = 112
    CONDITION_YAW = 115
    DO_CHANGE_SPEED = 178
    DO_SET_ROI_LOCATION = 195
    DO_SET_ROI_NONE = 197
    DO_SET_ROI = 201
    DO_DIGICAM_CONTROL = 203
    DO_MOUNT_CONTROL = 205
    DO_SET_CAM_TRIGG_DIST = 206
    DO_GIMBAL_MANAGER_PITCHYAW = 1000
    IMAGE_START_CAPTURE = 2000
    IMAGE_STOP_CAPTURE = 2001


#: Names in ArduPilot's "Mission: N Name" messages.
CMD_NAMES = {
    Cmd.NAV_WAYPOINT: "WP", Cmd.NAV_LOITER_UNLIM: "LoitUnlim", Cmd.NAV_LOITER_TIME: "LoitTime",
    Cmd.NAV_RETURN_TO_LAUNCH: "RTL", Cmd.NAV_LAND: "Land", Cmd.NAV_TAKEOFF: "Takeoff",
    Cmd.NAV_SPLINE_WAYPOINT: "SplineWP", Cmd.CONDITION_DELAY: "CondDelay",
    Cmd.CONDITION_YAW: "CondYaw", Cmd.DO_CHANGE_SPEED: "ChangeSpeed",
    Cmd.DO_SET_ROI_LOCATION: "SetROI", Cmd.DO_SET_ROI_NONE: "SetROINone",
    Cmd.DO_SET_ROI: "SetROI", Cmd.DO_DIGICAM_CONTROL: "DigiCamCtrl",
    Cmd.DO_MOUNT_CONTROL: "MountControl", Cmd.DO_SET_CAM_TRIGG_DIST: "CamTrigDist",
    Cmd.DO_GIMBAL_MANAGER_PITCHYAW: "GimbalPitchYaw",
    Cmd.IMAGE_START_CAPTURE: "ImageStartCapture", Cmd.IMAGE_STOP_CAPTURE: "ImageStopCapture",
}
_WAYPOINTS = (Cmd.NAV_WAYPOINT, Cmd.NAV_SPLINE_WAYPOINT)
_AMSL_FRAMES = (0, 2, 5)
_NAV_LAST = 95  # MAV_CMD_NAV_LAST: commands below are navigation commands


def is_nav(command: int) -> bool:
    """True for navigation commands (ArduPilot's is_nav_cmd)."""
    return command < _NAV_LAST


def supported(command: int) -> bool:
    """True if the simulated copter executes ``command``."""
    return command in Cmd._value2member_map_


class MissionExecutor:
    """Runs a mission on a :class:`~gcs_planner.sim.body.Body`.

    Parameters
    ----------
    body
        What the executor reads (position, clock) and steers (guidance, take-off).
    do_command
        Runs one DO / CONDITION item (:func:`gcs_planner.sim.do_items.execute`);
        False when the vehicle does not know it.
    disarm
        Disarms the vehicle (after a mission that ends on the ground).
    """

    def __init__(self, body: Body, do_command: Callable[[MissionItem, "MissionExecutor"], bool],
                 disarm: Callable[[], None]) -> None:
        self.v = body
        self._do_command, self._disarm = do_command, disarm
        self.items: list[MissionItem] = []
        self.first = 1  # index of the first executable item (1: seq 0 is home)
        self.current = 1  # the active (or next to start) NAV item
        self.running = False
        self.complete = False
        self._do: int | None = None  # active DO item
        self._do_next = 0  # where to look for the next DO item
        self._do_limit = 0  # DO items before this index belong to the active NAV item
        self._reached_at: float | None = None
        self._arrived_at: float | None = None  # when a stop was first reached (settling)
        self._delay_until = 0.0
        self._fast = False

    # -- mission management ---------------------------------------------------
    def set_mission(self, items: Sequence[MissionItem], has_home_item: bool) -> None:
        """Replace the mission (stops it); ``items[i]`` has seq ``i``."""
        self.items = [it.with_seq(i) for i, it in enumerate(items)]
        self.first = 1 if has_home_item else 0
        self.running = self.complete = False
        self.current = self.first

    @property
    def total(self) -> int:
        """Number of items, home included."""
        return len(self.items)

    @property
    def has_commands(self) -> bool:
        """True when there is something to fly."""
        return len(self.items) > self.first

    def set_current(self, seq: int) -> bool:
        """Make ``seq`` the next item (restarting there if the mission is running)."""
        if not self.first <= seq < len(self.items):
            return False
        self.current = seq
        self.complete = False  # a finished mission set to an item is ready to run again
        self._emit_current()
        if self.running:
            self._start_nav_from(seq)
        return True

    def reset(self) -> None:
        """Back to the first item (ArduPilot resets the mission on disarm).

        ``complete`` stays as it was: the firmware goes on reporting a finished mission
        as COMPLETE after it disarms, until the mission starts again or changes.
        """
        self.running = False
        if self.current != self.first:
            self.current = self.first
        self.v.emit(MissionCurrent(0, self.total))

    def start_or_resume(self) -> None:
        """Run from the current item (the first one after a completed mission)."""
        if self.complete:
            self.current = self.first
        self.running, self.complete = True, False
        self._start_nav_from(self.current)

    def stop(self) -> None:
        """Pause (mode left AUTO); the current item is kept for a resume."""
        self.running = False

    # -- the tick ---------------------------------------------------------------
    def update(self) -> None:
        """One mission tick: verify and advance the NAV item, then the DO items."""
        if not self.running:
            return
        item = self.items[self.current]
        if self._verify_nav(item):
            if item.command != Cmd.NAV_LAND:
                self.v.emit(MissionItemReached(item.seq))
            self._start_nav_from(self.current + 1)
            if not self.running:
                return
        if self._do is not None:
            if self._verify_do(self.items[self._do]):
                self.v.emit(MissionItemReached(self._do))
                self._do = None
        elif self._do_next < self._do_limit:
            self._start_do(self._do_next)

    def _start_nav_from(self, index: int) -> None:
        """Start the next NAV item at or after ``index``, and its first DO item."""
        self._do = None
        self._do_next = index
        while index < len(self.items):
            item = self.items[index]
            if is_nav(item.command) and supported(item.command):
                self._do_limit = index
                if self._do_next < index:
                    self._start_do(self._do_next)
                self.current = index
                self._emit_current()
                self._announce(item)
                try:
                    self._start_nav(item)
                except ValueError as err:  # a bad item must not stop the vehicle
                    self.v.emit(StatusText(SEVERITY_WARNING, f"Skipping {err}"))
                    index += 1
                    continue
                return
            index += 1
        self._do_limit = len(self.items)
        self._finish()

    def _finish(self) -> None:
        self.running, self.complete = False, True
        self.current = self.first
        self.v.emit(StatusText(SEVERITY_INFO, "Mission complete"))
        # as ArduCopter: disarm on the ground, else hold where the mission ended
        if self.v.landed:
            if self.v.armed:
                self._disarm()
        elif self.v.guidance.task is not Task.HOLD:
            self.v.guidance.hold(self.v.position)

    def _announce(self, item: MissionItem) -> None:
        name = CMD_NAMES.get(Cmd(item.command), str(item.command))
        self.v.emit(StatusText(SEVERITY_INFO, f"Mission: {item.seq} {name}"))

    def _emit_current(self) -> None:
        self.v.emit(MissionCurrent(self.current, self.total))

    # -- locations ----------------------------------------------------------------
    def location(self, item: MissionItem, default: Vec) -> Vec:
        """An item's position in local ENU (m); 0 lat/lon or 0 alt mean ``default``'s.

        Raises ValueError for a latitude / longitude out of range or a NaN altitude.
        """
        if not (abs(item.lat) <= 90.0 and abs(item.lon) <= 180.0 and math.isfinite(item.z)):
            raise ValueError(f"item {item.seq}: bad location")
        if item.x == 0 and item.y == 0:
            e, n = default[0], default[1]
        else:
            enu = self.v.frame.to_enu(item.lat, item.lon, self.v.home.alt)
            e, n = float(enu[0]), float(enu[1])
        if item.z == 0.0 and item.command != Cmd.NAV_LAND:
            up = default[2]
        elif item.frame in _AMSL_FRAMES:
            up = item.z - self.v.home.alt
        else:  # relative (3, 6) and terrain (11, flat world)
            up = item.z
        return (e, n, up)

    # -- NAV items ------------------------------------------------------------------
    def _start_nav(self, item: MissionItem) -> None:
        v, g = self.v, self.v.guidance
        here = v.position
        self._reached_at = None
        self._arrived_at = None
        self._fast = False
        c = item.command
        if c == Cmd.NAV_TAKEOFF:
            alt = item.z - v.home.alt if item.frame in _AMSL_FRAMES else item.z
            v.begin_flight()
            g.takeoff(here, max(alt, here[2]), self.v.config.control.takeoff_spool_s)
        elif c in _WAYPOINTS or c in (Cmd.NAV_LOITER_TIME, Cmd.NAV_LOITER_UNLIM):
            self._start_waypoint(item)
        elif c == Cmd.NAV_LAND:
            if item.x == 0 and item.y == 0:
                g.land(here)
            else:
                dest = self.location(item, here)
                g.goto((dest[0], dest[1], here[2]))
        elif c == Cmd.NAV_RETURN_TO_LAUNCH:
            g.rtl(here)

    def _start_waypoint(self, item: MissionItem) -> None:
        v, g = self.v, self.v.guidance
        v.begin_flight()
        start = g.nav.dest if g.task in (Task.GOTO, Task.TAKEOFF, Task.HOLD) else v.position
        dest = self.location(item, start)
        cut = 0.0
        nxt = self._next_nav(self.current + 1)
        if item.command in _WAYPOINTS and item.param1 <= 0.0 and nxt is not None \
                and nxt.command in _WAYPOINTS:
            # A fast waypoint: as WPNav, the next leg's S-curve starts while this one brakes.
            cut = 0.5 * min(self._ramp_s(g.nav.pos, dest), self._ramp_s(dest, self.location(nxt, dest)))
            self._fast = True
        if g.yaw_mode is not YawMode.ROI:
            g.set_yaw_default()
        g.goto(dest, cut=cut)

    def _ramp_s(self, a: Vec, b: Vec) -> float:
        """Seconds of the acceleration ramp of a rest-to-rest S-curve leg from ``a`` to ``b``."""
        n = math.dist(a, b)
        u = _unit(a, b)
        if u is None or n <= 1e-6:
            return 0.0
        lim = self.v.guidance.limits()
        h = math.hypot(u[0], u[1])
        speed = axis_limit(h, u[2], lim.speed_xy, lim.speed_up, lim.speed_dn)
        accel = axis_limit(h, u[2], lim.accel_xy, lim.accel_z, lim.accel_z)
        return leg(n, speed, accel, lim.jerk, lim.input_tc).ramp.duration

    def _next_nav(self, index: int) -> MissionItem | None:
        for item in self.items[index:]:
            if is_nav(item.command) and supported(item.command):
                return item
        return None

    def _verify_nav(self, item: MissionItem) -> bool:
        v, g = self.v, self.v.guidance
        c = item.command
        if c == Cmd.NAV_TAKEOFF:
            return g.arrived(v.position, min(1.0, v.wp_radius))
        if c in (Cmd.NAV_LAND, Cmd.NAV_RETURN_TO_LAUNCH):
            if c == Cmd.NAV_LAND and g.task is Task.GOTO and g.arrived(v.position, v.wp_radius):
                g.land(v.position)
            return v.landed
        if c == Cmd.NAV_LOITER_UNLIM:
            self._hold_reached(item)
            return False
        return self._hold_reached(item) and v.time_s - self._reached_at >= item.param1

    def _hold_reached(self, item: MissionItem) -> bool:
        """True once the vehicle has reached the item's point (announced once)."""
        if self._reached_at is None:
            g, v = self.v.guidance, self.v
            done = g.nav.leg_done if self._fast else g.arrived(v.position, v.wp_radius)
            if not done:
                self._arrived_at = None
                return False
            if not self._fast:
                # The firmware counts a stop reached a moment after arriving (measured).
                self._arrived_at = v.time_s if self._arrived_at is None else self._arrived_at
                if v.time_s - self._arrived_at < v.config.control.stop_settle_s:
                    return False
            self._reached_at = v.time_s
            v.emit(StatusText(SEVERITY_INFO, f"Reached command #{item.seq}"))
        return True

    # -- DO items -------------------------------------------------------------------
    def _start_do(self, index: int) -> None:
        """Start the DO item at ``index`` (skipping unsupported ones)."""
        self._do_next = index + 1
        item = self.items[index]
        if not supported(item.command) or is_nav(item.command):
            self.v.emit(StatusText(SEVERITY_WARNING,
                                   f"Skipping unsupported command {item.command}"))
            return
        self._announce(item)
        self._do = index
        if not self._do_command(item, self):
            self.v.emit(StatusText(SEVERITY_WARNING, f"Skipping bad command #{item.seq}"))
        if item.command == Cmd.CONDITION_DELAY:
            self._delay_until = self.v.time_s + max(0.0, item.param1)

    def _verify_do(self, item: MissionItem) -> bool:
        if item.command == Cmd.CONDITION_YAW:
            g = self.v.guidance
            g.yaw_mode = YawMode.FIXED  # a new waypoint may have taken yaw back
            return g.yaw_reached(self.v.yaw)
        if item.command == Cmd.CONDITION_DELAY:
            return self.v.time_s >= self._delay_until
        return True

    def condition_yaw(self, item: MissionItem) -> None:
        """CONDITION_YAW: param1 angle, param2 rate (deg/s), param3 dir, param4 relative."""
        g = self.v.guidance
        if not math.isfinite(item.param1):
            return
        rate = math.radians(abs(item.param2)) if math.isfinite(item.param2) else 0.0
        if item.param4:  # relative: param3 -1 counter-clockwise, else clockwise
            cw = -1.0 if item.param3 < 0 else 1.0
            start = g.yaw_goal if g.yaw_mode is YawMode.FIXED else self.v.yaw
            heading = yaw_to_heading(start) + cw * item.param1
            g.set_yaw_fixed(heading_to_yaw(wrap_360(heading)), rate,
                            turn=-cw * math.radians(item.param1))
        else:
            g.set_yaw_fixed(heading_to_yaw(wrap_360(item.param1)), rate)


def _unit(a: Vec, b: Vec) -> Vec | None:
    d = (b[0] - a[0], b[1] - a[1], b[2] - a[2])
    n = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    return None if n < 1e-6 else (d[0] / n, d[1] / n, d[2] / n)

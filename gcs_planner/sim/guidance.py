"""Guidance: the flight behaviours modes and missions are built from, and auto-yaw.

Take-off (vertical climb), go-to a point (a WPNAV leg, optionally cutting the corner
into the next leg), hold, land (WPNAV_SPEED_DN above LAND_ALT_LOW, LAND_SPEED below),
and return-to-launch (climb to RTL_ALT, fly home, loiter RTL_LOIT_TIME, land). Yaw is
chosen as ArduCopter's auto-yaw does: hold, face the next waypoint (WP_YAW_BEHAVIOR),
a fixed heading (CONDITION_YAW), or look at a region of interest.
"""

from __future__ import annotations

import enum
import math

from gcs_planner.sim.airframe import ParamTable
from gcs_planner.sim.control import Setpoint, wrap_pi
from gcs_planner.sim.wpnav import NavLimits, NavState, Vec, WpNav


class YawMode(enum.Enum):
    """Auto-yaw modes (ArduCopter's AutoYaw)."""

    HOLD = "hold"
    LOOK_AT_NEXT_WP = "look_at_next_wp"
    FIXED = "fixed"
    ROI = "roi"


class Task(enum.Enum):
    """The behaviour guidance is executing."""

    IDLE = "idle"  #: on the ground, motors at idle or stopped
    HOLD = "hold"
    TAKEOFF = "takeoff"
    GOTO = "goto"
    LAND = "land"
    RTL = "rtl"


class RtlStage(enum.Enum):
    """Stages of return-to-launch."""

    CLIMB = "climb"
    RETURN = "return"
    LOITER = "loiter"
    LAND = "land"


class Guidance:
    """Turns behaviours into setpoints for the cascade."""

    def __init__(self, params: ParamTable, default_slew: float, leash: float = 3.0) -> None:
        self.params = params
        self.leash = leash
        self.nav = WpNav()
        self.task = Task.IDLE
        self.rtl_stage = RtlStage.CLIMB
        self.yaw_mode = YawMode.HOLD
        self.yaw_target = 0.0  # ENU rad, what the cascade is asked for now
        self.yaw_goal = 0.0  # ENU rad, where a fixed yaw (CONDITION_YAW) ends
        self._turn_left: float | None = None  # rad still to turn (long fixed-yaw turns)
        self._turn_last: float | None = None
        self.yaw_slew = default_slew  # rad/s
        self.default_slew = default_slew
        self.roi: Vec | None = None
        self.speed_xy: float | None = None  # m/s, DO_CHANGE_SPEED override
        self.speed_up: float | None = None
        self.speed_dn: float | None = None
        self._loiter_until = 0.0
        self._leg_yaw: float | None = None
        self._capture_yaw = True  # HOLD: take the heading at the next update

    # -- limits ---------------------------------------------------------------
    def limits(self) -> NavLimits:
        """Leg limits from the parameter table and any DO_CHANGE_SPEED overrides."""
        P = self.params
        xy = self.speed_xy if self.speed_xy is not None else P.si("WPNAV_SPEED")
        up = self.speed_up if self.speed_up is not None else P.si("WPNAV_SPEED_UP")
        dn = self.speed_dn if self.speed_dn is not None else P.si("WPNAV_SPEED_DN")
        # ArduPilot's lower bounds (WPNAV_SPEED >= 20 cm/s, climb/descent >= 10 cm/s).
        return NavLimits(
            speed_xy=max(0.2, xy), speed_up=max(0.1, up), speed_dn=max(0.1, abs(dn)),
            accel_xy=max(0.5, P.si("WPNAV_ACCEL")),
            accel_z=max(0.5, P.si("WPNAV_ACCEL_Z")),
            leash=self.leash,
            jerk=max(0.1, P.values.get("WPNAV_JERK", 1.0)),
            input_tc=max(0.05, P.values.get("ATC_INPUT_TC", 0.15)),
        )

    # -- behaviours -----------------------------------------------------------
    def idle(self, pos: Vec) -> None:
        """On the ground: nothing to track."""
        self.task = Task.IDLE
        self.nav.hold(pos)

    def hold(self, pos: Vec) -> None:
        """Hover at ``pos``."""
        self.task = Task.HOLD
        self.nav.hold(pos)

    def takeoff(self, pos: Vec, alt: float, spool_s: float = 0.0) -> None:
        """Climb vertically from ``pos`` to height ``alt`` (m above home) after ``spool_s`` s."""
        self.task = Task.TAKEOFF
        self.nav.hold(pos)
        self.nav.start_leg((pos[0], pos[1], alt), self.limits(), delay=spool_s)
        self.set_yaw_hold()

    def goto(self, dest: Vec, v_end: float = 0.0, face: bool = True, cut: float = 0.0) -> None:
        """Fly a leg from the current target to ``dest``; ``v_end`` > 0 cuts the corner at
        that speed, ``cut`` > 0 blends S-curves into the next leg (WpNav.start_leg)."""
        self.task = Task.GOTO
        self.nav.start_leg(dest, self.limits(), v_end, cut=cut)
        d = (dest[0] - self.nav.origin[0], dest[1] - self.nav.origin[1])
        self._leg_yaw = math.atan2(d[1], d[0]) if math.hypot(*d) > 1.0 else None
        if face and self.yaw_mode is YawMode.HOLD:
            self.yaw_mode = YawMode.LOOK_AT_NEXT_WP

    def land(self, pos: Vec) -> None:
        """Descend at ``pos`` (horizontal) until the landing detector fires."""
        self.task = Task.LAND
        self.nav.descend(pos, self._land_rate(pos[2]))

    def rtl(self, pos: Vec) -> None:
        """Return to launch from ``pos``: climb, return, loiter, land."""
        self.task = Task.RTL
        self.rtl_stage = RtlStage.CLIMB
        alt = max(pos[2], self.params.si("RTL_ALT"))
        self.nav.hold(pos)
        self.nav.start_leg((pos[0], pos[1], alt), self.limits())
        self.set_yaw_hold()

    # -- yaw ------------------------------------------------------------------
    def set_yaw_hold(self) -> None:
        """Keep the current heading."""
        self.yaw_mode = YawMode.HOLD
        self.yaw_slew = self.default_slew
        self._capture_yaw = True

    def set_yaw_default(self) -> None:
        """Auto-yaw per WP_YAW_BEHAVIOR (0: hold, else face the next waypoint)."""
        if self.roi is not None:
            self.yaw_mode = YawMode.ROI
        elif int(self.params.values["WP_YAW_BEHAVIOR"]) == 0:
            self.yaw_mode = YawMode.HOLD
        else:
            self.yaw_mode = YawMode.LOOK_AT_NEXT_WP
        self.yaw_slew = self.default_slew

    def set_yaw_fixed(self, yaw: float, rate: float, turn: float | None = None) -> None:
        """Turn to ENU ``yaw`` (rad) at ``rate`` rad/s (0: the default slew).

        ``turn`` (rad, positive counter-clockwise) asks for that exact rotation, which
        may exceed half a turn; None turns the short way.
        """
        self.yaw_mode = YawMode.FIXED
        self.yaw_goal = self.yaw_target = yaw
        self.yaw_slew = rate if rate > 0.0 else self.default_slew
        self._turn_left = turn
        self._turn_last: float | None = None

    def _fixed_yaw(self, yaw_now: float) -> float:
        """Target for a fixed yaw; a long turn is fed a quarter turn ahead at a time."""
        left = self._turn_left
        if left is None:
            return self.yaw_goal
        if self._turn_last is not None:
            left -= wrap_pi(yaw_now - self._turn_last)
        self._turn_last = yaw_now
        if abs(left) < math.pi / 2:  # close enough for the short way to be the right way
            self._turn_left = None
            return self.yaw_goal
        self._turn_left = left
        return wrap_pi(yaw_now + math.copysign(math.pi / 2, left))

    def set_roi(self, roi: Vec | None) -> None:
        """Look at ``roi`` (ENU m), or stop looking (None)."""
        self.roi = roi
        if roi is not None:
            self.yaw_mode = YawMode.ROI
        elif self.yaw_mode is YawMode.ROI:
            self.set_yaw_default()

    def _yaw(self, pos: Vec, yaw_now: float) -> float:
        if self.yaw_mode is YawMode.ROI and self.roi is not None:
            dx, dy = self.roi[0] - pos[0], self.roi[1] - pos[1]
            if math.hypot(dx, dy) > 0.5:
                self.yaw_target = math.atan2(dy, dx)
        elif self.yaw_mode is YawMode.LOOK_AT_NEXT_WP:
            moving = self.task in (Task.GOTO, Task.RTL) and not self.nav.leg_done
            if moving and self._leg_yaw is not None:
                self.yaw_target = self._leg_yaw
        elif self.yaw_mode is YawMode.FIXED:
            self.yaw_target = self._fixed_yaw(yaw_now)
        elif self.yaw_mode is YawMode.HOLD and (self._capture_yaw or self.task is Task.IDLE):
            self.yaw_target = yaw_now
            self._capture_yaw = False
        return self.yaw_target

    # -- update ---------------------------------------------------------------
    def update(self, dt: float, now: float, pos: Vec, yaw_now: float) -> Setpoint:
        """Advance the active behaviour and return the cascade's setpoint."""
        if self.task is Task.RTL:
            self._rtl_update(now, pos)
        if self.descending:
            self.nav.sink_rate = self._land_rate(pos[2])
        self.nav.update(dt, pos)
        n = self.nav
        return Setpoint(pos=n.pos, vel=n.vel, acc=n.acc, yaw=self._yaw(pos, yaw_now),
                        yaw_slew=self.yaw_slew)

    def arrived(self, pos: Vec, radius: float) -> bool:
        """True when the target is at its destination and the vehicle within ``radius``."""
        return self.nav.leg_done and math.dist(pos, self.nav.dest) <= radius

    def yaw_reached(self, yaw_now: float, tol_rad: float = math.radians(2.0)) -> bool:
        """True when the heading is within ``tol_rad`` of the fixed-yaw goal."""
        return self._turn_left is None and abs(wrap_pi(self.yaw_goal - yaw_now)) <= tol_rad

    def _land_rate(self, z: float) -> float:
        P = self.params
        high = P.si("LAND_SPEED_HIGH") or P.si("WPNAV_SPEED_DN")
        low = max(0.1, P.si("LAND_SPEED"))
        return high if z > P.si("LAND_ALT_LOW") else low

    def _rtl_update(self, now: float, pos: Vec) -> None:
        nav, radius = self.nav, max(0.5, self.params.si("WPNAV_RADIUS"))
        if self.rtl_stage is RtlStage.CLIMB and self.arrived(pos, radius):
            self.rtl_stage = RtlStage.RETURN
            self.nav.start_leg((0.0, 0.0, nav.dest[2]), self.limits())
            d = (-nav.origin[0], -nav.origin[1])
            self._leg_yaw = math.atan2(d[1], d[0]) if math.hypot(*d) > 1.0 else None
            if int(self.params.values["WP_YAW_BEHAVIOR"]) in (1, 3):
                self.yaw_mode = YawMode.LOOK_AT_NEXT_WP
        elif self.rtl_stage is RtlStage.RETURN and self.arrived(pos, radius):
            self.rtl_stage = RtlStage.LOITER
            self._loiter_until = now + self.params.values["RTL_LOIT_TIME"] / 1000.0
        elif self.rtl_stage is RtlStage.LOITER and now >= self._loiter_until:
            self.rtl_stage = RtlStage.LAND
            self.nav.descend(nav.dest, self._land_rate(pos[2]))

    @property
    def descending(self) -> bool:
        """True while the target sinks toward the ground (land, or RTL's last stage)."""
        return self.nav.state is NavState.DESCEND

"""The per-firmware item choices of a mission: what ArduPilot and PX4 each get at a
viewpoint, between viewpoints and at the start, and the placer that turns route ENU
positions into the mission's altitude frame. :mod:`.flavours` builds missions with them;
:mod:`.move_items` (photos taken on the move) uses the ArduPilot encoder and the placer.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from gcs_planner.geo import LocalFrame, wrap_360
from gcs_planner.mission import builders as b
from gcs_planner.mission.items import MissionItem
from gcs_planner.autopilot import Autopilot
from gcs_planner.routing.route import Route, Viewpoint


class HeadingMode(str, enum.Enum):
    """ArduPilot only: how the camera heading is set at a viewpoint."""

    ROI = "roi"  #: DO_SET_ROI_LOCATION at the target (also aims a configured mount)
    YAW = "yaw"  #: CONDITION_YAW to the viewpoint's absolute heading


@dataclass(frozen=True)
class Placer:
    """Turns route ENU positions into (lat, lon, alt) in the mission's altitude frame."""

    frame: LocalFrame
    item_frame: int  #: b.RELATIVE_FRAME or b.AMSL_FRAME

    def place(self, enu: tuple[float, float, float]) -> tuple[float, float, float]:
        """Latitude, longitude (deg) and altitude (m, in ``item_frame``) of an ENU point."""
        g = self.frame.to_geodetic(enu)
        return g.lat, g.lon, self.alt(g.alt - self.frame.origin.alt)

    def alt(self, above_home: float) -> float:
        """An altitude above home expressed in ``item_frame``."""
        if self.item_frame == b.AMSL_FRAME:
            return self.frame.origin.alt + above_home
        return above_home


class ArduPilotEncoder:
    """Item choices for ArduPilot (Copter)."""

    flavour = Autopilot.ARDUPILOT

    def __init__(self, heading: HeadingMode) -> None:
        self.heading = heading

    def preamble(self, placer: Placer, route: Route) -> list[MissionItem]:
        """Home at seq 0, take-off, cruise speed."""
        home = placer.frame.origin
        return [b.home_item(home.lat, home.lon, home.alt),
                b.nav_takeoff(placer.alt(route.takeoff_alt), placer.item_frame,
                              home.lat, home.lon, yaw_deg=0.0),
                b.do_change_speed(route.cruise_speed)]

    def approach(self, vp: Viewpoint, placer: Placer) -> list[MissionItem]:
        """Heading and gimbal items that act while flying to ``vp``."""
        mount = b.do_mount_control(vp.gimbal_pitch_deg)
        if self.heading is HeadingMode.ROI:
            lat, lon, alt = placer.place(vp.target_point)
            return [mount, b.do_set_roi_location(lat, lon, alt, placer.item_frame)]
        return [mount, b.condition_yaw(vp.heading_deg)]

    def arrive(self, vp: Viewpoint, lat: float, lon: float, alt: float,
               frame: int) -> MissionItem:
        """The NAV_WAYPOINT at the viewpoint (ArduCopter ignores its yaw, so 0)."""
        return b.nav_waypoint(lat, lon, alt, vp.hold_s, 0.0, frame)

    def transit(self, lat: float, lon: float, alt: float, frame: int) -> MissionItem:
        """A NAV_WAYPOINT between viewpoints."""
        return b.nav_waypoint(lat, lon, alt, 0.0, 0.0, frame)

    def photo(self) -> MissionItem:
        """The camera item that follows the viewpoint's NAV_WAYPOINT: one picture through
        the camera protocol (QGC folds it into the waypoint's camera section)."""
        return b.image_start_capture(0.0, 1)

    def depart(self, next_is_viewpoint: bool) -> list[MissionItem]:
        """Items after the photo: end the ROI unless the next viewpoint replaces it."""
        if self.heading is HeadingMode.ROI and not next_is_viewpoint:
            return [b.do_set_roi_none()]
        return []


class Px4Encoder:
    """Item choices for PX4 (multicopter)."""

    flavour = Autopilot.PX4

    def preamble(self, placer: Placer, route: Route) -> list[MissionItem]:
        """Take-off at home (seq 0, no home item), cruise speed."""
        home = placer.frame.origin
        return [b.nav_takeoff(placer.alt(route.takeoff_alt), placer.item_frame,
                              home.lat, home.lon),
                b.do_change_speed(route.cruise_speed)]

    def approach(self, vp: Viewpoint, placer: Placer) -> list[MissionItem]:
        """Gimbal pitch (yaw 0 = ahead: the vehicle itself turns to the heading), as
        DO_MOUNT_CONTROL in MAVLink targeting: PX4's gimbal takes it in missions and QGC
        folds it into a camera section (DO_GIMBAL_MANAGER_PITCHYAW it leaves raw)."""
        return [b.do_mount_control(vp.gimbal_pitch_deg, 0.0, 0.0)]

    def arrive(self, vp: Viewpoint, lat: float, lon: float, alt: float,
               frame: int) -> MissionItem:
        """NAV_WAYPOINT with the camera heading as yaw (param4)."""
        return b.nav_waypoint(lat, lon, alt, vp.hold_s, wrap_360(vp.heading_deg), frame)

    def transit(self, lat: float, lon: float, alt: float, frame: int) -> MissionItem:
        """NAV_WAYPOINT with yaw NaN: PX4 keeps facing the next waypoint."""
        return b.nav_waypoint(lat, lon, alt, 0.0, math.nan, frame)

    def photo(self) -> MissionItem:
        """One picture through the MAVLink camera protocol."""
        return b.image_start_capture(0.0, 1)

    def depart(self, next_is_viewpoint: bool) -> list[MissionItem]:
        """Nothing to undo on PX4."""
        return []

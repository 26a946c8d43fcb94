"""Route -> Mission for ArduPilot and PX4.

Ordering at a viewpoint V (why: ArduPilot starts the DO items that follow a NAV item
when that NAV item completes; the first of them starts before the next NAV item, the
rest on the following updates while the vehicle flies that NAV item; PX4 runs DO items
in order when it reaches them, between two NAV items; see docs/mission-format.md):

ArduPilot (heading "roi"):  DO_MOUNT_CONTROL(pitch), DO_SET_ROI_LOCATION(target),
    NAV_WAYPOINT(V, hold), IMAGE_START_CAPTURE(0, 0, 1), [DO_SET_ROI_NONE when the next
    stop is not a viewpoint]
ArduPilot (heading "yaw"):  DO_MOUNT_CONTROL(pitch), CONDITION_YAW(heading),
    NAV_WAYPOINT(V, hold), IMAGE_START_CAPTURE(0, 0, 1)
PX4:  DO_MOUNT_CONTROL(pitch, MAVLink targeting), NAV_WAYPOINT(V, hold, yaw=heading),
    IMAGE_START_CAPTURE(0, 0, 1)

The item forms are the ones both the firmware and QGroundControl's editor take: QGC folds
IMAGE_START_CAPTURE(0, 0, 1) and DO_MOUNT_CONTROL(pitch, 0, yaw, 0, 0, 0, MAVLink
targeting) into the camera section of the NAV_WAYPOINT before them (``CameraSection::
_scanTakePhoto`` / ``_scanGimbal``), so a viewpoint's photo and the next viewpoint's gimbal
show as that waypoint's settings; ArduCopter 4.7 took every IMAGE_START_CAPTURE photo
(docs/real-autopilots.md) and PX4's gimbal input takes DO_MOUNT_CONTROL in missions
(``InputMavlinkGimbalV2::_process_command``: pitch absolute, yaw relative to the vehicle).
docs/mission-format.md, "Item forms", has the evidence.

The ROI comes after the mount item: on ArduCopter a DO_MOUNT_CONTROL on a vehicle with a
mount ends the ROI (a tilt-only mount: the vehicle then holds its yaw, measured up to 113
deg off at the viewpoints on V4.7 SITL; a panning mount: the camera turns back to the
nose), while an ROI set last makes the vehicle (no pan) or the mount (pan) face the
target and the mount pitch toward it, and without a mount just yaws the vehicle.
The heading and gimbal items come before V so that they act during the approach and
the hold; the camera item comes right after V, so it fires when the hold is over, with
the vehicle still at V and settled. CONDITION_YAW is never the first DO item after a
NAV item, because ArduCopter resets the yaw mode when it starts the next waypoint.
"""

from __future__ import annotations

import enum
import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.errors import MissionError
from gcs_planner.geo import wrap_360
from gcs_planner.mission import builders as b
from gcs_planner.mission.editor_order import editor_order
from gcs_planner.mission.encoders import ArduPilotEncoder, HeadingMode, Placer, Px4Encoder
from gcs_planner.mission.capture import CaptureMode, CapturePlan
from gcs_planner.mission.items import MissionItem
from gcs_planner.autopilot import Autopilot
from gcs_planner.mission.model import Mission, PhotoPoint, number_items
from gcs_planner.mission.move_items import move_route_items
from gcs_planner.mission.upload_rules import check_upload_rules
from gcs_planner.mission.validate import validate_mission
from gcs_planner.routing.route import Route


class AltitudeMode(str, enum.Enum):
    """How altitudes are encoded: relative to home, AMSL, or chosen from the site."""

    AUTO = "auto"
    RELATIVE = "relative"
    AMSL = "amsl"


def _option(enum_type: type[enum.Enum], value: str, name: str):  # noqa: ANN202
    try:
        return enum_type(value)
    except ValueError:
        choices = "|".join(str(e.value) for e in enum_type)
        raise MissionError(f"{name}: expected {choices}, got {value!r}") from None


def choose_frame(route: Route, altitude_frame: str, amsl_threshold_m: float) -> int:
    """MAV_FRAME for positions: AMSL when asked, or in "auto" when the ground differs."""
    mode = _option(AltitudeMode, altitude_frame, "altitude_frame")
    if mode is AltitudeMode.AMSL or (
            mode is AltitudeMode.AUTO and route.ground_alt_spread > amsl_threshold_m):
        return b.AMSL_FRAME
    return b.RELATIVE_FRAME


def _encoder(autopilot: str, heading: str) -> ArduPilotEncoder | Px4Encoder:
    try:
        flavour = Autopilot.planned(autopilot)
    except ValueError as exc:
        raise MissionError(str(exc)) from None
    if flavour is Autopilot.ARDUPILOT:
        return ArduPilotEncoder(_option(HeadingMode, heading, "heading"))
    return Px4Encoder()


def _route_items(route: Route, enc: ArduPilotEncoder | Px4Encoder, placer: Placer,
                 items: list[MissionItem]) -> list[PhotoPoint]:
    """Append the items for every route vertex; return the photo points found."""
    points: list[PhotoPoint] = []
    waypoints = route.waypoints
    for i, wp in enumerate(waypoints):
        lat, lon, alt = placer.place(wp.position)
        vp = wp.viewpoint
        if vp is None:
            items.append(enc.transit(lat, lon, alt, placer.item_frame))
            continue
        items.extend(enc.approach(vp, placer))
        nav_seq = len(items)
        items.append(enc.arrive(vp, lat, lon, alt, placer.item_frame))
        photo_seq = None
        if vp.photo:
            photo_seq = len(items)
            items.append(enc.photo())
        next_is_vp = i + 1 < len(waypoints) and waypoints[i + 1].viewpoint is not None
        items.extend(enc.depart(next_is_vp))
        points.append(PhotoPoint(vp.label, nav_seq, photo_seq, wrap_360(vp.heading_deg),
                                 vp.gimbal_pitch_deg, vp.hold_s))
    return points


def _fence_and_rally(route: Route, placer: Placer) -> tuple[tuple[MissionItem, ...],
                                                            tuple[MissionItem, ...]]:
    fence: tuple[MissionItem, ...] = ()
    if len(route.fence) >= 3:
        corners = [placer.frame.to_geodetic((x, y, 0.0)) for x, y in route.fence]
        fence = number_items(b.fence_polygon([(g.lat, g.lon) for g in corners]))
    rally = []
    for p in route.rally:
        g = placer.frame.to_geodetic(p)
        rally.append(b.rally_point(g.lat, g.lon, g.alt - placer.frame.origin.alt))
    return fence, number_items(rally)


def moves(capture: CapturePlan | None, enc: "ArduPilotEncoder | Px4Encoder") -> bool:
    """True when ``capture`` takes photos on the move and ``enc`` writes them so."""
    return (capture is not None and capture.mode is not CaptureMode.STOP and capture.passes > 0
            and isinstance(enc, ArduPilotEncoder) and enc.heading is HeadingMode.ROI)


def build_mission(route: Route, autopilot: str = "ardupilot", altitude_frame: str = "auto",
                  amsl_threshold_m: float = 10.0, rtl: bool = True,
                  heading: str = "roi", capture: CapturePlan | None = None) -> Mission:
    """Encode a route as a mission for ``autopilot`` ("ardupilot" or "px4").

    Parameters
    ----------
    route : the stitched inspection route (positions ENU m in ``route.frame``).
    altitude_frame : "relative" (GLOBAL_RELATIVE_ALT_INT), "amsl" (GLOBAL_INT), or "auto":
        AMSL when ``route.ground_alt_spread > amsl_threshold_m`` (m).
    rtl : end with RETURN_TO_LAUNCH (True) or with NAV_LAND at home (False).
    heading : ArduPilot only: "roi" (DO_SET_ROI_LOCATION) or "yaw" (CONDITION_YAW).
    capture : how each photo is taken (:func:`gcs_planner.mission.capture.plan_capture`);
        None or a "stop" plan: stop and hold at every viewpoint. Photos on the move are
        written for ArduPilot with heading "roi" (:mod:`.move_items`); PX4 and heading
        "yaw" missions stop at every viewpoint.

    Raises
    ------
    MissionError for an unknown option, or an item the autopilot would refuse (NaN).
    """
    enc = _encoder(autopilot, heading)
    placer = Placer(route.frame, choose_frame(route, altitude_frame, amsl_threshold_m))
    items = enc.preamble(placer, route)
    if moves(capture, enc):
        assert capture is not None and isinstance(enc, ArduPilotEncoder)
        points = move_route_items(route, enc, placer, items, capture)
    else:
        points = _route_items(route, enc, placer, items)
    home = route.frame.origin
    if rtl:
        items.append(b.nav_return_to_launch())
    else:
        items.append(b.nav_land(home.lat, home.lon, placer.alt(0.0), placer.item_frame))
    fence, rally = _fence_and_rally(route, placer)
    first = 1 if enc.flavour.has_home_item else 0
    items, points = editor_order(items, list(points), first)  # gimbal items where QGC folds them
    mission = Mission(
        flavour=enc.flavour, home=home, items=number_items(items, first), fence=fence,
        rally=rally, cruise_speed=route.cruise_speed, hover_speed=route.cruise_speed,
        vehicle_type=mavlink.MAV_TYPE_QUADROTOR, altitude_frame=placer.item_frame,
        fence_max_alt=route.fence_max_alt, photo_points=tuple(points))
    validate_mission(mission)
    # the rules every upload path checks; the range (a long line is flown in sorties) and
    # the ground (every leg was re-checked against the terrain) are left to those
    check_upload_rules(mission, max_item_range=math.inf, check_ground=False)
    return mission

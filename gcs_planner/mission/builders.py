"""One function per MAVLink mission command we use, each returning a :class:`MissionItem`.

Every builder returns ``seq=0``: the flavour that assembles a mission numbers the items.
Coordinates are degrees and metres at this edge; the item stores latitude and longitude
as ``round(deg * 1e7)`` like MISSION_ITEM_INT. Commands without a position use
``MAV_FRAME_MISSION`` (as QGroundControl writes them) and keep ``x``/``y`` as the raw
integer param5/param6 (e.g. the DO_DIGICAM_CONTROL shoot flag), never scaled by 1e7.

Only MAVLink constants are taken from pymavlink (the dialect module, no connection code).
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.geo import wrap_360
from gcs_planner.mission.items import MissionItem, MissionType

RELATIVE_FRAME = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
AMSL_FRAME = mavlink.MAV_FRAME_GLOBAL_INT
HOME_FRAME = mavlink.MAV_FRAME_GLOBAL  #: what QGC / Mission Planner / MAVProxy write at seq 0
COMMAND_FRAME = mavlink.MAV_FRAME_MISSION  #: frame of commands without a position


def deg_to_e7(deg: float) -> int:
    """Degrees to the MISSION_ITEM_INT integer (deg * 1e7, rounded to nearest)."""
    return int(round(deg * 1e7))


def _positional(command: int, lat: float, lon: float, alt: float, frame: int,
                params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
                mission_type: int = MissionType.MISSION) -> MissionItem:
    if not -90.0 <= lat <= 90.0:
        raise ValueError(f"-90 <= latitude <= 90, got {lat}")
    if not -180.0 <= lon <= 180.0:
        raise ValueError(f"-180 <= longitude <= 180, got {lon}")
    # Fence and rally items are not flown in sequence: autocontinue 0, as MAVSDK and
    # pymavlink's fence loader encode them.
    auto = int(mission_type == MissionType.MISSION)
    return MissionItem(seq=0, frame=frame, command=command, autocontinue=auto,
                       param1=params[0], param2=params[1], param3=params[2], param4=params[3],
                       x=deg_to_e7(lat), y=deg_to_e7(lon), z=float(alt), mission_type=mission_type)


def _command(command: int, p1: float = 0.0, p2: float = 0.0, p3: float = 0.0, p4: float = 0.0,
             x: int = 0, y: int = 0, z: float = 0.0) -> MissionItem:
    return MissionItem(seq=0, frame=COMMAND_FRAME, command=command, param1=p1, param2=p2,
                       param3=p3, param4=p4, x=int(x), y=int(y), z=float(z))


def home_item(lat: float, lon: float, alt_amsl: float) -> MissionItem:
    """ArduPilot's seq 0: a NAV_WAYPOINT at home, frame GLOBAL, altitude AMSL."""
    return _positional(mavlink.MAV_CMD_NAV_WAYPOINT, lat, lon, alt_amsl, HOME_FRAME)


def nav_takeoff(alt: float, frame: int = RELATIVE_FRAME, lat: float = 0.0, lon: float = 0.0,
                yaw_deg: float = math.nan) -> MissionItem:
    """MAV_CMD_NAV_TAKEOFF to ``alt`` (m in ``frame``); ArduCopter ignores lat/lon and yaw."""
    return _positional(mavlink.MAV_CMD_NAV_TAKEOFF, lat, lon, alt, frame,
                       (0.0, 0.0, 0.0, yaw_deg))


def nav_waypoint(lat: float, lon: float, alt: float, hold_s: float = 0.0,
                 yaw_deg: float = math.nan, frame: int = RELATIVE_FRAME,
                 acceptance_m: float = 0.0) -> MissionItem:
    """MAV_CMD_NAV_WAYPOINT: param1 hold (s), param2 acceptance radius, param4 yaw (PX4 only).

    ``yaw_deg`` NaN means "keep the autopilot's yaw mode" (PX4: face the next waypoint).
    """
    if hold_s < 0:
        raise ValueError(f"hold_s >= 0, got {hold_s}")
    return _positional(mavlink.MAV_CMD_NAV_WAYPOINT, lat, lon, alt, frame,
                       (float(hold_s), float(acceptance_m), 0.0, yaw_deg))


def condition_yaw(heading_deg: float, rate_dps: float = 0.0, direction: int = 0,
                  relative: bool = False) -> MissionItem:
    """MAV_CMD_CONDITION_YAW: param1 angle (deg), param2 rate (deg/s, 0 = default),
    param3 direction (-1 ccw, 0 shortest, 1 cw), param4 0 absolute / 1 relative."""
    if direction not in (-1, 0, 1):
        raise ValueError(f"direction in (-1, 0, 1), got {direction}")
    angle = heading_deg if relative else wrap_360(heading_deg)
    return _command(mavlink.MAV_CMD_CONDITION_YAW, float(angle), float(rate_dps),
                    float(direction), 1.0 if relative else 0.0)


def do_set_roi_location(lat: float, lon: float, alt: float,
                        frame: int = RELATIVE_FRAME) -> MissionItem:
    """MAV_CMD_DO_SET_ROI_LOCATION: point the vehicle (and a configured mount) at a place."""
    return _positional(mavlink.MAV_CMD_DO_SET_ROI_LOCATION, lat, lon, alt, frame)


def do_set_roi_none() -> MissionItem:
    """MAV_CMD_DO_SET_ROI_NONE: back to the autopilot's own yaw behaviour."""
    return _command(mavlink.MAV_CMD_DO_SET_ROI_NONE)


def do_mount_control(pitch_deg: float, roll_deg: float = 0.0, yaw_deg: float = 0.0) -> MissionItem:
    """MAV_CMD_DO_MOUNT_CONTROL (ArduPilot): param1 pitch, param2 roll, param3 yaw (deg),
    param7 the mount mode (MAVLink targeting)."""
    return _command(mavlink.MAV_CMD_DO_MOUNT_CONTROL, float(pitch_deg), float(roll_deg),
                    float(yaw_deg), z=mavlink.MAV_MOUNT_MODE_MAVLINK_TARGETING)


def do_gimbal_manager_pitchyaw(pitch_deg: float, yaw_deg: float = 0.0,
                               pitch_rate_dps: float = 0.0, yaw_rate_dps: float = 0.0,
                               flags: int = 0, gimbal_id: int = 0) -> MissionItem:
    """MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW: angles in deg, rates in deg/s.

    Rates default to 0 and never NaN: ArduPilot rejects a NaN rate (INVALID_PARAM3).
    ``flags`` (GIMBAL_MANAGER_FLAGS) is param5 and ``gimbal_id`` param7. With flags 0,
    yaw is relative to the vehicle, which the PX4 flavour turns to the heading.
    """
    for name, value in (("pitch_rate_dps", pitch_rate_dps), ("yaw_rate_dps", yaw_rate_dps)):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite (ArduPilot rejects NaN), got {value}")
    return _command(mavlink.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW, float(pitch_deg),
                    float(yaw_deg), float(pitch_rate_dps), float(yaw_rate_dps),
                    x=flags, z=gimbal_id)


def do_digicam_control(shoot: int = 1) -> MissionItem:
    """MAV_CMD_DO_DIGICAM_CONTROL: param5 (``x``, raw) = 1 takes one picture."""
    return _command(mavlink.MAV_CMD_DO_DIGICAM_CONTROL, x=shoot)


def image_start_capture(interval_s: float = 0.0, count: int = 1,
                        camera_id: int = 0) -> MissionItem:
    """MAV_CMD_IMAGE_START_CAPTURE: param1 camera id (0 = all), param2 interval (s),
    param3 number of images (1 with interval 0 = a single photo)."""
    if count < 0:
        raise ValueError(f"count >= 0, got {count}")
    return _command(mavlink.MAV_CMD_IMAGE_START_CAPTURE, float(camera_id), float(interval_s),
                    float(count))


def do_change_speed(speed: float, speed_type: int = mavlink.SPEED_TYPE_GROUNDSPEED,
                    throttle: float = -1.0) -> MissionItem:
    """MAV_CMD_DO_CHANGE_SPEED: param1 speed type, param2 speed (m/s), param3 throttle
    (-1 = no change)."""
    if speed <= 0:
        raise ValueError(f"speed > 0, got {speed}")
    return _command(mavlink.MAV_CMD_DO_CHANGE_SPEED, float(speed_type), float(speed),
                    float(throttle))


def nav_return_to_launch() -> MissionItem:
    """MAV_CMD_NAV_RETURN_TO_LAUNCH (no parameters)."""
    return _command(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)


def nav_land(lat: float = 0.0, lon: float = 0.0, alt: float = 0.0,
             frame: int = RELATIVE_FRAME) -> MissionItem:
    """MAV_CMD_NAV_LAND; lat/lon 0 lands where the vehicle is."""
    return _positional(mavlink.MAV_CMD_NAV_LAND, lat, lon, alt, frame)


def fence_polygon(vertices: list[tuple[float, float]] | tuple[tuple[float, float], ...],
                  inclusion: bool = True) -> tuple[MissionItem, ...]:
    """One NAV_FENCE_POLYGON_VERTEX_* item per (lat, lon); param1 = vertex count."""
    if len(vertices) < 3:
        raise ValueError(f"a fence polygon needs >= 3 vertices, got {len(vertices)}")
    command = (mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if inclusion
               else mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
    return tuple(_positional(command, lat, lon, 0.0, mavlink.MAV_FRAME_GLOBAL,
                             (float(len(vertices)), 0.0, 0.0, 0.0), MissionType.FENCE)
                 for lat, lon in vertices)


def fence_circle(lat: float, lon: float, radius_m: float, inclusion: bool = True) -> MissionItem:
    """NAV_FENCE_CIRCLE_INCLUSION / _EXCLUSION: param1 = radius (m)."""
    if radius_m <= 0:
        raise ValueError(f"radius_m > 0, got {radius_m}")
    command = (mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION if inclusion
               else mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)
    return _positional(command, lat, lon, 0.0, mavlink.MAV_FRAME_GLOBAL,
                       (float(radius_m), 0.0, 0.0, 0.0), MissionType.FENCE)


def rally_point(lat: float, lon: float, alt_rel: float) -> MissionItem:
    """NAV_RALLY_POINT, altitude relative to home (the frame MAVSDK and QGC use)."""
    return _positional(mavlink.MAV_CMD_NAV_RALLY_POINT, lat, lon, alt_rel,
                       mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mission_type=MissionType.RALLY)

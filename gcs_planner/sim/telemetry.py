"""VehicleState -> MAVLink telemetry messages (the payload of every stream).

Positions and velocities in the vehicle state are local ENU (x east, y north, z up);
MAVLink wants NED, so north = y, east = x, down = -z. The state's ``attitude`` and
``body_rates`` are in the ENU world / FLU body frames (:class:`~gcs_planner.sim.state.VehicleState`):
roll is the same in FRD, pitch and the y and z rates change sign (MAVLink's pitch is
positive nose up, its yaw rate positive clockwise seen from above: the real ArduCopter
4.7 SITL's ATTITUDE.yawspeed has the sign of its yaw's change in 2058 of 2059 samples of
a single-tower flight); MAVLink's yaw is the heading in radians, wrapped to [-pi, pi].
Every timestamp is vehicle (sim) time since boot, except UTC fields, which are the
wall clock at start plus sim time.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.geo import wrap_360
from gcs_planner.sim.personality import Personality

_SENSORS = 0
for _name in ("SENSOR_3D_GYRO", "SENSOR_3D_ACCEL", "SENSOR_3D_MAG", "SENSOR_ABSOLUTE_PRESSURE",
              "SENSOR_GPS", "SENSOR_ANGULAR_RATE_CONTROL", "SENSOR_ATTITUDE_STABILIZATION",
              "SENSOR_YAW_POSITION", "SENSOR_Z_ALTITUDE_CONTROL", "SENSOR_XY_POSITION_CONTROL",
              "SENSOR_MOTOR_OUTPUTS", "AHRS", "SENSOR_BATTERY"):
    _SENSORS |= getattr(mavlink, f"MAV_SYS_STATUS_{_name}")
_PREARM_OK = mavlink.MAV_SYS_STATUS_PREARM_CHECK
_CELLS = 4  # the battery voltage is a 4S pack: 16.8 V full, 13.2 V empty


@dataclass(frozen=True)
class TelemetryContext:
    """What an encoder needs besides the vehicle state."""

    mav: object  # pymavlink MAVLink, used only for its *_encode methods
    personality: Personality
    utc0_s: float  # wall clock (Unix s) at sim time 0


def boot_ms(state) -> int:
    """time_boot_ms: sim milliseconds since boot (uint32 wraps after 49 days)."""
    return int(state.time_s * 1000.0) & 0xFFFFFFFF


def ned_yaw(state) -> float:
    """MAVLink yaw (rad, clockwise from north) in [-pi, pi]."""
    return math.remainder(math.radians(state.heading_deg), 2.0 * math.pi)


def _ned(v) -> tuple[float, float, float]:
    return float(v[1]), float(v[0]), -float(v[2])


def _lat_lon_int(point) -> tuple[int, int]:
    return int(round(point.lat * 1e7)), int(round(point.lon * 1e7))


def _heartbeat(ctx: TelemetryContext, s):
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
    if s.mode.name in ("AUTO", "GUIDED", "LOITER", "RTL", "LAND"):
        base |= mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
    if s.armed:
        base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    status = mavlink.MAV_STATE_ACTIVE if s.armed else mavlink.MAV_STATE_STANDBY
    return ctx.mav.heartbeat_encode(
        mavlink.MAV_TYPE_QUADROTOR, ctx.personality.autopilot, base,
        ctx.personality.encode_mode(s.mode.name), status)


def battery_remaining(s) -> int:
    """Percent left: the vehicle's own figure, else linear in 3.3-4.2 V a cell."""
    pct = getattr(s, "battery_remaining_pct", None)
    if pct is not None:
        return int(pct)
    frac = (s.battery_v / _CELLS - 3.3) / 0.9
    return int(max(0.0, min(1.0, frac)) * 100)


def _sys_status(ctx: TelemetryContext, s):
    # the fence is present and healthy but not enabled (FENCE_ENABLE 0), as on ArduCopter
    present = _SENSORS | _PREARM_OK | mavlink.MAV_SYS_STATUS_GEOFENCE
    not_ready = _PREARM_OK | mavlink.MAV_SYS_STATUS_SENSOR_GPS
    health = present if s.position_ok else present & ~not_ready
    return ctx.mav.sys_status_encode(
        present, _SENSORS | _PREARM_OK, health, 200,
        int(s.battery_v * 1000), int(getattr(s, "battery_current_a", -0.01) * 100),
        battery_remaining(s), 0, 0, 0, 0, 0, 0)


def _gps_raw_int(ctx: TelemetryContext, s):
    g = s.geodetic
    lat, lon = _lat_lon_int(g)
    fix = mavlink.GPS_FIX_TYPE_3D_FIX if s.position_ok else mavlink.GPS_FIX_TYPE_NO_FIX
    cog = int(round(s.heading_deg * 100)) % 36000
    return ctx.mav.gps_raw_int_encode(
        int(s.time_s * 1e6), fix, lat, lon, int(round(g.alt * 1000)), 80, 120,
        int(s.ground_speed * 100), cog, 14 if s.position_ok else 0)


def _global_position_int(ctx: TelemetryContext, s):
    g = s.geodetic
    lat, lon = _lat_lon_int(g)
    vn, ve, vd = _ned(s.velocity)
    return ctx.mav.global_position_int_encode(
        boot_ms(s), lat, lon, int(round(g.alt * 1000)), int(round(s.position[2] * 1000)),
        int(vn * 100), int(ve * 100), int(vd * 100),
        int(round(s.heading_deg * 100)) % 36000)


def _local_position_ned(ctx: TelemetryContext, s):
    n, e, d = _ned(s.position)
    vn, ve, vd = _ned(s.velocity)
    return ctx.mav.local_position_ned_encode(boot_ms(s), n, e, d, vn, ve, vd)


def frd_attitude(s) -> tuple[float, float]:
    """MAVLink's (roll, pitch) in radians: FLU pitch is positive nose down, FRD's nose up."""
    return float(s.attitude[0]), -float(s.attitude[1])


def _attitude(ctx: TelemetryContext, s):
    p, q, r = (float(v) for v in s.body_rates)
    roll, pitch = frd_attitude(s)
    # FLU (p, q, r) -> FRD (p, -q, -r)
    return ctx.mav.attitude_encode(boot_ms(s), roll, pitch, ned_yaw(s), p, -q, -r)


def _vfr_hud(ctx: TelemetryContext, s):
    heading = int(round(s.heading_deg)) % 360
    return ctx.mav.vfr_hud_encode(s.ground_speed, s.ground_speed, heading,
                                  int(round(s.throttle_pct)), s.geodetic.alt, s.climb_rate)


def _home_position(ctx: TelemetryContext, s):
    if not s.position_ok:
        return None  # ArduPilot has no home until the position estimate exists
    lat, lon = _lat_lon_int(s.home)
    return ctx.mav.home_position_encode(lat, lon, int(s.home.alt * 1000), 0.0, 0.0, 0.0,
                                        [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(s.time_s * 1e6))


def landed_state(s) -> int:
    """MAV_LANDED_STATE from the vehicle state."""
    if s.landed or not s.armed:
        return mavlink.MAV_LANDED_STATE_ON_GROUND
    if s.mode.name == "LAND":
        return mavlink.MAV_LANDED_STATE_LANDING
    return mavlink.MAV_LANDED_STATE_IN_AIR


def _extended_sys_state(ctx: TelemetryContext, s):
    return ctx.mav.extended_sys_state_encode(mavlink.MAV_VTOL_STATE_UNDEFINED, landed_state(s))


def _mount_status(ctx: TelemetryContext, s):
    yaw = int(round(s.gimbal_yaw_deg * 100))
    return ctx.mav.mount_status_encode(0, 0, int(round(s.gimbal_pitch_deg * 100)), 0, yaw,
                                       mavlink.MAV_MOUNT_MODE_MAVLINK_TARGETING)


def _gimbal_device_attitude_status(ctx: TelemetryContext, s):
    """The gimbal's attitude, yaw relative to the nose (the autopilot's integrated mount):
    flags 60 (roll, pitch and yaw lock, yaw in the vehicle frame) and roll 0, as the real
    ArduCopter 4.7 SITL's tilt servo mount reports it."""
    flags = (mavlink.GIMBAL_DEVICE_FLAGS_ROLL_LOCK | mavlink.GIMBAL_DEVICE_FLAGS_PITCH_LOCK
             | mavlink.GIMBAL_DEVICE_FLAGS_YAW_LOCK | mavlink.GIMBAL_DEVICE_FLAGS_YAW_IN_VEHICLE_FRAME)
    q = camera_quaternion(s.gimbal_yaw_deg, s.gimbal_pitch_deg)
    nan = float("nan")
    return ctx.mav.gimbal_device_attitude_status_encode(
        0, 0, boot_ms(s), flags, q, nan, nan, nan, 0, nan, nan, 1)


def camera_quaternion(heading_deg: float, pitch_deg: float) -> list[float]:
    """Camera attitude (w, x, y, z) in NED: yaw then pitch, no roll."""
    cy, sy = math.cos(math.radians(heading_deg) / 2), math.sin(math.radians(heading_deg) / 2)
    cp, sp = math.cos(math.radians(pitch_deg) / 2), math.sin(math.radians(pitch_deg) / 2)
    return [cy * cp, -sy * sp, cy * sp, sy * cp]


def camera_image_captured(ctx: TelemetryContext, photo, home_alt: float):
    """CAMERA_IMAGE_CAPTURED for a PhotoCaptured event."""
    p = photo.position
    lat, lon = _lat_lon_int(p)
    q = camera_quaternion(photo.heading_deg + photo.gimbal_yaw_deg, photo.gimbal_pitch_deg)
    return ctx.mav.camera_image_captured_encode(
        int(photo.time_s * 1000) & 0xFFFFFFFF, int((ctx.utc0_s + photo.time_s) * 1e6), 0,
        lat, lon, int(p.alt * 1000), int((p.alt - home_alt) * 1000), q, photo.index, 1,
        f"sim://photo/{photo.index:05d}.jpg".encode())


def camera_feedback(ctx: TelemetryContext, photo, s):
    """CAMERA_FEEDBACK (ardupilotmega msg 180) for a PhotoCaptured event, as ArduPilot's
    AP_Camera sends it: the airframe's roll, pitch and yaw (degrees, not the gimbal's),
    altitudes in metres, the UNIX-epoch time, the image index counting from 1 and
    completed_captures 0 (no feedback pin). Measured on the real ArduCopter 4.7 SITL with
    camera.parm and a tilt mount (48 photos): roll, pitch and yaw within 0.04 deg of the
    ATTITUDE before it and up to 61 deg off the mount's pitch; img_idx 1, 2, ...;
    completed_captures 0 (docs/real-autopilots.md, "CAMERA_FEEDBACK")."""
    p = photo.position
    lat, lon = _lat_lon_int(p)
    roll, pitch = (math.degrees(v) for v in frd_attitude(s))
    return ctx.mav.camera_feedback_encode(
        int((ctx.utc0_s + photo.time_s) * 1e6), 0, 0, photo.index + 1, lat, lon, float(p.alt),
        float(p.alt - s.home.alt), roll, pitch, wrap_360(photo.heading_deg), 0.0,
        mavlink.CAMERA_FEEDBACK_PHOTO, 0)


#: stream name -> encoder (None when the message has nothing to say yet)
ENCODERS: dict[str, Callable] = {
    "HEARTBEAT": _heartbeat,
    "SYS_STATUS": _sys_status,
    "GPS_RAW_INT": _gps_raw_int,
    "GLOBAL_POSITION_INT": _global_position_int,
    "LOCAL_POSITION_NED": _local_position_ned,
    "ATTITUDE": _attitude,
    "VFR_HUD": _vfr_hud,
    "HOME_POSITION": _home_position,
    "EXTENDED_SYS_STATE": _extended_sys_state,
    "MOUNT_STATUS": _mount_status,
    "GIMBAL_DEVICE_ATTITUDE_STATUS": _gimbal_device_attitude_status,
}

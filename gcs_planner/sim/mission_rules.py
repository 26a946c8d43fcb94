"""Which uploaded mission items the vehicle accepts, and the MAV_MISSION_RESULT when not.

The rules are ArduCopter's (shared/ARDUPILOT.md): global and MISSION frames only for
positional items, NaN only in param4 (yaw) of NAV_WAYPOINT / LOITER_UNLIM / LAND /
TAKEOFF, latitude and longitude in range, and a known command for the list it is
uploaded to. PX4 is stricter in places; the ArduPilot rules serve both personalities.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.mission.items import MissionItem, MissionType

C = mavlink  # short alias for the MAV_CMD_* constants below

#: commands with a position in x, y, z (their frame matters)
POSITIONAL: frozenset[int] = frozenset({
    C.MAV_CMD_NAV_WAYPOINT, C.MAV_CMD_NAV_LOITER_UNLIM, C.MAV_CMD_NAV_LOITER_TURNS,
    C.MAV_CMD_NAV_LOITER_TIME, C.MAV_CMD_NAV_LAND, C.MAV_CMD_NAV_TAKEOFF,
    C.MAV_CMD_NAV_SPLINE_WAYPOINT, C.MAV_CMD_NAV_LOITER_TO_ALT, C.MAV_CMD_DO_SET_ROI_LOCATION,
    C.MAV_CMD_DO_SET_ROI, C.MAV_CMD_DO_SET_HOME, C.MAV_CMD_DO_LAND_START,
    C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    C.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, C.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    C.MAV_CMD_NAV_FENCE_RETURN_POINT, C.MAV_CMD_NAV_RALLY_POINT,
})

#: commands a mission may hold (ArduCopter's AP_Mission list, trimmed to copter)
MISSION_COMMANDS: frozenset[int] = frozenset({
    C.MAV_CMD_NAV_WAYPOINT, C.MAV_CMD_NAV_LOITER_UNLIM, C.MAV_CMD_NAV_LOITER_TURNS,
    C.MAV_CMD_NAV_LOITER_TIME, C.MAV_CMD_NAV_RETURN_TO_LAUNCH, C.MAV_CMD_NAV_LAND,
    C.MAV_CMD_NAV_TAKEOFF, C.MAV_CMD_NAV_SPLINE_WAYPOINT, C.MAV_CMD_NAV_LOITER_TO_ALT,
    C.MAV_CMD_NAV_DELAY, C.MAV_CMD_CONDITION_DELAY, C.MAV_CMD_CONDITION_DISTANCE,
    C.MAV_CMD_CONDITION_YAW, C.MAV_CMD_DO_JUMP, C.MAV_CMD_DO_CHANGE_SPEED,
    C.MAV_CMD_DO_SET_HOME, C.MAV_CMD_DO_SET_SERVO, C.MAV_CMD_DO_SET_RELAY,
    C.MAV_CMD_DO_SET_ROI_LOCATION, C.MAV_CMD_DO_SET_ROI_NONE, C.MAV_CMD_DO_SET_ROI,
    C.MAV_CMD_DO_DIGICAM_CONFIGURE, C.MAV_CMD_DO_DIGICAM_CONTROL, C.MAV_CMD_DO_MOUNT_CONTROL,
    C.MAV_CMD_DO_SET_CAM_TRIGG_DIST, C.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW,
    C.MAV_CMD_IMAGE_START_CAPTURE, C.MAV_CMD_IMAGE_STOP_CAPTURE, C.MAV_CMD_DO_LAND_START,
})

FENCE_COMMANDS: frozenset[int] = frozenset({
    C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    C.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, C.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    C.MAV_CMD_NAV_FENCE_RETURN_POINT,
})

RALLY_COMMANDS: frozenset[int] = frozenset({C.MAV_CMD_NAV_RALLY_POINT})

COMMANDS_BY_TYPE: dict[int, frozenset[int]] = {
    MissionType.MISSION: MISSION_COMMANDS,
    MissionType.FENCE: FENCE_COMMANDS,
    MissionType.RALLY: RALLY_COMMANDS,
}

#: frames a positional item may use (LOCAL_NED and LOCAL_OFFSET_NED are not among them)
ACCEPTED_FRAMES: frozenset[int] = frozenset({
    C.MAV_FRAME_GLOBAL, C.MAV_FRAME_GLOBAL_INT, C.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, C.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    C.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT, C.MAV_FRAME_MISSION,
})

#: commands whose param4 (yaw) may be NaN ("keep the current yaw")
NAN_YAW_OK: frozenset[int] = frozenset({
    C.MAV_CMD_NAV_WAYPOINT, C.MAV_CMD_NAV_LOITER_UNLIM, C.MAV_CMD_NAV_LAND, C.MAV_CMD_NAV_TAKEOFF,
})

#: how many items the fence and rally lists hold (beyond that: MAV_MISSION_NO_SPACE); the
#: mission list's by personality, :data:`gcs_planner.mission.items.MISSION_CAPACITY` (was
#: 700 for both: a 651-700-item mission flew on the sim and not on ArduCopter, and the
#: 903-item line-220kv-px4 mission was refused)
CAPACITY: dict[int, int] = {MissionType.FENCE: 84, MissionType.RALLY: 10}

_PARAM_RESULTS = (
    C.MAV_MISSION_INVALID_PARAM1, C.MAV_MISSION_INVALID_PARAM2, C.MAV_MISSION_INVALID_PARAM3,
    C.MAV_MISSION_INVALID_PARAM4, C.MAV_MISSION_INVALID_PARAM5_X, C.MAV_MISSION_INVALID_PARAM6_Y,
    C.MAV_MISSION_INVALID_PARAM7,
)


def _nan_result(item: MissionItem, x: float, y: float) -> int | None:
    """INVALID_PARAMn for the first NaN the command does not allow, else None."""
    values = (item.param1, item.param2, item.param3, item.param4, x, y, item.z)
    for index, value in enumerate(values):
        if math.isnan(value) and not (index == 3 and item.command in NAN_YAW_OK):
            return _PARAM_RESULTS[index]
    return None


def check_item(item: MissionItem, mission_type: int, x: float | None = None,
               y: float | None = None) -> int:
    """The MAV_MISSION_RESULT for storing ``item`` in list ``mission_type``.

    Parameters
    ----------
    item : MissionItem
    mission_type : int
        MAV_MISSION_TYPE of the transfer.
    x, y : float, optional
        Latitude and longitude in degrees as sent (a legacy MISSION_ITEM's floats may be
        NaN); default ``item.lat`` and ``item.lon``.

    Returns
    -------
    int
        MAV_MISSION_ACCEPTED or the reason to reject the item.
    """
    lat = item.lat if x is None else x
    lon = item.lon if y is None else y
    if item.command not in COMMANDS_BY_TYPE.get(mission_type, frozenset()):
        return C.MAV_MISSION_UNSUPPORTED
    nan = _nan_result(item, lat, lon)
    if nan is not None:
        return nan
    if item.command not in POSITIONAL:
        return C.MAV_MISSION_ACCEPTED
    if item.frame not in ACCEPTED_FRAMES:
        return C.MAV_MISSION_UNSUPPORTED_FRAME
    if not -90.0 <= lat <= 90.0:
        return C.MAV_MISSION_INVALID_PARAM5_X
    if not -180.0 <= lon <= 180.0:
        return C.MAV_MISSION_INVALID_PARAM6_Y
    return C.MAV_MISSION_ACCEPTED

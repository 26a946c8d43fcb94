"""DO and CONDITION commands: speed, yaw, region of interest, gimbal, camera.

The same handlers serve mission items (AUTO) and COMMAND_LONG / COMMAND_INT that the
MAVLink server turns into a :class:`MissionItem` (x, y are lat/lon * 1e7 for positional
commands and param5 / param6 otherwise, z is param7). A handler steers the body's
guidance and the payload, and nothing else of the vehicle.
"""

from __future__ import annotations

import math

from gcs_planner.geo import wrap_deg, yaw_to_heading
from gcs_planner.mission.items import MissionItem
from gcs_planner.sim.body import Body
from gcs_planner.sim.mission_exec import Cmd, MissionExecutor
from gcs_planner.sim.payload import Payload

_YAW_LOCK = 16  # GIMBAL_MANAGER_FLAGS_YAW_LOCK: yaw angle is in the earth frame


def execute(body: Body, payload: Payload, item: MissionItem, executor: MissionExecutor) -> bool:
    """Apply one DO / CONDITION command; False if it is not one the vehicle knows."""
    handler = _HANDLERS.get(item.command)
    if handler is None:
        return False
    handler(body, payload, item, executor)
    return True


def _change_speed(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    """DO_CHANGE_SPEED: param1 type (0/1 horizontal, 2 climb, 3 descent), param2 m/s."""
    if not item.param2 > 0.0:
        return
    g = body.guidance
    kind = int(item.param1)
    if kind == 2:
        g.speed_up = item.param2
    elif kind == 3:
        g.speed_dn = item.param2
    else:
        g.speed_xy = item.param2
    g.nav.limits = g.limits()  # applies to the leg in progress, as on ArduCopter


def _condition_yaw(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    ex.condition_yaw(item)


def _roi(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    """DO_SET_ROI_LOCATION / DO_SET_ROI: look at a point; all zeros clears the ROI."""
    if item.x == 0 and item.y == 0 and item.z == 0.0:
        _roi_none(body, pl, item, ex)
        return
    roi = ex.location(item, body.position)
    if item.z == 0.0:
        roi = (roi[0], roi[1], 0.0)
    body.guidance.set_roi(roi)
    if pl.mount_configured:  # the mount keeps pointing at it, as ArduPilot's GPS point mode
        pl.gimbal.track(roi)
        pl.gimbal.follow(body.position)


def _roi_none(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    body.guidance.set_roi(None)
    pl.gimbal.track(None)


def _mount_control(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    """DO_MOUNT_CONTROL: param1 pitch, param3 yaw (deg); ignored without a mount."""
    if pl.mount_configured:
        pl.gimbal.point(item.param1, item.param3)


def _gimbal_pitchyaw(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    """DO_GIMBAL_MANAGER_PITCHYAW: param1 pitch, param2 yaw, param3/4 rates, x flags.

    NaN keeps an axis where it is. With YAW_LOCK the yaw is a heading, converted to the
    vehicle frame once, when the command arrives.
    """
    gm = pl.gimbal
    if not pl.mount_configured:
        return
    pitch = gm.pitch_target if math.isnan(item.param1) else item.param1
    yaw = gm.yaw_target if math.isnan(item.param2) else item.param2
    if not math.isnan(item.param2) and int(item.x) & _YAW_LOCK:
        yaw = wrap_deg(yaw - yaw_to_heading(body.yaw))
    gm.point(pitch, yaw, item.param3, item.param4)


def _digicam(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    """DO_DIGICAM_CONTROL: param5 (x) shoot = 1 takes a photo."""
    if item.x != 0:
        pl.take_photo()


def _image_start(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    """IMAGE_START_CAPTURE: param2 interval (s), param3 count (1 = one photo now)."""
    count = int(item.param3)
    if count == 1:
        pl.take_photo()
    else:
        pl.camera.start_series(body.time_s, item.param2, count)


def _image_stop(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    pl.camera.stop_series()


def _trigger_distance(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    """DO_SET_CAM_TRIGG_DIST: param1 distance (m, 0 stops), param3 = 1 shoots now."""
    pl.camera.set_trigger_distance(item.param1 if math.isfinite(item.param1) else 0.0)
    if item.param3 == 1:
        pl.take_photo()


def _nothing(body: Body, pl: Payload, item: MissionItem, ex: MissionExecutor) -> None:
    """CONDITION_DELAY: the executor times it."""


_HANDLERS = {
    Cmd.DO_CHANGE_SPEED: _change_speed,
    Cmd.CONDITION_YAW: _condition_yaw,
    Cmd.CONDITION_DELAY: _nothing,
    Cmd.DO_SET_ROI_LOCATION: _roi,
    Cmd.DO_SET_ROI: _roi,
    Cmd.DO_SET_ROI_NONE: _roi_none,
    Cmd.DO_MOUNT_CONTROL: _mount_control,
    Cmd.DO_GIMBAL_MANAGER_PITCHYAW: _gimbal_pitchyaw,
    Cmd.DO_DIGICAM_CONTROL: _digicam,
    Cmd.IMAGE_START_CAPTURE: _image_start,
    Cmd.IMAGE_STOP_CAPTURE: _image_stop,
    Cmd.DO_SET_CAM_TRIGG_DIST: _trigger_distance,
}

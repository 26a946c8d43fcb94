"""Mission item builders: each command's parameters where MAVLink puts them."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.mission import builders as b
from gcs_planner.mission.items import MissionType
from gcs_planner.mission.validate import item_problem


def test_waypoint_stores_degrees_times_1e7_hold_and_yaw():
    item = b.nav_waypoint(47.1234567, -8.7654321, 31.5, hold_s=2.5, yaw_deg=123.0)
    assert item.command == mavlink.MAV_CMD_NAV_WAYPOINT
    assert item.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    assert (item.x, item.y, item.z) == (471234567, -87654321, 31.5)
    assert (item.param1, item.param4) == (2.5, 123.0)
    assert item.mission_type == MissionType.MISSION and item.autocontinue == 1


def test_waypoint_yaw_defaults_to_nan_which_arducopter_accepts_in_param4():
    item = b.nav_waypoint(1.0, 2.0, 3.0)
    assert math.isnan(item.param4)
    assert item_problem(item) is None


@pytest.mark.parametrize("lat, lon, match", [(91.0, 0.0, "latitude"), (0.0, 181.0, "longitude")])
def test_out_of_range_coordinates_are_refused(lat, lon, match):
    with pytest.raises(ValueError, match=match):
        b.nav_waypoint(lat, lon, 10.0)


def test_negative_hold_is_refused():
    with pytest.raises(ValueError, match="hold_s >= 0"):
        b.nav_waypoint(1.0, 2.0, 3.0, hold_s=-1.0)


def test_takeoff_alt_and_frame():
    item = b.nav_takeoff(15.0, b.AMSL_FRAME, 47.0, 8.0)
    assert item.command == mavlink.MAV_CMD_NAV_TAKEOFF
    assert (item.frame, item.z, item.x, item.y) == (mavlink.MAV_FRAME_GLOBAL_INT, 15.0,
                                                    470000000, 80000000)


def test_condition_yaw_absolute_and_relative():
    absolute = b.condition_yaw(-90.0, rate_dps=20.0, direction=1)
    assert absolute.command == mavlink.MAV_CMD_CONDITION_YAW
    assert (absolute.param1, absolute.param2, absolute.param3, absolute.param4) == (270.0, 20.0,
                                                                                    1.0, 0.0)
    relative = b.condition_yaw(-30.0, relative=True)
    assert (relative.param1, relative.param4) == (-30.0, 1.0)
    with pytest.raises(ValueError, match="direction"):
        b.condition_yaw(10.0, direction=2)


def test_roi_location_and_none():
    roi = b.do_set_roi_location(47.5, 8.5, 20.0)
    assert roi.command == mavlink.MAV_CMD_DO_SET_ROI_LOCATION
    assert (roi.x, roi.y, roi.z) == (475000000, 85000000, 20.0)
    none = b.do_set_roi_none()
    assert none.command == mavlink.MAV_CMD_DO_SET_ROI_NONE
    assert none.frame == mavlink.MAV_FRAME_MISSION


def test_mount_control_pitch_in_param1_mode_in_param7():
    item = b.do_mount_control(-30.0, roll_deg=1.0, yaw_deg=5.0)
    assert item.command == mavlink.MAV_CMD_DO_MOUNT_CONTROL
    assert (item.param1, item.param2, item.param3) == (-30.0, 1.0, 5.0)
    assert item.z == mavlink.MAV_MOUNT_MODE_MAVLINK_TARGETING


def test_gimbal_manager_rates_are_zero_not_nan():
    item = b.do_gimbal_manager_pitchyaw(-45.0, 10.0, flags=mavlink.GIMBAL_MANAGER_FLAGS_ROLL_LOCK)
    assert item.command == mavlink.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW
    assert (item.param1, item.param2, item.param3, item.param4) == (-45.0, 10.0, 0.0, 0.0)
    assert item.x == mavlink.GIMBAL_MANAGER_FLAGS_ROLL_LOCK
    assert item_problem(item) is None
    with pytest.raises(ValueError, match="NaN"):
        b.do_gimbal_manager_pitchyaw(-45.0, 0.0, pitch_rate_dps=math.nan)


def test_camera_items():
    shot = b.do_digicam_control()
    assert shot.command == mavlink.MAV_CMD_DO_DIGICAM_CONTROL and shot.x == 1
    capture = b.image_start_capture()
    assert capture.command == mavlink.MAV_CMD_IMAGE_START_CAPTURE
    assert (capture.param2, capture.param3) == (0.0, 1.0)


def test_change_speed_rtl_land():
    speed = b.do_change_speed(6.5)
    assert speed.command == mavlink.MAV_CMD_DO_CHANGE_SPEED
    assert (speed.param1, speed.param2, speed.param3) == (mavlink.SPEED_TYPE_GROUNDSPEED, 6.5, -1.0)
    with pytest.raises(ValueError, match="speed > 0"):
        b.do_change_speed(0.0)
    assert b.nav_return_to_launch().command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
    assert b.nav_land().command == mavlink.MAV_CMD_NAV_LAND


def test_fence_polygon_counts_vertices_and_rally_is_relative():
    fence = b.fence_polygon([(47.0, 8.0), (47.0, 8.1), (47.1, 8.1)])
    assert [f.param1 for f in fence] == [3.0, 3.0, 3.0]
    assert {f.mission_type for f in fence} == {MissionType.FENCE}
    assert {f.command for f in fence} == {mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION}
    with pytest.raises(ValueError, match=">= 3 vertices"):
        b.fence_polygon([(47.0, 8.0), (47.0, 8.1)])
    circle = b.fence_circle(47.0, 8.0, 50.0, inclusion=False)
    assert (circle.command, circle.param1) == (mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 50.0)
    rally = b.rally_point(47.0, 8.0, 30.0)
    assert (rally.command, rally.frame, rally.mission_type) == (
        mavlink.MAV_CMD_NAV_RALLY_POINT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, MissionType.RALLY)


def test_item_problem_flags_nan_outside_param4_like_ardupilot():
    from dataclasses import replace

    bad = replace(b.nav_waypoint(1.0, 2.0, 3.0), param1=math.nan)
    assert "param1 is NaN" in item_problem(bad)
    bad_gimbal = replace(b.do_gimbal_manager_pitchyaw(-10.0), param3=math.nan)
    assert "param3 is NaN" in item_problem(bad_gimbal)
    assert "local NED" in item_problem(replace(b.nav_waypoint(1.0, 2.0, 3.0),
                                               frame=mavlink.MAV_FRAME_LOCAL_NED))


def test_item_differences_tolerates_rounding_but_not_raw_params():
    from dataclasses import replace

    from gcs_planner.mission.validate import item_differences

    wp = b.nav_waypoint(47.0, 8.0, 20.0, yaw_deg=math.nan)
    assert item_differences([wp], [replace(wp, x=wp.x + 1, z=20.0004)]) == []
    assert item_differences([wp], [replace(wp, x=wp.x + 2)]) == [
        f"item 0 x: {wp.x} != {wp.x + 2}"]
    shot = b.do_digicam_control(1)
    assert item_differences([shot], [replace(shot, x=0)]) == ["item 0 x: 1 != 0"]
    assert item_differences([wp], [replace(wp, param4=0.0)]) == ["item 0 param4: nan != 0.0"]
    assert item_differences([wp], []) == ["count: 1 != 0"]

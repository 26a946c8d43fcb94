"""The mission's gimbal pitches against the vehicle's mount limits (MNT1_PITCH_MIN/MAX)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from gcs_planner.errors import FlightError
from gcs_planner.link.connection import LinkOptions, connect
from gcs_planner.link.mount_check import (
    MountLimits,
    check_mount_limits,
    limits_from_params,
    pitch_violations,
    read_params,
)
from gcs_planner.mission.flavours import build_mission
from gcs_planner.mission.samples import DEFAULT_HOME, sample_route


def _mission_with_pitch(pitch: float):
    route = sample_route()
    wps = list(route.waypoints)
    first = wps[0]
    wps[0] = replace(first, viewpoint=replace(first.viewpoint, gimbal_pitch_deg=pitch))
    return build_mission(replace(route, waypoints=tuple(wps)), "ardupilot")


def test_limits_need_a_configured_mount_and_both_values():
    assert limits_from_params({"MNT1_TYPE": 0, "MNT1_PITCH_MIN": -90, "MNT1_PITCH_MAX": 20}) is None
    assert limits_from_params({"MNT1_TYPE": 1, "MNT1_PITCH_MIN": -90}) is None
    assert limits_from_params({"MNT1_TYPE": 1, "MNT1_PITCH_MIN": -90, "MNT1_PITCH_MAX": 20}) \
        == MountLimits(-90.0, 20.0)


def test_violations_name_the_photo_points_outside_the_range():
    mission = _mission_with_pitch(25.0)
    bad = pitch_violations(mission, MountLimits(-90.0, 20.0))
    assert len(bad) == 1 and mission.photo_points[0].label in bad[0] and "+25.0" in bad[0]
    assert pitch_violations(mission, MountLimits(-90.0, 30.0)) == []
    # a file without our photo-point annotations: the mount commands' param1
    bare = replace(mission, photo_points=())
    bad = pitch_violations(bare, MountLimits(-90.0, 20.0))
    assert len(bad) == 1 and "MOUNT_CONTROL" in bad[0] and "+25.0" in bad[0]


def test_real_arducopter_mount_limits_refuse_a_pitch_it_cannot_reach(arducopter, tmp_path):
    parm = tmp_path / "mount.parm"
    parm.write_text("MNT1_TYPE 1\nMNT1_PITCH_MIN -80\nMNT1_PITCH_MAX 10\n")
    vehicle = arducopter(home=(DEFAULT_HOME.lat, DEFAULT_HOME.lon, DEFAULT_HOME.alt),
                         speedup=10, params=[str(parm)])
    lines: list[str] = []
    with connect(vehicle.url, LinkOptions(heartbeat_timeout=30.0)) as link:
        link.wait_heartbeat(30.0)
        values = read_params(link, ("MNT1_TYPE", "MNT1_PITCH_MIN", "MNT1_PITCH_MAX"), 3.0)
        assert values == {"MNT1_TYPE": 1.0, "MNT1_PITCH_MIN": -80.0, "MNT1_PITCH_MAX": 10.0}
        with pytest.raises(FlightError, match=r"MNT1_PITCH_MAX 10 deg, worst .* \+15\.0 deg"):
            check_mount_limits(link, _mission_with_pitch(15.0), lines.append, 3.0)
        check_mount_limits(link, _mission_with_pitch(5.0), lines.append, 3.0)
    assert lines and "inside" in lines[-1]


def test_real_arducopter_without_a_mount_says_the_limits_were_not_checked(arducopter):
    vehicle = arducopter(home=(DEFAULT_HOME.lat, DEFAULT_HOME.lon, DEFAULT_HOME.alt), speedup=10)
    lines: list[str] = []
    with connect(vehicle.url, LinkOptions(heartbeat_timeout=30.0)) as link:
        link.wait_heartbeat(30.0)
        check_mount_limits(link, _mission_with_pitch(45.0), lines.append, 3.0)
    assert lines == ["mount limits: not checked (MNT1_TYPE = 0, no mount configured)"]


def test_built_in_vehicle_reports_its_mount_limits():
    from gcs_planner.app.sim_process import run_sim
    from gcs_planner.sim.camera import GimbalParams

    lines: list[str] = []
    with run_sim(DEFAULT_HOME, "ardupilot", 10.0, None) as sim:
        with connect(sim.url, LinkOptions(heartbeat_timeout=20.0)) as link:
            link.wait_heartbeat(20.0)
            check_mount_limits(link, _mission_with_pitch(-30.0), lines.append, 3.0)
            with pytest.raises(FlightError, match="outside the vehicle's mount range"):
                check_mount_limits(link, _mission_with_pitch(GimbalParams().pitch_max_deg + 5),
                                   lines.append, 3.0)
    limits = f"MNT1_PITCH_MIN {GimbalParams().pitch_min_deg:g}, MNT1_PITCH_MAX " \
             f"{GimbalParams().pitch_max_deg:g} deg"
    assert lines == [f"mount limits: {limits}; all 4 gimbal pitches inside"]

"""Issue 15 items 1 and 2 on the real ArduCopter (../shared/sitl, the `arducopter` fixture):
the home check refuses a mission planned elsewhere, and an enabled fence makes a vehicle
pushed outside it (GUIDED) breach and return."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs_planner.errors import FlightError
from gcs_planner.link.connection import LinkOptions, connect
from gcs_planner.link.fence import configure_fence
from gcs_planner.link.home_check import wait_and_check_home
from gcs_planner.link.params import ParamClient
from gcs_planner.link.transfer.client import MissionClient
from gcs_planner.link.transport import upload_mission
from gcs_planner.mission.formats import read_mission_dir
from gcs_planner.mission.samples import DEFAULT_HOME, sample_mission

REPO = Path(__file__).resolve().parents[1]


def test_real_arducopter_home_check_and_fence_breach(arducopter) -> None:
    from fence_flight import push_outside

    vehicle = arducopter(home=(DEFAULT_HOME.lat, DEFAULT_HOME.lon, DEFAULT_HOME.alt), speedup=10)
    mission = sample_mission("ardupilot")  # fence: x -30..30 m, y -10..110 m around home; ceiling 60 m
    elsewhere = read_mission_dir(REPO / "missions" / "single-tower")  # planned in Changsha
    lines: list[str] = []
    with connect(vehicle.url, LinkOptions(heartbeat_timeout=30)) as link:
        with pytest.raises(FlightError, match=r"not arming: the vehicle's home 47\.39774\d,8\.54559\d is \d+ m from "
                                              r"the mission's planned home 28\.201136,112\.938528"):
            wait_and_check_home(link, elsewhere.home, 50.0, 90.0)
        wait_and_check_home(link, mission.home, 50.0, 90.0)  # where it was planned: accepted

        params = ParamClient(link)
        assert params.read("FENCE_ENABLE").value == 0.0  # the firmware default: a fence that does nothing
        upload_mission(MissionClient(link), mission, lines.append)
        result = configure_fence(link, mission, lines.append)
        assert result is not None and result.enabled, lines
        assert params.read("FENCE_ALT_MAX").value == 60.0 and params.read("FENCE_TYPE").value == 5.0

        # ArduCopter refuses a GUIDED destination outside the enabled fence...
        refused = push_outside(link, mission, (0.0, -60.0, 10.0), timeout=5.0)
        assert refused.reposition == "MAV_RESULT_FAILED" and refused.farthest_m < 3.0, refused
        # ...and its fence avoidance (AVOID_ENABLE, default on) stops a velocity push short of it:
        stopped = push_outside(link, mission, (0.0, 0.0, 10.0), timeout=8.0, velocity=(0.0, -3.0))
        assert stopped.modes[-1] == "GUIDED" and stopped.farthest_m < 10.0, stopped  # the edge is 10 m south
        # with avoidance off, the push crosses the edge: the breach and its action
        assert params.set("AVOID_ENABLE", 0).value == 0.0
        run = push_outside(link, mission, (0.0, 0.0, 10.0), timeout=120.0, velocity=(0.0, -3.0))
    breach_texts = [t for t in run.texts if "ence" in t]
    print("modes", run.modes, "fence texts", breach_texts, "FENCE_STATUS", run.fence_status[-3:],
          "farthest", run.farthest_m, "reposition", run.reposition)
    assert run.modes[-1] in ("RTL", "LAND"), (run.modes, run.texts, run.farthest_m, run.reposition)
    assert any("breach" in t.lower() for t in breach_texts), run.texts[-10:]

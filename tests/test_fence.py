"""Issue 15 item 2: the fence is enabled for real (parameters set and read back), with the
plan's ceiling and an action, `--no-fence` opts out, and the built-in vehicle honours it."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from gcs_planner.autopilot import Autopilot
from gcs_planner.link.connection import LinkOptions, connect
from gcs_planner.link.fence import configure_fence, fence_parameters
from gcs_planner.link.params import ParamClient
from gcs_planner.link.transfer.client import MissionClient
from gcs_planner.link.transport import upload_mission
from gcs_planner.mission.samples import sample_mission
from gcs_planner.sim.fence import SimFence, inside


def test_ardupilot_parameters_from_the_plan() -> None:
    mission = sample_mission("ardupilot")  # a 4-corner inclusion polygon, ceiling 60 m
    assert fence_parameters(mission, Autopilot.ARDUPILOT) == (
        ("FENCE_TYPE", 5.0), ("FENCE_ALT_MAX", 60.0), ("FENCE_ACTION", 1.0), ("FENCE_MARGIN", 2.0),
        ("FENCE_ENABLE", 1.0))
    no_polygon = replace(mission, fence=())
    assert dict(fence_parameters(no_polygon, Autopilot.ARDUPILOT))["FENCE_TYPE"] == 1.0
    assert fence_parameters(replace(no_polygon, fence_max_alt=None), Autopilot.ARDUPILOT) == ()


def test_px4_parameters_from_the_plan() -> None:
    assert fence_parameters(sample_mission("px4"), Autopilot.PX4) == (("GF_ACTION", 3.0), ("GF_MAX_VER_DIST", 60.0))


@pytest.mark.parametrize("point, expected", [((0, 0), True), ((0, -11), False), ((29, 109), True), ((31, 50), False)])
def test_point_in_polygon(point, expected) -> None:
    square = ((-30.0, -10.0), (30.0, -10.0), (30.0, 110.0), (-30.0, 110.0))
    assert inside(point, square) is expected


def test_configure_sets_and_reads_back_on_the_sim(tmp_path: Path) -> None:
    from sim_helpers import start_sim

    mission = sample_mission("ardupilot")
    lines: list[str] = []
    with start_sim("ardupilot", speedup=20) as sim, connect(sim.url, LinkOptions(heartbeat_timeout=10)) as link:
        params = ParamClient(link)
        assert params.read("FENCE_ENABLE").value == 0.0  # ArduCopter's default: the fence does nothing
        assert params.read("FENCE_ALT_MAX").value == 100.0
        upload_mission(MissionClient(link), mission, lines.append)
        result = configure_fence(link, mission, lines.append)
        assert result is not None and result.enabled
        for name, value in fence_parameters(mission, Autopilot.ARDUPILOT):
            assert params.read(name).value == value  # a fresh read, not the echo of the set
    assert lines[-1] == ("fence: enabled (FENCE_ENABLE 1), ceiling + polygon (FENCE_TYPE 5), ceiling 60 m above "
                         "home, action RTL or land (FENCE_ACTION 1), margin 2 m; read back")


def test_no_fence_leaves_the_vehicle_as_it_is() -> None:
    from sim_helpers import start_sim

    mission = sample_mission("ardupilot")
    lines: list[str] = []
    with start_sim("ardupilot", speedup=20) as sim, connect(sim.url, LinkOptions(heartbeat_timeout=10)) as link:
        result = configure_fence(link, mission, lines.append, enable=False)
        assert result is not None and not result.enabled
        assert ParamClient(link).read("FENCE_ENABLE").value == 0.0
    assert lines[-1].startswith("fence: NOT enabled (FENCE_ENABLE 0)") and "--no-fence" in lines[-1]


def test_sim_refuses_a_destination_outside_then_breaches_and_returns(tmp_path: Path) -> None:
    """As the real ArduCopter (tests/test_safety_sitl.py): a GUIDED destination outside the
    enabled fence is FAILED; a vehicle that is outside when the fence is enabled breaches
    and returns."""
    import time

    from fence_flight import push_outside, reposition
    from sim_helpers import start_sim

    from gcs_planner.geo import LocalFrame
    from gcs_planner.link.action import mode_name

    mission = sample_mission("ardupilot")
    frame = LocalFrame(mission.home)
    # 20x, watched 1.5 s: the 30 s of vehicle time 10x and 3 s watched (when it keeps up)
    with start_sim("ardupilot", speedup=20) as sim, connect(sim.url, LinkOptions(heartbeat_timeout=10)) as link:
        upload_mission(MissionClient(link), mission, lambda _: None)
        configure_fence(link, mission, lambda _: None)
        refused = push_outside(link, mission, (0.0, -60.0, 10.0), timeout=1.5)  # 50 m beyond the south edge
        assert refused.reposition == "MAV_RESULT_FAILED" and refused.farthest_m < 3.0, refused
        params = ParamClient(link)
        params.set("FENCE_ENABLE", 0)
        assert reposition(link, frame, (0.0, -30.0, 10.0)) == "MAV_RESULT_ACCEPTED"
        texts: list[str] = []
        with link.subscribe(("STATUSTEXT",), lambda m: texts.append(m.text) or True):
            deadline = time.monotonic() + 60
            while (pos := link.latest("GLOBAL_POSITION_INT")) is None or \
                    frame.to_enu(pos.lat / 1e7, pos.lon / 1e7, mission.home.alt)[1] > -20.0:
                assert time.monotonic() < deadline, "never left the fence"
                time.sleep(0.1)
            params.set("FENCE_ENABLE", 1)  # outside now
            while mode_name(link.autopilot, link.latest("HEARTBEAT").custom_mode) != "RTL":
                assert time.monotonic() < deadline, texts
                time.sleep(0.1)
            while "Polygon fence breached" not in texts:  # the real ArduCopter's words
                assert time.monotonic() < deadline, texts
                time.sleep(0.05)


def test_sim_without_fence_enable_flies_out(tmp_path: Path) -> None:
    """The same push with FENCE_ENABLE left at 0: nothing happens (today's behaviour)."""
    from fence_flight import push_outside
    from sim_helpers import start_sim

    mission = sample_mission("ardupilot")
    # 20x, watched 4 s: the 80 s of vehicle time 10x and 8 s watched (when it keeps up); it
    # is 60 m out after ~8 s of them
    with start_sim("ardupilot", speedup=20) as sim, connect(sim.url, LinkOptions(heartbeat_timeout=10)) as link:
        upload_mission(MissionClient(link), mission, lambda _: None)
        run = push_outside(link, mission, (0.0, -60.0, 10.0), timeout=4.0)
    assert not any("fence breached" in t for t in run.texts) and run.modes[-1] == "GUIDED", (run.modes, run.texts)
    assert run.farthest_m > 20.0, run  # it did fly out (the south edge is 10 m from home)


def test_sim_fence_ignores_px4_and_disarmed() -> None:
    fence = SimFence()
    calls: list[str] = []

    class S:
        armed, landed, time_s, position = False, True, 1.0, (0.0, -50.0, 0.0)

    fence.check(1.0, lambda: S, lambda n: {"FENCE_ENABLE": 1, "FENCE_TYPE": 5, "FENCE_ALT_MAX": 60,
                                           "FENCE_ACTION": 1}[n], lambda *_: calls.append("text"), calls.append)
    assert calls == [] and fence.breaches == 0


def test_cli_fly_sim_enables_the_fence_and_no_fence_opts_out(sample_flown_by_fly) -> None:
    # fly --sim of the sample mission (tests/conftest.py, shared with test_camera_check)
    out = sample_flown_by_fly
    assert out.exit_code == 0, out.output
    assert "fence: enabled (FENCE_ENABLE 1), ceiling + polygon" in out.output
    assert json.loads((out.out / "flight.json").read_text())["outcome"] == "completed"


def test_sim_fence_ceiling_breach_lands_with_action_2() -> None:
    from gcs_planner.geo import GeoPoint
    from gcs_planner.sim.events import FlightMode

    fence = SimFence()
    texts: list[str] = []
    modes: list[str] = []
    params = {"FENCE_ENABLE": 1, "FENCE_TYPE": 1, "FENCE_ALT_MAX": 60, "FENCE_ACTION": 2}

    class S:
        armed, landed, mode, home = True, False, FlightMode.AUTO, GeoPoint(47.0, 8.0, 400.0)
        position = (0.0, 0.0, 59.0)

    fence.check(1.0, lambda: S, params.__getitem__, lambda _sev, text: texts.append(text), modes.append)
    assert texts == [] and modes == []
    S.position = (0.0, 0.0, 61.0)
    fence.check(1.05, lambda: S, params.__getitem__, lambda _sev, text: texts.append(text), modes.append)
    assert texts == [] and modes == []  # within the check period: not looked at yet
    fence.check(1.2, lambda: S, params.__getitem__, lambda _sev, text: texts.append(text), modes.append)
    fence.check(1.4, lambda: S, params.__getitem__, lambda _sev, text: texts.append(text), modes.append)
    assert texts == ["Max Alt fence breached"] and modes == ["LAND"]  # acted on once per breach


def test_px4_fence_parameters_set_bytewise_and_read_back() -> None:
    from sim_helpers import start_sim

    mission = sample_mission("px4")
    lines: list[str] = []
    with start_sim("px4", speedup=20) as sim, connect(sim.url, LinkOptions(heartbeat_timeout=10)) as link:
        params = ParamClient(link)
        assert params.read("GF_ACTION").value == 2.0  # PX4's default: Hold; an INT32 sent bytewise
        result = configure_fence(link, mission, lines.append)
        assert result is not None and params.read("GF_ACTION").value == 3.0
        assert params.read("GF_MAX_VER_DIST").value == 60.0
    assert lines[-1] == ("fence: polygon enforced by PX4, action return (GF_ACTION 3), ceiling 60 m above home "
                         "(GF_MAX_VER_DIST); read back")

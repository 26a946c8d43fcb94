"""Our files as other tools read them: pymavlink's MAVWPLoader and MAVSDK's MissionRaw import.

MAVSDK 4.1's importers are methods of the MissionRaw plugin, which needs a System. No
vehicle is needed: a ``raw://`` connection takes bytes from us, and one HEARTBEAT
(autopilot ArduPilot or PX4) makes MAVSDK create the System, so the test runs MAVSDK's
own parser (mission_import.cpp) without a socket. The import depends on the autopilot
type: for ArduPilot it puts ``plannedHomePosition`` back at seq 0 (as MAV_FRAME_GLOBAL_INT,
where we write MAV_FRAME_GLOBAL like QGC and Mission Planner; both are AMSL and
ArduPilot overwrites seq 0 anyway).
"""

from __future__ import annotations

import math

import mavsdk
import pytest
from mavsdk.plugins.mission_raw import MissionRaw, MissionRawError
from pymavlink import mavwp
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.errors import MissionError
from gcs_planner.link.mavsdk_backend import first_autopilot
from gcs_planner.mission.file_frames import to_file
from gcs_planner.mission.flavours import build_mission
from gcs_planner.mission.formats import read_plan, write_mission_files
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import uses_lat_lon
from gcs_planner.mission.samples import sample_route
from gcs_planner.mission.validate import item_differences

AUTOPILOTS = {"ardupilot": mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, "px4": mavlink.MAV_AUTOPILOT_PX4}
VARIANTS = [("ardupilot", {}), ("ardupilot", {"heading": "yaw", "altitude_frame": "amsl"}),
            ("ardupilot", {"rtl": False}), ("px4", {}), ("px4", {"altitude_frame": "amsl"})]


@pytest.fixture(scope="module")
def mission_raw():
    """MissionRaw plugins for a fake ArduPilot and a fake PX4 system, by flavour."""
    instances, plugins = [], {}
    for name, autopilot in AUTOPILOTS.items():
        sdk = mavsdk.Mavsdk(mavsdk.Configuration.create_with_component_type(
            mavsdk.ComponentType.GROUND_STATION))
        instances.append(sdk)
        sdk.add_any_connection_with_handle("raw://")
        encoder = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        heartbeat = encoder.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, autopilot, 0, 0,
                                             mavlink.MAV_STATE_STANDBY)
        sdk.pass_received_raw_bytes(heartbeat.pack(encoder))
        system = first_autopilot(sdk, 5.0)
        if system is None:
            pytest.fail(f"MAVSDK did not create a {name} system from a HEARTBEAT")
        plugins[name] = MissionRaw(system)
    yield plugins
    for sdk in instances:
        sdk.destroy()


def _ours(raw) -> list[MissionItem]:
    return [MissionItem(seq=i.seq, frame=i.frame, command=i.command, current=i.current,
                        autocontinue=i.autocontinue, param1=i.param1, param2=i.param2,
                        param3=i.param3, param4=i.param4, x=i.x, y=i.y, z=i.z,
                        mission_type=i.mission_type) for i in raw]


@pytest.fixture(params=VARIANTS, ids=lambda v: f"{v[0]}-{'-'.join(map(str, v[1].values()))}")
def written(request, tmp_path):
    autopilot, kwargs = request.param
    mission = build_mission(sample_route(), autopilot, **kwargs)
    return mission, write_mission_files(mission, tmp_path, route=sample_route())


def test_waypoints_load_in_pymavlink_with_the_same_items(written):
    mission, files = written
    loader = mavwp.MAVWPLoader()
    home_line = 0 if mission.flavour.has_home_item else 1
    assert loader.load(str(files.waypoints)) == len(mission.items) + home_line
    for item in mission.items:
        wp = loader.wp(item.seq + home_line)
        # the file holds frames 0/3/10, the mission (wire form) 5/6/11 of the same meaning
        assert (wp.seq, wp.frame, wp.command, wp.current, wp.autocontinue) == (
            item.seq + home_line, to_file(item).frame, item.command, item.current,
            item.autocontinue)
        for got, want in ((wp.param1, item.param1), (wp.param2, item.param2),
                          (wp.param3, item.param3), (wp.param4, item.param4)):
            assert (math.isnan(got) and math.isnan(want)) or got == pytest.approx(want, rel=1e-6)
        scale = 1e7 if uses_lat_lon(item.frame, item.command) else 1.0
        assert (round(wp.x * scale), round(wp.y * scale)) == (item.x, item.y)
        assert wp.z == pytest.approx(item.z, abs=1e-5)


def test_plan_imports_in_mavsdk_with_the_same_items(written, mission_raw):
    mission, files = written
    data = mission_raw[mission.flavour.value].import_qgroundcontrol_mission(str(files.plan))
    got = _ours(data.mission_items)
    if mission.flavour.has_home_item:
        home, ref = got[0], mission.items[0]
        assert home.frame == mavlink.MAV_FRAME_GLOBAL_INT  # MAVSDK's choice for seq 0
        assert (home.command, home.x, home.y) == (ref.command, ref.x, ref.y)
        assert home.z == pytest.approx(ref.z, abs=1e-3)
    skip = {0} if mission.flavour.has_home_item else set()
    assert [to_file(i).frame for i in mission.items if i.seq not in skip] == \
        [i.frame for i in got if i.seq not in skip]
    assert item_differences(mission.items, got, skip_seq=skip, frames_by_meaning=True) == []
    assert item_differences(mission.fence, _ours(data.geofence_items)) == []
    assert item_differences(mission.rally, _ours(data.rally_items)) == []


def test_waypoints_import_in_mavsdk_with_its_line_zero_rule(written, mission_raw):
    """MAVSDK 4.1's Mission Planner import turns every line of the file into an item,
    line 0 (home) included, and for ArduPilot puts one more home in front. So a PX4
    mission gets the home line as a first waypoint at ground level, and an ArduPilot one
    gets home twice; all other items come unchanged (MAVSDK sets its own ``current``
    flags). With MAVSDK, use the .plan."""
    mission, files = written
    data = mission_raw[mission.flavour.value].import_mission_planner_mission(
        str(files.waypoints))
    got = _ours(data.mission_items)
    lines = mission.items if mission.flavour.has_home_item else (
        _home_line(mission),) + mission.items
    extra = 1 if mission.flavour.has_home_item else 0
    assert len(got) == len(lines) + extra
    if extra:
        assert (got[0].command, got[0].x, got[0].y) == (lines[0].command, lines[0].x, lines[0].y)
    renumbered = [MissionItem(**{**i.__dict__, "seq": i.seq - extra}) for i in got[extra:]]
    expected = [MissionItem(**{**i.__dict__, "seq": n}) for n, i in enumerate(lines)]
    assert item_differences(expected, renumbered, check_current=False,
                            frames_by_meaning=True) == []


def _home_line(mission) -> MissionItem:
    from gcs_planner.mission.builders import home_item

    return home_item(mission.home.lat, mission.home.lon, mission.home.alt)


def test_mission_planner_fixture_reads_like_pymavlink_reads_it(data_dir):
    from gcs_planner.mission.formats import read_waypoints

    path = data_dir / "mission" / "mission_planner.waypoints"
    ours = read_waypoints(path, "ardupilot")
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(ours.items)
    for item in ours.items:
        wp = loader.wp(item.seq)
        assert (wp.command, wp.frame, wp.current) == (item.command, to_file(item).frame,
                                                      item.current)
        scale = 1e7 if uses_lat_lon(item.frame, item.command) else 1.0
        assert round(wp.x * scale) == item.x


def test_qgc_fixture_reads_like_mavsdk_reads_it(data_dir, mission_raw):
    path = data_dir / "mission" / "qgc_ardupilot.plan"
    ours = read_plan(path)
    data = mission_raw["ardupilot"].import_qgroundcontrol_mission(str(path))
    assert item_differences(ours.items, _ours(data.mission_items), skip_seq={0},
                            frames_by_meaning=True) == []
    assert item_differences(ours.fence, _ours(data.geofence_items)) == []
    assert item_differences(ours.rally, _ours(data.rally_items)) == []


# MAVSDK rejects these too; the other broken fixtures MAVSDK accepts (it does not check
# fileType, reads a missing items array as none and missing params as NaN), we do not.
BOTH_REJECT = ["broken_wrong_version.plan", "broken_mission_wrong_version.plan",
               "broken_bad_json.plan", "broken_missing_mission.plan",
               "broken_geofence_version.plan", "broken_home_position.plan"]


@pytest.mark.parametrize("name", BOTH_REJECT)
def test_broken_plans_are_refused_by_mavsdk_as_by_us(data_dir, mission_raw, name):
    path = data_dir / "mission" / name
    with pytest.raises(MissionRawError):
        mission_raw["ardupilot"].import_qgroundcontrol_mission(str(path))
    with pytest.raises(MissionError):
        read_plan(path)

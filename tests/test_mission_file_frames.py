"""Frames and altitudes in our files, read the way QGroundControl and Mission Planner read them.

QGroundControl's reading rule, re-implemented from ``src/MissionManager/SimpleMissionItem.cc``
(mavlink/qgroundcontrol, the QGC 4.x source found with the search tool):

* ``SimpleMissionItem::load(const QJsonObject&, ...)``: for an item that
  ``specifiesAltitude()`` (every command with a coordinate, ROI_LOCATION included), if
  any of ``AltitudeMode`` / ``Altitude`` / ``AMSLAltAboveTerrain`` is present, all three
  must be (``JsonHelper::validateKeys`` with required = true; null stands for NaN), and
  the altitude mode and altitude come from them. Otherwise
  ``_altitudeMode = _missionItem.relativeAltitude() ? AltitudeModeRelative
  : AltitudeModeAbsolute`` and the altitude is ``params[6]``.
* ``MissionItem::relativeAltitude()``: ``frame() == MAV_FRAME_GLOBAL_RELATIVE_ALT`` (3
  only: a frame-6 item is read as absolute).
* ``QGroundControlQmlGlobal::AltMode``: Mixed 0, Relative 1, Absolute 2,
  CalcAboveTerrain 3, TerrainFrame 4.
* ``SimpleMissionItem::friendlyEditAllowed()``: with autoContinue, an altitude item
  is editable only in MAV_FRAME_GLOBAL, _RELATIVE_ALT or _TERRAIN_ALT (0, 3, 10).
"""

from __future__ import annotations

import json
import math

import pytest
from pymavlink import mavwp
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.mission.file_frames import FILE_FRAME, to_file, to_wire
from gcs_planner.mission.formats import read_plan, read_waypoints, write_mission_files
from gcs_planner.mission.model import uses_lat_lon
from gcs_planner.mission.samples import sample_mission, sample_route
from gcs_planner.mission.validate import item_differences

QGC_RELATIVE, QGC_ABSOLUTE, QGC_TERRAIN_FRAME = 1, 2, 4
_QGC_KEYS = ("AltitudeMode", "Altitude", "AMSLAltAboveTerrain")
#: commands QGC's MavCmdInfoCommon.json marks specifiesCoordinate (those we write)
_QGC_COORDINATE = {mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_TAKEOFF,
                   mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_DO_SET_ROI_LOCATION}


def qgc_altitude(item: dict, home_alt: float) -> float:
    """The altitude AMSL QGroundControl's loader gives a .plan SimpleItem (rule above)."""
    present = [k for k in _QGC_KEYS if k in item]
    if present:
        if len(present) != 3:
            raise ValueError(f"QGC rejects the item: {set(_QGC_KEYS) - set(present)} missing")
        for key in _QGC_KEYS:
            if item[key] is not None and not isinstance(item[key], (int, float)):
                raise ValueError(f"QGC rejects {key}={item[key]!r}: not a Double")
        mode = int(item["AltitudeMode"])
        alt = math.nan if item["Altitude"] is None else float(item["Altitude"])
    else:
        mode = QGC_RELATIVE if item["frame"] == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT \
            else QGC_ABSOLUTE
        alt = float(item["params"][6])
    if mode == QGC_RELATIVE:
        return home_alt + alt
    if mode == QGC_ABSOLUTE:
        return alt
    raise ValueError(f"altitude mode {mode} needs terrain data")


def _intended_amsl(item, home_alt: float) -> float:
    rel = item.frame in (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                         mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    return home_alt + item.z if rel else item.z


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
@pytest.mark.parametrize("frame", ["relative", "amsl"])
def test_qgc_reads_every_coordinate_item_at_the_altitude_we_mean(tmp_path, autopilot, frame):
    mission = sample_mission(autopilot, altitude_frame=frame)
    files = write_mission_files(mission, tmp_path, route=sample_route())
    plan = json.loads(files.plan.read_text())
    home_alt = plan["mission"]["plannedHomePosition"][2]
    items = mission.items[1:] if mission.flavour.has_home_item else mission.items
    checked = 0
    for item, obj in zip(items, plan["mission"]["items"], strict=True):
        if obj["command"] not in _QGC_COORDINATE:
            continue
        assert qgc_altitude(obj, home_alt) == pytest.approx(_intended_amsl(item, home_alt),
                                                            abs=1e-6), obj
        checked += 1
    rois = sum(o["command"] == mavlink.MAV_CMD_DO_SET_ROI_LOCATION
               for o in plan["mission"]["items"])
    assert checked >= 5 and (autopilot == "px4" or rois == 4)


def test_qgc_rule_catches_a_frame_6_roi_without_keys():
    # the shape today's writer produced for every ROI: frame 6, no altitude keys
    roi = {"command": mavlink.MAV_CMD_DO_SET_ROI_LOCATION, "frame": 6,
           "params": [0, 0, 0, 0, 47.0, 8.0, 28.0]}
    assert qgc_altitude(roi, 488.0) == 28.0  # taken as AMSL: under the ground
    assert qgc_altitude({**roi, "frame": 3}, 488.0) == 516.0
    with pytest.raises(ValueError, match="missing"):
        qgc_altitude({**roi, "Altitude": 28.0}, 488.0)


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
@pytest.mark.parametrize("frame", ["relative", "amsl"])
def test_files_hold_frames_qgc_edits_and_read_back_as_wire_frames(tmp_path, autopilot, frame):
    mission = sample_mission(autopilot, altitude_frame=frame)
    assert {i.frame for i in mission.items if uses_lat_lon(i.frame, i.command)} - {0} <= \
        set(FILE_FRAME)  # in memory (and on the wire): the _INT forms
    files = write_mission_files(mission, tmp_path, route=sample_route())
    plan = json.loads(files.plan.read_text())
    for obj in plan["mission"]["items"]:
        if obj["command"] in _QGC_COORDINATE:
            assert obj["frame"] in (0, 3, 10) and obj["autoContinue"], obj  # friendlyEdit
    loader = mavwp.MAVWPLoader()
    loader.load(str(files.waypoints))
    for n in range(loader.count()):
        wp = loader.wp(n)
        if uses_lat_lon(wp.frame, wp.command):
            assert wp.frame in (0, 3, 10), (n, wp.frame)  # Mission Planner's altitude modes
    assert item_differences(mission.items, read_plan(files.plan).items) == []
    assert item_differences(mission.items, read_waypoints(files.waypoints, autopilot).items) == []


def test_wire_and_file_forms_are_inverse_and_leave_commands_alone():
    for item in sample_mission("ardupilot").items:
        assert to_wire(to_file(item)) == (to_wire(item))
        if not uses_lat_lon(item.frame, item.command):
            assert to_file(item) == item

"""Edited mission files are refused by every upload path before anything is sent (issue 29).

The seven edits of the issue, made to a copy of the planned example (missions/single-tower,
with its scene.json and summary.json): `upload` and `fly` against the scripted vehicle
must exit 4 with one line naming the file and the item, and the vehicle must have
received nothing at all (the check runs before the link is opened).
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest
from fake_vehicle import VehicleConfig, fake_vehicle

from gcs_planner.cli import main
from gcs_planner.errors import MissionError
from gcs_planner.mission.formats import read_mission_dir
from gcs_planner.mission.samples import sample_mission
from gcs_planner.mission.upload_rules import check_upload_rules

REPO = Path(__file__).resolve().parents[1]
SINGLE = REPO / "missions" / "single-tower"
KM5 = 0.045  #: degrees of latitude, about 5 km


def _first_waypoint(plan: dict) -> int:
    """Index in the .plan's item list of its first NAV_WAYPOINT (QGC number = index + 1)."""
    return next(i for i, it in enumerate(plan["mission"]["items"]) if it["command"] == 16)


def _far(plan: dict, summary: dict) -> None:
    plan["mission"]["items"][_first_waypoint(plan)]["params"][4] += KM5


def _high(plan: dict, summary: dict) -> None:
    plan["mission"]["items"][_first_waypoint(plan)]["params"][6] = 2000.0


def _low(plan: dict, summary: dict) -> None:
    plan["mission"]["items"][_first_waypoint(plan)]["params"][6] = -50.0


def _fence_corner(plan: dict, summary: dict) -> None:
    plan["geoFence"]["polygons"][0]["polygon"][0][0] += KM5


def _powers(plan: dict, summary: dict) -> None:
    summary["uav_battery"].update(hover_power_w=1.0, cruise_power_w=1.0)


def _nan_latitude(plan: dict, summary: dict) -> None:
    plan["mission"]["items"][_first_waypoint(plan)]["params"][4] = None


def _ceiling(plan: dict, summary: dict) -> None:
    plan["gcsPlanner"]["fenceMaxAltitude"] = 20.0  # the waypoints fly at ~41 m


#: the first waypoint: its QGC item number is its index + 1 (home is seq 0; the move mission's
#: speed items come before it)
FIRST_WP = _first_waypoint(json.loads((SINGLE / "mission.plan").read_text()))
WP = rf"mission item {FIRST_WP + 1} \(NAV_WAYPOINT"
EDITS = [
    (_far, rf"{WP}.* is outside fence shape 1"),
    (_high, rf"{WP}.* is at 2000.0 m above home, over the fence ceiling \d+ m"),
    (_low, rf"{WP}.* is at -50.0 m above home, 50.0 m below the ground in scene.json"),
    (_fence_corner, r"fence vertex 1 \(shape 1\) .* is \d{4} m from the home and from every item"),
    (_powers, r"summary.json: uav_battery.(cruise|hover)_power_w: got 1.0, expected a value in \[10"),
    (_nan_latitude, rf"mission.items\[{FIRST_WP}\].params\[4:6\]: latitude of NAV_WAYPOINT is not a finite number"),
    (_ceiling, rf"mission item 1 \(NAV_TAKEOFF.* is at 41.3 m above home, over the fence ceiling 20 m"),
]


def _edited(tmp_path: Path, edit) -> Path:  # noqa: ANN001
    folder = tmp_path / "edited"
    shutil.copytree(SINGLE, folder)
    plan = json.loads((folder / "mission.plan").read_text())
    summary = json.loads((folder / "summary.json").read_text())
    edit(plan, summary)
    (folder / "mission.plan").write_text(json.dumps(plan, indent=1))
    (folder / "summary.json").write_text(json.dumps(summary, indent=1))
    return folder


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    with pytest.raises(SystemExit) as exit_info:
        main(args)
    return int(exit_info.value.code), capsys.readouterr().err


@pytest.mark.parametrize("edit,message", EDITS, ids=[e.__name__.strip("_") for e, _ in EDITS])
def test_an_edited_file_is_refused_by_upload_and_fly_before_anything_is_sent(tmp_path, capsys, edit, message):
    folder = _edited(tmp_path, edit)
    with fake_vehicle(VehicleConfig()) as vehicle:
        code, err = _run(["upload", str(folder), "--connect", vehicle.url], capsys)
        assert code == 4 and len(err.strip().splitlines()) == 1, err
        assert str(folder) in err and __import__("re").search(message, err), err
        code, err2 = _run(["fly", str(folder), "--connect", vehicle.url, "-o", str(tmp_path / "out")], capsys)
        assert code == 4 and __import__("re").search(message, err2), err2
        assert vehicle.received == [], vehicle.received  # not a heartbeat: nothing was sent
    assert not (tmp_path / "out").exists()  # and nothing written


def test_the_planned_examples_pass_the_rules() -> None:
    for name in ("single-tower", "line-220kv", "line-220kv-px4"):
        check_upload_rules(read_mission_dir(REPO / "missions" / name))
    check_upload_rules(sample_mission("ardupilot"))
    check_upload_rules(sample_mission("px4"))


def test_a_rally_point_above_the_ceiling_and_an_exclusion_zone_are_refused() -> None:
    from dataclasses import replace

    from gcs_planner.mission import builders as b
    from gcs_planner.mission.model import number_items

    mission = sample_mission("ardupilot")
    high = replace(mission, rally=number_items([replace(r, z=mission.fence_max_alt) for r in mission.rally]))
    with pytest.raises(MissionError, match=r"rally point 1 is at 60.0 m above home, over the fence ceiling"):
        check_upload_rules(high)
    home = mission.home
    d = 0.0002  # ~20 m square around home
    zone = b.fence_polygon([(home.lat - d, home.lon - d), (home.lat - d, home.lon + d),
                            (home.lat + d, home.lon + d), (home.lat + d, home.lon - d)], inclusion=False)
    with pytest.raises(MissionError, match=r"the planned home is inside fence shape 2 \(exclusion\)"):
        check_upload_rules(replace(mission, fence=number_items([*mission.fence, *zone])))
    assert math.isfinite(mission.fence_max_alt)

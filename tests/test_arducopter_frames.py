"""Our .plan's mission on the real ArduCopter (../shared/sitl): sent as MISSION_ITEM_INT in
frames 5/6, stored and reported by the firmware in frames 0/3, which is what our file holds.

Needs the SITL binary (the ``arducopter`` fixture skips with the reason without it).
"""

from __future__ import annotations

import json

from gcs_planner.link.connection import LinkOptions, connect
from gcs_planner.link.transfer.client import MissionClient
from gcs_planner.link.transfer.compare import compare_missions
from gcs_planner.mission.file_frames import FILE_FRAME, same_meaning
from gcs_planner.mission.formats import read_plan
from gcs_planner.mission.model import uses_lat_lon


def test_our_plan_uploads_as_int_frames_and_downloads_as_the_files_frames(arducopter, repo_root):
    path = repo_root / "missions" / "single-tower" / "mission.plan"
    plan = json.loads(path.read_text())
    file_frames = [o["frame"] for o in plan["mission"]["items"]]
    mission = read_plan(path)
    sent = list(mission.items)
    positional = [i for i in sent[1:] if uses_lat_lon(i.frame, i.command)]
    assert positional and all(i.frame in FILE_FRAME for i in positional)  # _INT on the wire
    home = mission.home
    vehicle = arducopter(home=(home.lat, home.lon, home.alt), speedup=10)
    with connect(vehicle.url, LinkOptions(heartbeat_timeout=30.0)) as link:
        link.wait_heartbeat(30.0)
        client = MissionClient(link)
        client.upload(sent)
        got, _ = client.download()
    assert compare_missions(sent, got, client.autopilot, 0) == []  # equal by meaning
    for n, (a, b) in enumerate(zip(sent[1:], got[1:]), start=1):
        if uses_lat_lon(a.frame, a.command):
            assert same_meaning(a.frame, b.frame), n
            assert b.frame == file_frames[n - 1], (n, b.frame, file_frames[n - 1])
    assert {b.frame for a, b in zip(sent[1:], got[1:]) if uses_lat_lon(a.frame, a.command)} \
        <= {0, 3}

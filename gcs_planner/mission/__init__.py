"""Mission items, autopilot flavours, fence and rally, and mission file formats.

Pure: nothing here opens a socket (that is :mod:`gcs_planner.link`).

- :mod:`.items`: MissionItem (MISSION_ITEM_INT), MissionType
- :mod:`.builders`: one function per MAV_CMD we use
- :mod:`.model`: Mission, Autopilot, PhotoPoint, fence shapes
- :mod:`.flavours`: build_mission(route, autopilot, ...) for ArduPilot and PX4
- :mod:`.validate`: validate_mission, item_differences
- :mod:`.formats`: .plan / .waypoints / GeoJSON writers and readers, write_mission_files
- :mod:`.samples`: a small hand-made route and mission for tests

The names below are imported on first use (PEP 562), not with the package: the
simulated vehicle needs ``mission.items`` alone, and importing ``flavours`` with it
pulled in the capture planner, the site loader, the scene and scipy.optimize, about
0.85 s of CPU in every ``gcs-planner sim`` and ``fly --sim`` vehicle process.
"""

from __future__ import annotations

import importlib
from typing import Any

#: public name -> the module that defines it
_WHERE = {
    "Autopilot": "gcs_planner.autopilot",
    "build_mission": "gcs_planner.mission.flavours",
    "MissionFiles": "gcs_planner.mission.formats", "read_plan": "gcs_planner.mission.formats",
    "read_waypoints": "gcs_planner.mission.formats", "write_geojson": "gcs_planner.mission.formats",
    "write_mission_files": "gcs_planner.mission.formats", "write_plan": "gcs_planner.mission.formats",
    "write_waypoints": "gcs_planner.mission.formats",
    "MissionItem": "gcs_planner.mission.items", "MissionType": "gcs_planner.mission.items",
    "Mission": "gcs_planner.mission.model", "PhotoPoint": "gcs_planner.mission.model",
    "item_differences": "gcs_planner.mission.validate", "validate_mission": "gcs_planner.mission.validate",
}


def __getattr__(name: str) -> Any:
    """Import a public name's module on first use."""
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once: later look-ups skip this function
    return value


__all__ = [
    "Autopilot", "Mission", "MissionFiles", "MissionItem", "MissionType", "PhotoPoint",
    "build_mission", "item_differences", "read_plan", "read_waypoints", "validate_mission",
    "write_geojson", "write_mission_files", "write_plan", "write_waypoints",
]

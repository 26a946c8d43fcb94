"""Mission files: QGroundControl ``.plan``, ``QGC WPL 110`` ``.waypoints``, GeoJSON.

One entry point for callers; each format lives in its own module
(:mod:`plan_file`, :mod:`wpl_file`, :mod:`geojson_file`). Every write is atomic.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from gcs_planner.autopilot import Autopilot
from gcs_planner.errors import MissionError
from gcs_planner.mission.geojson_file import (
    Feature,
    line_feature,
    mission_geojson,
    point_feature,
    write_geojson,
)
from gcs_planner.mission.model import Mission
from gcs_planner.mission.plan_file import (
    plan_dict,
    plan_from_dict,
    read_plan,
    write_plan,
)
from gcs_planner.mission.validate import validate_mission
from gcs_planner.mission.wpl_file import read_waypoints, waypoints_text, write_waypoints
from gcs_planner.outdir import check_complete
from gcs_planner.routing.route import Route

__all__ = [
    "Feature", "MissionFiles", "line_feature", "mission_geojson", "plan_dict", "plan_from_dict",
    "point_feature", "read_plan", "read_waypoints", "waypoints_text", "write_geojson",
    "write_mission_files", "write_plan", "write_waypoints",
]


@dataclass(frozen=True)
class MissionFiles:
    """Where :func:`write_mission_files` put each file."""

    plan: Path
    waypoints: Path
    geojson: Path


def write_mission_files(mission: Mission, out_dir: str | os.PathLike[str],
                        route: Route | None = None,
                        extra_features: Iterable[Feature] = ()) -> MissionFiles:
    """Validate ``mission``, then write mission.plan, mission.waypoints, mission.geojson.

    The folder is created if needed. Raises MissionError (nothing written) when the
    mission would be refused by an autopilot or the folder cannot be written.
    """
    validate_mission(mission)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise MissionError(f"{out}: cannot create folder: {exc.strerror or exc}") from exc
    return MissionFiles(
        plan=write_plan(mission, out / "mission.plan"),
        waypoints=write_waypoints(mission, out / "mission.waypoints"),
        geojson=write_geojson(mission, out / "mission.geojson", route, extra_features),
    )


def sorties_hint(path: Path) -> str:
    """For a ``plan --sorties`` folder given where one mission is expected: which to give instead."""
    folders = sorted(p.name for p in Path(path).glob("sortie-*") if (p / "mission.plan").is_file())
    if not (Path(path) / "sorties.json").is_file() or not folders:
        return ""
    span = folders[0] if len(folders) == 1 else f"{folders[0]} .. {folders[-1]}"
    return f"; this is a sorties folder: give one sortie, {Path(path) / folders[0]} ({span})"


def read_mission_dir(path: Path) -> Mission:
    """The mission.plan of a planned-mission folder (or a .plan / .waypoints file)."""

    path = Path(path)
    if path.is_dir():
        check_complete(path)
    plan = path / "mission.plan" if path.is_dir() else path
    if not plan.is_file():
        raise MissionError(f"{path}: expected a mission folder with mission.plan, or a .plan file"
                           f"{sorties_hint(path)}")
    if plan.suffix == ".waypoints":
        return read_waypoints(plan, Autopilot.ARDUPILOT)
    return read_plan(plan)

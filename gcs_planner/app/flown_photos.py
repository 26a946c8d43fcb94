"""The flown photos judged against the plan's targets: what ``track.json``'s
``photo_quality`` and ``fly``'s ``photos usable N / M`` come from.

A mission folder written by ``plan`` holds what the judgement needs: ``summary.json``'s
``photo_quality`` (the camera, the bounds, each photo point's target) and ``scene.json``
(the towers, wires and ground as planned). The line-of-sight scene is rebuilt from it:
each tower from the tower library at its type and height (the same members and radii
the plan's scene had; a custom mesh tower, which the library cannot rebuild, as its
drawn segments of :data:`MESH_MEMBER_RADIUS`), the wires as capsules along their
samples, the ground as the drawn grid lowered by :data:`GROUND_TOLERANCE_M` or, where
more, by how far the grid stands above the tower bases (the grid is coarse: 30 x 19 m
cells on line-220kv's sorties put its bilinear ground 1.36 m above N2's base on a 12 %
slope, and a foundation photo 6 m away, clear as planned, came out "blocked by the
ground" as flown; the true ground passes through every tower's base).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from gcs_planner import towers
from gcs_planner.analysis.photo_quality import (
    PlannedPhoto,
    flown_summary,
    judge_flight,
    read_shots,
)
from gcs_planner.analysis.tracking import item_enu
from gcs_planner.config.model import CameraSpec, QualitySpec
from gcs_planner.geo import LocalFrame
from gcs_planner.mission.model import Mission
from gcs_planner.report.scene_file import SCENE_FILE, read_scene_file
from gcs_planner.routing.photo_check import PhotoTarget, Sight, scene_sight
from gcs_planner.scene.build import tower_parts
from gcs_planner.scene.parts import PlacedTower, Rod, Surface, rod_between
from gcs_planner.scene.world import Scene

#: m, the radius a custom mesh tower's drawn segments stand for
MESH_MEMBER_RADIUS = 0.05
#: m, radius of a drawn wire (an LGJ-400/35 conductor is 26.8 mm across)
WIRE_RADIUS = 0.0134
#: m the drawn ground grid is lowered by for the flown line of sight
GROUND_TOLERANCE_M = 1.0


def planned_photos(mission: Mission, photo_quality: dict) -> list[PlannedPhoto]:
    """The mission's photo points with their targets from summary.json's ``photo_quality``."""
    by_label = {p["label"]: p for p in photo_quality.get("photo_points", [])}
    frame = LocalFrame(mission.home)
    out = []
    for point in mission.photo_points:
        entry = by_label.get(point.label)
        if point.photo_seq is None or entry is None:
            continue
        target = PhotoTarget(point.label, str(entry["kind"]),
                             tuple(float(v) for v in entry["target_point"]),
                             float(entry["target_extent"]))
        pos = item_enu(mission.items[point.nav_seq], frame)
        out.append(PlannedPhoto(target, tuple(float(v) for v in pos), point.gimbal_pitch_deg))
    return out


def camera_and_quality(photo_quality: dict) -> tuple[CameraSpec, QualitySpec]:
    """The camera and the bounds a plan was judged with."""
    q = photo_quality["quality"]
    quality = QualitySpec(tuple((str(k), float(v)) for k, v in q["max_gsd_mm"].items()),
                          float(q["max_blur_px"]), float(q["frame_margin"]))
    return CameraSpec(**photo_quality["camera"]), quality


def sight_from_scene_file(mission_dir: Path, frame: LocalFrame) -> Sight | None:
    """A line-of-sight test of the mission folder's ``scene.json`` (None without one)."""
    path = Path(mission_dir) / SCENE_FILE
    if not path.is_file():
        return None
    geometry = read_scene_file(path, frame)
    parts: list = []
    for t in geometry.towers:
        parts += _tower_rods(t)
    for w in geometry.wires:
        pts = np.asarray(w.points, float)
        parts += [rod_between(pts[i], pts[i + 1], WIRE_RADIUS, shape="capsule", cls=w.kind, owner=w.name)
                  for i in range(len(pts) - 1)]
    parts.append(ground_surface(geometry.ground_x, geometry.ground_y, geometry.ground_z,
                         grid_excess(geometry)))
    lo = np.min([np.min(p.vertices, axis=0) if isinstance(p, Surface) else np.minimum(p.p0, p.p1)
                 for p in parts], axis=0) - 100.0
    hi = np.max([np.max(p.vertices, axis=0) if isinstance(p, Surface) else np.maximum(p.p0, p.p1)
                 for p in parts], axis=0) + 300.0
    return scene_sight(Scene(parts, lo, hi))


def _tower_rods(t) -> list:
    try:
        model = towers.build_tower(t.type, t.height)
    except (KeyError, ValueError):
        return [rod_between(a, b, MESH_MEMBER_RADIUS, owner=t.id) for a, b in np.asarray(t.segments)]
    placed = PlacedTower(t.id, model, tuple(float(v) for v in t.base), math.radians(90.0 - t.heading_deg))
    return [p for p in tower_parts(placed, 0.0) if isinstance(p, Rod)]


def grid_excess(geometry) -> float:  # noqa: ANN001
    """m the drawn ground grid stands above the tower bases at most (0 if never above)."""
    gx, gy, gz = (np.asarray(v, float) for v in (geometry.ground_x, geometry.ground_y, geometry.ground_z))
    if gz.shape != (len(gy), len(gx)) or len(gx) < 2 or len(gy) < 2:
        return 0.0
    grid = RegularGridInterpolator((gy, gx), gz, bounds_error=False, fill_value=None)
    excess = [float(grid([[t.base[1], t.base[0]]])[0]) - float(t.base[2]) for t in geometry.towers]
    return max([0.0, *excess])


def ground_surface(gx: np.ndarray, gy: np.ndarray, gz: np.ndarray, excess: float = 0.0) -> Surface:
    nx, ny = len(gx), len(gy)
    mx, my = np.meshgrid(gx, gy, indexing="xy")
    lower = max(GROUND_TOLERANCE_M, excess + GROUND_TOLERANCE_M / 2)
    v = np.column_stack([mx.ravel(), my.ravel(), np.asarray(gz, float).ravel() - lower])
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="xy")
    a = (j * nx + i).ravel()
    faces = np.vstack([np.column_stack([a, a + 1, a + nx + 1]), np.column_stack([a, a + nx + 1, a + nx])])
    return Surface(v, faces, 0.0, "ground", "ground")


def judge_flown_photos(tlog: Path, mission: Mission, mission_dir: Path | None) -> dict | None:
    """track.json's ``photo_quality`` for a flight of a planned mission folder; None when
    the folder has no plan judgement (a bare .plan file, or planned before it existed)."""
    if mission_dir is None:
        return None
    summary_path = Path(mission_dir) / "summary.json"
    if not summary_path.is_file():
        return None
    pq = json.loads(summary_path.read_text(encoding="utf-8")).get("photo_quality")
    if not pq:
        return None
    camera, quality = camera_and_quality(pq)
    planned = planned_photos(mission, pq)
    sight = sight_from_scene_file(Path(mission_dir), LocalFrame(mission.home))
    judged = judge_flight(read_shots(tlog, mission.home), planned, camera, quality, sight)
    return flown_summary(judged, len(planned))

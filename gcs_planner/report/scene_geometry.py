"""What the report draws of a site: tower members, wires and ground, in the mission's frame.

The towers are placed and the wires sampled with the scene builder's own functions
(:func:`gcs_planner.scene.build.place_site_towers`, :func:`line_conductors`) but no FCL
scene is built: drawing needs the geometry, not the collision queries. ``plan`` may move
a default home to a free take-off spot, so the site's frame and the mission's differ;
every point is carried over through geodetic coordinates into the mission's frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymap3d

from gcs_planner.config import Site
from gcs_planner.geo import LocalFrame
from gcs_planner.scene.build import line_conductors, place_site_towers
from gcs_planner.scene.terrain import Terrain

GROUND_CELLS = 24  #: ground grid cells per side (a coarse surface is enough to read heights)


@dataclass(frozen=True)
class TowerGeometry:
    """One tower as line segments (its members) and its table row."""

    id: str
    type: str
    height: float  #: m
    heading_deg: float
    lat: float
    lon: float
    ground_alt: float  #: m AMSL
    base: tuple[float, float, float]  #: ENU of the base centre (mission frame)
    segments: np.ndarray  #: (K, 2, 3) member end points, ENU
    inspected: bool = True  #: False for a neighbour kept only as an obstacle


@dataclass(frozen=True)
class WireGeometry:
    """One sampled wire."""

    name: str
    kind: str  #: "conductor", "ground_wire" or "jumper"
    points: np.ndarray  #: (N, 3) ENU


@dataclass(frozen=True)
class SceneGeometry:
    """Everything of the site the figures draw (mission frame, ENU m)."""

    towers: tuple[TowerGeometry, ...]
    wires: tuple[WireGeometry, ...]
    ground_x: np.ndarray  #: (nx,)
    ground_y: np.ndarray  #: (ny,)
    ground_z: np.ndarray  #: (ny, nx)


def frame_mover(src: LocalFrame, dst: LocalFrame):
    """A function mapping ENU points of ``src`` to ENU points of ``dst``."""
    if src.origin == dst.origin:
        return lambda p: np.asarray(p, float)

    def move(p: np.ndarray) -> np.ndarray:
        pts = np.asarray(p, float)
        g = src.points_to_geodetic(pts.reshape(-1, 3))
        o = dst.origin
        e, n, u = pymap3d.geodetic2enu(g[:, 0], g[:, 1], g[:, 2], o.lat, o.lon, o.alt)
        return np.column_stack([e, n, u]).reshape(pts.shape)

    return move


def scene_geometry(site: Site, frame: LocalFrame) -> SceneGeometry:
    """The towers, wires and ground of ``site`` in ``frame`` (the mission's)."""

    site_frame, placed = place_site_towers(site)
    move = frame_mover(site_frame, frame)
    chosen = set(site.inspection.towers)
    towers = []
    for spec, p in zip(site.towers, placed):
        ends = np.array([[m.p0, m.p1] for m in p.model.members], float).reshape(-1, 3)
        segs = move(p.to_world(ends)).reshape(-1, 2, 3) if len(ends) else np.zeros((0, 2, 3))
        towers.append(TowerGeometry(spec.id, spec.type, spec.height, spec.heading, spec.lat,
                                    spec.lon, spec.ground_alt, tuple(move(p.origin)), segs,
                                    not chosen or spec.id in chosen))
    wires = tuple(WireGeometry(c.name, c.kind, move(c.points)) for c in line_conductors(site, placed))
    gx, gy, gz = _ground(towers, wires)
    return SceneGeometry(tuple(towers), wires, gx, gy, gz)


def _ground(towers: list[TowerGeometry], wires: tuple[WireGeometry, ...]):
    """A coarse ground grid over the site, heights interpolated between tower bases."""
    base = np.array([t.base for t in towers] or [(0.0, 0.0, 0.0)], float)
    pts = np.vstack([base, np.zeros((1, 3))] + [w.points for w in wires])  # + home
    pad = 20.0
    lo, hi = pts[:, :2].min(axis=0) - pad, pts[:, :2].max(axis=0) + pad
    xs, ys = np.linspace(lo[0], hi[0], GROUND_CELLS + 1), np.linspace(lo[1], hi[1], GROUND_CELLS + 1)
    gx, gy = np.meshgrid(xs, ys)
    z = Terrain(base[:, :2], base[:, 2]).ground_z(gx, gy)
    return xs, ys, np.asarray(z, float)

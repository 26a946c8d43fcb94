"""Plain data of a scene (local ENU metres), free of FCL: obstacle primitives, placed
towers, sampled wires and query counters.

Builders (:mod:`gcs_planner.scene.build`) describe the world with these; the FCL scene
(:mod:`gcs_planner.scene.world`) turns each into a raw shape (for ``clearance``) and an
inflated shape (for ``point_free`` / ``segment_free``); the exporter meshes them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gcs_planner.geo import wrap_360

Point = tuple[float, float, float]


@dataclass(frozen=True)
class Rod:
    """A straight solid from ``p0`` to ``p1`` of ``radius``.

    ``shape`` "cylinder" (tower members) or "capsule" (conductor samples). Inflated by
    ``margin`` it becomes a capsule of ``radius + margin``: that contains the
    Minkowski sum of the cylinder and a ball of ``margin`` (conservative at the ends).
    """

    p0: Point
    p1: Point
    radius: float
    margin: float = 0.0
    shape: str = "cylinder"
    cls: str = "tower"  #: "tower", "conductor", "ground_wire", "jumper"
    owner: str = ""  #: tower id or conductor name


@dataclass(frozen=True)
class Block:
    """An axis-aligned box from ``lo`` to ``hi``; inflated by ``margin`` on every side
    (a box that contains the rounded Minkowski sum)."""

    lo: Point
    hi: Point
    margin: float = 0.0
    cls: str = "box"
    owner: str = ""


@dataclass(frozen=True, eq=False)
class Surface:
    """A triangle mesh (terrain or a custom tower).

    Inflation: the terrain is raised by ``margin`` (exact on flat ground, slightly
    less than ``margin`` normal to a slope of angle t: ``margin * cos t``); a closed
    tower mesh has its vertices pushed out along their normals far enough that every
    adjacent face moves out by at least ``margin`` (conservative for convex parts).
    """

    vertices: np.ndarray  #: (V, 3)
    faces: np.ndarray  #: (F, 3)
    margin: float = 0.0
    cls: str = "ground"  #: "ground" or "tower"
    owner: str = ""
    convex: bool = False  #: a convex solid (collision as a solid FCL Convex, no inside test)

    def inflated_vertices(self) -> np.ndarray:
        """The vertices of the inflated surface."""
        v = np.asarray(self.vertices, float)
        if self.margin == 0:
            return v
        if self.cls == "ground":
            return v + np.array([0.0, 0.0, self.margin])
        import trimesh

        mesh = trimesh.Trimesh(v, self.faces, process=False)
        normals = np.asarray(mesh.vertex_normals)
        # push each vertex far enough that every adjacent face plane moves >= margin
        cos = np.ones(len(v))
        for k in range(3):
            dots = np.einsum("ij,ij->i", normals[mesh.faces[:, k]], mesh.face_normals)
            np.minimum.at(cos, mesh.faces[:, k], dots)
        return v + (self.margin / np.clip(cos, 0.2, 1.0))[:, None] * normals


def winding_numbers(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Generalised winding number of each point w.r.t. a triangle soup (F, 3, 3).

    About 1 inside a closed, outward-oriented mesh and 0 outside (van Oosterom and
    Strackee's solid angle); > 0.5 is "inside" even for slightly open meshes.
    """
    out = np.empty(len(points))
    for k, p in enumerate(np.asarray(points, float)):
        a, b, c = (triangles[:, i] - p for i in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
        det = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc
               + np.einsum("ij,ij->i", a, c) * lb + np.einsum("ij,ij->i", b, c) * la)
        out[k] = np.arctan2(det, den).sum() / (2 * np.pi)
    return out


def rod_between(p0, p1, radius: float, **kw) -> Rod:
    """A :class:`Rod` from array-likes."""
    return Rod(tuple(map(float, p0)), tuple(map(float, p1)), float(radius), **kw)


@dataclass
class QueryCounters:
    """How many queries a scene answered (for planner statistics)."""

    points: int = 0
    segments: int = 0
    clearances: int = 0
    collisions: int = 0  #: queries that reported contact

    def reset(self) -> None:
        """Set every counter to zero."""
        self.points = self.segments = self.clearances = self.collisions = 0


@dataclass(frozen=True)
class PlacedTower:
    """A tower model at its pose in the local frame."""

    id: str
    model: object  #: gcs_planner.towers.model.TowerModel
    origin: tuple[float, float, float]  #: ENU m, centre of the base on the ground
    yaw: float  #: rad, ENU yaw of the tower's x axis (its heading)

    @property
    def heading(self) -> float:
        """Heading of the tower's x axis, degrees clockwise from north."""
        return wrap_360(90.0 - math.degrees(self.yaw))

    def to_world(self, points) -> np.ndarray:
        """Tower-frame points (N, 3) or (3,) -> local ENU."""
        p = np.asarray(points, float)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return p @ rot.T + np.asarray(self.origin)


@dataclass(frozen=True)
class Conductor:
    """A sampled wire between two towers (or a jumper on one tension tower)."""

    line: str
    wire: str  #: "A", "B", "C", "GW1", ...
    kind: str  #: "conductor", "ground_wire" or "jumper"
    voltage_kv: float
    from_tower: str
    to_tower: str
    points: np.ndarray = field(repr=False)  #: (N, 3) ENU
    span: int = -1  #: index of the span in its line (0: first two towers); jumpers -1

    @property
    def name(self) -> str:
        """A unique, readable name, e.g. ``L1:N1-N2:A``."""
        return f"{self.line}:{self.from_tower}-{self.to_tower}:{self.wire}"

"""A plain collision check for planner comparisons: one FCL mesh, spheres, fixed resolution.

The scene of a scenario is exported (``Scene.export``, raw geometry) and read back as
one triangle mesh in one ``fcl.BVHModel``; a state is free when a sphere of the
vehicle's radius at it touches the mesh nowhere and lies inside the bounds; a motion is
free when its states every ``resolution`` metres (ends included) are, as OMPL's
``DiscreteMotionValidator`` checks. No broad phase of ours, no capsule sweep, no batch
sweeper: our planner and OMPL see exactly the same checker, so their times compare the
search alone. Exported scenes are raw; the article's scenarios have no inflation
(``tower_clearance`` 0), so the mesh is the planning geometry. A mesh has no inside: a
ball wholly inside a block touches no triangle and passes; trees grown from free starts
in 0.1 m steps (less than the ball's diameter) never get there, so plans are unaffected
(tests/test_plain_checker.py checks every other answer against the scene).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import fcl
import numpy as np
import trimesh

RESOLUTION = 0.1  #: m between the states of a checked motion


class PlainChecker:
    """CollisionChecker over one FCL mesh (implements point_free, segment_free, clearance)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 resolution: float = RESOLUTION) -> None:
        model = fcl.BVHModel()
        model.beginModel(len(vertices), len(faces))
        model.addSubModel(np.asarray(vertices, float), np.asarray(faces, np.int64))
        model.endModel()
        self._mesh = fcl.CollisionObject(model, fcl.Transform())
        self._request, self._dreq = fcl.CollisionRequest(), fcl.DistanceRequest()
        self.lo, self.hi = np.asarray(lo, float), np.asarray(hi, float)
        self.resolution = resolution
        self._spheres: dict[float, fcl.CollisionObject] = {}

    @classmethod
    def from_scene(cls, scene, resolution: float = RESOLUTION) -> PlainChecker:
        """Export ``scene`` as STL and build the checker on the mesh read back."""
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "scene.stl"
            scene.export(path)
            mesh = trimesh.load(path, force="mesh")
        return cls(mesh.vertices, mesh.faces, scene.bounds_min, scene.bounds_max, resolution)

    def _sphere(self, radius: float) -> fcl.CollisionObject:
        obj = self._spheres.get(radius)
        if obj is None:
            obj = self._spheres[radius] = fcl.CollisionObject(fcl.Sphere(max(radius, 1e-6)), fcl.Transform())
        return obj

    def point_free(self, p, radius: float) -> bool:
        """The sphere of ``radius`` at ``p`` is inside the bounds and off the mesh."""
        p = np.asarray(p, float)
        if np.any(p < self.lo) or np.any(p > self.hi):
            return False
        obj = self._sphere(float(radius))
        obj.setTranslation(p)
        return fcl.collide(obj, self._mesh, self._request, fcl.CollisionResult()) == 0

    def segment_free(self, p, q, radius: float) -> bool:
        """Every state every ``resolution`` m along ``p -> q`` (ends included) is free."""
        p, q = np.asarray(p, float), np.asarray(q, float)
        n = max(1, math.ceil(float(np.linalg.norm(q - p)) / self.resolution))
        return all(self.point_free(p + (q - p) * (i / n), radius) for i in range(n + 1))

    def clearance(self, p) -> float:
        """Distance from ``p`` to the mesh (m)."""
        obj = self._sphere(1e-6)
        obj.setTranslation(np.asarray(p, float))
        return float(fcl.distance(obj, self._mesh, self._dreq, fcl.DistanceResult()))

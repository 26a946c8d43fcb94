"""A checker that also enforces the route's altitude band above the terrain.

Leg planners search with this wrapper so that they respect the same rules as the
re-check (:mod:`gcs_planner.routing.check`): a point is free only if the scene says so
and its height above ``ground_z`` is within [``min_agl``, ``max_agl``]; a segment is
tested at its ends and every :data:`AGL_SAMPLE` m along it. Without it a planner can
cut below a sloping terrain surface wherever the collision mesh and ``ground_z``
differ, and the re-check would then reject the whole plan.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from gcs_planner.types import CollisionChecker, Points, Vec3

AGL_SAMPLE = 1.0  #: m between altitude samples along a segment


class LimitedChecker:
    """``inner`` plus an altitude band over the ground (implements CollisionChecker)."""

    def __init__(self, inner: CollisionChecker, ground_z: Callable[[float, float], float],
                 min_agl: float, max_agl: float) -> None:
        self.inner = inner
        self.ground_z = ground_z
        self.min_agl = min_agl
        self.max_agl = max_agl

    def _agl_ok(self, p: Vec3) -> bool:
        agl = float(p[2]) - float(self.ground_z(float(p[0]), float(p[1])))
        return self.min_agl - 1e-9 <= agl <= self.max_agl + 1e-9

    def _band_ok(self, p: Vec3, q: Vec3) -> bool:
        """Altitude band at the ends and every AGL_SAMPLE m of p -> q (one ground call)."""
        pts = p + _ts(p, q)[:, None] * (q - p)
        agl = pts[:, 2] - ground_many(self.ground_z, pts[:, 0], pts[:, 1])
        return bool(np.all((agl >= self.min_agl - 1e-9) & (agl <= self.max_agl + 1e-9)))

    def point_free(self, p: Vec3, radius: float) -> bool:  # noqa: D102
        return self._agl_ok(p) and bool(self.inner.point_free(p, radius))

    def points_free(self, P: Points, radius: float) -> np.ndarray:
        """Vectorised :meth:`point_free`: the band with one ground call, then the scene
        (its own ``points_free`` when it has one) for the rows inside the band."""
        P = np.asarray(P, float).reshape(-1, 3)
        agl = P[:, 2] - ground_many(self.ground_z, P[:, 0], P[:, 1])
        ok = (agl >= self.min_agl - 1e-9) & (agl <= self.max_agl + 1e-9)
        idx = np.flatnonzero(ok)
        many = getattr(self.inner, "points_free", None)
        if many is not None:
            ok[idx] = np.asarray(many(P[idx], radius), bool)
        else:
            ok[idx] = [bool(self.inner.point_free(q, radius)) for q in P[idx]]
        return ok

    def segment_free(self, p: Vec3, q: Vec3, radius: float) -> bool:  # noqa: D102
        p, q = np.asarray(p, float), np.asarray(q, float)
        if not self._band_ok(p, q):
            return False
        return bool(self.inner.segment_free(p, q, radius))

    def bands_ok(self, P: Points, Q: Points) -> np.ndarray:
        """:meth:`_band_ok` of every row at once: all rows' samples in one ground call
        (a planner round asks for ~50 rows; one call per row cost most of a leg's time)."""
        P, Q = np.asarray(P, float).reshape(-1, 3), np.asarray(Q, float).reshape(-1, 3)
        if len(P) == 0:
            return np.zeros(0, bool)
        n = np.maximum(1, np.ceil(np.linalg.norm(Q - P, axis=1) / AGL_SAMPLE)).astype(np.int64)
        row = np.repeat(np.arange(len(P)), n + 1)
        start = np.cumsum(n + 1) - (n + 1)
        t = (np.arange(row.size) - start[row]) / n[row]
        pts = P[row] + t[:, None] * (Q - P)[row]
        agl = pts[:, 2] - ground_many(self.ground_z, pts[:, 0], pts[:, 1])
        good = (agl >= self.min_agl - 1e-9) & (agl <= self.max_agl + 1e-9)
        return np.logical_and.reduceat(good, start)

    def segments_free(self, P: Points, Q: Points, radius: float) -> np.ndarray:
        """Vectorised :meth:`segment_free` (altitude band and collision batched)."""
        P, Q = np.asarray(P, float), np.asarray(Q, float)
        ok = self.bands_ok(P, Q)
        if ok.any():
            batch = getattr(self.inner, "segments_free", None)
            idx = np.flatnonzero(ok)
            if batch is not None:
                ok[idx] = batch(P[idx], Q[idx], radius)
            else:
                ok[idx] = [self.inner.segment_free(P[i], Q[i], radius) for i in idx]
        return ok

    def clearance(self, p: Vec3) -> float:  # noqa: D102
        return float(self.inner.clearance(p))


def ground_many(ground_z: Callable, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """``ground_z`` at many points: one vectorised call when it takes arrays, else a loop."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    try:
        z = np.asarray(ground_z(xs, ys), float)
    except (TypeError, ValueError):  # a scalar-only function
        z = None
    if z is None or z.shape not in ((), xs.shape):
        z = np.array([float(ground_z(float(x), float(y))) for x, y in zip(xs, ys)])
    return np.broadcast_to(z, xs.shape)


def _ts(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    n = max(1, math.ceil(float(np.linalg.norm(q - p)) / AGL_SAMPLE))
    return np.linspace(0.0, 1.0, n + 1)

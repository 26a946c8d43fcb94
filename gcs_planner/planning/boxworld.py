"""An exact obstacle world of axis-aligned boxes, for planner tests and benchmarks.

It implements :class:`gcs_planner.types.CollisionChecker` (plus the vectorised
``segments_free``) without FCL: the distance from a segment to a box is a convex
function of the segment parameter, so a golden-section search finds it to 1e-9 m.
The scene module's FCL checker is what the product uses; this one makes planner unit
tests independent of it and gives an exact reference to re-check paths against.
"""

from __future__ import annotations

import math

import numpy as np

from gcs_planner.types import Points, Vec3

_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


class BoxWorld:
    """Obstacles ``boxes[i] = (lo, hi)``, each a (3,) corner pair, local metres."""

    def __init__(self, boxes: list[tuple[Vec3, Vec3]] | tuple = ()) -> None:
        arr = np.asarray([np.r_[lo, hi] for lo, hi in boxes], float).reshape(-1, 6)
        self.lo = arr[:, :3]
        self.hi = arr[:, 3:]

    # -- CollisionChecker ----------------------------------------------------------------
    def clearance(self, p: Vec3) -> float:
        """Distance from ``p`` to the nearest box surface (negative inside a box)."""
        if len(self.lo) == 0:
            return float("inf")
        return float(np.min(self._signed(np.asarray(p, float)[None, :])))

    def point_free(self, p: Vec3, radius: float) -> bool:
        """True if the sphere of ``radius`` at ``p`` is outside every box."""
        return self.clearance(p) > radius

    def segment_free(self, p: Vec3, q: Vec3, radius: float) -> bool:
        """True if the capsule of ``radius`` around ``p -> q`` touches no box."""
        p, q = np.asarray(p, float), np.asarray(q, float)
        hit = self._slab_hits(p, q, radius)
        if not hit.any():
            return True
        return self._segment_distance(p, q, self.lo[hit], self.hi[hit]) > radius

    def segments_free(self, P: Points, Q: Points, radius: float) -> np.ndarray:
        """Vectorised :meth:`segment_free` over rows of ``P`` and ``Q``."""
        return np.array([self.segment_free(p, q, radius) for p, q in zip(P, Q)], dtype=bool)

    # -- geometry ---------------------------------------------------------------------------
    def _signed(self, pts: Points, lo: Points | None = None, hi: Points | None = None) -> np.ndarray:
        """Signed distances, (P, B): outside the Euclidean gap, inside minus the depth."""
        lo = self.lo if lo is None else lo
        hi = self.hi if hi is None else hi
        d = np.maximum(lo[None] - pts[:, None], pts[:, None] - hi[None])  # (P, B, 3)
        outside = np.linalg.norm(np.maximum(d, 0.0), axis=2)
        inside = np.minimum(d.max(axis=2), 0.0)
        return outside + inside

    def _slab_hits(self, p: Vec3, q: Vec3, radius: float) -> np.ndarray:
        """Boxes (grown by ``radius``) whose slabs the segment crosses: a superset of hits."""
        if len(self.lo) == 0:
            return np.zeros(0, dtype=bool)
        d = q - p
        lo, hi = self.lo - radius - p, self.hi + radius - p
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t1, t2 = lo / d, hi / d
        tmin = np.where(np.isfinite(t1), np.minimum(t1, t2), np.where(lo <= 0, -np.inf, np.inf))
        tmax = np.where(np.isfinite(t2), np.maximum(t1, t2), np.where(hi >= 0, np.inf, -np.inf))
        enter = np.max(np.maximum(tmin, 0.0), axis=1)
        leave = np.min(np.minimum(tmax, 1.0), axis=1)
        return enter <= leave

    def _segment_distance(self, p: Vec3, q: Vec3, lo: Points, hi: Points) -> float:
        """Minimum over t in [0, 1] of the signed distance from p + t (q - p) to the boxes.

        Pure-Python golden-section search per box: the function is convex in t, and
        40 steps shrink the bracket to 4e-9 of the segment.
        """
        p0, d = p.tolist(), (q - p).tolist()
        best = math.inf
        for blo, bhi in zip(lo.tolist(), hi.tolist()):

            def f(t: float) -> float:
                gaps = [max(blo[i] - p0[i] - t * d[i], p0[i] + t * d[i] - bhi[i]) for i in range(3)]
                out = math.sqrt(sum(g * g for g in gaps if g > 0.0))
                return out if out > 0.0 else max(gaps)

            a, c = 0.0, 1.0
            x1, x2 = c - _GOLDEN * (c - a), a + _GOLDEN * (c - a)
            f1, f2 = f(x1), f(x2)
            for _ in range(40):
                if f1 < f2:
                    c, x2, f2 = x2, x1, f1
                    x1 = c - _GOLDEN * (c - a)
                    f1 = f(x1)
                else:
                    a, x1, f1 = x1, x2, f2
                    x2 = a + _GOLDEN * (c - a)
                    f2 = f(x2)
            best = min(best, f1, f2, f(0.0), f(1.0))
        return best

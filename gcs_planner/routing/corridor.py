"""The corridor around a route: geofence polygon and rally points.

Fence: the convex hull of the route's and the towers' horizontal positions, grown by
``safety.geofence_margin``. The growth is done by adding, around every point, a
regular :data:`FENCE_SIDES`-gon that circumscribes the margin circle, so the polygon
contains every point at least ``margin`` inside it. Vertices are counter-clockwise
(ENU x, y), without the closing repeat.

Rally points: one per span between consecutive towers of a line, at mid-span, offset
sideways from the line by half the fence margin (inside the fence, away from the
conductors) at the span's transit altitude; a candidate that is not free is dropped.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy.spatial import ConvexHull

from gcs_planner.types import CollisionChecker, Points

FENCE_SIDES = 16


def fence_polygon(points_xy: Points, margin: float) -> tuple[tuple[float, float], ...]:
    """Counter-clockwise inclusion polygon containing ``points_xy`` grown by ``margin``."""
    pts = np.asarray(points_xy, float)[:, :2]
    angles = 2.0 * math.pi * np.arange(FENCE_SIDES) / FENCE_SIDES
    r = margin / math.cos(math.pi / FENCE_SIDES)
    ring = np.column_stack([np.cos(angles), np.sin(angles)]) * r
    cloud = (pts[:, None, :] + ring[None, :, :]).reshape(-1, 2)
    hull = ConvexHull(cloud)  # 2-D hull vertices come counter-clockwise
    return tuple((round(float(x), 3), round(float(y), 3)) for x, y in cloud[hull.vertices])


def rally_points(
    tower_xy: Sequence[tuple[float, float]],
    span_altitudes: Sequence[float],
    offset: float,
    checker: CollisionChecker,
    radius: float,
) -> tuple[tuple[float, float, float], ...]:
    """Mid-span rally points offset ``offset`` m to the left of each span, if free.

    ``span_altitudes[i]`` is the safe altitude (ENU z) of the span from tower i to i + 1.
    """
    out: list[tuple[float, float, float]] = []
    for i in range(len(tower_xy) - 1):
        a, b = np.asarray(tower_xy[i], float), np.asarray(tower_xy[i + 1], float)
        d = b - a
        n = np.linalg.norm(d)
        if n < 1e-6:
            continue
        left = np.array([-d[1], d[0]]) / n
        xy = (a + b) / 2.0 + offset * left
        p = np.array([xy[0], xy[1], span_altitudes[i]])
        if checker.point_free(p, radius):
            out.append((round(float(p[0]), 3), round(float(p[1]), 3), round(float(p[2]), 3)))
    return tuple(out)

"""Visiting order of a tower's viewpoints: nearest neighbour, then 2-opt.

The tour is open: it starts at a fixed entry point (where the vehicle arrives at the
tower) that is not itself reordered, and it ends wherever the last viewpoint is.
Distances are Euclidean in metres; ties are broken by the lower index, so the order is
deterministic.
"""

from __future__ import annotations

import numpy as np

from gcs_planner.types import Points, Vec3


def path_length(start: Vec3, points: Points, order: list[int]) -> float:
    """Length (m) of start -> points[order[0]] -> ... -> points[order[-1]]."""
    if not order:
        return 0.0
    seq = np.vstack([np.asarray(start, float)[None, :], np.asarray(points, float)[order]])
    return float(np.linalg.norm(np.diff(seq, axis=0), axis=1).sum())


def nearest_neighbour(start: Vec3, points: Points) -> list[int]:
    """Greedy order: always go to the closest unvisited point."""
    pts = np.asarray(points, float)
    left = list(range(len(pts)))
    order: list[int] = []
    here = np.asarray(start, float)
    while left:
        d = np.linalg.norm(pts[left] - here, axis=1)
        nxt = left[int(np.argmin(d))]
        order.append(nxt)
        left.remove(nxt)
        here = pts[nxt]
    return order


def two_opt(start: Vec3, points: Points, order: list[int], max_rounds: int = 50) -> list[int]:
    """Improve an open tour by reversing segments while that shortens it.

    The entry point ``start`` is fixed in front; the end is free, so reversing a tail
    (``j`` = last) is allowed too.
    """
    pts = np.vstack([np.asarray(start, float)[None, :], np.asarray(points, float)])
    tour = [0] + [i + 1 for i in order]  # index 0 is the fixed start
    n = len(tour)
    for _ in range(max_rounds):
        improved = False
        for i in range(1, n - 1):
            for j in range(i + 1, n):
                if _gain(pts, tour, i, j) > 1e-9:
                    tour[i : j + 1] = tour[i : j + 1][::-1]
                    improved = True
        if not improved:
            break
    return [k - 1 for k in tour[1:]]


def _gain(pts: np.ndarray, tour: list[int], i: int, j: int) -> float:
    """Length saved by reversing tour[i..j] (edge after j is absent at the open end)."""
    a, b = pts[tour[i - 1]], pts[tour[i]]
    c = pts[tour[j]]
    before = np.linalg.norm(b - a) - np.linalg.norm(c - a)
    if j + 1 < len(tour):
        d = pts[tour[j + 1]]
        before += np.linalg.norm(d - c) - np.linalg.norm(d - b)
    return float(before)


def order_viewpoints(start: Vec3, points: Points) -> list[int]:
    """Nearest neighbour from ``start``, then 2-opt: the visiting order of ``points``."""
    if len(points) == 0:
        return []
    return two_opt(start, points, nearest_neighbour(start, points))

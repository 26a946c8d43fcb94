"""Visiting order of a tower's viewpoints: nearest neighbour, then 2-opt.

This is the order by metres. The planner passes its own order (an :data:`OrderFn`,
:attr:`gcs_planner.routing.stitch.RouteRequest.order`): the flight-time model's
(:func:`gcs_planner.mission.capture.order_by_time`: S-curve legs at each photo's speed,
stops, reversals, yaw and gimbal slews), so the order minimises time, not distance (a
metre down takes 1.7 times a metre up).

The tour is open: it starts at a fixed entry point (where the vehicle arrives at the
tower) that is not itself reordered, and it ends wherever the last viewpoint is.
The cost of going from one point to another is the length (m) of the path the leg will
be flown along when it needs no search: the straight segment, or the segment bent
out a little (:func:`gcs_planner.routing.bend.bent_path`, what the leg planner flies for
a hop that grazes the inflated steel), as a :data:`LegPath` says; where the leg needs
the planner's search (it passes through the tower), :data:`BLOCKED_FACTOR` times its
straight length plus :data:`BLOCKED_EXTRA` m: a rough price of the detour the planner
will have to find, so the order prefers legs that need none. Ties are broken by the
lower index, so the order is deterministic.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Callable

import numpy as np

from gcs_planner.types import Points, Vec3

BLOCKED_FACTOR = 3.0
BLOCKED_EXTRA = 10.0  #: m

FreeTest = Callable[[Vec3, Vec3], bool]
#: (a, b) -> the path (K, 3) the leg a -> b is flown along when it needs no search (the
#: straight segment, or a bent one), None when it needs the leg planner's search
LegPath = Callable[[Vec3, Vec3], "Points | None"]
#: (entry point, viewpoints of one tower, leg paths, exit, climb_z=...) -> their visiting
#: order (indexes); ``exit`` (None: the tour ends anywhere) is the lowest point over home
#: the vehicle returns to from the last viewpoint (at that viewpoint's height, or the
#: exit's if higher) before it lands; the keyword ``climb_z`` (None: none) the transit
#: altitude it climbs to over the last viewpoint to cross to the next tower
OrderFn = Callable[..., list[int]]


def exit_point(last: Vec3, exit: Vec3) -> np.ndarray:
    """Where the vehicle returns to from ``last``: over ``exit`` at the higher of the two."""
    return np.array([exit[0], exit[1], max(float(last[2]), float(exit[2]))], float)


def exit_costs_m(points: Points, exit: Vec3 | None) -> np.ndarray:
    """Metres from each point to its return point over home, and the descent from there
    that depends on the point (the return point's height above ``exit``'s): 0 without
    an exit."""
    pts = np.asarray(points, float).reshape(-1, 3)
    if exit is None:
        return np.zeros(len(pts))
    ends = np.array([exit_point(p, exit) for p in pts])
    return np.linalg.norm(ends - pts, axis=1) + (ends[:, 2] - float(exit[2]))


def leg_path_of(free: FreeTest) -> LegPath:
    """The :data:`LegPath` of a free test alone: the straight segment when it is free."""
    def path_of(a: Vec3, b: Vec3) -> Points | None:
        return np.vstack([np.asarray(a, float), np.asarray(b, float)]) if free(a, b) else None
    return path_of


def path_length_m(path: Points) -> float:
    """Length (m) of a polyline."""
    return float(np.linalg.norm(np.diff(np.asarray(path, float), axis=0), axis=1).sum())


def cost_matrix(start: Vec3, points: Points, free: FreeTest | None = None,
                path_of: LegPath | None = None) -> np.ndarray:
    """(n + 1, n + 1) symmetric costs; index 0 is ``start``, i + 1 is ``points[i]``.

    ``path_of`` (or, without it, ``free``) prices each leg (see the module docstring).
    """
    pts = np.vstack([np.asarray(start, float)[None, :], np.asarray(points, float)])
    d = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
    if path_of is None and free is not None:
        path_of = leg_path_of(free)
    if path_of is not None:
        n = len(pts)
        for i in range(n):
            for j in range(i + 1, n):
                path = path_of(pts[i], pts[j])
                d[i, j] = d[j, i] = (BLOCKED_FACTOR * d[i, j] + BLOCKED_EXTRA if path is None
                                     else path_length_m(path))
    return d


def tour_cost(cost: np.ndarray, order: list[int]) -> float:
    """Cost of start -> order[0] -> ... (``order`` indexes points, not the matrix)."""
    tour = [0] + [i + 1 for i in order]
    return float(sum(cost[a, b] for a, b in zip(tour[:-1], tour[1:])))


def path_length(start: Vec3, points: Points, order: list[int]) -> float:
    """Euclidean length (m) of start -> points[order[0]] -> ... -> points[order[-1]]."""
    return tour_cost(cost_matrix(start, points), order)


def nearest_neighbour(cost: np.ndarray) -> list[int]:
    """Greedy order from the start (matrix index 0): always the cheapest unvisited point."""
    left = list(range(1, len(cost)))
    order: list[int] = []
    here = 0
    while left:
        nxt = left[int(np.argmin(cost[here, left]))]
        order.append(nxt - 1)
        left.remove(nxt)
        here = nxt
    return order


def two_opt(cost: np.ndarray, order: list[int], max_rounds: int = 50,
            end: np.ndarray | None = None) -> list[int]:
    """Improve an open tour by reversing segments while that lowers its cost.

    The start (index 0) is fixed in front; the end is free, so reversing a tail is
    allowed too (``end[k]``: the cost of ending at matrix index k, 0 by default).
    """
    tour = [0] + [i + 1 for i in order]
    n = len(tour)
    for _ in range(max_rounds):
        improved = False
        for i in range(1, n - 1):
            for j in range(i + 1, n):
                if _gain(cost, tour, i, j, end) > 1e-9:
                    tour[i : j + 1] = tour[i : j + 1][::-1]
                    improved = True
        if not improved:
            break
    return [k - 1 for k in tour[1:]]


def _gain(cost: np.ndarray, tour: list[int], i: int, j: int, end: np.ndarray | None = None) -> float:
    """Cost saved by reversing tour[i..j] (at the open end, the end cost changes instead)."""
    a, b, c = tour[i - 1], tour[i], tour[j]
    gain = cost[a, b] - cost[a, c]
    if j + 1 < len(tour):
        d = tour[j + 1]
        gain += cost[c, d] - cost[b, d]
    elif end is not None:
        gain += end[c] - end[b]
    return float(gain)


def order_viewpoints(start: Vec3, points: Points, free: FreeTest | None = None,
                     path_of: LegPath | None = None, exit: Vec3 | None = None) -> list[int]:
    """Nearest neighbour from ``start``, then 2-opt: the visiting order of ``points``
    (with ``exit``, the return from the last one and its descent count, in metres)."""
    if len(points) == 0:
        return []
    cost = cost_matrix(start, points, free, path_of)
    end = np.concatenate([[0.0], exit_costs_m(points, exit)]) if exit is not None else None
    return two_opt(cost, nearest_neighbour(cost), end=end)

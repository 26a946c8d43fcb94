"""Path simplification under the heading limit: shortcuts, then collinear pruning.

A shortcut joins two points of the path by a straight edge, checked with the same
swept-volume query as the planners. It is kept only if every vertex turns within the
limit and the path keeps the heading limit as flown (:func:`~gcs_planner.planning.heading.flight_problems`: no segment shorter than
the step but a last approach within the goal tolerance, and every turn measured with
points closer than the step merged), the number of vertical reversals does not grow,
and the waypoint count does not grow. Shortcut ends
are vertices or, half of the time, points inside segments (partial shortcuts), which
helps where a turn limit blocks vertex-to-vertex shortcuts. Pure and seeded.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gcs_planner.planning.heading import (
    flight_problems,
    path_heading_ok,
    turn_angles,
    vertical_reversals,
)
from gcs_planner.types import CollisionChecker, Points

_COLLINEAR_RAD = 1e-6  #: vertices turning less than this are dropped
_MIN_SEG = 1e-6  #: m; shorter segments are merged away


def simplify(
    path: Points,
    checker: CollisionChecker,
    radius: float,
    max_turn_rad: float,
    rng_or_seed: Any = 0,
    attempts: int = 200,
    max_failures: int = 60,
    step: float = 0.0,
    goal_tolerance: float = 0.0,
) -> Points:
    """Shorten ``path`` keeping it valid; returns a new (K', 3) array with K' <= K.

    Parameters
    ----------
    path : (K, 3) waypoints, start first; assumed valid (free, within the turn limit).
    checker, radius : the scene and the UAV radius the path was planned with.
    max_turn_rad : the largest turn allowed at a vertex (phi / 2).
    rng_or_seed : seed or ``numpy.random.Generator``; same seed, same output.
    attempts : shortcut attempts at most; ``max_failures`` consecutive failures stop early.
    step, goal_tolerance : the planner's steer step and goal tolerance: no new segment is
        shorter than ``step`` (a last one may be as short as ``goal_tolerance``) and turns
        are measured with points closer than ``step`` merged. 0: vertex turns only.
    """
    rng = np.random.default_rng(rng_or_seed)
    p = _dedupe(np.asarray(path, float))
    if len(p) < 3:
        return p
    reversals = vertical_reversals(p)
    fails = 0
    for _ in range(attempts):
        if len(p) < 3 or fails >= max_failures:
            break
        candidate = _shortcut(p, rng)
        if candidate is not None and acceptable(candidate, p, checker, radius, max_turn_rad, reversals,
                                                 step, goal_tolerance):
            p, fails = candidate, 0
        else:
            fails += 1
    return prune_collinear(p)


def prune_collinear(path: Points) -> Points:
    """Drop vertices where the path goes straight on (the geometry is unchanged)."""
    p = _dedupe(np.asarray(path, float))
    while len(p) >= 3:
        straight = np.flatnonzero(turn_angles(p) < _COLLINEAR_RAD)
        if len(straight) == 0:
            break
        p = np.delete(p, straight[0] + 1, axis=0)
    return p


def _dedupe(p: Points) -> Points:
    if len(p) < 2:
        return p.copy()
    keep = np.r_[True, np.linalg.norm(np.diff(p, axis=0), axis=1) > _MIN_SEG]
    keep[-1] = True  # always end on the goal itself
    out = p[keep]
    if len(out) >= 2 and np.linalg.norm(out[-1] - out[-2]) <= _MIN_SEG:
        out = np.delete(out, -2, axis=0)
    return out


def _shortcut(p: Points, rng: np.random.Generator) -> Points | None:
    """Replace the stretch between two random points of ``p`` by a straight edge."""
    n_seg = len(p) - 1
    i, j = sorted(rng.choice(n_seg, size=2, replace=False)) if n_seg >= 2 else (0, 0)
    if j - i < 1:
        return None
    if rng.random() < 0.5:  # vertex to vertex: p[i] -> p[j + 1]
        return np.vstack([p[: i + 1], p[j + 1 :]])
    s, t = rng.random(2)
    a = p[i] + s * (p[i + 1] - p[i])
    b = p[j] + t * (p[j + 1] - p[j])
    return np.vstack([p[: i + 1], a, b, p[j + 1 :]])


def acceptable(
    cand: Points, old: Points, checker: CollisionChecker, radius: float, max_turn: float, reversals: int,
    step: float, goal_tolerance: float,
) -> bool:
    """Fewer or equal waypoints, shorter, the limit as flown, no new reversal, free new edges."""
    cand = _dedupe(cand)
    if len(cand) > len(old) or _length(cand) >= _length(old) - 1e-9:
        return False
    # both rules: as flown, and at every vertex (a short last approach merged away by
    # the first must still not start with a sharp turn)
    if not path_heading_ok(cand, max_turn) or flight_problems(cand, step, max_turn, goal_tolerance):
        return False
    if vertical_reversals(cand) > reversals:
        return False
    old_edges = {(tuple(a), tuple(b)) for a, b in zip(old[:-1], old[1:])}
    return all(
        checker.segment_free(a, b, radius)
        for a, b in zip(cand[:-1], cand[1:])
        if (tuple(a), tuple(b)) not in old_edges
    )


def _length(p: Points) -> float:
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())

"""Path quality metrics and the re-check every module runs before trusting a path.

Clearance convention: ``min_clearance_m`` is the smallest *raw* distance from the path's
centreline to an obstacle surface, as :meth:`CollisionChecker.clearance` reports it
(not inflated by safety margins, UAV radius not subtracted), sampled every 5 cm. A
value below the UAV radius therefore means the airframe would touch steel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gcs_planner.planning.heading import (
    flown_turn_angles,
    path_length,
    segment_lengths,
    turn_angles,
    vertical_reversals,
)
from gcs_planner.types import CollisionChecker, Points, Vec3

#: spacing of the dense re-check (m)
DENSE_STEP = 0.05
#: vertical moves up to this size do not count as climbs or descents (m)
REVERSAL_DZ = 0.05


@dataclass(frozen=True)
class PathMetrics:
    """Geometry and safety figures of one path (metres, degrees)."""

    length_m: float
    waypoints: int
    vertical_travel_m: float  #: sum of |dz| over all segments
    vertical_reversals: int  #: sign changes of the climb/descent (moves > 0.05 m)
    #: largest turn as flown: points closer than the step merged into one corner
    #: (:func:`~gcs_planner.planning.heading.flown_turn_angles`)
    max_turn_deg: float
    min_clearance_m: float  #: raw centreline clearance (inf without obstacles or checker)
    min_segment_m: float = math.inf  #: shortest segment (inf for fewer than two points)


def densify(path: Points, step: float = DENSE_STEP) -> Points:
    """Points along ``path`` no more than ``step`` apart, every vertex included."""
    p = np.asarray(path, float)
    if len(p) < 2:
        return p.copy()
    out = [p[:1]]
    for a, b in zip(p[:-1], p[1:]):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / step))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.vstack(out)


def path_metrics(
    path: Points, checker: CollisionChecker | None = None, radius: float = 0.0, step: float = 0.0
) -> PathMetrics:
    """Length, waypoints, vertical travel and reversals, max turn, dense clearance.

    ``radius`` is accepted for symmetry with :func:`check_path`; the clearance is
    reported raw (see the module docstring). ``step`` is the planner's steer step: the
    turn is measured with points closer than it merged (0: every vertex counts).
    """
    p = np.asarray(path, float).reshape(-1, 3)
    turns = flown_turn_angles(p, step)
    lengths = segment_lengths(p)
    clearance = math.inf
    if checker is not None and len(p):
        clearance = min(float(checker.clearance(q)) for q in densify(p))
    return PathMetrics(
        length_m=path_length(p),
        waypoints=len(p),
        vertical_travel_m=float(np.abs(np.diff(p[:, 2])).sum()) if len(p) > 1 else 0.0,
        vertical_reversals=vertical_reversals(p, REVERSAL_DZ),
        max_turn_deg=math.degrees(float(turns.max())) if len(turns) else 0.0,
        min_clearance_m=clearance,
        min_segment_m=float(lengths.min()) if len(lengths) else math.inf,
    )


def check_path(
    path: Points,
    checker: CollisionChecker,
    radius: float,
    max_turn_rad: float,
    bounds: tuple[Vec3, Vec3] | None = None,
) -> list[str]:
    """Every rule ``path`` breaks, as readable lines; empty when it is valid.

    Rules: at least one finite point; inside ``bounds``; no turn above ``max_turn_rad``
    at an interior vertex (the first vertex is free); every segment's swept volume free
    (``checker.segment_free``) and every 5 cm sample's sphere free (``point_free``).
    """
    p = np.asarray(path, float).reshape(-1, 3)
    if len(p) == 0:
        return ["path is empty"]
    if not np.all(np.isfinite(p)):
        return ["path has non-finite coordinates"]
    problems: list[str] = []
    if bounds is not None:
        lo, hi = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
        for k in np.flatnonzero(np.any((p < lo - 1e-9) | (p > hi + 1e-9), axis=1)):
            problems.append(f"waypoint {k} {p[k].round(3).tolist()} is outside the bounds")
    limit = math.degrees(max_turn_rad)
    for k, theta in enumerate(turn_angles(p), start=1):
        if theta > max_turn_rad + 1e-7:
            problems.append(f"waypoint {k} turns {math.degrees(theta):.2f} deg > {limit:.2f} deg")
    many = getattr(checker, "points_free", None)  # one call per segment where the checker can
    for k, (a, b) in enumerate(zip(p[:-1], p[1:])):
        dense = densify(np.vstack([a, b]))
        if not checker.segment_free(a, b, radius):
            problems.append(f"segment {k} -> {k + 1} is not free (radius {radius} m)")
        elif not (bool(np.all(many(dense, radius))) if many is not None
                  else all(checker.point_free(q, radius) for q in dense)):
            problems.append(f"segment {k} -> {k + 1} fails the 5 cm dense re-check")
    return problems

"""Path quality metrics (length, turns as flown, vertical travel, clearance); the re-check is :mod:`gcs_planner.routing.check`.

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
    vertical_reversals,
)
from gcs_planner.routing.check import densify
from gcs_planner.types import CollisionChecker, Points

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



"""The re-check every leg passes before anything is written.

Collision and heading: :func:`check_path` (every segment's
swept volume and every 5 cm sample's sphere free with the UAV radius, the checker's
obstacles already inflated by the safety clearances; turns within phi / 2 inside the
leg; the joints between legs are stops, where turns are free). Altitude: at every
5 cm sample the height above ``ground_z`` is within [``min_agl``, ``max_agl``].
Clearance (raw distance to the nearest surface, a distance query, the expensive part)
is reported at every :data:`CLEARANCE_STRIDE`-th sample (every 1 m) and at the end;
the pass/fail decision does not depend on it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from gcs_planner.errors import PlanFailure, PlanningError
from gcs_planner.planning.heading import (
    flight_problems,
    turn_angles,
)
from gcs_planner.routing.altitude_band import ground_many
from gcs_planner.types import CollisionChecker, Points, Vec3

SAMPLE_STEP = 0.05  #: m between re-check samples
CLEARANCE_STRIDE = 20  #: clearance (a distance query) at every 20th sample: every 1 m


@dataclass(frozen=True)
class LimitSpec:
    """Altitude and turn limits of the re-check."""

    ground_z: Callable[[float, float], float]
    min_agl: float  #: m, safety.ground_clearance
    max_agl: float  #: m, safety.max_altitude_agl
    max_turn_rad: float  #: phi / 2


@dataclass(frozen=True)
class LegCheck:
    """The outcome of one leg's re-check (only passing legs are returned)."""

    samples: int
    min_clearance: float  #: m, to the nearest obstacle surface (not inflated)
    min_agl: float
    max_agl: float
    max_turn_deg: float
    time_s: float = 0.0  #: s spent re-checking
    clearance_to: str = ""  #: what the lowest clearance is to (:data:`CLEARANCE_TO`), "" unknown


#: obstacle class (``Rod.cls`` / ``Surface.cls`` / ``Block.cls``) -> how pages name it
CLEARANCE_TO = {"ground": "ground", "tower": "tower steel", "conductor": "conductor",
                "ground_wire": "ground wire", "jumper": "jumper", "box": "obstacle box"}


def nearest_kind(checker: CollisionChecker, p: np.ndarray) -> str:
    """What the nearest obstacle to ``p`` is (:data:`CLEARANCE_TO`), "" when the checker
    cannot say (a checker without a scene's nearest-obstacle query)."""
    obj = checker
    while obj is not None and not hasattr(obj, "nearest_obstacle"):
        obj = getattr(obj, "inner", None)
    if obj is None:
        return ""
    part = obj.nearest_obstacle(np.asarray(p, float))[2]
    cls = getattr(part, "cls", "")
    return CLEARANCE_TO.get(cls, cls.replace("_", " "))


def samples_along(path: Points, step: float = SAMPLE_STEP) -> Points:
    """Points every ``step`` metres along the polyline, vertices included."""
    return densify(np.asarray(path, float), step)


def max_turn_deg(path: Points) -> float:
    """Largest angle (deg) between consecutive segments of a polyline."""
    seg = np.diff(np.asarray(path, float), axis=0)
    seg = seg[np.linalg.norm(seg, axis=1) > 1e-9]
    if len(seg) < 2:
        return 0.0
    u = seg / np.linalg.norm(seg, axis=1, keepdims=True)
    cos = np.clip(np.sum(u[:-1] * u[1:], axis=1), -1.0, 1.0)
    return float(np.degrees(np.arccos(cos)).max())


def recheck(
    path: Points, checker: CollisionChecker, radius: float, limits: LimitSpec, name: str,
    step: float = 0.0, goal_tolerance: float = 0.0,
) -> LegCheck:
    """Re-check one leg densely; PlanningError naming the leg and the failed rule.

    ``step`` > 0 (a planned leg's steer step) also checks the heading limit as flown
    (:func:`~gcs_planner.planning.heading.flight_problems`); a direct leg has one segment.
    """
    t0 = time.perf_counter()
    pts = samples_along(path)
    agl = pts[:, 2] - ground_many(limits.ground_z, pts[:, 0], pts[:, 1])
    low, high = int(np.argmin(agl)), int(np.argmax(agl))
    if agl[low] < limits.min_agl - 1e-6:
        raise PlanningError(_at(name, pts[low], f"{agl[low]:.2f} m above ground, "
                                f"below safety.ground_clearance = {limits.min_agl:g} m"),
                            PlanFailure.RECHECK_FAILED)
    if agl[high] > limits.max_agl + 1e-6:
        raise PlanningError(_at(name, pts[high], f"{agl[high]:.1f} m AGL, above "
                                f"safety.max_altitude_agl = {limits.max_agl:g} m"),
                            PlanFailure.RECHECK_FAILED)
    turn = max_turn_deg(path)
    problems = check_path(path, checker, radius, limits.max_turn_rad)
    if step > 0 and not problems:
        problems = flight_problems(path, step, limits.max_turn_rad, goal_tolerance)
    if problems:
        raise PlanningError(f"{name}: re-check failed: {problems[0]}", PlanFailure.RECHECK_FAILED)
    probes = np.vstack([pts[::CLEARANCE_STRIDE], pts[-1:]])
    clears = [float(checker.clearance(p)) for p in probes]
    worst = int(np.argmin(clears))
    to = nearest_kind(checker, probes[worst]) if math.isfinite(clears[worst]) else ""
    return LegCheck(
        len(pts), clears[worst], float(agl[low]), float(agl[high]), turn, time.perf_counter() - t0,
        to,
    )


def _at(name: str, p: np.ndarray, what: str) -> str:
    return f"{name}: re-check failed at ({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}): {what}"


#: spacing of the dense re-check (m)
DENSE_STEP = 0.05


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

"""One leg between two consecutive stops: direct when free, else planned in a local box.

A leg whose straight segment is free (``checker.segment_free`` with the UAV radius)
needs no search. A blocked leg is first bent out a little
(:func:`gcs_planner.routing.bend.bent_path`: one or two bend vertices within the heading
limit, for the hops between photo points that graze the inflated steel); where no bend
frees it, it is planned with the chosen planner inside a box around
its two endpoints (``margin`` on every side, clipped to the scene bounds and kept above
the ground clearance), with the steer step and the layer step scaled to the box:
``step = clamp(extent / STEP_DIVISOR, planner.step, MAX_STEP)`` (the file's
``planner.step`` is the finest step). The article's 0.3 m step suits its 36 m
workspace; a 400 m span would need ~10^6 steps at that size. A failed
attempt is retried with k times the margin, a fresh seed and k times the budget, for
k = 2 and 3 (:data:`ATTEMPTS`; the third was added when photo placement moved the
fittings' cameras of line-220kv's N4 round the B-phase crossarm, and the leg between
its two sides failed twice, failing ``make demo``; legs that plan in two attempts are
unchanged). The
budget is counted in iterations (:data:`LEG_ITERATIONS`), so plans are reproducible
whatever the machine's load; wall-clock time is only a safety cap.
Route legs turn on the straight connection to the goal for the single-tree algorithms
unless the file sets ``planner.connect_goal``: without it the article's tree reaches a
3-D goal only by landing within the goal tolerance by chance.
The found path is simplified under the heading limit as flown, with the leg's step
(:mod:`gcs_planner.planning.simplify`).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from gcs_planner.config import PlannerParams
from gcs_planner.errors import PlanFailure, PlanningError
from gcs_planner.routing.bend import bent_path
from gcs_planner.planning.base import (
    Budget,
    Planner,
    PlanningProblem,
    PlanResult,
    PlanStats,
)
from gcs_planner.types import CollisionChecker, Points, Vec3

#: extent / STEP_DIVISOR is the steer step of a leg's local search.
STEP_DIVISOR = 100.0
MIN_STEP = 0.3  #: m, the article's step: the finest step unless the file's planner.step says otherwise
MAX_STEP = 5.0  #: m
#: iterations of a leg's first attempt (the k-th gets k times as many): the budget that
#: decides success, so that results do not depend on the machine's load
LEG_ITERATIONS = 25_000
#: wall-clock cap per attempt, in multiples of PlannerParams.time_budget: a safety net
#: only (a run that hits it is no longer reproducible, which the summary shows)
TIME_CAP_FACTOR = 4.0
MIN_MARGIN = 10.0  #: m, smallest box margin around a blocked leg's endpoints
ATTEMPTS = 3  #: attempts per blocked leg, the k-th with k x the margin and the budget
MARGIN_FACTOR = 0.25  #: margin grows with the leg's length

#: (path, checker, radius, max_turn_rad, step=, goal_tolerance=) -> path
Simplifier = Callable[..., Points]


@dataclass(frozen=True)
class LegSpace:
    """What every leg shares: the world, the vehicle, the planner and its budget."""

    checker: CollisionChecker
    uav_radius: float
    bounds_min: Vec3
    bounds_max: Vec3
    floor_z: float  #: lowest z any planned point may have (ground + clearance)
    planner: Planner
    params: PlannerParams
    simplify: Simplifier | None = None  #: see :data:`Simplifier`


@dataclass(frozen=True)
class PlannedLeg:
    """A leg's path and how it was found."""

    path: Points  #: (K, 3), from the start stop to the end stop
    planner: str  #: "direct" or the planner's name
    stats: PlanStats
    step: float  #: m, the steer step used (0 for direct legs)
    attempts: int
    time_s: float


def bend_bounds(space: LegSpace, a: Vec3, b: Vec3) -> tuple[np.ndarray, np.ndarray]:
    """Where a bent leg's vertices may be: the scene, above the ground clearance."""
    lo = np.asarray(space.bounds_min, float).copy()
    lo[2] = max(lo[2], min(space.floor_z, float(a[2]), float(b[2])))
    return lo, np.asarray(space.bounds_max, float)


def scaled_step(extent: float, finest: float = MIN_STEP) -> float:
    """Steer and layer step (m) for a search box whose largest side is ``extent``."""
    return float(np.clip(extent / STEP_DIVISOR, finest, max(finest, MAX_STEP)))


def local_box(a: Vec3, b: Vec3, margin: float, space: LegSpace) -> tuple[Vec3, Vec3]:
    """The search box around ``a`` and ``b`` with ``margin``, clipped to the scene."""
    lo = np.minimum(a, b) - margin
    hi = np.maximum(a, b) + margin
    lo = np.maximum(lo, space.bounds_min)
    hi = np.minimum(hi, space.bounds_max)
    lo[2] = max(lo[2], min(space.floor_z, a[2], b[2]))
    return lo, hi


def plan_leg(a: Vec3, b: Vec3, seed: int, space: LegSpace, label: str) -> PlannedLeg:
    """Plan one leg from ``a`` to ``b`` (see the module docstring); PlanningError if none."""
    t0 = time.perf_counter()
    a, b = np.asarray(a, float), np.asarray(b, float)
    if space.checker.segment_free(a, b, space.uav_radius):
        return PlannedLeg(np.vstack([a, b]), "direct", PlanStats(), 0.0, 0, time.perf_counter() - t0)
    bent = bent_path(a, b, space.checker, space.uav_radius, space.params.max_turn_rad,
                     bend_bounds(space, a, b))
    if bent is not None:
        return PlannedLeg(bent, "bent", PlanStats(), 0.0, 0, time.perf_counter() - t0)
    margin = max(MIN_MARGIN, MARGIN_FACTOR * float(np.linalg.norm(b - a)))
    result: PlanResult | None = None
    for attempt in range(1, ATTEMPTS + 1):
        result, step = _search(a, b, margin * attempt, seed + 7919 * (attempt - 1), attempt, space)
        if result.success:
            path = _finish(result.path, a, b, space, step)
            return PlannedLeg(
                path, result.planner or space.planner.name, result.stats, step, attempt,
                time.perf_counter() - t0,
            )
    status = result.status.value if result is not None else "not run"
    raise PlanningError(
        f"{label}: planner {space.planner.name!r} found no path within its budget "
        f"({status} after {ATTEMPTS} attempts of {min(space.params.max_iterations, LEG_ITERATIONS)} "
        f"iterations and up to {ATTEMPTS} times as many)", PlanFailure.NO_PATH
    )


def _search(
    a: Vec3, b: Vec3, margin: float, seed: int, attempt: int, space: LegSpace
) -> tuple[PlanResult, float]:
    lo, hi = local_box(a, b, margin, space)
    step = scaled_step(float(np.max(hi - lo)), space.params.step)
    connect = space.params.setting("connect_goal")
    if connect is None and hasattr(getattr(space.planner, "settings", None), "connect_goal"):
        connect = True
    params = dataclasses.replace(
        space.params.with_settings(connect_goal=connect),
        step=step,
        dh=step,
        goal_tolerance=max(space.params.goal_tolerance, step),
        seed=seed,
        time_budget=space.params.time_budget * attempt,
        max_iterations=min(space.params.max_iterations, LEG_ITERATIONS) * attempt,
    )
    problem = PlanningProblem(
        start=a, goal=b, bounds_min=lo, bounds_max=hi, checker=space.checker,
        uav_radius=space.uav_radius, goal_tolerance=params.goal_tolerance, params=params,
    )
    iterations = min(space.params.max_iterations, LEG_ITERATIONS) * attempt
    budget = Budget(time_s=TIME_CAP_FACTOR * params.time_budget, iterations=iterations)
    return space.planner.solve(problem, budget, np.random.default_rng(seed)), step


def _finish(path: Points, a: Vec3, b: Vec3, space: LegSpace, step: float) -> Points:
    """Pin the path's ends to the stops exactly, then simplify it with the leg's step."""
    pts = np.asarray(path, float)
    pts = np.vstack([a, pts[1:]]) if np.allclose(pts[0], a, atol=1e-9) else np.vstack([a, pts])
    if not np.allclose(pts[-1], b, atol=1e-9):
        if space.checker.segment_free(pts[-1], b, space.uav_radius):
            pts = np.vstack([pts, b])
        else:  # goal reached only within tolerance and the last bit is blocked
            raise PlanningError("planned path ends short of its goal and cannot connect", PlanFailure.NO_PATH)
    if space.simplify is not None:
        pts = np.asarray(
            space.simplify(pts, space.checker, space.uav_radius, space.params.max_turn_rad,
                           step=step, goal_tolerance=max(space.params.goal_tolerance, step)), float
        )
    return dedupe(pts)


def dedupe(path: Points, tol: float = 1e-6) -> Points:
    """Drop consecutive duplicate vertices."""
    pts = np.asarray(path, float)
    if len(pts) < 2:
        return pts
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > tol])
    return pts[keep]

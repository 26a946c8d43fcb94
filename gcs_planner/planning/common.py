"""Pieces every planner shares: counted checks, budget clock, steering, results."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcs_planner.planning.base import (
    Budget,
    PlanningProblem,
    PlanResult,
    PlanStats,
    PlanStatus,
)
from gcs_planner.planning.params import PlannerParams
from gcs_planner.planning.tree import Tree
from gcs_planner.types import Points, Vec3


@dataclass
class Counters:
    """Mutable counters of one run, frozen into :class:`PlanStats` at the end."""

    iterations: int = 0
    collision_checks: int = 0
    heading_rejections: int = 0
    collision_rejections: int = 0
    layer_changes: int = 0
    started: float = field(default_factory=time.perf_counter)

    def elapsed(self) -> float:
        """Seconds since the run started."""
        return time.perf_counter() - self.started


class CountedChecker:
    """Wraps the problem's checker so that every collision query is counted."""

    def __init__(self, problem: PlanningProblem, counters: Counters) -> None:
        self._checker = problem.checker
        self._radius = problem.uav_radius
        self._counters = counters
        self._batch = getattr(problem.checker, "segments_free", None)

    def point_free(self, p: Vec3) -> bool:
        """Sphere of the UAV radius at ``p`` is free."""
        self._counters.collision_checks += 1
        return bool(self._checker.point_free(p, self._radius))

    def segment_free(self, p: Vec3, q: Vec3) -> bool:
        """The UAV's sweep along ``p -> q`` is free (the article's FCL cylinder check)."""
        self._counters.collision_checks += 1
        return bool(self._checker.segment_free(p, q, self._radius))

    def points_free(self, P: Points, radius: float) -> np.ndarray:
        """Spheres of ``radius`` (not the UAV's: callers inflate it) at the rows of ``P``."""
        self._counters.collision_checks += len(P)
        return np.fromiter((self._checker.point_free(p, radius) for p in np.asarray(P, float).tolist()), bool, len(P))

    def segments_free(self, P: Points, Q: Points) -> np.ndarray:
        """Many sweeps at once; uses the checker's vectorised query when it has one."""
        self._counters.collision_checks += len(P)
        if self._batch is not None:
            return np.asarray(self._batch(P, Q, self._radius), dtype=bool)
        return np.array([self._checker.segment_free(p, q, self._radius) for p, q in zip(P, Q)])


#: PlannerParams fields every algorithm reads (the rest of a ``planner:`` section is the
#: algorithm's own settings, :attr:`PlannerParams.settings`)
GENERAL = tuple(f.name for f in dataclasses.fields(PlannerParams) if f.name != "settings")


class SettingError(ValueError):
    """A ``planner:`` setting the chosen algorithm does not have; ``key`` names it and
    ``reason`` is the message without the ``planner.<key>: `` prefix."""

    def __init__(self, key: str, reason: str) -> None:
        super().__init__(f"planner.{key}: {reason}")
        self.key, self.reason = key, reason


def not_a_setting(key: str, settings_cls: type, algorithm: str) -> SettingError:
    """The one-line refusal of ``key`` for an algorithm whose settings are ``settings_cls``."""
    own = sorted(f.name for f in dataclasses.fields(settings_cls))
    return SettingError(key, f"not a setting of {algorithm}; its settings: {', '.join(own)}")


def with_settings(defaults: Any, params: PlannerParams, algorithm: str) -> Any:
    """``defaults`` (a settings dataclass) with the settings ``params`` changes applied.

    :class:`SettingError` ``planner.<key>: not a setting of <algorithm>`` for one it does
    not have: a setting is used or refused, never ignored.
    """
    if not params.settings:
        return defaults
    own = {f.name for f in dataclasses.fields(defaults)}
    for key, _ in params.settings:
        if key not in own:
            raise not_a_setting(key, type(defaults), algorithm)
    return dataclasses.replace(defaults, **dict(params.settings))


def out_of_budget(counters: Counters, budget: Budget, nodes: int) -> bool:
    """True once the time, iteration or node budget is spent."""
    if budget.max_nodes is not None and nodes >= budget.max_nodes:
        return True
    if counters.iterations >= budget.iterations:
        return True
    # the clock is read every 16 iterations: perf_counter is not free at this rate
    return counters.iterations % 16 == 0 and counters.elapsed() >= budget.time_s


def steer(near: Vec3, target: Vec3, step: float) -> Vec3 | None:
    """New_State: move from ``near`` toward ``target`` by exactly ``step``.

    None when ``target`` is closer than one step: an edge shorter than the step would be a
    corner the heading check cannot see (the limit holds on the path as flown only if
    every edge is a full step; the goal test covers the last approach).
    """
    d = target - near
    dist = float(np.linalg.norm(d))
    if dist < step * (1.0 - 1e-9) or dist < 1e-9:
        return None
    return near + d * (step / dist)


def endpoint_status(problem: PlanningProblem, checker: CountedChecker) -> PlanStatus | None:
    """INVALID_START / INVALID_GOAL when an endpoint is outside the bounds or blocked."""
    lo, hi = np.asarray(problem.bounds_min, float), np.asarray(problem.bounds_max, float)

    def bad(p: Vec3) -> bool:
        p = np.asarray(p, float)
        return bool(np.any(p < lo - 1e-9) or np.any(p > hi + 1e-9)) or not checker.point_free(p)

    if bad(problem.start):
        return PlanStatus.INVALID_START
    if problem.goal is not None and bad(problem.goal):
        return PlanStatus.INVALID_GOAL
    return None


def make_result(
    name: str,
    status: PlanStatus,
    path: Points | None,
    tree: Tree,
    counters: Counters,
    second: Tree | None = None,
    settings: Any = None,
) -> PlanResult:
    """Freeze a run into a :class:`PlanResult`; a ``second`` tree (bidirectional search)
    is appended to the first in ``tree_nodes`` / ``tree_parents`` (its root's parent -1)."""
    nodes, parents = tree.nodes.copy(), tree.parents.copy()
    if second is not None:
        offset = np.where(second.parents >= 0, second.parents + tree.size, -1)
        nodes, parents = np.vstack([nodes, second.nodes]), np.concatenate([parents, offset])
    stats = PlanStats(
        iterations=counters.iterations,
        nodes=len(nodes),
        collision_checks=counters.collision_checks,
        layer_changes=counters.layer_changes,
        heading_rejections=counters.heading_rejections,
        collision_rejections=counters.collision_rejections,
        wall_time_s=counters.elapsed(),
    )
    empty = np.zeros((0, 3))
    return PlanResult(
        status=status,
        path=empty if path is None else np.asarray(path, float),
        tree_nodes=nodes,
        tree_parents=parents,
        stats=stats,
        planner=name,
        settings=settings,
    )

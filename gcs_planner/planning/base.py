"""The planner interface: a frozen problem in, a result with status, path, tree, stats out.

CONTRACT (fields may be added, not renamed). Modelled on OMPL's split: outcomes are
values (:class:`PlanStatus`), misuse raises. A planner is any object with
``solve(problem, budget, rng) -> PlanResult``; :func:`gcs_planner.planning.presets.planner_for` builds one by
preset name.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from gcs_planner.planning.params import PlannerParams
from gcs_planner.types import CollisionChecker, Points, Vec3


class PlanStatus(enum.Enum):
    """How a planning attempt ended."""

    EXACT_SOLUTION = "exact_solution"
    APPROXIMATE_SOLUTION = "approximate_solution"
    TIMEOUT = "timeout"  #: budget (time or iterations) spent without a solution
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"
    GROWTH_DONE = "growth_done"  #: free-growth run reached its node count (no goal)

    @property
    def success(self) -> bool:
        """True only for an exact solution."""
        return self is PlanStatus.EXACT_SOLUTION


@dataclass(frozen=True)
class PlanningProblem:
    """Start, goal and the space to plan in (local ENU metres)."""

    start: Vec3
    goal: Vec3 | None  #: None: grow a tree with no goal (the article's experiment 1)
    bounds_min: Vec3
    bounds_max: Vec3
    checker: CollisionChecker
    uav_radius: float
    goal_tolerance: float = 0.3  #: a path may end this close to the goal (the goal test)
    params: PlannerParams = field(default_factory=PlannerParams)


@dataclass(frozen=True)
class Budget:
    """When to stop: whichever limit comes first."""

    time_s: float = 10.0
    iterations: int = 200_000
    max_nodes: int | None = None  #: free growth: stop at this many nodes


@dataclass(frozen=True)
class PlanStats:
    """Counters every planner reports."""

    iterations: int = 0
    nodes: int = 0
    collision_checks: int = 0
    layer_changes: int = 0
    heading_rejections: int = 0
    collision_rejections: int = 0
    wall_time_s: float = 0.0


@dataclass(frozen=True)
class PlanResult:
    """What a planner returns; ``path`` is empty unless a solution was found."""

    status: PlanStatus
    path: Points  #: (K, 3) waypoints from start to goal
    tree_nodes: Points  #: (N, 3) for plotting
    tree_parents: np.ndarray  #: (N,) int, -1 for the root
    stats: PlanStats
    planner: str = ""
    settings: Any = None  #: the algorithm settings the run used (preset + problem.params)

    @property
    def success(self) -> bool:
        """True for an exact solution."""
        return self.status.success


class Planner(Protocol):
    """Anything that can solve a :class:`PlanningProblem`."""

    name: str

    def solve(
        self, problem: PlanningProblem, budget: Budget, rng: np.random.Generator
    ) -> PlanResult:
        """Plan from ``problem.start`` to ``problem.goal`` within ``budget``."""
        ...

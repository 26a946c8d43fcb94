"""Classic RRT (LaValle) with the article's heading check and swept-volume edge check.

:class:`TreeSearch` is the shared single-tree loop of Algorithms 1 and 2 (sample,
Extend, goal test); :class:`ClassicRRT` samples uniformly in 3-D. The layered RRT of
:mod:`gcs_planner.planning.layered` only changes how samples are drawn and counted.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.planning.base import Budget, PlanningProblem, PlanResult, PlanStatus
from gcs_planner.planning.common import (
    CountedChecker,
    Counters,
    endpoint_status,
    make_result,
    out_of_budget,
    steer,
    with_settings,
)
from gcs_planner.planning.heading import heading_ok
from gcs_planner.planning.params import PlannerParams
from gcs_planner.planning.tree import Tree
from gcs_planner.types import Points, Vec3


@dataclass(frozen=True)
class RRTSettings:
    """Settings of classic RRT."""

    #: probability of sampling the goal; OMPL's RRT uses 0.05: without any the tree
    #: never lands within 0.3 m of a goal in a 36 m box
    goal_bias: float = 0.05
    connect_goal: bool = False  #: after every new node, try a straight edge to the goal


class Extension(enum.Enum):
    """What one Extend call did."""

    ADDED = "added"
    HEADING = "heading"  #: rejected by the heading-angle check
    COLLISION = "collision"  #: rejected by the swept-volume check
    NONE = "none"  #: the sample coincided with its nearest node


class TreeSearch:
    """One growing tree from the start: the article's Algorithms 1 and 2.

    Subclasses provide :meth:`sample` and may react to each extension in
    :meth:`after_extend`. ``settings`` is the algorithm's settings dataclass (a
    preset's); the settings ``problem.params`` sets replace its fields for one solve.
    """

    name = "tree-search"
    algorithm = "tree-search"
    kdtree = True
    settings: Any = None

    def __init__(self, name: str | None = None, settings: Any = None) -> None:
        if name is not None:
            self.name = name
        if settings is not None:
            self.settings = settings

    # -- public -------------------------------------------------------------------
    def solve(self, problem: PlanningProblem, budget: Budget, rng: Any) -> PlanResult:
        """Grow the tree until the goal neighbourhood is reached or the budget is spent."""
        self.prepare(problem, np.random.default_rng(rng))
        invalid = endpoint_status(problem, self.check)
        if invalid is not None:
            return self._result(invalid, None)
        while not out_of_budget(self.counters, budget, self.tree.size):
            self.counters.iterations += 1
            outcome, index = self.extend(self.sample())
            path = self.after_extend(outcome, index)
            if path is not None:
                return self._result(PlanStatus.EXACT_SOLUTION, path)
        done = self.goal is None and budget.max_nodes is not None and self.tree.size >= budget.max_nodes
        return self._result(PlanStatus.GROWTH_DONE if done else PlanStatus.TIMEOUT, None)

    def _result(self, status: PlanStatus, path: Points | None) -> PlanResult:
        return make_result(self.name, status, path, self.tree, self.counters, settings=self.run_settings)

    # -- hooks --------------------------------------------------------------------
    def sample(self) -> Vec3:
        """Random_State: a point to grow toward."""
        raise NotImplementedError

    def after_extend(self, outcome: Extension, index: int) -> Points | None:
        """Goal test (and optional connection) after an Extend; a path ends the search."""
        if outcome is not Extension.ADDED or self.goal is None:
            return None
        if np.linalg.norm(self.tree.nodes[index] - self.goal) <= self.goal_tolerance:
            return self.finish(index)
        if self.run_settings.connect_goal and self.may_connect(index):
            return self.connect_goal(index)
        return None

    def may_connect(self, index: int) -> bool:
        """Whether to try a straight connection from new node ``index`` to the goal."""
        return True

    # -- the article's Extend ---------------------------------------------------------
    def extend(self, q_rand: Vec3) -> tuple[Extension, int]:
        """Steer from the nearest node toward ``q_rand``; heading check, then sweep check."""
        near = self.tree.nearest(q_rand)
        q_near = self.tree.nodes[near]
        q_new = steer(q_near, q_rand, self.params.step)
        if q_new is None:
            return Extension.NONE, -1
        if not heading_ok(self.tree.parent_point(near), q_near, q_new, self.max_turn):
            self.counters.heading_rejections += 1
            return Extension.HEADING, -1
        if not self.check.segment_free(q_near, q_new):
            self.counters.collision_rejections += 1
            return Extension.COLLISION, -1
        return Extension.ADDED, self.tree.add(q_new, near)

    # -- goal handling ------------------------------------------------------------------
    def finish(self, index: int) -> Points:
        """FinalPath: root to ``index``, ending on the goal itself when that edge is legal."""
        path = self.tree.path_to(index)
        if np.linalg.norm(path[-1] - self.goal) > 1e-6 and self._edge_ok(index, self.goal):
            path = np.vstack([path, self.goal])
        return path

    def connect_goal(self, index: int) -> Points | None:
        """A straight edge of at least one step from node ``index`` to the goal, if
        heading and sweep allow (a shorter one would hide a corner from the check)."""
        gap = float(np.linalg.norm(self.goal - self.tree.nodes[index]))
        if gap < self.params.step * (1.0 - 1e-9) or not self._edge_ok(index, self.goal):
            return None
        return np.vstack([self.tree.path_to(index), self.goal])

    def _edge_ok(self, index: int, q: Vec3) -> bool:
        node = self.tree.nodes[index]
        if not heading_ok(self.tree.parent_point(index), node, q, self.max_turn):
            return False
        return self.check.segment_free(node, q)

    # -- setup --------------------------------------------------------------------------
    def prepare(self, problem: PlanningProblem, rng: np.random.Generator) -> None:
        """Set up one solve of ``problem``: its settings, counters, checker and the root."""
        self.problem = problem
        self.params: PlannerParams = problem.params
        self.run_settings = with_settings(self.settings, problem.params, self.algorithm)
        self.goal_tolerance = float(problem.goal_tolerance)
        self.rng = rng
        self.counters = Counters()
        self.check = CountedChecker(problem, self.counters)
        self.tree = Tree(np.asarray(problem.start, float), kdtree=self.kdtree)
        self.goal = None if problem.goal is None else np.asarray(problem.goal, float)
        self.lo = np.asarray(problem.bounds_min, float)
        self.hi = np.asarray(problem.bounds_max, float)
        self.max_turn = self.params.max_turn_rad

    def goal_sample(self) -> bool:
        """True with probability ``goal_bias`` (never without a goal)."""
        bias = self.run_settings.goal_bias
        return self.goal is not None and bias > 0 and self.rng.random() < bias


class ClassicRRT(TreeSearch):
    """Uniform 3-D samples, steer step, goal bias, heading check, sweep check."""

    name = "rrt"
    algorithm = "rrt"
    settings = RRTSettings()

    def sample(self) -> Vec3:
        """Uniform in the bounds, or the goal with probability ``goal_bias``."""
        if self.goal_sample():
            return self.goal
        return self.rng.uniform(self.lo, self.hi)

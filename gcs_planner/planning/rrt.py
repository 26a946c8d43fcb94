"""Classic RRT (LaValle) with the article's heading check and swept-volume edge check.

:class:`TreeSearch` is the shared single-tree loop of Algorithms 1 and 2 (sample,
Extend, goal test); :class:`ClassicRRT` samples uniformly in 3-D. The layered RRT of
:mod:`gcs_planner.planning.layered` only changes how samples are drawn and counted.
"""

from __future__ import annotations

import dataclasses
import enum
from typing import Any

import numpy as np

from gcs_planner.config import PlannerParams
from gcs_planner.planning.base import Budget, PlanningProblem, PlanResult, PlanStatus, register
from gcs_planner.planning.common import (
    CountedChecker,
    Counters,
    endpoint_status,
    make_result,
    out_of_budget,
    steer,
)
from gcs_planner.planning.heading import heading_ok
from gcs_planner.planning.tree import Tree
from gcs_planner.types import Points, Vec3


class Extension(enum.Enum):
    """What one Extend call did."""

    ADDED = "added"
    HEADING = "heading"  #: rejected by the heading-angle check
    COLLISION = "collision"  #: rejected by the swept-volume check
    NONE = "none"  #: the sample coincided with its nearest node


class TreeSearch:
    """One growing tree from the start: the article's Algorithms 1 and 2.

    Subclasses provide :meth:`sample` and may react to each extension in
    :meth:`after_extend`. ``overrides`` replace fields of the problem's
    :class:`PlannerParams` (that is how registered variants differ).
    """

    name = "tree-search"
    kdtree = True

    def __init__(self, name: str | None = None, **overrides: Any) -> None:
        if name is not None:
            self.name = name
        self.overrides = overrides

    # -- public -------------------------------------------------------------------
    def solve(self, problem: PlanningProblem, budget: Budget, rng: Any) -> PlanResult:
        """Grow the tree until the goal neighbourhood is reached or the budget is spent."""
        self._setup(problem, np.random.default_rng(rng))
        invalid = endpoint_status(problem, self.check)
        if invalid is not None:
            return make_result(self.name, invalid, None, self.tree, self.counters)
        while not out_of_budget(self.counters, budget, self.tree.size):
            self.counters.iterations += 1
            outcome, index = self.extend(self.sample())
            path = self.after_extend(outcome, index)
            if path is not None:
                return make_result(self.name, PlanStatus.EXACT_SOLUTION, path, self.tree, self.counters)
        done = self.goal is None and budget.max_nodes is not None and self.tree.size >= budget.max_nodes
        status = PlanStatus.GROWTH_DONE if done else PlanStatus.TIMEOUT
        return make_result(self.name, status, None, self.tree, self.counters)

    # -- hooks --------------------------------------------------------------------
    def sample(self) -> Vec3:
        """Random_State: a point to grow toward."""
        raise NotImplementedError

    def after_extend(self, outcome: Extension, index: int) -> Points | None:
        """Goal test (and optional connection) after an Extend; a path ends the search."""
        if outcome is not Extension.ADDED or self.goal is None:
            return None
        if np.linalg.norm(self.tree.nodes[index] - self.goal) <= self.params.goal_tolerance:
            return self.finish(index)
        if self.params.connect_goal and self.may_connect(index):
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
        if np.linalg.norm(path[-1] - self.goal) > 1e-9 and self._edge_ok(index, self.goal):
            path = np.vstack([path, self.goal])
        return path

    def connect_goal(self, index: int) -> Points | None:
        """A straight edge from node ``index`` to the goal, if heading and sweep allow."""
        if not self._edge_ok(index, self.goal):
            return None
        return np.vstack([self.tree.path_to(index), self.goal])

    def _edge_ok(self, index: int, q: Vec3) -> bool:
        node = self.tree.nodes[index]
        if not heading_ok(self.tree.parent_point(index), node, q, self.max_turn):
            return False
        return self.check.segment_free(node, q)

    # -- setup --------------------------------------------------------------------------
    def _setup(self, problem: PlanningProblem, rng: np.random.Generator) -> None:
        self.problem = problem
        self.params: PlannerParams = dataclasses.replace(problem.params, **self.overrides)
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
        return self.goal is not None and self.params.goal_bias > 0 and self.rng.random() < self.params.goal_bias


class ClassicRRT(TreeSearch):
    """Uniform 3-D samples, steer step, goal bias, heading check, sweep check."""

    name = "rrt"

    def sample(self) -> Vec3:
        """Uniform in the bounds, or the goal with probability ``goal_bias``."""
        if self.goal_sample():
            return self.goal
        return self.rng.uniform(self.lo, self.hi)


@register("rrt")
def _rrt() -> ClassicRRT:
    # OMPL's RRT defaults to a goal bias of 0.05; without any the tree never lands
    # within 0.3 m of a goal in a 36 m box, so the classic baseline uses the same.
    return ClassicRRT(goal_bias=0.05)


@register("rrt-nobias")
def _rrt_nobias() -> ClassicRRT:
    return ClassicRRT("rrt-nobias", goal_bias=0.0)

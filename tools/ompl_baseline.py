"""OMPL's geometric planners driven through our collision checker (benchmark baseline).

States are checked with ``checker.point_free`` and motions with ``checker.segment_free``
(a Python :class:`ompl.base.MotionValidator`), so OMPL sees exactly the checks our
planners use; the range is our steer step. OMPL knows no heading limit, so its paths
are reported with their turns as they are. RRT* and BIT* stop at their first solution
(cost threshold +inf): the benchmark measures time to a first solution.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from gcs_planner.planning.base import PlanningProblem

OMPL_PLANNERS = {"ompl-rrt": "RRT", "ompl-rrtconnect": "RRTConnect", "ompl-rrtstar": "RRTstar", "ompl-bitstar": "BITstar",
                 "ompl-rrtconnect-step6": "RRTConnect", "ompl-rrtconnect-step12": "RRTConnect"}
#: planners run with a range other than the problem's step (m): 6 m (the step of the
#: retired layered-bridge-step6) and 12 m (bilayered's longest run: 40 steps of 0.3 m)
OMPL_RANGE = {"ompl-rrtconnect-step6": 6.0, "ompl-rrtconnect-step12": 12.0}


@dataclass(frozen=True)
class OmplRun:
    """Outcome of one OMPL solve."""

    success: bool
    time_s: float
    path: np.ndarray
    collision_checks: int
    nodes: int


def solve_ompl(name: str, problem: PlanningProblem, time_s: float, seed: int) -> OmplRun:
    """Plan ``problem`` with OMPL's planner ``OMPL_PLANNERS[name]``."""
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed + 1)  # OMPL honours only the first seed of a process (a warning)
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, float(problem.bounds_min[i]))
        bounds.setHigh(i, float(problem.bounds_max[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    counts = [0]
    checker, radius = problem.checker, problem.uav_radius

    class Valid(ob.StateValidityChecker):
        def isValid(self, s) -> bool:  # noqa: N802 (OMPL's name)
            counts[0] += 1
            return bool(checker.point_free(np.array([s[0], s[1], s[2]]), radius))

    class Motion(ob.MotionValidator):
        def checkMotion(self, s1, s2, *rest) -> bool:  # noqa: N802 (OMPL's name)
            counts[0] += 1
            return bool(checker.segment_free(np.array([s1[0], s1[1], s1[2]]), np.array([s2[0], s2[1], s2[2]]), radius))

    valid, motion = Valid(si), Motion(si)
    si.setStateValidityChecker(valid)
    si.setMotionValidator(motion)
    si.setup()
    ss = og.SimpleSetup(si)
    start, goal = space.allocState(), space.allocState()
    for i in range(3):
        start[i], goal[i] = float(problem.start[i]), float(problem.goal[i])
    ss.setStartAndGoalStates(start, goal, float(problem.goal_tolerance))
    objective = ob.PathLengthOptimizationObjective(si)
    objective.setCostThreshold(ob.Cost(float("inf")))
    ss.setOptimizationObjective(objective)
    planner = getattr(og, OMPL_PLANNERS[name])(si)
    if hasattr(planner, "setRange"):
        planner.setRange(float(OMPL_RANGE.get(name, problem.params.step)))
    ss.setPlanner(planner)
    t0 = time.perf_counter()
    status = ss.solve(time_s)
    elapsed = time.perf_counter() - t0
    ok = bool(status) and ss.haveExactSolutionPath()
    path = np.zeros((0, 3))
    if ok:
        p = ss.getSolutionPath()
        path = np.array([[p.getState(i)[j] for j in range(3)] for i in range(p.getStateCount())])
    data = ob.PlannerData(si)
    planner.getPlannerData(data)
    return OmplRun(ok, elapsed, path, counts[0], int(data.numVertices()))

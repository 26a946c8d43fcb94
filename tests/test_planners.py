"""Contract test: every registered planner on the same small seeded problems."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.planning.base import Budget, PlanningProblem, PlanStatus
from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.planning.heading import flight_problems
from gcs_planner.planning.presets import PRESETS, PlannerNameError, planner_for
from gcs_planner.routing.check import check_path
from gcs_planner.types import FreeSpace

PLANNERS = sorted(PRESETS)
BOUNDS = (np.zeros(3), np.array([4.0, 4.0, 2.0]))
#: iterations, not time: a time budget would make the result depend on machine load
BUDGET = Budget(time_s=900.0, iterations=60_000)  # the iterations decide; the clock only caps a hung run


def _problem(checker, start=(0.5, 0.5, 0.2), goal=(3.5, 3.5, 1.4)) -> PlanningProblem:
    return PlanningProblem(
        start=np.array(start, float),
        goal=np.array(goal, float),
        bounds_min=BOUNDS[0],
        bounds_max=BOUNDS[1],
        checker=checker,
        uav_radius=0.2,
        goal_tolerance=0.3,
    )


WALL = BoxWorld([((1.8, 0.0, 0.0), (2.2, 2.8, 2.0))])  # a wall with a gap at the far end


@pytest.mark.parametrize("name", PLANNERS)
def test_solution_respects_endpoints_heading_and_clearance(name: str) -> None:
    problem = _problem(WALL)
    # seed 7 (the seed is not the point here): the eleven planners solve it in about 3-4 s
    # of CPU together, 7 s with seed 3, 5 s of which the layered planner's search
    result = planner_for(name).solve(problem, BUDGET, 7)
    assert result.status is PlanStatus.EXACT_SOLUTION, result.stats
    path = result.path
    assert np.allclose(path[0], problem.start)
    assert np.linalg.norm(path[-1] - problem.goal) <= problem.goal_tolerance + 1e-9
    limit = problem.params.max_turn_rad
    assert check_path(path, WALL, problem.uav_radius, limit, BOUNDS) == []
    # the limit as flown: no sub-step segment (but a last approach), turns with points
    # closer than the step merged
    assert flight_problems(path, problem.params.step, limit, problem.goal_tolerance) == []
    assert result.stats.nodes == len(result.tree_nodes)


@pytest.mark.parametrize("name", PLANNERS)
def test_same_seed_same_path(name: str) -> None:
    problem = _problem(WALL)
    a = planner_for(name).solve(problem, BUDGET, 11)
    b = planner_for(name).solve(problem, BUDGET, np.random.default_rng(11))
    assert a.status is b.status
    assert np.array_equal(a.path, b.path)


@pytest.mark.parametrize("name", PLANNERS)
def test_blocked_start_and_goal_are_reported(name: str) -> None:
    wall = BoxWorld([((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))])
    assert planner_for(name).solve(_problem(wall), BUDGET, 0).status is PlanStatus.INVALID_START
    flipped = _problem(wall, start=(3.5, 3.5, 1.4), goal=(0.5, 0.5, 0.2))
    assert planner_for(name).solve(flipped, BUDGET, 0).status is PlanStatus.INVALID_GOAL


def test_unknown_planner_lists_the_known_ones() -> None:
    with pytest.raises(PlannerNameError, match="expected one of: .*layered"):
        planner_for("nope")


def test_free_growth_stops_at_node_count_and_grows_layer_by_layer() -> None:
    problem = PlanningProblem(
        start=np.array([2.0, 2.0, 0.2]), goal=None, bounds_min=np.zeros(3),
        bounds_max=np.array([4.0, 4.0, 6.0]), checker=FreeSpace(), uav_radius=0.2,
    )
    layered = planner_for("layered").solve(problem, Budget(max_nodes=300), 0)
    assert layered.status is PlanStatus.GROWTH_DONE
    assert len(layered.tree_nodes) == 300
    rrt = planner_for("rrt").solve(problem, Budget(max_nodes=300), 0)
    order = np.arange(300)
    # layer by layer: a node's height follows its creation order; not so for uniform RRT
    assert np.corrcoef(order, layered.tree_nodes[:, 2])[0, 1] > 0.9
    assert abs(np.corrcoef(order, rrt.tree_nodes[:, 2])[0, 1]) < 0.5


def test_literal_layered_samples_on_its_layer() -> None:
    problem = _problem(FreeSpace())
    result = planner_for("layered").solve(problem, Budget(iterations=30), 0)
    # 30 iterations cannot trigger a layer change (alpha = 40): every node climbs at most
    # toward z = start height, i.e. stays on the start layer
    assert np.allclose(result.tree_nodes[:, 2], problem.start[2])
    assert result.stats.layer_changes == 0


def test_heading_rejections_are_counted() -> None:
    result = planner_for("layered").solve(_problem(WALL), Budget(iterations=2000), 0)
    s = result.stats
    assert s.heading_rejections > 0
    assert s.collision_checks >= s.collision_rejections + s.nodes - 1
    assert math.isfinite(s.wall_time_s)

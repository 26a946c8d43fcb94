"""Long swept extensions at the problem's step (layered-reach) and wide rounds (layered-wide)."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.analysis.path import check_path
from gcs_planner.planning.base import Budget, PlanningProblem
from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.planning.reach import LayeredReach, _add_runs
from gcs_planner.planning.tree import Tree
from gcs_planner.planning.wide import LayeredWide

LIMIT = np.radians(45.0)


def _edge_lengths(nodes: np.ndarray, parents: np.ndarray) -> np.ndarray:
    child = np.flatnonzero(parents >= 0)
    return np.linalg.norm(nodes[child] - nodes[parents[child]], axis=1)


def test_runs_become_chains_of_at_most_one_step() -> None:
    tree = Tree(np.zeros(3))
    a = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    b = np.array([[1.0, 0.0, 0.0], [0.0, 0.25, 0.0]])
    ends = _add_runs(tree, a, b, np.array([0, 0]), 0.3)
    # 1 m in ceil(1 / 0.3) = 4 equal steps, 0.25 m in one
    assert tree.size == 1 + 4 + 1
    assert np.allclose(tree.nodes[ends], b)
    assert np.all(_edge_lengths(tree.nodes, tree.parents) <= 0.3 + 1e-12)
    assert np.allclose(tree.path_to(int(ends[0]))[:, 0], [0.0, 0.25, 0.5, 0.75, 1.0])
    assert tree.parents[int(ends[1])] == 0


@pytest.mark.parametrize("cls", [LayeredReach, LayeredWide])
def test_tree_edges_keep_the_problem_step(cls) -> None:
    wall = BoxWorld([((2.8, 0.0, 0.0), (3.2, 4.5, 3.0))])
    problem = PlanningProblem(start=np.array([0.5, 0.5, 0.2]), goal=np.array([5.5, 0.5, 2.0]),
                              bounds_min=np.zeros(3), bounds_max=np.array([6.0, 6.0, 3.0]),
                              checker=wall, uav_radius=0.2)
    result = cls().solve(problem, Budget(time_s=60.0, iterations=40_000), 3)
    assert result.success
    step = problem.params.step
    assert np.all(_edge_lengths(result.tree_nodes, result.tree_parents) <= step + 1e-9)
    assert check_path(result.path, wall, 0.2, LIMIT, (problem.bounds_min, problem.bounds_max)) == []


def test_wide_connection_takes_the_shortest_free_candidate() -> None:
    # the straight junction (2,1,1) -> (4,1,1) is blocked by a thin post; the trees
    # also hold a second, longer legal pair: the planner must return that one, not fail
    post = BoxWorld([((2.9, 0.9, 0.0), (3.1, 1.1, 3.0))])
    problem = PlanningProblem(start=np.array([1.0, 1.0, 1.0]), goal=np.array([5.0, 1.0, 1.0]),
                              bounds_min=np.zeros(3), bounds_max=np.array([6.0, 6.0, 3.0]),
                              checker=post, uav_radius=0.2)
    planner = LayeredWide()
    planner._setup(problem, np.random.default_rng(0))
    fwd, bwd = planner.sides
    fwd.tree.add(np.array([2.0, 1.0, 1.0]), 0)
    fwd.tree.add(np.array([2.0, 2.0, 1.0]), 0)
    bwd.tree.add(np.array([4.0, 1.0, 1.0]), 0)
    bwd.tree.add(np.array([4.0, 2.0, 1.0]), 0)
    path = planner._connect_batch(fwd, np.array([1, 2]), bwd)
    assert path is not None
    assert check_path(path, post, 0.2, LIMIT, (problem.bounds_min, problem.bounds_max)) == []
    assert not post.segment_free(np.array([2.0, 1.0, 1.0]), np.array([4.0, 1.0, 1.0]), 0.2)


def test_clamped_turn_is_the_closest_legal_direction() -> None:
    from gcs_planner.planning.batch import clamp_turn

    axis = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    want = np.array([[1.0, 0.5, 0.0], [0.0, 3.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -2.0]])
    v = clamp_turn(axis, want, LIMIT)
    assert np.allclose(np.linalg.norm(v, axis=1), 1.0)
    assert np.allclose(v[0], want[0] / np.linalg.norm(want[0]))  # already legal: unchanged
    assert np.allclose(v[1], [np.cos(LIMIT), np.sin(LIMIT), 0.0])  # 90 deg -> 45 deg toward it
    assert np.isclose(v[2] @ axis[2], np.cos(LIMIT))  # straight back: some 45 deg direction
    assert np.allclose(v[3], [0.0, 0.0, -1.0])  # a root may leave in any direction


def test_wide_never_returns_more_vertical_reversals_than_its_limit() -> None:
    from gcs_planner.planning.heading import vertical_reversals
    from gcs_planner.planning.wide import WideOptions

    # two legal joins to the goal (a root: any direction): the cheaper one ends a
    # down-up-down chain and climbs again (3 reversals), the other is level (0)
    problem = PlanningProblem(start=np.array([1.0, 1.0, 1.5]), goal=np.array([5.0, 1.0, 1.5]),
                              bounds_min=np.zeros(3), bounds_max=np.array([6.0, 6.0, 3.0]),
                              checker=BoxWorld([]), uav_radius=0.2)
    for limit, want in ((None, 3), (2, 0)):
        planner = LayeredWide(options=WideOptions(max_reversals=limit))
        planner._setup(problem, np.random.default_rng(0))
        fwd, bwd = planner.sides
        for i, p in enumerate([(1.5, 1.0, 1.2), (2.0, 1.0, 1.6), (2.5, 1.0, 1.3)]):
            fwd.tree.add(np.array(p), i)
        fwd.tree.add(np.array([2.0, 1.5, 1.5]), 0)
        path = planner._connect_batch(fwd, np.array([3, 4]), bwd)
        assert path is not None
        assert vertical_reversals(path) == want

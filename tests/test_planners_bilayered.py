"""Our bidirectional layered planner: its three parts on hand-built trees, and its edges."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.config import PlannerParams
from gcs_planner.planning.base import Budget, PlanningProblem
from gcs_planner.planning.bilayered import BiLayered, BiLayeredSettings, add_runs
from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.planning.heading import flight_problems, vertical_reversals
from gcs_planner.planning.presets import PRESETS, planner_for
from gcs_planner.planning.tree import Tree
from gcs_planner.routing.check import check_path
from gcs_planner.types import FreeSpace

LIMIT = np.radians(45.0)
BOX = (np.zeros(3), np.array([6.0, 6.0, 3.0]))
BIDIRECTIONAL = [n for n, p in PRESETS.items() if p.algorithm == "bilayered"]


def _problem(checker, start, goal, **params) -> PlanningProblem:
    return PlanningProblem(start=np.array(start, float), goal=np.array(goal, float), bounds_min=BOX[0],
                           bounds_max=BOX[1], checker=checker, uav_radius=0.2, params=PlannerParams(**params))


def _edge_lengths(nodes: np.ndarray, parents: np.ndarray) -> np.ndarray:
    child = np.flatnonzero(parents >= 0)
    return np.linalg.norm(nodes[child] - nodes[parents[child]], axis=1)


def _with_trees(problem, fwd_chain, bwd_chain, **settings) -> BiLayered:
    """A planner set up on ``problem`` whose two trees are the given chains (root first)."""
    planner = BiLayered(settings=BiLayeredSettings(**settings))
    planner.prepare(problem, np.random.default_rng(0))
    for side, chain in zip(planner.sides, (fwd_chain, bwd_chain)):
        for i, p in enumerate(chain[1:]):
            side.tree.add(np.array(p, float), i)
    return planner


def test_runs_become_chains_of_exactly_one_step() -> None:
    tree = Tree(np.zeros(3))
    a = np.zeros((2, 3))
    b = np.array([[0.9, 0.0, 0.0], [0.0, 0.3, 0.0]])
    ends = add_runs(tree, a, b, np.array([0, 0]), 0.3)
    assert tree.size == 1 + 3 + 1
    assert np.allclose(tree.nodes[ends], b)
    assert np.allclose(_edge_lengths(tree.nodes, tree.parents), 0.3)
    assert np.allclose(tree.path_to(int(ends[0]))[:, 0], [0.0, 0.3, 0.6, 0.9])


@pytest.mark.parametrize("name", BIDIRECTIONAL)
def test_tree_edges_are_exactly_one_step(name: str) -> None:
    wall = BoxWorld([((2.8, 0.0, 0.0), (3.2, 4.5, 3.0))])
    problem = _problem(wall, (0.5, 0.5, 0.2), (5.5, 0.5, 2.0))
    result = planner_for(name).solve(problem, Budget(time_s=60.0, iterations=40_000), 3)
    assert result.success
    assert np.allclose(_edge_lengths(result.tree_nodes, result.tree_parents), problem.params.step)
    assert check_path(result.path, wall, 0.2, LIMIT, BOX) == []
    assert flight_problems(result.path, problem.params.step, LIMIT) == []


def test_bridge_joins_trees_whose_straight_junction_turns_too_far() -> None:
    # the start tree flies +x into a = (2, 1, 1); the goal lies 3 m away at 50 deg to
    # that: the straight edge turns 50 deg at a, the bridge splits it (25 + 43 deg)
    goal = (2 + 3 * np.cos(np.radians(50)), 1 + 3 * np.sin(np.radians(50)), 1.0)
    problem = _problem(FreeSpace(), (1, 1, 1), goal)
    planner = _with_trees(problem, [(1, 1, 1), (2, 1, 1)], [goal])
    fwd, bwd = planner.sides
    path = planner.connector.connect(fwd, np.array([1]), bwd)
    assert path is not None and len(path) == 4  # one bridge vertex between the trees
    assert np.allclose(path[0], (1, 1, 1)) and np.allclose(path[-1], goal)
    assert check_path(path, FreeSpace(), 0.2, LIMIT, BOX) == []
    assert flight_problems(path, 0.3, LIMIT) == []
    off = _with_trees(problem, [(1, 1, 1), (2, 1, 1)], [goal], bridges=False)
    assert off.connector.connect(off.sides[0], np.array([1]), off.sides[1]) is None


def test_junction_shorter_than_a_step_is_not_taken() -> None:
    # the trees' tips are 5 cm apart, in line: a straight join would leave a 5 cm
    # segment, a corner the turn check cannot see, so the connector refuses it
    problem = _problem(FreeSpace(), (1, 1, 1), (5, 1, 1))
    planner = _with_trees(problem, [(1, 1, 1), (2.0, 1, 1)], [(5, 1, 1), (2.05, 1.0, 1)], candidates=1)
    assert planner.connector.connect(planner.sides[0], np.array([1]), planner.sides[1]) is None


def test_connection_takes_the_cheapest_free_candidate() -> None:
    # the straight junction (2,1,1) -> (4,1,1) is blocked by a thin post; the trees
    # also hold a second, longer legal pair: the planner must return that one, not fail
    post = BoxWorld([((2.9, 0.9, 0.0), (3.1, 1.1, 3.0))])
    problem = _problem(post, (1, 1, 1), (5, 1, 1))
    planner = _with_trees(problem, [(1, 1, 1)], [(5, 1, 1)])
    fwd, bwd = planner.sides
    fwd.tree.add(np.array([2.0, 1.0, 1.0]), 0)
    fwd.tree.add(np.array([2.0, 2.0, 1.0]), 0)
    bwd.tree.add(np.array([4.0, 1.0, 1.0]), 0)
    bwd.tree.add(np.array([4.0, 2.0, 1.0]), 0)
    path = planner.connector.connect(fwd, np.array([1, 2]), bwd)
    assert path is not None
    assert check_path(path, post, 0.2, LIMIT, BOX) == []
    assert not post.segment_free(np.array([2.0, 1.0, 1.0]), np.array([4.0, 1.0, 1.0]), 0.2)


@pytest.mark.parametrize("limit, want", [(-1, 3), (2, 0)])
def test_never_returns_more_vertical_reversals_than_its_limit(limit: int, want: int) -> None:
    # two legal joins to the goal (a root: any direction): the cheaper one ends a
    # down-up-down chain and climbs again (3 reversals), the other is level (0)
    problem = _problem(FreeSpace(), (1.0, 1.0, 1.5), (5.0, 1.0, 1.5))
    planner = _with_trees(problem, [(1.0, 1.0, 1.5)], [(5.0, 1.0, 1.5)], max_reversals=limit)
    fwd, bwd = planner.sides
    for i, p in enumerate([(1.5, 1.0, 1.2), (2.0, 1.0, 1.6), (2.5, 1.0, 1.3)]):
        fwd.tree.add(np.array(p), i)
    fwd.tree.add(np.array([2.0, 1.5, 1.5]), 0)
    path = planner.connector.connect(fwd, np.array([3, 4]), bwd)
    assert path is not None
    assert vertical_reversals(path) == want

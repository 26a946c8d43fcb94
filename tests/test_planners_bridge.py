"""Bridge connections (layered-bridge) and sphere-checked tree edges (point_edges)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_planner.analysis.path import check_path
from gcs_planner.planning.base import Budget, PlanningProblem
from gcs_planner.planning.batch import BatchOptions, LayeredBatch
from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.planning.bridge import BridgeOptions, LayeredBridge
from gcs_planner.types import FreeSpace

LIMIT = np.radians(45.0)


def _problem(checker, start, goal) -> PlanningProblem:
    return PlanningProblem(start=np.array(start, float), goal=np.array(goal, float),
                           bounds_min=np.zeros(3), bounds_max=np.array([6.0, 6.0, 3.0]),
                           checker=checker, uav_radius=0.2)


def _planner_with_trees(fwd_chain, bwd_chain) -> LayeredBridge:
    """A bridge planner (corner vertices on) whose two trees are the given chains (root first)."""
    planner = LayeredBridge(options=BridgeOptions(corner=True))
    planner._setup(_problem(FreeSpace(), fwd_chain[0], bwd_chain[0]), np.random.default_rng(0))
    for side, chain in zip(planner.sides, (fwd_chain, bwd_chain)):
        for i, p in enumerate(chain[1:]):
            side.tree.add(np.array(p, float), i)
    return planner


def test_bridge_joins_trees_whose_straight_junction_turns_too_far() -> None:
    # start tree flies +x into (2, 1, 1); the goal tree leaves (4, 2, 1) toward +y
    planner = _planner_with_trees([(1, 1, 1), (2, 1, 1)], [(4, 4, 1), (4, 2, 1)])
    fwd, bwd = planner.sides
    straight = planner._junction_ok(fwd.tree, np.array([1]), bwd.tree, np.array([1]))
    assert not straight[0]  # the one straight edge is illegal (63 degrees at (4, 2, 1))
    planner._last_candidates = np.array([[1]])
    path = planner._bridge_batch(fwd, np.array([1]), bwd)
    assert path is not None and len(path) == 5  # one bridge vertex between the trees
    assert np.allclose(path[0], (1, 1, 1)) and np.allclose(path[-1], (4, 4, 1))
    assert check_path(path, FreeSpace(), 0.2, LIMIT, (np.zeros(3), np.full(3, 6.0))) == []
    plain = _planner_with_trees([(1, 1, 1), (2, 1, 1)], [(4, 4, 1), (4, 2, 1)])
    plain.options = BridgeOptions(corner=False)  # the three reach vertices all turn too far here
    plain._last_candidates = np.array([[1]])
    assert plain._bridge_batch(plain.sides[0], np.array([1]), plain.sides[1]) is None


def test_bridge_planner_solves_around_a_wall_within_the_limits() -> None:
    wall = BoxWorld([((2.8, 0.0, 0.0), (3.2, 4.5, 3.0))])
    problem = _problem(wall, (0.5, 0.5, 0.2), (5.5, 0.5, 2.0))
    result = LayeredBridge().solve(problem, Budget(time_s=60.0, iterations=40_000), 5)
    assert result.success
    assert check_path(result.path, wall, 0.2, LIMIT, (problem.bounds_min, problem.bounds_max)) == []


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6), st.floats(0.05, 0.5), st.floats(0.0, 1.0))
def test_capsule_lies_inside_the_two_inflated_end_spheres(raw, radius, frac) -> None:
    # the geometry behind point_edges: a capsule of radius r around an edge of length
    # L <= step is covered by spheres of radius sqrt(r^2 + (step / 2)^2) at its ends
    step = 0.3
    p = np.array(raw[:3])
    d = np.array(raw[3:])
    n = np.linalg.norm(d)
    q = p + (d / n * step * frac if n > 1e-9 else 0.0)
    inflated = np.hypot(radius, step / 2)
    rng = np.random.default_rng(len(raw))
    t = rng.random(64)[:, None]
    off = rng.normal(size=(64, 3))
    off *= (radius * rng.random(64) / np.maximum(np.linalg.norm(off, axis=1), 1e-12))[:, None]
    pts = p + t * (q - p) + off  # points of the capsule
    near = np.minimum(np.linalg.norm(pts - p, axis=1), np.linalg.norm(pts - q, axis=1))
    assert np.all(near <= inflated + 1e-12)


def test_point_edges_paths_keep_the_clearance() -> None:
    wall = BoxWorld([((2.8, 0.0, 0.0), (3.2, 4.5, 3.0))])
    problem = _problem(wall, (0.5, 0.5, 0.2), (5.5, 0.5, 2.0))
    planner = LayeredBatch("points", BatchOptions(point_edges=True))
    result = planner.solve(problem, Budget(time_s=60.0, iterations=40_000), 2)
    assert result.success
    assert check_path(result.path, wall, 0.2, LIMIT, (problem.bounds_min, problem.bounds_max)) == []

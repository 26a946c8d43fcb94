"""simplify(): the output is valid whenever the input is, and never worse."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.planning.heading import (
    flight_problems,
    path_length,
    vertical_reversals,
)
from gcs_planner.planning.simplify import prune_collinear, simplify
from gcs_planner.routing.check import check_path
from gcs_planner.types import FreeSpace

LIMIT = math.pi / 4
RADIUS = 0.2
BOUNDS = (np.array([-20.0, -20.0, -20.0]), np.array([20.0, 20.0, 20.0]))
WORLD = BoxWorld([((2.0, -1.0, -5.0), (3.0, 1.0, 5.0)), ((-3.0, 2.0, -1.0), (3.0, 3.0, 0.0))])


def _walk(turns: list[tuple[float, float]], steps: list[float]) -> np.ndarray:
    """A heading-limited random walk: each turn is at most 44 deg."""
    d = np.array([1.0, 0.0, 0.0])
    pts = [np.zeros(3)]
    for (angle, roll), length in zip(turns, steps):
        u = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        w = np.cross(d, u)
        side = math.cos(roll) * u + math.sin(roll) * w
        d = math.cos(angle) * d + math.sin(angle) * side
        d /= np.linalg.norm(d)
        pts.append(pts[-1] + length * d)
    return np.array(pts)


paths = st.integers(3, 25).flatmap(
    lambda n: st.tuples(
        st.lists(st.tuples(st.floats(0, math.radians(44)), st.floats(0, 2 * math.pi)), min_size=n, max_size=n),
        st.lists(st.floats(0.1, 1.5), min_size=n, max_size=n),
    )
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(paths, st.integers(0, 2**16), st.sampled_from(["free", "boxes"]))
def test_output_valid_whenever_input_is(walk, seed: int, world: str) -> None:
    checker = FreeSpace() if world == "free" else WORLD
    path = _walk(*walk)
    assume(check_path(path, checker, RADIUS, LIMIT, BOUNDS) == [])
    out = simplify(path, checker, RADIUS, LIMIT, seed)
    assert check_path(out, checker, RADIUS, LIMIT, BOUNDS) == []
    assert np.array_equal(out[0], path[0]) and np.array_equal(out[-1], path[-1])
    assert len(out) <= len(path)
    assert path_length(out) <= path_length(path) + 1e-9
    assert vertical_reversals(out) <= vertical_reversals(path)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(paths, st.integers(0, 2**16), st.sampled_from(["free", "boxes"]), st.sampled_from([0.1, 0.3, 0.6]))
def test_output_keeps_the_limit_as_flown_whenever_input_does(walk, seed: int, world: str, step: float) -> None:
    # the limit as flown: no segment under the step (a last one up to the tolerance),
    # turns measured with points closer than the step merged into one corner
    checker = FreeSpace() if world == "free" else WORLD
    path = _walk(*walk)
    assume(check_path(path, checker, RADIUS, LIMIT, BOUNDS) == [])
    assume(flight_problems(path, step, LIMIT, step) == [])
    out = simplify(path, checker, RADIUS, LIMIT, seed, step=step, goal_tolerance=step)
    assert flight_problems(out, step, LIMIT, step) == []
    assert check_path(out, checker, RADIUS, LIMIT, BOUNDS) == []
    assert np.array_equal(out[0], path[0]) and np.array_equal(out[-1], path[-1])


def test_partial_shortcut_leaving_a_sub_step_segment_is_refused() -> None:
    # a right-angle corner cut by two 44-deg vertices 5 cm apart: every vertex is under
    # the limit, but flown it is a 88-deg corner; with the step the simplifier may not
    # make one (with step 0, the old vertex rule, it may)
    path = np.array([[0, 0, 0], [5, 0, 0], [5.0354, 0.0354, 0], [5.0354, 5, 0]], float)
    assert flight_problems(path, 0.3, LIMIT) != []
    corner = np.array([[0, 0, 0], [4, 0, 0], [4.7, 0.7, 0], [4.7, 5, 0]], float)
    assert flight_problems(corner, 0.3, LIMIT) == []
    for seed in range(20):
        out = simplify(corner, FreeSpace(), RADIUS, LIMIT, seed, step=0.3, goal_tolerance=0.3)
        assert flight_problems(out, 0.3, LIMIT) == [], out


@settings(max_examples=20, deadline=None)
@given(paths, st.integers(0, 2**16))
def test_same_seed_same_output(walk, seed: int) -> None:
    path = _walk(*walk)
    a = simplify(path, WORLD, RADIUS, LIMIT, seed)
    b = simplify(path, WORLD, RADIUS, LIMIT, np.random.default_rng(seed))
    assert np.array_equal(a, b)


def test_straight_zigzag_free_path_collapses_to_one_segment() -> None:
    # small 30-deg zig-zags in free space: a single straight edge is legal and shortest
    zig = np.array([[i, 0.3 * (i % 2), 0.0] for i in range(12)], float)
    out = simplify(zig, FreeSpace(), RADIUS, LIMIT, 0)
    assert len(out) == 2
    assert np.array_equal(out, zig[[0, -1]])


def test_shortcut_that_would_add_a_vertical_reversal_is_refused() -> None:
    # the climb-then-descend hump is a single reversal: shortcuts may remove it, never add
    path = np.array([[0, 0, 0], [1, 0, 0.5], [2, 0, 1.0], [3, 0, 0.5], [4, 0, 0.0]], float)
    out = simplify(path, FreeSpace(), RADIUS, LIMIT, 0)
    assert vertical_reversals(out) <= vertical_reversals(path) == 1


def test_obstacle_keeps_a_detour() -> None:
    box = BoxWorld([((1.0, -1.0, -1.0), (2.0, 1.0, 1.0))])
    path = np.array([[0, 0, 0], [0.8, 1.5, 0], [2.2, 1.5, 0], [3, 0, 0]], float)
    assert check_path(path, box, 0.2, math.radians(70), None) == []
    out = simplify(path, box, 0.2, math.radians(70), 0)
    assert len(out) >= 3  # the straight line through the box is never taken
    assert check_path(out, box, 0.2, math.radians(70), None) == []


def test_prune_collinear_keeps_the_geometry() -> None:
    line = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2], [2, 3, 2]], float)
    assert np.array_equal(prune_collinear(line), line[[0, 2, 3]])


def test_short_last_approach_never_starts_with_a_sharp_turn() -> None:
    # the goal tolerance lets the last segment be shorter than the step; flown, its turn
    # is merged away, but a vertex turning 59 deg into it must still be refused (the
    # route re-check's rule; a route leg failed it before)
    from gcs_planner.planning.simplify import acceptable

    old = np.array([[0, 0, 0], [3, 0, 0], [6, 0, 0], [6, 2, 0]], float)
    cand = np.array([[0, 0, 0], [3, 0, 0], [6, 1.8, 0], [6, 2, 0]], float)
    assert flight_problems(cand, 0.3, LIMIT, 0.3) == []  # as flown it is legal
    assert not acceptable(cand, old, FreeSpace(), RADIUS, LIMIT, 0, 0.3, 0.3)

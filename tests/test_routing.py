"""Ordering, leg planning, stitching, re-check and route assembly on synthetic worlds."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from gcs_planner.config import PlannerParams
from gcs_planner.errors import PlanFailure, PlanningError
from gcs_planner.geo import GeoPoint, LocalFrame
from gcs_planner.planning.base import PlanResult, PlanStats, PlanStatus
from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.routing.bend import bent_path
from gcs_planner.routing.check import LimitSpec, max_turn_deg, recheck, samples_along
from gcs_planner.routing.corridor import fence_polygon, rally_points
from gcs_planner.routing.legs import ATTEMPTS, LegSpace, local_box, plan_leg, scaled_step
from gcs_planner.routing.ordering import (
    cost_matrix,
    nearest_neighbour,
    order_viewpoints,
    path_length,
    two_opt,
)
from gcs_planner.routing.route import Viewpoint
from gcs_planner.routing.stitch import (
    RouteRequest,
    TowerStops,
    build_stops,
    plan_route,
    transit_altitudes,
)
from gcs_planner.types import FreeSpace

# -- ordering ---------------------------------------------------------------------------


def test_two_opt_reaches_the_optimum_of_small_open_tours():
    rng = np.random.default_rng(3)
    for _ in range(20):
        pts = rng.uniform(0, 20, (6, 3))
        start = rng.uniform(0, 20, 3)
        best = min(path_length(start, pts, list(p)) for p in itertools.permutations(range(6)))
        got = order_viewpoints(start, pts)
        assert sorted(got) == list(range(6))
        nn = nearest_neighbour(cost_matrix(start, pts))
        assert path_length(start, pts, got) <= path_length(start, pts, nn) + 1e-9
        assert path_length(start, pts, got) <= best * 1.15  # 2-opt: near-optimal here


def test_two_opt_untangles_a_crossing():
    start = np.zeros(3)
    pts = np.array([[1, 0, 0], [2, 1, 0], [2, 0, 0], [3, 1, 0]], float)
    crossed = [0, 1, 2, 3]
    fixed = two_opt(cost_matrix(start, pts), crossed)
    assert path_length(start, pts, fixed) < path_length(start, pts, crossed) - 1e-6


def test_order_prefers_legs_that_can_be_flown_direct():
    # a, b equally far from the start; a wall between start and a: go to b first
    start = np.zeros(3)
    pts = np.array([[0, 10, 0], [10, 0, 0]], float)
    wall = BoxWorld([(np.array([-3.0, 4.0, -5.0]), np.array([3.0, 5.0, 5.0]))])
    free = lambda a, b: wall.segment_free(a, b, 0.3)  # noqa: E731
    assert order_viewpoints(start, pts) == [0, 1]
    assert order_viewpoints(start, pts, free) == [1, 0]


# -- legs -------------------------------------------------------------------------------


class DetourPlanner:
    """A stand-in planner: one detour vertex at mid-leg + ``offset``; records its problems."""

    name = "detour"

    def __init__(self, offset=(0.0, 0.0, 20.0), succeed: bool = True) -> None:
        self.offset, self.succeed, self.problems = np.asarray(offset, float), succeed, []

    def solve(self, problem, budget, rng):
        self.problems.append(problem)
        a, b = problem.start, problem.goal
        if not self.succeed:
            return PlanResult(PlanStatus.TIMEOUT, np.zeros((0, 3)), np.zeros((0, 3)),
                              np.zeros(0, int), PlanStats(iterations=budget.iterations), "detour")
        path = np.array([a, (a + b) / 2 + self.offset, b], float)
        return PlanResult(PlanStatus.EXACT_SOLUTION, path, path, np.arange(-1, 2), PlanStats(nodes=3), "detour")


def _space(checker, planner, lo=(-500, -500, 0), hi=(500, 500, 200)):
    return LegSpace(checker, 0.3, np.array(lo, float), np.array(hi, float), 2.0, planner,
                    PlannerParams(time_budget=1.0))


WALL = BoxWorld([(np.array([9.0, -20.0, 0.0]), np.array([11.0, 20.0, 20.0]))])


def test_free_leg_is_direct_and_needs_no_planner():
    planner = DetourPlanner()
    leg = plan_leg(np.array([0, 0, 30.0]), np.array([20, 0, 30.0]), 0, _space(WALL, planner), "L")
    assert leg.planner == "direct" and len(leg.path) == 2 and not planner.problems


def test_blocked_leg_is_planned_in_a_local_box_with_a_scaled_step():
    planner = DetourPlanner()
    a, b = np.array([0, 0, 5.0]), np.array([20, 0, 5.0])
    leg = plan_leg(a, b, 4, _space(WALL, planner), "L")
    assert leg.planner == "detour"
    np.testing.assert_allclose(leg.path[0], a)
    np.testing.assert_allclose(leg.path[-1], b)
    (prob,) = planner.problems
    assert np.all(prob.bounds_min <= np.minimum(a, b)) and np.all(prob.bounds_max >= np.maximum(a, b))
    assert np.all(prob.bounds_max - prob.bounds_min < 100.0)  # local, not the whole scene
    assert prob.params.step == pytest.approx(scaled_step(float(np.max(prob.bounds_max - prob.bounds_min))))


def test_a_leg_grazing_an_obstacle_is_bent_out_not_searched():
    """A hop between two photo points that clips a post by 0.2 m: bent out with one vertex
    (a 4 m bend in 20 m turns 2 atan(0.4) = 44 deg, within the 45 deg limit), no search."""
    planner = DetourPlanner()
    post = BoxWorld([(np.array([9.0, -3.0, 0.0]), np.array([11.0, 0.3, 20.0]))])  # x 9..11, y to 0.3
    a, b = np.array([0, 0, 5.0]), np.array([20, 0, 5.0])
    leg = plan_leg(a, b, 0, _space(post, planner), "L")
    assert leg.planner == "bent" and not planner.problems
    assert len(leg.path) == 3 and leg.path[1][1] >= 0.6 - 1e-9  # pushed away from the post (+y)
    assert max_turn_deg(leg.path) <= 45.0 + 1e-6
    assert all(post.segment_free(p, q, 0.3) for p, q in zip(leg.path[:-1], leg.path[1:]))
    assert float(np.linalg.norm(np.diff(leg.path, axis=0), axis=1).sum()) < 20.2


def test_a_bend_longer_than_the_heading_limit_allows_is_a_trapezoid():
    # 3 m out on a 12 m hop: one vertex would turn 2 atan(3 / 6) = 53 deg; two bends 3 m
    # from the ends turn 45 deg each
    path = bent_path(np.array([0, 0, 5.0]), np.array([12, 0, 5.0]),
                     BoxWorld([(np.array([5.5, -3.0, 0.0]), np.array([6.5, 2.4, 20.0]))]), 0.3,
                     math.radians(45.0), (np.array([-50, -50, 2.0]), np.array([50, 50, 50.0])))
    assert path is not None and len(path) == 4
    assert max_turn_deg(path) <= 45.0 + 1e-6
    np.testing.assert_allclose(path[1:3, 1], 3.0)  # the smallest offset that clears 2.4 + 0.3


def test_step_scales_with_extent_and_is_clamped():
    assert scaled_step(36.0) == pytest.approx(0.36)
    assert scaled_step(10.0) == 0.3
    assert scaled_step(400.0) == pytest.approx(4.0)
    assert scaled_step(5000.0) == 5.0


def test_local_box_is_clipped_to_the_scene():
    sp = _space(FreeSpace(), None, lo=(-5, -5, 0), hi=(30, 30, 40))
    lo, hi = local_box(np.array([0, 0, 5.0]), np.array([20, 0, 5.0]), 10.0, sp)
    np.testing.assert_allclose(lo, [-5, -5, 2.0])
    np.testing.assert_allclose(hi, [30, 10, 15])


def test_unsolvable_leg_raises_naming_the_leg_after_a_retry():
    planner = DetourPlanner(succeed=False)
    with pytest.raises(PlanningError, match=r"T2/head -> T2/base: planner 'detour' found no path") as exc:
        plan_leg(np.array([0, 0, 5.0]), np.array([20, 0, 5.0]), 0, _space(WALL, planner), "T2/head -> T2/base")
    assert exc.value.reason is PlanFailure.NO_PATH
    assert len(planner.problems) == ATTEMPTS
    for wider, narrower in zip(planner.problems[1:], planner.problems):  # each retry in a wider box
        assert np.all(wider.bounds_max >= narrower.bounds_max)


# -- re-check ---------------------------------------------------------------------------

LIMITS = LimitSpec(lambda x, y: 0.0, 2.0, 120.0, math.radians(45.0))


def test_samples_are_dense_and_keep_the_vertices():
    s = samples_along(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float))
    assert len(s) == 41
    assert np.max(np.linalg.norm(np.diff(s, axis=0), axis=1)) <= 0.05 + 1e-12


def test_recheck_reports_clearance_and_rejects_collisions_altitude_and_turns():
    ok = recheck(np.array([[0, -5, 25.0], [20, -5, 25.0]]), WALL, 0.3, LIMITS, "L1")
    assert ok.min_clearance == pytest.approx(5.0, abs=0.05)
    for path, label, words in [([[0, 0, 5.0], [20, 0, 5.0]], "L2", "L2: re-check failed: segment 0 -> 1 is not free"),
                               ([[0, 30, 5.0], [0, 30, 130.0]], "L3", "max_altitude_agl"),
                               ([[0, 30, 5.0], [0, 30, 1.0]], "L4", "ground_clearance"),
                               ([[0, 30, 5.0], [5, 30, 5.0], [5, 35, 5.0]], "L5",
                                "L5: re-check failed: waypoint 1 turns 90.00 deg")]:
        with pytest.raises(PlanningError, match=words) as exc:
            recheck(np.array(path), WALL, 0.3, LIMITS, label)
        assert exc.value.reason is PlanFailure.RECHECK_FAILED
    assert max_turn_deg(np.array([[0, 0, 0], [1, 0, 0], [2, 1, 0]], float)) == pytest.approx(45.0)


# -- corridor ---------------------------------------------------------------------------


def test_fence_contains_every_point_with_the_margin():
    pts = np.array([[0, 0], [100, 10], [200, -5], [50, 40]], float)
    poly = np.array(fence_polygon(pts, 30.0))
    area2 = np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
    assert area2 > 0  # counter-clockwise
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
    for p in pts:  # signed distance to every edge (inside: negative along outward normal)
        dist = -np.sum((p - poly) * normals, axis=1)
        assert dist.min() >= 30.0 - 1e-3


def test_rally_points_at_mid_span_offset_and_free():
    pts = rally_points([(0, 0), (100, 0), (200, 0)], [50.0, 60.0], 15.0, FreeSpace(), 0.3)
    assert pts == ((50.0, 15.0, 50.0), (150.0, 15.0, 60.0))
    blocked = BoxWorld([(np.array([40, 10, 40.0]), np.array([60, 20, 60.0]))])
    assert rally_points([(0, 0), (100, 0)], [50.0], 15.0, blocked, 0.3) == ()


# -- the whole route --------------------------------------------------------------------


def _vp(tid, name, pos):
    return Viewpoint(tid, name, "head", pos, (pos[0], pos[1] - 5, pos[2]), 180.0, 0.0, 5.0)


def _request(towers, tops=(None, None)):
    return RouteRequest(
        frame=LocalFrame(GeoPoint(30.0, 114.0, 50.0)), towers=towers, conductor_tops=tops,
        transit_clearance=10.0, tower_margin=5.0, uav_radius=0.3, cruise_speed=5.0,
        fence_margin=30.0, ground_alt_spread=0.0, limits=LIMITS,
    )


TOWERS = (
    TowerStops("T1", (50.0, 0.0), 30.0, (_vp("T1", "a", (50, 5, 20.0)), _vp("T1", "b", (70, 5, 20.0)))),
    TowerStops("T2", (250.0, 0.0), 30.0, (_vp("T2", "a", (250, 5, 20.0)),)),
)


def test_transit_above_conductors_and_towers():
    z = transit_altitudes(_request(TOWERS, (28.0, 40.0)))
    assert z == (38.0, 50.0)  # conductor top + 10 m clearance where it is higher
    assert transit_altitudes(_request(TOWERS))[0] == pytest.approx(30.0 + 5.0 + 0.3)  # tower top


def test_stops_climb_cross_and_descend_between_towers():
    req = _request(TOWERS, (None, 40.0))
    z = transit_altitudes(req)
    stops = build_stops(req, z)
    labels = [s.label for s in stops]
    assert labels[0] == "takeoff"
    i = labels.index("T2/a")
    assert labels[i - 2 : i] == ["climb to T2", "over T2/a"]
    assert stops[i - 2].position[2] == stops[i - 1].position[2] == 50.0
    # back along the line: span T1-T2 at its altitude, then down over T1, then home
    back = [(s.label, s.position) for s in stops[i + 1 :]]
    assert back == [
        ("climb to return", (250.0, 5.0, 50.0)),
        ("return over T1", (50.0, 0.0, 50.0)),
        ("return over T1", (50.0, 0.0, 35.3)),
        ("return", (0.0, 0.0, 35.3)),
    ]


def test_a_tower_with_nothing_to_inspect_is_crossed_at_the_higher_span_altitude():
    empty = TowerStops("T2", (150.0, 0.0), 30.0, ())
    towers = (TOWERS[0], empty, TowerStops("T3", (250.0, 0.0), 30.0, (_vp("T3", "a", (250, 5, 20.0)),)))
    req = _request(towers, (None, 60.0, 40.0))
    stops = build_stops(req, transit_altitudes(req))
    assert not any(s.label.startswith("T2/") for s in stops)
    climb = next(s for s in stops if s.label == "climb to T3")
    assert climb.position[2] == 70.0  # span T1-T2 (60 + 10), not only T2-T3 (40 + 10)


def test_the_order_is_told_the_altitude_it_climbs_to_after_each_tower():
    """T1's order prices the climb to the next crossing (span T1-T2 at 60 + 10 m: T2 has
    nothing to inspect), T3's the climb to the return over span T2-T3 (40 + 10); a tour
    ending in the low return over home climbs to none."""
    seen: list = []

    def order(entry, vps, path_of, exit, climb_z=None):
        seen.append(climb_z)
        return list(range(len(vps)))

    empty = TowerStops("T2", (150.0, 0.0), 30.0, ())
    towers = (TOWERS[0], empty, TowerStops("T3", (250.0, 0.0), 30.0, (_vp("T3", "a", (250, 5, 20.0)),)))
    req = replace(_request(towers, (None, 60.0, 40.0)), order=order)
    build_stops(req, transit_altitudes(req))
    assert seen == [70.0, 50.0]
    seen.clear()
    req = replace(_request(TOWERS[:1], (None,)), order=order)
    build_stops(req, transit_altitudes(req))
    assert seen == [None]


def test_return_stops_at_the_tower_nearest_home():
    # a batch slice: T1 is an obstacle-only neighbour, home is beside T2
    towers = (TowerStops("T1", (-350.0, 0.0), 30.0, ()), TowerStops("T2", (0.0, 0.0), 30.0, ()),
              TowerStops("T3", (400.0, 0.0), 30.0, (_vp("T3", "a", (400, 5, 20.0)),)))
    req = replace(_request(towers, (None, None, None)), home=(0.0, 40.0, 0.0))
    stops = build_stops(req, transit_altitudes(req))
    assert {s.label for s in stops if s.label.startswith("return over")} == {"return over T2"}
    assert not any("T1" in s.label for s in stops)


def test_route_is_stitched_rechecked_and_fenced():
    # a post between T1/a and T1/b; the leg is bent past it sideways within the 45 deg limit
    obstacle = BoxWorld([(np.array([59.0, 4.0, 0.0]), np.array([61.0, 6.0, 30.0]))])
    space = _space(obstacle, DetourPlanner((0.0, 4.0, 0.0)))
    plan = plan_route(_request(TOWERS), space, seed=0)
    route = plan.route
    assert [v.label for v in route.viewpoints] == ["T1/a", "T1/b", "T2/a"]
    assert [leg.planner for leg in route.legs].count("bent") == 1
    assert not space.planner.problems  # no search was needed
    assert all(c.min_clearance > 0.3 for c in plan.checks)
    # stitched: consecutive legs share exactly one joint, no duplicate vertices
    pts = np.array([w.position for w in route.waypoints])
    assert np.all(np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-6)
    assert len(route.waypoints) == 1 + sum(len(leg.path) - 1 for leg in route.legs)
    for leg in route.legs:
        for p, q in zip(leg.path[:-1], leg.path[1:]):
            assert obstacle.segment_free(np.array(p), np.array(q), 0.3)
    assert route.takeoff_alt == pytest.approx(35.3)
    assert route.fence_max_alt >= pts[:, 2].max()
    poly = np.array(route.fence)
    assert poly[:, 0].min() <= -30 + 1e-6 and poly[:, 0].max() >= 280 - 1e-3


def test_start_inside_an_obstacle_is_a_planning_error():
    block = BoxWorld([(np.array([-5.0, -5.0, 0.0]), np.array([5.0, 5.0, 10.0]))])  # below 35 m
    with pytest.raises(PlanningError, match=r"takeoff: start at home \(0.0, 0.0\) is inside an obstacle") as exc:
        plan_route(_request(TOWERS), _space(block, DetourPlanner()), seed=0)
    assert exc.value.reason is PlanFailure.START_BLOCKED


def test_transit_above_the_altitude_limit_names_the_tower():
    req = _request(TOWERS, (None, 200.0))
    with pytest.raises(PlanningError, match=r"T2: transit altitude 210\.0 m AGL above the limit") as exc:
        plan_route(req, _space(FreeSpace(), DetourPlanner()), seed=0)
    assert exc.value.reason is PlanFailure.TRANSIT_TOO_HIGH


def test_limited_checker_keeps_planners_inside_the_altitude_band():
    from gcs_planner.routing.altitude_band import LimitedChecker

    hill = LimitedChecker(FreeSpace(), lambda x, y: max(0.0, 15.0 - 0.75 * abs(x - 20.0)), 2.0, 120.0)
    assert hill.point_free(np.array([0.0, 0.0, 3.0]), 0.3)
    assert not hill.point_free(np.array([20.0, 0.0, 16.0]), 0.3)  # 1 m above the hill top
    assert not hill.point_free(np.array([0.0, 0.0, 125.0]), 0.3)
    # both ends high enough, the middle of the segment cuts into the hill
    a, b = np.array([0.0, 0.0, 10.0]), np.array([40.0, 0.0, 10.0])
    assert not hill.segment_free(a, b, 0.3)
    c = np.array([5.0, 0.0, 10.0])
    assert hill.segment_free(a, c, 0.3)
    np.testing.assert_array_equal(hill.segments_free(np.array([a, a]), np.array([b, c]), 0.3), [False, True])

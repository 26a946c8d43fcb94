"""Photos on the move: the capture plan, its ArduPilot items, its flight time, the time order."""

from __future__ import annotations

import itertools
from dataclasses import replace
import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.geo import GeoPoint, LocalFrame
from gcs_planner.mission import build_mission
from gcs_planner.mission.capture import (
    BRAKE_M,
    MOVE_STOP_HOLD_S,
    SPEED_MARGIN,
    TRANSIT_DN,
    CaptureMode,
    TimeCosts,
    leg_speed_item,
    order_by_time,
    plan_capture,
    stop_plan,
    time_costs,
)
from gcs_planner.mission.flight_time import WpNavParams, estimate, estimate_items
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.scurve import leg
from gcs_planner.routing.route import Leg, Route, RouteWaypoint, Viewpoint
from gcs_planner.sim.autopilot import SimCopter, FlightMode, SimConfig
from gcs_planner.sim.wind import WindParams

HOME = GeoPoint(28.2, 112.9, 86.0)
FRAME = LocalFrame(HOME)
C = mavlink


def _vp(k: int, pos: tuple[float, float, float], look: tuple[float, float, float]) -> Viewpoint:
    dx, dy = look[0] - pos[0], look[1] - pos[1]
    heading = math.degrees(math.atan2(dx, dy)) % 360.0
    pitch = math.degrees(math.atan2(look[2] - pos[2], math.hypot(dx, dy)))
    return Viewpoint("T1", f"p{k}", "insulator", pos, look, heading, pitch, 5.0, 2.0)


def line_route(points: list[tuple[float, float, float]], cruise: float = 5.0) -> Route:
    """Viewpoints at ``points`` looking at a point 5 m north of each, one direct leg apiece."""
    vps = [_vp(k, p, (p[0], p[1] + 5.0, p[2])) for k, p in enumerate(points)]
    wps = tuple(RouteWaypoint(v.position, k, v) for k, v in enumerate(vps))
    legs = tuple(Leg(i, f"s{i}", f"s{i + 1}", (a.position, b.position), 1.0, "direct", 0.0, 3.0)
                 for i, (a, b) in enumerate(zip(wps, wps[1:])))
    return Route(FRAME, wps, legs, takeoff_alt=20.0, cruise_speed=cruise, fence=(), fence_max_alt=60.0,
                 rally=(), ground_alt_spread=0.0)


def constant(speed: float):  # noqa: ANN201
    return lambda vp, yaw_rate: speed


def test_speed_item_bounds_the_speed_along_the_leg_by_its_dominant_axis() -> None:
    # WPNav's limit along a leg: min(xy / h, up / z); h, z the unit leg's shares
    assert leg_speed_item((3.0, 4.0, 0.0), 1.0) == (1, 1.0)
    assert leg_speed_item((0.0, 0.0, -2.0), 1.2) == (3, 1.2)
    kind, value = leg_speed_item((3.0, 0.0, 4.0), 1.0)  # h 0.6, z 0.8: the climb limit binds
    assert (kind, value) == (2, pytest.approx(0.8))
    kind, value = leg_speed_item((4.0, 0.0, -3.0), 1.0)  # h 0.8: the ground speed binds
    assert (kind, value) == (1, pytest.approx(0.8))


def test_move_items_pass_through_shoot_first_then_aim_and_slow_for_the_next() -> None:
    route = line_route([(0.0, 0.0, 20.0), (2.0, 0.0, 20.0), (4.0, 0.0, 20.0), (6.0, 0.0, 20.0)])
    plan = plan_capture(route, "move", constant(1.2))
    # the first, entered from where the heading is not known, stops (a half turn in no time)
    assert [s.stop for s in plan.shots] == [True, False, False, False]
    assert plan.shots[0].reason.startswith("first after a transit")
    m = build_mission(route, capture=plan)
    navs = [i for i in m.items if i.command == C.MAV_CMD_NAV_WAYPOINT and i.seq > 0]
    assert [n.param1 for n in navs] == [MOVE_STOP_HOLD_S] + [0.0] * 3  # pass-through: no hold
    for p in m.photo_points[1:]:
        after = m.items[p.photo_seq]
        assert p.photo_seq == p.nav_seq + 1  # the first DO item after the waypoint
        assert (after.command, after.param1, after.param2, after.param3) == (C.MAV_CMD_IMAGE_START_CAPTURE, 0, 0, 1)
    # after the first photo: the next target's ROI, then the leg's ground speed (no mount item)
    k = m.photo_points[0].photo_seq
    assert [i.command for i in m.items[k + 1:k + 3]] == [C.MAV_CMD_DO_SET_ROI_LOCATION, C.MAV_CMD_DO_CHANGE_SPEED]
    assert m.items[k + 2].param2 == pytest.approx(round(1.2 * SPEED_MARGIN, 2))
    assert C.MAV_CMD_DO_MOUNT_CONTROL not in {i.command for i in m.items[k:]}
    # the last photo is followed by the cruise speed again and the ROI's end (a transit follows)
    tail = [i.command for i in m.items[m.photo_points[-1].photo_seq + 1:]]
    assert tail == [C.MAV_CMD_DO_CHANGE_SPEED, C.MAV_CMD_DO_SET_ROI_NONE, C.MAV_CMD_NAV_RETURN_TO_LAUNCH]


def test_a_reversal_a_slow_bound_or_a_large_yaw_slew_stops() -> None:
    route = line_route([(0.0, 0.0, 20.0), (6.0, 0.0, 20.0), (1.0, 0.0, 20.0)])  # turns back at p1
    plan = plan_capture(route, "move", constant(1.2))
    assert [s.stop for s in plan.shots] == [True, True, False]  # p0: first after a transit
    assert "turns back" in plan.shots[1].reason
    slow = plan_capture(route, "move", constant(0.1))
    assert all(s.stop and "blur bound" in s.reason for s in slow.shots)
    # two points 1 m apart facing opposite ways: 180 deg in a ~1.7 s leg
    a = _vp(0, (0.0, 0.0, 20.0), (0.0, 5.0, 20.0))
    b = _vp(1, (1.0, 0.0, 20.0), (1.0, -5.0, 20.0))
    r = line_route([(0.0, 0.0, 20.0), (1.0, 0.0, 20.0)])
    r = Route(FRAME, (RouteWaypoint(a.position, 0, a), RouteWaypoint(b.position, 1, b)), r.legs, 20.0, 5.0,
              (), 60.0, (), 0.0)
    shots = plan_capture(r, "move", constant(1.2)).shots
    assert shots[1].stop and shots[1].reason.startswith("yaw slew")
    # a stop keeps the stop mode's items: mount, ROI, waypoint with its hold, the camera
    m = build_mission(r, capture=plan_capture(r, "move", constant(1.2)))
    p = m.photo_points[1]
    assert m.items[p.nav_seq].param1 == 2.0
    assert [i.command for i in m.items[p.nav_seq - 2:p.nav_seq]] == [C.MAV_CMD_DO_MOUNT_CONTROL,
                                                                    C.MAV_CMD_DO_SET_ROI_LOCATION]


def test_stop_plan_writes_the_stop_mode_mission_unchanged() -> None:
    route = line_route([(0.0, 0.0, 20.0), (2.0, 0.0, 20.0), (4.0, 0.0, 20.0)])
    assert build_mission(route, capture=stop_plan(route)).items == build_mission(route).items
    assert plan_capture(route, "stop").mode is CaptureMode.STOP


def test_a_long_leg_is_flown_fast_to_a_brake_point() -> None:
    route = line_route([(0.0, 0.0, 20.0), (20.0, 0.0, 20.0)])
    plan = plan_capture(route, "move", constant(1.2))
    assert plan.shots[1].brake_m == BRAKE_M
    m = build_mission(route, capture=plan)
    navs = [i for i in m.items if i.command == C.MAV_CMD_NAV_WAYPOINT and i.seq > 0]
    assert len(navs) == 3
    e, n, _ = FRAME.to_enu(navs[1].lat, navs[1].lon, HOME.alt)
    assert (e, n) == (pytest.approx(20.0 - BRAKE_M, abs=0.01), pytest.approx(0.0, abs=0.01))
    speeds = [i.param2 for i in m.items if i.command == C.MAV_CMD_DO_CHANGE_SPEED and i.param1 in (0, 1)]
    assert speeds[:2] == [5.0, round(1.2 * SPEED_MARGIN, 2)]  # cruise, then slow after the brake point


def _wp(e: float, n: float, up: float, hold: float = 0.0) -> MissionItem:
    g = FRAME.to_geodetic((e, n, 0.0))
    return MissionItem(0, 6, 16, param1=hold, x=round(g.lat * 1e7), y=round(g.lon * 1e7), z=up)


def test_time_model_of_a_straight_pass_through_chain_by_hand() -> None:
    # n collinear 10 m legs at 1 m/s, passed through, stopped at the last: each leg alone
    # is L / v + T (T: one ramp), and each pass overlaps the ramps either side, so the
    # chain is n L / v + T, plus 0.25 s per pass and the 0.5 s settling at the stop
    n, length, v = 4, 10.0, 1.0
    items = [MissionItem(0, 0, 16, x=round(HOME.lat * 1e7), y=round(HOME.lon * 1e7), z=HOME.alt),
             MissionItem(0, 2, 178, param1=1.0, param2=v, param3=-1.0), _wp(0.0, 0.0, 20.0, hold=1.0)]
    items += [_wp(length * (k + 1), 0.0, 20.0, hold=0.0 if k + 1 < n else 1.0) for k in range(n)]
    items = [MissionItem(**{**i.__dict__, "seq": k}) for k, i in enumerate(items)]
    p = WpNavParams()
    est = estimate_items(items, HOME, p)
    chain = sum(i.seconds for i in est.items[3:])
    ramp = leg(length, v, p.accel, p.jerk, p.input_tc).ramp.duration
    assert chain == pytest.approx(n * length / v + ramp + (n - 1) * p.transit_extra_s + p.stop_extra_s + 1.0,
                                  abs=0.02)  # the positions are 1e-7 deg integers: legs within 1 cm of 10 m


def test_time_order_is_the_brute_force_optimum_of_its_cost_on_a_small_case() -> None:
    pts = [(0.0, 0.0, 30.0), (3.0, 0.0, 10.0), (0.0, 0.0, 10.0), (3.0, 0.0, 30.0), (0.0, 3.0, 20.0)]
    vps = [_vp(k, p, (p[0], p[1] + 5.0, p[2])) for k, p in enumerate(pts)]
    costs = time_costs(np.array([0.0, -5.0, 40.0]), vps, None, "move", 5.0, constant(1.2))
    best = min(costs.sequence_s(list(o)) for o in itertools.permutations(range(len(vps))))
    assert costs.sequence_s(order_by_time(costs)) == pytest.approx(best, rel=1e-9)


def _one_by_one(costs: TimeCosts, order: list[int], max_rounds: int = 8) -> list[int]:
    """The first-improvement 2-opt / or-opt search priced one candidate at a time (the
    search order_by_time screened in batches must give the same order)."""
    n, best = len(order), costs.sequence_s(order)
    for _ in range(max_rounds):
        improved = False
        for i in range(n - 1):
            for j in range(i + 1, n):
                cand = order[:i] + order[i:j + 1][::-1] + order[j + 1:]
                c = costs.sequence_s(cand)
                if c < best - 1e-6:
                    order, best, improved = cand, c, True
        for i in range(n):
            for j in range(n):
                if i == j:
                    continue
                cand = order[:i] + order[i + 1:]
                cand.insert(j, order[i])
                c = costs.sequence_s(cand)
                if c < best - 1e-6:
                    order, best, improved = cand, c, True
        if not improved:
            break
    return order


@pytest.mark.parametrize("seed", range(12))
def test_the_batched_time_order_search_equals_the_one_by_one_search(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 26))
    pts = rng.uniform(-20.0, 20.0, (n + 1, 3))
    leg_s = np.linalg.norm(pts[:, None] - pts[None], axis=2) / 3.0 + rng.uniform(0.0, 4.0, (n + 1, n + 1))
    costs = TimeCosts(leg_s, rng.uniform(0.0, 2.0, (n + 1, n + 1)), rng.uniform(0.0, 3.0, n + 1),
                      rng.random((n + 1, n + 1)) < 0.3, pts, bool(seed % 3),
                      rng.uniform(0.0, 30.0, n + 1) if seed % 2 else None)
    start = [int(k) for k in rng.permutation(n)]
    assert order_by_time(costs, starts=[start]) == min(
        (_one_by_one(costs, o) for o in [order_by_time(costs, max_rounds=0), start]),
        key=lambda o: (costs.sequence_s(o), o))


def test_time_order_makes_one_descent_down_two_columns() -> None:
    # two columns of photo points 3 m apart, 4 levels; entered from above: descending
    # costs 1 / 1.5 s per metre, so the time order sweeps down once, without reversals
    pts = [(x, 0.0, z) for z in (30.0, 24.0, 18.0, 12.0) for x in (0.0, 3.0)]
    vps = [_vp(k, p, (p[0], 5.0, p[2])) for k, p in enumerate(pts)]
    costs = time_costs(np.array([1.5, 0.0, 36.0]), vps, None, "move", 5.0, constant(1.2))
    z = [pts[i][2] for i in order_by_time(costs)]
    assert z == sorted(z, reverse=True)


def test_the_way_in_is_level_then_down_and_the_climb_out_is_priced() -> None:
    """The route enters a tower level at the transit altitude to over its first photo point,
    then straight down: after a 400 m crossing, a point 30 m lower costs the 30 m descent
    at the transit descent speed (priced as one slanted leg it cost 0.1 s more and sorties
    entered their towers at the bottom). ``climb_z`` prices the climb over the last point to the next crossing."""
    start = np.array([400.0, 0.0, 40.0])
    pts = [(0.0, 0.0, 35.0), (0.0, 0.0, 5.0)]
    vps = [_vp(k, p, (p[0], p[1] + 5.0, p[2])) for k, p in enumerate(pts)]
    costs = time_costs(start, vps, None, "move", 5.0, constant(10.0))
    level = leg(400.0, 5.0, 2.5, 1.0, 0.15).duration
    for k, drop in ((1, 5.0), (2, 35.0)):  # by hand: 2.5 m/s down, WPNav's 1 m/s^2 vertical
        assert costs.leg[0, k] == pytest.approx(level + leg(drop, TRANSIT_DN, 1.0, 1.0, 0.15).duration, rel=1e-6)
    assert costs.leg[0, 2] - costs.leg[0, 1] > 30.0 / TRANSIT_DN - 2.0
    assert costs.exit is None
    out = time_costs(start, vps, None, "move", 5.0, constant(10.0), climb_z=40.0)
    assert out.exit[1] == pytest.approx(leg(5.0, 2.5, 1.0, 1.0, 0.15).duration, rel=1e-6)
    assert out.exit[2] == pytest.approx(leg(35.0, 2.5, 1.0, 1.0, 0.15).duration, rel=1e-6)
    # ending low costs its climb: the order entering at the top and ending there is now cheaper
    assert out.sequence_s([1, 0]) - costs.sequence_s([1, 0]) == pytest.approx(out.exit[1], rel=1e-9)


def test_transit_descents_at_the_transit_speed_and_down_over_home_before_the_rtl() -> None:
    """Move missions descend at TRANSIT_DN on the way in and before the RTL (a route that
    returns over home above RTL_ALT goes down the take-off's column to 15 m first); the
    stop mission is unchanged."""
    from gcs_planner.routing.stitch import RETURN_ALT

    pts = [(0.0, 10.0, 20.0), (3.0, 10.0, 20.0), (6.0, 10.0, 17.0)]
    route = line_route(pts)
    back = RouteWaypoint((0.0, 0.0, 40.0), len(pts), None)  # the return over home, high
    route = replace(route, waypoints=route.waypoints + (back,))
    m = build_mission(route, capture=plan_capture(route, "move", constant(1.2)))
    cmds = [(i.command, i.param1, i.param2) for i in m.items]
    first_photo = m.photo_points[0].nav_seq
    assert (C.MAV_CMD_DO_CHANGE_SPEED, 3.0, TRANSIT_DN) in cmds[:first_photo]
    navs = [i for i in m.items if i.command == C.MAV_CMD_NAV_WAYPOINT and i.seq > 0]
    assert navs[-1].z == pytest.approx(RETURN_ALT, abs=0.01) and navs[-2].z == pytest.approx(40.0, abs=0.01)
    assert m.items[-1].command == C.MAV_CMD_NAV_RETURN_TO_LAUNCH
    # the time model reads it: the 25 m down over home at 2.5 m/s, where the RTL descends at 1.5
    p = WpNavParams()
    down = estimate(m).item(navs[-1].seq).seconds  # less the overlap with the corner above it
    fast, slow = (leg(25.0, v, p.accel_z, p.jerk, p.input_tc) for v in (TRANSIT_DN, p.speed_dn))
    assert fast.duration - fast.ramp.duration <= down <= fast.duration + p.stop_extra_s < slow.duration - 4.0
    stop = build_mission(route, capture=stop_plan(route))
    assert not any(i.command == C.MAV_CMD_DO_CHANGE_SPEED and i.param1 == 3 for i in stop.items)


def test_builtin_vehicle_flies_the_move_items_and_shoots_at_the_points() -> None:
    pts = [(0.0, 10.0, 20.0), (3.0, 10.0, 20.0), (6.0, 10.0, 21.0), (9.0, 10.0, 21.0), (12.0, 12.0, 21.0)]
    route = line_route(pts)
    plan = plan_capture(route, "move", constant(1.3))
    m = build_mission(route, capture=plan)
    ap = SimCopter(HOME, SimConfig(ekf_ready_after_s=1.0, wind=WindParams()), 0)
    ap.set_mission(list(m.items), has_home_item=True)
    ap.advance(1.1)
    assert ap.set_mode(FlightMode.GUIDED) == (True, "")
    assert ap.arm() == (True, "")
    assert ap.start_mission() == (True, "")
    start = ap.time_s
    while ap.armed and ap.time_s - start < 300.0:
        ap.advance(0.1)
        ap.drain_events()
    assert not ap.armed
    photos = ap.photos
    assert len(photos) == len(pts)
    for photo, p in zip(photos, pts):
        e, n, u = FRAME.to_enu(photo.position.lat, photo.position.lon, photo.position.alt)
        assert math.dist((e, n, u), p) < 1.0, (photo, p)
    flown = ap.time_s - start
    assert flown < estimate(build_mission(route)).total_s  # faster than stopping at each

"""From per-tower viewpoints to a stitched, re-checked inspection :class:`Route`.

Order of flight: take-off climbs vertically over home to the first transit altitude;
towers are flown in line order; at each tower the viewpoints are visited in the order
of :func:`gcs_planner.routing.ordering.order_viewpoints` from where the vehicle arrives; between
towers the vehicle climbs over its last viewpoint to the transit altitude, crosses at
that altitude, and descends over the next tower's first viewpoint; after the last
tower it climbs and flies back over home at the transit altitude, where the mission's
return (RTL/land) takes over. When the last tower is the one nearest home (a single
tower, or a sortie ending beside its take-off point: no span to cross back), it flies
from its last viewpoint straight to home at that viewpoint's height, or at
:data:`RETURN_ALT` if that is higher (ArduCopter's RTL climbs to RTL_ALT, 15 m by
default, before it lands), and the viewpoint order prices that return
(``exit``): a tower's inspection ends low near home instead of climbing back to
the transit altitude and descending from it.

Transit altitude of a span: the highest conductor point of the span plus
``site.inspection.transit_clearance``, and at least the taller tower's top plus the
tower margin and the UAV radius.

Each consecutive pair of stops is a leg (:mod:`gcs_planner.routing.legs`). Legs are stitched
by dropping the duplicate joint vertex; the heading limit applies within a leg only:
at a stop the vehicle stops (it holds at viewpoints and reaches every waypoint), so a
sharp turn there is free. Every leg is re-checked (:func:`recheck`) before the Route is
returned; a failure raises :class:`~gcs_planner.errors.PlanningError` naming the leg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Iterator, Sequence

import numpy as np

from gcs_planner.errors import PlanFailure, PlanningError
from gcs_planner.geo import LocalFrame
from gcs_planner.routing.check import LegCheck, LimitSpec, recheck
from gcs_planner.routing.corridor import fence_polygon, rally_points
from gcs_planner.routing.legs import LegSpace, PlannedLeg, plan_leg
from gcs_planner.routing.bend import leg_paths
from gcs_planner.routing.ordering import FreeTest, LegPath, OrderFn, leg_path_of, order_viewpoints
from gcs_planner.routing.route import Leg, Route, RouteWaypoint, Viewpoint
from gcs_planner.types import CollisionChecker

FENCE_HEADROOM = 10.0  #: m, fence ceiling above the route's highest point
LIFTOFF_SEARCH = 10.0  #: m above the ground: the take-off column starts below this
LIFTOFF_STEP = 0.5  #: m
RETURN_ALT = 15.0  #: m above home: the lowest return point (ArduCopter's RTL_ALT default)


@dataclass(frozen=True)
class TowerStops:
    """What the router needs of one tower."""

    tower_id: str
    xy: tuple[float, float]  #: ENU of the base centre
    top_z: float  #: ENU z of the tower's top
    viewpoints: tuple[Viewpoint, ...]


@dataclass(frozen=True)
class RouteRequest:
    """The towers in flight order and the altitudes to cross between them."""

    frame: LocalFrame
    towers: tuple[TowerStops, ...]
    #: ENU z of the highest wire point on the way to tower i (i = 0: around the first
    #: tower); None where there are none.
    conductor_tops: tuple[float | None, ...]
    transit_clearance: float
    tower_margin: float  #: m, clearance to steel incl. positioning uncertainty
    uav_radius: float
    cruise_speed: float
    fence_margin: float
    ground_alt_spread: float
    limits: LimitSpec
    home: tuple[float, float, float] = (0.0, 0.0, 0.0)
    dropped: tuple[str, ...] = ()
    #: each tower's viewpoint order (None: by metres); the planner's is by flight seconds
    order: OrderFn | None = None
    #: return low over home after the tower nearest it (see the module docstring)
    low_return: bool = True


@dataclass(frozen=True)
class Stop:
    """A place the vehicle must reach: a viewpoint or a transit corner."""

    label: str
    position: tuple[float, float, float]
    viewpoint: Viewpoint | None = None


@dataclass(frozen=True)
class RoutePlan:
    """The route and the planning detail behind each leg."""

    route: Route
    planned: tuple[PlannedLeg, ...]
    checks: tuple[LegCheck, ...]
    transit_z: tuple[float, ...] = field(default=())


def transit_altitudes(req: RouteRequest) -> tuple[float, ...]:
    """ENU z of each crossing: from home to tower 0, from tower i - 1 to tower i."""
    tops = [t.top_z for t in req.towers]
    out = []
    for i in range(len(tops)):
        near = [tops[j] for j in (i - 1, i) if 0 <= j < len(tops)]
        z = max(near) + req.tower_margin + req.uav_radius
        cond = req.conductor_tops[i] if i < len(req.conductor_tops) else None
        if cond is not None:
            z = max(z, cond + req.transit_clearance)
        out.append(round(float(z), 3))
    return tuple(out)


def build_stops(
    req: RouteRequest, transit_z: Sequence[float], free: FreeTest | None = None,
    path_of: LegPath | None = None,
) -> list[Stop]:
    """Every stop of the flight, from the take-off point to the return point.

    ``path_of(a, b)`` (the path a leg is flown along without a search, None when it needs
    one; without it, ``free(a, b)``: the straight segment when free) makes the viewpoint
    order prefer legs that need no search and price each by its path.
    """
    if path_of is None and free is not None:
        path_of = leg_path_of(free)
    hx, hy, _ = req.home
    stops = [Stop("takeoff", (hx, hy, transit_z[0]))]
    done = -1  # last tower flown; skipped towers' spans are crossed in one go
    flown = [k for k, t in enumerate(req.towers) if t.viewpoints]
    for k, tower in enumerate(req.towers):
        if not tower.viewpoints:
            continue
        z = max(transit_z[done + 1 : k + 1])
        done = k
        prev = stops[-1].position
        pts = np.array([v.position for v in tower.viewpoints])
        entry = np.array([prev[0], prev[1], z])
        exit = _low_return(req) if k == _last_flown(req) else None
        order = (req.order(entry, tower.viewpoints, path_of, exit, climb_z=_climb_out_z(req, transit_z, flown, k))
                 if req.order is not None else order_viewpoints(entry, pts, path_of=path_of, exit=exit))
        first = tower.viewpoints[order[0]]
        _add(stops, Stop(f"climb to {tower.tower_id}", (prev[0], prev[1], z)))
        _add(stops, Stop(f"over {first.label}", (first.position[0], first.position[1], z)))
        for i in order:
            vp = tower.viewpoints[i]
            _add(stops, Stop(vp.label, vp.position, vp))
    _add_return(stops, req, transit_z)
    return stops


def _add_return(stops: list[Stop], req: RouteRequest, transit_z: Sequence[float]) -> None:
    """Back along the line to the tower nearest home, over tower k at the altitude of
    span k..k+1, then home. (Towers beyond it, e.g. the obstacle-only neighbours of a
    batch slice, are not flown over.)"""
    last_k = _last_flown(req)
    home_k = _nearest_home(req)
    last = stops[-1].position
    low = _low_return(req)
    if low is not None:
        _add(stops, Stop("return", (low[0], low[1], max(last[2], low[2]))))
        return
    _add(stops, Stop("climb to return", (last[0], last[1], transit_z[last_k])))
    for k in range(last_k, home_k, -1):  # cross span k-1..k at its altitude transit_z[k]
        x, y = req.towers[k - 1].xy
        _add(stops, Stop(f"return over {req.towers[k - 1].tower_id}", (x, y, transit_z[k])))
        _add(stops, Stop(f"return over {req.towers[k - 1].tower_id}", (x, y, transit_z[k - 1])))
    _add(stops, Stop("return", (req.home[0], req.home[1], transit_z[0])))


def _climb_out_z(req: RouteRequest, transit_z: Sequence[float], flown: Sequence[int], k: int) -> float | None:
    """The transit altitude the vehicle climbs to over tower ``k``'s last viewpoint: the
    next crossing's (to the next tower flown, or back towards home), None when the tour
    ends in the low return over home."""
    later = [j for j in flown if j > k]
    if later:
        return float(max(transit_z[k + 1 : later[0] + 1]))
    if _low_return(req) is not None:
        return None
    return float(transit_z[k])


def _last_flown(req: RouteRequest) -> int:
    visited = [k for k, t in enumerate(req.towers) if t.viewpoints]
    return visited[-1] if visited else 0


def _nearest_home(req: RouteRequest) -> int:
    xy = np.array([t.xy for t in req.towers], dtype=float).reshape(-1, 2)
    return int(np.argmin(np.linalg.norm(xy - np.asarray(req.home[:2]), axis=1))) if len(xy) else 0


def _low_return(req: RouteRequest) -> tuple[float, float, float] | None:
    """The lowest return point over home when the last tower flown is the one nearest
    home (no span to cross back), else None (see the module docstring)."""
    if not req.low_return or _last_flown(req) != _nearest_home(req):
        return None
    hx, hy, hz = req.home
    return (float(hx), float(hy), float(hz) + RETURN_ALT)


def _add(stops: list[Stop], stop: Stop) -> None:
    """Append ``stop`` unless it is where the previous stop already is."""
    if not np.allclose(stops[-1].position, stop.position, atol=1e-6):
        stops.append(stop)


def plan_route(
    req: RouteRequest,
    space: LegSpace,
    seed: int,
    progress: Callable[[Iterator[int], int], Iterator[int]] | None = None,
) -> RoutePlan:
    """Plan, stitch and re-check every leg; the :class:`RoutePlan` or PlanningError."""
    if not any(t.viewpoints for t in req.towers):
        raise PlanningError("no viewpoint left to inspect on any tower", PlanFailure.NO_VIEWPOINT)
    transit_z = transit_altitudes(req)
    _check_transit(req, transit_z)
    lo = np.asarray(space.bounds_min, float).copy()
    lo[2] = max(lo[2], space.floor_z)
    stops = build_stops(req, transit_z, path_of=leg_paths(
        space.checker, space.uav_radius, space.params.max_turn_rad, (lo, np.asarray(space.bounds_max, float))))
    _check_start(req, stops[0], space)
    planned, checks, legs = [], [], []
    indices: Iterator[int] = iter(range(len(stops) - 1))
    if progress is not None:
        indices = progress(indices, len(stops) - 1)
    for i in indices:
        a, b = stops[i], stops[i + 1]
        name = f"leg {i} {a.label} -> {b.label}"
        p = plan_leg(np.array(a.position), np.array(b.position), seed + i, space, name)
        check = recheck(p.path, space.checker, space.uav_radius, req.limits, name,
                        p.step, max(space.params.goal_tolerance, p.step))
        planned.append(p)
        checks.append(check)
        legs.append(_leg(i, a, b, p, check))
    route = _assemble(req, stops, legs, transit_z, space)
    return RoutePlan(route, tuple(planned), tuple(checks), transit_z)


def _check_transit(req: RouteRequest, transit_z: Sequence[float]) -> None:
    """PlanningError if a crossing is above the altitude limit."""
    for i, z in enumerate(transit_z):
        agl = z - min(req.limits.ground_z(*xy) for xy in _crossing_ends(req, i))
        if agl > req.limits.max_agl + 1e-6:
            where = req.towers[i].tower_id
            raise PlanningError(
                f"{where}: transit altitude {agl:.1f} m AGL above the limit "
                f"safety.max_altitude_agl = {req.limits.max_agl:g} m", PlanFailure.TRANSIT_TOO_HIGH
            )


def _crossing_ends(req: RouteRequest, i: int) -> list[tuple[float, float]]:
    """The two ends of crossing ``i``: tower i - 1 (home for i = 0) and tower i."""
    start = (req.home[0], req.home[1]) if i == 0 else req.towers[i - 1].xy
    return [start, req.towers[i].xy]


def liftoff_point(
    checker: CollisionChecker, x: float, y: float, ground: float, radius: float, min_agl: float
) -> np.ndarray | None:
    """The lowest free point over (x, y) from ``min_agl`` up to :data:`LIFTOFF_SEARCH` m.

    The ground is an obstacle inflated by the scene's ground margin; the vehicle is
    airborne, and the take-off column starts, at the first free point above it.
    """
    for dz in np.arange(min_agl, LIFTOFF_SEARCH + 1e-9, LIFTOFF_STEP):
        p = np.array([x, y, ground + dz])
        if checker.point_free(p, radius):
            return p
    return None


def _check_start(req: RouteRequest, start: Stop, space: LegSpace) -> None:
    """PlanningError unless the vertical take-off climb over home is free."""
    hx, hy, _ = req.home
    ground = req.limits.ground_z(hx, hy)
    low = liftoff_point(space.checker, hx, hy, ground, space.uav_radius, req.limits.min_agl)
    top = np.array(start.position, float)
    if low is None or not space.checker.segment_free(low, top, space.uav_radius):
        raise PlanningError(
            f"takeoff: start at home ({hx:.1f}, {hy:.1f}) is inside an obstacle or its "
            f"vertical climb to {top[2]:.1f} m is blocked; move site.home away from the towers",
            PlanFailure.START_BLOCKED,
        )


def _leg(i: int, a: Stop, b: Stop, p: PlannedLeg, check: LegCheck) -> Leg:
    path = tuple(tuple(round(float(v), 6) for v in q) for q in p.path)
    seg = np.diff(np.asarray(p.path, float), axis=0)
    return Leg(
        index=i,
        start_label=a.label,
        end_label=b.label,
        path=path,  # type: ignore[arg-type]
        length_m=round(float(np.linalg.norm(seg, axis=1).sum()), 6),
        planner=p.planner,
        planning_time_s=p.time_s,
        min_clearance_m=round(check.min_clearance, 6),
        min_clearance_to=check.clearance_to,
    )


def stitch(stops: Sequence[Stop], legs: Sequence[Leg]) -> tuple[RouteWaypoint, ...]:
    """One vertex list: the first stop, then each leg's path without its first vertex."""
    out = [RouteWaypoint(stops[0].position, 0, stops[0].viewpoint)]
    for leg in legs:
        inner = leg.path[1:-1]
        out.extend(RouteWaypoint(tuple(q), leg.index) for q in inner)  # type: ignore[arg-type]
        end = stops[leg.index + 1]
        out.append(RouteWaypoint(end.position, leg.index, end.viewpoint))
    return tuple(out)


def _assemble(
    req: RouteRequest,
    stops: Sequence[Stop],
    legs: Sequence[Leg],
    transit_z: Sequence[float],
    space: LegSpace,
) -> Route:
    waypoints = stitch(stops, legs)
    pts = np.array([w.position for w in waypoints])
    xy = np.vstack([pts[:, :2], [t.xy for t in req.towers], [req.home[:2]]])
    rally = rally_points(
        [t.xy for t in req.towers], transit_z[1:], req.fence_margin / 2.0,
        space.checker, req.uav_radius,
    )
    return Route(
        frame=req.frame,
        waypoints=waypoints,
        legs=tuple(legs),
        takeoff_alt=float(transit_z[0] - req.home[2]),
        cruise_speed=req.cruise_speed,
        fence=fence_polygon(xy, req.fence_margin),
        # over the rally points too: an RTL to one must not breach the ceiling (issue 29)
        fence_max_alt=round(float(math.ceil(max([pts[:, 2].max(), *(r[2] for r in rally)]) + FENCE_HEADROOM)), 3),
        rally=rally,
        ground_alt_spread=req.ground_alt_spread,
        dropped=req.dropped,
    )

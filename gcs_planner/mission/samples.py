"""Small hand-made routes and missions for tests and demos (no planner, no scene).

``sample_route()`` is two towers 60 m apart with two viewpoints each and a transit
vertex between them, so every kind of item appears: take-off, speed, heading/gimbal,
hold, photo, ROI reset, transit, return; plus a fence polygon and two rally points.
"""

from __future__ import annotations

from gcs_planner.geo import GeoPoint, LocalFrame
from gcs_planner.mission.flavours import build_mission
from gcs_planner.mission.model import Mission
from gcs_planner.routing.route import Leg, Route, RouteWaypoint, Viewpoint

DEFAULT_HOME = GeoPoint(47.3977419, 8.5455938, 488.0)


def _viewpoint(tower: str, target: str, pos: tuple[float, float, float],
               look: tuple[float, float, float], heading: float, pitch: float,
               photo: bool = True) -> Viewpoint:
    return Viewpoint(tower_id=tower, target=target, kind="head", position=pos,
                     target_point=look, heading_deg=heading, gimbal_pitch_deg=pitch,
                     standoff=5.0, hold_s=2.0, photo=photo)


def sample_route(home: GeoPoint = DEFAULT_HOME, ground_alt_spread: float = 0.0,
                 last_photo: bool = True) -> Route:
    """A 2-tower route in the ENU frame at ``home`` (see module docstring)."""
    vps = [
        _viewpoint("T1", "head_left", (-5.0, 20.0, 30.0), (0.0, 20.0, 28.0), 90.0, -21.8),
        _viewpoint("T1", "head_right", (5.0, 20.0, 30.0), (0.0, 20.0, 28.0), 270.0, -21.8),
        _viewpoint("T2", "head_left", (-5.0, 80.0, 32.0), (0.0, 80.0, 30.0), 90.0, -21.8),
        _viewpoint("T2", "head_right", (5.0, 80.0, 32.0), (0.0, 80.0, 30.0), 270.0, -21.8,
                   photo=last_photo),
    ]
    transit = (5.0, 50.0, 40.0)
    waypoints = (RouteWaypoint(vps[0].position, 0, vps[0]),
                 RouteWaypoint(vps[1].position, 1, vps[1]),
                 RouteWaypoint(transit, 2),
                 RouteWaypoint(vps[2].position, 2, vps[2]),
                 RouteWaypoint(vps[3].position, 3, vps[3]))
    legs = tuple(Leg(i, f"s{i}", f"s{i + 1}", (a.position, b.position), 10.0, "direct", 0.0, 3.0)
                 for i, (a, b) in enumerate(zip(waypoints, waypoints[1:])))
    return Route(frame=LocalFrame(home), waypoints=waypoints, legs=legs, takeoff_alt=15.0,
                 cruise_speed=4.0, fence=((-30.0, -10.0), (30.0, -10.0), (30.0, 110.0),
                                          (-30.0, 110.0)),
                 fence_max_alt=60.0, rally=((-20.0, 0.0, 20.0), (-20.0, 100.0, 20.0)),
                 ground_alt_spread=ground_alt_spread)


def sample_mission(autopilot: str = "ardupilot", **kwargs: object) -> Mission:
    """:func:`build_mission` of :func:`sample_route` (``kwargs`` go to build_mission)."""
    return build_mission(sample_route(), autopilot, **kwargs)  # type: ignore[arg-type]

"""Time and energy of flying a leg or a whole route: the one interface sorties are sized by.

SWITCH POINT (issue 14): :func:`leg_cost` is today's estimate, the constants of
:func:`gcs_planner.plan_summary.flight_time_s` (cruise speed horizontally, climbs at
``CLIMB_RATE``, descents at ``DESCENT_RATE``, holds) with powers from ``uav.battery``.
When the calibrated flight-time / energy model lands, make :func:`leg_cost` call it;
everything else (:func:`route_cost`, :mod:`gcs_planner.sorties`) goes through here.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from gcs_planner.config import UavSpec
from gcs_planner.plan_summary import CLIMB_RATE, DESCENT_RATE
from gcs_planner.route import Route


@dataclass(frozen=True)
class LegCost:
    """Time and energy of a piece of flight."""

    time_s: float
    energy_wh: float

    def __add__(self, other: "LegCost") -> "LegCost":
        return LegCost(self.time_s + other.time_s, self.energy_wh + other.energy_wh)


def leg_cost(horizontal_m: float, climb_m: float, descent_m: float, hover_s: float,
             uav: UavSpec) -> LegCost:
    """Time (s) and energy (Wh) of one leg: distances in m, climbs cost more than descents.

    Horizontal, vertical and hover parts are flown one after the other (as ArduCopter's
    WPNav does not blend them much at inspection speeds), so their times add.
    """
    b = uav.battery
    t_level = horizontal_m / uav.cruise_speed
    t_vertical = climb_m / CLIMB_RATE + descent_m / DESCENT_RATE
    joules = (t_level * b.cruise_power_w + (t_vertical + hover_s) * b.hover_power_w)
    energy = joules / 3600.0 + climb_m * b.climb_wh_per_m
    return LegCost(t_level + t_vertical + hover_s, energy)


def route_cost(route: Route, uav: UavSpec) -> LegCost:
    """Lift-off to touch-down: take-off climb, every segment and hold, the final descent.

    The route ends over home at the transit altitude (the mission's RTL descends from
    there), so the descent to the ground at home is added here; take-off climbs from the
    ground to the first waypoint.
    """
    uav = replace(uav, cruise_speed=route.cruise_speed)  # the speed the mission commands
    pts = np.array([w.position for w in route.waypoints], float)
    if len(pts) == 0:
        return LegCost(0.0, 0.0)
    d = np.diff(pts, axis=0)
    total = leg_cost(0.0, max(float(pts[0, 2]), 0.0), 0.0, 0.0, uav)  # take-off
    holds = {i: w.viewpoint.hold_s for i, w in enumerate(route.waypoints) if w.viewpoint}
    for i, step in enumerate(d, start=1):
        dz = float(step[2])
        total = total + leg_cost(float(np.hypot(step[0], step[1])), max(dz, 0.0), max(-dz, 0.0),
                                 holds.get(i, 0.0), uav)
    total = total + leg_cost(0.0, 0.0, max(float(pts[-1, 2]), 0.0), holds.get(0, 0.0), uav)  # land
    return total


__all__ = ["LegCost", "leg_cost", "route_cost"]

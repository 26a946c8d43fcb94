"""Time and energy of flying a leg or a whole route: the one interface sorties are sized by.

SWITCH POINT (issue 14): :func:`leg_cost` is today's estimate, the constants of
:func:`gcs_planner.mission.summary.flight_time_s` (cruise speed horizontally, climbs at
``CLIMB_RATE``, descents at ``DESCENT_RATE``, holds) with powers from ``uav.battery``.
When the calibrated flight-time / energy model lands, make :func:`leg_cost` call it;
everything else (:func:`route_cost`, :mod:`gcs_planner.app.sorties`) goes through here.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from gcs_planner.config import UavSpec
from gcs_planner.mission.summary import CLIMB_RATE, DESCENT_RATE
from gcs_planner.routing.route import Route


@dataclass(frozen=True)
class LegCost:
    """Time and energy of a piece of flight."""

    time_s: float
    energy_wh: float

    def __add__(self, other: "LegCost") -> "LegCost":
        return LegCost(self.time_s + other.time_s, self.energy_wh + other.energy_wh)


#: m/s2: ArduCopter's default WPNAV_ACCEL (250 cm/s/s) and WPNAV_ACCEL_Z (100 cm/s/s)
ACCEL_XY = 2.5
ACCEL_Z = 1.0


def _ramp_time(distance: float, speed: float, accel: float) -> float:
    """Time (s) to cover ``distance`` from rest to rest: accelerate, cruise, decelerate."""
    if distance <= 0.0:
        return 0.0
    if distance >= speed * speed / accel:  # reaches the speed: trapezoid
        return distance / speed + speed / accel
    return 2.0 * (distance / accel) ** 0.5  # too short: triangle


def leg_cost(horizontal_m: float, climb_m: float, descent_m: float, hover_s: float,
             uav: UavSpec) -> LegCost:
    """Time (s) and energy (Wh) of one straight leg flown from rest to rest, then a hover.

    The horizontal part at the cruise speed and the vertical part at ``CLIMB_RATE`` /
    ``DESCENT_RATE`` run together (a straight 3-D segment); each accelerates from and
    stops at its ends at ArduCopter's default WPNav accelerations. Power is the cruise
    power when the horizontal part takes longer, else the hover power; climbing also
    pays ``climb_wh_per_m``. Measured against a real ArduCopter (SITL, a one-tower
    sortie, tests/test_sorties_sitl.py): today's ``flight_time_s`` constants alone
    predicted 64 % of its airborne time; with these ramps 77 %; with the RTL loiter and
    two-speed landing of :func:`route_cost` 90 %.
    """
    b = uav.battery
    t_level = _ramp_time(horizontal_m, uav.cruise_speed, ACCEL_XY)
    t_vertical = _ramp_time(climb_m, CLIMB_RATE, ACCEL_Z) + _ramp_time(descent_m, DESCENT_RATE, ACCEL_Z)
    t_move = max(t_level, t_vertical)
    power = b.cruise_power_w if t_level >= t_vertical else b.hover_power_w
    energy = (t_move * power + hover_s * b.hover_power_w) / 3600.0 + climb_m * b.climb_wh_per_m
    return LegCost(t_move + hover_s, energy)


def route_cost(route: Route, uav: UavSpec) -> LegCost:
    """Lift-off to touch-down: take-off climb, every segment and hold, the final descent.

    The route ends over home at the transit altitude; the mission's RTL loiters there and
    lands (:func:`_rtl_landing`), which is added here; take-off climbs from the ground to
    the first waypoint.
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
    return total + _rtl_landing(max(float(pts[-1, 2]), 0.0), holds.get(0, 0.0), uav)


#: ArduCopter defaults for the mission's closing RTL: RTL_LOIT_TIME 5 s over home, then
#: LAND: WPNAV_SPEED_DN down to LAND_ALT_LOW (10 m), LAND_SPEED (0.5 m/s) below it.
RTL_LOITER_S = 5.0
LAND_ALT_LOW = 10.0
LAND_SPEED = 0.5


def _rtl_landing(z: float, hold_s: float, uav: UavSpec) -> LegCost:
    """The return's loiter over home and the two-speed landing descent from ``z``."""
    high = leg_cost(0.0, 0.0, max(z - LAND_ALT_LOW, 0.0), hold_s + RTL_LOITER_S, uav)
    t_low = min(z, LAND_ALT_LOW) / LAND_SPEED
    return high + LegCost(t_low, t_low * uav.battery.hover_power_w / 3600.0)


__all__ = ["ACCEL_XY", "ACCEL_Z", "LegCost", "leg_cost", "route_cost"]

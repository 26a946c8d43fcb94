"""Energy of flying a mission: the flight-time model's seconds, split by phase, times powers.

There is one time model in the code base, :mod:`gcs_planner.mission.flight_time` (within
1 % of the real ArduCopter SITL's flight time on 8 missions, docs/fidelity.md). The
seconds it gives each mission item (the ones ``plan`` prints as
``estimated_flight_time_s``) are split here into phases:

* ``cruise``: moving where the horizontal part of the leg sets the pace (WPNav's
  speed limit on the horizontal axis), and RTL's return leg;
* ``climb`` / ``descent``: moving where the vertical part sets it, and the take-off;
* ``hover``: a waypoint's hold (param1), RTL's loiter over home;
* ``landing``: the final descent and the landing detector.

Cruise seconds cost ``uav.battery.cruise_power_w``, the others ``hover_power_w``; every
metre climbed also costs ``climb_wh_per_m`` (the potential energy the motors add on top
of hovering). :func:`mission_cost` is what ``plan --sorties`` sizes sorties by and what
``fly`` checks against the battery before arming.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.config import UavSpec
from gcs_planner.geo import GeoPoint
from gcs_planner.mission.flight_time import FlightEstimate, WpNavParams, estimate_items, landing_s
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Mission
from gcs_planner.mission.scurve import leg

#: the phases an item's seconds are split into, in the order they are reported
PHASES = ("cruise", "climb", "descent", "hover", "landing")


@dataclass(frozen=True)
class LegCost:
    """Time and energy of a piece of flight (``phases_s``: seconds per phase, see PHASES)."""

    time_s: float
    energy_wh: float
    phases_s: tuple[tuple[str, float], ...] = ()

    def __add__(self, other: "LegCost") -> "LegCost":
        phases = dict(self.phases_s)
        for k, v in other.phases_s:
            phases[k] = phases.get(k, 0.0) + v
        return LegCost(self.time_s + other.time_s, self.energy_wh + other.energy_wh,
                       tuple((k, phases[k]) for k in PHASES if k in phases))

    def phase(self, name: str) -> float:
        """Seconds spent in phase ``name``."""
        return dict(self.phases_s).get(name, 0.0)


def mission_cost(mission: Mission, uav: UavSpec, params: WpNavParams | None = None) -> LegCost:
    """Time (s) and energy (Wh) of ``mission``, MISSION_START to disarm (see :func:`items_cost`)."""
    return items_cost(mission.items, mission.home, uav, params, skip_home=mission.flavour.has_home_item)


def items_cost(items: Sequence[MissionItem], home: GeoPoint, uav: UavSpec,
               params: WpNavParams | None = None, skip_home: bool = True) -> LegCost:
    """Time (s) and energy (Wh) of a mission's item list flown from ``home``.

    The time is :func:`gcs_planner.mission.flight_time.estimate_items`'s total (with
    ``params``, default the firmware's: the figure ``plan`` prints); the energy is its
    phases times the powers of ``uav.battery``.
    """
    return estimate_cost(estimate_items(items, home, params, skip_home=skip_home), items, uav)


def estimate_cost(est: FlightEstimate, items: Sequence[MissionItem], uav: UavSpec) -> LegCost:
    """Energy of an estimate of ``items``: its per-item seconds split by phase, times powers."""
    b = uav.battery
    phases = split_phases(est, items)
    cruise = phases.get("cruise", 0.0)
    other = sum(v for k, v in phases.items() if k != "cruise")
    energy = (cruise * b.cruise_power_w + other * b.hover_power_w) / 3600.0 + est.climb_m * b.climb_wh_per_m
    return LegCost(est.total_s, energy, tuple((k, phases[k]) for k in PHASES if k in phases))


def split_phases(est: FlightEstimate, items: Sequence[MissionItem]) -> dict[str, float]:
    """Seconds per phase of an estimate; they add up to ``est.total_s``.

    The split needs what the estimate does not keep per item: a waypoint's hold (its
    param1) and the horizontal speed in force (WPNAV_SPEED until a DO_CHANGE_SPEED).
    """
    p = est.params
    by_seq: Mapping[int, MissionItem] = {i.seq: i for i in items}
    speed, up, dn = p.speed, p.speed_up, p.speed_dn  # DO_CHANGE_SPEED changes them
    out = {k: 0.0 for k in PHASES}
    for t in est.items:
        item = by_seq.get(t.seq)
        if item is not None and item.command == mavlink.MAV_CMD_DO_CHANGE_SPEED and item.param2 > 0:
            kind = int(item.param1)
            speed, up, dn = (item.param2 if kind in (0, 1) else speed, item.param2 if kind == 2 else up,
                             item.param2 if kind == 3 else dn)
        if t.seconds <= 0.0:
            continue
        if t.phase == "takeoff":
            out["climb"] += t.seconds
        elif t.phase in ("transit", "stop"):
            hold = max(0.0, item.param1) if t.phase == "stop" and item is not None else 0.0
            hold = min(hold, t.seconds)
            out["hover"] += hold
            out[_moving_phase(t.horizontal_m, t.climb_m, t.descent_m, speed, up, dn)] += t.seconds - hold
        elif t.phase == "rtl":
            # climb to RTL_ALT, return, loiter, land: the return is what the others leave
            landing = min(landing_s(p, t.descent_m), t.seconds)
            climb = leg(t.climb_m, up, p.accel_z, p.jerk, p.input_tc).duration if t.climb_m > 0 else 0.0
            loiter = p.rtl_loiter_s + p.rtl_extra_s
            climb = min(climb, t.seconds - landing)
            loiter = min(loiter, t.seconds - landing - climb)
            out["landing"] += landing
            out["climb"] += climb
            out["hover"] += loiter
            out["cruise"] += t.seconds - landing - climb - loiter
        elif t.phase == "land":
            landing = min(landing_s(p, t.descent_m), t.seconds)
            out["landing"] += landing
            out["cruise"] += t.seconds - landing
        else:  # a NAV item the model gives time without a phase: count it as hovering
            out["hover"] += t.seconds
    return {k: v for k, v in out.items() if v > 0.0}


def _moving_phase(h: float, climb: float, descent: float, speed: float, up: float, dn: float) -> str:
    """Which axis sets a straight leg's pace: WPNav limits the leg by the slower axis."""
    if h + climb + descent < 1e-3:
        return "hover"  # a stop in place: settling, no leg
    vertical_s = climb / up if climb >= descent else descent / dn
    if h / max(speed, 1e-6) >= vertical_s:
        return "cruise"
    return "climb" if climb >= descent else "descent"


__all__ = ["PHASES", "LegCost", "estimate_cost", "items_cost", "mission_cost", "split_phases"]

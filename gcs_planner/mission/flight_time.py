"""How long a mission flies on ArduCopter: its WPNav, take-off, hold, RTL and landing.

:func:`estimate` walks the mission items as ArduCopter's AUTO mode runs them and
returns a :class:`FlightEstimate`: the total, and per item the seconds from the item
becoming current (what MISSION_CURRENT shows) until the next NAV item does, with the
horizontal, climbing and descending metres flown. It is the figure ``plan`` writes as
``estimated_flight_time_s`` and ``fly`` counts down from.

The kinematics are WPNav's (:mod:`gcs_planner.mission.scurve`): every leg is a
jerk-limited S-curve under WPNAV_SPEED / _SPEED_UP / _SPEED_DN (or DO_CHANGE_SPEED),
WPNAV_ACCEL / _ACCEL_Z and WPNAV_JERK. A NAV_WAYPOINT without a hold whose next NAV item
is a waypoint is a "fast" waypoint: the next leg starts while this one brakes (the
overlap is the shorter of the two ramps; the item changes halfway through it). Any other
waypoint stops, then holds param1 seconds. Take-off climbs at WPNAV_SPEED_UP; RTL climbs
to RTL_ALT, returns at RTL_SPEED (0: WPNAV_SPEED), loiters RTL_LOIT_TIME and lands:
LAND_SPEED_HIGH (0: WPNAV_SPEED_DN) down to LAND_ALT_LOW, LAND_SPEED below.

What the kinematics leave out (spool-up, the settling before a stop counts as reached,
the corner at a passed waypoint, the landing detector) are the ``*_extra_s`` constants, measured on the real
ArduCopter 4.7 SITL (``docs/fidelity.md``, ``tools/fidelity.py``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.geo import GeoPoint, LocalFrame
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import GLOBAL_FRAMES, NAV_COMMANDS, Mission
from gcs_planner.mission.scurve import axis_limit, leg

if TYPE_CHECKING:
    from gcs_planner.routing.route import Route

_CMD = mavlink
_AMSL_FRAMES = frozenset({mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT})


@dataclass(frozen=True)
class WpNavParams:
    """The vehicle parameters the flight time depends on (SI units).

    Defaults are ArduCopter 4.7's, as the real SITL reports them (PARAM_REQUEST_LIST),
    plus the measured ``*_extra_s`` overheads. :meth:`from_vehicle` reads a parameter
    table in ArduPilot's own names and units.
    """

    speed: float = 10.0  #: m/s, WPNAV_SPEED
    speed_up: float = 2.5  #: m/s, WPNAV_SPEED_UP
    speed_dn: float = 1.5  #: m/s, WPNAV_SPEED_DN
    accel: float = 2.5  #: m/s^2, WPNAV_ACCEL
    accel_z: float = 1.0  #: m/s^2, WPNAV_ACCEL_Z
    jerk: float = 1.0  #: m/s^3, WPNAV_JERK
    input_tc: float = 0.15  #: s, ATC_INPUT_TC: rise time of the jerk (snap limit)
    radius: float = 2.0  #: m, WPNAV_RADIUS
    rtl_alt: float = 15.0  #: m, RTL_ALT
    rtl_speed: float = 0.0  #: m/s, RTL_SPEED (0: WPNAV_SPEED)
    rtl_loiter_s: float = 5.0  #: s, RTL_LOIT_TIME
    land_speed: float = 0.5  #: m/s, LAND_SPEED
    land_speed_high: float = 0.0  #: m/s, LAND_SPEED_HIGH (0: WPNAV_SPEED_DN)
    land_alt_low: float = 10.0  #: m, LAND_ALT_LOW
    takeoff_extra_s: float = 2.6  #: spool-up and "altitude reached" beyond the climb
    stop_extra_s: float = 0.5  #: settling before a stopping waypoint counts as reached
    transit_extra_s: float = 0.25  #: a passed waypoint's corner, beyond the ramps' overlap
    rtl_extra_s: float = 1.5  #: RTL's stage changes beyond its legs and loiter
    land_extra_s: float = 2.1  #: ground contact to disarm (landing detector)

    @classmethod
    def from_vehicle(cls, values: Mapping[str, float], base: "WpNavParams | None" = None) -> "WpNavParams":
        """Parameters from a vehicle's table (ArduPilot names and units); absent names keep ``base``'s."""
        base = base or cls()
        out = {}
        for name, (field_name, scale) in _PARAM_MAP.items():
            value = values.get(name)
            if value is not None and math.isfinite(float(value)):
                out[field_name] = float(value) * scale
        if out.get("input_tc", 1.0) <= 0.0:
            out.pop("input_tc")
        return replace(base, **out)

    def as_vehicle(self) -> dict[str, float]:
        """The ArduPilot-named values (ArduPilot units) these parameters stand for."""
        return {name: getattr(self, f) / scale for name, (f, scale) in _PARAM_MAP.items()}


#: ArduPilot name -> (field, factor from ArduPilot units to SI)
_PARAM_MAP: Mapping[str, tuple[str, float]] = {
    "WPNAV_SPEED": ("speed", 0.01), "WPNAV_SPEED_UP": ("speed_up", 0.01),
    "WPNAV_SPEED_DN": ("speed_dn", 0.01), "WPNAV_ACCEL": ("accel", 0.01),
    "WPNAV_ACCEL_Z": ("accel_z", 0.01), "WPNAV_JERK": ("jerk", 1.0),
    "ATC_INPUT_TC": ("input_tc", 1.0), "WPNAV_RADIUS": ("radius", 0.01),
    "RTL_ALT": ("rtl_alt", 0.01), "RTL_SPEED": ("rtl_speed", 0.01),
    "RTL_LOIT_TIME": ("rtl_loiter_s", 0.001), "LAND_SPEED": ("land_speed", 0.01),
    "LAND_SPEED_HIGH": ("land_speed_high", 0.01), "LAND_ALT_LOW": ("land_alt_low", 0.01),
}
#: the parameter names a connected GCS reads to feed :meth:`WpNavParams.from_vehicle`
VEHICLE_PARAMS: tuple[str, ...] = tuple(_PARAM_MAP)


@dataclass(frozen=True)
class ItemTime:
    """One mission item's share of the flight.

    Attributes
    ----------
    seq : int
        Mission seq.
    command : int
        MAV_CMD.
    seconds : float
        From this item becoming current until the next NAV item does (0 for DO items).
    horizontal_m, climb_m, descent_m : float
        Distances flown during it.
    phase : str
        "takeoff", "transit" (passing a waypoint), "stop" (stopping, holding),
        "rtl", "land" or "" (DO items).
    """

    seq: int
    command: int
    seconds: float
    horizontal_m: float = 0.0
    climb_m: float = 0.0
    descent_m: float = 0.0
    phase: str = ""


@dataclass(frozen=True)
class FlightEstimate:
    """A mission's estimated flight, from MISSION_START to disarm (vehicle seconds)."""

    items: tuple[ItemTime, ...]
    params: WpNavParams

    @property
    def total_s(self) -> float:
        """Whole flight, s."""
        return sum(i.seconds for i in self.items)

    @property
    def horizontal_m(self) -> float:
        """Horizontal metres flown."""
        return sum(i.horizontal_m for i in self.items)

    @property
    def climb_m(self) -> float:
        """Metres climbed."""
        return sum(i.climb_m for i in self.items)

    @property
    def descent_m(self) -> float:
        """Metres descended."""
        return sum(i.descent_m for i in self.items)

    def phases(self) -> dict[str, float]:
        """Seconds per phase ("takeoff", "transit", "stop", "rtl", "land")."""
        out: dict[str, float] = {}
        for i in self.items:
            if i.phase:
                out[i.phase] = out.get(i.phase, 0.0) + i.seconds
        return out

    def remaining_from(self, seq: int) -> float:
        """Seconds from item ``seq`` becoming current to the end of the flight."""
        return sum(i.seconds for i in self.items if i.seq >= seq)

    def item(self, seq: int) -> ItemTime | None:
        """The entry of item ``seq``."""
        return next((i for i in self.items if i.seq == seq), None)


def estimate(mission: Mission, params: WpNavParams | None = None) -> FlightEstimate:
    """The flight time of ``mission`` on ArduCopter with ``params`` (default: the firmware's)."""
    return estimate_items(mission.items, mission.home, params,
                          skip_home=mission.flavour.has_home_item)


def estimate_items(items: Sequence[MissionItem], home: GeoPoint, params: WpNavParams | None = None,
                   skip_home: bool = True) -> FlightEstimate:
    """:func:`estimate` for a bare item list flown from ``home`` (seq 0 is home when ``skip_home``)."""
    p = params or WpNavParams()
    walk = _Walk(p, LocalFrame(home), home)
    todo = list(items[1:] if skip_home else items)
    out: list[ItemTime] = [ItemTime(items[0].seq, items[0].command, 0.0)] if skip_home and items else []
    for k, item in enumerate(todo):
        nxt = next((i for i in todo[k + 1:] if i.command in NAV_COMMANDS), None)
        out.append(walk.step(item, nxt))
    return FlightEstimate(_settle_overlaps(out, walk.carry), p)


def estimate_route(route: "Route", params: WpNavParams | None = None) -> FlightEstimate:
    """A planned route's time from lift-off to its last waypoint (no RTL), as flown on ArduCopter.

    The route's waypoints are the mission's NAV_WAYPOINTs (a viewpoint holds its
    ``hold_s``, any other vertex is passed through) at the route's cruise speed; ``seq``
    of each entry is the waypoint's index in ``route.waypoints``.
    """
    p = params or WpNavParams()
    walk = _Walk(p, route.frame, route.frame.origin)
    walk.speed = route.cruise_speed
    out: list[ItemTime] = []
    wps = route.waypoints
    if route.takeoff_alt > 0.0:
        out.append(walk.takeoff(-1, _CMD.MAV_CMD_NAV_TAKEOFF, route.takeoff_alt))
    elif wps:
        walk.pos = tuple(map(float, wps[0].position))  # already airborne at the first vertex
    for k, w in enumerate(wps):
        hold = w.viewpoint.hold_s if w.viewpoint is not None else 0.0
        fast = hold <= 0.0 and k + 1 < len(wps)
        out.append(walk.waypoint(k, _CMD.MAV_CMD_NAV_WAYPOINT, tuple(map(float, w.position)), hold, fast))
    return FlightEstimate(_settle_overlaps(out, walk.carry), p)


def _settle_overlaps(items: list[ItemTime], carry: dict[int, float]) -> tuple[ItemTime, ...]:
    """Take each fast waypoint's half overlap off the next NAV item's time."""
    return tuple(replace(i, seconds=max(0.0, i.seconds - carry.get(i.seq, 0.0))) for i in items)


class _Walk:
    """The vehicle's state while walking the items: position, speeds, last leg's ramp."""

    def __init__(self, p: WpNavParams, frame: LocalFrame, home: GeoPoint) -> None:
        self.p, self.frame, self.home = p, frame, home
        self.pos = (0.0, 0.0, 0.0)  # ENU m from home
        self.speed, self.up, self.dn = p.speed, p.speed_up, p.speed_dn
        self.pending_overlap: float | None = None  # a fast waypoint's braking ramp, s
        self.carry: dict[int, float] = {}  # seq -> seconds to take off (overlap halves)
        self._last_seq: int | None = None  # the previous NAV item

    # -- geometry ----------------------------------------------------------------
    def target(self, item: MissionItem) -> tuple[float, float, float]:
        """ENU position of a NAV item (lat/lon 0 means "here", as ArduPilot reads it)."""
        if item.frame not in GLOBAL_FRAMES:
            return self.pos
        z = item.z - self.home.alt if item.frame in _AMSL_FRAMES else item.z
        if item.x == 0 and item.y == 0:
            return (self.pos[0], self.pos[1], z)
        e, n, _ = self.frame.to_enu(item.lat, item.lon, self.home.alt)
        return (float(e), float(n), float(z))

    def _leg(self, dest: tuple[float, float, float],
             speed: float | None = None) -> tuple[float, float, float, float, float]:
        """(seconds, ramp seconds, horizontal, climb, descent) of a rest-to-rest leg to ``dest``."""
        dx, dy, dz = (d - s for d, s in zip(dest, self.pos))
        h = math.hypot(dx, dy)
        length = math.hypot(h, dz)
        p = self.p
        v = axis_limit(h, dz, speed if speed is not None else self.speed, self.up, self.dn)
        a = axis_limit(h, dz, p.accel, p.accel_z, p.accel_z)
        lg = leg(length, v, a, p.jerk, p.input_tc)
        self.pos = dest
        return lg.duration, lg.ramp.duration, h, max(dz, 0.0), max(-dz, 0.0)

    # -- items -------------------------------------------------------------------
    def step(self, item: MissionItem, next_nav: MissionItem | None) -> ItemTime:
        """One mission item (DO items take no time; DO_CHANGE_SPEED changes the speeds)."""
        c = item.command
        if c == _CMD.MAV_CMD_DO_CHANGE_SPEED:
            self._change_speed(item)
        if c not in NAV_COMMANDS:
            return ItemTime(item.seq, c, 0.0)
        if c == _CMD.MAV_CMD_NAV_TAKEOFF:
            return self.takeoff(item.seq, c, self.target(item)[2])
        if c == _CMD.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return self._rtl(item)
        if c == _CMD.MAV_CMD_NAV_LAND:
            return self._land(item)
        holds = c in (_CMD.MAV_CMD_NAV_WAYPOINT, _CMD.MAV_CMD_NAV_LOITER_TIME)
        hold = max(0.0, item.param1) if holds else 0.0
        fast = (c == _CMD.MAV_CMD_NAV_WAYPOINT and hold <= 0.0 and next_nav is not None
                and next_nav.command == _CMD.MAV_CMD_NAV_WAYPOINT)
        return self.waypoint(item.seq, c, self.target(item), hold, fast)

    def waypoint(self, seq: int, command: int, dest: tuple[float, float, float], hold: float,
                 fast: bool) -> ItemTime:
        """A leg to ``dest``: passed through when ``fast``, else stopped at and held ``hold`` s."""
        overlap_in, self.pending_overlap = self.pending_overlap, None
        t, ramp_s, h, up, dn = self._leg(dest)
        if overlap_in is not None:
            # The previous fast waypoint's braking overlapped this leg's start; the item
            # changes halfway through the overlap.
            shared = min(overlap_in, ramp_s)
            t -= shared / 2.0
            self.carry_prev(shared / 2.0)
        self._last_seq = seq
        if fast:
            self.pending_overlap = ramp_s
            return ItemTime(seq, command, t + self.p.transit_extra_s, h, up, dn, "transit")
        return ItemTime(seq, command, t + hold + self.p.stop_extra_s, h, up, dn, "stop")

    def carry_prev(self, seconds: float) -> None:
        """The previous NAV item ends halfway through the overlap: take its half off it."""
        if self._last_seq is not None:
            self.carry[self._last_seq] = self.carry.get(self._last_seq, 0.0) + seconds

    def _change_speed(self, item: MissionItem) -> None:
        kind, value = int(item.param1), item.param2
        if value <= 0.0:
            return  # -1 / 0: no change
        if kind in (0, 1):
            self.speed = value
        elif kind == 2:
            self.up = value
        elif kind == 3:
            self.dn = value

    def takeoff(self, seq: int, command: int, z: float) -> ItemTime:
        """A vertical climb to ``z`` m above home, spool-up included."""
        self.pending_overlap = None
        dest = (self.pos[0], self.pos[1], max(z, self.pos[2]))
        t, _, h, up, dn = self._leg(dest)
        self._last_seq = seq
        return ItemTime(seq, command, t + self.p.takeoff_extra_s, h, up, dn, "takeoff")

    def _descent(self) -> tuple[float, float]:
        """(seconds, metres) of a landing from here: fast to LAND_ALT_LOW, LAND_SPEED below."""
        z = max(self.pos[2], 0.0)
        self.pos = (self.pos[0], self.pos[1], 0.0)
        return landing_s(self.p, z), z

    def _land(self, item: MissionItem) -> ItemTime:
        self.pending_overlap = None
        t = h = up = dn = 0.0
        if item.x != 0 or item.y != 0:
            dest = self.target(item)
            t, _, h, up, dn = self._leg((dest[0], dest[1], self.pos[2]))
        d_t, d_m = self._descent()
        self._last_seq = item.seq
        return ItemTime(item.seq, item.command, t + d_t, h, up, dn + d_m, "land")

    def _rtl(self, item: MissionItem) -> ItemTime:
        self.pending_overlap = None
        p = self.p
        t = h = up = dn = 0.0
        if self.pos[2] < p.rtl_alt:
            c_t, _, _, up, _ = self._leg((self.pos[0], self.pos[1], p.rtl_alt))
            t += c_t
        r_t, _, h, _, _ = self._leg((0.0, 0.0, self.pos[2]), p.rtl_speed if p.rtl_speed > 0 else p.speed)
        d_t, d_m = self._descent()
        self._last_seq = item.seq
        return ItemTime(item.seq, item.command, t + r_t + p.rtl_loiter_s + p.rtl_extra_s + d_t,
                        h, up, dn + d_m, "rtl")


def landing_s(p: WpNavParams, z: float) -> float:
    """Seconds of a landing from ``z`` m: LAND_SPEED_HIGH to LAND_ALT_LOW, LAND_SPEED below, disarm."""
    z = max(z, 0.0)
    high_rate = p.land_speed_high if p.land_speed_high > 0 else p.speed_dn
    high = max(0.0, z - p.land_alt_low)
    t = leg(high, high_rate, p.accel_z, p.jerk, p.input_tc).duration if high > 0 else 0.0
    t += min(z, p.land_alt_low) / max(p.land_speed, 0.1)
    return t + p.land_extra_s

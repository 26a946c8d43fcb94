"""A minimal geofence for the ArduPilot personality: breach -> STATUSTEXT -> the fence action.

ArduCopter's AC_Fence, reduced to what a ground station can observe: with FENCE_ENABLE 1
and the vehicle armed and flying, leaving the uploaded inclusion polygon (FENCE_TYPE
bit 4) or climbing above FENCE_ALT_MAX (bit 1, m above home) is a breach. The vehicle
then says "Polygon fence breached" / "Max Alt fence breached" (the real ArduCopter 4.7 of
shared/sitl said "Polygon fence breached" and switched to RTL, tests/test_safety_sitl.py)
and, per FENCE_ACTION, switches to RTL (1, 3, 5), LAND (2, 4) or does nothing more (0). A new breach is acted on once;
returning inside clears it. As ArduCopter's ModeGuided::set_destination does, a GUIDED
destination outside an enabled fence is refused (:meth:`SimFence.allows`). FENCE_MARGIN,
avoidance, circles, exclusion zones and the floor are not modelled.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.geo import LocalFrame
from gcs_planner.mission.items import MissionItem

TYPE_ALT_MAX = 1
TYPE_POLYGON = 4
CHECK_PERIOD_S = 0.1  #: vehicle seconds between checks (ArduCopter checks at 25 Hz)
ACTION_MODES = {1: "RTL", 2: "LAND", 3: "RTL", 4: "LAND", 5: "RTL"}
SEVERITY_NOTICE = mavlink.MAV_SEVERITY_NOTICE


def inside(point: tuple[float, float], polygon: Sequence[tuple[float, float]]) -> bool:
    """Even-odd ray casting: True when ``point`` is inside ``polygon`` (x, y pairs)."""
    x, y = point
    hit = False
    for (x1, y1), (x2, y2) in zip(polygon, (*polygon[1:], polygon[0])):
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            hit = not hit
    return hit


class SimFence:
    """The fence state of one simulated vehicle (see the module docstring)."""

    def __init__(self) -> None:
        self.vertices: tuple[tuple[float, float], ...] = ()  #: (lat, lon) of the inclusion polygon
        self._polygon: tuple[tuple[float, float], ...] = ()  #: the same in ENU, from home
        self._home = None
        self.breached = 0  #: FENCE_TYPE bits breached now
        self.breaches = 0  #: breaches acted on so far
        self._next_check = 0.0

    def set_items(self, items: Sequence[MissionItem]) -> None:
        """The uploaded fence list (its inclusion polygon vertices)."""
        self.vertices = tuple((i.lat, i.lon) for i in items
                              if i.command == mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION)
        self._home = None

    def check(self, time_s: float, get_state: Callable[[], object], param: Callable[[str], float],
              statustext: Callable[[int, str], None], set_mode: Callable[[str], object]) -> None:
        """Look once (at most every CHECK_PERIOD_S of vehicle time); act on a new breach.

        ``get_state`` is called only when a look is due and the fence is enabled (a
        state snapshot is not free).
        """
        if time_s < self._next_check:
            return
        self._next_check = time_s + CHECK_PERIOD_S
        state = get_state() if param("FENCE_ENABLE") >= 1 else None
        if state is None or not state.armed or state.landed:
            self.breached = 0
            return
        kinds = int(param("FENCE_TYPE"))
        now = 0
        if kinds & TYPE_ALT_MAX and state.position[2] > param("FENCE_ALT_MAX"):
            now |= TYPE_ALT_MAX
        if kinds & TYPE_POLYGON and len(self.vertices) >= 3:
            if not inside(state.position[:2], self._enu(state.home)):
                now |= TYPE_POLYGON
        new, self.breached = now & ~self.breached, now
        if not new:
            return
        self.breaches += 1
        names = [n for bit, n in ((TYPE_ALT_MAX, "Max Alt"), (TYPE_POLYGON, "Polygon")) if new & bit]
        statustext(SEVERITY_NOTICE, f"{', '.join(names)} fence breached")
        mode = ACTION_MODES.get(int(param("FENCE_ACTION")))
        if mode is not None and state.mode.name not in (mode, "LAND"):
            set_mode(mode)

    def allows(self, home, target: tuple[float, float, float], param: Callable[[str], float]) -> bool:
        """False when the fence is enabled and ``target`` (ENU m from ``home``) is outside it."""
        if param("FENCE_ENABLE") < 1:
            return True
        kinds = int(param("FENCE_TYPE"))
        if kinds & TYPE_ALT_MAX and target[2] > param("FENCE_ALT_MAX"):
            return False
        if kinds & TYPE_POLYGON and len(self.vertices) >= 3:
            return inside(target[:2], self._enu(home))
        return True

    def _enu(self, home) -> tuple[tuple[float, float], ...]:
        if self._home != home:
            frame = LocalFrame(home)
            self._polygon = tuple(tuple(frame.to_enu(lat, lon, home.alt)[:2]) for lat, lon in self.vertices)
            self._home = home
        return self._polygon

"""ArduPilot items for a route flown with photos on the move (:mod:`gcs_planner.mission.capture`).

A viewpoint passed through (its :class:`~gcs_planner.mission.capture.Shot` has
``stop=False``) is::

    NAV_WAYPOINT(V, hold 0), IMAGE_START_CAPTURE(0, 0, 1),
    [DO_SET_ROI_LOCATION(next target), DO_CHANGE_SPEED(leg to the next viewpoint)]

The camera item is the first DO item after the waypoint: ArduCopter 4.7 runs it in the
loop the pass-through waypoint completes in (measured: 0 ms, within 0.15 m of V on a
straight pass; docs/real-autopilots.md). The next viewpoint's ROI comes right after it,
so the vehicle (and a tilt mount) turns toward the next target during the whole leg; no
DO_MOUNT_CONTROL, which would end the ROI (the ROI pitches a mount itself). The speed
item bounds the speed along the leg into the next viewpoint by that viewpoint's blur
bound (its dominant axis: :func:`~gcs_planner.mission.capture.leg_speed_item`); WPNav
only blends through a waypoint below both legs' limits, so the speed at the shot is
bounded too. A detour (a planned leg's vertices between two viewpoints) and the way into
a tower are flown at the cruise speed, with the speed item after their last vertex. A
viewpoint stopped at keeps the ``stop`` mode's items
(:mod:`gcs_planner.mission.flavours`), with a hold of at most
:data:`~gcs_planner.mission.capture.MOVE_STOP_HOLD_S` (its ROI has turned the vehicle
on the leg in). Before a transit (the next stop is not a
viewpoint) the speeds are set back to the cruise speed and WPNav's defaults, the descent
at :data:`TRANSIT_DN`, and the ROI is ended, as in the ``stop`` mode; a route that
returns over home above RTL_ALT descends to it there before the RTL.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from gcs_planner.geo import wrap_360
from gcs_planner.mission import builders as b
from gcs_planner.mission.capture import MOVE_STOP_HOLD_S, TRANSIT_DN, CapturePlan, Shot, leg_speed_item
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import PhotoPoint
from gcs_planner.routing.route import Route, RouteWaypoint
from gcs_planner.routing.stitch import RETURN_ALT

if TYPE_CHECKING:
    from gcs_planner.mission.encoders import ArduPilotEncoder, Placer

#: WPNAV_SPEED_UP / _DN defaults (m/s), restored before a detour at the tower
DEFAULT_UP, DEFAULT_DN = 2.5, 1.5


class _Speeds:
    """The DO_CHANGE_SPEED state of the vehicle while the items are written."""

    def __init__(self, cruise: float) -> None:
        self.cruise = cruise
        self.now = {1: cruise, 2: DEFAULT_UP, 3: DEFAULT_DN}

    def set(self, kind: int, value: float) -> list[MissionItem]:
        value = round(value, 2)
        if abs(self.now[kind] - value) < 0.01:
            return []
        self.now[kind] = value
        return [b.do_change_speed(value, kind)]

    def restore(self, transit: bool = False) -> list[MissionItem]:
        """The cruise speed and WPNav's vertical defaults (``transit``: the transit descent)."""
        out = self.set(1, self.cruise)
        out += self.set(2, DEFAULT_UP)
        return out + self.set(3, TRANSIT_DN if transit else DEFAULT_DN)


def move_route_items(route: Route, enc: "ArduPilotEncoder", placer: "Placer", items: list[MissionItem],
                     plan: CapturePlan) -> list[PhotoPoint]:
    """Append the items of every route vertex under ``plan``; return the photo points."""
    shots = plan.by_label()
    wps = route.waypoints
    speeds = _Speeds(route.cruise_speed)
    items.extend(speeds.set(3, TRANSIT_DN))  # the way in to the first tower
    points: list[PhotoPoint] = []
    roi_for: str | None = None  # the viewpoint whose ROI is in force
    for i, wp in enumerate(wps):
        lat, lon, alt = placer.place(wp.position)
        vp = wp.viewpoint
        if vp is None:
            items.append(enc.transit(lat, lon, alt, placer.item_frame))
            nxt = wps[i + 1] if i + 1 < len(wps) else None
            if nxt is not None and nxt.viewpoint is not None and not shots[nxt.viewpoint.label].stop:
                # entering a tower, or a detour's last sub-leg: aim (unless done) and slow down here
                items.extend(_aim_and_speed(wp, nxt, shots[nxt.viewpoint.label], enc, placer, speeds,
                                            aim=roi_for != nxt.viewpoint.label))
                roi_for = nxt.viewpoint.label
            continue
        shot = shots[vp.label]
        if shot.stop:
            items.extend(speeds.set(1, speeds.cruise))
            items.extend(enc.approach(vp, placer))
            hold = min(vp.hold_s, MOVE_STOP_HOLD_S)  # aimed on the leg in: a shorter settle
        else:
            if roi_for != vp.label:
                items.extend(enc.approach(vp, placer)[1:])  # the ROI, not the mount item
            if shot.brake_m > 0.0 and i > 0:
                items.extend(_brake(wps[i - 1], wp, shot, enc, placer, speeds))
            hold = 0.0
        roi_for = vp.label
        nav_seq = len(items)
        items.append(b.nav_waypoint(lat, lon, alt, hold, 0.0, placer.item_frame))
        photo_seq = None
        if vp.photo:
            photo_seq = len(items)
            items.append(b.image_start_capture(0.0, 1) if not shot.stop else enc.photo())
        j = _next_viewpoint(wps, i)
        if j is not None and wps[j].leg == wp.leg + 1:
            nshot = shots[wps[j].viewpoint.label]  # type: ignore[union-attr]
            if not nshot.stop and j == i + 1:
                items.extend(_aim_and_speed(wp, wps[j], nshot, enc, placer, speeds))
                roi_for = nshot.label
            elif not nshot.stop:  # a detour: aim now, fly it at the cruise speed, slow down on its last sub-leg
                items.extend(enc.approach(wps[j].viewpoint, placer)[1:])  # type: ignore[arg-type]
                items.extend(speeds.restore())
                roi_for = nshot.label
            elif j == i + 1:
                items.extend(speeds.set(1, speeds.cruise))
        else:
            items.extend(speeds.restore(transit=True))
            items.extend(enc.depart(False))
            roi_for = None
        points.append(PhotoPoint(vp.label, nav_seq, photo_seq, wrap_360(vp.heading_deg),
                                 vp.gimbal_pitch_deg, hold))
    items.extend(_down_over_home(wps, enc, placer, speeds))
    return points


def _down_over_home(wps: tuple[RouteWaypoint, ...], enc: "ArduPilotEncoder", placer: "Placer",
                    speeds: _Speeds) -> list[MissionItem]:
    """A pass-through point over home at :data:`~gcs_planner.routing.stitch.RETURN_ALT`
    when the route returns higher: the way down the take-off's own column at
    :data:`TRANSIT_DN`, where the RTL that follows would descend at WPNAV_SPEED_DN (its
    LAND_SPEED_HIGH 0); the RTL then starts at its RTL_ALT, over home."""
    if not wps:
        return []
    x, y, z = wps[-1].position
    if math.hypot(x, y) > 0.5 or z <= RETURN_ALT + 1.0:
        return []
    lat, lon, alt = placer.place((x, y, RETURN_ALT))
    return speeds.set(3, TRANSIT_DN) + [enc.transit(lat, lon, alt, placer.item_frame)]


def _next_viewpoint(wps: tuple[RouteWaypoint, ...], i: int) -> int | None:
    return next((k for k in range(i + 1, len(wps)) if wps[k].viewpoint is not None), None)


def _brake(frm: RouteWaypoint, to: RouteWaypoint, shot: Shot, enc: "ArduPilotEncoder",
           placer: "Placer", speeds: _Speeds) -> list[MissionItem]:
    """A pass-through point ``shot.brake_m`` before ``to`` on the straight leg, then the slow speed."""
    d = [t - f for t, f in zip(to.position, frm.position)]
    n = sum(c * c for c in d) ** 0.5
    if n <= shot.brake_m:
        return []
    at = tuple(t - c / n * shot.brake_m for t, c in zip(to.position, d))
    lat, lon, alt = placer.place(at)  # type: ignore[arg-type]
    kind, value = leg_speed_item(d, shot.speed)
    return [enc.transit(lat, lon, alt, placer.item_frame)] + speeds.set(kind, value)


def _aim_and_speed(frm: RouteWaypoint, to: RouteWaypoint, shot: Shot, enc: "ArduPilotEncoder",
                   placer: "Placer", speeds: _Speeds, aim: bool = True) -> list[MissionItem]:
    """The ROI of ``to``'s target (with ``aim``) and the speed item of the sub-leg ``frm`` -> ``to``
    (the cruise speed when the sub-leg has a brake point: :func:`_brake` slows it down)."""
    assert to.viewpoint is not None
    out = enc.approach(to.viewpoint, placer)[1:] if aim else []
    if shot.brake_m > 0.0:
        return out + speeds.restore()
    d = [t - f for t, f in zip(to.position, frm.position)]
    kind, value = leg_speed_item(d, shot.speed)
    return out + speeds.set(kind, value)

"""How each photo is taken: stopped and held, or on the move at a speed the blur bound allows.

:func:`plan_capture` decides, per viewpoint of a :class:`~gcs_planner.routing.route.Route`,
whether the vehicle stops there (the ``stop`` mode everywhere: stop, hold, shoot) or
passes through it and shoots on the way (``move``), and at what speed it flies the leg
into a viewpoint it passes. The mission flavours encode that plan
(:mod:`gcs_planner.mission.flavours`), the flight-time model times it, and the DJI
export follows it.

What the real ArduCopter 4.7 does with a pass-through waypoint (hold 0) followed by a
camera item, measured on its SITL (``tools/measure_capture.py``, docs/real-autopilots.md,
"Photos on the move"): the camera item runs in the same loop as the waypoint completes,
and a fast waypoint completes when WPNav's target is halfway through the blend into the
next leg; the photo is within 0.15 m of the waypoint on a straight pass and up to 0.55 m
before / 0.7 m inside it at a 90 degree corner (WPNAV_RADIUS 2 m); the speed at the shot
is at most the lower of the two legs' speed limits (SCurve only blends when the corner
speed is below both), so the leg into a viewpoint is flown at most at that viewpoint's
bound. The speed limit along a leg is WPNav's ``kinematic_limit``: the horizontal limit
over the leg's horizontal share, or the vertical one over its vertical share, whichever
is lower; one DO_CHANGE_SPEED of the leg's dominant axis therefore bounds the speed
along it.

A viewpoint is stopped at where moving would spoil the photo or cannot be flown well:
- its blur bound is below :data:`MIN_MOVE_SPEED` (a close, fine-GSD target);
- the vehicle would have to yaw faster than :data:`MAX_YAW_RATE_DPS` on the leg into it
  to face it on arrival (a large yaw slew), or the gimbal tilt faster than
  :data:`MAX_PITCH_RATE_DPS` (a large gimbal slew);
- the leg into it is a reversal (the path turns back by more than
  :data:`MAX_PASS_TURN_DEG`): WPNav does not blend such a corner, it stops there anyway;
- it is the first viewpoint after a transit (the vehicle's heading on arrival is not
  known: the slew rule takes the worst, a half turn, over the last sub-leg): flown on
  the real SITL, the first photo after the climb was taken 36 deg off its target,
  turning at 60 deg/s;
- the caller's own rule says so (``must_stop``: the framing and line-of-sight margins
  a photo on the move needs, :mod:`gcs_planner.app.capture`).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gcs_planner.geo import wrap_deg
from gcs_planner.mission.flight_time import WpNavParams, landing_s
from gcs_planner.mission.scurve import axis_limit, leg
from gcs_planner.routing.ordering import exit_point, order_viewpoints
from gcs_planner.routing.photo_quality import max_speed_for_blur
from gcs_planner.routing.route import Route, Viewpoint

if TYPE_CHECKING:
    from gcs_planner.config.model import CameraSpec

#: m/s the vehicle descends at on the transit in the move mode (the way down to a tower's
#: first photo point from the crossing altitude, the way down over home before the RTL:
#: :mod:`gcs_planner.mission.move_items`): ArduCopter's own default for a pilot's descent
#: (PILOT_SPEED_DN 0: PILOT_SPEED_UP, 2.5 m/s), in open air; WPNAV_SPEED_DN's 1.5 m/s is
#: set again before a detour at the tower, and a photo leg that descends sets its own
#: (the time model reads whichever is in force). Line-100's sorties descend 20-60 m per
#: tower and 45 m over home
TRANSIT_DN = 2.5
MIN_MOVE_SPEED = 0.3  #: m/s: below this a viewpoint is stopped at (the pass would take longer)
MAX_YAW_RATE_DPS = 30.0  #: deg/s a leg may ask of the vehicle's yaw (ArduCopter ATC_SLEW_YAW: 60)
MAX_PITCH_RATE_DPS = 30.0  #: deg/s a leg may ask of the gimbal's tilt
MAX_PASS_TURN_DEG = 135.0  #: a path turning back more than this at a viewpoint stops there
#: a straight leg at least this long into a passed viewpoint is flown fast to a brake point
#: :data:`BRAKE_M` before it (WPNav brakes from the cruise speed around that point, where
#: the slower leg's DO_CHANGE_SPEED runs), when the cruise speed is 1.5 x the photo's
BRAKE_MIN_LEG_M = 10.0
BRAKE_M = 5.0
SPEED_MARGIN = 0.95  #: the leg speed is this share of the bound (the SITL flew 1.01 x at most)
#: WPNav's defaults the slew rules time the legs with (m/s^2, m/s^3, s): WPNAV_ACCEL, _JERK,
#: ATC_INPUT_TC
LEG_ACCEL, LEG_JERK, LEG_TC = 2.5, 1.0, 0.15

#: (viewpoint, yaw rate at the shot in rad/s) -> the largest speed (m/s) that keeps its photo sharp
SpeedBound = Callable[[Viewpoint, float], float]
#: (viewpoint, the route vertex before it, the one after it; None: not known, the worst
#: case) -> why its photo cannot be taken on the move ("" when it can)
StopRule = Callable[[Viewpoint, "np.ndarray | None", "np.ndarray | None"], str]
#: s a viewpoint stopped at in the move mode holds (the stop mode's hold_s, 2 s by default,
#: when shorter): the ROI has turned the vehicle and tilted the mount on the leg in
MOVE_STOP_HOLD_S = 1.0
ENTRY_SLEW_DEG = 180.0  #: the slew the first viewpoint after a transit is checked for


class CaptureMode(str, enum.Enum):
    """``inspection.capture``: how the photos are taken."""

    STOP = "stop"  #: stop, hold, shoot at every viewpoint (the mode before this one)
    MOVE = "move"  #: pass through and shoot, stopping only where needed
    AUTO = "auto"  #: the faster of the two that keeps every photo usable


@dataclass(frozen=True)
class Shot:
    """How one viewpoint's photo is taken.

    Attributes
    ----------
    label : str
        The viewpoint's label.
    stop : bool
        True: stop, hold ``hold_s`` and shoot (as the ``stop`` mode); False: shoot passing.
    speed : float
        m/s: the largest speed along the leg into it (passing), the route's cruise speed
        when stopping.
    bound : float
        m/s: the blur bound at the shot (inf without a camera model).
    reason : str
        Why it stops ("" when it passes), e.g. "yaw slew 95 deg in 2.1 s".
    brake_m : float
        > 0: the straight leg into it is long, so it is flown at the cruise speed to a
        pass-through point this far before the viewpoint, and at ``speed`` from there.
    """

    label: str
    stop: bool
    speed: float
    bound: float = math.inf
    reason: str = ""
    brake_m: float = 0.0


@dataclass(frozen=True)
class CapturePlan:
    """The capture of every viewpoint of a route, in flight order."""

    mode: CaptureMode
    shots: tuple[Shot, ...]

    def by_label(self) -> dict[str, Shot]:
        """Each shot by its viewpoint's label."""
        return {s.label: s for s in self.shots}

    @property
    def passes(self) -> int:
        """Photos taken on the move."""
        return sum(not s.stop for s in self.shots)

    def summary(self) -> dict[str, object]:
        """What summary.json says of it."""
        return {"mode": self.mode.value, "photos_on_the_move": self.passes,
                "photos_stopped": len(self.shots) - self.passes,
                "stops": [f"{s.label}: {s.reason}" for s in self.shots if s.stop and s.reason]}


def stop_plan(route: Route) -> CapturePlan:
    """Every viewpoint stopped at and held (the ``stop`` mode)."""
    return CapturePlan(CaptureMode.STOP, tuple(
        Shot(v.label, True, route.cruise_speed) for v in route.viewpoints))


def plan_capture(route: Route, mode: CaptureMode | str, bound: SpeedBound | None = None,
                 must_stop: StopRule | None = None) -> CapturePlan:
    """The capture plan of ``route`` in ``mode`` ("auto" is decided by the caller: it plans as "move").

    Parameters
    ----------
    route : the stitched route (viewpoints in flight order).
    mode : "stop", "move" or "auto".
    bound : the blur bound of a viewpoint (m/s at a yaw rate); None: no camera model, every
        leg at the cruise speed (then only the slew and reversal rules stop).
    must_stop : the caller's reason to stop at a viewpoint ("" to pass), checked first.
    """
    mode = CaptureMode(mode)
    if mode is CaptureMode.STOP:
        return stop_plan(route)
    shots: list[Shot] = []
    wps = route.waypoints
    # the stop each leg ends at (its last vertex): a leg into a viewpoint starts at the stop
    # of the leg before it, a viewpoint (a hop or a detour) or a transit corner
    leg_end = {w.leg: w for w in wps}
    for i, w in enumerate(wps):
        vp = w.viewpoint
        if vp is None:
            continue
        start = leg_end.get(w.leg - 1) if i > 0 else None
        prev_vp = start.viewpoint if start is not None else None
        before = np.asarray(wps[i - 1].position, float) if i > 0 else np.asarray(vp.position, float)
        after = np.asarray(wps[i + 1].position, float) if i + 1 < len(wps) else None
        reason = must_stop(vp, before if i > 0 else None, after) if must_stop is not None else ""
        shot = _shot(vp, prev_vp, before, after, route.cruise_speed, bound)
        if reason and not shot.stop:
            shot = Shot(vp.label, True, route.cruise_speed, shot.bound, reason)
        shots.append(shot)
    return CapturePlan(mode, tuple(shots))


def _shot(vp: Viewpoint, prev: Viewpoint | None, before: np.ndarray, after: np.ndarray | None,
          cruise: float, bound: SpeedBound | None) -> Shot:
    here = np.asarray(vp.position, float)
    d_in = here - before
    # translation alone: the ROI turns the camera with the target, which only lessens its smear
    v_max = float(bound(vp, 0.0)) if bound is not None else math.inf
    speed = min(cruise, SPEED_MARGIN * v_max)
    if v_max < MIN_MOVE_SPEED:
        return Shot(vp.label, True, cruise, v_max, f"blur bound {v_max:.2f} m/s < {MIN_MOVE_SPEED} m/s")
    if after is not None and _turn_deg(d_in, after - here) > MAX_PASS_TURN_DEG:
        return Shot(vp.label, True, cruise, v_max, f"path turns back {_turn_deg(d_in, after - here):.0f} deg")
    t = leg_seconds(d_in, speed)
    if prev is None:  # entering from a transit: the heading on arrival is not known
        if ENTRY_SLEW_DEG > MAX_YAW_RATE_DPS * t:
            return Shot(vp.label, True, cruise, v_max, f"first after a transit: yaw slew up to "
                        f"{ENTRY_SLEW_DEG:.0f} deg in {t:.1f} s")
    else:
        dyaw = abs(wrap_deg(vp.heading_deg - prev.heading_deg))
        dpitch = abs(vp.gimbal_pitch_deg - prev.gimbal_pitch_deg)
        if dyaw > MAX_YAW_RATE_DPS * t:
            return Shot(vp.label, True, cruise, v_max, f"yaw slew {dyaw:.0f} deg in {t:.1f} s")
        if dpitch > MAX_PITCH_RATE_DPS * t:
            return Shot(vp.label, True, cruise, v_max, f"gimbal slew {dpitch:.0f} deg in {t:.1f} s")
    brake = BRAKE_M if (float(np.linalg.norm(d_in)) >= BRAKE_MIN_LEG_M and cruise >= 1.5 * speed) else 0.0
    return Shot(vp.label, False, speed, v_max, brake_m=brake)


def _turn_deg(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na <= 1e-9 or nb <= 1e-9:
        return 0.0
    return math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b) / (na * nb)))))


def leg_seconds(d: np.ndarray | Sequence[float], speed: float, up: float = 2.5, dn: float = 1.5) -> float:
    """Rest-to-rest S-curve seconds of a straight leg ``d`` (ENU m) at ``speed`` (WPNav defaults)."""
    d = np.asarray(d, float)
    h, dz = float(np.hypot(d[0], d[1])), float(d[2])
    length = math.hypot(h, dz)
    if length <= 1e-9:
        return 0.0
    v = axis_limit(h, dz, speed, up, dn)
    a = axis_limit(h, dz, LEG_ACCEL, 1.0, 1.0)
    return leg(length, v, a, LEG_JERK, LEG_TC).duration


def leg_speed_item(d: np.ndarray | Sequence[float], speed: float) -> tuple[int, float]:
    """(DO_CHANGE_SPEED type, m/s) that bounds the speed along leg ``d`` by ``speed``.

    WPNav's limit along a leg is min(xy / h, up / z) (h, z: the leg's horizontal and
    vertical shares), so the dominant axis alone bounds it: a horizontal leg gets the
    ground speed (type 1) ``speed * h``, a vertical one the climb (2) or descent (3)
    speed ``speed * |z|``.
    """
    d = np.asarray(d, float)
    n = float(np.linalg.norm(d))
    if n <= 1e-9:
        return 1, speed
    h, z = float(np.hypot(d[0], d[1])) / n, float(d[2]) / n
    if h >= abs(z):
        return 1, max(0.05, speed * h)
    return (2 if z > 0 else 3), max(0.05, speed * abs(z))



#: a blocked straight segment (the leg needs a detour): priced as this many times its
#: length plus :data:`BLOCKED_EXTRA_M`, the ordering's metres rule, in seconds
BLOCKED_FACTOR, BLOCKED_EXTRA_M = 3.0, 10.0
#: and its seconds times this: a detour is a chain of short legs through pass-through
#: vertices, climbing over cross-arms (the single-tower site's 9 detours took 1.4-2.5 x
#: the seconds of one straight leg of that length in the flight-time model)
BLOCKED_TIME_FACTOR = 4.0
#: m above home the exit point stands (routing.stitch.RETURN_ALT): the landing is priced from
#: the return point's height above home
RETURN_ALT_GUESS = 15.0
STOP_EXTRA_S = 0.5  #: the settling before a stop counts (flight_time.WpNavParams.stop_extra_s)
#: s a bend of a bent leg adds: its pass-through corner (flight_time.WpNavParams.transit_extra_s)
#: and the slower corner itself
BEND_S = 0.5


@dataclass(frozen=True)
class TimeCosts:
    """What the flight-time order of one tower's viewpoints is computed from.

    ``leg[a, b]``: seconds of the rest-to-rest S-curve leg a -> b (index 0 = the entry
    point, i + 1 = viewpoint i) at the speed b is flown into; ``ramp[a, b]``: one of its
    speed ramps (s), the overlap a pass-through saves; ``hold[b]``: b's hold plus the
    settling when it is stopped at; ``slew_stop[a, b]``: the yaw or gimbal slew a -> b
    is too fast for the leg, so b is stopped at.
    """

    leg: np.ndarray
    ramp: np.ndarray
    hold: np.ndarray
    slew_stop: np.ndarray
    pts: np.ndarray
    moving: bool
    #: s from ending at each matrix index: the return over home and the landing from there
    #: (zeros: the tour ends anywhere)
    exit: np.ndarray | None = None

    def sequence_s(self, order: Sequence[int]) -> float:
        """Seconds of entry -> order[0] + 1 -> ... (``order`` indexes viewpoints)."""
        tour = np.array([0] + [i + 1 for i in order])
        if len(tour) < 2:
            return 0.0
        a, c = tour[:-1], tour[1:]
        total = float(self.leg[a, c].sum())
        if self.exit is not None:
            total += float(self.exit[tour[-1]])
        if not self.moving:
            return total + float(self.hold[c].sum())
        stop = self.slew_stop[a, c].copy()
        # a viewpoint where the path turns back more than MAX_PASS_TURN_DEG stops too
        if len(tour) > 2:
            u = self.pts[tour[1:-1]] - self.pts[tour[:-2]]
            w = self.pts[tour[2:]] - self.pts[tour[1:-1]]
            nu, nw = np.linalg.norm(u, axis=1), np.linalg.norm(w, axis=1)
            cos = np.einsum("ij,ij->i", u, w) / np.maximum(nu * nw, 1e-12)
            stop[:-1] |= cos < math.cos(math.radians(MAX_PASS_TURN_DEG))
            passing = ~stop[:-1]
            # a pass saves the overlap of the ramps either side of it
            saved = np.minimum(self.ramp[tour[:-2], tour[1:-1]], self.ramp[tour[1:-1], tour[2:]])
            total -= float(saved[passing].sum())
        return total + float(self.hold[c][stop].sum())

    def sequences_s(self, orders: np.ndarray) -> np.ndarray:
        """:meth:`sequence_s` of each row of ``orders`` (k, n) at once.

        Equal to it up to rounding (the masked sums add zeros, which regroups numpy's
        pairwise sums): a screen, not a price (:func:`_improve` prices what it keeps
        with :meth:`sequence_s`)."""
        orders = np.asarray(orders, int)
        tour = np.concatenate([np.zeros((len(orders), 1), int), orders + 1], axis=1)
        if tour.shape[1] < 2:
            return np.zeros(len(orders))
        a, c = tour[:, :-1], tour[:, 1:]
        total = self.leg[a, c].sum(axis=1)
        if self.exit is not None:
            total = total + self.exit[tour[:, -1]]
        if not self.moving:
            return total + self.hold[c].sum(axis=1)
        stop = self.slew_stop[a, c].copy()
        if tour.shape[1] > 2:
            p0, p1, p2 = self.pts[tour[:, :-2]], self.pts[tour[:, 1:-1]], self.pts[tour[:, 2:]]
            u, w = p1 - p0, p2 - p1
            nu, nw = np.linalg.norm(u, axis=2), np.linalg.norm(w, axis=2)
            cos = np.einsum("kij,kij->ki", u, w) / np.maximum(nu * nw, 1e-12)
            stop[:, :-1] |= cos < math.cos(math.radians(MAX_PASS_TURN_DEG))
            saved = np.minimum(self.ramp[tour[:, :-2], tour[:, 1:-1]], self.ramp[tour[:, 1:-1], tour[:, 2:]])
            total = total - np.where(~stop[:, :-1], saved, 0.0).sum(axis=1)
        return total + np.where(stop, self.hold[c], 0.0).sum(axis=1)


def time_costs(start: np.ndarray, viewpoints: Sequence[Viewpoint], path_of: "Callable | None",
               mode: CaptureMode | str, cruise: float, bound: SpeedBound | None = None,
               exit: "Sequence[float] | None" = None, must_stop: StopRule | None = None,
               climb_z: float | None = None) -> TimeCosts:
    """The :class:`TimeCosts` of a tower's viewpoints entered from ``start``.

    ``path_of(a, b)`` (:data:`gcs_planner.routing.ordering.LegPath`) is the path a leg is
    flown along without a search: a leg is timed along it (the straight segment, or the
    bent one the leg planner flies, with :data:`BEND_S` per bend); where it is None (the
    leg needs a search around the steel) the leg is priced at 3 x its length + 10 m (the
    metres order's rule) and :data:`BLOCKED_TIME_FACTOR` times its seconds. None: every
    leg straight.

    The way in is timed as the route flies it (:mod:`gcs_planner.routing.stitch`): level
    from ``start`` (the transit altitude) to over the first viewpoint, then straight
    down (or up) to it; priced as one slanted leg, a descent of 50 m at 1.5 m/s hid in a
    400 m crossing and line-100's sorties entered their towers at the bottom. ``climb_z``
    (the next crossing's transit altitude) prices the climb over the last viewpoint to it.
    """
    mode = CaptureMode(mode)
    moving = mode is not CaptureMode.STOP
    pts = np.vstack([np.asarray(start, float)[None, :]] + [np.asarray(v.position, float)[None, :]
                                                          for v in viewpoints])
    n = len(pts)
    v_in = [cruise] + [min(cruise, SPEED_MARGIN * bound(v, 0.0)) if (moving and bound) else cruise
                       for v in viewpoints]
    leg_s, ramp_s, slew = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n), bool)
    always = [False] + [bool(must_stop(v, None, None)) if (moving and must_stop) else False
                        for v in viewpoints]
    for a in range(n):
        for c in range(1, n):
            if a == c:
                continue
            if a == 0:
                leg_s[0, c], ramp_s[0, c], lg_t = _entry_leg(pts[0], pts[c], path_of, v_in[c], cruise, moving)
                slew[0, c] = moving and (always[c] or _must_stop(viewpoints[c - 1], None, lg_t, v_in[c]))
                continue
            d = pts[c] - pts[a]
            path = path_of(pts[a], pts[c]) if path_of is not None else np.vstack([pts[a], pts[c]])
            blocked = path is None
            bends = 0
            if blocked:
                d = d * BLOCKED_FACTOR + d / (np.linalg.norm(d) or 1.0) * BLOCKED_EXTRA_M
            else:
                bends = len(path) - 2
                straight = float(np.linalg.norm(d))
                if bends and straight > 1e-9:  # timed as one leg of the bent path's length
                    d = d * (float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) / straight)
            speed = v_in[c]
            up, dn = (min(2.5, speed), min(1.5, speed)) if moving else (2.5, 1.5)
            lg = _leg(d, speed, up, dn)
            leg_s[a, c] = lg.duration * (BLOCKED_TIME_FACTOR if blocked else 1.0) + BEND_S * bends
            ramp_s[a, c] = 0.0 if blocked else lg.ramp.duration
            slew[a, c] = moving and (always[c] or _must_stop(
                viewpoints[c - 1], viewpoints[a - 1] if a > 0 else None, lg.duration, speed))
    hold = np.array([0.0] + [(min(v.hold_s, MOVE_STOP_HOLD_S) if moving else v.hold_s) + STOP_EXTRA_S
                             for v in viewpoints])
    return TimeCosts(leg_s, ramp_s, hold, slew, pts, moving, _exit_s(pts, exit, path_of, cruise, climb_z))


def _entry_leg(start: np.ndarray, vp: np.ndarray, path_of: "Callable | None", speed: float,
               cruise: float, moving: bool) -> tuple[float, float, float]:
    """(seconds, ramp seconds of the last sub-leg, its seconds) of the way in to ``vp``:
    level at ``start``'s height to over it at the cruise speed, then vertically to it at
    the speed it is flown into (blocked: priced as a blocked leg)."""
    over = np.array([vp[0], vp[1], start[2]])
    level = _leg(over - start, cruise, 2.5, 1.5).duration if np.linalg.norm(over - start) > 1e-9 else 0.0
    d = vp - over
    if float(np.linalg.norm(d)) <= 1e-9:
        return level, 0.0, 0.0
    blocked = path_of is not None and path_of(over, vp) is None
    if blocked:
        d = d * BLOCKED_FACTOR + d / (np.linalg.norm(d) or 1.0) * BLOCKED_EXTRA_M
    # moving: the way down is flown at the transit descent (a first point stopped at) or the
    # photo's own speed item (passed)
    up, dn = (min(2.5, speed), min(TRANSIT_DN, speed)) if moving else (2.5, 1.5)
    lg = _leg(d, speed, up, dn)
    down = lg.duration * (BLOCKED_TIME_FACTOR if blocked else 1.0)
    return level + down, 0.0 if blocked else lg.ramp.duration, lg.duration


def _exit_s(pts: np.ndarray, exit: "Sequence[float] | None", path_of: "Callable | None",
            cruise: float, climb_z: float | None = None) -> np.ndarray | None:
    """Seconds of the return from each point to over home and of the landing from there,
    or (``climb_z``) of the climb over each point to the next crossing's altitude."""
    if exit is None and climb_z is None:
        return None
    if exit is None:
        return np.array([_leg(np.array([0.0, 0.0, climb_z - p[2]]), cruise, 2.5, 1.5).duration
                         if climb_z - p[2] > 1e-9 else 0.0 for p in pts])
    out = np.zeros(len(pts))
    for k, p in enumerate(pts):
        end = exit_point(p, exit)
        d = end - p
        path = path_of(p, end) if path_of is not None else np.vstack([p, end])
        if path is None:
            d = d * BLOCKED_FACTOR + d / (np.linalg.norm(d) or 1.0) * BLOCKED_EXTRA_M
        t = _leg(d, cruise, 2.5, 1.5).duration if np.linalg.norm(d) > 1e-9 else 0.0
        out[k] = t + landing_s(WpNavParams(), float(end[2] - exit[2]) + RETURN_ALT_GUESS)
    return out


def order_by_time(costs: TimeCosts, max_rounds: int = 8, starts: Sequence[Sequence[int]] = ()) -> list[int]:
    """The fastest of the local searches (2-opt and single-point moves on
    :meth:`TimeCosts.sequence_s`) from the nearest neighbour on leg seconds and from each
    order of ``starts`` (e.g. the metres order: the searches end in different local optima)."""
    n = len(costs.pts) - 1
    if n == 0:
        return []
    left, here, order = set(range(1, n + 1)), 0, []
    while left:
        nxt = min(left, key=lambda c: (costs.leg[here, c] + costs.hold[c], c))
        order.append(nxt - 1)
        left.remove(nxt)
        here = nxt
    found = [_improve(costs, list(o), max_rounds) for o in [order, *starts] if sorted(o) == list(range(n))]
    return min(found, key=lambda o: (costs.sequence_s(o), o))


#: s: the screen's candidates within this of an improvement are priced exactly (the
#: batched sums differ from :meth:`TimeCosts.sequence_s` by ~1e-12 s)
SCREEN_TOL_S = 1e-7


def _improve(costs: TimeCosts, order: list[int], max_rounds: int) -> list[int]:
    """First-improvement 2-opt and or-opt on :meth:`TimeCosts.sequence_s`.

    Each sweep over the second index is screened in one batch (:meth:`TimeCosts.sequences_s`)
    and only the candidates the screen passes are priced one by one, in order; the first
    that improves is taken and the sweep goes on from the next index with the new order,
    as a one-by-one search would: the same order comes out, ~10x sooner (tests/test_capture.py
    checks it against the one-by-one search)."""
    n = len(order)
    best = costs.sequence_s(order)
    pos = np.arange(n)[None, :]
    for _ in range(max_rounds):
        improved = False
        for i in range(n - 1):
            j0 = i + 1
            while j0 < n:
                js = np.arange(j0, n)[:, None]
                flip = (pos >= i) & (pos <= js)  # 2-opt: reverse order[i..j]
                j_hit, order, best = _first_better(costs, order, best, np.where(flip, i + js - pos, pos), js)
                if j_hit is None:
                    break
                improved, j0 = True, j_hit + 1
        for i in range(n):  # or-opt: move one point elsewhere
            j0 = 0
            while j0 < n:
                js = np.array([j for j in range(j0, n) if j != i])[:, None]
                if js.size == 0:
                    break
                q = np.where(pos < js, pos, pos - 1)  # order without i, then i put in at j
                src = np.where(pos == js, i, np.where(q < i, q, q + 1))
                j_hit, order, best = _first_better(costs, order, best, src, js)
                if j_hit is None:
                    break
                improved, j0 = True, j_hit + 1
        if not improved:
            break
    return order


def _first_better(costs: TimeCosts, order: list[int], best: float, index: np.ndarray,
                  js: np.ndarray) -> tuple[int | None, list[int], float]:
    """(its j, it, its seconds) of the first candidate ``order[index[k]]`` that beats ``best``
    by 1e-6 s, else (None, order, best)."""
    cands = np.asarray(order)[index]
    screen = costs.sequences_s(cands)
    for k in np.flatnonzero(screen < best - 1e-6 + SCREEN_TOL_S):
        cand = cands[k].tolist()
        c = costs.sequence_s(cand)
        if c < best - 1e-6:
            return int(js[k, 0]), cand, c
    return None, order, best


def _leg(d: np.ndarray, speed: float, up: float, dn: float):  # noqa: ANN202
    h, dz = float(np.hypot(d[0], d[1])), float(d[2])
    length = math.hypot(h, dz)
    v = axis_limit(h, dz, speed, up, dn)
    a = axis_limit(h, dz, LEG_ACCEL, 1.0, 1.0)
    return leg(length, v, a, LEG_JERK, LEG_TC)


def _must_stop(vp: Viewpoint, prev: Viewpoint | None, t: float, speed: float) -> bool:
    if speed < MIN_MOVE_SPEED:
        return True
    if prev is None:
        return ENTRY_SLEW_DEG > MAX_YAW_RATE_DPS * t
    dyaw = abs(wrap_deg(vp.heading_deg - prev.heading_deg))
    return dyaw > MAX_YAW_RATE_DPS * t or abs(vp.gimbal_pitch_deg - prev.gimbal_pitch_deg) > MAX_PITCH_RATE_DPS * t


def blur_bound(camera: "CameraSpec", max_blur_px: float) -> SpeedBound:
    """The :data:`SpeedBound` of ``camera``: the worst-case blur (speed and yaw rate added,
    :func:`gcs_planner.routing.photo_quality.max_speed_for_blur`) at the camera-to-target
    distance stays at most ``max_blur_px``."""
    def bound(vp: Viewpoint, yaw_rate_rad_s: float) -> float:
        d = float(np.linalg.norm(np.asarray(vp.target_point, float) - np.asarray(vp.position, float)))
        return max_speed_for_blur(camera, max(d, 0.1), max_blur_px, yaw_rate_rad_s)
    return bound


def orderer(mode: CaptureMode | str, cruise: float, bound: SpeedBound | None = None,  # noqa: ANN201
            must_stop: StopRule | None = None):
    """The viewpoint order of :mod:`gcs_planner.routing.stitch` (an ``OrderFn``) by flight seconds."""
    move = CaptureMode(mode) is not CaptureMode.STOP

    def order(start: np.ndarray, viewpoints: Sequence[Viewpoint], path_of: "Callable | None",
              exit: "Sequence[float] | None" = None, climb_z: float | None = None) -> list[int]:
        costs = time_costs(start, viewpoints, path_of, CaptureMode.MOVE if move else CaptureMode.STOP,
                           cruise, bound, exit, must_stop, climb_z)
        metres = order_viewpoints(start, np.array([v.position for v in viewpoints], float).reshape(-1, 3),
                                  path_of=path_of, exit=exit)
        return order_by_time(costs, starts=[metres])
    return order

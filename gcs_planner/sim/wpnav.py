"""Position-target generation along straight legs, like ArduPilot's WPNAV.

A leg that starts and ends at rest follows ArduCopter's jerk-limited S-curve
(:mod:`gcs_planner.mission.scurve`, WPNAV_JERK and ATC_INPUT_TC on top of the speed and
acceleration limits), so that short legs between photo points take as long as on the
real firmware. Other legs (entered moving, or ending in a corner that may be cut) use a
trapezoidal speed profile: the target accelerates at the leg's acceleration, cruises at
the leg's speed (the horizontal and vertical limits WPNAV_SPEED, WPNAV_SPEED_UP / DN
projected on the leg), and brakes so that it arrives at the destination with the leg's
end speed; it waits for a vehicle that lags by more than a leash. The controller gets
position, velocity and acceleration feed-forward.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from gcs_planner.mission.scurve import Profile, leg

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class NavLimits:
    """Speed and acceleration limits of a leg (SI)."""

    speed_xy: float = 10.0  # m/s, WPNAV_SPEED
    speed_up: float = 2.5  # m/s, WPNAV_SPEED_UP
    speed_dn: float = 1.5  # m/s, WPNAV_SPEED_DN
    accel_xy: float = 2.5  # m/s^2, WPNAV_ACCEL
    accel_z: float = 1.0  # m/s^2, WPNAV_ACCEL_Z
    leash: float = 3.0  # m, largest lead of the target over the vehicle
    jerk: float = 1.0  # m/s^3, WPNAV_JERK
    input_tc: float = 0.15  # s, ATC_INPUT_TC (rise time of the jerk)


class NavState(enum.Enum):
    """What the target is doing."""

    HOLD = "hold"  #: fixed point
    LEG = "leg"  #: moving along a leg
    DESCEND = "descend"  #: fixed horizontal point, sinking at a given rate


def _leg_limit(u: Vec, xy: float, up: float, dn: float) -> float:
    """Largest speed (or acceleration) along unit vector ``u`` under per-axis limits."""
    h = math.hypot(u[0], u[1])
    lim = xy / h if h > 1e-6 else math.inf
    if abs(u[2]) > 1e-6:
        lim = min(lim, (up if u[2] > 0 else dn) / abs(u[2]))
    return lim


def corner_speed(u1: Vec, u2: Vec, v: float, dv: float) -> float:
    """Speed at which a target may turn from direction ``u1`` to ``u2``.

    The target's velocity jumps by ``2 v sin(theta / 2)`` at the corner; this keeps the
    jump at most ``dv`` (and stops for turns of 90 degrees or more).
    """
    c = max(-1.0, min(1.0, u1[0] * u2[0] + u1[1] * u2[1] + u1[2] * u2[2]))
    if c <= 1e-9:
        return 0.0
    half = math.sin(0.5 * math.acos(c))
    return v if half < 1e-9 else min(v, dv / (2.0 * half))


class WpNav:
    """The moving position target."""

    def __init__(self) -> None:
        self.state = NavState.HOLD
        self.pos: Vec = (0.0, 0.0, 0.0)
        self.vel: Vec = (0.0, 0.0, 0.0)
        self.acc: Vec = (0.0, 0.0, 0.0)
        self.origin: Vec = self.pos
        self.dest: Vec = self.pos
        self.unit: Vec = (0.0, 0.0, 0.0)
        self.length = 0.0
        self.s = 0.0  # m along the leg
        self.v = 0.0  # m/s along the leg
        self.v_end = 0.0
        self.limits = NavLimits()
        self.sink_rate = 0.0
        self._profile: Profile | None = None  # S-curve of a rest-to-rest leg
        self._t = 0.0  # s into the profile
        self._cut = 0.0  # s before the profile's end at which the leg counts as done
        self._carry_in = 0.0  # s into its profile the next leg starts (a cut leg's overlap)

    def hold(self, pos: Vec) -> None:
        """Hold a fixed point."""
        self._profile, self._carry_in = None, 0.0
        self.state = NavState.HOLD
        self.pos = self.dest = tuple(pos)  # type: ignore[assignment]
        self.vel = self.acc = (0.0, 0.0, 0.0)
        self.v = 0.0

    def descend(self, pos: Vec, rate: float) -> None:
        """Hold ``pos`` horizontally and sink from its height at ``rate`` m/s."""
        self.hold(pos)
        self.state = NavState.DESCEND
        self.sink_rate = rate

    def start_leg(self, dest: Vec, limits: NavLimits, v_end: float = 0.0,
                  origin: Vec | None = None, delay: float = 0.0, cut: float = 0.0) -> None:
        """Move the target from ``origin`` (default: where it is) to ``dest``.

        ``delay`` (s) holds a rest-to-rest leg's target at its origin first (take-off
        spool-up). ``cut`` (s) makes an S-curve leg count as done that long before its end
        and the next leg start that far into its own S-curve: WPNav's fast waypoint, whose
        braking overlaps the next leg's acceleration (the overlap is twice ``cut``).
        """
        carry, self._carry_in = self._carry_in, 0.0
        o = tuple(origin) if origin is not None else self.pos
        d = (dest[0] - o[0], dest[1] - o[1], dest[2] - o[2])
        n = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
        unit = (d[0] / n, d[1] / n, d[2] / n) if n > 1e-9 else (0.0, 0.0, 0.0)
        # Keep the part of the current speed that lies along the new leg.
        keep = self.v * max(0.0, sum(a * b for a, b in zip(self.unit, unit)))
        self.state = NavState.LEG
        self.origin, self.dest, self.unit, self.length = o, tuple(dest), unit, n  # type: ignore[assignment]
        self.s, self.v, self.v_end, self.limits = 0.0, keep, v_end, limits
        self.pos = o  # type: ignore[assignment]
        self._profile, self._t, self._cut = None, (carry if carry > 0.0 else -max(0.0, delay)), cut
        if (keep < 1e-3 or carry > 0.0) and v_end <= 0.0 and n > 1e-6:
            accel = _leg_limit(unit, limits.accel_xy, limits.accel_z, limits.accel_z)
            self._profile = Profile(leg(n, self.leg_speed, accel, limits.jerk, limits.input_tc), n)

    @property
    def leg_speed(self) -> float:
        """Cruise speed along the current leg, m/s."""
        L = self.limits
        return _leg_limit(self.unit, L.speed_xy, L.speed_up, L.speed_dn)

    @property
    def leg_done(self) -> bool:
        """True when the target has reached the destination of its leg."""
        return self.state is not NavState.LEG or self.s >= self.length

    def update(self, dt: float, vehicle: Vec) -> None:
        """Advance the target by ``dt`` s; ``vehicle`` is the vehicle's position."""
        if self.state is NavState.DESCEND:
            z = max(-1.0, self.pos[2] - self.sink_rate * dt)
            self.pos, self.vel = (self.pos[0], self.pos[1], z), (0.0, 0.0, -self.sink_rate)
            return
        if self.state is not NavState.LEG or self.s >= self.length:
            self.vel = self.acc = (0.0, 0.0, 0.0)
            return
        if self._profile is not None:
            self._follow_profile(dt, vehicle)
        else:
            self._advance(dt, vehicle)

    def _follow_profile(self, dt: float, vehicle: Vec) -> None:
        # Like WPNav's track time scaling: the profile's clock slows, and stops, while the
        # vehicle lags the target by half a leash to a whole leash.
        lag = math.dist(vehicle, self.pos)
        leash = self.limits.leash
        scale = min(1.0, max(0.0, 2.0 * (leash - lag) / leash)) if leash > 0 else 1.0
        self._t += dt * scale
        s, v, a = self._profile.at(self._t)  # type: ignore[union-attr]
        v, a = v * scale, a * scale
        if s >= self.length - 1e-9:  # interpolation round-off must not leave a creeping target
            s, v, a = self.length, 0.0, 0.0
        u, o = self.unit, self.origin
        self.s, self.v = s, v
        self.pos = (o[0] + u[0] * s, o[1] + u[1] * s, o[2] + u[2] * s)
        if self._cut > 0.0 and self._t >= self._profile.duration - self._cut:  # type: ignore[union-attr]
            self.s, self._carry_in = self.length, self._cut  # done: the next leg takes over
        self.vel = (u[0] * v, u[1] * v, u[2] * v)
        self.acc = (u[0] * a, u[1] * a, u[2] * a)

    def _advance(self, dt: float, vehicle: Vec) -> None:
        L, u = self.limits, self.unit
        vmax = self.leg_speed
        amax = _leg_limit(u, L.accel_xy, L.accel_z, L.accel_z)
        # Brake so that the target stops at most a leash ahead of a lagging vehicle.
        lag = math.dist(vehicle, self.pos)
        vmax = min(vmax, math.sqrt(2.0 * amax * max(0.0, L.leash - lag)))
        rem = self.length - self.s
        v_end = min(self.v_end, self.leg_speed)
        v_brake = math.sqrt(v_end * v_end + 2.0 * amax * max(0.0, rem - self.v * dt))
        v_new = max(0.0, min(self.v + amax * dt, vmax, v_brake))
        v_new = max(v_new, self.v - amax * dt)
        a = (v_new - self.v) / dt
        self.s = min(self.length, self.s + 0.5 * (self.v + v_new) * dt)
        self.v = v_new
        if self.s >= self.length:
            self.v = min(self.v, v_end)
        s, o = self.s, self.origin
        self.pos = (o[0] + u[0] * s, o[1] + u[1] * s, o[2] + u[2] * s)
        self.vel = (u[0] * self.v, u[1] * self.v, u[2] * self.v)
        self.acc = (u[0] * a, u[1] * a, u[2] * a)

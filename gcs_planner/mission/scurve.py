"""Jerk-limited (S-curve) straight legs, the kinematics of ArduCopter's WPNav.

ArduCopter 4.x moves its position target along each leg with a profile whose jerk is a
raised-cosine pulse: the jerk ramps to at most ``jerk`` in ``tj`` seconds (the snap
limit, ``jerk * pi / (2 * ATC_INPUT_TC)``, makes ``tj`` = ATC_INPUT_TC), holds, and
ramps back; acceleration is limited to ``accel`` and speed to ``speed``. A rest-to-rest
leg is two mirror-image speed ramps with a cruise between them. Every acceleration
pulse here is symmetric in time, so the speed during a ramp is point-symmetric about its
midpoint: a ramp to peak speed ``v`` lasting ``T`` covers exactly ``v * T / 2``. That
gives closed forms for everything the flight-time model needs.

Notation: one ramp = jerk pulse (rise ``tj``, hold ``t2``, fall ``tj``), acceleration
hold ``t4``, mirror jerk pulse. Its peak acceleration is ``jm * (tj + t2)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Ramp:
    """One speed ramp from rest to ``peak_speed`` (or back).

    Attributes
    ----------
    duration : float
        Seconds.
    peak_speed : float
        m/s at its end.
    distance : float
        Metres covered.
    tj, jm, t2, t4 : float
        Jerk rise time (s), peak jerk (m/s^3), jerk hold (s) and acceleration hold (s).
    """

    duration: float
    peak_speed: float
    distance: float
    tj: float = 0.0
    jm: float = 0.0
    t2: float = 0.0
    t4: float = 0.0

    def jerk(self, t: np.ndarray) -> np.ndarray:
        """Jerk (m/s^3) at times ``t`` (s) from the ramp's start (zero outside it)."""
        t = np.asarray(t, float)
        pulse = 2.0 * self.tj + self.t2
        return self._pulse(t) - self._pulse(t - pulse - self.t4)

    def _pulse(self, t: np.ndarray) -> np.ndarray:
        tj, jm, t2 = self.tj, self.jm, self.t2
        if tj <= 0.0:
            return np.zeros_like(t)
        rise = 0.5 * jm * (1.0 - np.cos(np.pi * t / tj))
        fall = 0.5 * jm * (1.0 + np.cos(np.pi * (t - tj - t2) / tj))
        return np.where(t < 0.0, 0.0, np.where(t < tj, rise, np.where(
            t < tj + t2, jm, np.where(t < 2.0 * tj + t2, fall, 0.0))))


@dataclass(frozen=True)
class Leg:
    """A rest-to-rest straight leg.

    Attributes
    ----------
    duration : float
        Seconds from start to stop.
    ramp : Ramp
        Its acceleration ramp (the braking ramp mirrors it).
    cruise_s : float
        Seconds at the peak speed between the ramps.
    """

    duration: float
    ramp: Ramp
    cruise_s: float


def axis_limit(horizontal: float, vertical: float, xy: float, up: float, down: float) -> float:
    """Largest speed (or acceleration) along a leg under per-axis limits.

    Parameters
    ----------
    horizontal, vertical : float
        The leg's horizontal length and its signed height change (m).
    xy, up, down : float
        The horizontal, climbing and descending limits (positive).
    """
    n = math.hypot(horizontal, vertical)
    if n <= 0.0:
        return 0.0
    h, z = horizontal / n, vertical / n
    lim = xy / h if h > 1e-9 else math.inf
    if abs(z) > 1e-9:
        lim = min(lim, (up if z > 0 else down) / abs(z))
    return lim


def _ramp_from(tj: float, jm: float, t2: float, t4: float) -> Ramp:
    accel = jm * (tj + t2)
    pulse = 2.0 * tj + t2
    duration = 2.0 * pulse + t4
    speed = accel * (pulse + t4)
    return Ramp(duration, speed, 0.5 * speed * duration, tj, jm, t2, t4)


def _pulse_for_length(tj: float, jerk: float, half: float) -> float:
    """Pulse length P (no acceleration hold) whose ramp covers ``half``: jerk (P - tj) P^2 = half."""
    lo, hi = tj, tj + max(1.0, (half / jerk) ** (1.0 / 3.0) + 1.0)
    while jerk * (hi - tj) * hi * hi < half:
        hi *= 2.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if jerk * (mid - tj) * mid * mid < half:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def ramp(speed: float, accel: float, jerk: float, tj0: float, half: float) -> Ramp:
    """The fastest ramp from rest to at most ``speed`` within ``half`` metres.

    Parameters
    ----------
    speed, accel, jerk : float
        Limits along the leg (m/s, m/s^2, m/s^3).
    tj0 : float
        Rise time of the jerk pulse at full jerk (s): ATC_INPUT_TC.
    half : float
        Half the leg's length (m): a stop must fit in the other half.
    """
    if min(speed, accel, jerk, half) <= 0.0:
        return Ramp(0.0, 0.0, 0.0)
    snap = jerk * math.pi / (2.0 * tj0)
    # Full jerk: the peak acceleration allowed by the speed (a^2/j + a tj = v, no hold),
    # by the length, and by the limit itself.
    a_speed = 0.5 * jerk * (-tj0 + math.sqrt(tj0 * tj0 + 4.0 * speed / jerk))
    a_length = jerk * (_pulse_for_length(tj0, jerk, half) - tj0)
    a = min(accel, a_speed, a_length)
    if a >= jerk * tj0:
        t2 = a / jerk - tj0
        r = _ramp_from(tj0, jerk, t2, 0.0)
        if a < accel - 1e-9:
            return r  # speed- or length-limited before the acceleration limit
        # Acceleration limited: hold it while speed and length allow.
        pulse = 2.0 * tj0 + t2
        t4_speed = max(0.0, speed / a - pulse)
        # a (P + t4)(2P + t4) / 2 = half  ->  t4^2 + 3P t4 + 2P^2 - 2 half / a = 0
        c = 2.0 * pulse * pulse - 2.0 * half / a
        t4_length = max(0.0, 0.5 * (-3.0 * pulse + math.sqrt(9.0 * pulse * pulse - 4.0 * c)))
        return _ramp_from(tj0, jerk, t2, min(t4_speed, t4_length))
    # Short or slow legs: a pure raised-cosine pulse with shorter rise and lower jerk.
    tj = min(tj0, (half * math.pi / (8.0 * snap)) ** 0.25,
             (speed * math.pi / (4.0 * snap)) ** (1.0 / 3.0), math.sqrt(accel * math.pi / (2.0 * snap)))
    jm = 2.0 * snap * tj / math.pi
    return _ramp_from(tj, jm, 0.0, 0.0)


def leg(length: float, speed: float, accel: float, jerk: float, tj0: float) -> Leg:
    """A rest-to-rest leg of ``length`` m under the limits along it."""
    if length <= 0.0:
        return Leg(0.0, Ramp(0.0, 0.0, 0.0), 0.0)
    r = ramp(speed, accel, jerk, tj0, 0.5 * length)
    cruise = max(0.0, (length - 2.0 * r.distance) / r.peak_speed) if r.peak_speed > 0 else 0.0
    return Leg(2.0 * r.duration + cruise, r, cruise)


class Profile:
    """Position, speed and acceleration along a rest-to-rest leg as functions of time.

    The ramp is integrated once on a fine grid (``dt``) and interpolated; the braking
    ramp is the acceleration ramp run backwards from the leg's end.
    """

    def __init__(self, lg: Leg, length: float, dt: float = 1e-3) -> None:
        self.leg, self.length = lg, length
        r = lg.ramp
        n = max(2, int(math.ceil(r.duration / dt)) + 1)
        self._t = np.linspace(0.0, r.duration, n)
        h = self._t[1] - self._t[0] if n > 1 else 0.0
        a = _cumtrapz(r.jerk(self._t), h)
        v = _cumtrapz(a, h)
        s = _cumtrapz(v, h)
        # Remove the grid's integration error so the ramp ends exactly where the closed form says.
        self._a = a
        self._v = v * (r.peak_speed / v[-1]) if v[-1] > 0 else v
        self._s = s * (r.distance / s[-1]) if s[-1] > 0 else s

    @property
    def duration(self) -> float:
        """Seconds from start to stop."""
        return self.leg.duration

    def at(self, t: float) -> tuple[float, float, float]:
        """(distance along the leg, speed, acceleration) at ``t`` s after the start."""
        r, T = self.leg.ramp, self.leg.duration
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        if t >= T:
            return self.length, 0.0, 0.0
        if t <= r.duration:
            return (float(np.interp(t, self._t, self._s)), float(np.interp(t, self._t, self._v)),
                    float(np.interp(t, self._t, self._a)))
        u = T - t
        if u <= r.duration:
            return (self.length - float(np.interp(u, self._t, self._s)),
                    float(np.interp(u, self._t, self._v)), -float(np.interp(u, self._t, self._a)))
        return r.distance + r.peak_speed * (t - r.duration), r.peak_speed, 0.0


def _cumtrapz(y: np.ndarray, h: float) -> np.ndarray:
    out = np.zeros_like(y)
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * h)
    return out

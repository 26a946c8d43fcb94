"""The control cascade of a multirotor autopilot, as in PX4 and ArduPilot.

position P -> velocity PI -> acceleration -> thrust vector (tilt limit) -> attitude P
(geometric error on SO(3)) -> body-rate P (with gyroscopic feed-forward) -> quad-X mixer
-> motor speed commands. The outer loop (position, velocity) runs at the control rate,
the inner loop (attitude, rate, mixer) at every physics step. Plain floats, for speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from gcs_planner.sim.airframe import GRAVITY, ControlParams, VehicleParams


def wrap_pi(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class Setpoint:
    """What the navigation layer asks of the cascade (ENU, SI units).

    ``pos`` None means no position control (attitude level, thrust ``thrust_frac`` of
    the weight): used for STABILIZE without a pilot. ``yaw`` is approached at
    ``yaw_slew`` rad/s.
    """

    pos: tuple[float, float, float] | None = (0.0, 0.0, 0.0)
    vel: tuple[float, float, float] = (0.0, 0.0, 0.0)
    acc: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw: float = 0.0
    yaw_slew: float = math.radians(60.0)
    thrust_frac: float = 0.0


@dataclass
class _Integrators:
    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0


@dataclass
class CascadeController:
    """Position/velocity outer loop and attitude/rate inner loop for a quad X."""

    vehicle: VehicleParams
    gains: ControlParams
    dt_outer: float
    dt_inner: float
    yaw_ref: float = 0.0
    yaw_rate_ff: float = 0.0  #: rad/s, rate of the yaw reference (feed-forward)
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: N, desired thrust vector (ENU)
    integ: _Integrators = field(default_factory=_Integrators)
    _inner_cache: tuple | None = field(default=None, init=False, repr=False, compare=False)

    def reset(self, yaw: float) -> None:
        """Forget integrators; hold the current heading."""
        self.integ = _Integrators()
        self.yaw_ref = yaw
        self.yaw_rate_ff = 0.0
        self.force = (0.0, 0.0, self.vehicle.weight)

    def update_outer(self, s: list[float], sp: Setpoint, integrate: bool = True) -> None:
        """Position and velocity loops: set the desired thrust vector and yaw reference."""
        dy = wrap_pi(sp.yaw - self.yaw_ref)
        step = sp.yaw_slew * self.dt_outer
        turn = max(-step, min(step, dy))
        self.yaw_ref = wrap_pi(self.yaw_ref + turn)
        self.yaw_rate_ff = turn / self.dt_outer
        if sp.pos is None:
            self.force = (0.0, 0.0, sp.thrust_frac * self.vehicle.weight)
            return
        ax, ay, az = self._accel(s, sp, integrate)
        self.force = self._limit_tilt(ax, ay, az)

    def _accel(self, s: list[float], sp: Setpoint, integrate: bool) -> tuple[float, float, float]:
        """Desired acceleration (ENU m/s^2) from position and velocity errors."""
        G, I = self.gains, self.integ
        vcx = sp.vel[0] + G.pos_p * (sp.pos[0] - s[0])
        vcy = sp.vel[1] + G.pos_p * (sp.pos[1] - s[1])
        vcz = sp.vel[2] + G.pos_z_p * (sp.pos[2] - s[2])
        ex, ey, ez = vcx - s[3], vcy - s[4], vcz - s[5]
        if integrate:
            dt, lim = self.dt_outer, G.vel_i_limit
            I.vx = max(-lim, min(lim, I.vx + G.vel_i * ex * dt))
            I.vy = max(-lim, min(lim, I.vy + G.vel_i * ey * dt))
            I.vz = max(-lim, min(lim, I.vz + G.vel_z_i * ez * dt))
        ax = sp.acc[0] + G.vel_p * ex + I.vx
        ay = sp.acc[1] + G.vel_p * ey + I.vy
        az = sp.acc[2] + G.vel_z_p * ez + I.vz
        axy = math.hypot(ax, ay)
        if axy > G.max_accel_xy:
            ax, ay = ax * G.max_accel_xy / axy, ay * G.max_accel_xy / axy
        return ax, ay, max(-G.max_accel_z, min(G.max_accel_z, az))

    def _limit_tilt(self, ax: float, ay: float, az: float) -> tuple[float, float, float]:
        """Thrust vector for an acceleration, keeping altitude first within the tilt limit."""
        m = self.vehicle.mass
        fz = max(0.2 * self.vehicle.weight, m * (az + GRAVITY))
        fx, fy = m * ax, m * ay
        fxy = math.hypot(fx, fy)
        fxy_max = fz * math.tan(math.radians(self.gains.max_tilt_deg))
        if fxy > fxy_max:
            fx, fy = fx * fxy_max / fxy, fy * fxy_max / fxy
        return fx, fy, fz

    def update_inner(self, s: list[float], idle: float) -> list[float]:
        """Attitude and rate loops and the mixer: motor speed commands (rad/s)."""
        qw, qx, qy, qz = s[6], s[7], s[8], s[9]
        # Body axes in the world (columns of R).
        xb = (1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qw * qz), 2 * (qx * qz - qw * qy))
        yb = (2 * (qx * qy - qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz + qw * qx))
        zb = (2 * (qx * qz + qw * qy), 2 * (qy * qz - qw * qx), 1 - 2 * (qx * qx + qy * qy))
        fx, fy, fz = self.force
        fn = math.sqrt(fx * fx + fy * fy + fz * fz) or 1e-9
        zd = (fx / fn, fy / fn, fz / fn)
        cy, sy = math.cos(self.yaw_ref), math.sin(self.yaw_ref)
        yx, yy, yz = zd[1] * 0.0 - zd[2] * sy, zd[2] * cy - zd[0] * 0.0, zd[0] * sy - zd[1] * cy
        yn = math.sqrt(yx * yx + yy * yy + yz * yz) or 1e-9
        yd = (yx / yn, yy / yn, yz / yn)
        xd = (yd[1] * zd[2] - yd[2] * zd[1], yd[2] * zd[0] - yd[0] * zd[2],
              yd[0] * zd[1] - yd[1] * zd[0])
        # e_R = 1/2 vee(Rd^T R - R^T Rd), body frame.
        # (dot products written out: this runs at every physics step)
        ex = 0.5 * ((zd[0] * yb[0] + zd[1] * yb[1] + zd[2] * yb[2])
                    - (yd[0] * zb[0] + yd[1] * zb[1] + yd[2] * zb[2]))
        ey = 0.5 * ((xd[0] * zb[0] + xd[1] * zb[1] + xd[2] * zb[2])
                    - (zd[0] * xb[0] + zd[1] * xb[1] + zd[2] * xb[2]))
        ez = 0.5 * ((yd[0] * xb[0] + yd[1] * xb[1] + yd[2] * xb[2])
                    - (xd[0] * yb[0] + xd[1] * yb[1] + xd[2] * yb[2]))
        thrust = max(0.0, fx * zb[0] + fy * zb[1] + fz * zb[2])
        return self._rates_and_mix(s, ex, ey, ez, thrust, idle)

    def _rates_and_mix(self, s: list[float], ex: float, ey: float, ez: float,
                       thrust: float, idle: float) -> list[float]:
        """Body-rate loop, torque demand, and mixing into motor speeds."""
        G, V = self.gains, self.vehicle
        rmax, ymax, mixer = self._inner_constants(idle)
        # clamps as conditionals, each the exact equivalent of max(-lim, min(lim, x))
        pc, qc = -G.att_p * ex, -G.att_p * ey
        rc = self.yaw_rate_ff - G.att_yaw_p * ez
        pc = pc if pc < rmax else rmax
        pc = pc if pc > -rmax else -rmax
        qc = qc if qc < rmax else rmax
        qc = qc if qc > -rmax else -rmax
        rc = rc if rc < ymax else ymax
        rc = rc if rc > -ymax else -ymax
        p, q, r = s[10], s[11], s[12]
        tx = V.ixx * G.rate_p * (pc - p) + (V.izz - V.iyy) * q * r
        ty = V.iyy * G.rate_p * (qc - q) + (V.ixx - V.izz) * r * p
        tz = V.izz * G.rate_yaw_p * (rc - r)
        return _mix(mixer, thrust, tx, ty, tz)

    def _inner_constants(self, idle: float) -> tuple[float, float, "_Mixer"]:
        """Rate limits (rad/s) and mixer constants, recomputed only when the gains, the
        airframe or the idle speed change (they are fixed in flight)."""
        G, V, c = self.gains, self.vehicle, self._inner_cache
        if c is None or c[0] is not G or c[1] is not V or c[2] != idle:
            c = (G, V, idle, math.radians(G.max_rate_rp_dps), math.radians(G.max_rate_yaw_dps),
                 _Mixer.of(V, idle))
            self._inner_cache = c
        return c[3], c[4], c[5]


def mix(v: VehicleParams, thrust: float, tx: float, ty: float, tz: float,
        idle: float) -> list[float]:
    """Quad-X mixer: thrust (N) and body torques (N m) to motor speeds (rad/s).

    Yaw gets what headroom remains after thrust, roll and pitch (as ArduPilot's
    mixer does); each motor is kept between the idle speed ``idle`` and full speed.
    """
    return _mix(_Mixer.of(v, idle), thrust, tx, ty, tz)


@dataclass(frozen=True)
class _Mixer:
    """The mixer's constants for one airframe and idle speed."""

    k: float  # k_thrust
    d4: float  # 4 d, d = arm / sqrt 2
    c4: float  # 4 k_torque / k_thrust
    tmin: float  # N, one motor at idle
    tmax: float  # N, one motor at full speed

    @staticmethod
    def of(v: VehicleParams, idle: float) -> "_Mixer":
        k = v.k_thrust
        return _Mixer(k, 2.0 * math.sqrt(2.0) * v.arm_length, 4.0 * v.k_torque / k,
                      k * idle * idle, k * v.omega_max * v.omega_max)


def _mix(m: _Mixer, thrust: float, tx: float, ty: float, tz: float) -> list[float]:
    k, tmin, tmax = m.k, m.tmin, m.tmax
    base = thrust * 0.25
    base = tmin if base < tmin else (tmax if base > tmax else base)
    a, b = tx / m.d4, ty / m.d4
    room = min(base - tmin, tmax - base) - abs(a) - abs(b)
    e = tz / m.c4
    if room <= 0.0:
        e = 0.0
    elif e > room:
        e = room
    elif e < -room:
        e = -room
    out = []
    for t in (base + a - b - e, base + a + b + e, base - a + b - e, base - a - b + e):
        t = tmin if t < tmin else (tmax if t > tmax else t)
        out.append(math.sqrt(t / k))
    return out

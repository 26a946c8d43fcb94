"""Rigid-body quad-X dynamics, RK4, written with plain Python floats for speed.

Frames: world ENU (z up, origin at home on the ground), body FLU (x forward, y left,
z up). The attitude quaternion ``(qw, qx, qy, qz)`` rotates body vectors into the
world. Motors (quad X, seen from above, ``d = arm / sqrt 2``)::

    0: front-left  (+d, +d)  spins CCW      1: back-left  (-d, +d)  spins CW
    2: back-right  (-d, -d)  spins CCW      3: front-right (+d, -d)  spins CW

A CCW rotor's drag torque pushes the body CW (-z), so yaw torque = c (-T0 + T1 - T2 + T3)
with ``c = k_torque / k_thrust``.

Each motor's speed follows a first-order lag toward its command. Over one step the
command is constant, so the motor ODE is solved exactly (exponential) and the rigid
body's 13 states are integrated with classical RK4, evaluating thrust at the RK4 stage
times. A numpy version costs ~1 us per small-array call; this one runs the whole step
in about 25 us.
"""

from __future__ import annotations

import math
from typing import Sequence

from gcs_planner.sim.airframe import GRAVITY, VehicleParams

State = list[float]  #: px py pz vx vy vz qw qx qy qz p q r


class QuadDynamics:
    """The quadrotor's physical state and its integrator.

    Parameters
    ----------
    params
        Airframe constants.
    dt
        Physics step, s.
    """

    def __init__(self, params: VehicleParams, dt: float) -> None:
        self.params = params
        self.dt = dt
        self.s: State = [0.0] * 13
        self.s[6] = 1.0
        self.omega = [0.0, 0.0, 0.0, 0.0]  # rad/s, motor speeds
        self.thrust = 0.0  # N, total thrust at the end of the last step
        self.on_ground = True
        self._decay_half = math.exp(-0.5 * dt / params.motor_tau)
        self._decay_full = math.exp(-dt / params.motor_tau)
        self._d = params.arm_length / math.sqrt(2.0)
        self._c = params.k_torque / params.k_thrust
        p = params
        im = 1.0 / p.mass
        # Products hoisted out of _deriv, grouped as its expressions evaluate (left to
        # right: ``a * b * c`` is ``(a * b) * c``), so the numbers stay bit for bit.
        self._k = (im, p.drag_linear, p.drag_quadratic, p.drag_linear_z * im, p.drag_rot,
                   p.ixx, p.iyy, p.izz, p.izz - p.iyy, p.ixx - p.izz, p.iyy - p.ixx)
        self._wrench_of: list[float] | None = None
        self._wrench_end = (0.0, 0.0, 0.0, 0.0)

    def reset(self, position: Sequence[float] = (0.0, 0.0, 0.0), yaw: float = 0.0) -> None:
        """Put the vehicle at rest at ``position`` (ENU m) with ENU ``yaw`` (rad)."""
        self.s = [float(position[0]), float(position[1]), float(position[2]), 0.0, 0.0, 0.0,
                  math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw), 0.0, 0.0, 0.0]
        self.omega = [0.0, 0.0, 0.0, 0.0]
        self.on_ground = position[2] <= 0.0

    def _wrench(self, w: Sequence[float]) -> tuple[float, float, float, float]:
        """Total thrust and body torques (N, N m) from four motor speeds."""
        k = self.params.k_thrust
        t0, t1, t2, t3 = k * w[0] * w[0], k * w[1] * w[1], k * w[2] * w[2], k * w[3] * w[3]
        d = self._d
        return (t0 + t1 + t2 + t3, d * (t0 + t1 - t2 - t3), d * (-t0 + t1 + t2 - t3),
                self._c * (-t0 + t1 - t2 + t3))

    def _deriv(self, s: State, wr: tuple[float, float, float, float],
               wind: Sequence[float]) -> State:
        """Time derivative of the rigid-body state under wrench ``wr`` and ``wind``."""
        im, dl, dq, dzim, kr, ixx, iyy, izz, dzy, dxz, dyx = self._k
        _, _, _, vx, vy, vz, qw, qx, qy, qz, p, q, r = s
        thrust, tx, ty, tz = wr
        ux, uy, uz = vx - wind[0], vy - wind[1], vz - wind[2]
        kxy = (dl + dq * math.sqrt(ux * ux + uy * uy)) * im
        tm = thrust * im
        tm2 = tm * 2.0
        return [vx, vy, vz,
                tm2 * (qx * qz + qw * qy) - kxy * ux,
                tm2 * (qy * qz - qw * qx) - kxy * uy,
                tm * (1.0 - 2.0 * (qx * qx + qy * qy)) - dzim * uz - GRAVITY,
                0.5 * (-qx * p - qy * q - qz * r),
                0.5 * (qw * p + qy * r - qz * q),
                0.5 * (qw * q - qx * r + qz * p),
                0.5 * (qw * r + qx * q - qy * p),
                (tx - dzy * q * r - kr * p) / ixx,
                (ty - dxz * r * p - kr * q) / iyy,
                (tz - dyx * p * q - kr * r) / izz]

    def step(self, omega_cmd: Sequence[float], wind: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        """Advance one step with motor speed commands (rad/s) and wind (ENU m/s)."""
        wmax = self.params.omega_max
        cmd = [0.0 if c < 0.0 else (wmax if c > wmax else c) for c in omega_cmd]
        w0 = self.omega
        a, b = self._decay_half, self._decay_full
        wh = [c + (w - c) * a for w, c in zip(w0, cmd)]
        w1 = [c + (w - c) * b for w, c in zip(w0, cmd)]
        # The wrench at the start is the last step's end wrench unless omega was reset.
        f0 = self._wrench_end if self._wrench_of is w0 else self._wrench(w0)
        fh, f1 = self._wrench(wh), self._wrench(w1)
        h = self.dt
        hh = 0.5 * h
        s = self.s
        d = self._deriv
        k1 = d(s, f0, wind)
        k2 = d([x + hh * y for x, y in zip(s, k1)], fh, wind)
        k3 = d([x + hh * y for x, y in zip(s, k2)], fh, wind)
        k4 = d([x + h * y for x, y in zip(s, k3)], f1, wind)
        h6 = h / 6.0
        s = [x + h6 * (y1 + 2.0 * (y2 + y3) + y4) for x, y1, y2, y3, y4 in zip(s, k1, k2, k3, k4)]
        n = 1.0 / math.sqrt(s[6] * s[6] + s[7] * s[7] + s[8] * s[8] + s[9] * s[9])
        s[6] *= n
        s[7] *= n
        s[8] *= n
        s[9] *= n
        self.omega = w1
        self._wrench_of, self._wrench_end = w1, f1
        self.thrust = f1[0]
        self.s = s
        self._ground(s)

    def _ground(self, s: State) -> None:
        """Flat ground at z = 0: no penetration; resting contact holds the vehicle level."""
        if s[2] > 0.0:
            self.on_ground = False
            return
        s[2] = 0.0
        if s[5] < 0.0:
            s[5] = 0.0
        lift = self.thrust * (1.0 - 2.0 * (s[7] * s[7] + s[8] * s[8]))
        if lift >= self.params.weight:
            self.on_ground = False
            return
        # Resting on the skids: friction stops sliding, contact levels the frame.
        self.on_ground = True
        yaw = self.yaw
        s[3] = s[4] = s[5] = 0.0
        s[6], s[7], s[8], s[9] = math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)
        s[10] = s[11] = 0.0

    @property
    def yaw(self) -> float:
        """ENU yaw, rad (counter-clockwise from east)."""
        _, _, _, _, _, _, qw, qx, qy, qz = self.s[:10]
        return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))

    def euler(self) -> tuple[float, float, float]:
        """Roll, pitch, yaw (rad), ZYX order, in the ENU/FLU frames."""
        qw, qx, qy, qz = self.s[6:10]
        roll = math.atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy))
        pitch = math.asin(max(-1.0, min(1.0, 2.0 * (qw * qy - qz * qx))))
        return roll, pitch, self.yaw

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy, J."""
        P, s = self.params, self.s
        lin = 0.5 * P.mass * (s[3] ** 2 + s[4] ** 2 + s[5] ** 2)
        rot = 0.5 * (P.ixx * s[10] ** 2 + P.iyy * s[11] ** 2 + P.izz * s[12] ** 2)
        return lin + rot

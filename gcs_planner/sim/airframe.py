"""Parameters of the simulated vehicle: airframe, controller gains, and the ArduPilot table.

Every physical quantity is in SI units unless the field comment says otherwise. The
ArduPilot-named parameters keep ArduPilot's own units (cm, cm/s, centidegrees) so that a
client reading them over MAVLink sees the numbers a real copter would report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

GRAVITY = 9.80665  # m/s^2


@dataclass(frozen=True)
class VehicleParams:
    """A ~1.5 kg quad-X inspection quadrotor (550 mm class, 11-inch props)."""

    mass: float = 1.5  # kg
    ixx: float = 0.029  # kg m^2, roll axis (body x forward)
    iyy: float = 0.029  # kg m^2, pitch axis (body y left)
    izz: float = 0.055  # kg m^2, yaw axis (body z up)
    arm_length: float = 0.25  # m, hub to motor axis
    k_thrust: float = 8.0e-6  # N/(rad/s)^2, thrust per motor = k_thrust * omega^2
    k_torque: float = 1.3e-7  # N m/(rad/s)^2, reaction torque per motor
    motor_tau: float = 0.025  # s, first-order motor speed time constant
    omega_min: float = 100.0  # rad/s, idle speed when armed
    omega_max: float = 1050.0  # rad/s
    drag_linear: float = 0.08  # N/(m/s), air-relative, horizontal
    drag_quadratic: float = 0.03  # N/(m/s)^2, air-relative, horizontal
    drag_linear_z: float = 0.15  # N/(m/s), vertical
    drag_rot: float = 0.002  # N m/(rad/s), rotational damping

    @property
    def weight(self) -> float:
        """Weight in N."""
        return self.mass * GRAVITY

    @property
    def max_thrust(self) -> float:
        """Total thrust at full motor speed, N."""
        return 4.0 * self.k_thrust * self.omega_max**2

    @property
    def hover_omega(self) -> float:
        """Motor speed at which four motors carry the weight, rad/s."""
        return math.sqrt(self.weight / (4.0 * self.k_thrust))


@dataclass(frozen=True)
class ControlParams:
    """Gains and limits of the cascade (PX4 / ArduPilot style, SI units)."""

    pos_p: float = 2.0  # 1/s, position error -> velocity
    vel_p: float = 4.0  # 1/s, velocity error -> acceleration
    vel_i: float = 1.0  # 1/s^2
    vel_d: float = 0.05  # dimensionless, on measured velocity derivative
    vel_i_limit: float = 3.0  # m/s^2, integrator clamp
    pos_z_p: float = 1.5  # 1/s
    vel_z_p: float = 4.0  # 1/s
    vel_z_i: float = 2.0  # 1/s^2
    att_p: float = 9.0  # 1/s, attitude error (rad) -> body rate (rad/s)
    att_yaw_p: float = 3.0  # 1/s
    rate_p: float = 20.0  # 1/s, body rate error -> angular acceleration
    rate_yaw_p: float = 6.0  # 1/s
    max_tilt_deg: float = 35.0  # deg, ANGLE_MAX
    max_rate_rp_dps: float = 220.0  # deg/s, roll/pitch rate limit
    max_rate_yaw_dps: float = 90.0  # deg/s, yaw rate limit (inner loop)
    yaw_slew_dps: float = 60.0  # deg/s, ATC_SLEW_YAW: auto-yaw slew rate
    max_accel_xy: float = 5.0  # m/s^2, controller output limit (horizontal)
    max_accel_z: float = 4.0  # m/s^2, controller output limit (vertical)
    leash_xy: float = 3.0  # m, target may lead the vehicle by at most this much
    corner_dv: float = 0.5  # m/s, wpnav.corner_speed bound (missions blend S-curves instead)
    # Measured on ArduCopter 4.7 SITL (docs/fidelity.md): a stopping waypoint counts as
    # reached ~0.5 s after the vehicle arrives, and take-off climbs ~2.5 s after the start
    # (motor spool-up, TKOFF_SLEW_TIME).
    stop_settle_s: float = 0.5  # s
    takeoff_spool_s: float = 2.5  # s


#: ArduCopter parameter names -> defaults, in ArduPilot units.
ARDUPILOT_DEFAULTS: Mapping[str, float] = MappingProxyType(
    {
        "WPNAV_SPEED": 1000.0,  # cm/s horizontal cruise
        "WPNAV_RADIUS": 200.0,  # cm acceptance radius
        "WPNAV_ACCEL": 250.0,  # cm/s/s horizontal acceleration
        "WPNAV_ACCEL_Z": 100.0,  # cm/s/s vertical acceleration
        "WPNAV_SPEED_UP": 250.0,  # cm/s climb
        "WPNAV_SPEED_DN": 150.0,  # cm/s descent
        "WPNAV_JERK": 1.0,  # m/s^3
        "RTL_ALT": 1500.0,  # cm
        "RTL_ALT_FINAL": 0.0,  # cm, 0 = land at home
        "RTL_LOIT_TIME": 5000.0,  # ms over home before descending
        "RTL_SPEED": 0.0,  # cm/s, 0 = WPNAV_SPEED
        "LAND_SPEED": 50.0,  # cm/s final descent
        "LAND_SPEED_HIGH": 0.0,  # cm/s above LAND_ALT_LOW, 0 = WPNAV_SPEED_DN
        "LAND_ALT_LOW": 1000.0,  # cm
        "DISARM_DELAY": 10.0,  # s
        "WP_YAW_BEHAVIOR": 2.0,  # 0 never, 1 face next wp, 2 except RTL, 3 along track
        "ATC_SLEW_YAW": 6000.0,  # cdeg/s
        "ATC_INPUT_TC": 0.15,  # s, attitude input time constant (sets the S-curve jerk rise time)
        "ANGLE_MAX": 3500.0,  # cdeg
        "PILOT_TKOFF_ALT": 0.0,  # cm
    }
)

#: Other names for the same values: name -> (ArduPilot name, factor) with
#: alias = ArduPilot value * factor. NAV_ACC_RAD and MPC_XY_CRUISE are PX4's names.
PARAM_ALIASES: Mapping[str, tuple[str, float]] = MappingProxyType(
    {
        "NAV_ACC_RAD": ("WPNAV_RADIUS", 0.01),  # m
        "MPC_XY_CRUISE": ("WPNAV_SPEED", 0.01),  # m/s
        "MPC_Z_VEL_MAX_UP": ("WPNAV_SPEED_UP", 0.01),  # m/s
        "MPC_Z_VEL_MAX_DN": ("WPNAV_SPEED_DN", 0.01),  # m/s
        "MPC_LAND_SPEED": ("LAND_SPEED", 0.01),  # m/s
        "RTL_RETURN_ALT": ("RTL_ALT", 0.01),  # m
        "COM_DISARM_LAND": ("DISARM_DELAY", 1.0),  # s
        "BAT1_CAPACITY": ("BATT_CAPACITY", 1.0),  # mAh
    }
)


@dataclass
class ParamTable:
    """The vehicle's mutable parameter table (ArduPilot names, ArduPilot units).

    Aliases read and write the ArduPilot value they stand for, so ``NAV_ACC_RAD`` = 3
    sets ``WPNAV_RADIUS`` = 300.
    """

    values: dict[str, float] = field(default_factory=lambda: dict(ARDUPILOT_DEFAULTS))

    def get(self, name: str) -> float | None:
        """The value of ``name`` (ArduPilot name or alias), or None if unknown."""
        if name in self.values:
            return self.values[name]
        if name in PARAM_ALIASES:
            base, factor = PARAM_ALIASES[name]
            return self.values[base] * factor
        return None

    def set(self, name: str, value: float) -> bool:
        """Set ``name``; False if it is unknown or ``value`` is not a finite number."""
        value = float(value)
        if not math.isfinite(value):
            return False
        if name in self.values:
            self.values[name] = value
            return True
        if name in PARAM_ALIASES:
            base, factor = PARAM_ALIASES[name]
            self.values[base] = value / factor
            return True
        return False

    def all(self) -> dict[str, float]:
        """Every name, aliases included, with its current value."""
        out = dict(self.values)
        for name in PARAM_ALIASES:
            out[name] = self.get(name)  # type: ignore[assignment]
        return out

    def si(self, name: str) -> float:
        """An ArduPilot cm or cm/s parameter in m or m/s."""
        return self.values[name] * 0.01

"""The control cascade, mixer and WPNAV target generator."""

from __future__ import annotations

import math

import pytest

from gcs_planner.sim.airframe import ControlParams, VehicleParams
from gcs_planner.sim.control import CascadeController, Setpoint, mix
from gcs_planner.sim.dynamics import QuadDynamics
from gcs_planner.sim.wpnav import NavLimits, WpNav, corner_speed

DT = 1.0 / 400.0
V = VehicleParams()
G = ControlParams()


def _fly(sp: Setpoint, seconds: float, start=(0.0, 0.0, 10.0)):
    """Hover at ``start``, then track ``sp``; return the dynamics and the largest tilt."""
    dyn = QuadDynamics(V, DT)
    dyn.reset(start)
    dyn.omega = [V.hover_omega] * 4
    ctrl = CascadeController(V, G, 4 * DT, DT)
    ctrl.reset(0.0)
    tilt, track = 0.0, []
    for i in range(int(seconds / DT)):
        if i % 4 == 0:
            ctrl.update_outer(dyn.s, sp)
        dyn.step(ctrl.update_inner(dyn.s, V.omega_min))
        roll, pitch, _ = dyn.euler()
        tilt = max(tilt, math.degrees(math.acos(math.cos(roll) * math.cos(pitch))))
        track.append(dyn.s[0])
    return dyn, tilt, track


def test_mixer_reproduces_the_asked_wrench() -> None:
    dyn = QuadDynamics(V, DT)
    asked = (V.weight, 0.3, -0.2, 0.05)
    omega = mix(V, *asked, idle=V.omega_min)
    got = dyn._wrench(omega)
    assert got == pytest.approx(asked, abs=1e-9)


def test_mixer_keeps_motors_within_idle_and_full_speed() -> None:
    omega = mix(V, 4 * V.max_thrust, 50.0, 50.0, 50.0, idle=V.omega_min)
    assert all(V.omega_min - 1e-9 <= w <= V.omega_max + 1e-9 for w in omega)


def test_position_step_settles_without_large_overshoot_within_tilt_limit() -> None:
    dyn, tilt, track = _fly(Setpoint(pos=(2.0, 0.0, 10.0)), 6.0)
    assert math.dist(dyn.s[:3], (2.0, 0.0, 10.0)) < 0.05
    assert max(track) < 2.0 * 1.3  # overshoot under 30 %
    assert tilt <= G.max_tilt_deg + 3.0


def test_large_step_is_limited_by_tilt() -> None:
    _, tilt, _ = _fly(Setpoint(pos=(100.0, 0.0, 10.0)), 3.0)
    assert G.max_tilt_deg - 10.0 < tilt <= G.max_tilt_deg + 3.0


def test_yaw_slews_at_the_set_rate() -> None:
    slew = math.radians(30.0)
    dyn, _, _ = _fly(Setpoint(pos=(0.0, 0.0, 10.0), yaw=math.radians(90.0), yaw_slew=slew), 1.0)
    assert dyn.yaw == pytest.approx(slew * 1.0, abs=math.radians(6.0))


def test_leg_profile_respects_speed_and_acceleration_and_stops_at_the_end() -> None:
    nav = WpNav()
    nav.hold((0.0, 0.0, 5.0))
    lim = NavLimits(speed_xy=2.0, accel_xy=1.0)
    nav.start_leg((20.0, 0.0, 5.0), lim)
    dt, speeds = 0.01, []
    for _ in range(3000):
        nav.update(dt, nav.pos)  # a perfect vehicle
        speeds.append(nav.v)
    accels = [abs(b - a) / dt for a, b in zip(speeds, speeds[1:])]
    assert max(speeds) == pytest.approx(2.0, abs=1e-9)
    assert max(accels) <= 1.0 + 1e-6
    assert nav.leg_done and nav.pos == pytest.approx((20.0, 0.0, 5.0))
    assert speeds[-1] == 0.0


def test_leg_speed_projects_the_vertical_limit() -> None:
    nav = WpNav()
    nav.hold((0.0, 0.0, 0.0))
    nav.start_leg((0.0, 0.0, 10.0), NavLimits(speed_xy=5.0, speed_up=1.0))
    assert nav.leg_speed == pytest.approx(1.0)
    nav.start_leg((10.0, 0.0, 20.0), NavLimits(speed_xy=5.0, speed_up=1.0), origin=(0, 0, 10))
    assert nav.leg_speed == pytest.approx(math.sqrt(2.0))


def test_target_waits_for_a_vehicle_that_lags_beyond_the_leash() -> None:
    nav = WpNav()
    nav.hold((0.0, 0.0, 5.0))
    nav.start_leg((50.0, 0.0, 5.0), NavLimits(speed_xy=5.0, leash=2.0))
    for _ in range(1000):
        nav.update(0.01, (0.0, 0.0, 5.0))  # the vehicle never moves
    assert nav.pos[0] <= 2.0 + 0.1


@pytest.mark.parametrize("angle, expected", [(0.0, 3.0), (90.0, 0.0), (135.0, 0.0)])
def test_corner_speed_straight_and_sharp(angle: float, expected: float) -> None:
    a = math.radians(angle)
    assert corner_speed((1.0, 0.0, 0.0), (math.cos(a), math.sin(a), 0.0), 3.0, 0.8) == \
        pytest.approx(expected)


def test_corner_speed_bounds_the_velocity_jump() -> None:
    a = math.radians(45.0)
    v = corner_speed((1.0, 0.0, 0.0), (math.cos(a), math.sin(a), 0.0), 3.0, 0.8)
    assert 2.0 * v * math.sin(a / 2.0) == pytest.approx(0.8)

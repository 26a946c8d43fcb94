"""Rigid-body quadrotor dynamics and wind: equilibrium, conservation, contact, motors."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from gcs_planner.sim.airframe import GRAVITY, VehicleParams
from gcs_planner.sim.dynamics import QuadDynamics
from gcs_planner.sim.wind import WindModel, WindParams

DT = 1.0 / 400.0
NO_DRAG = replace(VehicleParams(), drag_linear=0.0, drag_quadratic=0.0, drag_linear_z=0.0,
                  drag_rot=0.0)


def test_hover_thrust_equals_weight_and_holds_still() -> None:
    p = VehicleParams()
    dyn = QuadDynamics(p, DT)
    dyn.reset((0.0, 0.0, 10.0))
    w = p.hover_omega
    dyn.omega = [w] * 4
    for _ in range(400):
        dyn.step([w] * 4)
    assert dyn.thrust == pytest.approx(p.mass * GRAVITY, rel=1e-9)
    assert dyn.s[2] == pytest.approx(10.0, abs=1e-6)
    assert max(abs(v) for v in dyn.s[3:6] + dyn.s[10:13]) < 1e-6


def test_free_fall_conserves_energy_and_tumbling_conserves_rotational_energy() -> None:
    dyn = QuadDynamics(NO_DRAG, DT)
    dyn.reset((0.0, 0.0, 500.0))
    dyn.s[3], dyn.s[10], dyn.s[11], dyn.s[12] = 3.0, 1.0, 0.5, 2.0
    P = NO_DRAG

    def energy() -> float:
        return dyn.kinetic_energy() + P.mass * GRAVITY * dyn.s[2]

    def rot() -> float:
        s = dyn.s
        return 0.5 * (P.ixx * s[10] ** 2 + P.iyy * s[11] ** 2 + P.izz * s[12] ** 2)

    e0, r0 = energy(), rot()
    for _ in range(800):
        dyn.step([0.0] * 4)
    assert energy() == pytest.approx(e0, rel=1e-8)
    assert rot() == pytest.approx(r0, rel=1e-8)
    assert dyn.s[2] == pytest.approx(500.0 - 0.5 * GRAVITY * 4.0, abs=1e-6)
    q = dyn.s[6:10]
    assert math.fsum(x * x for x in q) == pytest.approx(1.0, abs=1e-12)


def test_ground_stops_a_falling_vehicle_and_keeps_it_level() -> None:
    dyn = QuadDynamics(VehicleParams(), DT)
    dyn.reset((0.0, 0.0, 2.0), yaw=0.7)
    lowest = math.inf
    for _ in range(800):
        dyn.step([0.0] * 4)
        lowest = min(lowest, dyn.s[2])
    assert lowest == 0.0
    assert dyn.on_ground
    roll, pitch, yaw = dyn.euler()
    assert (roll, pitch) == (0.0, 0.0)
    assert yaw == pytest.approx(0.7)


def test_motor_speed_is_a_first_order_lag() -> None:
    p = VehicleParams()
    dyn = QuadDynamics(p, DT)
    steps = int(round(p.motor_tau / DT))
    for _ in range(steps):
        dyn.step([800.0] * 4)
    expected = 800.0 * (1.0 - math.exp(-steps * DT / p.motor_tau))
    assert dyn.omega[0] == pytest.approx(expected, rel=1e-9)


def test_differential_motor_speed_yaws_counter_clockwise_when_cw_rotors_are_faster() -> None:
    p = VehicleParams()
    dyn = QuadDynamics(p, DT)
    dyn.reset((0.0, 0.0, 20.0))
    w = p.hover_omega
    dyn.step([w * 0.95, w * 1.05, w * 0.95, w * 1.05])
    assert dyn.s[12] > 0.0  # CW rotors' drag torque turns the body CCW (+z)
    assert abs(dyn.s[10]) < 1e-9 and abs(dyn.s[11]) < 1e-9


def test_wind_is_seeded_and_has_the_asked_statistics() -> None:
    params = WindParams(steady_east=2.0, gust_sigma_xy=1.5, gust_tau_s=0.5)
    runs = []
    for seed in (7, 7, 8):
        model = WindModel(params, 0.01, np.random.default_rng(seed))
        runs.append(np.array([model.step() for _ in range(20000)]))
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])
    east = runs[0][:, 0]
    assert east.mean() == pytest.approx(2.0, abs=0.3)
    assert east.std() == pytest.approx(1.5, rel=0.2)


def test_calm_wind_is_zero() -> None:
    model = WindModel(WindParams(), DT, np.random.default_rng(0))
    assert model.step() == (0.0, 0.0, 0.0)

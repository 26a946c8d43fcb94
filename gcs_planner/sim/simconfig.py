"""SimConfig: everything that defines a simulated vehicle apart from its home and seed."""

from __future__ import annotations

from dataclasses import dataclass, field

from gcs_planner.sim.airframe import ControlParams, VehicleParams
from gcs_planner.sim.camera import GimbalParams
from gcs_planner.sim.state import BatteryParams
from gcs_planner.sim.wind import WindParams


@dataclass(frozen=True)
class SimConfig:
    """Everything that defines a simulated vehicle apart from its home and seed."""

    physics_rate_hz: int = 400  # Hz, RK4 step rate (inner attitude/rate loop too)
    control_rate_hz: int = 100  # Hz, position/velocity loop, guidance and mission logic
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    control: ControlParams = field(default_factory=ControlParams)
    wind: WindParams = field(default_factory=WindParams)
    gimbal: GimbalParams = field(default_factory=GimbalParams)
    battery: BatteryParams = field(default_factory=BatteryParams)
    ekf_ready_after_s: float = 5.0  # s of sim time until the position estimate is ready
    disarm_delay_s: float = 10.0  # s, initial DISARM_DELAY
    initial_heading_deg: float = 0.0  # deg clockwise from north
    prearm_interval_s: float = 30.0  # s between repeated "PreArm:" messages
    # s on the ground while descending before "landed" (ArduCopter 4.7 SITL: 2.07 s from
    # ground contact to disarm, docs/fidelity.md)
    land_detect_s: float = 2.0

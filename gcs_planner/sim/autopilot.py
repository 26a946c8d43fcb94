"""The simulated ArduCopter: modes, arming, missions, on top of dynamics and control.

This is the in-process core the MAVLink vehicle server drives. Nothing here reads the
wall clock: time advances only through :meth:`Autopilot.step` / :meth:`advance`, so a
run is a pure function of the seed and the calls made.

Refusals (arming, mode changes) return ``(False, reason)`` and also queue the STATUSTEXT
ArduCopter would send, so the server need not send the reason itself.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from gcs_planner.geo import GeoPoint, LocalFrame, heading_to_yaw
from gcs_planner.mission.items import MissionItem
from gcs_planner.sim import do_items
from gcs_planner.sim.airframe import ParamTable
from gcs_planner.sim.camera import Camera, Gimbal, PhotoCaptured
from gcs_planner.sim.control import CascadeController, Setpoint
from gcs_planner.sim.dynamics import QuadDynamics
from gcs_planner.sim.events import (
    SEVERITY_CRITICAL,
    SEVERITY_INFO,
    SEVERITY_WARNING,
    Armed,
    Event,
    FlightMode,
    Landed,
    MissionCurrent,
    MissionItemReached,
    ModeChanged,
    StatusText,
)
from gcs_planner.sim.guidance import Guidance, Task
from gcs_planner.sim.mission_exec import MissionExecutor
from gcs_planner.sim.simconfig import SimConfig
from gcs_planner.sim.state import BatteryModel, VehicleState, make_state
from gcs_planner.sim.wind import WindModel

__all__ = [
    "Armed", "Autopilot", "Event", "FlightMode", "Landed", "MissionCurrent",
    "MissionItemReached", "ModeChanged", "PhotoCaptured", "SimConfig", "StatusText",
    "VehicleState",
]


class Autopilot:
    """One simulated copter. See the module docstring and ``sim/README.md``.

    Parameters
    ----------
    home
        Home (and boot) position; the local ENU frame's origin.
    config
        Vehicle, controller, wind and timing settings.
    seed
        Seeds the wind; same seed and same calls give the same trajectory.
    """

    def __init__(self, home: GeoPoint, config: SimConfig = SimConfig(), seed: int = 0) -> None:
        if config.physics_rate_hz % config.control_rate_hz:
            raise ValueError("physics_rate_hz must be a multiple of control_rate_hz")
        self.home, self.config, self.frame = home, config, LocalFrame(home)
        self.dt = 1.0 / config.physics_rate_hz
        self._div = config.physics_rate_hz // config.control_rate_hz
        self.dt_control = self.dt * self._div
        self.rng = np.random.default_rng(seed)
        self.param_table = ParamTable()
        self.param_table.set("DISARM_DELAY", config.disarm_delay_s)
        self.param_table.values["MNT1_TYPE"] = 1.0 if config.gimbal.enabled else 0.0
        if config.gimbal.enabled:  # ArduPilot shows the MNT1_ group only with a mount
            self.param_table.values["MNT1_PITCH_MIN"] = config.gimbal.pitch_min_deg
            self.param_table.values["MNT1_PITCH_MAX"] = config.gimbal.pitch_max_deg
        self.param_table.values["CAM1_TYPE"] = 1.0  # a servo-triggered camera, as camera.parm
        self.param_table.values["BATT_CAPACITY"] = config.battery.capacity_mah  # mAh
        self.dyn = QuadDynamics(config.vehicle, self.dt)
        self.dyn.reset((0.0, 0.0, 0.0), heading_to_yaw(config.initial_heading_deg))
        self.ctrl = CascadeController(config.vehicle, config.control, self.dt_control, self.dt)
        self.ctrl.reset(self.dyn.yaw)
        # Gusts (correlation time ~2 s) change slowly: update them at the control rate.
        self.wind = WindModel(config.wind, self.dt_control, self.rng)
        slew = math.radians(config.control.yaw_slew_dps)
        self.guidance = Guidance(self.param_table, slew, config.control.leash_xy)
        self.guidance.idle(self.position)
        self.gimbal = Gimbal(config.gimbal)
        self.camera = Camera()
        self.battery = BatteryModel(config.battery)
        self.mission = MissionExecutor(self)
        self.mode = FlightMode.STABILIZE
        self.armed = False
        self.landed = True
        self.flying = False
        self.position_ok = False
        self._tick = 0
        self._pending = 0.0  # s of sim time asked for but not yet stepped
        self._events: list[Event] = []
        self._next_prearm = 1.0
        self._idle_since = 0.0
        self._ground_since: float | None = None
        self._state_cache: tuple[int, VehicleState] | None = None

    # -- time -----------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulated time since boot, s."""
        return self._tick * self.dt

    def step(self) -> None:
        """One physics tick (control and mission logic every ``control_rate_hz``)."""
        self._tick += 1
        if self._tick % self._div == 0:
            self._control_tick()
        s = self.dyn.s
        if not self.armed:
            cmd = [0.0, 0.0, 0.0, 0.0]
        elif not self.flying:
            cmd = [self.config.vehicle.omega_min] * 4
        else:
            cmd = self.ctrl.update_inner(s, self.config.vehicle.omega_min)
        self.dyn.step(cmd, self.wind.velocity)

    def advance(self, dt_s: float) -> None:
        """Run as many physics ticks as fit in ``dt_s`` of simulated time.

        The remainder carries over to the next call, so many short calls add up.
        """
        self._pending += max(0.0, dt_s)
        n = int(self._pending / self.dt + 1e-6)
        self._pending = max(0.0, self._pending - n * self.dt)
        for _ in range(n):
            self.step()

    def drain_events(self) -> list[Event]:
        """Events since the last call, oldest first."""
        out, self._events = self._events, []
        return out

    def emit(self, event: Event) -> None:
        """Queue an event for the server."""
        self._events.append(event)

    # -- the control tick -------------------------------------------------------
    def _control_tick(self) -> None:
        now = self.time_s
        self.wind.step()
        self._housekeeping(now)
        if self.armed and self.mode is FlightMode.AUTO:
            self.mission.update()
        if self.armed and self.flying:
            self._fly(now)
        elif self.armed and self.landed:
            self._auto_disarm(now)
        elif not self.armed and not self.landed and self.dyn.on_ground:
            self.landed = True  # disarmed in the air (forced) and fell
            self.emit(Landed(True))
        self.gimbal.follow(self.position)
        self.gimbal.step(self.dt_control)
        self._camera_tick(now)

    def _fly(self, now: float) -> None:
        pos, yaw = self.position, self.dyn.yaw
        sp = self.guidance.update(self.dt_control, now, pos, yaw)
        if self.mode is FlightMode.STABILIZE:
            sp = Setpoint(pos=None, yaw=yaw, thrust_frac=1.0)
        self.ctrl.update_outer(self.dyn.s, sp, integrate=not self.dyn.on_ground)
        self._detect_landing(now)

    def _detect_landing(self, now: float) -> None:
        if not (self.dyn.on_ground and self.guidance.descending):
            self._ground_since = None
            return
        if self._ground_since is None:
            self._ground_since = now
        if now - self._ground_since < self.config.land_detect_s:
            return
        self.flying, self.landed = False, True
        self._ground_since = None
        self._idle_since = now
        self.guidance.idle(self.position)
        self.emit(Landed(True))
        if self.mode in (FlightMode.LAND, FlightMode.RTL):
            self._disarm()

    def _auto_disarm(self, now: float) -> None:
        delay = self.param_table.values["DISARM_DELAY"]
        if delay > 0 and now - self._idle_since >= delay:
            self.emit(StatusText(SEVERITY_INFO, "Auto disarm: landed and idle"))
            self._disarm()

    def _housekeeping(self, now: float) -> None:
        if not self.position_ok and now >= self.config.ekf_ready_after_s:
            self.position_ok = True
            self.emit(StatusText(SEVERITY_INFO, "EKF3 IMU0 is using GPS"))
        if not self.position_ok and not self.armed and now >= self._next_prearm:
            self._next_prearm = now + self.config.prearm_interval_s
            self.emit(StatusText(SEVERITY_CRITICAL, "PreArm: Need Position Estimate"))
        self.battery.capacity_mah = self.param_table.values["BATT_CAPACITY"]  # as ArduPilot counts it
        self.battery.update(self.dt_control, self.dyn.thrust / self.config.vehicle.weight
                            if self.armed else 0.0)

    def _camera_tick(self, now: float) -> None:
        if self.camera.due(now, self.position, self.flying):
            self.take_photo()

    # -- state ----------------------------------------------------------------------
    @property
    def position(self) -> tuple[float, float, float]:
        """Local ENU position (m) relative to home."""
        s = self.dyn.s
        return (s[0], s[1], s[2])

    @property
    def yaw(self) -> float:
        """ENU yaw, rad."""
        return self.dyn.yaw

    @property
    def mount_configured(self) -> bool:
        """True when a gimbal is set up (MNT1_TYPE != 0): mount commands act."""
        return self.param_table.values.get("MNT1_TYPE", 0.0) != 0.0

    @property
    def camera_configured(self) -> bool:
        """True when a camera is set up (CAM1_TYPE != 0); without one, as on ArduPilot,
        camera commands are acknowledged and take nothing."""
        return self.param_table.values.get("CAM1_TYPE", 0.0) != 0.0

    @property
    def wp_radius(self) -> float:
        """WPNAV_RADIUS in m (at least 0.1 m)."""
        return max(0.1, self.param_table.si("WPNAV_RADIUS"))

    @property
    def state(self) -> VehicleState:
        """A snapshot for telemetry (computed at most once per tick)."""
        if self._state_cache is None or self._state_cache[0] != self._tick:
            self._state_cache = (self._tick, make_state(self))
        return self._state_cache[1]

    @property
    def photos(self) -> list[PhotoCaptured]:
        """Every photo taken since boot."""
        return list(self.camera.photos)

    # -- arming -----------------------------------------------------------------------
    def arm(self, force: bool = False) -> tuple[bool, str]:
        """Arm the motors; refused with ArduCopter's reason unless ``force``."""
        if self.armed:
            return True, ""
        if not force:
            reason = self._arm_refusal()
            if reason:
                self.emit(StatusText(SEVERITY_CRITICAL, reason))
                return False, reason
        self.armed = True
        self._idle_since = self.time_s
        self.ctrl.reset(self.dyn.yaw)
        self.emit(Armed(True))
        return True, ""

    def _arm_refusal(self) -> str:
        if self.mode.requires_position and not self.position_ok:
            return "Arm: Need Position Estimate"
        if not self.mode.armable:
            return "Arm: Mode not armable"
        return ""

    def disarm(self, force: bool = False) -> tuple[bool, str]:
        """Disarm; refused while flying unless ``force`` (then the vehicle falls)."""
        if not self.armed:
            return True, ""
        if self.flying and not force:
            return False, "Disarm: vehicle is flying"
        self._disarm()
        return True, ""

    def _disarm(self) -> None:
        self.armed = False
        self.flying = False
        self.guidance.idle(self.position)
        self.emit(Armed(False))
        self.mission.reset()

    def begin_flight(self) -> None:
        """Leave the ground (take-off started): the landed flag clears."""
        if self.flying:
            return
        self.flying = True
        self.ctrl.reset(self.dyn.yaw)
        self.guidance.hold(self.position)
        if self.landed:
            self.landed = False
            self.emit(Landed(False))

    # -- modes ---------------------------------------------------------------------------
    def set_mode(self, mode: FlightMode) -> tuple[bool, str]:
        """Change flight mode with ArduCopter's checks."""
        if mode is self.mode:
            return True, ""
        reason = ""
        # Disarmed, ArduCopter leaves the position check to arming, except for AUTO.
        checked = self.armed or mode is FlightMode.AUTO
        if checked and mode.requires_position and not self.position_ok:
            reason = f"Mode change to {mode.name} failed: requires position"
        elif mode is FlightMode.AUTO and not self.mission.has_commands:
            reason = f"Mode change to {mode.name} failed: init failed"
        if reason:
            self.emit(StatusText(SEVERITY_WARNING, reason))
            return False, reason
        if self.mode is FlightMode.AUTO:
            self.mission.stop()
        self.mode = mode
        self._enter_mode(mode)
        self.emit(ModeChanged(mode))
        return True, ""

    def _enter_mode(self, mode: FlightMode) -> None:
        if not (self.armed and self.flying):
            return
        here, g = self.position, self.guidance
        if mode in (FlightMode.GUIDED, FlightMode.LOITER):
            g.set_yaw_hold()
            g.hold(here)
        elif mode is FlightMode.AUTO:
            self.mission.start_or_resume()
        elif mode is FlightMode.RTL:
            g.rtl(here)
        elif mode is FlightMode.LAND:
            g.set_yaw_hold()
            g.land(here)

    def start_mission(self, first_item: int = 0) -> tuple[bool, str]:
        """MAV_CMD_MISSION_START: switch to AUTO and run the mission (take off if armed).

        As on ArduCopter, a disarmed vehicle is switched to AUTO and waits.
        """
        ok, reason = self.set_mode(FlightMode.AUTO)
        if not ok:
            return ok, reason
        if first_item > 0:
            self.mission.set_current(first_item)
        if self.armed and not self.mission.running:
            self.mission.start_or_resume()
        return True, ""

    def takeoff(self, alt_m: float) -> tuple[bool, str]:
        """MAV_CMD_NAV_TAKEOFF in GUIDED: climb to ``alt_m`` above home."""
        if self.mode is not FlightMode.GUIDED:
            return False, "Takeoff: requires GUIDED mode"
        if not self.armed:
            return False, "Takeoff: not armed"
        if self.flying:
            return False, "Takeoff: already flying"
        if not alt_m > 0.0:
            return False, "Takeoff: altitude must be > 0"
        self.begin_flight()
        self.guidance.takeoff(self.position, alt_m)
        return True, ""

    def land(self) -> tuple[bool, str]:
        """Switch to LAND."""
        return self.set_mode(FlightMode.LAND)

    def rtl(self) -> tuple[bool, str]:
        """Switch to RTL."""
        return self.set_mode(FlightMode.RTL)

    def guided_goto(self, lat: float, lon: float, rel_alt: float) -> tuple[bool, str]:
        """Fly to a point in GUIDED (SET_POSITION_TARGET_GLOBAL_INT, DO_REPOSITION)."""
        if self.mode is not FlightMode.GUIDED or not self.flying:
            return False, "Guided: not flying in GUIDED"
        if not (abs(lat) <= 90.0 and abs(lon) <= 180.0 and math.isfinite(rel_alt)):
            return False, "Guided: bad location"
        enu = self.frame.to_enu(lat, lon, self.home.alt)
        self.guidance.set_yaw_default()
        self.guidance.goto((float(enu[0]), float(enu[1]), rel_alt))
        return True, ""

    # -- missions ---------------------------------------------------------------------------
    def set_mission(self, items: Sequence[MissionItem], has_home_item: bool) -> None:
        """Store a mission (seq 0 is home when ``has_home_item``, as on ArduPilot)."""
        was_auto_running = self.mission.running
        self.mission.set_mission(items, has_home_item)
        if was_auto_running and self.flying:
            self.guidance.hold(self.position)
        self.emit(MissionCurrent(0, self.mission.total))

    def set_current(self, seq: int) -> bool:
        """MISSION_SET_CURRENT."""
        return self.mission.set_current(seq)

    @property
    def mission_complete(self) -> bool:
        """True after the mission's last item, until it is started again or replaced."""
        return self.mission.complete

    def mission_finished(self) -> None:
        """Called by the executor after the last item: disarm on the ground, else hold."""
        if self.landed:
            if self.armed:
                self._disarm()
        elif self.guidance.task is not Task.HOLD:
            self.guidance.hold(self.position)

    def do_command(self, item: MissionItem, executor: MissionExecutor | None = None) -> bool:
        """Run a DO / CONDITION command now (mission item or COMMAND_LONG).

        False if the command is unknown or its location is invalid.
        """
        try:
            return do_items.execute(self, item, executor or self.mission)
        except ValueError:
            return False

    # -- camera and gimbal --------------------------------------------------------------------
    def take_photo(self) -> PhotoCaptured | None:
        """Trigger the camera now; the photo is recorded and queued as an event.

        None (nothing taken) when no camera is configured (CAM1_TYPE 0).
        """
        if not self.camera_configured:
            return None
        st = self.state
        photo = self.camera.capture(self.time_s, st.geodetic, st.heading_deg, self.gimbal)
        self.emit(photo)
        return photo

    # -- parameters -------------------------------------------------------------------------------
    def set_param(self, name: str, value: float) -> bool:
        """Set an ArduPilot-named parameter (or alias); False if unknown."""
        return self.param_table.set(name, value)

    def get_param(self, name: str) -> float | None:
        """A parameter's value, or None if unknown."""
        return self.param_table.get(name)

    def params(self) -> dict[str, float]:
        """All parameters, aliases included."""
        return self.param_table.all()


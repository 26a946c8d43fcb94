"""ArduCopter's GCS failsafe for the ArduPilot personality: no GCS heartbeat -> FS_GCS_ENABLE's action.

ArduCopter (events.cpp, ``failsafe_gcs_check`` at 3.3 Hz) looks at the last HEARTBEAT
from its ground station (system SYSID_MYGCS); once one has been seen, silence longer
than FS_GCS_TIMEOUT s (vehicle time) with FS_GCS_ENABLE non-zero starts the failsafe:

- disarmed: only "GCS Failsafe"; landed (armed on the ground): disarm, "GCS Failsafe - Disarming";
- LAND with FS_OPTIONS bit 3 (continue if landing): "GCS Failsafe - Continuing Landing";
- AUTO with FS_OPTIONS bit 1 (GCS continue if auto): "GCS Failsafe - Continuing Auto Mode";
- a pilot-controlled mode (LOITER, ...) with FS_OPTIONS bit 4 (the default 16):
  "GCS Failsafe - Continuing Pilot Control";
- otherwise "GCS Failsafe" and the action: 1 and 2 RTL, 5 LAND, 3 / 6 (SmartRTL, AUTO_RTL)
  RTL, 4 / 7 (SmartRTL-or-land, brake-or-land) LAND, any other value RTL. The sim has no
  SmartRTL, AUTO_RTL or BRAKE mode, so those end in the mode ArduPilot falls back to.

A heartbeat after the failsafe says "GCS Failsafe Cleared" (the mode is not changed back).
Defaults as the real ArduCopter V4.7 of ../shared/sitl reports them: FS_GCS_ENABLE 0,
FS_GCS_TIMEOUT 5, FS_OPTIONS 16.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

CHECK_PERIOD_S = 0.3  #: ArduCopter checks in its 3.3 Hz loop
GCS_CONTINUE_IF_AUTO = 1 << 1  #: FS_OPTIONS bits (ArduCopter's FailsafeOption)
CONTINUE_IF_LANDING = 1 << 3
GCS_CONTINUE_IF_PILOT_CONTROL = 1 << 4
#: modes whose ``is_autopilot()`` is false in ArduCopter (the pilot flies)
PILOT_MODES = frozenset({"STABILIZE", "ACRO", "ALT_HOLD", "LOITER", "POSHOLD", "SPORT", "DRIFT", "FLOWHOLD"})
ACTION_MODES = {1: "RTL", 2: "RTL", 3: "RTL", 4: "LAND", 5: "LAND", 6: "RTL", 7: "LAND"}
WARNING = mavlink.MAV_SEVERITY_WARNING


class GcsFailsafe:
    """The GCS failsafe state of one simulated vehicle (see the module docstring)."""

    def __init__(self) -> None:
        self.last_heard_s: float | None = None  #: vehicle time of the GCS's last heartbeat
        self.active = False
        self.triggered = 0  #: failsafes started so far
        self._next_check = 0.0

    def heard(self, time_s: float) -> None:
        """A HEARTBEAT from the vehicle's ground station arrived at ``time_s``."""
        self.last_heard_s = time_s

    def check(self, time_s: float, state: Callable[[], Any], param: Callable[[str], float],
              statustext: Callable[[int, str], None], set_mode: Callable[[str], object],
              disarm: Callable[[], object]) -> None:
        """Look once (at most every CHECK_PERIOD_S of vehicle time); start or clear the failsafe."""
        if time_s < self._next_check:
            return
        self._next_check = time_s + CHECK_PERIOD_S
        enable = int(param("FS_GCS_ENABLE"))
        if enable == 0 or self.last_heard_s is None:
            return
        silent = time_s - self.last_heard_s > param("FS_GCS_TIMEOUT")
        if not silent:
            if self.active:
                self.active = False
                statustext(WARNING, "GCS Failsafe Cleared")
            return
        if self.active:
            return
        self.active = True
        self.triggered += 1
        self._act(enable, state(), int(param("FS_OPTIONS")), statustext, set_mode, disarm)

    @staticmethod
    def _act(enable: int, s: Any, options: int, statustext: Callable[[int, str], None],
             set_mode: Callable[[str], object], disarm: Callable[[], object]) -> None:
        mode = s.mode.name
        if not s.armed:
            statustext(WARNING, "GCS Failsafe")
        elif s.landed:
            disarm()
            statustext(WARNING, "GCS Failsafe - Disarming")
        elif mode == "LAND" and options & CONTINUE_IF_LANDING:
            statustext(WARNING, "GCS Failsafe - Continuing Landing")
        elif mode == "AUTO" and options & GCS_CONTINUE_IF_AUTO:
            statustext(WARNING, "GCS Failsafe - Continuing Auto Mode")
        elif mode in PILOT_MODES and options & GCS_CONTINUE_IF_PILOT_CONTROL:
            statustext(WARNING, "GCS Failsafe - Continuing Pilot Control")
        else:
            statustext(WARNING, "GCS Failsafe")
            target = ACTION_MODES.get(enable, "RTL")
            if mode != target and not (target == "RTL" and mode == "LAND"):
                set_mode(target)

"""Checks before arming that a real crew needs: the battery, and the vehicle's GCS failsafe.

The battery check is the simple one for now: SYS_STATUS.battery_remaining must be at or
above the reserve (the real ArduCopter SITL reported 0 % and ``fly`` armed anyway). A
mission-energy check can replace the reserve when the energy model lands.

FS_GCS_ENABLE decides what the vehicle itself does when it stops hearing us: with 0
(ArduCopter's default) it flies its AUTO mission on without a GCS, which is why a lost
link must not end our log of the flight.
"""

from __future__ import annotations

import time
from typing import Any

from gcs_planner.errors import FlightError

#: ArduCopter FS_GCS_ENABLE values (ArduCopter/Parameters.cpp)
FS_GCS_ACTIONS = {
    0: "disabled: the vehicle flies its mission on without us",
    1: "RTL",
    2: "continue the mission in AUTO (RTL otherwise)",
    3: "SmartRTL, else RTL",
    4: "SmartRTL, else land",
    5: "land",
    6: "auto DO_LAND_START / RTL",
    7: "brake, else land",
}


def battery_percent(link: Any, wait_s: float = 3.0) -> int | None:
    """The vehicle's battery_remaining (%) from SYS_STATUS, None when it does not say."""
    deadline = time.monotonic() + wait_s
    while (status := link.latest("SYS_STATUS")) is None and time.monotonic() < deadline:
        time.sleep(0.05)
    if status is None or status.battery_remaining < 0:  # -1: the vehicle does not know
        return None
    return int(status.battery_remaining)


def check_battery(pct: int | None, reserve_pct: int) -> str:
    """Raise FlightError below the reserve; else the line to show."""
    if pct is None:
        return "battery: the vehicle reports no remaining charge; check it yourself"
    if pct < reserve_pct:
        raise FlightError(f"battery at {pct} %, below the {reserve_pct} % reserve: not arming "
                          "(charge or swap it; --battery-reserve sets the reserve)")
    return f"battery {pct} % (reserve {reserve_pct} %)"


def read_param(link: Any, name: str, timeout: float = 2.0) -> float | None:
    """One parameter by name (PARAM_REQUEST_READ), None if the vehicle does not answer."""
    with link.subscribe(("PARAM_VALUE",)) as sub:
        for _ in range(2):
            link.send(link.mav.param_request_read_encode(
                link.target_system, link.target_component, name.encode(), -1))
            deadline = time.monotonic() + timeout / 2
            while (left := deadline - time.monotonic()) > 0:
                msg = sub.get(left)
                if msg is None:
                    break
                pid = msg.param_id
                pid = pid.decode(errors="replace") if isinstance(pid, bytes) else pid
                if pid.rstrip("\x00") == name:
                    return float(msg.param_value)
    return None


def gcs_failsafe_line(value: float | None) -> str:
    """What the vehicle will do on its own if the link is lost, in words."""
    if value is None:
        return "FS_GCS_ENABLE unknown (no answer): on a lost link the vehicle does what it is set to"
    action = FS_GCS_ACTIONS.get(int(value), f"action {int(value)}")
    return f"FS_GCS_ENABLE={int(value)}: on a lost link the vehicle will {action}" if int(value) else \
        f"FS_GCS_ENABLE=0 (GCS failsafe {action}); we keep listening until it lands"

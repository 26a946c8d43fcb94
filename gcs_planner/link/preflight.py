"""Checks before arming that a real crew needs: the battery, and the vehicle's GCS failsafe.

The battery check (the real ArduCopter SITL reported 0 % and ``fly`` armed anyway):
the energy the mission needs (:func:`gcs_planner.mission.sortie_energy.mission_cost`,
the flight-time model's seconds times ``uav.battery``'s powers) plus the reserve
(``--battery-reserve`` % of the pack) must fit in what the vehicle has left:
SYS_STATUS.battery_remaining x BATT_CAPACITY (mAh, read from the vehicle) x the
battery voltage (SYS_STATUS, else BATTERY_STATUS), at most ``uav.battery.energy_wh`` (the
pack the mission's sorties were sized with: mAh x a charged LiPo's 4.2 V a cell is 13 %
more than its nominal energy). A vehicle that does not say its capacity or voltage is
taken to carry ``uav.battery.energy_wh``. The reserve defaults to ``uav.battery.reserve``
(25 %), the one the sorties were sized with, so a sortie ``plan`` fitted is not refused.

FS_GCS_ENABLE decides what the vehicle itself does when it stops hearing us: with 0
(ArduCopter's default) it flies its AUTO mission on without a GCS, which is why a lost
link must not end our log of the flight.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from gcs_planner.config import BatterySpec, UavSpec
from gcs_planner.errors import FlightError
from gcs_planner.link.params import read_params
from gcs_planner.mission.flight_time import WpNavParams
from gcs_planner.mission.model import Mission
from gcs_planner.mission.sortie_energy import LegCost, mission_cost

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


#: the pack's capacity parameter (mAh) by autopilot
CAPACITY_PARAM = {"ardupilot": "BATT_CAPACITY", "px4": "BAT1_CAPACITY"}


@dataclass(frozen=True)
class BatteryReading:
    """What the vehicle says about its battery (None: it does not say)."""

    remaining_pct: int | None  #: SYS_STATUS.battery_remaining
    voltage_v: float | None  #: SYS_STATUS.voltage_battery, else the BATTERY_STATUS cells' sum
    capacity_mah: float | None  #: BATT_CAPACITY (PX4: BAT1_CAPACITY); None when 0 / unset


def read_battery(link: Any, wait_s: float = 3.0, param_timeout: float = 1.0) -> BatteryReading:
    """The vehicle's remaining charge, voltage and capacity (SYS_STATUS, BATTERY_STATUS, a parameter)."""
    pct = battery_percent(link, wait_s)
    status = link.latest("SYS_STATUS")
    volts = None
    if status is not None and 0 < status.voltage_battery < 65535:  # UINT16_MAX: unknown
        volts = status.voltage_battery / 1000.0
    elif (bs := link.latest("BATTERY_STATUS")) is not None:
        cells = [v for v in bs.voltages if 0 < v < 65535]
        volts = sum(cells) / 1000.0 if cells else None
    capacity = None
    if pct is not None:  # without a charge there is nothing to multiply
        autopilot = getattr(getattr(link, "autopilot", None), "value", "ardupilot")
        value = read_param(link, CAPACITY_PARAM.get(autopilot, "BATT_CAPACITY"), param_timeout)
        capacity = value if value is not None and value > 0 else None
    return BatteryReading(pct, volts, capacity)


def mission_energy(mission: Mission, battery: BatterySpec, params: WpNavParams | None = None) -> LegCost:
    """The mission's estimated time and energy (the flight-time model x ``battery``'s powers)."""
    return mission_cost(mission, UavSpec(battery=battery), params)


def check_battery_energy(reading: BatteryReading, need: LegCost, battery: BatterySpec,
                         reserve_pct: int) -> str:
    """Raise FlightError when the mission's energy and the reserve do not fit; else the line to show.

    Parameters
    ----------
    reading : what the vehicle reports (:func:`read_battery`).
    need : the mission's estimated cost (:func:`mission_energy`).
    battery : ``uav.battery``: its powers made ``need``; its ``energy_wh`` stands in for
        the pack when the vehicle does not give its capacity and voltage.
    reserve_pct : the reserve, % of the pack, kept unused at landing.
    """
    pct = reading.remaining_pct
    if pct is None:
        return (f"battery: the vehicle reports no remaining charge; the mission needs "
                f"{need.energy_wh:.1f} Wh ({need.time_s:.0f} s): check the battery yourself")
    if reading.capacity_mah is not None and reading.voltage_v is not None:
        pack_wh = reading.capacity_mah / 1000.0 * reading.voltage_v
        pack = f"{reading.capacity_mah:.0f} mAh x {reading.voltage_v:.2f} V = {pack_wh:.1f} Wh"
        if round(pack_wh, 1) > round(battery.energy_wh, 1):  # more as shown, not by rounding
            # mAh x the present voltage counts a charged LiPo at 4.2 V a cell, 13 % above its
            # 3.7 V nominal energy; the pack the sorties were sized with bounds it
            pack = (f"uav.battery.energy_wh {battery.energy_wh:.1f} Wh; the vehicle's {pack} at "
                    "its present voltage is more")
            pack_wh = battery.energy_wh
    else:
        pack_wh = battery.energy_wh
        missing = "capacity" if reading.capacity_mah is None else "voltage"
        pack = f"uav.battery.energy_wh {pack_wh:.1f} Wh (the vehicle gives no {missing})"
    have = pct / 100.0 * pack_wh
    reserve = reserve_pct / 100.0 * pack_wh
    numbers = (f"the mission needs {need.energy_wh:.1f} Wh ({need.time_s:.0f} s at "
               f"{battery.hover_power_w:.0f} W hover / {battery.cruise_power_w:.0f} W cruise)"
               f" + {reserve:.1f} Wh reserve ({reserve_pct} %) = {need.energy_wh + reserve:.1f} Wh;"
               f" the vehicle has {have:.1f} Wh ({pct} % of {pack})")
    if have < need.energy_wh + reserve:
        raise FlightError(f"battery too low: {numbers}: not arming (charge or swap it, or fly a"
                          " shorter mission: plan --sorties; --battery-reserve sets the reserve)")
    return f"battery: {numbers}: fits, {have - need.energy_wh - reserve:.1f} Wh to spare"


def read_param(link: Any, name: str, timeout: float = 2.0) -> float | None:
    """One parameter by name (PARAM_REQUEST_READ, asked twice), None if the vehicle does not answer."""
    return read_params(link, (name,), timeout / 2, retries=1)[name]


def gcs_failsafe_line(value: float | None) -> str:
    """What the vehicle will do on its own if the link is lost, in words."""
    if value is None:
        return "FS_GCS_ENABLE unknown (no answer): on a lost link the vehicle does what it is set to"
    action = FS_GCS_ACTIONS.get(int(value), f"action {int(value)}")
    return f"FS_GCS_ENABLE={int(value)}: on a lost link the vehicle will {action}" if int(value) else \
        f"FS_GCS_ENABLE=0 (GCS failsafe {action}); we keep listening until it lands"

"""Checks before arming that a real crew needs: the battery, its failsafe, the GCS failsafe.

The battery check (the real ArduCopter SITL reported 0 % and ``fly`` armed anyway): the
energy the mission needs, as ``plan`` computed and recorded it
(:class:`~gcs_planner.mission.energy_plan.EnergyPlan`: the flight-time model's seconds
by phase times the vehicle's powers), plus the reserve (a fraction of the pack) must fit
in what the vehicle has left: SYS_STATUS.battery_remaining x BATT_CAPACITY (mAh, read
from the vehicle) x the battery voltage (SYS_STATUS, else BATTERY_STATUS), at most the
plan's pack (``uav.battery.energy_wh``: mAh x a charged LiPo's 4.2 V a cell is 13 % more
than its nominal energy). A vehicle that does not say its capacity or voltage is taken
to carry the plan's pack. The reserve defaults to the plan's (``uav.battery.reserve``,
25 %), the one the sorties were sized with, so a sortie ``plan`` fitted is not refused.

The battery failsafe (:func:`read_battery_failsafe`, :func:`battery_failsafe_lines`):
whether the vehicle itself would act (RTL, land) before the planned reserve is
crossed. ArduPilot acts when the mAh left fall below BATT_LOW_MAH / BATT_CRT_MAH
(BATT_FS_LOW_ACT / BATT_FS_CRT_ACT; 0 = warn only) or the voltage below BATT_LOW_VOLT /
BATT_CRT_VOLT; PX4 acts by COM_LOW_BAT_ACT at the fractions left BAT_CRIT_THR /
BAT_EMERGEN_THR. The reserve is crossed when the pack has ``reserve`` of its
capacity left; a threshold below that (or none, or a warn-only action) is said before
arming, as a warning.

FS_GCS_ENABLE decides what the vehicle itself does when it stops hearing us: with 0
(ArduCopter's default) it flies its AUTO mission on without a GCS, which is why a lost
link must not end our log of the flight.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from gcs_planner.autopilot import Autopilot, family_of
from gcs_planner.errors import FlightError
from gcs_planner.link.params import read_params
from gcs_planner.mission.energy_plan import EnergyPlan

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


def check_battery(pct: int | None, reserve: float) -> str:
    """Raise FlightError below the reserve (a fraction of the pack); else the line to show."""
    if pct is None:
        return "battery: the vehicle reports no remaining charge; check it yourself"
    if pct < 100.0 * reserve - 1e-9:
        raise FlightError(f"battery at {pct} %, below the {_pct(reserve)} reserve: not arming "
                          "(charge or swap it; --battery-reserve sets the reserve)")
    return f"battery {pct} % (reserve {_pct(reserve)})"


def _pct(fraction: float) -> str:
    """A fraction as the percent a crew reads: 0.25 -> '25 %'."""
    return f"{100.0 * fraction:.0f} %" if abs(100 * fraction - round(100 * fraction)) < 1e-6 \
        else f"{100.0 * fraction:.1f} %"


#: the pack's capacity parameter (mAh) by autopilot
CAPACITY_PARAM = {Autopilot.ARDUPILOT: "BATT_CAPACITY", Autopilot.PX4: "BAT1_CAPACITY"}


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
        value = read_param(link, CAPACITY_PARAM.get(family_of(link), "BATT_CAPACITY"), param_timeout)
        capacity = value if value is not None and value > 0 else None
    return BatteryReading(pct, volts, capacity)


def check_battery_energy(reading: BatteryReading, plan: EnergyPlan, reserve: float) -> str:
    """Raise FlightError when the mission's energy and the reserve do not fit; else the line to show.

    Parameters
    ----------
    reading : what the vehicle reports (:func:`read_battery`).
    plan : the mission's planned energy (recorded by ``plan``); its ``pack_wh`` stands in
        for the pack when the vehicle does not give its capacity and voltage.
    reserve : the fraction of the pack kept unused at landing.
    """
    pct = reading.remaining_pct
    need = plan.need_wh
    if pct is None:
        return (f"battery: the vehicle reports no remaining charge; the mission needs "
                f"{need:.1f} Wh ({plan.time_s:.0f} s): check the battery yourself")
    pack_wh, pack = pack_energy(reading, plan.pack_wh)
    have = pct / 100.0 * pack_wh
    kept = reserve * pack_wh
    numbers = (f"the mission needs {need:.1f} Wh ({plan.time_s:.0f} s at "
               f"{plan.hover_w:.0f} W hover / {plan.cruise_w:.0f} W cruise)"
               f" + {kept:.1f} Wh reserve ({_pct(reserve)}) = {need + kept:.1f} Wh;"
               f" the vehicle has {have:.1f} Wh ({pct} % of {pack})")
    if have < need + kept:
        raise FlightError(f"battery too low: {numbers}: not arming (charge or swap it, or fly a"
                          " shorter mission: plan --sorties; --battery-reserve sets the reserve)")
    return f"battery: {numbers}: fits, {have - need - kept:.1f} Wh to spare"


def pack_energy(reading: BatteryReading, planned_wh: float) -> tuple[float, str]:
    """The pack's energy (Wh) and how it was found: the vehicle's capacity x voltage, at
    most the planned pack; the planned pack when the vehicle does not say."""
    if reading.capacity_mah is not None and reading.voltage_v is not None:
        pack_wh = reading.capacity_mah / 1000.0 * reading.voltage_v
        pack = f"{reading.capacity_mah:.0f} mAh x {reading.voltage_v:.2f} V = {pack_wh:.1f} Wh"
        if round(pack_wh, 1) > round(planned_wh, 1):  # more as shown, not by rounding
            # mAh x the present voltage counts a charged LiPo at 4.2 V a cell, 13 % above its
            # 3.7 V nominal energy; the pack the sorties were sized with bounds it
            return planned_wh, (f"the planned pack {planned_wh:.1f} Wh; the vehicle's {pack} at "
                                "its present voltage is more")
        return pack_wh, pack
    missing = "capacity" if reading.capacity_mah is None else "voltage"
    return planned_wh, f"the planned pack {planned_wh:.1f} Wh (the vehicle gives no {missing})"


@dataclass(frozen=True)
class BatteryFailsafe:
    """The vehicle's own battery failsafe, as its parameters say (None: not answered)."""

    autopilot: Autopilot
    values: dict  #: parameter name -> value


#: what each autopilot's battery failsafe is set by
FAILSAFE_PARAMS = {
    Autopilot.ARDUPILOT: ("BATT_CAPACITY", "BATT_LOW_MAH", "BATT_CRT_MAH", "BATT_FS_LOW_ACT", "BATT_FS_CRT_ACT",
                  "BATT_LOW_VOLT", "BATT_CRT_VOLT"),
    Autopilot.PX4: ("COM_LOW_BAT_ACT", "BAT_LOW_THR", "BAT_CRIT_THR", "BAT_EMERGEN_THR"),
}
#: ArduPilot BATT_FS_*_ACT values (AP_BattMonitor: Failsafe_Action); 0 only warns
ARDUPILOT_FS_ACTIONS = {0: "warn only", 1: "land", 2: "RTL", 3: "SmartRTL or RTL", 4: "SmartRTL or land",
                        5: "terminate", 6: "auto DO_LAND_START or RTL", 7: "brake or land"}
#: PX4 COM_LOW_BAT_ACT: (what, the threshold it acts at)
PX4_FS_ACTIONS = {0: ("warn only", None), 1: ("return", "BAT_CRIT_THR"), 2: ("land", "BAT_EMERGEN_THR"),
                  3: ("return", "BAT_CRIT_THR")}


def read_battery_failsafe(link: Any, timeout: float = 2.0) -> BatteryFailsafe:
    """The battery failsafe parameters of the connected vehicle (PARAM_REQUEST_READ)."""
    autopilot = family_of(link)
    names = FAILSAFE_PARAMS.get(autopilot, FAILSAFE_PARAMS[Autopilot.ARDUPILOT])
    return BatteryFailsafe(autopilot, dict(read_params(link, names, timeout / 2.0, retries=1)))


def battery_failsafe_lines(fs: BatteryFailsafe, reserve: float) -> list[str]:
    """Lines saying whether the vehicle acts before the planned reserve is crossed
    (a line starting "WARNING:" when it would not, or cannot be told)."""
    v = fs.values
    if fs.autopilot is Autopilot.PX4:
        return _px4_failsafe(v, reserve)
    capacity = v.get("BATT_CAPACITY")
    reserve_mah = reserve * capacity if capacity else None
    acting = []  # (name, mAh) of thresholds with an action
    out = []
    for level, mah_key, act_key in (("low", "BATT_LOW_MAH", "BATT_FS_LOW_ACT"),
                                    ("critical", "BATT_CRT_MAH", "BATT_FS_CRT_ACT")):
        mah, act = v.get(mah_key), v.get(act_key)
        if act is None or mah is None:
            continue
        what = ARDUPILOT_FS_ACTIONS.get(int(act), f"action {int(act)}")
        if int(act) != 0 and mah > 0:
            acting.append((level, mah_key, mah, what))
    if capacity is None or not v:
        return ["WARNING: battery failsafe: the vehicle did not say its BATT_* parameters; "
                "check BATT_LOW_MAH / BATT_FS_LOW_ACT yourself"]
    need = f"{reserve_mah:.0f} mAh ({_pct(reserve)} of BATT_CAPACITY {capacity:.0f} mAh)"
    early = [a for a in acting if reserve_mah is not None and a[2] >= reserve_mah - 1e-6]
    if early:
        level, key, mah, what = max(early, key=lambda a: a[2])
        out.append(f"battery failsafe: {key} {mah:.0f} mAh ({what}) acts before the planned reserve "
                   f"of {need} is crossed")
    elif acting:
        level, key, mah, what = max(acting, key=lambda a: a[2])
        out.append(f"WARNING: battery failsafe: the {level} failsafe acts ({what}) only at {key} "
                   f"{mah:.0f} mAh left, below the planned reserve of {need}: the vehicle would fly "
                   f"into its reserve first; set {key} >= {reserve_mah:.0f}")
    else:
        volts = ", ".join(f"{k} {v[k]:g} V" for k in ("BATT_LOW_VOLT", "BATT_CRT_VOLT") if v.get(k))
        acts = [int(v.get(k) or 0) for k in ("BATT_FS_LOW_ACT", "BATT_FS_CRT_ACT")]
        why = ("BATT_FS_LOW_ACT and BATT_FS_CRT_ACT are 0 (warn only)" if not any(acts) else
               "BATT_LOW_MAH and BATT_CRT_MAH are 0 (no mAh threshold)"
               + (f"; it acts on voltage only ({volts}), which says nothing of the reserve" if volts else ""))
        out.append(f"WARNING: battery failsafe: nothing acts before the planned reserve of {need} is "
                   f"crossed: {why}; set BATT_LOW_MAH >= {reserve_mah:.0f} with BATT_FS_LOW_ACT 2 (RTL)")
    return out


def _px4_failsafe(v: dict, reserve: float) -> list[str]:
    act = v.get("COM_LOW_BAT_ACT")
    if act is None:
        return ["WARNING: battery failsafe: the vehicle did not say COM_LOW_BAT_ACT; check it yourself"]
    what, key = PX4_FS_ACTIONS.get(int(act), (f"action {int(act)}", None))
    threshold = v.get(key) if key else None
    if key is None:
        return [f"WARNING: battery failsafe: COM_LOW_BAT_ACT {int(act)} ({what}): nothing acts before "
                f"the planned reserve of {_pct(reserve)} is crossed"]
    if threshold is None:
        return [f"WARNING: battery failsafe: COM_LOW_BAT_ACT {int(act)} ({what}) at {key}, which the "
                "vehicle did not say"]
    if threshold >= reserve - 1e-9:
        return [f"battery failsafe: COM_LOW_BAT_ACT {int(act)} ({what}) at {key} {_pct(threshold)} left, "
                f"before the planned reserve of {_pct(reserve)} is crossed"]
    return [f"WARNING: battery failsafe: COM_LOW_BAT_ACT {int(act)} ({what}) acts only at {key} "
            f"{_pct(threshold)} left, below the planned reserve of {_pct(reserve)}: set {key} >= {reserve:g}"]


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

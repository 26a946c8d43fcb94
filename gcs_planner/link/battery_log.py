"""A flight's battery and motion, read from a telemetry log (.tlog) or a dataflash log (.BIN).

:func:`read_battery_log` turns either kind of log (pymavlink's ``mavutil`` reads both) into
one :class:`BatteryLog`: at every battery sample, the vehicle's own clock, the battery's
volts and amps, and the motion at that moment (height above home, horizontal and
vertical speed, north/east velocity), whether it was armed, plus the parameters the log
carries (PARAM_VALUE in a tlog, PARM in a dataflash log). It is what ``calibrate`` fits
the vehicle's powers on (:mod:`gcs_planner.analysis.power_fit`).

Where each quantity comes from:

============== ============================================ ===========================
quantity        tlog (MAVLink as received)                   dataflash .BIN
============== ============================================ ===========================
clock           GLOBAL_POSITION_INT.time_boot_ms             TimeUS of the BAT record
volts, amps     SYS_STATUS (else BATTERY_STATUS)             BAT Volt, Curr
height          GLOBAL_POSITION_INT.relative_alt             POS RelHomeAlt
velocity        GLOBAL_POSITION_INT vx, vy, vz               XKF1 (core 0) VN, VE, VD
armed           HEARTBEAT base_mode of the autopilot         EV 10 / 11, ARM ArmState
parameters      PARAM_VALUE (the last value of each)         PARM (the last value)
============== ============================================ ===========================

A flight folder written by ``fly`` is read through its ``flight.tlog``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gcs_planner.errors import ConfigError
from gcs_planner.tlog import AutopilotArmed, vehicle_messages

#: what a log file of each kind is called
TLOG_SUFFIXES = (".tlog",)
BIN_SUFFIXES = (".bin",)
#: a dataflash log's events (ArduPilot AP_Logger LogEvent)
_EV_ARMED, _EV_DISARMED = 10, 11


@dataclass(frozen=True)
class BatteryLog:
    """Battery samples of one flight with the motion at each (arrays of equal length).

    Attributes
    ----------
    source : str
        The file read.
    t : ndarray
        Vehicle seconds (boot clock) of each sample.
    volts, amps : ndarray
        Battery voltage (V) and current (A).
    alt : ndarray
        Height above home (m).
    vn, ve, vz : ndarray
        North, east and upward velocity (m/s).
    armed : ndarray of bool
        Whether the motors were armed.
    params : dict
        The vehicle parameters the log carries (name -> last value).
    """

    source: str
    t: np.ndarray
    volts: np.ndarray
    amps: np.ndarray
    alt: np.ndarray
    vn: np.ndarray
    ve: np.ndarray
    vz: np.ndarray
    armed: np.ndarray
    params: dict = field(default_factory=dict)

    @property
    def watts(self) -> np.ndarray:
        """Battery power (W) of each sample."""
        return self.volts * self.amps

    @property
    def ground_speed(self) -> np.ndarray:
        """Horizontal speed (m/s) of each sample."""
        return np.hypot(self.vn, self.ve)

    def armed_span(self) -> tuple[int, int] | None:
        """First and last sample index (inclusive) of the longest armed run, None if never armed."""
        idx = np.flatnonzero(self.armed)
        if idx.size == 0:
            return None
        breaks = np.flatnonzero(np.diff(idx) > 1)
        starts = np.concatenate(([idx[0]], idx[breaks + 1]))
        ends = np.concatenate((idx[breaks], [idx[-1]]))
        k = int(np.argmax(self.t[ends] - self.t[starts]))
        return int(starts[k]), int(ends[k])

    def energy_wh(self, first: int = 0, last: int | None = None) -> float:
        """Energy (Wh) between two samples: volts x amps integrated over the vehicle's clock."""
        last = len(self.t) - 1 if last is None else last
        w, t = self.watts[first:last + 1], self.t[first:last + 1]
        return float(np.sum(0.5 * (w[1:] + w[:-1]) * np.diff(t)) / 3600.0) if len(t) > 1 else 0.0


def log_file(path: str | Path) -> Path:
    """The log file a FLIGHT argument names: the file itself, or a ``fly`` folder's flight.tlog."""
    p = Path(path)
    if p.is_dir():
        for name in ("flight.tlog", "flight.BIN"):
            if (p / name).is_file():
                return p / name
        logs = sorted(p.glob("*.tlog")) + sorted(p.glob("*.BIN")) + sorted(p.glob("*.bin"))
        if not logs:
            raise ConfigError(str(p), None, "no flight.tlog (nor any .tlog / .BIN) in this folder, "
                                            "expected a folder written by fly or a log file")
        return logs[0]
    if not p.is_file():
        raise ConfigError(str(p), None, "not found, expected a flight folder, a .tlog or a dataflash .BIN")
    if p.suffix.lower() not in TLOG_SUFFIXES + BIN_SUFFIXES:
        raise ConfigError(str(p), None, f"unknown log kind {p.suffix!r}, expected .tlog or .BIN")
    return p


def read_battery_log(path: str | Path) -> BatteryLog:
    """Read a flight folder, a .tlog or a dataflash .BIN into a :class:`BatteryLog`.

    Raises
    ------
    ConfigError
        The file is missing, of an unknown kind, unreadable, or has no battery samples.
    """
    p = log_file(path)
    try:
        rows, params = (_read_bin(p) if p.suffix.lower() in BIN_SUFFIXES else _read_tlog(p))
    except (OSError, ValueError, TypeError, IndexError, KeyError) as exc:  # pymavlink on garbage
        raise ConfigError(str(p), None, f"unreadable log ({type(exc).__name__}: {exc})") from None
    if len(rows) < 10:
        raise ConfigError(str(p), None, f"{len(rows)} battery samples, expected a flight log with a "
                                        "battery monitor (SYS_STATUS / BATTERY_STATUS, or BAT records)")
    a = np.array(rows, dtype=float)
    order = np.argsort(a[:, 0], kind="stable")
    a = a[order]
    return BatteryLog(str(p), a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5], a[:, 6],
                     a[:, 7] > 0.5, params)


def _connection(path: Path):  # noqa: ANN202 - pymavlink's reader classes
    from pymavlink import mavutil

    return mavutil.mavlink_connection(str(path), robust_parsing=True)


def _read_tlog(path: Path) -> tuple[list[tuple[float, ...]], dict]:
    params: dict[str, float] = {}
    rows: list[tuple[float, ...]] = []
    clock = alt = vn = ve = vz = None
    autopilot = AutopilotArmed()
    types = ["SYS_STATUS", "BATTERY_STATUS", "GLOBAL_POSITION_INT", "HEARTBEAT", "PARAM_VALUE"]
    use_status: bool | None = None  # SYS_STATUS when it carries the battery, else BATTERY_STATUS
    for m in vehicle_messages(path, types, robust=True):
        kind = m.get_type()
        if kind == "GLOBAL_POSITION_INT":
            clock, alt = m.time_boot_ms / 1000.0, m.relative_alt / 1000.0
            vn, ve, vz = m.vx / 100.0, m.vy / 100.0, -m.vz / 100.0
        elif kind == "HEARTBEAT":
            autopilot.heartbeat(m)
        elif kind == "PARAM_VALUE":
            name = m.param_id.rstrip("\x00") if isinstance(m.param_id, str) else str(m.param_id)
            if math.isfinite(m.param_value):
                params[name] = float(m.param_value)
        elif clock is not None:
            sample = _battery_sample(m, use_status)
            if sample is None:
                continue
            use_status = kind == "SYS_STATUS"
            rows.append((clock, *sample, alt, vn, ve, vz, float(autopilot.armed)))
    return rows, params


def _battery_sample(m, use_status: bool | None) -> tuple[float, float] | None:  # noqa: ANN001
    """(volts, amps) of a SYS_STATUS or BATTERY_STATUS, None when it carries no battery."""
    if m.get_type() == "SYS_STATUS":
        if use_status is False or m.current_battery < 0 or not 0 < m.voltage_battery < 65535:
            return None
        return m.voltage_battery / 1000.0, m.current_battery / 100.0
    if use_status or m.current_battery < 0:
        return None
    cells = [v for v in m.voltages if 0 < v < 65535]
    return (sum(cells) / 1000.0, m.current_battery / 100.0) if cells else None


def _read_bin(path: Path) -> tuple[list[tuple[float, ...]], dict]:
    log = _connection(path)
    params: dict[str, float] = {}
    rows: list[tuple[float, ...]] = []
    alt = vn = ve = vz = 0.0
    armed: bool | None = None
    pending: list[int] = []  # BAT rows before the log said whether it is armed
    types = ["BAT", "POS", "XKF1", "EV", "ARM", "PARM"]
    while (m := log.recv_match(type=types)) is not None:
        kind = m.get_type()
        if kind == "POS":
            alt = float(m.RelHomeAlt)
        elif kind == "XKF1":
            if int(m.C) == 0:
                vn, ve, vz = float(m.VN), float(m.VE), -float(m.VD)
        elif kind == "EV":
            if int(m.Id) in (_EV_ARMED, _EV_DISARMED):
                armed = _set_armed(rows, pending, int(m.Id) == _EV_ARMED)
        elif kind == "ARM":
            armed = _set_armed(rows, pending, bool(m.ArmState))
        elif kind == "PARM":
            if math.isfinite(float(m.Value)):
                params[str(m.Name)] = float(m.Value)
        elif kind == "BAT" and int(getattr(m, "Inst", 0)) == 0:
            if armed is None:
                pending.append(len(rows))
            rows.append((m.TimeUS / 1e6, float(m.Volt), float(m.Curr), alt, vn, ve, vz, float(bool(armed))))
    if armed is None:  # no event at all: ArduPilot logs only while armed by default (LOG_DISARMED 0)
        _set_armed(rows, pending, False, default=True)
    return rows, params


def _set_armed(rows: list, pending: list[int], state: bool, default: bool | None = None) -> bool:
    """The first arming event also says what the rows before it were: the opposite state
    (a log that starts armed logs its disarm first), or ``default``."""
    before = (not state) if default is None else default
    for i in pending:
        rows[i] = (*rows[i][:-1], float(before))
    pending.clear()
    return state


__all__ = ["BatteryLog", "log_file", "read_battery_log"]

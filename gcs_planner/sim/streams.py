"""Telemetry stream rates and the schedule of what is due, in vehicle (sim) time.

Clients change rates per message with SET_MESSAGE_INTERVAL (microseconds; -1 stops, 0
restores the default) or per ArduPilot stream group with REQUEST_DATA_STREAM (Hz; 0
stops). Periods count sim seconds, so with ``--speedup 20`` a 4 Hz stream arrives 80
times per wall second, as on a sped-up SITL.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

#: default rates in Hz (sim time), close to ArduCopter's SR0_* defaults
DEFAULT_RATES_HZ: dict[str, float] = {
    "HEARTBEAT": 1.0,
    "SYS_STATUS": 2.0,
    "GPS_RAW_INT": 2.0,
    "GLOBAL_POSITION_INT": 4.0,
    "LOCAL_POSITION_NED": 4.0,
    "ATTITUDE": 10.0,
    "VFR_HUD": 4.0,
    "HOME_POSITION": 0.5,
    "EXTENDED_SYS_STATE": 1.0,
    "MISSION_CURRENT": 1.0,
    "MOUNT_STATUS": 1.0,
    "GIMBAL_DEVICE_ATTITUDE_STATUS": 0.0,  # off unless asked for (SET_MESSAGE_INTERVAL)
}

#: REQUEST_DATA_STREAM group -> the streams in it (ArduPilot's grouping)
STREAM_GROUPS: dict[int, tuple[str, ...]] = {
    mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "GPS_RAW_INT", "MISSION_CURRENT"),
    mavlink.MAV_DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"),
    mavlink.MAV_DATA_STREAM_EXTRA1: ("ATTITUDE",),
    mavlink.MAV_DATA_STREAM_EXTRA2: ("VFR_HUD",),
    mavlink.MAV_DATA_STREAM_EXTRA3: ("EXTENDED_SYS_STATE", "HOME_POSITION", "MOUNT_STATUS"),
}
STREAM_GROUPS[mavlink.MAV_DATA_STREAM_ALL] = tuple(
    name for names in STREAM_GROUPS.values() for name in names)

#: fastest rate a client may ask for, sim Hz (the server emits on 50 Hz slices)
MAX_RATE_HZ = 50.0


def message_id(name: str) -> int:
    """MAVLink message id of a message name."""
    return getattr(mavlink, f"MAVLINK_MSG_ID_{name}")


#: message id -> stream name, for SET_MESSAGE_INTERVAL
STREAM_IDS: dict[int, str] = {message_id(name): name for name in DEFAULT_RATES_HZ}


class StreamSchedule:
    """Which streams are due at a sim time; per-stream period in sim seconds."""

    def __init__(self) -> None:
        self.period_s: dict[str, float | None] = {}
        self._next: dict[str, float] = {}
        for name in DEFAULT_RATES_HZ:
            self.set_rate(name, None)

    def set_rate(self, name: str, hz: float | None, now_s: float = 0.0) -> None:
        """Set a stream's rate; ``None`` restores the default, 0 stops it."""
        hz = DEFAULT_RATES_HZ[name] if hz is None else min(float(hz), MAX_RATE_HZ)
        self.period_s[name] = 1.0 / hz if hz > 0 else None
        self._next[name] = now_s

    def set_interval_us(self, msg_id: int, interval_us: float, now_s: float) -> bool:
        """SET_MESSAGE_INTERVAL semantics; False for a message that is not a stream."""
        name = STREAM_IDS.get(int(msg_id))
        if name is None or math.isnan(interval_us):
            return False
        if interval_us == 0:
            self.set_rate(name, None, now_s)
        elif interval_us < 0:
            self.set_rate(name, 0.0, now_s)
        else:
            self.set_rate(name, 1e6 / interval_us, now_s)
        return True

    def interval_us(self, msg_id: int) -> int:
        """MESSAGE_INTERVAL.interval_us: -1 stopped, 0 not available."""
        name = STREAM_IDS.get(int(msg_id))
        if name is None:
            return 0
        period = self.period_s[name]
        return -1 if period is None else int(round(period * 1e6))

    def request_group(self, stream_id: int, hz: float, start: bool, now_s: float) -> None:
        """REQUEST_DATA_STREAM: set every stream of a group (HEARTBEAT never stops)."""
        for name in STREAM_GROUPS.get(int(stream_id), ()):
            self.set_rate(name, hz if start else 0.0, now_s)

    def due(self, now_s: float) -> list[str]:
        """Streams due at ``now_s``; each is rescheduled one period on (no bursts)."""
        out = []
        for name, period in self.period_s.items():
            if period is None or now_s + 1e-9 < self._next[name]:
                continue
            out.append(name)
            nxt = self._next[name] + period
            self._next[name] = nxt if nxt > now_s else now_s + period
        return out

"""A flight's positions on the ground station's wall clock, read back from its .tlog.

A fleet's vehicles each have their own clock (a SITL restarted per sortie starts its
``time_boot_ms`` again); the one clock they share is the ground station's, which stamps
every message of a tlog as it arrives. :func:`read_positions` reads GLOBAL_POSITION_INT
with those stamps, and the HEARTBEAT's armed flag, for
:mod:`gcs_planner.analysis.fleet_separation`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs_planner.tlog import AutopilotArmed, vehicle_messages


@dataclass(frozen=True)
class PositionLog:
    """Positions of one flight.

    Attributes
    ----------
    source : str
        The tlog read.
    wall : numpy.ndarray
        Seconds since the epoch at which each sample arrived.
    lat, lon : numpy.ndarray
        Degrees.
    rel_alt : numpy.ndarray
        Metres above the vehicle's home.
    armed : numpy.ndarray of bool
        Whether the motors were armed at the sample (the last HEARTBEAT before it).
    """

    source: str
    wall: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    rel_alt: np.ndarray
    armed: np.ndarray


def read_positions(tlog: Path) -> PositionLog:
    """GLOBAL_POSITION_INT (with a fix) and the armed state of ``tlog``, by arrival time."""
    path = Path(tlog)
    rows: list[tuple[float, float, float, float, bool]] = []
    autopilot = AutopilotArmed()
    for msg in vehicle_messages(path, ["GLOBAL_POSITION_INT", "HEARTBEAT"]):
        if msg.get_type() == "HEARTBEAT":
            autopilot.heartbeat(msg)
        elif msg.lat != 0 or msg.lon != 0:
            rows.append((float(msg._timestamp), msg.lat / 1e7, msg.lon / 1e7, msg.relative_alt / 1e3,
                         autopilot.armed))
    data = np.array(rows, dtype=float).reshape(-1, 5)
    order = np.argsort(data[:, 0], kind="stable")
    data = data[order]
    return PositionLog(str(path), data[:, 0], data[:, 1], data[:, 2], data[:, 3], data[:, 4] > 0.5)


__all__ = ["PositionLog", "read_positions"]

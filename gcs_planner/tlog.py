"""Reading a ground station's .tlog: the vehicle's messages, and its autopilot's armed state.

A tlog holds every message as it arrived: the vehicle's, and also the ground station's
own (system 255) and the heartbeats of a gimbal, a camera or a companion computer. The
four readers of a flight take their messages through here, so they agree on what the
vehicle said and on when it was armed:

- :func:`gcs_planner.link.telemetry.read_flight_log`: the track, photos and coverage;
- :func:`gcs_planner.link.position_log.read_positions`: positions on the wall clock (fleet);
- :func:`gcs_planner.link.battery_log.read_battery_log`: battery and motion (``calibrate``);
- :func:`gcs_planner.analysis.photo_quality.read_shots`: each photo's pose and motion.

:func:`is_vehicle_heartbeat` is also the live link's rule for which heartbeat is the vehicle's.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.errors import LinkError

GCS_SYSTEM_ID = 255  #: a ground station's system id (also ours: link.connection)
#: heartbeat types that are not vehicles (ignored when looking for the vehicle)
NON_VEHICLE_TYPES = frozenset(
    {
        mavlink.MAV_TYPE_GCS,
        mavlink.MAV_TYPE_GIMBAL,
        mavlink.MAV_TYPE_ADSB,
        mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
        mavlink.MAV_TYPE_CAMERA,
    }
)


def is_vehicle_heartbeat(msg: Any) -> bool:
    """Whether a HEARTBEAT is a vehicle's: not a GCS, gimbal, ADS-B receiver, companion
    computer or camera, and from an autopilot (not MAV_AUTOPILOT_INVALID)."""
    return msg.type not in NON_VEHICLE_TYPES and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID


def vehicle_messages(path: Path, types: Sequence[str], robust: bool = False) -> Iterator[Any]:
    """The messages of ``types`` in the tlog ``path``, in file order, without the ground
    station's own (system 255).

    ``robust`` is pymavlink's ``robust_parsing``: a corrupt record is skipped instead of
    raising. The file is closed when the iteration ends or is abandoned.

    Raises
    ------
    LinkError
        ``path`` is not a file.
    """
    from pymavlink import mavutil  # imported on use: the tlog reader

    path = Path(path)
    if not path.is_file():
        raise LinkError(f"{path}: no such telemetry log")
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega", robust_parsing=robust)
    try:
        while (msg := log.recv_match(type=list(types))) is not None:
            if msg.get_srcSystem() != GCS_SYSTEM_ID:
                yield msg
    finally:
        log.close()


class AutopilotArmed:
    """The armed state from the autopilot's heartbeats.

    The first heartbeat of a vehicle (:func:`is_vehicle_heartbeat`) names the autopilot's
    system and component; heartbeats of any other sender are ignored after that.
    """

    def __init__(self) -> None:
        self.vehicle: tuple[int, int] | None = None
        self.armed = False

    def heartbeat(self, msg: Any) -> bool:
        """Take one HEARTBEAT; True when it was the autopilot's (and :attr:`armed` is its state)."""
        if not is_vehicle_heartbeat(msg):
            return False
        key = (msg.get_srcSystem(), msg.get_srcComponent())
        self.vehicle = self.vehicle or key
        if key != self.vehicle:
            return False
        self.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        return True


__all__ = ["GCS_SYSTEM_ID", "NON_VEHICLE_TYPES", "AutopilotArmed", "is_vehicle_heartbeat", "vehicle_messages"]

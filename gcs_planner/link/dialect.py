"""pymavlink's ardupilotmega dialect with MAVLink 2 framing, for every module of the link.

MAVLink 2 is needed for signing and for ``mission_type``; pymavlink picks the framing
when mavutil is first imported, from the MAVLINK20 environment variable, so that is set
here before the import, and the dialect is reloaded when someone imported mavutil first.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":
    os.environ["MAVLINK20"] = "1"
    mavutil.set_dialect(mavutil.current_dialect)
mavlink = mavutil.mavlink

__all__ = ["mavlink", "mavutil"]

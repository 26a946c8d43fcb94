"""Before arming: is the vehicle where the mission was planned, and is every item near it?

A vehicle booted somewhere else (a simulator left at its default home, a GPS fix from
the last field, a mission folder of another site) would arm and head for a first
waypoint kilometres away. Two checks refuse that with a one-line error:

- :func:`check_item_range`: every positional item of the mission, fence and rally lists
  lies within ``max_range_m`` of the mission's planned home (a property of the files,
  checked before anything is uploaded);
- :func:`check_vehicle_home`: the vehicle's HOME_POSITION and its current position
  (GLOBAL_POSITION_INT) lie within ``max_offset_m`` of the planned home.

Distances are geodesics on the WGS-84 ellipsoid (pymap3d's Vincenty), so they stay right
from metres to thousands of kilometres.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from pymap3d.vincenty import vdist
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.errors import FlightError, MissionError
from gcs_planner.geo import GeoPoint
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Mission, command_name, uses_lat_lon

DEFAULT_MAX_HOME_OFFSET_M = 50.0  #: vehicle home / position vs the planned home
DEFAULT_MAX_ITEM_RANGE_M = 10_000.0  #: any item vs the planned home (a copter's radio range)


def distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Geodesic distance in metres between two points (degrees, WGS-84)."""
    if lat1 == lat2 and lon1 == lon2:
        return 0.0
    dist, _ = vdist(lat1, lon1, lat2, lon2)
    return float(dist)


def _where(lat: float, lon: float) -> str:
    return f"{lat:.6f},{lon:.6f}"


@dataclass(frozen=True)
class FarItem:
    """The item farthest from home, when it is too far."""

    list_name: str  #: "mission", "fence" or "rally"
    item: MissionItem
    distance_m: float


def _positional(items: Iterable[MissionItem]) -> Iterable[MissionItem]:
    # 0/0 means "here" (NAV_TAKEOFF, RTL, LAND at the current position), not the Gulf of Guinea
    return (i for i in items if uses_lat_lon(i.frame, i.command) and (i.x or i.y))


def farthest_item(mission: Mission) -> FarItem | None:
    """The positional item (mission, fence or rally list) farthest from the planned home."""
    home = mission.home
    best: FarItem | None = None
    for name, items in (("mission", mission.items), ("fence", mission.fence), ("rally", mission.rally)):
        for item in _positional(items):
            d = distance_m(home.lat, home.lon, item.lat, item.lon)
            if best is None or d > best.distance_m:
                best = FarItem(name, item, d)
    return best


def check_item_range(mission: Mission, max_range_m: float = DEFAULT_MAX_ITEM_RANGE_M) -> None:
    """Refuse a mission with an item farther than ``max_range_m`` from its planned home.

    Raises
    ------
    MissionError
        One line naming the item, both positions and the distance.
    """
    far = farthest_item(mission)
    if far is None or far.distance_m <= max_range_m:
        return
    item, home = far.item, mission.home
    raise MissionError(
        f"{far.list_name} item {item.seq} ({command_name(item.command)}) at {_where(item.lat, item.lon)} is "
        f"{far.distance_m:.0f} m from the planned home {_where(home.lat, home.lon)}: more than "
        f"--max-item-range {max_range_m:g} m; is this the right mission?")


def vehicle_positions(home_msg: Any, pos_msg: Any) -> list[tuple[str, float, float]]:
    """(what, lat, lon) of the vehicle's HOME_POSITION and GLOBAL_POSITION_INT (either may be None)."""
    out = []
    if home_msg is not None:
        out.append(("home", home_msg.latitude / 1e7, home_msg.longitude / 1e7))
    if pos_msg is not None and (pos_msg.lat or pos_msg.lon):
        out.append(("position", pos_msg.lat / 1e7, pos_msg.lon / 1e7))
    return out


def check_vehicle_home(planned: GeoPoint, home_msg: Any, pos_msg: Any,
                       max_offset_m: float = DEFAULT_MAX_HOME_OFFSET_M) -> None:
    """Refuse to arm when the vehicle's home or position is far from the planned home.

    Parameters
    ----------
    planned : GeoPoint
        The mission's planned home.
    home_msg, pos_msg : pymavlink messages or None
        The vehicle's latest HOME_POSITION and GLOBAL_POSITION_INT.
    max_offset_m : float
        Tolerance (``--max-home-offset``); ``inf`` disables the check.

    Raises
    ------
    FlightError
        One line giving both positions and the distance.
    """
    for what, lat, lon in vehicle_positions(home_msg, pos_msg):
        d = distance_m(planned.lat, planned.lon, lat, lon)
        if d > max_offset_m:
            raise FlightError(
                f"not arming: the vehicle's {what} {_where(lat, lon)} is {d:.0f} m from the mission's "
                f"planned home {_where(planned.lat, planned.lon)} (more than --max-home-offset "
                f"{max_offset_m:g} m); move the vehicle, or plan the mission for where it is")


def wait_and_check_home(link: Any, planned: GeoPoint, max_offset_m: float, timeout: float) -> None:
    """Wait for the vehicle's HOME_POSITION (asking for it each second), then
    :func:`check_vehicle_home`; done before the upload, so a vehicle in the wrong place
    keeps the mission it has.

    Raises
    ------
    FlightError
        No home within ``timeout`` s, or the vehicle is too far from ``planned``.
    """
    deadline = time.monotonic() + timeout
    asked = 0.0
    while (home := link.latest("HOME_POSITION")) is None:
        now = time.monotonic()
        if now > deadline:
            raise FlightError(f"the vehicle reported no home position within {timeout:g} s "
                              "(no GPS fix yet?); cannot check it against the planned home")
        if now - asked >= 1.0:
            asked = now
            link.send(link.mav.command_long_encode(
                link.target_system, link.target_component, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                mavlink.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0))
        time.sleep(0.05)
    check_vehicle_home(planned, home, link.latest("GLOBAL_POSITION_INT"), max_offset_m)

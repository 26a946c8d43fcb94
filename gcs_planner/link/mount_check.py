"""Before flying: the gimbal pitches a mission asks for against the vehicle's mount limits.

ArduPilot keeps the mount's range in MNT1_PITCH_MIN / MNT1_PITCH_MAX (deg, defaults -90
and 20) and shows them only when a mount is configured (MNT1_TYPE != 0; the MNT1_
group is hidden otherwise, so the firmware does not answer for them). A pitch outside
the range is not flown as planned: the mount stops at its limit and the photo misses
its target. So the check reads MNT1_TYPE, then the two limits, and refuses the flight
with one line naming the worst viewpoint; without a mount, or on PX4 (its MNT_ limits
are in other units per output), it says the limits were not checked.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.autopilot import Autopilot, family_of
from gcs_planner.errors import FlightError
from gcs_planner.link import params
from gcs_planner.mission.model import Mission, command_name

Echo = Callable[[str], None]
PITCH_MIN, PITCH_MAX, MOUNT_TYPE = "MNT1_PITCH_MIN", "MNT1_PITCH_MAX", "MNT1_TYPE"


@dataclass(frozen=True)
class MountLimits:
    """The vehicle's gimbal pitch range (deg, negative down)."""

    pitch_min: float
    pitch_max: float


def read_params(link: Any, names: Iterable[str], timeout: float = 1.0,
                retries: int = 1) -> dict[str, float]:
    """PARAM_REQUEST_READ each name, retried; the values that came (absent: no answer)."""
    values = params.read_params(link, names, timeout, retries)
    return {name: value for name, value in values.items() if value is not None}


def limits_from_params(values: Mapping[str, float]) -> MountLimits | None:
    """The mount range from parameter values; None without a configured mount."""
    if not values.get(MOUNT_TYPE) or PITCH_MIN not in values or PITCH_MAX not in values:
        return None
    return MountLimits(values[PITCH_MIN], values[PITCH_MAX])


_MOUNT_COMMANDS = frozenset({mavlink.MAV_CMD_DO_MOUNT_CONTROL,
                             mavlink.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW})  #: param1 = pitch


def mission_pitches(mission: Mission) -> list[tuple[str, float]]:
    """(what, pitch deg) the mission asks of the gimbal: its photo points, or, for a file
    without our annotations, every mount command's param1."""
    if mission.photo_points:
        return [(f"{p.label} (item {p.nav_seq})", p.gimbal_pitch_deg)
                for p in mission.photo_points]
    return [(f"item {i.seq} ({command_name(i.command)})", i.param1)
            for i in mission.items if i.command in _MOUNT_COMMANDS]


def pitch_violations(mission: Mission, limits: MountLimits) -> list[str]:
    """One line per photo point (or mount item) whose gimbal pitch lies outside ``limits``."""
    return [f"{what} needs gimbal pitch {pitch:+.1f} deg" for what, pitch in mission_pitches(mission)
            if not limits.pitch_min <= pitch <= limits.pitch_max]


def check_mount_limits(link: Any, mission: Mission, echo: Echo, timeout: float = 1.0) -> None:
    """Refuse (FlightError) a mission whose pitches the vehicle's mount cannot reach."""
    pitches = mission_pitches(mission)
    if not pitches:
        return  # nothing asks the gimbal for an angle
    if family_of(link, Autopilot.GENERIC) is not Autopilot.ARDUPILOT:
        echo("mount limits: not checked (ArduPilot MNT1_PITCH_MIN/MAX only)")
        return
    values = read_params(link, (MOUNT_TYPE,), timeout)
    if values.get(MOUNT_TYPE):
        values.update(read_params(link, (PITCH_MIN, PITCH_MAX), timeout))
    limits = limits_from_params(values)
    if limits is None:
        why = "no answer" if MOUNT_TYPE not in values else "MNT1_TYPE = 0, no mount configured"
        echo(f"mount limits: not checked ({why})")
        return
    bad = pitch_violations(mission, limits)
    if bad:
        what, pitch = max(pitches, key=lambda wp: max(wp[1] - limits.pitch_max,
                                                      limits.pitch_min - wp[1]))
        raise FlightError(
            f"{len(bad)} gimbal pitch(es) outside the vehicle's mount range "
            f"{PITCH_MIN} {limits.pitch_min:g} .. {PITCH_MAX} {limits.pitch_max:g} deg, worst "
            f"{what} at {pitch:+.1f} deg: re-plan with uav.gimbal_pitch_min/max set to the "
            "mount's range")
    echo(f"mount limits: {PITCH_MIN} {limits.pitch_min:g}, {PITCH_MAX} {limits.pitch_max:g} deg; "
         f"all {len(pitches)} gimbal pitches inside")

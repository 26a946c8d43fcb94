"""fleet.yaml: the vehicles of a fleet (connection, launch point, profile) and its separation rules.

::

    fleet:                      # every key optional (docs/fleet.md)
      separation_m: 30          # horizontal distance kept between any two vehicles
      vertical_m: 15            # or this much height between them (the altitude band)
      time_error: 0.03          # the flight-time model's error, fraction of the flight
      start_error_s: 10         # a take-off this early or late against its slot
      ground_s: 30              # standing at the launch point before take-off / after landing
      turnaround_s: 120         # between two sorties of one vehicle (battery, upload)
      relocate_speed: 0         # m/s the crew carries a vehicle to its next launch point (0: no time)
      lookahead_s: 20           # how far ahead the in-air watch looks for a conflict
      hold_buffer_m: 10         # extra metres the watch keeps (braking, the link's delay)
    vehicles:
      - name: A
        connect: udpin:0.0.0.0:14550
        launch: {lat: 28.2, lon: 112.9, alt: 86}   # where it stands first (optional)
        profile: vehicle-a.yaml                     # a calibrate profile (optional)

Read through the input guard (:func:`gcs_planner.config.schema.read_yaml`); every number
has a two-sided range in :data:`gcs_planner.config.rules.RANGES`; a mistake is one
ConfigError naming the file and the key.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from gcs_planner.config.profile import Profile, read_profile
from gcs_planner.config.schema import Where, expect_mapping, parse_dataclass, read_yaml, reject_unknown
from gcs_planner.geo import GeoPoint

#: the top-level keys of fleet.yaml
SECTIONS = ("fleet", "vehicles")
#: more vehicles than this on one line is no crew's fleet (and the pairs grow as n^2)
MAX_VEHICLES = 16


@dataclass(frozen=True)
class FleetRules:
    """The fleet's separation and timing rules (``fleet:``); units m, s, m/s."""

    separation_m: float = 30.0
    vertical_m: float = 15.0
    time_error: float = 0.03
    start_error_s: float = 10.0
    ground_s: float = 30.0
    turnaround_s: float = 120.0
    relocate_speed: float = 0.0
    lookahead_s: float = 20.0
    hold_buffer_m: float = 10.0


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle of ``vehicles:``."""

    name: str
    connect: str | None = None  #: its MAVLink URL (fleet --connect's meaning)
    launch: GeoPoint | None = None  #: where it stands before its first sortie
    profile: str | None = None  #: a calibrate profile (its WPNAV parameters time the plan)


@dataclass(frozen=True)
class FleetFile:
    """A read fleet.yaml."""

    rules: FleetRules
    vehicles: tuple[VehicleSpec, ...]
    profiles: tuple[Profile | None, ...]  #: each vehicle's profile, read and checked


def read_fleet(path: str | Path) -> FleetFile:
    """Read and check fleet.yaml (ConfigError naming the file and the key)."""
    root = Where(str(path))
    data = expect_mapping(read_yaml(path), root, list(SECTIONS))
    reject_unknown(data, list(SECTIONS), root)
    rules = parse_dataclass(FleetRules, data.get("fleet") or {}, root.key("fleet", data))
    listed = data.get("vehicles")
    where_v = root.key("vehicles", data)
    if not isinstance(listed, list) or not listed:
        raise where_v.error("expected a list of vehicles (name, connect, launch, profile)")
    if len(listed) > MAX_VEHICLES:
        raise where_v.error(f"{len(listed)} vehicles, expected at most {MAX_VEHICLES}")
    vehicles, profiles, names = [], [], set()
    for i, entry in enumerate(listed):
        where = where_v.index(i, listed)
        spec = parse_dataclass(VehicleSpec, entry, where)
        if spec.name in names:
            raise where.key("name", entry).error(f"vehicle name {spec.name!r} given twice, expected each once")
        names.add(spec.name)
        profile = None
        if spec.profile is not None:
            file = (Path(path).parent / spec.profile).resolve()
            if not file.is_file():
                raise where.key("profile", entry).error(
                    f"vehicle profile {str(file)!r} not found, expected a YAML file written by calibrate")
            profile = read_profile(file)
        vehicles.append(spec)
        profiles.append(profile)
    return FleetFile(rules, tuple(vehicles), tuple(profiles))


__all__ = ["FleetFile", "FleetRules", "MAX_VEHICLES", "VehicleSpec", "read_fleet"]

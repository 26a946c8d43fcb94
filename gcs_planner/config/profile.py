"""Vehicle profiles: the powers and autopilot parameters ``calibrate`` measured on a vehicle.

A profile is a YAML file with three sections::

    battery:          # any uav.battery key (docs/sorties.md), as measured
      hover_power_w: 354.2
      power_curve: [[0, 354.2], [2.6, 354.7]]
    vehicle_params:   # the autopilot parameters it flew with (ArduPilot names and units)
      WPNAV_SPEED: 1000
    calibration: {...}  # how it was measured (flights, samples, spread): not read

Where its values apply, highest first (docs/sorties.md, "Vehicle profiles"):

1. the command line: ``plan --vehicle FILE`` (and ``batch`` / ``fly SITE``): every key
   the profile gives replaces the site's (:func:`apply_profile`);
2. the site's own keys under ``uav:`` / ``uav.battery:`` / ``uav.vehicle_params:``;
3. the site's ``uav: {profile: FILE}`` (a path relative to the site file): its keys fill
   in what the site does not say (:func:`merge_site_profile`, at load time);
4. the defaults (:class:`~gcs_planner.config.model.BatterySpec`).

A mistake in a profile is a ConfigError naming the profile file and its key.
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from gcs_planner.config.model import BatterySpec, Site, UavSpec, WindSpec
from gcs_planner.config.rules import RANGES
from gcs_planner.config.schema import Where, YamlMap, expect_mapping, parse_value, read_yaml, reject_unknown
from gcs_planner.errors import ConfigError
from gcs_planner.geo import wrap_360

#: the top-level keys of a profile
SECTIONS = ("battery", "vehicle_params", "calibration")
#: an autopilot parameter name (ArduPilot's are at most 16 characters)
PARAM_NAME = re.compile(r"^[A-Z][A-Z0-9_]{0,15}$")
#: m/s, the fastest point a power curve may have
MAX_CURVE_SPEED = 50.0


@dataclass(frozen=True)
class Profile:
    """A validated profile: the raw YAML of its sections (to merge) and the parsed values."""

    source: str  #: the resolved path
    battery: dict  #: raw YAML of ``battery:``
    vehicle_params: dict  #: raw YAML of ``vehicle_params:``
    parsed_battery: dict  #: field -> parsed value
    parsed_params: tuple[tuple[str, float], ...]


def read_profile(path: str | Path) -> Profile:
    """Read and check a profile file (ConfigError naming the file and the key)."""
    root = Where(str(path))
    data = expect_mapping(read_yaml(path), root, list(SECTIONS))
    reject_unknown(data, list(SECTIONS), root)
    battery = data.get("battery") or YamlMap()
    where_b = root.key("battery", data)
    expect_mapping(battery, where_b, [f.name for f in dataclasses.fields(BatterySpec)])
    hints = typing.get_type_hints(BatterySpec)
    reject_unknown(battery, list(hints), where_b)
    parsed: dict[str, Any] = {}
    for key, value in battery.items():
        parsed[key] = parse_value(hints[key], value, where_b.key(key, battery), f"BatterySpec.{key}")
    if "power_curve" in parsed:
        check_power_curve(parsed["power_curve"], where_b.key("power_curve", battery))
    params = data.get("vehicle_params") or YamlMap()
    pairs = parse_params(params, root.key("vehicle_params", data))
    return Profile(str(Path(path).resolve()), dict(battery), dict(params), parsed, pairs)


def parse_params(params: Any, where: Where) -> tuple[tuple[str, float], ...]:
    """``vehicle_params`` as (name, value) pairs: names as the autopilot spells them, finite numbers."""
    expect_mapping(params, where)
    out = []
    for name, value in params.items():
        if not isinstance(name, str) or not PARAM_NAME.match(name):
            raise where.key(str(name), params).error(
                "expected an autopilot parameter name (capitals, digits, _; at most 16 characters)")
        out.append((name, parse_value(float, value, where.key(name, params), "UavSpec.vehicle_params")))
    return tuple(out)


def check_power_curve(curve: tuple[tuple[float, float], ...], where: Where) -> None:
    """Speeds strictly increasing from >= 0 up to MAX_CURVE_SPEED, every power > 0."""
    speeds = [v for v, _ in curve]
    if any(b <= a for a, b in zip(speeds, speeds[1:])):
        raise where.error(f"speeds {speeds} not strictly increasing, expected [[m/s, W], ...] by speed")
    if speeds and speeds[-1] > MAX_CURVE_SPEED:
        raise where.error(f"speed {speeds[-1]:g} m/s, expected at most {MAX_CURVE_SPEED:g} m/s")
    if any(w <= 0 for _, w in curve):
        raise where.error("a power of 0 W, expected every power > 0 W")


def merge_site_profile(document: Any, path: str | Path) -> Any:
    """The site document with its ``uav.profile`` keys filled in under the site's own.

    Returns the document unchanged when it names no profile. The profile path is resolved
    against the site file's folder and recorded (absolute) as ``uav.profile``.
    """
    if not isinstance(document, dict) or not isinstance(document.get("uav"), dict):
        return document
    uav = document["uav"]
    if "profile" not in uav:
        return document
    root = Where(str(path))
    where = root.key("uav", document).key("profile", uav)
    name = uav["profile"]
    if not isinstance(name, str) or not name.strip():
        raise where.error(f"expected a vehicle profile file (YAML, written by calibrate), got {name!r}")
    file = (Path(path).parent / name).resolve()
    if not file.is_file():
        raise where.error(f"vehicle profile {str(file)!r} not found, expected a YAML file written by calibrate")
    profile = read_profile(file)
    merged_uav = _copy(uav)
    merged_uav["profile"] = str(file)
    if profile.battery:
        own = uav.get("battery")
        battery = _copy(profile.battery)
        if isinstance(own, dict):  # the site's own keys win
            battery.update(own)
            battery.lines.update(getattr(own, "lines", {}))
        merged_uav["battery"] = battery
    if profile.vehicle_params:
        own = uav.get("vehicle_params")
        params = _copy(profile.vehicle_params)
        if isinstance(own, dict):
            params.update(own)
            params.lines.update(getattr(own, "lines", {}))
        merged_uav["vehicle_params"] = params
    out = _copy(document)
    out["uav"] = merged_uav
    return out


def apply_profile(uav: UavSpec, path: "str | Path | Profile") -> UavSpec:
    """``uav`` with every key the profile (a file, or one read already) gives replaced (the
    command line's ``--vehicle``)."""
    profile = path if isinstance(path, Profile) else read_profile(path)
    params = dict(uav.vehicle_params)
    params.update(dict(profile.parsed_params))
    return replace(uav, battery=replace(uav.battery, **profile.parsed_battery),
                   vehicle_params=tuple(params.items()), profile=profile.source)


def with_command_line(site: Site, vehicle: "str | Path | Profile | None" = None,
                      wind: WindSpec | None = None) -> Site:
    """``site`` with the command line's ``--vehicle`` profile and ``--wind`` over its own keys."""
    if vehicle is not None:
        site = replace(site, uav=apply_profile(site.uav, vehicle))
    if wind is not None:
        site = replace(site, wind=wind)
    return site


def parse_wind(text: str, option: str = "--wind") -> WindSpec:
    """``SPEED,FROM`` (m/s, degrees clockwise from north the wind blows from) as a WindSpec;
    a ConfigError naming ``option`` otherwise."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        speed, direction = (float(parts[0]), float(parts[1])) if len(parts) == 2 else (float("nan"), 0.0)
    except ValueError:
        speed, direction = float("nan"), 0.0
    rule = RANGES["WindSpec.speed"]
    if not (math.isfinite(speed) and math.isfinite(direction) and rule.contains(speed)):
        raise ConfigError(None, option, f"got {text!r}, expected SPEED,FROM: m/s {rule.describe()} "
                                        "and the degrees clockwise from north it blows from, e.g. 6,90")
    return WindSpec(speed, wrap_360(direction))


def _copy(mapping: dict) -> YamlMap:
    out = YamlMap(mapping)
    out.lines = dict(getattr(mapping, "lines", {}))
    return out


__all__ = ["Profile", "apply_profile", "check_power_curve", "merge_site_profile", "parse_params",
           "parse_wind", "read_profile", "with_command_line"]

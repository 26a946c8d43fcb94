"""``uav.camera`` as written -> the mapping of :class:`CameraSpec` fields the parser reads.

Three spellings (docs/site-format.md, "uav.camera"):

- a preset's name: ``camera: sony-rx100``;
- a mapping of the fields: ``camera: {sensor_width_mm: 13.2, ..., exposure_s: 0.001}``
  (every optical field required; ``exposure_s`` defaults to 1/1000 s);
- a preset plus overrides: ``camera: {preset: one-inch-20mp, exposure_s: 0.0005}``.

The first and the last are expanded here into the second, keeping the YAML line numbers,
so the typed parser checks every value (types, units, ranges) the same way.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from gcs_planner.config.cameras import PRESETS
from gcs_planner.config.schema import Where, YamlMap


def expand_camera(data: Any, root: Where) -> Any:
    """``data`` (a site or scenario's top-level mapping) with ``uav.camera`` expanded.

    Returns ``data`` itself when there is nothing to expand; never changes it in place.

    Raises
    ------
    ConfigError
        An unknown preset name, or a ``preset`` key that is not a string.
    """
    uav = data.get("uav") if isinstance(data, dict) else None
    if not isinstance(uav, dict) or "camera" not in uav:
        return data
    where = root.key("uav", data).key("camera", uav)
    raw = uav["camera"]
    if isinstance(raw, str):
        fields = _preset_fields(raw, where, where.line)
    elif isinstance(raw, dict) and "preset" in raw:
        fields = _with_overrides(raw, where)
    else:
        return data  # a mapping of the fields, or a wrong type: the parser says which
    new_uav = _copy(uav)
    new_uav["camera"] = fields
    out = _copy(data)
    out["uav"] = new_uav
    return out


def _with_overrides(raw: dict, where: Where) -> YamlMap:
    name = raw["preset"]
    if not isinstance(name, str):
        raise where.key("preset", raw).error(
            f"expected a camera preset name, one of: {', '.join(PRESETS)}")
    lines = getattr(raw, "lines", {})
    fields = _preset_fields(name, where.key("preset", raw), lines.get("preset", where.line))
    overridden = [k for k in raw if k != "preset"]
    for key in overridden:
        fields[key] = raw[key]
        fields.lines[key] = lines.get(key, where.line)
    if overridden and "name" not in raw:
        fields["name"] = f"{name} (modified)"
    return fields


def _preset_fields(name: str, where: Where, line: int | None) -> YamlMap:
    """The preset's fields as a YAML-like mapping whose keys all sit on ``line``."""
    camera = PRESETS.get(name)
    if camera is None:
        raise where.error(f"unknown camera preset {name!r}, expected one of: "
                          f"{', '.join(PRESETS)} (or a mapping of the camera's fields)")
    out = YamlMap(dataclasses.asdict(camera))
    out.lines = {k: line for k in out}
    return out


def _copy(mapping: dict) -> YamlMap:
    out = YamlMap(mapping)
    out.lines = dict(getattr(mapping, "lines", {}))
    return out

"""The tower-type library: parametric lattice models scaled by height.

>>> from gcs_planner.towers import build_tower, tower_types
>>> tower_types()
['GG', 'JG3', 'ZB', 'ZM']
>>> model = build_tower("JG3", 33.0)
>>> model.attachment("A", "ahead").position  # doctest: +SKIP

Models are in the tower frame (see :mod:`gcs_planner.towers.model`). Dimensions of
each type are documented in ``docs/towers.md``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field

from gcs_planner.towers import gg, jg3, zb, zm
from gcs_planner.towers.mesh import load_mesh_tower
from gcs_planner.towers.model import Attachment, Member, MeshPart, Target, TowerModel

__all__ = [
    "Attachment", "Member", "MeshPart", "Target", "TowerModel", "TowerType",
    "build_tower", "get_tower_type", "load_mesh_tower", "tower_types",
]


@dataclass(frozen=True)
class TowerType:
    """A tower type of the library: what it is and the heights it is built for."""

    name: str
    description: str
    voltage_kv: float
    kind: str  #: "tension" or "suspension"
    nominal_height: float  #: m, total height
    min_height: float  #: m
    max_height: float  #: m
    builder: Callable[[float], TowerModel] = field(repr=False, compare=False)

    @property
    def height_range(self) -> tuple[float, float]:
        """(min, max) total height in metres."""
        return (self.min_height, self.max_height)

    def check_height(self, height: float) -> float:
        """``height`` if it is in the allowed range, else ValueError naming the range."""
        if not self.min_height <= height <= self.max_height:
            raise ValueError(
                f"tower type {self.name}: height must be in [{self.min_height:g}, "
                f"{self.max_height:g}] m, got {height:g}"
            )
        return float(height)

    def main_dimensions(self, height: float | None = None) -> dict[str, float]:
        """Main dimensions (m) at ``height`` (default: nominal), e.g. crossarm span."""
        model = build_tower(self.name, self.nominal_height if height is None else height)
        return dict(model.dimensions)


_TYPES: dict[str, TowerType] = {
    t.name: t
    for t in (
        TowerType("JG3", "220 kV dry-type (干字型) angle/tension tower", 220.0, "tension",
                  33.0, 18.0, 48.0, jg3.build),
        TowerType("ZM", "220 kV cat-head (猫头型) suspension tower", 220.0, "suspension",
                  39.0, 27.0, 51.0, zm.build),
        TowerType("ZB", "220 kV cup-type (酒杯型) suspension tower", 220.0, "suspension",
                  36.0, 27.0, 48.0, zb.build),
        TowerType("GG", "220 kV tubular steel monopole (钢管杆)", 220.0, "suspension",
                  36.0, 24.0, 48.0, gg.build),
    )
}


def tower_types() -> list[str]:
    """Names of the library's tower types, sorted."""
    return sorted(_TYPES)


def get_tower_type(name: str) -> TowerType:
    """The tower type ``name``; ValueError listing the known types if there is none."""
    try:
        return _TYPES[name]
    except KeyError:
        raise ValueError(
            f"unknown tower type {name!r}, expected one of: {', '.join(tower_types())}"
        ) from None


@functools.lru_cache(maxsize=128)
def build_tower(type_name: str, height: float) -> TowerModel:
    """The model of ``type_name`` built at total height ``height`` (m), cached.

    Raises
    ------
    ValueError
        Unknown type, or a height outside the type's allowed range.
    """
    t = get_tower_type(type_name)
    return t.builder(t.check_height(float(height)))

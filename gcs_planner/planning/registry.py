"""Fills :data:`~gcs_planner.planning.base.REGISTRY` with every preset's name, and builds planners by name."""

from __future__ import annotations

from functools import partial

from gcs_planner.planning.base import REGISTRY, Planner
from gcs_planner.planning.presets import PRESETS, make_planner, preset

for _name in PRESETS:
    REGISTRY[_name] = partial(make_planner, _name)


def get_planner(name: str) -> Planner:
    """Build the planner of preset ``name`` (ValueError lists the known ones)."""
    factory = REGISTRY.get(name)
    if factory is None:
        preset(name)  # raises the one-line error naming the presets
    return factory()

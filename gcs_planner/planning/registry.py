"""Fills :data:`~gcs_planner.planning.base.REGISTRY` with every preset's name."""

from functools import partial

from gcs_planner.planning.base import REGISTRY
from gcs_planner.planning.presets import PRESETS, make_planner

for _name in PRESETS:
    REGISTRY[_name] = partial(make_planner, _name)

"""The ``planner:`` settings every planner reads, as the site and scenario files give them."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any


@dataclass(frozen=True)
class PlannerParams:
    """The ``planner:`` section: a preset's name, the settings every planner reads, and
    the changes the file makes to the algorithm's own settings.

    Which algorithm a name selects, each algorithm's settings class and its defaults are in
    :mod:`gcs_planner.planning.presets` (docs/planning.md). Each algorithm owns its frozen
    settings dataclass (``RRTSettings``, ``LayeredSettings``, ``BiLayeredSettings``); the
    loader (:mod:`gcs_planner.config.planner_section`) parses a file's algorithm keys by
    that class's fields and refuses a key it does not have (``planner.alpha: not a setting
    of rrt ...``), so whatever a file says reaches the planner. The general fields below
    are parsed by their types: a new one is configurable at once.
    """

    #: a preset of gcs_planner.planning.presets (the YAML key may also be ``name``)
    planner: str = "bilayered"
    max_heading_angle: float = 90.0  #: deg, phi: a turn may be at most phi / 2
    step: float = 0.3  #: m, steer step (route legs: the finest step, scaled to each box)
    dh: float = 0.3  #: m, layer step (route legs: equal to the leg's step)
    goal_tolerance: float = 0.3  #: m, a path may end this close to the goal
    max_iterations: int = 200_000  #: iterations at most (route legs: at most 25 000 per attempt)
    time_budget: float = 10.0  #: s of wall-clock time at most (route legs: a safety cap only)
    seed: int = 0  #: random seed (the CLI's --seed overrides it)
    #: the algorithm settings the file changes, ``(key, value)`` in the file's order: fields
    #: of the preset's settings class (the rest keep the preset's values)
    settings: tuple[tuple[str, Any], ...] = ()

    @property
    def max_turn_rad(self) -> float:
        """The largest turn allowed between consecutive segments: phi / 2 (rad)."""
        return math.radians(self.max_heading_angle) / 2.0

    def setting(self, key: str) -> Any:
        """The value the file gives algorithm setting ``key``; None: the preset's."""
        return dict(self.settings).get(key)

    def with_settings(self, **changes: Any) -> PlannerParams:
        """These params with algorithm settings changed (a None value: the preset's again)."""
        merged = dict(self.settings)
        for key, value in changes.items():
            merged.pop(key, None)
            if value is not None:
                merged[key] = value
        return replace(self, settings=tuple(merged.items()))

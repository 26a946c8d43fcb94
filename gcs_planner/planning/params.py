"""The ``planner:`` settings every planner reads, as the site and scenario files give them."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PlannerParams:
    """The ``planner:`` section: a preset's name, the settings every planner reads, and
    the algorithm's own settings (``None``: the preset's value).

    Which algorithm a name selects, each algorithm's settings and their defaults are in
    :mod:`gcs_planner.planning.presets` (docs/planning.md). An algorithm setting that is
    not ``None`` must belong to the selected algorithm: the loader refuses it otherwise
    (``planner.alpha: not a setting of rrt ...``), so whatever a file says reaches the
    planner. The YAML loader parses every field by its type: a new field is configurable
    at once, and must be declared by an algorithm's settings class or by this class.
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
    # -- algorithm settings: None keeps the preset's value (gcs_planner.planning.presets) --
    alpha: int | None = None  #: layered, bilayered: added-node threshold (Table 3: 40)
    beta: int | None = None  #: layered, bilayered: failed-node threshold (Table 3: 80)
    r: float | None = None  #: layered, bilayered: gamma = r * beta (Table 3: 3)
    goal_bias: float | None = None  #: rrt, layered: probability of sampling the goal
    connect_goal: bool | None = None  #: rrt, layered: straight connection to the goal
    count_heading_failures: bool | None = None  #: layered: heading rejections count in n - m
    batch: int | None = None  #: bilayered: samples per round
    uniform_share: float | None = None  #: bilayered: share of uniform 3-D samples
    extend_candidates: int | None = None  #: bilayered: nearest nodes tried per sample
    reach_steps: int | None = None  #: bilayered: steps of one straight extension at most
    candidates: int | None = None  #: bilayered: nodes of the other tree tried per new node
    tries: int | None = None  #: bilayered: straight connections per new node at most
    bridges: bool | None = None  #: bilayered: also try two-segment connections
    bridge_reach: float | None = None  #: bilayered: bridge vertex at this share of the gap
    connect_cap: int | None = None  #: bilayered: connection sweeps per round at most
    max_reversals: int | None = None  #: bilayered: vertical reversals of a joined path (-1: any)

    @property
    def max_turn_rad(self) -> float:
        """The largest turn allowed between consecutive segments: phi / 2 (rad)."""
        return math.radians(self.max_heading_angle) / 2.0

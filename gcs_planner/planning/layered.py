"""The article's height-layered RRT ("improved RRT"), read as literally as possible.

Samples keep x, y uniform but take z from the current layer (Random_State(height));
Extend is the classic one (nearest node, steer step, heading check, FCL sweep), and
Height_State moves the layer with f = g + h + k (:mod:`gcs_planner.planning.layers`).

Readings of the ambiguous points, each a field of :class:`LayeredSettings`:
``count_heading_failures`` (heading rejections count in n - m; default yes),
``goal_bias`` (the article has none: 0), ``connect_goal`` (a straight goal connection
once the layer is within dh of the goal's height; the article has none: off). The goal
is reached when a new node lies within the problem's ``goal_tolerance`` of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs_planner.planning.layers import LayerState
from gcs_planner.planning.rrt import Extension, TreeSearch
from gcs_planner.types import Points, Vec3


@dataclass(frozen=True)
class LayeredSettings:
    """Settings of the article's layered RRT; defaults are its Table 3 and its text."""

    alpha: int = 40  #: g(m) = 0.5 once more than alpha nodes were added in the layer
    beta: int = 80  #: h(n - m) = 0.5 once more than beta nodes failed in the layer
    r: float = 3.0  #: k(n - m) = 1 once more than gamma = r * beta failed
    goal_bias: float = 0.0  #: probability of sampling the goal (the article: none)
    connect_goal: bool = False  #: straight goal connection near the goal's layer (article: no)
    count_heading_failures: bool = True  #: heading rejections count in n - m


class LayeredRRT(TreeSearch):
    """Algorithm 1 of the article with Height_State after every Extend."""

    name = "layered"
    algorithm = "layered"
    settings = LayeredSettings()

    def prepare(self, problem, rng) -> None:  # type: ignore[no-untyped-def]
        super().prepare(problem, rng)
        self.layer = LayerState.start(
            self.run_settings, self.params.dh, float(problem.start[2]), float(self.lo[2]), float(self.hi[2])
        )

    def sample(self) -> Vec3:
        """x, y uniform in the bounds, z on the current layer (or the goal, if biased)."""
        if self.goal_sample():
            return self.goal
        x, y = self.rng.uniform(self.lo[:2], self.hi[:2])
        return np.array([x, y, self.layer.height])

    def after_extend(self, outcome: Extension, index: int) -> Points | None:
        """Count the outcome in this layer (Height_State), then test the goal."""
        if outcome is Extension.ADDED:
            changed = self.layer.record(True)
        elif outcome is Extension.COLLISION or (
            outcome is Extension.HEADING and self.run_settings.count_heading_failures
        ):
            changed = self.layer.record(False)
        else:
            changed = False
        self.counters.layer_changes += int(changed)
        return super().after_extend(outcome, index)

    def may_connect(self, index: int) -> bool:
        """Only once the layer has reached the goal's height (within one layer step)."""
        return abs(self.layer.height - float(self.goal[2])) <= abs(self.params.dh) + 1e-9

"""The article's height-layered RRT ("improved RRT"), read as literally as possible.

Samples keep x, y uniform but take z from the current layer (Random_State(height));
Extend is the classic one (nearest node, steer step, heading check, FCL sweep), and
Height_State moves the layer with f = g + h + k (:mod:`gcs_planner.planning.layers`).

Readings of the ambiguous points, each a :class:`~gcs_planner.config.PlannerParams`
field: ``count_heading_failures`` (heading rejections count in n - m; default yes),
``goal_bias`` (the article has none: 0), ``connect_goal`` (a straight goal connection
once the layer is within dh of the goal's height; the article has none: off). The goal
is reached when a new node lies within ``goal_tolerance`` of it.
"""

from __future__ import annotations

import numpy as np

from gcs_planner.planning.base import register
from gcs_planner.planning.layers import LayerState
from gcs_planner.planning.rrt import Extension, TreeSearch
from gcs_planner.types import Points, Vec3


class LayeredRRT(TreeSearch):
    """Algorithm 1 of the article with Height_State after every Extend."""

    name = "layered"

    def _setup(self, problem, rng) -> None:  # type: ignore[no-untyped-def]
        super()._setup(problem, rng)
        self.layer = LayerState.from_params(
            self.params, float(problem.start[2]), float(self.lo[2]), float(self.hi[2])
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
            outcome is Extension.HEADING and self.params.count_heading_failures
        ):
            changed = self.layer.record(False)
        else:
            changed = False
        self.counters.layer_changes += int(changed)
        return super().after_extend(outcome, index)

    def may_connect(self, index: int) -> bool:
        """Only once the layer has reached the goal's height (within one layer step)."""
        return abs(self.layer.height - float(self.goal[2])) <= abs(self.params.dh) + 1e-9


@register("layered")
def _layered() -> LayeredRRT:
    return LayeredRRT()


@register("layered-collisionfail")
def _layered_collision_only() -> LayeredRRT:
    # the other reading of newnodeF: only collision rejections count as failures
    return LayeredRRT("layered-collisionfail", count_heading_failures=False)


@register("layered-goalbias")
def _layered_goalbias() -> LayeredRRT:
    return LayeredRRT("layered-goalbias", goal_bias=0.05, connect_goal=True)

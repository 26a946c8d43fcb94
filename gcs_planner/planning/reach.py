"""Ours: the bridge search with RRT-Connect-style long extensions at the problem's step.

:class:`~gcs_planner.planning.bridge.LayeredBridge` with a 6 m steer step was the
fastest of our planners on the benchmark scenes, but it changes the problem's step (the
article's 0.3 m). This planner keeps the step: the tree's edges are never longer than
``params.step``. What it changes is how far one extension goes: toward a sample it
extends by up to ``reach_steps`` steps along a straight line, as RRT-Connect's CONNECT
does, but checks that whole straight run with **one** capsule sweep (exact: the capsule
of the run contains every step's capsule) instead of one check per step, and inserts the
intermediate nodes every step (collinear, so their turns are 0 and each is a branching
point later). Connections and bridges between the trees are as in ``layered-bridge``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.planning.base import register
from gcs_planner.planning.bridge import BridgeOptions, LayeredBridge
from gcs_planner.planning.heading import row_norms
from gcs_planner.planning.tree import Tree
from gcs_planner.types import Points


@dataclass(frozen=True)
class ReachOptions(BridgeOptions):
    """:class:`BridgeOptions` plus the longest straight run of one extension."""

    reach_steps: int = 20  #: one extension goes up to this many steps (swept once)


class LayeredReach(LayeredBridge):
    """Bidirectional layered bridge search, long swept extensions, edges of one step."""

    name = "layered-reach"

    def __init__(self, name: str | None = None, options: ReachOptions | None = None, **overrides: Any) -> None:
        super().__init__(name, options or ReachOptions(), **overrides)

    def _extension_length(self) -> float:
        return self.params.step * self.options.reach_steps

    def _edges_free(self, P: Points, Q: Points, parents: np.ndarray) -> np.ndarray:
        # always a capsule sweep: ``point_edges``' sphere covers one step, not a run
        return self.check.segments_free(P, Q)

    def _add_edges(self, tree: Tree, a: Points, b: Points, parents: np.ndarray) -> np.ndarray:
        """Each free run as a chain of one-step edges; returns the runs' last nodes."""
        return _add_runs(tree, a, b, parents, self.params.step)


def _add_runs(tree: Tree, a: Points, b: Points, parents: np.ndarray, step: float) -> np.ndarray:
    """Add each straight run a -> b as a chain of nodes at most ``step`` apart.

    Returns the tree indices of the runs' last nodes.
    """
    if len(a) == 0:
        return np.zeros(0, dtype=np.int64)
    n = np.maximum(1, np.ceil(row_norms(b - a) / step - 1e-9).astype(np.int64))
    run = np.repeat(np.arange(len(a)), n)  # run of every new node
    first = np.cumsum(n) - n  # offset of each run's first node
    j = np.arange(run.size) - first[run] + 1  # 1..n within its run
    frac = (j / n[run])[:, None]
    pts = a[run] + (b - a)[run] * frac
    base = tree.size
    par = np.arange(base - 1, base - 1 + run.size)  # chain: previous node of the run
    par[first] = parents
    idx = tree.add_many(pts, par)
    return idx[first + n - 1]


@register("layered-reach")
def _layered_reach() -> LayeredReach:
    return LayeredReach()

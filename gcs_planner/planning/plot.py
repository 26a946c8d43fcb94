"""The article's figures for one run: tree, path and obstacles in 3-D, XZ and YZ views.

Matplotlib (Agg) is imported here only, so planning itself never needs it.
"""

from __future__ import annotations

import itertools
import os
import tempfile
from typing import Any

import numpy as np

from gcs_planner.config import Scenario
from gcs_planner.planning.base import PlanResult
from gcs_planner.types import Points


def _box_edges(lo: Any, hi: Any) -> list[Points]:
    """The 12 edges of an axis-aligned box as (2, 3) arrays."""
    corners = np.array(list(itertools.product(*zip(lo, hi))), float)
    return [corners[[i, j]] for i, j in itertools.combinations(range(8), 2)
            if np.count_nonzero(corners[i] != corners[j]) == 1]


def _tower_segments(scenario: Scenario) -> list[Points]:
    """Members of the scenario's towers as segments in the local frame."""
    if not scenario.towers:
        return []
    from gcs_planner.towers import build_tower

    segs = []
    for t in scenario.towers:
        yaw = np.radians(90.0 - t.heading)  # heading cw from north -> ENU yaw of the x axis
        rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
        for m in build_tower(t.type, t.height).members:
            pts = np.array([m.p0, m.p1]) @ rot.T + [t.x, t.y, 0.0]
            segs.append(pts)
    return segs


def _tree_segments(result: PlanResult) -> np.ndarray:
    nodes, parents = result.tree_nodes, result.tree_parents
    child = np.flatnonzero(parents >= 0)
    return np.stack([nodes[parents[child]], nodes[child]], axis=1)


def plot_result(out: str, scenario: Scenario, result: PlanResult, path: Points) -> None:
    """Write a PNG with the 3-D view (tree, path, obstacles) and the XZ and YZ projections."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    obstacles = [e for lo, hi in scenario.boxes for e in _box_edges(lo, hi)] + _tower_segments(scenario)
    tree = _tree_segments(result)
    fig = plt.figure(figsize=(15, 5))
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    for seg in obstacles:
        ax.plot(*seg.T, color="0.45", lw=0.6)
    for seg in tree[:: max(1, len(tree) // 4000)]:
        ax.plot(*seg.T, color="tab:green", lw=0.3, alpha=0.5)
    if len(path):
        ax.plot(*np.asarray(path).T, color="tab:red", lw=2)
    ax.scatter(*scenario.start, color="tab:blue", s=30)
    if scenario.goal is not None:
        ax.scatter(*scenario.goal, color="tab:orange", marker="*", s=80)
    ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)",
           title=f"{result.planner}: {result.status.value}, {result.stats.nodes} nodes")
    for k, (axis, label) in enumerate(((0, "x"), (1, "y")), start=2):
        sub = fig.add_subplot(1, 3, k)
        nodes = result.tree_nodes
        sub.scatter(nodes[:, axis], nodes[:, 2], s=0.5, color="tab:green", alpha=0.3)
        if len(path):
            p = np.asarray(path)
            sub.plot(p[:, axis], p[:, 2], color="tab:red", marker=".", ms=3)
        sub.set(xlabel=f"{label} (m)", ylabel="z (m)", title=f"tree and path, {label.upper()}Z projection")
        sub.grid(True, alpha=0.3)
    fig.tight_layout()
    _save_atomic(fig, out)
    plt.close(fig)


def _save_atomic(fig: Any, out: str) -> None:
    folder = os.path.dirname(os.path.abspath(out))
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=folder)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110)
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)

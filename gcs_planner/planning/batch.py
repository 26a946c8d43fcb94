"""Our fastest planner: the bidirectional layered search, in vectorised batches.

Same search as :class:`~gcs_planner.planning.connect.LayeredConnect` (two layered trees,
straight heading-checked connections), but each round draws a batch of samples for one
tree and handles it with array operations: one k-nearest query for the whole batch,
steering and the heading check for all k candidates of every sample at once, and one
``segments_free`` call for all the new edges; then one nearest query and one
``segments_free`` call for the connections of all the new nodes. Python's per-sample
overhead, not the FCL query, is what costs time in a Python planner, so this is the
speed-up. The layer counters see every outcome in sample order; a layer change takes
effect from the next batch on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.planning.base import register
from gcs_planner.planning.connect import ConnectOptions, LayeredConnect, _Side
from gcs_planner.planning.heading import headings_ok, row_norms
from gcs_planner.types import Points


@dataclass(frozen=True)
class BatchOptions(ConnectOptions):
    """:class:`ConnectOptions` plus the batch size."""

    batch: int = 16  #: samples per round
    tries: int = 4  #: connection sweeps per new node at most
    connect_cap: int = 8  #: connection sweeps per batch at most, shortest first
    #: check a tree edge (at most one step long) by one sphere of radius
    #: sqrt(r^2 + (step / 2)^2) at its new end instead of a capsule sweep: the capsule of
    #: radius r lies in the union of two such spheres at its ends, and the old end's was
    #: checked when it was added (edges from a root are still swept). Conservative.
    point_edges: bool = False
    #: a sample none of whose k nearest nodes may turn toward it is not dropped: the
    #: nearest node extends in the legal direction closest to the sample's (its turn
    #: clamped just inside the limit), as a curvature-limited steering function does
    clamp_turns: bool = False


class LayeredBatch(LayeredConnect):
    """Bidirectional layered RRT with batched, vectorised extension and connection."""

    name = "layered-batch"

    def __init__(self, name: str | None = None, options: BatchOptions | None = None, **overrides: Any) -> None:
        super().__init__(name, options or BatchOptions(), **overrides)

    def _round(self, grow: _Side, other: _Side) -> Points | None:
        """One batch of samples for ``grow``, then connections of all its new nodes."""
        new = self._extend_batch(grow, self._samples(grow))
        return self._connect_batch(grow, new, other) if len(new) else None

    def _samples(self, side: _Side) -> Points:
        n = self.options.batch
        self.counters.iterations += n
        q = self.rng.uniform(self.lo, self.hi, size=(n, 3))
        layered = self.rng.random(n) >= self.options.uniform_share
        q[layered, 2] = side.layer.height
        return q

    def _extend_batch(self, side: _Side, Q: Points) -> np.ndarray:
        """Extend toward every sample at once; returns the indices of the added nodes."""
        tree, length = side.tree, self._extension_length()
        cand = tree.k_nearest_many(Q, self.options.extend_candidates)  # (B, k)
        q_near = tree.nodes[cand]
        d = Q[:, None, :] - q_near
        dist = row_norms(d)
        scale = np.minimum(1.0, length / np.maximum(dist, 1e-12))[..., None]
        q_new = q_near + d * scale
        par = tree.parents[cand]
        q_par = np.where((par >= 0)[..., None], tree.nodes[np.maximum(par, 0)], q_near)
        if side.forward:
            ok = headings_ok(q_near - q_par, q_new - q_near, self.max_turn)
        else:
            ok = headings_ok(q_near - q_new, q_par - q_near, self.max_turn)
        ok &= dist > 1e-9
        if self.options.clamp_turns:
            stuck = np.flatnonzero(~ok.any(axis=1) & (dist[:, 0] > 1e-9))
            q_new[stuck, 0] = q_near[stuck, 0] + clamp_turn(
                q_near[stuck, 0] - q_par[stuck, 0], d[stuck, 0], self.max_turn * 0.999
            ) * np.minimum(dist[stuck, 0], length)[:, None]
            ok[stuck, 0] = True
        rows = np.flatnonzero(ok.any(axis=1))
        cols = np.argmax(ok[rows], axis=1)
        a, b, parents = q_near[rows, cols], q_new[rows, cols], cand[rows, cols]
        free = self._edges_free(a, b, parents)
        self._count(side, len(Q), rows, free)
        return self._add_edges(tree, a[free], b[free], parents[free])

    def _extension_length(self) -> float:
        """How far one extension goes toward its sample (m): the steer step."""
        return self.params.step

    def _add_edges(self, tree, a: Points, b: Points, parents: np.ndarray) -> np.ndarray:
        """Add the free edges a -> b (a is the node ``parents``); returns the new nodes."""
        return tree.add_many(b, parents)

    def _edges_free(self, P: Points, Q: Points, parents: np.ndarray) -> np.ndarray:
        """Tree edges P -> Q free: capsule sweeps, or spheres at Q (``point_edges``)."""
        if not self.options.point_edges:
            return self.check.segments_free(P, Q)
        root = parents == 0
        free = np.empty(len(P), dtype=bool)
        free[root] = self.check.segments_free(P[root], Q[root])
        radius = float(np.hypot(self.problem_radius, 0.5 * self.params.step))
        free[~root] = self.check.points_free(Q[~root], radius)
        return free

    def _count(self, side: _Side, n: int, rows: np.ndarray, free: np.ndarray) -> None:
        """Feed the layer counters every outcome in sample order."""
        outcome = np.zeros(n, dtype=bool)
        outcome[rows[free]] = True
        self.counters.heading_rejections += n - len(rows)
        self.counters.collision_rejections += int(np.count_nonzero(~free))
        if side.quiet_after(int(np.count_nonzero(outcome)), n):
            return  # f is monotone in both counts: no layer change anywhere in this batch
        for added in outcome:
            self.counters.layer_changes += int(side.record(bool(added)))

    def _connect_batch(self, side: _Side, new: np.ndarray, other: _Side) -> Points | None:
        """Try straight connections from all new nodes to their nearest legal partners."""
        fwd, bwd = (side, other) if side.forward else (other, side)
        cand = other.tree.k_nearest_many(side.tree.nodes[new], self.options.candidates)
        self._last_candidates = cand  # subclasses reuse them (one KD query per batch)
        mine = np.broadcast_to(new[:, None], cand.shape)
        a_idx, b_idx = (mine, cand) if side.forward else (cand, mine)
        ok = self._junction_ok(fwd.tree, a_idx.ravel(), bwd.tree, b_idx.ravel()).reshape(cand.shape)
        first = np.cumsum(ok, axis=1) <= self.options.tries
        r, c = np.nonzero(ok & first)
        if len(r) == 0:
            return None
        a, b = a_idx[r, c], b_idx[r, c]
        pa, pb = fwd.tree.nodes[a], bwd.tree.nodes[b]
        # shortest first, one sweep at a time: the first free one ends the search, and the
        # scene's batch query is a loop anyway, so checking all of them would only cost
        order = np.argsort(np.einsum("ij,ij->i", pb - pa, pb - pa))[: self.options.connect_cap]
        for j in order:
            if self.check.segment_free(pa[j], pb[j]):
                return self._join(fwd.tree, int(a[j]), bwd.tree, int(b[j]))
        return None


def clamp_turn(axis: Points, want: Points, max_turn: float) -> Points:
    """Unit directions closest to ``want`` within ``max_turn`` of ``axis`` (rows).

    ``axis`` is a node's incoming edge (p - parent): in the goal tree, searched backwards,
    the same vector bounds the reversed turn. A zero axis (a root) allows any direction.
    """
    w = want / np.maximum(row_norms(want), 1e-12)[:, None]
    na = row_norms(axis)
    u = axis / np.maximum(na, 1e-12)[:, None]
    cos_t = np.einsum("ij,ij->i", u, w)
    e = w - cos_t[:, None] * u
    ne = row_norms(e)
    # straight back (e = 0): any perpendicular of u will do
    perp = np.where((np.abs(u[:, :1]) < 0.9), np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    e = np.where((ne > 1e-9)[:, None], e, np.cross(u, perp))
    e /= np.maximum(row_norms(e), 1e-12)[:, None]
    v = math.cos(max_turn) * u + math.sin(max_turn) * e
    free = (na < 1e-12) | (cos_t >= math.cos(max_turn))
    return np.where(free[:, None], w, v)


@register("layered-batch")
def _layered_batch() -> LayeredBatch:
    return LayeredBatch()

"""Ours: the reach search in wide rounds, every sweep of a round in one batch query.

:class:`~gcs_planner.planning.reach.LayeredReach` sweeps its connections and bridges
one at a time, shortest first, because a python-fcl sweep costs the same whether it is
asked alone or in a list. With the scene's vectorised batch sweep
(:mod:`gcs_planner.scene_batch`) a segment in a batch of 100 costs a fraction of a lone
query, so this planner trades sweeps for rounds: each round draws a wide batch of
samples, sweeps all their extensions in one query, then gathers every heading-legal
straight connection and two-segment bridge of the new nodes, sweeps the cheapest
``connect_cap`` of them in one more query, and keeps the shortest whose segments are all
free. Fewer rounds means less per-round numpy and Python work, the cost that dominates a
Python planner.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.planning.base import register
from gcs_planner.planning.bridge import junction_pairs
from gcs_planner.planning.connect import _Side
from gcs_planner.planning.heading import headings_ok, row_norms, vertical_reversals
from gcs_planner.planning.reach import LayeredReach, ReachOptions
from gcs_planner.types import Points


@dataclass(frozen=True)
class WideOptions(ReachOptions):
    """:class:`ReachOptions` with wide rounds: more samples, all sweeps batched."""

    batch: int = 48
    uniform_share: float = 0.3
    candidates: int = 16
    reach_steps: int = 40
    tries: int = 4  #: straight connections per new node at most
    connect_cap: int = 48  #: connections + bridges swept per round at most, cheapest first
    #: a joined path with more vertical reversals than this is not returned (the search
    #: goes on): the layered trees rarely zig-zag, but their 3-D samples can (measured
    #: without it: 3-4 raw reversals in 3 of 100 narrow-start paths, one kept 3 after
    #: simplification). A leg that truly needs more (over a wire, down into a window and
    #: up again) needs None: no limit
    max_reversals: int | None = 2


class LayeredWide(LayeredReach):
    """Bidirectional layered reach search whose rounds issue two batch sweeps."""

    name = "layered-wide"

    def __init__(self, name: str | None = None, options: WideOptions | None = None, **overrides: Any) -> None:
        super().__init__(name, options or WideOptions(), **overrides)

    def _connect_batch(self, side: _Side, new: np.ndarray, other: _Side) -> Points | None:
        fwd, bwd = (side, other) if side.forward else (other, side)
        cand = other.tree.k_nearest_many(side.tree.nodes[new], self.options.candidates)
        a_idx, b_idx, a, b, da, db = junction_pairs(side, new, other, cand)
        straight = headings_ok(da, b - a, self.max_turn) & headings_ok(b - a, db, self.max_turn)
        first = (np.cumsum(straight.reshape(cand.shape), axis=1) <= self.options.tries).ravel()
        s_pair = np.flatnonzero(straight & first)
        b_pair, mids = self._bridges(np.flatnonzero(~straight), a, b, da, db)
        # candidates: straight (mid = NaN) and bridges, cheapest first
        pair = np.concatenate([s_pair, b_pair])
        mid = np.vstack([np.full((len(s_pair), 3), np.nan), mids])
        if len(pair) == 0:
            return None
        cost = np.where(np.isnan(mid[:, 0]), row_norms(b[pair] - a[pair]),
                        row_norms(mid - a[pair]) + row_norms(b[pair] - mid))
        order = np.argsort(cost)[: self.options.connect_cap]
        pair, mid = pair[order], mid[order]
        is_b = ~np.isnan(mid[:, 0])
        # one query: straight a->b, or a->m and m->b for the bridges
        P = np.vstack([a[pair], mid[is_b]])
        Q = np.vstack([np.where(is_b[:, None], mid, b[pair]), b[pair[is_b]]])
        free = self.check.segments_free(P, Q)
        ok = free[: len(pair)].copy()
        ok[is_b] &= free[len(pair):]
        limit = self.options.max_reversals
        for j in np.flatnonzero(ok):  # cheapest free candidate first
            p = int(pair[j])
            head = fwd.tree.path_to(int(a_idx[p]))
            tail = bwd.tree.path_to(int(b_idx[p]))[::-1]
            path = np.vstack([head, mid[j], tail]) if is_b[j] else np.vstack([head, tail])
            if limit is None or vertical_reversals(path) <= limit:
                return path
        return None

    def _bridges(self, pairs: np.ndarray, a: Points, b: Points, da: Points, db: Points) -> tuple[np.ndarray, Points]:
        """Legal bridge vertices for the candidate ``pairs`` (see ``layered-bridge``)."""
        if len(pairs) == 0:
            return pairs, np.zeros((0, 3))
        p, mids = self._bridge_vertices(a[pairs], b[pairs], da[pairs], db[pairs])
        return pairs[p], mids

@register("layered-wide")
def _layered_wide() -> LayeredWide:
    return LayeredWide()

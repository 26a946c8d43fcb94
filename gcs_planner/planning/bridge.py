"""Ours: the batched layered search plus two-segment "bridge" connections.

:class:`~gcs_planner.planning.batch.LayeredBatch` joins the trees only by one straight
edge whose turns at both ends are legal. Measured on the tension tower, only ~6% of
the candidate pairs pass those two turn checks, so the trees grow ~1000 nodes before a
legal and free straight edge exists. A bridge ``a -> m -> b`` with one extra vertex
``m`` can bend by up to 45 degrees at ``m`` as well, so far more pairs admit a legal
connection. For every candidate pair whose straight edge is illegal, three vertices
are tried (vectorised): ``a`` continued straight on by half the gap, ``b`` continued
backwards by half the gap, and the midpoint of those two. All turns (at ``a``, ``m``
and ``b``) are checked; the shortest legal bridges are swept (two sweeps each) until
one is free.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.planning.base import PlanningProblem, register
from gcs_planner.planning.batch import BatchOptions, LayeredBatch
from gcs_planner.planning.connect import _Side
from gcs_planner.planning.heading import headings_ok, row_norms
from gcs_planner.planning.tree import Tree
from gcs_planner.types import Points


@dataclass(frozen=True)
class BridgeOptions(BatchOptions):
    """:class:`BatchOptions` plus the bridges' share of the gap and their sweep cap."""

    reach: float = 0.5  #: the bridge vertex continues an end by this share of the gap
    bridge_cap: int = 4  #: bridges swept per batch at most, shortest first
    #: steer step of this planner (m); None keeps PlannerParams.step (the problem's:
    #: the article's 0.3 m, or the route's step scaled to a leg's box). Every edge is
    #: still swept as a capsule and turn-checked, so a longer step costs no safety.
    #: Measured sweeps per solution on the tension tower: 1616 at 0.3 m, 448 at 2,
    #: 276 at 4, 206 at 6, 286 at 8 (``layered-bridge-step6``); but on the route's small
    #: leg boxes a fixed 6 m step needs more sweeps than the leg's own step
    step: float | None = None
    corner: bool = False  #: also try the vertex splitting the turn between a, m and b (measured: more sweeps)


class LayeredBridge(LayeredBatch):
    """Batched layered RRT with straight and two-segment connections between the trees."""

    name = "layered-bridge"

    def __init__(self, name: str | None = None, options: BridgeOptions | None = None, **overrides: Any) -> None:
        super().__init__(name, options or BridgeOptions(), **overrides)

    def _setup(self, problem: PlanningProblem, rng: np.random.Generator) -> None:
        super()._setup(problem, rng)
        if self.options.step is not None:
            self.params = dataclasses.replace(self.params, step=float(self.options.step))

    def _connect_batch(self, side: _Side, new: np.ndarray, other: _Side) -> Points | None:
        """Straight connections first (as LayeredBatch), then bridges."""
        self._last_candidates = None
        path = super()._connect_batch(side, new, other)
        if self._last_candidates is None:
            return path
        return path if path is not None else self._bridge_batch(side, new, other)

    def _bridge_batch(self, side: _Side, new: np.ndarray, other: _Side) -> Points | None:
        fwd, bwd = (side, other) if side.forward else (other, side)
        a_idx, b_idx, a, b, da, db = junction_pairs(side, new, other, self._last_candidates)
        pair, m = self._bridge_vertices(a, b, da, db)
        if len(pair) == 0:
            return None
        cost = row_norms(m - a[pair]) + row_norms(b[pair] - m)
        for j in np.argsort(cost)[: self.options.bridge_cap]:
            p = pair[j]
            if self.check.segment_free(a[p], m[j]) and self.check.segment_free(m[j], b[p]):
                return np.vstack([fwd.tree.path_to(int(a_idx[p])), m[j], bwd.tree.path_to(int(b_idx[p]))[::-1]])
        return None

    def _bridge_vertices(self, a: Points, b: Points, da: Points, db: Points) -> tuple[np.ndarray, Points]:
        """(pair index, vertex) of every legal bridge a[i] -> m -> b[i].

        Legal: inside the bounds and every turn (at a, m and b) within the limit.
        """
        gap = row_norms(b - a)
        ua, ub = _unit_or(da, b - a), _unit_or(db, b - a)
        reach = (self.options.reach * gap)[:, None]
        m1, m2 = a + ua * reach, b - ub * reach
        verts = [m1, m2, 0.5 * (m1 + m2)]
        if self.options.corner:
            uab = _unit_or(b - a, ua)
            verts.append(_corner(a, _unit_or(ua + uab, ua), b, _unit_or(ub + uab, ub)))
        mids = np.stack(verts, axis=1)  # (P, vertices, 3)
        A, B = a[:, None], b[:, None]
        ok = (headings_ok(np.broadcast_to(da[:, None], mids.shape), mids - A, self.max_turn)
              & headings_ok(mids - A, B - mids, self.max_turn)
              & headings_ok(B - mids, np.broadcast_to(db[:, None], mids.shape), self.max_turn)
              & np.all((mids >= self.lo) & (mids <= self.hi), axis=2))
        pair, which = np.nonzero(ok)
        return pair, mids[pair, which]


def junction_pairs(side: _Side, new: np.ndarray, other: _Side, cand: np.ndarray):
    """Every (new node, candidate) pair as a start-tree node a and a goal-tree node b.

    ``cand`` (B, k) holds ``other``'s candidates for each of ``side``'s ``new`` nodes.
    Returns flat (a_idx, b_idx, a, b, da, db): da is the flight direction into a, db the
    direction out of b (zero vectors at a root, which any turn may follow).
    """
    fwd, bwd = (side, other) if side.forward else (other, side)
    mine = np.broadcast_to(new[:, None], cand.shape)
    a_idx, b_idx = ((mine, cand) if side.forward else (cand, mine))
    a_idx, b_idx = a_idx.ravel(), b_idx.ravel()
    a, b = fwd.tree.nodes[a_idx], bwd.tree.nodes[b_idx]
    da = a - _parent_points(fwd.tree, a_idx)
    db = _parent_points(bwd.tree, b_idx) - b
    return a_idx, b_idx, a, b, da, db


def _corner(a: Points, u: Points, b: Points, v: Points) -> Points:
    """Midpoints of the closest points of the rays a + s u and b - t v (s, t > 0).

    With u and v the bisectors of each end's direction and the straight edge, the turn
    is split between the three vertices. Rays that do not approach give NaN (no vertex).
    """
    w = a - b
    uv = np.einsum("ij,ij->i", u, v)
    d, e = np.einsum("ij,ij->i", u, w), np.einsum("ij,ij->i", -v, w)
    den = 1.0 - uv * uv  # u, v unit
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (-uv * e - d) / den
        t = (e + uv * d) / den
    good = (den > 1e-9) & (s > 0) & (t > 0)
    out = 0.5 * (a + s[:, None] * u + b - t[:, None] * v)
    out[~good] = np.nan
    return out


def _parent_points(tree: Tree, idx: np.ndarray) -> Points:
    """Parents' positions; a root's own position (so its direction vector is zero)."""
    par = tree.parents[idx]
    return np.where((par >= 0)[:, None], tree.nodes[np.maximum(par, 0)], tree.nodes[idx])


def _unit_or(v: Points, fallback: Points) -> Points:
    """Rows of ``v`` normalised; rows of zero length take ``fallback``'s direction."""
    n = row_norms(v)
    use = np.where((n > 1e-12)[:, None], v, fallback)
    return use / np.maximum(row_norms(use), 1e-12)[:, None]


@register("layered-bridge")
def _layered_bridge() -> LayeredBridge:
    return LayeredBridge()


@register("layered-bridge-step6")
def _layered_bridge_long_step() -> LayeredBridge:
    # its own 6 m steer step whatever the problem's: fastest on the benchmark scenes
    # (36-40 m boxes), slower than the problem's step on the route's small leg boxes
    return LayeredBridge("layered-bridge-step6", BridgeOptions(step=6.0))

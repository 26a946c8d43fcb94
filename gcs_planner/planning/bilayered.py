"""Ours: a bidirectional height-layered RRT built from three parts.

It keeps the article's idea (each tree samples on its own height layer, so it climbs or
descends one slab at a time and the path has no height zig-zag) and adds what makes it
fast and complete in practice. One solve alternates two trees, the start tree climbing
toward the goal's height and the goal tree (searched backwards) descending toward the
start's; each round of one tree runs the three parts once:

- :class:`LayerSampler`: ``batch`` samples, x, y uniform, z on the tree's layer (a share
  ``uniform_share`` uniform in 3-D, so a tree whose layer is blocked still escapes);
  the layer moves by the article's f = g + h + k, but only toward the other end's height;
- :class:`RunExtender`: from the nearest of the ``extend_candidates`` nearest nodes whose
  turn toward the sample is legal, a straight run of whole steps (up to ``reach_steps``),
  checked by one capsule sweep (exact: it contains every step's capsule) and inserted as
  nodes one step apart, so every tree edge is exactly ``step`` long;
- :class:`Connector`: from every new node, straight edges to the nearest nodes of the
  other tree and (``bridges``) two-segment bridges ``a -> m -> b`` whose middle vertex
  bends by up to the limit too; the ``connect_cap`` cheapest heading-legal ones are swept
  in one batch query and the cheapest free one joins the trees.

The heading limit holds on the path as flown (docs/planning.md): every turn, junctions
included, passes the same check as in the other planners, and no segment is shorter
than the step, so no corner hides in a centimetre segment.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.planning.base import Budget, PlanningProblem, PlanResult, PlanStatus
from gcs_planner.planning.common import (
    CountedChecker,
    Counters,
    endpoint_status,
    make_result,
    out_of_budget,
    with_settings,
)
from gcs_planner.planning.heading import headings_ok, row_norms, vertical_reversals
from gcs_planner.planning.layers import LayerState, evaluate
from gcs_planner.planning.tree import Tree
from gcs_planner.types import Points

_SLACK = 1e-9  #: relative slack on "at least one step"


@dataclass(frozen=True)
class BiLayeredSettings:
    """Settings of the bidirectional layered planner (defaults: the measured default)."""

    alpha: int = 10  #: layer threshold on added nodes (lower than Table 3: rounds are wide)
    beta: int = 20  #: layer threshold on failed nodes
    r: float = 3.0  #: gamma = r * beta
    batch: int = 48  #: samples per round of one tree
    uniform_share: float = 0.3  #: share of samples uniform in 3-D instead of on the layer
    extend_candidates: int = 8  #: nearest nodes tried (heading only) before a sample is dropped
    reach_steps: int = 40  #: one extension goes up to this many steps, swept once
    candidates: int = 16  #: nodes of the other tree considered per new node
    tries: int = 4  #: straight connections per new node at most
    bridges: bool = True  #: also try two-segment connections a -> m -> b
    bridge_reach: float = 0.5  #: the bridge vertex continues an end by this share of the gap
    connect_cap: int = 48  #: connections swept per round at most, cheapest first
    #: a joined path with more vertical reversals is not returned (the search goes on);
    #: -1: any. Measured without it: 3-4 raw reversals in 3 of 100 narrow-start paths
    max_reversals: int = 2


@dataclass
class Side:
    """One tree with its layer; ``forward`` is True for the start tree."""

    tree: Tree
    layer: LayerState
    target_z: float
    forward: bool

    def quiet_after(self, added: int, n: int) -> bool:
        """Count ``added`` of ``n`` outcomes at once if none of them can move the layer.

        True (and counted) when f stays below 1 even with all of them; False (nothing
        counted) otherwise: f is monotone in both counts.
        """
        lay = self.layer
        a, f = lay.added + added, lay.failed + n - added
        if evaluate(a, f, lay.alpha, lay.beta, lay.gamma) >= 1.0:
            return False
        lay.added, lay.failed = a, f
        return True

    def record(self, added: bool) -> bool:
        """The article's counters, but the layer only moves toward ``target_z``."""
        lay = self.layer
        lay.added += int(added)
        lay.failed += int(not added)
        if evaluate(lay.added, lay.failed, lay.alpha, lay.beta, lay.gamma) < 1.0:
            return False
        lay.added = lay.failed = 0
        gap = self.target_z - lay.height
        if abs(gap) < 1e-9:
            return False
        lay.height += float(np.sign(gap)) * min(abs(lay.dh), abs(gap))
        lay.changes += 1
        return True


class LayerSampler:
    """Samples on a tree's layer, a share of them uniform in 3-D."""

    def __init__(self, settings: BiLayeredSettings, lo: np.ndarray, hi: np.ndarray, rng: np.random.Generator) -> None:
        self.n, self.share = settings.batch, settings.uniform_share
        self.lo, self.hi, self.rng = lo, hi, rng

    def draw(self, side: Side) -> Points:
        """``batch`` samples for ``side``."""
        q = self.rng.uniform(self.lo, self.hi, size=(self.n, 3))
        q[self.rng.random(self.n) >= self.share, 2] = side.layer.height
        return q


class RunExtender:
    """Straight runs of whole steps toward the samples, one sweep per run."""

    def __init__(self, settings: BiLayeredSettings, step: float, max_turn: float, check: CountedChecker,
                 counters: Counters) -> None:
        self.k, self.reach = settings.extend_candidates, settings.reach_steps
        self.step, self.max_turn, self.check, self.counters = step, max_turn, check, counters

    def extend(self, side: Side, Q: Points) -> np.ndarray:
        """Extend ``side`` toward every sample of ``Q``; indices of the runs' last nodes."""
        tree, step = side.tree, self.step
        cand = tree.k_nearest_many(Q, self.k)  # (B, k)
        q_near = tree.nodes[cand]
        d = Q[:, None, :] - q_near
        dist = row_norms(d)
        steps = np.minimum(np.floor(dist / step + _SLACK), self.reach)  # whole steps only
        q_new = q_near + d * (steps * step / np.maximum(dist, 1e-12))[..., None]
        par = tree.parents[cand]
        q_par = np.where((par >= 0)[..., None], tree.nodes[np.maximum(par, 0)], q_near)
        if side.forward:
            ok = headings_ok(q_near - q_par, q_new - q_near, self.max_turn)
        else:  # the goal tree is flown backwards: the turn of the reversed path
            ok = headings_ok(q_near - q_new, q_par - q_near, self.max_turn)
        ok &= steps >= 1
        rows = np.flatnonzero(ok.any(axis=1))
        cols = np.argmax(ok[rows], axis=1)
        a, b, parents = q_near[rows, cols], q_new[rows, cols], cand[rows, cols]
        free = self.check.segments_free(a, b)
        self._count(side, len(Q), rows, free)
        return add_runs(tree, a[free], b[free], parents[free], step)

    def _count(self, side: Side, n: int, rows: np.ndarray, free: np.ndarray) -> None:
        """Feed the layer counters every outcome in sample order."""
        outcome = np.zeros(n, dtype=bool)
        outcome[rows[free]] = True
        self.counters.heading_rejections += n - len(rows)
        self.counters.collision_rejections += int(np.count_nonzero(~free))
        if side.quiet_after(int(np.count_nonzero(outcome)), n):
            return
        for added in outcome:
            self.counters.layer_changes += int(side.record(bool(added)))


class Connector:
    """Straight and bridge connections between the trees, swept in one batch query."""

    def __init__(self, settings: BiLayeredSettings, step: float, max_turn: float, check: CountedChecker,
                 lo: np.ndarray, hi: np.ndarray) -> None:
        self.s, self.step, self.max_turn, self.check, self.lo, self.hi = settings, step, max_turn, check, lo, hi

    def connect(self, side: Side, new: np.ndarray, other: Side) -> Points | None:
        """The cheapest free legal connection from ``side``'s ``new`` nodes, or None."""
        s, short = self.s, self.step * (1.0 - _SLACK)
        fwd, bwd = (side, other) if side.forward else (other, side)
        cand = other.tree.k_nearest_many(side.tree.nodes[new], s.candidates)
        a_idx, b_idx, a, b, da, db = junction_pairs(side, new, other, cand)
        gap = row_norms(b - a)
        legal = headings_ok(da, b - a, self.max_turn) & headings_ok(b - a, db, self.max_turn)
        straight = legal & (gap >= short)
        first = (np.cumsum(straight.reshape(cand.shape), axis=1) <= s.tries).ravel()
        s_pair = np.flatnonzero(straight & first)
        b_pair, mids = np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        if s.bridges:
            bent = np.flatnonzero(~legal & (gap >= 2.0 * short))
            b_pair, mids = self._bridges(bent, a, b, da, db)
        pair = np.concatenate([s_pair, b_pair])
        if len(pair) == 0:
            return None
        mid = np.vstack([np.full((len(s_pair), 3), np.nan), mids])
        is_b = ~np.isnan(mid[:, 0])
        cost = np.where(is_b, row_norms(mid - a[pair]) + row_norms(b[pair] - mid), gap[pair])
        order = np.argsort(cost, kind="stable")[: s.connect_cap]
        pair, mid, is_b = pair[order], mid[order], is_b[order]
        # one query: straight a -> b, or a -> m and m -> b for the bridges
        P = np.vstack([a[pair], mid[is_b]])
        Q = np.vstack([np.where(is_b[:, None], mid, b[pair]), b[pair[is_b]]])
        free = self.check.segments_free(P, Q)
        ok = free[: len(pair)].copy()
        ok[is_b] &= free[len(pair):]
        for j in np.flatnonzero(ok):  # cheapest free candidate first
            p = int(pair[j])
            head = fwd.tree.path_to(int(a_idx[p]))
            tail = bwd.tree.path_to(int(b_idx[p]))[::-1]
            path = np.vstack([head, mid[j], tail]) if is_b[j] else np.vstack([head, tail])
            if s.max_reversals < 0 or vertical_reversals(path) <= s.max_reversals:
                return path
        return None

    def _bridges(self, pairs: np.ndarray, a: Points, b: Points, da: Points, db: Points) -> tuple[np.ndarray, Points]:
        """(pair, vertex) of every legal bridge a -> m -> b among ``pairs``.

        Three vertices per pair: ``a`` continued straight on by ``bridge_reach`` of the
        gap, ``b`` continued backwards by as much, and the midpoint of those two. Legal:
        inside the bounds, both segments at least one step, every turn (at a, m and b)
        within the limit.
        """
        if len(pairs) == 0:
            return pairs, np.zeros((0, 3))
        a, b, da, db = a[pairs], b[pairs], da[pairs], db[pairs]
        reach = (self.s.bridge_reach * row_norms(b - a))[:, None]
        m1, m2 = a + _unit_or(da, b - a) * reach, b - _unit_or(db, b - a) * reach
        mids = np.stack([m1, m2, 0.5 * (m1 + m2)], axis=1)  # (P, 3 vertices, 3)
        A, B = a[:, None], b[:, None]
        short = self.step * (1.0 - _SLACK)
        ok = (headings_ok(np.broadcast_to(da[:, None], mids.shape), mids - A, self.max_turn)
              & headings_ok(mids - A, B - mids, self.max_turn)
              & headings_ok(B - mids, np.broadcast_to(db[:, None], mids.shape), self.max_turn)
              & (row_norms(mids - A) >= short) & (row_norms(B - mids) >= short)
              & np.all((mids >= self.lo) & (mids <= self.hi), axis=2))
        pair, which = np.nonzero(ok)
        return pairs[pair], mids[pair, which]


class BiLayered:
    """Bidirectional layered RRT: sampler, run extender and connector per round."""

    name = "bilayered"
    algorithm = "bilayered"

    def __init__(self, name: str | None = None, settings: BiLayeredSettings | None = None) -> None:
        if name is not None:
            self.name = name
        self.settings = settings or BiLayeredSettings()

    def solve(self, problem: PlanningProblem, budget: Budget, rng: Any) -> PlanResult:
        """Grow both trees in turn until they connect or the budget is spent."""
        self.prepare(problem, np.random.default_rng(rng))
        invalid = endpoint_status(problem, self.check)
        if invalid is not None or problem.goal is None:
            return self._end(None, invalid or PlanStatus.INVALID_GOAL)
        start, goal = self.sides[0].tree.nodes[0], self.sides[1].tree.nodes[0]
        if float(np.linalg.norm(goal - start)) <= problem.goal_tolerance:
            return self._end(np.vstack([start, goal]))  # the last approach only
        path = self.connector.connect(self.sides[0], np.zeros(1, dtype=np.int64), self.sides[1])
        turn = 0
        while path is None and not out_of_budget(self.counters, budget, self._nodes()):
            grow, other = self.sides[turn], self.sides[1 - turn]
            turn = 1 - turn
            self.counters.iterations += self.run_settings.batch
            new = self.extender.extend(grow, self.sampler.draw(grow))
            if len(new):
                path = self.connector.connect(grow, new, other)
        return self._end(path)

    def _end(self, path: Points | None, status: PlanStatus | None = None) -> PlanResult:
        if status is None:
            status = PlanStatus.TIMEOUT if path is None else PlanStatus.EXACT_SOLUTION
        a, b = self.sides
        return make_result(self.name, status, path, a.tree, self.counters, second=b.tree, settings=self.run_settings)

    def prepare(self, problem: PlanningProblem, rng: np.random.Generator) -> None:
        """Set up one solve of ``problem``: its settings, both trees, sampler, extender, connector."""
        s = self.run_settings = with_settings(self.settings, problem.params, self.algorithm)
        self.params = problem.params
        self.counters = Counters()
        self.check = CountedChecker(problem, self.counters)
        lo, hi = np.asarray(problem.bounds_min, float), np.asarray(problem.bounds_max, float)
        step, turn = float(self.params.step), self.params.max_turn_rad
        start = np.asarray(problem.start, float)
        goal = start if problem.goal is None else np.asarray(problem.goal, float)

        def side(root: np.ndarray, target_z: float, forward: bool) -> Side:
            layer = LayerState.start(s, self.params.dh, float(root[2]), float(lo[2]), float(hi[2]))
            return Side(Tree(root), layer, float(target_z), forward)

        self.sides = (side(start, goal[2], True), side(goal, start[2], False))
        self.sampler = LayerSampler(s, lo, hi, rng)
        self.extender = RunExtender(s, step, turn, self.check, self.counters)
        self.connector = Connector(s, step, turn, self.check, lo, hi)

    def _nodes(self) -> int:
        return self.sides[0].tree.size + self.sides[1].tree.size


def add_runs(tree: Tree, a: Points, b: Points, parents: np.ndarray, step: float) -> np.ndarray:
    """Add each straight run a -> b as a chain of nodes ``step`` apart (runs are whole
    steps long; a remainder would be spread evenly). Returns the runs' last nodes."""
    if len(a) == 0:
        return np.zeros(0, dtype=np.int64)
    n = np.maximum(1, np.round(row_norms(b - a) / step).astype(np.int64))
    run = np.repeat(np.arange(len(a)), n)  # run of every new node
    first = np.cumsum(n) - n  # offset of each run's first node
    j = np.arange(run.size) - first[run] + 1  # 1..n within its run
    pts = a[run] + (b - a)[run] * (j / n[run])[:, None]
    base = tree.size
    par = np.arange(base - 1, base - 1 + run.size)  # chain: previous node of the run
    par[first] = parents
    idx = tree.add_many(pts, par)
    return idx[first + n - 1]


def junction_pairs(side: Side, new: np.ndarray, other: Side, cand: np.ndarray):
    """Every (new node, candidate) pair as a start-tree node a and a goal-tree node b.

    ``cand`` (B, k) holds ``other``'s candidates for each of ``side``'s ``new`` nodes.
    Returns flat (a_idx, b_idx, a, b, da, db): da is the flight direction into a, db the
    direction out of b (zero vectors at a root, which any turn may follow).
    """
    fwd, bwd = (side, other) if side.forward else (other, side)
    mine = np.broadcast_to(new[:, None], cand.shape)
    a_idx, b_idx = (mine, cand) if side.forward else (cand, mine)
    a_idx, b_idx = a_idx.ravel(), b_idx.ravel()
    a, b = fwd.tree.nodes[a_idx], bwd.tree.nodes[b_idx]
    return a_idx, b_idx, a, b, a - _parent_points(fwd.tree, a_idx), _parent_points(bwd.tree, b_idx) - b


def _parent_points(tree: Tree, idx: np.ndarray) -> Points:
    """Parents' positions; a root's own position (so its direction vector is zero)."""
    par = tree.parents[idx]
    return np.where((par >= 0)[:, None], tree.nodes[np.maximum(par, 0)], tree.nodes[idx])


def _unit_or(v: Points, fallback: Points) -> Points:
    """Rows of ``v`` normalised; rows of zero length take ``fallback``'s direction."""
    n = row_norms(v)
    use = np.where((n > 1e-12)[:, None], v, fallback)
    return use / np.maximum(row_norms(use), 1e-12)[:, None]

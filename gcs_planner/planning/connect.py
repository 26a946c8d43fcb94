"""Our planner: a bidirectional height-layered RRT with straight-line connections.

It keeps the article's idea (each tree samples on its own height layer, so it climbs
or descends one slab at a time and the path has no height zig-zag) and adds what makes
it fast and complete in practice:

- two trees, one from the start climbing toward the goal's height and one from the
  goal descending toward the start's; a layer moves by the article's f = g + h + k but
  only toward the other end's height (it stops there instead of reversing);
- after every new node, a straight connection to the nearest heading-compatible nodes
  of the other tree, checked by one swept-volume query (the tree edges keep the 0.3 m
  step; the connection is a single long edge, so few checks are needed);
- a small share of uniform 3-D samples, so a tree whose layer is blocked (a start
  boxed in up to some height) still escapes;
- KD-tree nearest neighbours (:class:`~gcs_planner.planning.tree.Tree`).

Every edge, including the connection, passes the same heading check and sweep as in
the other planners; the goal tree is searched backwards, so its heading check is the
turn of the reversed path.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.config import PlannerParams
from gcs_planner.planning.base import Budget, PlanningProblem, PlanResult, PlanStatus, register
from gcs_planner.planning.common import (
    CountedChecker,
    Counters,
    endpoint_status,
    make_result,
    out_of_budget,
)
from gcs_planner.planning.heading import headings_ok
from gcs_planner.planning.layers import LayerState, evaluate
from gcs_planner.planning.tree import Tree
from gcs_planner.types import Points, Vec3


@dataclass(frozen=True)
class ConnectOptions:
    """Knobs of the bidirectional layered planner (beyond :class:`PlannerParams`)."""

    uniform_share: float = 0.1  #: probability of a uniform 3-D sample instead of the layer
    candidates: int = 8  #: nearest nodes of the other tree considered for a connection
    extend_candidates: int = 8  #: nearest nodes tried (heading only) before a sample is dropped
    tries: int = 2  #: at most this many connection sweeps per new node
    alpha: int | None = 10  #: layer thresholds; None keeps PlannerParams' (Table 3)
    beta: int | None = 20
    #: also move the layer once this many nodes were added in it, failures or not (ours:
    #: in open space almost nothing fails, so the article's f < 1 would pin the layer)
    advance_after: int | None = None


@dataclass
class _Side:
    """One tree with its layer; ``forward`` is True for the start tree."""

    tree: Tree
    layer: LayerState
    target_z: float
    forward: bool
    advance_after: int | None = None

    def quiet_after(self, added: int, n: int) -> bool:
        """Count ``added`` of ``n`` outcomes at once if none of them can move the layer.

        True (and counted) when f stays below 1 and ``advance_after`` is not reached
        even with all of them; False (nothing counted) otherwise.
        """
        lay = self.layer
        a, f = lay.added + added, lay.failed + n - added
        if (self.advance_after is not None and a >= self.advance_after) or evaluate(a, f, lay.alpha, lay.beta, lay.gamma) >= 1.0:
            return False
        lay.added, lay.failed = a, f
        return True

    def record(self, added: bool) -> bool:
        """Article's counters, but the layer only moves toward ``target_z``."""
        lay = self.layer
        lay.added += int(added)
        lay.failed += int(not added)
        full = self.advance_after is not None and lay.added >= self.advance_after
        if not full and evaluate(lay.added, lay.failed, lay.alpha, lay.beta, lay.gamma) < 1.0:
            return False
        lay.added = lay.failed = 0
        gap = self.target_z - lay.height
        if abs(gap) < 1e-9:
            return False
        lay.height += float(np.sign(gap)) * min(abs(lay.dh), abs(gap))
        lay.changes += 1
        return True


class LayeredConnect:
    """Bidirectional layered RRT with straight-line tree connections (ours)."""

    name = "layered-connect"

    def __init__(self, name: str | None = None, options: ConnectOptions | None = None, **overrides: Any) -> None:
        if name is not None:
            self.name = name
        self.options = options or ConnectOptions()
        self.overrides = overrides

    def solve(self, problem: PlanningProblem, budget: Budget, rng: Any) -> PlanResult:
        """Grow both trees alternately until they connect or the budget is spent."""
        early = self._begin(problem, rng)
        if early is not None:
            return early
        path = self._connect(self.sides[0], 0, self.sides[1], [0])
        turn = 0
        while path is None and not out_of_budget(self.counters, budget, self._nodes()):
            grow, other = self.sides[turn], self.sides[1 - turn]
            turn = 1 - turn
            path = self._round(grow, other)
        return self._end(path)

    def _begin(self, problem: PlanningProblem, rng: Any) -> PlanResult | None:
        """Set up; a result right away if an endpoint is invalid (or there is no goal)."""
        self._setup(problem, np.random.default_rng(rng))
        invalid = endpoint_status(problem, self.check)
        if invalid is None and problem.goal is not None:
            return None
        return make_result(self.name, invalid or PlanStatus.INVALID_GOAL, None, self.sides[0].tree, self.counters)

    def _end(self, path: Points | None) -> PlanResult:
        status = PlanStatus.TIMEOUT if path is None else PlanStatus.EXACT_SOLUTION
        a, b = self.sides
        return make_result(self.name, status, path, a.tree, self.counters, second=b.tree)

    def _round(self, grow: _Side, other: _Side) -> Points | None:
        """One sample for ``grow``; on a new node, try connecting it to ``other``."""
        self.counters.iterations += 1
        index = self._extend(grow, self._sample(grow))
        if index < 0:
            return None
        near = other.tree.k_nearest(grow.tree.nodes[index], self.options.candidates)
        return self._connect(grow, index, other, near)

    # -- growth -------------------------------------------------------------------------
    def _sample(self, side: _Side) -> Vec3:
        if self.rng.random() < self.options.uniform_share:
            return self.rng.uniform(self.lo, self.hi)
        x, y = self.rng.uniform(self.lo[:2], self.hi[:2])
        return np.array([x, y, side.layer.height])

    def _extend(self, side: _Side, q_rand: Vec3) -> int:
        """Extend from the nearest of the k nearest nodes whose turn toward ``q_rand`` is legal.

        The article rejects a sample when its single nearest node cannot turn toward it;
        trying the next nearest nodes first keeps the same heading rule but wastes far
        fewer samples. The goal tree checks the turn of the reversed path.
        """
        tree = side.tree
        cands = tree.k_nearest(q_rand, self.options.extend_candidates)
        q_near = tree.nodes[cands]
        step = q_rand - q_near
        dist = np.linalg.norm(step, axis=1)
        q_new = np.where((dist > self.params.step)[:, None], q_near + step * (self.params.step / np.maximum(dist, 1e-12))[:, None], q_rand)
        par = tree.parents[cands]
        q_par = np.where((par >= 0)[:, None], tree.nodes[np.maximum(par, 0)], q_near)
        if side.forward:
            ok = headings_ok(q_near - q_par, q_new - q_near, self.max_turn)
        else:
            ok = headings_ok(q_near - q_new, q_par - q_near, self.max_turn)
        ok &= dist > 1e-9
        if not ok.any():
            self.counters.heading_rejections += 1
            self.counters.layer_changes += int(side.record(False))
            return -1
        j = int(np.argmax(ok))
        free = self.check.segment_free(q_near[j], q_new[j])
        self.counters.collision_rejections += int(not free)
        self.counters.layer_changes += int(side.record(free))
        return tree.add(q_new[j], int(cands[j])) if free else -1

    # -- connection -----------------------------------------------------------------------
    def _connect(self, side: _Side, index: int, other: _Side, candidates: Any) -> Points | None:
        """Straight edge from ``side``'s node to a heading-compatible node of ``other``."""
        fwd, bwd = (side, other) if side.forward else (other, side)
        q = side.tree.nodes[index]
        cands = np.asarray(candidates, dtype=np.int64)
        others = other.tree.nodes[cands]
        a_idx = np.full(len(cands), index) if side.forward else cands
        b_idx = cands if side.forward else np.full(len(cands), index)
        ok = self._junction_ok(fwd.tree, a_idx, bwd.tree, b_idx)
        tried = 0
        for j in np.flatnonzero(ok):
            if tried == self.options.tries:
                break
            tried += 1
            if self.check.segment_free(q, others[j]):
                return self._join(fwd.tree, int(a_idx[j]), bwd.tree, int(b_idx[j]))
        return None

    def _junction_ok(self, fwd: Tree, a_idx: np.ndarray, bwd: Tree, b_idx: np.ndarray) -> np.ndarray:
        """Turn limits at both ends of each candidate connection a -> b (vectorised)."""
        a, b = fwd.nodes[a_idx], bwd.nodes[b_idx]
        pa = np.where((fwd.parents[a_idx] >= 0)[:, None], fwd.nodes[np.maximum(fwd.parents[a_idx], 0)], a)
        pb = np.where((bwd.parents[b_idx] >= 0)[:, None], bwd.nodes[np.maximum(bwd.parents[b_idx], 0)], b)
        return headings_ok(a - pa, b - a, self.max_turn) & headings_ok(b - a, pb - b, self.max_turn)

    @staticmethod
    def _join(fwd: Tree, a: int, bwd: Tree, b: int) -> Points:
        return np.vstack([fwd.path_to(a), bwd.path_to(b)[::-1]])

    # -- setup ----------------------------------------------------------------------------
    def _setup(self, problem: PlanningProblem, rng: np.random.Generator) -> None:
        opts = self.options
        params: PlannerParams = problem.params
        changes = dict(self.overrides)
        if opts.alpha is not None and "alpha" not in changes:
            changes["alpha"] = opts.alpha
        if opts.beta is not None and "beta" not in changes:
            changes["beta"] = opts.beta
        # replace() costs ~10 us: skipped when nothing differs (a straight solve is ~100 us)
        if any(getattr(params, k) != v for k, v in changes.items()):
            params = dataclasses.replace(params, **changes)
        self.params = params
        self.rng = rng
        self.counters = Counters()
        self.check = CountedChecker(problem, self.counters)
        self.problem_radius = float(problem.uav_radius)
        self.lo = np.asarray(problem.bounds_min, float)
        self.hi = np.asarray(problem.bounds_max, float)
        self.max_turn = self.params.max_turn_rad
        start = np.asarray(problem.start, float)
        goal = start if problem.goal is None else np.asarray(problem.goal, float)
        self.sides = (self._side(start, goal[2], True), self._side(goal, start[2], False))

    def _side(self, root: Vec3, target_z: float, forward: bool) -> _Side:
        layer = LayerState.from_params(self.params, float(root[2]), float(self.lo[2]), float(self.hi[2]))
        return _Side(Tree(root), layer, float(target_z), forward, self.options.advance_after)

    def _nodes(self) -> int:
        return self.sides[0].tree.size + self.sides[1].tree.size


@register("layered-connect")
def _layered_connect() -> LayeredConnect:
    return LayeredConnect()

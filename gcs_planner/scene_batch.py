"""Batch capsule sweeps: :meth:`Scene.segments_free` in a few numpy calls.

A :class:`BatchSweeper` holds the scene's **inflated** primitives as arrays (what each
becomes in the FCL manager, see :func:`gcs_planner.scene._fcl_object`):

- a :class:`~gcs_planner.scene_parts.Rod` is a capsule of ``radius + margin`` around
  p0-p1 (a sphere when p0 = p1): it hits the swept capsule iff the segment-segment
  distance is below the sum of the radii (closed form);
- a :class:`~gcs_planner.scene_parts.Block` is the box ``lo - margin .. hi + margin`` and
  a convex :class:`~gcs_planner.scene_parts.Surface` the hull of its inflated vertices
  (FCL's ``Convex`` is the hull of its points): both are convex polytopes, whose
  distance to a segment is closed form too (:mod:`gcs_planner.scene_batch_geom`);
- a non-convex Surface (ground, custom meshes) is a hollow triangle surface: a height
  bound per grid cell proves most segments clear of it, the rest go to FCL.

Where a closed-form distance lies within ``tol`` of contact, FCL decides that pair
alone (``collide(part, segment, radius)`` from the scene): FCL's GJK answers differ
from the exact distance by up to ~1e-6 m there, and the batch must give exactly the
answers of :meth:`Scene.segment_free`. Bounds and the endpoint point tests (under the
ground, inside a solid mesh) are done first, as in ``segment_free``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from gcs_planner.scene_batch_geom import (
    HeightBound,
    convex_features,
    make_polytopes,
    polytope_distance,
    segment_distance,
)
from gcs_planner.scene_parts import Block, Rod, Surface, winding_numbers

#: band around contact that FCL decides: TOL_ABS + TOL_REL * the bounds' largest |coordinate|
#: (measured: FCL's GJK answers differ from the exact distance by up to 3.5e-7 m near
#: the origin and 6.3e-6 m at 2 km from it)
TOL_ABS, TOL_REL = 2e-5, 2e-8
MIN_RADIUS = 1e-6  #: m, the smallest sweep radius (as Scene.segment_free)

#: FCL decision for one segment against some inflated parts: (p, q, radius, part indices) -> hit
PairCollide = Callable[[Sequence[float], Sequence[float], float, Sequence[int]], bool]


@dataclass
class SweepStats:
    """What the batch sweeper did (for benchmarks): counts since construction."""

    segments: int = 0  #: segments asked
    pairs: int = 0  #: (segment, part) pairs past the broad phase
    fallback_pairs: int = 0  #: pairs FCL decided (near contact, meshes)
    fallback_calls: int = 0  #: FCL collide calls (one segment, its uncertain parts)


@dataclass(frozen=True)
class _Group:
    """Parts of one kind: their indices in the scene and their AABBs."""

    index: np.ndarray  #: (M,) part indices into Scene.parts
    lo: np.ndarray  #: (M, 3)
    hi: np.ndarray  #: (M, 3)


class BatchSweeper:
    """Vectorised, exact :meth:`Scene.segment_free` over many segments.

    Parameters
    ----------
    parts
        The scene's primitives (``Scene.parts``), in the order of its FCL objects.
    bounds_min, bounds_max
        Workspace bounds (the segment ends must lie inside, faces included).
    collide
        FCL narrow phase for one segment against some parts (the scene's objects).
    ground, ground_margin
        The scene's ground grid (``z < ground.z_at(x, y) + margin`` is blocked), or None.
    solids
        ``(lo, hi, triangles)`` of the closed meshes whose inside is blocked.
    """

    def __init__(
        self, parts: Sequence[Rod | Block | Surface], bounds_min, bounds_max, collide: PairCollide, *,
        ground=None, ground_margin: float = 0.0, solids: Sequence = (),
    ) -> None:
        self.lo = np.asarray(bounds_min, float)
        self.hi = np.asarray(bounds_max, float)
        self.tol = TOL_ABS + TOL_REL * float(np.abs(np.concatenate([self.lo, self.hi])).max())
        self._collide = collide
        self._ground = ground
        self._ground_margin = float(ground_margin)
        self._solids = list(solids)
        self.stats = SweepStats()
        self._build(list(parts))

    # --- building ---------------------------------------------------------------

    def _build(self, parts: list) -> None:
        caps, polys, feats, meshes = [], [], [], []
        for k, part in enumerate(parts):
            if isinstance(part, Rod):
                caps.append(k)
                continue
            if isinstance(part, Block):
                lo, hi = np.asarray(part.lo, float) - part.margin, np.asarray(part.hi, float) + part.margin
                verts = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
            elif part.convex:
                verts = part.inflated_vertices()
            else:
                meshes.append(k)
                continue
            try:
                feats.append(convex_features(verts))
                polys.append(k)
            except ValueError:  # flat: no volume for the closed form, FCL decides
                meshes.append(k)
        self._caps = self._capsules(parts, caps)
        self._polys = self._polytopes(parts, polys, feats)
        self._meshes = self._mesh_group(parts, meshes)
        self._groups = (self._caps[0], self._polys[0], self._meshes[0])

    @staticmethod
    def _capsules(parts, index):
        a = np.array([parts[k].p0 for k in index], float).reshape(-1, 3)
        b = np.array([parts[k].p1 for k in index], float).reshape(-1, 3)
        r = np.array([parts[k].radius + parts[k].margin for k in index], float)
        group = _Group(np.array(index, int), np.minimum(a, b) - r[:, None], np.maximum(a, b) + r[:, None])
        return group, a, b, r

    @staticmethod
    def _polytopes(parts, index, feats):
        if not index:
            return _Group(np.zeros(0, int), np.zeros((0, 3)), np.zeros((0, 3))), None
        lo = np.array([f[1].reshape(-1, 3).min(axis=0) for f in feats])
        hi = np.array([f[1].reshape(-1, 3).max(axis=0) for f in feats])
        return _Group(np.array(index, int), lo, hi), make_polytopes(feats)

    @staticmethod
    def _mesh_group(parts, index):
        tris = [parts[k].inflated_vertices()[np.asarray(parts[k].faces)] for k in index]
        lo = np.array([t.reshape(-1, 3).min(axis=0) for t in tris]).reshape(-1, 3)
        hi = np.array([t.reshape(-1, 3).max(axis=0) for t in tris]).reshape(-1, 3)
        return _Group(np.array(index, int), lo, hi), [HeightBound(t) for t in tris]

    # --- queries ------------------------------------------------------------------

    def in_bounds(self, x: np.ndarray) -> np.ndarray:
        """True per row of ``x`` (N, 3) inside the bounds, faces included."""
        return np.all((x >= self.lo) & (x <= self.hi), axis=1)

    def points_blocked(self, x: np.ndarray) -> np.ndarray:
        """True per row under the inflated ground or inside a solid mesh."""
        out = np.zeros(len(x), bool)
        g = self._ground
        if g is not None and len(x):
            out |= x[:, 2] < _grid_z(g, x[:, 0], x[:, 1]) + self._ground_margin
        for lo, hi, tris in self._solids:
            near = np.flatnonzero(~out & np.all((x >= lo) & (x <= hi), axis=1))
            if len(near):
                out[near] = winding_numbers(tris, x[near]) > 0.5
        return out

    def segments_free(self, P, Q, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """(free, in_bounds): bool (N,) each, as ``Scene.segment_free`` row by row."""
        P, Q = np.asarray(P, float).reshape(-1, 3), np.asarray(Q, float).reshape(-1, 3)
        r = max(float(radius), MIN_RADIUS)
        inside = self.in_bounds(P) & self.in_bounds(Q)
        live = np.flatnonzero(inside)
        blocked = self.points_blocked(np.concatenate([P[live], Q[live]]))
        live = live[~(blocked[: len(live)] | blocked[len(live):])]
        hit = np.zeros(len(P), bool)
        hit[live] = self._sweep(P[live], Q[live], r)
        self.stats.segments += len(P)
        return inside & ~hit & _mask(len(P), live), inside

    def _sweep(self, P: np.ndarray, Q: np.ndarray, r: float) -> np.ndarray:
        """Hit flags of live segments (ends in bounds and not blocked)."""
        hit = np.zeros(len(P), bool)
        if not len(P):
            return hit
        lo, hi = np.minimum(P, Q) - (r + self.tol), np.maximum(P, Q) + (r + self.tol)
        unsure: list[tuple[np.ndarray, np.ndarray]] = []
        kinds = (self._capsule_pairs, self._polytope_pairs, self._mesh_pairs)
        for group, classify in zip(self._groups, kinds):
            todo = np.flatnonzero(~hit)
            i, j = _overlaps(lo[todo], hi[todo], group)
            if not len(i):
                continue
            i = todo[i]
            self.stats.pairs += len(i)
            certain, doubt = classify(P[i], Q[i], j, r)
            hit[i[certain]] = True
            unsure.append((i[doubt], group.index[j[doubt]]))
        self._resolve(P, Q, r, hit, unsure)
        return hit

    def _capsule_pairs(self, p, q, j, r):
        _, a, b, rad = self._caps
        gap = segment_distance(p, q, a[j], b[j]) - (rad[j] + r)
        return gap < -self.tol, np.abs(gap) <= self.tol

    def _polytope_pairs(self, p, q, j, r):
        gap = polytope_distance(self._polys[1], j, p, q) - r
        return gap < -self.tol, np.abs(gap) <= self.tol

    def _mesh_pairs(self, p, q, j, r):
        bounds = self._meshes[1]
        clear = np.zeros(len(j), bool)
        for k in np.unique(j):
            rows = np.flatnonzero(j == k)
            clear[rows] = bounds[k].clear(p[rows], q[rows], r + self.tol)
        return np.zeros(len(j), bool), ~clear

    def _resolve(self, P, Q, r, hit, unsure) -> None:
        """FCL on the pairs left uncertain, per segment not already hit."""
        if not unsure:
            return
        seg = np.concatenate([u[0] for u in unsure])
        part = np.concatenate([u[1] for u in unsure])
        keep = ~hit[seg]
        seg, part = seg[keep], part[keep]
        if not len(seg):
            return
        self.stats.fallback_pairs += len(seg)
        order = np.argsort(seg, kind="stable")
        seg, part = seg[order], part[order]
        starts = np.flatnonzero(np.r_[True, seg[1:] != seg[:-1]])
        for s, e in zip(starts, np.r_[starts[1:], len(seg)]):
            i = int(seg[s])
            self.stats.fallback_calls += 1
            hit[i] = self._collide(P[i].tolist(), Q[i].tolist(), r, part[s:e].tolist())


def _mask(n: int, rows: np.ndarray) -> np.ndarray:
    out = np.zeros(n, bool)
    out[rows] = True
    return out


def _overlaps(lo: np.ndarray, hi: np.ndarray, group: _Group) -> tuple[np.ndarray, np.ndarray]:
    """(segment rows, group rows) whose AABBs overlap (N x M broad phase)."""
    if not len(group.index) or not len(lo):
        return np.zeros(0, int), np.zeros(0, int)
    ok = (lo[:, None, 0] <= group.hi[None, :, 0]) & (hi[:, None, 0] >= group.lo[None, :, 0])
    for ax in (1, 2):
        ok &= (lo[:, None, ax] <= group.hi[None, :, ax]) & (hi[:, None, ax] >= group.lo[None, :, ax])
    return np.nonzero(ok)


def _grid_z(g, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """:meth:`GroundGrid.z_at` for arrays, with the same float operations."""
    fx = np.minimum(np.maximum((x - g.x0) / g.dx, 0.0), g.nx - 1.0)
    fy = np.minimum(np.maximum((y - g.y0) / g.dy, 0.0), g.ny - 1.0)
    i = np.minimum(fx.astype(int), g.nx - 2)
    j = np.minimum(fy.astype(int), g.ny - 2)
    tx, ty = fx - i, fy - j
    z = g.z
    z00, z10, z01, z11 = z[j, i], z[j, i + 1], z[j + 1, i], z[j + 1, i + 1]
    upper = z00 + tx * (z10 - z00) + ty * (z11 - z10)
    lower = z00 + ty * (z01 - z00) + tx * (z11 - z01)
    return np.where(tx >= ty, upper, lower)

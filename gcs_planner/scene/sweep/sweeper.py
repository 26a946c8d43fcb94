"""Batch capsule sweeps: :meth:`Scene.segments_free` in a few numpy calls.

A :class:`BatchSweeper` holds the scene's **inflated** primitives as arrays (what each
becomes in the FCL manager, see :func:`gcs_planner.scene.world._fcl_object`):

- a :class:`~gcs_planner.scene.parts.Rod` is a capsule of ``radius + margin`` around
  p0-p1 (a sphere when p0 = p1): it hits the swept capsule iff the segment-segment
  distance is below the sum of the radii (closed form);
- a :class:`~gcs_planner.scene.parts.Block` is the box ``lo - margin .. hi + margin`` and
  a convex :class:`~gcs_planner.scene.parts.Surface` the hull of its inflated vertices
  (FCL's ``Convex`` is the hull of its points): both are convex polytopes, whose
  distance to a segment is closed form too (:mod:`gcs_planner.scene.sweep.geom`);
- a non-convex Surface is a hollow triangle surface: the site ground (the scene's
  height grid) is decided by :class:`~gcs_planner.scene.sweep.ground.GroundPlanes`, a
  custom mesh by a height bound per grid cell that proves most segments clear of it;
  the rest go to FCL.

Order of work per call: bounds and the endpoint point tests (under the ground, inside a
solid mesh), as in ``segment_free``; one broad phase (segment capsule AABBs against
all obstacle AABBs); the polytopes' planes (a segment meeting one hits it, one missing
it grown by the radius is clear); one segment-segment kernel over the rods and the
edges of the polytopes left (with, for those, the distance of the ends over a face);
the meshes. Near a tower with fat inflated rods, big batches first probe one rod per
segment, a few rounds, so most hits are settled before all their pairs are measured.

Where a closed-form distance lies within ``tol`` of contact, FCL decides that pair
alone (``collide(part, segment, radius)`` from the scene): FCL's GJK answers differ
from the exact distance by up to ~1e-6 m there, and the batch must give exactly the
answers of :meth:`Scene.segment_free`. This module does not import FCL.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from gcs_planner.scene.parts import Block, Rod, Surface, winding_numbers
from gcs_planner.scene.sweep.geom import (
    BroadPhase,
    HeightBound,
    Polytopes,
    clip_meets,
    closest_sq,
    convex_features,
)
from gcs_planner.scene.sweep.ground import GroundPlanes, grid_z, is_grid_mesh

#: band around contact that FCL decides: TOL_ABS + TOL_REL * the bounds' largest |coordinate|
#: (measured: FCL's GJK answers differ from the exact distance by up to 3.5e-7 m near
#: the origin and 6.3e-6 m at 2 km from it)
TOL_ABS, TOL_REL = 2e-5, 2e-8
MIN_RADIUS = 1e-6  #: m, the smallest sweep radius (as Scene.segment_free)
_ROD, _POLY, _MESH = 0, 1, 2  #: obstacle kinds
PROBE_PAIRS = 3000  #: rod pairs from which probe rounds settle the sure hits first (measured)
_PROBE_AT = (0.5, 0.25, 0.75)  #: where in a segment's run of rod pairs each probe round looks
_NONE = (np.zeros(0, int), np.zeros(0, int), np.zeros(0))

#: FCL decision for one segment against some inflated parts: (p, q, radius, part indices) -> hit
PairCollide = Callable[[Sequence[float], Sequence[float], float, Sequence[int]], bool]


@dataclass
class SweepStats:
    """What the batch sweeper did (for benchmarks): counts since construction."""

    segments: int = 0  #: segments asked
    pairs: int = 0  #: (segment, part) pairs past the broad phase
    fallback_pairs: int = 0  #: pairs FCL decided (near contact, meshes)
    fallback_calls: int = 0  #: FCL calls (one segment against its undecided parts)


@dataclass(frozen=True)
class _Features:
    """Segments with a radius that the swept segment is measured against: the rods
    (capsules) first, then the edges of every polytope (radius 0)."""

    step_start: np.ndarray  #: (6, Nf) end - start, then start (coordinates first)
    radius: np.ndarray  #: (Nf,)


def _inflated_points(part: Block | Surface) -> np.ndarray:
    """Corners of an inflated Block, or the vertices of an inflated Surface."""
    if isinstance(part, Block):
        lo, hi = np.asarray(part.lo, float) - part.margin, np.asarray(part.hi, float) + part.margin
        return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    return np.asarray(part.inflated_vertices(), float)


def _polytope_of(part: Block | Surface, points: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(planes, edges) of an inflated Block or convex Surface; None if not a solid."""
    if isinstance(part, Surface) and not part.convex:
        return None
    try:
        return convex_features(points)
    except ValueError:  # flat: no volume for the closed form, FCL decides
        return None


class _Undecided:
    """Bound of a part the sweeper has no closed form for (a flat box): FCL decides."""

    @staticmethod
    def classify(p: np.ndarray, q: np.ndarray, grow: float, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """(sure hit, sure miss): never either."""
        return np.zeros(len(p), bool), np.zeros(len(p), bool)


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
        rods = [k for k, p in enumerate(parts) if isinstance(p, Rod)]
        points = {k: _inflated_points(p) for k, p in enumerate(parts) if not isinstance(p, Rod)}
        solid = {k: _polytope_of(parts[k], x) for k, x in points.items()}
        polys = [k for k, f in solid.items() if f is not None]
        meshes = [k for k, f in solid.items() if f is None]
        self._part = np.array(rods + polys + meshes, int)
        self._kind = np.repeat([_ROD, _POLY, _MESH], [len(rods), len(polys), len(meshes)])
        self._first = (0, len(rods), len(rods) + len(polys))  # of each kind in the obstacle order
        a = np.array([parts[k].p0 for k in rods], float).reshape(-1, 3)
        b = np.array([parts[k].p1 for k in rods], float).reshape(-1, 3)
        rad = np.array([parts[k].radius + parts[k].margin for k in rods], float)
        edges = [solid[k][1] for k in polys]
        count = np.array([len(e) for e in edges], int)
        self._edge_start = len(rods) + np.cumsum(count) - count
        self._edge_count = count
        ea = np.concatenate([a] + [e[:, 0] for e in edges])
        eb = np.concatenate([b] + [e[:, 1] for e in edges])
        self._feat = _Features(np.concatenate([eb - ea, ea], axis=1).T.copy(),
                               np.concatenate([rad, np.zeros(len(ea) - len(rods))]))
        self._poly = Polytopes.stack([solid[k][0] for k in polys]) if polys else None
        self._mesh_bound = [self._mesh_bound_of(parts[k], points[k]) for k in meshes]
        boxes = [np.array([a[i], b[i]]) for i in range(len(rods))] + edges + [points[k] for k in meshes]
        grow = np.concatenate([rad, np.zeros(len(polys) + len(meshes))])[:, None]
        self._box_lo = np.array([x.reshape(-1, 3).min(axis=0) for x in boxes]).reshape(-1, 3) - grow
        self._box_hi = np.array([x.reshape(-1, 3).max(axis=0) for x in boxes]).reshape(-1, 3) + grow
        self._broad = BroadPhase(self._box_lo, self._box_hi)

    def _mesh_bound_of(self, part, points: np.ndarray):
        """The ground's planes, a mesh's height bound, or nothing (FCL decides)."""
        if not isinstance(part, Surface) or part.convex:
            return _Undecided()
        if is_grid_mesh(part, self._ground, self._ground_margin):
            return GroundPlanes(self._ground, self._ground_margin)
        return HeightBound(points[np.asarray(part.faces)])

    # --- queries ------------------------------------------------------------------

    def in_bounds(self, x: np.ndarray) -> np.ndarray:
        """True per row of ``x`` (N, 3) inside the bounds, faces included."""
        return np.logical_and.reduce((x >= self.lo) & (x <= self.hi), axis=1)

    def points_blocked(self, x: np.ndarray) -> np.ndarray:
        """True per row under the inflated ground or inside a solid mesh."""
        out = np.zeros(len(x), bool)
        g = self._ground
        if g is not None and len(x):
            out |= x[:, 2] < grid_z(g, x[:, 0], x[:, 1]) + self._ground_margin
        for lo, hi, tris in self._solids:
            near = np.flatnonzero(~out & np.all((x >= lo) & (x <= hi), axis=1))
            if len(near):
                out[near] = winding_numbers(tris, x[near]) > 0.5
        return out

    def segments_free(self, P, Q, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """(free, in_bounds): bool (N,) each, as ``Scene.segment_free`` row by row."""
        P, Q = np.asarray(P, float).reshape(-1, 3), np.asarray(Q, float).reshape(-1, 3)
        n = len(P)
        inside = self.in_bounds(np.concatenate([P, Q]))
        inside = inside[:n] & inside[n:]
        live = inside.nonzero()[0]
        if self._ground is not None or self._solids:
            blocked = self.points_blocked(np.concatenate([P[live], Q[live]]))
            live = live[~(blocked[: len(live)] | blocked[len(live):])]
        self.stats.segments += n
        r = max(float(radius), MIN_RADIUS)
        if len(live) == n:  # the common case: no gathers
            return ~self._sweep(P, Q, r), inside
        free = np.zeros(n, bool)
        if len(live):
            free[live] = ~self._sweep(P[live], Q[live], r)
        return free, inside

    def _sweep(self, P: np.ndarray, Q: np.ndarray, r: float) -> np.ndarray:
        """Hit flags of live segments (ends in bounds and not blocked)."""
        reach = r + self.tol
        i, j = self._broad.pairs(np.minimum(P, Q), np.maximum(P, Q), reach)
        self.stats.pairs += len(i)
        hit = np.zeros(len(P), bool)
        doubt: list[tuple[np.ndarray, np.ndarray]] = []
        kind = self._kind[j]
        D = Q - P
        near = _NONE
        poly = kind == _POLY
        if np.count_nonzero(poly):
            near = self._polytopes_first(np.stack([P, Q]), r, i[poly], j[poly] - self._first[_POLY], hit, doubt)
        rod = (kind == _ROD).nonzero()[0]
        rod = rod[~hit[i[rod]]]
        if len(rod) > PROBE_PAIRS:
            rod = self._probe(P, D, r, i, j, rod, hit, doubt)
        self._features(P, D, r, (i[rod], j[rod]), near, hit, doubt)
        mesh = kind == _MESH
        if np.count_nonzero(mesh):
            self._meshes(P, Q, r, i[mesh], j[mesh] - self._first[_MESH], hit, doubt)
        if doubt:
            self._resolve(P, Q, r, hit, doubt)
        return hit

    def _probe(self, P, D, r, i, j, rod, hit, doubt) -> np.ndarray:
        """Probe rounds, one rod per segment each (spread over its run of pairs): near a
        tower most segments that hit a rod hit many (the inflated capsules are fat), so
        a few cheap rounds settle them before all their pairs are measured. Returns the
        rod pairs still to measure."""
        for frac in _PROBE_AT:
            seg = i[rod]
            first = np.flatnonzero(np.r_[True, seg[1:] != seg[:-1]])
            if len(first) * 4 > len(rod):  # few pairs per segment: no round is worth it
                break
            probe = first + ((np.r_[first[1:], len(seg)] - first) * frac).astype(int)
            self._features(P, D, r, (seg[probe], j[rod[probe]]), _NONE, hit, doubt)
            keep = np.ones(len(rod), bool)
            keep[probe] = False
            rod = rod[keep]
            rod = rod[~hit[i[rod]]]
        return rod

    def _polytopes_first(self, ends, r, i, k, hit, doubt):
        """Plane tests: a segment meeting the polytope hits it, one missing it grown by
        ``r + tol`` along every face normal is clear; the rest, (i, k, face distance),
        are left for the edges."""
        h = self._poly.heights(k, ends.take(i, axis=1))
        meets, near = clip_meets(h, r + self.tol)
        if r > self.tol:
            hit[i[meets]] = True
        elif np.count_nonzero(meets):  # a point-thin sweep touching the surface: FCL decides
            doubt.append((i[meets], self._part[k[meets] + self._first[_POLY]]))
        rest = (~meets & near).nonzero()[0]
        return i[rest], k[rest], self._poly.over_face(k[rest], h.take(rest, axis=1))

    def _features(self, P, D, r, rods, polys, hit, doubt) -> None:
        """Segment-segment distances to the rods and to the edges of the polytopes left."""
        ri, rj = rods
        pi, pk, face = polys
        if not len(pi):  # rods only: one feature per pair
            if not len(ri):
                return
            rows = seg = ri
            feat = rj
        else:
            count = np.concatenate([np.ones(len(ri), int), self._edge_count[pk]])
            offset = np.cumsum(count) - count
            feat = np.repeat(np.concatenate([rj, self._edge_start[pk]]) - offset, count)
            feat += np.arange(len(feat))
            rows = np.concatenate([ri, pi])
            seg = np.repeat(rows, count)
        f = self._feat
        # coordinates first: the gathers and closest_sq's einsum run on contiguous rows
        mine = np.concatenate([D, P], axis=1).T.take(seg, axis=1)
        theirs = f.step_start.take(feat, axis=1)
        u = np.empty((3, 3, len(seg)))
        u[0], u[1] = mine[:3], theirs[:3]
        np.subtract(mine[3:], theirs[3:], out=u[2])
        gap = np.sqrt(closest_sq(u)) - f.radius.take(feat)
        if len(pi):
            gap = np.minimum.reduceat(gap, offset)
            gap[len(ri):] = np.minimum(gap[len(ri):], face)
        gap -= r
        hit[rows[gap < -self.tol]] = True
        unsure = (np.abs(gap) <= self.tol).nonzero()[0]
        if len(unsure):
            owner = np.concatenate([rj, pk + self._first[_POLY]])
            doubt.append((rows[unsure], self._part[owner[unsure]]))

    def _meshes(self, P, Q, r, i, m, hit, doubt) -> None:
        """Meshes: the ground's planes or a height bound decide most pairs, FCL the others."""
        for k in np.unique(m) if len(self._mesh_bound) > 1 else (0,):
            rows = i[m == k] if len(self._mesh_bound) > 1 else i
            sure, clear = self._mesh_bound[k].classify(P.take(rows, axis=0), Q.take(rows, axis=0), r + self.tol,
                                                       self.tol)
            hit[rows[sure]] = True
            rows = rows[~(sure | clear)]
            if len(rows):
                doubt.append((rows, np.full(len(rows), self._part[k + self._first[_MESH]])))

    def _resolve(self, P, Q, r, hit, doubt) -> None:
        """FCL on the pairs left undecided, per segment not already hit."""
        seg = np.concatenate([d[0] for d in doubt])
        part = np.concatenate([d[1] for d in doubt])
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

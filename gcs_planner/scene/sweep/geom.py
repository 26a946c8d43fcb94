"""Vectorised closed forms for the batch capsule sweep (numpy only, no FCL).

Used by :mod:`gcs_planner.scene.sweep.sweeper`: segment-segment distance (capsule against
capsule, and against a polytope's edges), the planes of a convex polytope (clipping,
and the distance of a point over one of its faces) and a height bound of a mesh
over a grid (2-D range minimum / maximum). One query per row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_TINY = 1e-200  #: guards the divisions of degenerate (zero-length) segments
_FOOT = 1e-9  #: m, slack of "the foot of a point on a face plane lies in the polytope"
_PARALLEL = 1e-14  #: sin^2 of the angle below which two segments count as parallel


def _unit(x: np.ndarray) -> np.ndarray:
    return np.minimum(np.maximum(x, 0.0), 1.0)


def closest_sq(u: np.ndarray) -> np.ndarray:
    """Squared distance of segments p1 + s d1 and p2 + t d2 (s, t in [0, 1]), row by row;
    ``u`` (3, 3, n) stacks d1, d2 and w = p1 - p2, coordinates before rows (so one
    einsum gives every product, fast).

    Ericson's clamped scheme (Real-Time Collision Detection, 5.1.9): the line-line s
    clamped, the best t for it clamped, then the best s for that t (one more descent
    step, never worse, so always taken). Parallel pairs and point-like first segments
    start from the projection of p2 on the first segment instead of the line-line s;
    a point-like second segment gets t = 0 from b = f = 0.
    """
    g = np.einsum("aci,bci->abi", u, u)
    a, b, c, e, f = g[0, 0], g[0, 1], g[0, 2], g[1, 1], g[1, 2]
    a_safe, e_safe = np.maximum(a, _TINY), np.maximum(e, _TINY)
    denom = a * e - b * b
    line = (b * f - c * e) / np.maximum(denom, _TINY)
    s = _unit(np.where(denom > _PARALLEL * a * e, line, -c / a_safe))
    t = _unit((b * s + f) / e_safe)
    s = _unit((b * t - c) / a_safe)
    diff = u[2] + u[0] * s - u[1] * t  # the closest pair's difference (no cancellation)
    return np.einsum("ci,ci->i", diff, diff)


def segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Distance between segments p1-q1 and p2-q2 row by row (arrays (n, 3))."""
    p1, q1, p2, q2 = np.broadcast_arrays(*(np.atleast_2d(np.asarray(x, float)) for x in (p1, q1, p2, q2)))
    return np.sqrt(closest_sq(np.stack([(q1 - p1).T, (q2 - p2).T, (p1 - p2).T])))


def convex_features(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(planes (F, 4): n . x + d <= 0 inside, one per face; edges (E, 2, 3)) of the hull.

    Edges are those between two faces of different planes (not the diagonals of a
    triangulated face). Raises ``ValueError`` when the points span no volume.
    """
    from scipy.spatial import ConvexHull, QhullError

    v = np.asarray(vertices, float)
    try:
        hull = ConvexHull(v)
    except (QhullError, ValueError) as exc:
        raise ValueError(f"no convex hull: {exc}") from exc
    planes, face = np.unique(np.round(hull.equations, 12), axis=0, return_inverse=True)
    # the exact equation of each distinct plane (rounding only groups them)
    first = np.zeros(len(planes), int)
    first[face[::-1]] = np.arange(len(face))[::-1]
    tri = hull.simplices
    keys = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    owner = np.tile(face.ravel(), 3)
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    lo, hi = np.full(len(uniq), len(planes)), np.full(len(uniq), -1)
    np.minimum.at(lo, inv.ravel(), owner)
    np.maximum.at(hi, inv.ravel(), owner)
    return hull.equations[first], v[uniq[lo != hi]]


@dataclass(frozen=True)
class Polytopes:
    """Planes of convex polytopes, padded to a common count by repeating the last."""

    normals: np.ndarray  #: (K, F, 3) outward unit normals
    offsets: np.ndarray  #: (K, F); inside: normals . x + offsets <= 0
    gram: np.ndarray  #: (K, F, F) normals[j] . normals[k]

    @classmethod
    def stack(cls, planes: list[np.ndarray]) -> Polytopes:
        """From a list of (F_i, 4) plane arrays."""
        size = max(len(p) for p in planes)
        pad = np.stack([np.concatenate([p, np.repeat(p[-1:], size - len(p), axis=0)]) for p in planes])
        n = pad[..., :3]
        return cls(n, pad[..., 3], np.einsum("kfi,kgi->kfg", n, n))

    def heights(self, k: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Signed plane distances (2, n, F) of segment ends (2, n, 3) to polytopes k (n,)."""
        return np.einsum("nfi,sni->snf", self.normals.take(k, axis=0), ends) + self.offsets.take(k, axis=0)

    def over_face(self, k: np.ndarray, h: np.ndarray) -> np.ndarray:
        """Distance (n,) from the nearer segment end, heights h (2, n, F), to polytope k
        through a face: min of h_f over faces whose plane the end is above and whose
        foot x - h_f n_f lies in the polytope (inf if none). That is a distance to a
        point of the polytope, and the exact distance when the nearest point is inside
        a face."""
        foot = h[..., :, None] - h[..., None, :] * self.gram.take(k, axis=0)  # [s, n, j, f]: h_j at the foot on f
        # _FOOT: the foot's own plane gives h_f (1 - |n_f|^2), a rounding error; a foot
        # that far outside moves the distance by as little
        ok = np.logical_and.reduce(foot <= _FOOT, axis=2) & (h >= 0.0)
        return np.minimum.reduce(np.minimum.reduce(np.where(ok, h, np.inf), axis=2), axis=0)


def clip_meets(h: np.ndarray, grow: float) -> tuple[np.ndarray, np.ndarray]:
    """(meets the polytope, meets it with its planes moved out by ``grow``) per segment,
    from the plane heights h (2, n, F) of its ends (Cyrus-Beck clipping).

    On plane f the segment's height is hp + t (hq - hp): with e = hp - hq, planes of
    e >= 0 bound t from below by (hp - g) / e, the others from above. A plane parallel
    to the segment (e = +0) gives +inf (beyond it: no t) or -inf (behind it: no
    bound), and nan exactly on it, which fmax / fmin skip.
    """
    hp, hq = h
    e = hp - hq
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / e
        ratio = np.empty((2,) + e.shape)
        np.multiply(hp, inv, out=ratio[0])
        np.multiply(hp - grow, inv, out=ratio[1])
    lower = e >= 0.0
    t_in = np.fmax.reduce(np.where(lower, ratio, 0.0), axis=2)
    t_out = np.fmin.reduce(np.where(lower, 1.0, ratio), axis=2)
    meets = t_in <= t_out
    return meets[0], meets[1]


class HeightBound:
    """Lowest and highest z of a triangle set over a grid of xy cells, with O(1) range
    queries (2-D sparse tables): proves a capsule clear of a surface when it passes
    wholly above (or below) every triangle under its xy box."""

    def __init__(self, triangles: np.ndarray, max_cells: int = 128) -> None:
        t = np.asarray(triangles, float)
        lo, hi = t.reshape(-1, 3).min(axis=0), t.reshape(-1, 3).max(axis=0)
        side = int(np.clip(np.ceil(np.sqrt(len(t) / 2.0)), 1, max_cells))
        self.origin = lo[:2]
        self.size = np.maximum((hi[:2] - lo[:2]) / side, 1e-9)
        self.shape = (side, side)
        i0, j0 = self._cell(t[:, :, :2].min(axis=1))
        i1, j1 = self._cell(t[:, :, :2].max(axis=1))
        top = np.full(self.shape, -np.inf)
        bottom = np.full(self.shape, np.inf)
        zmax, zmin = t[:, :, 2].max(axis=1), t[:, :, 2].min(axis=1)
        for di in range(int((i1 - i0).max()) + 1):
            for dj in range(int((j1 - j0).max()) + 1):
                ok = (i0 + di <= i1) & (j0 + dj <= j1)
                np.maximum.at(top, (j0[ok] + dj, i0[ok] + di), zmax[ok])
                np.minimum.at(bottom, (j0[ok] + dj, i0[ok] + di), zmin[ok])
        self._top = _sparse_table(top, np.maximum, -np.inf)
        self._bottom = _sparse_table(bottom, np.minimum, np.inf)

    def _cell(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = np.floor((xy - self.origin) / self.size).astype(int)
        return np.clip(c[:, 0], 0, self.shape[1] - 1), np.clip(c[:, 1], 0, self.shape[0] - 1)

    def classify(self, p: np.ndarray, q: np.ndarray, grow: float, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """(sure hit: never, sure miss: :meth:`clear`) per capsule."""
        return np.zeros(len(p), bool), self.clear(p, q, grow)

    def clear(self, p: np.ndarray, q: np.ndarray, grow: float) -> np.ndarray:
        """True per row where the capsule p-q of radius ``grow`` misses every triangle
        by the z bound (a conservative test: False says nothing)."""
        lo, hi = np.minimum(p, q) - grow, np.maximum(p, q) + grow
        i0, j0 = self._cell(lo[:, :2])
        i1, j1 = self._cell(hi[:, :2])
        top = _range_query(self._top, np.maximum, i0, i1, j0, j1)
        bottom = _range_query(self._bottom, np.minimum, i0, i1, j0, j1)
        return (lo[:, 2] > top) | (hi[:, 2] < bottom)


def _sparse_table(grid: np.ndarray, op, fill: float) -> np.ndarray:
    """(Lx, Ly, ny, nx): entry [kx, ky, j, i] = op over cells [j, j + 2^ky) x [i, i + 2^kx)."""
    ny, nx = grid.shape
    lx, ly = int(np.log2(nx)) + 1, int(np.log2(ny)) + 1
    table = np.full((lx, ly, ny, nx), fill)
    table[0, 0] = grid
    for ky in range(1, ly):
        h = 1 << (ky - 1)
        table[0, ky, : ny - h] = op(table[0, ky - 1, : ny - h], table[0, ky - 1, h:])
    for kx in range(1, lx):
        w = 1 << (kx - 1)
        table[kx, :, :, : nx - w] = op(table[kx - 1, :, :, : nx - w], table[kx - 1, :, :, w:])
    return table


def _range_query(table: np.ndarray, op, i0, i1, j0, j1) -> np.ndarray:
    """op over cells [j0, j1] x [i0, i1] (inclusive), row by row."""
    kx = np.frexp(i1 - i0 + 1)[1] - 1  # floor(log2 n), exact for integers
    ky = np.frexp(j1 - j0 + 1)[1] - 1
    i2, j2 = i1 - (1 << kx) + 1, j1 - (1 << ky) + 1
    return op(op(table[kx, ky, j0, i0], table[kx, ky, j0, i2]), op(table[kx, ky, j2, i0], table[kx, ky, j2, i2]))


class BroadPhase:
    """Segment AABBs against obstacle AABBs, all pairs at once (N x M booleans).

    Large batches compare in float32 (half the memory traffic) with every bound rounded
    outwards, so no overlapping pair is lost (extra pairs only cost narrow-phase time),
    and find the pairs word by word (8 booleans per uint64). Scenes of many obstacles
    (a line site: tens of thousands of wire capsules and members) keep them in chunks
    of ``CHUNK`` neighbours (Morton order of their centres); only the chunks that
    overlap the whole batch's box take part.
    """

    DENSE32 = 8192  #: N x M from which the float32 path is used
    CHUNK = 32  #: obstacles per chunk (a multiple of 8)
    CHUNKED = 512  #: obstacle count from which chunks are used

    def __init__(self, box_lo: np.ndarray, box_hi: np.ndarray) -> None:
        lo, hi = np.asarray(box_lo, float).reshape(-1, 3), np.asarray(box_hi, float).reshape(-1, 3)
        self.count = m = len(lo)
        self._order = _morton_order((lo + hi) / 2) if m >= self.CHUNKED else np.arange(m)
        pad = (-m) % (self.CHUNK if m >= self.CHUNKED else 8)  # boxes that overlap nothing: whole words
        self._lo = np.concatenate([lo[self._order], np.full((pad, 3), np.inf)])
        self._hi = np.concatenate([hi[self._order], np.full((pad, 3), -np.inf)])
        self._order = np.concatenate([self._order, np.full(pad, -1)])
        if m >= self.CHUNKED:
            self._chunk_lo = self._lo.reshape(-1, self.CHUNK, 3).min(axis=1)
            self._chunk_hi = self._hi.reshape(-1, self.CHUNK, 3).max(axis=1)
        self._cache: tuple = (None,)

    def _boxes(self, reach: float):
        """(lo, hi) transposed (3, M) in float64 and float32, grown by ``reach``."""
        if self._cache[0] != reach:
            lo, hi = (self._lo - reach).T.copy(), (self._hi + reach).T.copy()
            self._cache = (reach, lo, hi, _down32(lo), _up32(hi))
        return self._cache[1:]

    def pairs(self, lo: np.ndarray, hi: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """(segment rows, obstacle rows) of overlapping boxes, sorted by segment; the
        segment boxes ``lo``, ``hi`` (N, 3) are grown by ``reach`` here."""
        if not self.count or not len(lo):
            return np.zeros(0, int), np.zeros(0, int)
        boxes = self._boxes(reach)
        order = self._order
        if self.count >= self.CHUNKED:
            keep = self._chunks(lo.min(axis=0), hi.max(axis=0), reach)
            boxes = tuple(b.take(keep, axis=1) for b in boxes)
            order = order.take(keep)
        i, j = self._dense_pairs(lo, hi, *boxes)
        return i, order.take(j)

    def _chunks(self, lo: np.ndarray, hi: np.ndarray, reach: float) -> np.ndarray:
        """Sorted positions of the obstacles in chunks that overlap the box lo..hi."""
        ok = np.logical_and.reduce((self._chunk_lo - reach <= hi) & (self._chunk_hi + reach >= lo), axis=1)
        first = ok.nonzero()[0] * self.CHUNK
        return (first[:, None] + np.arange(self.CHUNK)).ravel()

    def _dense_pairs(self, lo, hi, lo64, hi64, lo32, hi32):
        if len(lo) * len(lo64[0]) >= self.DENSE32:
            ok = _dense(_down32(lo.T), _up32(hi.T), lo32, hi32)
            words = ok.view(np.uint64).ravel().nonzero()[0]
            r, c = ok.reshape(-1, 8).take(words, axis=0).nonzero()
            flat = words[r] * 8 + c
            return flat // ok.shape[1], flat % ok.shape[1]
        return _dense(lo.T, hi.T, lo64, hi64).nonzero()


def _morton_order(x: np.ndarray) -> np.ndarray:
    """Indices sorting points (M, 3) along a Z-order curve (10 bits per axis)."""
    span = np.maximum(np.ptp(x, axis=0), 1e-9)
    cell = np.minimum(((x - x.min(axis=0)) / span * 1023).astype(np.int64), 1023)
    code = np.zeros(len(x), np.int64)
    for bit in range(10):
        for ax in range(3):
            code |= ((cell[:, ax] >> bit) & 1) << (3 * bit + ax)
    return np.argsort(code, kind="stable")


def _down32(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x.astype(np.float32), np.float32(-np.inf))


def _up32(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x.astype(np.float32), np.float32(np.inf))


def _dense(lo, hi, box_lo, box_hi) -> np.ndarray:
    """(N, M) overlap flags of boxes given transposed: (3, N) and (3, M)."""
    ok = lo[0][:, None] <= box_hi[0]
    ok &= hi[0][:, None] >= box_lo[0]
    for ax in (1, 2):
        ok &= lo[ax][:, None] <= box_hi[ax]
        ok &= hi[ax][:, None] >= box_lo[ax]
    return ok

"""Vectorised closed-form distances for the batch capsule sweep (numpy only, no FCL).

Used by :mod:`gcs_planner.scene_batch`: segment-segment distance (capsule against
capsule), segment-to-convex-polytope distance (capsule against an inflated box or a
convex tower hull) and a 2-D range maximum over a grid (height bound of a mesh).
Every function works on rows: one query per row, broadcasting over trailing
feature axes where stated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_DEGENERATE = 1e-20  #: m^2, squared length below which a segment is a point
_PARALLEL = 1e-14  #: sin^2 of the angle below which two segments count as parallel


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", u, v)


def segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Distance between segments p1-q1 and p2-q2, row by row (shapes broadcast, (..., 3)).

    Ericson's clamped closest-point scheme (Real-Time Collision Detection, 5.1.9):
    the line-line parameter clamped to the first segment, the optimal second
    parameter for it, clamped, and the first recomputed when that clamp bit.
    Degenerate segments are points; near-parallel ones take s = 0, which errs by at
    most |d1|^2 sin^2 in the squared distance (the function is flat along them).
    """
    d1, d2, w = q1 - p1, q2 - p2, p1 - p2
    a, e, b = _dot(d1, d1), _dot(d2, d2), _dot(d1, d2)
    c, f = _dot(d1, w), _dot(d2, w)
    seg1, seg2 = a > _DEGENERATE, e > _DEGENERATE
    a_safe, e_safe = np.where(seg1, a, 1.0), np.where(seg2, e, 1.0)
    denom = a * e - b * b
    skew = denom > _PARALLEL * a * e
    s = np.where(skew, np.clip((b * f - c * e) / np.where(skew, denom, 1.0), 0.0, 1.0), 0.0)
    # a point as second segment: force the "t < 0" branch (t = 0, s = its projection)
    t = np.where(seg2, (b * s + f) / e_safe, -1.0)
    s = np.where(t < 0.0, np.clip(-c / a_safe, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a_safe, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    s = np.where(seg1, s, 0.0)
    t = np.where(seg1 | ~seg2, t, np.clip(f / e_safe, 0.0, 1.0))
    diff = w + d1 * s[..., None] - d2 * t[..., None]
    return np.sqrt(_dot(diff, diff))


@dataclass(frozen=True)
class Polytopes:
    """Convex polytopes padded to common sizes (padding repeats a real feature).

    Planes: inside is ``normals . x + offsets <= 0``. Triangles of the boundary with
    their outward unit normals and inward edge normals (for "does a point project
    inside this face"). Edges: every triangle edge once.
    """

    normals: np.ndarray  #: (K, F, 3)
    offsets: np.ndarray  #: (K, F)
    tri_a: np.ndarray  #: (K, T, 3) first vertex
    tri_n: np.ndarray  #: (K, T, 3) outward unit normal
    tri_v: np.ndarray  #: (K, T, 3, 3) the three vertices
    tri_m: np.ndarray  #: (K, T, 3, 3) inward normals of the three edges, in the face plane
    edge_a: np.ndarray  #: (K, E, 3)
    edge_b: np.ndarray  #: (K, E, 3)

    @property
    def count(self) -> int:
        """Number of polytopes."""
        return len(self.offsets)


def _pad(rows: list[np.ndarray]) -> np.ndarray:
    size = max(len(r) for r in rows)
    return np.stack([np.concatenate([r, np.repeat(r[-1:], size - len(r), axis=0)]) for r in rows])


def convex_features(vertices: np.ndarray):
    """(planes (F, 4), triangles (T, 3, 3) outward-wound, edges (E, 2, 3)) of the hull.

    Raises ``ValueError`` when the points span no volume (Qhull cannot build a hull).
    """
    from scipy.spatial import ConvexHull, QhullError

    v = np.asarray(vertices, float)
    try:
        hull = ConvexHull(v)
    except (QhullError, ValueError) as exc:
        raise ValueError(f"no convex hull: {exc}") from exc
    eq = hull.equations
    tris = v[hull.simplices].copy()
    wrong = _dot(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), eq[:, :3]) < 0
    tris[wrong] = tris[wrong][:, [0, 2, 1]]
    keys = np.sort(np.concatenate([hull.simplices[:, [0, 1]], hull.simplices[:, [1, 2]],
                                   hull.simplices[:, [2, 0]]]), axis=1)
    pairs = np.unique(keys, axis=0)
    # coplanar facets share a plane: keep each plane once (rounded key)
    _, first = np.unique(np.round(eq, 12), axis=0, return_index=True)
    return eq[np.sort(first)], tris, v[pairs]


def make_polytopes(features: list) -> Polytopes:
    """Stack :func:`convex_features` results into one padded :class:`Polytopes`."""
    planes = _pad([f[0] for f in features])
    tris = _pad([f[1] for f in features])
    edges = _pad([f[2] for f in features])
    n = np.cross(tris[:, :, 1] - tris[:, :, 0], tris[:, :, 2] - tris[:, :, 0])
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    ev = np.roll(tris, -1, axis=2) - tris  # edge k runs from vertex k to k + 1
    m = np.cross(n[:, :, None, :], ev)
    return Polytopes(planes[..., :3], planes[..., 3], tris[:, :, 0], n, tris, m, edges[:, :, 0], edges[:, :, 1])


def _clip_hits(poly: Polytopes, j: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """True where segment p-q meets polytope j (Cyrus-Beck clipping against its planes)."""
    n, off = poly.normals[j], poly.offsets[j]
    num = _dot(n, p[:, None, :]) + off  # <= 0: p inside that plane
    den = _dot(n, (q - p)[:, None, :])
    entering, leaving = den < 0, den > 0
    with np.errstate(over="ignore"):  # a plane nearly parallel to the segment: +-inf is right
        ratio = -num / np.where(den != 0, den, 1.0)
    t_in = np.max(np.where(entering, ratio, 0.0), axis=1, initial=0.0)
    t_out = np.min(np.where(leaving, ratio, 1.0), axis=1, initial=1.0)
    outside_parallel = np.any((den == 0) & (num > 0), axis=1)
    return (t_in <= t_out) & ~outside_parallel


def _face_distance(poly: Polytopes, j: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Distance from points x to the faces of polytope j they project into (inf if none)."""
    rel = x[:, None, :] - poly.tri_a[j]
    height = _dot(rel, poly.tri_n[j])
    inside = np.all(_dot(x[:, None, None, :] - poly.tri_v[j], poly.tri_m[j]) >= 0.0, axis=2)
    return np.min(np.where(inside & (height >= 0.0), height, np.inf), axis=1)


def polytope_distance(poly: Polytopes, j: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Distance from segment p-q (rows) to convex polytope j (rows), 0 when they meet.

    Outside the solid the nearest pair involves an edge of the boundary triangles or
    a segment end over a face (a segment parallel to a face reaches its minimum at an
    end or over an edge too), so the minimum over those is exact.
    """
    edges = segment_distance(p[:, None, :], q[:, None, :], poly.edge_a[j], poly.edge_b[j]).min(axis=1)
    faces = np.minimum(_face_distance(poly, j, p), _face_distance(poly, j, q))
    dist = np.minimum(edges, faces)
    return np.where(_clip_hits(poly, j, p, q), 0.0, dist)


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

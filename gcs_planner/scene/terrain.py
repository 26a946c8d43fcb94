"""Ground surface through a few known ground heights (towers' bases and home).

With ``edges`` (the spans of the lines, and home to its nearest tower) the ground at a
point is the height interpolated along the nearest edge: a corridor model. Known
heights lie along a line, so a Delaunay triangulation of them is made of long thin
triangles whose heights, a few metres beside the line, come from towers kilometres
away (it put conductors of a 100-tower line "below ground"). Without edges: inside the convex hull of the known points the ground is the linear interpolant over
their Delaunay triangulation; outside it is extended flat: the height of the nearest
point of the hull's boundary. With fewer than three points, or all on one line, the
ground is interpolated along that line and extended flat across and beyond it.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import LinearNDInterpolator
from scipy.spatial import Delaunay, QhullError


def _nearest_on_edges(q: np.ndarray, a: np.ndarray, b: np.ndarray, za: np.ndarray, zb: np.ndarray):
    """Height at the nearest point of any edge a->b to each query point (vectorised)."""
    d = b - a  # (E, 2)
    t = np.einsum("qed,ed->qe", q[:, None, :] - a[None], d) / np.maximum(np.einsum("ed,ed->e", d, d), 1e-12)
    t = np.clip(t, 0.0, 1.0)
    foot = a[None] + t[..., None] * d[None]
    k = np.argmin(np.linalg.norm(q[:, None, :] - foot, axis=2), axis=1)
    tk = t[np.arange(len(q)), k]
    return za[k] + tk * (zb[k] - za[k])


class Terrain:
    """Ground height z(x, y) in the local frame (m)."""

    def __init__(self, xy, z, edges=None) -> None:
        self.xy = np.atleast_2d(np.asarray(xy, float))
        self.z = np.asarray(z, float).ravel()
        if len(self.xy) != len(self.z) or len(self.z) == 0:
            raise ValueError("terrain needs one height per (x, y) point, at least one")
        self._interp = None
        self._edges = None
        if edges is not None and len(edges):
            self._edges = np.asarray(edges, dtype=int).reshape(-1, 2)
        elif len(self.z) >= 3:
            try:
                tri = Delaunay(self.xy)
            except QhullError:
                tri = None
            if tri is not None:
                self._interp = LinearNDInterpolator(tri, self.z)
                self._edges = tri.convex_hull  # (E, 2) indices of boundary edges
        if self._edges is None:
            self._edges = self._line_edges()

    def _line_edges(self) -> np.ndarray:
        """Edges of the polyline through the points sorted along their main direction."""
        if len(self.z) == 1:
            return np.array([[0, 0]])
        centred = self.xy - self.xy.mean(axis=0)
        axis = np.linalg.svd(centred, full_matrices=False)[2][0]
        order = np.argsort(centred @ axis)
        return np.column_stack([order[:-1], order[1:]])

    def ground_z(self, x, y) -> np.ndarray | float:
        """Ground height at (x, y); scalars in, float out; arrays in, array out."""
        scalar = np.ndim(x) == 0 and np.ndim(y) == 0
        q = np.column_stack([np.ravel(x), np.ravel(y)]).astype(float)
        z = np.full(len(q), np.nan)
        if self._interp is not None:
            z = np.asarray(self._interp(q), float).ravel()
        out = np.isnan(z)
        if out.any():
            e = self._edges
            z[out] = _nearest_on_edges(q[out], self.xy[e[:, 0]], self.xy[e[:, 1]], self.z[e[:, 0]], self.z[e[:, 1]])
        return float(z[0]) if scalar else z.reshape(np.shape(x))

    def grid(self, lo, hi, spacing: float = 10.0) -> GroundGrid:
        """The ground sampled on a regular grid over the rectangle lo..hi (x, y)."""
        return sample_grid(self.ground_z, lo, hi, spacing)


def sample_grid(ground_z, lo, hi, spacing: float) -> GroundGrid:
    """``ground_z`` (arrays x, y -> z) sampled at about ``spacing`` over lo..hi (x, y)."""
    nx = max(2, int(np.ceil((hi[0] - lo[0]) / spacing)) + 1)
    ny = max(2, int(np.ceil((hi[1] - lo[1]) / spacing)) + 1)
    xs, ys = np.linspace(lo[0], hi[0], nx), np.linspace(lo[1], hi[1], ny)
    gx, gy = np.meshgrid(xs, ys, indexing="xy")
    return GroundGrid(float(lo[0]), float(lo[1]), float(xs[1] - xs[0]), float(ys[1] - ys[0]),
                      ground_z(gx, gy))


class GroundGrid:
    """A ground height grid and the triangle surface through it (two per cell, split
    along the (i, j) -> (i+1, j+1) diagonal). :meth:`z_at` is that surface exactly, so
    it agrees with the FCL ground mesh built from :meth:`mesh`."""

    def __init__(self, x0: float, y0: float, dx: float, dy: float, z: np.ndarray) -> None:
        self.x0, self.y0, self.dx, self.dy = x0, y0, dx, dy
        self.z = np.asarray(z, float)  # (ny, nx)
        self.ny, self.nx = self.z.shape
        self._rows = self.z.tolist()  # plain lists: fast scalar lookups

    def z_at(self, x: float, y: float) -> float:
        """Height of the triangle surface at (x, y), clamped to the grid's edges."""
        fx = min(max((x - self.x0) / self.dx, 0.0), self.nx - 1.0)
        fy = min(max((y - self.y0) / self.dy, 0.0), self.ny - 1.0)
        i, j = min(int(fx), self.nx - 2), min(int(fy), self.ny - 2)
        tx, ty = fx - i, fy - j
        r0, r1 = self._rows[j], self._rows[j + 1]
        z00, z11 = r0[i], r1[i + 1]
        if tx >= ty:
            return z00 + tx * (r0[i + 1] - z00) + ty * (z11 - r0[i + 1])
        return z00 + ty * (r1[i] - z00) + tx * (z11 - r1[i])

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """(vertices (V, 3), faces (F, 3)) of the surface."""
        xs = self.x0 + self.dx * np.arange(self.nx)
        ys = self.y0 + self.dy * np.arange(self.ny)
        gx, gy = np.meshgrid(xs, ys, indexing="xy")
        v = np.column_stack([gx.ravel(), gy.ravel(), self.z.ravel()])
        nx = self.nx
        i, j = np.meshgrid(np.arange(nx - 1), np.arange(self.ny - 1), indexing="xy")
        a = (j * nx + i).ravel()
        faces = np.vstack([np.column_stack([a, a + 1, a + nx + 1]), np.column_stack([a, a + nx + 1, a + nx])])
        return v, faces

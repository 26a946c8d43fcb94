"""The ground of a site for the batch sweep: a height grid's surface as numpy tests.

:func:`grid_z` is :meth:`gcs_planner.scene.terrain.GroundGrid.z_at` for arrays, with the same
float operations in the same order, so the endpoint test "under the inflated ground"
gives bit for bit the answers of ``Scene.segment_free``. :class:`GroundPlanes` decides
most capsules against the ground mesh (the grid's two triangles per cell, raised by the
ground margin) without FCL: a capsule whose end lies less than its radius above the
surface hits it (the vertical drop from that end, inside the capsule, crosses the
surface), and one that stays above the plane of every triangle under its xy box by
more than its radius misses it.
"""

from __future__ import annotations

import numpy as np


def grid_z(g, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """:meth:`GroundGrid.z_at` at arrays x, y."""
    fx = np.minimum(np.maximum((x - g.x0) / g.dx, 0.0), g.nx - 1.0)
    fy = np.minimum(np.maximum((y - g.y0) / g.dy, 0.0), g.ny - 1.0)
    i = np.minimum(fx.astype(int), g.nx - 2)
    j = np.minimum(fy.astype(int), g.ny - 2)
    tx, ty = fx - i, fy - j
    z = g.z.ravel()
    k = j * g.nx + i
    z00, z10, z01, z11 = z.take(k), z.take(k + 1), z.take(k + g.nx), z.take(k + g.nx + 1)
    upper = z00 + tx * (z10 - z00) + ty * (z11 - z10)
    lower = z00 + ty * (z01 - z00) + tx * (z11 - z01)
    return np.where(tx >= ty, upper, lower)


def is_grid_mesh(part, grid, margin: float) -> bool:
    """True if the Surface ``part`` is exactly ``grid``'s mesh raised by ``margin``."""
    if grid is None or part.cls != "ground" or part.margin != margin:
        return False
    verts, faces = grid.mesh()
    return (np.shape(part.vertices) == verts.shape and np.array_equal(part.vertices, verts)
            and np.array_equal(part.faces, faces))


class GroundPlanes:
    """Per grid cell the planes of its two triangles, raised by the margin (unit upward
    normals), for windows of up to ``WINDOW`` x ``WINDOW`` cells under a capsule."""

    WINDOW = 3

    def __init__(self, grid, margin: float) -> None:
        self.grid, self.margin = grid, float(margin)
        xs = grid.x0 + grid.dx * np.arange(grid.nx)
        ys = grid.y0 + grid.dy * np.arange(grid.ny)
        gx, gy = np.meshgrid(xs, ys, indexing="xy")
        v = np.stack([gx, gy, grid.z + margin], axis=-1)  # (ny, nx, 3)
        a, b, c, d = v[:-1, :-1], v[:-1, 1:], v[1:, 1:], v[1:, :-1]  # (i,j) (i+1,j) (i+1,j+1) (i,j+1)
        planes = np.stack([_plane(a, b, c), _plane(a, c, d)], axis=2)  # (ny-1, nx-1, 2, 4)
        self._planes = planes.reshape(-1, 4)
        self._cols = grid.nx - 1

    def classify(self, P: np.ndarray, Q: np.ndarray, grow: float, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """(sure hit, sure miss) per capsule P-Q of radius ``grow - tol``, ends above
        the inflated ground."""
        g = self.grid
        ends = np.concatenate([P, Q])
        above = ends[:, 2] - grid_z(g, ends[:, 0], ends[:, 1])
        over = self._over_grid(ends)
        n = len(P)
        hit = (np.minimum(above[:n], above[n:]) - self.margin < grow - 2.0 * tol) & over[:n] & over[n:]
        lo, hi = np.minimum(P, Q)[:, :2] - grow, np.maximum(P, Q)[:, :2] + grow
        i0, j0 = self._cell(lo)
        i1, j1 = self._cell(hi)
        small = (i1 - i0 < self.WINDOW) & (j1 - j0 < self.WINDOW)
        step = np.arange(self.WINDOW)
        ii = np.minimum(i0[:, None] + step, i1[:, None])  # clamped: repeats stay in the window
        jj = np.minimum(j0[:, None] + step, j1[:, None])
        cell = (jj[:, :, None] * self._cols + ii[:, None, :]).reshape(len(P), -1)
        pl = self._planes.take(np.stack([2 * cell, 2 * cell + 1], axis=-1).reshape(len(P), -1), axis=0)
        height = np.minimum(np.einsum("nki,ni->nk", pl[..., :3], P), np.einsum("nki,ni->nk", pl[..., :3], Q))
        clear = small & (np.minimum.reduce(height + pl[..., 3], axis=1) > grow)
        return hit & ~clear, clear & ~hit

    def _over_grid(self, x: np.ndarray) -> np.ndarray:
        """True where (x, y) lies over the mesh (z_at clamps outside it)."""
        g = self.grid
        return ((x[:, 0] >= g.x0) & (x[:, 0] <= g.x0 + g.dx * (g.nx - 1))
                & (x[:, 1] >= g.y0) & (x[:, 1] <= g.y0 + g.dy * (g.ny - 1)))

    def _cell(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        g = self.grid
        i = np.floor((xy[:, 0] - g.x0) / g.dx).astype(int)
        j = np.floor((xy[:, 1] - g.y0) / g.dy).astype(int)
        return np.minimum(np.maximum(i, 0), g.nx - 2), np.minimum(np.maximum(j, 0), g.ny - 2)


def _plane(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(..., 4): unit normal with z > 0 and offset of the plane through a, b, c."""
    n = np.cross(b - a, c - a)
    n *= np.sign(n[..., 2:3]) / np.linalg.norm(n, axis=-1, keepdims=True)
    return np.concatenate([n, -np.einsum("...i,...i->...", n, a)[..., None]], axis=-1)

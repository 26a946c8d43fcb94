"""A growable search tree: node array, parent indices, nearest-neighbour queries.

Nearest-neighbour search is a scipy cKDTree over the older nodes plus a linear scan of
the nodes added since the last rebuild; the KD-tree is rebuilt when that tail grows past
half the indexed part, so the amortised cost stays logarithmic. ``kdtree=False`` gives
the plain linear scan of the article's ``Nearest_State``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from gcs_planner.types import Points, Vec3

_MIN_TAIL = 128  #: below this many unindexed nodes a linear scan is cheaper than a rebuild


class Tree:
    """Nodes (N, 3) with parent indices; node 0 is the root (parent -1)."""

    def __init__(self, root: Vec3, kdtree: bool = True, capacity: int = 1024) -> None:
        self._nodes = np.empty((capacity, 3))
        self._parents = np.empty(capacity, dtype=np.int64)
        self._nodes[0] = root
        self._parents[0] = -1
        self.size = 1
        self._use_kd = kdtree
        self._kd: cKDTree | None = None
        self._indexed = 0

    @property
    def nodes(self) -> Points:
        """View of the live nodes, (size, 3)."""
        return self._nodes[: self.size]

    @property
    def parents(self) -> np.ndarray:
        """View of the live parent indices, (size,)."""
        return self._parents[: self.size]

    def add(self, point: Vec3, parent: int) -> int:
        """Append ``point`` as a child of ``parent``; return its index."""
        if self.size == len(self._nodes):
            self._nodes = np.concatenate([self._nodes, np.empty_like(self._nodes)])
            self._parents = np.concatenate([self._parents, np.empty_like(self._parents)])
        self._nodes[self.size] = point
        self._parents[self.size] = parent
        self.size += 1
        return self.size - 1

    def parent_point(self, index: int) -> Vec3 | None:
        """The parent's position, or None for the root."""
        parent = int(self._parents[index])
        return None if parent < 0 else self._nodes[parent]

    def nearest(self, q: Vec3) -> int:
        """Index of the node closest to ``q`` (Euclidean)."""
        if not self._use_kd:
            d = self.nodes - q
            return int(np.argmin(np.einsum("ij,ij->i", d, d)))
        self._maybe_rebuild()
        tail = self._nodes[self._indexed : self.size] - q
        best, best_d2 = -1, np.inf
        if len(tail):
            d2 = np.einsum("ij,ij->i", tail, tail)
            j = int(np.argmin(d2))
            best, best_d2 = self._indexed + j, float(d2[j])
        if self._kd is not None:
            dist, j = self._kd.query(q)
            if dist * dist <= best_d2:
                best = int(j)
        return best

    def k_nearest(self, q: Vec3, k: int) -> np.ndarray:
        """Indices of up to ``k`` nodes closest to ``q``, nearest first."""
        if self._use_kd:
            self._maybe_rebuild()
        start = self._indexed if (self._use_kd and self._kd is not None) else 0
        tail = self._nodes[start : self.size] - q
        idx = np.arange(start, self.size)
        d2 = np.einsum("ij,ij->i", tail, tail)
        if start > 0:
            kd_d, kd_i = self._kd.query(q, k=min(k, start))
            idx = np.concatenate([np.atleast_1d(kd_i), idx])
            d2 = np.concatenate([np.atleast_1d(kd_d) ** 2, d2])
        k = min(k, len(idx))
        part = np.argpartition(d2, k - 1)[:k]
        return idx[part[np.argsort(d2[part])]]

    def k_nearest_many(self, Q: Points, k: int) -> np.ndarray:
        """(B, k') indices of the ``k' = min(k, size)`` nodes nearest each row of ``Q``.

        Rows are sorted nearest first. The indexed part is answered by the KD-tree in one
        vectorised query, the unindexed tail by brute force, and the two are merged.
        """
        Q = np.asarray(Q, float).reshape(-1, 3)
        k = min(k, self.size)
        if self._use_kd:
            self._maybe_rebuild(len(Q))
        start = self._indexed if (self._use_kd and self._kd is not None) else 0
        if start == self.size:  # all indexed: the KD answer is already sorted
            return self._kd.query(Q, k=k)[1].reshape(len(Q), -1)
        tail = self._nodes[start : self.size]
        d2 = np.einsum("bij,bij->bi", Q[:, None, :] - tail[None], Q[:, None, :] - tail[None])
        idx = np.broadcast_to(np.arange(start, self.size), d2.shape)
        if start > 0:
            kd_d, kd_i = self._kd.query(Q, k=min(k, start))
            kd_d, kd_i = kd_d.reshape(len(Q), -1), kd_i.reshape(len(Q), -1)
            d2 = np.concatenate([kd_d**2, d2], axis=1)
            idx = np.concatenate([kd_i, idx], axis=1)
        part = np.argpartition(d2, k - 1, axis=1)[:, :k]
        order = np.argsort(np.take_along_axis(d2, part, 1), axis=1)
        return np.take_along_axis(idx, np.take_along_axis(part, order, 1), 1)

    def add_many(self, points: Points, parents: np.ndarray) -> np.ndarray:
        """Append rows of ``points`` with their ``parents``; return their indices."""
        n = len(points)
        while self.size + n > len(self._nodes):
            self._nodes = np.concatenate([self._nodes, np.empty_like(self._nodes)])
            self._parents = np.concatenate([self._parents, np.empty_like(self._parents)])
        self._nodes[self.size : self.size + n] = points
        self._parents[self.size : self.size + n] = parents
        self.size += n
        return np.arange(self.size - n, self.size)

    def path_to(self, index: int) -> Points:
        """Root-to-``index`` waypoints, (K, 3)."""
        chain = []
        while index >= 0:
            chain.append(index)
            index = int(self._parents[index])
        return self._nodes[chain[::-1]].copy()

    def _maybe_rebuild(self, rows: int = 1) -> None:
        # measured: brute force costs ~0.03 us per (query row, tail node), an unbalanced
        # cKDTree build ~0.1 us per node, so a wide batch query rebuilds much sooner
        tail = self.size - self._indexed
        if tail > max(_MIN_TAIL, self._indexed // 4) or (tail > 16 and rows * tail > 3 * self.size):
            self._kd = cKDTree(self._nodes[: self.size].copy(), balanced_tree=False, compact_nodes=False)
            self._indexed = self.size

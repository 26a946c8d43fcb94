"""The search tree's nearest-neighbour answers equal a brute-force scan."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.planning.tree import Tree


@pytest.mark.parametrize("kdtree", [True, False])
def test_nearest_and_k_nearest_match_brute_force(kdtree: bool) -> None:
    rng = np.random.default_rng(7)
    tree = Tree(np.zeros(3), kdtree=kdtree, capacity=4)
    for step in range(40):  # grow in uneven chunks so the KD-tree is rebuilt several times
        pts = rng.uniform(-10, 10, size=(int(rng.integers(1, 120)), 3))
        tree.add_many(pts, rng.integers(0, tree.size, size=len(pts)))
        q = rng.uniform(-10, 10, size=(5, 3))
        d2 = ((q[:, None, :] - tree.nodes[None]) ** 2).sum(axis=2)
        brute = np.argsort(d2, axis=1, kind="stable")[:, :6]
        many = tree.k_nearest_many(q, 6)
        assert np.allclose(np.take_along_axis(d2, many, 1), np.take_along_axis(d2, brute, 1))
        assert [tree.nearest(x) for x in q] == list(brute[:, 0])
        assert np.allclose(d2[0, tree.k_nearest(q[0], 6)], d2[0, brute[0]])


def test_path_to_follows_parents_from_the_root() -> None:
    tree = Tree(np.zeros(3))
    a = tree.add(np.array([1.0, 0, 0]), 0)
    b = tree.add(np.array([2.0, 0, 0]), a)
    tree.add(np.array([0.0, 5, 0]), 0)
    assert np.array_equal(tree.path_to(b), [[0, 0, 0], [1, 0, 0], [2, 0, 0]])
    assert tree.parent_point(0) is None

"""The corridor ground model: heights follow the spans, not far-away towers."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.scene.terrain import Terrain


def test_corridor_ground_interpolates_along_the_nearest_span():
    # A bent line: the Delaunay surface of these points is thin triangles whose heights
    # beside the first span would come from the last tower.
    xy = np.array([[0.0, 0.0], [400.0, 0.0], [800.0, 30.0], [1200.0, 300.0]])
    z = np.array([10.0, 50.0, 20.0, 90.0])
    ground = Terrain(xy, z, edges=[(0, 1), (1, 2), (2, 3)])
    assert ground.ground_z(200.0, 0.0) == pytest.approx(30.0)
    assert ground.ground_z(200.0, 25.0) == pytest.approx(30.0)  # beside the span: same height
    assert ground.ground_z(200.0, -40.0) == pytest.approx(30.0)
    assert ground.ground_z(1000.0, 165.0) == pytest.approx(55.0)
    assert ground.ground_z(-100.0, 0.0) == pytest.approx(10.0)  # flat beyond the ends
    xs = np.array([200.0, 1000.0])
    np.testing.assert_allclose(ground.ground_z(xs, np.array([0.0, 165.0])), [30.0, 55.0])


def test_without_edges_the_triangulation_is_used():
    xy = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 100.0]])
    ground = Terrain(xy, np.array([0.0, 10.0, 20.0]))
    assert ground.ground_z(50.0, 25.0) == pytest.approx(10.0)

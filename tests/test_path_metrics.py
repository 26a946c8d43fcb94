"""path_metrics and check_path on hand-made paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.analysis.path import path_metrics
from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.routing.check import check_path, densify
from gcs_planner.types import FreeSpace

BOX = BoxWorld([((1.0, 1.0, 0.0), (2.0, 2.0, 3.0))])


def test_metrics_of_a_climb_descend_climb_path() -> None:
    path = np.array([[0, 0, 0], [3, 0, 1], [3, 4, 0], [6, 4, 2]], float)
    m = path_metrics(path)
    assert m.waypoints == 4
    assert m.length_m == pytest.approx(math.sqrt(10) + math.sqrt(17) + math.sqrt(13))
    assert m.vertical_travel_m == pytest.approx(4.0)
    assert m.vertical_reversals == 2
    assert m.min_clearance_m == math.inf


def test_small_height_jitter_is_not_a_reversal() -> None:
    path = np.array([[0, 0, 0], [1, 0, 1.0], [2, 0, 0.96], [3, 0, 2.0]], float)
    assert path_metrics(path).vertical_reversals == 0  # the 4 cm dip is below 5 cm


def test_max_turn_in_degrees() -> None:
    path = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float)
    assert path_metrics(path).max_turn_deg == pytest.approx(90.0)


def test_dense_clearance_finds_the_closest_point_between_vertices() -> None:
    # both vertices are 1.0 m from the box's corner region; the face is 1.0 m away
    path = np.array([[0.0, 0.0, 1.0], [3.0, 0.0, 1.0]], float)
    assert path_metrics(path, BOX).min_clearance_m == pytest.approx(1.0, abs=1e-9)
    diag = np.array([[0.0, 1.5, 1.0], [1.5, 0.0, 1.0]], float)
    # vertices are >= 0.5 m away, the diagonal passes the corner (1, 1) at 0.5 / sqrt(2)
    assert path_metrics(diag, BOX).min_clearance_m == pytest.approx(0.5 / math.sqrt(2), abs=0.03)


def test_densify_spacing_and_vertices() -> None:
    pts = densify(np.array([[0, 0, 0], [1, 0, 0]], float))
    assert len(pts) == 21 and np.allclose(pts[-1], [1, 0, 0])
    assert np.max(np.linalg.norm(np.diff(pts, axis=0), axis=1)) <= 0.05 + 1e-12


def test_check_path_reports_each_rule() -> None:
    limit = math.pi / 4
    assert check_path(np.zeros((0, 3)), FreeSpace(), 0.1, limit) == ["path is empty"]
    sharp = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float)
    assert any("turns 90.00 deg" in v for v in check_path(sharp, FreeSpace(), 0.1, limit))
    through = np.array([[0, 1.5, 1.0], [3, 1.5, 1.0]], float)
    assert any("segment 0 -> 1 is not free" in v for v in check_path(through, BOX, 0.1, limit))
    outside = np.array([[0, 0, 0], [5, 0, 0]], float)
    out = check_path(outside, FreeSpace(), 0.1, limit, (np.zeros(3), np.full(3, 4.0)))
    assert out == ["waypoint 1 [5.0, 0.0, 0.0] is outside the bounds"]
    assert check_path(np.array([[0, 0, 1.0], [0, 3, 1.0]], float), BOX, 0.1, limit) == []

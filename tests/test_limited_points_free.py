"""LimitedChecker.points_free: the same answers as point_free row by row."""

from __future__ import annotations

import numpy as np

from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.routing.altitude_band import LimitedChecker


def test_points_free_matches_point_free_row_by_row() -> None:
    box = BoxWorld([((2.0, 2.0, 0.0), (3.0, 3.0, 5.0))])
    checker = LimitedChecker(box, lambda x, y: 0.1 * np.asarray(x), 2.0, 8.0)  # a sloping ground
    rng = np.random.default_rng(4)
    P = rng.uniform([0, 0, 0], [6, 6, 10], size=(400, 3))
    want = np.array([checker.point_free(p, 0.3) for p in P])
    assert want.any() and not want.all()  # both answers occur: the test can fail
    np.testing.assert_array_equal(checker.points_free(P, 0.3), want)


def test_scene_points_free_matches_point_free() -> None:
    from pathlib import Path

    from gcs_planner.config import load_site
    from gcs_planner.routing.site_scene import site_view

    site = load_site(Path(__file__).resolve().parents[1] / "configs" / "sites" / "single-tower.yaml")
    scene = site_view(site).checker
    scene = getattr(scene, "inner", scene)
    lo, hi = scene.bounds_min, scene.bounds_max
    c = np.array([0.0, 0.0, 20.0])
    P = np.random.default_rng(0).uniform(np.maximum(lo, c - 15), np.minimum(hi, c + 25), size=(1500, 3))
    want = np.array([scene.point_free(p, 0.3) for p in P])
    assert want.any() and not want.all()
    np.testing.assert_array_equal(scene.points_free(P, 0.3), want)
    np.testing.assert_array_equal(scene.points_free(P[:3], 0.3), want[:3])  # the short FCL path


def test_bands_ok_matches_band_ok_row_by_row() -> None:
    box = BoxWorld([((2.0, 2.0, 0.0), (3.0, 3.0, 5.0))])
    checker = LimitedChecker(box, lambda x, y: 0.8 * np.sin(np.asarray(x)) + 0.1 * np.asarray(y), 2.0, 8.0)
    rng = np.random.default_rng(5)
    P = rng.uniform([0, 0, 1], [20, 20, 9], size=(300, 3))
    Q = P + rng.normal(scale=3.0, size=P.shape)
    want = np.array([checker._band_ok(p, q) for p, q in zip(P, Q)])
    assert want.any() and not want.all()
    np.testing.assert_array_equal(checker.bands_ok(P, Q), want)
    np.testing.assert_array_equal(checker.segments_free(P, Q, 0.3),
                                  [checker.segment_free(p, q, 0.3) for p, q in zip(P, Q)])

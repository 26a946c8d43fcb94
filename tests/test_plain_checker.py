"""tools/plain_checker.py (the benchmark's plain check) agrees with the scene on a box world."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def test_plain_checker_agrees_with_the_scene_on_the_narrow_start() -> None:
    sys.path.insert(0, str(REPO / "tools"))
    from plain_checker import PlainChecker

    from gcs_planner.app.scenario import scenario_checker
    from gcs_planner.config import load_scenario
    from gcs_planner.planning.boxworld import BoxWorld

    sc = load_scenario(REPO / "configs" / "scenarios" / "paper-narrow-start.yaml")
    scene = scenario_checker(sc)
    boxes = BoxWorld(sc.boxes)
    plain = PlainChecker.from_scene(scene)
    rng = np.random.default_rng(1)
    P = rng.uniform(scene.bounds_min, scene.bounds_max, size=(600, 3))
    want = np.array([scene.point_free(p, 0.3) for p in P])
    got = np.array([plain.point_free(p, 0.3) for p in P])
    assert want.any() and not want.all()
    # a mesh has no inside: a ball wholly inside a block touches no triangle and passes;
    # every other answer is the scene's (trees grown from outside at 0.1 m never get in)
    inside = np.array([boxes.clearance(p) < -0.3 for p in P])
    assert inside.any()
    np.testing.assert_array_equal(got[~inside], want[~inside])
    assert not want[inside].any()
    # a motion through tower 1's block is blocked, one along the free corridor is not
    assert not plain.segment_free(np.array([5.0, 5.0, 6.0]), np.array([15.0, 5.0, 6.0]), 0.3)
    assert plain.segment_free(np.array([0.5, 0.5, 1.0]), np.array([0.5, 15.0, 1.0]), 0.3)

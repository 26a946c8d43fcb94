"""The article's heading-angle check: theta <= phi / 2, root children unchecked."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.planning.heading import (
    heading_ok,
    headings_ok,
    turn_angle,
    turn_angles,
)

LIMIT = math.radians(90.0) / 2.0  # the article's phi = 90 deg


def _turned(deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """prev -> cur -> new turning by ``deg`` degrees in the xy plane."""
    rad = math.radians(deg)
    prev, cur = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 1.0])
    return prev, cur, cur + np.array([math.cos(rad), math.sin(rad), 0.0])


@pytest.mark.parametrize(("deg", "allowed"), [(0, True), (45, True), (46, False), (180, False)])
def test_heading_limit(deg: float, allowed: bool) -> None:
    prev, cur, new = _turned(deg)
    assert heading_ok(prev, cur, new, LIMIT) is allowed
    assert bool(headings_ok((cur - prev)[None], (new - cur)[None], LIMIT)[0]) is allowed
    assert turn_angle(cur - prev, new - cur) == pytest.approx(math.radians(deg), abs=1e-9)


def test_root_children_are_not_checked() -> None:
    _, cur, new = _turned(180)
    assert heading_ok(None, cur, new, LIMIT)


def test_vertical_turn_counts_like_horizontal() -> None:
    prev, cur = np.zeros(3), np.array([1.0, 0.0, 0.0])
    assert not heading_ok(prev, cur, cur + np.array([0.0, 0.0, 1.0]), LIMIT)  # 90 deg up
    assert heading_ok(prev, cur, cur + np.array([1.0, 0.0, 1.0]), LIMIT)  # 45 deg climb


def test_turn_angles_along_a_path() -> None:
    path = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0]], float)
    assert np.degrees(turn_angles(path)) == pytest.approx([0.0, 90.0, 90.0])


def test_flown_turn_merges_points_closer_than_the_step() -> None:
    from gcs_planner.planning.heading import flight_problems, flown_turn_angles

    # a 76-deg corner cut into vertices 5.6 cm and 0.6 mm apart, each turning < 45 deg,
    # and the last point repeated (the shape of issue 13's narrow-start path)
    d_in, d_out = np.array([1.0, 0.0, 0.0]), np.array([np.cos(np.radians(76)), np.sin(np.radians(76)), 0.0])
    mid = (d_in + d_out) / np.linalg.norm(d_in + d_out)
    c = np.array([3.6, 24.6, 13.0])
    path = np.array([c - 2 * d_in, c, c + 0.056 * mid, c + 0.056 * mid + 0.0006 * d_out,
                     c + 0.056 * mid + 2 * d_out, c + 0.056 * mid + 2 * d_out])
    assert np.degrees(turn_angles(path[:-1])).max() < 45.0  # vertex by vertex: legal
    assert np.degrees(flown_turn_angles(path, 0.3)).max() == pytest.approx(76.0)
    problems = flight_problems(path, 0.3, np.radians(45.0), 0.3)
    assert any("repeats" in p for p in problems)
    assert any("shorter than the step" in p for p in problems)
    assert any("76.00 deg" in p for p in problems)
    assert flown_turn_angles(path[[0, 1, 4]], 0.3) == pytest.approx(np.radians([76.0]), abs=0.02)


def test_a_short_last_approach_inside_the_tolerance_is_allowed() -> None:
    from gcs_planner.planning.heading import flight_problems

    path = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2.1, 0.05, 0]], float)
    assert flight_problems(path, 0.3, np.radians(45.0), 0.3) == []
    assert flight_problems(path, 0.3, np.radians(45.0), 0.05) != []

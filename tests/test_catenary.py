"""Catenary spans against the textbook formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.scene.catenary import (
    catenary_points,
    from_sag,
    lowest_point,
    sag_from_tension,
)


def test_level_span_sag_is_a_cosh_minus_one():
    span, tension, weight = 400.0, 20000.0, 15.0
    a = tension / weight
    pts = catenary_points((0, 0, 30), (span, 0, 30), tension=tension, weight=weight, n=401)
    mid = pts[200]
    assert mid[0] == pytest.approx(span / 2)
    assert 30.0 - mid[2] == pytest.approx(a * (math.cosh(span / (2 * a)) - 1), abs=1e-9)
    assert sag_from_tension(span, tension, weight) == pytest.approx(30.0 - mid[2], abs=1e-9)


def test_small_sag_matches_the_parabola():
    span, tension, weight = 350.0, 30000.0, 13.2
    parabola = weight * span**2 / (8 * tension)
    assert sag_from_tension(span, tension, weight) == pytest.approx(parabola, rel=5e-3)
    assert sag_from_tension(span, tension, weight) > parabola  # the catenary sags a bit more


@pytest.mark.parametrize("kwargs", [{"sag": 9.0}, {"tension": 25000.0, "weight": 15.0}])
def test_inclined_span_endpoints_exact_and_shape_is_a_catenary(kwargs):
    p0, p1 = np.array([10.0, -5.0, 40.0]), np.array([310.0, 195.0, 62.0])
    pts = catenary_points(p0, p1, n=801, **kwargs)
    np.testing.assert_array_equal(pts[0], p0)
    np.testing.assert_array_equal(pts[-1], p1)
    s = np.hypot(pts[:, 0] - p0[0], pts[:, 1] - p0[1])
    ds = s[1] - s[0]
    z1 = np.gradient(pts[:, 2], ds)
    z2 = np.gradient(z1, ds)
    # a catenary solves z'' = sqrt(1 + z'^2) / a with a constant a
    ratio = np.sqrt(1 + z1**2)[5:-5] / z2[5:-5]
    assert np.ptp(ratio) / ratio.mean() < 1e-3
    if "tension" in kwargs:
        assert ratio.mean() == pytest.approx(25000.0 / 15.0, rel=1e-3)


def test_sag_is_measured_from_the_chord_at_mid_span():
    p0, p1 = (0.0, 0.0, 20.0), (0.0, 300.0, 45.0)
    c = from_sag(p0, p1, 7.5)
    assert c.sag() == pytest.approx(7.5, abs=1e-6)
    assert (20.0 + 45.0) / 2 - float(c.z(150.0)) == pytest.approx(7.5, abs=1e-6)


def test_lowest_point_level_and_steep():
    low = lowest_point((0, 0, 30), (400, 0, 30), sag=10.0)
    np.testing.assert_allclose(low, [200.0, 0.0, 20.0], atol=1e-6)
    steep = lowest_point((0, 0, 10), (100, 0, 60), sag=0.5)
    np.testing.assert_allclose(steep, [0.0, 0.0, 10.0])


def test_default_sampling_keeps_steps_short():
    pts = catenary_points((0, 0, 30), (420, 0, 35), sag=10.0, max_step=5.0)
    steps = np.linalg.norm(np.diff(pts[:, :2], axis=0), axis=1)
    assert steps.max() <= 5.0 + 1e-9


def test_exactly_one_of_sag_or_tension():
    with pytest.raises(ValueError, match="exactly one"):
        catenary_points((0, 0, 0), (100, 0, 0))
    with pytest.raises(ValueError, match="exactly one"):
        catenary_points((0, 0, 0), (100, 0, 0), sag=2.0, tension=1000.0)
    with pytest.raises(ValueError, match="sag"):
        catenary_points((0, 0, 0), (100, 0, 0), sag=-1.0)

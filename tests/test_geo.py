"""Geodesy: the local ENU frame round trip and the heading conventions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from gcs_planner.geo import (
    GeoPoint,
    LocalFrame,
    bearing_deg,
    heading_to_yaw,
    heading_vector,
    yaw_to_heading,
)

HOME = GeoPoint(28.2012, 112.9386, 86.0)  # near Changsha, Hunan
coordinate = st.floats(-20_000.0, 20_000.0, allow_nan=False)
height = st.floats(-100.0, 500.0, allow_nan=False)
origins = st.builds(
    GeoPoint,
    st.floats(-80.0, 80.0),
    st.floats(-179.0, 179.0),
    st.floats(-100.0, 4000.0),
)


@settings(max_examples=200, deadline=None)
@given(origins, coordinate, coordinate, height)
def test_enu_round_trip_under_a_millimetre(origin: GeoPoint, e: float, n: float, u: float) -> None:
    frame = LocalFrame(origin)
    geo = frame.to_geodetic(np.array([e, n, u]))
    back = frame.to_enu(geo.lat, geo.lon, geo.alt)
    assert np.linalg.norm(back - [e, n, u]) < 1e-3


def test_vectorised_round_trip_matches_the_scalar_one() -> None:
    frame = LocalFrame(HOME)
    rng = np.random.default_rng(7)
    enu = np.column_stack([rng.uniform(-20e3, 20e3, (50, 2)), rng.uniform(0, 500, 50)])
    geo = frame.points_to_geodetic(enu)
    assert geo.shape == (50, 3)
    for p, g in zip(enu, geo):
        assert np.linalg.norm(frame.to_enu(*g) - p) < 1e-3
        single = frame.to_geodetic(p)
        assert (single.lat, single.lon, single.alt) == pytest.approx(tuple(g), abs=1e-9)


def test_origin_is_zero_and_axes_point_east_north_up() -> None:
    frame = LocalFrame(HOME)
    assert np.allclose(frame.to_enu(HOME.lat, HOME.lon, HOME.alt), 0.0, atol=1e-6)
    north = frame.to_enu(HOME.lat + 0.001, HOME.lon, HOME.alt)
    east = frame.to_enu(HOME.lat, HOME.lon + 0.001, HOME.alt)
    up = frame.to_enu(HOME.lat, HOME.lon, HOME.alt + 10.0)
    # 0.001 deg of latitude is ~110.8 m; of longitude ~110.8 * cos(lat) m.
    assert north[1] == pytest.approx(110.8, abs=0.5) and abs(north[0]) < 1e-6
    assert east[0] == pytest.approx(111.3 * math.cos(math.radians(HOME.lat)), abs=0.5)
    assert abs(east[1]) < 0.01  # the meridian convergence over 100 m is tiny
    assert up == pytest.approx([0.0, 0.0, 10.0], abs=1e-6)


@pytest.mark.parametrize(
    ("heading", "vector"),
    [(0.0, (0, 1, 0)), (90.0, (1, 0, 0)), (180.0, (0, -1, 0)), (270.0, (-1, 0, 0)), (45.0, (0.7071, 0.7071, 0))],
)
def test_heading_vector_north_is_plus_y_east_is_plus_x(heading: float, vector: tuple) -> None:
    assert heading_vector(heading) == pytest.approx(vector, abs=1e-4)
    yaw = heading_to_yaw(heading)
    assert (math.cos(yaw), math.sin(yaw)) == pytest.approx(vector[:2], abs=1e-4)


@settings(max_examples=100, deadline=None)
@given(st.floats(-720.0, 720.0, allow_nan=False))
@example(-1.3291138448674499e-14)  # came back as 360.0 (x % 360.0 rounds up)
@example(-0.0)
def test_yaw_heading_round_trip(heading: float) -> None:
    back = yaw_to_heading(heading_to_yaw(heading))
    assert 0.0 <= back < 360.0
    diff = (back - heading) % 360.0
    assert min(diff, 360.0 - diff) < 1e-9


@pytest.mark.parametrize(
    ("to", "expected"),
    [((0, 10, 0), 0.0), ((10, 0, 0), 90.0), ((0, -10, 0), 180.0), ((-10, 0, 0), 270.0), ((-5, 5, 3), 315.0)],
)
def test_bearing_is_clockwise_from_north(to: tuple, expected: float) -> None:
    assert bearing_deg(np.zeros(3), np.array(to, float)) == pytest.approx(expected)
    # A bearing and the heading vector agree: walking along the bearing reaches `to`.
    direction = heading_vector(bearing_deg((1, 2, 0), np.add((1, 2, 0), to)))
    assert direction[:2] == pytest.approx(np.array(to[:2]) / np.hypot(*to[:2]))


def test_bearing_between_towers_matches_pymap3d_azimuth() -> None:
    import pymap3d

    frame = LocalFrame(HOME)
    other = (28.2048092, 112.9456570)
    p = frame.to_enu(*other, HOME.alt)
    az, _, _ = pymap3d.geodetic2aer(*other, HOME.alt, HOME.lat, HOME.lon, HOME.alt)
    assert bearing_deg(np.zeros(3), p) == pytest.approx(az, abs=1e-6)


def test_a_bearing_a_hair_west_of_north_is_0_not_360() -> None:
    # atan2 of a tiny negative east gives a tiny negative angle, which % 360.0 rounds to 360.0
    b = bearing_deg((0.0, 0.0, 0.0), (-1e-300, 1.0, 0.0))
    assert 0.0 <= b < 360.0 and b == 0.0

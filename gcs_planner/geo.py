"""WGS-84 <-> local ENU frame and heading conventions.

The local frame is East-North-Up with its origin at the site's home point (on the
ground, at the home altitude AMSL). Headings at the edges (YAML, mission items) are
degrees clockwise from north; internally a direction is a yaw angle in radians
counter-clockwise from east (the ENU convention).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymap3d

from gcs_planner.types import Vec3


def wrap_deg(angle: float) -> float:
    """``angle`` (deg) wrapped into [-180, 180): the signed turn a heading difference is
    (numpy arrays element by element)."""
    return (angle + 180.0) % 360.0 - 180.0


def wrap_360(angle: float) -> float:
    """``angle`` (deg) as a heading in [0, 360). ``angle % 360.0`` alone gives 360.0 for a
    tiny negative angle (-1.3e-14 % 360.0 rounds up; found by the yaw round-trip property
    test on a loaded fresh-clone make test, 2026-12-22)."""
    heading = angle % 360.0
    return heading if heading < 360.0 else 0.0


@dataclass(frozen=True)
class GeoPoint:
    """A WGS-84 position: latitude and longitude in degrees, altitude in m AMSL."""

    lat: float
    lon: float
    alt: float


@dataclass(frozen=True)
class LocalFrame:
    """An ENU frame tangent to the ellipsoid at ``origin``."""

    origin: GeoPoint

    def to_enu(self, lat: float, lon: float, alt: float) -> Vec3:
        """Geodetic (deg, deg, m AMSL) to local ENU metres."""
        o = self.origin
        e, n, u = pymap3d.geodetic2enu(lat, lon, alt, o.lat, o.lon, o.alt)
        return np.array([e, n, u], dtype=float)

    def to_geodetic(self, enu: Vec3) -> GeoPoint:
        """Local ENU metres to geodetic (deg, deg, m AMSL)."""
        o = self.origin
        lat, lon, alt = pymap3d.enu2geodetic(
            float(enu[0]), float(enu[1]), float(enu[2]), o.lat, o.lon, o.alt
        )
        return GeoPoint(float(lat), float(lon), float(alt))

    def points_to_geodetic(self, enu: np.ndarray) -> np.ndarray:
        """Vectorised ENU (N, 3) to an (N, 3) array of lat, lon, alt AMSL."""
        o = self.origin
        pts = np.atleast_2d(np.asarray(enu, dtype=float))
        lat, lon, alt = pymap3d.enu2geodetic(pts[:, 0], pts[:, 1], pts[:, 2], o.lat, o.lon, o.alt)
        return np.column_stack([lat, lon, alt])


def heading_to_yaw(heading_deg: float) -> float:
    """Heading (deg clockwise from north) to ENU yaw (rad counter-clockwise from east)."""
    return math.radians(90.0 - heading_deg)


def yaw_to_heading(yaw_rad: float) -> float:
    """ENU yaw (rad) to heading in degrees clockwise from north, in [0, 360)."""
    return wrap_360(90.0 - math.degrees(yaw_rad))


def heading_vector(heading_deg: float) -> Vec3:
    """Horizontal unit vector (E, N, 0) pointing along a heading."""
    h = math.radians(heading_deg)
    return np.array([math.sin(h), math.cos(h), 0.0])


def bearing_deg(from_enu: Vec3, to_enu: Vec3) -> float:
    """Heading (deg clockwise from north) from one ENU point to another."""
    d = np.asarray(to_enu, float) - np.asarray(from_enu, float)
    return wrap_360(math.degrees(math.atan2(d[0], d[1])))

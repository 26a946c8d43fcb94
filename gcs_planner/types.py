"""Shared type aliases and the collision-checker protocol.

Only :mod:`gcs_planner.scene.world` imports FCL; planners and analysis code see the scene
through :class:`CollisionChecker`, so unit tests can pass a trivial checker.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

#: A point or vector in the local ENU frame, metres, shape (3,).
Vec3 = NDArray[np.float64]
#: An (N, 3) array of points in the local ENU frame, metres.
Points = NDArray[np.float64]


@runtime_checkable
class CollisionChecker(Protocol):
    """What a planner may ask of the obstacle world (local ENU metres).

    Safety margins (clearances, positioning uncertainty) are already applied by the
    implementation; ``radius`` is the vehicle's own size.
    """

    def point_free(self, p: Vec3, radius: float) -> bool:
        """True if a sphere of ``radius`` at ``p`` touches no (inflated) obstacle."""
        ...

    def segment_free(self, p: Vec3, q: Vec3, radius: float) -> bool:
        """True if the swept vehicle (capsule of ``radius`` along p->q) is free."""
        ...

    def clearance(self, p: Vec3) -> float:
        """Distance from ``p`` to the nearest obstacle surface (m, not inflated)."""
        ...


class FreeSpace:
    """A checker with no obstacles at all, for planner unit tests."""

    def point_free(self, p: Vec3, radius: float) -> bool:  # noqa: D102
        return True

    def segment_free(self, p: Vec3, q: Vec3, radius: float) -> bool:  # noqa: D102
        return True

    def clearance(self, p: Vec3) -> float:  # noqa: D102
        return float("inf")

"""The re-check every leg passes before anything is written.

A leg is sampled every :data:`SAMPLE_STEP` (5 cm). At every sample: the vehicle's
sphere must be free (``checker.point_free`` with the UAV radius; the checker's
obstacles are already inflated by the safety clearances), the height above the ground
must be at least ``min_agl`` and at most ``max_agl``. Between consecutive segments of
a leg the turn must be within the heading limit (phi / 2); the joints between legs
are stops, where turns are free. The smallest clearance (``checker.clearance``) over
the samples is reported.

When :mod:`gcs_planner.analysis.path` provides ``check_path`` it does the sampling and
the clearance; the altitude limits are always checked here.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from gcs_planner.errors import PlanningError
from gcs_planner.types import CollisionChecker, Points

SAMPLE_STEP = 0.05  #: m between re-check samples
CLEARANCE_STRIDE = 20  #: clearance (a distance query) at every 20th sample: every 1 m


@dataclass(frozen=True)
class LimitSpec:
    """Altitude and turn limits of the re-check."""

    ground_z: Callable[[float, float], float]
    min_agl: float  #: m, safety.ground_clearance
    max_agl: float  #: m, safety.max_altitude_agl
    max_turn_rad: float  #: phi / 2


@dataclass(frozen=True)
class LegCheck:
    """The outcome of one leg's re-check (only passing legs are returned)."""

    samples: int
    min_clearance: float  #: m, to the nearest obstacle surface (not inflated)
    min_agl: float
    max_agl: float
    max_turn_deg: float
    time_s: float = 0.0  #: s spent re-checking


def samples_along(path: Points, step: float = SAMPLE_STEP) -> Points:
    """Points every ``step`` metres along the polyline, vertices included."""
    pts = np.asarray(path, float)
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.vstack(out)


def max_turn_deg(path: Points) -> float:
    """Largest angle (deg) between consecutive segments of a polyline."""
    seg = np.diff(np.asarray(path, float), axis=0)
    seg = seg[np.linalg.norm(seg, axis=1) > 1e-9]
    if len(seg) < 2:
        return 0.0
    u = seg / np.linalg.norm(seg, axis=1, keepdims=True)
    cos = np.clip(np.sum(u[:-1] * u[1:], axis=1), -1.0, 1.0)
    return float(np.degrees(np.arccos(cos)).max())


def recheck(
    path: Points, checker: CollisionChecker, radius: float, limits: LimitSpec, name: str
) -> LegCheck:
    """Re-check one leg densely; PlanningError naming the leg and the failed rule."""
    t0 = time.perf_counter()
    pts = samples_along(path)
    agl = np.array([p[2] - limits.ground_z(float(p[0]), float(p[1])) for p in pts])
    low, high = int(np.argmin(agl)), int(np.argmax(agl))
    if agl[low] < limits.min_agl - 1e-6:
        raise PlanningError(_at(name, pts[low], f"{agl[low]:.2f} m above ground, "
                                f"below safety.ground_clearance = {limits.min_agl:g} m"))
    if agl[high] > limits.max_agl + 1e-6:
        raise PlanningError(_at(name, pts[high], f"{agl[high]:.1f} m AGL, above "
                                f"safety.max_altitude_agl = {limits.max_agl:g} m"))
    turn = max_turn_deg(path)
    if turn > math.degrees(limits.max_turn_rad) + 1e-6:
        raise PlanningError(f"{name}: turn of {turn:.1f} deg exceeds the heading limit "
                            f"{math.degrees(limits.max_turn_rad):.1f} deg")
    for p in pts:
        if not checker.point_free(p, radius):
            raise PlanningError(_at(name, p, "collides with an inflated obstacle"))
    clear = min(float(checker.clearance(p)) for p in pts[::CLEARANCE_STRIDE])
    clear = min(clear, float(checker.clearance(pts[-1])))
    return LegCheck(
        len(pts), clear, float(agl[low]), float(agl[high]), turn, time.perf_counter() - t0
    )


def _at(name: str, p: np.ndarray, what: str) -> str:
    return f"{name}: re-check failed at ({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}): {what}"

"""The simplest detour of a blocked leg: its straight segment bent out by a little.

A tower's photo points stand just outside the inflated steel (the standoff is a few
decimetres beyond the tower margin), so the straight hop between two of them often
grazes the inflated volume by centimetres to decimetres: on the single-tower site the
hops between a cross-arm's upper and lower rows of photo points come 5.04 m from the
steel against the 5.3 m the margin and the UAV's radius ask. The leg planner's search
(the article's layered RRT under the 45 degree heading limit) found 19-32 m detours for
these 3.5-6.9 m hops. :func:`bent_path` tries, before any search, the segment bent out
perpendicular to itself by :data:`OFFSETS` (the direction away from the steel nearest
its middle first, then around it every :data:`DIRECTIONS` th of a turn), with one bend
vertex at its middle or, where one would turn more than the heading limit, two bends
(a trapezoid); the shortest free path of the smallest offset that has one wins. A bent
path obeys the heading limit and passes the same re-check as any planned leg
(:func:`gcs_planner.routing.check.check_path`).
"""

from __future__ import annotations

import math

import numpy as np

from gcs_planner.routing.check import check_path
from gcs_planner.types import CollisionChecker, Points, Vec3

#: m, how far the bend vertices stand off the straight segment, smallest first
OFFSETS = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0)
DIRECTIONS = 8  #: bend directions around the segment
MIN_SHARE = 0.15  #: a trapezoid's bends stand at least this share of the leg from its ends


def bent_path(a: Vec3, b: Vec3, checker: CollisionChecker, radius: float, max_turn_rad: float,
              bounds: tuple[Vec3, Vec3] | None = None, full_check: bool = True) -> Points | None:
    """The shortest free bent path ``a`` -> ``b`` (see the module docstring), or None.

    Parameters
    ----------
    a, b : the leg's ends (ENU m).
    checker : the leg planner's collision checker (obstacles inflated, altitude band).
    radius : the UAV's radius (m).
    max_turn_rad : the heading limit at an interior vertex (phi / 2).
    bounds : (lo, hi) the bend vertices must stay in (the scene's); None: anywhere.
    full_check : also pass :func:`~gcs_planner.routing.check.check_path` (the swept
        segments and every 5 cm sample); False: the swept segments only (pricing an
        order: the leg itself is bent with the full check).
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    length = float(np.linalg.norm(d))
    if length < 1e-6:
        return None
    u = d / length
    tan_turn = math.tan(min(max_turn_rad, math.radians(89.0)))
    dirs = np.array(_directions(a, b, u, checker))
    cands = [(off, path) for off in OFFSETS for path in _shapes(a, b, u, dirs, off, length, tan_turn, bounds)]
    if not cands:
        return None
    # every candidate's segments in one call (the checker's batched sweep where it has one)
    P = np.vstack([path[:-1] for _, path in cands])
    Q = np.vstack([path[1:] for _, path in cands])
    free = _segments_free(checker, P, Q, radius)
    ends = np.cumsum([len(path) - 1 for _, path in cands])
    ok = np.logical_and.reduceat(free, np.concatenate([[0], ends[:-1]]))
    for off in OFFSETS:
        found = sorted((path for (o, path), k in zip(cands, ok) if k and o == off), key=_length)
        for path in found:
            if not full_check or not check_path(path, checker, radius, max_turn_rad):
                return path
    return None


def _segments_free(checker: CollisionChecker, P: np.ndarray, Q: np.ndarray, radius: float) -> np.ndarray:
    many = getattr(checker, "segments_free", None)
    if many is not None:
        return np.asarray(many(P, Q, radius), bool)
    return np.array([checker.segment_free(p, q, radius) for p, q in zip(P, Q)], bool)


def _shapes(a: np.ndarray, b: np.ndarray, u: np.ndarray, dirs: np.ndarray, off: float, length: float,
            tan_turn: float, bounds: tuple[Vec3, Vec3] | None) -> list[np.ndarray]:
    """The bent paths of offset ``off`` in each direction (rows of ``dirs``) whose bend
    vertices stay in ``bounds``: one bend at the middle when its turn is within the
    limit, else a trapezoid (all directions at once: the same numbers as one by one)."""
    # one bend at the middle turns 2 atan(off / (L / 2)) there
    if 2.0 * math.atan(off / (length / 2.0)) <= math.atan(tan_turn) + 1e-9:
        bends = ((a + b) / 2.0 + off * dirs)[:, None, :]
    else:
        # two bends at share s of the leg from each end turn atan(off / (s L)) each
        share = max(MIN_SHARE, off / (length * tan_turn) * 1.001)
        if share >= 0.5:
            return []
        bends = np.stack([a + share * length * u + off * dirs, b - share * length * u + off * dirs], axis=1)
    keep = np.ones(len(dirs), bool) if bounds is None else _inside(bends, bounds)
    ends = np.broadcast_to(a, (len(dirs), 1, 3)), np.broadcast_to(b, (len(dirs), 1, 3))
    paths = np.concatenate([ends[0], bends, ends[1]], axis=1)
    return [paths[k] for k in np.flatnonzero(keep)]


def _directions(a: np.ndarray, b: np.ndarray, u: np.ndarray, checker: CollisionChecker) -> list[np.ndarray]:
    """Unit vectors across the segment: away from the obstacle nearest its middle first."""
    mid = (a + b) / 2.0
    away = None
    near = _nearest_point(checker, mid)
    if near is not None:
        v = mid - near
        v = v - (v @ u) * u
        if np.linalg.norm(v) > 1e-6:
            away = v / np.linalg.norm(v)
    if away is None:
        ref = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        away = np.cross(u, np.cross(ref, u))
        away /= np.linalg.norm(away)
    side = np.cross(u, away)
    steps = [0] + [s * k for k in range(1, DIRECTIONS // 2 + 1) for s in (1, -1)][:DIRECTIONS - 1]
    out = []
    for k in steps:
        t = 2.0 * math.pi * k / DIRECTIONS
        out.append(math.cos(t) * away + math.sin(t) * side)
    return out


def _nearest_point(checker: CollisionChecker, p: np.ndarray) -> np.ndarray | None:
    """The nearest obstacle point to ``p``, when the checker (or one it wraps) can say."""
    obj = checker
    while obj is not None and not hasattr(obj, "nearest_obstacle"):
        obj = getattr(obj, "inner", None)
    if obj is None:
        return None
    _, point, _ = obj.nearest_obstacle(np.asarray(p, float))
    return None if point is None else np.asarray(point, float)


def _inside(points: np.ndarray, bounds: tuple[Vec3, Vec3]) -> np.ndarray:
    """Per path (rows of ``points``, (k, m, 3)): every vertex inside ``bounds``."""
    lo, hi = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    return np.all((points >= lo - 1e-9) & (points <= hi + 1e-9), axis=(1, 2))


def _length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


#: m: legs longer than this are not tried bent when an order is priced (a long leg
#: through a tower needs the search; most of the pairs of a tower's photo points are such)
PRICE_MAX_M = 15.0


def leg_paths(checker: CollisionChecker, radius: float, max_turn_rad: float,
              bounds: tuple[Vec3, Vec3] | None = None, max_m: float = PRICE_MAX_M):
    """A :data:`gcs_planner.routing.ordering.LegPath`: the straight segment when free, else
    the bent path (legs up to ``max_m``, swept segments checked), else None; each pair is
    worked out once, either way round."""
    cache: dict[tuple, Points | None] = {}

    def path_of(a: Vec3, b: Vec3) -> Points | None:
        ka, kb = (tuple(np.round(np.asarray(v, float), 6)) for v in (a, b))
        key, flip = ((ka, kb), False) if ka <= kb else ((kb, ka), True)
        if key not in cache:
            p, q = np.asarray(key[0], float), np.asarray(key[1], float)
            if checker.segment_free(p, q, radius):
                cache[key] = np.vstack([p, q])
            elif float(np.linalg.norm(q - p)) <= max_m:
                cache[key] = bent_path(p, q, checker, radius, max_turn_rad, bounds, full_check=False)
            else:
                cache[key] = None
        path = cache[key]
        return path[::-1] if (flip and path is not None) else path
    return path_of


__all__ = ["DIRECTIONS", "OFFSETS", "PRICE_MAX_M", "bent_path", "leg_paths"]

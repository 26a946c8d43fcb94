"""The article's heading-angle constraint and the path geometry built on it.

With three consecutive points ``p0 -> p1 -> p2``, ``a = p1 - p0`` and ``b = p2 - p1``,
the turn theta is the angle between ``a`` and ``b``; a point is accepted only if
``theta <= phi / 2`` (phi: the UAV's maximum heading angle, 90 deg in the article).
The root of a tree has no parent, so its children are never checked.
"""

from __future__ import annotations

import math

import numpy as np

from gcs_planner.types import Points, Vec3

#: slack on the cosine so that a turn of exactly phi / 2 passes despite rounding
_COS_SLACK = 1e-9
#: segments shorter than this have no direction (m)
_EPS_LEN = 1e-12


def turn_angle(a: Vec3, b: Vec3) -> float:
    """Angle between direction vectors ``a`` and ``b`` (rad, 0..pi).

    A zero-length vector has no direction: the turn is 0.
    """
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na < _EPS_LEN or nb < _EPS_LEN:
        return 0.0
    c = float(np.dot(a, b)) / (na * nb)
    return math.acos(max(-1.0, min(1.0, c)))


def heading_ok(prev: Vec3 | None, cur: Vec3, new: Vec3, max_turn_rad: float) -> bool:
    """True if going ``prev -> cur -> new`` turns at most ``max_turn_rad`` at ``cur``.

    ``prev`` None means ``cur`` is a root (the path's first point): always true.
    """
    if prev is None:
        return True
    a = np.asarray(cur, float) - np.asarray(prev, float)
    b = np.asarray(new, float) - np.asarray(cur, float)
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na < _EPS_LEN or nb < _EPS_LEN:
        return True
    return float(np.dot(a, b)) >= (math.cos(max_turn_rad) - _COS_SLACK) * na * nb


def row_norms(v: np.ndarray) -> np.ndarray:
    """Euclidean norms along the last axis (einsum: ~3x faster than np.linalg.norm on
    the small arrays of a planner round)."""
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def headings_ok(a: Points, b: Points, max_turn_rad: float) -> np.ndarray:
    """Vectorised :func:`heading_ok` on rows of incoming ``a`` and outgoing ``b``.

    Rows where either vector has zero length (a root) pass.
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    na, nb = row_norms(a), row_norms(b)
    dot = np.einsum("...i,...i->...", a, b)
    ok = dot >= (math.cos(max_turn_rad) - _COS_SLACK) * na * nb
    return ok | (na < _EPS_LEN) | (nb < _EPS_LEN)


def turn_angles(path: Points) -> np.ndarray:
    """Turn angle (rad) at every interior vertex of ``path`` ((K,3) -> (K-2,))."""
    p = np.asarray(path, float)
    if len(p) < 3:
        return np.zeros(0)
    a = p[1:-1] - p[:-2]
    b = p[2:] - p[1:-1]
    na = np.linalg.norm(a, axis=1)
    nb = np.linalg.norm(b, axis=1)
    good = (na > _EPS_LEN) & (nb > _EPS_LEN)
    c = np.ones(len(a))
    c[good] = np.einsum("ij,ij->i", a[good], b[good]) / (na[good] * nb[good])
    return np.arccos(np.clip(c, -1.0, 1.0))


def path_heading_ok(path: Points, max_turn_rad: float) -> bool:
    """True if no interior vertex of ``path`` turns more than ``max_turn_rad``."""
    p = np.asarray(path, float)
    if len(p) < 3:
        return True
    return bool(np.all(headings_ok(p[1:-1] - p[:-2], p[2:] - p[1:-1], max_turn_rad)))


def vertical_reversals(path: Points, min_dz: float = 0.05) -> int:
    """Sign changes of the vertical motion, ignoring steps with ``|dz| <= min_dz``.

    Consecutive segments' dz are summed while the sign stays the same, so a slow climb
    split into many tiny steps still counts as one climb.
    """
    p = np.asarray(path, float)
    if len(p) < 2:
        return 0
    runs: list[float] = []
    for dz in np.diff(p[:, 2]):
        if runs and (dz == 0.0 or math.copysign(1.0, dz) == math.copysign(1.0, runs[-1])):
            runs[-1] += dz
        elif dz != 0.0:
            runs.append(float(dz))
    signs = [math.copysign(1.0, r) for r in runs if abs(r) > min_dz]
    return sum(1 for s0, s1 in zip(signs, signs[1:]) if s0 != s1)


def path_length(path: Points) -> float:
    """Total Euclidean length of ``path`` (m)."""
    p = np.asarray(path, float)
    if len(p) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


#: points closer than this are the same point repeated (m)
_REPEAT = 1e-6
#: relative slack on "shorter than one step": a segment of step * (1 - 1e-6) still counts
_STEP_SLACK = 1e-6


def segment_lengths(path: Points) -> np.ndarray:
    """Lengths of the segments of ``path`` ((K,3) -> (K-1,))."""
    p = np.asarray(path, float).reshape(-1, 3)
    return row_norms(np.diff(p, axis=0)) if len(p) > 1 else np.zeros(0)


def flown_turn_angles(path: Points, step: float) -> np.ndarray:
    """Turns (rad) of ``path`` as flown: points closer than ``step`` merged into one corner.

    A run of segments shorter than ``step`` is one corner, so the turn there is the angle
    between the full-length segment entering it and the one leaving it: a corner cut into
    centimetre pieces, each under the limit, is measured as the one bend it is. With no
    short segment this equals :func:`turn_angles`. ``step <= 0`` merges nothing.
    """
    p = np.asarray(path, float).reshape(-1, 3)
    d = np.diff(p, axis=0)
    n = row_norms(d)
    keep = n >= step * (1.0 - _STEP_SLACK) if step > 0 else n > _EPS_LEN
    d, n = d[keep & (n > _EPS_LEN)], n[keep & (n > _EPS_LEN)]
    if len(d) < 2:
        return np.zeros(0)
    c = np.einsum("ij,ij->i", d[:-1], d[1:]) / (n[:-1] * n[1:])
    return np.arccos(np.clip(c, -1.0, 1.0))


def flight_problems(path: Points, step: float, max_turn_rad: float, goal_tolerance: float = 0.0) -> list[str]:
    """How ``path`` breaks the heading limit as flown; empty when it keeps it.

    The limit as flown: no repeated point; no segment shorter than ``step`` except a last
    approach no longer than ``goal_tolerance``; no turn above ``max_turn_rad`` measured
    by :func:`flown_turn_angles`.
    """
    lengths = segment_lengths(path)
    out: list[str] = []
    short_ok = step * (1.0 - _STEP_SLACK)
    for k, length in enumerate(lengths):
        last = k == len(lengths) - 1
        if length <= _REPEAT:
            out.append(f"point {k + 1} repeats point {k}")
        elif length < short_ok and not (last and length <= goal_tolerance + 1e-9):
            out.append(f"segment {k} -> {k + 1} is {length:.4f} m, shorter than the step {step:g} m")
    limit = math.degrees(max_turn_rad)
    for theta in flown_turn_angles(path, step):
        if theta > max_turn_rad + 1e-7:
            out.append(f"a corner turns {math.degrees(theta):.2f} deg > {limit:.2f} deg")
    return out

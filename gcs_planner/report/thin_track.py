"""Thinning a flown track for drawing: Douglas-Peucker in 3-D, with points that must stay.

A 10 Hz position stream puts a sample every 0.5 m at 5 m/s, and the straight stretches
between viewpoints need two. The report's 3-D view draws the thinned polyline (every
dropped sample lies within the tolerance of it); the metrics, the x/y/z and
cross-track figures and track.json still use every sample.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

TRACE_TOLERANCE_M = 0.2  #: what the 3-D view of a tower inspection cannot show


def _segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of each of ``points`` (K, 3) to the segment ``a``-``b`` (not the line)."""
    ab = b - a
    denom = float(ab @ ab)
    if denom <= 1e-18:
        return np.linalg.norm(points - a, axis=1)
    t = np.clip((points - a) @ ab / denom, 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def douglas_peucker(points: np.ndarray, tolerance: float = TRACE_TOLERANCE_M,
                    keep: Iterable[int] = ()) -> np.ndarray:
    """Indices (sorted) of the samples of ``points`` (N, 3) to draw.

    Douglas-Peucker against segments, so every dropped sample is within ``tolerance``
    of the kept polyline, whatever the track does (hovering, turning back). The first
    and last samples and every index in ``keep`` (e.g. the samples at the photos) are
    kept; the pieces between them are thinned independently. Iterative, so a long
    flight cannot exhaust the recursion limit.

    Parameters
    ----------
    points
        (N, 3) positions in metres.
    tolerance
        Largest distance (m) of a dropped sample to the kept polyline; >= 0.
    keep
        Indices that must stay (out-of-range ones are ignored).
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    n = len(pts)
    if n <= 2:
        return np.arange(n)
    kept = np.zeros(n, bool)
    anchors = sorted({0, n - 1, *(int(k) for k in keep if 0 <= int(k) < n)})
    kept[anchors] = True
    stack = [(i, j) for i, j in zip(anchors[:-1], anchors[1:]) if j - i > 1]
    while stack:
        i, j = stack.pop()
        d = _segment_distances(pts[i + 1:j], pts[i], pts[j])
        k = int(np.argmax(d))
        if d[k] > tolerance:
            m = i + 1 + k
            kept[m] = True
            stack += [(a, b) for a, b in ((i, m), (m, j)) if b - a > 1]
    return np.flatnonzero(kept)


def nearest_samples(t: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Index of the sample of sorted times ``t`` nearest to each time in ``at``."""
    t, at = np.asarray(t, float), np.asarray(at, float)
    if len(t) < 2:
        return np.zeros(len(at) if len(t) else 0, int)
    right = np.clip(np.searchsorted(t, at), 1, len(t) - 1)
    left = right - 1
    return np.where(np.abs(at - t[left]) <= np.abs(t[right] - at), left, right)

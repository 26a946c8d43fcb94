"""douglas_peucker(): every dropped sample stays within the tolerance of the kept polyline
(checked by an independent distance: a k-d tree on the kept polyline resampled finely),
the kept indices stay, straight stretches collapse."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from gcs_planner.report.thin_track import douglas_peucker, nearest_samples

STEP = 0.002  #: m, resampling of the kept polyline for the independent distance


def _densified(polyline: np.ndarray, step: float = STEP) -> np.ndarray:
    parts = [polyline[:1]]
    for a, b in zip(polyline[:-1], polyline[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        parts.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    return np.vstack(parts)


def _flight_like(seed: int, n: int) -> np.ndarray:
    """A 10 Hz track: legs between random waypoints, hovers, GPS-like noise, doubling back."""
    rng = np.random.default_rng(seed)
    pts = [np.zeros(3)]
    for _ in range(max(1, n // 40)):
        goal = rng.uniform(-15.0, 15.0, 3)
        k = int(rng.integers(5, 60))
        pts += list(pts[-1] + np.linspace(0.0, 1.0, k)[1:, None] * (goal - pts[-1]))
        pts += [goal] * int(rng.integers(0, 20))  # hover at the viewpoint
    track = np.array(pts[:n])
    return track + rng.normal(0.0, 0.03, track.shape)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 600), tol=st.sampled_from([0.05, 0.2, 0.5]),
       keep_frac=st.floats(0.0, 0.05))
def test_every_sample_within_tolerance_and_kept_ones_stay(seed, n, tol, keep_frac):
    track = _flight_like(seed, n)
    rng = np.random.default_rng(seed + 1)
    keep = rng.choice(len(track), size=int(keep_frac * len(track)), replace=False)
    idx = douglas_peucker(track, tol, keep)
    assert idx[0] == 0 and idx[-1] == len(track) - 1 and np.all(np.diff(idx) > 0)
    assert set(keep.tolist()) <= set(idx.tolist())
    dist, _ = cKDTree(_densified(track[idx])).query(track)
    assert dist.max() <= tol + STEP


def test_straight_and_hovering_stretches_collapse():
    line = np.linspace([0.0, 0.0, 10.0], [30.0, 40.0, 20.0], 500)
    assert douglas_peucker(line, 0.2).tolist() == [0, 499]
    # there and back along the same line: the far end must stay (segments, not lines)
    back = np.vstack([line, line[::-1][1:]])
    idx = douglas_peucker(back, 0.2)
    assert 499 in idx.tolist() and len(idx) == 3
    hover = np.zeros((50, 3))
    assert douglas_peucker(hover, 0.2).tolist() == [0, 49]


def test_tiny_inputs_and_nearest_samples():
    assert douglas_peucker(np.zeros((0, 3))).tolist() == []
    assert douglas_peucker(np.ones((2, 3))).tolist() == [0, 1]
    t = np.array([0.0, 0.1, 0.2, 0.3])
    assert nearest_samples(t, np.array([-1.0, 0.04, 0.06, 0.26, 9.0])).tolist() == [0, 0, 1, 3, 3]
    assert nearest_samples(np.array([5.0]), np.array([1.0, 7.0])).tolist() == [0, 0]
    assert nearest_samples(np.zeros(0), np.array([1.0])).tolist() == []

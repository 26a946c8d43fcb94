"""Batch capsule sweep (gcs_planner.scene.sweep.sweeper): exactly Scene.segment_free's answers."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_planner.config import Scenario, ScenarioTower, load_scenario, load_site
from gcs_planner.scene import Scene, batch_min_rows, build_scene, scene_from_scenario
from gcs_planner.scene.parts import Block, Rod, Surface
from gcs_planner.scene.sweep.geom import (
    Polytopes,
    clip_meets,
    convex_features,
    segment_distance,
)

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((REPO / "configs/scenarios").glob("*.yaml"))
SITES = [REPO / "configs/sites/single-tower.yaml", REPO / "configs/sites/line-220kv.yaml"]
RADII = (0.05, 0.3, 1.0)
PER_RADIUS = 7000  # x 3 radii: 21 000 segments per scene


def _anchors(scene: Scene, rng) -> np.ndarray:
    """Points on the obstacles (rod ends, box corners, mesh vertices) to aim near."""
    pts = []
    for part in scene.parts:
        if isinstance(part, Rod):
            pts += [part.p0, part.p1]
        elif isinstance(part, Block):
            pts += [part.lo, part.hi]
        else:
            v = np.asarray(part.vertices)
            pts += list(v[rng.integers(len(v), size=min(len(v), 40))])
    if not pts:
        return rng.uniform(scene.bounds_min, scene.bounds_max, (20, 3))
    return np.asarray(pts, float)


def random_segments(scene: Scene, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """Segments of 0.05-30 m, most starting near an obstacle; some leave the bounds
    (the box sampled is 4% larger than the workspace), 3% have zero length."""
    lo, hi = scene.bounds_min, scene.bounds_max
    anchors = _anchors(scene, rng)
    near = anchors[rng.integers(len(anchors), size=n)] + rng.normal(size=(n, 3)) * rng.choice([0.3, 1.0, 3.0], (n, 1))
    far = rng.uniform(lo - 0.02 * (hi - lo), hi + 0.02 * (hi - lo), (n, 3))
    P = np.where(rng.random((n, 1)) < 0.6, near, far)
    d = rng.normal(size=(n, 3))
    d *= np.exp(rng.uniform(np.log(0.05), np.log(30.0), n))[:, None] / np.linalg.norm(d, axis=1)[:, None]
    Q = P + d
    zero = rng.random(n) < 0.03
    Q[zero] = P[zero]
    return P, Q


def _reference(scene: Scene, P, Q, radius: float) -> np.ndarray:
    return np.array([scene.segment_free(p, q, radius) for p, q in zip(P, Q)])


def _assert_agrees(scene: Scene, P, Q, radius: float) -> None:
    """The sweeper itself (any batch size) and Scene.segments_free agree with the loop."""
    want = _reference(scene, P, Q, radius)
    for got in (scene.batch_sweeper.segments_free(P, Q, radius)[0], scene.segments_free(P, Q, radius)):
        bad = np.flatnonzero(want != got)
        assert not len(bad), f"{len(bad)} of {len(P)} differ, first: {P[bad[0]]} -> {Q[bad[0]]} r={radius}"


def _site_scene(path: Path) -> Scene:
    return build_scene(load_site(path))


def _article_scene(solid: bool) -> Scene:
    """The article's two 20 m JG3 towers with no margin (thin members), hull or not."""
    sc = Scenario("article", "test", (0, 0, 0), (36, 36, 24), (0.3, 0.3, 0.2), (20, 18, 14),
                  towers=(ScenarioTower("JG3", 20.0, 10.0, 10.0, 45.0), ScenarioTower("JG3", 20.0, 26.0, 26.0, 45.0)))
    return scene_from_scenario(sc, solid_towers=solid)


SCENES = [pytest.param(lambda p=p: scene_from_scenario(load_scenario(p)), id=p.stem) for p in SCENARIOS]
SCENES += [pytest.param(lambda p=p: _site_scene(p), id=p.stem) for p in SITES]
SCENES += [pytest.param(lambda s=s: _article_scene(s), id=f"article-{'hulls' if s else 'members'}")
           for s in (True, False)]


@pytest.mark.parametrize("make", SCENES)
def test_random_segments_agree_with_segment_free(make):
    scene = make()
    rng = np.random.default_rng(7)
    for radius in RADII:
        P, Q = random_segments(scene, PER_RADIUS, rng)
        _assert_agrees(scene, P, Q, radius)


def _tangent_segments(scene: Scene, radius: float, n: int, rng):
    """Segments grazing the inflated rods and boxes at radius +- 1e-9..1e-3 m."""
    rods = [p for p in scene.parts if isinstance(p, Rod)]
    boxes = [p for p in scene.parts if isinstance(p, Block)]
    gap = radius + rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-9, -3, n)
    P, Q = [], []
    for k in range(n):
        if rods and (not boxes or k % 2):
            rod = rods[rng.integers(len(rods))]
            a, b = np.asarray(rod.p0), np.asarray(rod.p1)
            u = (b - a) / max(np.linalg.norm(b - a), 1e-12)
            normal = np.cross(u, rng.normal(size=3))
            normal /= np.linalg.norm(normal)
            centre = a + rng.uniform(0.1, 0.9) * (b - a) + normal * (rod.radius + rod.margin + gap[k])
            along = np.cross(normal, u) if rng.random() < 0.5 else u
        else:
            box = boxes[rng.integers(len(boxes))]
            lo, hi = np.asarray(box.lo) - box.margin, np.asarray(box.hi) + box.margin
            ax = rng.integers(3)
            centre = rng.uniform(lo, hi)
            centre[ax] = hi[ax] + gap[k]
            normal = np.eye(3)[ax]
            along = np.cross(normal, rng.normal(size=3))
        along /= np.linalg.norm(along)
        half = rng.uniform(0.05, 3.0)
        P.append(centre - half * along)
        Q.append(centre + half * along)
    return np.array(P), np.array(Q)


def _hull_segments(scene: Scene, radius: float, n: int, rng):
    """Segments at radius +- 1e-9..1e-3 m from a face of a convex hull: parallel to the
    face, or leaving it with one end over the face."""
    from scipy.spatial import ConvexHull

    hull = next(p for p in scene.parts if isinstance(p, Surface) and p.convex)
    v = hull.inflated_vertices()
    qh = ConvexHull(v)
    face = rng.integers(len(qh.simplices), size=n)
    foot = np.einsum("ni,nij->nj", rng.dirichlet([1, 1, 1], n), v[qh.simplices[face]])
    normal = qh.equations[face, :3]
    end = foot + normal * (radius + rng.choice([-1.0, 1.0], (n, 1)) * 10.0 ** rng.uniform(-9, -3, (n, 1)))
    along = np.cross(normal, rng.normal(size=(n, 3)))
    along /= np.linalg.norm(along, axis=1)[:, None]
    away = rng.random(n) < 0.5
    along[away] = normal[away] + 0.3 * along[away]
    length = rng.uniform(0.05, 8.0, (n, 1))
    start = np.where(away[:, None], end, end - 0.5 * length * along)
    return start, start + length * along


@pytest.mark.parametrize("name", ["tension-both-sides", "paper-narrow-start"])
def test_grazing_segments_agree_near_contact(name):
    scene = scene_from_scenario(load_scenario(REPO / f"configs/scenarios/{name}.yaml"))
    rng = np.random.default_rng(11)
    for radius in (0.3, 1.0):
        P, Q = _tangent_segments(scene, radius, 1500, rng)
        _assert_agrees(scene, P, Q, radius)
        if any(isinstance(p, Surface) for p in scene.parts):
            P, Q = _hull_segments(scene, radius, 1500, rng)
            _assert_agrees(scene, P, Q, radius)
    assert scene.batch_sweeper.stats.fallback_pairs > 0, "the contact band was never exercised"


def test_grazing_segments_agree_far_from_the_origin():
    """On a 7-tower line (coordinates up to ~2 km) FCL errs more: the band scales."""
    scene = _site_scene(REPO / "configs/sites/line-220kv.yaml")
    P, Q = _tangent_segments(scene, 0.3, 2000, np.random.default_rng(5))
    _assert_agrees(scene, P, Q, 0.3)


def _ground_segments(scene: Scene, radius: float, n: int, rng, gaps=(-9, -2), longest=300.0):
    """Segments with an end r +- 10^gaps m above the inflated ground (half of them
    nearly level; the long ones can cut through a hillside)."""
    lo, hi = scene.bounds_min, scene.bounds_max
    P = rng.uniform(lo, hi, (n, 3))
    lift = radius + rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(*gaps, n)
    P[:, 2] = scene.ground_z(P[:, 0], P[:, 1]) + scene.ground_margin + lift
    d = rng.normal(size=(n, 3))
    d[: n // 2, 2] *= 0.05
    d *= np.exp(rng.uniform(np.log(0.3), np.log(longest), n))[:, None] / np.linalg.norm(d, axis=1)[:, None]
    return P, np.clip(P + d, lo, hi)


def test_segments_grazing_the_ground_agree():
    scene = _site_scene(REPO / "configs/sites/line-220kv.yaml")
    rng = np.random.default_rng(8)
    for radius in (0.3, 1.0):
        P, Q = _ground_segments(scene, radius, 2500, rng)
        _assert_agrees(scene, P, Q, radius)
    stats = scene.batch_sweeper.stats
    assert stats.fallback_calls > 0, "the contact band was never exercised"
    # planner-length edges a millimetre or more off contact: the ground planes decide
    before = stats.fallback_calls
    P, Q = _ground_segments(scene, 0.3, 2000, rng, gaps=(-3, -2), longest=6.0)
    _assert_agrees(scene, P, Q, 0.3)
    assert stats.fallback_calls - before < 0.05 * 2 * len(P)  # two sweeper calls per check


def test_custom_mesh_tower_agrees():
    """A tower from a mesh file: a hollow FCL mesh plus the inside point test."""
    scene = _site_scene(REPO / "tests/data/config/mesh_ok.yaml")
    tower = next(p for p in scene.parts if isinstance(p, Surface) and p.cls == "tower")
    v = tower.inflated_vertices()
    rng = np.random.default_rng(4)
    P = rng.uniform(v.min(axis=0) - 3.0, v.max(axis=0) + 3.0, (6000, 3))
    d = rng.normal(size=P.shape)
    Q = P + d * (rng.uniform(0.1, 8.0, len(P)) / np.linalg.norm(d, axis=1))[:, None]
    for radius in (0.3, 1.0):
        _assert_agrees(scene, P, Q, radius)
    assert scene.batch_sweeper.stats.fallback_calls > 100, "the mesh went to FCL too rarely to test it"


def test_clip_with_faces_parallel_to_the_segment():
    cube = Polytopes.stack([convex_features(np.array(list(itertools.product((0.0, 1.0), repeat=3))))[0]])

    def meets(p, q, grow=0.0):
        h = cube.heights(np.zeros(1, int), np.array([[p], [q]], float))
        return bool(clip_meets(h, grow)[0][0]), bool(clip_meets(h, grow)[1][0])

    assert meets((-1, 0.5, 0.5), (2, 0.5, 0.5))[0]  # through, parallel to four faces
    assert meets((-1, 1.0, 0.5), (2, 1.0, 0.5))[0]  # along a face
    assert not meets((-1, 1.5, 0.5), (2, 1.5, 0.5))[0]  # beyond a parallel face
    assert meets((-1, 1.5, 0.5), (2, 1.5, 0.5), 0.5)[1]  # ... but on the grown one
    assert not meets((-1, 1.5, 0.5), (2, 1.5, 0.5), 0.4)[1]
    assert meets((0.5, 0.5, 0.5), (0.5, 0.5, 0.5))[0]  # a point inside
    assert not meets((0.5, 0.5, 1.5), (0.5, 0.5, 1.5))[0]  # a point outside


def _tetra(centre, size: float, margin: float) -> Surface:
    v = np.asarray(centre) + size * np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])
    faces = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    return Surface(v, faces, margin, "tower", "tetra", convex=True)


def _world(seed: int) -> Scene:
    """A capsule, a box, a convex tetrahedron and a flat box (no volume: FCL decides)."""
    rng = np.random.default_rng(seed)
    flat = rng.uniform(-3, 3, 3)
    parts = [
        Rod(tuple(rng.uniform(-3, 3, 3)), tuple(rng.uniform(-3, 3, 3)), rng.uniform(0.01, 0.3), rng.uniform(0, 0.5),
            "capsule"),
        Block(tuple(rng.uniform(-3, 0, 3)), tuple(rng.uniform(0.1, 3, 3)), rng.uniform(0, 0.5)),
        _tetra(rng.uniform(-2, 2, 3), rng.uniform(0.3, 2.0), rng.uniform(0, 0.5)),
        Block(tuple(flat), tuple(flat + [2.0, 2.0, 0.0])),
    ]
    return Scene.from_parts(parts, (-6, -6, -6), (6, 6, 6))


coords = st.floats(-7, 7, allow_nan=False)
point = st.tuples(coords, coords, coords)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), ends=st.lists(st.tuples(point, point), min_size=1, max_size=40),
       radius=st.floats(0.0, 1.5))
def test_small_worlds_agree(seed, ends, radius):
    scene = _world(seed)
    P = np.array([e[0] for e in ends])
    Q = np.array([e[1] for e in ends])
    _assert_agrees(scene, P, Q, radius)


def test_counters_match_the_per_segment_loop():
    loop, batch = (scene_from_scenario(load_scenario(REPO / "configs/scenarios/tension-both-sides.yaml"))
                   for _ in range(2))
    P, Q = random_segments(loop, 3000, np.random.default_rng(3))
    _reference(loop, P, Q, 0.3)
    batch.segments_free(P, Q, 0.3)
    assert dataclasses.asdict(batch.counters) == dataclasses.asdict(loop.counters)
    assert 0 < loop.counters.collisions < loop.counters.segments


def test_small_and_empty_batches():
    scene = _world(1)
    assert scene.segments_free(np.zeros((0, 3)), np.zeros((0, 3)), 0.3).shape == (0,)
    rows = batch_min_rows(len(scene.parts))
    P, Q = random_segments(scene, rows - 1, np.random.default_rng(0))
    assert list(scene.segments_free(P, Q, 0.3)) == list(_reference(scene, P, Q, 0.3))
    assert scene.batch_sweeper.stats.segments == 0  # the loop answered
    P, Q = random_segments(scene, rows, np.random.default_rng(0))
    assert list(scene.segments_free(P, Q, 0.3)) == list(_reference(scene, P, Q, 0.3))
    assert scene.batch_sweeper.stats.segments == rows  # the sweeper answered


def test_segment_distance_cases():
    p, q = np.array([[0.0, 0, 0]]), np.array([[1.0, 0, 0]])
    cases = [
        (np.array([[0.5, 1, 0]]), np.array([[0.5, 2, 0]]), 1.0),  # perpendicular
        (np.array([[2.0, 1, 0]]), np.array([[3.0, 1, 0]]), np.sqrt(2)),  # parallel, disjoint
        (np.array([[0.2, 1, 0]]), np.array([[0.8, 1, 0]]), 1.0),  # parallel, overlapping
        (np.array([[0.5, 0, 3]]), np.array([[0.5, 0, 3]]), 3.0),  # a point
        (np.array([[-1.0, -1, 0]]), np.array([[2.0, 2, 0]]), 0.0),  # crossing
    ]
    for a, b, want in cases:
        assert segment_distance(p, q, a, b)[0] == pytest.approx(want, abs=1e-12)
        assert segment_distance(a, b, p, q)[0] == pytest.approx(want, abs=1e-12)
    assert segment_distance(p, p, p + 1.0, p + 1.0)[0] == pytest.approx(np.sqrt(3))

"""FCL scene: analytic collision and clearance cases, site and scenario builds, export."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from gcs_planner.config import (
    LineSpec,
    SafetySpec,
    Scenario,
    ScenarioTower,
    Site,
    TowerSpec,
)
from gcs_planner.geo import GeoPoint, LocalFrame, heading_vector
from gcs_planner.scene import Scene, build_scene, scene_from_scenario
from gcs_planner.scene.parts import Block, Rod
from gcs_planner.types import CollisionChecker

R_UAV = 0.3


def _perp(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to ``u`` and to each other."""
    a = np.cross(u, [0.0, 0.0, 1.0] if abs(u[2]) < 0.9 else [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    return a, np.cross(u, a)


def _cylinder_distance(p, a, b, r) -> float:
    """Exact distance from ``p`` to the solid cylinder a-b of radius r (0 inside)."""
    u = (b - a) / np.linalg.norm(b - a)
    length = np.linalg.norm(b - a)
    t = (p - a) @ u
    rho = np.linalg.norm(p - a - t * u)
    if 0 <= t <= length:
        return max(rho - r, 0.0)
    dt = -t if t < 0 else t - length
    return dt if rho <= r else float(np.hypot(dt, rho - r))


MEMBERS = [
    ((0.0, 0.0, 0.0), (0.0, 0.0, 10.0)),
    ((1.0, 2.0, 3.0), (4.0, -2.0, 8.0)),
    ((-3.0, 1.0, 5.0), (6.0, 1.0, 5.0)),
]


@pytest.mark.parametrize("ends", MEMBERS)
def test_segment_through_member_collides_and_one_cm_beyond_is_free(ends):
    a, b = np.array(ends[0]), np.array(ends[1])
    radius, margin = 0.1, 0.5
    scene = Scene.from_parts([Rod(ends[0], ends[1], radius, margin)])
    u = (b - a) / np.linalg.norm(b - a)
    off, along = _perp(u)
    mid = (a + b) / 2
    reach = radius + margin + R_UAV
    for gap, free in ((0.0, False), (reach - 0.01, False), (reach + 0.01, True)):
        c = mid + gap * off
        assert scene.segment_free(c - 5 * along, c + 5 * along, R_UAV) is free, gap
        assert scene.point_free(c, R_UAV) is free, gap


@pytest.mark.parametrize("ends", MEMBERS)
def test_clearance_is_the_analytic_distance_to_the_raw_cylinder(ends):
    a, b = np.array(ends[0]), np.array(ends[1])
    scene = Scene.from_parts([Rod(ends[0], ends[1], 0.1, margin=2.0)])
    rng = np.random.default_rng(7)
    for p in rng.uniform(-6, 12, size=(60, 3)):
        assert scene.clearance(p) == pytest.approx(_cylinder_distance(p, a, b, 0.1), abs=1e-3)


def test_clearance_to_box_and_capsule_and_nearest_point():
    scene = Scene.from_parts([
        Block((0, 0, 0), (2, 2, 2), margin=1.0, owner="box"),
        Rod((10, 0, 5), (20, 0, 5), 0.02, margin=7.0, shape="capsule", cls="conductor", owner="w"),
    ])
    assert scene.clearance(np.array([3.0, 1.0, 1.0])) == pytest.approx(1.0, abs=1e-3)
    assert scene.clearance(np.array([4.0, 4.0, 1.0])) == pytest.approx(np.hypot(2, 2), abs=1e-3)
    d, near, part = scene.nearest_obstacle(np.array([22.0, 0.0, 5.0 + 3.0]))
    assert d == pytest.approx(np.hypot(2, 3) - 0.02, abs=1e-3)
    assert part.owner == "w"
    assert np.linalg.norm(near - [20, 0, 5]) == pytest.approx(0.02, abs=1e-3)
    assert scene.clearance(np.array([1.0, 1.0, 1.0])) == 0.0  # inside


def test_box_inflation_and_capsule_wires():
    scene = Scene.from_parts([Block((0, 0, 0), (2, 2, 2), margin=1.0)])
    assert not scene.point_free(np.array([3.0 + R_UAV - 0.01, 1, 1]), R_UAV)
    assert scene.point_free(np.array([3.0 + R_UAV + 0.01, 1, 1]), R_UAV)


def test_bounds_make_points_and_segments_not_free():
    scene = Scene.from_parts([], bounds_min=(0, 0, 0), bounds_max=(10, 10, 5))
    assert scene.point_free(np.array([5.0, 5.0, 0.2]), R_UAV)  # the ball may dip below
    assert not scene.point_free(np.array([5.0, 5.0, -0.01]), R_UAV)
    assert not scene.segment_free(np.array([5.0, 5, 1]), np.array([11.0, 5, 1]), R_UAV)
    assert scene.clearance(np.array([1.0, 1, 1])) == float("inf")


def test_vectorised_and_counted_queries_agree():
    scene = Scene.from_parts([Rod((0, 0, 0), (0, 0, 10), 0.1, 0.5)])
    assert isinstance(scene, CollisionChecker)
    rng = np.random.default_rng(1)
    P = rng.uniform(-3, 3, (200, 3)) + [0, 0, 5]
    Q = P + rng.normal(size=P.shape)
    flags = scene.segments_free(P, Q, R_UAV)
    assert 0 < flags.sum() < len(P)
    assert list(flags) == [scene.segment_free(p, q, R_UAV) for p, q in zip(P, Q)]
    assert scene.counters.segments == 400
    assert scene.counters.collisions == 2 * int((~flags).sum())


# --- site scenes ----------------------------------------------------------------------

HOME = GeoPoint(28.2000, 112.9400, 80.0)
FRAME = LocalFrame(HOME)


def _tower(tid: str, type_: str, e: float, n: float, alt: float, heading: float = 90.0) -> TowerSpec:
    g = FRAME.to_geodetic(np.array([e, n, alt - HOME.alt]))
    return TowerSpec(tid, type_, 36.0, g.lat, g.lon, alt, heading)


@pytest.fixture(scope="module")
def site() -> Site:
    towers = (
        _tower("T1", "ZB", 100.0, 0.0, 82.0),
        _tower("T2", "ZB", 450.0, 0.0, 90.0),
        _tower("T3", "JG3", 800.0, 0.0, 95.0, heading=100.0),
        _tower("T4", "ZM", 1150.0, -60.0, 92.0, heading=100.0),
    )
    line = LineSpec("L1", ("T1", "T2", "T3", "T4"), 220.0, sag=5.0)
    return Site("t", "test", HOME, towers, (line,), safety=SafetySpec(positioning_uncertainty=2.0))


@pytest.fixture(scope="module")
def site_scene(site) -> Scene:
    return build_scene(site)


def test_towers_are_placed_at_their_pose(site, site_scene):
    for spec, placed in zip(site.towers, site_scene.towers):
        assert placed.id == spec.id
        origin = FRAME.to_enu(spec.lat, spec.lon, spec.ground_alt)
        np.testing.assert_allclose(placed.origin, origin, atol=1e-6)
        x_axis = placed.to_world(np.array([1.0, 0.0, 0.0])) - origin
        np.testing.assert_allclose(x_axis, heading_vector(spec.heading), atol=1e-9)
        assert placed.heading == pytest.approx(spec.heading)
        assert site_scene.ground_z(origin[0], origin[1]) == pytest.approx(origin[2], abs=1e-6)


def test_wires_run_between_matching_attachments(site_scene):
    t2, t3 = site_scene.tower("T2"), site_scene.tower("T3")
    spans = {(c.from_tower, c.to_tower, c.wire): c for c in site_scene.conductors}
    a = spans[("T2", "T3", "A")]
    np.testing.assert_allclose(a.points[0], t2.to_world(t2.model.attachment("A").position))
    np.testing.assert_allclose(a.points[-1], t3.to_world(t3.model.attachment("A", "back").position))
    after = spans[("T3", "T4", "A")]
    np.testing.assert_allclose(after.points[0], t3.to_world(t3.model.attachment("A", "ahead").position))
    assert spans[("T1", "T2", "GW1")].kind == "ground_wire"
    jumpers = [c for c in site_scene.conductors if c.kind == "jumper"]
    assert {c.wire for c in jumpers} == {"A", "B", "C"} and {c.from_tower for c in jumpers} == {"T3"}
    assert a.span == 1
    top = site_scene.highest_conductor_between("T2", "T3")
    assert top == pytest.approx(max(c.points[:, 2].max() for k, c in spans.items() if k[:2] == ("T2", "T3")))


def test_live_conductor_is_inflated_by_its_voltage_clearance(site, site_scene):
    wire = next(c for c in site_scene.conductors if (c.from_tower, c.wire) == ("T1", "A"))
    low = wire.points[np.argmin(wire.points[:, 2])]
    reach = site.safety.conductor_clearance_for(220.0) + 0.0268 / 2 + R_UAV
    assert not site_scene.point_free(low - [0, 0, reach - 0.05], R_UAV)
    assert site_scene.point_free(low - [0, 0, reach + 0.05], R_UAV)
    margins = {p.cls: p.margin for p in site_scene.parts}
    assert margins["conductor"] == site.safety.conductor_clearance_for(220.0)
    assert margins["tower"] == margins["ground_wire"] == site.safety.tower_margin


def test_ground_is_inflated_and_towers_block(site, site_scene):
    lift = site.safety.ground_clearance + site.safety.positioning_uncertainty + R_UAV
    assert not site_scene.point_free(np.array([0.0, 0.0, lift - 0.05]), R_UAV)
    assert site_scene.point_free(np.array([0.0, 0.0, lift + 0.05]), R_UAV)
    # wholly under the (sloping) ground, inside the bounds: not free either
    o = np.array(site_scene.tower("T3").origin)
    deep = o + [0.0, 40.0, -8.0]
    assert site_scene.in_bounds(deep) and deep[2] < site_scene.ground_z(deep[0], deep[1])
    assert not site_scene.point_free(deep, R_UAV)
    assert not site_scene.segment_free(deep, deep + [1.0, 0, 0], R_UAV)
    o = np.array(site_scene.tower("T2").origin)
    assert not site_scene.segment_free(o + [-20, 0, 10], o + [20, 0, 10], R_UAV)
    assert site_scene.segment_free(o + [-20, 30, 30], o + [20, 30, 30], R_UAV)
    assert site_scene.clearance(o + [0, 0, 10]) < 3.0


def test_bounds_cover_the_towers_and_the_altitude_limit(site, site_scene):
    lo, hi = site_scene.bounds
    for t in site_scene.towers:
        assert np.all(lo[:2] < t.origin[:2]) and np.all(t.origin[:2] < hi[:2])
    assert hi[2] == pytest.approx(max(t.origin[2] for t in site_scene.towers) + site.safety.max_altitude_agl)


# --- scenarios and export --------------------------------------------------------------


def test_scenario_scene_has_towers_boxes_and_no_ground_obstacle():
    sc = Scenario(
        "s", "test", (0, 0, 0), (36, 36, 24), (0.3, 0.3, 0.2), (20, 18, 14),
        towers=(ScenarioTower("JG3", 20.0, 26.0, 26.0),), boxes=(((2, 20, 0), (4, 22, 5)),),
    )
    scene = scene_from_scenario(sc)
    assert scene.point_free(np.array(sc.start), R_UAV)
    assert not scene.segment_free(np.array([0.5, 21, 2]), np.array([6, 21, 2]), R_UAV)
    assert not scene.segment_free(np.array([26.0, 10, 8]), np.array([26, 34, 8]), R_UAV)
    assert scene.segment_free(np.array([5.0, 5, 8]), np.array([10, 5, 8]), R_UAV)
    assert all(p.margin == 0.0 for p in scene.parts)


@pytest.mark.parametrize("suffix", [".glb", ".stl"])
def test_export_writes_a_loadable_mesh_and_sidecar(site_scene, tmp_path, suffix):
    path = tmp_path / f"scene{suffix}"
    site_scene.export(path)
    loaded = trimesh.load(path)
    side = json.loads((tmp_path / f"scene{suffix}.json").read_text())
    assert side["frame"]["origin"] == {"lat": HOME.lat, "lon": HOME.lon, "alt": HOME.alt}
    assert side["bounds"]["max"] == pytest.approx(list(site_scene.bounds_max))
    names = {o["name"] for o in side["objects"]}
    assert {"T1", "T2", "T3", "T4", "ground"} <= names
    if suffix == ".glb":
        assert {"T1", "ground"} <= set(loaded.geometry)
    bounds = loaded.bounds
    assert bounds[1][0] > site_scene.tower("T4").origin[0]


def test_export_rejects_other_formats(site_scene, tmp_path):
    with pytest.raises(ValueError, match=".glb or .stl"):
        site_scene.export(tmp_path / "scene.obj")


def test_scene_command_exports(repo_root, tmp_path):
    from click.testing import CliRunner

    from gcs_planner.cli.scene import scene

    out = CliRunner().invoke(scene, [str(repo_root / "configs/sites/single-tower.yaml"),
                                     "--export", str(tmp_path / "s.glb")])
    assert out.exit_code == 0, out.output
    assert "towers: 1" in out.output
    assert (tmp_path / "s.glb").stat().st_size > 0 and (tmp_path / "s.glb.json").exists()


def test_broad_phase_agrees_with_the_exhaustive_check(site_scene):
    rng = np.random.default_rng(3)
    o = np.array(site_scene.tower("T3").origin)
    P = o + rng.uniform([-15, -15, 0], [15, 15, 45], (150, 3))
    Q = P + rng.normal(scale=2.0, size=P.shape)
    fast = site_scene.segments_free(P, Q, R_UAV)
    slow = [site_scene.segment_free_exhaustive(p, q, R_UAV) for p, q in zip(P, Q)]
    assert 0 < fast.sum() < len(P)
    assert list(fast) == slow


def test_terrain_interpolates_inside_and_extends_flat_outside():
    from gcs_planner.scene.terrain import Terrain

    t = Terrain([(0, 0), (100, 0), (0, 100)], [0.0, 10.0, 20.0])
    assert t.ground_z(25.0, 25.0) == pytest.approx(0.25 * 10 + 0.25 * 20)  # plane z = x/10 + y/5
    assert t.ground_z(-50.0, 50.0) == pytest.approx(10.0)  # nearest hull point (0, 50)
    assert t.ground_z(200.0, -30.0) == pytest.approx(10.0)  # nearest hull point (100, 0)
    line = Terrain([(0, 0), (100, 0), (300, 0)], [0.0, 10.0, 30.0])  # collinear
    assert line.ground_z(50.0, 40.0) == pytest.approx(5.0)
    assert line.ground_z(-20.0, 0.0) == pytest.approx(0.0)
    np.testing.assert_allclose(line.ground_z(np.array([200.0, 400.0]), np.array([0.0, 5.0])), [20.0, 30.0])


def test_mesh_tower_in_a_site(tmp_path):
    from gcs_planner.config import AttachmentSpec

    path = tmp_path / "pole.stl"
    trimesh.creation.cylinder(radius=1.0, height=10.0).export(path)
    spec = _tower("M1", "custom", 60.0, 0.0, 80.0)
    spec = TowerSpec(spec.id, "custom", 30.0, spec.lat, spec.lon, spec.ground_alt, 90.0, mesh=str(path),
                     attachments=(AttachmentSpec("A", (0.0, 3.0, 27.0)),))
    scene = build_scene(Site("m", "test", HOME, (spec,)))
    o = np.array(scene.tower("M1").origin)
    assert scene.tower("M1").model.height == 30.0
    margin = scene.parts[0].margin
    radius = 3.0  # the 10 m cylinder of radius 1 scaled to 30 m
    assert not scene.segment_free(o + [-5, 0, 20], o + [5, 0, 20], R_UAV)  # wholly inside
    assert not scene.point_free(o + [0, radius + margin + R_UAV - 0.3, 20], R_UAV)
    assert scene.point_free(o + [0, radius + margin + R_UAV + 1.0, 20], R_UAV)  # conservative growth
    assert scene.clearance(o + [0, 5.0, 20]) == pytest.approx(2.0, abs=0.05)  # faceted cylinder


def test_solid_tower_hull_blocks_a_segment_wholly_inside_it():
    sc = Scenario("s", "test", (0, 0, 0), (36, 36, 24), (0.3, 0.3, 0.2), None,
                  towers=(ScenarioTower("JG3", 20.0, 18.0, 18.0),))
    inside_a, inside_b = np.array([18.0, 18.0, 3.0]), np.array([18.5, 18.0, 3.0])
    assert not scene_from_scenario(sc).segment_free(inside_a, inside_b, R_UAV)
    assert scene_from_scenario(sc, solid_towers=False).segment_free(inside_a, inside_b, R_UAV)
    assert scene_from_scenario(sc).clearance(np.array([18.0, 30.0, 3.0])) == pytest.approx(
        scene_from_scenario(sc, solid_towers=False).clearance(np.array([18.0, 30.0, 3.0])), abs=0.05)


def test_scene_command_rejects_other_export_formats(repo_root, capsys):
    from gcs_planner.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["scene", str(repo_root / "configs/sites/single-tower.yaml"), "--export", "x.obj"])
    assert exc.value.code == 2
    assert ".glb or .stl" in capsys.readouterr().err


def _glb_world_bounds(path):
    """Bounds of a .glb in glTF world space, read with struct (not trimesh): the JSON
    chunk's node tree (matrix or TRS per node) applied to each POSITION accessor's min/max
    box (glTF 2.0 requires min/max on POSITION accessors)."""
    import itertools
    import struct

    data = path.read_bytes()
    magic, version, _ = struct.unpack_from("<4sII", data, 0)
    assert (magic, version) == (b"glTF", 2)
    length, kind = struct.unpack_from("<I4s", data, 12)
    assert kind == b"JSON"
    doc = json.loads(data[20:20 + length])

    def local(node):
        if "matrix" in node:
            return np.array(node["matrix"], float).reshape(4, 4).T  # column-major
        x, y, z, w = node.get("rotation", [0, 0, 0, 1])
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        m = np.eye(4)
        m[:3, :3] = r * np.array(node.get("scale", [1, 1, 1]))
        m[:3, 3] = node.get("translation", [0, 0, 0])
        return m

    corners = []

    def walk(index, parent):
        node = doc["nodes"][index]
        world = parent @ local(node)
        if "mesh" in node:
            for prim in doc["meshes"][node["mesh"]]["primitives"]:
                acc = doc["accessors"][prim["attributes"]["POSITION"]]
                for c in itertools.product(*zip(acc["min"], acc["max"])):
                    corners.append((world @ np.array([*c, 1.0]))[:3])
        for child in node.get("children", []):
            walk(child, world)

    for root in doc["scenes"][doc.get("scene", 0)]["nodes"]:
        walk(root, np.eye(4))
    pts = np.array(corners)
    return doc, pts.min(axis=0), pts.max(axis=0)


def test_glb_stands_up_in_gltf_y_up_axes(site_scene, tmp_path):
    """glTF is +Y up: ENU (x east, y north, z up) must reach the viewer as (x, z, -y)."""
    path = tmp_path / "scene.glb"
    site_scene.export(path)
    doc, lo, hi = _glb_world_bounds(path)
    side = json.loads((tmp_path / "scene.glb.json").read_text())
    boxes = np.array([o["bounds"] for o in side["objects"]])  # ENU, per object
    enu_lo, enu_hi = boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)
    assert lo == pytest.approx([enu_lo[0], enu_lo[2], -enu_hi[1]], abs=1e-3)
    assert hi == pytest.approx([enu_hi[0], enu_hi[2], -enu_lo[1]], abs=1e-3)
    tallest = max(t.origin[2] + t.model.height for t in site_scene.towers)
    assert hi[1] == pytest.approx(tallest, abs=1.0)  # the tower tops are the highest +Y
    side = json.loads((tmp_path / "scene.glb.json").read_text())
    assert side["frame"]["gltf_root"]["node"] in {n.get("name") for n in doc["nodes"]}

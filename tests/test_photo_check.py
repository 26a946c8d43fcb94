"""The judgement of a photo point: occlusion against the scene, framing, GSD, blur; and a
plan's photo points judged, moved or dropped.

The line of sight is FCL's (a thin capsule against the raw scene); it is checked here
against trimesh's ray cast on the scene's exported meshes, an independent computation.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.app.plan import plan_site
from gcs_planner.config import QualitySpec, load_site
from gcs_planner.config.model import DEFAULT_CAMERA
from gcs_planner.routing.photo_check import (
    PhotoTarget,
    ShotPose,
    judge_photo,
    scene_sight,
    sight_lines,
    stop_pose,
)
from gcs_planner.routing.site_scene import site_view
from gcs_planner.routing.viewpoints import camera_angles

SITES = Path(__file__).resolve().parents[1] / "configs" / "sites"


@pytest.fixture(scope="module")
def tower_view():
    return site_view(load_site(SITES / "single-tower.yaml"))


def _leg(view):
    """The first leg member of the tower, in ENU: (bottom, top, radius)."""
    tower = view.towers[0]
    leg = next(m for m in tower.model.members if m.role == "leg")
    ends = tower.to_world(np.array([leg.p0, leg.p1]))
    return ends[0], ends[1], leg.radius


def _looking(cam, target, kind="plate", extent=0.5) -> tuple[PhotoTarget, ShotPose]:
    heading, pitch = camera_angles(np.asarray(cam), np.asarray(target), 0.0)
    return (PhotoTarget("T1/test", kind, tuple(map(float, target)), extent),
            stop_pose(tuple(map(float, cam)), heading, pitch))


def test_a_target_behind_a_leg_is_occluded(tower_view) -> None:
    bottom, top, radius = _leg(tower_view)
    mid = bottom + 0.3 * (top - bottom)  # 3 m up a 10 m leg section
    centre = np.array([*tower_view.towers[0].xy, mid[2]])
    out = (mid - centre) * np.array([1.0, 1.0, 0.0])
    out /= np.linalg.norm(out)
    # the camera 6 m outside the leg, the target 1 m inside it, on one line through
    # the leg's axis: by hand the centre line passes 0 m from the axis (< its radius)
    cam, target = mid + 6.0 * out, mid - 1.0 * out
    j = judge_photo(DEFAULT_CAMERA, QualitySpec(), *_looking(cam, target), scene_sight(tower_view.scene))
    assert j.occluded and not j.usable and j.blocked_by == "tower steel (T1)"
    assert "line of sight blocked by tower steel (T1)" in j.reasons
    # the same target seen from 90 deg around, outside the tower's corner: clear of it
    side = np.cross(out, [0.0, 0.0, 1.0])
    j2 = judge_photo(DEFAULT_CAMERA, QualitySpec(), *_looking(mid + 6.0 * side + 6 * out, mid + 1.0 * out),
                     scene_sight(tower_view.scene))
    assert not j2.occluded and j2.blocked_by == ""


def test_a_target_above_the_ground_seen_from_below_it_is_occluded_by_the_ground(tower_view) -> None:
    x, y = tower_view.towers[0].xy
    x, y = x + 40.0, y + 40.0  # clear of the tower
    gz = float(tower_view.ground_z(x, y))
    target = (x, y, gz + 1.0)
    cam = (x + 5.0, y, gz - 2.0)  # under the ground, looking up at it
    j = judge_photo(DEFAULT_CAMERA, QualitySpec(), *_looking(cam, target), scene_sight(tower_view.scene))
    assert j.occluded and j.blocked_by == "the ground"


def test_sight_agrees_with_trimesh_ray_casting(tower_view) -> None:
    """FCL's thin-capsule line of sight against a ray cast on the scene's exported meshes
    (trimesh's prisms, Moller-Trumbore in numpy here), for 300 random lines through the
    tower; lines grazing a member (within 15 % of its radius: the prisms are octagons)
    are left out."""
    from gcs_planner.scene.export import object_meshes

    scene = tower_view.scene
    tris = np.concatenate([np.asarray(m.triangles) for name, m in object_meshes(scene).items()
                           if name != "ground"])
    rods = [p for p in scene.parts if getattr(p, "cls", "") == "tower"]
    a0 = np.array([r.p0 for r in rods])
    a1 = np.array([r.p1 for r in rods])
    rad = np.array([r.radius for r in rods])
    rng = np.random.default_rng(7)
    x, y = tower_view.towers[0].xy
    compared = hits = 0
    for _ in range(300):
        p = np.array([x, y, 0.0]) + rng.uniform([-12, -12, 2], [12, 12, 34])
        q = np.array([x, y, 0.0]) + rng.uniform([-4, -4, 2], [4, 4, 34])
        d = _segment_distances(p, q, a0, a1)
        if np.any(np.abs(d - rad) < 0.15 * rad):
            continue  # grazing: the prism and the cylinder may disagree
        by_mesh = _segment_hits_triangles(p, q, tris)
        by_fcl = bool([b for b in scene.sight_blockers(p, q) if b.cls == "tower"])
        assert by_fcl == by_mesh, (p, q)
        compared += 1
        hits += by_fcl
    assert compared >= 200 and 20 <= hits <= compared - 20  # both kinds of answer tested


def _segment_hits_triangles(p, q, tris: np.ndarray) -> bool:
    """True if segment p-q crosses any triangle (F, 3, 3): Moller-Trumbore, vectorised."""
    d = q - p
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    h = np.cross(d, e2)
    a = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(a) > 1e-12
    f = np.where(ok, 1.0 / np.where(ok, a, 1.0), 0.0)
    s = p - tris[:, 0]
    u = f * np.einsum("ij,ij->i", s, h)
    qv = np.cross(s, e1)
    v = f * (qv @ d)
    t = f * np.einsum("ij,ij->i", e2, qv)
    return bool(np.any(ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)))


def _segment_distances(p, q, a0, a1) -> np.ndarray:
    """Closest distance between segment p-q and each segment a0[i]-a1[i], exactly
    (Ericson, Real-Time Collision Detection, 5.1.9), vectorised."""
    d1, d2, r = q - p, a1 - a0, p - a0
    a, e = float(d1 @ d1), np.einsum("ij,ij->i", d2, d2)
    b, c, f = d2 @ d1, r @ d1, np.einsum("ij,ij->i", d2, r)
    denom = a * e - b * b
    s = np.where(denom > 1e-12, np.clip((b * f - c * e) / np.where(denom > 1e-12, denom, 1.0), 0, 1), 0.0)
    t = (b * s + f) / e
    low, high = t < 0, t > 1
    s = np.where(low, np.clip(-c / a, 0, 1), np.where(high, np.clip((b - c) / a, 0, 1), s))
    t = np.clip(t, 0, 1)
    return np.linalg.norm(p + s[:, None] * d1 - (a0 + t[:, None] * d2), axis=1)


def test_sight_lines_stop_short_of_the_target() -> None:
    target = PhotoTarget("x", "hanger_tower", (0.0, 10.0, 0.0), 0.5)
    lines = sight_lines(target, stop_pose((0.0, 0.0, 0.0), 0.0, 0.0))
    assert len(lines) == 5
    # the centre line ends 0.25 m (half the 0.5 m fitting) before the target
    assert np.linalg.norm(lines[0][1] - np.array([0.0, 9.75, 0.0])) < 1e-9
    whole = PhotoTarget("x", "whole", (0.0, 40.0, 0.0), 36.0)
    lines = sight_lines(whole, stop_pose((0.0, 0.0, 0.0), 0.0, 0.0))
    assert np.linalg.norm(lines[0][1] - np.array([0.0, 22.0, 0.0])) < 1e-9  # at the 18 m ball


def test_blur_of_a_moving_shot_is_judged() -> None:
    target = PhotoTarget("T1/x", "insulator", (0.0, 5.0, 0.0), 1.0)
    slow = dataclasses.replace(DEFAULT_CAMERA, exposure_s=0.01)
    moving = ShotPose((0.0, 0.0, 0.0), 0.0, 0.0, velocity=(2.0, 0.0, 0.0))
    j = judge_photo(slow, QualitySpec(), target, moving)
    # 2 m/s across the view at 1/100 s, 5 m away: 20 mm / 1.3706 mm = 14.6 px
    assert j.blur_px == pytest.approx(14.59, abs=0.01) and not j.usable
    assert j.reasons == ("blur 14.59 px > 1",)
    still = judge_photo(slow, QualitySpec(), target, stop_pose((0.0, 0.0, 0.0), 0.0, 0.0))
    assert still.usable and still.blur_px == 0.0


def test_wrong_heading_puts_the_target_out_of_frame() -> None:
    # 35 deg off: the centre at tan 35 / tan 36.87 = 0.934 of the half-frame, its
    # 0.25 m half-extent 0.0762 more at 5 m (0.25 / 5 / 0.75 / cos^2 35 ~ 0.0994; a
    # point's image moves faster off-axis): past 1
    target = PhotoTarget("T1/x", "plate", (0.0, 5.0, 0.0), 0.5)
    j = judge_photo(DEFAULT_CAMERA, QualitySpec(), target, stop_pose((0.0, 0.0, 0.0), 35.0, 0.0))
    assert not j.in_frame and not j.usable and j.reasons[0].startswith("target reaches 1.01")


# --- a plan -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def single_tower_plan():
    # stop mode: every shot held still (blur 0); moving shots are judged in test_capture.py
    site = load_site(SITES / "single-tower.yaml")
    return plan_site(dataclasses.replace(site, inspection=dataclasses.replace(
        site.inspection, capture="stop")))


def test_every_planned_photo_is_judged_and_usable(single_tower_plan) -> None:
    pq = single_tower_plan.summary["photo_quality"]
    assert pq["photos"] == len(single_tower_plan.route.viewpoints) == 48
    assert pq["usable"] == 48 and pq["occluded"] == 0 and pq["capture"] == "stop"
    assert pq["camera"]["name"] == "one-inch-20mp"
    for p in pq["photo_points"]:
        assert p["usable"] and p["gsd_mm"] <= p["max_gsd_mm"] and p["blur_px"] == 0.0
    # the whole tower stands back until its 36 m fit the 53.13 deg short side with 5 %
    # margins and the placing slack of 0.05: 18 / (0.85 tan 26.565 deg) = 42.35 m (was
    # 28.3 m at a fixed 70 deg)
    whole = [v for v in single_tower_plan.route.viewpoints if v.kind == "whole"]
    assert all(v.standoff == pytest.approx(42.35, abs=0.3) for v in whole)


def test_an_unreachable_gsd_drops_the_viewpoint_with_a_line(single_tower_plan) -> None:
    site = load_site(SITES / "single-tower.yaml")
    strict = QualitySpec(max_gsd_mm=(("default", 5.0), ("plate", 1.0)))
    out = plan_site(dataclasses.replace(site, inspection=dataclasses.replace(  # the plate and a kept kind
        site.inspection, quality=strict, targets=("plate", "head"))))
    dropped = out.summary["photo_quality"]["viewpoints_dropped"]
    # 1 mm/px needs <= 3.65 m, 3.54 m with the 3 % slack; the plate's nearest free
    # point is ~7 m out
    assert any(d.startswith("T1/plate: no usable photo within 3.5 m (GSD)") and "GSD 1.9" in d
               for d in dropped), dropped
    assert "T1/plate" not in {v.label for v in out.route.viewpoints}
    assert out.summary["photo_quality"]["usable"] == out.summary["photo_quality"]["photos"]


def test_a_target_too_big_for_the_gsd_is_dropped_with_why() -> None:
    site = load_site(SITES / "single-tower.yaml")
    strict = QualitySpec(max_gsd_mm=(("default", 5.0), ("whole", 5.0)))
    out = plan_site(dataclasses.replace(site, inspection=dataclasses.replace(  # whole and a kept kind
        site.inspection, quality=strict, targets=("whole", "plate"))))
    dropped = out.summary["photo_quality"]["viewpoints_dropped"]
    # 42.35 m to fit (above); 5 mm/px: 18.24 m, less the 3 % slack 17.7 m
    assert any(d.startswith("T1/whole#1: its 36 m fit the frame of one-inch-20mp from 42.4 m, "
                            "but 5 mm/px needs at most 17.7 m") for d in dropped), dropped


def test_photo_quality_is_off_the_geometry_by_hand(single_tower_plan) -> None:
    """Each photo point's GSD is its camera-target distance x 2.4123 um / 8.8 mm."""
    for vp, p in zip(single_tower_plan.route.viewpoints,
                     single_tower_plan.summary["photo_quality"]["photo_points"]):
        d = math.dist(vp.position, vp.target_point)
        assert p["label"] == vp.label
        assert p["gsd_mm"] == pytest.approx(d * 1000 * (13.2 / 5472) / 8.8, abs=2e-3)

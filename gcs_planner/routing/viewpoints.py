"""Viewpoints per tower: where the camera goes for each inspection target.

For every target of a tower model (filtered by ``site.inspection.targets``, a list of
target kinds; empty means every target) and every one of its view directions, the
camera is put at ``point + standoff * view_dir`` (tower frame) and transformed to the
site's ENU frame. The camera looks at the target: heading in degrees clockwise from
north, gimbal pitch negative when looking down.

Standoff: ``site.inspection.standoff`` (default 5 m) for every target except the
``"whole"`` target, whose camera must see the whole tower: it stands back far enough
for the target's extent (the tower height) to fit a vertical field of view of
:data:`WHOLE_TOWER_VFOV_DEG` (70 degrees, a typical inspection camera at 1x zoom) with
:data:`WHOLE_TOWER_FRAMING` (10 %) of margin: ``d = 1.1 * (extent / 2) / tan(35 deg)``.

A camera position that is inside an inflated obstacle (``checker.point_free`` false
for the UAV radius) or lower than ``ground_z + safety.ground_clearance`` is moved
outward along its view ray in :data:`RELOCATE_STEP` (0.25 m) steps up to three times
the standoff; when no such point is free the viewpoint is dropped with a warning that
names it ("T3/insulator_A_ahead: no free point within 15 m").

Photo quality (:class:`PhotoRules`, when the placement rules carry one): the camera
(``uav.camera``) and what a usable photo is (``inspection.quality``) bound the distance
to each target: at least the distance at which its extent fits the frame with its
margin (:func:`~gcs_planner.routing.photo_quality.distance_to_fit`; this is what stands
the ``"whole"`` camera back, and the head and body ones), at most the distance at which
the GSD meets its kind's bound (:func:`~gcs_planner.routing.photo_quality.distance_for_gsd`).
A point must then also give a usable photo from there (:func:`~gcs_planner.routing.photo_check.judge_photo`:
in frame, line of sight clear, GSD); the search goes out along the ray up to the GSD's
distance, then along raised rays (other heights), then around the target by
:data:`AROUND_STEPS_DEG` (other sides). A target whose bounds cannot both hold, or that
no allowed point sees usably, is dropped with the reason.

Gimbal range (``uav.gimbal_pitch_min`` / ``_max``, default -90..+20 deg, ArduPilot's
MNT1_PITCH_MIN/MAX defaults): a view ray that would make the camera look up more than
the gimbal can is raised, before any search, to the steepest look-up angle the gimbal
reaches (the camera goes higher, on the same side of the target); one that would look
down more than it can is lowered likewise. Pitches are never clamped: the camera is
moved so the pitch it needs is in range, and a target that no free point in range can
see is dropped with a reason naming the range.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

import numpy as np

from gcs_planner.config import CameraSpec, InspectionParams, QualitySpec
from gcs_planner.geo import bearing_deg, wrap_360
from gcs_planner.routing import photo_quality as pq
from gcs_planner.routing.photo_check import PhotoTarget, Sight, judge_photo, stop_pose
from gcs_planner.routing.route import Viewpoint
from gcs_planner.towers.model import Target, TowerModel
from gcs_planner.types import CollisionChecker, Points, Vec3

#: deg, the vertical field of view the "whole" target must fit into.
WHOLE_TOWER_VFOV_DEG = 70.0
#: framing margin on the whole-tower standoff (1.1: 10 % around the tower).
WHOLE_TOWER_FRAMING = 1.1
#: m, step along the view ray when a viewpoint must be moved out of an obstacle.
RELOCATE_STEP = 0.25
#: the farthest a viewpoint may be moved, in multiples of its standoff.
RELOCATE_MAX_FACTOR = 3.0
#: deg: when no point along the view ray is free, the ray is raised by these angles
#: in turn (the camera looks down at the target instead): a number plate 2.5 m up
#: cannot be seen level from a height the ground margin allows.
RAISE_STEPS_DEG = (15.0, 30.0, 45.0, 60.0)
#: deg kept inside the gimbal's limits when a ray is turned to fit them (the pitch is
#: stored rounded to 1e-6 deg; this keeps it strictly in range)
GIMBAL_MARGIN_DEG = 1e-3
#: deg: when no point on the raised rays gives a usable photo, the ray is turned around
#: the target (about the vertical) by these angles in turn: the other side of a leg
AROUND_STEPS_DEG = (20.0, -20.0, 40.0, -40.0, 60.0, -60.0, 90.0, -90.0)

#: m: the most a point stands back for a photo on the move (an insulator string's
#: point 0.55 m; a cross-arm head's 4.2 m would add two 40 m transits: it stops instead)
MOVING_FIT_EXTRA_M = 1.5

GroundZ = Callable[[float, float], float]
ToWorld = Callable[[Points], Points]


@dataclass(frozen=True)
class PhotoRules:
    """What the photo from a camera position must be: the camera, the bounds, the scene.

    A point is placed with slack on the bounds, so the photo stays usable when the
    vehicle holds a little off the point: the target must fit the frame less
    ``frame_slack`` more of the half-frame (0.05: 1.3 deg of pitch or 1.8 deg of yaw
    with the default camera) and the GSD be met ``gsd_slack`` closer (3 %: 0.2 m at
    7 m). The judgement of the plan and of the flight uses the bounds themselves.
    """

    camera: CameraSpec
    quality: QualitySpec
    sight: Sight | None = None  #: line-of-sight test (None: occlusion not checked)
    frame_slack: float = 0.05  #: of the half-frame, kept free on top of the margin
    gsd_slack: float = 0.03  #: fraction of the GSD's distance kept in hand
    #: of the half-frame, kept free for a photo taken on the move (the camera's attitude
    #: is off by a few degrees at a pass): a point stands back to frame its target with
    #: it where the GSD allows and it is at most :data:`MOVING_FIT_EXTRA_M` farther
    #: (:func:`standoff_for`; a larger target is photographed still); 0: still photos only
    moving_slack: float = 0.0

    @property
    def placing(self) -> QualitySpec:
        """The bounds a point is placed by: the quality's, with the slack."""
        q = self.quality
        table = tuple((k, v / (1.0 + self.gsd_slack)) for k, v in q.max_gsd_mm)
        return dataclasses.replace(q, max_gsd_mm=table,
                                   frame_margin=q.frame_margin + self.frame_slack / 2.0)

    def distance_range(self, kind: str, extent: float) -> tuple[float, float]:
        """(nearest distance the target fits the frame, farthest the GSD allows), m, with
        the slack."""
        q = self.placing
        near = pq.distance_to_fit(self.camera, extent, q.frame_margin)
        far = pq.distance_for_gsd(self.camera, q.max_gsd_for(kind))
        return near, far

    def why_not(self, cam: Vec3, target: PhotoTarget) -> str | None:
        """None if a still camera at ``cam`` looking at the target takes a usable photo
        (with the slack), else the first reason it does not."""
        heading, pitch = camera_angles(cam, np.asarray(target.point, float), 0.0)
        j = judge_photo(self.camera, self.placing, target, stop_pose(tuple(cam), heading, pitch),
                        self.sight)
        return None if j.usable else j.reasons[0]


@dataclass(frozen=True)
class PlacementRules:
    """Where a camera may be: the checker, the UAV size and the lowest allowed height."""

    checker: CollisionChecker
    uav_radius: float  #: m, sphere radius used with ``checker.point_free``
    ground_z: GroundZ  #: ENU z of the ground at (x, y)
    ground_clearance: float  #: m, minimum height above the ground
    #: deg, the gimbal pitch range (negative down) a camera position must respect
    pitch_range: tuple[float, float] = (-90.0, 20.0)
    #: the photo a camera position must give (None: no quality judgement)
    photo: PhotoRules | None = None

    def allowed(self, p: Vec3) -> bool:
        """True if a camera at ``p`` is free and high enough."""
        if p[2] < self.ground_z(float(p[0]), float(p[1])) + self.ground_clearance:
            return False
        return bool(self.checker.point_free(p, self.uav_radius))


@dataclass(frozen=True)
class TowerViewpoints:
    """The viewpoints of one tower, and the ones that had to be dropped (with why)."""

    tower_id: str
    viewpoints: tuple[Viewpoint, ...]
    dropped: tuple[str, ...]  #: "T3/insulator_A_ahead: no free point within 15 m"
    moved: tuple[str, ...] = ()  #: "T3/head_back: moved 1.5 m out of an obstacle"


def standoff_for(target: Target, params: InspectionParams,
                 photo: PhotoRules | None = None) -> float:
    """Camera distance from ``target`` (m): the configured standoff, or farther when the
    target's extent needs it to fit the frame (with ``photo``: the camera's; without:
    whole-tower framing in :data:`WHOLE_TOWER_VFOV_DEG`)."""
    if photo is not None:
        near, far = photo.distance_range(target.kind, target.extent)
        if photo.moving_slack > 0.0:
            margin = photo.quality.frame_margin + photo.moving_slack / 2.0 + 0.005  # + rounding
            moving = pq.distance_to_fit(photo.camera, target.extent, margin)
            if moving <= far and moving <= max(near, params.standoff) + MOVING_FIT_EXTRA_M:
                near = moving
        return max(params.standoff, near)
    if target.kind != "whole":
        return params.standoff
    half_fov = math.radians(WHOLE_TOWER_VFOV_DEG) / 2.0
    framing = WHOLE_TOWER_FRAMING * (target.extent / 2.0) / math.tan(half_fov)
    return max(params.standoff, framing)


def select_targets(model: TowerModel, kinds: Sequence[str]) -> tuple[Target, ...]:
    """The model's targets whose kind is in ``kinds`` (all of them when empty)."""
    if not kinds:
        return tuple(model.targets)
    wanted = set(kinds)
    return tuple(t for t in model.targets if t.kind in wanted)


def camera_angles(camera: Vec3, target: Vec3, fallback_heading: float) -> tuple[float, float]:
    """Heading (deg cw from north) and gimbal pitch (deg, negative down) from camera to target.

    A camera straight above or below its target has no horizontal direction: it keeps
    ``fallback_heading`` (the tower's line heading).
    """
    d = np.asarray(target, float) - np.asarray(camera, float)
    horizontal = math.hypot(d[0], d[1])
    heading = fallback_heading if horizontal < 1e-6 else bearing_deg(camera, target)
    pitch = math.degrees(math.atan2(d[2], horizontal))
    return wrap_360(round(heading, 6)), round(pitch, 6)


Accept = Callable[[Vec3], "str | None"]


def relocate(
    start: Vec3, direction: Vec3, standoff: float, rules: PlacementRules,
    max_distance: float | None = None, accept: Accept | None = None,
) -> Vec3 | None:
    """The first allowed point from ``start`` outward along ``direction``, or None.

    Searches ``start + k * RELOCATE_STEP * direction`` for k = 0, 1, ... up to a
    distance of ``RELOCATE_MAX_FACTOR * standoff`` from the target (or
    ``max_distance`` beyond ``start``'s standoff, when given: the GSD's bound). With
    ``accept``, a point must also give a usable photo (``accept`` returns None).
    """
    extra = (RELOCATE_MAX_FACTOR - 1.0) * standoff
    if max_distance is not None:
        extra = min(extra, max_distance - standoff)
    steps = int(math.floor(extra / RELOCATE_STEP + 1e-9)) if extra >= 0 else -1
    for k in range(steps + 1):
        p = start + k * RELOCATE_STEP * direction
        if rules.allowed(p) and (accept is None or accept(p) is None):
            return p
    return None


def elevation_deg(direction: Vec3) -> float:
    """Elevation of a unit vector above the horizontal plane (deg)."""
    return math.degrees(math.asin(max(-1.0, min(1.0, float(direction[2])))))


def raised_direction(direction: Vec3, degrees: float) -> Vec3 | None:
    """``direction`` turned ``degrees`` up toward +z in its vertical plane (None past 85 deg
    either way, and for a vertical ``direction``, which has no vertical plane)."""
    horizontal = np.array([direction[0], direction[1], 0.0])
    norm = float(np.linalg.norm(horizontal))
    if norm < 1e-9:
        return None
    elevation = math.radians(elevation_deg(direction) + degrees)
    if abs(elevation) > math.radians(85.0):
        return None
    return math.cos(elevation) * horizontal / norm + np.array([0.0, 0.0, math.sin(elevation)])


def gimbal_turn(direction: Vec3, pitch_range: tuple[float, float]) -> float | None:
    """Degrees to raise (> 0) or lower (< 0) a view ray so the camera's pitch fits.

    The ray runs from the target to the camera, so the camera's pitch is minus the ray's
    elevation. 0 when it fits already; None when no turn fits (a vertical ray).
    """
    lo, hi = pitch_range
    e = elevation_deg(direction)
    if -hi <= e <= -lo:
        return 0.0
    turn = (-hi + GIMBAL_MARGIN_DEG - e) if e < -hi else (-lo - GIMBAL_MARGIN_DEG - e)
    return turn if raised_direction(direction, turn) is not None else None


def around_direction(direction: Vec3, degrees: float) -> Vec3:
    """``direction`` turned ``degrees`` about the vertical (clockwise seen from above)."""
    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)
    x, y, z = (float(v) for v in direction)
    return np.array([c * x + s * y, -s * x + c * y, z])


def place_camera(
    point: Vec3, direction: Vec3, standoff: float, rules: PlacementRules,
    max_distance: float | None = None, accept: Accept | None = None,
) -> tuple[Vec3 | None, float]:
    """The camera position for a target and the angle its view ray was raised by.

    The ray is first turned into the gimbal's range (:func:`gimbal_turn`), then searched
    along (:func:`relocate`, with ``max_distance`` and ``accept``), then along rays
    raised by :data:`RAISE_STEPS_DEG` while the pitch stays in range; (None, 0) if none
    has an allowed point.
    """
    fit = gimbal_turn(direction, rules.pitch_range)
    if fit is None:
        return None, 0.0
    base = raised_direction(direction, fit) if fit else direction
    for degrees in (0.0, *RAISE_STEPS_DEG):
        d = base if degrees == 0.0 else raised_direction(base, degrees)
        if d is None or -elevation_deg(d) < rules.pitch_range[0]:
            break
        cam = relocate(point + standoff * d, d, standoff, rules, max_distance, accept)
        if cam is not None:
            return cam, fit + degrees
    return None, 0.0


def place_usable(
    point: Vec3, direction: Vec3, standoff: float, rules: PlacementRules,
    max_distance: float, accept: Accept,
) -> tuple[Vec3 | None, float, float]:
    """(position, raised, around): :func:`place_camera` with a photo judgement, on the
    view ray and then on the rays turned around the target by :data:`AROUND_STEPS_DEG`
    (``around`` is that turn, deg; (None, 0, 0) when no ray has a usable point)."""
    for around in (0.0, *AROUND_STEPS_DEG):
        ray = direction if around == 0.0 else around_direction(direction, around)
        cam, raised = place_camera(point, ray, standoff, rules, max_distance, accept)
        if cam is not None:
            return cam, raised, around
    return None, 0.0, 0.0


def _world_dirs(to_world: ToWorld, point: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Rotate tower-frame unit vectors to ENU through ``to_world`` (differences of points)."""
    base = to_world(point[None, :])[0]
    tips = to_world(point[None, :] + dirs)
    out = tips - base
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _view_label(target: Target, index: int) -> str:
    """Target name, with a suffix when a target has several view directions."""
    return target.name if len(target.view_dirs) == 1 else f"{target.name}#{index + 1}"


def tower_viewpoints(
    tower_id: str,
    model: TowerModel,
    to_world: ToWorld,
    tower_heading: float,
    params: InspectionParams,
    rules: PlacementRules,
) -> TowerViewpoints:
    """All viewpoints of one placed tower (ENU), moved out of obstacles or dropped.

    Parameters
    ----------
    tower_id : the tower's id, used in labels ("T3/head").
    model : the tower's model (tower frame).
    to_world : maps (N, 3) tower-frame points to ENU.
    tower_heading : deg cw from north, fallback camera heading for vertical views.
    params : the site's inspection parameters (standoff, kinds, hold time).
    rules : where a camera may be.
    """
    kept: list[Viewpoint] = []
    dropped: list[str] = []
    moved: list[str] = []
    for target in select_targets(model, params.targets):
        point_t = np.asarray(target.point, float)
        point_w = to_world(point_t[None, :])[0]
        dirs_w = _world_dirs(to_world, point_t, np.asarray(target.view_dirs, float))
        standoff = standoff_for(target, params, rules.photo)
        for i, direction in enumerate(dirs_w):
            label = f"{tower_id}/{_view_label(target, i)}"
            cam, why = _place_view(label, target, point_w, direction, standoff, rules)
            if cam is None:
                dropped.append(f"{label}: {why}")
                continue
            if why:
                moved.append(f"{label}: {why}")
            kept.append(_viewpoint(tower_id, target, i, cam, point_w, tower_heading, params))
    return TowerViewpoints(tower_id, tuple(kept), tuple(dropped), tuple(moved))


def _place_view(label: str, target: Target, point_w: Vec3, direction: Vec3, standoff: float,
                rules: PlacementRules) -> tuple[Vec3 | None, str]:
    """(camera position, how it was moved) or (None, why it was dropped)."""
    wanted = point_w + standoff * direction
    photo = rules.photo
    around = 0.0
    if photo is None:
        cam, raised = place_camera(point_w, direction, standoff, rules)
    else:
        near, far = photo.distance_range(target.kind, target.extent)
        if near > far:
            return None, (f"its {target.extent:g} m fit the frame of {photo.camera.name} from "
                          f"{near:.1f} m, but {photo.quality.max_gsd_for(target.kind):g} mm/px "
                          f"needs at most {far:.1f} m")
        subject = PhotoTarget(label, target.kind, tuple(float(v) for v in point_w), target.extent)
        cam, raised, around = place_usable(point_w, direction, standoff, rules, far,
                                           lambda p: photo.why_not(p, subject))
        if cam is None:
            return None, _unusable_reason(point_w, direction, standoff, rules, photo, subject, far)
    if cam is None:
        far = RELOCATE_MAX_FACTOR * standoff
        lo, hi = rules.pitch_range
        return None, (f"no free point within {far:g} m with gimbal pitch in {lo:+g}..{hi:+g} deg, "
                      f"even looking down from up to {RAISE_STEPS_DEG[-1]:g} deg higher")
    turned = f"view ray turned {around:+g} deg around the target for a usable photo" if around else ""
    if raised:
        ray = around_direction(direction, around) if around else direction
        why = (f"gimbal range {rules.pitch_range[0]:+g}..{rules.pitch_range[1]:+g} deg"
               if gimbal_turn(ray, rules.pitch_range) else "looks down at the target")
        up = f"{raised:+.1f} deg ({why})"
        return cam, f"{turned} and {up}" if turned else f"view ray turned {up}"
    if turned:
        return cam, turned
    shift = float(np.linalg.norm(cam - wanted))
    return cam, (f"moved {shift:g} m out along its view ray" if shift > 0 else "")


def _unusable_reason(point_w: Vec3, direction: Vec3, standoff: float, rules: PlacementRules,
                     photo: PhotoRules, subject: PhotoTarget, far: float) -> str:
    """Why no allowed point gives a usable photo: what the nearest allowed one lacks."""
    cam, _ = place_camera(point_w, direction, standoff, rules)
    reach = min(far, RELOCATE_MAX_FACTOR * standoff)
    bound = "GSD" if far <= RELOCATE_MAX_FACTOR * standoff else f"{RELOCATE_MAX_FACTOR:g} x standoff"
    tried = (f"within {reach:.1f} m ({bound}), at other heights and up to "
             f"{max(AROUND_STEPS_DEG):g} deg around")
    if cam is None:
        lo, hi = rules.pitch_range
        return f"no free point {tried} with gimbal pitch in {lo:+g}..{hi:+g} deg"
    d = float(np.linalg.norm(cam - point_w))
    return f"no usable photo {tried}; the nearest free point ({d:.1f} m): {photo.why_not(cam, subject)}"


def _viewpoint(
    tower_id: str,
    target: Target,
    index: int,
    cam: Vec3,
    point_w: Vec3,
    tower_heading: float,
    params: InspectionParams,
) -> Viewpoint:
    heading, pitch = camera_angles(cam, point_w, tower_heading)
    return Viewpoint(
        tower_id=tower_id,
        target=_view_label(target, index),
        kind=target.kind,
        position=_rounded(cam),
        target_point=_rounded(point_w),
        heading_deg=heading,
        gimbal_pitch_deg=pitch,
        standoff=round(float(np.linalg.norm(cam - point_w)), 6),
        hold_s=params.hold_time,
        photo=True,
        target_extent=float(target.extent),
    )


def _rounded(p: Iterable[float]) -> tuple[float, float, float]:
    """Round to the micrometre so golden files do not flicker in the last bits."""
    x, y, z = (round(float(v), 6) for v in p)
    return (x, y, z)

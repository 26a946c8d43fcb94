"""Site -> scene -> viewpoints -> route -> mission: the one entry point for ``plan``.

:func:`plan_site` does everything in memory and raises
:class:`~gcs_planner.errors.PlanningError` before anything is written;
:func:`write_plan_outputs` then writes ``mission.plan``, ``mission.waypoints``,
``mission.geojson``, ``summary.json``, ``scene.json`` (what reports draw of the site:
:mod:`gcs_planner.report.scene_file`) and the report into a temporary folder next to the
output folder and swaps it into place (:mod:`gcs_planner.outdir`), so a failed or
interrupted run leaves the previous folder whole.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from gcs_planner.app.capture import (
    PASS_FRAME_SLACK,
    capture_mission,
    capture_mode,
    shot_pose_of,
    viewpoint_order,
)
from gcs_planner.autopilot import Autopilot
from gcs_planner.mission.capture import CaptureMode
from gcs_planner.app.crew_warnings import crew_warnings
from gcs_planner.config import Site
from gcs_planner.errors import PlanFailure, PlanningError
from gcs_planner.fileio import json_text
from gcs_planner.mission import write_mission_files
from gcs_planner.mission.energy_plan import SUMMARY_KEY as ENERGY_KEY
from gcs_planner.mission.sortie_energy import energy_plan, nav_params
from gcs_planner.mission.summary import build_summary
from gcs_planner.mission.wpml import write_wpml_kmz
from gcs_planner.outdir import output_folder
from gcs_planner.planning.presets import planner_for
from gcs_planner.progress import progress_bar
from gcs_planner.report.scene_file import write_scene_file
from gcs_planner.report.scene_geometry import scene_geometry
from gcs_planner.routing.altitude_band import LimitedChecker
from gcs_planner.routing.check import LimitSpec
from gcs_planner.routing.legs import LegSpace
from gcs_planner.routing.photo_check import judge_viewpoints, photo_summary, scene_sight
from gcs_planner.routing.route import Route
from gcs_planner.routing.site_scene import SiteView, site_view
from gcs_planner.routing.stitch import RoutePlan, RouteRequest, TowerStops, plan_route
from gcs_planner.routing.takeoff import with_takeoff_spot
from gcs_planner.routing.viewpoints import (
    PhotoRules,
    PlacementRules,
    TowerViewpoints,
    tower_viewpoints,
)

SUMMARY_FILE = "summary.json"


@dataclass(frozen=True)
class PlanOutput:
    """Everything a plan run produced, in memory."""

    site: Site
    autopilot: str
    route: Route
    mission: Any  #: gcs_planner.mission.Mission
    summary: dict[str, Any]
    warnings: tuple[str, ...] = ()
    plan: RoutePlan | None = field(default=None, repr=False)
    #: how each photo is taken (gcs_planner.mission.capture.CapturePlan); the DJI export follows it
    capture: Any = field(default=None, repr=False)


def plan_site(
    site: Site,
    *,
    autopilot: str = "ardupilot",
    planner: str | None = None,
    seed: int | None = None,
    progress: bool = False,
) -> PlanOutput:
    """Plan the inspection mission of ``site`` (PlanningError if any part fails).

    ``planner`` and ``seed`` default to the site's ``planner.planner`` and
    ``planner.seed``. ``progress`` shows tqdm bars (towers, legs) on stderr.
    """

    t0 = time.perf_counter()
    name = planner or site.planner.planner
    seed = site.planner.seed if seed is None else seed
    if autopilot != Autopilot.ARDUPILOT and capture_mode(site) is CaptureMode.AUTO:
        # PX4 missions are written stop and shoot (mission.flavours.moves): order and
        # place the viewpoints for that, as "stop" does
        site = replace(site, inspection=replace(site.inspection, capture=CaptureMode.STOP.value))
    view = site_view(site)
    site, moved = with_takeoff_spot(site, view)
    if moved:
        view = site_view(site)  # the frame's origin moved with home
    t_scene = time.perf_counter()
    per_tower = all_viewpoints(site, view, progress)
    t_vp = time.perf_counter()
    plan = plan_route(_request(site, view, per_tower), _space(site, view, name), seed,
                      _bar("legs", progress))
    t_route = time.perf_counter()
    mission, capture, capture_summary = capture_mission(site, plan.route, autopilot,
                                                        _photo_rules(site, view).sight)
    timing = _timing(plan, t0, t_scene, t_vp, t_route, time.perf_counter())
    summary = build_summary(site.name, autopilot, name, seed, plan.route,
                            [t.tower_id for t in per_tower], _leg_stats(plan), timing, mission,
                            params=nav_params(site.uav))
    summary["capture"] = capture_summary
    summary["home"] = {"lat": site.home.lat, "lon": site.home.lon, "alt": site.home.alt}
    summary["terrain"] = ("interpolated" if site.terrain.dem is None
                          else {"dem": Path(site.terrain.dem).name})
    summary["gimbal"] = {"pitch_range_deg": [site.uav.gimbal_pitch_min, site.uav.gimbal_pitch_max],
                         "viewpoints_moved_into_range": sum(
                             "gimbal range" in m for t in per_tower for m in t.moved)}
    summary["site_file"] = Path(site.source).name  # a name, not a path: golden files stay portable
    # the powers the mission's energy is estimated with, and the energy itself, computed once
    # here: `fly FOLDER` checks and watches the battery with these numbers
    summary["uav_battery"] = asdict(site.uav.battery)
    summary[ENERGY_KEY] = energy_plan(mission, site.uav, site.wind).to_json()
    summary["photo_quality"] = _photo_quality(site, view, plan.route, per_tower,
                                              shot_pose_of(plan.route, capture), capture.mode.value)
    crew = crew_warnings(site, mission, plan.route)
    summary["warnings"] = list(crew)  # the index and the report show them where the crew looks
    warnings = ((moved,) if moved else ()) + tuple(d for t in per_tower for d in t.dropped) + \
        tuple(w for w in crew if not w.startswith("photos:"))  # the dropped ones are listed above
    return PlanOutput(site, autopilot, plan.route, mission, summary, warnings, plan, capture)


def _photo_rules(site: Site, view: SiteView) -> PhotoRules:
    """The camera, the quality bounds and the scene's line-of-sight test."""
    sight = scene_sight(view.scene) if view.scene is not None else None
    moving = PASS_FRAME_SLACK if capture_mode(site) is not CaptureMode.STOP else 0.0
    return PhotoRules(site.uav.camera, site.inspection.quality, sight, moving_slack=moving)


def _photo_quality(site: Site, view: SiteView, route: Route,
                   per_tower: list[TowerViewpoints], pose_of: Any = None,
                   mode: str = "stop") -> dict[str, Any]:
    """summary.json's ``photo_quality``: every photo point judged as planned (``pose_of``:
    the pose at each shot under the capture plan; None: still, as stop and shoot;
    ``mode``: the capture plan's mode)."""
    rules = _photo_rules(site, view)
    judged = judge_viewpoints(route.viewpoints, rules.camera, rules.quality, rules.sight, pose_of)
    out = photo_summary(route.viewpoints, judged, rules.camera, rules.quality, mode)
    out["viewpoints_moved"] = [m for t in per_tower for m in t.moved]
    out["viewpoints_dropped"] = [d for t in per_tower for d in t.dropped]
    return out


def all_viewpoints(site: Site, view: SiteView, progress: bool) -> list[TowerViewpoints]:
    """Viewpoints of every tower in flight order; PlanningError if a tower has none left."""
    rules = PlacementRules(view.checker, site.uav.radius, view.ground_z,
                           site.safety.ground_clearance,
                           (site.uav.gimbal_pitch_min, site.uav.gimbal_pitch_max),
                           _photo_rules(site, view))
    out = []
    chosen = set(site.inspection.towers)
    for tower in _bar("towers", progress)(iter(view.towers), len(view.towers)):
        if chosen and tower.id not in chosen:  # context only: an obstacle, crossed
            out.append(TowerViewpoints(tower.id, (), (), ()))
            continue
        tv = tower_viewpoints(tower.id, tower.model, tower.to_world, tower.heading,
                              site.inspection, rules)
        if not tv.viewpoints and tv.dropped:
            raise PlanningError(
                f"{tower.id}: every viewpoint is unreachable ({'; '.join(tv.dropped)})",
                PlanFailure.NO_VIEWPOINT,
            )
        out.append(tv)
    return out


def _request(site: Site, view: SiteView, per_tower: list[TowerViewpoints]) -> RouteRequest:
    alts = [t.ground_alt for t in site.towers]
    return RouteRequest(
        frame=view.frame,
        towers=tuple(
            TowerStops(t.id, t.xy, t.top_z, tv.viewpoints) for t, tv in zip(view.towers, per_tower)
        ),
        conductor_tops=view.conductor_tops,
        transit_clearance=site.inspection.transit_clearance,
        tower_margin=site.safety.tower_margin,
        uav_radius=site.uav.radius,
        cruise_speed=site.uav.cruise_speed,
        fence_margin=site.safety.geofence_margin,
        ground_alt_spread=float(max(alts) - min(alts)) if alts else 0.0,
        limits=_limits(site, view),
        dropped=tuple(d for tv in per_tower for d in tv.dropped),
        order=viewpoint_order(site, _photo_rules(site, view).sight),
    )


def _limits(site: Site, view: SiteView) -> LimitSpec:
    return LimitSpec(view.ground_z, site.safety.ground_clearance, site.safety.max_altitude_agl,
                     np.radians(site.planner.max_heading_angle) / 2.0)


def _space(site: Site, view: SiteView, planner_name: str) -> LegSpace:
    try:
        planner = planner_for(planner_name, site.planner)
    except ValueError as exc:
        raise PlanningError(f"planner {planner_name}: {exc}", PlanFailure.PLANNER_SETTINGS) from None
    limited = LimitedChecker(view.checker, view.ground_z, site.safety.ground_clearance,
                             site.safety.max_altitude_agl)
    return LegSpace(
        checker=limited,
        uav_radius=site.uav.radius,
        bounds_min=np.asarray(view.bounds_min, float),
        bounds_max=np.asarray(view.bounds_max, float),
        floor_z=view.floor_z + site.safety.ground_clearance,
        planner=planner,
        params=site.planner,
        simplify=view.simplify,
    )


def _leg_stats(plan: RoutePlan) -> list[dict[str, Any]]:
    return [
        {"step_m": p.step, "attempts": p.attempts, "nodes": p.stats.nodes,
         "iterations": p.stats.iterations, "recheck_samples": c.samples}
        for p, c in zip(plan.planned, plan.checks)
    ]


def _timing(plan: RoutePlan, t0: float, t1: float, t2: float, t3: float, t4: float) -> dict:
    planning = sum(p.time_s for p in plan.planned)
    checking = sum(c.time_s for c in plan.checks)
    return {
        "total_s": t4 - t0, "scene_s": t1 - t0, "viewpoints_s": t2 - t1,
        "planning_s": planning, "checking_s": checking,
        "routing_other_s": (t3 - t2) - planning - checking, "mission_s": t4 - t3,
    }


def _bar(desc: str, enabled: bool):
    """A wrapper (iterator, total) -> iterator drawing a tqdm bar on stderr when enabled."""

    def wrap(it: Iterator, total: int) -> Iterator:
        if not enabled:
            return it
        return iter(progress_bar(it, total=total, desc=desc, file=sys.stderr, leave=False))

    return wrap


def write_plan_outputs(output: PlanOutput, out_dir: str | os.PathLike, *, dji_kmz: Any = None,
                       force: bool = False, finish: Callable[[Path], None] | None = None,
                       lock: bool = True) -> Path:
    """Write the mission files, summary.json and scene.json into ``out_dir``, old-whole or new-whole.

    ``dji_kmz`` (a :class:`~gcs_planner.mission.wpml.WpmlOptions`) also writes the route
    as ``mission.kmz`` for DJI Pilot 2. ``finish(stage)`` adds more files (the report)
    before the folder is published, so an interrupt at any point leaves the previous
    complete folder (see :mod:`gcs_planner.outdir`). A non-empty folder that is not one of
    our outputs is refused unless ``force``; ``lock=False`` when the caller already holds
    the folder's lock.
    """

    out = Path(out_dir)
    with output_folder(out, "plan", force=force, lock=lock) as stage:
        write_mission_files(output.mission, stage, route=output.route)
        if dji_kmz is not None:
            if output.capture is not None and not isinstance(dji_kmz, bool):
                dji_kmz = replace(dji_kmz, passes=tuple((s.label, s.speed) for s in output.capture.shots
                                                        if not s.stop and output.capture.mode.value != "stop"))
            write_wpml_kmz(output.route, stage / "mission.kmz", dji_kmz)
        text = json_text(output.summary, indent=2, sort_keys=False)  # no Infinity (not JSON)
        (stage / SUMMARY_FILE).write_text(text, encoding="utf-8")
        # the site as planned (a batch slice, a moved home): reports need no site file
        write_scene_file(scene_geometry(output.site, output.route.frame), output.route.frame, stage)
        if finish is not None:
            finish(stage)
    return out

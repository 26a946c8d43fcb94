"""plan_site end to end on the single-tower site (small target subsets), and atomic writing."""

from __future__ import annotations

import json
import pickle
from dataclasses import replace

import numpy as np
import pytest

from gcs_planner.app.plan import plan_site, write_plan_outputs
from gcs_planner.config import load_site
from gcs_planner.errors import PlanFailure, PlanningError
from gcs_planner.geo import GeoPoint
from gcs_planner.routing.check import check_path
from gcs_planner.scene import build_scene

FILES = {"mission.plan", "mission.waypoints", "mission.geojson", "summary.json", "scene.json"}


@pytest.fixture(scope="module")
def site(request):
    root = request.config.rootpath
    s = load_site(root / "configs" / "sites" / "single-tower.yaml")
    return replace(s, inspection=replace(s.inspection, targets=("head", "insulator")))


@pytest.fixture(scope="module")
def output(site):
    return plan_site(site, planner="layered-connect", seed=1)


def test_every_leg_passes_an_independent_recheck(site, output):
    scene = build_scene(output.site)  # home (the frame's origin) moved off the tower base
    assert output.site.home != site.home and output.warnings[0].startswith("home: ")
    r = site.uav.radius
    for leg in output.route.legs:
        assert check_path(np.array(leg.path), scene, r, np.radians(45.0)) == [], leg.start_label
    vps = output.route.viewpoints
    assert vps and {v.tower_id for v in vps} == {"T1"}
    assert {v.kind for v in vps} <= {"head", "insulator"}
    # the route starts over home at the take-off altitude and ends over home
    first, last = output.route.waypoints[0].position, output.route.waypoints[-1].position
    assert first[:2] == pytest.approx((0.0, 0.0)) and last[:2] == pytest.approx((0.0, 0.0))
    assert first[2] == pytest.approx(output.route.takeoff_alt)


def test_summary_is_consistent_with_the_route(output):
    s = output.summary
    route = output.route
    assert s["viewpoints_planned"] == len(route.viewpoints)
    assert s["legs"] == len(route.legs) == len(s["per_leg"])
    assert s["total_length_m"] == pytest.approx(sum(leg.length_m for leg in route.legs), abs=1e-2)
    holds = sum(v.hold_s for v in route.viewpoints)
    assert s["estimated_flight_time_s"] > s["total_length_m"] / route.cruise_speed + holds - 1
    assert s["min_clearance_m"] == pytest.approx(min(leg.min_clearance_m for leg in route.legs), abs=1e-3)
    assert s["min_clearance_m"] > 0.45  # never closer to steel than the airframe's radius
    assert set(s["timing"]) >= {"planning_s", "checking_s", "total_s"}
    ps = s["planner_stats"]
    # "planned": not direct (bent out, or searched); the search counters count the searched ones
    assert s["legs_planned"] == sum(1 for r in s["per_leg"] if r["planner"] != "direct")
    assert ps["legs_searched"] == sum(1 for r in s["per_leg"] if r["planner"] not in ("direct", "bent"))
    assert ps["iterations"] == sum(r["iterations"] for r in s["per_leg"])
    assert (ps["iterations"] > 0) == (ps["legs_searched"] > 0)


def test_outputs_are_written_atomically(output, tmp_path):
    from gcs_planner.outdir import MARKER

    out = write_plan_outputs(output, tmp_path / "m")
    assert {p.name for p in out.iterdir()} == FILES | {MARKER}
    assert json.loads((out / "summary.json").read_text())["legs"] == len(output.route.legs)
    write_plan_outputs(output, tmp_path / "m")  # replacing an existing folder works
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m"]


def test_a_failed_write_leaves_nothing(output, tmp_path, monkeypatch):
    import gcs_planner.app.plan as plan

    def boom(*a, **k):
        raise OSError("disk full")

    from gcs_planner.outdir import OutputError

    monkeypatch.setattr(plan, "write_mission_files", boom)
    with pytest.raises(OutputError, match="disk full"):  # one line for the CLI, no traceback
        write_plan_outputs(output, tmp_path / "m")
    assert list(tmp_path.iterdir()) == []


def _with(site, **inspection):
    return replace(site, inspection=replace(site.inspection, **inspection))


def test_all_viewpoints_of_a_tower_unreachable(site):
    # (a head would stand back to fit the frame; the 0.5 m plate fits from 0.59 m with the
    # placing slack: 3 x 0.59 = 1.8 m; stop and shoot: a photo on the move stands back more)
    site = _with(site, capture="stop")
    with pytest.raises(PlanningError, match=r"^T1: every viewpoint is unreachable \(T1/plate: no free point within 1\.8 m") as exc:
        plan_site(_with(site, standoff=0.5, targets=("plate",)))
    assert exc.value.reason is PlanFailure.NO_VIEWPOINT


def test_start_inside_an_obstacle(site):
    t = site.towers[0]  # an explicit home 1 m from the base is inside the steel (not moved)
    at_tower = replace(site, home=GeoPoint(t.lat + 9e-6, t.lon, t.ground_alt))
    with pytest.raises(PlanningError, match="^takeoff: start at home") as exc:
        plan_site(at_tower)
    assert exc.value.reason is PlanFailure.START_BLOCKED


def test_leg_the_planner_cannot_solve_names_it(site, monkeypatch):
    # no bend: every blocked leg goes to the (starved) search
    monkeypatch.setattr("gcs_planner.routing.legs.bent_path", lambda *a, **k: None)
    starved = replace(site, planner=replace(site.planner, time_budget=0.01, max_iterations=5))
    with pytest.raises(PlanningError, match=r"^leg \d+ .*T1/.* found no path within its budget") as exc:
        plan_site(starved, planner="layered")
    assert exc.value.reason is PlanFailure.NO_PATH


def test_mission_above_the_altitude_limit(site):
    low = replace(site, safety=replace(site.safety, max_altitude_agl=30.0))
    with pytest.raises(PlanningError, match=r"^T1: transit altitude .* above the limit") as exc:
        plan_site(low)
    assert exc.value.reason is PlanFailure.TRANSIT_TOO_HIGH


def test_a_planning_error_keeps_its_reason_across_a_process_pool():
    # A batch job's error is pickled back from its worker: the reason is what the batch reports.
    back = pickle.loads(pickle.dumps(PlanningError("T1: no path", PlanFailure.NO_PATH)))
    assert (str(back), back.reason) == ("T1: no path", PlanFailure.NO_PATH)

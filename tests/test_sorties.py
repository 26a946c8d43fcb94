"""Battery-sized sorties: the energy interface, the splitter, launch points, the command."""

from __future__ import annotations

import json
import re
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from gcs_planner.app.sorties import plan_sorties, sortie_site, sortie_summary
from gcs_planner.config import BatterySpec, UavSpec, load_site
from gcs_planner.errors import ConfigError, PlanFailure, PlanningError
from gcs_planner.geo import GeoPoint, LocalFrame
from gcs_planner.mission.samples import sample_route
from gcs_planner.mission.sortie_energy import LegCost, mission_cost
from gcs_planner.routing.route import Route, RouteWaypoint

REPO = Path(__file__).resolve().parents[1]
LINE100 = REPO / "configs" / "sites" / "line-100.yaml"


# --- the energy interface ------------------------------------------------------------


def _route(*points: tuple[float, float, float], hold_s: float = 0.0) -> Route:
    """A route through ``points`` (ENU m); the last one is a viewpoint held ``hold_s``."""
    from gcs_planner.routing.route import Viewpoint

    frame = LocalFrame(GeoPoint(28.2, 112.9, 80.0))
    wps = [RouteWaypoint(p, 0) for p in points]
    vp = Viewpoint("x", "t", "head", points[-1], (1.0, 0.0, 0.0), 0.0, 0.0, 5.0, hold_s)
    wps[-1] = replace(wps[-1], viewpoint=vp)
    return Route(frame=frame, waypoints=tuple(wps), legs=(), takeoff_alt=points[0][2],
                 cruise_speed=5.0, fence=(), fence_max_alt=200.0, rally=(), ground_alt_spread=0.0)


def test_mission_cost_is_the_flight_time_model_split_by_phase() -> None:
    from gcs_planner.mission import build_mission
    from gcs_planner.mission.flight_time import WpNavParams, estimate

    uav = UavSpec(battery=BatterySpec(hover_power_w=600.0, cruise_power_w=500.0, climb_wh_per_m=0.03))
    mission = build_mission(_route((0.0, 0.0, 20.0), (200.0, 0.0, 20.0), hold_s=4.0))
    est = estimate(mission)
    cost = mission_cost(mission, uav)
    assert cost.time_s == pytest.approx(est.total_s)  # the seconds plan prints, not a second model
    assert sum(v for _, v in cost.phases_s) == pytest.approx(est.total_s)
    p = WpNavParams()
    # holds: the viewpoint's 4 s, RTL's loiter and its stage changes, the first waypoint
    # (at the take-off point: no leg, only its settling)
    in_place = sum(i.seconds for i in est.items if i.phase == "transit" and i.horizontal_m < 1e-3)
    assert 0.0 < in_place < 1.0
    assert cost.phase("hover") == pytest.approx(4.0 + p.rtl_loiter_s + p.rtl_extra_s + in_place)
    takeoff = next(i for i in est.items if i.phase == "takeoff")
    assert cost.phase("climb") == pytest.approx(takeoff.seconds)  # level legs after it
    # 200 m out at 5 m/s and 200 m back at WPNAV_SPEED (RTL_SPEED 0) are cruising
    assert cost.phase("cruise") > 200 / 5.0 + 200 / p.speed
    # landing from 20 m: 10 m at WPNAV_SPEED_DN (1.5 m/s, ramps), 10 m at LAND_SPEED (0.5 m/s)
    assert cost.phase("descent") == 0.0
    assert 10 / 1.5 + 10 / 0.5 + p.land_extra_s < cost.phase("landing") < 10 / 1.5 + 10 / 0.5 + p.land_extra_s + 4
    want = (cost.phase("cruise") * 500 + (est.total_s - cost.phase("cruise")) * 600) / 3600 + est.climb_m * 0.03
    assert cost.energy_wh == pytest.approx(want)
    assert est.climb_m == pytest.approx(20.0, abs=0.01)


def test_climbs_cost_more_than_descents_and_vertical_legs_are_not_cruise() -> None:
    from gcs_planner.mission import build_mission
    from gcs_planner.mission.flight_time import estimate

    battery = BatterySpec(hover_power_w=600.0, cruise_power_w=500.0, climb_wh_per_m=0.03)
    uav = UavSpec(battery=battery)
    up = build_mission(_route((0.0, 0.0, 10.0), (3.0, 0.0, 40.0)))
    down = build_mission(_route((0.0, 0.0, 40.0), (3.0, 0.0, 10.0)))
    up_leg, down_leg = (max(estimate(m).items, key=lambda i: i.seconds if i.phase == "stop" else 0)
                        for m in (up, down))
    # 3 m across, 30 m up or down: the vertical axis sets the pace, so it is no cruise
    assert mission_cost(up, uav).phase("climb") >= up_leg.seconds > 30 / 2.5
    assert mission_cost(down, uav).phase("descent") >= down_leg.seconds > 30 / 1.5
    # every metre climbed costs climb_wh_per_m on top of the time's power
    flat = UavSpec(battery=replace(battery, climb_wh_per_m=0.0))
    for m in (up, down):
        assert mission_cost(m, uav).energy_wh - mission_cost(m, flat).energy_wh == pytest.approx(
            0.03 * estimate(m).climb_m)
    assert estimate(up).climb_m == pytest.approx(40.0, abs=0.01)  # take-off 10, leg 30
    assert estimate(down).climb_m == pytest.approx(45.0, abs=0.01)  # take-off 40, RTL up to RTL_ALT 15


def test_sorties_are_sized_by_the_seconds_plan_prints(tmp_path: Path) -> None:
    from gcs_planner.mission.summary import flight_estimate

    data = yaml.safe_load(LINE100.read_text())
    data["inspection"] = {"targets": ["head"], "towers": ["T2"]}
    path = tmp_path / "site.yaml"
    path.write_text(yaml.safe_dump(data))
    (sortie,) = plan_sorties(load_site(path))
    assert sortie.cost.time_s == pytest.approx(flight_estimate(sortie.output.mission)["total_s"], abs=0.05)
    assert sortie.cost.energy_wh > sortie.cost.time_s * 520 / 3600  # never below all-cruise power
    phases = sortie_summary(sortie)["phases_s"]  # sorties.json says what the energy is made of
    assert set(phases) <= {"cruise", "climb", "descent", "hover", "landing"}
    assert sum(phases.values()) == pytest.approx(sortie.cost.time_s, abs=0.3)


# --- the splitter, against a stand-in planner of known cost --------------------------


def _line_site(n: int, **uav) -> object:
    site = load_site(LINE100)
    return replace(site, uav=replace(site.uav, **uav)) if uav else site


def _fake_planner(monkeypatch, per_tower_wh: dict[str, float], items_per_tower: int = 50,
                  calls: list | None = None) -> None:
    """plan_site stand-in: a hover-only 'route' on the ground whose cost is the towers' sum."""
    import gcs_planner.app.sorties as sorties_mod

    def fake(site, **_kw):
        ids = site.inspection.towers
        wh = sum(per_tower_wh[t] for t in ids)
        if calls is not None:
            calls.append(ids)
        mission = SimpleNamespace(items=(0,) * (items_per_tower * len(ids)), wh=wh)
        return SimpleNamespace(route=sample_route(), mission=mission, site=site, warnings=())

    hover = UavSpec().battery.hover_power_w
    monkeypatch.setattr(sorties_mod, "plan_site", fake)
    # the stand-in mission costs the towers' sum (hovering), whatever its items
    monkeypatch.setattr(sorties_mod, "mission_cost", lambda m, _uav, **_kw: LegCost(m.wh * 3600 / hover, m.wh))


def test_sorties_fill_the_battery_without_splitting_a_tower(monkeypatch) -> None:
    site = _line_site(100)
    ids = [t.id for t in site.towers][:20]
    site = replace(site, inspection=replace(site.inspection, towers=tuple(ids)))
    rng = np.random.default_rng(3)
    cost = {t.id: float(rng.uniform(20, 60)) for t in site.towers}
    calls: list = []
    _fake_planner(monkeypatch, cost, calls=calls)
    sorties = plan_sorties(site)
    budget = site.uav.battery.usable_wh
    flown = [t for s in sorties for t in s.tower_ids]
    assert flown == ids  # every tower once, in line order
    for s in sorties:
        assert s.cost.energy_wh == pytest.approx(sum(cost[t] for t in s.tower_ids), rel=1e-9)
        assert s.cost.energy_wh <= budget and s.margin >= 0
    # close to the greedy fill with exact costs (the splitter only sees planned sortie totals)
    greedy, used = 1, 0.0
    for t in ids:
        if used + cost[t] > budget:
            greedy, used = greedy + 1, 0.0
        used += cost[t]
    assert greedy <= len(sorties) <= greedy + 1
    assert len(calls) <= 2.5 * len(sorties) + 2  # a few plans per sortie, not one per tower


def test_item_capacity_and_a_tower_larger_than_a_battery(monkeypatch) -> None:
    site = _line_site(100)
    ids = tuple(t.id for t in site.towers[:6])
    site = replace(site, inspection=replace(site.inspection, towers=ids))
    _fake_planner(monkeypatch, {t.id: 1.0 for t in site.towers}, items_per_tower=150)
    sorties = plan_sorties(site, max_items=320)  # energy is no limit; items are
    assert [len(s.tower_ids) for s in sorties] == [2, 2, 2] and all(s.items <= 320 for s in sorties)
    big = {t.id: 1.0 for t in site.towers}
    big[ids[2]] = 500.0  # more than the 166.5 Wh a default battery gives
    _fake_planner(monkeypatch, big)
    with pytest.raises(PlanningError, match=rf"tower {ids[2]} alone needs 500 Wh .* 166 Wh usable") as exc:
        plan_sorties(site)
    assert exc.value.reason is PlanFailure.BATTERY


def test_launch_point_nearest_the_first_tower() -> None:
    site = _line_site(100)
    t = site.towers[40]
    frame = LocalFrame(GeoPoint(t.lat, t.lon, t.ground_alt))
    near = frame.to_geodetic(np.array([60.0, 0.0, 0.0]))
    far = frame.to_geodetic(np.array([0.0, 900.0, 0.0]))
    site = replace(site, launch_points=(GeoPoint(far.lat, far.lon, 90.0), GeoPoint(near.lat, near.lon, 95.0)))
    sub, label = sortie_site(site, 41, 43)
    assert sub.home == GeoPoint(near.lat, near.lon, 95.0)
    assert label.startswith("launch_points[1] (60 m from T41")
    assert sub.inspection.towers == ("T41", "T42", "T43")
    assert {"T40", "T44"} <= {x.id for x in sub.towers}  # neighbours stay as obstacles


def test_a_launch_point_beyond_a_batterys_reach_is_not_planned_from(monkeypatch) -> None:
    """Launch points 37-40 km away were planned from, each a plan, and failed with
    'takeoff: start at home ... vertical climb to -80.1 m is blocked; move site.home' (the
    curvature drop at 37 km); no battery flies there and back, so they are not tried."""
    import gcs_planner.app.sorties as sorties_mod

    site = _line_site(3)
    t = site.towers[0]
    frame = LocalFrame(GeoPoint(t.lat, t.lon, t.ground_alt))
    reach = sorties_mod.launch_reach_m(site)
    # 222 Wh x 0.75 at 520 W = 1152.7 s, at 10 m/s out and back: 5763 m (a second computation)
    assert reach == pytest.approx(222.0 * 0.75 * 3600 / 520.0 * 10.0 / 2, rel=1e-9)
    far = frame.to_geodetic(np.array([0.0, 37_000.0, 0.0]))
    near = frame.to_geodetic(np.array([reach - 100.0, 0.0, 0.0]))
    site = replace(site, launch_points=(GeoPoint(far.lat, far.lon, 90.0), GeoPoint(near.lat, near.lon, 90.0)))
    # home is tried first: beside the tower, the transit is 11 km shorter
    assert [label.split(" (")[0] for _, label in sorties_mod.sortie_sites(site, 1, 1)] == ["home", "launch_points[1]"]
    site = replace(site, launch_points=site.launch_points[:1])
    homes: list = []
    monkeypatch.setattr(sorties_mod, "plan_site", lambda sub, **kw: homes.append(sub.home) or
                        (_ for _ in ()).throw(PlanningError("no route")))
    said: list[str] = []
    with pytest.raises(PlanningError, match="no route"):
        plan_sorties(site, echo=said.append)
    assert homes and GeoPoint(far.lat, far.lon, 90.0) not in homes
    assert re.match(r"sortie 1: launch_points\[0\] is 3699\d m from T1, beyond the 5763 m one battery"
                    r" reaches out and back \(166 Wh usable at 520 W, 10 m/s\): not tried$", said[0]), said[0]


def test_a_launch_point_the_planner_refuses_falls_back_to_the_next(monkeypatch) -> None:
    """line-100.csv: T14's nearest launch point (P16) is 45 m above it on a hill; the
    first waypoint is below it, which a take-off cannot reach: the run stopped there."""
    import gcs_planner.app.sorties as sorties_mod

    site = load_site(REPO / "configs" / "ledgers" / "line-100.csv")
    k14 = [t.id for t in site.towers].index("T14") + 1
    # head photos only: the launch candidates are the subject, not T14's 48 viewpoints
    site = replace(site, inspection=replace(site.inspection, towers=("T14",), targets=("head",)))
    monkeypatch.setattr(sorties_mod, "LAUNCH_PREFERENCE_M", 1e9)  # the launch points first
    homes: list = []
    real = sorties_mod.plan_site

    def fake(sub, **kw):
        homes.append(sub.home)
        if len(homes) == 1:
            raise PlanningError("takeoff: start at home (0.0, 0.0) is inside an obstacle or its"
                                " vertical climb to -4.5 m is blocked")
        return real(sub, **kw)

    monkeypatch.setattr(sorties_mod, "plan_site", fake)
    said: list[str] = []
    (sortie,) = plan_sorties(site, echo=said.append)
    first, second = sorties_mod.sortie_sites(site, k14, k14)[:2]
    assert homes == [first[0].home, second[0].home] and sortie.launch == second[1]
    assert any("trying" in line and second[1] in line for line in said)
    # the last candidate is beside the tower, and its failure is the error
    monkeypatch.setattr(sorties_mod, "plan_site", lambda sub, **kw: (_ for _ in ()).throw(PlanningError("no")))
    with pytest.raises(PlanningError, match="no"):
        plan_sorties(site)


def test_one_tower_too_far_from_its_launch_point_takes_off_nearer(monkeypatch) -> None:
    """line-100.csv T38: 185 Wh from a launch point 1.4 km away, more than the 166 Wh a
    battery gives; beside the tower it fits, and that is chosen instead of an error."""
    import gcs_planner.app.sorties as sorties_mod

    site = load_site(REPO / "configs" / "ledgers" / "line-100.csv")
    assert site.launch_points
    site = replace(site, inspection=replace(site.inspection, towers=("T38",)))
    launches = set(site.launch_points)
    # the launch points first, as when the crew's places are preferred whatever the transit
    monkeypatch.setattr(sorties_mod, "LAUNCH_PREFERENCE_M", 1e9)

    def fake(sub, **_kw):
        wh = 185.0 if sub.home in launches else 120.0  # the long transit costs the difference
        return SimpleNamespace(route=sample_route(), mission=SimpleNamespace(items=(0,) * 200, wh=wh),
                               site=sub, warnings=())

    monkeypatch.setattr(sorties_mod, "plan_site", fake)
    monkeypatch.setattr(sorties_mod, "mission_cost", lambda m, _uav, **_kw: LegCost(m.wh * 6.0, m.wh))
    said: list[str] = []
    (sortie,) = plan_sorties(site, echo=said.append)
    assert sortie.launch == "beside T38" and sortie.cost.energy_wh == 120.0
    assert sum("too much" in line for line in said) == sorties_mod.LAUNCH_CANDIDATES


def test_the_take_off_with_the_shorter_transit_is_tried_first() -> None:
    """line-100.csv T1-T2: its nearest launch point (P4) is 1246 m from T1 and 860 m from
    T2 (159 Wh of 166 planned from there); the site's home beside T1 saves about 1.7 km of
    transit, more than LAUNCH_PREFERENCE_M, so it is tried first. A launch point a little
    farther than the spot beside (within the preference) still goes first."""
    import gcs_planner.app.sorties as sorties_mod

    site = load_site(REPO / "configs" / "ledgers" / "line-100.csv")
    (home, near_home), (lp, lp_label) = sorties_mod.sortie_sites(site, 1, 2)[:2]
    assert near_home == "home" and lp_label.startswith("launch_points[0] (1246 m from T1")
    saved = sorties_mod.transit_m(site, lp.home, 1, 2) - sorties_mod.transit_m(site, home.home, 1, 2)
    assert saved > 1500.0
    # a launch point 30 m farther out than the spot beside T41 (40 m to its right)
    t = site.towers[40]
    frame = LocalFrame(GeoPoint(t.lat, t.lon, t.ground_alt))
    beside = sorties_mod.slice_towers(site, 41, 41).home
    e, n, _ = frame.to_enu(beside.lat, beside.lon, beside.alt)
    out = frame.to_geodetic(np.array([e * 70.0 / 40.0, n * 70.0 / 40.0, 0.0]))
    site = replace(site, launch_points=(GeoPoint(out.lat, out.lon, t.ground_alt),))
    labels = [label for _, label in sorties_mod.sortie_sites(site, 41, 41)]
    assert labels[0].startswith("launch_points[0] (70 m from T41") and labels[1] == "beside T41"


def test_battery_and_launch_points_in_the_site_file(tmp_path: Path) -> None:
    data = yaml.safe_load(LINE100.read_text())
    data["uav"] = {"battery": {"energy_wh": 548, "reserve": 0.3, "hover_power_w": 730}}
    data["launch_points"] = [{"lat": 28.2, "lon": 112.9005, "alt": 83}]
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    site = load_site(path)
    assert site.uav.battery.usable_wh == pytest.approx(548 * 0.7)
    assert site.launch_points == (GeoPoint(28.2, 112.9005, 83.0),)
    data["uav"]["battery"]["reserve"] = 1.0
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"uav.battery.reserve: got 1, expected a value in \[0, 1\)"):
        load_site(path)


# --- the command, on real planning ---------------------------------------------------------


@pytest.mark.slow
@pytest.mark.timeout(1200)  # real planning of 2-3 sorties: ~40 s of CPU, minutes when loaded
def test_plan_sorties_writes_a_folder_per_sortie(tmp_path: Path, capsys) -> None:
    """Two towers, head photos only, a battery small enough for one tower per sortie."""
    from gcs_planner.cli import main
    from gcs_planner.mission.wpml_read import read_wpml_kmz

    data = yaml.safe_load(LINE100.read_text())
    ids = [t["id"] for t in data["towers"][:2]]
    data["inspection"] = {"targets": ["head"], "towers": ids}
    data["uav"] = {"battery": {"energy_wh": 40.0}}  # 30 Wh usable: one tower each
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as info:
        main(["plan", str(path), "-o", str(out), "--sorties", "--dji", "m350", "--no-report",
              "--no-progress"])
    captured = capsys.readouterr()
    assert info.value.code in (0, None), captured.err
    index = json.loads((out / "sorties.json").read_text())
    rows = index["sorties"]
    assert [t for r in rows for t in r["towers"]] == ids
    assert all(f"{r['folder']}: tower {r['towers'][0]}, " in captured.out for r in rows), captured.out
    for r in rows:
        folder = out / r["folder"]
        assert {"mission.plan", "mission.waypoints", "mission.geojson", "summary.json",
                "mission.kmz"} <= {p.name for p in folder.iterdir()}
        summary = json.loads((folder / "summary.json").read_text())
        assert summary["recheck_passed"] is True
        assert 0 <= r["margin"] and r["energy_wh"] <= r["usable_wh"] == pytest.approx(30.0)
        assert read_wpml_kmz(folder / "mission.kmz").waypoints
        home = summary["home"]
        assert (home["lat"], home["lon"]) == (pytest.approx(r["takeoff"]["lat"]), pytest.approx(r["takeoff"]["lon"]))
    assert index["totals"]["worst_margin"] == min(r["margin"] for r in rows)
    assert (out / "sorties.html").read_text().count("<polyline") == len(rows)
    assert len(rows) >= 2
    # the top folder where one mission is expected: the error says which to give instead
    for argv in (["fly", str(out), "--sim", "-o", str(tmp_path / "f")], ["report", str(out), "-o", str(tmp_path / "r.html")]):
        with pytest.raises(SystemExit) as info:
            main(argv)
        err = capsys.readouterr().err
        assert info.value.code == 4 and err.count("\n") == 1, err
        assert err.rstrip().endswith(f"; this is a sorties folder: give one sortie, {out / 'sortie-01'}"
                                     f" (sortie-01 .. sortie-{len(rows):02d})"), err
    assert not (tmp_path / "f").exists() and not (tmp_path / "r.html").exists()


def test_batch_sorties_key_is_validated(tmp_path: Path) -> None:
    from gcs_planner.batch import load_batch

    path = tmp_path / "b.yaml"
    path.write_text(f"jobs:\n  - {{site: {LINE100}, towers: 1-3, sorties: auto}}\n")
    assert load_batch(path).jobs[0].sorties == "auto"
    path.write_text(f"defaults: {{sorties: yes-please}}\njobs:\n  - {{site: {LINE100}}}\n")
    with pytest.raises(ConfigError, match=r"defaults.sorties: expected auto or off, got 'yes-please'"):
        load_batch(path)


@pytest.mark.slow
@pytest.mark.timeout(1200)
def test_batch_job_with_sorties_auto_writes_the_sorties(tmp_path: Path) -> None:
    from gcs_planner.batch.spec import BatchJob
    from gcs_planner.batch.worker import plan_job

    data = yaml.safe_load(LINE100.read_text())
    data["inspection"] = {"targets": ["head"]}
    data["uav"] = {"battery": {"energy_wh": 40.0}}  # 30 Wh usable: one tower each
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    result = plan_job(BatchJob(name="j", site=str(path), towers=(1, 2), sorties="auto", fly_sim=True),
                      label="out/j")
    index = json.loads(result.files["sorties.json"])
    # --fly-sim / fly_sim does not fly a sorties job, and says so (the column was empty)
    assert result.flight == (f"not flown: a sorties job has {len(index['sorties'])} missions; fly each one:"
                             " gcs-planner fly out/j/sortie-01 --sim -o FOLDER")
    assert [t for r in index["sorties"] for t in r["towers"]] == ["T1", "T2"]
    assert result.towers == 2 and result.sorties.startswith(f"{len(index['sorties'])} sorties")
    assert all(f"{r['folder']}/mission.plan" in result.files for r in index["sorties"])
    # one plotly.min.js for the job, linked from every sortie's report (it was one copy per
    # sortie: 93 x 4.6 MB on the 100-tower line); the report names the user's folder
    assert [n for n in result.files if n.endswith("plotly.min.js")] == ["plotly.min.js"]
    for r in index["sorties"]:
        page = result.files[f"{r['folder']}/report.html"].decode()
        assert 'src="../plotly.min.js"' in page
        assert f"out/j/{r['folder']}" in page and "gcs-batch-" not in page


def test_sorties_map_draws_each_sortie_where_it_flies() -> None:
    import re

    from gcs_planner.app.sortie_map import sorties_html
    from gcs_planner.app.sorties import Sortie

    site = load_site(LINE100)
    sorties = []
    for k, (first, east) in enumerate(((1, 0.0), (2, 3000.0))):  # the second 3 km east
        home = GeoPoint(28.2, 112.9 + east / 98_000.0, 80.0)
        route = replace(sample_route(home=home))
        out = SimpleNamespace(route=route, site=site, summary={
            "viewpoints_dropped": k, "dropped": ["T2/head: out of the gimbal's range"][:k],
            "min_clearance_m": 3.2, "min_clearance_to": "tower steel", "warnings": []})
        sorties.append(Sortie(k + 1, first, first, (site.towers[first - 1].id,), home, "home",
                              LegCost(600.0 * (k + 1), 50.0 * (k + 1)), 166.5, 100, out))
    page = sorties_html(tuple(sorties), "line: sorties")
    assert page.count("<polyline") == 2
    rects = [float(x) for x in re.findall(r'<rect x="([0-9.]+)"', page)]
    assert len(rects) == 2 and rects[1] > rects[0] + 300  # east is right, at the map's scale
    assert "1: 10 min, 70 %" in page and "2: 20 min, 40 %" in page  # 1 - 50/166.5, 1 - 100/166.5
    assert page.count("<circle") == 2 and ">T1<" in page and ">T2<" in page
    assert 'id="scale"' in page and 'id="north"' in page
    assert "1 photo point(s) dropped" in page and "3.20 m to the tower steel" in page


def test_sorties_map_labels_do_not_overprint() -> None:
    """Ten sorties taking off within metres of each other: every label that is drawn
    stands clear of the others (the rest are in the table)."""
    import re

    from gcs_planner.app.sortie_map import CHAR_W, LINE_H, sorties_html
    from gcs_planner.app.sorties import Sortie

    site = load_site(LINE100)
    sorties = []
    for k in range(10):
        home = GeoPoint(28.2 + k * 2e-5, 112.9 + k * 2e-5, 80.0)
        out = SimpleNamespace(route=sample_route(home=home), site=site, summary={})
        sorties.append(Sortie(k + 1, 1, 1, (site.towers[0].id,), home, "home",
                              LegCost(600.0, 50.0), 166.5, 100, out))
    page = sorties_html(tuple(sorties), "line: sorties")
    boxes = [(float(x), float(y) - LINE_H, float(x) + len(t) * CHAR_W, float(y))
             for x, y, t in re.findall(r'<text x="([0-9.]+)" y="([0-9.]+)" font-size="12" fill="#[0-9a-f]+">([^<]+)</text>', page)]
    assert len(boxes) >= 3
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert not (a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]), (a, b)


def test_write_sorties_never_deletes_a_users_files(tmp_path) -> None:
    """The sorties folder has the plan folder's guarantees (gcs_planner.outdir): a user's
    non-empty folder is refused, and with --force only our files are added (the old
    temp-folder swap replaced it whole, the user's notes with it)."""
    from gcs_planner.app.sortie_output import SORTIES_JSON, write_sorties
    from gcs_planner.outdir import OutputError

    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("field notes")
    with pytest.raises(OutputError):
        write_sorties((), out, report=False)
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    write_sorties((), out, report=False, force=True)
    assert (out / "notes.txt").read_text() == "field notes"
    assert (out / SORTIES_JSON).is_file()

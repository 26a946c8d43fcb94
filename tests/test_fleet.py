"""The fleet: trajectories in time, the separation proof, the schedule, the hold rule, and
two built-in vehicles flown together (short missions: tests/fleet_missions.py)."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fleet_missions import ORIGIN, crossing_pair, write_path_mission
from fleet_vehicles import SlowSim
from gcs_planner.app.fleet import FleetRequest, run_fleet
from gcs_planner.app.fleet_schedule import FleetVehicle, load_sorties, make_schedule
from gcs_planner.app.fleet_watch import Seen, State, decide
from gcs_planner.config.fleet import FleetRules, read_fleet
from gcs_planner.errors import ConfigError, FlightError
from gcs_planner.geo import LocalFrame
from gcs_planner.link.flight import FlightOptions
from gcs_planner.mission.flight_time import WpNavParams, estimate
from gcs_planner.mission.formats import read_mission_dir
from gcs_planner.mission.separation import SeparationCheck, SeparationRules, Slot, margins
from gcs_planner.mission.trajectory import trajectory

REPO = Path(__file__).resolve().parents[1]
TIGHT = FleetRules(start_error_s=2.0, turnaround_s=30.0)
#: the built-in vehicles' speed-up in the flying tests (the watch looks every 0.1 s: 2 vehicle s)
SPEEDUP = 20.0


# ----------------------------------------------------------------- trajectory
def test_the_trajectory_is_the_estimate_in_space(tmp_path):
    folder = write_path_mission(tmp_path / "m", (0.0, 0.0), [(200.0, 0.0, 5.0), (200.0, 100.0, 0.0)])
    m = read_mission_dir(folder)
    tr = trajectory(m)
    est = estimate(m)
    assert tr.duration == pytest.approx(est.total_s, abs=1e-6)
    assert np.allclose(tr.enu[0], 0.0) and np.allclose(tr.enu[-1], 0.0, atol=1e-6)  # home, on the ground
    speed = np.linalg.norm(np.diff(tr.enu[:, :2], axis=0), axis=1) / np.diff(tr.t)
    assert speed.max() <= WpNavParams().speed * 1.02  # WPNAV_SPEED
    # the 5 s hold at (200, 0) is spent there, at the mission's altitude
    at = np.linalg.norm(tr.enu - [200.0, 0.0, 20.0], axis=1) < 0.5
    assert tr.t[at].max() - tr.t[at].min() >= 5.0
    # each sample carries the item the vehicle flies then, in mission order
    assert np.all(np.diff(tr.seq) >= 0) and set(tr.seq) >= {1, 2, 3, 4}


def test_a_trajectory_re_expressed_in_another_frame_keeps_its_geometry(tmp_path):
    folder = write_path_mission(tmp_path / "m", (400.0, 300.0), [(500.0, 300.0, 0.0)])
    tr = trajectory(read_mission_dir(folder)).in_frame(LocalFrame(ORIGIN))
    assert tr.enu[0, :2] == pytest.approx([400.0, 300.0], abs=0.5)
    assert tr.enu[:, 0].max() == pytest.approx(500.0, abs=0.5)


def test_the_vehicles_own_parameters_time_it(tmp_path):
    folder = write_path_mission(tmp_path / "m", (0.0, 0.0), [(300.0, 0.0, 0.0)])
    m = read_mission_dir(folder)
    assert trajectory(m, WpNavParams(speed=3.0)).duration > trajectory(m).duration + 100.0


# ----------------------------------------------------------------- the proof
def _track(tmp_path, name, home, points, alt=20.0):
    return trajectory(read_mission_dir(write_path_mission(tmp_path / name, home, points, alt))).in_frame(
        LocalFrame(ORIGIN))


def test_two_vehicles_on_one_path_at_one_time_are_not_apart(tmp_path):
    tr = _track(tmp_path, "a", (0.0, 0.0), [(200.0, 0.0, 0.0)])
    check = SeparationCheck(SeparationRules())
    proof = check.pair(Slot("a", tr, 0.0), Slot("b", tr, 0.0))
    assert not proof.ok and proof.min_distance_m == pytest.approx(0.0, abs=1e-6)
    # one after the other, the first back on the ground and gone: apart
    later = check.pair(Slot("a", tr, 0.0), Slot("b", tr, tr.duration + 200.0))
    assert later.ok and later.overlap_s == 0.0


def test_the_altitude_band_separates_crossing_paths(tmp_path):
    low = _track(tmp_path, "low", (0.0, -100.0), [(0.0, 100.0, 0.0)], alt=20.0)
    high = _track(tmp_path, "high", (-100.0, 0.0), [(100.0, 0.0, 0.0)], alt=45.0)
    same = _track(tmp_path, "same", (-100.0, 0.0), [(100.0, 0.0, 0.0)], alt=20.0)
    check = SeparationCheck(SeparationRules(start_error_s=0.0, time_error=0.0, ground_s=0.0))
    # crossing at the same height, at the same moment: too close
    assert not check.pair(Slot("low", low, 0.0), Slot("same", same, 0.0), exact=True).ok
    # 25 m above it: the take-offs and landings are 141 m apart, the crossing 25 m over
    assert check.pair(Slot("low", low, 0.0), Slot("high", high, 0.0), exact=True).ok


def test_the_margin_is_the_models_error_in_metres_along_the_track(tmp_path):
    tr = _track(tmp_path, "a", (0.0, 0.0), [(300.0, 0.0, 0.0)])
    t, _, r_h, _ = margins(tr, SeparationRules(time_error=0.03, start_error_s=2.0))
    cruise = (t > 20) & (t < 30)  # cruising at 10 m/s: the window is 2 s + 3 % of the elapsed time
    assert r_h[cruise] == pytest.approx(10.0 * (2.0 + 0.03 * t[cruise]), rel=0.15)
    _, _, none, _ = margins(tr, SeparationRules(time_error=0.0, start_error_s=0.0))
    assert none.max() == 0.0


# ----------------------------------------------------------------- the schedule
def test_a_pair_that_cannot_fly_at_once_is_delayed_and_the_plan_says_so(tmp_path):
    crossing_pair(tmp_path)
    schedule = make_schedule(load_sorties([tmp_path]), [FleetVehicle("A"), FleetVehicle("B")], TIGHT)
    first, second = schedule.assignments
    assert (first.sortie, second.sortie) == ("pass", "visit")
    assert first.vehicle != second.vehicle and second.delay_s > 0
    assert "delayed" in second.note and "pass on" in second.note
    assert schedule.proven and all(p.ok for p in schedule.proofs)
    doc = schedule.to_dict()
    assert doc["pairs"][0]["ok"] and doc["assignments"][1]["delay_s"] == pytest.approx(second.delay_s, abs=0.1)
    # the proof holds at the times the schedule chose, and not a step earlier
    check = SeparationCheck(make_schedule.__globals__["separation_rules"](TIGHT))
    tracks = schedule.tracks
    a = Slot("a", tracks[("pass", first.vehicle)], first.start_s)
    assert not check.pair(a, Slot("b", tracks[("visit", second.vehicle)], second.start_s - 10.0)).ok


def test_a_shared_launch_point_counts(tmp_path):
    write_path_mission(tmp_path / "s1", (0.0, 0.0), [(0.0, 400.0, 0.0)])
    write_path_mission(tmp_path / "s2", (0.0, 0.0), [(0.0, -400.0, 0.0)])
    rules = FleetRules(ground_s=30.0, start_error_s=2.0)
    schedule = make_schedule(load_sorties([tmp_path]), [FleetVehicle("A"), FleetVehicle("B")], rules)
    a, b = schedule.assignments
    if a.vehicle != b.vehicle:  # side by side, the second waits for the first to climb away
        assert b.start_s > a.start_s and schedule.proven
    # together at the pad they would be: the proof of that pair fails
    check = SeparationCheck(SeparationRules(ground_s=30.0, start_error_s=2.0))
    t1, t2 = schedule.tracks[(a.sortie, a.vehicle)], schedule.tracks[(b.sortie, b.vehicle)]
    assert not check.pair(Slot("x", t1, 0.0), Slot("y", t2, 0.0)).ok


def test_the_line_is_balanced_between_vehicles(tmp_path):
    # five far-apart sorties of different lengths (no conflicts): the best split of 2
    lengths = [100.0, 200.0, 300.0, 400.0, 500.0]
    for k, length in enumerate(lengths):
        write_path_mission(tmp_path / f"s{k}", (k * 2000.0, 0.0), [(k * 2000.0 + length, 0.0, 0.0)])
    sorties = load_sorties([tmp_path])
    rules = FleetRules(turnaround_s=0.0)
    one = make_schedule(sorties, [FleetVehicle("A")], rules)
    two = make_schedule(sorties, [FleetVehicle("A"), FleetVehicle("B")], rules)
    durations = sorted(a.end_s - a.start_s for a in one.assignments)
    total = sum(durations)
    best = min(max(sum(d for i, d in enumerate(durations) if mask >> i & 1),
                   sum(d for i, d in enumerate(durations) if not mask >> i & 1)) for mask in range(32))
    assert one.makespan_s == pytest.approx(total, abs=1e-6) == pytest.approx(one.one_vehicle_s, abs=1e-6)
    assert two.makespan_s == pytest.approx(best, abs=1e-6)
    assert two.makespan_s <= 0.55 * two.one_vehicle_s and two.proven


# ----------------------------------------------------------------- fleet.yaml
def test_fleet_yaml_is_read_with_ranges_and_named_errors(tmp_path):
    good = tmp_path / "fleet.yaml"
    good.write_text("fleet: {separation_m: 40, vertical_m: 20}\nvehicles:\n"
                    "  - {name: A, connect: 'udpin:127.0.0.1:14550', launch: {lat: 28.2, lon: 112.9, alt: 86}}\n"
                    "  - {name: B}\n")
    spec = read_fleet(good)
    assert spec.rules.separation_m == 40 and spec.vehicles[0].launch.lat == 28.2 and spec.vehicles[1].connect is None
    cases = {
        "fleet: {separation_m: 0.1}\nvehicles: [{name: A}]\n": ("fleet.separation_m", "in [1, 5000]"),
        "fleet: {time_error: 2}\nvehicles: [{name: A}]\n": ("fleet.time_error", "in [0, 0.5]"),
        "fleet: {speration_m: 30}\nvehicles: [{name: A}]\n": ("fleet.speration_m", "separation_m"),
        "vehicles: [{name: A}, {name: A}]\n": ("vehicles[1].name", "given twice"),
        "vehicles: []\n": ("vehicles", "expected a list"),
        "vehicles: [{name: A, profile: nothere.yaml}]\n": ("vehicles[0].profile", "not found"),
        "fleets: {}\n": ("fleets", "unknown key"),
    }
    for text, (key, words) in cases.items():
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(ConfigError) as err:
            read_fleet(bad)
        line = str(err.value)
        assert str(bad) in line and key in line and words in line, line


# ----------------------------------------------------------------- the hold rule
def _seen(tmp_path):
    crossing_pair(tmp_path)
    schedule = make_schedule(load_sorties([tmp_path]), [FleetVehicle("A"), FleetVehicle("B")], TIGHT)
    p, v = schedule.assignments
    return schedule, schedule.tracks[("pass", p.vehicle)], p, schedule.tracks[("visit", v.vehicle)], v


def test_the_late_vehicle_is_held_and_resumed_when_clear(tmp_path):
    _, tp, p, tv, v = _seen(tmp_path)
    rules = TIGHT
    # visit hovers at its point (150, -10); pass, running late, is at x = 100 heading east
    t_hover = float(tv.t[np.argmin(np.linalg.norm(tv.enu[:, :2] - [150.0, -10.0], axis=1))]) + 5.0
    now = v.start_s + t_hover
    k = int(np.argmin(np.abs(tp.enu[:, 0] - 100.0) + (tp.t > 60) * 1e9))
    late = Seen("P", tp, p.start_s, State.RUNNING, tp.enu[k], float(tp.t[k]))
    hover = Seen("V", tv, v.start_s, State.RUNNING, tv.at(t_hover)[0], t_hover)
    assert late.lateness_s(now) > 10.0
    d = decide(now, [late, hover], rules)
    assert d["P"].hold and not d["V"].hold and "V" in d["P"].reason
    # held where it is, it stays clear: kept held while visit hovers
    still = decide(now + 5.0, [Seen("P", tp, p.start_s, State.HELD, tp.enu[k], float(tp.t[k])),
                               Seen("V", tv, v.start_s, State.RUNNING, tv.at(t_hover + 5)[0], t_hover + 5)],
                   rules, {"P": True, "V": False})
    assert still["P"].hold
    # visit gone home and landed (no longer seen): pass resumes
    free = decide(now + 120.0, [Seen("P", tp, p.start_s, State.HELD, tp.enu[k], float(tp.t[k]))], rules,
                  {"P": True})
    assert not free["P"].hold


def test_a_slot_is_not_released_into_a_conflict(tmp_path):
    _, tp, p, tv, v = _seen(tmp_path)
    # another vehicle X flies visit too and hovers at its point: visit would get there 21 s
    # after its take-off (within a 30 s look-ahead) while X still hovers: it waits
    rules = replace(TIGHT, lookahead_s=30.0)
    t_hover = float(tv.t[np.argmin(np.linalg.norm(tv.enu[:, :2] - [150.0, -10.0], axis=1))]) + 5.0
    now = v.start_s + 10.0
    x = Seen("X", tv, now - t_hover, State.RUNNING, tv.at(t_hover)[0], t_hover)
    waiting = Seen("V", tv, v.start_s, State.WAITING)
    d = decide(now, [x, waiting], rules)
    assert d["V"].hold and "X" in d["V"].reason and not d["X"].hold
    # the same slot with pass on time (far away east): released
    on_time = Seen("P", tp, p.start_s, State.RUNNING, tp.at(now - p.start_s)[0], now - p.start_s)
    assert not decide(now, [on_time, waiting], rules)["V"].hold
    # before its slot, never
    assert decide(v.start_s - 5.0, [on_time, waiting], rules)["V"].hold


def test_a_lost_vehicle_is_predicted_along_its_plan(tmp_path):
    _, tp, p, tv, v = _seen(tmp_path)
    t_hover = float(tv.t[np.argmin(np.linalg.norm(tv.enu[:, :2] - [150.0, -10.0], axis=1))]) + 5.0
    now = v.start_s + t_hover
    k = int(np.argmin(np.abs(tp.enu[:, 0] - 110.0) + (tp.t > 60) * 1e9))
    lost = Seen("P", tp, p.start_s, State.LOST, None, float(tp.t[k]))
    hover = Seen("V", tv, v.start_s, State.RUNNING, tv.at(t_hover)[0], t_hover)
    d = decide(now, [lost, hover], TIGHT)
    assert not d["P"].hold and d["V"].hold  # the one we can still command waits


# ----------------------------------------------------------------- flying together
def _events(out: Path) -> dict:
    return json.loads((out / "fleet.json").read_text())


@pytest.mark.slow  # two built-in vehicles flying: 15-40 s each, loaded
def test_two_built_in_vehicles_fly_together_and_the_late_one_is_held(tmp_path):
    """pass on a vehicle slowed to WPNAV_SPEED 500 (half its plan) comes up to the
    point where visit hovers: the watch holds it before the separation is broken, resumes
    it when visit has left, and both complete."""
    crossing_pair(tmp_path / "sorties", visit_hold_s=40.0)
    sorties = [tmp_path / "sorties"]
    schedule = make_schedule(load_sorties(sorties), [FleetVehicle("A"), FleetVehicle("B")], TIGHT)
    slow = next(a.vehicle for a in schedule.assignments if a.sortie == "pass")
    sources = {n: SlowSim(n, SPEEDUP, {"WPNAV_SPEED": 500.0} if n == slow else {}) for n in ("A", "B")}
    request = FleetRequest(tuple(sorties), tmp_path / "out", (FleetVehicle("A"), FleetVehicle("B")), sources,
                           TIGHT, speedup=SPEEDUP, report=False)
    result = run_fleet(request, lambda line: None)
    doc = _events(tmp_path / "out")
    flown = {o["sortie"]: o for o in doc["flown"]}
    assert all(o["outcome"] == "completed" for o in flown.values()), flown
    # Which of the two is held depends on which runs later at the look (the rule: the later
    # one, else the other): pass is slowed, but on a loaded machine visit's own clock can
    # lag its slot more (CI-like run at load 2.5: "HOLD B ... runs +11 s against its slot").
    holds = [h for o in flown.values() for h in o["holds"]]
    assert holds, doc["events"]  # a vehicle was held ...
    assert result.min_separation_m >= TIGHT.separation_m  # ... before the separation was broken
    assert doc["min_separation_m"] == pytest.approx(result.min_separation_m, abs=0.01)
    for hold in holds:  # and every hold was resumed, in the hold mode
        assert hold["to_s"] is not None and hold["to_s"] > hold["from_s"] and hold["mode"] == "LOITER"
        assert hold["reason"], hold  # says why
    for o in flown.values():  # one fly folder per vehicle and sortie
        folder = tmp_path / "out" / o["folder"]
        assert (folder / "flight.tlog").is_file() and (folder / "track.json").is_file()
    page = (tmp_path / "out" / "fleet.html").read_text()
    assert "Distance between vehicles" in page and "<polyline" in page


@pytest.mark.slow  # two built-in vehicles flying: 15-40 s each, loaded
def test_a_lost_link_does_not_stop_the_others(tmp_path):
    write_path_mission(tmp_path / "s" / "east", (0.0, 0.0), [(300.0, 0.0, 10.0)])
    write_path_mission(tmp_path / "s" / "west", (-1000.0, 0.0), [(-1300.0, 0.0, 10.0)])
    sims: list = []

    def lose_in_the_air(line: str) -> None:  # A's sim process dies once A has taken off
        if line.startswith("[A ") and "mission started" in line:
            threading.Timer(0.5, sims[0].stop).start()

    sources = {"A": SlowSim("A", SPEEDUP, on_open=sims.append), "B": SlowSim("B", SPEEDUP)}
    vehicles = (FleetVehicle("A"), FleetVehicle("B"))
    schedule = make_schedule(load_sorties([tmp_path / "s"]), list(vehicles), TIGHT)
    doomed = next(a.sortie for a in schedule.assignments if a.vehicle == "A")
    request = FleetRequest((tmp_path / "s",), tmp_path / "out", vehicles, sources, TIGHT, speedup=SPEEDUP,
                           flight=FlightOptions(reconnect_timeout=3.0), report=False)
    with pytest.raises(FlightError, match="1 of 2 sorties did not complete"):
        run_fleet(request, lose_in_the_air)
    flown = {o["vehicle"]: o for o in _events(tmp_path / "out")["flown"]}
    assert flown["A"]["sortie"] == doomed and flown["A"]["outcome"] == "link_lost"
    assert flown["B"]["outcome"] == "completed"


@pytest.mark.slow  # two built-in vehicles flying: 15-40 s each, loaded
def test_the_cli_plans_and_flies_and_ctrl_c_brings_all_home(tmp_path, capsys):
    from gcs_planner.cli import main

    crossing_pair(tmp_path / "sorties", visit_hold_s=30.0)
    fleet_yaml = tmp_path / "fleet.yaml"
    fleet_yaml.write_text("fleet: {start_error_s: 2, turnaround_s: 30}\nvehicles: [{name: A}, {name: B}]\n")
    args = ["fleet", str(tmp_path / "sorties"), "--fleet", str(fleet_yaml)]
    # --plan-only through the entry point in this process (a new interpreter's imports cost
    # more than the schedule); the flight below is its own process, for the Ctrl-C
    with pytest.raises(SystemExit) as plan:
        main([*args, "--plan-only", "-o", str(tmp_path / "plan")])
    said = capsys.readouterr()
    assert plan.value.code in (0, None), said.err
    doc = json.loads((tmp_path / "plan" / "schedule.json").read_text())
    assert doc["proven"] and doc["assignments"][1]["note"].startswith("delayed")
    assert "separation proven" in said.out
    base = [sys.executable, "-c", "from gcs_planner.cli import main; main()", *args]
    # fly, and Ctrl-C once both are in the air: RTL asked of all, recorded to the landing, 130
    proc = subprocess.Popen([*base, "--sim", "2", "--speedup", f"{SPEEDUP:g}", "--no-report", "-o", str(tmp_path / "fly")],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    assert proc.stdout is not None
    for line in proc.stdout:
        lines.append(line)
        if sum("mission started" in x for x in lines) == 2:
            proc.send_signal(signal.SIGINT)
            break
    rest, _ = proc.communicate(timeout=240)
    assert proc.returncode == 130, "".join(lines) + rest
    doc = _events(tmp_path / "fly")
    assert doc["signal"] == "SIGINT"
    after = doc["events"][next(k for k, e in enumerate(doc["events"]) if "interrupted by SIGINT" in e):]
    assert not any("HOLD" in e or "resume" in e for e in after), after  # RTL, and nothing else
    assert {o["outcome"] for o in doc["flown"]} == {"interrupted"}
    for o in doc["flown"]:
        flight = json.loads((tmp_path / "fly" / o["folder"] / "flight.json").read_text())
        assert flight["outcome"] == "interrupted" and not flight["left_in_air"]
        assert any("RTL requested" in e for e in flight["events"])

"""The article's tracking experiment (its Fig. 11): plan the narrow-start path, fly it.

Plans configs/scenarios/paper-narrow-start.yaml with the layered RRT (several planner
seeds), simplifies each path as the mission pipeline does, and flies it in-process on
the simulated copter (gcs_planner.sim.autopilot) as a mission: take-off to the start
height, one NAV_WAYPOINT per path vertex at WPNAV_SPEED = cruise speed, hold 2 s at the
goal. Each path is flown in calm air and with gusts over several wind seeds.

Tracking error is measured against the planned polyline: for every sample after
take-off until the goal is reached, the vector from the closest point of the path to the
vehicle, per axis (RMS, max) and as a distance. "Take-off drift" is the largest
horizontal distance from the start during the take-off. Medians over runs are reported.

Writes docs/bench/track_paper.json and docs/bench/track_paper.png (planned reference vs
tracked x, y, z over time, calm and gusty, for the first path).

    .venv/bin/python tools/track_paper.py [--seeds 5] [--wind-seeds 3] [--speed 2]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from gcs_planner.geo import GeoPoint, LocalFrame  # noqa: E402
from gcs_planner.mission.items import MissionItem  # noqa: E402
from gcs_planner.sim.autopilot import (  # noqa: E402
    SimCopter,
    FlightMode,
    MissionItemReached,
    SimConfig,
    StatusText,
)
from gcs_planner.sim.wind import WindParams  # noqa: E402

SCENARIO = REPO / "configs/scenarios/paper-narrow-start.yaml"
#: Where the scenario's (0, 0, 0) lies (Changsha, Hunan; any point would do).
ORIGIN = GeoPoint(28.18, 112.94, 60.0)
#: Stand-in when the planner is unavailable: a hand-made polyline through the gap along
#: y = 0..1.2 m, around tower 1 and up to the goal.
FALLBACK_PATH = np.array([[0.3, 0.3, 0.2], [0.6, 0.6, 1.0], [16.0, 0.6, 4.0],
                          [23.0, 5.0, 9.0], [22.0, 11.0, 12.5], [20.0, 18.0, 14.0]])
REL_ALT = 6  # MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


@dataclass(frozen=True)
class Flight:
    """Samples of one flight (scenario ENU, 20 Hz)."""

    t: np.ndarray  # s since the take-off started
    pos: np.ndarray  # (M, 3) tracked
    ref: np.ndarray  # (M, 3) the autopilot's position target (the timed plan)
    phase: np.ndarray  # (M,) 0 take-off, 1 following the path, 2 holding at the goal
    max_wind: float  # m/s, largest horizontal wind speed met


def plan_paths(seeds: int, planner_name: str) -> tuple[list[np.ndarray], dict]:
    """Plan and simplify the narrow-start path for planner seeds 0..seeds-1."""
    from gcs_planner.app.scenario import (
        budget_from_scenario,
        problem_from_scenario,
    )
    from gcs_planner.config import load_scenario
    from gcs_planner.planning.presets import planner_for
    from gcs_planner.planning.simplify import simplify

    sc = load_scenario(SCENARIO)
    problem = problem_from_scenario(sc)
    paths, raw, failed = [], [], 0
    for seed in range(seeds):
        result = planner_for(planner_name).solve(problem, budget_from_scenario(sc),
                                                 np.random.default_rng(seed))
        if not result.status.success:
            failed += 1
            continue
        raw.append(len(result.path))
        paths.append(simplify(result.path, problem.checker, problem.uav_radius,
                              sc.planner.max_turn_rad, seed))
    info = {"planner": planner_name, "planner_seeds": seeds, "planner_failures": failed,
            "raw_waypoints_median": statistics.median(raw) if raw else 0,
            "flown_waypoints": [len(p) for p in paths]}
    return paths, info


def mission_for(path: np.ndarray, frame: LocalFrame, hold_s: float) -> list[MissionItem]:
    """Home, take-off to the start height, a waypoint per vertex, hold at the goal."""
    items = [MissionItem(0, 0, 16), MissionItem(1, REL_ALT, 22, z=float(path[0, 2]))]
    for k, p in enumerate(path[1:]):
        g = frame.to_geodetic(p)
        hold = hold_s if k == len(path) - 2 else 0.0
        items.append(MissionItem(len(items), REL_ALT, 16, param1=hold,
                                 x=round(g.lat * 1e7), y=round(g.lon * 1e7),
                                 z=float(p[2] - 0.0)))
    return items


def fly(path: np.ndarray, speed: float, wind: WindParams, seed: int) -> Flight:
    """Fly ``path`` (scenario ENU) on the simulated copter; sample at 20 Hz."""
    start = np.array([path[0, 0], path[0, 1], 0.0])
    scen = LocalFrame(ORIGIN)
    home = scen.to_geodetic(start)
    ap = SimCopter(home, replace(SimConfig(), wind=wind, ekf_ready_after_s=1.0), seed)
    ap.set_param("WPNAV_SPEED", speed * 100.0)
    items = mission_for(path - start, LocalFrame(home), hold_s=2.0)
    ap.set_mission(items, has_home_item=True)
    ap.advance(1.2)
    ap.set_mode(FlightMode.GUIDED)
    ok, reason = ap.arm()
    if not ok:
        raise RuntimeError(reason)
    ap.start_mission()
    t0, last = ap.time_s, len(items) - 1
    rows, phase, max_wind, ph = [], [], 0.0, 0
    while ap.time_s - t0 < 600.0:
        ap.advance(0.05)
        events = ap.drain_events()
        for e in events:
            if isinstance(e, MissionItemReached) and e.seq == 1:
                ph = 1  # take-off done
            if isinstance(e, StatusText) and e.text == f"Reached command #{last}":
                ph = 2  # at the goal, holding
        rows.append((ap.time_s - t0, *ap.body.position, *ap.guidance.nav.pos))
        phase.append(ph)
        max_wind = max(max_wind, math.hypot(*ap.wind.velocity[:2]))
        if any(isinstance(e, MissionItemReached) and e.seq == last for e in events):
            break
    a = np.array(rows)
    return Flight(a[:, 0], a[:, 1:4] + start, a[:, 4:7] + start, np.array(phase), max_wind)


def closest_vectors(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """(M, 3) vectors from each point's closest point on the polyline to the point."""
    a, b = polyline[:-1][None], polyline[1:][None]
    ab = b - a
    pts = points[:, None, :]
    t = np.clip(((pts - a) * ab).sum(-1) / np.maximum((ab ** 2).sum(-1), 1e-12), 0.0, 1.0)
    d = pts - (a + t[..., None] * ab)
    best = (d ** 2).sum(-1).argmin(axis=1)
    return d[np.arange(len(points)), best]


def metrics(f: Flight, path: np.ndarray) -> dict:
    """Per-axis and total cross-track error after take-off; take-off drift."""
    follow = f.phase == 1
    e = closest_vectors(f.pos[follow], path)
    dist = np.linalg.norm(e, axis=1)
    takeoff = f.pos[f.phase == 0]
    drift = float(np.max(np.linalg.norm(takeoff[:, :2] - path[0, :2], axis=1))) \
        if len(takeoff) else 0.0
    lag = np.linalg.norm(f.pos[follow] - f.ref[follow], axis=1)
    out = {"rms_m": _rms(dist), "max_m": float(dist.max()),
           "takeoff_drift_m": drift, "flight_time_s": float(f.t[-1]),
           "reference_lag_rms_m": _rms(lag), "max_wind_mps": f.max_wind}
    for i, axis in enumerate("xyz"):
        out[f"rms_{axis}_m"] = _rms(e[:, i])
        out[f"max_{axis}_m"] = float(np.abs(e[:, i]).max())
    return out


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else 0.0


def summarise(runs: list[dict]) -> dict:
    """Median of every metric over runs, plus the worst RMS and max."""
    keys = runs[0].keys()
    out = {k: statistics.median(r[k] for r in runs) for k in keys}
    out["worst_rms_m"] = max(r["rms_m"] for r in runs)
    out["worst_max_m"] = max(r["max_m"] for r in runs)
    out["runs"] = len(runs)
    return out


def plot(path_png: Path, calm: Flight, gusty: Flight, gust: float) -> None:
    """Fig. 11: planned (reference) and tracked x, y, z over time, calm and gusty."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex="col")
    for col, (f, title) in enumerate(((calm, "no wind"), (gusty, f"gusts {gust:g} m/s"))):
        for row, axis in enumerate("xyz"):
            ax = axes[row, col]
            ax.plot(f.t, f.ref[:, row], "--", color="tab:blue", label="planned")
            ax.plot(f.t, f.pos[:, row], color="tab:red", lw=1.0, label="tracked")
            ax.set_ylabel(f"{axis} (m)")
            ax.grid(alpha=0.3)
        axes[0, col].set_title(f"narrow start, {title}")
        axes[2, col].set_xlabel("time since take-off (s)")
    axes[0, 0].legend(loc="lower right")
    fig.tight_layout()
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=path_png.parent)
    os.close(fd)
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path_png)


def write_json(path: Path, data: dict) -> None:
    """Atomic JSON write."""
    fd, tmp = tempfile.mkstemp(suffix=".json", dir=path.parent)
    with os.fdopen(fd, "w") as fh:
        json.dump(data, fh, indent=2, sort_keys=True)
        fh.write("\n")
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="planner seeds")
    ap.add_argument("--wind-seeds", type=int, default=3, help="gust seeds per path")
    ap.add_argument("--speed", type=float, default=2.0, help="cruise speed, m/s")
    ap.add_argument("--gust", type=float, default=5.0, help="gust speed, m/s")
    ap.add_argument("--planner", default="layered-goalbias")
    ap.add_argument("--fallback", action="store_true", help="fly the hand-made polyline")
    ap.add_argument("--out", type=Path, default=REPO / "docs/bench")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    wall0 = time.perf_counter()
    info: dict = {"scenario": str(SCENARIO.relative_to(REPO))}
    if args.fallback:
        paths, info["path_source"] = [FALLBACK_PATH], "hand-made stand-in polyline"
    else:
        paths, plan_info = plan_paths(args.seeds, args.planner)
        info.update(plan_info, path_source="planned and simplified")
        if not paths:
            print("planner found no path; flying the stand-in polyline")
            paths, info["path_source"] = [FALLBACK_PATH], "stand-in (planner failed)"
    calm_runs, gust_runs, first = [], [], None
    gusts = WindParams.gusts(args.gust)
    sim_s = fly_wall = fly_cpu = 0.0
    for k, path in enumerate(paths):
        t, c = time.perf_counter(), time.process_time()
        calm = fly(path, args.speed, WindParams(), seed=k)
        fly_wall += time.perf_counter() - t
        fly_cpu += time.process_time() - c
        calm_runs.append(metrics(calm, path))
        sim_s += calm.t[-1]
        for w in range(args.wind_seeds):
            t, c = time.perf_counter(), time.process_time()
            gusty = fly(path, args.speed, gusts, seed=1000 * k + w)
            fly_wall += time.perf_counter() - t
            fly_cpu += time.process_time() - c
            gust_runs.append(metrics(gusty, path))
            sim_s += gusty.t[-1]
            if first is None:
                first = (calm, gusty)
    wall = time.perf_counter() - wall0
    result = {
        **info, "cruise_speed_mps": args.speed,
        "gusts": {"speed_mps": args.gust, "sigma_xy_mps": gusts.gust_sigma_xy,
                  "sigma_z_mps": gusts.gust_sigma_z, "tau_s": gusts.gust_tau_s},
        "no_wind": summarise(calm_runs), "with_gusts": summarise(gust_runs),
        "targets": {"no_wind_rms_m": 0.3, "with_gusts_rms_m": 1.0},
        "wall_time_s": wall, "simulated_flight_s": sim_s,
        "sim_speed_factor": sim_s / fly_wall,  # simulated s per wall s, 400 Hz, one core
        "sim_speed_factor_cpu": sim_s / fly_cpu,  # per CPU second (other load excluded)
    }
    result["pass"] = (result["no_wind"]["rms_m"] < 0.3 and result["with_gusts"]["rms_m"] < 1.0)
    write_json(args.out / "track_paper.json", result)
    plot(args.out / "track_paper.png", *first, args.gust)
    _print_table(result)
    return 0


def _print_table(r: dict) -> None:
    print(f"path: {r['path_source']}  flown waypoints: {r.get('flown_waypoints', '-')}")
    print(f"{'case':<12}{'runs':>5}{'rms':>8}{'rms x':>8}{'rms y':>8}{'rms z':>8}"
          f"{'max':>8}{'drift':>8}{'time s':>8}")
    for case in ("no_wind", "with_gusts"):
        m = r[case]
        print(f"{case:<12}{m['runs']:>5}{m['rms_m']:>8.3f}{m['rms_x_m']:>8.3f}"
              f"{m['rms_y_m']:>8.3f}{m['rms_z_m']:>8.3f}{m['max_m']:>8.3f}"
              f"{m['takeoff_drift_m']:>8.3f}{m['flight_time_s']:>8.1f}")
    print(f"targets rms < 0.3 m calm, < 1 m gusty: {'PASS' if r['pass'] else 'FAIL'}"
          f"   ({r['simulated_flight_s']:.0f} s flown at {r['sim_speed_factor']:.0f}x real time,"
          f" {r['sim_speed_factor_cpu']:.0f}x per CPU second)")


if __name__ == "__main__":
    raise SystemExit(main())

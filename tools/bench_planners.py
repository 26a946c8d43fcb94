"""Benchmark every planner of ours and OMPL's RRT, RRTConnect, RRT*, BIT* on the scenarios.

Same scene checker (the FCL scene of each scenario file), same step (OMPL's range), same
time budget. For every run: success, time to first solution, collision checks, path
length / waypoints / vertical reversals / vertical travel / max turn before and after
``simplify``, and a full re-check (``check_path``: heading limit, sweep and 5 cm dense
clearance). Writes docs/bench/planners.json and the tables of docs/benchmarks.md
(between the BEGIN/END markers). Ratios are against OMPL RRTConnect in the same run.

    .venv/bin/python tools/bench_planners.py --seeds 100 --budget 10
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tools"))
sys.path.insert(0, str(REPO))

from ompl_baseline import OMPL_PLANNERS, solve_ompl  # noqa: E402

from gcs_planner.analysis.path import path_metrics
from gcs_planner.app.scenario import problem_from_scenario  # noqa: E402
from gcs_planner.config import load_scenario  # noqa: E402
from gcs_planner.planning.base import Budget
from gcs_planner.planning.heading import flight_problems  # noqa: E402
from gcs_planner.planning.presets import PRESETS, planner_for  # noqa: E402
from gcs_planner.planning.simplify import simplify  # noqa: E402
from gcs_planner.routing.check import check_path

#: every preset but the aliases of another's settings (layered-wide: bilayered's defaults)
OURS = ["bilayered", "layered-reach", "layered-bridge", "layered-batch", "layered-connect", "layered-goalbias",
        "layered", "layered-collisionfail", "rrt"]
#: planners that time out often (each failure costs the whole budget): run with --slow-seeds
SLOW = {"layered", "layered-collisionfail", "layered-goalbias", "rrt"}
#: their tree_nodes hold two trees
BIDIRECTIONAL = {name for name, p in PRESETS.items() if p.algorithm == "bilayered"}
GOAL_SCENARIOS = ["paper-open-start", "paper-narrow-start", "tension-both-sides", "crossarm-viewpoint"]
GROWTH = "paper-free-growth"


def _path_record(path: np.ndarray, problem, max_turn: float) -> dict:
    bounds = (problem.bounds_min, problem.bounds_max)
    step = problem.params.step
    m = path_metrics(path, step=step)  # max turn as flown: points closer than the step merged
    bad = check_path(path, problem.checker, problem.uav_radius, problem.params.max_turn_rad, bounds)
    flown = flight_problems(path, step, problem.params.max_turn_rad, problem.goal_tolerance)
    return {
        "length_m": m.length_m, "waypoints": m.waypoints, "vertical_reversals": m.vertical_reversals,
        "vertical_travel_m": m.vertical_travel_m, "max_turn_deg": m.max_turn_deg,
        "min_segment_m": m.min_segment_m, "flight_violations": len(flown),
        "heading_violations": sum("turns" in v for v in bad),
        "clearance_violations": sum("turns" not in v for v in bad),
    }


def run_one(name: str, problem, budget_s: float, seed: int) -> dict:
    """One planning run plus its simplification and re-check."""
    if name in OMPL_PLANNERS:
        r = solve_ompl(name, problem, budget_s, seed)
        ok, t, path, checks, nodes, extra = r.success, r.time_s, r.path, r.collision_checks, r.nodes, {}
        max_turn = math.pi  # OMPL knows no heading limit: simplify without one
    else:
        res = planner_for(name).solve(problem, Budget(time_s=budget_s), seed)
        s = res.stats
        ok, t, path, checks, nodes = res.success, s.wall_time_s, res.path, s.collision_checks, s.nodes
        extra = {"iterations": s.iterations, "heading_rejections": s.heading_rejections,
                 "collision_rejections": s.collision_rejections, "layer_changes": s.layer_changes,
                 "closest_to_goal_m": math.nan if name in BIDIRECTIONAL else
                 float(np.min(np.linalg.norm(res.tree_nodes - problem.goal, axis=1)))}
        max_turn = problem.params.max_turn_rad
    rec = {"planner": name, "seed": seed, "success": bool(ok), "time_s": t, "collision_checks": checks,
           "nodes": nodes, **extra}
    if ok:
        rec["raw"] = _path_record(path, problem, max_turn)
        simple = simplify(path, problem.checker, problem.uav_radius, max_turn, seed,
                          step=problem.params.step if name not in OMPL_PLANNERS else 0.0,
                          goal_tolerance=problem.goal_tolerance)
        rec["simplified"] = _path_record(simple, problem, max_turn)
    return rec


def growth_run(name: str, problem, max_nodes: int, seed: int) -> dict:
    """The article's experiment 1: grow to ``max_nodes`` and measure the height spread."""
    res = planner_for(name).solve(problem, Budget(time_s=60.0, max_nodes=max_nodes), seed)
    z, par = res.tree_nodes[:, 2], res.tree_parents
    child = np.flatnonzero(par >= 0)
    dz = np.abs(z[child] - z[par[child]])
    return {"planner": name, "seed": seed, "status": res.status.value, "nodes": res.stats.nodes,
            "iterations": res.stats.iterations, "time_s": res.stats.wall_time_s,
            "z_std_m": float(np.std(z)), "z_p5_p95_m": float(np.percentile(z, 95) - np.percentile(z, 5)),
            "mean_edge_dz_m": float(dz.mean()), "layer_changes": res.stats.layer_changes}


def _q(values: list[float], q: float) -> float:
    # "higher": an order statistic, so a failure's +inf never gets interpolated into NaN
    return float(np.percentile(values, q, method="higher")) if values else math.nan


def summarise(runs: list[dict], budget_s: float, dz_min: float) -> dict:
    """Per-planner figures for one scenario (failures count as +inf time)."""
    times = [r["time_s"] if r["success"] else math.inf for r in runs]
    good = [r for r in runs if r["success"]]

    def med(key: str, part: str) -> float:
        return _q([r[part][key] for r in good], 50)

    return {
        "runs": len(runs), "success_rate": len(good) / len(runs) if runs else math.nan,
        "time_median_s": _q(times, 50), "time_p90_s": _q(times, 90),
        "length_raw_m": med("length_m", "raw"), "length_simplified_m": med("length_m", "simplified"),
        "waypoints_simplified": med("waypoints", "simplified"),
        "reversals_raw": med("vertical_reversals", "raw"), "reversals_simplified": med("vertical_reversals", "simplified"),
        "reversals_simplified_max": max((r["simplified"]["vertical_reversals"] for r in good), default=math.nan),
        "vtravel_ratio_simplified": med("vertical_travel_m", "simplified") / dz_min if dz_min > 0 else math.nan,
        "max_turn_raw_deg": max((r["raw"]["max_turn_deg"] for r in good), default=math.nan),
        "max_turn_simplified_deg": max((r["simplified"]["max_turn_deg"] for r in good), default=math.nan),
        "min_segment_m": min((r[p].get("min_segment_m", math.nan) for r in good for p in ("raw", "simplified")),
                             default=math.nan),
        "flight_violations": sum(1 for r in good for p in ("raw", "simplified") if r[p].get("flight_violations", 0)),
        "heading_violations": sum(r[p]["heading_violations"] for r in good for p in ("raw", "simplified")),
        "clearance_violations": sum(r[p]["clearance_violations"] for r in good for p in ("raw", "simplified")),
        "checks_per_solution": _q([r["collision_checks"] for r in good], 50),
        "heading_rejection_share": _q([r["heading_rejections"] / max(1, r["iterations"]) for r in runs if "iterations" in r], 50),
        "collision_rejection_share": _q([r["collision_rejections"] / max(1, r["iterations"]) for r in runs if "iterations" in r], 50),
        "closest_to_goal_m": _q([r["closest_to_goal_m"] for r in runs if not math.isnan(r.get("closest_to_goal_m", math.nan))], 50),
        "budget_s": budget_s,
    }


def write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.chmod(tmp, 0o644)  # mkstemp makes it private
    os.replace(tmp, path)


def _fmt(x: float, nd: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "timeout"
    return f"{x:.{nd}f}" if isinstance(x, float) else str(x)


def markdown(report: dict) -> str:
    """The tables for docs/benchmarks.md."""
    lines = [f"Run: {report['date']}, budget {report['budget_s']} s, seeds {report['seeds']} "
             f"({report['slow_seeds']} for {', '.join(sorted(SLOW))}), {report['wall_s']:.0f} s wall.", ""]
    if report.get("merged_from"):
        rerun = ", ".join(report.get("rerun", [])) or "that run's planners"
        lines[0] = (f"Run: {report['date']}, budget {report['budget_s']} s, {report['seeds']} seeds for "
                    f"{rerun} (interleaved seed by seed), {report['wall_s']:.0f} s wall; the other planners'"
                    f" runs (see the runs column) are kept from the file of {report['merged_from']}.")
    for sc, data in report["scenarios"].items():
        base = data["summary"].get("ompl-rrtconnect", {}).get("time_median_s", math.nan)
        lines += [f"### {sc}", "",
                  "| planner | runs | success | t median (s) | t p90 (s) | x RRTConnect | length raw / simpl. (m) "
                  "| waypoints simpl. | reversals raw / simpl. (max) | vert. travel / min "
                  "| max turn flown raw / simpl. (deg) | min segment (m) "
                  "| checks / solution | heading, clearance violations | paths breaking the limit as flown |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for name, s in data["summary"].items():
            ratio = s["time_median_s"] / base if base and math.isfinite(base) and base > 0 else math.nan
            lines.append(
                f"| {name} | {s['runs']} | {s['success_rate']:.0%} | {_fmt(s['time_median_s'])} | {_fmt(s['time_p90_s'])} "
                f"| {_fmt(ratio, 2)} | {_fmt(s['length_raw_m'], 1)} / {_fmt(s['length_simplified_m'], 1)} "
                f"| {_fmt(s['waypoints_simplified'], 0)} | {_fmt(s['reversals_raw'], 0)} / {_fmt(s['reversals_simplified'], 0)} "
                f"({_fmt(s['reversals_simplified_max'], 0)}) | {_fmt(s['vtravel_ratio_simplified'], 2)} "
                f"| {_fmt(s['max_turn_raw_deg'], 1)} / {_fmt(s.get('max_turn_simplified_deg', math.nan), 1)} "
                f"| {_fmt(s.get('min_segment_m', math.nan), 3)} | {_fmt(s['checks_per_solution'], 0)} "
                f"| {s['heading_violations']}, {s['clearance_violations']} | {s.get('flight_violations', '-')} |")
        lines += ["", "Where the samples of our planners go (median share of iterations; closest tree node to the goal):", "",
                  "| planner | heading-rejected | collision-rejected | closest to goal (m) |", "| --- | --- | --- | --- |"]
        for name, s in data["summary"].items():
            if not math.isnan(s["heading_rejection_share"]):
                lines.append(f"| {name} | {s['heading_rejection_share']:.0%} | {s['collision_rejection_share']:.0%} "
                             f"| {_fmt(s['closest_to_goal_m'], 2)} |")
        lines.append("")
    if report.get("growth"):
        lines += [f"### {GROWTH} (2000 nodes, no goal)", "",
                  "| planner | runs | median time (s) | iterations | z std (m) | z p5-p95 (m) | mean edge dz (m) | layer changes |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for name, runs in report["growth"].items():
            def m(k: str) -> float:
                return _q([r[k] for r in runs], 50)
            lines.append(f"| {name} | {len(runs)} | {_fmt(m('time_s'))} | {_fmt(m('iterations'), 0)} | {_fmt(m('z_std_m'), 2)} "
                         f"| {_fmt(m('z_p5_p95_m'), 2)} | {_fmt(m('mean_edge_dz_m'), 3)} | {_fmt(m('layer_changes'), 0)} |")
    return "\n".join(lines) + "\n"


def update_doc(md: str, doc: Path, marker: str = "bench_planners") -> None:
    """Replace the text between the BEGIN/END markers of docs/benchmarks.md."""
    begin, end = f"<!-- BEGIN {marker} -->", f"<!-- END {marker} -->"
    text = doc.read_text() if doc.exists() else f"# Benchmarks\n\n{begin}\n{end}\n"
    if begin not in text:
        text += f"\n{begin}\n{end}\n"
    head, rest = text.split(begin, 1)
    tail = rest.split(end, 1)[1]
    write_atomic(doc, f"{head}{begin}\n{md}{end}{tail}")


def render(json_path: Path, doc: Path) -> None:
    """Recompute the summaries of a saved run and rewrite the JSON and the tables."""
    report = json.loads(json_path.read_text())
    for sc, data in report["scenarios"].items():
        runs = data["runs"]
        scenario = load_scenario(REPO / f"configs/scenarios/{sc}.yaml")
        dz_min = data["dz_min"] = abs(scenario.goal[2] - scenario.start[2])
        data["summary"] = {k: summarise(v, report["budget_s"], dz_min) for k, v in runs.items()}
    write_atomic(json_path, json.dumps(report, indent=1, default=float))
    update_doc(markdown(report), doc)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--slow-seeds", type=int, default=None, help="seeds for the planners in SLOW")
    ap.add_argument("--budget", type=float, default=10.0, help="time budget per run (s)")
    ap.add_argument("--scenarios", nargs="*", default=GOAL_SCENARIOS)
    ap.add_argument("--planners", nargs="*", default=OURS + list(OMPL_PLANNERS))
    ap.add_argument("--growth-seeds", type=int, default=10)
    ap.add_argument("--json", type=Path, default=REPO / "docs/bench/planners.json")
    ap.add_argument("--doc", type=Path, default=REPO / "docs/benchmarks.md")
    ap.add_argument("--render", action="store_true", help="only re-summarise --json into --doc")
    ap.add_argument("--merge", action="store_true", help="keep the other planners' runs of --json")
    ap.add_argument("--plain", action="store_true",
                    help="every planner on tools/plain_checker.py (one FCL mesh, spheres, 0.1 m motion "
                         "resolution); writes docs/bench/planners-plain.json and its own doc section")
    args = ap.parse_args(argv)
    marker = "bench_planners"
    if args.plain:
        marker = "bench_planners_plain"
        if args.json == REPO / "docs/bench/planners.json":
            args.json = REPO / "docs/bench/planners-plain.json"
    if args.render:
        render(args.json, args.doc)
        return
    slow_seeds = args.seeds if args.slow_seeds is None else args.slow_seeds
    t0 = time.perf_counter()
    report = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "budget_s": args.budget,
              "seeds": args.seeds, "slow_seeds": slow_seeds, "scenarios": {}, "growth": {}, "wall_s": 0.0}

    def save() -> None:
        report["wall_s"] = time.perf_counter() - t0
        write_atomic(args.json, json.dumps(report, indent=1, default=float))
        update_doc(markdown(report), args.doc, marker)

    if args.growth_seeds and not args.merge and not args.plain:
        problem = problem_from_scenario(load_scenario(REPO / f"configs/scenarios/{GROWTH}.yaml"))
        for name in ["rrt", "layered", "layered-collisionfail"]:
            report["growth"][name] = [growth_run(name, problem, 2000, s) for s in range(args.growth_seeds)]
        save()
    if args.merge and args.json.exists():
        old = json.loads(args.json.read_text())
        report["merged_from"] = old.get("date")
        report["rerun"] = list(args.planners)
        report["growth"] = report["growth"] or old.get("growth", {})
        report["scenarios"] = old.get("scenarios", {})
    for sc in args.scenarios:
        problem = problem_from_scenario(load_scenario(REPO / f"configs/scenarios/{sc}.yaml"))
        if args.plain:
            from plain_checker import PlainChecker

            problem = dataclasses.replace(problem, checker=PlainChecker.from_scene(problem.checker))
        dz_min = abs(float(problem.goal[2] - problem.start[2]))
        kept = {k: v for k, v in report["scenarios"].get(sc, {}).get("runs", {}).items() if k not in args.planners}
        runs: dict[str, list[dict]] = {name: [] for name in args.planners}
        counts = {name: slow_seeds if name in SLOW else args.seeds for name in args.planners}
        # seeds outside, planners inside: a change of machine load hits every planner alike
        for seed in range(max(counts.values(), default=0)):
            for name in args.planners:
                if seed < counts[name]:
                    runs[name].append(run_one(name, problem, args.budget, seed))
            both = {**kept, **runs}
            every = {k: both[k] for k in OURS + list(OMPL_PLANNERS) if k in both}
            report["scenarios"][sc] = {"summary": {k: summarise(v, args.budget, dz_min) for k, v in every.items() if v},
                                       "dz_min": dz_min, "runs": every}
            save()
        print(f"{sc}: " + ", ".join(f"{k} {sum(r['success'] for r in v)}/{len(v)}" for k, v in runs.items())
              + f" ({time.perf_counter() - t0:.0f} s)", flush=True)
    print(markdown(report))


if __name__ == "__main__":
    main()

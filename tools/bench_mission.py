#!/usr/bin/env python3
"""Benchmark: plan the whole example line (every viewpoint) with each of our planners.

For each planner, ``plan_site`` runs once per seed; the table gives medians over the
seeds of the total time, time per tower, and the share of the time spent in leg
planning (search + simplification, incl. the straight-segment test of direct legs),
in the dense re-check, and in the rest (scene build, viewpoints, ordering, mission
encoding). The baseline of the ratio column is the first planner of the run (default:
classic "rrt"), measured in the same run. ``--seeds-for layered=3`` runs a slow planner
on fewer seeds (the seed count is in the table). Target: under 5 s per tower.
Writes docs/bench/mission.json.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from gcs_planner.config import load_site  # noqa: E402
from gcs_planner.errors import PlanningError  # noqa: E402
from gcs_planner.pipeline import plan_site  # noqa: E402

PLANNERS = ("rrt", "layered-connect", "layered")


def run_once(site, planner: str, seed: int) -> dict:
    """One full plan; its timing split, or the failure."""
    t0 = time.perf_counter()
    try:
        out = plan_site(site, planner=planner, seed=seed)
    except PlanningError as exc:
        return {"ok": False, "total_s": time.perf_counter() - t0, "error": str(exc)}
    t = out.summary["timing"]
    return {"ok": True, "total_s": t["total_s"], "planning_s": t["planning_s"],
            "checking_s": t["checking_s"], "legs_planned": out.summary["legs_planned"],
            "legs": out.summary["legs"], "viewpoints": out.summary["viewpoints_planned"]}


def summarise(runs: list[dict], towers: int) -> dict:
    ok = [r for r in runs if r["ok"]]
    med = lambda key: statistics.median(r[key] for r in ok) if ok else float("nan")  # noqa: E731
    total = med("total_s")
    return {
        "runs": len(runs), "failures": len(runs) - len(ok),
        "median_total_s": total, "median_per_tower_s": total / towers,
        "share_planning": med("planning_s") / total if ok else float("nan"),
        "share_checking": med("checking_s") / total if ok else float("nan"),
        "median_legs": med("legs"), "median_legs_planned": med("legs_planned"),
        "viewpoints": med("viewpoints"),
        "errors": sorted({r["error"] for r in runs if not r["ok"]})[:3],
    }


def _json_safe(obj):
    """NaN (no successful run) becomes null: strict JSON has no NaN."""
    if isinstance(obj, float) and obj != obj:
        return None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_json_safe(v) for v in obj]
    return obj


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--site", type=Path, default=REPO / "configs" / "sites" / "line-220kv.yaml")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--planners", nargs="+", default=list(PLANNERS))
    ap.add_argument("--seeds-for", action="append", default=[], metavar="NAME=N",
                    help="fewer (or more) seeds for one planner")
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "bench" / "mission.json")
    args = ap.parse_args(argv)
    site = load_site(args.site)
    towers = len(site.towers)
    seeds = {name: args.seeds for name in args.planners}
    seeds.update({k: int(v) for k, v in (s.split("=") for s in args.seeds_for)})
    results = {}
    for name in args.planners:
        runs = []
        for seed in range(seeds[name]):
            runs.append(run_once(site, name, seed))
            print(f"  {name} seed {seed}: {runs[-1]['total_s']:.1f} s "
                  f"{'ok' if runs[-1]['ok'] else 'FAILED'}", file=sys.stderr, flush=True)
        results[name] = summarise(runs, towers)
    baseline = args.planners[0]
    base = results[baseline]["median_total_s"]
    print(f"{args.site.name}: {towers} towers; medians over the seeds")
    print(f"{'planner':<16}{'seeds':>6}{'total s':>9}{'s/tower':>9}{'plan %':>8}{'check %':>9}"
          f"{'rest %':>8}{'vs ' + baseline:>12}{'fail':>6}")
    for name, r in results.items():
        rest = 1.0 - r["share_planning"] - r["share_checking"]
        ratio = r["median_total_s"] / base if base else float("nan")
        r["ratio_vs_baseline"] = ratio
        print(f"{name:<16}{r['runs']:>6}{r['median_total_s']:>9.2f}{r['median_per_tower_s']:>9.2f}"
              f"{100 * r['share_planning']:>8.1f}{100 * r['share_checking']:>9.1f}"
              f"{100 * rest:>8.1f}{ratio:>12.2f}{r['failures']:>6}")
    doc = {"site": args.site.name, "towers": towers, "seeds": seeds,
           "baseline": baseline, "target_per_tower_s": 5.0, "planners": results}
    doc = _json_safe(doc)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    tmp.replace(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())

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

``--per-tower`` plans each tower as its own sortie (``slice_towers``, as
configs/batch/line-220kv-sorties.yaml does: the neighbours stay as obstacles, full
photo-point list) and prints one row per planner and tower type: median seconds per
sortie and the share in leg planning (target: under 2 s per tower on one core).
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

from gcs_planner.app.plan import plan_site  # noqa: E402
from gcs_planner.config import load_site  # noqa: E402
from gcs_planner.errors import PlanningError  # noqa: E402
from gcs_planner.fileio import write_atomic  # noqa: E402

PLANNERS = ("rrt", "layered-connect", "layered")


def per_tower(site, planners: list[str], seeds: int) -> dict:
    """Each tower as its own sortie; medians per planner and tower type."""
    from gcs_planner.app.line_slice import slice_towers

    out: dict = {}
    for name in planners:
        rows: dict[str, list[dict]] = {}
        for seed in range(seeds):  # seeds outside: a load change hits every tower alike
            for i, tower in enumerate(site.towers, start=1):
                r = run_once(slice_towers(site, i, i), name, seed)
                r["tower"] = tower.id
                rows.setdefault(tower.type, []).append(r)
                print(f"  {name} seed {seed} {tower.id} ({tower.type}): {r['total_s']:.2f} s "
                      f"{'ok' if r['ok'] else 'FAILED ' + r['error']}", file=sys.stderr, flush=True)
        out[name] = {}
        for kind, runs in sorted(rows.items()):
            ok = [r for r in runs if r["ok"]]
            med = lambda key: statistics.median(r[key] for r in ok) if ok else float("nan")  # noqa: E731
            out[name][kind] = {"sorties": len(runs), "failures": len(runs) - len(ok),
                               "median_total_s": med("total_s"), "median_planning_s": med("planning_s"),
                               "median_length_m": med("length_m"),
                               "max_total_s": max((r["total_s"] for r in ok), default=float("nan"))}
    print(f"{'planner':<16}{'type':<6}{'sorties':>8}{'total s':>9}{'plan s':>8}{'max s':>8}{'route m':>9}{'fail':>6}")
    for name, kinds in out.items():
        for kind, r in kinds.items():
            print(f"{name:<16}{kind:<6}{r['sorties']:>8}{r['median_total_s']:>9.2f}{r['median_planning_s']:>8.2f}"
                  f"{r['max_total_s']:>8.2f}{r['median_length_m']:>9.0f}{r['failures']:>6}")
    return out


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
            "legs": out.summary["legs"], "viewpoints": out.summary["viewpoints_planned"],
            "length_m": out.summary["total_length_m"]}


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
    ap.add_argument("--per-tower", action="store_true", help="one sortie per tower, rows per tower type")
    args = ap.parse_args(argv)
    site = load_site(args.site)
    if args.per_tower:
        doc = _json_safe({"site": args.site.name, "seeds": args.seeds, "target_per_tower_s": 2.0,
                          "per_tower_type": per_tower(site, args.planners, args.seeds)})
        out = args.out.with_name(args.out.stem + "-per-tower.json")
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
        return 0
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
    write_atomic(args.out, json.dumps(doc, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

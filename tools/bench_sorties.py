#!/usr/bin/env python3
"""Benchmark: a line's towers (the 100-tower CSV ledger) split into battery-sized sorties.

Plans the first ``--towers`` towers of the ledger with ``plan_sorties`` (every sortie
really planned and costed), and reports the sortie count, the mean battery use (energy
over usable energy), the worst margin, towers per sortie, the plans it took and the
wall time. Prints a table and writes docs/bench/sorties.json.

    python tools/bench_sorties.py --towers 12
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from gcs_planner.app.sorties import plan_sorties, sortie_summary  # noqa: E402
from gcs_planner.config import load_site  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    """Command line entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ledger", type=Path, default=REPO / "configs" / "ledgers" / "line-100.csv")
    ap.add_argument("--towers", type=int, default=12, help="first N towers of the ledger")
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "bench" / "sorties.json")
    args = ap.parse_args(argv)
    site = load_site(args.ledger)
    ids = tuple(t.id for t in site.towers[:args.towers])
    site = replace(site, inspection=replace(site.inspection, towers=ids))
    log: list[str] = []
    t0 = time.perf_counter()
    sorties = plan_sorties(site, echo=log.append)
    wall = time.perf_counter() - t0
    rows = [sortie_summary(s) for s in sorties]
    use = [1 - r["margin"] for r in rows]
    result = {
        "ledger": args.ledger.name, "towers": len(ids), "battery": vars(site.uav.battery) | {
            "usable_wh": site.uav.battery.usable_wh},
        # a plan is a costed try ("fits" / "too much") or a take-off point refused ("trying")
        "sorties": len(rows), "plans": sum(("Wh," in line) or ("trying" in line) for line in log),
        "wall_s": round(wall, 1),
        "mean_battery_use": round(statistics.mean(use), 3),
        "worst_margin": round(min(r["margin"] for r in rows), 3),
        "towers_per_sortie": [len(r["towers"]) for r in rows],
        "rows": [{k: r[k] for k in ("sortie", "towers", "time_s", "energy_wh", "margin", "items")}
                 for r in rows],
        "log": log,
        "note": "wall time on the shared 2-core machine, loaded by other sessions",
    }
    print(f"{'sortie':>6} {'towers':>12} {'min':>6} {'Wh':>6} {'margin':>7} {'items':>6}")
    for r in rows:
        print(f"{r['sortie']:>6} {r['towers'][0] + '-' + r['towers'][-1]:>12} {r['time_s'] / 60:>6.1f}"
              f" {r['energy_wh']:>6.0f} {100 * r['margin']:>6.0f}% {r['items']:>6}")
    print(f"{len(rows)} sorties for {len(ids)} towers, mean battery use {100 * result['mean_battery_use']:.0f} %,"
          f" worst margin {100 * result['worst_margin']:.0f} %, {result['plans']} plans, {wall:.0f} s")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

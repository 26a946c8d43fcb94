#!/usr/bin/env python3
"""Benchmark batch throughput: towers per minute on 1 and 2 local workers and on a
2-worker Dask LocalCluster, in the same run, over the same jobs.

The line (default: configs/sites/line-100.yaml) is cut into slices of ``--slice``
towers, one job each. Prints a table and writes docs/bench/batch.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from gcs_planner.batch import BatchJob, BatchSpec, run_batch  # noqa: E402
from gcs_planner.batch.executors import ExecutorChoice  # noqa: E402
from gcs_planner.config import load_site  # noqa: E402


def _spec(site: Path, n_towers: int, size: int, targets: str | None) -> BatchSpec:
    jobs = []
    for first in range(1, n_towers + 1, size):
        last = min(first + size - 1, n_towers)
        jobs.append(BatchJob(name=f"t{first:03d}-{last:03d}", site=str(site), towers=(first, last),
                             report=False))  # planning throughput: no HTML reports
    return BatchSpec(source="bench", jobs=tuple(jobs))


def _run(spec: BatchSpec, choice: ExecutorChoice, towers: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        t0 = time.perf_counter()
        results = run_batch(spec, Path(tmp), choice, force=True)
        wall = time.perf_counter() - t0
    failed = [r.name for r in results if r.status != "ok"]
    return {"executor": choice.label, "wall_s": round(wall, 2), "failed": failed,
            "towers_per_min": round(towers / wall * 60.0, 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--site", type=Path, default=REPO / "configs/sites/line-100.yaml")
    ap.add_argument("--towers", type=int, default=100, help="first N towers of the line")
    ap.add_argument("--slice", type=int, default=5, help="towers per job")
    ap.add_argument("--json", type=Path, default=REPO / "docs/bench/batch.json")
    args = ap.parse_args(argv)
    n = min(args.towers, len(load_site(args.site).towers))
    spec = _spec(args.site, n, args.slice, None)
    rows = [_run(spec, c, n) for c in (ExecutorChoice(workers=1), ExecutorChoice(workers=2),
                                        ExecutorChoice(dask_local=2))]
    base, pool2, dask2 = (r["towers_per_min"] for r in rows)
    report = {"site": str(args.site.relative_to(REPO) if args.site.is_relative_to(REPO) else args.site),
              "towers": n, "jobs": len(spec.jobs), "runs": rows,
              "speedup_2_workers": round(pool2 / base, 3),
              "dask_vs_pool": round(dask2 / pool2, 3)}
    print(f"{'executor':34s} {'wall s':>8s} {'towers/min':>11s} failed")
    for r in rows:
        print(f"{r['executor']:34s} {r['wall_s']:8.1f} {r['towers_per_min']:11.1f} {len(r['failed'])}")
    print(f"speed-up 1 -> 2 workers: {report['speedup_2_workers']:.2f}x (target >= 1.8x); "
          f"Dask / pool: {report['dask_vs_pool']:.2f} (target >= 0.9)")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

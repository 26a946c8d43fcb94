#!/usr/bin/env python3
"""Benchmark: collision-query rates of the FCL scene.

Scenes: the article's (two 20 m JG3 towers at (10, 10) and (26, 26) in
(0,0,0)-(36,36,24), no inflation), with and without the towers' solid hulls, and a
5-tower 220 kV line site built here (spans 350 m, a bend, different ground heights,
RTK margins). Workloads: random segments of the article's step (0.3 m) and of 3 m
(shortcut checks) inside the workspace (site: within 40 m of a tower, the lowest
60 m above the ground), vehicle radius 0.3 m; point_free and clearance on random
points. Each rate is the median over ``--runs`` runs of ``--queries`` queries with
different seeds. Baseline (ratio column): the same
segment queries tested against every object without the broad phase, measured in the
same run on fewer queries. Writes docs/bench/scene.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from gcs_planner.config import (  # noqa: E402
    LineSpec,
    SafetySpec,
    Scenario,
    ScenarioTower,
    Site,
    TowerSpec,
)
from gcs_planner.geo import GeoPoint, LocalFrame  # noqa: E402
from gcs_planner.scene import build_scene  # noqa: E402
from gcs_planner.scene.build import scene_from_scenario  # noqa: E402
from gcs_planner.fileio import write_atomic  # noqa: E402

RADIUS = 0.3


def article_scene(solid: bool):
    sc = Scenario(
        "article", "bench", (0, 0, 0), (36, 36, 24), (0.3, 0.3, 0.2), (20, 18, 14),
        towers=(ScenarioTower("JG3", 20.0, 10.0, 10.0, 45.0), ScenarioTower("JG3", 20.0, 26.0, 26.0, 45.0)),
    )
    return scene_from_scenario(sc, solid_towers=solid)


def line_site() -> Site:
    home = GeoPoint(28.2, 112.94, 80.0)
    frame = LocalFrame(home)
    rows = [("N1", "JG3", 40, 0, 82), ("N2", "ZM", 390, 0, 90), ("N3", "ZB", 740, 0, 97),
            ("N4", "JG3", 1090, 0, 104), ("N5", "ZM", 1430, -80, 99)]
    heads = [90.0, 90.0, 90.0, 96.5, 103.0]
    towers = []
    for (tid, typ, e, n, alt), hd in zip(rows, heads):
        g = frame.to_geodetic(np.array([e, n, alt - home.alt], float))
        towers.append(TowerSpec(tid, typ, 36.0, g.lat, g.lon, alt, hd))
    line = LineSpec("L1", tuple(r[0] for r in rows), 220.0, sag=9.0)
    return Site("bench-line", "bench", home, tuple(towers), (line,), safety=SafetySpec(positioning_uncertainty=0.1))


def _segments(scene, n: int, length: float, seed: int, top: float | None):
    rng = np.random.default_rng(seed)
    lo, hi = scene.bounds_min.copy(), scene.bounds_max.copy()
    if top is not None:
        hi[2] = lo[2] + top
    p = rng.uniform(lo, hi, (n, 3))
    if top is not None:  # a site: within 40 m of a tower, the lowest ``top`` m above ground
        centres = np.array([t.origin for t in scene.towers])[rng.integers(len(scene.towers), size=n)]
        p[:, :2] = centres[:, :2] + rng.uniform(-40.0, 40.0, (n, 2))
        p[:, 2] = scene.ground_z(p[:, 0], p[:, 1]) + rng.uniform(0.0, top, n)
        hi[2] = scene.bounds_max[2]
    d = rng.normal(size=(n, 3))
    d *= length / np.linalg.norm(d, axis=1)[:, None]
    return p, np.clip(p + d, lo, hi)


def _rate(fn, n: int) -> float:
    t0 = time.perf_counter()
    fn()
    return n / (time.perf_counter() - t0)


def bench(name: str, scene, args, top: float | None) -> list[dict]:
    rows = []
    for length in (0.3, 3.0):
        rates, base, blocked = [], [], []
        for run in range(args.runs):
            P, Q = _segments(scene, args.queries, length, run, top)
            rates.append(_rate(lambda: scene.segments_free(P, Q, RADIUS), len(P)))
            blocked.append(float(1 - scene.segments_free(P[:2000], Q[:2000], RADIUS).mean()))
            nb = args.baseline_queries
            base.append(_rate(lambda: [scene.segment_free_exhaustive(p, q, RADIUS) for p, q in zip(P[:nb], Q[:nb])], nb))
        med = statistics.median(rates)
        rows.append({"scene": name, "query": f"segment_free {length:g} m", "rate_per_s": med,
                     "baseline_per_s": statistics.median(base), "speedup": med / statistics.median(base),
                     "blocked_share": statistics.median(blocked), "objects": len(scene.parts)})
    for label, fn in (("point_free", lambda p: scene.point_free(p, RADIUS)), ("clearance", scene.clearance)):
        rates = []
        for run in range(args.runs):
            P, _ = _segments(scene, args.queries // 4, 0.0, 100 + run, top)
            rates.append(_rate(lambda: [fn(p) for p in P], len(P)))
        rows.append({"scene": name, "query": label, "rate_per_s": statistics.median(rates),
                     "objects": len(scene.parts)})
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--queries", type=int, default=20000)
    ap.add_argument("--baseline-queries", type=int, default=300)
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "bench" / "scene.json")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    line = build_scene(line_site())
    build_s = time.perf_counter() - t0
    rows = bench("article (lattice + hulls)", article_scene(True), args, None)
    rows += bench("article (lattice only)", article_scene(False), args, None)
    rows += bench("5-tower line", line, args, 60.0)
    print(f"{'scene':26} {'query':20} {'rate/s':>9} {'baseline/s':>10} {'speedup':>8} {'blocked':>8} {'objects':>8}")
    for r in rows:
        extra = (f"{r['baseline_per_s']:10.0f} {r['speedup']:8.1f} {r['blocked_share']:8.2f}"
                 if "speedup" in r else f"{'':10} {'':8} {'':8}")
        print(f"{r['scene']:26} {r['query']:20} {r['rate_per_s']:9.0f} {extra} {r['objects']:8d}")
    doc = {"bench": "scene", "runs": args.runs, "queries": args.queries, "radius": RADIUS,
           "line_build_s": build_s, "cpu_count": os.cpu_count(), "rows": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out, json.dumps(doc, indent=2) + "\n")
    print(f"line scene build {build_s:.2f} s; wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

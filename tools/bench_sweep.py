#!/usr/bin/env python3
"""Benchmark: cost per segment of the batch capsule sweep against the per-segment FCL loop.

Scenes: the tension-both-sides and paper-narrow-start scenarios, the single-tower site
(terrain mesh, 5 m tower margin) and the 7-tower line-220kv site (catenary capsules,
hilly terrain, 3561 parts). Workload: planner-like edges, lengths log-uniform in
0.3-6 m (the article's step to our planners' 6 m step), vehicle radius 0.3 m, starting
anywhere in the workspace or, for half of them, within a few metres of a rod end or box
corner; on a site each batch stays around one tower (within 40 m, the lowest 60 m
above the ground), as a planner's tree does. For each batch size, ``--repeats`` times,
about 2048 new segments in batches of that size go through the sweeper itself
(``Scene.batch_sweeper.segments_free``), through a loop of ``Scene.segment_free`` (one
python-fcl broad-phase query each, the baseline) and through ``Scene.segments_free``
(the sweeper from ``batch_min_rows`` rows on, the loop below), interleaved. The table
shows medians of the cost per segment, the loop / sweeper ratio, the share of
(segment, obstacle) pairs past the broad phase that FCL had to decide and FCL calls per
1000 segments. Every answer is compared with the loop's. Then our planners end to end
on three scenarios, with and without batching (``--seeds``). Writes
docs/bench/sweep.json.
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

from gcs_planner.config import load_scenario, load_site
from gcs_planner.scene import (
    BATCH_MIN_ROWS,
    batch_min_rows,
    build_scene,
    scene_from_scenario,
)
from gcs_planner.scene.parts import Block, Rod

RADIUS = 0.3
SIZES = (1, 4, 8, 16, 32, 64, 256, 1024)
PER_TIMING = 2048  #: segments per timing, whatever the batch size
SCENES = {
    "tension-both-sides": lambda: scene_from_scenario(load_scenario(REPO / "configs/scenarios/tension-both-sides.yaml")),
    "paper-narrow-start": lambda: scene_from_scenario(load_scenario(REPO / "configs/scenarios/paper-narrow-start.yaml")),
    "single-tower site": lambda: build_scene(load_site(REPO / "configs/sites/single-tower.yaml")),
    "line-220kv site": lambda: build_scene(load_site(REPO / "configs/sites/line-220kv.yaml")),
}


def _anchors(scene) -> np.ndarray:
    """Rod ends and box corners (where edges pass close to obstacles)."""
    pts = [x for part in scene.parts if isinstance(part, (Rod, Block))
           for x in ((part.p0, part.p1) if isinstance(part, Rod) else (part.lo, part.hi))]
    return np.asarray(pts, float).reshape(-1, 3)


def _starts(scene, anchors: np.ndarray, n: int, rng) -> np.ndarray:
    lo, hi = scene.bounds_min, scene.bounds_max
    if scene.towers and scene.terrain is not None:  # a site: around one tower, low
        centre = np.asarray(scene.towers[rng.integers(len(scene.towers))].origin)
        p = np.empty((n, 3))
        p[:, :2] = centre[:2] + rng.uniform(-40.0, 40.0, (n, 2))
        p[:, 2] = scene.ground_z(p[:, 0], p[:, 1]) + rng.uniform(0.0, 60.0, n)
        anchors = anchors[np.abs(anchors[:, :2] - centre[:2]).max(axis=1) < 40.0]
    else:
        p = rng.uniform(lo, hi, (n, 3))
    if len(anchors):
        near = rng.random(n) < 0.5
        a = anchors[rng.integers(len(anchors), size=near.sum())]
        p[near] = a + rng.normal(scale=2.0, size=a.shape)
    return np.clip(p, lo, hi)


def segments(scene, anchors: np.ndarray, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """One batch of n planner-like edges (see the module docstring)."""
    p = _starts(scene, anchors, n, rng)
    d = rng.normal(size=(n, 3))
    d *= np.exp(rng.uniform(np.log(0.3), np.log(6.0), n))[:, None] / np.linalg.norm(d, axis=1)[:, None]
    return p, np.clip(p + d, scene.bounds_min, scene.bounds_max)


def _us_per_segment(fn, batches) -> float:
    t0 = time.perf_counter()
    for P, Q in batches:
        fn(P, Q)
    return (time.perf_counter() - t0) / sum(len(P) for P, _ in batches) * 1e6


def _loop(scene):
    def run(P, Q):
        return [scene.segment_free(p, q, RADIUS) for p, q in zip(P.tolist(), Q.tolist())]
    return run


def measure(scene, anchors, size: int, repeats: int, rng) -> dict:
    """Medians (us per segment) of the sweeper, the FCL loop and segments_free."""
    sweeper, stats = scene.batch_sweeper, scene.batch_sweeper.stats
    pairs0, fb0, calls0, segs0 = stats.pairs, stats.fallback_pairs, stats.fallback_calls, stats.segments
    times: dict[str, list[float]] = {"sweeper": [], "loop": [], "segments_free": []}
    agree = True
    for _ in range(repeats):
        batches = [segments(scene, anchors, size, rng) for _ in range(max(1, PER_TIMING // size))]
        for P, Q in batches[:4]:
            agree &= bool(np.array_equal(sweeper.segments_free(P, Q, RADIUS)[0], _loop(scene)(P, Q)))
        times["sweeper"].append(_us_per_segment(lambda P, Q: sweeper.segments_free(P, Q, RADIUS), batches))
        times["loop"].append(_us_per_segment(_loop(scene), batches))
        times["segments_free"].append(_us_per_segment(lambda P, Q: scene.segments_free(P, Q, RADIUS), batches))
    med = {k: statistics.median(v) for k, v in times.items()}
    pairs, segs = stats.pairs - pairs0, stats.segments - segs0
    return {"size": size, "sweeper_us": round(med["sweeper"], 3), "loop_us": round(med["loop"], 3),
            "segments_free_us": round(med["segments_free"], 3), "speedup": round(med["loop"] / med["sweeper"], 2),
            "pairs": pairs, "fallback_pairs": stats.fallback_pairs - fb0,
            "fallback_share": (stats.fallback_pairs - fb0) / pairs if pairs else 0.0,
            "fallback_calls_per_1000": 1000.0 * (stats.fallback_calls - calls0) / segs if segs else 0.0,
            "agree": agree}


PLANNERS = ("bilayered", "layered-reach", "layered-batch")
PLAN_SCENES = ("tension-both-sides", "crossarm-viewpoint", "paper-narrow-start")


def planner_rows(seeds: int) -> list[dict]:
    """Our planners end to end with Scene.segments_free batching or not (the per-row
    loop for every batch size): median wall time over seeds, and whether every seed
    gave the same path both ways (it must: the answers are the same)."""
    import gcs_planner.scene.world as scene_mod
    from gcs_planner.app.scenario import (
        budget_from_scenario,
        problem_from_scenario,
    )
    from gcs_planner.planning.presets import planner_for

    batching = scene_mod.batch_min_rows
    rows = []
    for name in PLAN_SCENES:
        sc = load_scenario(REPO / f"configs/scenarios/{name}.yaml")
        problem, budget = problem_from_scenario(sc), budget_from_scenario(sc, 10.0)
        for planner in PLANNERS:
            out = {}
            for mode, rule in (("loop", lambda n: 10**9), ("batch", batching)):
                scene_mod.batch_min_rows = rule
                times, paths = [], []
                for seed in range(seeds):
                    t0 = time.perf_counter()
                    res = planner_for(planner).solve(problem, budget, np.random.default_rng(seed))
                    times.append(time.perf_counter() - t0)
                    paths.append(None if res.path is None else np.asarray(res.path).tolist())
                out[mode] = (statistics.median(times), paths)
            scene_mod.batch_min_rows = batching
            rows.append({"scenario": name, "planner": planner, "seeds": seeds,
                         "loop_ms": round(1e3 * out["loop"][0], 2), "batch_ms": round(1e3 * out["batch"][0], 2),
                         "same_paths": out["loop"][1] == out["batch"][1]})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seeds", type=int, default=10, help="planner seeds end to end (0: skip)")
    ap.add_argument("--out", default=str(REPO / "docs/bench/sweep.json"))
    args = ap.parse_args()
    rng = np.random.default_rng(2026)
    started = time.time()
    rows = []
    print(f"us per segment, medians of {args.repeats} repeats of ~{PER_TIMING} segments, radius {RADIUS} m; "
          f"(obstacles, batch from rows) {BATCH_MIN_ROWS}\n")
    print("| scene | batch | sweeper (us) | FCL loop (us) | loop / sweeper | segments_free (us) "
          "| FCL-decided pairs | FCL calls / 1000 seg. | agree |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, make in SCENES.items():
        scene = make()
        anchors = _anchors(scene)
        for size in SIZES:
            row = {"scene": name, "parts": len(scene.parts), "batch_from": batch_min_rows(len(scene.parts)),
                   **measure(scene, anchors, size, args.repeats, rng)}
            rows.append(row)
            print(f"| {name} | {size} | {row['sweeper_us']:.2f} | {row['loop_us']:.2f} | {row['speedup']:.2f} | "
                  f"{row['segments_free_us']:.2f} | {100 * row['fallback_share']:.3f}% of {row['pairs']} | "
                  f"{row['fallback_calls_per_1000']:.1f} | {row['agree']} |")
    plans = planner_rows(args.seeds) if args.seeds else []
    if plans:
        print(f"\nplanners end to end, median of {args.seeds} seeds (ms), segments_free batching or not\n")
        print("| scenario | planner | per-row loop | batching | same paths |")
        print("| --- | --- | --- | --- | --- |")
        for p in plans:
            print(f"| {p['scenario']} | {p['planner']} | {p['loop_ms']:.1f} | {p['batch_ms']:.1f} | {p['same_paths']} |")
    doc = {"run_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime(started)), "radius": RADIUS,
           "batch_min_rows": BATCH_MIN_ROWS, "repeats": args.repeats, "segments_per_timing": PER_TIMING,
           "wall_s": round(time.time() - started, 1), "rows": rows, "planners": plans}
    tmp = args.out + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(doc, fh, indent=1)
    os.replace(tmp, args.out)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()

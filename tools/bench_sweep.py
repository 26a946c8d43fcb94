#!/usr/bin/env python3
"""Benchmark: cost per segment of the batch capsule sweep against the per-segment FCL loop.

Scenes: the tension-both-sides and paper-narrow-start scenarios and the single-tower
site. Workload: planner-like edges, lengths log-uniform in 0.3-6 m (the article's step
to our planners' 6 m step), starting anywhere in the workspace (site: within 40 m of
the tower and the lowest 60 m above the ground) or, for half of them, within a few
metres of an obstacle; vehicle radius 0.3 m. For each batch size the same segments go
through ``Scene.segments_free`` (the batch sweeper from ``batch_min_rows`` on) and
through a loop of ``Scene.segment_free`` (one python-fcl broad-phase query each),
interleaved, ``--repeats`` times with new segments; the table shows medians of the
per-segment cost, their ratio, and the share of (segment, obstacle) pairs past the
broad phase that FCL had to decide. Writes docs/bench/sweep.json.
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

from gcs_planner.config_load import load_scenario, load_site
from gcs_planner.scene import BATCH_MIN, BATCH_MIN_FEW, FEW_PARTS, build_scene, scene_from_scenario
from gcs_planner.scene_batch import BatchSweeper
from gcs_planner.scene_parts import Block, Rod

RADIUS = 0.3
SIZES = (1, 4, 8, 16, 32, 64, 256, 1024)
SCENES = {
    "tension-both-sides": lambda: scene_from_scenario(load_scenario(REPO / "configs/scenarios/tension-both-sides.yaml")),
    "paper-narrow-start": lambda: scene_from_scenario(load_scenario(REPO / "configs/scenarios/paper-narrow-start.yaml")),
    "single-tower site": lambda: build_scene(load_site(REPO / "configs/sites/single-tower.yaml")),
}


def _starts(scene, n: int, rng) -> np.ndarray:
    lo, hi = scene.bounds_min, scene.bounds_max
    if scene.towers and scene.terrain is not None:  # a site: near a tower, low
        p = np.empty((n, 3))
        centre = np.asarray(scene.towers[0].origin)
        p[:, :2] = centre[:2] + rng.uniform(-40.0, 40.0, (n, 2))
        p[:, 2] = scene.ground_z(p[:, 0], p[:, 1]) + rng.uniform(0.0, 60.0, n)
    else:
        p = rng.uniform(lo, hi, (n, 3))
    anchors = [x for part in scene.parts if isinstance(part, (Rod, Block))
               for x in ((part.p0, part.p1) if isinstance(part, Rod) else (part.lo, part.hi))]
    if anchors:
        near = rng.random(n) < 0.5
        a = np.asarray(anchors, float)[rng.integers(len(anchors), size=near.sum())]
        p[near] = a + rng.normal(scale=2.0, size=a.shape)
    return np.clip(p, lo, hi)


def segments(scene, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """n planner-like edges (see the module docstring)."""
    p = _starts(scene, n, rng)
    d = rng.normal(size=(n, 3))
    d *= np.exp(rng.uniform(np.log(0.3), np.log(6.0), n))[:, None] / np.linalg.norm(d, axis=1)[:, None]
    return p, np.clip(p + d, scene.bounds_min, scene.bounds_max)


def _time_per_segment(fn, n: int, calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t0) / (n * calls) * 1e6


def measure(scene, size: int, repeats: int, rng) -> dict:
    """Median us per segment, batch and loop, over ``repeats`` batches of ``size``."""
    calls = max(1, 2048 // size)  # about 2048 segments per timing, whatever the size
    batch, loop, agree = [], [], True
    stats = scene.batch_sweeper.stats
    pairs0, fb0 = stats.pairs, stats.fallback_pairs
    for _ in range(repeats):
        P, Q = segments(scene, size, rng)
        plist, qlist = P.tolist(), Q.tolist()
        want = np.array([scene.segment_free(p, q, RADIUS) for p, q in zip(plist, qlist)])
        agree &= bool(np.array_equal(scene.segments_free(P, Q, RADIUS), want))
        loop.append(_time_per_segment(
            lambda a=plist, b=qlist: [scene.segment_free(p, q, RADIUS) for p, q in zip(a, b)], size, calls))
        batch.append(_time_per_segment(lambda a=P, b=Q: scene.segments_free(a, b, RADIUS), size, calls))
    pairs, fb = stats.pairs - pairs0, stats.fallback_pairs - fb0
    b, l_ = statistics.median(batch), statistics.median(loop)
    return {"size": size, "batch_us": round(b, 3), "loop_us": round(l_, 3), "speedup": round(l_ / b, 2),
            "pairs": pairs, "fallback_pairs": fb, "fallback_share": fb / pairs if pairs else 0.0,
            "agree": agree}


def _sweeper_only(scene, rng, size: int, repeats: int) -> float:
    """us per segment of the sweeper itself at this size (below BATCH_MIN too)."""
    sw: BatchSweeper = scene.batch_sweeper
    out = []
    for _ in range(repeats):
        P, Q = segments(scene, size, rng)
        out.append(_time_per_segment(lambda a=P, b=Q: sw.segments_free(a, b, RADIUS), size, max(1, 2048 // size)))
    return statistics.median(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--out", default=str(REPO / "docs/bench/sweep.json"))
    args = ap.parse_args()
    rng = np.random.default_rng(2026)
    started = time.time()
    rows = []
    print(f"batch from {BATCH_MIN} rows ({BATCH_MIN_FEW} below {FEW_PARTS} obstacles); us per segment, "
          f"medians of {args.repeats} repeats, radius {RADIUS} m\n")
    print("| scene | batch | segments_free (us) | sweeper alone (us) | FCL loop (us) | speedup | FCL-decided pairs | agree |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, make in SCENES.items():
        scene = make()
        for size in SIZES:
            row = {"scene": name, **measure(scene, size, args.repeats, rng),
                   "sweeper_us": round(_sweeper_only(scene, rng, size, args.repeats), 3)}
            rows.append(row)
            print(f"| {name} | {size} | {row['batch_us']:.2f} | {row['sweeper_us']:.2f} | {row['loop_us']:.2f} | "
                  f"{row['speedup']:.2f} | {row['fallback_pairs']}/{row['pairs']} ({100 * row['fallback_share']:.3f}%)"
                  f" | {row['agree']} |")
    doc = {"run_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime(started)), "radius": RADIUS,
           "batch_min": [BATCH_MIN, BATCH_MIN_FEW, FEW_PARTS], "repeats": args.repeats, "wall_s": round(time.time() - started, 1), "rows": rows}
    tmp = args.out + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(doc, fh, indent=1)
    os.replace(tmp, args.out)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()

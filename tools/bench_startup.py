#!/usr/bin/env python3
"""Benchmark the start-up of a vehicle process: ``gcs-planner sim`` from launch to its ready line.

Every built-in-vehicle test starts one (``tests/sim_helpers.start_sim``, ``fly --sim``'s
``app/sim_process``), so its start-up CPU is paid some hundred times per ``make test``.
Each run launches ``python -c "from gcs_planner.cli import main; main()" sim --listen
udp:127.0.0.1:0`` with ``PYTHONPATH`` set to a checkout, waits for the ready line, stops
it with SIGTERM and reads the child's CPU time (user + sys, ``os.wait4``) and the wall
time to the ready line. With ``--against DIR`` the runs alternate between this checkout
and DIR (e.g. ``/work/main``), so both see the same machine load: medians over the runs
and the ratio of this checkout's median CPU to DIR's. Per CPU second is the figure to
compare on a shared machine; wall time swings with the other load.

With ``--bytecode`` the runs alternate between this checkout without Python's bytecode
cache (``PYTHONDONTWRITEBYTECODE=1`` and an empty ``PYTHONPYCACHEPREFIX``: every module
compiled from source, as in a fresh venv where the environment forbids the cache) and with
it (a prefix filled by a first start, as the Makefile's recipes let Python write it).

Prints a table and writes docs/bench/startup.json.

Usage: ``.venv/bin/python tools/bench_startup.py [--runs 7] [--against /work/main | --bytecode]``
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from gcs_planner.fileio import write_atomic  # noqa: E402

ARGS = ["-c", "from gcs_planner.cli import main; main()", "sim", "--listen", "udp:127.0.0.1:0"]


def start_once(checkout: Path, env_extra: dict[str, str] | None = None) -> tuple[float, float]:
    """(wall s to the ready line, CPU s of the vehicle process) of one start and stop."""
    env = dict(os.environ, PYTHONPATH=str(checkout)) | (env_extra or {})
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, *ARGS], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, env=env, cwd=checkout)
    line = proc.stdout.readline()
    ready = time.monotonic() - t0
    if "listening on" not in line:
        proc.kill()
        raise RuntimeError(f"{checkout}: no ready line (got {line!r})")
    proc.send_signal(signal.SIGTERM)
    _, _, usage = os.wait4(proc.pid, 0)
    proc.returncode = 0  # reaped here; keep Popen from waiting again
    proc.stdout.close()
    return ready, usage.ru_utime + usage.ru_stime


def _summary(runs: list[tuple[float, float]]) -> dict:
    return {"ready_wall_s": {"median": statistics.median(r[0] for r in runs), "runs": [r[0] for r in runs]},
            "cpu_s": {"median": statistics.median(r[1] for r in runs), "runs": [r[1] for r in runs]}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--against", type=Path, default=None,
                        help="another checkout of gcs-planner, started alternately with this one")
    parser.add_argument("--bytecode", action="store_true",
                        help="this checkout without Python's bytecode cache against with it")
    parser.add_argument("--out", type=Path, default=None,
                        help="JSON file (default docs/bench/startup.json, startup-bytecode.json)")
    args = parser.parse_args()
    if args.bytecode and args.against:
        parser.error("--bytecode compares this checkout with itself; leave out --against")
    if args.out is None:
        args.out = REPO / "docs" / "bench" / ("startup-bytecode.json" if args.bytecode else "startup.json")
    with tempfile.TemporaryDirectory() as tmp:
        if args.bytecode:
            envs = {"no cache": {"PYTHONDONTWRITEBYTECODE": "1", "PYTHONPYCACHEPREFIX": f"{tmp}/empty"},
                    "cache": {"PYTHONDONTWRITEBYTECODE": "", "PYTHONPYCACHEPREFIX": f"{tmp}/cache"}}
            checkouts = {name: REPO for name in envs}
            start_once(REPO, envs["cache"])  # fills the cache, as the first process of a run does
        else:
            envs = {}
            checkouts = {"this": REPO} | ({"against": args.against.resolve()} if args.against else {})
        runs: dict[str, list[tuple[float, float]]] = {name: [] for name in checkouts}
        for _ in range(args.runs):
            for name, checkout in checkouts.items():
                runs[name].append(start_once(checkout, envs.get(name)))
    result = {"command": " ".join(["python", *ARGS]), "runs": args.runs,
              "load_average": os.getloadavg(), "cpu_count": os.cpu_count(),
              **{name: {"checkout": str(checkouts[name]), **_summary(r)} for name, r in runs.items()}}
    if args.against:
        result["cpu_ratio_this_over_against"] = (result["this"]["cpu_s"]["median"]
                                                 / result["against"]["cpu_s"]["median"])
    if args.bytecode:
        result["cpu_ratio_cache_over_no_cache"] = (result["cache"]["cpu_s"]["median"]
                                                   / result["no cache"]["cpu_s"]["median"])
    print(f"{'run':40s} {'CPU s':>7s} {'ready s':>8s}  (medians of {args.runs}, load {os.getloadavg()[0]:.1f})")
    for name in checkouts:
        r = result[name]
        label = f"{r['checkout']} ({name})" if args.bytecode else r["checkout"]
        print(f"{label:40s} {r['cpu_s']['median']:7.2f} {r['ready_wall_s']['median']:8.2f}")
    if args.against:
        print(f"{'CPU ratio this / against':40s} {result['cpu_ratio_this_over_against']:7.2f}")
    if args.bytecode:
        print(f"{'CPU ratio cache / no cache':40s} {result['cpu_ratio_cache_over_no_cache']:7.2f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out, json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.out.relative_to(REPO) if args.out.is_relative_to(REPO) else args.out}")


if __name__ == "__main__":
    main()

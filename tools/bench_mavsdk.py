#!/usr/bin/env python3
"""Mission upload benchmark: our pymavlink client vs MAVSDK MissionRaw, same run.

For each mission size (100, 500, 1000 items) and loss rate (0, 10, 30 % of datagrams
dropped in each direction by tools/lossy_relay.py), and each seed, a fresh scripted
vehicle (tests/fake_vehicle.py, ArduPilot-like: legacy MISSION_REQUEST, re-requests
after 0.1 s) and a fresh relay are started as separate processes, then each backend
uploads and verifies by read-back (``upload_verified``, which restarts a transfer
that fell silent once). Backends: ``native`` (our client) and ``mavsdk``; runs in
docs/bench/mavsdk.json from before commit "link: one receive path" also hold
``native-py`` (then ``native`` answered requests in C, gcs_planner/link/_fastreply.c). Reported: median upload time (the first upload transfer,
MISSION_COUNT to final ACK or failure), median total time (all attempts, uploads and
read-backs, until verified or given up), verified fraction, and ours/MAVSDK ratios.

    .venv/bin/python tools/bench_mavsdk.py [--seeds 3] [--sizes 100 500 1000] [--loss 0 0.1 0.3]
    .venv/bin/python tools/bench_mavsdk.py --seeds 9 --loss 0 --merge --label COMMIT  # redo some points

Writes docs/bench/mavsdk.json.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from gcs_planner.errors import LinkError  # noqa: E402
from gcs_planner.link.connection import LinkOptions, connect  # noqa: E402
from gcs_planner.link.transfer.client import MissionClient  # noqa: E402
from gcs_planner.link.transfer.verify import upload_verified  # noqa: E402
from gcs_planner.mission.items import MissionItem  # noqa: E402
from gcs_planner.fileio import write_atomic  # noqa: E402

BACKENDS = ("native", "mavsdk")
#: backends of earlier runs, still summarised from the JSON
OLD_BACKENDS = ("native-py",)


def make_items(n: int) -> list[MissionItem]:
    """Home, take-off, then waypoints with a speed change every 10 (like an inspection)."""
    items = [MissionItem(0, 6, 16, x=473977420, y=85455940), MissionItem(1, 6, 22, z=20.0)]
    for seq in range(2, n):
        if seq % 10 == 0:
            items.append(MissionItem(seq, 2, 178, param1=1.0, param2=3.0 + seq % 4))
        else:
            items.append(MissionItem(seq, 6, 16, param1=float(seq % 3), x=473977420 + 53 * seq,
                                     y=85455940 + 31 * (seq % 97), z=20.0 + 0.5 * (seq % 40)))
    return items


@contextlib.contextmanager
def process(args: list[str]) -> Iterator[str]:
    """Start a helper that prints ``READY URL``; yield the URL; terminate it after."""
    err = tempfile.TemporaryFile()
    proc = subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=err, text=True,
                            cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)))
    try:
        line = proc.stdout.readline()  # type: ignore[union-attr]
        if not line.startswith("READY "):
            err.seek(0)
            raise RuntimeError(f"{args[0]} did not start: {err.read().decode()[-500:]}")
        yield line.split()[1]
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        err.close()


class TimedTransport:
    """Wraps a transport to add up the time spent in upload() calls."""

    def __init__(self, inner) -> None:  # noqa: ANN001
        self.inner, self.uploads = inner, []
        self.autopilot = inner.autopilot

    def upload(self, items, mission_type=0):  # noqa: ANN001, ANN201
        start = time.monotonic()
        try:
            return self.inner.upload(items, mission_type)
        finally:
            self.uploads.append(time.monotonic() - start)

    def download(self, mission_type=0):  # noqa: ANN001, ANN201
        return self.inner.download(mission_type)

    def clear(self, mission_type=0):  # noqa: ANN001, ANN201
        return self.inner.clear(mission_type)


@contextlib.contextmanager
def open_backend(backend: str, url: str) -> Iterator[object]:
    if backend == "native":
        with connect(url, LinkOptions(heartbeat_timeout=10)) as link:
            yield MissionClient(link)
    else:
        from gcs_planner.link.mavsdk_backend import MavsdkMissionTransport

        with MavsdkMissionTransport(url, timeout=10) as transport:
            yield transport


def one_run(backend: str, n: int, loss: float, seed: int) -> dict:
    items = make_items(n)
    with process(["tests/fake_vehicle.py"]) as vehicle_url:
        port = vehicle_url.rsplit(":", 1)[1]
        relay_args = ["tools/lossy_relay.py", "--vehicle", f"127.0.0.1:{port}", "--drop", str(loss),
                      "--seed", str(seed)]
        with process(relay_args) as url, open_backend(backend, url) as transport:
            timed = TimedTransport(transport)
            start = time.monotonic()
            try:
                upload_verified(timed, items, transport.autopilot)
                verified, error = True, ""
            except LinkError as exc:
                verified, error = False, str(exc)[:160]
            return {"backend": backend, "items": n, "loss": loss, "seed": seed, "verified": verified,
                    "upload_s": timed.uploads[0], "attempts": len(timed.uploads),
                    "total_s": time.monotonic() - start, "error": error}


def upload_ok(run: dict) -> bool:
    """The first upload transfer completed (verified, or only its read-back failed)."""
    return run["verified"] or run["error"].startswith("upload done but the read-back failed")


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _paired_ratio(runs: list[dict], ours: str) -> float | None:
    """Median over seeds of ours / MAVSDK upload time, each seed's two runs side by side."""
    by = {(r["backend"], r["seed"]): r for r in runs if upload_ok(r)}
    ratios = [by[(ours, s)]["upload_s"] / by[("mavsdk", s)]["upload_s"]
              for (b, s) in by if b == ours and ("mavsdk", s) in by]
    return _median(ratios)


def summarise(runs: list[dict]) -> list[dict]:
    """Medians per (items, loss, backend); upload time only over completed uploads."""
    rows = []
    for n, loss in sorted({(r["items"], r["loss"]) for r in runs}):
        row: dict = {"items": n, "loss": loss}
        point = [r for r in runs if (r["items"], r["loss"]) == (n, loss)]
        for backend in (*BACKENDS, *OLD_BACKENDS):
            sel = [r for r in point if r["backend"] == backend]
            if not sel:
                continue
            row[backend] = {
                "median_upload_s": _median([r["upload_s"] for r in sel if upload_ok(r)]),
                "uploads_completed": sum(upload_ok(r) for r in sel) / len(sel),
                "median_total_s": statistics.median(r["total_s"] for r in sel),
                "verified": sum(r["verified"] for r in sel) / len(sel),
                "runs": len(sel),
            }
        for ours, tag in (("native", "ours"), ("native-py", "python")):
            if ours not in row or "mavsdk" not in row:
                continue
            mine, theirs = row[ours]["median_upload_s"], row["mavsdk"]["median_upload_s"]
            row[f"upload_ratio_{tag}_vs_mavsdk"] = mine / theirs if mine and theirs else None
            row[f"paired_upload_ratio_{tag}_vs_mavsdk"] = _paired_ratio(point, ours)
            row[f"total_ratio_{tag}_vs_mavsdk"] = row[ours]["median_total_s"] / max(row["mavsdk"]["median_total_s"], 1e-9)
        rows.append(row)
    return rows


def _fmt(value: float | None, spec: str) -> str:
    return format(value, spec) if value is not None else format("n/a", ">" + spec.split(".")[0] + "s")


def print_table(rows: list[dict]) -> None:
    """Upload medians (s), ours / MAVSDK ratios (of medians; paired per seed), verified shares."""
    print(f"\n{'items':>6} {'loss':>5} | {'ours up':>8} {'py up':>8} {'mavsdk up':>9} | {'ours/m':>6} "
          f"{'paired':>6} {'py/m':>6} | {'ours tot':>8} {'mavsdk tot':>10} | {'ours ok':>7} {'py ok':>6} {'mavsdk ok':>9}")
    empty = {"median_upload_s": None, "median_total_s": float("nan"), "verified": float("nan")}
    for row in rows:
        o, p, m = (row.get(b, empty) for b in ("native", "native-py", "mavsdk"))
        print(f"{row['items']:6d} {row['loss']:5.0%} | {_fmt(o['median_upload_s'], '8.3f')} "
              f"{_fmt(p['median_upload_s'], '8.3f')} {_fmt(m['median_upload_s'], '9.3f')} | "
              f"{_fmt(row.get('upload_ratio_ours_vs_mavsdk'), '6.2f')} "
              f"{_fmt(row.get('paired_upload_ratio_ours_vs_mavsdk'), '6.2f')} "
              f"{_fmt(row.get('upload_ratio_python_vs_mavsdk'), '6.2f')} | "
              f"{o['median_total_s']:8.3f} {m['median_total_s']:10.3f} | "
              f"{o['verified']:7.0%} {p['verified']:6.0%} {m['verified']:9.0%}")


def meta_for(seeds: int | str) -> dict:
    return {"vehicle": "tests/fake_vehicle.py (ArduPilot-like, re-requests after 0.1 s, where ArduPilot waits 1 s; "
                       "INVALID_SEQUENCE to a duplicate item, ERROR to an item after the end, as ArduPilot), own process",
            "relay": "tools/lossy_relay.py (own process), drop each direction", "seeds": seeds,
            "statistic": "median over seeds; upload time over completed first uploads only",
            "verify": "upload_verified: read-back compared item by item, one restart after a silent vehicle"}


def write_json(path: Path, meta: dict, rows: list[dict], runs: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, json.dumps({"meta": meta, "summary": rows, "runs": runs}, indent=2) + "\n")
    print(f"\nwrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 500, 1000])
    parser.add_argument("--loss", type=float, nargs="+", default=[0.0, 0.1, 0.3])
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "bench" / "mavsdk.json")
    parser.add_argument("--resummarise", type=Path, help="recompute the summary of an existing JSON")
    parser.add_argument("--merge", action="store_true",
                        help="keep the runs in --out of the (items, loss) points not measured now")
    parser.add_argument("--label", default="", help="recorded with each run (e.g. the commit measured)")
    parser.add_argument("--backends", nargs="+", default=list(BACKENDS), choices=BACKENDS)
    args = parser.parse_args()
    if args.resummarise:
        data = json.loads(args.resummarise.read_text())
        rows = summarise(data["runs"])
        print_table(rows)
        write_json(args.resummarise, meta_for(data["meta"]["seeds"]), rows, data["runs"])
        return
    runs: list[dict] = []
    for n in args.sizes:
        for loss in args.loss:
            for seed in range(args.seeds):
                for backend in args.backends:
                    runs.append({**one_run(backend, n, loss, seed), "label": args.label})
                    r = runs[-1]
                    print(f"  {backend:7s} n={n:5d} loss={loss:.0%} seed={seed}: upload {r['upload_s']:.2f} s, "
                          f"total {r['total_s']:.2f} s, {'verified' if r['verified'] else 'FAILED ' + r['error']}",
                          flush=True)
    seeds = args.seeds
    if args.merge and args.out.exists():
        old = json.loads(args.out.read_text())
        measured = {(r["items"], r["loss"]) for r in runs}
        runs = [r for r in old["runs"] if (r["items"], r["loss"]) not in measured] + runs
        seeds = f"{args.seeds} (this run); points not measured now kept from earlier runs, see each run's label"
    rows = summarise(runs)
    print_table(rows)
    write_json(args.out, meta_for(seeds), rows, runs)


if __name__ == "__main__":
    main()

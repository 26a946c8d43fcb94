#!/usr/bin/env python3
"""Upload of the biggest mission a vehicle holds, to the real SITL and the built-in vehicle.

What a user feels of the link is the upload: here 650 items (what the real ArduCopter
4.7 SITL stores without an SD card, ``mission.items.MISSION_CAPACITY``), uploaded and
verified by read-back (``upload_verified``) to two vehicles, each at speed-up 1 (the
vehicle's own loop rate, as in the air):

- ``sitl``: the real ArduCopter SITL of ``../shared/sitl`` (tests/arducopter_sitl.py);
- ``sim``: the built-in vehicle, ArduPilot personality (``gcs-planner sim``, own process);

on loopback and through ``tools/lossy_relay.py`` (own process, seeded) dropping 10 % of
the datagrams each way. Reported: the median upload (MISSION_COUNT to the final ACK)
and upload + read-back times per point, and the retries. Commit eb49240 of this tool
also ran the upload's C replier (gcs_planner/link/_fastreply.c, removed since) against
the Python path in the same run: docs/real-autopilots.md has those ratios.

    .venv/bin/python tools/bench_link.py [--repeats 5] [--vehicles sitl sim] [--loss 0 0.1]

Writes docs/bench/link.json.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from arducopter_sitl import missing_reason, start_sitl  # noqa: E402
from sim_helpers import start_sim  # noqa: E402

from gcs_planner.errors import LinkError  # noqa: E402
from gcs_planner.link.connection import LinkOptions, connect  # noqa: E402
from gcs_planner.link.transfer.client import MissionClient  # noqa: E402
from gcs_planner.link.transfer.verify import upload_verified  # noqa: E402
from gcs_planner.mission.items import MISSION_CAPACITY, MissionItem  # noqa: E402
from gcs_planner.fileio import write_atomic  # noqa: E402

VEHICLES = ("sitl", "sim")
SITL_HOME = (28.2, 112.9, 86.0)


def make_items(n: int) -> list[MissionItem]:
    """Home, take-off, then waypoints with a speed change every 10 (like an inspection)."""
    lat, lon = round(SITL_HOME[0] * 1e7), round(SITL_HOME[1] * 1e7)
    items = [MissionItem(0, 0, 16, x=lat, y=lon), MissionItem(1, 3, 22, z=20.0)]
    for seq in range(2, n):
        if seq % 10 == 0:
            items.append(MissionItem(seq, 2, 178, param1=1.0, param2=3.0 + seq % 4))
        else:
            items.append(MissionItem(seq, 3, 16, param1=float(seq % 3), x=lat + 53 * seq,
                                     y=lon + 31 * (seq % 97), z=20.0 + 0.5 * (seq % 40)))
    return items


@contextlib.contextmanager
def relay(loss: float, seed: int, vehicle: str) -> Iterator[str]:
    """tools/lossy_relay.py in its own process; yields the URL to connect to."""
    host_port, vehicle_port = vehicle.split("|") if "|" in vehicle else (vehicle, "0")
    err = tempfile.TemporaryFile()
    proc = subprocess.Popen(
        [sys.executable, "tools/lossy_relay.py", "--vehicle", host_port, "--vehicle-port", vehicle_port,
         "--drop", str(loss), "--seed", str(seed)],
        stdout=subprocess.PIPE, stderr=err, text=True, cwd=REPO)
    try:
        line = proc.stdout.readline()  # type: ignore[union-attr]
        if not line.startswith("READY "):
            err.seek(0)
            raise RuntimeError(f"lossy_relay did not start: {err.read().decode()[-500:]}")
        yield line.split()[1]
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        err.close()


@contextlib.contextmanager
def vehicle(kind: str) -> Iterator[tuple[str, str]]:
    """(our URL on loopback, what the relay forwards to) for one running vehicle."""
    if kind == "sitl":
        reason = missing_reason()
        if reason:
            raise SystemExit(f"bench_link: {reason} (or pass --vehicles sim)")
        sitl = start_sitl(SITL_HOME, speedup=1.0)
        try:
            yield sitl.url, f"127.0.0.1:1|{sitl.port}"  # SITL sends first: the relay binds its port
        finally:
            sitl.stop(keep_workdir=False)
    else:
        with start_sim("ardupilot", speedup=1.0) as sim:
            yield sim.url, f"127.0.0.1:{sim.port}"


def one_upload(url: str, items: list[MissionItem]) -> dict:
    """Upload and verify ``items`` over a fresh link."""
    with connect(url, LinkOptions(heartbeat_timeout=60)) as link:
        client = MissionClient(link)
        start = time.monotonic()
        try:
            report = upload_verified(client, items, link.autopilot)
            return {"verified": True, "upload_s": report.seconds, "total_s": time.monotonic() - start,
                    "retries": report.retries, "error": ""}
        except LinkError as exc:
            return {"verified": False, "upload_s": None, "total_s": time.monotonic() - start,
                    "retries": None, "error": str(exc)[:200]}


def warm_up(url: str, items: list[MissionItem], timeout_s: float = 120.0) -> None:
    """Upload until the vehicle takes the whole list (a SITL just booted answers NO_SPACE
    with a capacity of 0 until its storage is up); not measured."""
    deadline = time.monotonic() + timeout_s
    while True:
        got = one_upload(url, items)
        if got["verified"]:
            return
        if time.monotonic() > deadline:
            raise SystemExit(f"bench_link: the vehicle never took the mission: {got['error']}")
        time.sleep(1.0)


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def summarise(runs: list[dict]) -> list[dict]:
    """Medians per (vehicle, loss) over the verified runs."""
    rows = []
    for kind, loss in sorted({(r["vehicle"], r["loss"]) for r in runs}):
        sel = [r for r in runs if (r["vehicle"], r["loss"]) == (kind, loss)]
        ok = [r for r in sel if r["verified"]]
        rows.append({"vehicle": kind, "loss": loss, "items": sel[0]["items"],
                     "median_upload_s": _median([r["upload_s"] for r in ok]),
                     "median_total_s": _median([r["total_s"] for r in ok]),
                     "median_retries": _median([r["retries"] for r in ok]),
                     "verified": len(ok), "runs": len(sel)})
    return rows


def _f(value: float | None, spec: str) -> str:
    return format(value, spec) if value is not None else format("n/a", ">" + spec.split(".")[0] + "s")


def print_table(rows: list[dict]) -> None:
    print(f"\n{'vehicle':>7} {'loss':>5} {'items':>5} | {'upload s':>8} {'+ read-back s':>13} {'retries':>7} | verified")
    for r in rows:
        print(f"{r['vehicle']:>7} {r['loss']:5.0%} {r['items']:5d} | {_f(r['median_upload_s'], '8.3f')} "
              f"{_f(r['median_total_s'], '13.3f')} {_f(r['median_retries'], '7.0f')} | {r['verified']}/{r['runs']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--items", type=int, default=MISSION_CAPACITY["ardupilot"])
    parser.add_argument("--loss", type=float, nargs="+", default=[0.0, 0.1])
    parser.add_argument("--vehicles", nargs="+", default=list(VEHICLES), choices=VEHICLES)
    parser.add_argument("--label", default="", help="recorded with the results (e.g. the commit measured)")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "bench" / "link.json")
    args = parser.parse_args()
    items = make_items(args.items)
    runs: list[dict] = []
    for kind in args.vehicles:
        with vehicle(kind) as (url, behind):
            warm_up(url, items)
            for loss in args.loss:
                for k in range(args.repeats):
                    if loss:
                        with relay(loss, k, behind) as relay_url:
                            got = one_upload(relay_url, items)
                    else:
                        got = one_upload(url, items)
                    runs.append({"vehicle": kind, "loss": loss, "items": len(items), "repeat": k, **got})
                    print(f"  {kind:4s} loss={loss:.0%} #{k}: upload {_f(got['upload_s'], '.3f')} s, "
                          f"total {got['total_s']:.3f} s{'' if got['verified'] else ' FAILED ' + got['error']}",
                          flush=True)
    rows = summarise(runs)
    print_table(rows)
    meta = {"label": args.label, "repeats": args.repeats, "speedup": 1.0,
            "statistic": "median over repeats of verified runs",
            "relay": "tools/lossy_relay.py (own process, seed = repeat), drop each direction",
            "vehicles": {"sitl": "ArduCopter V4.7.0-dev SITL (../shared/sitl)",
                         "sim": "gcs-planner sim --personality ardupilot (own process)"}}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out, json.dumps({"meta": meta, "summary": rows, "runs": runs}, indent=2) + "\n")
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()

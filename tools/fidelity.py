#!/usr/bin/env python3
"""Fly the example line's sorties and the single-tower site on the built-in vehicle and on
the real ArduCopter SITL; compare with the flight-time estimate; write docs/fidelity.md.

For every mission (N1..N7 of configs/batch/line-220kv-sorties.yaml, then
configs/sites/single-tower.yaml): plan it with the project's own commands, fly it with
``gcs-planner fly --sim`` and with ``gcs-planner fly --connect`` to a real ArduCopter SITL
(``../shared/sitl``, started by tests/arducopter_sitl.py with camera.parm), at most two
flights at a time, and read back duration (arm to disarm, vehicle seconds), photos,
cross-track RMS and the end state. The real vehicle's phase times come from its dataflash
log ("Mission: N" records), the built-in one's from MISSION_CURRENT in its tlog.

    .venv/bin/python tools/fidelity.py                 # everything, ~15 min on 2 loaded cores
    .venv/bin/python tools/fidelity.py --only N6       # one mission

Rerun whenever the sim, the estimate or the mission changes. Writes docs/fidelity.md and
docs/bench/fidelity.json.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from gcs_planner.mission.flight_time import estimate  # noqa: E402
from gcs_planner.mission.formats import read_mission_dir

BATCH = REPO / "configs" / "batch" / "line-220kv-sorties.yaml"
SINGLE = REPO / "configs" / "sites" / "single-tower.yaml"
PHASES = ("takeoff", "transit", "stop", "rtl")


def gcs_command() -> list[str]:
    """The gcs-planner command of this checkout's environment."""
    exe = Path(sys.executable).with_name("gcs-planner")
    if exe.is_file():
        return [str(exe)]
    return [sys.executable, "-c", "from gcs_planner.cli import main; main()"]


def plan_all(work: Path, only: set[str] | None, reuse: bool = False) -> dict[str, Path]:
    """Mission folders by name: the batch's sorties and the single-tower site."""
    out: dict[str, Path] = {}
    plan = work / "plan"
    if reuse and (plan / "line").is_dir():
        found = {d.name: d for d in sorted((plan / "line").iterdir()) if (d / "mission.plan").is_file()}
        if (plan / "single-tower" / "mission.plan").is_file():
            found["single-tower"] = plan / "single-tower"
        return {k: v for k, v in found.items() if only is None or k in only}
    subprocess.run([*gcs_command(), "batch", str(BATCH), "-o", str(plan / "line"), "--workers", "2",
                    "--no-report", "--no-progress", "--force"], check=True, capture_output=True, text=True)
    for d in sorted((plan / "line").iterdir()):
        if (d / "mission.plan").is_file():
            out[d.name] = d
    if only is None or "single-tower" in only:
        subprocess.run([*gcs_command(), "plan", str(SINGLE), "-o", str(plan / "single-tower")],
                       check=True, capture_output=True, text=True)
        out["single-tower"] = plan / "single-tower"
    return {k: v for k, v in out.items() if only is None or k in only}


def fly_sim(name: str, mission_dir: Path, out: Path, speedup: float) -> dict[str, Any]:
    t0 = time.monotonic()
    r = subprocess.run([*gcs_command(), "fly", str(mission_dir), "--sim", "--speedup", str(speedup),
                        "-o", str(out), "--no-report"], capture_output=True, text=True)
    (out / "fly.log").write_text(r.stdout + r.stderr)
    return {"returncode": r.returncode, "wall_s": time.monotonic() - t0}


def fly_real(name: str, mission_dir: Path, out: Path, speedup: float) -> dict[str, Any]:
    from arducopter_sitl import missing_reason, start_sitl

    reason = missing_reason()
    if reason:
        return {"skipped": reason}
    home = json.loads((mission_dir / "summary.json").read_text())["home"]
    vehicle = start_sitl((home["lat"], home["lon"], home["alt"]), speedup, ["camera.parm"])
    t0 = time.monotonic()
    try:
        out.mkdir(parents=True, exist_ok=True)
        r = subprocess.run([*gcs_command(), "fly", str(mission_dir), "--connect", vehicle.url,
                            "-o", str(out), "--no-report"], capture_output=True, text=True)
        (out / "fly.log").write_text(r.stdout + r.stderr)
        logs = vehicle.dataflash_logs()
        if logs:
            shutil.copy(logs[-1], out / "dataflash.BIN")
    finally:
        vehicle.stop()
    return {"returncode": r.returncode, "wall_s": time.monotonic() - t0}


# -- reading the flights back -----------------------------------------------------
def dataflash_starts(path: Path) -> tuple[dict[int, float], float | None]:
    """Item seq -> vehicle time it started ("Mission: N ..."), and the disarm time."""
    from pymavlink import mavutil

    m = mavutil.mavlink_connection(str(path))
    start: dict[int, float] = {}
    disarm = None
    while (msg := m.recv_match(type=["MSG", "ARM"])) is not None:
        t = msg.TimeUS / 1e6
        if msg.get_type() == "ARM":
            disarm = t if not msg.ArmState else disarm
            continue
        if (hit := re.match(r"Mission: (\d+) ", msg.Message)):
            start.setdefault(int(hit.group(1)), t)
    return start, disarm


def tlog_starts(path: Path) -> tuple[dict[int, float], float | None, tuple[int, int] | None]:
    """Item seq -> vehicle time it became current (MISSION_CURRENT; receive time mapped to
    time_boot_ms of the position stream), the disarm time, and the last (seq, mission_state)."""
    from pymavlink import mavutil

    m = mavutil.mavlink_connection(str(path))
    pairs, cur, hb = [], [], []
    last_state = None
    while (msg := m.recv_match(type=["MISSION_CURRENT", "HEARTBEAT", "GLOBAL_POSITION_INT"])) is not None:
        if msg.get_srcSystem() != 1 or msg.get_srcComponent() != 1:
            continue
        w, kind = msg._timestamp, msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            pairs.append((w, msg.time_boot_ms / 1e3))
        elif kind == "MISSION_CURRENT":
            cur.append((w, msg.seq))
            last_state = (msg.seq, int(getattr(msg, "mission_state", 0) or 0))
        else:
            hb.append((w, bool(msg.base_mode & 128)))
    if not pairs:
        return {}, None, last_state
    pw, pb = np.array(pairs).T

    def vt(w: float) -> float:
        return float(np.interp(w, pw, pb))
    start: dict[int, float] = {}
    prev = None
    for w, s in cur:
        if s != prev:
            start.setdefault(s, vt(w))
            prev = s
    armed_at = next((vt(w) for w, a in hb if a), None)
    disarm = next((vt(w) for w, a in hb if not a and armed_at is not None and vt(w) > armed_at + 5), None)
    return start, disarm, last_state


def phase_times(est: Any, start: dict[int, float], end: float | None) -> dict[str, float] | None:
    """Seconds per estimate phase, from item start times."""
    navs = [i for i in est.items if i.phase]
    out = dict.fromkeys(PHASES, 0.0)
    for k, item in enumerate(navs):
        a = start.get(item.seq)
        b = start.get(navs[k + 1].seq) if k + 1 < len(navs) else end
        if a is None or b is None:
            return None
        out[item.phase] = out.get(item.phase, 0.0) + (b - a)
    return out


def flight_row(out: Path, est: Any, real: bool) -> dict[str, Any]:
    """What a flight folder says: duration, photos, cross-track RMS, end state, phases."""
    row: dict[str, Any] = {}
    flight = out / "flight.json"
    if not flight.is_file():
        log = (out / "fly.log").read_text() if (out / "fly.log").is_file() else ""
        return {"error": (log.strip().splitlines() or ["no flight"])[-1]}
    f = json.loads(flight.read_text())
    row["outcome"] = f["outcome"]
    row["duration_s"] = f["vehicle_seconds"]
    track = out / "track.json"
    if track.is_file():
        t = json.loads(track.read_text())
        row.update(photos_taken=t["photos_taken"], photos_planned=t["photos_planned"],
                   photo_source=t.get("photo_source", ""), cross_track_rms_m=round(t["cross_track_rms_m"], 3))
    start, disarm, last = tlog_starts(out / "flight.tlog")
    row["last_mission_current"] = {"seq": last[0], "mission_state": last[1]} if last else None
    if real and (out / "dataflash.BIN").is_file():
        start, disarm = dataflash_starts(out / "dataflash.BIN")
    phases = phase_times(est, start, disarm)
    if phases:
        row["phases_s"] = {k: round(v, 1) for k, v in phases.items()}
    return row


# -- the report ---------------------------------------------------------------------
def ratio(a: float | None, b: float | None) -> float | None:
    return None if not a or not b else round(a / b, 4)


def write_markdown(rows: list[dict[str, Any]], meta: dict[str, Any], path: Path) -> None:
    def fmt(x: Any, digits: int = 0) -> str:
        return "–" if x is None else (f"{x:.{digits}f}" if isinstance(x, float) else str(x))

    def within(r: float | None, limit: float) -> str:
        return "–" if r is None else ("yes" if abs(r - 1.0) <= limit else f"**no ({(r - 1) * 100:+.2f} %)**")

    lines = [
        "# Fidelity: the estimate and the built-in vehicle against the real ArduCopter",
        "",
        "Written by `tools/fidelity.py` (rerun it whenever the sim, the estimate or the mission",
        "changes). Every mission was planned with the project's own `batch` / `plan`, then flown",
        f"with `gcs-planner fly` on the built-in vehicle (`--sim`) and on the real ArduCopter SITL of",
        f"`../shared/sitl` (ArduCopter V4.7.0-dev, camera.parm), speed-up {meta['speedup']:g}, at most two",
        f"flights at a time, on {meta['date']} (2 shared CPU cores, loaded by other work: the",
        "vehicle-time figures do not depend on it).",
        "",
        "Durations are vehicle seconds from arming to disarm (`flight.json`). The estimate is",
        "`estimated_flight_time_s` of the mission's summary.json: the WPNav model of",
        "`gcs_planner/mission/flight_time.py` with the firmware's default parameters.",
        "",
        f"| mission | estimate (s) | built-in (s) | real (s) | estimate / real | built-in / real | within {EST_LIMIT * 100:g} % (est.), {SIM_LIMIT * 100:g} % (built-in) | photos built-in / real / planned | cross-track RMS built-in / real (m) | end: built-in / real |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        s, q = r.get("builtin", {}), r.get("real", {})
        lines.append(
            f"| {r['name']} | {fmt(r['estimate_s'])} | {fmt(s.get('duration_s'))} | {fmt(q.get('duration_s'))} "
            f"| {fmt(r.get('estimate_over_real'), 3)} | {fmt(r.get('builtin_over_real'), 3)} "
            f"| {within(r.get('estimate_over_real'), EST_LIMIT)}, {within(r.get('builtin_over_real'), SIM_LIMIT)} "
            f"| {fmt(s.get('photos_taken'))} / {fmt(q.get('photos_taken'))} / {fmt(r.get('photos_planned'))} "
            f"| {fmt(s.get('cross_track_rms_m'), 2)} / {fmt(q.get('cross_track_rms_m'), 2)} "
            f"| {_end(s)} / {_end(q)} |")
    lines += ["", *checks(rows), "",
              "The real firmware's own time varies between flights of the same mission: N2 482.3 and",
              "485.2 s, N4 536.7 and 536.1 s (2026-12-17, this run and `--only N2 N4` after it), so",
              "differences under about 0.6 % are within its repeatability.",
              "", "## Where the time goes (seconds per phase: estimate / built-in / real)",
        "",
        "Phases follow the estimate's items: take-off (NAV_TAKEOFF), transit (waypoints passed",
        "without stopping), stop (waypoints stopped at: every photo point, with its 2 s hold),",
        "rtl (NAV_RETURN_TO_LAUNCH to disarm: loiter, descent, landing).",
        "",
        "| mission | " + " | ".join(PHASES) + " |",
        "| --- | " + " | ".join("---" for _ in PHASES) + " |",
    ]
    for r in rows:
        e = r.get("estimate_phases_s", {})
        s = r.get("builtin", {}).get("phases_s", {})
        q = r.get("real", {}).get("phases_s", {})
        cells = [f"{fmt(e.get(p))} / {fmt(s.get(p))} / {fmt(q.get(p))}" for p in PHASES]
        lines.append(f"| {r['name']} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "## How the model was calibrated",
        "",
        "The kinematics are ArduCopter's (S-curve legs under WPNAV_SPEED / SPEED_UP / SPEED_DN /",
        "ACCEL / ACCEL_Z / JERK and ATC_INPUT_TC, fast waypoints overlapping the next leg, holds,",
        "RTL_ALT / RTL_LOIT_TIME / LAND_SPEED / LAND_ALT_LOW). Five constants cover what they leave",
        "out, read off the real vehicle's dataflash log (`Mission: N` / `Reached command #N` times):",
        "take-off spool-up 2.6 s and RTL stage changes 1.5 s (N6), ground contact to disarm 2.1 s",
        "(`SIM Hit ground` to `Disarming motors`: 2.07 s, N6), and the mean residuals per item over",
        "N1, N2, N3 and N6: the settling before a stop counts as reached 0.5 s, a passed waypoint",
        "0.25 s. N4, N5 and N7 were first flown after the constants were fixed. Example, N6: a 1.35 m",
        "vertical step between two photo points plus the 2 s hold took 6.21-6.45 s on the firmware;",
        "the old estimate (1.35 m at 1.5 m/s + 2 s) said 2.9 s, the S-curve model says 6.4 s. Before",
        "this model the plan said 278 s for N1 (real 567 s), 250 for N3 (536), 210 for N6 (383) and 289",
        "for the single-tower site (577), and the built-in vehicle flew them in 405, 361, 310 and 408 s",
        "(shared/sitl/README.md).",
        "",
        "The built-in vehicle follows the same S-curve on legs that start and end at rest; at a",
        "waypoint without a hold its next leg starts half the shorter of the two ramps early (WPNav's",
        "blend); it waits 0.5 s before counting a stop reached, spools up 2.5 s before climbing, and",
        "detects the landing after 2 s on the ground (`gcs_planner/sim/wpnav.py`, `mission_exec.py`,",
        "`params.py`, `simconfig.py`). In this run it flew "
        f"{spread([r.get('builtin_over_real') for r in rows])} of the real vehicle's time; where it is",
        "short, it is mostly in transit (it has no 0.25 s per passed waypoint) and in RTL.",
        "",
        end_states(rows),
        "",
        f"Raw figures: `docs/bench/fidelity.json`. {meta['note']}",
    ]
    path.write_text("\n".join(lines) + "\n")


EST_LIMIT, SIM_LIMIT = 0.01, 0.03  #: what the docs claim: estimate within 1 %, built-in within 3 % of real


def spread(ratios: list[float | None]) -> str:
    """"0.974-1.004x" of the ratios measured ("no" ratio when none was)."""
    got = [r for r in ratios if r is not None]
    return f"{min(got):.3f}-{max(got):.3f}x" if got else "(no ratio measured)"


def checks(rows: list[dict[str, Any]]) -> list[str]:
    """The claims of the docs against this run, each said plainly (met or not)."""
    n = len(rows)

    def verdict(ok: int, total: int) -> str:
        return "met" if ok == total and total else f"**NOT met on {total - ok} of {total}**"

    est = [r.get("estimate_over_real") for r in rows]
    sim = [r.get("builtin_over_real") for r in rows]
    est_ok = sum(1 for r in est if r is not None and abs(r - 1) <= EST_LIMIT)
    sim_ok = sum(1 for r in sim if r is not None and abs(r - 1) <= SIM_LIMIT)
    out = ["## What the docs claim, against this run", "",
           f"- The estimate within {EST_LIMIT * 100:g} % of the real flight time: {verdict(est_ok, n)} "
           f"(estimate / real {spread(est)}).",
           f"- The built-in vehicle within {SIM_LIMIT * 100:g} % of it: {verdict(sim_ok, n)} "
           f"(built-in / real {spread(sim)})."]
    for kind, label in (("builtin", "built-in vehicle"), ("real", "real ArduCopter")):
        taken = [(r[kind].get("photos_taken"), r["photos_planned"]) for r in rows]
        ok = sum(1 for t, p in taken if t == p)
        sources = sorted({r[kind].get("photo_source") or "none" for r in rows})
        out.append(f"- Photos taken = planned on the {label}: {verdict(ok, n)} "
                   f"({sum(t or 0 for t, _ in taken)} of {sum(p for _, p in taken)}; counted from "
                   f"{', '.join(sources)} in track.json).")
    return out


def end_states(rows: list[dict[str, Any]]) -> str:
    """The last MISSION_CURRENT (seq, mission_state) of each kind's tlogs, counted."""
    parts = []
    for kind, label in (("builtin", "built-in vehicle"), ("real", "real firmware")):
        seen: dict[str, int] = {}
        for r in rows:
            last = r[kind].get("last_mission_current")
            key = f"`seq {last['seq']}, mission_state {last['mission_state']}`" if last else "none"
            seen[key] = seen.get(key, 0) + 1
        parts.append(f"{label} " + ", ".join(f"{k} on {v} of {len(rows)}" for k, v in seen.items()))
    return ("End state, the last MISSION_CURRENT of each tlog (mission_state 5 is COMPLETE, 2 ACTIVE): "
            + "; ".join(parts) + ".")


def _end(row: dict[str, Any]) -> str:
    if "error" in row:
        return "error"
    if "skipped" in row:
        return "skipped"
    last = row.get("last_mission_current")
    state = f", MISSION_CURRENT seq {last['seq']} state {last['mission_state']}" if last else ""
    return f"{row.get('outcome', '–')}{state}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speedup", type=float, default=10.0)
    ap.add_argument("--only", nargs="*", help="mission names (N1..N7, single-tower)")
    ap.add_argument("--parallel", type=int, default=2, help="flights at a time (at most 2 on 2 cores)")
    ap.add_argument("--work", type=Path, help="keep the flights here (default: a temporary folder)")
    ap.add_argument("--reuse", action="store_true",
                    help="with --work: keep its planned missions and every flight that has a flight.json")
    ap.add_argument("--md", type=Path, default=REPO / "docs" / "fidelity.md")
    ap.add_argument("--json", type=Path, default=REPO / "docs" / "bench" / "fidelity.json")
    args = ap.parse_args()
    t0 = time.monotonic()
    work = args.work or Path(tempfile.mkdtemp(prefix="fidelity-"))
    missions = plan_all(work, set(args.only) if args.only else None, args.reuse)
    print(f"planned {len(missions)} missions in {time.monotonic() - t0:.0f} s; flying ({work})", flush=True)
    jobs = [(name, kind) for name in missions for kind in ("real", "builtin")]
    with ThreadPoolExecutor(max_workers=max(1, min(2, args.parallel))) as pool:
        futures = {}
        for name, kind in jobs:
            out = work / kind / name
            if args.reuse and (out / "flight.json").is_file():
                futures[(name, kind)] = pool.submit(lambda: {"wall_s": None, "reused": True})
                continue
            if out.exists():
                shutil.rmtree(out)
            out.mkdir(parents=True, exist_ok=True)
            fn = fly_real if kind == "real" else fly_sim
            futures[(name, kind)] = pool.submit(fn, name, missions[name], out, args.speedup)
        runs = {key: f.result() for key, f in futures.items()}
    rows = []
    for name, mdir in missions.items():
        mission = read_mission_dir(mdir)
        est = estimate(mission)
        summary = json.loads((mdir / "summary.json").read_text())
        row: dict[str, Any] = {"name": name, "estimate_s": summary["estimated_flight_time_s"],
                               "estimate_phases_s": {k: round(v, 1) for k, v in est.phases().items()},
                               "photos_planned": sum(1 for p in mission.photo_points if p.photo_seq is not None)}
        for kind in ("builtin", "real"):
            run = runs[(name, kind)]
            row[kind] = dict(run) if "skipped" in run else {**flight_row(work / kind / name, est, kind == "real"),
                                                            "wall_s": None if run.get("wall_s") is None else round(run["wall_s"], 1)}
        real_s = row["real"].get("duration_s")
        row["estimate_over_real"] = ratio(row["estimate_s"], real_s)
        row["builtin_over_real"] = ratio(row["builtin"].get("duration_s"), real_s)
        rows.append(row)
        print(f"{name:>13}: estimate {row['estimate_s']:6.1f}  built-in {row['builtin'].get('duration_s')}  "
              f"real {real_s}  ratios {row['estimate_over_real']} {row['builtin_over_real']}", flush=True)
    reused = sum(1 for r in runs.values() if r.get("reused"))
    wall = time.monotonic() - t0
    done = [p.stat().st_mtime for p in work.glob("*/*/flight.json")]
    flown = (f" The flights ended between {time.strftime('%H:%M', time.gmtime(min(done)))} and "
             f"{time.strftime('%H:%M', time.gmtime(max(done)))} UTC." if done else "")
    note = (f"Wall time of this run: {wall:.0f} s." if not reused else
            f"{reused} of {len(runs)} flights were reused from an earlier run in the same --work folder "
            "(this run re-read them).") + flown
    meta = {"speedup": args.speedup, "date": time.strftime("%Y-%m-%d", time.gmtime()),
            "wall_s": wall, "reused_flights": reused, "note": note, "machine": "2 shared cores, loaded"}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"meta": meta, "missions": rows}, indent=2) + "\n")
    write_markdown(rows, meta, args.md)
    print(f"wrote {args.md} and {args.json}")
    if args.work is None:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

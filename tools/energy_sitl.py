"""Held-out energy check on the real ArduCopter SITL: calibrate on one flight, predict others.

    python tools/energy_sitl.py [--work DIR] [--speedup 10] [--wind 6,90] [--jobs 1] [--reuse]

1. flies ``configs/sites/single-tower.yaml`` on the real ArduCopter SITL of
   ``../shared/sitl`` (with ``tests/data/sitl/uav-battery.parm``, no wind) and runs
   ``gcs-planner calibrate`` on that one flight: ``WORK/vehicle.yaml``;
2. plans ``configs/sites/line-220kv.yaml --sorties --vehicle WORK/vehicle.yaml`` (and, with
   ``--wind``, again with ``--wind SPEED,FROM``);
3. flies every sortie on a fresh SITL (calm; with ``--wind`` also in SIM_WIND_SPD /
   SIM_WIND_DIR with SIM_WIND_TURB 1) and compares each sortie's planned energy
   (summary.json ``energy.need_wh``) with what the firmware's battery monitor counted, arm
   to disarm: SYS_STATUS volts x amps over the vehicle's clock (the tlog), and the
   dataflash log's own counter (BAT.EnrgTot) beside it. For the windy flights it also
   gives the calm plan's figure for the same mission: how far the wind moves the estimate.

Prints a table and writes ``docs/bench/energy_sitl.json``. None of the predicted sorties
is the flight the profile was fitted on.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

SINGLE = REPO / "configs" / "sites" / "single-tower.yaml"
LINE = REPO / "configs" / "sites" / "line-220kv.yaml"
OUT_JSON = REPO / "docs" / "bench" / "energy_sitl.json"
TARGET = 0.05  #: the issue's: every sortie's prediction within 5 % of the firmware's count


def gcs(*args: str) -> subprocess.CompletedProcess:
    """Run ``gcs-planner ARGS`` in this interpreter; the result (output captured)."""
    return subprocess.run([sys.executable, "-c", "from gcs_planner.cli import main; main()", *args],
                          capture_output=True, text=True)


def fly_sitl(target: Path, out: Path, speedup: float, extra: dict[str, float]) -> dict[str, Any]:
    """Fly a site or mission folder on a fresh real SITL; keep its dataflash log as out/flight.BIN."""
    from arducopter_sitl import start_sitl

    from gcs_planner.app.fly import is_mission
    from gcs_planner.config import load_site
    from gcs_planner.mission.formats import read_mission_dir

    home = read_mission_dir(target).home if is_mission(target) else load_site(target).home
    out.mkdir(parents=True, exist_ok=True)
    params = ["camera.parm"]
    if extra:
        parm = out.parent / f"{out.name}.parm"
        parm.write_text("".join(f"{k} {v:g}\n" for k, v in extra.items()))
        params.append(str(parm))
    vehicle = start_sitl((home.lat, home.lon, home.alt), speedup, params)
    t0 = time.monotonic()
    try:
        r = gcs("fly", str(target), "--connect", vehicle.url, "-o", str(out), "--no-report")
        (out / "fly.log").write_text(r.stdout + r.stderr)
        logs = vehicle.dataflash_logs()
        if logs:
            shutil.copy(logs[-1], out / "flight.BIN")
    finally:
        vehicle.stop(keep_workdir=False)
    return {"returncode": r.returncode, "wall_s": round(time.monotonic() - t0, 1)}


def measured(folder: Path) -> dict[str, Any]:
    """What the firmware counted, arm to disarm: tlog SYS_STATUS V x A, and BAT.EnrgTot."""
    from gcs_planner.link.battery_log import read_battery_log

    log = read_battery_log(folder / "flight.tlog")
    span = log.armed_span()
    assert span is not None, folder
    a, b = span
    out = {"tlog_wh": round(log.energy_wh(a, b), 3), "armed_s": round(float(log.t[b] - log.t[a]), 1)}
    if (folder / "flight.BIN").is_file():
        out["dataflash_wh"] = dataflash_energy(folder / "flight.BIN")
    return out


def dataflash_energy(path: Path) -> float | None:
    """The firmware's own energy counter over the log (BAT.EnrgTot, Wh; the log runs while armed)."""
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(str(path))
    first = last = None
    while (m := log.recv_match(type="BAT")) is not None:
        if int(getattr(m, "Inst", 0)) == 0:
            first = m.EnrgTot if first is None else first
            last = m.EnrgTot
    return None if first is None else round(float(last - first), 3)


def plan_sorties(out: Path, vehicle: Path, wind: str | None, reuse: bool) -> list[Path]:
    """``plan line-220kv --sorties --vehicle`` (``--wind``); the sortie folders."""
    if not (reuse and (out / "sorties.json").is_file()):
        args = ["plan", str(LINE), "--sorties", "--vehicle", str(vehicle), "-o", str(out), "--no-report",
                "--no-progress", "--force"]
        r = gcs(*args, *(["--wind", wind] if wind else []))
        if r.returncode != 0:
            raise SystemExit(f"plan failed: {r.stderr.strip()}")
    return sorted(p for p in out.glob("sortie-*") if p.is_dir())


def calm_estimate(sortie: Path, vehicle: Path) -> float:
    """The calm plan's energy for the same mission (what the estimate was before the wind)."""
    from gcs_planner.config import UavSpec
    from gcs_planner.config.profile import apply_profile
    from gcs_planner.mission.formats import read_mission_dir
    from gcs_planner.mission.sortie_energy import energy_plan

    return energy_plan(read_mission_dir(sortie), apply_profile(UavSpec(), vehicle)).need_wh


def row(sortie: Path, flight: Path, condition: str, vehicle: Path, fly: dict[str, Any]) -> dict[str, Any]:
    summary = json.loads((sortie / "summary.json").read_text())
    energy = summary["energy"]
    m = measured(flight)
    listed = json.loads((sortie.parent / "sorties.json").read_text())["sorties"]
    towers = next((x["towers"] for x in listed if x["folder"] == sortie.name), summary["towers"])
    out = {"sortie": sortie.name, "condition": condition, "towers": towers,
           "predicted_wh": energy["need_wh"], "predicted_s": energy["time_s"], **m,
           "ratio": round(energy["need_wh"] / m["tlog_wh"], 4),
           "time_ratio": round(energy["time_s"] / m["armed_s"], 4), **fly}
    if energy["wind"]["speed"] > 0:
        calm = calm_estimate(sortie, vehicle)
        out["calm_plan_wh"] = round(calm, 3)
        out["calm_ratio"] = round(calm / m["tlog_wh"], 4)
        out["wind_moves_estimate"] = round(energy["need_wh"] / calm - 1, 4)
    return out


def main() -> int:
    from arducopter_sitl import missing_reason

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--work", type=Path, default=Path("/tmp/energy-sitl"))
    ap.add_argument("--speedup", type=float, default=10.0)
    ap.add_argument("--wind", default="6,90", help="SPEED,FROM for the windy flights ('' for none)")
    ap.add_argument("--jobs", type=int, default=1, help="SITL flights at a time")
    ap.add_argument("--reuse", action="store_true", help="keep flights and plans already in --work")
    args = ap.parse_args()
    reason = missing_reason()
    if reason:
        print(f"skipped: {reason}")
        return 0
    work = args.work
    work.mkdir(parents=True, exist_ok=True)
    calib = work / "calibration-flight"
    if not (args.reuse and (calib / "flight.tlog").is_file()):
        print(f"calibration flight: {SINGLE.name} on the real SITL ...", flush=True)
        fly_sitl(SINGLE, calib, args.speedup, {})
    vehicle = work / "vehicle.yaml"
    r = gcs("calibrate", str(calib), "-o", str(vehicle))
    if r.returncode != 0:
        raise SystemExit(f"calibrate failed: {r.stderr.strip()}")
    print(r.stdout)
    # what the default powers (uav.battery's 5 kg hexa) said of the calibration flight
    defaults = json.loads((calib / "mission" / "summary.json").read_text())["energy"]
    counted = measured(calib)
    default_row = {"flight": "calibration (single-tower)", "defaults_wh": defaults["need_wh"],
                   **counted, "defaults_ratio": round(defaults["need_wh"] / counted["tlog_wh"], 4)}
    print(f"calibration flight: the default powers planned {defaults['need_wh']:.1f} Wh, the firmware "
          f"counted {counted['tlog_wh']:.1f} Wh ({default_row['defaults_ratio']:.2f} x)")
    conditions = [("calm", None, {})]
    if args.wind:
        speed, frm = (float(x) for x in args.wind.split(","))
        conditions.append((f"wind {speed:g} m/s from {frm:g}", args.wind,
                           {"SIM_WIND_SPD": speed, "SIM_WIND_DIR": frm, "SIM_WIND_TURB": 1.0}))
    todo = []
    for name, wind, extra in conditions:
        tag = "calm" if wind is None else "wind"
        for sortie in plan_sorties(work / f"plan-{tag}", vehicle, wind, args.reuse):
            todo.append((sortie, work / f"fly-{tag}" / sortie.name, name, extra))

    def one(job: tuple[Path, Path, str, dict]) -> dict[str, Any]:
        sortie, flight, name, extra = job
        fly = {"reused": True}
        if not (args.reuse and (flight / "flight.tlog").is_file()):
            print(f"flying {sortie.name} ({name}) ...", flush=True)
            fly = fly_sitl(sortie, flight, args.speedup, extra)
        return row(sortie, flight, name, vehicle, fly)

    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        rows = list(pool.map(one, todo))
    print(f"\n{'sortie':<11}{'condition':<22}{'towers':<12}{'plan Wh':>9}{'SITL Wh':>9}{'BIN Wh':>8}"
          f"{'plan/SITL':>10}{'time':>7}{'calm plan/SITL':>15}")
    for x in rows:
        calm = f"{x['calm_ratio']:.3f}" if "calm_ratio" in x else ""
        print(f"{x['sortie']:<11}{x['condition']:<22}{'-'.join(x['towers']):<12}{x['predicted_wh']:>9.1f}"
              f"{x['tlog_wh']:>9.1f}{x.get('dataflash_wh') or float('nan'):>8.1f}{x['ratio']:>10.3f}"
              f"{x['time_ratio']:>7.3f}{calm:>15}")
    worst = max(abs(x["ratio"] - 1) for x in rows)
    print(f"\nworst |plan/SITL - 1| = {100 * worst:.1f} % (target {100 * TARGET:.0f} %): "
          f"{'met' if worst <= TARGET else 'NOT met'}")
    calib_fit = json.loads(json.dumps(__import__("yaml").safe_load(vehicle.read_text())))
    OUT_JSON.parent.mkdir(parents=True, exist_ok=True)
    OUT_JSON.write_text(json.dumps({
        "what": "tools/energy_sitl.py: calibrated on one single-tower flight, predicting every sortie "
                "of plan line-220kv.yaml --sorties on the real ArduCopter SITL",
        "firmware": "ArduCopter V4.7.0-dev SITL (../shared/sitl)", "speedup": args.speedup,
        "date": time.strftime("%Y-%m-%d", time.gmtime()),
        "profile": {"battery": calib_fit["battery"], "calibration_flights": calib_fit["calibration"]["flights"]},
        "calibration_flight": default_row,
        "rows": rows, "worst_abs_error": round(worst, 4), "target": TARGET}, indent=2) + "\n")
    print(f"wrote {OUT_JSON}")
    return 0 if worst <= TARGET else 1


if __name__ == "__main__":
    sys.exit(main())

"""``calibrate``: a vehicle profile (its powers, its WPNav parameters) from its own flights.

For every flight (a ``fly`` folder, a .tlog or a dataflash .BIN:
:func:`gcs_planner.link.battery_log.read_battery_log`) the armed samples are fitted phase by
phase (:func:`gcs_planner.analysis.power_fit.fit_powers`); several flights are pooled
(:func:`~gcs_planner.analysis.power_fit.combine`) and the spread of each phase's power
between them is reported. The profile (:func:`profile_document`) carries:

* ``battery``: ``hover_power_w``, ``cruise_power_w`` at ``cruise_speed_ms`` (the cruise
  samples' median), the ``power_curve`` (hover at 0 m/s, each cruise speed bin),
  ``climb_wh_per_m`` (the climbs' power above hover over their rate), ``descent_power_w``,
  ``landing_power_w`` (the final descent to disarm) and ``energy_wh`` (BATT_CAPACITY x the
  median voltage in flight) when the log gives the capacity;
* ``vehicle_params``: the WPNAV / RTL / LAND / ATC_INPUT_TC values the log carries (the
  flight-time model's, :data:`gcs_planner.mission.flight_time.VEHICLE_PARAMS`);
* ``calibration``: how it was measured (flights, samples, quartiles, spread, the in-sample
  re-pricing). A fitted figure is checked here only against its own flights: the
  held-out check is ``tools/energy_sitl.py`` (calibrate on one flight, predict others).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from gcs_planner.analysis.power_fit import PowerFit, combine, fit_powers
from gcs_planner.errors import ConfigError
from gcs_planner.fileio import write_text_atomic
from gcs_planner.link.battery_log import BatteryLog, read_battery_log
from gcs_planner.mission.flight_time import VEHICLE_PARAMS

#: the phases a profile's battery keys come from, in the order the table shows them
SHOWN = ("hover", "cruise", "climb", "descent", "landing", "ground")


@dataclass(frozen=True)
class Calibration:
    """The fit of some flights, what they say of the vehicle, and the logs they came from."""

    fit: PowerFit
    params: dict  #: the flight-time model's parameters the last log carries
    capacity_mah: float | None
    volts: float  #: median battery voltage in flight
    notes: tuple[str, ...] = ()


def calibrate(flights: Sequence[str | Path]) -> Calibration:
    """Fit the flights (ConfigError naming a flight that cannot be used)."""
    if not flights:
        raise ConfigError(None, "FLIGHT", "no flight given, expected a fly folder, .tlog or .BIN")
    fits, logs = [], []
    for flight in flights:
        log = read_battery_log(flight)
        span = log.armed_span()
        if span is None:
            raise ConfigError(log.source, None, "the vehicle is never armed in this log, expected a flight")
        a, b = span
        if not (log.alt[a:b + 1] > 1.0).any():
            raise ConfigError(log.source, None, "the vehicle never left the ground, expected a flight")
        fit = fit_powers(log.source, log.t[a:b + 1], log.watts[a:b + 1], log.alt[a:b + 1],
                         log.ground_speed[a:b + 1], log.vz[a:b + 1])
        if "hover" not in fit.phases:
            raise ConfigError(log.source, None, "no hover seen (in the air, still for a few samples), "
                                                "expected a flight with holds, e.g. a photo mission")
        fits.append(fit)
        logs.append((log, a, b))
    return Calibration(combine(fits), *_vehicle(logs))


def _vehicle(logs: list[tuple[BatteryLog, int, int]]) -> tuple[dict, float | None, float, tuple[str, ...]]:
    """The model's parameters (the last log's), the capacity and the flight voltage."""
    notes = []
    params: dict = {}
    for log, _, _ in logs:
        mine = {k: log.params[k] for k in VEHICLE_PARAMS if k in log.params}
        changed = sorted(k for k in mine if k in params and params[k] != mine[k])
        if changed:
            notes.append(f"{log.source}: {', '.join(changed)} differ from the earlier flights'; "
                         "the last flight's are kept")
        params.update(mine)
    capacity = next((log.params["BATT_CAPACITY"] for log, _, _ in reversed(logs)
                     if log.params.get("BATT_CAPACITY", 0) > 0), None)
    volts = float(np.median(np.concatenate([log.volts[a:b + 1] for log, a, b in logs])))
    return params, capacity, volts, tuple(notes)


def profile_document(cal: Calibration) -> dict:
    """The profile as a YAML-ready mapping (see the module doc)."""
    fit = cal.fit
    ph = fit.phases
    battery: dict = {"hover_power_w": round(fit.hover_w, 1)}
    if "cruise" in ph:
        speeds = [v for v, _ in fit.curve[1:]]
        battery["cruise_power_w"] = round(ph["cruise"].watts, 1)
        battery["cruise_speed_ms"] = round(float(np.median(speeds)), 2) if speeds else 5.0
    battery["climb_wh_per_m"] = round(fit.climb_wh_per_m, 5)
    for phase in ("descent", "landing"):
        if phase in ph:
            battery[f"{phase}_power_w"] = round(ph[phase].watts, 1)
    if len(fit.curve) >= 2:
        battery["power_curve"] = [[round(v, 2), round(w, 1)] for v, w in fit.curve]
    if cal.capacity_mah:
        battery["energy_wh"] = round(cal.capacity_mah / 1000.0 * cal.volts, 1)
    phases = {}
    for name in SHOWN:
        if name in ph:
            entry = ph[name].to_dict()
            spread = fit.spread(name)
            if spread is not None:
                entry["spread"] = round(spread, 4)
            phases[name] = entry
    calibration = {
        "how": "gcs-planner calibrate: battery volts x amps of each armed sample, put in a phase by "
               "the vehicle's motion (gcs_planner.analysis.power_fit); medians per phase",
        "flights": [{"log": f.sources[0], "armed_s": round(f.armed_s, 1),
                     "measured_wh": round(f.measured_wh, 3), "repriced_wh": round(f.check_wh, 3),
                     "repriced_over_measured": round(f.check_wh / f.measured_wh, 4) if f.measured_wh else None}
                    for f in fit.per_flight],
        "phases": phases,
        "climb_rate_ms": round(fit.climb_rate, 3),
        "in_sample_only": "repriced_wh prices the same flights' samples at the fitted powers; "
                          "predict other flights to check it (tools/energy_sitl.py)",
        "battery_voltage_v": round(cal.volts, 3),
        **({"battery_capacity_mah": cal.capacity_mah} if cal.capacity_mah else {}),
        **({"notes": list(cal.notes)} if cal.notes else {}),
    }
    doc: dict = {"battery": battery}
    if cal.params:
        doc["vehicle_params"] = {k: float(f"{v:.6g}") for k, v in sorted(cal.params.items())}
    doc["calibration"] = calibration
    return doc


def write_profile(cal: Calibration, out: str | Path) -> Path:
    """Write the profile YAML atomically; the path written."""
    text = ("# Vehicle profile written by gcs-planner calibrate (docs/sorties.md, \"Vehicle profiles\").\n"
            "# plan --vehicle FILE, or a site's uav: {profile: FILE}. battery: and vehicle_params: are\n"
            "# read; calibration: says how they were measured.\n"
            + yaml.safe_dump(profile_document(cal), sort_keys=False, default_flow_style=None, width=100))
    return write_text_atomic(out, text, make_parents=True)


def phase_table(cal: Calibration) -> list[str]:
    """The lines ``calibrate`` prints: each phase's power, quartiles, samples, seconds, spread."""
    fit = cal.fit
    rows = [f"{'phase':<10}{'W':>8}{'p25':>8}{'p75':>8}{'samples':>9}{'s':>8}{'spread':>8}"]
    for name in SHOWN:
        p = fit.phases.get(name)
        if p is None:
            continue
        spread = fit.spread(name)
        rows.append(f"{name:<10}{p.watts:>8.1f}{p.p25:>8.1f}{p.p75:>8.1f}{p.samples:>9d}{p.seconds:>8.0f}"
                    f"{'' if spread is None else f'{100 * spread:.1f} %':>8}")
    rows.append("power curve (m/s: W): " + ", ".join(f"{v:.1f}: {w:.0f}" for v, w in fit.curve))
    rows.append(f"climb: {fit.climb_wh_per_m:.5f} Wh/m above hover (rate {fit.climb_rate:.2f} m/s)")
    for f in fit.per_flight:
        rows.append(f"{f.sources[0]}: {f.armed_s:.0f} s armed, {f.measured_wh:.2f} Wh measured, "
                    f"{f.check_wh:.2f} Wh re-priced at the fitted powers "
                    f"({100 * (f.check_wh / f.measured_wh - 1):+.1f} %, in-sample)")
    return rows


__all__ = ["Calibration", "calibrate", "phase_table", "profile_document", "write_profile"]

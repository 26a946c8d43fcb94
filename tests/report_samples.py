"""Sample inputs for the report tests: a mission folder, its site and a flight CSV.

The mission is :func:`gcs_planner.mission.samples.sample_route` (two towers 60 m apart,
four viewpoints) written by the mission layer itself, with a summary.json from
:func:`gcs_planner.mission.summary.build_summary` that records the site file. The flight
follows the planned NAV items at a steady speed with a seeded offset, in the link's CSV
layout, and takes every planned photo but the last.
"""

from __future__ import annotations

import csv
import json
import struct
from pathlib import Path

import numpy as np
import pymap3d

from gcs_planner.analysis.tracking import planned_route
from gcs_planner.link.telemetry import COLUMNS
from gcs_planner.mission import write_mission_files
from gcs_planner.mission.model import Mission
from gcs_planner.mission.samples import DEFAULT_HOME, sample_mission, sample_route
from gcs_planner.mission.summary import build_summary

TOWER_XY = ((0.0, 20.0), (0.0, 80.0))  #: where sample_route's viewpoints look


def write_sample_site(path: Path) -> Path:
    """A two-tower, one-line site under the sample route's viewpoints."""
    h = DEFAULT_HOME
    rows = []
    for i, (x, y) in enumerate(TOWER_XY, start=1):
        lat, lon, _ = pymap3d.enu2geodetic(x, y, 0.0, h.lat, h.lon, h.alt)
        rows.append(f"  - {{id: T{i}, type: ZM, height: 30.0, lat: {lat:.7f}, lon: {lon:.7f}, "
                    f"ground_alt: {h.alt}, heading: 0.0}}")
    path.write_text(f"name: sample-two-towers\nhome: {{lat: {h.lat}, lon: {h.lon}, alt: {h.alt}}}\n"
                    "towers:\n" + "\n".join(rows) + "\nlines:\n"
                    "  - {id: L1, towers: [T1, T2], voltage: 110, sag: 2.0}\n", encoding="utf-8")
    return path


def write_sample_mission_dir(folder: Path, with_summary: bool = True, site_path: str | None = None) -> Path:
    """mission.plan/.waypoints/.geojson (+ summary.json) of the sample route in ``folder``."""
    route = sample_route()
    write_mission_files(sample_mission(), folder, route=route)
    if with_summary:
        stats = [{"nodes": 10 * (i + 1)} for i in range(len(route.legs))]
        summary = build_summary("sample-two-towers", "ardupilot", "direct", 0, route, ["T1", "T2"], stats,
                                {"total_s": 0.5})
        if site_path is not None:
            summary["site_path"] = site_path
        (folder / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    return folder


def sample_flight(mission: Mission, seed: int = 1, speed: float = 4.0, rate_hz: float = 4.0):
    """(t, ENU position, mission seq, is_photo) samples flying the mission's NAV items."""
    rng = np.random.default_rng(seed)
    seqs, pts = planned_route(mission)
    pts = np.vstack([np.zeros((1, 3)), pts])  # lift-off at home
    photo_at = {p.nav_seq for p in mission.photo_points if p.photo_seq is not None}
    last_photo = max(photo_at)
    out, t = [], 0.0
    for k, seq in enumerate(seqs):
        a, b = pts[k], pts[k + 1]
        n = max(2, int(np.linalg.norm(b - a) / speed * rate_hz))
        for s in np.linspace(0.0, 1.0, n, endpoint=False):
            out.append((t, a + s * (b - a) + rng.normal(0.0, 0.3, 3), seq, False))
            t += 1.0 / rate_hz
        if seq in photo_at and seq != last_photo:
            out.append((t, b, seq, True))
    return out


def write_sample_flight(path: Path, mission: Mission, **kwargs) -> Path:
    """A telemetry CSV (the link's columns) of :func:`sample_flight`: all photos but the last."""
    rows = [_row(t, p, seq, mission.home, f"photo {i}" if photo else "")
            for i, (t, p, seq, photo) in enumerate(sample_flight(mission, **kwargs))]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(COLUMNS)
        writer.writerows(rows)
    return path


def write_sample_tlog(path: Path, mission: Mission, **kwargs) -> Path:
    """The same flight as a .tlog (8-byte microsecond stamp + MAVLink 2 packet per message)."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    h = mission.home
    with open(path, "wb") as fh:
        for i, (t, p, seq, photo) in enumerate(sample_flight(mission, **kwargs)):
            lat, lon, alt = pymap3d.enu2geodetic(p[0], p[1], p[2], h.lat, h.lon, h.alt)
            ms, ll = int(t * 1000), (int(round(lat * 1e7)), int(round(lon * 1e7)))
            msgs = [mavlink.MAVLink_mission_current_message(seq)]
            if photo:
                msgs.append(mavlink.MAVLink_camera_image_captured_message(
                    ms, 0, 0, ll[0], ll[1], int(alt * 1000), int(p[2] * 1000), [1, 0, 0, 0], i, 1, b""))
            else:
                msgs.append(mavlink.MAVLink_global_position_int_message(
                    ms, ll[0], ll[1], int(alt * 1000), int(p[2] * 1000), 0, 0, 0, 4500))
            for m in msgs:
                fh.write(struct.pack(">Q", int(t * 1e6)) + m.pack(mav))
    return path
def _row(t: float, p: np.ndarray, seq: int, home, event: str) -> list:
    lat, lon, alt = pymap3d.enu2geodetic(p[0], p[1], p[2], home.lat, home.lon, home.alt)
    return [f"{t:.3f}", f"{lat:.7f}", f"{lon:.7f}", f"{alt:.2f}", f"{p[2]:.2f}", f"{p[0]:.2f}",
            f"{p[1]:.2f}", f"{p[2]:.2f}", "0.0", "0.0", "45.0", "4.00", seq, "-20.0", "0.0", event]

"""Batch summaries: summary.csv, summary.json and an index.html linking every job."""

from __future__ import annotations

import csv
import html
import io
import json
from pathlib import Path
from typing import Sequence

from gcs_planner.batch.run import JobResult
from gcs_planner.fileio import write_atomic

COLUMNS = (
    "name", "status", "towers", "viewpoints", "dropped", "legs", "length_m",
    "flight_time_s", "min_clearance_m", "planning_time_s", "flight", "cross_track_rms_m",
    "photos_taken", "sorties", "error", "site",
)


def summary_csv(results: Sequence[JobResult]) -> str:
    """CSV text with one row per job, in :data:`COLUMNS` order."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for r in results:
        writer.writerow(_rounded(r.summary_row()))
    return buf.getvalue()


def _rounded(row: dict) -> dict:
    return {k: (round(v, 3) if isinstance(v, float) else v) for k, v in row.items()}


def totals(results: Sequence[JobResult]) -> dict:
    """Counts by status and sums over the jobs that planned."""
    planned = [r for r in results if r.status in ("ok", "skipped")]
    return {
        "jobs": len(results),
        "ok": sum(r.status == "ok" for r in results),
        "skipped": sum(r.status == "skipped" for r in results),
        "failed": sum(r.status == "failed" for r in results),
        "towers": sum(r.towers for r in planned),
        "viewpoints": sum(r.viewpoints for r in planned),
        "length_m": round(sum(r.length_m for r in planned), 1),
        "flight_time_s": round(sum(r.flight_time_s for r in planned), 1),
    }


def index_html(results: Sequence[JobResult], title: str) -> str:
    """A self-contained page: totals and a table linking each job's folder and files."""
    t = totals(results)
    rows = []
    for r in results:
        link = (f'<a href="{html.escape(r.name)}/">{html.escape(r.name)}</a>'
                if r.status != "failed" else html.escape(r.name))
        files = " ".join(
            f'<a href="{html.escape(r.name)}/{f}">{f}</a>'
            for f in ("mission.plan", "mission.waypoints", "mission.geojson", "summary.json", "report.html",
                      "flight/report.html", "flight/track.png", "sorties.html", "sorties.csv")
            if r.status != "failed" and (r.files == {} or f in r.files)
        )
        clr = "" if r.min_clearance_m is None else f"{r.min_clearance_m:.2f}"
        flown = "" if not r.flight else (
            f"{r.flight}, photos {r.photos_taken}, RMS {r.cross_track_rms_m:.2f} m"
            if r.cross_track_rms_m is not None else r.flight)
        flown = "; ".join(x for x in (r.sorties, flown) if x)
        rows.append(
            f'<tr class="{r.status}"><td>{link}</td><td>{r.status}</td><td>{r.towers}</td>'
            f"<td>{r.viewpoints}</td><td>{r.length_m:.0f}</td><td>{r.flight_time_s / 60:.1f}</td>"
            f"<td>{clr}</td><td>{r.planning_time_s:.1f}</td><td>{html.escape(flown)}</td><td>{files}</td>"
            f"<td>{html.escape(r.error)}</td></tr>"
        )
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:4px 8px;text-align:left}}tr.failed{{background:#fdd}}
tr.skipped{{color:#555}}</style></head><body>
<h1>{html.escape(title)}</h1>
<p>{t['jobs']} jobs: {t['ok']} planned, {t['skipped']} already complete, {t['failed']} failed;
{t['towers']} towers, {t['viewpoints']} viewpoints, {t['length_m'] / 1000:.2f} km,
{t['flight_time_s'] / 60:.1f} min of flight.</p>
<table><tr><th>job</th><th>status</th><th>towers</th><th>viewpoints</th><th>length (m)</th>
<th>flight (min)</th><th>min clearance (m)</th><th>planning (s)</th><th>simulated flight</th>
<th>files</th><th>error</th></tr>
{chr(10).join(rows)}
</table></body></html>
"""


def write_summaries(out: Path, results: Sequence[JobResult], title: str, executor: str) -> None:
    """Write summary.csv, summary.json and index.html into ``out`` (each atomically)."""
    write_atomic(out / "summary.csv", summary_csv(results))
    doc = {"title": title, "executor": executor, "totals": totals(results),
           "jobs": [_rounded(r.summary_row()) for r in results]}
    write_atomic(out / "summary.json", json.dumps(doc, indent=2) + "\n")
    write_atomic(out / "index.html", index_html(results, title))

"""Write planned sorties: one complete mission folder each, plus sorties.json and .csv.

``DIR/sortie-01/`` ... are what ``plan`` writes for one site (mission.plan,
mission.waypoints, mission.geojson with fence and rally, summary.json, report.html,
and mission.kmz when DJI output is asked for); ``DIR/sorties.json`` lists each sortie's
towers, take-off point, time, energy and margin; ``DIR/sorties.html`` shows them all on
one map. The whole folder is built beside
``DIR`` and swapped in at once, so a failure leaves the old one (or none).
"""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path
from typing import Any

from gcs_planner.app.plan import write_plan_outputs
from gcs_planner.app.sortie_map import sorties_html
from gcs_planner.app.sorties import Sortie, sortie_summary
from gcs_planner.escape import csv_cell
from gcs_planner.fileio import json_text
from gcs_planner.outdir import output_folder
from gcs_planner.report import write_report
from gcs_planner.wording import display_path

SORTIES_JSON = "sorties.json"
SORTIES_CSV = "sorties.csv"
SORTIES_HTML = "sorties.html"  #: all sorties on one map (gcs_planner.app.sortie_map)


def write_sorties(sorties: tuple[Sortie, ...], out_dir: str | Path, *, dji_kmz: Any = None,
                  report: bool = True, force: bool = False, lock: bool = True,
                  label: str | None = None) -> Path:
    """Write every sortie's folder and the index files into ``out_dir``, old-whole or
    new-whole with the same guarantees as a plan folder (:func:`gcs_planner.outdir.output_folder`:
    a user's non-empty folder refused unless ``force``, completeness marker, lock;
    ``lock=False`` when the caller holds it).

    The sorties' reports share one ``plotly.min.js`` at the top of ``out_dir`` (a 4.6 MB
    copy per sortie made the 93-sortie line 474 MB) and name their folder as
    ``label/Snn`` (default: ``out_dir`` from the current folder), not the staging folder.
    """
    shown = label if label is not None else display_path(out_dir)
    with output_folder(out_dir, "sorties", force=force, lock=lock) as tmp:
        rows = []
        for s in sorties:
            row = sortie_summary(s)
            folder = write_plan_outputs(s.output, tmp / row["folder"], dji_kmz=dji_kmz)
            if report:
                write_report(folder, folder / "report.html", site=s.output.site, assets=tmp,
                             mission_label=f"{shown}/{row['folder']}")
            rows.append(row)
        index = {"sorties": rows, "totals": _totals(sorties)}
        (tmp / SORTIES_JSON).write_text(json_text(index, indent=2), encoding="utf-8")
        (tmp / SORTIES_CSV).write_text(sorties_csv(rows), encoding="utf-8")
        if sorties:
            title = f"{re.split(' towers? ', sorties[0].output.site.name)[0]}: sorties"
            (tmp / SORTIES_HTML).write_text(sorties_html(sorties, title), encoding="utf-8")
    return Path(out_dir)


def _totals(sorties: tuple[Sortie, ...]) -> dict[str, Any]:
    n = len(sorties)
    return {
        "sorties": n, "towers": sum(len(s.tower_ids) for s in sorties),
        "time_s": round(sum(s.cost.time_s for s in sorties), 1),
        "energy_wh": round(sum(s.cost.energy_wh for s in sorties), 1),
        "mean_battery_use": round(sum(1 - s.margin for s in sorties) / n, 3) if n else None,
        "worst_margin": round(min(s.margin for s in sorties), 3) if n else None,
    }


def sorties_csv(rows: list[dict]) -> str:
    """sorties.csv's text: one row per sortie (ids escaped as text cells, never formulas)."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["sortie", "towers", "takeoff_lat", "takeoff_lon", "takeoff_from", "time_s",
                "energy_wh", "usable_wh", "margin", "items"])
    for r in rows:
        t = r["takeoff"]
        w.writerow([csv_cell(v) for v in (  # ids are the crew's text: never a formula cell
            r["sortie"], " ".join(r["towers"]), t["lat"], t["lon"], t["from"], r["time_s"],
            r["energy_wh"], r["usable_wh"], r["margin"], r["items"])])
    return buf.getvalue()


__all__ = ["SORTIES_CSV", "SORTIES_HTML", "SORTIES_JSON", "sorties_csv", "write_sorties"]

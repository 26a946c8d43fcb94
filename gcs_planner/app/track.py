"""A flight's track: track.json and track.png from its .tlog."""

from __future__ import annotations

import json
from pathlib import Path

from gcs_planner.analysis.tracking import track_report
from gcs_planner.fileio import write_text_atomic
from gcs_planner.link.telemetry import read_track
from gcs_planner.mission.model import Mission
from gcs_planner.report.track_plot import plot_track


def write_track(tlog: Path, mission: Mission, out_dir: Path) -> dict:
    """track.json and track.png from a flight's .tlog."""

    track = read_track(tlog, mission.home)
    report = track_report(mission, track).to_dict()
    write_text_atomic(out_dir / "track.json", json.dumps(report, indent=2) + "\n", make_parents=True)
    plot_track(mission, track, out_dir / "track.png")
    return report

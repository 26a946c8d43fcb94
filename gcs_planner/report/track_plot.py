"""Planned vs flown: a top view and an altitude profile (matplotlib, Agg, PNG)."""

from __future__ import annotations

import io
from pathlib import Path

from gcs_planner.analysis.tracking import FlownTrack, planned_route
from gcs_planner.fileio import write_atomic
from gcs_planner.mission.model import Mission
from gcs_planner.report.pngs import palette_png


def plot_track(mission: Mission, track: FlownTrack, path: Path) -> Path:
    """Write ``path`` (PNG): planned route dashed, flown track solid, photos as dots."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _, route = planned_route(mission)
    fig, (top, side) = plt.subplots(1, 2, figsize=(12, 5))
    top.plot(route[:, 0], route[:, 1], "k--o", ms=3, lw=1, label="planned")
    if len(track.enu):
        top.plot(track.enu[:, 0], track.enu[:, 1], "C0", lw=1.2, label="flown")
        side.plot(track.t - track.t[0], track.enu[:, 2], "C0", lw=1.2, label="flown altitude")
    if len(track.photos_enu):
        top.plot(track.photos_enu[:, 0], track.photos_enu[:, 1], "o", mec="C3", mfc="none", ms=7, label="photos")
    top.set_xlabel("east (m)")
    top.set_ylabel("north (m)")
    top.set_aspect("equal", adjustable="datalim")
    top.legend(loc="best")
    side.set_xlabel("time (s)")
    side.set_ylabel("height above home (m)")
    side.legend(loc="best")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    # a palette PNG like the report's inline figures: 86 -> ~25 KB for make demo's N1
    path.parent.mkdir(parents=True, exist_ok=True)
    return Path(write_atomic(path, palette_png(buf.getvalue())))

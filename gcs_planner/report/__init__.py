"""Mission and flight reports: matplotlib figures (PNG) and one self-contained HTML page.

- :mod:`.data`: :func:`load_report_data` (mission folder, site, flight log -> ReportData)
- :mod:`.route_files`: the planned Route rebuilt from mission.plan / .geojson / summary.json
- :mod:`.scene_geometry`: towers, wires and ground of a site in the mission's frame
- :mod:`.flight`: telemetry CSV / .tlog -> FlightData (metrics from analysis.tracking)
- :mod:`.figures`: matplotlib figures (scene 3-D, projections, altitude, flight, planner tree)
- :mod:`.plot3d`: the interactive plotly 3-D view
- :mod:`.tables`: the report's tables as rows of text
- :mod:`.html`: the page and :func:`write_report`

Only this package imports matplotlib and plotly for reports; nothing here computes a metric.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["ReportData", "load_report_data", "report_html", "write_report"]
_HOME = {"ReportData": "data", "load_report_data": "data", "report_html": "html", "write_report": "html"}


def __getattr__(name: str) -> Any:
    """Import on first use: ``plan`` writes scene.json without loading plotly."""
    if name in _HOME:
        return getattr(importlib.import_module(f"gcs_planner.report.{_HOME[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

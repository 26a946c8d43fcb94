"""The interactive 3-D view of the HTML report (plotly): scene, route, cameras, flight.

Traces are few and large (all members of a tower in one trace, segments separated by
``None``) so the page stays light with thousands of members. Each trace's ``name``
says what it is; ``meta`` holds a kind tag ("tower", "wire", "leg", "viewpoints" (all camera frusta),
"photos", "fence", "ground", "flown", "flown_photos") that tests read.
"""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

from gcs_planner.report.figures import WIRE_COLOURS, frustum_segments
from gcs_planner.report.flight import FlightData
from gcs_planner.report.scene_geometry import SceneGeometry
from gcs_planner.route import Route

PALETTE = ("#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
CAMERA_DEPTH = 4.0  #: m, reach of a drawn camera frustum


def _broken(segments: np.ndarray) -> tuple[list, list, list]:
    """x, y, z lists drawing (K, 2, 3) segments as one line with None between segments."""
    seg = np.asarray(segments, float).reshape(-1, 2, 3)
    gap = np.full((len(seg), 1, 3), np.nan)
    pts = np.concatenate([seg, gap], axis=1).reshape(-1, 3)
    cols = [[None if np.isnan(v) else round(float(v), 3) for v in pts[:, k]] for k in range(3)]
    return cols[0], cols[1], cols[2]


def _line(x, y, z, name: str, meta: str, colour: str, width: float = 2.0, **kw) -> go.Scatter3d:
    return go.Scatter3d(x=x, y=y, z=z, mode="lines", name=name, meta=meta,
                        line={"color": colour, "width": width}, hoverinfo="name", **kw)


def scene_traces(scene: SceneGeometry) -> list:
    """Ground surface, one trace per tower, one per wire kind."""
    out: list = [go.Surface(x=scene.ground_x, y=scene.ground_y, z=scene.ground_z, name="ground", meta="ground",
                            colorscale=[[0, "#d9d4c7"], [1, "#b8b09a"]], showscale=False, opacity=0.55,
                            hoverinfo="skip", showlegend=True)]
    for t in scene.towers:
        out.append(_line(*_broken(t.segments), f"tower {t.id} ({t.type})", "tower", "#555555", 2.0,
                         legendgroup="towers"))
    for kind in sorted({w.kind for w in scene.wires}):
        segs = [np.stack([w.points[:-1], w.points[1:]], axis=1) for w in scene.wires if w.kind == kind]
        out.append(_line(*_broken(np.concatenate(segs)), kind.replace("_", " ") + "s", "wire",
                         WIRE_COLOURS.get(kind, "#ff7f0e"), 2.0))
    return out


def route_traces(route: Route) -> list:
    """One trace per leg, camera frusta at the viewpoints, photo markers, the fence."""
    out: list = []
    for leg in route.legs:
        p = np.asarray(leg.path, float)
        label = f"leg {leg.index}: {leg.start_label} -> {leg.end_label} ({leg.planner}, {leg.length_m:.1f} m)"
        out.append(go.Scatter3d(x=p[:, 0], y=p[:, 1], z=p[:, 2], mode="lines", name=f"route ({len(route.legs)} legs)",
                                meta="leg", line={"color": PALETTE[leg.index % len(PALETTE)], "width": 5.0},
                                hovertext=label, hoverinfo="text", legendgroup="route",
                                showlegend=leg.index == 0))
    vps = route.viewpoints
    if vps:
        pos = np.array([v.position for v in vps], float)
        labels = [f"{v.label}<br>heading {v.heading_deg:.0f}°, pitch {v.gimbal_pitch_deg:.0f}°" for v in vps]
        frusta = np.concatenate([frustum_segments(v, CAMERA_DEPTH) for v in vps])
        out.append(_line(*_broken(frusta), "cameras (heading, pitch)", "viewpoints", "#1f77b4", 3.0))
        photo = [i for i, v in enumerate(vps) if v.photo]
        out.append(go.Scatter3d(x=pos[photo, 0], y=pos[photo, 1], z=pos[photo, 2], mode="markers",
                                marker={"size": 3, "color": "#d62728"}, name="photo points", meta="photos",
                                hovertext=[labels[i] for i in photo], hoverinfo="text"))
    out += _fence_traces(route)
    return out


def _fence_traces(route: Route) -> list:
    if len(route.fence) < 3:
        return []
    ring = np.array(route.fence + route.fence[:1], float)
    z = np.full(len(ring), route.fence_max_alt)
    return [_line(ring[:, 0], ring[:, 1], z, "fence (ceiling)", "fence", "#d62728", 2.0, opacity=0.5)]


def flight_traces(flight: FlightData) -> list:
    """The flown track and where photos were taken."""
    e, ph = flight.track.enu, flight.track.photos_enu
    out: list = [_line(e[:, 0], e[:, 1], e[:, 2], "flown track", "flown", "#000000", 3.0)]
    if len(ph):
        out.append(go.Scatter3d(x=ph[:, 0], y=ph[:, 1], z=ph[:, 2], mode="markers", name="photos taken",
                                meta="flown_photos", marker={"size": 4, "color": "#ff7f0e", "symbol": "diamond"}))
    return out


def scene_3d(route: Route, scene: SceneGeometry | None = None, flight: FlightData | None = None) -> go.Figure:
    """The report's interactive 3-D figure."""
    traces = (scene_traces(scene) if scene is not None else []) + route_traces(route)
    if flight is not None:
        traces += flight_traces(flight)
    fig = go.Figure(traces)
    fig.update_layout(
        height=720, margin={"l": 0, "r": 0, "t": 30, "b": 0}, paper_bgcolor="white",
        font={"family": "sans-serif"}, legend={"itemsizing": "constant"},
        scene={"aspectmode": "data", "xaxis_title": "east (m)", "yaxis_title": "north (m)",
               "zaxis_title": "up (m)"},
        title={"text": f"{len(route.legs)} legs, {len(route.viewpoints)} viewpoints", "x": 0.01})
    return fig

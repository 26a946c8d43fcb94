"""Matplotlib figures of a route, its scene and a flight (PNG; no pyplot, no global state).

Every function takes data objects and returns a :class:`matplotlib.figure.Figure`
built on its own Agg canvas, so it runs without a display and tests can inspect the
artists. Artists carry a ``gid`` naming what they show: ``"leg"`` (one line per leg),
``"viewpoint"`` (one camera frustum per viewpoint), ``"photos"``, ``"tower"``,
``"wire"``, ``"ground"``, ``"fence"``, ``"flown"``, ``"planned"``, ``"cross_track"``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from gcs_planner.report.flight import FlightData
from gcs_planner.report.scene_geometry import SceneGeometry
from gcs_planner.routing.route import Route, Viewpoint

FRUSTUM_DEPTH = 3.0  #: m, how far the drawn camera frustum reaches
FRUSTUM_HALF_FOV = math.radians(25.0)  #: half the drawn field of view
WIRE_COLOURS = {"conductor": "#ff7f0e", "jumper": "#ff7f0e", "ground_wire": "#595959"}  #: hex: plotly too
_AXES = ("east", "north", "up")  #: the local ENU frame's axes, as the figures name them
MAX_TREE_EDGES = 4000  #: tree edges drawn at most (evenly thinned)


def view_direction(heading_deg: float, pitch_deg: float) -> np.ndarray:
    """Unit ENU vector a camera at this heading (cw from north) and pitch (up +) looks along."""
    h, p = math.radians(heading_deg), math.radians(pitch_deg)
    return np.array([math.sin(h) * math.cos(p), math.cos(h) * math.cos(p), math.sin(p)])


def frustum_segments(vp: Viewpoint, depth: float = FRUSTUM_DEPTH) -> np.ndarray:
    """(8, 2, 3) segments of a camera pyramid at ``vp``: 4 rays and the image rectangle."""
    d = view_direction(vp.heading_deg, vp.gimbal_pitch_deg)
    right = np.cross(d, [0.0, 0.0, 1.0])
    right = right / (np.linalg.norm(right) or 1.0)
    up = np.cross(right, d)
    c, s = depth, depth * math.tan(FRUSTUM_HALF_FOV)
    apex = np.asarray(vp.position, float)
    corners = [apex + c * d + s * (a * right + b * 0.75 * up) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    rays = [(apex, q) for q in corners]
    rim = [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
    return np.array(rays + rim, float)


def _new_figure(size: tuple[float, float]) -> Figure:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


#: route legs by kind, in every figure, the 3-D view and the thumbnails (so one legend
#: entry per kind is true): straight (the direct segment was free) or planned around obstacles
LEG_COLOURS = {"direct": "#1f77b4", "planned": "#9467bd"}
LEG_NAMES = {"direct": "route: straight legs", "planned": "route: legs planned around obstacles"}


def leg_kind(leg) -> str:
    """"direct" or "planned" (any search planner)."""
    return "direct" if leg.planner == "direct" else "planned"


def leg_colour(leg) -> str:
    """The colour a leg is drawn in (:data:`LEG_COLOURS`)."""
    return LEG_COLOURS[leg_kind(leg)]


# ------------------------------------------------------------------ 3-D scene
def _draw_scene_3d(ax, scene: SceneGeometry | None) -> None:
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    if scene is None:
        return
    ax.plot_wireframe(*np.meshgrid(scene.ground_x, scene.ground_y), scene.ground_z,
                      color="0.8", lw=0.3, gid="ground")
    for t in scene.towers:
        ax.add_collection3d(Line3DCollection(t.segments, colors="0.3", linewidths=0.5, gid="tower"))
    for w in scene.wires:
        ax.plot(*w.points.T, color=WIRE_COLOURS.get(w.kind, "#ff7f0e"), lw=0.8, gid="wire")


def _draw_fence_3d(ax, route: Route, floor: float) -> None:
    if len(route.fence) < 3:
        return
    ring = np.array(route.fence + route.fence[:1], float)
    for z in (floor, route.fence_max_alt):
        ax.plot(ring[:, 0], ring[:, 1], np.full(len(ring), z), color="tab:red", lw=0.6, ls="--", gid="fence")


def _draw_route_3d(ax, route: Route) -> None:
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    for leg in route.legs:
        ax.plot(*np.asarray(leg.path).T, color=leg_colour(leg), lw=1.6, gid="leg")
    for vp in route.viewpoints:
        ax.add_collection3d(Line3DCollection(frustum_segments(vp), colors="tab:blue", linewidths=0.7,
                                             gid="viewpoint"))
    photos = np.array([vp.position for vp in route.viewpoints if vp.photo]).reshape(-1, 3)
    ax.scatter(*photos.T, color="tab:blue", s=10, depthshade=False, gid="photos")


def _set_equal_3d(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1.0)
    ax.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half),
           zlim=(max(lo[2] - 1.0, centre[2] - half), centre[2] + half))
    ax.set_box_aspect((1, 1, 1))


def _all_points(route: Route, scene: SceneGeometry | None) -> np.ndarray:
    parts = [np.array([w.position for w in route.waypoints], float)]
    if len(route.fence) >= 3:  # 3-D axes do not clip: the limits must hold the fence
        parts.append(np.column_stack([np.array(route.fence, float), np.full(len(route.fence), route.fence_max_alt)]))
    if scene is not None:
        parts += [t.segments.reshape(-1, 3) for t in scene.towers if len(t.segments)]
    return np.vstack(parts)


def scene_figure(route: Route, scene: SceneGeometry | None = None,
                 flight: FlightData | None = None) -> Figure:
    """The scene in 3-D (ground, towers, wires, fence), the route one line per leg, each
    viewpoint as a camera frustum (heading and pitch), photo points, and the flown track."""
    fig = _new_figure((9.0, 8.0))
    ax = fig.add_subplot(projection="3d")
    _draw_scene_3d(ax, scene)
    floor = float(scene.ground_z.min()) if scene is not None else 0.0
    _draw_fence_3d(ax, route, floor)
    _draw_route_3d(ax, route)
    if flight is not None:
        ax.plot(*flight.track.enu.T, color="k", lw=0.8, alpha=0.8, gid="flown")
    _set_equal_3d(ax, _all_points(route, scene))
    ax.set(xlabel="east (m)", ylabel="north (m)", zlabel="up (m)",
           title=f"route: {len(route.legs)} legs, {len(route.viewpoints)} viewpoints")
    return fig


# ------------------------------------------------------------------ projections
def _draw_projection(ax, route: Route, scene: SceneGeometry | None, i: int, j: int) -> None:
    from matplotlib.collections import LineCollection

    if scene is not None:
        for t in scene.towers:
            ax.add_collection(LineCollection(t.segments[:, :, [i, j]], colors="0.55", linewidths=0.4, gid="tower"))
        for w in scene.wires:
            ax.plot(w.points[:, i], w.points[:, j], color=WIRE_COLOURS.get(w.kind, "#ff7f0e"), lw=0.6, gid="wire")
    # one collection per kind, a polyline per leg: one Line2D per leg cost 40 % of the
    # figure's drawing (1.28 -> 0.79 s for single-tower's 50 legs); above the towers, as lines are
    for kind, colour in LEG_COLOURS.items():
        paths = [np.asarray(leg.path)[:, [i, j]] for leg in route.legs if leg_kind(leg) == kind]
        if paths:
            ax.add_collection(LineCollection(paths, colors=colour, linewidths=1.4, zorder=2, gid="leg"))
    vps = np.array([vp.position for vp in route.viewpoints]).reshape(-1, 3)
    ax.plot(vps[:, i], vps[:, j], ls="none", marker="o", ms=3.5, color="tab:blue", gid="viewpoint")
    ax.set(xlabel=f"{_AXES[i]} (m)", ylabel=f"{_AXES[j]} (m)", title=f"{_AXES[i]}-{_AXES[j]} projection")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)


def projections_figure(route: Route, scene: SceneGeometry | None = None) -> Figure:
    """The route (one line per leg) and viewpoints seen from above (XY), the side (XZ, YZ)."""
    fig = _new_figure((15.0, 5.0))
    for k, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
        _draw_projection(fig.add_subplot(1, 3, k + 1), route, scene, i, j)
    return fig


def _distance_along(points: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])


def altitude_profile_figure(route: Route, scene: SceneGeometry | None = None) -> Figure:
    """Height above home along the route's distance, one line per leg; viewpoints marked;
    the ground under the route when the scene is known."""
    fig = _new_figure((12.0, 4.0))
    ax = fig.add_subplot()
    pts = np.array([w.position for w in route.waypoints], float)
    s = _distance_along(pts)
    k = 0
    for leg in route.legs:
        n = len(leg.path)
        ax.plot(s[k:k + n], pts[k:k + n, 2], color=leg_colour(leg), lw=1.4, gid="leg")
        k += n - 1
    vp_idx = [i for i, w in enumerate(route.waypoints) if w.viewpoint is not None]
    ax.plot(s[vp_idx], pts[vp_idx, 2], ls="none", marker="o", ms=4, color="tab:blue", gid="viewpoint")
    if scene is not None:
        ax.fill_between(s, _ground_under(scene, pts), pts[:, 2].min() - 5.0, color="0.85", gid="ground")
    ax.set(xlabel="distance along the route (m)", ylabel="height above home (m)", title="altitude profile")
    ax.grid(True, alpha=0.3)
    return fig


def _ground_under(scene: SceneGeometry, pts: np.ndarray) -> np.ndarray:
    from scipy.interpolate import RegularGridInterpolator

    f = RegularGridInterpolator((scene.ground_y, scene.ground_x), scene.ground_z,
                                bounds_error=False, fill_value=None)
    return f(pts[:, [1, 0]])


# ------------------------------------------------------------------ flight
def _shade_outside_mission(ax, t: np.ndarray, in_mission: np.ndarray, label: bool) -> None:
    """Grey spans where the vehicle was taking off or returning (not the inspection part)."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (~in_mission).astype(int), [0]])))
    for k, (i, j) in enumerate(zip(edges[::2], edges[1::2])):
        ax.axvspan(t[i], t[min(j, len(t)) - 1], color="0.9", zorder=0, gid="outside_mission",
                   label="take-off / return" if label and k == 0 else None)


def flight_xyz_figure(flight: FlightData) -> Figure:
    """Planned vs flown x, y and z over time (the article's Fig. 11)."""
    fig = _new_figure((10.0, 7.5))
    t = flight.track.t - flight.track.t[0]
    axes = fig.subplots(3, 1, sharex=True)
    for k, ax in enumerate(axes):
        _shade_outside_mission(ax, t, flight.in_mission, k == 0)
        ax.plot(t, flight.planned_enu[:, k], "k--", lw=1.0, label="planned", gid="planned")
        ax.plot(t, flight.track.enu[:, k], color="C0", lw=1.0, label="flown", gid="flown")
        ax.set_ylabel(f"{_AXES[k]} (m)")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best")
    axes[0].set_title("planned and flown position")
    axes[-1].set_xlabel("time (s)")
    return fig


def cross_track_figure(flight: FlightData) -> Figure:
    """Distance of the flown track to the planned route over time, with the RMS."""
    fig = _new_figure((10.0, 3.5))
    ax = fig.add_subplot()
    t = flight.track.t - flight.track.t[0]
    _shade_outside_mission(ax, t, flight.in_mission, True)
    ax.plot(t, flight.cross_track_m, color="C3", lw=1.0, gid="cross_track")
    rms = flight.report.cross_track_rms_m
    ax.axhline(rms, color="k", ls=":", lw=1.0, label=f"RMS {rms:.2f} m (mission part)")
    ax.set(xlabel="time (s)", ylabel="cross-track error (m)", title="cross-track error")
    ax.legend(loc="best")
    ax.grid(True, alpha=0.3)
    return fig


# ------------------------------------------------------------------ planner run
def tree_path_figure(nodes: np.ndarray, parents: np.ndarray, path: Sequence, start=None, goal=None,
                     obstacles: Sequence[np.ndarray] = (), title: str = "") -> Figure:
    """The article's planner figure: tree and path in 3-D, and the XZ and YZ projections.

    ``nodes`` (N, 3) and ``parents`` (N,) (-1 at the root) are a PlanResult's tree;
    ``obstacles`` are (2, 3) segments (tower members, box edges). At most
    :data:`MAX_TREE_EDGES` tree edges are drawn (evenly thinned).
    """
    fig = _new_figure((15.0, 5.0))
    nodes = np.asarray(nodes, float).reshape(-1, 3)
    child = np.flatnonzero(np.asarray(parents) >= 0)
    edges = np.stack([nodes[np.asarray(parents)[child]], nodes[child]], axis=1)[:: max(1, len(child) // MAX_TREE_EDGES)]
    p = np.asarray(path, float).reshape(-1, 3)
    _tree_3d(fig.add_subplot(1, 3, 1, projection="3d"), edges, p, start, goal, obstacles, title)
    for k, axis in enumerate((0, 1), start=2):
        ax = fig.add_subplot(1, 3, k)
        ax.scatter(nodes[:, axis], nodes[:, 2], s=0.5, color="tab:green", alpha=0.3, gid="tree")
        ax.plot(p[:, axis], p[:, 2], color="tab:red", marker=".", ms=3, gid="path")
        ax.set(xlabel=f"{_AXES[axis]} (m)", ylabel="up (m)", title=f"tree and path, {_AXES[axis]}-up projection")
        ax.grid(True, alpha=0.3)
    return fig



def _tree_3d(ax, edges, path, start, goal, obstacles, title) -> None:
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    if len(obstacles):
        ax.add_collection3d(Line3DCollection(np.asarray(obstacles, float), colors="0.45", linewidths=0.6, gid="obstacle"))
    ax.add_collection3d(Line3DCollection(edges, colors="tab:green", linewidths=0.3, alpha=0.5, gid="tree"))
    if len(path):
        ax.plot(*path.T, color="tab:red", lw=2, gid="path")
    if start is not None:
        ax.scatter(*np.asarray(start, float), color="tab:blue", s=30, gid="start")
    if goal is not None:
        ax.scatter(*np.asarray(goal, float), color="tab:orange", marker="*", s=80, gid="goal")
    pts = np.vstack([edges.reshape(-1, 3), path.reshape(-1, 3)] + [np.asarray(o).reshape(-1, 3) for o in obstacles])
    if len(pts):
        ax.auto_scale_xyz(pts[:, 0], pts[:, 1], pts[:, 2])
    ax.set(xlabel="east (m)", ylabel="north (m)", zlabel="up (m)", title=title)
    # constrained layout does not see a 3-D axes' z label: shrink the box so the label
    # stays inside the panel instead of running into the east-up panel's "up (m)"
    ax.set_box_aspect(None, zoom=0.8)

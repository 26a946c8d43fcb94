"""What ``gcs-planner validate`` reports about a site: towers, spans, clearances.

Pure functions from a validated :class:`~gcs_planner.config.model.Site` (and optionally its
scene) to a :class:`SiteSummary`, and a plain-text rendering of it that fits one
screen for a line of a dozen towers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.config.model import Scenario, Site
from gcs_planner.geo import LocalFrame, bearing_deg, wrap_360
from gcs_planner.planning.presets import algorithm_of, resolve

#: A tower heading further than this from its line direction is flagged (deg).
HEADING_WARN_DEG = 10.0
#: Minimum conductor height above open (non-residential) ground by voltage class,
#: kV -> m (GB 50545-2010 / GB 50061); a lower span is flagged, not rejected.
MIN_GROUND_CLEARANCE: tuple[tuple[float, float], ...] = (
    (35.0, 6.0), (110.0, 6.0), (220.0, 6.5), (330.0, 7.5), (500.0, 11.0), (750.0, 15.5),
)


def min_ground_clearance(voltage_kv: float) -> float:
    """The flagged-below conductor height for a voltage (first class >= it), m."""
    for kv, metres in MIN_GROUND_CLEARANCE:
        if voltage_kv <= kv + 1e-9:
            return metres
    return MIN_GROUND_CLEARANCE[-1][1]


@dataclass(frozen=True)
class TowerRow:
    """One tower in the local frame."""

    id: str
    type: str
    height: float  #: m
    ground_alt: float  #: m AMSL
    east: float  #: m, local frame
    north: float  #: m, local frame
    heading: float  #: deg, as given
    line_heading: float | None  #: deg, the line direction here (bisector at a bend)
    turn: float | None  #: deg, signed turn of the line at this tower (+ right)


@dataclass(frozen=True)
class SpanRow:
    """One span between consecutive towers of a line."""

    line: str
    back: str  #: tower id on the small-number side
    ahead: str
    length: float  #: m, horizontal
    bearing: float  #: deg clockwise from north
    lowest_clearance: float | None  #: m, lowest conductor point above ground (scene)


@dataclass(frozen=True)
class SiteSummary:
    """Everything ``validate`` prints about a site."""

    name: str
    source: str
    home: tuple[float, float, float]  #: lat, lon, alt AMSL
    towers: tuple[TowerRow, ...]
    spans: tuple[SpanRow, ...]
    bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None
    margins: tuple[tuple[str, float], ...]  #: name -> m, uncertainty included
    warnings: tuple[str, ...] = ()
    terrain: str = ""  #: where the ground comes from (TerrainSpec.description)


def signed_turn(bearing_in: float, bearing_out: float) -> float:
    """The turn from one bearing to the next in (-180, 180] deg, positive to the right."""
    d = wrap_360(bearing_out - bearing_in)
    return d - 360.0 if d > 180.0 else d


def mean_heading(bearings: list[float]) -> float:
    """The circular mean of headings in degrees, in [0, 360)."""
    s = sum(math.sin(math.radians(b)) for b in bearings)
    c = sum(math.cos(math.radians(b)) for b in bearings)
    return wrap_360(math.degrees(math.atan2(s, c)))


def summarize_site(site: Site, scene: Any | None = None) -> SiteSummary:
    """Summarise a site; ``scene`` (a gcs_planner.scene.world.Scene) adds clearances and bounds."""
    frame = LocalFrame(site.home)
    enu = {t.id: frame.to_enu(t.lat, t.lon, t.ground_alt) for t in site.towers}
    directions, turns = _line_geometry(site, enu)
    rows, warnings = [], []
    for t in site.towers:
        line_heading = mean_heading(directions[t.id]) if directions.get(t.id) else None
        if line_heading is not None and abs(signed_turn(line_heading, t.heading)) > HEADING_WARN_DEG:
            warnings.append(
                f"tower {t.id}: heading {t.heading:.1f} deg is off the line direction"
                f" {line_heading:.1f} deg"
            )
        e, n, _ = enu[t.id]
        rows.append(
            TowerRow(t.id, t.type, t.height, t.ground_alt, float(e), float(n), t.heading,
                     line_heading, turns.get(t.id))
        )
    warnings += _dem_disagreements(site, enu, scene)
    spans = tuple(_spans(site, enu, scene))
    voltage = {line.id: line.voltage_kv for line in site.lines}
    for sp in spans:
        need = min_ground_clearance(voltage[sp.line])
        if sp.lowest_clearance is not None and sp.lowest_clearance < need:
            warnings.append(
                f"span {sp.line} {sp.back}-{sp.ahead}: lowest conductor {sp.lowest_clearance:.1f} m"
                f" above ground, below the {need:g} m of a {voltage[sp.line]:g} kV line"
            )
    return SiteSummary(
        name=site.name,
        source=site.source,
        home=(site.home.lat, site.home.lon, site.home.alt),
        towers=tuple(rows),
        spans=spans,
        bounds=_scene_bounds(scene),
        margins=_margins(site),
        warnings=tuple(warnings),
        terrain=site.terrain.description(),
    )


#: m: a tower base this far from the DEM's ground is reported by ``validate``
DEM_BASE_WARN_M = 3.0


def _dem_disagreements(site: Site, enu: dict, scene: Any | None) -> list[str]:
    """Towers whose ``ground_alt`` differs from the DEM under them (a wrong base height
    puts the whole tower, and its viewpoints, at the wrong altitude)."""
    if scene is None or site.terrain.dem is None:
        return []
    out = []
    for t in site.towers:
        e, n, z = enu[t.id]
        dem_z = float(scene.ground_z(float(e), float(n)))
        if abs(dem_z - z) > DEM_BASE_WARN_M:
            out.append(f"tower {t.id}: ground_alt {t.ground_alt:.1f} m, the DEM gives "
                       f"{t.ground_alt + dem_z - z:.1f} m there")
    return out


def _line_geometry(site: Site, enu: dict) -> tuple[dict[str, list[float]], dict[str, float]]:
    """Per tower: the bearings of its spans, and the line's turn where it has two."""
    directions: dict[str, list[float]] = {}
    turns: dict[str, float] = {}
    for line in site.lines:
        ids = line.towers
        bearings = [bearing_deg(enu[a], enu[b]) for a, b in zip(ids, ids[1:])]
        for k, tid in enumerate(ids):
            around = bearings[max(k - 1, 0) : k + 1]
            directions.setdefault(tid, []).extend(around)
            if 0 < k < len(ids) - 1:
                turns[tid] = signed_turn(bearings[k - 1], bearings[k])
    return directions, turns


def _spans(site: Site, enu: dict, scene: Any | None) -> list[SpanRow]:
    out = []
    for line in site.lines:
        for a, b in zip(line.towers, line.towers[1:]):
            length = float(np.hypot(*(enu[b][:2] - enu[a][:2])))
            clearance = span_clearance(scene, line.id, a, b) if scene is not None else None
            out.append(SpanRow(line.id, a, b, length, bearing_deg(enu[a], enu[b]), clearance))
    return out


def span_clearance(scene: Any, line_id: str, back: str, ahead: str) -> float | None:
    """Lowest phase-conductor point above the ground in one span (m).

    Reads ``scene.conductors`` (``line``, ``from_tower``, ``to_tower``, ``kind``,
    ``points`` (N, 3) ENU) and ``scene.ground_z(x, y)``; None if the span has none.
    """
    lowest = None
    for w in scene.conductors:
        if (w.line, w.from_tower, w.to_tower, w.kind) != (line_id, back, ahead, "conductor"):
            continue
        pts = np.asarray(w.points, dtype=float)
        agl = pts[:, 2] - np.asarray(scene.ground_z(pts[:, 0], pts[:, 1]), dtype=float)
        lowest = float(agl.min()) if lowest is None else min(lowest, float(agl.min()))
    return lowest


def _scene_bounds(scene: Any | None) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
    if scene is None:
        return None
    return tuple(map(float, scene.bounds_min)), tuple(map(float, scene.bounds_max))


def _margins(site: Site) -> tuple[tuple[str, float], ...]:
    s = site.safety
    out = [("tower steel", s.tower_margin)]
    for kv in sorted({line.voltage_kv for line in site.lines}):
        out.append((f"{kv:g} kV conductors", s.conductor_clearance_for(kv)))
    out += [
        ("positioning uncertainty (included)", s.positioning_uncertainty),
        ("ground", s.ground_clearance),
        ("max altitude AGL", s.max_altitude_agl),
        ("geofence margin", s.geofence_margin),
    ]
    return tuple(out)


def _r1(x: float) -> float:
    """Rounded to 0.1 without a negative zero (so a straight line shows +0.0)."""
    return round(x, 1) + 0.0


def format_site_summary(s: SiteSummary) -> str:
    """The summary as plain text, one screen for a dozen towers."""
    lat, lon, alt = s.home
    out = [f"site {s.name}  ({s.source})", f"home {lat:.7f}, {lon:.7f}, {alt:.1f} m AMSL", ""]
    wi = max([6] + [len(t.id) for t in s.towers]) + 2  # column widths: id, type
    wt = max([4] + [len(t.type) for t in s.towers]) + 2
    out.append(f"{'tower':<{wi}}{'type':<{wt}}{'height':>7}{'ground':>8}{'east':>10}{'north':>10}"
               f"{'heading':>9}{'line':>7}{'turn':>7}")
    for t in s.towers:
        line = f"{t.line_heading:7.1f}" if t.line_heading is not None else f"{'-':>7}"
        turn = f"{_r1(t.turn):+7.1f}" if t.turn is not None else f"{'-':>7}"
        out.append(f"{t.id:<{wi}}{t.type:<{wt}}{t.height:7.1f}{t.ground_alt:8.1f}{_r1(t.east):10.1f}"
                   f"{_r1(t.north):10.1f}{t.heading:9.1f}{line}{turn}")
    if s.spans:
        out += ["", f"{'span':<16}{'length':>8}{'bearing':>9}{'lowest conductor AGL':>22}"]
        for sp in s.spans:
            clr = f"{sp.lowest_clearance:.1f} m" if sp.lowest_clearance is not None else "n/a"
            out.append(f"{sp.line + ' ' + sp.back + '-' + sp.ahead:<16}{sp.length:8.1f}"
                       f"{sp.bearing:9.1f}{clr:>22}")
    out.append("")
    if s.bounds is not None:
        lo, hi = s.bounds
        out.append("scene bounds " + " .. ".join("(" + ", ".join(f"{v:.1f}" for v in b) + ")"
                                                 for b in (lo, hi)) + " m ENU")
    out.append("margins (m): " + "; ".join(f"{name} {v:g}" for name, v in s.margins))
    if s.terrain:
        out.append(f"terrain: {s.terrain}")
    out += [f"warning: {w}" for w in s.warnings]
    return "\n".join(out)


def format_scenario_summary(sc: Scenario, scene: Any | None = None) -> str:
    """A short plain-text summary of a local scenario; ``scene`` adds start/goal checks."""
    def pt(p: Any) -> str:
        return "none" if p is None else "(" + ", ".join(f"{v:g}" for v in p) + ")"

    out = [f"scenario {sc.name}  ({sc.source})",
           f"bounds {pt(sc.bounds_min)} .. {pt(sc.bounds_max)} m", f"start {pt(sc.start)}  goal {pt(sc.goal)}"]
    for i, t in enumerate(sc.towers):
        out.append(f"tower #{i} {t.type} height {t.height:g} m at ({t.x:g}, {t.y:g}) heading {t.heading:g}")
    out.append(f"boxes {len(sc.boxes)}  uav radius {sc.uav.radius:g} m  tower clearance {sc.tower_clearance:g} m")
    p = sc.planner
    out.append(f"planner {p.planner}: step {p.step:g} m, dh {p.dh:g} m, phi {p.max_heading_angle:g} deg,"
               f" seed {p.seed}; {_settings_line(p)}")
    if sc.max_nodes is not None:
        out.append(f"max nodes {sc.max_nodes}")
    for label, p in (("start", sc.start), ("goal", sc.goal)):
        if scene is not None and p is not None:
            free = scene.point_free(np.asarray(p, float), sc.uav.radius)
            out.append(f"{label} {'free' if free else 'NOT free'} for radius {sc.uav.radius:g} m,"
                       f" clearance {scene.clearance(np.asarray(p, float)):.2f} m")
    return "\n".join(out)


def _settings_line(p: Any) -> str:
    """The algorithm settings the planner will use (preset + file), as ``k v`` pairs."""
    import dataclasses

    try:
        settings = resolve(p.planner, p)
    except ValueError as exc:
        return str(exc)
    pairs = ", ".join(f"{f.name} {getattr(settings, f.name)}" for f in dataclasses.fields(settings))
    return f"{algorithm_of(p.planner).name}: {pairs}"

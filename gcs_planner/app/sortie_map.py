"""``sorties.html``: every sortie of a split line on one map, with its time and margins.

A dependency-free SVG (equirectangular around the line, north up, with a north arrow and
a scale bar): each sortie's planned route in its own colour, its take-off point and a
label placed where it overprints no other label, its towers, and a table of time,
energy, usable energy and margin, the photo points dropped, the lowest clearance and
what it is to, and every warning; the file opens offline in any browser.
"""

from __future__ import annotations

import html
import math

import numpy as np

from gcs_planner.app.sorties import Sortie, sortie_summary

_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2")
_SIZE = 900.0  #: px, the map's longer side
_M_PER_DEG = 111_320.0  #: metres per degree of latitude (equirectangular map scale)
CHAR_W, LINE_H = 6.6, 14.0  #: px per character and per line of a 12 px label


def _overlaps(box: tuple[float, float, float, float], placed: list) -> bool:
    x0, y0, x1, y1 = box
    return any(x0 < b[2] and b[0] < x1 and y0 < b[3] and b[1] < y1 for b in placed)


def _place_label(x: float, y: float, text: str, placed: list, w: float, h: float):
    """(x, y) of a label's baseline near the point (x, y) that overlaps no placed label
    and stays on the map; None when every tried place overlaps (the table has it)."""
    tw = len(text) * CHAR_W
    for r in (6.0, 18.0, 32.0, 50.0):
        for dx, dy in ((1, -1), (1, 1), (-1, -1), (-1, 1), (0, -1.6), (0, 1.6)):
            lx = x + dx * r if dx >= 0 else x + dx * r - tw
            if dx == 0:
                lx = x - tw / 2
            ly = y + dy * r + (LINE_H * 0.8 if dy > 0 else 0.0)
            box = (lx - 1, ly - LINE_H + 2, lx + tw + 1, ly + 3)
            if box[0] >= 0 and box[2] <= w and box[1] >= 0 and box[3] <= h and not _overlaps(box, placed):
                placed.append(box)
                return lx, ly
    return None


def _nice_length(metres: float) -> float:
    """The largest 1, 2 or 5 x 10^k m not above ``metres``."""
    k = 10.0 ** math.floor(math.log10(max(metres, 1e-9)))
    return max(m * k for m in (1.0, 2.0, 5.0) if m * k <= metres)


def _scale_and_north(w: float, h: float, px_per_m: float) -> list[str]:
    """A scale bar at the bottom left, a north arrow at the top right."""
    length = _nice_length(0.25 * (w - 40.0) / px_per_m)
    bar = length * px_per_m
    x0, y0 = 20.0, h - 14.0
    label = f"{length / 1000:g} km" if length >= 1000 else f"{length:g} m"
    return [f'<g id="scale"><line x1="{x0:.1f}" y1="{y0:.1f}" x2="{x0 + bar:.1f}" y2="{y0:.1f}" stroke="black" stroke-width="2"/>'
            f'<line x1="{x0:.1f}" y1="{y0 - 4:.1f}" x2="{x0:.1f}" y2="{y0 + 4:.1f}" stroke="black"/>'
            f'<line x1="{x0 + bar:.1f}" y1="{y0 - 4:.1f}" x2="{x0 + bar:.1f}" y2="{y0 + 4:.1f}" stroke="black"/>'
            f'<text x="{x0 + bar + 6:.1f}" y="{y0 + 4:.1f}" font-size="12">{label}</text></g>',
            f'<g id="north"><polygon points="{w - 24:.1f},12 {w - 30:.1f},32 {w - 24:.1f},27 {w - 18:.1f},32" fill="black"/>'
            f'<text x="{w - 28:.1f}" y="46" font-size="12">N</text></g>']


def sorties_html(sorties: tuple[Sortie, ...], title: str) -> str:
    """The HTML page: an SVG map of all sorties and their table."""
    tracks = [_track(s) for s in sorties]
    allpts = np.vstack([t for t in tracks if len(t)])
    lat0 = float(allpts[:, 0].mean())
    kx = math.cos(math.radians(lat0))
    x = allpts[:, 1] * kx
    y = allpts[:, 0]
    span = max(float(x.max() - x.min()), float(y.max() - y.min()), 1e-9)
    scale = (_SIZE - 40.0) / span

    def px(lat: float, lon: float) -> tuple[float, float]:
        return 20.0 + (lon * kx - float(x.min())) * scale, 20.0 + (float(y.max()) - lat) * scale

    w = 40.0 + float(x.max() - x.min()) * scale + 36.0  # room for the north arrow, right
    h = 40.0 + float(y.max() - y.min()) * scale + 24.0  # and for the scale bar, below
    parts: list[str] = []
    labels: list[str] = []
    placed: list = []  # label boxes, so no label overprints another
    for s, track in zip(sorties, tracks):
        colour = _COLOURS[(s.index - 1) % len(_COLOURS)]
        pts = " ".join(f"{a:.1f},{b:.1f}" for a, b in (px(p[0], p[1]) for p in track))
        parts.append(f'<polyline points="{pts}" fill="none" stroke="{colour}" stroke-width="1.5">'
                     f"<title>sortie {s.index}</title></polyline>")
        hx, hy = px(s.home.lat, s.home.lon)
        parts.append(f'<rect x="{hx - 4:.1f}" y="{hy - 4:.1f}" width="8" height="8" fill="{colour}">'
                     f"<title>sortie {s.index} take-off ({html.escape(s.launch)})</title></rect>")
        text = f"{s.index}: {s.cost.time_s / 60:.0f} min, {100 * s.margin:.0f} %"
        at = _place_label(hx, hy, text, placed, w, h - 24.0)
        if at is not None:
            labels.append(f'<text x="{at[0]:.1f}" y="{at[1]:.1f}" font-size="12" fill="{colour}">'
                          f"{html.escape(text)}</text>")
        for t in s.output.site.towers:
            if t.id in s.tower_ids:
                tx, ty = px(t.lat, t.lon)
                parts.append(f'<circle cx="{tx:.1f}" cy="{ty:.1f}" r="3" fill="black">'
                             f"<title>{html.escape(t.id)}</title></circle>")
    parts += labels + _scale_and_north(w, h, scale / _M_PER_DEG)
    rows = "".join(_row(sortie_summary(s), s.output.summary) for s in sorties)
    dropped = sum(int(s.output.summary.get("viewpoints_dropped", 0)) for s in sorties)
    warned = [s.index for s in sorties if s.output.summary.get("warnings")]
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;margin:1em}}td,th{{padding:2px 8px;text-align:right}}</style>
</head><body><h1>{html.escape(title)}</h1>
<p>{len(sorties)} sorties; squares: take-off points; labels: flight time and the energy
margin left above the battery reserve (docs/sorties.md); a label that would overprint
another is left to the table.</p>
<p id="alerts">{_alerts(dropped, warned)}</p>
<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0f}" height="{h:.0f}"
 viewBox="0 0 {w:.1f} {h:.1f}" style="border:1px solid #ccc">{''.join(parts)}</svg>
<table><tr><th>sortie</th><th>towers</th><th>take-off</th><th>time (min)</th><th>energy (Wh)</th>
<th>usable (Wh)</th><th>margin</th><th>items</th><th>photos (planned)</th><th>photo points dropped</th>
<th>lowest clearance</th><th>warnings</th></tr>{rows}</table></body></html>
"""


def _track(s: Sortie) -> np.ndarray:
    """The sortie's route as (lat, lon) rows, from its take-off point and back."""
    route = s.output.route
    enu = np.array([w.position for w in route.waypoints], float).reshape(-1, 3)
    geo = route.frame.points_to_geodetic(enu) if len(enu) else np.zeros((0, 3))
    home = np.array([[s.home.lat, s.home.lon]])
    return np.vstack([home, geo[:, :2], home])


def _alerts(dropped: int, warned: list[int]) -> str:
    """The line above the map: what a crew must know before the first sortie."""
    out = [f"{dropped} photo point(s) dropped (listed per sortie below)" if dropped
           else "no photo point dropped"]
    if warned:
        out.append(f"warnings in sortie(s) {', '.join(map(str, warned))}")
    return html.escape("; ".join(out)) + "."


def _row(r: dict, summary: dict) -> str:
    folder = html.escape(r["folder"])
    clear = summary.get("min_clearance_m")
    to = summary.get("min_clearance_to")
    clearance = "–" if clear is None else f"{clear:.2f} m" + (f" to the {to}" if to else "")
    dropped = "; ".join(summary.get("dropped") or []) or "–"
    n = int(summary.get("viewpoints_dropped", 0))
    warnings = "; ".join(w for w in summary.get("warnings") or [] if not w.startswith("photos:")) or "–"
    return (f'<tr><td><a href="{folder}/">{r["sortie"]}</a></td><td>{html.escape(" ".join(r["towers"]))}</td>'
            f'<td>{html.escape(r["takeoff"]["from"])}</td><td>{r["time_s"] / 60:.1f}</td>'
            f'<td>{r["energy_wh"]:.0f}</td><td>{r["usable_wh"]:.0f}</td>'
            f'<td>{100 * r["margin"]:.0f} %</td><td>{r["items"]}</td>'
            f'<td>{html.escape(r.get("photos", ""))}</td>'
            f'<td title="{html.escape(dropped)}">{n}</td><td>{html.escape(clearance)}</td>'
            f"<td>{html.escape(warnings)}</td></tr>")


__all__ = ["CHAR_W", "LINE_H", "sorties_html"]

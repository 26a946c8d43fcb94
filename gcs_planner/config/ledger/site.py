"""A tower ledger's rows -> the site mapping a site YAML would hold -> a validated Site.

Values are converted with the unit of their column; a missing heading is derived from
the line direction (the bisector of the two spans at an angle tower, the span's own
direction at a line end); a missing ground altitude is sampled from a DEM when one is
given (read by :func:`gcs_planner.scene.dem.read_dem`, as the site's terrain is). The mapping then goes through the site loader's own checks, and an error there
is reported at the ledger's row and column (``towers[3].height`` -> ``row 5, column
'Height [ft]'``). See docs/site-format.md, "Tower ledgers".
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pymap3d

from gcs_planner.config.ledger.table import Cell, Ledger, LedgerRow
from gcs_planner.config.rules import RANGES, Range
from gcs_planner.errors import ConfigError
from gcs_planner.geo import wrap_360, wrap_deg
from gcs_planner.scene.dem import read_dem

#: A line whose voltage the ledger does not give gets the highest class of the default
#: clearance table: the unknown is resolved to the largest clearance, never a smaller one.
UNKNOWN_VOLTAGE_KV = 1000.0
#: Mid-span sag (m) of a line whose ledger gives none (tools/make_line.py uses the same).
DEFAULT_SAG_M = 10.0
#: Line id when the ledger has no ``line`` column: every tower, in file order.
DEFAULT_LINE = "L1"

#: field -> the site format's range (one table: gcs_planner.config.rules.RANGES)
_RANGES: dict[str, Range] = {
    "height": RANGES["TowerSpec.height"], "lat": RANGES["TowerSpec.lat"],
    "lon": RANGES["TowerSpec.lon"], "ground_alt": RANGES["TowerSpec.ground_alt"],
    "heading": Range(-1e6, 1e6), "voltage": RANGES["LineSpec.voltage_kv"],
    "sag": RANGES["LineSpec.sag"],
}
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*$")
#: a decimal comma as Excel writes it in many locales ("118,1"): one comma, no dot
_DECIMAL_COMMA = re.compile(r"^\s*([-+]?\d*),(\d+)\s*$")
#: TowerSpec key <- ledger field, for mapping validator errors back to columns
_TOWER_KEYS = ("id", "type", "height", "lat", "lon", "ground_alt", "heading")




def ledger_site_data(ledger: Ledger, dem: str | Path | None = None) -> dict[str, Any]:
    """The site mapping (as a site YAML file would hold it) of a ledger's rows."""
    launch_rows = [r for r in ledger.rows if _is_launch(r)]
    ledger = Ledger(ledger.source, tuple(r for r in ledger.rows if not _is_launch(r)))
    if not ledger.rows:
        raise ConfigError(ledger.source, None, "only launch points, expected at least one tower")
    towers = [_tower(ledger.source, row) for row in ledger.rows]
    _check_unique_ids(ledger, towers)
    _fill_ground(ledger, towers, dem)
    lines = _lines(ledger, towers)
    _fill_headings(ledger, towers, lines)
    data: dict[str, Any] = {"name": Path(ledger.source).stem, "towers": towers}
    if lines:
        data["lines"] = [line for line in lines.values()]
    if launch_rows:
        data["launch_points"] = _launch_points(Ledger(ledger.source, tuple(launch_rows)), dem)
    return data


#: a ledger row of this type is a take-off place (road access), not a tower
LAUNCH_TYPES = ("launch", "launch_point", "takeoff")


def _is_launch(row: LedgerRow) -> bool:
    cell = row.cells.get("type")
    return cell is not None and cell.text.strip().lower() in LAUNCH_TYPES


def _launch_points(ledger: Ledger, dem: str | Path | None) -> list[dict[str, float]]:
    """``type: launch`` rows -> ``launch_points`` (lat, lon, ground altitude)."""
    points = []
    for row in ledger.rows:
        point = {}
        for key in ("lat", "lon", "ground_alt"):
            cell = row.cells.get(key)
            if cell is not None and cell.text:
                point[key] = _value(ledger.source, row, key, cell)
            elif key != "ground_alt":
                raise _missing(ledger.source, row, key)
        points.append(point)
    _fill_ground(ledger, points, dem)
    return [{"lat": p["lat"], "lon": p["lon"], "alt": p["ground_alt"]} for p in points]


def _check_unique_ids(ledger: Ledger, towers: list[dict]) -> None:
    """Lines and headings refer to towers by id: a repeated id is an error at its row."""
    seen: dict[str, LedgerRow] = {}
    for row, tower in zip(ledger.rows, towers):
        first = seen.setdefault(tower["id"], row)
        if first is not row:
            raise ConfigError(ledger.source, f"{row.where}, column {row.cells['id'].column!r}",
                              f"duplicate tower id {tower['id']!r} (also {first.where}),"
                              " expected unique ids")


def _tower(source: str, row: LedgerRow) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key in ("id", "type"):
        cell = row.cells.get(key)
        if cell is None or not cell.text:
            raise _missing(source, row, key)
        out[key] = cell.text
    for key in ("height", "lat", "lon", "ground_alt", "heading"):
        cell = row.cells.get(key)
        if cell is not None and cell.text:
            out[key] = _value(source, row, key, cell)
        elif key in ("height", "lat", "lon"):
            raise _missing(source, row, key)
    return out


def _value(source: str, row: LedgerRow, key: str, cell: Cell) -> float:
    """The cell's number in the internal unit, range-checked."""
    comma = _DECIMAL_COMMA.match(cell.text)
    text = f"{comma.group(1)}.{comma.group(2)}" if comma else cell.text
    match = _NUMBER.match(text)
    where = f"{row.where}, column {cell.column!r}"
    if match is None:
        raise ConfigError(source, where, f"got {cell.text!r}, expected a number")
    x = float(match.group(1)) * cell.factor
    rule = _RANGES[key]
    if not math.isfinite(x) or not rule.contains(x):
        raise ConfigError(source, where, f"got {x:g}, expected a {key} {rule.describe()}")
    return x


def _missing(source: str, row: LedgerRow, key: str) -> ConfigError:
    column = row.cells[key].column if key in row.cells else key
    return ConfigError(source, f"{row.where}, column {column!r}",
                       f"empty or missing, expected the tower's {key}")


def _fill_ground(ledger: Ledger, towers: list[dict], dem: str | Path | None) -> None:
    need = [i for i, t in enumerate(towers) if "ground_alt" not in t]
    if not need:
        return
    row = ledger.rows[need[0]]
    if dem is None:
        raise ConfigError(ledger.source, f"{row.where}, column 'ground_alt'",
                          "empty or missing, expected the ground altitude (m AMSL) or a DEM (--dem)")

    # the reader the site's terrain uses (scene.dem): the same heights, bilinear, any CRS
    heights = read_dem(dem).sample(np.array([towers[i]["lon"] for i in need], float),
                                   np.array([towers[i]["lat"] for i in need], float))
    for i, h in zip(need, heights):
        if not math.isfinite(h):
            raise ConfigError(ledger.source, f"{ledger.rows[i].where}, column 'ground_alt'",
                              f"empty, and the DEM {Path(dem).name} has no height there, expected"
                              " a tower inside the DEM")
        towers[i]["ground_alt"] = round(float(h), 2)


def _lines(ledger: Ledger, towers: list[dict]) -> dict[str, dict]:
    """Line id -> line mapping, towers in file order; voltage and sag from their rows."""
    has_line = any("line" in r.cells for r in ledger.rows)
    members: dict[str, list[int]] = {}
    for i, row in enumerate(ledger.rows):
        name = row.cells["line"].text if has_line and "line" in row.cells else DEFAULT_LINE
        if name:
            members.setdefault(name, []).append(i)
    out = {}
    for name, idx in members.items():
        if len(idx) < 2:
            continue  # a lone tower: no conductors to model
        line: dict[str, Any] = {"id": name, "towers": [towers[i]["id"] for i in idx]}
        line["voltage_kv"] = _line_value(ledger, idx, "voltage", UNKNOWN_VOLTAGE_KV)
        line["sag"] = _line_value(ledger, idx, "sag", DEFAULT_SAG_M)
        out[name] = line
    return out


def _line_value(ledger: Ledger, idx: list[int], key: str, default: float) -> float:
    """The one value the line's rows give for ``key`` (rows may leave it empty)."""
    found: tuple[float, LedgerRow] | None = None
    for i in idx:
        row = ledger.rows[i]
        cell = row.cells.get(key)
        if cell is None or not cell.text:
            continue
        x = _value(ledger.source, row, key, cell)
        if found is not None and abs(found[0] - x) > 1e-9:
            raise ConfigError(ledger.source, f"{row.where}, column {cell.column!r}",
                              f"{x:g} differs from {found[0]:g} on {found[1].where} of the same"
                              " line, expected one value per line")
        found = found or (x, row)
    return found[0] if found else default


def _fill_headings(ledger: Ledger, towers: list[dict], lines: dict[str, dict]) -> None:
    by_id = {t["id"]: i for i, t in enumerate(towers)}
    derived: dict[int, float] = {}
    origin = towers[0]  # the site's home (its default): headings in the frame the scene uses
    for line in lines.values():
        idx = [by_id[tid] for tid in line["towers"]]
        for k, heading in enumerate(line_headings([towers[i] for i in idx], origin)):
            derived.setdefault(idx[k], heading)
    for i, tower in enumerate(towers):
        if "heading" in tower:
            continue
        if i not in derived:
            row = ledger.rows[i]
            raise ConfigError(ledger.source, f"{row.where}, column 'heading'",
                              "empty, and the tower is on no line of two or more towers, expected"
                              " a heading (deg clockwise from north)")
        tower["heading"] = round(derived[i], 2)


def span_bearing(a: dict, b: dict, origin: dict | None = None) -> float:
    """Heading (deg clockwise from north) from tower ``a`` to tower ``b``.

    In the ENU frame at ``origin`` (default ``a``): the site's frame, the one the scene
    places towers in and ``validate`` measures line directions in. Each tower's own
    frame differs from it by the meridians' convergence: nothing at 28 deg N, but
    90-180 deg at 89.999 deg N, where validate then warned about the headings this
    derived.
    """
    o = a if origin is None else origin
    ea, na, _ = pymap3d.geodetic2enu(a["lat"], a["lon"], 0.0, o["lat"], o["lon"], 0.0)
    eb, nb, _ = pymap3d.geodetic2enu(b["lat"], b["lon"], 0.0, o["lat"], o["lon"], 0.0)
    e, n = eb - ea, nb - na
    if math.hypot(e, n) < 1e-6:
        return 0.0
    return wrap_360(math.degrees(math.atan2(e, n)))


def line_headings(towers: list[dict], origin: dict | None = None) -> list[float]:
    """Each tower's line heading: the span direction at an end, the bisector at a bend.

    The bisector is ``before + turn / 2`` with the signed turn in (-180, 180], so a
    tower is oriented along the line both ways (as tools/make_line.py writes them).
    Bearings are in the ENU frame at ``origin`` (default: the first tower).
    """
    n = len(towers)
    origin = towers[0] if origin is None else origin
    spans = [span_bearing(towers[i], towers[i + 1], origin) for i in range(n - 1)]
    out = []
    for i in range(n):
        if i == 0:
            out.append(spans[0])
        elif i == n - 1:
            out.append(spans[-1])  # one frame: the last span's direction, seen from either end
        else:
            before, after = spans[i - 1], spans[i]
            turn = wrap_deg(after - before)
            out.append(wrap_360(before + turn / 2.0))
    return out


def error_at_row(exc: ConfigError, ledger: Ledger) -> ConfigError:
    """A validator error at ``towers[i].key`` -> the same error at the ledger's row/column."""
    match = re.match(r"^towers\[(\d+)\](?:\.(\w+))?", exc.key or "")
    rows = [r for r in ledger.rows if not _is_launch(r)]  # towers[i] is the i-th tower row
    if match is None or int(match.group(1)) >= len(rows):
        return exc
    row = rows[int(match.group(1))]
    key = match.group(2)
    where = f"{row.where}"
    if key in _TOWER_KEYS:
        column = row.cells[key].column if key in row.cells else key
        where += f", column {column!r}"
    return ConfigError(exc.file, where, exc.detail)


def site_yaml_text(data: dict[str, Any], source: str) -> str:
    """The site mapping as an editable YAML file, with a header saying where it came from."""
    import yaml

    head = (f"# imported from {Path(source).name} by gcs-planner import\n"
            "# Edit freely: add home, uav, safety, inspection (docs/site-format.md).\n")
    voltages = [line for line in data.get("lines", []) if line["voltage_kv"] == UNKNOWN_VOLTAGE_KV]
    if voltages:
        head += (f"# voltage_kv {UNKNOWN_VOLTAGE_KV:g}: the ledger gave none, so the largest"
                 " clearance class applies; set the line's real voltage.\n")
    return head + yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


__all__ = ["DEFAULT_SAG_M", "UNKNOWN_VOLTAGE_KV", "error_at_row", "ledger_site_data", "line_headings",
           "site_yaml_text", "span_bearing"]

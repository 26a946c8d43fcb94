"""Load site and scenario YAML files into the frozen dataclasses of :mod:`config`.

The typed parser (:mod:`gcs_planner.config.schema`) checks keys, types, units and
ranges; this module adds the checks that need the whole file: known tower types,
unique tower ids, lines naming known towers, towers not closer than their
footprints, custom tower meshes that exist and are meshes, and scenario points
inside the workspace bounds. Format reference: docs/site-format.md.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from gcs_planner import towers
from gcs_planner.config.ledger.site import error_at_row, ledger_site_data
from gcs_planner.config.ledger.table import (
    is_ledger,
    read_ledger,
)
from gcs_planner.config.model import (
    AttachmentSpec,
    LineSpec,
    QualitySpec,
    SafetySpec,
    Scenario,
    ScenarioTower,
    Site,
    TowerSpec,
    UavSpec,
)
from gcs_planner.config import tower_limit
from gcs_planner.config.camera_key import expand_camera
from gcs_planner.config.planner_section import parse_planner
from gcs_planner.config.profile import check_power_curve, merge_site_profile, parse_params
from gcs_planner.config.rules import MAX_SCENARIO_CELLS, MAX_SCENARIO_EXTENT_M
from gcs_planner.config.schema import (
    Where,
    YamlMap,
    expect_mapping,
    parse_fields,
    read_yaml,
)
from gcs_planner.errors import ConfigError
from gcs_planner.geo import GeoPoint, LocalFrame
from gcs_planner.input_file import check_input_file, read_input_bytes
from gcs_planner.scene.dem import read_dem

#: Custom tower meshes trimesh reads and the scene can use.
MESH_SUFFIXES = (".stl", ".obj", ".ply", ".off", ".glb", ".gltf")
#: Towers further than this from home make the flat local frame too coarse (m).
MAX_DISTANCE_FROM_HOME = 50_000.0
#: Top-level keys that mark a file as a local scenario rather than a site.
SCENARIO_KEYS = frozenset({"scenario", "bounds", "bounds_min", "bounds_max"})
#: what every command that reads a site says of a path that is not there
NOT_FOUND = ("file not found, expected a site or scenario YAML file (.yaml) or a tower "
             "ledger (CSV, KML or KMZ)")


def _require_file(path: str | Path) -> None:
    """A missing input is named with every kind of file the commands read."""
    if not Path(path).exists():
        raise ConfigError(str(path), None, NOT_FOUND)


def load_site(path: str | Path) -> Site:
    """Read and validate a site YAML file.

    Parameters
    ----------
    path
        The YAML file. Relative mesh paths in it are resolved against its folder.

    Returns
    -------
    Site
        The validated site; ``home`` defaults to the first tower's ground position.

    Raises
    ------
    ConfigError
        Naming the file, the key path and what was expected.
    """
    _require_file(path)
    if is_ledger(path):  # a CSV/KML/KMZ tower ledger (gcs_planner.config.ledger.site)

        return load_ledger_site(path)
    _check_tower_count(path)
    return site_from_mapping(read_yaml(path, tower_limit.yaml_limits(str(path))), path)


def _check_tower_count(path: str | Path) -> None:
    """Too many towers to plan: refused from the raw bytes, before the slow parse."""
    try:
        raw = read_input_bytes(path, lambda reason: ConfigError(str(path), None, reason))
    except ConfigError:
        return  # not readable: the file's own reader says why, in its words
    tower_limit.check_file(path, raw)


def site_from_mapping(document: Any, path: str | Path) -> Site:
    """Validate a site already read into a mapping (a YAML document or a ledger's).

    ``path`` names the source in errors and resolves relative mesh paths.
    """
    if isinstance(document, dict) and isinstance(document.get("towers"), list):
        tower_limit.check_count(len(document["towers"]), str(path))  # before any tower is built
    document = merge_site_profile(document, path)  # uav.profile: its keys under the site's own
    root, data, kwargs = _read_fields(Site, path, optional=("name", "home"), document=document)
    kwargs["safety"] = _merge_clearance_defaults(kwargs.get("safety"), data, root)
    if kwargs.get("inspection") is not None:
        kwargs["inspection"] = _merge_gsd_defaults(kwargs["inspection"], data, root)
    kwargs["towers"] = _resolve_meshes(kwargs["towers"], data, root, Path(path).parent)
    if kwargs.get("terrain") is not None and kwargs["terrain"].dem is not None:
        kwargs["terrain"] = _resolve_dem(kwargs["terrain"], data, root, Path(path).parent)
    towers = kwargs["towers"]
    if not towers:
        raise root.key("towers", data).error("expected at least one tower")
    first = towers[0]
    kwargs.setdefault("home", GeoPoint(first.lat, first.lon, first.ground_alt))
    site = Site(**kwargs)
    _check_site(site, data, root)
    return site


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a local ENU scenario YAML file (the article's experiments).

    The workspace is given as ``bounds: {min: [x, y, z], max: [x, y, z]}`` (or
    ``bounds: [[...], [...]]``, or ``bounds_min`` and ``bounds_max``).

    Raises
    ------
    ConfigError
        Naming the file, the key path and what was expected.
    """
    root, data, kwargs = _read_fields(Scenario, path, optional=("name",))
    scenario = Scenario(**kwargs)
    _check_scenario(scenario, data, root)
    return scenario


def _read_fields(cls: type, path: str | Path, optional: tuple[str, ...],
                 document: Any = None) -> tuple[Where, dict, dict]:
    """Read a file's top-level mapping and parse it into keyword arguments for ``cls``.

    ``source`` is the resolved path and ``name`` defaults to the file's stem.
    ``document``, when given, is the file's content already read.
    """
    root = Where(str(path))
    data = expect_mapping(read_yaml(path) if document is None else document, root)
    if cls is Scenario:
        data = _expand_bounds(data, root)
    data = expand_camera(data, root)  # uav.camera: a preset name, or a preset + overrides
    kwargs = parse_fields(cls, data, root, skip=("source",), optional=optional,
                          custom={"planner": parse_planner})  # its keys: the named algorithm's
    kwargs.setdefault("name", Path(path).stem)
    kwargs["source"] = str(Path(path).resolve())
    return root, data, kwargs


def is_scenario_file(path: str | Path) -> bool:
    """True if the YAML file is a local scenario (has ``scenario:`` or ``bounds:``)."""
    _require_file(path)
    if is_ledger(path):
        return False
    data = read_yaml(path, tower_limit.yaml_limits(str(path)))
    return isinstance(data, dict) and bool(SCENARIO_KEYS & set(data))


def load_config(path: str | Path) -> Site | Scenario:
    """Load a site or a scenario, whichever the file is (see :func:`is_scenario_file`)."""
    return load_scenario(path) if is_scenario_file(path) else load_site(path)


# --- sites -------------------------------------------------------------------------


def _merge_clearance_defaults(safety: SafetySpec | None, data: dict, root: Where) -> SafetySpec:
    """User conductor clearances override the default table entry by entry."""
    if safety is None:
        return SafetySpec()
    given = expect_mapping(data.get("safety"), root.key("safety", data))
    if "conductor_clearance" not in given:
        return safety
    table = dict(SafetySpec().conductor_clearance)
    table.update(dict(safety.conductor_clearance))
    return _replace(safety, conductor_clearance=tuple(sorted(table.items())))


def _merge_gsd_defaults(inspection: Any, data: dict, root: Where) -> Any:
    """A site's ``inspection.quality.max_gsd_mm`` overrides the default table kind by kind."""
    section = expect_mapping(data.get("inspection"), root.key("inspection", data))
    quality = section.get("quality")
    if not isinstance(quality, dict) or "max_gsd_mm" not in quality:
        return inspection
    table = dict(QualitySpec().max_gsd_mm)
    table.update(dict(inspection.quality.max_gsd_mm))
    merged = _replace(inspection.quality, max_gsd_mm=tuple(table.items()))
    return _replace(inspection, quality=merged)


def _replace(obj: Any, **changes: Any) -> Any:
    return dataclasses.replace(obj, **changes)


def _resolve_meshes(
    towers: tuple[TowerSpec, ...], data: dict, root: Where, base: Path
) -> tuple[TowerSpec, ...]:
    """Make mesh paths absolute (relative to the YAML file) and check each is a mesh."""
    out = []
    for i, tower in enumerate(towers):
        if tower.mesh is not None:
            where = _tower_where(root, data, i).key("mesh", data["towers"][i])
            mesh_path = (base / tower.mesh).resolve()
            _check_mesh_file(mesh_path, where)
            tower = _replace(tower, mesh=str(mesh_path))
        out.append(tower)
    return tuple(out)


def _resolve_dem(terrain: Any, data: dict, root: Where, base: Path) -> Any:
    """Make the DEM path absolute (relative to the YAML file) and check it can be read."""

    where = root.key("terrain", data).key("dem", data.get("terrain"))
    dem_path = (base / terrain.dem).resolve()
    if not dem_path.is_file():
        raise where.error(f"DEM file {str(dem_path)!r} not found, expected an existing "
                          "GeoTIFF (.tif) or SRTM .hgt file")
    try:
        read_dem(dem_path)
    except ConfigError as exc:
        raise where.error(f"{dem_path.name}: {exc.detail}") from None
    return _replace(terrain, dem=str(dem_path))


def _check_mesh_file(path: Path, where: Where) -> None:
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise where.error(f"{path.name}: expected a mesh file ({', '.join(MESH_SUFFIXES)})")
    if not path.exists():
        raise where.error(f"mesh file {str(path)!r} not found, expected an existing file")

    check_input_file(path, lambda reason: where.error(f"mesh file {path.name}: {reason}"))
    try:
        import trimesh

        mesh = trimesh.load(str(path), force="mesh")
        ok = isinstance(mesh, trimesh.Trimesh) and len(mesh.faces) > 0
        ok = ok and bool(np.isfinite(mesh.vertices).all())
    except Exception:  # noqa: BLE001 - trimesh raises many types on garbage input
        ok = False
    if not ok:
        raise where.error(f"{path.name} is not a readable triangle mesh, expected STL/OBJ/PLY")


def _tower_where(root: Where, data: dict, i: int) -> Where:
    return root.key("towers", data).index(i, data.get("towers"))


def _check_site(site: Site, data: dict, root: Where) -> None:
    known = known_tower_types()
    ids: dict[str, int] = {}
    for i, tower in enumerate(site.towers):
        where = _tower_where(root, data, i)
        if tower.mesh is None:
            _check_type(tower.type, known, where, data["towers"][i], " (or give a mesh)")
        if tower.id in ids:
            raise where.key("id", data["towers"][i]).error(
                f"duplicate tower id {tower.id!r} (also towers[{ids[tower.id]}]), expected unique ids"
            )
        ids[tower.id] = i
    _check_lines(site, data, root)
    _check_inspected_towers(site, data, root)
    _check_uav(site.uav, data, root)
    frame = LocalFrame(site.home)
    xy = np.array([frame.to_enu(t.lat, t.lon, t.ground_alt)[:2] for t in site.towers])
    _check_home_distance(site, xy, data, root)
    radii = [_footprint_at(t, _tower_where(root, data, i), data["towers"][i])
             for i, t in enumerate(site.towers)]
    _check_footprints([t.id for t in site.towers], xy, radii, data, root)


def _check_lines(site: Site, data: dict, root: Where) -> None:
    ids = {t.id for t in site.towers}
    mesh_ids = {t.id for t in site.towers if t.mesh is not None}
    line_ids: dict[str, int] = {}
    for i, line in enumerate(site.lines):
        where = root.key("lines", data).index(i, data.get("lines"))
        raw = data["lines"][i]
        if line.id in line_ids:  # two lines named L1: the conductors' names collided
            raise where.key("id", raw).error(
                f"duplicate line id {line.id!r} (also lines[{line_ids[line.id]}]), expected unique ids")
        line_ids[line.id] = i
        _check_line(line, ids, mesh_ids, site, where, raw)


def _check_line(
    line: LineSpec, ids: set[str], mesh_ids: set[str], site: Site, where: Where, raw: dict
) -> None:
    towers_where = where.key("towers", raw)
    if len(line.towers) < 2:
        raise towers_where.error(f"got {len(line.towers)} tower(s), expected at least 2")
    for j, tid in enumerate(line.towers):
        if tid not in ids:
            raise towers_where.index(j, raw["towers"]).error(
                f"unknown tower {tid!r}, expected one of the tower ids: {', '.join(sorted(ids))}"
            )
        if tid in line.towers[:j]:
            raise towers_where.index(j, raw["towers"]).error(
                f"tower {tid!r} appears twice, expected each tower once per line"
            )
        if tid in mesh_ids and not any(a.kind == "conductor" for a in site.tower(tid).attachments):
            raise towers_where.index(j, raw["towers"]).error(
                f"mesh tower {tid!r} has no conductor attachments, expected towers[].attachments"
            )
    if line.sag is None and line.tension is None:
        raise where.error("neither sag nor tension given, expected one of them")


def _check_inspected_towers(site: Site, data: dict, root: Where) -> None:
    ids = {t.id for t in site.towers}
    for j, tid in enumerate(site.inspection.towers):
        if tid not in ids:
            section = root.key("inspection", data)
            where = section.key("towers", data["inspection"]).index(j, data["inspection"]["towers"])
            raise where.error(
                f"unknown tower {tid!r}, expected one of the tower ids: {', '.join(sorted(ids))}"
            )


def _check_uav(uav: UavSpec, data: dict, root: Where) -> None:
    section = data.get("uav")
    if uav.battery.power_curve:
        battery = section.get("battery") if isinstance(section, dict) else None
        check_power_curve(uav.battery.power_curve,
                          root.key("uav", data).key("battery", section).key("power_curve", battery))
    if isinstance(section, dict) and isinstance(section.get("vehicle_params"), dict):
        parse_params(section["vehicle_params"], root.key("uav", data).key("vehicle_params", section))
    if uav.cruise_speed > uav.max_speed:
        where = root.key("uav", data).key("cruise_speed", data.get("uav"))
        raise where.error(
            f"cruise_speed {uav.cruise_speed:g} m/s exceeds max_speed {uav.max_speed:g} m/s,"
            " expected cruise_speed <= max_speed"
        )
    if uav.gimbal_pitch_min >= uav.gimbal_pitch_max:
        where = root.key("uav", data).key("gimbal_pitch_max", data.get("uav"))
        raise where.error(
            f"gimbal_pitch_max {uav.gimbal_pitch_max:g} deg is not above gimbal_pitch_min"
            f" {uav.gimbal_pitch_min:g} deg, expected min < max"
        )


def _check_home_distance(site: Site, xy: np.ndarray, data: dict, root: Where) -> None:
    dist = np.hypot(xy[:, 0], xy[:, 1])
    for i in np.flatnonzero(dist > MAX_DISTANCE_FROM_HOME):
        raise _tower_where(root, data, int(i)).error(
            f"tower {site.towers[i].id!r} is {dist[i] / 1000:.1f} km from home, expected within"
            f" {MAX_DISTANCE_FROM_HOME / 1000:g} km"
        )


def _check_footprints(
    ids: list[str], xy: np.ndarray, radii: list[float], data: dict, root: Where
) -> None:
    """Two towers whose base circles overlap cannot both stand where the file says."""
    for j in range(1, len(ids)):
        d = np.hypot(*(xy[:j] - xy[j]).T)
        need = np.asarray(radii[:j]) + radii[j]
        bad = np.flatnonzero(d < need)
        if bad.size:
            i = int(bad[0])
            raise _tower_where(root, data, j).error(
                f"tower {ids[j]!r} is {d[i]:.2f} m from tower {ids[i]!r}, expected at least"
                f" {need[i]:.2f} m (sum of their footprint radii)"
            )


# --- tower library access ------------------------------------------------------------


def known_tower_types() -> tuple[str, ...]:
    """The tower types the library can build, sorted."""
    return tuple(sorted(towers.tower_types()))


def footprint_radius(tower: TowerSpec | ScenarioTower) -> float:
    """Radius (m) of a circle containing the tower's base, from the tower library.

    Raises
    ------
    ValueError
        From the library: e.g. a height outside the type's range.
    """
    if getattr(tower, "mesh", None) is not None:
        return _mesh_footprint(tower.mesh, tower.height, tower.attachments)
    return _library_footprint(tower.type, tower.height)


def _footprint_at(tower: TowerSpec | ScenarioTower, where: Where, raw: dict) -> float:
    """:func:`footprint_radius`, with the library's objection as a ConfigError."""
    try:
        return footprint_radius(tower)
    except ValueError as exc:
        key = "mesh" if getattr(tower, "mesh", None) is not None else "height"
        raise where.key(key, raw).error(str(exc)) from None


def _library_footprint(type_name: str, height: float) -> float:
    return float(towers.build_tower(type_name, height).footprint_radius)


def _mesh_footprint(path: str, height: float, attachments: tuple[AttachmentSpec, ...]) -> float:
    return float(towers.load_mesh_tower(path, height, attachments).footprint_radius)


# --- scenarios -----------------------------------------------------------------------


def _expand_bounds(data: dict, root: Where) -> dict:
    """``bounds: {min, max}`` or ``bounds: [min, max]`` -> bounds_min, bounds_max."""
    if "bounds" not in data:
        return data
    where = root.key("bounds", data)
    raw = data["bounds"]
    if isinstance(raw, dict):
        extra = set(raw) - {"min", "max"}
        if extra or len(raw) != 2:
            raise where.error("expected a mapping with keys min and max")
        lo, hi = raw["min"], raw["max"]
    elif isinstance(raw, list) and len(raw) == 2:
        lo, hi = raw
    else:
        raise where.error("expected {min: [x, y, z], max: [x, y, z]} or [[x, y, z], [x, y, z]]")
    if "bounds_min" in data or "bounds_max" in data:
        raise where.error("bounds given twice, expected bounds or bounds_min/bounds_max")
    out = YamlMap((k, v) for k, v in data.items() if k != "bounds")
    line = getattr(data, "lines", {}).get("bounds")
    out.lines = {**getattr(data, "lines", {}), "bounds_min": line, "bounds_max": line}
    out["bounds_min"], out["bounds_max"] = lo, hi
    return out


def _check_scenario(sc: Scenario, data: dict, root: Where) -> None:
    lo, hi = np.asarray(sc.bounds_min), np.asarray(sc.bounds_max)
    if not (lo < hi).all():
        raise root.key("bounds_min", data).error(
            f"bounds min {tuple(lo.tolist())} not below max {tuple(hi.tolist())} on every axis, "
            "expected min < max"
        )
    _check_workspace_size(lo, hi, sc.planner.step, data, root)
    for key in ("start", "goal"):
        p = getattr(sc, key)
        if p is not None and not ((lo <= p) & (np.asarray(p) <= hi)).all():
            raise root.key(key, data).error(f"point {p} outside the bounds, expected inside")
    if sc.goal is None and sc.max_nodes is None:
        raise root.key("goal", data).error("goal is null, expected max_nodes for free growth")
    for i, (bmin, bmax) in enumerate(sc.boxes):
        if not (np.asarray(bmin) < np.asarray(bmax)).all():
            raise root.key("boxes", data).index(i, data.get("boxes")).error(
                "expected [[xmin, ymin, zmin], [xmax, ymax, zmax]] with min < max"
            )
    _check_scenario_towers(sc, lo, hi, data, root)


def _check_workspace_size(lo: np.ndarray, hi: np.ndarray, step: float, data: dict, root: Where) -> None:
    """Refuse workspaces whose size makes the planners' work explode (a 227 TiB allocation)."""

    extent = hi - lo
    if float(extent.max()) > MAX_SCENARIO_EXTENT_M:
        raise root.key("bounds_max", data).error(
            f"workspace extent {float(extent.max()):g} m, expected at most {MAX_SCENARIO_EXTENT_M:g} m "
            "per axis (a local scenario)")
    cells = float(np.prod(extent / step))
    if cells > MAX_SCENARIO_CELLS:
        raise root.key("bounds_max", data).error(
            f"workspace spans {cells:.3g} cells of planner.step {step:g} m, expected at most "
            f"{MAX_SCENARIO_CELLS:.0e} (shrink the bounds or raise the step)")


def _check_scenario_towers(sc: Scenario, lo: np.ndarray, hi: np.ndarray, data: dict, root: Where) -> None:
    known = known_tower_types()
    for i, tower in enumerate(sc.towers):
        where = _tower_where(root, data, i)
        _check_type(tower.type, known, where, data["towers"][i])
        if not (lo[0] <= tower.x <= hi[0] and lo[1] <= tower.y <= hi[1]):
            raise where.error(f"tower at ({tower.x:g}, {tower.y:g}) outside the bounds, expected inside")
    xy = np.array([[t.x, t.y] for t in sc.towers]).reshape(-1, 2)
    radii = [_footprint_at(t, _tower_where(root, data, i), data["towers"][i])
             for i, t in enumerate(sc.towers)]
    _check_footprints([f"#{i}" for i in range(len(sc.towers))], xy, radii, data, root)


def _check_type(name: str, known: tuple[str, ...], where: Where, raw: dict, hint: str = "") -> None:
    if name not in known:
        raise where.key("type", raw).error(
            f"unknown tower type {name!r}, expected one of: {', '.join(known)}{hint}"
        )


__all__ = [
    "ConfigError",
    "footprint_radius",
    "is_scenario_file",
    "known_tower_types",
    "load_config",
    "load_scenario",
    "load_site",
    "site_from_mapping",
]


def load_ledger_site(path: str | Path, columns: dict[str, str] | None = None,
                     dem: str | Path | None = None) -> Any:
    """Read a ledger and validate it as a site.

    Parameters
    ----------
    path
        CSV, KML or KMZ ledger.
    columns
        Field -> header overrides (see :func:`gcs_planner.config.ledger.table.read_ledger`).
    dem
        GeoTIFF sampled for rows without a ground altitude.

    Returns
    -------
    Site
        As :func:`gcs_planner.config.model.load_site` returns for a site YAML file.

    Raises
    ------
    ConfigError
        Naming the file, the row and the column, and what was expected.
    """

    _check_tower_count(path)
    ledger = read_ledger(path, columns)
    data = ledger_site_data(ledger, dem)
    try:
        return site_from_mapping(data, path)
    except ConfigError as exc:
        raise error_at_row(exc, ledger) from None

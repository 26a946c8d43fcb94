"""Site and scenario YAML loading: the example configs, the typed parser, bad input."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import pytest

from gcs_planner.config import (
    DEFAULT_CONDUCTOR_CLEARANCE,
    PlannerParams,
    SafetySpec,
    Site,
    known_tower_types,
    load_config,
    load_scenario,
    load_site,
)
from gcs_planner.errors import ConfigError
from gcs_planner.geo import LocalFrame, bearing_deg

CONFIG = Path(__file__).resolve().parent / "data" / "config"
SITES = Path(__file__).resolve().parents[1] / "configs" / "sites"


def _local_xy(site: Site) -> dict[str, tuple[float, float]]:
    frame = LocalFrame(site.home)
    return {t.id: tuple(frame.to_enu(t.lat, t.lon, t.ground_alt)[:2]) for t in site.towers}


# --- the example sites -------------------------------------------------------------


def test_line_220kv_is_a_realistic_line() -> None:
    site = load_site(SITES / "line-220kv.yaml")
    assert len(site.towers) >= 6
    assert {"JG3", "ZM", "ZB"} <= {t.type for t in site.towers}
    assert site.towers[0].type == site.towers[-1].type == "JG3"
    (line,) = site.lines
    assert line.voltage_kv == 220.0 and 8.0 <= line.sag <= 12.0
    xy = _local_xy(site)
    ids = line.towers
    spans = [math.dist(xy[a], xy[b]) for a, b in zip(ids, ids[1:])]
    assert all(300.0 <= s <= 450.0 for s in spans), spans
    bearings = [bearing_deg((*xy[a], 0), (*xy[b], 0)) for a, b in zip(ids, ids[1:])]
    turns = [((b2 - b1 + 180) % 360) - 180 for b1, b2 in zip(bearings, bearings[1:])]
    bends = [i for i, t in enumerate(turns) if abs(t) > 5]
    assert len(bends) == 1 and 20 <= abs(turns[bends[0]]) <= 30
    bend_tower = site.tower(ids[bends[0] + 1])
    assert bend_tower.type == "JG3"
    assert 30.0 <= min(t.height for t in site.towers) <= max(t.height for t in site.towers) <= 45.0
    alts = [t.ground_alt for t in site.towers]
    assert max(alts) - min(alts) >= 20.0 and 80 <= min(alts) and max(alts) <= 130


def _bisector(bearings: list[float]) -> float:
    """Circular mean of the span bearings at a tower (deg)."""
    e = sum(math.sin(math.radians(b)) for b in bearings)
    n = sum(math.cos(math.radians(b)) for b in bearings)
    return math.degrees(math.atan2(e, n)) % 360.0


def test_line_220kv_headings_follow_the_line() -> None:
    site = load_site(SITES / "line-220kv.yaml")
    xy = _local_xy(site)
    ids = site.lines[0].towers
    spans = [bearing_deg((*xy[a], 0), (*xy[b], 0)) for a, b in zip(ids, ids[1:])]
    for k, tid in enumerate(ids):
        expected = _bisector(spans[max(k - 1, 0) : k + 1])
        diff = ((site.tower(tid).heading - expected + 180) % 360) - 180
        assert abs(diff) < 0.5, (tid, site.tower(tid).heading, expected)


def test_single_tower_site_defaults_home_to_the_tower_base() -> None:
    site = load_site(SITES / "single-tower.yaml")
    (tower,) = site.towers
    assert tower.type == "JG3"
    assert (site.home.lat, site.home.lon, site.home.alt) == (tower.lat, tower.lon, tower.ground_alt)
    assert site.planner == PlannerParams() and site.safety == SafetySpec()
    assert Path(site.source).is_absolute()


# --- the typed parser ----------------------------------------------------------------


def test_units_aliases_and_overrides() -> None:
    site = load_site(CONFIG / "units.yaml")
    tower = site.tower("T1")
    assert tower.height == pytest.approx(36.0)
    assert tower.ground_alt == pytest.approx(86.0)
    assert tower.heading == pytest.approx(330.0)  # -30 normalised into [0, 360)
    assert site.uav.cruise_speed == pytest.approx(5.0)
    table = dict(site.safety.conductor_clearance)
    assert table[220.0] == 6.5 and table[1100.0] == 10.0
    assert table[110.0] == dict(DEFAULT_CONDUCTOR_CLEARANCE)[110.0]  # merged, not replaced
    assert site.safety.conductor_clearance_for(220) == pytest.approx(6.5 + 2.0)
    assert site.planner.planner == "layered-goalbias"  # YAML key ``name``
    assert site.planner.setting("alpha") == 50 and site.planner.setting("connect_goal") is True
    assert site.planner.setting("beta") is None  # not written: the preset's value


def test_a_new_planner_field_is_configurable_without_code(tmp_path: Path) -> None:
    @dataclasses.dataclass(frozen=True)
    class Extended(PlannerParams):
        rewire_radius: float = 1.0

    from gcs_planner.config.schema import Where, parse_dataclass

    got = parse_dataclass(Extended, {"rewire_radius": 2.5, "dh": 0.5}, Where("x.yaml", "planner"))
    assert got.rewire_radius == 2.5 and got.dh == 0.5
    with pytest.raises(ConfigError, match=r"planner.rewire_radius: expected a number"):
        parse_dataclass(Extended, {"rewire_radius": "far"}, Where("x.yaml", "planner"))


def test_mesh_tower_resolves_relative_to_the_yaml_file() -> None:
    site = load_site(CONFIG / "mesh_ok.yaml")
    tower = site.tower("T1")
    assert tower.mesh == str((CONFIG / "meshes" / "box_tower.stl").resolve())
    assert [a.name for a in tower.attachments] == ["A", "B", "GW1"]
    assert tower.attachments[2].kind == "ground_wire"


def test_load_config_tells_sites_from_scenarios(tmp_path: Path) -> None:
    path = tmp_path / "sc.yaml"
    path.write_text(
        "scenario: tiny\nbounds: {min: [0, 0, 0], max: [36, 36, 24]}\n"
        "start: [22, 2, 0.2]\ngoal: [20, 18, 14]\n"
        "towers:\n  - {type: JG3, height: 20, x: 12, y: 18}\n"
        "planner: {dh: 0.5}\n"
    )
    sc = load_config(path)
    assert sc.name == "tiny" and sc.bounds_max == (36.0, 36.0, 24.0)
    assert sc.towers[0].x == 12.0 and sc.planner.dh == 0.5
    assert isinstance(load_config(SITES / "single-tower.yaml"), Site)


# --- bad input -------------------------------------------------------------------------

#: file, the key the error names (ConfigError.key; None: the whole file), what the rest says
BAD = [
    ("malformed.yaml", None, r"^malformed YAML at line 4, column 5"),
    ("unknown_type.yaml", "towers[1].type", r"^unknown tower type 'XYZ9', expected one of: GG, JG3, ZB, ZM"),
    ("missing_key.yaml", "towers[1].height", r"^missing required key 'height'"),
    ("wrong_type.yaml", "towers[0].height", r"^expected a number in m, got 'tall'"),
    ("wrong_unit.yaml", "towers[0].height", r"^unit 'ft' not accepted"),
    ("negative_height.yaml", "towers[0].height", r"^got -36, expected a value in \(0, 400\]"),
    ("lat_out_of_range.yaml", "towers[2].lat", r"^got 128\.205, expected a value in \[-90, 90\]"),
    ("lon_out_of_range.yaml", "home.lon", r"^got 212\.9, expected a value in \[-180, 180\]"),
    ("too_close.yaml", "towers[1]", r"^tower 'T2' is 1\.9\d m from tower 'T1', expected at least"),
    ("line_unknown_tower.yaml", "lines[0].towers[2]", r"^unknown tower 'T9', expected one of"),
    ("mesh_missing.yaml", "towers[0].mesh", r"^mesh file .*nowhere\.stl' not found"),
    ("mesh_not_mesh.yaml", "towers[0].mesh", r"^not_a_mesh\.stl is not a readable triangle mesh"),
    ("unknown_key.yaml", "towers[0].hieght", r"^unknown key \(did you mean 'height'\?\)"),
    ("duplicate_id.yaml", "towers[1].id", r"^duplicate tower id 'T1'"),
    ("duplicate_key.yaml", "name", r"^duplicate key \(line 4\)"),
]


@pytest.mark.parametrize(("name", "key", "reason"), BAD, ids=[b[0] for b in BAD])
def test_bad_site_is_one_clear_config_error(name: str, key: str | None, reason: str) -> None:
    path = CONFIG / name
    with pytest.raises(ConfigError) as info:
        load_site(path)
    assert (info.value.file, info.value.key) == (str(path), key)
    assert re.search(reason, info.value.detail), info.value.detail
    message = str(info.value)
    assert message.startswith(str(path) + ": ")
    assert "\n" not in message


def test_unknown_type_lists_the_library() -> None:
    with pytest.raises(ConfigError) as info:
        load_site(CONFIG / "unknown_type.yaml")
    for name in known_tower_types():
        assert name in str(info.value)


@pytest.mark.parametrize(
    ("text", "key", "reason"),
    [
        ("start: [50, 2, 0.2]\ngoal: [20, 18, 14]\n", "start", r"^point .* outside the bounds"),
        ("start: [2, 2, 0.2]\ngoal: null\n", "goal", r"^goal is null, expected max_nodes"),
        ("start: [2, 2]\ngoal: [20, 18, 14]\n", "start", r"^expected 3 items"),
        ("start: [2, 2, 1]\ngoal: [20, 18, 14]\nmax_nodes: yes\n", "max_nodes", r"^expected an integer"),
        ("start: [1, 1, 1]\ngoal: [2, 2, 2]\ntowers:\n  - {type: QQ, height: 30, x: 10, y: 10}\n",
         "towers[0].type", r"^unknown tower type 'QQ', expected one of: GG, JG3"),
        ("start: [1, 1, 1]\ngoal: [2, 2, 2]\nboxes:\n  - [[5, 5, 5], [4, 6, 6]]\n", "boxes[0]", r"^expected"),
    ],
)
def test_bad_scenario(tmp_path: Path, text: str, key: str, reason: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("bounds: [[0, 0, 0], [36, 36, 24]]\n" + text)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert info.value.key == key and re.search(reason, info.value.detail), str(info.value)


def test_missing_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"nope\.yaml: file not found"):
        load_site(tmp_path / "nope.yaml")


def test_every_rule_names_a_real_field() -> None:
    import gcs_planner.config.model as config
    from gcs_planner.config import rules as config_rules
    from gcs_planner.geo import GeoPoint

    classes = {c.__name__: c for c in vars(config).values()
               if isinstance(c, type) and dataclasses.is_dataclass(c)}
    classes["GeoPoint"] = GeoPoint
    from gcs_planner.batch.spec import BatchJob  # batch files share the range table

    classes["BatchJob"] = BatchJob
    from gcs_planner.config.fleet import FleetRules, VehicleSpec  # fleet.yaml too

    classes["FleetRules"], classes["VehicleSpec"] = FleetRules, VehicleSpec
    from gcs_planner.planning.presets import ALGORITHMS  # each algorithm's own settings

    classes.update({a.settings.__name__: a.settings for a in ALGORITHMS.values()})
    tables = [config_rules.UNITS, config_rules.RANGES, config_rules.CHOICES, dict.fromkeys(config_rules.HEADINGS)]
    for table in tables:
        for rule in table:
            cls_name, field = rule.split("[")[0].split(".")  # "X.f[0]": the first item of a pair
            assert field in {f.name for f in dataclasses.fields(classes[cls_name])}, rule
    for dims in config_rules.UNITS.values():
        assert dims in config_rules.UNIT_FACTORS


def test_inspection_targets_are_checked_against_target_kinds(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    body = (SITES / "single-tower.yaml").read_text()
    path.write_text(body + "inspection:\n  targets: [insulator, base]\n")
    assert load_site(path).inspection.targets == ("insulator", "base")
    path.write_text(body + "inspection:\n  targets: [insulator, nest]\n")
    with pytest.raises(ConfigError) as info:
        load_site(path)
    assert info.value.key == "inspection.targets[1]" and info.value.detail.startswith("got 'nest', expected one of: whole")


def test_height_outside_the_types_range() -> None:
    from gcs_planner.towers import get_tower_type

    lo, hi = get_tower_type("JG3").height_range
    assert not lo <= 60 <= hi  # the fixture's height
    with pytest.raises(ConfigError) as info:
        load_site(CONFIG / "height_out_of_range.yaml")
    assert info.value.key == "towers[0].height" and "JG3" in info.value.detail
    assert f"{lo:g}" in str(info.value) and f"{hi:g}" in str(info.value)


def test_footprints_come_from_the_tower_library() -> None:
    from gcs_planner.config import footprint_radius
    from gcs_planner.towers import build_tower

    site = load_site(SITES / "line-220kv.yaml")
    for t in site.towers:
        assert footprint_radius(t) == build_tower(t.type, t.height).footprint_radius
    with pytest.raises(ConfigError) as info:
        load_site(CONFIG / "too_close.yaml")
    need = sum(build_tower(t, h).footprint_radius for t, h in (("JG3", 36.0), ("ZM", 39.0)))
    assert f"expected at least {need:.2f} m" in str(info.value)


@pytest.mark.parametrize(
    "path",
    sorted((SITES.parent).glob("sites/*.yaml")) + sorted((SITES.parent).glob("scenarios/*.yaml")),
    ids=lambda p: f"{p.parent.name}/{p.name}",
)
def test_every_shipped_config_loads(path: Path) -> None:
    config = load_config(path)
    assert config.source == str(path.resolve())
    assert isinstance(config, Site) == (path.parent.name == "sites")


def test_scenario_towers_may_not_overlap(tmp_path: Path) -> None:
    path = tmp_path / "sc.yaml"
    path.write_text(
        "bounds: [[0, 0, 0], [36, 36, 24]]\nstart: [1, 1, 1]\ngoal: [30, 30, 10]\n"
        "towers:\n  - {type: ZM, height: 30, x: 10, y: 10}\n  - {type: ZM, height: 30, x: 12, y: 10}\n"
    )
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert info.value.key == "towers[1]" and info.value.detail.startswith("tower '#1' is 2.00 m from tower '#0'")


ODD_VALUES = [None, "x", -1, 0, 1e9, [], {}, True, "5 m", [1, 2, 3], ".nan"]


def _odd_files() -> list[tuple[str, object]]:
    """(key path, odd value) for every key of the example line and every odd value."""
    import yaml

    base = yaml.safe_load((SITES / "line-220kv.yaml").read_text())
    paths = [("towers", 1, k) for k in base["towers"][1]] + [("lines", 0, k) for k in base["lines"][0]]
    for section in ("uav", "safety", "planner", "inspection", "home"):
        paths += [(section, k) for k in base[section]]
    return [(p, v) for p in paths for v in ODD_VALUES]


def test_odd_values_anywhere_give_config_errors_only(tmp_path: Path) -> None:
    """Whatever a key holds, loading either succeeds or raises ConfigError (no traceback)."""
    import copy

    import yaml

    base = yaml.safe_load((SITES / "line-220kv.yaml").read_text())
    failures = []
    for key_path, value in _odd_files():
        doc = copy.deepcopy(base)
        node = doc
        for part in key_path[:-1]:
            node = node[part]
        node[key_path[-1]] = value
        path = tmp_path / "odd.yaml"
        path.write_text(yaml.safe_dump(doc))
        try:
            load_site(path)
        except ConfigError as exc:
            assert "\n" not in str(exc)
        except Exception as exc:  # noqa: BLE001 - the point of the test
            failures.append(f"{key_path}={value!r}: {type(exc).__name__}: {exc}")
    assert not failures, "\n".join(failures[:10])

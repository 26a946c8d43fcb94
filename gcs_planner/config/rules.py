"""The value rules of the YAML formats: units, ranges, choices and key aliases.

Kept as data, apart from the parser (:mod:`gcs_planner.config.schema`), so adding a
rule for a new field is one line. Keys are ``"ClassName.field"``. A field with no
entry is parsed by its type hint alone (plain numbers, no range).
"""

from __future__ import annotations

from dataclasses import dataclass

from gcs_planner.autopilot import PLANNED_NAMES


@dataclass(frozen=True)
class Range:
    """Allowed interval of a number; ``None`` leaves that side open."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False  #: True: the value must be strictly greater than ``lo``
    hi_open: bool = False  #: True: the value must be strictly less than ``hi``

    def contains(self, x: float) -> bool:
        """True if ``x`` lies in the interval."""
        if self.lo is not None and (x <= self.lo if self.lo_open else x < self.lo):
            return False
        if self.hi is not None and (x >= self.hi if self.hi_open else x > self.hi):
            return False
        return True

    def describe(self) -> str:
        """The rule in words, for error messages ("> 0", "in [-90, 90]")."""
        if self.lo is not None and self.hi is not None:
            left = "(" if self.lo_open else "["
            right = ")" if self.hi_open else "]"
            return f"in {left}{self.lo:g}, {self.hi:g}{right}"
        if self.lo is not None:
            return f"{'>' if self.lo_open else '>='} {self.lo:g}"
        return f"{'<' if self.hi_open else '<='} {self.hi:g}"


POSITIVE = Range(lo=0.0, lo_open=True)
NON_NEGATIVE = Range(lo=0.0)
FRACTION = Range(lo=0.0, hi=1.0)

#: Unit factors to the internal unit of each dimension. A number without a unit is
#: already in the internal unit (metres, degrees, m/s, seconds, newtons, N/m).
UNIT_FACTORS: dict[str, dict[str, float]] = {
    "m": {"m": 1.0, "km": 1000.0, "cm": 0.01, "mm": 0.001},
    "deg": {"deg": 1.0, "°": 1.0, "rad": 57.29577951308232},
    "m/s": {"m/s": 1.0, "km/h": 1.0 / 3.6},
    "s": {"s": 1.0, "ms": 0.001, "min": 60.0},
    "N": {"N": 1.0, "kN": 1000.0},
    "N/m": {"N/m": 1.0},
    "kV": {"kV": 1.0},
}

#: Field -> dimension. Such a field also accepts a string "<number> <unit>".
UNITS: dict[str, str] = {
    "GeoPoint.lat": "deg",
    "GeoPoint.lon": "deg",
    "GeoPoint.alt": "m",
    "TowerSpec.height": "m",
    "TowerSpec.lat": "deg",
    "TowerSpec.lon": "deg",
    "TowerSpec.ground_alt": "m",
    "TowerSpec.heading": "deg",
    "AttachmentSpec.position": "m",
    "LineSpec.voltage_kv": "kV",
    "LineSpec.sag": "m",
    "LineSpec.tension": "N",
    "LineSpec.conductor_weight": "N/m",
    "LineSpec.conductor_diameter": "m",
    "LineSpec.ground_wire_sag": "m",
    "UavSpec.size": "m",
    "UavSpec.cruise_speed": "m/s",
    "UavSpec.max_speed": "m/s",
    "UavSpec.max_heading_angle": "deg",
    "UavSpec.gimbal_pitch_min": "deg",
    "UavSpec.gimbal_pitch_max": "deg",
    "BatterySpec.cruise_speed_ms": "m/s",
    "WindSpec.speed": "m/s",
    "WindSpec.direction": "deg",
    "SafetySpec.tower_clearance": "m",
    "SafetySpec.positioning_uncertainty": "m",
    "SafetySpec.ground_clearance": "m",
    "SafetySpec.max_altitude_agl": "m",
    "SafetySpec.geofence_margin": "m",
    "PlannerParams.max_heading_angle": "deg",
    "PlannerParams.step": "m",
    "PlannerParams.dh": "m",
    "PlannerParams.goal_tolerance": "m",
    "PlannerParams.time_budget": "s",
    "InspectionParams.standoff": "m",
    "InspectionParams.hold_time": "s",
    "InspectionParams.transit_clearance": "m",
    "CameraSpec.exposure_s": "s",
    "ScenarioTower.height": "m",
    "ScenarioTower.x": "m",
    "ScenarioTower.y": "m",
    "ScenarioTower.heading": "deg",
    "Scenario.bounds_min": "m",
    "Scenario.bounds_max": "m",
    "Scenario.start": "m",
    "Scenario.goal": "m",
    "Scenario.boxes": "m",
    "Scenario.tower_clearance": "m",
    "FleetRules.separation_m": "m",
    "FleetRules.vertical_m": "m",
    "FleetRules.start_error_s": "s",
    "FleetRules.ground_s": "s",
    "FleetRules.turnaround_s": "s",
    "FleetRules.relocate_speed": "m/s",
    "FleetRules.lookahead_s": "s",
    "FleetRules.hold_buffer_m": "m",
}

#: m; the largest standoff a site or batch job may ask for
MAX_STANDOFF_M = 200.0
#: m per axis of a local scenario (the article's workspaces are tens of metres)
MAX_SCENARIO_EXTENT_M = 5_000.0
#: cells of bounds volume / step^3 a scenario may span (planner structures scale with it)
MAX_SCENARIO_CELLS = 1e12

#: W; the lowest hover or cruise power a site or a mission folder may give
MIN_POWER_W = 10.0

#: m; the tallest transmission towers stand ~380 m (Zhoushan crossing)
MAX_TOWER_HEIGHT_M = 400.0
#: m; scenario coordinates (bounds, start, goal, boxes, towers) and their extent
MAX_SCENARIO_COORD_M = 1.0e6
#: s; the longest planning budget of one leg or scenario (1e308 ran for ever)
MAX_TIME_BUDGET_S = 600.0
#: the largest random seed (numpy's 64-bit seeds; -1 was accepted by path --seed)
MAX_SEED = 2**63 - 1
#: the largest count setting of a planner (batch sizes, candidates, tries: allocations)
MAX_COUNT = 100_000

#: Every number a site, scenario or batch file gives, with the physical range it must
#: lie in. Every number here reaches a solver (FCL, the catenary, the planners) or an
#: allocation: 1e308 m of tower clearance made FCL segfault, cruise_speed 1e-300 gave a
#: 3e302 s flight. Both ends are finite for every field (tests/test_hostile_input.py
#: checks that every numeric field of the config dataclasses has an entry or is a
#: heading). A new key gets its range here, one line, and docs/site-format.md's
#: "Bounds" table (``python -m gcs_planner.config.rules`` prints it; a test compares).
RANGES: dict[str, Range] = {
    "GeoPoint.lat": Range(-90.0, 90.0),
    "GeoPoint.lon": Range(-180.0, 180.0),
    "GeoPoint.alt": Range(-500.0, 9000.0),
    "TowerSpec.height": Range(0.0, MAX_TOWER_HEIGHT_M, lo_open=True),
    "TowerSpec.lat": Range(-90.0, 90.0),
    "TowerSpec.lon": Range(-180.0, 180.0),
    "TowerSpec.ground_alt": Range(-500.0, 9000.0),
    "AttachmentSpec.position": Range(-500.0, 500.0),
    "LineSpec.voltage_kv": Range(0.0, 1500.0, lo_open=True),  # 1100 kV UHV lines exist
    "LineSpec.sag": Range(0.0, 200.0, lo_open=True),
    "LineSpec.tension": Range(0.0, 1.0e6, lo_open=True),  # N; a quad bundle ~200 kN
    "LineSpec.conductor_weight": Range(0.0, 500.0, lo_open=True),  # N/m; iced bundles ~100
    "LineSpec.conductor_diameter": Range(0.0, 0.5, lo_open=True),
    "LineSpec.ground_wire_sag": Range(0.0, 200.0, lo_open=True),
    "UavSpec.size": Range(0.0, 20.0, lo_open=True),
    "UavSpec.cruise_speed": Range(0.1, 50.0),
    "UavSpec.max_speed": Range(0.1, 100.0),
    "UavSpec.max_heading_angle": Range(0.0, 360.0, lo_open=True),
    "UavSpec.gimbal_pitch_min": Range(-90.0, 90.0),
    "UavSpec.gimbal_pitch_max": Range(-90.0, 90.0),
    "BatterySpec.energy_wh": Range(0.0, 100_000.0, lo_open=True),
    "BatterySpec.reserve": Range(0.0, 1.0, hi_open=True),
    # no multirotor that carries a camera hovers on less than 10 W (a 249 g DJI Mini: ~28 W);
    # 1 W would make the pre-arm energy check pass anything (issue 29)
    "BatterySpec.hover_power_w": Range(MIN_POWER_W, 100_000.0),
    "BatterySpec.cruise_power_w": Range(MIN_POWER_W, 100_000.0),
    "BatterySpec.climb_wh_per_m": Range(0.0, 100.0),
    "BatterySpec.cruise_speed_ms": Range(0.0, 50.0, lo_open=True),
    "BatterySpec.descent_power_w": Range(MIN_POWER_W, 100_000.0),
    "BatterySpec.landing_power_w": Range(MIN_POWER_W, 100_000.0),
    # speeds (m/s) and watts share the rule: each pair is checked further on load
    "BatterySpec.power_curve": Range(0.0, 100_000.0),
    "UavSpec.vehicle_params": Range(-1e7, 1e7),
    "WindSpec.speed": Range(0.0, 50.0),
    "SafetySpec.tower_clearance": Range(0.0, 100.0),
    "SafetySpec.conductor_clearance[0]": Range(0.0, 1500.0, lo_open=True),  # kV
    "SafetySpec.conductor_clearance[1]": Range(0.0, 100.0, lo_open=True),  # m
    "SafetySpec.positioning_uncertainty": Range(0.0, 50.0),
    "SafetySpec.ground_clearance": Range(0.0, 100.0),
    "SafetySpec.max_altitude_agl": Range(0.0, 1000.0, lo_open=True),
    "SafetySpec.geofence_margin": Range(0.0, 1000.0),
    "PlannerParams.max_heading_angle": Range(0.0, 360.0, lo_open=True),
    "PlannerParams.step": Range(0.01, 100.0),
    "PlannerParams.dh": Range(0.01, 100.0),
    "LayeredSettings.alpha": Range(0.0, MAX_COUNT, lo_open=True),
    "BiLayeredSettings.alpha": Range(0.0, MAX_COUNT, lo_open=True),
    "LayeredSettings.beta": Range(0.0, MAX_COUNT, lo_open=True),
    "BiLayeredSettings.beta": Range(0.0, MAX_COUNT, lo_open=True),
    "LayeredSettings.r": Range(0.0, 1000.0, lo_open=True),
    "BiLayeredSettings.r": Range(0.0, 1000.0, lo_open=True),
    "PlannerParams.goal_tolerance": Range(0.0, 100.0, lo_open=True),
    "RRTSettings.goal_bias": FRACTION,
    "LayeredSettings.goal_bias": FRACTION,
    "PlannerParams.max_iterations": Range(0.0, 1e8, lo_open=True),
    "PlannerParams.time_budget": Range(0.0, MAX_TIME_BUDGET_S, lo_open=True),
    "PlannerParams.seed": Range(0.0, MAX_SEED),
    "BiLayeredSettings.batch": Range(0.0, MAX_COUNT, lo_open=True),
    "BiLayeredSettings.uniform_share": FRACTION,
    "BiLayeredSettings.extend_candidates": Range(0.0, MAX_COUNT, lo_open=True),
    "BiLayeredSettings.reach_steps": Range(0.0, MAX_COUNT, lo_open=True),
    "BiLayeredSettings.candidates": Range(0.0, MAX_COUNT, lo_open=True),
    "BiLayeredSettings.tries": Range(0.0, MAX_COUNT, lo_open=True),
    "BiLayeredSettings.bridge_reach": Range(0.0, 1.0, lo_open=True, hi_open=True),
    "BiLayeredSettings.connect_cap": Range(0.0, MAX_COUNT, lo_open=True),
    "BiLayeredSettings.max_reversals": Range(-1.0, MAX_COUNT),
    # beyond ~200 m no inspection camera resolves a pin, and the placement search grows
    # with the standoff: 1e6 passed validate and planned for >600 s
    "InspectionParams.standoff": Range(0.0, MAX_STANDOFF_M, lo_open=True),
    "InspectionParams.hold_time": Range(0.0, 600.0),
    "InspectionParams.transit_clearance": Range(0.0, 200.0),
    "BatchJob.speedup": Range(0.0, 1000.0, lo_open=True),
    # a camera: sensors from 1 mm to medium format, lenses to 2 m, up to 1 Gpx a side,
    # shutters to 1 s (anything slower is no flying inspection photo)
    "CameraSpec.sensor_width_mm": Range(0.0, 100.0, lo_open=True),
    "CameraSpec.sensor_height_mm": Range(0.0, 100.0, lo_open=True),
    "CameraSpec.focal_length_mm": Range(0.0, 2000.0, lo_open=True),
    "CameraSpec.image_width_px": Range(1.0, 100_000.0),
    "CameraSpec.image_height_px": Range(1.0, 100_000.0),
    "CameraSpec.exposure_s": Range(0.0, 1.0, lo_open=True),
    "QualitySpec.max_gsd_mm": Range(0.0, 1000.0, lo_open=True),
    "QualitySpec.max_blur_px": Range(0.0, 1000.0, lo_open=True),
    # a margin of half the frame or more leaves no frame to put the target in
    "QualitySpec.frame_margin": Range(0.0, 0.5, hi_open=True),
    "BatchJob.seed": Range(0.0, MAX_SEED),
    "ScenarioTower.height": Range(0.0, MAX_TOWER_HEIGHT_M, lo_open=True),
    "ScenarioTower.x": Range(-MAX_SCENARIO_COORD_M, MAX_SCENARIO_COORD_M),
    "ScenarioTower.y": Range(-MAX_SCENARIO_COORD_M, MAX_SCENARIO_COORD_M),
    "Scenario.bounds_min": Range(-MAX_SCENARIO_COORD_M, MAX_SCENARIO_COORD_M),
    "Scenario.bounds_max": Range(-MAX_SCENARIO_COORD_M, MAX_SCENARIO_COORD_M),
    "Scenario.start": Range(-MAX_SCENARIO_COORD_M, MAX_SCENARIO_COORD_M),
    "Scenario.goal": Range(-MAX_SCENARIO_COORD_M, MAX_SCENARIO_COORD_M),
    "Scenario.boxes": Range(-MAX_SCENARIO_COORD_M, MAX_SCENARIO_COORD_M),
    "Scenario.max_nodes": Range(0.0, 1e7, lo_open=True),
    "Scenario.tower_clearance": Range(0.0, 100.0),
    # fleet.yaml (gcs_planner.config.fleet, docs/fleet.md): 5 km apart would keep a whole
    # line's crew to one vehicle at a time; a model error of 50 % is no model
    "FleetRules.separation_m": Range(1.0, 5000.0),
    "FleetRules.vertical_m": Range(1.0, 1000.0),
    "FleetRules.time_error": Range(0.0, 0.5),
    "FleetRules.start_error_s": Range(0.0, 3600.0),
    "FleetRules.ground_s": Range(0.0, 3600.0),
    "FleetRules.turnaround_s": Range(0.0, 86_400.0),
    "FleetRules.relocate_speed": Range(0.0, 50.0),
    "FleetRules.lookahead_s": Range(1.0, 600.0),
    "FleetRules.hold_buffer_m": Range(0.0, 1000.0),
}

#: longest text of any string field (file paths: Linux's PATH_MAX)
MAX_TEXT_CHARS = 4096
#: ids and names shown in tables, progress lines and file names: short
MAX_ID_CHARS = 64
MAX_CHARS: dict[str, int] = {
    "TowerSpec.id": MAX_ID_CHARS, "LineSpec.id": MAX_ID_CHARS, "AttachmentSpec.name": MAX_ID_CHARS,
    "TowerSpec.type": MAX_ID_CHARS, "Site.name": 200, "Scenario.name": 200,
    "VehicleSpec.name": MAX_ID_CHARS,
}

#: Fields normalised into [0, 360) instead of range-checked (headings).
HEADINGS: frozenset[str] = frozenset({"TowerSpec.heading", "ScenarioTower.heading", "WindSpec.direction"})

CHOICES: dict[str, tuple[str, ...]] = {
    "BatchJob.autopilot": PLANNED_NAMES,
    "InspectionParams.capture": ("stop", "move", "auto"),
    "AttachmentSpec.kind": ("conductor", "ground_wire"),
    "AttachmentSpec.side": ("back", "ahead", "both"),
    # the kinds of gcs_planner.towers.model.Target
    "InspectionParams.targets": (
        "whole", "head", "body", "plate", "base", "insulator",
        "hanger_tower", "hanger_conductor", "ground_wire",
    ),
    "QualitySpec.max_gsd_mm": (
        "default", "whole", "head", "body", "plate", "base", "insulator",
        "hanger_tower", "hanger_conductor", "ground_wire",
    ),
}

#: Accepted alternative YAML key -> field name, per class. Documented in site-format.md.
ALIASES: dict[str, dict[str, str]] = {
    "LineSpec": {"voltage": "voltage_kv"},
    "Scenario": {"scenario": "name"},
    "PlannerParams": {"name": "planner"},
}


def bounds_table() -> str:
    """The "Bounds" table of docs/site-format.md: every range of :data:`RANGES`, as Markdown."""
    rows = ["| key | unit | allowed |", "| --- | --- | --- |"]
    for rule, allowed in RANGES.items():
        base = rule.split("[")[0]
        unit = UNITS.get(base, "")
        if rule == "SafetySpec.conductor_clearance[0]":
            unit = "kV"
        rows.append(f"| `{rule}` | {unit} | {allowed.describe()} |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":  # python -m gcs_planner.config.rules: the table for the docs
    print(bounds_table(), end="")

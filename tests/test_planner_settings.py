"""Every ``planner:`` setting a file can hold reaches the planner, or is refused by name."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.app.scenario import budget_from_scenario, problem_from_scenario
from gcs_planner.config import PlannerParams, load_scenario
from gcs_planner.errors import ConfigError, PlanFailure, PlanningError
from gcs_planner.planning import layers
from gcs_planner.planning.base import Budget, PlanResult, PlanStats, PlanStatus
from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.planning.common import GENERAL
from gcs_planner.planning.common import SettingError
from gcs_planner.planning.layered import LayeredSettings
from gcs_planner.planning.presets import ALGORITHMS, PlannerNameError, planner_for, setting_names
from gcs_planner.routing.legs import ATTEMPTS, LegSpace, plan_leg

SCENARIO = """\
scenario: settings
bounds: {{min: [0, 0, 0], max: [6, 6, 3]}}
start: [0.5, 0.5, 0.5]
goal: [5.5, 0.5, 2.0]
boxes:
  - [[2.8, 0, 0], [3.2, 4.5, 3]]
uav: {{size: [0.4, 0.4, 0.2]}}
planner: {{{planner}}}
"""
WALL = BoxWorld([((2.8, 0.0, 0.0), (3.2, 4.5, 3.0))])

#: for every algorithm setting, a value no preset uses
SETTINGS = {
    "alpha": 41, "beta": 97, "r": 2.5, "goal_bias": 0.07, "connect_goal": True,
    "count_heading_failures": False, "batch": 7, "uniform_share": 0.21, "extend_candidates": 5,
    "reach_steps": 9, "candidates": 11, "tries": 3, "bridges": False, "bridge_reach": 0.4,
    "connect_cap": 13, "max_reversals": 3,
}


def _load(tmp_path: Path, section: str):
    path = tmp_path / "s.yaml"
    path.write_text(SCENARIO.format(planner=section))
    return load_scenario(path)


def _yaml(value) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def test_every_field_is_a_general_setting_and_each_algorithm_owns_its_settings() -> None:
    fields = {f.name for f in dataclasses.fields(PlannerParams)}
    assert fields == set(GENERAL) | {"settings"}
    assert set(setting_names()) == set(SETTINGS)
    for algorithm in ALGORITHMS.values():
        assert dataclasses.fields(algorithm.settings)  # a frozen dataclass of its own
        with pytest.raises(dataclasses.FrozenInstanceError):
            algorithm.settings().__setattr__(dataclasses.fields(algorithm.settings)[0].name, None)


def test_the_one_name_check_raises_one_error_kind_per_cause() -> None:
    with pytest.raises(PlannerNameError):
        planner_for("nope")
    with pytest.raises(SettingError) as caught:
        planner_for("rrt", PlannerParams(settings=(("alpha", 40),)))
    assert caught.value.key == "alpha"


@pytest.mark.parametrize("key", sorted(SETTINGS))
def test_algorithm_setting_from_yaml_reaches_the_planner(tmp_path: Path, key: str) -> None:
    owners = [a for a in ALGORITHMS.values() if key in {f.name for f in dataclasses.fields(a.settings)}]
    assert owners
    for algorithm in owners:
        sc = _load(tmp_path, f"name: {algorithm.name}, {key}: {_yaml(SETTINGS[key])}")
        default = getattr(algorithm.settings(), key)
        assert default != SETTINGS[key]  # else the test could not fail
        result = planner_for(algorithm.name).solve(problem_from_scenario(sc, WALL), Budget(iterations=300), 0)
        assert getattr(result.settings, key) == SETTINGS[key], algorithm.name
        if key == "batch":  # and the planner acted on it: rounds of 7 samples
            assert result.stats.iterations % 7 == 0


def test_a_setting_of_another_algorithm_is_refused_by_name(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        _load(tmp_path, "name: rrt, alpha: 40")
    assert (Path(info.value.file).name, info.value.key) == ("s.yaml", "planner.alpha")
    assert info.value.detail.startswith("not a setting of rrt (planner 'rrt'); its settings: connect_goal, goal_bias")
    with pytest.raises(ConfigError) as info:
        _load(tmp_path, "goal_bias: 0.1")  # the default preset is bilayered
    assert info.value.key == "planner.goal_bias" and info.value.detail.startswith("not a setting of bilayered")


def test_unknown_and_retired_names_are_refused_naming_the_presets(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        _load(tmp_path, "name: nope")
    assert info.value.key == "planner.name"
    assert info.value.detail.startswith("unknown planner 'nope'; expected one of: rrt, ")
    with pytest.raises(ConfigError) as info:
        _load(tmp_path, "planner: layered-bridge-step6")
    assert info.value.key == "planner.planner" and "'layered-bridge-step6' was removed" in info.value.detail
    with pytest.raises(ConfigError) as info:
        _load(tmp_path, "batch: 0")
    assert info.value.key == "planner.batch" and info.value.detail.startswith("got 0, expected a value in (0, 100000]")


def test_general_settings_from_yaml_reach_the_planner(tmp_path: Path, monkeypatch) -> None:
    sc = _load(tmp_path, "name: layered-goalbias, max_heading_angle: 80, step: 0.5, dh: 0.4, "
                         "goal_tolerance: 0.45, max_iterations: 1234, time_budget: 7.5, seed: 9")
    problem = problem_from_scenario(sc, WALL)
    assert problem.goal_tolerance == 0.45
    assert budget_from_scenario(sc) == Budget(time_s=7.5, iterations=1234, max_nodes=None)
    seen = []
    real = layers.LayerState.start.__func__
    monkeypatch.setattr(layers.LayerState, "start", classmethod(
        lambda cls, s, dh, *a: seen.append(dh) or real(cls, s, dh, *a)))
    for name in ("layered-goalbias", "bilayered"):
        result = planner_for(name).solve(problem, Budget(iterations=20_000), 1)
        assert result.success and result.planner == name
        child = np.flatnonzero(result.tree_parents >= 0)
        edges = np.linalg.norm(result.tree_nodes[child] - result.tree_nodes[result.tree_parents[child]], axis=1)
        assert np.allclose(edges, 0.5)  # every tree edge is one step of 0.5 m
    assert seen and set(seen) == {0.4}
    ours = planner_for("bilayered")
    ours.prepare(problem, np.random.default_rng(0))
    assert math.isclose(ours.extender.max_turn, math.radians(40.0))  # phi / 2 of phi = 80


def test_max_heading_angle_bounds_every_turn(tmp_path: Path) -> None:
    from gcs_planner.planning.heading import flown_turn_angles

    sc = _load(tmp_path, "max_heading_angle: 40")
    problem = problem_from_scenario(sc, WALL)
    result = planner_for(sc.planner.planner).solve(problem, Budget(iterations=40_000), 2)
    assert result.success
    assert np.degrees(flown_turn_angles(result.path, problem.params.step)).max() <= 20.0 + 1e-6


def test_seed_from_yaml_is_the_cli_default(tmp_path: Path) -> None:
    import json

    from click.testing import CliRunner

    from gcs_planner.cli.path import path as path_cmd

    (tmp_path / "s.yaml").write_text(SCENARIO.format(planner="seed: 9"))
    out = CliRunner().invoke(path_cmd, [str(tmp_path / "s.yaml"), "--json"])
    assert out.exit_code == 0, out.output
    assert json.loads(out.output.splitlines()[-1])["seed"] == 9


class _Spy:
    """A planner that records the problems it is given and finds nothing (fast)."""

    name = "spy"
    settings = LayeredSettings()  #: it has connect_goal, as the single-tree algorithms

    def __init__(self) -> None:
        self.problems: list = []

    def solve(self, problem, budget, rng):  # noqa: ANN001, ANN201
        self.problems.append(problem)
        empty = np.zeros((0, 3))
        return PlanResult(PlanStatus.TIMEOUT, empty, empty, np.zeros(0, int), PlanStats(), "spy")


@pytest.mark.parametrize("params, step, connect", [
    (PlannerParams(planner="layered-goalbias", step=2.0), 2.0, True),  # unset: turned on for legs
    (PlannerParams(planner="layered-goalbias", settings=(("connect_goal", False),)), 0.3, False),  # the file's word
])
def test_site_step_is_the_legs_finest_step_and_connect_goal_is_kept(params, step, connect) -> None:
    wall = BoxWorld([(np.array([9.0, -20.0, 0.0]), np.array([11.0, 20.0, 20.0]))])
    spy = _Spy()
    space = LegSpace(wall, 0.3, np.array([-500.0, -500, 0]), np.array([500.0, 500, 200]), 2.0, spy, params)
    with pytest.raises(PlanningError) as exc:
        plan_leg(np.array([0, 0, 5.0]), np.array([20, 0, 5.0]), 0, space, "L")
    assert exc.value.reason is PlanFailure.NO_PATH
    assert len(spy.problems) == ATTEMPTS  # every attempt, none skipped
    for problem in spy.problems:
        assert problem.params.step >= step and problem.params.dh == problem.params.step
        assert problem.params.setting("connect_goal") is connect


def test_cli_planner_without_the_files_settings_is_a_usage_error(tmp_path: Path, capsys) -> None:
    from gcs_planner.cli import main

    site = Path(__file__).resolve().parents[1] / "configs" / "sites" / "single-tower.yaml"
    text = site.read_text() + "\nplanner: {name: layered, alpha: 45}\n"
    (tmp_path / "s.yaml").write_text(text)
    with pytest.raises(SystemExit) as exit_info:
        main(["plan", str(tmp_path / "s.yaml"), "-o", str(tmp_path / "o"), "--planner", "rrt"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "--planner: planner.alpha: not a setting of rrt" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()

"""Scenario -> checker and :class:`PlanningProblem`: what the CLI and benchmarks share."""

from __future__ import annotations

import numpy as np

from gcs_planner.config import Scenario
from gcs_planner.errors import PlanningError
from gcs_planner.planning.base import Budget, PlanningProblem
from gcs_planner.planning.boxworld import BoxWorld
from gcs_planner.types import CollisionChecker


def scenario_checker(scenario: Scenario) -> CollisionChecker:
    """The FCL scene of ``scenario`` (gcs_planner.scene_build.scene_from_scenario).

    Before the scene module exists, a box-only scenario falls back to the exact
    :class:`BoxWorld` (boxes grown by ``tower_clearance``); towers then need the scene.
    """
    try:
        from gcs_planner.scene_build import scene_from_scenario
    except ImportError:
        try:
            from gcs_planner.scene import scene_from_scenario  # type: ignore[attr-defined,no-redef]
        except ImportError:
            scene_from_scenario = None
    if scene_from_scenario is not None:
        return scene_from_scenario(scenario)
    if scenario.towers:
        raise PlanningError(f"{scenario.source}: towers need gcs_planner.scene, which is not installed")
    grow = scenario.tower_clearance
    return BoxWorld([(np.subtract(lo, grow), np.add(hi, grow)) for lo, hi in scenario.boxes])


def problem_from_scenario(scenario: Scenario, checker: CollisionChecker | None = None) -> PlanningProblem:
    """The planning problem a scenario file describes (its planner parameters included)."""
    return PlanningProblem(
        start=np.asarray(scenario.start, float),
        goal=None if scenario.goal is None else np.asarray(scenario.goal, float),
        bounds_min=np.asarray(scenario.bounds_min, float),
        bounds_max=np.asarray(scenario.bounds_max, float),
        checker=checker if checker is not None else scenario_checker(scenario),
        uav_radius=scenario.uav.radius,
        goal_tolerance=scenario.planner.goal_tolerance,
        params=scenario.planner,
    )


def budget_from_scenario(scenario: Scenario, time_s: float | None = None) -> Budget:
    """Time and iteration limits from the scenario's planner block; node limit if free growth."""
    p = scenario.planner
    return Budget(
        time_s=p.time_budget if time_s is None else time_s,
        iterations=p.max_iterations,
        max_nodes=scenario.max_nodes,
    )

"""Scenario -> checker and :class:`PlanningProblem`: what the CLI and benchmarks share."""

from __future__ import annotations

import numpy as np

from gcs_planner.config import Scenario
from gcs_planner.planning.base import Budget, PlanningProblem
from gcs_planner.scene import scene_from_scenario
from gcs_planner.types import CollisionChecker


def scenario_checker(scenario: Scenario) -> CollisionChecker:
    """The FCL scene of ``scenario`` (:func:`gcs_planner.scene.scene_from_scenario`)."""
    return scene_from_scenario(scenario)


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

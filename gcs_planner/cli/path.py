"""``gcs-planner path``: plan one scenario with one planner and print one JSON object."""

from __future__ import annotations

import json
import math
from typing import Any

import click
import numpy as np

from gcs_planner.cli.choices import SEED, Number, PlannerChoice
from gcs_planner.cli.outputs import parent_folder
from gcs_planner.config.rules import MAX_TIME_BUDGET_S
from gcs_planner.errors import PlanFailure, PlanningError

#: the JSON keys, in order; other tools read them: keep this stable
KEYS = (
    "planner", "seed", "status", "success", "time_s", "iterations", "nodes",
    "collision_checks", "length_m", "waypoints", "vertical_reversals",
    "vertical_travel_m", "max_turn_deg", "min_clearance_m", "min_segment_m", "path",
)


@click.command("path")
@click.argument("scenario", type=click.Path(exists=True, dir_okay=False))
@click.option("--planner", "planner_name", type=PlannerChoice(), default=None,
              help="Planner preset, docs/planning.md (default: the scenario's).")
@click.option("--seed", type=SEED, default=None, help="random seed (default: the scenario's)")
@click.option("--simplify", "do_simplify", is_flag=True, help="shortcut the path under the heading limit")
@click.option("--json", "as_json", is_flag=True, help="print only the JSON object")
@click.option("--time", "time_s", type=Number(0.0, MAX_TIME_BUDGET_S, min_open=True), default=None,
              help=f"time budget in s (at most {MAX_TIME_BUDGET_S:g})")
@click.option("--plot", type=click.Path(dir_okay=False), default=None, help="write the article's figures (PNG)")
@click.option("--force", is_flag=True, help="Replace an existing --plot file that is not one of our figures.")
def path(scenario: str, planner_name: str | None, seed: int | None, do_simplify: bool,
         as_json: bool, time_s: float | None, plot: str | None, force: bool) -> None:
    """Plan SCENARIO (a local scenario YAML) and print the result as JSON."""
    from gcs_planner.app.scenario import (
        budget_from_scenario,
        problem_from_scenario,
    )
    from gcs_planner.config import load_scenario
    from gcs_planner.config.planner_section import choose_planner
    from gcs_planner.config.schema import Where

    sc = load_scenario(scenario)
    if plot:
        from gcs_planner.outdir import check_output_file

        check_output_file(plot, "--plot", force=force, inputs=(scenario,))
        parent_folder(plot, "--plot")
    name = planner_name or sc.planner.planner
    seed = sc.planner.seed if seed is None else seed
    planner = choose_planner(name, sc.planner, Where(str(scenario), "planner"))  # the scenario's own key
    problem = problem_from_scenario(sc)
    result = planner.solve(problem, budget_from_scenario(sc, time_s), seed)
    route = _final_path(result, problem, seed, do_simplify)
    record = result_record(name, seed, result, route, problem)
    if plot:
        from gcs_planner.outdir import OutputError
        from gcs_planner.report.path_plot import plot_result

        try:
            plot_result(plot, sc, result, route)
        except OSError as exc:  # a full or read-only disk
            raise OutputError(f"{plot}: --plot: cannot write: {exc.strerror or exc}") from None
    if not as_json:
        click.echo(f"{name} seed {seed}: {record['status']} in {record['time_s']:.3f} s", err=True)
    click.echo(json.dumps(record, allow_nan=False))
    if not record["success"]:  # the record is printed either way; the code says it failed
        raise PlanningError(f"{scenario}: {name} seed {seed}: {record['status']}, no path "
                            f"(planning failed: exit 3)", PlanFailure.NO_PATH)


def _final_path(result: Any, problem: Any, seed: int, do_simplify: bool) -> np.ndarray:
    if not (do_simplify and result.success):
        return result.path
    from gcs_planner.planning.simplify import simplify

    return simplify(result.path, problem.checker, problem.uav_radius, problem.params.max_turn_rad, seed,
                    step=problem.params.step, goal_tolerance=problem.goal_tolerance)


def result_record(name: str, seed: int, result: Any, route: np.ndarray, problem: Any) -> dict[str, Any]:
    """The stable JSON object of one planning run (``KEYS`` in order)."""
    from gcs_planner.analysis.path import path_metrics

    m = path_metrics(route, problem.checker, problem.uav_radius, problem.params.step) if len(route) else None
    s = result.stats
    values = (
        name, seed, result.status.value, result.success, round(s.wall_time_s, 6), s.iterations,
        s.nodes, s.collision_checks,
        _num(m and m.length_m), m.waypoints if m else 0, m.vertical_reversals if m else None,
        _num(m and m.vertical_travel_m), _num(m and m.max_turn_deg), _num(m and m.min_clearance_m),
        _num(m and m.min_segment_m),
        np.round(route, 4).tolist(),
    )
    return dict(zip(KEYS, values))


def _num(x: float | None) -> float | None:
    """JSON has no infinity: None for a missing or infinite value."""
    if x is None or x is False or not math.isfinite(x):
        return None
    return round(float(x), 6)

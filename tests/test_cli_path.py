"""``gcs-planner path``: one JSON object with the stable keys, figures, error exit codes."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from gcs_planner.cli import main
from gcs_planner.cli.path import KEYS

SCENARIO = """\
scenario: cli-wall
bounds: {min: [0, 0, 0], max: [4, 4, 2]}
start: [0.5, 0.5, 0.2]
goal: [3.5, 3.5, 1.4]
boxes:
  - [[1.8, 0, 0], [2.2, 2.8, 2]]
uav: {size: [0.4, 0.4, 0.2]}
planner: {planner: layered-connect, seed: 3}
"""


@pytest.fixture
def run(capsys):
    """``gcs-planner ARGS`` through the console entry point, in this process (the command's
    own work is a fraction of a new interpreter's imports): its exit code, stdout, stderr."""

    def run(*args: str) -> subprocess.CompletedProcess:
        capsys.readouterr()
        with pytest.raises(SystemExit) as exc:
            main(list(args))
        out = capsys.readouterr()
        return subprocess.CompletedProcess(args, exc.value.code or 0, out.out, out.err)

    return run


@pytest.fixture
def scenario(tmp_path: Path) -> Path:
    path = tmp_path / "wall.yaml"
    path.write_text(SCENARIO)
    return path


def test_json_object_has_the_stable_keys_and_a_valid_path(run, scenario: Path, tmp_path: Path) -> None:
    png = tmp_path / "fig.png"
    out = run("path", str(scenario), "--planner", "layered-batch", "--seed", "5", "--simplify",
               "--json", "--plot", str(png))
    assert out.returncode == 0, out.stderr
    record = json.loads(out.stdout)
    assert tuple(record) == KEYS
    assert record["planner"] == "layered-batch" and record["seed"] == 5 and record["success"] is True
    assert record["path"][0] == [0.5, 0.5, 0.2]
    assert record["waypoints"] == len(record["path"]) >= 2
    assert record["max_turn_deg"] <= 45.0 + 1e-6
    assert record["min_clearance_m"] > 0.2  # raw clearance beyond the 0.2 m radius
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_defaults_come_from_the_scenario(run, scenario: Path) -> None:
    record = json.loads(run("path", str(scenario), "--json").stdout)
    assert (record["planner"], record["seed"], record["status"]) == ("layered-connect", 3, "exact_solution")


def test_unknown_planner_is_bad_input(run, scenario: Path) -> None:
    """Exit 2 like `plan --planner nope` (issue 17: it was 3), one line naming the choices."""
    out = run("path", str(scenario), "--planner", "nope")
    assert out.returncode == 2
    assert out.stderr.startswith("error: gcs-planner path: Invalid value for '--planner': 'nope'")
    assert "layered-connect" in out.stderr and out.stderr.count("\n") == 1
    assert "Traceback" not in out.stderr


def test_bad_scenario_is_a_config_error(run, tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(SCENARIO.replace("start: [0.5, 0.5, 0.2]", "start: [9, 9, 9]"))
    out = run("path", str(bad))
    assert out.returncode == 2
    assert "start" in out.stderr and "Traceback" not in out.stderr

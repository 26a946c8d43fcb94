"""The commands behave alike (issue 17): one exit-code table, choices in --help, output
folders created, the batch output folder said and relative to the current folder."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from fake_vehicle import VehicleConfig, fake_vehicle

from gcs_planner.batch.spec import load_batch
from gcs_planner.cli import cli, main
from gcs_planner.cli.batch import output_folder
from gcs_planner.errors import EXIT_CODES, exit_code_table
from gcs_planner.mission.formats import read_plan

REPO = Path(__file__).resolve().parents[1]
SITE = str(REPO / "configs" / "sites" / "single-tower.yaml")
SCENARIO = str(REPO / "configs" / "scenarios" / "paper-narrow-start.yaml")


def _code(argv: list[str], capsys) -> tuple[int, str]:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return int(exc.value.code), capsys.readouterr().err


@pytest.mark.parametrize("argv,code", [
    (["validate", "{tmp}/missing.yaml"], 2),
    (["scene", "{tmp}/missing.yaml"], 2),
    (["path", SCENARIO, "--planner", "foo"], 2),
    (["plan", SITE, "-o", "{tmp}/o", "--planner", "foo"], 2),
    (["report", "{tmp}", "-o", "{tmp}/r.html"], 4),
    (["upload", "{tmp}", "--connect", "udp:127.0.0.1:9"], 4),
    (["download", "--connect", "bogus", "-o", "{tmp}/x.plan"], 5),
    (["clear", "--connect", "bogus"], 5),
    (["track", "{tmp}/missing.tlog", "--plan", "{tmp}"], 2),
    (["fly", SITE, "-o", "{tmp}/f"], 2),
    # the sim refused these once started, after planning: exit 7 "failed to start"
    (["fly", str(REPO / "missions" / "single-tower"), "--sim", "--speedup", "0", "-o", "{tmp}/f"], 2),
    (["fly", str(REPO / "missions" / "single-tower"), "--sim", "--speedup", "nan", "-o", "{tmp}/f"], 2),
    (["batch", "{tmp}/missing.yaml"], 2),
    (["sim", "--home", "95,0,0"], 2),
    (["towers"], 0),
])
def test_exit_codes_follow_the_table(argv, code, tmp_path, capsys):
    got, err = _code([a.format(tmp=tmp_path) for a in argv], capsys)
    assert got == code, err
    assert code in {c for c, _, _ in EXIT_CODES}
    if code:
        assert "Traceback" not in err and err.startswith("error: ") and err.count("\n") == 1, err


def test_the_table_is_in_help_and_readme():
    out = CliRunner().invoke(cli, ["--help"]).output
    for line in exit_code_table().splitlines():
        assert line.strip() in out
    readme = (REPO / "README.md").read_text()
    for code, _, meaning in EXIT_CODES:
        assert f"| {code} | {meaning} |" in readme, f"README: exit code {code}"
    sub = CliRunner().invoke(cli, ["plan", "--help"]).output
    assert "Exit codes: 0 ok" in sub and "3 planning failed" in sub


def test_help_lists_the_planner_names():
    from gcs_planner.planning.presets import PRESETS

    for command in ("path", "plan"):
        out = CliRunner().invoke(cli, [command, "--help"], terminal_width=400).output
        listed = re.search(r"--planner \[([^\]]+)\]", out)
        assert listed, out
        assert set(listed.group(1).split("|")) == set(PRESETS) and len(PRESETS) > 3


def test_download_creates_the_folder(tmp_path, capsys):
    from gcs_planner.mission import write_mission_files
    from gcs_planner.mission.samples import sample_mission

    write_mission_files(sample_mission("ardupilot"), tmp_path / "m")
    with fake_vehicle(VehicleConfig()) as vehicle:
        assert _code(["upload", str(tmp_path / "m"), "--connect", vehicle.url], capsys)[0] == 0
        target = tmp_path / "new" / "deeper" / "x.plan"
        code, err = _code(["download", "--connect", vehicle.url, "-o", str(target)], capsys)
    assert code == 0, err
    assert len(read_plan(target).items) == len(sample_mission("ardupilot").items)


def test_an_uncreatable_folder_is_one_line_exit_2(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    code, err = _code(["download", "--connect", "udp:127.0.0.1:9", "-o", str(tmp_path / "file" / "x.plan")], capsys)
    assert code == 2 and err.count("\n") == 1 and "-o: cannot create the folder" in err


def test_batch_output_is_relative_to_the_current_folder(tmp_path, monkeypatch):
    folder = tmp_path / "configs"
    folder.mkdir()
    batch = folder / "b.yaml"
    batch.write_text(f"output: out/here\njobs:\n  - {{site: {SITE}}}\n")
    monkeypatch.chdir(tmp_path)
    spec = load_batch(batch)
    out, why = output_folder(None, spec.output, batch)
    assert out == Path("out/here") and "output:" in why  # not configs/out/here
    assert output_folder(Path("x"), spec.output, batch) == (Path("x"), "-o")
    assert output_folder(None, None, batch)[0] == Path("b")


def test_tree_figure_panels_do_not_overlap():
    """`path --plot`: the 3-D panel's z label ran into the XZ panel's ("z (m)z (m)")."""
    from gcs_planner.report.figures import tree_path_figure

    rng = np.random.default_rng(0)
    nodes = rng.uniform(0.0, 50.0, (200, 3))
    fig = tree_path_figure(nodes, np.r_[-1, np.zeros(199, int)], nodes[:5], nodes[0], nodes[4], title="t")
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    three_d, xz = fig.axes[0], fig.axes[1]
    assert three_d.get_tightbbox(r).x1 <= xz.get_tightbbox(r).x0

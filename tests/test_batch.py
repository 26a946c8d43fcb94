"""Batch runs: identical files on a process pool and a Dask LocalCluster, failures
isolated, reruns skip complete jobs, --force redoes them."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from gcs_planner.app.line_slice import slice_towers
from gcs_planner.batch import load_batch, run_batch
from gcs_planner.batch.executors import ExecutorChoice
from gcs_planner.cli import cli, main
from gcs_planner.config import load_site
from gcs_planner.errors import ConfigError

REPO = Path(__file__).resolve().parents[1]
MISSION_FILES = ("mission.plan", "mission.waypoints", "mission.geojson")


@pytest.fixture(scope="module")
def line_site(tmp_path_factory) -> Path:
    """A generated 4-tower line restricted to two inspection targets (fast to plan)."""
    folder = tmp_path_factory.mktemp("line")
    path = folder / "line4.yaml"
    subprocess.run([sys.executable, str(REPO / "tools" / "make_line.py"), "4", "-o", str(path),
                    "--seed", "5"], check=True, capture_output=True)
    data = yaml.safe_load(path.read_text())
    data["inspection"] = {"targets": ["whole", "plate"]}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _batch(folder: Path, site: Path, broken: bool = False) -> Path:
    jobs = [
        {"site": str(site), "towers": "1-1", "name": "t1"},
        {"site": str(site), "towers": "2-2", "name": "t2", "seed": 1},
        {"site": str(site), "towers": "3-3", "name": "t3", "autopilot": "px4"},
        {"site": str(site), "towers": "4-4", "name": "t4", "standoff": 6.0},
        {"site": str(site), "towers": "1-2", "name": "t12"},
        {"site": str(site), "towers": "3-4", "name": "t34", "seed": 2},
    ]
    if broken:  # three jobs, the middle one cannot be planned: isolation and reruns
        bad = folder / "broken.yaml"
        data = yaml.safe_load(site.read_text())
        data["safety"] = {"max_altitude_agl": 30.0}  # the transit altitude is above it
        bad.write_text(yaml.safe_dump(data, sort_keys=False))
        jobs = [jobs[0], {"site": str(bad), "name": "broken", "towers": "1-1"}, jobs[2]]
    path = folder / "batch.yaml"
    path.write_text(yaml.safe_dump({"defaults": {"seed": 0, "report": False}, "jobs": jobs}))
    return path


def _files(out: Path) -> dict[str, bytes]:
    return {p.relative_to(out).as_posix(): p.read_bytes()
            for p in sorted(out.rglob("*")) if p.name in MISSION_FILES}


def test_pool_and_dask_give_identical_missions(tmp_path, line_site):
    spec = load_batch(_batch(tmp_path, line_site))
    seen: list[dict[str, str]] = []
    pool = run_batch(spec, tmp_path / "pool", ExecutorChoice(workers=2), on_stages=seen.append)
    dask = run_batch(spec, tmp_path / "dask", ExecutorChoice(dask_local=2))
    # issue 17: the bar says what running jobs do, not only when one ends (6 jobs, 2 workers)
    assert any(set(s.values()) == {"planning"} and len(s) <= 2 for s in seen), seen
    assert [r.status for r in pool] == ["ok"] * 6, [r.error for r in pool]
    assert [r.status for r in dask] == ["ok"] * 6, [r.error for r in dask]
    a, b = _files(tmp_path / "pool"), _files(tmp_path / "dask")
    assert len(a) == 18 and a == b


def test_broken_job_fails_alone_and_rerun_skips(tmp_path, line_site):
    batch = _batch(tmp_path, line_site, broken=True)
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_info:
        main(["batch", str(batch), "-o", str(out), "--workers", "2", "--no-progress"])
    assert exit_info.value.code == 3  # PlanningError: some jobs failed
    runner = CliRunner()
    summary = json.loads((out / "summary.json").read_text())
    status = {j["name"]: j["status"] for j in summary["jobs"]}
    assert status.pop("broken") == "failed" and set(status.values()) == {"ok"}
    broken = next(j for j in summary["jobs"] if j["name"] == "broken")
    assert "transit altitude" in broken["error"]
    assert not (out / "broken").exists()
    assert "t1/mission.plan" in (out / "index.html").read_text()
    stamp = (out / "t1" / "mission.plan").stat().st_mtime_ns

    again = runner.invoke(cli, ["batch", str(batch), "-o", str(out), "--no-progress"])
    summary = json.loads((out / "summary.json").read_text())
    assert {j["name"]: j["status"] for j in summary["jobs"]}["t1"] == "skipped", again.output
    assert (out / "t1" / "mission.plan").stat().st_mtime_ns == stamp

    forced = runner.invoke(cli, ["batch", str(batch), "-o", str(out), "--force", "--no-progress"])
    summary = json.loads((out / "summary.json").read_text())
    assert {j["name"]: j["status"] for j in summary["jobs"]}["t1"] == "ok", forced.output
    assert (out / "t1" / "mission.plan").stat().st_mtime_ns != stamp


def test_fly_sim_job_records_flight_report_and_track(tmp_path, line_site):
    batch = tmp_path / "batch.yaml"
    batch.write_text(yaml.safe_dump({"jobs": [
        {"site": str(line_site), "towers": "2-2", "name": "flown", "fly_sim": True, "speedup": 40.0},
    ]}))
    out = tmp_path / "out"
    result = CliRunner().invoke(cli, ["batch", str(batch), "-o", str(out), "--no-progress"])
    assert result.exit_code == 0, result.output
    job = json.loads((out / "summary.json").read_text())["jobs"][0]
    assert job["flight"] == "completed", job
    assert job["towers"] == 1  # the inspected tower, not its obstacle-only neighbours
    assert job["photos_taken"] == job["viewpoints"] > 0
    assert job["cross_track_rms_m"] < 1.0
    for name in ("report.html", "flight/flight.tlog", "flight/telemetry.csv", "flight/track.json",
                 "flight/report.html", "thumb.png", "scene.json"):
        assert (out / "flown" / name).is_file(), name
    assert job["photos_planned"] == job["viewpoints"] and job["flown_s"] > 0
    # flown is arm to disarm, what the plan's WPNav estimate predicts (the calibrated
    # built-in vehicle flies within a few % of it; the track's duration was 1.14-1.22x)
    assert job["flown_s"] == pytest.approx(job["flight_time_s"], rel=0.1)
    index = (out / "index.html").read_text()
    assert "simulated flight" in index and 'src="flown/thumb.png"' in index
    assert f"photos taken {job['photos_taken']} of {job['photos_planned']}" in index
    assert f"worst clearance {job['min_clearance_m']:.2f} m" in index
    # issue 17: one plotly.js for the whole batch, reports that draw the towers, no
    # worker's temporary path anywhere, links that survive moving the folder
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*.js")) == ["plotly.min.js"]
    flight_page = (out / "flown" / "flight" / "report.html").read_text()
    assert 'src="../../plotly.min.js"' in flight_page and "not drawn" not in flight_page
    assert "tower T2" in flight_page
    for p in out.rglob("*"):
        if p.is_file() and p.suffix in (".html", ".json", ".csv", ".log"):
            assert "gcs-batch-" not in p.read_text(), p
    moved = tmp_path / "moved"
    out.rename(moved)
    for href in re.findall(r'(?:href|src)="([^"#]+)"', (moved / "index.html").read_text()):
        assert (moved / href).exists(), href
    assert "batch:" in result.output and "-> " + str(out) + " (-o)" in result.output


def test_a_flight_refused_before_its_first_file_is_recorded(tmp_path, monkeypatch):
    """fly leaves no folder when it is refused before writing (a bad summary.json, a sim that
    does not start): the job's fly.log went into a missing folder, FileNotFoundError."""
    from gcs_planner.batch import worker
    from gcs_planner.batch.spec import BatchJob
    from gcs_planner.errors import SimError

    def refused(request, echo):
        echo("starting the sim")
        raise SimError("the simulated vehicle failed to start: no free port")

    monkeypatch.setattr(worker, "fly", refused)
    folder = tmp_path / "job"
    folder.mkdir()
    got = worker._fly(BatchJob(name="job", site="s.yaml", fly_sim=True), folder, tmp_path, None, lambda _s: None)
    assert got == {"flight": "failed: the simulated vehicle failed to start: no free port"}
    assert (folder / "flight" / "fly.log").read_text() == "starting the sim\n"


def test_slice_keeps_lines_and_moves_home(line_site):
    site = load_site(line_site)
    part = slice_towers(site, 2, 3)
    assert part.inspection.towers == ("T2", "T3")
    assert [t.id for t in part.towers] == ["T1", "T2", "T3", "T4"]  # neighbours stay as obstacles
    assert [line.towers for line in part.lines] == [("T1", "T2", "T3", "T4")]
    assert part.home != site.home
    end = slice_towers(site, 4, 4)
    assert [t.id for t in end.towers] == ["T3", "T4"] and end.inspection.towers == ("T4",)
    # names say the ledger's tower ids: "tower T4", "towers T2-T3", never "towers 4-4"
    assert (part.name, end.name) == (f"{site.name} towers T2-T3", f"{site.name} tower T4")
    with pytest.raises(ConfigError, match=r"towers.*past the last tower \(4\)"):
        slice_towers(site, 3, 9)


@pytest.mark.parametrize(
    "text, key, reason",
    [
        ("jobs: []\n", "jobs", r"^expected a non-empty list"),
        ("jobs:\n  - {site: a.yaml, towers: 'x-y'}\n", "jobs[0].towers", r"^expected a tower range"),
        ("jobs:\n  - {site: a.yaml, autopilot: inav}\n", "jobs[0].autopilot", r"^got 'inav', expected one of: ardupilot, px4"),
        ("jobs:\n  - {site: a.yaml, fly_sim: 3}\n", "jobs[0].fly_sim", r"^expected true or false, got 3"),
        ("defaults: {speedup: -1}\njobs:\n  - {site: a.yaml}\n", "defaults.speedup", r"^got -1, expected a value in \(0, 1000\]"),
        # the same validator as site files (issue 19): NaN, inf, seed -1, unknown planners
        ("jobs:\n  - {site: a.yaml, standoff: .nan}\n", "jobs[0].standoff", r"^expected a finite number"),
        ("jobs:\n  - {site: a.yaml, speedup: .inf}\n", "jobs[0].speedup", r"^expected a finite number"),
        ("jobs:\n  - {site: a.yaml, seed: -1}\n", "jobs[0].seed", r"^got -1, expected a value in \[0, "),
        ("jobs:\n  - {site: a.yaml, planner: warpdrive}\n", "jobs[0].planner", r"^unknown planner 'warpdrive'"),
        ("jobs:\n  - {site: a.yaml, colour: red}\n", "jobs[0].colour", r"^unknown key"),
        ("jobs:\n  - {site: a.yaml}\n  - {site: a.yaml}\n", None, r"job names must be unique"),
        ("jobs: [\n", None, r"malformed YAML at line 2"),
        # issue 25: duplicate keys and typos in defaults were silently accepted
        ("defaults: {sed: 1}\njobs:\n  - {site: a.yaml}\n", "defaults.sed", r"^unknown key \(did you mean 'seed'\?\)"),
        ("jobs:\n  - {site: a.yaml, seed: 1, seed: 2}\n", "seed", r"^duplicate key"),
        ("jobs:\n  - {site: a.yaml, name: index.html}\n", "jobs[0].name", r"^'index.html' is taken"),
        ("jobs:\n  - {site: a.yaml, name: summary.csv}\n", "jobs[0].name", r"^'summary.csv' is taken"),
        ("jobs:\n  - {site: a.yaml, name: " + "a" * 300 + "}\n", None, r"at most 100 .*got 300 characters"),
        ("jobs:\n  - {site: a.yaml, name: T1}\n  - {site: a.yaml, name: t1}\n", None, r"unique \(ignoring case\)"),
        ("jobs: " + "[" * 10_000 + "]" * 10_000 + "\n", None, r"nested|nesting"),
    ],
)
def test_bad_batch_files(tmp_path, text, key, reason):
    path = tmp_path / "batch.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_batch(path)
    if key is not None:  # the key the error names (ConfigError.key), then what it says of it
        assert (info.value.file, info.value.key) == (str(path), key)
    assert re.search(reason, info.value.detail if key is not None else str(info.value)), str(info.value)


@pytest.mark.parametrize("site", ["missing.yaml", ".", "fifo.yaml", "batch.yaml", "bad.yaml", "range"])
def test_a_bad_job_site_is_exit_2_with_nothing_written(tmp_path, line_site, site, capsys):
    """Issue 25: a missing site, a folder, a FIFO, the batch file itself, a broken site or
    a slice past the line's end ended as failed jobs (exit 3) with summary files written."""
    import os

    os.mkfifo(tmp_path / "fifo.yaml")
    (tmp_path / "bad.yaml").write_text("towers: [\n")
    job = {"site": str(line_site), "towers": "3-9"} if site == "range" else {"site": site}
    batch = tmp_path / "batch.yaml"
    batch.write_text(yaml.safe_dump({"jobs": [{"site": str(line_site), "towers": "1-1", "name": "ok"},
                                              {**job, "name": "bad"}]}))
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        main(["batch", str(batch), "-o", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.startswith("error: ") and "batch.yaml: jobs[1]" in err, err
    assert err.count("\n") == 1, err
    assert not out.exists()


def test_a_batch_never_overwrites_a_users_folder(tmp_path, line_site, capsys):
    """Issue 25: summary.csv, index.html and j1/mission.plan of a user's folder were overwritten."""
    out = tmp_path / "mine"
    (out / "j1").mkdir(parents=True)
    for name in ("summary.csv", "index.html", "j1/mission.plan"):
        (out / name).write_text("the user's\n")
    batch = tmp_path / "batch.yaml"
    batch.write_text(yaml.safe_dump({"jobs": [{"site": str(line_site), "towers": "1-1", "name": "j1",
                                               "report": False}]}))
    with pytest.raises(SystemExit) as exc:
        main(["batch", str(batch), "-o", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "--force" in err, err
    assert all((out / n).read_text() == "the user's\n" for n in ("summary.csv", "index.html", "j1/mission.plan"))
    # our own batch folder with a user's job folder in it: that job folder is refused
    ours = tmp_path / "ours"
    (ours / "j1").mkdir(parents=True)
    (ours / "j1" / "notes.txt").write_text("the user's\n")
    (ours / ".gcs-planner.json").write_text('{"tool": "gcs-planner", "kind": "batch", "complete": true, "files": []}')
    with pytest.raises(SystemExit) as exc:
        main(["batch", str(batch), "-o", str(ours), "--no-progress"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "j1" in err and err.count("\n") == 1, err
    assert sorted(p.name for p in (ours / "j1").iterdir()) == ["notes.txt"]


def test_a_bad_scheduler_is_one_line_exit_2(tmp_path, line_site, capsys):
    batch = tmp_path / "batch.yaml"
    batch.write_text(yaml.safe_dump({"jobs": [{"site": str(line_site), "towers": "1-1"}]}))
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        main(["batch", str(batch), "-o", str(out), "--scheduler", "not a url"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "tcp://HOST:PORT" in err, err
    assert not out.exists()


def test_forty_thousand_jobs_load_without_a_quadratic_check(tmp_path):
    """The name check was names.count(n) per job (35 s for 40 000); now one Counter."""
    batch = tmp_path / "batch.yaml"
    batch.write_text("jobs:\n" + "".join(f"  - {{site: a.yaml, name: j{i}}}\n" for i in range(40_000))
                     + "  - {site: a.yaml, name: J17}\n")
    with pytest.raises(ConfigError, match=r"repeated: J17, j17$"):
        load_batch(batch)

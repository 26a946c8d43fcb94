"""Output folders: never a user's file lost, old-whole or new-whole, one writer at a time."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from small_site import small_site

from gcs_planner import outdir
from gcs_planner.batch.spec import load_batch
from gcs_planner.errors import ConfigError, LinkError
from gcs_planner.outdir import (
    MARKER,
    OutputError,
    check_complete,
    folder_lock,
    lock_path,
    output_folder,
)


def _publish(folder, files, **kw):
    with output_folder(folder, "plan", **kw) as stage:
        for name, text in files.items():
            (stage / name).write_text(text)
    return folder


def _contents(folder):
    return {p.name: p.read_text() for p in folder.iterdir() if p.is_file() and p.name != MARKER}


def test_a_new_folder_gets_our_files_and_a_complete_marker(tmp_path):
    out = _publish(tmp_path / "out", {"a.txt": "1", "b.txt": "2"})
    assert _contents(out) == {"a.txt": "1", "b.txt": "2"}
    marker = json.loads((out / MARKER).read_text())
    assert marker["complete"] is True and marker["files"] == ["a.txt", "b.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporaries, no lock left


def test_a_users_non_empty_folder_is_refused_without_force(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    with pytest.raises(OutputError, match="not a gcs-planner output.*--force"):
        _publish(out, {"a.txt": "1"})
    assert _contents(out) == {"thesis.tex": "years of work"}


def test_force_writes_only_our_files_into_a_users_folder(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    (out / "a.txt").write_text("old")
    _publish(out, {"a.txt": "1", "b.txt": "2"}, force=True)
    assert _contents(out) == {"thesis.tex": "years of work", "a.txt": "1", "b.txt": "2"}
    _publish(out, {"a.txt": "3"}, force=True)  # our stale b.txt goes, the user's file stays
    assert _contents(out) == {"thesis.tex": "years of work", "a.txt": "3"}


def test_replacing_our_folder_keeps_files_the_user_added(tmp_path):
    out = _publish(tmp_path / "out", {"a.txt": "1", "b.txt": "2"})
    (out / "notes.md").write_text("pilot notes")
    (out / "photos").mkdir()
    (out / "photos" / "p1.jpg").write_text("jpg")
    _publish(out, {"a.txt": "new"})
    assert _contents(out) == {"a.txt": "new", "notes.md": "pilot notes"}
    assert (out / "photos" / "p1.jpg").read_text() == "jpg"


def test_the_working_folder_is_written_in_place_without_a_traceback(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _publish(tmp_path, {"a.txt": "1"})  # empty cwd: written in place (rename of . fails EBUSY)
    _publish(tmp_path, {"a.txt": "2"})  # now ours: again in place
    assert _contents(tmp_path) == {"a.txt": "2"}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith((".gcs-stage", ".out.old"))]


def test_cli_plan_into_a_users_folder_exits_2_in_one_line(tmp_path, repo_root):
    (tmp_path / "keep.txt").write_text("mine")
    site = repo_root / "configs" / "sites" / "single-tower.yaml"
    r = subprocess.run([str(Path(sys.executable).parent / "gcs-planner"), "plan", str(site), "-o", ".",
                        "--no-progress"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr and "--force" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


def test_a_second_writer_is_refused_naming_the_first(tmp_path):
    out = tmp_path / "out"
    with folder_lock(out):
        assert lock_path(out).read_text().strip() == str(os.getpid())
        with pytest.raises(OutputError, match=f"pid {os.getpid()}.*writing this folder"):
            _publish(out, {"a.txt": "1"})
    _publish(out, {"a.txt": "1"})  # released
    assert not lock_path(out).exists()


def test_the_lock_is_held_across_processes(tmp_path):
    out = tmp_path / "out"
    code = ("import sys; from pathlib import Path; from gcs_planner.outdir import folder_lock\n"
            "with folder_lock(Path(sys.argv[1])):\n print('held', flush=True); sys.stdin.read()\n")
    p = subprocess.Popen([sys.executable, "-c", code, str(out)], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "held"
        with pytest.raises(OutputError, match=f"pid {p.pid}"):
            _publish(out, {"a.txt": "1"})
    finally:
        p.communicate("", timeout=30)
    _publish(out, {"a.txt": "1"})


class _Interrupt(BaseException):
    pass


def _inject(monkeypatch, at):
    """Raise an interrupt at the ``at``-th file-system step of a publish (a deterministic hook)."""
    calls = {"n": 0}

    def hook(real):
        def wrapped(*a, **k):
            calls["n"] += 1
            if calls["n"] == at:
                raise _Interrupt()
            return real(*a, **k)
        return wrapped

    for mod, name in ((outdir.os, "replace"), (outdir, "write_atomic"), (outdir, "_exchange"),
                      (outdir.shutil, "copy2"), (outdir, "_carry_user_files")):
        monkeypatch.setattr(mod, name, hook(getattr(mod, name)))
    return calls


@pytest.mark.parametrize("in_place", [False, True])
def test_an_interrupt_at_any_step_leaves_the_old_folder_or_the_new_one(tmp_path, monkeypatch, in_place):
    out = tmp_path / "out"
    if in_place:
        monkeypatch.chdir(out.parent)
        out.mkdir()
        monkeypatch.chdir(out)  # the working folder: written in place
    old = {"a.txt": "old", "b.txt": "old"}
    new = {"a.txt": "new", "c.txt": "new"}
    _publish(out, old)
    (out / "user.txt").write_text("u")
    outcomes = set()
    for at in range(1, 30):
        with monkeypatch.context() as m:
            calls = _inject(m, at)
            try:
                _publish(out, new)
                finished = True
            except (_Interrupt, OutputError):
                finished = False
        got = _contents(out)
        assert got.pop("user.txt") == "u"
        if in_place and not finished:
            # in place, a reader is told the folder is incomplete unless it is whole
            try:
                check_complete(out)
                assert got in (old, new), (at, got)
            except OutputError:
                outcomes.add("incomplete")
        else:
            assert got in (old, new), (at, got)
            check_complete(out)
        outcomes.add("new" if got == new else "old")
        _publish(out, old)  # back to the old state for the next injection point
        if calls["n"] < at:  # every step has been interrupted once
            break
    assert "old" in outcomes and "new" in outcomes
    assert not [p for p in tmp_path.rglob(".*") if "stage" in p.name or ".old-" in p.name]


@pytest.mark.parametrize("name", [".", "..", "a/b", "../x", "", ".hidden", "a\\b"])
def test_batch_job_names_that_are_not_one_folder_are_refused(tmp_path, name):
    site = tmp_path / "s.yaml"
    site.write_text("x: 1\n")
    batch = tmp_path / "b.yaml"
    batch.write_text(json.dumps({"jobs": [{"site": "s.yaml", "name": name}]}))
    with pytest.raises(ConfigError) as info:
        load_batch(batch)
    assert info.value.key == "jobs[0].name"


def test_a_growing_output_is_marked_incomplete_until_it_ends(tmp_path):
    from gcs_planner.outdir import written_in_place

    out = tmp_path / "flight"
    with written_in_place(out, "flight") as folder:
        (folder / "flight.tlog").write_bytes(b"\x00")
        with pytest.raises(OutputError, match="incomplete output"):
            check_complete(out)  # a reader during the flight (or after a SIGKILL)
        with pytest.raises(OutputError, match="another gcs-planner"):
            _publish(out, {"a.txt": "1"})  # a second writer
    check_complete(out)
    assert json.loads((out / MARKER).read_text())["files"] == ["flight.tlog"]


def test_a_growing_output_refused_before_any_file_is_left_as_it_was(tmp_path):
    """fly of a bad mission folder, or to a port nobody listens on, left an empty folder
    marked incomplete, and marked a whole earlier flight in it incomplete (report refused it)."""
    from gcs_planner.outdir import written_in_place

    out = tmp_path / "flight"
    with pytest.raises(LinkError), written_in_place(out, "flight"):
        raise LinkError("cannot open tcp:127.0.0.1:9")
    assert not out.exists()  # new: nothing left
    with written_in_place(out, "flight") as folder:
        (folder / "flight.tlog").write_bytes(b"\x00")
    whole = (out / MARKER).read_bytes()
    with pytest.raises(LinkError), written_in_place(out, "flight"):
        raise LinkError("refused")
    assert (out / MARKER).read_bytes() == whole
    check_complete(out)  # the earlier flight is still whole
    with pytest.raises(LinkError), written_in_place(out, "flight") as folder:
        (folder / "flight.tlog").write_bytes(b"\x00\x01")  # a log was written: it stays, marked so
        raise LinkError("lost mid-flight")
    with pytest.raises(OutputError, match="incomplete output"):
        check_complete(out)
    (tmp_path / "mine").mkdir()
    with pytest.raises(LinkError), written_in_place(tmp_path / "mine", "flight"):
        raise LinkError("refused")
    assert (tmp_path / "mine").is_dir() and not any((tmp_path / "mine").iterdir())  # the user's, kept


def test_a_second_plan_into_a_folder_being_written_is_refused_at_once(tmp_path, repo_root, capsys):
    from gcs_planner.cli import main

    out = tmp_path / "out"
    site = repo_root / "configs" / "sites" / "single-tower.yaml"
    with folder_lock(out):  # the first writer
        with pytest.raises(SystemExit) as exc:
            main(["plan", str(site), "-o", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and f"another gcs-planner (pid {os.getpid()})" in err
    assert err.count("\n") == 1 and not out.exists()


#: plans run at once in test_concurrent_plans_equal_a_single_run
CONCURRENT = 2


@pytest.mark.slow
def test_concurrent_plans_equal_a_single_run(tmp_path):
    site = str(small_site(tmp_path))  # the RRT runs (8 of its 14 legs), in a quarter of the CPU
    gcs = str(Path(sys.executable).parent / "gcs-planner")

    def plan(out):
        return [gcs, "plan", site, "-o", str(out), "--no-progress", "--no-report"]

    alone = subprocess.run(plan(tmp_path / "alone"), capture_output=True, text=True, timeout=900)
    assert alone.returncode == 0, alone.stderr
    # two at once already share the two cores and whatever the runs share on disk; four cost
    # twice as much
    procs = [subprocess.Popen(plan(tmp_path / f"c{i}"), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for i in range(CONCURRENT)]
    for p in procs:
        _, err = p.communicate(timeout=900)
        assert p.returncode == 0, err
    for name in ("mission.plan", "mission.waypoints", "mission.geojson"):
        want = (tmp_path / "alone" / name).read_bytes()
        assert all((tmp_path / f"c{i}" / name).read_bytes() == want for i in range(CONCURRENT)), name

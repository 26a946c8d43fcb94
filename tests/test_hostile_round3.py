"""Issue 25, hostile users third round: each failure of the issue, one test (each failed
on the code before), grouped by the class of fix that holds it (docs/reliability.md).

Everything runs in-process through ``gcs_planner.cli.main`` (fast; CPU time is not
asserted here: ``tools/hostile_battery.py`` runs every case as its own process and
measures wall time and peak memory against the 20 s / 1 GB targets).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
import shutil
import signal
import typing
from pathlib import Path

import pytest
import yaml
from small_site import small_site

from gcs_planner.cli import main
from gcs_planner.input_file import set_max_input_mb

REPO = Path(__file__).resolve().parents[1]
MISSION = REPO / "missions" / "line-220kv"
LEDGER = REPO / "configs" / "ledgers" / "line-100.csv"
KML = REPO / "configs" / "ledgers" / "line-220kv.kml"
TWO = """towers:
  - {id: T1, type: JG3, height: 36.0, lat: 28.2012, lon: 112.9386, ground_alt: 86.0, heading: 60.0}
  - {id: T2, type: ZM, height: 39.0, lat: 28.2029144, lon: 112.9419520, ground_alt: 92.5, heading: 60.0}
lines:
  - {id: L1, towers: [T1, T2], voltage: 220, sag: 10.0}
"""
SCENARIO = REPO / "configs" / "scenarios" / "paper-narrow-start.yaml"


def _run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def _refused(argv, capsys, code=2, match=None):
    got, out, err = _run(argv, capsys)
    assert got == code, (got, err)
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    if match is not None:
        assert match in err, err
    return err


def _site(tmp_path, text=TWO, name="site.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _listing(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


# --- one input guard ----------------------------------------------------------------

@pytest.mark.parametrize("suffix", [".csv", ".kml", ".kmz"])
def test_a_fifo_or_a_device_given_as_a_ledger_is_refused_without_blocking(tmp_path, capsys, suffix):
    fifo = tmp_path / f"fifo{suffix}"
    os.mkfifo(fifo)  # ledgers skipped the input guard: open() blocked for ever
    _refused(["validate", fifo], capsys, match="FIFO")
    zero = tmp_path / f"zero{suffix}"
    zero.symlink_to("/dev/zero")  # read for ever (out of memory after 6 s)
    _refused(["validate", zero], capsys, match="character device")


def test_proc_files_are_refused(capsys):
    # /proc/self/mem stats as a regular file of size 0; its read raised EIO (a traceback)
    _refused(["validate", "/proc/self/mem"], capsys, match="kernel file")
    _refused(["validate", "/proc/self/status"], capsys, match="kernel file")


def test_the_size_cap_applies_to_ledgers(tmp_path, capsys):
    """The 20 MB cap did not apply to ledgers: 10^6 rows read for 62 s, 2.2 GB."""
    lines = LEDGER.read_text().splitlines()
    big = tmp_path / "big.csv"
    big.write_text(lines[0] + "\n" + ("\n".join(lines[1:]) + "\n") * 250)  # ~1.4 MB
    try:
        _refused(["--max-input-mb", "1", "validate", big], capsys, match="over the 1 MB input cap")
    finally:
        set_max_input_mb(None)


def test_an_alias_bomb_is_refused_before_anything_walks_it(tmp_path, capsys):
    """426 bytes where an error message is built: repr() of the whole value (78 s, 5.9 GB)."""
    levels = ["&a [x,x,x,x,x,x,x,x,x]"] + [f"&{c} [" + ",".join([f"*{p}"] * 9) + "]"
                                          for p, c in zip("abcdefg", "bcdefgh")]
    site = _site(tmp_path, "name: [" + ", ".join(levels) + "]\n" + TWO)
    _refused(["validate", "--no-scene", site], capsys, match="once YAML aliases are expanded")


def test_a_value_that_is_not_a_string_is_shown_short():
    from gcs_planner.config.schema import show

    value = [[list(range(1000))] * 1000] * 1000  # 10^9 items once walked
    assert len(show(value)) < 80


def test_a_flow_towers_list_is_refused_at_the_first_tower_over_the_limit(tmp_path, capsys):
    """A 14 MB flow-style ``towers: [...]`` parsed for 76 s before the tower limit."""
    tower = "{id: T%d, type: GG, height: 38, lat: 28.2, lon: 112.9, ground_alt: 80, heading: 0}"
    text = "towers: [" + ", ".join(tower % i for i in range(600)) + "]\n"
    _refused(["validate", _site(tmp_path, text)], capsys, match="at least 501 towers, over the limit")


def test_a_5000_digit_number_is_one_line(tmp_path, capsys):
    site = _site(tmp_path, TWO + "safety: {tower_clearance: " + "9" * 5000 + "}\n")
    _refused(["validate", site], capsys, match="a number of 5000 characters")
    plan = json.loads((MISSION / "mission.plan").read_text())
    plan["mission"]["cruiseSpeed"] = 0
    folder = tmp_path / "m"
    shutil.copytree(MISSION, folder)
    (folder / "mission.plan").write_text(json.dumps(plan).replace('"cruiseSpeed": 0', '"cruiseSpeed": ' + "9" * 5000))
    _refused(["report", folder, "-o", tmp_path / "r.html"], capsys, code=4, match="a number of 5000 digits")


@pytest.mark.parametrize("what", ["deep", "inf", "nan"])
@pytest.mark.parametrize("name", ["mission.plan", "summary.json"])
def test_a_deep_or_non_finite_mission_folder_file_is_one_line(tmp_path, capsys, what, name):
    folder = tmp_path / "m"
    shutil.copytree(MISSION, folder)
    text = (folder / name).read_text()
    if what == "deep":
        text = text[:-2] + ', "x": ' + "[" * 100_000 + "]" * 100_000 + "}\n"
    else:
        text = text.replace("{", '{"bad": ' + ("Infinity" if what == "inf" else "NaN") + ", ", 1)
    (folder / name).write_text(text)
    err = _refused(["report", folder, "-o", tmp_path / "r.html"], capsys, code=4)
    assert name in err
    _refused(["fly", folder, "--sim", "-o", tmp_path / "flight"], capsys, code=4)
    assert not (tmp_path / "r.html").exists() and not (tmp_path / "flight").exists()


def test_csv_ledgers_with_cr_line_ends_read_and_a_huge_cell_is_one_line(tmp_path, capsys):
    cr = tmp_path / "cr.csv"
    cr.write_bytes(LEDGER.read_bytes().replace(b"\n", b"\r"))  # old Excel for Mac
    code, out, err = _run(["validate", "--no-scene", cr], capsys)
    assert code == 0 and out.rstrip().endswith("valid"), err
    lines = LEDGER.read_text().splitlines()
    cell = tmp_path / "cell.csv"
    cell.write_text(lines[0] + "\n" + lines[1].replace("T1", "T" + "x" * 200_000) + "\n")
    _refused(["validate", cell], capsys, match="row 2: not readable CSV")


def _zip_with(flag_or_method: str) -> bytes:
    import zipfile

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("doc.kml", KML.read_bytes())
    data = bytearray(buf.getvalue())
    local, central = data.find(b"PK\x03\x04"), data.find(b"PK\x01\x02")
    if flag_or_method == "encrypted":
        data[local + 6] |= 1
        data[central + 8] |= 1
    else:
        data[local + 8] = data[central + 10] = 99  # compression method 99 (AES)
    return bytes(data)


@pytest.mark.parametrize("kind, match", [("encrypted", "encrypted"), ("method", "compressed with a method")])
def test_encrypted_or_unknown_method_kmz_is_one_line(tmp_path, capsys, kind, match):
    kmz = tmp_path / "l.kmz"
    kmz.write_bytes(_zip_with(kind))
    _refused(["validate", kmz], capsys, match=match)


def test_fastkml_log_lines_become_our_one_line(tmp_path, capsys):
    """A Point with bad coordinates: fastkml logged two lines and the tower was dropped (exit 0)."""
    text = KML.read_text().replace("<Placemark>", "<Placemark><Point><coordinates>abc</coordinates></Point>", 1)
    bad = tmp_path / "bad.kml"
    bad.write_text(text)
    _refused(["validate", bad], capsys, match="not readable KML (Invalid coordinates")


def test_pyyaml_reader_errors_are_one_line(tmp_path, capsys):
    batch = tmp_path / "b.yaml"
    batch.write_text("jobs:\n  - {site: a.yaml, name: \x07}\n")  # PyYAML: several lines with a caret
    _refused(["batch", batch, "-o", tmp_path / "out"], capsys, match="b.yaml")


# --- one bound on every number ------------------------------------------------------

@pytest.mark.parametrize("section, match", [
    ("safety: {tower_clearance: 1e308}", "safety.tower_clearance: got 1e+308"),  # SIGSEGV in FCL
    ("safety: {conductor_clearance: {220: 1e300}}", "conductor_clearance[0][1]: got 1e+300"),
    ("safety: {geofence_margin: 1e300}", "safety.geofence_margin"),
    ("safety: {positioning_uncertainty: 1e300}", "safety.positioning_uncertainty"),
    ("uav: {cruise_speed: 1e-300}", "uav.cruise_speed: got 1e-300"),  # a 3e302 s flight estimate
    ("planner: {time_budget: 1e308}", "planner.time_budget"),
])
def test_absurd_numbers_are_refused_before_a_solver_sees_them(tmp_path, capsys, section, match):
    _refused(["validate", _site(tmp_path, TWO + section + "\n")], capsys, match=match)


def test_a_scenario_time_budget_is_bounded(tmp_path, capsys):
    text = SCENARIO.read_text().replace("planner: {", "planner: {time_budget: 1e308, ")
    _refused(["path", _site(tmp_path, text, "s.yaml")], capsys, match="planner.time_budget")


@pytest.mark.parametrize("line, match", [
    ("{id: L1, towers: [T1, T2], voltage: 220, tension: 20000, conductor_weight: 1e300}", "conductor_weight"),
    ("{id: L1, towers: [T1, T2], voltage: 220, tension: 1e-6}", "lines[0].tension: span T1-T2"),
    ("{id: L1, towers: [T1, T2], voltage: 220, sag: 1e300}", "lines[0].sag: got 1e+300"),
    # 150 m on a 376 m span hangs the wire 122 m under the ground; 500 m planned as if underground
    ("{id: L1, towers: [T1, T2], voltage: 220, sag: 150}", "below the ground"),
])
def test_catenaries_out_of_all_proportion_are_one_line(tmp_path, capsys, line, match):
    text = TWO.replace("{id: L1, towers: [T1, T2], voltage: 220, sag: 10.0}", line)
    _refused(["validate", _site(tmp_path, text)], capsys, match=match)


def test_a_taut_sag_is_a_straight_wire(tmp_path, capsys):
    from gcs_planner.scene.catenary import catenary_points, make, sag_from_tension

    text = TWO.replace("sag: 10.0", "sag: 1e-300")  # brentq: f(a) and f(b) must have different signs
    code, out, err = _run(["validate", _site(tmp_path, text)], capsys)
    assert code == 0, err
    pts = catenary_points((0, 0, 10), (300, 0, 30), sag=1e-300)
    assert abs(pts[len(pts) // 2, 2] - 20.0) < 1e-6
    with pytest.raises(ValueError, match="too small for a span"):
        make((0, 0, 0), (400, 0, 0), tension=1.0, weight=15.0)
    with pytest.raises(ValueError, match="too small for a span"):
        sag_from_tension(400.0, 1.0, 15.0)


def _numeric_fields():
    from gcs_planner.config import model
    from gcs_planner.geo import GeoPoint

    seen, out = set(), []

    def walk(cls):
        if cls in seen:
            return
        seen.add(cls)
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if not f.init:
                continue
            tp = hints[f.name]
            stack = [tp]
            while stack:
                t = stack.pop()
                if dataclasses.is_dataclass(t):
                    walk(t)
                stack.extend(typing.get_args(t))
            if {"float", "int"} & set(str(tp).replace("[", " ").replace("]", " ").replace(",", " ").replace("'", " ").split()) \
                    or tp in (int, float):
                out.append((cls.__name__, f.name, tp))

    from gcs_planner.planning.presets import ALGORITHMS  # a planner: section's algorithm keys

    for cls in (model.Site, model.Scenario, GeoPoint, *(a.settings for a in ALGORITHMS.values())):
        walk(cls)
    return out


def test_every_number_of_every_file_kind_has_a_finite_range_on_both_sides():
    """The class fix: a field without a range took 1e308 (FCL segfaults), 1e-300, 1e300."""
    from gcs_planner.batch.spec import OVERRIDES, OVERRIDE_RULES
    from gcs_planner.config.rules import HEADINGS, RANGES

    missing = []
    fields = _numeric_fields()
    assert len(fields) > 50
    for cls, name, _ in fields:
        rule = f"{cls}.{name}"
        if rule in HEADINGS:
            continue
        ranges = [RANGES[r] for r in (rule, f"{rule}[0]", f"{rule}[1]") if r in RANGES]
        if not ranges or any(r.lo is None or r.hi is None for r in ranges):
            missing.append(rule)
    for key, kind in OVERRIDES.items():  # batch files: the same table
        rule = OVERRIDE_RULES.get(key, f"BatchJob.{key}")
        if kind in (int, float) and (rule not in RANGES or RANGES[rule].hi is None):
            missing.append(rule)
    assert not missing, f"numbers without a two-sided range in config/rules.py: {missing}"


def test_the_bounds_table_of_the_docs_is_the_range_table():
    from gcs_planner.config.rules import bounds_table

    text = (REPO / "docs" / "site-format.md").read_text()
    assert bounds_table() in text, "docs/site-format.md: regenerate the Bounds table (python -m gcs_planner.config.rules)"


# --- one output-safety rule ---------------------------------------------------------

def test_a_marker_naming_files_outside_its_folder_is_not_trusted(tmp_path, capsys, monkeypatch):
    """``plan -o .`` deleted ../v/p.txt and an absolute path that a marker listed."""
    (tmp_path / "v").mkdir()
    (tmp_path / "v" / "p.txt").write_text("precious")
    outside = tmp_path / "abs.txt"
    outside.write_text("precious")
    out = tmp_path / "w"
    (out / "sub").mkdir(parents=True)
    (out / "sub" / "link").symlink_to(tmp_path / "v")
    (out / ".gcs-planner.json").write_text(json.dumps({
        "tool": "gcs-planner", "kind": "plan", "complete": True,
        "files": ["../v/p.txt", str(outside), "sub/link/p.txt", "mission.plan"]}))
    from gcs_planner.outdir import folder_state, output_folder

    assert folder_state(out).files == ("mission.plan",)
    monkeypatch.chdir(out)  # written in place, like plan -o .
    with output_folder(".", "plan") as stage:
        (stage / "mission.plan").write_text("new")
    assert (tmp_path / "v" / "p.txt").read_text() == "precious" and outside.read_text() == "precious"


def test_in_place_writes_never_go_through_a_symlinked_sub_folder(tmp_path):
    from gcs_planner.outdir import OutputError, output_folder

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("the user's")
    (out / "sortie-01").symlink_to(elsewhere)
    with pytest.raises(OutputError, match="leads out of"):
        with output_folder(out, "sorties", force=True) as stage:
            (stage / "sortie-01").mkdir()
            (stage / "sortie-01" / "mission.plan").write_text("x")
    assert list(elsewhere.iterdir()) == []


def test_a_killed_runs_staging_folders_are_removed_by_the_next_run(tmp_path):
    from gcs_planner.outdir import output_folder

    out = tmp_path / "out"
    with output_folder(out, "plan") as stage:
        (stage / "a.txt").write_text("1")
    stale = [tmp_path / ".out.tmp-abcd1234", tmp_path / ".out.old-efgh5678", out / ".gcs-stage-ijkl9012"]
    for s in stale:
        s.mkdir()
        (s / "big.bin").write_bytes(b"x" * 1000)
    keep = tmp_path / ".out.tmp-user"  # not tempfile's 8 characters: not ours
    keep.mkdir()
    with output_folder(out, "plan") as stage:
        (stage / "a.txt").write_text("2")
    assert not any(s.exists() for s in stale) and keep.exists()
    assert (out / "a.txt").read_text() == "2"


def test_a_plan_killed_with_sigkill_leaves_nothing_the_next_run_keeps(tmp_path, tmp_path_factory):
    """SIGKILL during plan left 4.9 MB staging folders (4/8) and locks (7/8) for good."""
    import subprocess
    import sys
    import time

    gcs = str(Path(sys.executable).parent / "gcs-planner")
    site = small_site(tmp_path_factory.mktemp("site"))  # not in tmp_path: its listing is asserted
    out = tmp_path / "out"
    argv = [gcs, "plan", str(site), "-o", str(out), "--no-progress"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 240
        while not any(p.name.startswith(".out.tmp-") for p in tmp_path.iterdir()):
            assert proc.poll() is None and time.monotonic() < deadline, "plan ended before staging"
            time.sleep(0.02)
        proc.kill()
    finally:
        proc.kill()
        proc.wait(timeout=30)
    assert any(p.name.startswith(".out.") for p in tmp_path.iterdir())  # left behind
    subprocess.run(argv, check=True, capture_output=True, timeout=240)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def _device(tmp_path: Path) -> Path:
    """A character device of our own (a /dev/null twin) when root, else a FIFO: both were
    replaced by a regular file."""
    node = tmp_path / "node"
    try:
        os.mknod(node, 0o666 | 0o020000, os.makedev(1, 3))
    except (PermissionError, OSError):
        os.mkfifo(node)
    return node


def test_no_command_replaces_a_device_or_a_fifo(tmp_path, capsys):
    node = _device(tmp_path)
    kind = "device, FIFO or socket"
    _refused(["report", MISSION, "-o", node], capsys, match=kind)
    _refused(["import", LEDGER, "-o", node], capsys)  # not a .yaml name either
    yaml_node = tmp_path / "node.yaml"
    os.mkfifo(yaml_node)
    _refused(["import", LEDGER, "-o", yaml_node], capsys, match=kind)
    _refused(["path", SCENARIO, "--plot", node], capsys, match=kind)
    _refused(["download", "--connect", "udpin:127.0.0.1:9", "-o", _fifo(tmp_path, "x.plan")], capsys, match=kind)
    glb = _fifo(tmp_path, "s.glb")
    _refused(["scene", _site(tmp_path), "--export", glb], capsys, match=kind)
    from gcs_planner.fileio import write_atomic

    with pytest.raises(OSError, match="never replaced"):
        write_atomic(node, b"x")
    assert not node.is_file() and not yaml_node.is_file()


def _fifo(tmp_path: Path, name: str) -> Path:
    path = tmp_path / name
    os.mkfifo(path)
    return path


def test_import_never_overwrites_the_ledger_or_a_hand_edited_site(tmp_path, capsys):
    ledger = tmp_path / "ledger.csv"
    shutil.copy(LEDGER, ledger)
    _refused(["import", ledger, "-o", ledger], capsys, match="expected a site file name ending in .yaml")
    assert ledger.read_bytes() == LEDGER.read_bytes()
    mine = tmp_path / "site.yaml"
    mine.write_text("name: mine\n")
    _refused(["import", ledger, "-o", mine], capsys, match="--force")
    assert mine.read_text() == "name: mine\n"
    out = tmp_path / "imported.yaml"
    for _ in range(2):  # our own, unedited: replaced
        code, _, err = _run(["import", ledger, "-o", out], capsys)
        assert code == 0, err
    out.write_text(out.read_text() + "# my note\n")  # edited: no longer replaced silently
    _refused(["import", ledger, "-o", out], capsys, match="edited since")
    code, _, err = _run(["import", ledger, "-o", out, "--force"], capsys)
    assert code == 0 and "# my note" not in out.read_text()
    code, _, err = _run(["validate", "--no-scene", out], capsys)
    assert code == 0, err


def test_report_path_plot_and_scene_export_keep_a_users_file(tmp_path, capsys):
    page = tmp_path / "report.html"
    page.write_text("<html>my notes</html>")
    _refused(["report", MISSION, "-o", page], capsys, match="--force")
    png = tmp_path / "fig.png"
    png.write_bytes(b"\x89PNG my picture")
    _refused(["path", SCENARIO, "--plot", png], capsys, match="--force")
    stl = tmp_path / "scene.stl"
    stl.write_text("solid mine\n")
    _refused(["scene", _site(tmp_path), "--export", stl], capsys, match="--force")
    assert page.read_text() == "<html>my notes</html>" and png.read_bytes() == b"\x89PNG my picture"
    assert stl.read_text() == "solid mine\n"
    # ours: replaced without --force
    code, _, err = _run(["scene", _site(tmp_path), "--export", tmp_path / "ours.glb"], capsys)
    assert code == 0, err
    code, _, err = _run(["scene", _site(tmp_path), "--export", tmp_path / "ours.glb"], capsys)
    assert code == 0, err


@pytest.mark.parametrize("command", ["import", "plot", "batch"])
def test_a_full_disk_is_one_line(tmp_path, capsys, monkeypatch, command):
    import errno

    import gcs_planner.fileio as fileio

    real = fileio.write_atomic

    def full(path, data, **kw):
        if Path(path).name in ("site.yaml", "plot.png", "summary.csv"):
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, data, **kw)

    monkeypatch.setattr(fileio, "write_atomic", full)
    if command == "import":
        _refused(["import", LEDGER, "-o", tmp_path / "site.yaml"], capsys, match="No space left")
    elif command == "plot":
        import gcs_planner.report.path_plot as path_plot

        monkeypatch.setattr(path_plot, "write_atomic", full)
        _refused(["path", SCENARIO, "--plot", tmp_path / "plot.png", "--json"], capsys, match="No space left")
    else:
        import gcs_planner.batch.summary as summary

        monkeypatch.setattr(summary, "write_atomic", full)
        batch = tmp_path / "b.yaml"
        site = _site(tmp_path, TWO + "inspection: {targets: [hanger_tower]}\n")  # a quarter of the CPU
        batch.write_text(f"jobs:\n  - {{site: {site}, towers: 1-1, report: false}}\n")
        code, _, err = _run(["batch", batch, "-o", tmp_path / "out", "--no-progress"], capsys)
        last = err.rstrip().splitlines()[-1]  # after "batch: 1 job on ...": the run had started
        assert code == 2 and "Traceback" not in err and last.startswith("error: ") and "summary.csv" in last, err


# --- one escaping rule --------------------------------------------------------------

def test_control_characters_in_ids_are_refused_and_never_printed_raw(tmp_path, capsys):
    lines = LEDGER.read_text().splitlines()
    bad = tmp_path / "l.csv"
    bad.write_text(lines[0] + "\n" + lines[1].replace("T1,", '"T1\r\nerror: forged\x1b[31m",', 1) + "\n"
                   + "\n".join(lines[2:4]) + "\n")
    err = _refused(["validate", bad], capsys, match="without control characters")
    assert "\x1b" not in err and "\r" not in err
    site = _site(tmp_path, TWO.replace("id: T1,", 'id: "T1\\u001b[2J",').replace("[T1, T2]", '["T1\\u001b[2J", T2]'))
    err = _refused(["validate", site], capsys, match="without control characters")
    assert "\x1b" not in err
    # a path with a newline: still one line
    weird = tmp_path / "a\nerror: forged.yaml"
    _refused(["validate", weird], capsys, match="file not found")


def test_escaping_for_terminals_html_and_csv():
    from gcs_planner.escape import csv_cell, html_text, terminal

    assert terminal("T1\r\nx\x1b[31m\u202e") == "T1\\x0d\\x0ax\\x1b[31m\\u202e"
    assert html_text('<b>"T\x1b"</b>') == "&lt;b&gt;&quot;T\\x1b&quot;&lt;/b&gt;"
    for formula in ('=HYPERLINK("http://x","a")', "+1+2", "-2+3", "@SUM(A1)"):
        assert csv_cell(formula).startswith("'"), formula
    assert csv_cell("\tx") == "\\x09x"  # a leading tab or CR: escaped, inert
    assert csv_cell("-12.5") == "-12.5" and csv_cell(3.5) == 3.5 and csv_cell("T1") == "T1"


def test_a_formula_id_is_a_text_cell_in_sorties_csv_and_summary_csv():
    from gcs_planner.app.sortie_output import sorties_csv
    from gcs_planner.batch.spec import JobResult
    from gcs_planner.batch.summary import summary_csv

    row = {"sortie": 1, "towers": ['=HYPERLINK("http://evil","x")', "T2"],
           "takeoff": {"lat": 28.2, "lon": 112.9, "from": "@launch"}, "time_s": 1.0,
           "energy_wh": 1.0, "usable_wh": 2.0, "margin": 0.5, "items": 10}
    cells = next(iter(csv.reader(io.StringIO(sorties_csv([row]).splitlines()[1]))))
    assert cells[1].startswith("'=HYPERLINK") and cells[4] == "'@launch"
    text = summary_csv([JobResult("j1", "failed", "/x/site.yaml", error="=cmd|' /C calc'!A0")])
    assert "'=cmd" in text


def test_report_tables_escape_control_characters():
    from gcs_planner.report.html import table_html
    from gcs_planner.report.tables import Table

    page = table_html(Table("k", "Towers", ("id",), (("T1\x1b[31m<b>",),)))
    assert "\x1b" not in page and "&lt;b&gt;" in page


# --- the rest of the list -----------------------------------------------------------

@pytest.mark.parametrize("argv, match", [
    (["path", SCENARIO, "--seed", "-1"], "--seed"),
    (["path", SCENARIO, "--time", "-1"], "--time"),
    (["path", SCENARIO, "--time", "0"], "--time"),
    (["path", SCENARIO, "--time", "nan"], "not a finite number"),
    (["--max-input-mb", "nan", "validate", SCENARIO], "not a finite number"),
    (["--max-input-mb", "inf", "validate", SCENARIO], "--max-input-mb"),
    (["--max-input-mb", "1e308", "validate", SCENARIO], "--max-input-mb"),
    (["plan", SCENARIO, "-o", "x", "--seed", "-1"], "--seed"),
])
def test_bad_option_values_are_exit_2(capsys, argv, match):
    try:
        _refused(argv, capsys, match=match)
    finally:
        set_max_input_mb(None)


def test_path_exits_3_when_it_finds_no_path(capsys):
    code, out, err = _run(["path", SCENARIO, "--planner", "rrt", "--time", "0.001", "--json"], capsys)
    assert code == 3 and json.loads(out)["success"] is False
    assert err.startswith("error: ") and err.count("\n") == 1


def test_summary_json_never_holds_infinity():
    from gcs_planner.fileio import json_text

    text = json_text({"min_clearance_m": float("inf"), "legs": [{"x": float("nan")}, 1.5]})
    assert json.loads(text) == {"min_clearance_m": None, "legs": [{"x": None}, 1.5]}


def test_ledger_headings_near_the_pole_agree_with_validate(tmp_path):
    """At lat 89.999 the derived headings were 90-180 deg off and validate warned about them."""
    from gcs_planner.config import load_site
    from gcs_planner.config.summary import summarize_site

    polar = tmp_path / "polar.csv"
    polar.write_text("id,type,height,lat,lon,ground_alt\nP1,GG,38,89.999,0,10\n"
                     "P2,GG,38,89.999,90,10\nP3,GG,38,89.999,180,10\n")
    site = load_site(polar)
    assert summarize_site(site).warnings == ()
    assert [t.heading for t in site.towers] == pytest.approx([45.0, 0.0, 315.0], abs=0.01)


def test_two_lines_with_one_id_are_refused(tmp_path, capsys):
    site = _site(tmp_path, TWO + "  - {id: L1, towers: [T1, T2], voltage: 220, sag: 10.0}\n")
    _refused(["validate", "--no-scene", site], capsys, match="duplicate line id 'L1'")


def test_library_warnings_are_not_printed_before_our_line(tmp_path, capsys, monkeypatch):
    import warnings

    import gcs_planner.cli.site as site_cli
    from gcs_planner.errors import ConfigError

    def noisy(path):
        warnings.warn("overflow encountered in cosh", RuntimeWarning)
        raise ConfigError(str(path), "lines[0].sag", "bad")

    monkeypatch.setattr(site_cli, "load_config", noisy)
    monkeypatch.setattr("sys.warnoptions", [])
    with warnings.catch_warnings():
        _refused(["validate", _site(tmp_path)], capsys, match="lines[0].sag: bad")


def test_a_signal_after_the_command_still_says_interrupted(capsys):
    """A SIGTERM after the folder was published ended the process without a word (3/17)."""
    from gcs_planner import cli as cli_module

    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    try:
        signal.raise_signal(signal.SIGTERM)  # pending: it came as the command ended
        code = cli_module._finish(0)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
    err = capsys.readouterr().err
    assert code == 128 + signal.SIGTERM and err.startswith("interrupted by SIGTERM") and err.count("\n") == 1
    assert not signal.sigpending()


# --- found by the fuzzer at length (make fuzz, 3000 a kind) --------------------------

def test_a_batch_site_with_a_nul_is_one_line(tmp_path, capsys):
    batch = tmp_path / "b.yaml"
    batch.write_text('jobs:\n  - {site: "\\0", towers: 1-1}\n')  # ValueError: embedded null byte
    _refused(["batch", batch, "-o", tmp_path / "out"], capsys, match="jobs[0].site")


def test_a_mission_item_at_latitude_1e308_is_one_line(tmp_path, capsys):
    folder = tmp_path / "m"
    shutil.copytree(MISSION, folder)
    plan = json.loads((folder / "mission.plan").read_text())
    item = next(i for i in plan["mission"]["items"] if i["command"] == 16)
    item["params"][4] = 1e308  # OverflowError: cannot convert float infinity to integer
    (folder / "mission.plan").write_text(json.dumps(plan))
    _refused(["report", folder, "-o", tmp_path / "r.html"], capsys, code=4, match="params[4]: expected a value in [-90, 90]")

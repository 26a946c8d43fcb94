"""Hostile but fair input: every broken file gets one line, exit 2, nothing written, fast.

The corpus in tests/data/hostile/ holds the files of issue 19 and more of the kind; the
hypothesis fuzzer mutates a valid site (types, ranges, NaN/inf, missing and extra keys,
unicode, anchors) and asserts the same for every mutant it generates.
"""

from __future__ import annotations

import io
import math
import os
import shutil
import time
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcs_planner.cli import main
from gcs_planner.input_file import set_max_input_mb

HOSTILE = Path(__file__).parent / "data" / "hostile"
CORPUS = sorted(p for p in HOSTILE.glob("*.yaml") if not p.name.startswith("valid-"))
#: examples per fuzz run: small in `make test`, large in `make fuzz`
FUZZ_EXAMPLES = int(os.environ.get("GCS_FUZZ_EXAMPLES", "60"))
#: examples per file kind of the every-kind fuzzer (make fuzz: 3000 each)
FUZZ_KIND_EXAMPLES = int(os.environ.get("GCS_FUZZ_KIND_EXAMPLES", os.environ.get("GCS_FUZZ_EXAMPLES", "12")))


@pytest.fixture(autouse=True, scope="module")
def _warm_imports():
    """The 2 s budget is for the check, not for importing fcl and the planners once."""
    import gcs_planner.cli.batch  # noqa: F401
    import gcs_planner.cli.site  # noqa: F401
    import gcs_planner.planning.presets  # noqa: F401


def _run(argv, capsys):
    # CPU time, not wall time: the budget must hold on a machine shared with others
    t0 = time.process_time()
    with pytest.raises(SystemExit) as exc:
        main(argv)
    elapsed = time.process_time() - t0
    out, err = capsys.readouterr()
    return exc.value.code, out, err, elapsed


def _assert_refused(code, err, elapsed, name):
    assert code == 2, (name, err)
    assert err.startswith("error: ") and err.count("\n") == 1, (name, err)
    assert "Traceback" not in err
    assert elapsed < 2.0, (name, elapsed)


@pytest.mark.parametrize("path", CORPUS, ids=[p.name for p in CORPUS])
def test_every_file_of_the_corpus_is_refused_in_one_line(path, tmp_path, capsys):
    out = tmp_path / "out"
    if path.name.startswith("batch-"):
        argv = ["batch", str(path), "-o", str(out)]
    else:
        argv = ["validate", "--no-scene", str(path)]
    code, _, err, elapsed = _run(argv, capsys)
    _assert_refused(code, err, elapsed, path.name)
    assert not out.exists()


@pytest.mark.parametrize("bad", ["abc", "0", "-5", "nan", "inf", "1e308"])
def test_a_bad_input_cap_in_the_environment_is_one_line(bad, capsys, monkeypatch):
    """$GCS_PLANNER_MAX_INPUT_MB 'abc' was the default silently and 0 / -5 refused every file."""
    monkeypatch.setenv("GCS_PLANNER_MAX_INPUT_MB", bad)
    site = Path(__file__).resolve().parents[1] / "configs" / "sites" / "single-tower.yaml"
    code, _, err, elapsed = _run(["validate", "--no-scene", str(site)], capsys)
    _assert_refused(code, err, elapsed, bad)
    assert err == f"error: $GCS_PLANNER_MAX_INPUT_MB: expected a number of MB in [0.001, 100000], got {bad!r}\n"


def test_the_corpus_is_complete():
    kinds = {p.name.split("-", 1)[0] for p in CORPUS}
    assert kinds == {"site", "scenario", "batch"} and len(CORPUS) >= 25


@pytest.mark.parametrize("command", ["validate", "plan"])
def test_a_fifo_is_refused_without_blocking(tmp_path, capsys, command):
    fifo = tmp_path / "site.yaml"
    os.mkfifo(fifo)
    argv = [command, str(fifo)] + (["-o", str(tmp_path / "out")] if command == "plan" else [])
    code, _, err, elapsed = _run(argv, capsys)
    _assert_refused(code, err, elapsed, "fifo")
    assert "FIFO" in err and not (tmp_path / "out").exists()


@pytest.mark.parametrize("target", ["/dev/zero", "/dev/urandom"])
def test_a_device_or_a_symlink_to_one_is_refused(tmp_path, capsys, target):
    link = tmp_path / "site.yaml"
    link.symlink_to(target)
    for path in (target, str(link)):
        code, _, err, elapsed = _run(["validate", path], capsys)
        _assert_refused(code, err, elapsed, path)
        assert "character device" in err


def test_a_file_over_the_size_cap_is_refused_with_its_size(tmp_path, capsys):
    big = tmp_path / "big.yaml"
    big.write_text("towers:\n" + "  - {id: T, type: JG3}\n" * 60_000)  # ~1.4 MB
    try:
        code, _, err, elapsed = _run(["--max-input-mb", "1", "validate", str(big)], capsys)
    finally:
        set_max_input_mb(None)
    _assert_refused(code, err, elapsed, "big")
    assert "1.4 MB, over the 1 MB input cap" in err and "--max-input-mb" in err


def test_the_cap_applies_to_batch_and_mission_files(tmp_path):
    from gcs_planner.batch.spec import load_batch
    from gcs_planner.errors import ConfigError, MissionError
    from gcs_planner.mission.formats import read_plan

    fifo = tmp_path / "x.plan"
    os.mkfifo(fifo)
    with pytest.raises(MissionError, match="FIFO"):
        read_plan(fifo)
    with pytest.raises(ConfigError, match="FIFO"):
        load_batch(fifo)


# --- the mutation fuzzer ------------------------------------------------------------

_VALID = yaml.safe_load((HOSTILE / "valid-site.yaml").read_text())
_VALID["inspection"] = {"standoff": 5.0, "targets": ["head"]}
_VALID["uav"] = {"cruise_speed": 4.0}

_ODD = st.one_of(
    st.just(math.nan), st.just(math.inf), st.just(-math.inf), st.just(1e308), st.just(-1e6),
    st.just(1e6), st.just(0), st.just(-1), st.just(None), st.just(True), st.just([]), st.just({}),
    st.text(max_size=12), st.text(alphabet="\u202e\u0000\ufeff\U0001f680é", max_size=6),
    st.integers(min_value=-2**70, max_value=2**70), st.floats(allow_nan=True, allow_infinity=True),
    st.lists(st.floats(), max_size=3),
)


def _paths(doc, prefix=()):
    """Every (key path) of a nested document."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


_ALL_PATHS = list(_paths(_VALID))


def _mutate(doc, path, op, value):
    import copy

    doc = copy.deepcopy(doc)
    parent = doc
    for k in path[:-1]:
        parent = parent[k]
    key = path[-1]
    if op == "set":
        parent[key] = value
    elif op == "delete":
        del parent[key]
    elif op == "extra" and isinstance(parent, dict):
        parent[f"{key}_extra"] = value
    elif op == "wrap":
        parent[key] = [parent[key]]
    return doc


@st.composite
def _mutants(draw):
    doc = _VALID
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(doc)) or _ALL_PATHS
        path = draw(st.sampled_from(paths))
        op = draw(st.sampled_from(["set", "set", "delete", "extra", "wrap"]))
        doc = _mutate(doc, path, op, draw(_ODD))
    text = yaml.safe_dump(doc, allow_unicode=True)
    if draw(st.booleans()):  # anchors and aliases: the same node twice
        text = text.replace("towers:\n", "towers: &t\n", 1) + "lines_alias: *t\n"
    return text


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(text=_mutants())
def test_every_mutant_of_a_valid_site_is_valid_or_refused_in_one_line(text, tmp_path, capsys):
    path = tmp_path / "site.yaml"
    path.write_text(text, encoding="utf-8")
    before = sorted(p.name for p in tmp_path.iterdir())
    code, out, err, elapsed = _run(["validate", "--no-scene", str(path)], capsys)
    if code == 0:
        assert out.rstrip().endswith("valid")
        assert elapsed < 2.0
    else:
        _assert_refused(code, err, elapsed, text[:200])
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


# --- the fuzzer of every file kind (issue 25) ---------------------------------------
#
# Mutations by class, on every file kind: numbers to extremes (1e308, 1e-300, -inf,
# nan, 5000 digits, 2**63), aliases (shared nodes, nested alias bombs), encodings
# (UTF-16, Latin-1, a BOM, NUL, invalid bytes, CR-only and CRLF line ends, truncation),
# paths (a FIFO, /dev/zero, /proc/self/mem, a folder, the file itself, "..", a newline,
# 5000 characters), structure (deleted keys, wrapped values, 200-deep nesting, control
# characters and formula text in ids). Each mutant is valid (and then read whole: a site
# builds its scene, the path the SIGSEGVs of issue 25 took) or refused in one line with
# the kind's documented exit code; never a traceback, a crash or a hang, nothing written.

_EXTREMES = (math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-300, -1e-300, 1e300, 0, -1,
             2**63, -(2**63), 10**30)
_HUGE_DIGITS = "9" * 5000


def _odd_text():
    return st.sampled_from(["", " ", "T1\r\nerror: forged", "\x1b[31mred", "=HYPERLINK(\"x\")",
                            "+1", "@x", "\u202eevil", "a" * 300, "\x00", "..", "index.html", "é🚀"])


def _hostile_paths(folder: Path, own: Path) -> list[str]:
    fifo = folder / "fifo.yaml"
    if not fifo.exists():
        os.mkfifo(fifo)
    return [str(fifo), "/dev/zero", "/proc/self/mem", str(folder), str(own), "..", "../x.yaml",
            "a\nb.yaml", "x" * 5000 + ".yaml", "/", "/etc/passwd", "missing.yaml", "\x00.yaml"]


def _leaves(doc, prefix=()):
    """(path, value) of every scalar leaf of a nested document."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _leaves(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _leaves(v, prefix + (i,))
    else:
        yield prefix, doc


def _set(doc, path, value):
    import copy

    doc = copy.deepcopy(doc)
    if not path:
        return value
    parent = doc
    for k in path[:-1]:
        parent = parent[k]
    parent[path[-1]] = value
    return doc


@st.composite
def _tree_mutant(draw, doc, paths: tuple[str, ...] = ()):
    """A document with 1-3 mutations of its leaves and structure; ``paths``: keys whose
    values are file paths (mutated to hostile paths, drawn later by the runner)."""
    for _ in range(draw(st.integers(1, 3))):
        leaves = list(_leaves(doc))
        nodes = [p for p in _paths(doc)] or [()]
        op = draw(st.sampled_from(["extreme", "extreme", "extreme", "odd", "text", "path", "delete",
                                   "wrap", "nest", "huge"]))
        if op in ("extreme", "odd", "text", "huge", "path") and leaves:
            numeric = [p for p, v in leaves if isinstance(v, (int, float)) and not isinstance(v, bool)]
            pool = numeric if op in ("extreme", "huge") and numeric else [p for p, _ in leaves]
            if op == "path":
                pool = [p for p, _ in leaves if p and p[-1] in paths] or pool
            where = draw(st.sampled_from(pool))
            value = {"extreme": lambda: draw(st.sampled_from(_EXTREMES)), "odd": lambda: draw(_ODD),
                     "text": lambda: draw(_odd_text()), "huge": lambda: _HUGE_DIGITS,
                     "path": lambda: f"@PATH{draw(st.integers(0, 12))}@"}[op]()
            doc = _set(doc, where, value)
        elif op == "delete" and nodes and nodes[0]:
            where = draw(st.sampled_from(nodes))
            doc = _mutate(doc, where, "delete", None)
        elif op == "wrap" and nodes and nodes[0]:
            doc = _mutate(doc, draw(st.sampled_from(nodes)), "wrap", None)
        elif op == "nest" and nodes and nodes[0]:
            where = draw(st.sampled_from(nodes))
            value = 1
            for _ in range(draw(st.sampled_from([5, 70, 200]))):
                value = [value]
            doc = _set(doc, where, value)
    return doc


def _yaml_text(doc) -> str:
    text = yaml.safe_dump(doc, allow_unicode=True, sort_keys=False, width=10_000)
    return text.replace("'" + _HUGE_DIGITS + "'", _HUGE_DIGITS)  # a bare number, not a string


@st.composite
def _yaml_extras(draw, text: str) -> str:
    """Aliases and duplicate keys, textually (a dumped document has neither)."""
    kind = draw(st.sampled_from(["none", "none", "alias", "bomb", "duplicate"]))
    lines = text.splitlines(keepends=True)
    if kind == "alias" and lines:
        i = draw(st.integers(0, len(lines) - 1))
        key, sep, rest = lines[i].partition(": ")
        if sep and rest.strip():
            lines[i] = f"{key}: &a {rest}"
            lines.append(f"{key.strip() or 'x'}_again: *a\n")
    elif kind == "bomb":
        levels = ["&a0 [x, x, x, x, x, x, x, x, x]"] + [
            f"&a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]" for k in range(1, draw(st.integers(3, 9)))]
        lines.insert(0, "name: [" + ", ".join(levels) + "]\n")
    elif kind == "duplicate" and lines:
        lines.insert(draw(st.integers(0, len(lines))), lines[draw(st.integers(0, len(lines) - 1))])
    return "".join(lines)


@st.composite
def _encoded(draw, text: str) -> bytes:
    """The text's bytes, or an encoding a hostile user's editor might have written."""
    kind = draw(st.sampled_from(["utf8"] * 6 + ["utf16", "latin1", "bom", "nul", "invalid", "cr",
                                                "crlf", "truncate"]))
    data = text.encode("utf-8")
    if kind == "utf16":
        return text.encode("utf-16")
    if kind == "latin1":
        return (text + "# é\n").encode("latin-1", "replace")
    if kind == "bom":
        return b"\xef\xbb\xbf" + data
    if kind == "nul":
        i = draw(st.integers(0, len(data)))
        return data[:i] + b"\x00" + data[i:]
    if kind == "invalid":
        i = draw(st.integers(0, len(data)))
        return data[:i] + b"\xff\xfe\xc3" + data[i:]
    if kind == "cr":
        return data.replace(b"\n", b"\r")
    if kind == "crlf":
        return data.replace(b"\n", b"\r\n")
    if kind == "truncate":
        return data[: draw(st.integers(0, len(data)))]
    return data


def _site_doc():
    return yaml.safe_load(TWO_TOWERS)


TWO_TOWERS = """towers:
  - {id: T1, type: JG3, height: 36.0, lat: 28.2012, lon: 112.9386, ground_alt: 86.0, heading: 60.0}
  - {id: T2, type: ZM, height: 39.0, lat: 28.2029144, lon: 112.9419520, ground_alt: 92.5, heading: 60.0}
lines:
  - {id: L1, towers: [T1, T2], voltage: 220, sag: 10.0, conductor_weight: 13.2, conductor_diameter: 0.0268}
uav: {size: [0.9, 0.9, 0.45], cruise_speed: 5.0, max_speed: 12.0, battery: {energy_wh: 222.0}}
safety: {tower_clearance: 3.0, conductor_clearance: {220: 5.0}, positioning_uncertainty: 2.0,
         ground_clearance: 2.0, max_altitude_agl: 120.0, geofence_margin: 30.0}
planner: {step: 2.0, time_budget: 10.0, seed: 0}
inspection: {standoff: 5.0, targets: [head], hold_time: 2.0, transit_clearance: 10.0}
terrain: {dem: null}
"""
REPO = Path(__file__).resolve().parents[1]
_LEDGER_LINES = (REPO / "configs" / "ledgers" / "line-100.csv").read_text().splitlines()[:3]
_KML = (REPO / "configs" / "ledgers" / "line-220kv.kml").read_text()
_KML_TWO = _KML[: _KML.index("<Placemark>", _KML.index("<Placemark>", _KML.index("<Placemark>") + 1) + 1)] \
    + "  </Document>\n</kml>\n"


def _resolve_paths(data: bytes, folder: Path, own: Path) -> bytes:
    hostile = _hostile_paths(folder, own)
    for i, p in enumerate(hostile):
        data = data.replace(f"@PATH{i}@".encode(), p.encode("utf-8", "surrogateescape"))
    return data


def _check_cli(argv, capsys, folder: Path, codes=(2,)):
    """Valid (exit 0) or refused: one line, a documented code, nothing written."""
    before = sorted(p.name for p in folder.iterdir())
    code, out, err, elapsed = _run(argv, capsys)
    assert "Traceback" not in err, err
    if code != 0:
        assert code in codes, (code, err)
        assert err.startswith("error: ") and err.count("\n") == 1, err
        assert sorted(p.name for p in folder.iterdir()) == before  # nothing written
    assert elapsed < 10.0, elapsed  # CPU s: the 20 s wall-time target on a shared machine
    return code


@st.composite
def _site_file(draw):
    doc = draw(_tree_mutant(_site_doc(), paths=("dem", "mesh")))
    return draw(_encoded(draw(_yaml_extras(_yaml_text(doc)))))


@st.composite
def _scenario_file(draw):
    doc = yaml.safe_load((REPO / "configs" / "scenarios" / "paper-narrow-start.yaml").read_text())
    doc["planner"]["time_budget"] = 0.5
    doc = draw(_tree_mutant(doc))
    return draw(_encoded(draw(_yaml_extras(_yaml_text(doc)))))


@st.composite
def _csv_file(draw):
    import csv as csv_module
    import io as io_module

    rows = list(csv_module.reader(_LEDGER_LINES))
    header, body = rows[0], rows[1:]
    for _ in range(draw(st.integers(1, 3))):
        r = draw(st.integers(0, len(body)))
        c = draw(st.integers(0, len(header) - 1))
        value = draw(st.one_of(st.sampled_from([repr(x) for x in _EXTREMES] + [_HUGE_DIGITS, "1e400", "-0"]),
                               _odd_text(), st.text(max_size=8)))
        if r == len(body):
            header[c] = value  # a header: units, duplicates, nonsense
        else:
            body[r][c] = value
    buf = io_module.StringIO()
    csv_module.writer(buf, lineterminator="\n").writerows([header] + body)
    return draw(_encoded(buf.getvalue()))


_KML_NUMBERS = __import__("re").compile(r"(?<=>)-?[0-9.]+(?=<)|(?<=<coordinates>)[^<]+")


@st.composite
def _kml_text(draw):
    text = _KML_TWO
    spots = [m.span() for m in _KML_NUMBERS.finditer(text)]
    for _ in range(draw(st.integers(1, 3))):
        a, b = draw(st.sampled_from(spots))
        value = draw(st.one_of(st.sampled_from([repr(x) for x in _EXTREMES] + [_HUGE_DIGITS, "abc", ""]),
                               _odd_text().map(lambda t: t.replace("<", "&lt;"))))
        text = text[:a] + value + text[b:]
        spots = [m.span() for m in _KML_NUMBERS.finditer(text)]
        if not spots:
            break
    kind = draw(st.sampled_from(["none"] * 5 + ["deep", "entity", "name"]))
    if kind == "deep":
        text = text.replace("<Document>", "<Document>" + "<Folder>" * 300, 1).replace(
            "</Document>", "</Folder>" * 300 + "</Document>", 1)
    elif kind == "entity":
        text = text.replace("<kml", '<!DOCTYPE kml [<!ENTITY x "y">]><kml', 1)
    elif kind == "name":
        text = text.replace("<name>N1</name>", f"<name>{draw(_odd_text())}</name>", 1)
    return text


@st.composite
def _kml_file(draw):
    return draw(_encoded(draw(_kml_text())))


@st.composite
def _kmz_file(draw):
    import zipfile

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(draw(st.sampled_from(["doc.kml", "other.kml", "doc.txt"])), draw(_kml_text()))
    data = bytearray(buf.getvalue())
    kind = draw(st.sampled_from(["none"] * 4 + ["encrypted", "method", "truncate", "flip"]))
    local, central = data.find(b"PK\x03\x04"), data.find(b"PK\x01\x02")
    if kind == "encrypted":
        data[local + 6] |= 1
        data[central + 8] |= 1
    elif kind == "method":
        data[local + 8] = data[central + 10] = draw(st.sampled_from([1, 9, 12, 14, 99]))
    elif kind == "truncate":
        data = data[: draw(st.integers(0, len(data)))]
    elif kind == "flip":
        i = draw(st.integers(0, len(data) - 1))
        data[i] ^= 0xFF
    return bytes(data)


@st.composite
def _batch_file(draw):
    doc = {"defaults": {"seed": 0, "report": False, "planner": "bilayered"},
           "jobs": [{"site": "site.yaml", "towers": "1-1", "name": "j1"},
                    {"site": "site.yaml", "name": "j2", "standoff": 6.0, "speedup": 30.0}],
           "output": "out"}
    doc = draw(_tree_mutant(doc, paths=("site", "output")))
    return draw(_encoded(draw(_yaml_extras(_yaml_text(doc)))))


@st.composite
def _fleet_file(draw):
    doc = {"fleet": {"separation_m": 30, "vertical_m": 15, "time_error": 0.03, "start_error_s": 10, "ground_s": 30,
                     "turnaround_s": 120, "relocate_speed": 0, "lookahead_s": 20, "hold_buffer_m": 10},
           "vehicles": [{"name": "A", "connect": "udpin:127.0.0.1:14550",
                         "launch": {"lat": 28.2, "lon": 112.9, "alt": 86.0}}, {"name": "B"}]}
    doc = draw(_tree_mutant(doc))
    return draw(_encoded(draw(_yaml_extras(_yaml_text(doc)))))


@pytest.fixture(scope="module")
def small_mission(tmp_path_factory):
    """A one-tower mission folder (plan's own files: mission.plan, summary.json, ...), of
    the single tower with one target kind (tests/small_site.py: the files, not the 48
    viewpoints, are what is fuzzed)."""
    import gcs_planner.cli
    from small_site import small_site

    root = tmp_path_factory.mktemp("mission")
    folder = root / "m"
    with pytest.raises(SystemExit) as exc:
        gcs_planner.cli.main(["plan", str(small_site(root)), "-o", str(folder), "--no-progress", "--no-report"])
    assert exc.value.code == 0
    return folder


@st.composite
def _json_file(draw, name: str, folder: Path):
    import json as json_module

    doc = json_module.loads((folder / name).read_text())
    doc = draw(_tree_mutant(doc))
    text = json_module.dumps(doc, allow_nan=True).replace('"' + _HUGE_DIGITS + '"', _HUGE_DIGITS)
    return draw(_encoded(text))


FILE_KINDS = ("site", "scenario", "ledger-csv", "ledger-kml", "ledger-kmz", "batch", "mission-plan",
              "summary-json", "fleet")
_STRATEGIES = {"site": _site_file, "scenario": _scenario_file, "ledger-csv": _csv_file,
               "ledger-kml": _kml_file, "ledger-kmz": _kmz_file, "batch": _batch_file, "fleet": _fleet_file}
_NAMES = {"site": "site.yaml", "scenario": "scenario.yaml", "ledger-csv": "ledger.csv",
          "ledger-kml": "ledger.kml", "ledger-kmz": "ledger.kmz", "batch": "batch.yaml", "fleet": "fleet.yaml"}


@pytest.mark.parametrize("kind", FILE_KINDS)
@settings(max_examples=FUZZ_KIND_EXAMPLES, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large])
@given(data=st.data())
def test_every_mutant_of_every_file_kind_is_valid_or_refused_in_one_line(kind, data, tmp_path, capsys,
                                                                         small_mission, monkeypatch):
    import tempfile

    folder = Path(tempfile.mkdtemp(dir=tmp_path))
    if kind in ("mission-plan", "summary-json"):
        _fuzz_mission_folder(kind, data, folder, small_mission)
        return
    path = folder / _NAMES[kind]
    raw = data.draw(_STRATEGIES[kind]())
    path.write_bytes(_resolve_paths(raw, folder, path))
    if kind == "batch":
        (folder / "site.yaml").write_text(TWO_TOWERS)
        import gcs_planner.batch as batch_package

        monkeypatch.setattr(batch_package, "run_batch", lambda *a, **k: [])  # the checks, not the jobs
        code = _check_cli(["batch", str(path), "-o", str(folder / "out"), "--no-progress"], capsys, folder)
    elif kind == "fleet":  # the schedule and its proof of a one-tower mission, nothing flown
        code = _check_cli(["fleet", str(small_mission), "--fleet", str(path), "--plan-only", "-o",
                           str(folder / "out")], capsys, folder)
    elif kind == "scenario":
        code = _check_cli(["validate", str(path)], capsys, folder)
    else:  # sites and ledgers: validate builds the scene (FCL, catenaries: the SIGSEGVs)
        code = _check_cli(["validate", str(path)], capsys, folder)
    assert code in (0, 2)


def _fuzz_mission_folder(kind: str, data, folder: Path, small_mission: Path) -> None:
    from gcs_planner.app.energy_record import recorded_energy
    from gcs_planner.errors import ConfigError, MissionError
    from gcs_planner.mission.formats import read_mission_dir
    from gcs_planner.report.data import load_report_data

    mission = folder / "m"
    shutil.copytree(small_mission, mission)
    name = "mission.plan" if kind == "mission-plan" else "summary.json"
    raw = data.draw(_json_file(name, small_mission))
    (mission / name).write_bytes(raw)
    t0 = time.process_time()
    for read in (read_mission_dir, load_report_data,
                 lambda m: recorded_energy(m, read_mission_dir(small_mission))):
        try:
            read(mission)
        except (MissionError, ConfigError) as exc:  # exit 4 / 2: one line
            assert "\n" not in str(exc), str(exc)
    assert time.process_time() - t0 < 10.0


def test_out_of_memory_is_one_line_not_a_traceback(tmp_path, capsys, monkeypatch):
    import gcs_planner.cli.site as site_cli

    def explode(path):
        raise MemoryError("Unable to allocate 227. TiB")

    monkeypatch.setattr(site_cli, "load_config", explode)
    code, _, err, _ = _run(["validate", str(HOSTILE / "valid-site.yaml")], capsys)
    assert code == 1 and err.startswith("error: out of memory") and err.count("\n") == 1

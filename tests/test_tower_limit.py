"""A site with more towers than one plan can take is refused at once (issue 19): a 20 MB
site under the input cap used to parse for ~50 s and then plan for hours."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest
import yaml

from gcs_planner.cli import main
from gcs_planner.config import tower_limit
from gcs_planner.config.load import load_site
from gcs_planner.errors import ConfigError


def _tower(i: int, side: int, indent: str = "") -> str:
    r, c = divmod(i, side)
    pad = indent + "  "
    return (f"{indent}- id: T{i + 1}\n{pad}type: ZM\n{pad}height: 36.0\n{pad}lat: {28.2 + r * 0.0018:.7f}\n"
            f"{pad}lon: {112.9 + c * 0.002:.7f}\n{pad}ground_alt: 80.0\n{pad}heading: 45.0\n")


def grid_site(n: int, indent: str = "", comments: bool = False) -> str:
    """A site of ``n`` towers on a 200 m grid (valid: apart, within 50 km of home)."""
    side = max(2, math.ceil(math.sqrt(n)))
    body = "".join(_tower(i, side, indent) + ("# a comment between towers\n" if comments else "")
                   for i in range(n))
    return f"name: grid\n# towers follow\ntowers:\n{body}inspection:\n  standoff: 8\n"


@pytest.mark.parametrize("indent,comments", [("", False), ("  ", False), ("", True), ("    ", True)])
def test_the_quick_count_agrees_with_the_yaml_parser(indent: str, comments: bool) -> None:
    text = grid_site(37, indent, comments)
    assert tower_limit.quick_count(text.encode(), ".yaml") == len(yaml.safe_load(text)["towers"]) == 37


def test_a_flow_sequence_is_left_to_the_exact_count(tmp_path: Path) -> None:
    towers = ", ".join(f"{{id: T{i}, type: ZM, height: 36, lat: {28.2 + i * 0.002:.6f}, lon: 112.9, "
                       f"ground_alt: 80}}" for i in range(12))
    text = f"name: flow\ntowers: [{towers}]\n"
    assert tower_limit.quick_count(text.encode(), ".yaml") is None
    path = tmp_path / "flow.yaml"
    path.write_text(text)
    tower_limit.set_max_towers(10)
    try:
        # counted as the YAML is read: refused at the 11th tower, not after parsing them all
        with pytest.raises(ConfigError, match=r"flow.yaml: towers: at least 11 towers, over the limit of 10"):
            load_site(path)
    finally:
        tower_limit.set_max_towers(None)


def test_a_20_mb_site_is_refused_in_under_a_second(tmp_path: Path, capsys) -> None:
    import gcs_planner.cli.plan  # noqa: F401  (the budget is for the check, not the imports)

    site = tmp_path / "big.yaml"
    site.write_text(grid_site(165_000))
    assert 17e6 < site.stat().st_size < 20 * 1024 * 1024  # under the input cap
    out = tmp_path / "out"
    start = time.process_time()  # CPU time: the machine is shared
    with pytest.raises(SystemExit) as exc:
        main(["plan", str(site), "-o", str(out), "--no-progress"])
    cpu = time.process_time() - start
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err == (f"error: {site}: towers: 165000 towers, over the limit of 500 towers per plan "
                   "(about 3 s of planning each; raise it with gcs-planner --max-towers N, or split the site)\n")
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["big.yaml"]
    # before: ~50 s of YAML parsing, then hours of planning; the count is bytes.count
    assert cpu < 1.0, cpu


@pytest.mark.parametrize("suffix", [".csv", ".kml"])
def test_a_big_ledger_is_refused_before_it_is_read(tmp_path: Path, suffix: str) -> None:
    n = 600
    if suffix == ".csv":
        rows = ["Tower No.,Type,Height [m],Latitude,Longitude,Elevation [m]"]
        rows += [f"T{i},ZM,36,{28.2 + (i // 25) * 0.0018:.6f},{112.9 + (i % 25) * 0.002:.6f},80" for i in range(n)]
        text = "\n".join(rows) + "\n"
        what = "600 tower rows"
    else:
        marks = "".join(f"<Placemark><name>T{i}</name><Point><coordinates>{112.9 + (i % 25) * 0.002:.6f},"
                        f"{28.2 + (i // 25) * 0.0018:.6f},80</coordinates></Point></Placemark>\n" for i in range(n))
        text = f'<?xml version="1.0"?>\n<kml xmlns="http://www.opengis.net/kml/2.2"><Document>\n{marks}</Document></kml>\n'
        what = "600 towers"
    path = tmp_path / f"ledger{suffix}"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_site(path)
    assert str(info.value).startswith(f"{path}: towers: {what}, over the limit of 500 towers per plan")


def _ledger_rows(n: int) -> list[str]:
    rows = ["Tower No.,Type,Height [m],Latitude,Longitude,Elevation [m]"]
    return rows + [f"T{i},ZM,36,{28.2 + (i // 25) * 0.0018:.6f},{112.9 + (i % 25) * 0.002:.6f},80" for i in range(n)]


def test_a_ledger_at_the_limit_with_launch_points_is_not_refused(tmp_path: Path) -> None:
    """500 towers and their launch points were refused as '517 rows (towers and launch
    points)': the launch rows are not towers and are not counted."""
    launch = ["P1,launch,,28.2,112.9,80", 'P2,"Launch ",,28.21,112.91,80', "P3;x".replace(";x", ",TAKEOFF,,28.22,112.92,80")]
    path = tmp_path / "ledger.csv"
    path.write_text("\r\n".join(_ledger_rows(500)[:201] + launch + _ledger_rows(500)[201:]) + "\r\n")
    assert tower_limit.quick_count(path.read_bytes(), ".csv") == 500
    tower_limit.check_file(path, path.read_bytes())  # at the limit: not refused
    path.write_text("\n".join(_ledger_rows(501) + launch) + "\n")
    with pytest.raises(ConfigError, match=r"ledger.csv: towers: 501 tower rows, over the limit of 500"):
        tower_limit.check_file(path, path.read_bytes())


def test_a_kml_ledger_at_the_limit_with_launch_placemarks_is_not_refused(tmp_path: Path) -> None:
    def mark(name: str, extra: str = "") -> str:
        return (f"<Placemark><name>{name}</name>{extra}<Point><coordinates>112.9,28.2,80"
                "</coordinates></Point></Placemark>\n")
    launch = '<ExtendedData><Data name="type"><value> Launch </value></Data></ExtendedData>'
    for n, refused in ((500, False), (501, True)):
        marks = "".join(mark(f"T{i}") for i in range(n)) + mark("P1", launch) + mark("P2", launch)
        path = tmp_path / "ledger.kml"
        path.write_text(f'<?xml version="1.0"?>\n<kml xmlns="http://www.opengis.net/kml/2.2"><Document>\n{marks}</Document></kml>\n')
        assert tower_limit.quick_count(path.read_bytes(), ".kml") == n
        if refused:
            with pytest.raises(ConfigError, match=r"501 towers, over the limit of 500"):
                tower_limit.check_file(path, path.read_bytes())
        else:
            tower_limit.check_file(path, path.read_bytes())


def _main(argv: list[str], capsys) -> tuple[int, str]:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return exc.value.code, capsys.readouterr().err


def test_the_limit_is_raised_by_the_option_and_the_environment(tmp_path: Path, capsys, monkeypatch) -> None:
    site = tmp_path / "four.yaml"
    site.write_text(grid_site(4))
    try:
        code, err = _main(["--max-towers", "3", "validate", "--no-scene", str(site)], capsys)
        assert code == 2 and "4 towers, over the limit of 3 towers per plan" in err
        code, err = _main(["--max-towers", "4", "validate", "--no-scene", str(site)], capsys)
        assert code == 0, err
    finally:
        tower_limit.set_max_towers(None)  # the option sets a process-wide limit
    assert tower_limit.max_towers() == tower_limit.DEFAULT_MAX_TOWERS
    # in this process: the variable is read at each check, as a new process reads it
    for bad in ("abc", "0", "-5", "2.5"):  # the default, 1, 1 and the default before, silently
        monkeypatch.setenv("GCS_PLANNER_MAX_TOWERS", bad)
        code, err = _main(["validate", "--no-scene", str(site)], capsys)
        assert code == 2 and err == (f"error: $GCS_PLANNER_MAX_TOWERS: expected a whole "
                                     f"number >= 1, got {bad!r}\n"), err
    monkeypatch.setenv("GCS_PLANNER_MAX_TOWERS", "3")
    code, err = _main(["validate", "--no-scene", str(site)], capsys)
    assert code == 2 and "over the limit of 3 towers" in err, err

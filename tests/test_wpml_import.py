"""Every example's DJI KMZ through DJI's own importer checks and the WPML required-element tables.

``dji_importer`` ports DJI-Cloud-API-Demo's ``WaylineFileServiceImpl.validKmzFile`` (two
versions), ``wpml_spec`` the reference's tables of required elements per drone and
payload. The examples are the sites ``make missions`` writes (``configs/sites/``
``single-tower`` and ``line-220kv``), planned once each, written for every drone we
export to, as ``plan --dji`` writes ``mission.kmz``.
"""

from __future__ import annotations

import io
import re
import zipfile
from dataclasses import replace
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from dji_importer import ImportRefused, valid_kmz_file_latest, valid_kmz_file_v13
from wpml_spec import NS, required_element_errors

from gcs_planner.app.plan import plan_site, write_plan_outputs
from gcs_planner.config import load_site
from gcs_planner.geoid import undulations
from gcs_planner.mission.wpml import DRONES, WpmlOptions, route_wpml_kmz

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = ("single-tower", "line-220kv")
KEYS = {"m300": ("0-60-0", "1-42-0"), "m350": ("0-89-0", "1-42-0"),
        "m30": ("0-67-0", "1-52-0"), "m30t": ("0-67-1", "1-53-0")}


@pytest.fixture(scope="module")
def planned() -> dict:
    return {name: plan_site(load_site(REPO / "configs" / "sites" / f"{name}.yaml"))
            for name in EXAMPLES}


def _plan_kmz_options(output, drone: str, created_ms: int | None = None) -> WpmlOptions:
    """The options ``write_plan_outputs`` writes ``mission.kmz`` with for ``plan --dji DRONE``:
    the capture plan's passes (the moving shots; none in stop mode)."""
    capture = output.capture
    passes = () if capture is None or capture.mode.value == "stop" else tuple(
        (s.label, s.speed) for s in capture.shots if not s.stop)
    return WpmlOptions(drone=drone, created_ms=created_ms, passes=passes)


@pytest.fixture(scope="module")
def kmz_files(planned: dict) -> dict:
    """(example, drone) -> the mission.kmz bytes ``plan --dji DRONE`` writes: its own
    ``route_wpml_kmz`` with its options, without the rest of the folder (the scene file of
    the line is most of a write; test_the_kmz_is_the_one_plan_writes checks the bytes)."""
    return {(name, drone): route_wpml_kmz(output.route, _plan_kmz_options(output, drone))
            for name, output in planned.items() for drone in DRONES}


@pytest.mark.parametrize("example", EXAMPLES)
def test_the_kmz_is_the_one_plan_writes(planned: dict, example: str, tmp_path: Path) -> None:
    """The fixture's bytes are the folder's mission.kmz (at one creation time: the file
    carries it; the single tower's plan has moving passes)."""
    output, created = planned[example], 1_766_000_000_000
    folder = write_plan_outputs(output, tmp_path / "out", dji_kmz=WpmlOptions(drone="m350", created_ms=created))
    assert (folder / "mission.kmz").read_bytes() == route_wpml_kmz(
        output.route, _plan_kmz_options(output, "m350", created_ms=created))


@pytest.mark.parametrize("drone", sorted(DRONES))
@pytest.mark.parametrize("example", EXAMPLES)
def test_every_example_kmz_passes_djis_importer_checks(kmz_files: dict, example: str, drone: str) -> None:
    data = kmz_files[example, drone]
    drone_key, payload_key = KEYS[drone]
    for importer in (valid_kmz_file_v13, valid_kmz_file_latest):
        dto = importer("mission.kmz", data)
        assert dto["droneModelKey"] == drone_key and dto["payloadModelKeys"] == [payload_key]
        assert dto["templateTypes"] == [0]


@pytest.mark.parametrize("drone", sorted(DRONES))
@pytest.mark.parametrize("example", EXAMPLES)
def test_every_example_kmz_has_every_element_the_reference_requires(kmz_files: dict, example: str,
                                                                     drone: str) -> None:
    assert required_element_errors(kmz_files[example, drone], drone) == []


def test_egm96_template_heights_pass_too(planned: dict) -> None:
    data = route_wpml_kmz(planned["single-tower"].route, WpmlOptions(drone="m30t", height_mode="egm96"))
    assert valid_kmz_file_latest("m.kmz", data)["droneModelKey"] == "0-67-1"
    assert required_element_errors(data, "m30t") == []


@pytest.mark.parametrize("height_mode", ["relative", "egm96"])
def test_ellipsoid_heights_are_amsl_plus_the_geoid(planned: dict, height_mode: str) -> None:
    """``wpml:ellipsoidHeight`` is the WGS 84 ellipsoid height: AMSL + EGM96 N, in both modes."""
    route = planned["single-tower"].route
    data = route_wpml_kmz(route, WpmlOptions(height_mode=height_mode))
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        doc = ET.fromstring(zf.read("wpmz/template.kml"))
    marks = doc.findall("kml:Document/kml:Folder/kml:Placemark", NS)
    lon, lat = np.array([[float(v) for v in m.find("kml:Point/kml:coordinates", NS).text.split(",")]
                         for m in marks]).T
    ellipsoid = np.array([float(m.find("wpml:ellipsoidHeight", NS).text) for m in marks])
    height = np.array([float(m.find("wpml:height", NS).text) for m in marks])
    home = route.frame.origin.alt
    amsl = height if height_mode == "egm96" else home + height
    assert ellipsoid == pytest.approx(amsl + undulations(lat, lon), abs=2e-3)
    assert np.all(np.abs(ellipsoid - amsl) > 1.0)  # not the old ellipsoidHeight == height


def _edit(data: bytes, member: str, edit) -> bytes:
    src = zipfile.ZipFile(io.BytesIO(data))
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as dst:
        for info in src.infolist():
            body = src.read(info)
            dst.writestr(info, edit(body) if info.filename == member else body)
    return buf.getvalue()


def test_the_importer_port_refuses_what_the_old_writer_wrote(kmz_files: dict) -> None:
    """The checks have teeth: the former lower-case declaration and the missing
    payloadSubEnumValue are what DJI's importer refused."""
    data = kmz_files["single-tower", "m350"]
    for member, importer in (("wpmz/waylines.wpml", valid_kmz_file_v13),
                             ("wpmz/template.kml", valid_kmz_file_latest)):
        lower = _edit(data, member, lambda b: b.replace(b'encoding="UTF-8"', b"encoding='utf-8'", 1))
        with pytest.raises(ImportRefused, match="encoding format is incorrect"):
            importer("m.kmz", lower)
        no_sub = _edit(data, member, lambda b: re.sub(rb"<wpml:payloadSubEnumValue>\d+</wpml:payloadSubEnumValue>",
                                                     b"", b))
        with pytest.raises(ImportRefused):
            importer("m.kmz", no_sub)
    with pytest.raises(ImportRefused, match="format is incorrect"):
        valid_kmz_file_v13("mission.zip", data)


def test_the_table_check_names_what_is_missing(kmz_files: dict) -> None:
    data = kmz_files["single-tower", "m30"]
    stripped = _edit(data, "wpmz/template.kml", lambda b: re.sub(
        rb"<wpml:payloadLensIndex>[^<]*</wpml:payloadLensIndex>|<wpml:globalHeight>[^<]*</wpml:globalHeight>",
        b"", b))
    errors = required_element_errors(stripped, "m30")
    assert "template.kml/Folder: missing wpml:globalHeight" in errors
    assert any(e.endswith("takePhoto: missing wpml:payloadLensIndex") for e in errors)
    # an M300's H20 needs no lens list on the action (the reference: M30/M30T only)
    assert not any("payloadLensIndex" in e for e in required_element_errors(
        _edit(kmz_files["single-tower", "m300"], "wpmz/template.kml", lambda b: re.sub(
            rb"<wpml:payloadLensIndex>[^<]*</wpml:payloadLensIndex>", b"", b)), "m300"))


def test_heading_angles_are_integers_as_the_reference_types_them(kmz_files: dict) -> None:
    data = kmz_files["line-220kv", "m350"]
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        for member in ("wpmz/template.kml", "wpmz/waylines.wpml"):
            angles = re.findall(rb"<wpml:waypointHeadingAngle>([^<]*)<", zf.read(member))
            assert angles and all(re.fullmatch(rb"-?\d+", a) for a in angles)


def test_sortie_kmz_pass_too(planned: dict) -> None:
    """A plan with a different drone but the same route writes a file both importers take."""
    route = planned["line-220kv"].route
    short = replace(route, waypoints=route.waypoints[:40])
    data = route_wpml_kmz(short, WpmlOptions(drone="m300"))
    assert valid_kmz_file_v13("s.kmz", data)["droneModelKey"] == "0-60-0"
    assert required_element_errors(data, "m300") == []

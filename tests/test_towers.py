"""Tower library: geometry consistency, symmetry, height scaling, targets, mesh import."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gcs_planner.towers import (
    build_tower,
    get_tower_type,
    load_mesh_tower,
    tower_types,
)
from gcs_planner.towers.model import Attachment, TowerModel

TARGET_KINDS = {
    "whole", "head", "body", "plate", "base", "insulator", "hanger_tower",
    "hanger_conductor", "ground_wire",
}
ALL = tower_types()


def _nominal(name: str) -> TowerModel:
    return build_tower(name, get_tower_type(name).nominal_height)


def _surface_distance(model: TowerModel, p, roles=None) -> np.ndarray:
    """Distance from ``p`` to each member's surface (negative inside)."""
    ms = [m for m in model.members if roles is None or m.role in roles]
    a = np.array([m.p0 for m in ms])
    b = np.array([m.p1 for m in ms])
    r = np.array([m.radius for m in ms])
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", np.asarray(p) - a, d) / np.einsum("ij,ij->i", d, d), 0, 1)
    return np.linalg.norm(a + t[:, None] * d - p, axis=1) - r


STEEL = {"leg", "brace", "crossarm", "peak", "pole"}


def test_known_types_are_the_four_of_the_brief():
    assert set(ALL) >= {"JG3", "ZM", "ZB", "GG"}


@pytest.mark.parametrize("name", ALL)
def test_attachments_lie_on_the_model(name):
    model = _nominal(name)
    for att in model.attachments:
        assert _surface_distance(model, att.position).min() <= 1e-6, att


@pytest.mark.parametrize("name", ALL)
def test_strings_hang_from_steel(name):
    """Every tower-side fitting touches a structural member (no floating strings)."""
    model = _nominal(name)
    for t in model.targets:
        if t.kind in ("hanger_tower", "ground_wire"):
            assert _surface_distance(model, t.point, STEEL).min() <= 1e-6, t.name


@pytest.mark.parametrize("name", ALL)
def test_phases_a_and_c_mirror_in_y(name):
    model = _nominal(name)
    sides = {a.side for a in model.attachments if a.name == "A"}
    for side in sides:
        a = np.array(model.attachment("A", side).position)
        c = np.array(model.attachment("C", side).position)
        assert a[1] > 0 > c[1]
        np.testing.assert_allclose(a, c * [1, -1, 1], atol=1e-9)


@pytest.mark.parametrize("name", ["ZM", "ZB"])
def test_symmetric_types_have_mirror_members(name):
    model = _nominal(name)
    key = {tuple(sorted((m.p0, m.p1))) + (m.radius,) for m in model.members}
    mirror = {
        tuple(sorted(((m.p0[0], -m.p0[1], m.p0[2]), (m.p1[0], -m.p1[1], m.p1[2])))) + (m.radius,)
        for m in model.members
    }
    rounded = lambda s: {tuple(np.round(np.ravel(k[:2]), 3)) + (k[2],) for k in s}  # noqa: E731
    assert rounded(key) == rounded(mirror)


@pytest.mark.parametrize("name", ALL)
def test_height_scaling_stretches_the_body(name):
    t = get_tower_type(name)
    lo, hi = build_tower(name, t.min_height), build_tower(name, t.max_height)
    dh = t.max_height - t.min_height
    for a_lo in lo.attachments:
        a_hi = hi.attachment(a_lo.name, a_lo.side)
        assert a_hi.position[2] - a_lo.position[2] == pytest.approx(dh, abs=1e-6)
    for m in (lo, hi):
        top = max(max(x.p0[2], x.p1[2]) for x in m.members)
        assert top == pytest.approx(m.height, abs=1e-6)
        assert min(min(x.p0[2], x.p1[2]) for x in m.members) == pytest.approx(0.0, abs=1e-6)
    assert dict(hi.dimensions)["base_width"] >= dict(lo.dimensions)["base_width"]


@pytest.mark.parametrize("name", ALL)
def test_targets_cover_every_kind_and_phase(name):
    model = _nominal(name)
    names = [t.name for t in model.targets]
    assert len(names) == len(set(names))
    assert {t.kind for t in model.targets} == TARGET_KINDS
    sides = ("back", "ahead") if get_tower_type(name).kind == "tension" else (None,)
    for phase in ("A", "B", "C"):
        for side in sides:
            sfx = f"_{side}" if side else ""
            for kind in ("insulator", "hanger_tower", "hanger_conductor"):
                assert f"{kind}_{phase}{sfx}" in names
    for gw in (a.name for a in model.attachments if a.kind == "ground_wire"):
        assert f"ground_wire_{gw}" in names


@pytest.mark.parametrize("name", ALL)
@pytest.mark.parametrize("standoff", [5.0, 10.0])
def test_view_directions_point_to_free_space(name, standoff):
    model = _nominal(name)
    for t in model.targets:
        for d in t.view_dirs:
            assert np.linalg.norm(d) == pytest.approx(1.0)
            cam = np.asarray(t.point) + standoff * np.asarray(d)
            assert cam[2] >= 1.0, (t.name, d)
            assert _surface_distance(model, cam).min() >= 1.0, (t.name, d)


@pytest.mark.parametrize("name", ALL)
def test_models_stay_small_for_the_scene(name):
    assert len(_nominal(name).members) < 160


def test_tension_tower_has_both_sides_and_suspension_one():
    jg3 = _nominal("JG3")
    assert {a.side for a in jg3.attachments if a.kind == "conductor"} == {"back", "ahead"}
    back, ahead = jg3.attachment("A", "back"), jg3.attachment("A", "ahead")
    assert back.position[0] < 0 < ahead.position[0]
    assert {a.side for a in _nominal("ZM").attachments} == {"both"}


def test_unknown_type_lists_the_known_ones():
    with pytest.raises(ValueError, match="JG3.*ZM|GG.*JG3"):
        get_tower_type("XYZ")


def test_height_out_of_range_names_the_range():
    t = get_tower_type("JG3")
    with pytest.raises(ValueError, match=rf"\[{t.min_height:g}, {t.max_height:g}\]"):
        build_tower("JG3", t.max_height + 5)


def test_main_dimensions_listed():
    dims = get_tower_type("JG3").main_dimensions()
    assert dims["crossarm_span"] > dims["base_width"] > 0
    assert dims["height"] == get_tower_type("JG3").nominal_height


def test_mesh_tower_is_scaled_to_height(tmp_path):
    path = tmp_path / "pole.stl"
    trimesh.creation.box(extents=(2.0, 2.0, 10.0)).export(path)
    att = [Attachment("A", (0.0, 1.0, 27.0)), Attachment("GW1", (0.0, 0.0, 30.0), "ground_wire")]
    model = load_mesh_tower(path, 30.0, att)
    v = model.meshes[0].vertices
    assert np.ptp(v[:, 2]) == pytest.approx(30.0)
    assert v[:, 2].min() == pytest.approx(0.0)
    assert {t.kind for t in model.targets} == TARGET_KINDS
    assert model.attachment("A").position == (0.0, 1.0, 27.0)


def test_mesh_missing_or_not_a_mesh(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        load_mesh_tower(tmp_path / "nope.stl", 30.0, [])
    bad = tmp_path / "bad.stl"
    bad.write_text("this is not a mesh\n")
    with pytest.raises(ValueError, match="mesh"):
        load_mesh_tower(bad, 30.0, [])


def test_towers_command_lists_every_type():
    from click.testing import CliRunner

    from gcs_planner.cli.towers import towers

    out = CliRunner().invoke(towers, [])
    assert out.exit_code == 0, out.output
    for name in ALL:
        t = get_tower_type(name)
        line = next(x for x in out.output.splitlines() if x.startswith(name + " "))
        assert f"{t.min_height:g}-{t.max_height:g}" in line
        assert str(len(_nominal(name).members)) in line


@pytest.mark.parametrize("name", ALL)
def test_view_rays_of_small_targets_are_unobstructed(name):
    """From 0.6 m to 5 m along each view ray of a fitting, plate, base or peak, no member
    is crossed (a camera there sees its target, not a crossarm)."""
    model = _nominal(name)
    for t in model.targets:
        if t.kind in ("whole", "body", "head"):  # those points are inside the tower
            continue
        for d in t.view_dirs:
            for s in np.linspace(0.6, 5.0, 23):
                p = np.asarray(t.point) + s * np.asarray(d)
                assert _surface_distance(model, p).min() > 0.05, (t.name, d, s)

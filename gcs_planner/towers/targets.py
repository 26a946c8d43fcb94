"""Inspection targets and attachments shared by every tower type.

A type describes its strings and ground-wire peaks with :class:`StringSpec` and
:class:`PeakSpec`; :func:`assemble` turns them into the attachment points and the
named targets of :class:`~gcs_planner.towers.model.TowerModel` (names such as
``insulator_A_ahead``, ``hanger_tower_B``, ``ground_wire_GW1``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gcs_planner.towers.lattice import string
from gcs_planner.towers.model import Attachment, Member, Target, TowerModel

Point = tuple[float, float, float]
Dir = tuple[float, float, float]


def unit(*v: float) -> Dir:
    """``v`` normalised to length 1."""
    a = np.asarray(v, float)
    a = a / np.linalg.norm(a)
    return (float(a[0]), float(a[1]), float(a[2]))


@dataclass(frozen=True)
class StringSpec:
    """One insulator string: tower-side fitting ``top`` -> conductor clamp ``end``."""

    phase: str
    side: str  #: "both" (suspension) or "back"/"ahead" (tension)
    top: Point
    end: Point
    view_dirs: tuple[Dir, ...]


@dataclass(frozen=True)
class PeakSpec:
    """A ground-wire peak: the wire's clamp point and where to view it from."""

    name: str  #: "GW1", "GW2"
    point: Point
    view_dirs: tuple[Dir, ...]


@dataclass(frozen=True)
class Frame:
    """Where the structural targets are: height bands and two special points."""

    height: float
    head: tuple[float, float]  #: z range of the head (crossarms and peaks)
    body: tuple[float, float]  #: z range of the body
    plate: Point  #: number plate on a leg face, ~2.5 m up
    plate_dir: Dir
    foot: Point  #: a leg's foundation
    foot_dir: Dir


def _suffix(side: str) -> str:
    return "" if side == "both" else f"_{side}"


def string_targets(s: StringSpec) -> list[Target]:
    """Insulator, tower-side and conductor-side hanger targets of one string."""
    top, end = np.asarray(s.top), np.asarray(s.end)
    mid = tuple(float(v) for v in (top + end) / 2)
    length = float(np.linalg.norm(end - top))
    sfx = _suffix(s.side)
    return [
        Target(f"insulator_{s.phase}{sfx}", "insulator", mid, s.view_dirs, length, s.phase),
        Target(f"hanger_tower_{s.phase}{sfx}", "hanger_tower", s.top, s.view_dirs, 0.5, s.phase),
        Target(
            f"hanger_conductor_{s.phase}{sfx}", "hanger_conductor", s.end, s.view_dirs, 0.5,
            s.phase,
        ),
    ]


def frame_targets(f: Frame) -> list[Target]:
    """Whole tower, head, body, number plate and base targets."""
    side = (unit(0, 1, 0), unit(0, -1, 0))
    head_z = sum(f.head) / 2
    diag = (unit(0.7, 0.7, 0.25), unit(-0.7, -0.7, 0.25))
    return [
        Target("whole", "whole", (0.0, 0.0, f.height / 2), side, f.height),
        Target("head", "head", (0.0, 0.0, head_z), diag, f.head[1] - f.head[0]),
        Target("body", "body", (0.0, 0.0, sum(f.body) / 2), side, f.body[1] - f.body[0]),
        Target("plate", "plate", f.plate, (f.plate_dir,), 0.5),
        Target("base", "base", f.foot, (f.foot_dir,), 2.0),
    ]


def assemble(
    type_name: str, frame: Frame, members: Sequence[Member], strings: Sequence[StringSpec],
    peaks: Sequence[PeakSpec], *, footprint_radius: float,
    dimensions: Sequence[tuple[str, float]] = (),
    jumper_via: Sequence[tuple[str, Point]] = (), kind: str = "suspension",
) -> TowerModel:
    """A :class:`TowerModel` from members plus string and peak descriptions.

    Insulator strings become members too (role "insulator"): they are obstacles.
    """

    all_members = list(members) + [string(s.top, s.end) for s in strings]
    attachments = [Attachment(s.phase, s.end, "conductor", s.side) for s in strings]
    attachments += [Attachment(p.name, p.point, "ground_wire", "both") for p in peaks]
    targets = frame_targets(frame)
    for s in strings:
        targets += string_targets(s)
    targets += [
        Target(f"ground_wire_{p.name}", "ground_wire", p.point, p.view_dirs, 0.5, p.name)
        for p in peaks
    ]
    return TowerModel(
        type=type_name, height=frame.height, members=tuple(all_members),
        attachments=tuple(attachments), targets=tuple(targets),
        footprint_radius=footprint_radius, dimensions=tuple(dimensions),
        jumper_via=tuple(jumper_via), kind=kind,
    )


def i_string(phase: str, top: Point, length: float) -> StringSpec:
    """A vertical suspension I-string under ``top``, viewed from outside the tower.

    Side phases (y != 0) are viewed from outward and along the line diagonal; a centre
    phase (y = 0, in a window) along the line from either side, from slightly above.
    """
    end = (top[0], top[1], top[2] - length)
    if abs(top[1]) < 1e-9:
        dirs = (unit(1, 0, 0.5), unit(-1, 0, 0.5))
    else:
        s = 1.0 if top[1] > 0 else -1.0
        dirs = (unit(0, s, 0.2), unit(0.7, 0.7 * s, 0.0))
    return StringSpec(phase, "both", top, end, dirs)


def twin_peaks(gw_y: float, height: float) -> list[PeakSpec]:
    """Ground-wire peaks GW1 (+y) and GW2 (-y) at (0, +/-gw_y, height)."""
    return [
        PeakSpec(n, (0.0, s * gw_y, height), (unit(0.0, 0.5 * s, 0.85), unit(0.6, 0.3 * s, 0.75)))
        for n, s in (("GW1", 1.0), ("GW2", -1.0))
    ]


def lattice_frame(height: float, z_neck: float, base_width: float, neck_width: float) -> Frame:
    """Frame targets of a square lattice body tapering to ``neck_width`` at ``z_neck``.

    The head is everything above the neck; the plate is on the -x face at 2.5 m.
    """
    hw = 0.5 * (base_width + (neck_width - base_width) * 2.5 / z_neck)
    return Frame(
        height, head=(z_neck, height), body=(0.0, z_neck),
        plate=(-hw, 0.0, 2.5), plate_dir=(-1.0, 0.0, 0.0),
        foot=(base_width / 2, base_width / 2, 0.0), foot_dir=unit(0.55, 0.55, 0.63),
    )


def standard_dimensions(
    height: float, span: float, base: float, z_arm: float, gw_span: float, string_len: float
) -> tuple[tuple[str, float], ...]:
    """The main dimensions every type lists (m)."""
    return (("height", height), ("crossarm_span", span), ("base_width", base),
            ("crossarm_z", z_arm), ("gw_span", gw_span), ("string_length", string_len))

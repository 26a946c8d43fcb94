"""JG3: 220 kV dry-type (干字型) angle/tension tower, the article's tower.

Layout (tower frame, x along the line, y left, z up; H = total height):

- square body tapering from the root opening ``0.17 H + 1.4`` m to 2.0 m at the
  crossarm level ``z_arm = H - 6.5``, then to 1.6 m at the body top ``H - 2.0``;
- two long crossarms (tips at y = +/-6.0 m) carrying phases A (+y) and C (-y) on
  double tension strings (3.6 m) running along the line, one per side;
- the centre phase B dead-ended on the body faces 1.5 m below the crossarm level,
  its jumper carried around the body by a short jumper support on the +y side;
- two ground-wire peaks rising to (0, +/-4.0, H).

Height changes stretch the body only (the head is fixed by electrical clearances).
"""

from __future__ import annotations

import math

from gcs_planner.towers import lattice as lt
from gcs_planner.towers.model import TowerModel
from gcs_planner.towers.targets import (
    StringSpec,
    assemble,
    lattice_frame,
    standard_dimensions,
    twin_peaks,
    unit,
)

ARM_TIP_Y = 6.0  #: m, crossarm tip from the tower axis
STRING = 3.6  #: m, tension string length (2 x 16 discs plus fittings)
STRING_DROP = 0.35  #: m, the string's droop over its length
HEAD = 6.5  #: m, from the crossarm level to the top
GW_Y = 4.0  #: m, ground-wire peak offset
B_BELOW = 1.5  #: m, phase B attachment below the crossarm level
NECK = 2.0  #: m, body width at the crossarm level


def base_width(height: float) -> float:
    """Root opening (m) of a JG3 of this height."""
    return 0.17 * height + 1.4


def _body(h: float, bw: float, z_arm: float, z_top: float) -> list:
    lower = lt.frame_section(lt.square(0.0, bw / 2, bw / 2), lt.square(z_arm, 1.0, 1.0), 3)
    upper = lt.frame_section(lt.square(z_arm, 1.0, 1.0), lt.square(z_top, 0.8, 0.8), 1)
    return lower + upper


def _arms(z_arm: float, z_top: float) -> list:
    out = []
    hu = lt.half_width(z_arm + 2.0, z_arm, 2.0, z_top, 1.6)
    for s in (1.0, -1.0):
        root = [(1.0, s, z_arm), (-1.0, s, z_arm), (-hu, s * hu, z_arm + 2.0), (hu, s * hu, z_arm + 2.0)]
        y = s * ARM_TIP_Y
        tip = [(0.5, y, z_arm), (-0.5, y, z_arm), (-0.5, y, z_arm + 0.6), (0.5, y, z_arm + 0.6)]
        out += lt.arm(root, tip, 2)
        hp = lt.half_width(z_top - 1.2, z_arm, 2.0, z_top, 1.6)
        proot = [(hp, s * hp, z_top - 1.2), (-hp, s * hp, z_top - 1.2), (-0.8, s * 0.8, z_top), (0.8, s * 0.8, z_top)]
        h = z_top + 2.0
        ptip = [(0.2, s * GW_Y, h - 0.4), (-0.2, s * GW_Y, h - 0.4), (-0.2, s * GW_Y, h), (0.2, s * GW_Y, h)]
        out += lt.arm(proot, ptip, 1, role="peak")
    return out


def _strings(z_arm: float, hw_b: float) -> list[StringSpec]:
    out = []
    for sx, side in ((-1.0, "back"), (1.0, "ahead")):
        for phase, sy in (("A", 1.0), ("C", -1.0)):
            top = (sx * 0.5, sy * ARM_TIP_Y, z_arm)
            end = (sx * (0.5 + STRING), sy * ARM_TIP_Y, z_arm - STRING_DROP)
            dirs = (unit(0, sy, 0.35), unit(0, 0.6 * sy, -0.8))
            out.append(StringSpec(phase, side, top, end, dirs))
        zb = z_arm - B_BELOW
        top = (sx * hw_b, 0.0, zb)
        end = (sx * (hw_b + STRING), 0.0, zb - STRING_DROP)
        dirs = (unit(0.35 * sx, 0.6, -0.72), unit(0.35 * sx, -0.6, -0.72))
        out.append(StringSpec("B", side, top, end, dirs))
    return out


def _jumper_support(z_arm: float, bw: float) -> tuple[list, tuple[float, float, float]]:
    """A short bracket on the +y body face and its jumper string; returns the via point."""
    zs = z_arm - B_BELOW - 0.8
    hw = lt.half_width(zs, 0.0, bw, z_arm, NECK)
    tip = (0.0, hw + 1.5, zs)
    members = [lt.member((hw, hw, zs), tip, lt.CHORD_RADIUS, "crossarm"),
               lt.member((-hw, hw, zs), tip, lt.CHORD_RADIUS, "crossarm")]
    via = (0.0, hw + 1.5, zs - 1.2)
    members.append(lt.string(tip, via))
    return members, via


def build(height: float) -> TowerModel:
    """A JG3 of total height ``height`` (m)."""
    bw = base_width(height)
    z_arm = height - HEAD
    z_top = height - 2.0
    hw_b = lt.half_width(z_arm - B_BELOW, 0.0, bw, z_arm, NECK)
    support, via = _jumper_support(z_arm, bw)
    zb = z_arm - B_BELOW
    # horizontal struts across the +/-x faces carry the B strings' fittings
    support += [lt.member((sx * hw_b, hw_b, zb), (sx * hw_b, -hw_b, zb), lt.CHORD_RADIUS, "brace")
                for sx in (1.0, -1.0)]
    members = _body(height, bw, z_arm, z_top) + _arms(z_arm, z_top) + support
    frame = lattice_frame(height, z_arm - 2.0, bw, NECK + (bw - NECK) * 2.0 / z_arm)
    dims = standard_dimensions(height, 2 * ARM_TIP_Y, bw, z_arm, 2 * GW_Y, STRING)
    return assemble(
        "JG3", frame, members, _strings(z_arm, hw_b), twin_peaks(GW_Y, height),
        footprint_radius=bw / 2 * math.sqrt(2) + 0.5, dimensions=dims,
        jumper_via=(("B", via),), kind="tension",
    )

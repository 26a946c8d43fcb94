"""ZB: 220 kV cup-type (酒杯型) suspension tower.

Layout (H = total height): a square body tapering from ``0.14 H + 1.0`` m to a 1.5 m
waist at ``z_arm - 6.5``; two slanted cup legs rise from the waist to a horizontal beam
at ``z_arm = H - 4.5`` that spans y = +/-7.0 m. All three phases hang on one level:
A (+y) and C (-y) from the outer arm tips, B from the beam's centre inside the cup
window; two ground-wire peaks rise from the beam above the cup corners to
(0, +/-5.0, H). Suspension I-strings of 2.7 m.
"""

from __future__ import annotations

import math

from gcs_planner.towers import lattice as lt
from gcs_planner.towers.model import TowerModel
from gcs_planner.towers.targets import (
    assemble,
    i_string,
    lattice_frame,
    standard_dimensions,
    twin_peaks,
)

ARM_TIP_Y = 7.0  #: m
CUP_OUT_Y = 4.8  #: m, outer edge of a cup leg at the beam
CUP_IN_Y = 3.8  #: m, inner edge of a cup leg at the beam
STRING = 2.7  #: m
HEAD = 4.5  #: m, from the beam to the top
CUP = 6.5  #: m, height of the cup (waist to beam)
WAIST = 1.5  #: m
BEAM_H = 1.6  #: m, beam depth over the cup legs
GW_Y = 5.0  #: m


def base_width(height: float) -> float:
    """Root opening (m) of a ZB of this height."""
    return 0.14 * height + 1.0


def _rect_y(y: float, hx: float, z0: float, z1: float) -> list[tuple[float, float, float]]:
    """A vertical rectangle across the line at ``y`` (arm root/tip ring)."""
    return [(hx, y, z0), (-hx, y, z0), (-hx, y, z1), (hx, y, z1)]


def _cup_and_beam(z_arm: float) -> list:
    hw = WAIST / 2
    zw = z_arm - CUP
    out = []
    for s in (1.0, -1.0):
        root = [(hw, s * hw, zw), (-hw, s * hw, zw), (-hw, 0.0, zw), (hw, 0.0, zw)]
        tip = [(hw, s * CUP_OUT_Y, z_arm), (-hw, s * CUP_OUT_Y, z_arm),
               (-hw, s * CUP_IN_Y, z_arm), (hw, s * CUP_IN_Y, z_arm)]
        out += lt.arm(root, tip, 1, role="leg")
        out += lt.arm(_rect_y(s * CUP_OUT_Y, hw, z_arm, z_arm + BEAM_H),
                      _rect_y(s * ARM_TIP_Y, 0.25, z_arm, z_arm + 0.4), 1)
    root = _rect_y(-CUP_OUT_Y, hw, z_arm, z_arm + BEAM_H)
    out += lt.arm(root, _rect_y(CUP_OUT_Y, hw, z_arm, z_arm + BEAM_H), 2)
    out += [lt.member(root[i], root[(i + 1) % 4], lt.BRACE_RADIUS, "brace") for i in range(4)]
    out.append(lt.member((hw, 0.0, z_arm), (-hw, 0.0, z_arm), lt.CHORD_RADIUS, "crossarm"))
    return out


def _peaks(z_arm: float, height: float) -> list:
    out = []
    hw, zb = WAIST / 2, z_arm + BEAM_H
    for s in (1.0, -1.0):
        root = [(hw, s * CUP_OUT_Y, zb), (-hw, s * CUP_OUT_Y, zb), (-hw, s * CUP_IN_Y, zb), (hw, s * CUP_IN_Y, zb)]
        tip = lt.peak_tip(s * GW_Y, height)
        out += lt.arm(root, tip, 1, role="peak")
    return out


def build(height: float) -> TowerModel:
    """A ZB of total height ``height`` (m)."""
    bw = base_width(height)
    z_arm = height - HEAD
    zw = z_arm - CUP
    body = lt.frame_section(lt.square(0.0, bw / 2, bw / 2), lt.square(zw, WAIST / 2, WAIST / 2), 3)
    members = body + _cup_and_beam(z_arm) + _peaks(z_arm, height)
    strings = [
        i_string("A", (0.0, ARM_TIP_Y, z_arm), STRING),
        i_string("C", (0.0, -ARM_TIP_Y, z_arm), STRING),
        i_string("B", (0.0, 0.0, z_arm), STRING),
    ]
    frame = lattice_frame(height, zw, bw, WAIST)
    dims = standard_dimensions(height, 2 * ARM_TIP_Y, bw, z_arm, 2 * GW_Y, STRING)
    return assemble("ZB", frame, members, strings, twin_peaks(GW_Y, height),
                    footprint_radius=bw / 2 * math.sqrt(2) + 0.5, dimensions=dims)

"""ZM: 220 kV cat-head (猫头型) suspension tower.

Layout (H = total height): a square body tapering from the root opening
``0.13 H + 1.0`` m to a 1.4 m waist at ``z_arm - 3``; above the waist the head flares
in y to 5.6 m at the lower crossarm level ``z_arm = H - 10.5``, whose arms carry phases
A (+y) and C (-y) at y = +/-5.8 m; the head's window (open in the line direction) rises
6.5 m to a top beam from which phase B hangs; two ground-wire "ears" rise to
(0, +/-3.0, H). Suspension I-strings of 2.7 m hang vertically (attachment side "both").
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

ARM_TIP_Y = 5.8  #: m
STRING = 2.7  #: m, I-string (14 discs plus fittings)
HEAD = 10.5  #: m, from the lower crossarm level to the top
WAIST = 1.4  #: m
WINDOW_BOTTOM_Y = 2.8  #: m, half-width of the window at the crossarm level
WINDOW_TOP_Y = 2.2  #: m, half-width of the window at the top beam
WINDOW = 6.5  #: m, window height
GW_Y = 3.0  #: m


def base_width(height: float) -> float:
    """Root opening (m) of a ZM of this height."""
    return 0.13 * height + 1.0


def _head(z_arm: float, z_tw: float) -> list:
    hw, wb, wt = WAIST / 2, WINDOW_BOTTOM_Y, WINDOW_TOP_Y
    lower = lt.frame_section(
        lt.square(z_arm - 3.0, hw, hw),
        [(hw, wb, z_arm), (-hw, wb, z_arm), (-hw, -wb, z_arm), (hw, -wb, z_arm)], 1,
    )
    # the window: the faces across the line (1: -x, 3: +x) stay open
    upper = lt.frame_section(
        [(hw, wb, z_arm), (-hw, wb, z_arm), (-hw, -wb, z_arm), (hw, -wb, z_arm)],
        [(hw, wt, z_tw), (-hw, wt, z_tw), (-hw, -wt, z_tw), (hw, -wt, z_tw)], 1, faces=(0, 2),
    )
    beam = [lt.member((hw, 0.0, z_tw), (-hw, 0.0, z_tw), lt.CHORD_RADIUS, "crossarm")]
    return lower + upper + beam


def _arms_and_peaks(z_arm: float, z_tw: float, height: float) -> list:
    hw, wb, wt = WAIST / 2, WINDOW_BOTTOM_Y, WINDOW_TOP_Y
    hy = wb + (wt - wb) * 1.5 / WINDOW
    out = []
    for s in (1.0, -1.0):
        root = [(hw, s * wb, z_arm), (-hw, s * wb, z_arm), (-hw, s * hy, z_arm + 1.5), (hw, s * hy, z_arm + 1.5)]
        y = s * ARM_TIP_Y
        tip = [(0.25, y, z_arm), (-0.25, y, z_arm), (-0.25, y, z_arm + 0.4), (0.25, y, z_arm + 0.4)]
        out += lt.arm(root, tip, 2)
        proot = [(hw, s * wt, z_tw), (-hw, s * wt, z_tw), (-hw, s * 0.9, z_tw), (hw, s * 0.9, z_tw)]
        ptip = lt.peak_tip(s * GW_Y, height)
        out += lt.arm(proot, ptip, 1, role="peak")
    return out


def build(height: float) -> TowerModel:
    """A ZM of total height ``height`` (m)."""
    bw = base_width(height)
    z_arm = height - HEAD
    z_tw = z_arm + WINDOW
    body = lt.frame_section(lt.square(0.0, bw / 2, bw / 2), lt.square(z_arm - 3.0, WAIST / 2, WAIST / 2), 3)
    members = body + _head(z_arm, z_tw) + _arms_and_peaks(z_arm, z_tw, height)
    strings = [
        i_string("A", (0.0, ARM_TIP_Y, z_arm), STRING),
        i_string("C", (0.0, -ARM_TIP_Y, z_arm), STRING),
        i_string("B", (0.0, 0.0, z_tw), STRING),
    ]
    z_waist = z_arm - 3.0
    frame = lattice_frame(height, z_waist, bw, WAIST)
    dims = standard_dimensions(height, 2 * ARM_TIP_Y, bw, z_arm, 2 * GW_Y, STRING)
    return assemble("ZM", frame, members, strings, twin_peaks(GW_Y, height),
                    footprint_radius=bw / 2 * math.sqrt(2) + 0.5, dimensions=dims)

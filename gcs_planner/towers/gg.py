"""GG: 220 kV tubular steel monopole (钢管杆).

Layout (H = total height): a pole of four tapering tube sections (radius 0.75 m at
the ground to 0.30 m at ``H - 2``), a ground-wire spike to (0, 0, H); short tubular
arms (3.8 m) carry phases A (+y) and C (-y) at ``H - 5`` and B (+y) at ``H - 10``
(a staggered arrangement); suspension I-strings of 2.7 m.
"""

from __future__ import annotations

from gcs_planner.towers import lattice as lt
from gcs_planner.towers.model import TowerModel
from gcs_planner.towers.targets import (
    Frame,
    PeakSpec,
    assemble,
    i_string,
    standard_dimensions,
    unit,
)

R_BASE = 0.75  #: m, pole radius at the ground
R_TOP = 0.30  #: m, pole radius at the top of the tube
ARM = 3.8  #: m
ARM_RADIUS = 0.15  #: m
STRING = 2.7  #: m
SECTIONS = 4


def pole_radius(z: float, height: float) -> float:
    """Pole radius (m) at height ``z``."""
    s = min(max(z / (height - 2.0), 0.0), 1.0)
    return R_BASE + (R_TOP - R_BASE) * s


def _pole(height: float) -> list:
    top = height - 2.0
    out = []
    for k in range(SECTIONS):
        z0, z1 = top * k / SECTIONS, top * (k + 1) / SECTIONS
        # each section is a cylinder of its larger (lower) radius: conservative
        out.append(lt.member((0, 0, z0), (0, 0, z1), pole_radius(z0, height), "pole"))
    out.append(lt.member((0, 0, top), (0, 0, height), 0.12, "peak"))
    return out


def _phases(height: float) -> list[tuple[str, float, float]]:
    """(phase, side sign in y, arm height)."""
    return [("A", 1.0, height - 5.0), ("C", -1.0, height - 5.0), ("B", 1.0, height - 10.0)]


def build(height: float) -> TowerModel:
    """A GG of total height ``height`` (m)."""
    members = _pole(height)
    strings = []
    for phase, s, z in _phases(height):
        tip = (0.0, s * ARM, z)
        members.append(lt.member((0.0, 0.0, z), tip, ARM_RADIUS, "crossarm"))
        strings.append(i_string(phase, tip, STRING))
    peaks = [PeakSpec("GW1", (0.0, 0.0, height), (unit(0.0, 0.5, 0.85), unit(0.0, -0.5, 0.85)))]
    z_head = height - 13.0
    r0 = R_BASE * 0.7071
    frame = Frame(
        height, head=(z_head, height), body=(0.0, z_head),
        plate=(-pole_radius(2.5, height), 0.0, 2.5), plate_dir=(-1.0, 0.0, 0.0),
        foot=(r0, r0, 0.0), foot_dir=unit(0.55, 0.55, 0.63),
    )
    dims = standard_dimensions(height, 2 * ARM, 2 * R_BASE, height - 5.0, 0.0, STRING)
    return assemble("GG", frame, members, strings, peaks,
                    footprint_radius=R_BASE + 1.0, dimensions=dims)

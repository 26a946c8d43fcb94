"""Building blocks of lattice towers: tapered square bodies, trussed arms, strings.

Every helper returns plain :class:`~gcs_planner.towers.model.Member` tuples in the
tower frame (x along the line, y to the left, z up, metres), so a tower type is a short
composition of them. Member radii are the circumscribed radii of the angle sections
typical of 220 kV lattice towers (legs L125-L160, braces L63-L80).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gcs_planner.towers.model import Member

#: m, circumscribed radius of a main leg angle (L140x12 class)
LEG_RADIUS = 0.10
#: m, bracing angles (L70x5 class)
BRACE_RADIUS = 0.05
#: m, crossarm chords (L100x8 class)
CHORD_RADIUS = 0.07
#: m, a porcelain/glass disc string (disc diameter ~280 mm)
STRING_RADIUS = 0.14

Point = tuple[float, float, float]


def _pt(p: Sequence[float]) -> Point:
    return (float(p[0]), float(p[1]), float(p[2]))


def member(p0: Sequence[float], p1: Sequence[float], radius: float, role: str) -> Member:
    """A member from ``p0`` to ``p1`` (rounded to 0.1 mm, so equal ends compare equal)."""
    return Member(_pt(np.round(p0, 4)), _pt(np.round(p1, 4)), radius, role)


def square(z: float, hx: float, hy: float) -> list[Point]:
    """The four corners of a horizontal rectangle, counter-clockwise from (+x, +y)."""
    return [(hx, hy, z), (-hx, hy, z), (-hx, -hy, z), (hx, -hy, z)]


def frame_section(
    bottom: Sequence[Point], top: Sequence[Point], panels: int, *, leg_role: str = "leg",
    leg_radius: float = LEG_RADIUS, brace_radius: float = BRACE_RADIUS,
    faces: Sequence[int] = (0, 1, 2, 3), struts: bool = True,
) -> list[Member]:
    """A four-legged section between two corner rings, X-braced on each face.

    Parameters
    ----------
    bottom, top
        The four corners (same order) at the section's bottom and top.
    panels
        Number of panels; each has a horizontal strut ring and an X on each face.
    faces
        Which faces (corner i to corner i+1) get X-bracing (default: all four).
    """
    b = np.asarray(bottom, float)
    t = np.asarray(top, float)
    rings = [b + (t - b) * k / panels for k in range(panels + 1)]
    out: list[Member] = []
    for k in range(panels):
        lo, hi = rings[k], rings[k + 1]
        for i in range(4):
            out.append(member(lo[i], hi[i], leg_radius, leg_role))
        for i in faces:
            j = (i + 1) % 4
            out.append(member(lo[i], hi[j], brace_radius, "brace"))
            out.append(member(lo[j], hi[i], brace_radius, "brace"))
    if struts:
        for ring in rings[1:]:
            out.extend(member(ring[i], ring[(i + 1) % 4], brace_radius, "brace") for i in range(4))
    return out


def arm(
    root: Sequence[Point], tip: Sequence[Point], panels: int, *, role: str = "crossarm",
    chord_radius: float = CHORD_RADIUS, brace_radius: float = BRACE_RADIUS,
) -> list[Member]:
    """A trussed arm: four chords from a root rectangle to a (smaller) tip rectangle.

    ``root`` and ``tip`` list corners as (front-low, back-low, back-high, front-high);
    the tip may repeat points to converge (a peak). Faces are zig-zag braced.
    """
    r = np.asarray(root, float)
    t = np.asarray(tip, float)
    rings = [r + (t - r) * k / panels for k in range(panels + 1)]
    out = [member(r[i], t[i], chord_radius, role) for i in range(4)]
    for k in range(panels):
        lo, hi = rings[k], rings[k + 1]
        for i in range(4):
            j = (i + 1) % 4
            a, b = (lo[i], hi[j]) if k % 2 == 0 else (lo[j], hi[i])
            if np.linalg.norm(a - b) > 1e-6:
                out.append(member(a, b, brace_radius, "brace"))
    out.extend(
        member(t[i], t[(i + 1) % 4], brace_radius, "brace")
        for i in range(4)
        if np.linalg.norm(t[i] - t[(i + 1) % 4]) > 1e-6
    )
    return out


def string(top: Sequence[float], end: Sequence[float], radius: float = STRING_RADIUS) -> Member:
    """An insulator string from the tower-side fitting ``top`` to the clamp ``end``."""
    return member(top, end, radius, "insulator")


def half_width(z: float, z0: float, w0: float, z1: float, w1: float) -> float:
    """Half-width at height ``z`` of a linear taper from width w0 at z0 to w1 at z1."""
    s = (z - z0) / (z1 - z0)
    return 0.5 * (w0 + (w1 - w0) * s)


def peak_tip(gw_y: float, height: float, half: float = 0.15) -> list[Point]:
    """The small top ring of a ground-wire peak at (0, gw_y, height), same corner order."""
    s = 1.0 if gw_y > 0 else -1.0
    inner = gw_y - s * 0.2
    return [(half, gw_y, height), (-half, gw_y, height), (-half, inner, height), (half, inner, height)]

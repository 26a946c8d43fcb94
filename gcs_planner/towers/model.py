"""Tower model data: members as solid primitives, attachment points, inspection targets.

CONTRACT (fields may be added, not renamed). Everything is in the tower frame: origin
at the centre of the base on the ground, x along the line direction (the tower's
heading), y to the left, z up; metres. The scene places a model at its pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Member:
    """A straight structural member: a cylinder of ``radius`` from ``p0`` to ``p1``.

    Lattice angle steel is modelled by the cylinder circumscribing its section.
    """

    p0: tuple[float, float, float]
    p1: tuple[float, float, float]
    radius: float
    role: str = "brace"  #: "leg", "brace", "crossarm", "peak", "pole", "insulator"


@dataclass(frozen=True)
class MeshPart:
    """A triangle mesh part (custom towers imported with trimesh)."""

    vertices: np.ndarray  #: (V, 3) float
    faces: np.ndarray  #: (F, 3) int
    role: str = "mesh"


@dataclass(frozen=True)
class Attachment:
    """Where a conductor or ground wire is attached (the conductor-side clamp)."""

    name: str  #: shared by consecutive towers: "A", "B", "C" (phases), "GW1", "GW2"
    position: tuple[float, float, float]
    kind: str = "conductor"  #: "conductor" or "ground_wire"
    side: str = "both"  #: "back", "ahead" (tension towers: one per side) or "both"


@dataclass(frozen=True)
class Target:
    """A named thing a utility photographs, with the side(s) it is viewed from.

    ``view_dirs`` are unit vectors (tower frame) from the target toward the camera;
    the inspection module puts a viewpoint at ``point + standoff * dir`` for each.
    """

    name: str  #: unique in the model, e.g. "whole", "head", "insulator_A_ahead"
    kind: str  #: "whole", "head", "body", "plate", "base", "insulator",
    #: "hanger_tower", "hanger_conductor", "ground_wire"
    point: tuple[float, float, float]
    view_dirs: tuple[tuple[float, float, float], ...]
    extent: float = 1.0  #: m, rough size of the target (for framing / standoff)
    phase: str | None = None  #: the phase or wire this target belongs to


@dataclass(frozen=True)
class TowerModel:
    """One tower type built at one height."""

    type: str
    height: float
    members: tuple[Member, ...]
    attachments: tuple[Attachment, ...]
    targets: tuple[Target, ...]
    meshes: tuple[MeshPart, ...] = ()
    footprint_radius: float = 5.0  #: m, radius of a circle that contains the base
    dimensions: tuple[tuple[str, float], ...] = ()  #: main dimensions for listings
    #: tension towers: phase -> a point the jumper (back clamp -> ahead clamp) passes
    #: through (a jumper support), when a straight jumper would cross the steel
    jumper_via: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    kind: str = "suspension"  #: "tension" (back/ahead attachments) or "suspension"

    def attachment(self, name: str, side: str = "both") -> Attachment:
        """The attachment ``name`` on ``side`` (falls back to a "both" attachment)."""
        fallback = None
        for a in self.attachments:
            if a.name == name and a.side == side:
                return a
            if a.name == name and a.side == "both":
                fallback = a
        if fallback is None:
            raise KeyError(f"{self.type}: no attachment {name!r} on side {side!r}")
        return fallback

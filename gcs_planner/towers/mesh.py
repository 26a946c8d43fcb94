"""Custom towers from a triangle mesh file (STL/OBJ/PLY), via trimesh.

The mesh is taken to be in the tower frame (x along the line, y left, z up, origin at
the centre of the base): it is shifted so its lowest vertex is at z = 0 and scaled
uniformly so its z extent equals the requested height. Attachment points are given in
the final (scaled) tower frame. Targets are derived from the bounding box; the
insulator and tower-side hanger targets sit 1.5 m and 3.0 m above each conductor
attachment (a suspension string is assumed, since a mesh carries no string geometry).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from gcs_planner.towers.model import Attachment, MeshPart, Target, TowerModel
from gcs_planner.towers.targets import unit


def _read_mesh(path: str | Path):
    import trimesh

    p = Path(path)
    if not p.is_file():
        raise ValueError(f"{p}: mesh file not found")
    try:
        mesh = trimesh.load(str(p), force="mesh")
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise ValueError(f"{p}: not a readable mesh ({exc})") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError(f"{p}: not a triangle mesh (no faces found)")
    if float(np.ptp(mesh.vertices[:, 2])) <= 1e-9:
        raise ValueError(f"{p}: mesh has no height (flat in z)")
    return mesh


def _box_targets(lo: np.ndarray, hi: np.ndarray, height: float) -> list[Target]:
    cx, cy = (lo[:2] + hi[:2]) / 2
    side = (unit(0, 1, 0), unit(0, -1, 0))
    return [
        Target("whole", "whole", (cx, cy, height / 2), side, height),
        Target("head", "head", (cx, cy, 0.875 * height), (unit(0.7, 0.7, 0.25), unit(-0.7, -0.7, 0.25)), 0.25 * height),
        Target("body", "body", (cx, cy, 0.4 * height), side, 0.75 * height),
        Target("plate", "plate", (float(lo[0]), cy, min(2.5, height / 2)), ((-1.0, 0.0, 0.0),), 0.5),
        Target("base", "base", (float(hi[0]), float(hi[1]), 0.0), (unit(0.55, 0.55, 0.63),), 2.0),
    ]


def _attachment_targets(atts: list[Attachment]) -> list[Target]:
    out = []
    for a in atts:
        p = np.asarray(a.position, float)
        if a.kind == "ground_wire":
            out.append(Target(f"ground_wire_{a.name}", "ground_wire", a.position, (unit(0, 0.5, 0.85),), 0.5, a.name))
            continue
        sfx = "" if a.side == "both" else f"_{a.side}"
        s = 1.0 if p[1] >= 0 else -1.0
        dirs = (unit(0, s, 0.2), unit(0.7, 0.7 * s, 0.0))
        for kind, name, dz in (("insulator", "insulator", 1.5), ("hanger_tower", "hanger_tower", 3.0),
                               ("hanger_conductor", "hanger_conductor", 0.0)):
            pt = tuple(float(v) for v in p + (0.0, 0.0, dz))
            out.append(Target(f"{name}_{a.name}{sfx}", kind, pt, dirs, 0.5, a.name))
    return out


def load_mesh_tower(
    path: str | Path, height: float, attachments: Iterable, type_name: str = "mesh"
) -> TowerModel:
    """A tower model from a mesh file, scaled so its z extent equals ``height``.

    Parameters
    ----------
    path
        STL, OBJ or PLY file.
    height
        Total height (m) the mesh is scaled to.
    attachments
        Objects with ``name``, ``position``, ``kind`` and ``side`` (e.g.
        :class:`gcs_planner.config.model.AttachmentSpec`), in the scaled tower frame.

    Raises
    ------
    ValueError
        If the file is missing, is not a mesh, or ``height`` is not positive.
    """
    if not height > 0:
        raise ValueError(f"height must be > 0 m, got {height}")
    mesh = _read_mesh(path)
    v = np.array(mesh.vertices, dtype=float)
    v[:, 2] -= v[:, 2].min()
    v *= height / float(v[:, 2].max())
    atts = [Attachment(a.name, tuple(float(c) for c in a.position), a.kind, a.side) for a in attachments]
    lo, hi = v.min(axis=0), v.max(axis=0)
    base = v[v[:, 2] <= 0.05 * height]
    foot = float(np.hypot(base[:, 0], base[:, 1]).max()) if len(base) else 1.0
    dims = (("height", height), ("crossarm_span", float(hi[1] - lo[1])), ("base_width", 2 * foot))
    return TowerModel(
        type=type_name, height=height, members=(),
        attachments=tuple(atts), targets=tuple(_box_targets(lo, hi, height) + _attachment_targets(atts)),
        meshes=(MeshPart(v, np.asarray(mesh.faces, dtype=np.int64), "mesh"),),
        footprint_radius=max(foot, 0.5), dimensions=dims,
        kind="tension" if any(a.side != "both" for a in atts) else "suspension",
    )


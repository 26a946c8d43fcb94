"""Write a scene as a .glb or .stl mesh in the local frame, with a JSON sidecar.

Raw geometry (not inflated): members as cylinders, wires as tubes of their radius (at
least 3 cm so they show), boxes, meshes and the ground. The sidecar
``<path>.json`` gives the frame origin (lat, lon, alt AMSL), the axes convention, the
bounds and the objects, so anyone can check a mission against the same world.

glTF 2.0 is +Y up (spec section 3.4, "Coordinate System and Units"), our frame +Z up:
the .glb puts every mesh under one root node ``enu_to_gltf_y_up`` rotating -90 deg about
X, (x, y, z)_ENU -> (x, z, -y)_glTF, so viewers show the towers standing. The mesh
vertices stay in ENU metres (the sidecar's axes); STL has no node, it stays Z-up.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh

from gcs_planner.fileio import write_atomic
from gcs_planner.scene.parts import Block, Rod, Surface

AXES = "ENU: x east, y north, z up; metres; origin at the site's home point, alt AMSL"
GLTF_ROOT = "enu_to_gltf_y_up"  #: the .glb's root node: ENU (Z up) -> glTF (Y up)
#: -90 deg about X: east stays +x, up becomes +y, north becomes -z (glTF's "forward")
ENU_TO_GLTF = np.array([[1.0, 0.0, 0.0, 0.0],
                        [0.0, 0.0, 1.0, 0.0],
                        [0.0, -1.0, 0.0, 0.0],
                        [0.0, 0.0, 0.0, 1.0]])
MIN_TUBE = 0.03  #: m, thinnest tube drawn for a wire


def rods_mesh(rods: list[Rod], sections: int = 8) -> trimesh.Trimesh:
    """All ``rods`` as closed prisms of ``sections`` sides, built in one vectorised go."""
    a = np.array([r.p0 for r in rods], float)
    b = np.array([r.p1 for r in rods], float)
    rad = np.array([r.radius if r.shape == "cylinder" else max(r.radius, MIN_TUBE) for r in rods])
    u = b - a
    u /= np.maximum(np.linalg.norm(u, axis=1), 1e-12)[:, None]
    helper = np.where(np.abs(u[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(u, helper)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = np.cross(u, e1)
    ang = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    ring = (np.cos(ang)[None, :, None] * e1[:, None] + np.sin(ang)[None, :, None] * e2[:, None]) * rad[:, None, None]
    verts = np.concatenate([a[:, None] + ring, b[:, None] + ring, a[:, None], b[:, None]], axis=1)  # (N, 2k+2, 3)
    k = sections
    i = np.arange(k)
    j = (i + 1) % k
    side = np.concatenate([np.column_stack([i, j, k + j]), np.column_stack([i, k + j, k + i])])
    caps = np.concatenate([np.column_stack([np.full(k, 2 * k), j, i]), np.column_stack([np.full(k, 2 * k + 1), k + i, k + j])])
    local = np.concatenate([side, caps])  # faces of one rod
    per = 2 * k + 2
    faces = (local[None] + per * np.arange(len(rods))[:, None, None]).reshape(-1, 3)
    return trimesh.Trimesh(verts.reshape(-1, 3), faces, process=False)


def _other_mesh(part) -> trimesh.Trimesh | None:
    if isinstance(part, Block):
        lo, hi = np.asarray(part.lo), np.asarray(part.hi)
        return trimesh.creation.box(extents=hi - lo, transform=trimesh.transformations.translation_matrix((lo + hi) / 2))
    if isinstance(part, Surface):
        return trimesh.Trimesh(np.asarray(part.vertices, float), np.asarray(part.faces), process=False)
    return None


def object_meshes(scene) -> dict[str, trimesh.Trimesh]:
    """One mesh per owner (tower id, wire name, "ground", box name)."""
    rods: dict[str, list[Rod]] = {}
    others: dict[str, list[trimesh.Trimesh]] = {}
    for part in scene.parts:
        name = part.owner or part.cls
        if isinstance(part, Rod):
            if np.linalg.norm(np.subtract(part.p1, part.p0)) > 1e-9:
                rods.setdefault(name, []).append(part)
        else:
            mesh = _other_mesh(part)
            if mesh is not None:
                others.setdefault(name, []).append(mesh)
    out = {}
    for name in list(rods) + [n for n in others if n not in rods]:
        meshes = ([rods_mesh(rods[name])] if name in rods else []) + others.get(name, [])
        out[name] = meshes[0] if len(meshes) == 1 else trimesh.util.concatenate(meshes)
    return out


def sidecar(scene, objects: dict[str, trimesh.Trimesh]) -> dict:
    """The JSON-able description of the exported scene."""
    origin = None
    if scene.frame is not None:
        o = scene.frame.origin
        origin = {"lat": o.lat, "lon": o.lon, "alt": o.alt}
    kinds = {c.name: c.kind for c in scene.conductors} | {t.id: "tower" for t in scene.towers}
    return {
        "frame": {"origin": origin, "axes": AXES,
                  "gltf_root": {"node": GLTF_ROOT, "matrix": ENU_TO_GLTF.tolist()}},
        "bounds": {"min": scene.bounds_min.tolist(), "max": scene.bounds_max.tolist()},
        "towers": [
            {"id": t.id, "type": t.model.type, "height": t.model.height, "origin": list(t.origin), "yaw_rad": t.yaw}
            for t in scene.towers
        ],
        "objects": [
            {"name": n, "kind": kinds.get(n, n if n == "ground" else "obstacle"),
             "triangles": int(len(m.faces)), "bounds": m.bounds.tolist()}
            for n, m in objects.items()
        ],
    }


def export_scene(scene, path: str | Path) -> Path:
    """Write ``path`` (.glb or .stl) and ``<path>.json``; returns the sidecar's path.

    Raises
    ------
    ValueError
        If the suffix is neither .glb nor .stl.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".glb", ".stl"):
        raise ValueError(f"{path}: export format must be .glb or .stl, got {suffix or 'none'!r}")
    objects = object_meshes(scene)
    if suffix == ".glb":
        tm = trimesh.Scene()
        tm.graph.update(frame_from=tm.graph.base_frame, frame_to=GLTF_ROOT, matrix=ENU_TO_GLTF)
        for name, mesh in objects.items():
            tm.add_geometry(mesh, node_name=name, geom_name=name, parent_node_name=GLTF_ROOT)
        data = tm.export(file_type="glb")
    else:
        data = trimesh.util.concatenate(list(objects.values())).export(file_type="stl")
    write_atomic(path, data)
    side = path.with_name(path.name + ".json")
    write_atomic(side, json.dumps(sidecar(scene, objects), indent=2).encode())
    return side

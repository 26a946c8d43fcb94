"""What the route planner needs of a site's scene, in flight order.

:func:`site_view` builds the FCL scene (:func:`gcs_planner.scene.world.build_scene`) and
reads from it the placed towers (in line order: the towers of each line in turn,
then any tower on no line), the ground, the bounds and the highest conductor point
around every crossing, so the routing code sees plain numbers and a checker.

Crossings (see :mod:`gcs_planner.routing.stitch`): index 0 is the take-off toward the first
tower (the wires of the first tower's span), index i the span from tower i - 1 to
tower i (its conductors, ground wires and the jumpers of its end towers).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from gcs_planner.config import Site
from gcs_planner.geo import LocalFrame
from gcs_planner.planning.simplify import simplify
from gcs_planner.scene import build_scene
from gcs_planner.towers.model import TowerModel
from gcs_planner.types import CollisionChecker, Points


@dataclass(frozen=True)
class TowerView:
    """One placed tower."""

    id: str
    model: TowerModel
    to_world: Callable[[Points], Points]
    heading: float  #: deg cw from north
    xy: tuple[float, float]
    top_z: float  #: ENU z of the top


@dataclass(frozen=True)
class SiteView:
    """The scene as the router sees it."""

    frame: LocalFrame
    checker: CollisionChecker
    towers: tuple[TowerView, ...]
    ground_z: Callable  #: (x, y) -> ENU z of the ground; scalars or arrays
    bounds_min: tuple[float, float, float]
    bounds_max: tuple[float, float, float]
    floor_z: float  #: lowest ground z in the bounds
    conductor_tops: tuple[float | None, ...]
    simplify: Callable | None = None
    scene: Any = None


def flight_order(site: Site) -> list[str]:
    """Tower ids in line order, then the towers on no line, each once."""
    order: list[str] = []
    for line in site.lines:
        order.extend(t for t in line.towers if t not in order)
    order.extend(t.id for t in site.towers if t.id not in order)
    return order


def site_view(site: Site) -> SiteView:
    """Build the scene of ``site`` and read what routing needs from it."""
    scene = build_scene(site)
    placed = {_placed_id(p, i, site): p for i, p in enumerate(scene.towers)}
    towers = tuple(_tower_view(placed[tid], site.tower(tid)) for tid in flight_order(site))
    ground = scene.ground_z
    lo, hi = np.asarray(scene.bounds_min, float), np.asarray(scene.bounds_max, float)
    return SiteView(
        frame=scene.frame,
        checker=scene,
        towers=towers,
        ground_z=ground,  # takes scalars or arrays
        bounds_min=tuple(float(v) for v in lo),
        bounds_max=tuple(float(v) for v in hi),
        floor_z=min(float(ground(*t.xy)) for t in towers) if towers else 0.0,
        conductor_tops=_conductor_tops(scene, towers),
        simplify=simplify,
        scene=scene,
    )


def _placed_id(placed: Any, index: int, site: Site) -> str:
    for attr in ("id", "tower_id"):
        if isinstance(getattr(placed, attr, None), str):
            return getattr(placed, attr)
    spec = getattr(placed, "spec", None)
    return spec.id if spec is not None else site.towers[index].id


def _tower_view(placed: Any, spec: Any) -> TowerView:
    origin = np.asarray(placed.origin, float)
    return TowerView(
        id=spec.id,
        model=placed.model,
        to_world=lambda pts, p=placed: np.asarray(p.to_world(np.asarray(pts, float)), float),
        heading=float(spec.heading),
        xy=(float(origin[0]), float(origin[1])),
        top_z=float(origin[2] + placed.model.height),
    )


def _conductor_tops(scene: Any, towers: tuple[TowerView, ...]) -> tuple[float | None, ...]:
    """Highest wire z at each crossing (see the module docstring).

    Jumpers of a tension tower count for both its spans (their ends are that tower).
    """
    spans = [_highest(scene, a, b) for a, b in zip(towers[:-1], towers[1:])]
    tops: list[float | None] = [_max(spans[:1])]
    tops.extend(spans)
    return tuple(tops)


def _highest(scene: Any, a: TowerView, b: TowerView) -> float | None:
    """Highest point of every wire (conductors, ground wires, jumpers) of span a-b."""
    ends = {a.id, b.id}
    zs = [float(np.max(np.asarray(c.points)[:, 2])) for c in scene.conductors
          if {c.from_tower, c.to_tower} <= ends and len(c.points)]
    return max(zs) if zs else None


def _max(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return max(vals) if vals else None

"""The obstacle world: towers, conductors, ground and bounds as FCL objects, built from a site.

Public API: :class:`Scene` and its plain parts (:mod:`.world`, :mod:`.parts`), the builders
:func:`build_scene` and :func:`scene_from_scenario` (:mod:`.build`, from towers placed at their
GPS poses, catenary conductors (:mod:`.catenary`) and the terrain (:mod:`.terrain`)), and the
export to .glb / .stl (:mod:`.export`). :mod:`.sweep` is the vectorised capsule sweep behind
:meth:`Scene.segments_free`. Only :mod:`.world` imports FCL.
"""

from gcs_planner.scene.build import (
    build_scene,
    line_conductors,
    place_site_towers,
    scene_from_scenario,
)
from gcs_planner.scene.parts import (
    Block,
    Conductor,
    PlacedTower,
    QueryCounters,
    Rod,
    Surface,
)
from gcs_planner.scene.world import BATCH_MIN_ROWS, Scene, batch_min_rows

__all__ = [
    "BATCH_MIN_ROWS",
    "Block",
    "Conductor",
    "PlacedTower",
    "QueryCounters",
    "Rod",
    "Scene",
    "Surface",
    "batch_min_rows",
    "build_scene",
    "line_conductors",
    "place_site_towers",
    "scene_from_scenario",
]

"""The obstacle world as FCL objects, and the collision queries planners ask.

This is the only module that imports :mod:`fcl`. A :class:`Scene` holds two
broad-phase managers (DynamicAABBTreeCollisionManager) over the same primitives:

- the **inflated** one answers :meth:`Scene.point_free` and :meth:`Scene.segment_free`:
  every obstacle is grown at build time by its class's safety margin (towers:
  ``SafetySpec.tower_margin``, conductors: the voltage class's clearance, ground:
  ``ground_clearance``), so a query only tests the vehicle's own radius against it;
- the **raw** one answers :meth:`Scene.clearance`, the true distance to the nearest
  obstacle surface (FCL distance with nearest points).

The swept vehicle along a tree edge p -> q (the article's cylinder of the UAV's largest
dimension) is modelled as a **capsule** of ``radius`` around the segment: it contains
that cylinder and the vehicle at both end points, so the check is conservative.
Points outside the workspace bounds are never free (the bounds constrain the vehicle's
centre). Builders from a site or scenario live in :mod:`gcs_planner.scene.build`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import fcl
import numpy as np

from gcs_planner import interrupts
from gcs_planner.scene.parts import (  # noqa: F401 - PlacedTower, Conductor re-exported
    Block,
    Conductor,
    PlacedTower,
    QueryCounters,
    Rod,
    Surface,
    winding_numbers,
)
from gcs_planner.scene.query_shapes import QueryShapes
from gcs_planner.scene.sweep.sweeper import BatchSweeper
from gcs_planner.types import Points, Vec3

_PROBE = 1e-6  #: m, radius of the sphere that stands for a point in distance queries
#: (obstacles from, rows from which segments_free uses the batch sweeper): where the
#: per-row FCL loop and the sweeper cost the same, measured with tools/bench_sweep.py
#: (26-40 rows among 3 boxes, where each FCL query is cheap; 10-15 on a tower; 16-20 on
#: a line site, where the sweeper's ground and chunk tests add a fixed cost)
BATCH_MIN_ROWS = ((0, 40), (20, 12), (1000, 20))
#: m, radius of the capsule that stands for a line of sight (:meth:`Scene.sight_blockers`)
SIGHT_RADIUS = 0.005
#: contacts collected per line of sight: enough for every primitive it can cross
#: (a ground mesh reports one contact per triangle touched)
SIGHT_MAX_CONTACTS = 10_000


def batch_min_rows(n_parts: int) -> int:
    """Rows from which :meth:`Scene.segments_free` batches, in a scene of ``n_parts``."""
    return next(rows for parts, rows in reversed(BATCH_MIN_ROWS) if n_parts >= parts)


def _axis_quat(d: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) turning +z onto the unit vector ``d``."""
    w = 1.0 + d[2]
    if w < 1e-9:
        return np.array([0.0, 1.0, 0.0, 0.0])
    q = np.array([w, -d[1], d[0], 0.0])
    return q / math.sqrt(q @ q)


def _rod_geometry(p0, p1, radius: float, capsule: bool):
    a, b = np.asarray(p0, float), np.asarray(p1, float)
    d = b - a
    length = float(np.linalg.norm(d))
    if length < 1e-9:
        return fcl.Sphere(radius), fcl.Transform(a)
    geom = fcl.Capsule(radius, length) if capsule else fcl.Cylinder(radius, length)
    return geom, fcl.Transform(_axis_quat(d / length), (a + b) / 2)


def _box_geometry(lo, hi, margin: float):
    lo, hi = np.asarray(lo, float) - margin, np.asarray(hi, float) + margin
    return fcl.Box(*(hi - lo)), fcl.Transform((lo + hi) / 2)


def _mesh_geometry(vertices: np.ndarray, faces: np.ndarray):
    bvh = fcl.BVHModel()
    bvh.beginModel(len(vertices), len(faces))
    bvh.addSubModel(np.asarray(vertices, float), np.asarray(faces, np.int64))
    bvh.endModel()
    return bvh, fcl.Transform()


def _fcl_object(part: Rod | Block | Surface, inflated: bool):
    """(geometry, collision object) of a primitive, raw or grown by its margin."""
    if isinstance(part, Rod):
        grow = part.margin if inflated else 0.0
        capsule = inflated or part.shape == "capsule"
        geom, tf = _rod_geometry(part.p0, part.p1, part.radius + grow, capsule)
    elif isinstance(part, Block):
        geom, tf = _box_geometry(part.lo, part.hi, part.margin if inflated else 0.0)
    elif part.convex and inflated:
        # a solid for GJK, so a query wholly inside still collides (FCL's Convex
        # distances are inexact, hence the raw twin stays a BVH mesh for clearance)
        faces = np.asarray(part.faces, np.int64)
        flat = np.column_stack([np.full(len(faces), 3), faces]).ravel()
        geom, tf = fcl.Convex(part.inflated_vertices(), len(faces), flat), fcl.Transform()
    else:
        verts = part.inflated_vertices() if inflated else part.vertices
        geom, tf = _mesh_geometry(verts, part.faces)
    return geom, fcl.CollisionObject(geom, tf)


class _Hit:
    """Mutable flag the broad-phase callback sets (one per scene, reused)."""

    __slots__ = ("hit",)

    def __init__(self) -> None:
        self.hit = False


def _first_contact_callback(request):
    """A broad-phase callback that stops at the first narrow-phase contact."""
    collide, result = fcl.collide, fcl.CollisionResult

    def callback(o1, o2, flag: _Hit) -> bool:
        if flag.hit:
            return True
        if collide(o1, o2, request, result()):
            flag.hit = True
        return flag.hit

    return callback


def _solid(part: Surface):
    """(aabb lo, aabb hi, triangles) of a mesh obstacle's inflated volume."""
    tris = part.inflated_vertices()[np.asarray(part.faces)]
    flat = tris.reshape(-1, 3)
    return flat.min(axis=0), flat.max(axis=0), tris


def _floats(p):
    """x, y, z of a point as plain numbers (fast for numpy arrays, lists, tuples)."""
    return p.tolist() if isinstance(p, np.ndarray) else p


def _collision_manager(parts, inflated: bool, owners: dict | None = None):
    pairs = [_fcl_object(part, inflated) for part in parts]
    objs = [obj for _, obj in pairs]
    mgr = fcl.DynamicAABBTreeCollisionManager()
    if objs:
        mgr.registerObjects(objs)
    mgr.setup()
    if owners is not None:
        # distance results name the FCL geometry: map it back to its primitive
        owners.update({id(geom): part for (geom, _), part in zip(pairs, parts)})
    return mgr, pairs


def _far_point(res, p) -> np.ndarray:
    """Of the two nearest points FCL returns, the one on the obstacle (not the probe)."""
    a, b = (np.asarray(x, float) for x in res.nearest_points)
    pa, pb = np.linalg.norm(a - p), np.linalg.norm(b - p)
    return b if pb >= pa else a


class Scene:
    """Obstacles, workspace bounds and the collision queries (local ENU metres).

    Implements :class:`gcs_planner.types.CollisionChecker`. Build one with
    :func:`gcs_planner.scene.build.build_scene` (a site),
    :func:`gcs_planner.scene.build.scene_from_scenario` or :meth:`from_parts`.
    """

    def __init__(
        self, parts: Sequence[Rod | Block | Surface], bounds_min, bounds_max, *,
        frame=None, towers: Sequence[PlacedTower] = (), conductors: Sequence[Conductor] = (),
        terrain=None, clearance_parts: Sequence[Rod | Block | Surface] | None = None,
        ground_grid=None, ground_margin: float = 0.0,
    ) -> None:
        self.parts = tuple(parts)
        self.bounds_min = np.asarray(bounds_min, float)
        self.bounds_max = np.asarray(bounds_max, float)
        if np.any(self.bounds_max <= self.bounds_min):
            raise ValueError("bounds_max must exceed bounds_min on every axis")
        self.frame = frame
        self.towers = tuple(towers)
        self.conductors = tuple(conductors)
        self.terrain = terrain
        self.counters = QueryCounters()
        # FCL meshes are hollow surfaces: a query wholly under the ground or inside a
        # custom tower mesh touches no triangle, so such points are tested directly
        self._ground = ground_grid
        self._ground_margin = float(ground_margin)
        self._solids = [_solid(p) for p in self.parts
                        if isinstance(p, Surface) and p.cls != "ground" and not p.convex]
        self._point_tests = self._ground is not None or bool(self._solids)
        self._lo = tuple(float(v) for v in self.bounds_min)
        self._hi = tuple(float(v) for v in self.bounds_max)
        self._inflated = _collision_manager(self.parts, inflated=True)
        raw = self.parts if clearance_parts is None else tuple(clearance_parts)
        self._raw_owner: dict[int, Rod | Block | Surface] = {}
        self._raw = _collision_manager(raw, inflated=False, owners=self._raw_owner)
        self._shapes = QueryShapes()
        self._probe = fcl.CollisionObject(fcl.Sphere(_PROBE), fcl.Transform())
        self._request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)
        self._flag = _Hit()
        self._callback = _first_contact_callback(self._request)
        self._batch = None  # the BatchSweeper, built on the first wide segments_free

    def _point_blocked(self, x: float, y: float, z: float) -> bool:
        """True if (x, y, z) is under the inflated ground or inside a solid mesh."""
        g = self._ground
        if g is not None and z < g.z_at(x, y) + self._ground_margin:
            return True
        for lo, hi, tris in self._solids:
            if lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] and lo[2] <= z <= hi[2]:
                if winding_numbers(tris, np.array([[x, y, z]]))[0] > 0.5:
                    return True
        return False

    @classmethod
    def from_parts(
        cls, parts: Iterable[Rod | Block | Surface], bounds_min=(-1e4, -1e4, -1e4),
        bounds_max=(1e4, 1e4, 1e4),
    ) -> Scene:
        """A scene of the given primitives only (tests, custom worlds)."""
        return cls(tuple(parts), bounds_min, bounds_max)

    def export(self, path) -> None:
        """Write the scene as .glb or .stl plus a ``<path>.json`` sidecar (local frame).

        See :func:`gcs_planner.scene.export.export_scene`.
        """
        from gcs_planner.scene.export import export_scene  # trimesh, imported on use

        export_scene(self, path)

    # --- what is in it ---------------------------------------------------------------

    def tower(self, tower_id: str) -> PlacedTower:
        """The placed tower with this id (KeyError if none)."""
        for t in self.towers:
            if t.id == tower_id:
                return t
        raise KeyError(tower_id)

    def highest_conductor_between(self, tower_a: str, tower_b: str) -> float:
        """Highest point (m, ENU z) of the wires spanning towers ``a`` and ``b``.

        Raises KeyError when no wire runs between them.
        """
        pair = {tower_a, tower_b}
        zs = [float(c.points[:, 2].max()) for c in self.conductors
              if c.kind != "jumper" and {c.from_tower, c.to_tower} == pair]
        if not zs:
            raise KeyError(f"no conductor between {tower_a!r} and {tower_b!r}")
        return max(zs)

    # --- bounds ---------------------------------------------------------------------

    @property
    def ground_margin(self) -> float:
        """Metres above the ground grid a point must be to be free (the point test's)."""
        return self._ground_margin

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(bounds_min, bounds_max) of the workspace."""
        return self.bounds_min, self.bounds_max

    def in_bounds(self, p: Vec3) -> bool:
        """True if ``p`` lies inside the workspace bounds (faces included)."""
        lo, hi = self._lo, self._hi
        return (lo[0] <= p[0] <= hi[0]) and (lo[1] <= p[1] <= hi[1]) and (lo[2] <= p[2] <= hi[2])

    def ground_z(self, x, y):
        """Ground height (m) at (x, y); 0 when the scene has no terrain."""
        if self.terrain is None:
            return 0.0 if np.ndim(x) == 0 else np.zeros(np.shape(x))
        return self.terrain.ground_z(x, y)

    # --- collision queries ----------------------------------------------------------

    def _collides(self, obj) -> bool:
        flag = self._flag
        flag.hit = False
        before = interrupts.received
        self._inflated[0].collide(obj, flag, self._callback)
        if interrupts.received != before:  # a Ctrl-C inside the callback, swallowed by Cython
            interrupts.check(before)
        return flag.hit

    def point_free(self, p: Vec3, radius: float) -> bool:
        """True if a ball of ``radius`` at ``p`` is inside the bounds and touches no
        inflated obstacle."""
        self.counters.points += 1
        x, y, z = _floats(p)
        lo, hi = self._lo, self._hi
        if not (lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] and lo[2] <= z <= hi[2]):
            return False
        if self._point_tests and self._point_blocked(x, y, z):
            self.counters.collisions += 1
            return False
        hit = self._collides(self._shapes.sphere(x, y, z, max(float(radius), 1e-6)))
        self.counters.collisions += hit
        return not hit

    def segment_free(self, p: Vec3, q: Vec3, radius: float) -> bool:
        """True if the capsule of ``radius`` around p -> q is inside the bounds (its
        axis) and touches no inflated obstacle."""
        # hot path (tens of thousands of calls per plan): plain floats, one reused
        # capsule whose size and pose are updated in place
        self.counters.segments += 1
        px, py, pz = _floats(p)
        qx, qy, qz = _floats(q)
        lo, hi = self._lo, self._hi
        if not (lo[0] <= px <= hi[0] and lo[1] <= py <= hi[1] and lo[2] <= pz <= hi[2]
                and lo[0] <= qx <= hi[0] and lo[1] <= qy <= hi[1] and lo[2] <= qz <= hi[2]):
            return False
        if self._point_tests and (self._point_blocked(px, py, pz) or self._point_blocked(qx, qy, qz)):
            self.counters.collisions += 1
            return False
        dx, dy, dz = qx - px, qy - py, qz - pz
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        if length < 1e-9:
            self.counters.points -= 1  # counted as a segment query
            return self.point_free((px, py, pz), radius)
        obj = self._shapes.capsule(px, py, pz, dx, dy, dz, length, max(float(radius), 1e-6))
        hit = self._collides(obj)
        self.counters.collisions += hit
        return not hit

    def segment_free_exhaustive(self, p: Vec3, q: Vec3, radius: float) -> bool:
        """:meth:`segment_free` without the broad phase: the query against every object.

        A slow reference for tests and benchmarks; not counted.
        """
        if not (self.in_bounds(p) and self.in_bounds(q)):
            return False
        if self._point_blocked(*_floats(np.asarray(p, float))) or self._point_blocked(*_floats(np.asarray(q, float))):
            return False
        a = np.asarray(p, float)
        d = np.asarray(q, float) - a
        length = max(math.sqrt(d @ d), 1e-9)
        geom = fcl.Capsule(max(float(radius), 1e-6), length)
        obj = fcl.CollisionObject(geom, fcl.Transform(_axis_quat(d / length), a + 0.5 * d))
        return not any(fcl.collide(obj, o, self._request, fcl.CollisionResult()) for _, o in self._inflated[1])

    def segments_free(self, P: Points, Q: Points, radius: float) -> np.ndarray:
        """Vectorised :meth:`segment_free` over rows of ``P`` and ``Q``: bool (N,).

        The same answers and counters as calling :meth:`segment_free` on each row.
        From :func:`batch_min_rows` rows on, :class:`gcs_planner.scene.sweep.sweeper.BatchSweeper`
        answers in a few numpy calls (closed-form distances; FCL only near contact
        and for meshes); below that the per-row FCL loop is cheaper.
        """
        P, Q = np.asarray(P, float).reshape(-1, 3), np.asarray(Q, float).reshape(-1, 3)
        if len(P) < batch_min_rows(len(self.parts)):  # looked up per call: tools/bench_sweep.py swaps it
            return np.fromiter((self.segment_free(p, q, radius) for p, q in zip(P.tolist(), Q.tolist())),
                               bool, len(P))
        free, inside = self.batch_sweeper.segments_free(P, Q, radius)
        self.counters.segments += len(P)
        self.counters.collisions += int(np.count_nonzero(inside & ~free))
        return free

    def points_free(self, P: Points, radius: float) -> np.ndarray:
        """Vectorised :meth:`point_free` over rows of ``P``: bool (N,).

        From :func:`batch_min_rows` rows on, zero-length sweeps of the batch sweeper (a
        capsule of no length is the ball; measured: the same answers as the FCL loop on
        5000 random points around a tower, 6.7x faster); below that the FCL loop.
        """
        P = np.asarray(P, float).reshape(-1, 3)
        if len(P) < batch_min_rows(len(self.parts)):
            return np.fromiter((self.point_free(p, radius) for p in P.tolist()), bool, len(P))
        free, inside = self.batch_sweeper.segments_free(P, P, radius)
        self.counters.points += len(P)
        self.counters.collisions += int(np.count_nonzero(inside & ~free))
        return free

    @property
    def batch_sweeper(self):
        """The scene's :class:`gcs_planner.scene.sweep.sweeper.BatchSweeper` (built on first use)."""
        sweeper = self._batch
        if sweeper is None:
            sweeper = self._batch = BatchSweeper(
                self.parts, self.bounds_min, self.bounds_max, self._sweep_hits,
                ground=self._ground, ground_margin=self._ground_margin, solids=self._solids)
        return sweeper

    def _sweep_hits(self, p, q, radius: float, parts: Sequence[int]) -> bool:
        """True if the query :meth:`segment_free` would pose for p -> q (a capsule, or
        the sphere of :meth:`point_free` when p = q) touches one of these inflated
        parts (indices into ``parts``): the batch sweeper's FCL fallback, one pair at a
        time in the manager's argument order (scene object first)."""
        px, py, pz = p
        dx, dy, dz = q[0] - px, q[1] - py, q[2] - pz
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        r = max(float(radius), 1e-6)
        if length < 1e-9:
            obj = self._shapes.sphere(px, py, pz, r)
        else:
            obj = self._shapes.capsule(px, py, pz, dx, dy, dz, length, r)
        objs, request = self._inflated[1], self._request
        return any(fcl.collide(objs[k][1], obj, request, fcl.CollisionResult()) for k in parts)

    def path_free(self, points: Points, radius: float) -> bool:
        """True if every segment of the polyline ``points`` is free."""
        pts = np.asarray(points, float)
        return all(self.segment_free(pts[i], pts[i + 1], radius) for i in range(len(pts) - 1))

    # --- distances ------------------------------------------------------------------

    def nearest_obstacle(self, p: Vec3) -> tuple[float, np.ndarray | None, object | None]:
        """(distance, nearest obstacle point, primitive) for ``p`` against raw obstacles.

        Distance 0 when ``p`` is inside an obstacle; (inf, None, None) in an empty scene.
        """
        self.counters.clearances += 1
        mgr, objs = self._raw
        if not objs:
            return math.inf, None, None
        self._probe.setTranslation(np.asarray(p, float))
        data = fcl.DistanceData(fcl.DistanceRequest(enable_nearest_points=True))
        before = interrupts.received
        mgr.distance(self._probe, data, fcl.defaultDistanceCallback)
        if interrupts.received != before:
            interrupts.check(before)
        res = data.result
        dist = max(float(res.min_distance) + _PROBE, 0.0)
        if dist == 0.0 or res.nearest_points[0] is None:
            near = np.asarray(p, float) if dist == 0.0 else None
        else:
            near = _far_point(res, p)
        return dist, near, self._owner_of(res)

    def _owner_of(self, res):
        for geom in (res.o1, res.o2):
            part = self._raw_owner.get(id(geom))
            if part is not None:
                return part
        return None

    def clearance(self, p: Vec3) -> float:
        """Distance (m) from ``p`` to the nearest raw (not inflated) obstacle surface."""
        return self.nearest_obstacle(p)[0]

    def clearances(self, points: Points) -> np.ndarray:
        """:meth:`clearance` for each row of ``points``."""
        return np.array([self.clearance(p) for p in np.asarray(points, float)])

    # --- lines of sight ---------------------------------------------------------------

    def sight_blockers(self, p: Vec3, q: Vec3, radius: float = SIGHT_RADIUS) -> tuple:
        """The raw (not inflated) obstacles the line of sight p -> q passes through.

        The line is a capsule of ``radius`` (a thin ray; FCL has no ray shape), tested
        against the raw primitives: tower members and insulators as their cylinders,
        wires as their sampled capsules, the ground as its mesh. Returns the primitives
        touched (:class:`Rod`, :class:`Block` or :class:`Surface`), nearest-to-``p``
        order not guaranteed; () when the line is clear.
        """
        mgr, objs = self._raw
        a, b = np.asarray(p, float), np.asarray(q, float)
        d = b - a
        length = float(np.linalg.norm(d))
        if not objs or length < 1e-9:
            return ()
        line = fcl.CollisionObject(fcl.Capsule(max(float(radius), 1e-6), length),
                                   fcl.Transform(_axis_quat(d / length), a + 0.5 * d))
        request = fcl.CollisionRequest(num_max_contacts=SIGHT_MAX_CONTACTS, enable_contact=True)
        data = fcl.CollisionData(request=request)
        before = interrupts.received
        mgr.collide(line, data, fcl.defaultCollisionCallback)
        if interrupts.received != before:
            interrupts.check(before)
        hit: dict[int, object] = {}
        for contact in data.result.contacts:
            part = self._owner_of(contact)
            if part is not None:
                hit.setdefault(id(part), part)
        return tuple(hit.values())

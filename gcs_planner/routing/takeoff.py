"""Where the vehicle takes off when the site file gives no ``home``.

The site loader puts a missing ``home`` at the base of the first tower, which is inside
the tower's steel. In that case (home exactly at the first tower's base) the take-off
spot is chosen next to that tower: the nearest point, on rings of
:data:`RING_STEP` m up to :data:`MAX_RADIUS` m around the base and every
:data:`BEARING_STEP` degrees (starting across the line, to the right), whose vertical
climb from the ground clearance to :data:`CLIMB_ABOVE_TOP` m over the tower top is free.
The site's home moves there (same ground altitude as the scene's ground there), so the
local frame, the mission's home and the physical take-off spot agree; the run reports
it as a warning. An explicit ``home`` is never moved: when its climb is blocked,
planning fails (``takeoff: start at home ... inside an obstacle``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from gcs_planner.config import Site
from gcs_planner.geo import GeoPoint, heading_vector
from gcs_planner.routing.site_scene import SiteView
from gcs_planner.routing.stitch import liftoff_point

RING_STEP = 5.0  #: m between candidate rings
MAX_RADIUS = 100.0  #: m, farthest candidate
BEARING_STEP = 15.0  #: deg between candidates on a ring
CLIMB_ABOVE_TOP = 10.0  #: m over the tower top the take-off column must be free to


def home_is_default(site: Site) -> bool:
    """True when ``home`` is the first tower's base (the loader's default)."""
    if not site.towers:
        return False
    t = site.towers[0]
    h = site.home
    return (h.lat, h.lon, h.alt) == (t.lat, t.lon, t.ground_alt)


def column_free(view: SiteView, site: Site, x: float, y: float, top_z: float) -> bool:
    """True if a vertical climb at (x, y) from just over the ground to ``top_z`` is free."""
    r = site.uav.radius
    low = liftoff_point(view.checker, x, y, view.ground_z(x, y), r, site.safety.ground_clearance)
    if low is None:
        return False
    high = np.array([x, y, max(top_z, low[2])])
    return bool(view.checker.segment_free(low, high, r))


def find_takeoff_spot(view: SiteView, site: Site) -> tuple[float, float] | None:
    """The nearest free take-off column around the first tower (ENU x, y), or None."""
    tower = next(t for t in view.towers if t.id == site.towers[0].id)
    top = tower.top_z + CLIMB_ABOVE_TOP
    across = heading_vector(site.towers[0].heading + 90.0)
    base = math.degrees(math.atan2(across[0], across[1]))
    for radius in np.arange(RING_STEP, MAX_RADIUS + 1e-9, RING_STEP):
        for k in range(int(360 / BEARING_STEP)):
            b = math.radians(base + k * BEARING_STEP)
            x, y = tower.xy[0] + radius * math.sin(b), tower.xy[1] + radius * math.cos(b)
            if column_free(view, site, x, y, top):
                return round(x, 3), round(y, 3)
    return None


def with_takeoff_spot(site: Site, view: SiteView) -> tuple[Site, str | None]:
    """``site`` with its default home moved to a free take-off spot, and the warning."""
    if not home_is_default(site):
        return site, None
    tower = next(t for t in view.towers if t.id == site.towers[0].id)
    if column_free(view, site, tower.xy[0], tower.xy[1], tower.top_z + CLIMB_ABOVE_TOP):
        return site, None
    spot = find_takeoff_spot(view, site)
    if spot is None:
        return site, None  # routing reports the blocked start
    ground = view.ground_z(*spot)
    g = view.frame.to_geodetic(np.array([spot[0], spot[1], ground]))
    home = GeoPoint(round(g.lat, 7), round(g.lon, 7), round(g.alt, 2))
    dist = math.hypot(spot[0] - tower.xy[0], spot[1] - tower.xy[1])
    msg = (f"home: no home given; taking off {dist:.0f} m from {tower.id} at "
           f"({home.lat:.7f}, {home.lon:.7f}), clear of the tower")
    return replace(site, home=home), msg

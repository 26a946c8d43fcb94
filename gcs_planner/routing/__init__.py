"""From a site's towers to a checked inspection route: viewpoints, order, legs, corridor.

Public API (import from the module): :class:`.route.Route` and its parts (the value the
mission builder consumes); :func:`.viewpoints.tower_viewpoints` (the photo points of a
tower); :func:`.stitch.plan_route` (order, legs, re-check, corridor: a
:class:`.stitch.RoutePlan`); :func:`.check.recheck` and :func:`.check.check_path` (the one
dense re-check of a path); :func:`.site_scene.site_view` (what the route needs of a site's
scene); :func:`.takeoff.find_takeoff_spot` (where to take off when the site gives no home).
"""

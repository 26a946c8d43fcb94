"""Imports every planner module so that each registers its names (see base.get_planner)."""

from gcs_planner.planning import batch, bridge, connect, layered, reach, rrt, wide  # noqa: F401

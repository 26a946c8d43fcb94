"""gcs-planner: UAV inspection missions around power transmission towers.

Data flow: site YAML -> :mod:`config` -> :mod:`scene` (FCL) -> :mod:`planning`
-> :mod:`inspection` route -> :mod:`mission` items and files -> :mod:`link`
(upload, verify, fly) -> telemetry and :mod:`analysis`.
"""

__version__ = "0.1.0"

"""Mission items, autopilot flavours, fence and rally, and mission file formats.

Pure: nothing here opens a socket (that is :mod:`gcs_planner.link`).
"""

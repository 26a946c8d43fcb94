"""The built-in simulated quadrotor: dynamics, control, and a MAVLink vehicle server.

Never imports :mod:`gcs_planner.link`: the vehicle must work with any client.
"""

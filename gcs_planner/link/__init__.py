"""MAVLink ground-station side: connections, mission protocol client, flight, telemetry.

Only this package imports pymavlink's connection layer or mavsdk on the client side.
"""

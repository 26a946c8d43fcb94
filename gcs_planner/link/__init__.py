"""MAVLink ground-station side: connections, mission protocol client, flight, telemetry.

Only this package imports pymavlink's connection layer or mavsdk on the client side.

- :mod:`.connection`   ``connect(url, LinkOptions) -> VehicleLink`` (heartbeat, flavour,
  MAVLink 2 signing, .tlog, receive thread with subscriptions)
- :mod:`.mission_client`  ``MissionClient(link).upload / download / clear / set_current``
- :mod:`.verify`       ``upload_verified(transport, items, autopilot, mission_type)``
- :mod:`.mavsdk_backend`  ``MavsdkMissionTransport(url)``: the same through MAVSDK MissionRaw
- :mod:`.results`      MAV_MISSION_RESULT messages, ``TransferReport``, ``TransferTimeout``
- :mod:`.commands`     COMMAND_LONG with retries, modes per firmware, arming
- :mod:`.flight`       ``MissionFlight(link, mission).fly() -> FlightResult``
- :mod:`.telemetry`    ``CsvRecorder`` and ``read_track(tlog, home)``
- :mod:`.session`, :mod:`.fly_run`, :mod:`.download`  what the CLI commands do
- :mod:`.relay`        ``LossyRelay``: seeded lossy UDP relay for tests and benchmarks
"""

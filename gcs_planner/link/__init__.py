"""MAVLink ground-station side, split by capability as MAVSDK is: connection, mission
transfer, action, telemetry, plus the pre-flight checks ``fly`` runs.

Only this package imports pymavlink's connection layer or mavsdk on the client side; it
moves MAVLink and nothing else (planning, reports and tracks are :mod:`gcs_planner.app`).

- :mod:`.connection`   ``connect(url, LinkOptions) -> VehicleLink`` (pymavlink's URL
  meanings, heartbeat, flavour, MAVLink 2 signing, .tlog, receive thread with
  subscriptions, one receive path: pymavlink's parser); :mod:`.dialect` (MAVLink 2 framing)
- :mod:`.transfer`     the mission protocol: ``MissionClient(link).upload / download /
  clear``, ``upload_verified``, the read-back after a failure, ``TransferReport`` and
  ``TransferRefused(result=MissionResult...)``
- :mod:`.transport`    ``open_transport(LinkSettings)``: our client or MAVSDK MissionRaw
  (:mod:`.mavsdk_backend`), and ``upload_mission`` (mission, fence, rally)
- :mod:`.action`       COMMAND_LONG with retries, modes per firmware, arming
- :mod:`.params`       parameter read / set with read-back
- :mod:`.flight`       ``MissionFlight(link, mission).fly() -> FlightResult``, by parts:
  :mod:`.launch` (ready, arm, start), :mod:`.flight_monitor` (in the air),
  :mod:`.flight_interrupt` (Ctrl-C), :mod:`.crew_log` (what the crew is told), sharing
  :mod:`.flight_state`; :mod:`.flight_types` (options, outcome, result); :mod:`.remaining`
- :mod:`.streams`      ``StreamKeeper``: telemetry asked for until it arrives; the link's loss
- :mod:`.others`       other ground stations on the link, ``check_not_busy`` (--take-over)
- :mod:`.telemetry`    ``CsvRecorder`` and ``read_flight_log(tlog, home)`` / ``read_track``
- the tlog's readers, all through :mod:`.tlog` (the vehicle's messages, the autopilot's
  armed state): :mod:`.telemetry` (track, photos), :mod:`.position_log` (wall clock, fleet),
  :mod:`.battery_log` (battery and motion, also from a dataflash .BIN: ``calibrate``)
- pre-flight: :mod:`.home_check`, :mod:`.fence`, :mod:`.camera_check`,
  :mod:`.mount_check`, :mod:`.preflight` (battery, GCS failsafe)
- :mod:`.relay`        ``LossyRelay``: seeded lossy UDP relay for tests and benchmarks;
  ``UdpHub``: one vehicle, several stations, each leg with its own loss
"""

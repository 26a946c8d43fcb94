"""The same upload / download / clear through MAVSDK-Python's MissionRaw (``--backend mavsdk``).

MAVSDK 4.1's native binding (ctypes over libcmavsdk, synchronous calls) runs its own
MAVLink stack, so this backend opens its own connection to the vehicle: use it instead
of, not alongside, a :class:`~gcs_planner.link.connection.VehicleLink` on a UDP port
the vehicle answers only once. MAVSDK does its own retries and timeouts; its result
codes are mapped to :class:`LinkError` messages. MAVLink signing is not available
through this binding: a signing key with this backend is an error.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

from gcs_planner.errors import LinkError
from gcs_planner.autopilot import Autopilot
from gcs_planner.link.connection import device_string
from gcs_planner.link.transfer.results import Backend, TransferReport, TransferTimeout
from gcs_planner.mission.items import MissionItem, MissionType


#: the longest single wait of :func:`first_autopilot`: how late a missed discovery is seen
AUTOPILOT_POLL_S = 0.25


def first_autopilot(mavsdk: object, timeout: float) -> object | None:
    """MAVSDK's first autopilot within ``timeout`` s, None if none came.

    ``Mavsdk.first_autopilot`` checks the systems it knows, then waits for a *new*
    system (MavsdkImpl::first_autopilot, MAVSDK 4.1): an autopilot discovered between
    the two, or whose autopilot component is known only after the new-system event, is
    never returned by that call, which then runs to its timeout (5 s, once in a loaded
    make test). Short calls in a row each check again.
    """
    deadline = time.monotonic() + timeout
    while True:
        remaining = deadline - time.monotonic()
        system = mavsdk.first_autopilot(min(AUTOPILOT_POLL_S, remaining) if remaining > 0 else 0.0)  # type: ignore[attr-defined]
        if system is not None or remaining <= 0:
            return system


def mavsdk_url(url: str) -> str:
    """Our connection URL (pymavlink's meaning: udp: = udpin: listens) in MAVSDK's syntax."""

    device, baud = device_string(url)  # checks the URL; serial becomes DEVICE and baud
    scheme, _, rest = device.partition(":")
    mapping = {"udpout": "udpout", "udpin": "udpin", "tcp": "tcpout", "tcpin": "tcpin"}
    if scheme in mapping:
        return f"{mapping[scheme]}://{rest}"
    return f"serial://{device}:{baud}"


_MESSAGES = {
    "TIMEOUT": "the vehicle did not answer in time (MAVSDK gave up after its retries)",
    "BUSY": "another transfer is running",
    "DENIED": "the vehicle refused the transfer",
    "UNSUPPORTED": "the vehicle does not support an item or the mission type",
    "TOO_MANY_MISSION_ITEMS": "the mission is larger than the vehicle can store",
    "INVALID_ARGUMENT": "an item is invalid",
    "PROTOCOL_ERROR": "the vehicle broke the mission protocol",
    "NO_SYSTEM": "no vehicle is connected",
    "INVALID_SEQUENCE": "items arrived out of sequence",
}


def _quiet_mavsdk_logs() -> None:
    """Route MAVSDK's console chatter (debug/info) away; keep warnings and errors."""
    import logging

    from mavsdk import LogLevel, log_subscribe

    log = logging.getLogger("gcs_planner.mavsdk")

    def handler(level, message, file, line):  # type: ignore[no-untyped-def]
        if level >= LogLevel.WARN:
            log.warning("MAVSDK: %s", message)
        return True

    log_subscribe(handler)


class MavsdkMissionTransport:
    """MissionRaw upload / download / clear with our item type and report."""

    def __init__(self, url: str, timeout: float = 10.0, autopilot: Autopilot | None = None) -> None:
        from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk
        from mavsdk.plugins.mission_raw import MissionRaw

        _quiet_mavsdk_logs()
        self._config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        self._mavsdk = Mavsdk(self._config)
        result = self._mavsdk.add_any_connection(mavsdk_url(url))
        if result != ConnectionResult.SUCCESS:
            self.close()
            raise LinkError(f"MAVSDK cannot open {url}: {result.name}")
        system = first_autopilot(self._mavsdk, timeout)
        if system is None:
            self.close()
            raise LinkError(f"{url}: MAVSDK found no autopilot within {timeout:g} s")
        self._system = system
        self._raw = MissionRaw(system)
        self.autopilot = autopilot or self._detect(system)

    @staticmethod
    def _detect(system: object, wait: float = 1.0) -> Autopilot:
        """Ask MAVSDK which autopilot it saw; it may need a moment after discovery."""
        deadline = time.monotonic() + wait
        while True:
            name = getattr(system.autopilot_type(), "name", "UNKNOWN")  # type: ignore[attr-defined]
            if name != "UNKNOWN" or time.monotonic() > deadline:
                break
            time.sleep(0.02)
        return {"ARDUPILOT": Autopilot.ARDUPILOT, "PX4": Autopilot.PX4}.get(name, Autopilot.GENERIC)

    def _call(self, what: str, fn, *args):  # type: ignore[no-untyped-def]
        from mavsdk.plugins.mission_raw import MissionRawError

        try:
            return fn(*args)
        except MissionRawError as exc:
            name = exc.result.name
            # a timeout is the vehicle falling silent, as our client's TransferTimeout:
            # upload_verified restarts both the same way
            error = TransferTimeout if name == "TIMEOUT" else LinkError
            raise error(f"{what} (MAVSDK): {name}: {_MESSAGES.get(name, 'transfer failed')}") from exc

    def upload(self, items: Sequence[MissionItem], mission_type: int = MissionType.MISSION) -> TransferReport:
        from mavsdk.plugins.mission_raw import MissionItem as RawItem

        raw = [
            RawItem(i, it.frame, it.command, it.current, it.autocontinue, it.param1, it.param2,
                    it.param3, it.param4, int(it.x), int(it.y), float(it.z), int(mission_type))
            for i, it in enumerate(items)
        ]
        if raw and not any(r.current for r in raw):
            raw[0].current = 1  # MAVSDK insists on exactly one current item (CURRENT_INVALID)
        upload = {
            MissionType.MISSION: self._raw.upload_mission,
            MissionType.FENCE: self._raw.upload_geofence,
            MissionType.RALLY: self._raw.upload_rally_points,
        }[MissionType(mission_type)]
        start = time.monotonic()
        self._call(f"{MissionType(mission_type).name.lower()} upload", upload, raw)
        return TransferReport("upload", int(mission_type), len(raw), time.monotonic() - start, backend=Backend.MAVSDK)

    def download(self, mission_type: int = MissionType.MISSION) -> tuple[list[MissionItem], TransferReport]:
        download = {
            MissionType.MISSION: self._raw.download_mission,
            MissionType.FENCE: self._raw.download_geofence,
            MissionType.RALLY: self._raw.download_rallypoints,
        }[MissionType(mission_type)]
        start = time.monotonic()
        raw = self._call(f"{MissionType(mission_type).name.lower()} download", download)
        items = [
            MissionItem(seq=r.seq, frame=r.frame, command=r.command, current=r.current,
                        autocontinue=r.autocontinue, param1=r.param1, param2=r.param2,
                        param3=r.param3, param4=r.param4, x=r.x, y=r.y, z=r.z,
                        mission_type=int(mission_type))
            for r in raw
        ]
        report = TransferReport("download", int(mission_type), len(items), time.monotonic() - start, backend=Backend.MAVSDK)
        return items, report

    def clear(self, mission_type: int = MissionType.MISSION) -> TransferReport:
        if mission_type != MissionType.MISSION:
            # MissionRaw has no clear for these, and refuses an empty upload
            raise LinkError(f"MAVSDK MissionRaw cannot clear the {MissionType(mission_type).name.lower()} "
                            "list; use --backend native")
        start = time.monotonic()
        self._call("mission clear", self._raw.clear_mission)
        return TransferReport("clear", int(mission_type), 0, time.monotonic() - start, backend=Backend.MAVSDK)

    def close(self) -> None:
        """Release MAVSDK's threads and sockets. Idempotent."""
        mavsdk, self._mavsdk = getattr(self, "_mavsdk", None), None
        if mavsdk is not None:
            mavsdk.destroy()

    def __enter__(self) -> "MavsdkMissionTransport":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

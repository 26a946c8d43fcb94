"""Verify an upload by reading the list back and comparing it item by item.

An autopilot does not store items verbatim, so the comparison allows exactly the
changes each one is known to make, and nothing else:

=========================  ==========================================================
tolerance                  why
=========================  ==========================================================
params as float32          the wire format is float32 (PX4 stores it as is)
ArduPilot: params +-0.01   ArduPilot packs many params into cm / centi-degree integers
ArduPilot: z +-0.01 m      altitudes are stored in centimetres (int32)
x, y +-1 (1e-7 deg)        only when a read-back came as legacy float MISSION_ITEM
frame 0~5, 3~6, 10~11      ArduPilot reports the non-INT frame of the same altitude kind
ArduPilot: seq 0 skipped   seq 0 is home: replaced by the vehicle's home on download
ArduPilot NAV_WAYPOINT     only param1 (hold, whole seconds) is kept: param2 (acceptance
                           radius, WPNAV_RADIUS is used), param3, param4 read back 0
ArduPilot NAV_TAKEOFF      lat/lon are ignored (it climbs vertically)
ArduPilot non-NAV items    frame and x/y/z are not stored for commands without a position
current, autocontinue      ArduPilot ignores both (current is the vehicle's own state)
=========================  ==========================================================

Anything else (a missing item, another command, a moved waypoint) fails verification.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Protocol

from gcs_planner.errors import LinkError
from gcs_planner.autopilot import Autopilot
from gcs_planner.link.transfer.after_failure import READ_WAIT_S, after_failure
from gcs_planner.link.transfer.capacity import ask_capacity, no_space_line
from gcs_planner.link.transfer.compare import compare_missions
from gcs_planner.link.transfer.results import MissionResult, TransferRefused, TransferReport, TransferTimeout
from gcs_planner.link.transfer.upload import type_name
from gcs_planner.mission.items import MissionItem, MissionType


class MissionTransport(Protocol):
    """What both backends (native pymavlink client, MAVSDK MissionRaw) provide."""

    def upload(self, items: Sequence[MissionItem], mission_type: int = ...) -> TransferReport: ...

    def download(self, mission_type: int = ...) -> tuple[list[MissionItem], TransferReport]: ...

    def clear(self, mission_type: int = ...) -> TransferReport: ...










class UploadInterrupted(LinkError):
    """Ctrl-C (or SIGTERM) during an upload, after the vehicle's list was read back."""

    def __init__(self, message: str, interrupt: BaseException) -> None:
        super().__init__(message)
        self.exit_code = 128 + getattr(interrupt, "signum", 2)


def upload_verified(
    transport: MissionTransport,
    items: Sequence[MissionItem],
    autopilot: Autopilot,
    mission_type: int = MissionType.MISSION,
    clear_on_failure: bool | None = None,
    attempts: int = 2,
    read_wait_s: float = READ_WAIT_S,
) -> TransferReport:
    """Upload, read back and compare; return the report with ``verified=True`` or raise.

    A transfer that broke off because the vehicle fell silent (:class:`TransferTimeout`)
    is started again from MISSION_COUNT, up to ``attempts`` times in all; a refusal or
    a read-back that differs is not retried. After a failure, or Ctrl-C, the list is
    read back and described (:mod:`gcs_planner.link.transfer.after_failure`); ``clear_on_failure``
    True clears it, False never, None (default) clears a list that is neither empty nor
    the new one whole; that read-back is retried ``read_wait_s`` apart (ArduPilot answers
    DENIED for ~5 s while the broken transfer times out).

    Raises
    ------
    LinkError
        The upload failed (the message says what the vehicle holds; with
        ``clear_on_failure`` the list was then cleared and the message says so), the
        read-back failed, or the read-back differs from what was sent.
    """
    earlier: list[str] = []  # what broke the attempts before the last one

    def failed(message: str) -> str:
        # "no answer to MISSION_COUNT; unchanged or empty" on a retry is only true of the
        # retry: the attempt before may have stored items (a link that went away mid-upload)
        if earlier:
            message = f"{'; '.join(earlier)}; then, tried again from MISSION_COUNT: {message}"
        return after_failure(transport, items, autopilot, mission_type, message, clear_on_failure,
                             read_wait_s=read_wait_s)

    for attempt in range(1, attempts + 1):
        try:
            report = _upload_and_compare(transport, items, autopilot, mission_type)
        except TransferTimeout as exc:
            if attempt < attempts:
                earlier.append(str(exc))
                continue
            earlier.clear()  # the last attempt broke off the same way: its words say it all
            raise LinkError(failed(str(exc))) from exc
        except TransferRefused as exc:  # the vehicle's MAV_MISSION_RESULT stays a value
            message = str(exc)
            if exc.result == MissionResult.NO_SPACE and hasattr(transport, "link"):
                message = no_space_line(type_name(mission_type), len(items),
                                        ask_capacity(transport.link, int(mission_type)))
            if (exc.result == MissionResult.NO_SPACE and exc.before_any_item and not earlier
                    and clear_on_failure is not True):
                # nothing changed on the vehicle (real SITL: its list read back whole), so its
                # list is not read back, judged spliced against ours, and cleared (it was)
                raise TransferRefused(f"{message}; the vehicle's {type_name(mission_type)} list is "
                                      "unchanged (refused at MISSION_COUNT)", exc.result, True) from exc
            raise TransferRefused(failed(message), exc.result) from exc
        except LinkError as exc:
            raise LinkError(failed(str(exc))) from exc
        except KeyboardInterrupt as exc:  # the list may be spliced: say so, clear it
            raise UploadInterrupted(failed("upload interrupted"), exc) from None
        notes = report.notes + ((f"succeeded on attempt {attempt}",) if attempt > 1 else ())
        return replace(report, verified=True, notes=notes)
    raise AssertionError("unreachable")  # pragma: no cover


def _upload_and_compare(
    transport: MissionTransport, items: Sequence[MissionItem], autopilot: Autopilot, mission_type: int
) -> TransferReport:
    report = transport.upload(items, mission_type)
    try:
        got, _ = transport.download(mission_type)
    except TransferTimeout as exc:
        raise TransferTimeout(f"upload done but the read-back failed ({exc}); the mission is NOT verified") from exc
    except LinkError as exc:
        raise LinkError(f"upload done but the read-back failed ({exc}); the mission is NOT verified") from exc
    diffs = compare_missions(items, got, autopilot, mission_type)
    if diffs:
        shown = "; ".join(diffs[:3]) + (f"; and {len(diffs) - 3} more" if len(diffs) > 3 else "")
        # without an ACCEPTED (none came, or ERROR to the last item) the read-back was the test
        why = " (the vehicle never answered ACCEPTED)" if report.final_ack_missing else ""
        raise LinkError(f"verification failed{why}, the vehicle holds a different list: {shown}")
    return report

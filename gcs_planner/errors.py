"""One exception family for the whole package.

The CLI maps each class to an exit code and prints its message on one line, so every
message must say what was wrong and what was expected.
"""

from __future__ import annotations

import enum


class GcsPlannerError(Exception):
    """Base class of every error this package raises on purpose."""

    exit_code: int = 1


class ConfigError(GcsPlannerError):
    """Bad input file: names the file, the key path and what was expected (exit 2)."""

    exit_code = 2

    def __init__(self, file: str | None, key: str | None, message: str) -> None:
        self.file = file
        self.key = key
        self.detail = message
        where = ": ".join(part for part in (file, key) if part)
        super().__init__(f"{where}: {message}" if where else message)


class PlanFailure(str, enum.Enum):
    """Why a plan failed (:attr:`PlanningError.reason`): what the user or a caller acts on."""

    NO_VIEWPOINT = "no-viewpoint"  #: no viewpoint left to inspect (on a tower, or at all)
    START_BLOCKED = "start-blocked"  #: home is in an obstacle or its climb is blocked
    TRANSIT_TOO_HIGH = "transit-too-high"  #: the crossing altitude is above safety.max_altitude_agl
    NO_PATH = "no-path"  #: the leg planner found no path within its budget
    RECHECK_FAILED = "recheck-failed"  #: a path failed the independent re-check
    PLANNER_SETTINGS = "planner-settings"  #: the planner refused its settings
    BATTERY = "battery"  #: no sortie fits one battery (or no take-off point is left to try)
    SEPARATION = "separation"  #: the fleet's separation is not proven
    JOBS_FAILED = "jobs-failed"  #: jobs of a batch failed


class PlanningError(GcsPlannerError):
    """A route or path could not be planned or failed its re-check (exit 3).

    ``reason`` says which (:class:`PlanFailure`; None where the raiser did not say)."""

    exit_code = 3

    def __init__(self, message: str, reason: PlanFailure | None = None) -> None:
        self.reason = reason
        super().__init__(message)


class MissionError(GcsPlannerError):
    """A mission cannot be encoded or a mission file cannot be read (exit 4)."""

    exit_code = 4


class LinkError(GcsPlannerError):
    """The MAVLink link or the vehicle failed or refused a request (exit 5)."""

    exit_code = 5


class FlightError(LinkError):
    """A flight was aborted, failed safe, or did not finish (exit 6)."""

    exit_code = 6


class SimError(GcsPlannerError):
    """The built-in simulated vehicle could not start or run (exit 7)."""

    exit_code = 7


#: every exit code of the ``gcs-planner`` command, the same for every sub-command
EXIT_CODES: tuple[tuple[int, str, str], ...] = (  #: (code, short name, meaning)
    (0, "ok", "success"),
    (1, "other", "any other error of ours (a bug if you see it: please report it)"),
    (ConfigError.exit_code, "bad input", "bad input: a file, a key, an option or its value (usage errors too)"),
    (PlanningError.exit_code, "planning failed", "planning failed: no safe route, path or re-check (nothing written)"),
    (MissionError.exit_code, "mission file", "a mission file cannot be read or encoded"),
    (LinkError.exit_code, "link/vehicle", "the link or the vehicle failed or refused a request"),
    (FlightError.exit_code, "flight", "the flight was aborted, failed safe or did not finish"),
    (SimError.exit_code, "simulator", "the built-in simulated vehicle could not start or run"),
    (130, "interrupted", "interrupted (Ctrl-C); fly and fleet first record the RTL or hold to the landing"),
    (143, "terminated", "terminated (SIGTERM); fly and fleet first record the RTL or hold to the landing"),
)


def exit_code_table() -> str:
    """The exit codes as aligned text lines (``--help`` and the README show it)."""
    return "\n".join(f"  {code:>3}  {meaning}" for code, _, meaning in EXIT_CODES)

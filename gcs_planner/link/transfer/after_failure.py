"""What the vehicle holds after a failed or interrupted upload: read back, say it, clear it.

The upload's own guess was wrong on the real ArduCopter: at 40-50 % loss it said
"PARTIAL mission (19 of 241)" while the vehicle held 21, 43 or all 240; over an old
165-item mission the first new items were spliced onto the old list's tail (ArduPilot
replaces items as they arrive and truncates only when the transfer completes). So after
any failure we read the list back (retrying ArduPilot's DENIED, which it answers for
~5 s while the broken transfer times out), report what it really is, and clear it when
it is neither empty nor the new list whole, so no spliced mission is left armed-ready.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from gcs_planner.errors import LinkError
from gcs_planner.autopilot import Autopilot
from gcs_planner.link.transfer.compare import compare_missions
from gcs_planner.mission.items import MissionItem, MissionType

#: the upload's guesses about the vehicle's list, replaced by the read-back
_GUESSES = ("the vehicle now holds a PARTIAL mission", "PX4 keeps its previous mission",
            "the vehicle may hold a partial mission")


@dataclass(frozen=True)
class HeldList:
    """What a read-back found."""

    items: int  #: how many the vehicle holds
    matching: int  #: of them, the leading ones equal to the new list
    expected: int  #: the new list's length

    @property
    def whole(self) -> bool:
        return self.items == self.expected == self.matching

    @property
    def spliced(self) -> bool:
        """Neither empty nor the new list: must not be flown."""
        return self.items > 0 and not self.whole

    def describe(self, name: str) -> str:
        if self.items == 0:
            return f"the vehicle's {name} list is empty"
        if self.whole:
            return f"the vehicle holds the new {name} list whole ({self.items} items)"
        rest = self.items - self.matching
        return (f"the vehicle holds {self.items} {name} items: the first {self.matching} of the "
                f"new {self.expected}" + (f", then {rest} that are not ours (the old list's tail)"
                                          if rest else ""))


def drop_guess(message: str) -> str:
    """The upload's message without its guess of what the vehicle holds."""
    for guess in _GUESSES:
        message = message.split("; " + guess)[0]
    return message


def matching_prefix(sent: Sequence[MissionItem], held: Sequence[MissionItem], autopilot: Autopilot,
                    mission_type: int) -> int:
    """How many leading items of ``held`` equal ``sent`` (binary search on the prefix)."""

    lo, hi = 0, min(len(sent), len(held))
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if compare_missions(list(sent[:mid]), list(held[:mid]), autopilot, mission_type):
            hi = mid - 1
        else:
            lo = mid
    return lo


#: seconds between read-back tries after a failed upload (ArduPilot answers DENIED for
#: ~5 s while the broken transfer times out); tests pass less to a fake vehicle
READ_WAIT_S = 2.0


def read_back(download: Callable[[], list[MissionItem]], tries: int = 4, wait_s: float = READ_WAIT_S,
              sleep: Callable[[float], None] = time.sleep) -> list[MissionItem]:
    """Download, retrying a refusal (DENIED) or timeout; LinkError after ``tries``."""
    for attempt in range(1, tries + 1):
        try:
            return download()
        except LinkError:
            if attempt == tries:
                raise
            sleep(wait_s)
    raise AssertionError("unreachable")  # pragma: no cover


def after_failure(transport, sent: Sequence[MissionItem], autopilot: Autopilot, mission_type: int,
                  message: str, clear: bool | None, read_tries: int = 4, read_wait_s: float = READ_WAIT_S) -> str:
    """The one-line message for a failed upload: what the vehicle holds, and the clear.

    ``clear``: True always clears, False never (the message says how to), None clears
    only a list that is neither empty nor the new one whole. The read-back is tried
    ``read_tries`` times, ``read_wait_s`` apart (:func:`read_back`).
    """
    name = MissionType(mission_type).name.lower()
    message = drop_guess(message)
    try:
        held = read_back(lambda: transport.download(mission_type)[0], read_tries, read_wait_s)
    except LinkError as exc:
        state = None
        said = f"could not read back what the vehicle holds ({exc})"
    else:
        state = HeldList(len(held), matching_prefix(sent, held, autopilot, mission_type), len(sent))
        said = "read back: " + state.describe(name)
    must_clear = clear is True or (clear is None and (state is None or state.spliced))
    if not must_clear:
        if state is not None and state.spliced:
            return f"{message}; {said}; NOT cleared: run gcs-planner clear before flying"
        return f"{message}; {said}"
    try:
        transport.clear(mission_type)
    except LinkError as exc:
        return f"{message}; {said}; clearing it failed too ({exc}): clear it before flying"
    return f"{message}; {said}; the {name} list has been cleared"

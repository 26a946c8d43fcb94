"""How many items the vehicle stores, asked after it answered MISSION_COUNT with NO_SPACE.

ArduPilot has no parameter for it; it refuses a MISSION_COUNT above its capacity with
MISSION_ACK NO_SPACE and says the number in a STATUSTEXT, "Only N items are supported"
(libraries/GCS_MAVLink/MissionItemProtocol.cpp, ``handle_mission_count``). The refusal
comes before the list is truncated or an upload starts, so asking again with the
largest count (65535) changes nothing on the vehicle and brings the text back: the
real ArduCopter 4.7 SITL says "Only 650 items are supported" (it takes MISSION_COUNT
650 and refuses 651). A vehicle that does not say (PX4) is reported as such.
"""

from __future__ import annotations

import re
import time
from typing import Any

#: ArduPilot's STATUSTEXT after a NO_SPACE refusal
_ONLY_N = re.compile(r"Only (\d+) items are supported")
#: MISSION_COUNT's largest value: above any vehicle's capacity, so always refused
PROBE_COUNT = 65535


def ask_capacity(link: Any, mission_type: int, timeout: float = 3.0) -> int | None:
    """The vehicle's item capacity for ``mission_type`` from its NO_SPACE text, None if it does not say."""
    capacity, acked = None, False
    with link.subscribe(("STATUSTEXT", "MISSION_ACK")) as sub:
        link.send(link.mav.mission_count_encode(link.target_system, link.target_component,
                                                PROBE_COUNT, mission_type))
        deadline = time.monotonic() + timeout
        # until the probe's own ACK too: the text may be the refused upload's, and a probe
        # ACK still on its way was taken by the next request (a read-back got NO_SPACE)
        while not (acked and capacity is not None) and (left := deadline - time.monotonic()) > 0:
            msg = sub.get(left)
            if msg is None:
                break
            if msg.get_type() == "MISSION_ACK":
                acked = acked or getattr(msg, "mission_type", 0) == mission_type
                continue
            text = msg.text.rstrip("\x00") if isinstance(msg.text, str) else msg.text.decode(errors="replace")
            if (m := _ONLY_N.search(text)) is not None:
                capacity = int(m.group(1))
    return capacity


def no_space_line(what: str, items: int, capacity: int | None) -> str:
    """The one line for a NO_SPACE refusal, with the capacity when the vehicle said it."""
    if capacity is None:
        return (f"{what}: the vehicle has no space for {items} items (MISSION_ACK NO_SPACE) and does not"
                f" say how many it holds: re-plan with plan --sorties --max-items N (N < {items})")
    return (f"{what}: the vehicle holds at most {capacity} items and this list has {items}"
            f" (MISSION_ACK NO_SPACE): re-plan with plan --sorties --max-items {capacity}")


__all__ = ["PROBE_COUNT", "ask_capacity", "no_space_line"]

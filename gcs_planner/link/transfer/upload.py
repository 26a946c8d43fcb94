"""Upload of one list: the state machine behind :meth:`MissionClient.upload`.

Requests are answered on the link's receive thread as they come; the calling thread
waits for the final MISSION_ACK and re-sends (and pushes ahead) after a silence. See
:mod:`gcs_planner.link.transfer.client` for the protocol and its timeouts.
"""

from __future__ import annotations

import threading
import time
from collections import Counter
from collections.abc import Sequence
from typing import Any

from gcs_planner.errors import LinkError
from gcs_planner.autopilot import Autopilot
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.transfer.protocol import RetryTimer, TransferTimeouts, ack_message, for_us
from gcs_planner.link.transfer.results import (
    MissionResult,
    TransferRefused,
    TransferReport,
    TransferTimeout,
    describe_result,
)
from gcs_planner.mission.items import MissionItem, MissionType

def type_name(mission_type: int) -> str:
    return MissionType(mission_type).name.lower()


def item_to_msg(link: VehicleLink, item: MissionItem, seq: int) -> Any:
    """Encode ``item`` as MISSION_ITEM_INT addressed to the link's vehicle."""
    return link.mav.mission_item_int_encode(
        link.target_system, link.target_component, seq, item.frame, item.command,
        item.current, item.autocontinue, item.param1, item.param2, item.param3,
        item.param4, int(item.x), int(item.y), float(item.z), item.mission_type,
    )


def signing_hint(link: VehicleLink) -> str:
    """Why a vehicle that sends heartbeats may still ignore us: signing."""
    if link.signed_seen and link.options.signing_key is None:
        return "; the vehicle signs its traffic and does not answer unsigned requests: give --signing-key"
    return ""


def vehicle_holds(autopilot: Autopilot, stored: int, count: int) -> str:
    """What the vehicle holds after an upload broke off having stored ``stored`` items."""
    if autopilot is Autopilot.ARDUPILOT:
        return (
            f"the vehicle now holds a PARTIAL mission ({stored} of {count} items: ArduPilot "
            "truncates at MISSION_COUNT and stores items as they arrive); upload again or clear it"
        )
    if autopilot is Autopilot.PX4:
        return "PX4 keeps its previous mission until an upload completes; the new one was not stored"
    return f"the vehicle may hold a partial mission (it had asked for {stored} of {count} items)"


class Upload:
    """State of one upload; :meth:`run` drives it to ACCEPTED or raises.

    Requests are answered on the link's receive thread (:meth:`_on_message`), so an
    item goes out as soon as it is asked for; this thread only waits for the final
    ACK and re-sends after silence.
    """

    def __init__(self, link: VehicleLink, timeouts: TransferTimeouts, timer: RetryTimer,
                 items: Sequence[MissionItem], mission_type: int) -> None:
        self.link, self.t, self.timer = link, timeouts, timer
        self.items, self.mission_type = list(items), mission_type
        self.sent: Counter[int] = Counter()
        self.retries = 0
        self.highest = -1  # highest seq the vehicle asked for
        self.highest_sent = -1  # highest seq sent (asked for, or pushed after a silence)
        # ArduPilot and PX4 store any item whose seq is the one they expect next and
        # drop (PX4) or INVALID_SEQUENCE-ack (ArduPilot) any other without ending the
        # transfer (MissionItemProtocol::handle_mission_item, MavlinkMissionManager::
        # handle_mission_item_both): so after a silence we may send the next item too
        self.push = self.link.autopilot in (Autopilot.ARDUPILOT, Autopilot.PX4)
        self.notes: list[str] = []
        self._lock = threading.Lock()
        self._last = -1  # to re-send after silence: the last item sent, -1 for COUNT
        self._activity = time.monotonic()
        self._in_row = 0
        self._sent_at = 0.0  # when the last item went out, None after a re-send
        self._pushed = -1  # highest item pushed since the last request
        # every item encoded once, up front: a tight loop costs less than one per request
        self._encoded = [item_to_msg(self.link, item, seq) for seq, item in enumerate(self.items)]

    def _on_message(self, msg: Any) -> bool:
        """Receive thread (pymavlink-decoded messages): answer a request; queue ACKs."""
        if not for_us(self.link, msg, self.mission_type):
            return True  # another list or another GCS: drop
        if msg.get_type() == "MISSION_ACK":
            return False
        return not self._on_request(msg.seq)  # queued: the waiting thread wakes

    def _on_request(self, seq: int) -> bool:
        """Answer item ``seq`` at once; True when the waiting thread must wake.

        The answer goes out before any bookkeeping; every item was encoded before
        MISSION_COUNT, so the round trip holds only a decode and a send.
        """
        received = time.monotonic()
        with self._lock:
            try:
                self._answer(seq)
            except LinkError as exc:
                self._error = exc
                return True
            return self._book(seq, received, time.monotonic())

    def _book(self, seq: int, received: float, sent: float) -> bool:
        """After item ``seq`` answered a request (under ``_lock``): the round-trip
        sample, the silence clock; True when the waiting thread must wake."""
        first = self._last < 0  # MISSION_COUNT was the last sent
        # a round trip only when this request answers our last item (it asks for the
        # next one) and nothing was re-sent (Karn's rule): a request for the same item
        # again comes on the vehicle's own re-request timer (ArduPilot ~1 s, PX4 250 ms),
        # which would pin the timeout above it and leave every loss to that timer
        if self._sent_at is not None and not first and seq == self._last + 1:
            self.timer.sample(received - self._sent_at)
        self._last = seq
        self._activity, self._in_row, self._pushed = received, 0, -1
        self._sent_at = sent
        # wake the waiting thread when its timeout shrinks: at the first request (no
        # more 1.5 s) and once round trips are known (no more 250 ms)
        return first or len(self.timer.samples) == 3

    def run(self) -> TransferReport:
        start = time.monotonic()
        self._error: LinkError | None = None
        self._final_missing = False
        types = ("MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK")
        with self.link.subscribe(types, self._on_message) as sub:
            with self._lock:
                self.link.send(self._count_msg())
                self._activity = time.monotonic()
            while True:
                if self._error is not None:
                    raise self._error
                with self._lock:
                    timeout = self._timeout()
                    wait = self._activity + timeout - time.monotonic()
                msg = sub.get(wait) if wait > 0 else None
                if msg is not None:
                    if msg.get_type() == "MISSION_ACK" and self._on_ack(msg):
                        return self._report(start, final_ack_missing=self._final_missing)
                    continue
                if wait > 0 and time.monotonic() - self._activity < timeout:
                    continue  # the receive thread answered something meanwhile
                with self._lock:
                    if self._in_row >= self.t.retries:
                        return self._no_answer(start)
                    self._resend()

    def _timeout(self) -> float:
        """1.5 s for the first request; adaptive per item; after the last retry, a
        final 1.5 s for the vehicle's own re-request (ArduPilot's comes after ~1 s)."""
        if self.highest < 0:
            return self.timer.first_timeout(self.t.first, self._in_row)
        if self._in_row >= self.t.retries:
            return self.t.first
        return self.timer.timeout(self._in_row)

    def _resend(self) -> None:
        """Re-send the message whose answer is late; after an item, push the next one.

        A late request means our item or the vehicle's request for the next one was
        lost; the vehicle would only re-ask after its own timer (ArduPilot ~1 s, PX4
        0.25 s). Sending both the item and its successor recovers from either loss at
        once; the one the vehicle does not expect is dropped or INVALID_SEQUENCE-acked.
        """
        self._sent_at = None
        if self._last >= 0:
            # each silent round pushes one item further: the vehicle may have stored
            # what we pushed and its request for the next one may be what was lost
            top = self._last
            if self.push:
                top = min(max(self._pushed, top) + 1, len(self._encoded) - 1)
                self._pushed = top
            for seq in range(self._last, top + 1):
                self._send_item(seq)
        else:
            self.link.send(self._count_msg())
        self.retries, self._in_row = self.retries + 1, self._in_row + 1
        self._activity = time.monotonic()

    def _count_msg(self) -> Any:
        return self.link.mav.mission_count_encode(
            self.link.target_system, self.link.target_component, len(self.items), self.mission_type
        )

    def _answer(self, seq: int) -> None:
        if not 0 <= seq < len(self.items):
            self.link.send(ack_message(self.link, MissionResult.INVALID_SEQUENCE, self.mission_type))
            raise LinkError(
                f"{type_name(self.mission_type)} upload: the vehicle asked for item {seq} of a "
                f"{len(self.items)}-item list (protocol error); "
                + vehicle_holds(self.link.autopilot, max(self.highest, 0), len(self.items))
            )
        self.highest = max(self.highest, seq)
        self._send_item(seq)

    def _send_item(self, seq: int) -> None:
        self.link.send(self._encoded[seq])
        self.sent[seq] += 1
        self.highest_sent = max(self.highest_sent, seq)

    def _on_ack(self, msg: Any) -> bool:
        """True when the upload is complete; raise on a refusal."""
        if msg.type == MissionResult.INVALID_SEQUENCE:
            # ArduPilot answers a duplicated or late item this way without ending the
            # transfer; if it did end, the silence that follows makes us fail.
            note = "vehicle answered a duplicate item with INVALID_SEQUENCE"
            if note not in self.notes:
                self.notes.append(note)
            return False
        last = len(self.items) - 1
        if msg.type == MissionResult.ERROR and self.highest_sent == last:
            # ArduPilot answers an item that arrives after the transfer completed with
            # ERROR (GCS_MAVLINK::handle_mission_item, "not receiving"): a second copy of
            # an item (re-sent or pushed by us, or repeated by the link: a relay, a hub)
            # met a finished upload whose ACCEPTED was lost. Once the last item went out,
            # asked for or pushed after a silence (the vehicle's request for it may be
            # what was lost), the upload may have completed. A real refusal of the last
            # item leaves the list short (ArduPilot) or the old one in place (PX4): the
            # read-back, which upload_verified always does, tells the two apart.
            self.notes.append("final MISSION_ACK lost or refused (ERROR to the last item); "
                              "accepted only after the read-back matched")
            self._final_missing = True
            return True
        if msg.type != MissionResult.ACCEPTED:
            stored = max(self.highest, 0)
            at = "before any item" if self.highest < 0 else f"after item {self.highest}"
            raise TransferRefused(
                f"{type_name(self.mission_type)} upload refused {at}: "
                f"{describe_result(msg.type)}; "
                + vehicle_holds(self.link.autopilot, stored, len(self.items)),
                msg.type, before_any_item=self.highest < 0,
            )
        if self.highest_sent < last:
            raise LinkError(
                f"{type_name(self.mission_type)} upload: the vehicle ACCEPTED after asking for only "
                f"{self.highest + 1} of {len(self.items)} items (protocol error); "
                + vehicle_holds(self.link.autopilot, self.highest + 1, len(self.items))
            )
        return True

    def _no_answer(self, start: float) -> TransferReport:
        count = len(self.items)
        name = type_name(self.mission_type)
        if self.highest < 0:
            raise LinkError(
                f"{name} upload: no answer to MISSION_COUNT after {self.t.retries} retries "
                f"({self.t.first:g} s each); the vehicle's {name} list is unchanged or empty"
                + signing_hint(self.link)
            )
        if self.highest < count - 1:
            raise TransferTimeout(
                f"{name} upload: the vehicle stopped asking after item {self.highest} "
                f"({self.t.retries} retries); " + vehicle_holds(self.link.autopilot, self.highest, count)
            )
        # every item went out but no final ACK came: accept only if the read-back matches
        self.notes.append("no final MISSION_ACK; accepted only after the read-back matched")
        return self._report(start, final_ack_missing=True)

    def _report(self, start: float, final_ack_missing: bool) -> TransferReport:
        return TransferReport(
            operation="upload", mission_type=self.mission_type, items=len(self.items),
            seconds=time.monotonic() - start, retries=self.retries,
            resent_items=tuple(sorted(s for s, n in self.sent.items() if n > 1)),
            final_ack_missing=final_ack_missing, notes=tuple(self.notes),
        )

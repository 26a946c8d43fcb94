"""QGroundControl MockLink's mission failure modes against our client (tests/fake_vehicle.py).

Each fault has one expected outcome: success (with the retries it needed), or a
LinkError whose message says what went wrong and what the vehicle now holds.
"""

from __future__ import annotations

import re
from collections.abc import Callable

import pytest
from fake_vehicle import Fault, VehicleConfig, fake_vehicle, mavlink
from link_helpers import sample_items, transport

from gcs_planner.errors import LinkError
from gcs_planner.link.relay import LossyRelay
from gcs_planner.link.transfer.verify import upload_verified

ITEM_INT = mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT

UPLOAD_FAILURES = [
    (Fault.COUNT_NO_RESPONSE, "no answer to MISSION_COUNT"),
    (Fault.REQUEST0_NO_RESPONSE, "no answer to MISSION_COUNT"),
    # after a failure the list is read back (not guessed) and a partial one cleared
    (Fault.REQUEST1_NO_RESPONSE, "stopped asking after item 0.*read back: the vehicle holds 1 mission "
                                 "items: the first 1 of the new 8; the mission list has been cleared"),
    (Fault.REQUEST0_BAD_SEQ, "asked for item 15 of a 8-item list"),
    (Fault.REQUEST1_BAD_SEQ, "asked for item 15 of a 8-item list"),
    (Fault.REQUEST0_ERROR_ACK, "refused before any item: ERROR"),
    (Fault.REQUEST1_ERROR_ACK, "refused after item 0: ERROR.*read back: "),
    # the early ACCEPTED is caught at once, or (when a late request had us push item 7
    # ahead, on a loaded machine) by the read-back
    (Fault.FINAL_ACK_EARLY, "ACCEPTED after asking for only 7 of 8|the vehicle holds 7 items, 8 were sent"),
]


@pytest.mark.parametrize("fault,message", UPLOAD_FAILURES, ids=[f.value for f, _ in UPLOAD_FAILURES])
def test_upload_fault_raises_with_clear_message(fault: Fault, message: str) -> None:
    with fake_vehicle(VehicleConfig(fault=fault)) as vehicle, transport("native", vehicle.url) as client:
        with pytest.raises(LinkError, match=message):
            upload_verified(client, sample_items(), client.autopilot)


def _items_sent(seq: int) -> tuple[list[int], Callable[[str, bytes], bool]]:
    """A relay filter that drops nothing and counts the MISSION_ITEM_INT datagrams for
    ``seq`` we send (unsigned MAVLink 2: msgid in bytes 7-9, seq at payload offset 28)."""
    count = [0]

    def watch(way: str, data: bytes) -> bool:
        if way == "up" and data[0] == 0xFD and data[7] | data[8] << 8 == ITEM_INT:
            body = data[10 + 28:10 + 30] + bytes(2)
            count[0] += body[0] | body[1] << 8 == seq
        return False

    return count, watch


def test_an_error_to_the_last_item_is_a_refusal_unless_we_had_sent_it_twice() -> None:
    # ArduPilot answers an item that comes after its transfer ended with ERROR, so an
    # ERROR to a re-sent last item means our ACCEPTED was lost (read back, then accepted);
    # to the first one it is a refusal. Which one happens depends on whether a loaded
    # machine made us re-send early, so the relay counts what we sent.
    sent, watch = _items_sent(7)
    with fake_vehicle(VehicleConfig(fault=Fault.FINAL_ACK_ERROR)) as vehicle, \
            LossyRelay(("127.0.0.1", vehicle.port), drop_if=watch) as relay, \
            transport("native", relay.url) as client:
        try:
            report = upload_verified(client, sample_items(), client.autopilot)
        except LinkError as exc:
            assert sent[0] == 1 and re.search("refused after item 7: ERROR", str(exc)), (sent, exc)
        else:
            assert sent[0] > 1 and report.verified and report.final_ack_missing, (sent, report)


def test_partial_upload_is_cleared_on_request() -> None:
    items = sample_items()
    with fake_vehicle(VehicleConfig(fault=Fault.REQUEST1_NO_RESPONSE)) as vehicle:
        with transport("native", vehicle.url) as client:
            with pytest.raises(LinkError, match="holds 1 mission items.*NOT cleared: run gcs-planner clear"):
                upload_verified(client, items, client.autopilot, clear_on_failure=False)
            assert len(vehicle.lists[0]) == 1  # ArduPilot-like: item 0 stayed
            with pytest.raises(LinkError, match="has been cleared"):
                upload_verified(client, items, client.autopilot)  # a partial list: cleared by default
            assert vehicle.lists[0] == []


def test_count_answered_only_on_retry_succeeds() -> None:
    with fake_vehicle(VehicleConfig(fault=Fault.COUNT_FIRST_RESPONSE)) as vehicle:
        with transport("native", vehicle.url) as client:
            report = upload_verified(client, sample_items(), client.autopilot)
    assert report.verified and report.retries >= 1
    assert vehicle.counts_seen >= 2


def test_out_of_order_and_duplicate_requests_are_answered() -> None:
    items = sample_items(8)
    with fake_vehicle(VehicleConfig(fault=Fault.OUT_OF_ORDER)) as vehicle:
        with transport("native", vehicle.url) as client:
            report = upload_verified(client, items, client.autopilot)
    assert report.verified
    assert {1, 7} <= set(report.resent_items)  # asked twice, sent twice
    assert [m.seq for m in vehicle.lists[0]] == list(range(8))


FINAL_ACK_ENDS = [
    # ArduPilot answers the re-sent last item with ERROR (not receiving any more): one
    # retry tells; the PX4-like fake, told to stay silent, needs all of them
    ("ardupilot", 1, "final MISSION_ACK lost (ERROR to the re-sent last item)"),
    ("px4", 5, "no final MISSION_ACK; accepted only after the read-back matched"),
]


@pytest.mark.parametrize("autopilot,retries,note", FINAL_ACK_ENDS, ids=[a for a, _, _ in FINAL_ACK_ENDS])
def test_missing_final_ack_accepted_only_after_matching_read_back(autopilot: str, retries: int, note: str) -> None:
    with fake_vehicle(VehicleConfig(autopilot=autopilot, fault=Fault.FINAL_ACK_NO_RESPONSE)) as vehicle:
        with transport("native", vehicle.url) as client:
            report = upload_verified(client, sample_items(), client.autopilot)
    assert report.final_ack_missing and report.verified
    # which rule ended the upload, not the count: a loaded machine adds retries of items
    # whose requests were merely late (6 instead of 5 seen, items 4 and 5 re-sent)
    assert any(n.startswith(note) for n in report.notes) and report.retries >= retries, report


def test_missing_final_ack_on_a_commit_on_ack_vehicle_fails() -> None:
    config = VehicleConfig(autopilot="px4", fault=Fault.FINAL_ACK_NO_RESPONSE, commit_on_ack=True)
    with fake_vehicle(config) as vehicle, transport("native", vehicle.url) as client:
        with pytest.raises(LinkError, match="verification failed.*holds 0 items, 8 were sent"):
            upload_verified(client, sample_items(), client.autopilot)


def test_unexpected_ack_and_request_while_idle_are_ignored() -> None:
    with fake_vehicle(VehicleConfig(fault=Fault.IDLE_NOISE)) as vehicle:
        with transport("native", vehicle.url) as client:
            import time

            deadline = time.monotonic() + 30.0  # the noise has arrived before the transfer
            while client.link.latest("MISSION_ACK") is None or client.link.latest("MISSION_REQUEST") is None:
                assert time.monotonic() < deadline, "the vehicle's idle noise never arrived"
                time.sleep(0.01)
            report = upload_verified(client, sample_items(), client.autopilot)
    assert report.verified
    assert "MISSION_ITEM_INT" not in vehicle.received[: vehicle.received.index("MISSION_COUNT")]


DOWNLOAD_FAILURES = [
    (Fault.REQUEST_LIST_NO_RESPONSE, "MISSION_REQUEST_LIST.*no answer after 5 retries"),
    (Fault.READ_ITEM0_NO_RESPONSE, "download of item 0: no answer"),
    (Fault.READ_ITEM1_NO_RESPONSE, "download of item 1: no answer"),
    (Fault.READ_ITEM0_BAD_SEQ, "download of item 0: no answer"),
    (Fault.READ_ITEM0_ERROR_ACK, "download of item 0: ERROR"),
    (Fault.READ_ITEM1_ERROR_ACK, "download of item 1: ERROR"),
]


@pytest.mark.parametrize("fault,message", DOWNLOAD_FAILURES, ids=[f.value for f, _ in DOWNLOAD_FAILURES])
def test_download_fault_raises(fault: Fault, message: str) -> None:
    with fake_vehicle(VehicleConfig(fault=fault)) as vehicle, transport("native", vehicle.url) as client:
        client.upload(sample_items())
        with pytest.raises(LinkError, match=message):
            client.download()


def test_verify_after_upload_fails_when_read_back_fails() -> None:
    with fake_vehicle(VehicleConfig(fault=Fault.READ_ITEM1_NO_RESPONSE)) as vehicle:
        with transport("native", vehicle.url) as client:
            with pytest.raises(LinkError, match="read-back failed.*NOT verified"):
                # the fake never answers DENIED: the 2 s between read-back tries would be idle
                upload_verified(client, sample_items(), client.autopilot, read_wait_s=0.05)

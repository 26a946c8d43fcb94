"""QGroundControl MockLink's mission failure modes against our client (tests/fake_vehicle.py).

Each fault has one expected outcome: success (with the retries it needed), or a
LinkError whose message says what went wrong and what the vehicle now holds.
"""

from __future__ import annotations

import pytest
from fake_vehicle import Fault, VehicleConfig, fake_vehicle, mavlink
from link_helpers import sample_items, transport

from gcs_planner.errors import LinkError
from gcs_planner.link.relay import LossyRelay
from gcs_planner.link.transfer.verify import upload_verified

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


def _field_of(data: bytes, types: tuple[str, ...], field: str) -> list[int]:
    """``field`` of each message of one of ``types`` in one datagram."""
    return [getattr(m, field) for m in mavlink.MAVLink(None).parse_buffer(data) or []
            if m.get_type() in types]


def _mission_acks(data: bytes) -> list[int]:
    """The MISSION_ACK results in one datagram."""
    return _field_of(data, ("MISSION_ACK",), "type")


def _item_seqs(data: bytes) -> list[int]:
    """The seq of each MISSION_ITEM_INT in one datagram."""
    return _field_of(data, ("MISSION_ITEM_INT",), "seq")


@pytest.mark.parametrize("autopilot, commit_on_ack, held", [
    ("ardupilot", False, r"never answered ACCEPTED\), the vehicle holds a different list: the vehicle holds 7 items, 8"),
    ("px4", True, r"never answered ACCEPTED\), the vehicle holds a different list: the vehicle holds 0 items, 8")],
                         ids=["ardupilot", "px4"])
def test_an_error_to_the_last_item_that_the_vehicle_did_not_store_is_a_failure(
        autopilot: str, commit_on_ack: bool, held: str) -> None:
    # ArduPilot stores items as they arrive: a refused last item leaves 7 of 8; PX4 keeps its
    # old list. The ERROR alone cannot say refused from a lost ACCEPTED: the read-back does
    config = VehicleConfig(autopilot=autopilot, fault=Fault.FINAL_ACK_ERROR, commit_on_ack=commit_on_ack)
    with fake_vehicle(config) as vehicle, transport("native", vehicle.url) as client:
        with pytest.raises(LinkError, match=held):
            upload_verified(client, sample_items(), client.autopilot)


def test_a_link_that_repeats_the_last_item_and_loses_the_accepted_still_verifies() -> None:
    # make test, loaded fresh clone (2026-12-22): at 10 % loss the relay duplicated the last
    # item and dropped the ACCEPTED; ArduPilot answered the copy with ERROR ("not receiving")
    # and the upload, whole on the vehicle, was reported refused: we had sent the item once
    lost = []

    def drop_the_first_accepted(way: str, data: bytes) -> bool:
        if way == "down" and mavlink.MAV_MISSION_ACCEPTED in _mission_acks(data) and not lost:
            lost.append(data)
            return True
        return False

    with fake_vehicle(VehicleConfig()) as vehicle, \
            LossyRelay(("127.0.0.1", vehicle.port), drop_if=drop_the_first_accepted,
                       duplicate_if=lambda way, data: way == "up" and 7 in _item_seqs(data)) as relay, \
            transport("native", relay.url) as client:
        report = upload_verified(client, sample_items(), client.autopilot)
    assert lost and report.verified and report.final_ack_missing
    assert any(n.startswith("final MISSION_ACK lost or refused (ERROR to the last item)") for n in report.notes)
    assert [m.seq for m in vehicle.lists[0]] == list(range(8))


def _requested_seqs(data: bytes) -> list[int]:
    """The seq of each MISSION_REQUEST(_INT) in one datagram."""
    return _field_of(data, ("MISSION_REQUEST", "MISSION_REQUEST_INT"), "seq")


def test_a_pushed_last_item_whose_request_and_accepted_were_lost_still_verifies() -> None:
    # make test, loaded fresh clone (2026-12-22, c030d04), 30 % loss: the request for the
    # last item and the ACCEPTED were lost; our push after the silence had sent the last
    # item anyway, the vehicle stored it, and answered the next round's copies with ERROR
    # ("not receiving"). The vehicle had never been seen asking for the last item, so the
    # ERROR was taken for a refusal of a mission the vehicle held whole
    lost: list[str] = []

    def drop_the_last_request_and_the_accepted(way: str, data: bytes) -> bool:
        if way != "down":
            return False
        if 7 in _requested_seqs(data) and "request" not in lost:
            lost.append("request")
            return True
        if mavlink.MAV_MISSION_ACCEPTED in _mission_acks(data) and "accepted" not in lost:
            lost.append("accepted")
            return True
        return False

    with fake_vehicle(VehicleConfig()) as vehicle, \
            LossyRelay(("127.0.0.1", vehicle.port), drop_if=drop_the_last_request_and_the_accepted) as relay, \
            transport("native", relay.url) as client:
        report = upload_verified(client, sample_items(), client.autopilot)
    assert lost == ["request", "accepted"]
    assert report.verified and report.final_ack_missing
    assert [m.seq for m in vehicle.lists[0]] == list(range(8))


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
    ("ardupilot", 1, "final MISSION_ACK lost or refused (ERROR to the last item)"),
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

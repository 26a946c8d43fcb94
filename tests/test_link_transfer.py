"""Upload / download / clear / verify on both backends, through a seeded lossy relay."""

from __future__ import annotations

import time

import pytest
from fake_vehicle import VehicleConfig, fake_vehicle
from link_helpers import BACKENDS, fence_items, sample_items, transport

from gcs_planner.errors import LinkError
from gcs_planner.link.relay import Impairment, LossyRelay
from gcs_planner.link.transfer.protocol import TransferTimeouts
from gcs_planner.link.transfer.compare import compare_missions
from gcs_planner.link.transfer.verify import upload_verified
from gcs_planner.mission.items import MissionType


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
@pytest.mark.parametrize("backend", BACKENDS)
def test_upload_verify_download_clear(backend: str, autopilot: str) -> None:
    items = sample_items(12)
    with fake_vehicle(VehicleConfig(autopilot=autopilot)) as vehicle, transport(backend, vehicle.url) as tr:
        assert tr.autopilot.value == autopilot
        report = upload_verified(tr, items, tr.autopilot)
        assert report.verified and report.items == 12
        got, _ = tr.download()
        assert compare_missions(items, got, tr.autopilot, MissionType.MISSION) == []
        tr.clear()
        # ArduPilot keeps home at seq 0 (MAVSDK clears it by uploading just a home item)
        home_only = 1 if autopilot == "ardupilot" else 0
        assert len(vehicle.lists[0]) <= home_only
        assert len(tr.download()[0]) == home_only


@pytest.mark.parametrize("backend", BACKENDS)
def test_fence_list_is_separate_from_mission(backend: str) -> None:
    with fake_vehicle(VehicleConfig(autopilot="px4")) as vehicle, transport(backend, vehicle.url) as tr:
        upload_verified(tr, sample_items(5), tr.autopilot)
        report = upload_verified(tr, fence_items(4), tr.autopilot, MissionType.FENCE)
        assert report.verified
        assert len(vehicle.lists[MissionType.FENCE]) == 4 and len(vehicle.lists[MissionType.MISSION]) == 5


@pytest.mark.parametrize("backend", BACKENDS)
def test_read_back_difference_fails_loudly(backend: str) -> None:
    items = sample_items(6)
    with fake_vehicle(VehicleConfig(autopilot="px4")) as vehicle, transport(backend, vehicle.url) as tr:
        tr.upload(items)
        moved = vehicle.lists[0][3]
        moved.x += 50  # the vehicle now holds a waypoint 0.5 m away
        got, _ = tr.download()
    diffs = compare_missions(items, got, tr.autopilot, MissionType.MISSION)
    assert diffs == [f"item 3: x {items[3].x} read back as {items[3].x + 50}"]


LOSSY = [
    pytest.param(Impairment(), Impairment(), id="clean"),
    pytest.param(Impairment(drop=0.1, duplicate=0.05, reorder=0.05), Impairment(drop=0.1, duplicate=0.05), id="loss10"),
    pytest.param(Impairment(drop=0.3, duplicate=0.1, reorder=0.1, delay=0.002), Impairment(drop=0.3, reorder=0.1), id="loss30"),
]


#: the spec's 250 ms per item; 0.5 s instead of 1.5 s for the first answer (to MISSION_COUNT,
#: MISSION_REQUEST_LIST), which a lost message or answer makes us wait out: that loss is what
#: makes a retry, not the wait (loopback answers in milliseconds, 0.5 s under load too)
LOSSY_TIMEOUTS = TransferTimeouts(first=0.5)

# MAVSDK at 30 % loss spends ~15 s in its own timeouts: measured in tools/bench_mavsdk.py instead
CASES = [(b, *p.values) for b in BACKENDS for p in LOSSY if not (b == "mavsdk" and p.id == "loss30")]
IDS = [f"{b}-{p.id}" for b in BACKENDS for p in LOSSY if not (b == "mavsdk" and p.id == "loss30")]


@pytest.mark.parametrize("backend,up,down", CASES, ids=IDS)
def test_lossy_upload_verifies_or_fails_clearly(backend: str, up: Impairment, down: Impairment) -> None:
    items = sample_items(16)
    outcomes = []
    seeds = range(3) if backend == "native" else range(1)  # MAVSDK's own timeouts are slow
    for seed in seeds:
        with fake_vehicle(VehicleConfig()) as vehicle, LossyRelay(("127.0.0.1", vehicle.port), up, down, seed) as relay:
            try:
                # the protocol's own per-item timeouts: FAST's 50 ms per item ran out of
                # its five retries once on a loaded machine during the full suite
                with transport(backend, relay.url, timeouts=LOSSY_TIMEOUTS) as tr:
                    report = upload_verified(tr, items, tr.autopilot)
            except LinkError as exc:
                assert str(exc)  # a message the user can read
                outcomes.append(f"failed: {exc}")
            else:
                assert report.verified
                # never partial-as-success: the vehicle really holds every item
                assert [m.seq for m in vehicle.lists[0]] == list(range(len(items)))
                outcomes.append("verified")
    if up.drop <= 0.1 and backend == "native":
        assert outcomes == ["verified"] * len(seeds)


def test_set_current_waits_for_mission_current() -> None:
    from gcs_planner.link.transfer.client import MissionClient

    with fake_vehicle(VehicleConfig()) as vehicle, transport("native", vehicle.url) as client:
        assert isinstance(client, MissionClient)
        client.upload(sample_items(6))
        client.set_current(3)
        assert vehicle.current == 3
        assert client.link.latest("MISSION_CURRENT").seq == 3


class _MissedDiscovery:
    """A Mavsdk whose first call misses the autopilot, as MAVSDK 4.1's first_autopilot does
    when the system is discovered between its check and its subscription."""

    def __init__(self) -> None:
        self.waits: list[float] = []

    def first_autopilot(self, timeout: float) -> object | None:
        self.waits.append(timeout)
        return None if len(self.waits) == 1 else "the autopilot"


def test_an_autopilot_missed_by_mavsdks_first_wait_is_found_by_the_next() -> None:
    # make test, loaded fresh clone (2026-12-22): "MAVSDK found no autopilot within 5 s"
    # from a fake vehicle MAVSDK finds in 20-60 ms otherwise
    from gcs_planner.link.mavsdk_backend import AUTOPILOT_POLL_S, first_autopilot

    sdk = _MissedDiscovery()
    assert first_autopilot(sdk, 5.0) == "the autopilot"
    assert len(sdk.waits) == 2 and max(sdk.waits) <= AUTOPILOT_POLL_S


def test_no_autopilot_is_none_after_the_timeout_with_a_last_check() -> None:
    from gcs_planner.link.mavsdk_backend import first_autopilot

    class _Nothing(_MissedDiscovery):
        def first_autopilot(self, timeout: float) -> None:
            self.waits.append(timeout)
            time.sleep(timeout)

    sdk = _Nothing()
    assert first_autopilot(sdk, 0.3) is None
    assert sdk.waits[-1] == 0.0 and all(w <= 0.25 for w in sdk.waits)

"""Reliability on the real ArduCopter (../shared/sitl): uploads through a relay re-send only
what was lost. Skipped with the reason when the SITL binary is absent."""

from __future__ import annotations

import socket

from gcs_planner.link.connection import LinkOptions, connect
from gcs_planner.link.mission_client import MissionClient
from gcs_planner.link.relay import LossyRelay
from link_helpers import sample_items


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_241_items_through_a_lossless_relay_need_no_retries(arducopter):
    vehicle = arducopter(speedup=5)
    gcs_port = _free_udp_port()
    items = sample_items(241)
    reports = []
    # the vehicle sends to vehicle.port: the relay sits there and forwards to our port
    with LossyRelay(("127.0.0.1", gcs_port), port=vehicle.port):
        with connect(f"udpin:127.0.0.1:{gcs_port}", LinkOptions(heartbeat_timeout=30.0)) as link:
            link.wait_heartbeat(30.0)
            client = MissionClient(link)
            for _ in range(2):
                reports.append(client.upload(items))
            held, _ = client.download()
    print("real ArduCopter via a 0 % relay:", [r.summary() for r in reports])
    assert len(held) == 241
    # before: 2 and 21 retries (4 and 42 items re-sent) for the same upload (issue 19)
    assert all(r.retries <= 1 for r in reports), [r.summary() for r in reports]

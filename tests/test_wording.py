"""Console wording: counted nouns agree with their number (issue 17)."""

from __future__ import annotations

from gcs_planner.link.transfer.results import Backend, TransferReport
from gcs_planner.wording import count, towers_span


def test_count():
    assert count(1, "tower") == "1 tower"
    assert count(48, "viewpoint") == "48 viewpoints"
    assert count(0, "mission item") == "0 mission items"
    assert count(1, "retry", "retries") == "1 retry"
    assert count(6, "retry", "retries") == "6 retries"


def test_a_run_of_towers():
    assert towers_span("T97", "T97") == "tower T97"  # was "towers T97-T97"
    assert towers_span("T4", "T5") == "towers T4-T5"


def test_transfer_summary_says_which_backend_ran():
    one = TransferReport("upload", 2, 1, 0.5, verified=True).summary()
    assert one.startswith("upload of 1 item in 0.50 s via native (0 retries, 0 items re-sent")
    other = TransferReport("upload", 0, 12, 0.5, retries=1, backend=Backend.MAVSDK).summary()
    assert "12 items" in other and "via mavsdk" in other and "1 retry," in other

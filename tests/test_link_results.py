"""MAV_MISSION_RESULT as a value carried by the refusal error."""

from __future__ import annotations

from gcs_planner.errors import LinkError
from gcs_planner.link.transfer.results import MissionResult, TransferRefused, describe_result


def test_refusal_carries_the_result_enum() -> None:
    exc = TransferRefused(f"mission upload refused: {describe_result(4)}", 4)
    assert isinstance(exc, LinkError) and exc.exit_code == 5
    assert exc.result is MissionResult.NO_SPACE
    assert "NO_SPACE" in str(exc)


def test_unknown_result_code_is_kept_as_the_number() -> None:
    exc = TransferRefused(describe_result(99), 99)
    assert exc.result == 99 and not isinstance(exc.result, MissionResult)
    assert "unknown MAV_MISSION_RESULT 99" in str(exc)

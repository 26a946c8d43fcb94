"""After a failed or interrupted upload: the list read back (DENIED retried), said, cleared."""

from __future__ import annotations

import pytest
from link_helpers import sample_items

from gcs_planner.errors import LinkError
from gcs_planner.autopilot import Autopilot
from gcs_planner.link.transfer.after_failure import after_failure, drop_guess, read_back
from gcs_planner.link.transfer.verify import UploadInterrupted, upload_verified


class ScriptedTransport:
    """Holds ``held``; download is DENIED ``denied`` times first (ArduPilot for ~5 s)."""

    def __init__(self, held, denied=0, upload_error=None):
        self.held, self.denied, self.upload_error = list(held), denied, upload_error
        self.cleared = 0
        self.downloads = 0

    def upload(self, items, mission_type=0):
        raise self.upload_error

    def download(self, mission_type=0):
        self.downloads += 1
        if self.denied:
            self.denied -= 1
            raise LinkError("mission download refused: DENIED")
        return list(self.held), None

    def clear(self, mission_type=0):
        self.cleared += 1
        self.held = []


NEW = sample_items(20)


def _spliced(k):
    from dataclasses import replace

    return list(NEW[:k]) + [replace(item, z=item.z + 7.0) for item in sample_items(30)[k:]]


def test_a_spliced_list_is_described_and_cleared_by_default():
    t = ScriptedTransport(_spliced(6), denied=2)
    msg = after_failure(t, NEW, Autopilot.ARDUPILOT, 0, "upload: the vehicle stopped asking after item 5 "
                        "(5 retries); the vehicle now holds a PARTIAL mission (5 of 20 items: ...)", None,
                        read_tries=4, read_wait_s=0.0)  # the wait itself: test_read_back_retries_denied_...
    assert "PARTIAL" not in msg  # the guess is gone, the fact replaces it
    assert "read back: the vehicle holds 30 mission items: the first 6 of the new 20, then 24 that are not ours" in msg
    assert msg.endswith("the mission list has been cleared") and t.cleared == 1 and t.downloads == 3


def test_an_empty_or_whole_list_is_left_alone():
    for held, words in (([], "list is empty"), (NEW, "holds the new mission list whole")):
        t = ScriptedTransport(held)
        msg = after_failure(t, NEW, Autopilot.ARDUPILOT, 0, "upload failed", None)
        assert words in msg and t.cleared == 0


def test_when_nothing_can_be_read_back_it_says_so_and_clears():
    t = ScriptedTransport(_spliced(3), denied=99)
    msg = after_failure(t, NEW, Autopilot.ARDUPILOT, 0, "upload failed", None, read_tries=2, read_wait_s=0.0)
    assert "could not read back what the vehicle holds" in msg and t.cleared == 1


def test_read_back_retries_denied_then_gives_up():
    waits = []
    calls = iter([LinkError("DENIED"), LinkError("DENIED"), ["x"]])

    def download():
        v = next(calls)
        if isinstance(v, Exception):
            raise v
        return v

    assert read_back(download, tries=3, sleep=waits.append) == ["x"] and waits == [2.0, 2.0]
    with pytest.raises(LinkError):
        read_back(lambda: (_ for _ in ()).throw(LinkError("DENIED")), tries=2, sleep=waits.append)


def test_drop_guess_keeps_the_cause():
    assert drop_guess("upload refused after item 3: ERROR; the vehicle now holds a PARTIAL mission (3 of 9)") \
        == "upload refused after item 3: ERROR"


def test_ctrl_c_during_an_upload_reads_back_and_clears():
    t = ScriptedTransport(_spliced(6), upload_error=KeyboardInterrupt())
    with pytest.raises(UploadInterrupted, match="upload interrupted; read back: .*first 6 of the new 20.*cleared") as info:
        upload_verified(t, NEW, Autopilot.ARDUPILOT)
    assert info.value.exit_code == 130 and t.cleared == 1


def test_a_retry_that_gets_no_answer_keeps_what_the_first_attempt_did():
    """A link that went away mid-upload (a TCP bridge dropped, issue 19): attempt 1 stored
    items and broke off, attempt 2 got no answer to MISSION_COUNT. Its "unchanged or
    empty" alone would hide the first attempt's items."""
    from gcs_planner.link.transfer.results import TransferTimeout

    errors = iter([TransferTimeout("mission upload: the vehicle stopped asking after item 5 (5 retries)"),
                   LinkError("mission upload: no answer to MISSION_COUNT after 5 retries (1.5 s each); "
                             "the vehicle's mission list is unchanged or empty")])
    t = ScriptedTransport(_spliced(6))
    t.upload = lambda items, mission_type=0: (_ for _ in ()).throw(next(errors))  # type: ignore[method-assign]
    with pytest.raises(LinkError) as info:
        upload_verified(t, NEW, Autopilot.ARDUPILOT)
    msg = str(info.value)
    assert msg.startswith("mission upload: the vehicle stopped asking after item 5 (5 retries); then, tried "
                          "again from MISSION_COUNT: mission upload: no answer to MISSION_COUNT"), msg
    assert "first 6 of the new 20" in msg and t.cleared == 1

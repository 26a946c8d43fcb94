"""fly's remaining-time figure: from the WPNav model, the vehicle's parameters, and the flight so far."""

from __future__ import annotations

import queue
from pathlib import Path
from types import SimpleNamespace

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs_planner.autopilot import Autopilot
from gcs_planner.link.remaining import Progress, read_nav_params
from gcs_planner.mission.flight_time import WpNavParams, estimate
from gcs_planner.mission.formats import read_mission_dir

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def mission():
    return read_mission_dir(REPO / "missions" / "single-tower")


def test_first_figure_is_the_whole_flight_not_the_distance_at_cruise_speed(mission) -> None:
    """Issue 17: the old line said ~96 s left for a flight of 407 s (577 s on the real firmware;
    362.6 s for today's missions/single-tower, photos on the move: tools/bench_inspection.py
    --fly sitl --only single-tower)."""
    prog = Progress(mission)
    first = prog.seqs[0]
    left = prog.remaining_s(first, 0.0)
    assert left == pytest.approx(estimate(mission).total_s)
    assert 0.9 * 362.6 < left < 1.1 * 362.6


def test_remaining_time_is_corrected_by_the_flight_so_far(mission) -> None:
    est = estimate(mission)
    navs = [i.seq for i in est.items if i.phase]
    mid = navs[len(navs) // 2]
    planned_at_mid = est.total_s - est.remaining_from(mid)
    on_time, late = Progress(mission), Progress(mission)
    assert on_time.remaining_s(mid, planned_at_mid) == pytest.approx(est.remaining_from(mid))
    # the vehicle reached the middle 20 % later than the model said: the rest takes 20 % longer
    assert late.remaining_s(mid, 1.2 * planned_at_mid) == pytest.approx(1.2 * est.remaining_from(mid))
    # time spent inside the current item counts down, never below zero
    item = est.item(mid)
    assert on_time.remaining_s(mid, planned_at_mid + item.seconds) == pytest.approx(
        est.remaining_from(mid) - item.seconds)
    last_at = est.total_s - est.remaining_from(navs[-1])
    assert on_time.remaining_s(navs[-1], last_at) == pytest.approx(est.item(navs[-1]).seconds)
    assert on_time.remaining_s(navs[-1], last_at + 1000.0) == 0.0


class _FakeLink:
    """Answers PARAM_REQUEST_READ for the names it knows, like a vehicle would."""

    autopilot = Autopilot.ARDUPILOT
    target_system, target_component = 1, 1

    def __init__(self, values: dict[str, float]) -> None:
        self.values = values
        self.mav = mavlink.MAVLink(None)
        self.q: queue.Queue = queue.Queue()
        self.asked: list[str] = []

    def subscribe(self, types):
        link = self

        class Sub:
            def __enter__(self):
                return self

            def __exit__(self, *exc):
                return None

            def get(self, timeout):
                try:
                    return link.q.get(timeout=max(timeout, 0.0))
                except queue.Empty:
                    return None
        return Sub()

    def send(self, msg) -> None:
        name = msg.param_id.decode() if isinstance(msg.param_id, bytes) else msg.param_id
        self.asked.append(name)
        if name in self.values:
            self.q.put(SimpleNamespace(param_id=name, param_value=self.values[name],
                                       param_type=mavlink.MAV_PARAM_TYPE_REAL32,
                                       get_srcSystem=lambda: self.target_system))


def test_parameters_are_read_from_the_vehicle_and_defaults_fill_the_rest() -> None:
    link = _FakeLink({"WPNAV_SPEED": 700.0, "WPNAV_JERK": 2.0, "RTL_LOIT_TIME": 0.0})
    p = read_nav_params(link, timeout=0.2)
    assert (p.speed, p.jerk, p.rtl_loiter_s) == (7.0, 2.0, 0.0)
    assert p.speed_up == WpNavParams().speed_up  # never answered: the firmware default
    assert "WPNAV_ACCEL" in link.asked and link.asked.count("WPNAV_ACCEL") == 2  # asked again once


def test_another_autopilot_gets_the_defaults() -> None:
    link = _FakeLink({"WPNAV_SPEED": 700.0})
    link.autopilot = Autopilot.PX4
    assert read_nav_params(link) == WpNavParams() and link.asked == []

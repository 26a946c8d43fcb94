"""In the air: follow the flight until the vehicle disarms, and say what the link showed.

The telemetry streams are kept asked for (:class:`~gcs_planner.link.streams.StreamKeeper`);
a flight with no position sample (or under 5 % covered) ends ``blind``, never ``completed``; a mode
change we did not ask for is named (another ground station, or the vehicle itself: a
failsafe); a mission changed under us ends the flight ``taken_over``; a lost link is
said once, with its return.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

from gcs_planner.analysis.coverage import Coverage, position_coverage
from gcs_planner.link.action import Commander, is_armed, mode_name
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.crew_log import CrewLog
from gcs_planner.link.energy_watch import EnergyWatch
from gcs_planner.link.flight_state import FlightState, VehicleClock, Watch
from gcs_planner.link.flight_types import FlightOptions, FlightOutcome, FlightResult
from gcs_planner.link.launch import image_count
from gcs_planner.link.others import MISSION_COMPLETE, OtherStations
from gcs_planner.link.remaining import Progress
from gcs_planner.link.streams import StreamKeeper
from gcs_planner.mission.energy_plan import EnergyPlan
from gcs_planner.mission.flight_time import WpNavParams
from gcs_planner.mission.model import Mission
from gcs_planner.mission.numbering import item_count, item_title

END_MODES = frozenset({"RTL", "LAND"})
#: vehicle s without a position sample before the crew is told (and told again when back)
POSITION_SILENCE_S = 5.0
#: a MISSION_CURRENT.total of 0 or UINT16_MAX says nothing about the count
_NO_TOTAL = (0, 0xFFFF)


class FlightMonitor:
    """Looks at the latest telemetry of one flight until it is over.

    Parameters
    ----------
    link, mission, options, cmd, log, keeper, clock, others, state
        The flight's link, mission, options, commander, crew log, stream keeper,
        vehicle clock, other stations and shared state.
    energy
        The mission's energy plan and the reserve (for the in-air energy watch).
    nav_params
        The vehicle's WPNAV parameters as read before the flight (None: defaults).
    step_hooks
        Called as ``hook(owner, watch)`` at every look while the vehicle is armed and heard.
    """

    def __init__(self, link: VehicleLink, mission: Mission, options: FlightOptions, cmd: Commander,
                 log: CrewLog, keeper: StreamKeeper, clock: VehicleClock, others: OtherStations,
                 state: FlightState, energy: Callable[[], tuple[EnergyPlan, float]],
                 nav_params: Callable[[], WpNavParams | None],
                 step_hooks: list[Callable[[Any, Watch], None]], owner: Any) -> None:
        self.link, self.mission, self.options, self.cmd = link, mission, options, cmd
        self.log, self.keeper, self.clock, self.others, self.state = log, keeper, clock, others, state
        self._energy_plan, self._nav_params = energy, nav_params
        self._hooks, self._owner = step_hooks, owner
        self._energy: EnergyWatch | None = None
        self._reconnects_seen = link.reconnects

    def new_watch(self) -> Watch:
        """Begin watching (the in-air energy watch listens from here to the result)."""
        plan, reserve = self._energy_plan()
        self._energy = EnergyWatch.attach(self.link, plan, reserve, self.log.event)
        w = Watch(time.monotonic(), Progress(self.mission, self._nav_params(), self._energy))
        w.t0 = self.clock.now_s
        self.state.watch = w
        return w

    def run(self) -> FlightResult:
        """Follow the flight until the vehicle disarms (or the link is lost for good)."""
        w = self.state.watch or self.new_watch()
        try:
            while (outcome := self.step(w)) is None:
                time.sleep(0.05)
        finally:
            self.close_energy()
        return self.result(outcome, w)

    def step(self, w: Watch) -> FlightOutcome | None:
        """One look at the latest telemetry; an outcome when the flight is over."""
        self.state.raise_asked()
        self._follow_reconnects()
        self._update_clock(w)
        if not self._link_alive(w):
            assert w.lost_since is not None
            limit = self.options.reconnect_timeout
            if limit is not None and time.monotonic() - w.lost_since > limit:
                self._close_outage(w)
                return FlightOutcome.LINK_LOST
            if time.monotonic() - w.start > self.options.max_duration:
                self._close_outage(w)
                return FlightOutcome.TIMEOUT
            return None
        self.keeper.tick()
        self._watch_position(w)
        hb = self.link.latest("HEARTBEAT")
        self._check_mode(w, mode_name(self.link.autopilot, hb.custom_mode))
        if not is_armed(hb):
            return self._landed(w)
        self._check_battery(w)
        for hook in self._hooks:  # e.g. a fleet's hold and resume
            hook(self._owner, w)
        if time.monotonic() - w.start > self.options.max_duration:
            return FlightOutcome.TIMEOUT
        pos = self.link.latest("GLOBAL_POSITION_INT")
        if pos is not None and time.monotonic() - w.last_print >= self.options.progress_period:
            w.last_print = time.monotonic()
            self.log.echo(w.progress.line(max(w.seq, 0), pos, w.elapsed) + self._coverage_note(w))
        return None

    def _landed(self, w: Watch) -> FlightOutcome:
        """The vehicle disarmed: how the flight ended, said once."""
        w.end_s = self.clock.now_s  # the flight's end, before the wait for the image count
        image_count(self.link)  # photos taken: the tlog keeps the answer for the photo count
        if w.interrupted:
            outcome = FlightOutcome.INTERRUPTED
        elif w.taken_over:
            outcome = FlightOutcome.TAKEN_OVER
        elif w.failsafe:
            outcome = FlightOutcome.FAILSAFE
        elif self._coverage(w).blind:
            outcome = FlightOutcome.BLIND
        else:
            outcome = FlightOutcome.COMPLETED
        self.log.event(f"landed and disarmed: {outcome.value}")
        return outcome

    def _coverage(self, w: Watch) -> Coverage:
        if w.t0 is None and self.clock.now_s is not None:
            w.t0 = self.clock.now_s  # the clock started only after the monitor did
        start = w.t0 if w.t0 is not None else math.nan
        end = w.end_s if w.end_s is not None else self.clock.now_s
        end = end if end is not None else math.nan
        return position_coverage(self.clock.samples_since(start if math.isfinite(start) else 0.0), start, end)

    def _coverage_note(self, w: Watch) -> str:
        cov = self._coverage(w)
        return "" if cov.fraction >= 0.95 else f"; position seen {100.0 * cov.fraction:.0f} % of the flight"

    def _watch_position(self, w: Watch) -> None:
        """Say once when the position stream stops while the vehicle is heard, and when it is back."""
        now = self.clock.now_s
        if now is None or w.t0 is None:
            return
        last = self.clock.positions[-1] if self.clock.positions else w.t0
        silent = now - last
        if silent > POSITION_SILENCE_S and not w.pos_silent_said:
            w.pos_silent_said = True
            self.log.event(f"no position from the vehicle for {silent:.0f} s (vehicle time, heartbeats still "
                           f"arriving): {self.keeper.describe('GLOBAL_POSITION_INT')}; asking again")
        elif silent <= POSITION_SILENCE_S and w.pos_silent_said:
            w.pos_silent_said = False
            self.log.event("position stream back")

    def _update_clock(self, w: Watch) -> None:
        """Current item and elapsed vehicle time (time_boot_ms runs with the sim's speed-up)."""
        cur = self.link.latest("MISSION_CURRENT")
        if cur is not None:
            self._check_total(w, cur)
            if getattr(cur, "mission_state", 0) == MISSION_COMPLETE:
                w.complete = True  # ArduPilot then says seq 0: keep the last item flown
            elif cur.seq > 0 or not self.mission.flavour.has_home_item:
                w.seq = cur.seq
        if self.clock.now_s is not None:
            w.t0 = self.clock.now_s if w.t0 is None else w.t0
            w.elapsed = self.clock.now_s - w.t0

    def _check_total(self, w: Watch, cur: Any) -> None:
        """MISSION_CURRENT.total other than our count: someone changed the mission."""
        total = getattr(cur, "total", 0)
        if total in _NO_TOTAL:
            return
        if total == item_count(self.mission):
            w.total_matched = True
        elif w.total_matched and total not in w.totals_said:
            w.totals_said.add(total)
            self.log.mission_changed(f"MISSION_CURRENT says {total} items, ours has {item_count(self.mission)}")

    def _follow_reconnects(self) -> None:
        """Log what happened to a TCP / serial connection; after a re-open, ask for the
        streams again (a restarted vehicle or bridge forgot them)."""
        for note in self.link.take_notes():
            self.log.event(f"link: {note}")
        if self.link.reconnects != self._reconnects_seen:
            self._reconnects_seen = self.link.reconnects
            self.cmd.request_streams()

    def _link_alive(self, w: Watch) -> bool:
        """Report a silent (or closed) link once, and its return; False while it is lost."""
        age = self.link.heartbeat_age()
        if age > self.options.link_timeout or self.link.is_down:
            if w.lost_since is None:
                w.lost_since = time.monotonic() - age
                w.lost_at_s = w.elapsed
                w.lost_cause = "closed" if self.link.is_down else "silent"
                why = "the connection closed" if self.link.is_down else f"no heartbeat for {age:.1f} s"
                self.log.event(f"link lost at {w.elapsed:.0f} s: {why}; "
                               "listening until it comes back and the vehicle lands")
            return False
        if w.lost_since is not None:
            gap = self._close_outage(w)
            self.log.event(f"link regained after {gap:.1f} s (the vehicle was on its own)")
        return True

    def _close_outage(self, w: Watch) -> float:
        """Record the outage in progress; its length (wall s)."""
        assert w.lost_since is not None
        gap = time.monotonic() - w.lost_since
        w.outages.append({"start_s": round(w.lost_at_s, 1), "duration_s": round(gap, 1),
                          "cause": w.lost_cause})
        w.lost_since = None
        return gap

    def _check_mode(self, w: Watch, mode: str) -> None:
        """A mode we did not ask for while in AUTO: who changed it, in words."""
        ours = self.state.our_mode
        if mode == ours or ours != "AUTO" or self._normal_end(mode, w.seq):
            return
        self.state.our_mode = mode
        station = self.others.recent(f"mode {mode}") or self.others.recent("asked for mode")
        if station is not None:
            w.taken_over = True
            self.log.event(f"TAKEN OVER: the vehicle switched to {mode}, asked for by {station.name}")
            return
        w.failsafe = True
        recent = self.log.alerts_since(10.0)
        others = [s.name for s in self.others.ground_stations()]
        last = self.others.last_action(within_s=30.0)
        after = f"; just before, {last[0].name} {last[1]}" if last is not None else ""
        if recent:
            why = f"the vehicle said: {recent[-1]}{after}"
        elif last is not None:
            why = f"not asked by us; the vehicle gave no reason{after}"
        elif others:
            why = (f"not asked by us; {', '.join(others)} is on the link, or a pilot's RC switched it; "
                   "the vehicle gave no failsafe reason")
        else:
            why = f"not asked by us; no failsafe text (last: {self.log.texts[-1:]})"
        self.log.event(f"FAILSAFE: the vehicle switched to {mode} by itself or by another hand ({why})")

    def _check_battery(self, w: Watch) -> None:
        status = self.link.latest("SYS_STATUS")
        low = status is not None and 0 <= status.battery_remaining <= self.options.battery_low_pct
        if low and not w.battery_warned:
            w.battery_warned = True
            self.log.event(f"battery low: {status.battery_remaining} %")

    def _normal_end(self, mode: str, seq: int) -> bool:
        """PX4 switches to RTL/LAND itself at a final RTL/LAND item: not a failsafe."""
        last = len(self.mission.items) - 1
        return mode in END_MODES and seq >= last - 1

    def close_energy(self) -> None:
        """Stop the in-air energy watch (idempotent)."""
        if self._energy is not None:
            self._energy.close()

    def result(self, outcome: FlightOutcome, w: Watch | None, start: float | None = None,
               signum: int | None = None) -> FlightResult:
        """The flight's :class:`FlightResult` (flight.json)."""
        self.close_energy()
        wall = time.monotonic() - (w.start if w is not None else (start or time.monotonic()))
        seq = w.seq if w is not None else -1
        if w is not None and w.complete:
            seq = max(seq, len(self.mission.items) - 1)
        elapsed = w.elapsed if w is not None and w.t0 is not None else math.nan
        title = item_title(self.mission, seq)
        if w is not None and w.complete:
            title += ", mission complete"
        return FlightResult(
            outcome, wall, elapsed, seq, len(self.mission.items), tuple(self.log.events),
            tuple(w.outages) if w is not None else (), title, bool(w is not None and w.complete),
            self._coverage(w) if w is not None else None, signum, bool(w is not None and w.left_in_air),
            tuple(s.name for s in self.others.ground_stations()))

"""Fly a fleet's schedule: every vehicle its sorties, together, watched, each recorded as ``fly`` records it.

One thread per vehicle flies its sorties in order, each with :func:`gcs_planner.app.fly.fly`
(the same upload and verify, checks, flight, tlog, telemetry, track and report as ``fly``,
into ``OUT/<vehicle>/<sortie>/``). After the upload it waits (``FlyRequest.before_flight``)
until the watch releases it: its slot is due and its take-off is clear. The calling
thread is the watch: every :data:`LOOK_S` it reads each flying vehicle's position and
current item from its link, and asks :func:`gcs_planner.app.fleet_watch.decide` whom to
hold; the vehicle's own flight thread switches it to BRAKE (LOITER where the firmware has
no BRAKE) and back to AUTO at its next look (``MissionFlight.step_hooks``,
``MissionFlight.command_mode``).

A vehicle whose link is lost flies on as its flight does (listened to until it lands);
the watch predicts it along its plan and the others go on. A sortie that does not
complete leaves that vehicle's later sorties unflown (said in fleet.json). Ctrl-C (or
SIGTERM) asks every flying vehicle for what ``fly``'s Ctrl-C asks (RTL or hold) and
records them all to their landing; the sorties not yet flown are not started; a second
one stops listening. The fleet clock is the ground station's wall clock times the
vehicles' speed-up (1 for real vehicles).
"""

from __future__ import annotations

import contextlib
import json
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from gcs_planner.analysis.fleet_separation import FleetClock
from gcs_planner.app.fleet_schedule import Assignment, FleetSortie, Schedule
from gcs_planner.app.fleet_watch import Seen, State, decide
from gcs_planner.app.fly import FlyRequest, fly
from gcs_planner.app.sim_process import run_sim
from gcs_planner.autopilot import Autopilot
from gcs_planner.errors import FlightError, GcsPlannerError
from gcs_planner.fileio import write_text_atomic
from gcs_planner.geo import GeoPoint, LocalFrame
from gcs_planner.input_file import read_input_json
from gcs_planner.link.action import is_armed
from gcs_planner.link.flight import FlightInterrupted, FlightOptions, MissionFlight
from gcs_planner.link.transport import LinkSettings
from gcs_planner.mission.trajectory import Trajectory

#: wall s between two looks of the watch
LOOK_S = 0.1
#: wall s before its slot a vehicle is released: fly's parameter read, readiness check
#: and arming take about this long on loopback
RELEASE_LEAD_WALL_S = 1.0
#: wall s without a position before the watch counts a vehicle lost
LOST_AFTER_WALL_S = 3.0
#: wall s over which a vehicle's clock rate is measured (its time_boot_ms steps in ms)
RATE_WINDOW_WALL_S = 2.0
#: wall s between the points of the fleet clock recorded for the tlogs
CLOCK_POINT_WALL_S = 1.0
#: the modes a hold asks for, in order (the built-in vehicle and PX4 have no BRAKE)
HOLD_MODES = ("BRAKE", "LOITER")

Echo = Callable[[str], None]


class VehicleSource(Protocol):
    """Where a vehicle's link comes from, sortie after sortie."""

    name: str

    def open(self, home: GeoPoint, echo: Echo) -> contextlib.AbstractContextManager[LinkSettings]:
        """The link settings to fly a sortie from ``home`` (a sim started there, a SITL, or
        the vehicle the crew has carried there)."""
        ...


@dataclass(frozen=True)
class ConnectedVehicle:
    """A vehicle on a fixed URL (``--connect``, fleet.yaml's ``connect``)."""

    name: str
    settings: LinkSettings

    @contextlib.contextmanager
    def open(self, home: GeoPoint, echo: Echo) -> Iterator[LinkSettings]:
        echo(f"vehicle {self.name}: fly it from {home.lat:.6f}, {home.lon:.6f} (fly checks it is there)")
        yield self.settings


@dataclass(frozen=True)
class SimVehicle:
    """A built-in simulated vehicle, started at each sortie's launch point (``--sim``)."""

    name: str
    speedup: float = 10.0

    @contextlib.contextmanager
    def open(self, home: GeoPoint, echo: Echo) -> Iterator[LinkSettings]:
        with run_sim(home, "ardupilot", self.speedup, None) as sim:
            yield LinkSettings(url=sim.url)


@dataclass
class _Outcome:
    """What became of one assignment."""

    assignment: Assignment
    folder: Path
    outcome: str = "not flown"
    note: str = ""
    started_s: float | None = None  #: take-off (armed, fleet clock)
    landed_s: float | None = None
    holds: list = field(default_factory=list)  #: {"from_s", "to_s", "reason"}


class _Pilot:
    """One vehicle: its thread flies its sorties; the watch reads and steers it."""

    def __init__(self, source: VehicleSource, jobs: list[tuple[Assignment, FleetSortie, Trajectory]],
                 run: "_FleetRun") -> None:
        self.source, self.jobs, self.run = source, jobs, run
        self.name = source.name
        self.lock = threading.Lock()
        self.flight: MissionFlight | None = None
        self.job: int = -1  #: index into jobs of the sortie in hand
        self.phase = "idle"  #: idle, waiting, released, done
        self.released = threading.Event()
        self.want_hold = False
        self.held = False
        self.hold_mode = ""
        self.progress = 0.0
        self.progress_at: float | None = None  #: fleet s of the last progress
        self.last_pos_wall = 0.0
        self.meter = _RateMeter()
        self.outcomes = [_Outcome(a, run.out / self.name / a.sortie) for a, _, _ in jobs]
        self.thread = threading.Thread(target=self._fly_all, name=f"fleet-{self.name}", daemon=True)

    def echo(self, text: str) -> None:
        sortie = self.jobs[self.job][0].sortie if 0 <= self.job < len(self.jobs) else "-"
        self.run.echo(f"[{self.name} {sortie}] {text}")

    # ------------------------------------------------------------ its thread
    def _fly_all(self) -> None:
        try:
            for k, (a, sortie, _) in enumerate(self.jobs):
                out = self.outcomes[k]
                if self.run.stopping.is_set():
                    out.note = "the fleet was interrupted before it"
                    continue
                if k > 0 and self.outcomes[k - 1].outcome != "completed":
                    out.note = f"not flown: {self.jobs[k - 1][0].sortie} on this vehicle did not complete"
                    continue
                with self.lock:
                    self.job, self.phase, self.progress, self.progress_at = k, "idle", 0.0, None
                    self.released.clear()
                self._fly_one(out, sortie)
        finally:
            with self.lock:
                self.phase, self.flight = "done", None

    def _fly_one(self, out: _Outcome, sortie: FleetSortie) -> None:
        request = FlyRequest(target=sortie.folder, out_dir=out.folder, settings=None, flight=self.run.options,
                             report=self.run.report, assets=self.run.out,
                             mission_label=f"{self.name}/{sortie.name}", before_flight=self._before_flight)
        try:
            with self.source.open(sortie.mission.home, self.echo) as settings:
                fly(replace(request, settings=settings), self.echo)
            out.outcome = "completed"
        except FlightInterrupted as exc:
            out.outcome, out.note = "interrupted", str(exc)
        except (GcsPlannerError, OSError) as exc:
            out.outcome, out.note = _flown_outcome(out.folder), str(exc)
        self.echo(f"{sortie.name}: {out.outcome}{': ' + out.note if out.note else ''}")
        with self.lock:
            self.flight, self.phase = None, "idle"
            if self.held:
                self._close_hold(out)

    def _before_flight(self, flight: MissionFlight) -> None:
        """Uploaded and checked: wait for the watch's release (or the fleet's stop)."""
        with self.lock:
            self.flight, self.phase, self.held, self.want_hold = flight, "waiting", False, False
        flight.step_hooks.append(self._hook)
        self.echo("uploaded; waiting for its slot")
        while not self.released.wait(0.05):
            if self.run.stopping.is_set():
                raise FlightError("not flown: the fleet was interrupted before its take-off")
        with self.lock:
            self.phase = "released"

    def _hook(self, flight: MissionFlight, _watch: Any) -> None:
        """In the flight's thread, at every look: apply the watch's hold or resume."""
        want = self.want_hold
        if want == self.held or self.run.stopping.is_set():
            return  # after a Ctrl-C the vehicle does what the interrupt asked, nothing else
        if want:
            names = HOLD_MODES if flight.link.autopilot is Autopilot.ARDUPILOT else ("LOITER",)
            mode = next((m for m in names if flight.command_mode(m)), "")
            if not mode:
                self.echo("HOLD refused by the vehicle (BRAKE / LOITER); asking again")
                return
            with self.lock:
                self.held, self.hold_mode = True, mode
                out = self.outcomes[self.job]
                out.holds.append({"from_s": round(self.run.now_s(), 1), "to_s": None, "mode": mode,
                                  "reason": self.run.reasons.get(self.name, "")})
            self.echo(f"HOLD ({mode}): {self.run.reasons.get(self.name, '')}")
        else:
            if not flight.command_mode("AUTO"):
                self.echo("resume refused by the vehicle (AUTO); asking again")
                return
            with self.lock:
                self._close_hold(self.outcomes[self.job])
            self.echo("resumed (AUTO): clear")

    def _close_hold(self, out: _Outcome) -> None:
        self.held = False
        if out.holds and out.holds[-1]["to_s"] is None:
            out.holds[-1]["to_s"] = round(self.run.now_s(), 1)

    # ------------------------------------------------------------ what the watch sees
    def clock_rate(self) -> float | None:
        """Its vehicle's clock rate now (vehicle s per wall s; None: not measured)."""
        flight = self.flight
        return None if flight is None else self.meter.add(time.monotonic(), flight.clock.now_s)

    def seen(self, frame: LocalFrame, now_wall: float) -> Seen | None:
        """This vehicle for the watch (None: nothing in hand, or on the ground after its sortie)."""
        with self.lock:
            flight, phase, k = self.flight, self.phase, self.job
        if flight is None or k < 0 or phase in ("idle", "done"):
            return None
        a, sortie, track = self.jobs[k]
        out = self.outcomes[k]
        if phase == "waiting":
            return Seen(self.name, track, a.start_s - RELEASE_LEAD_WALL_S * self.run.rate, State.WAITING)
        hb = flight.link.latest("HEARTBEAT")
        pos = flight.link.latest("GLOBAL_POSITION_INT")
        armed = hb is not None and is_armed(hb)
        now_s = self.run.now_s()
        if armed and out.started_s is None:
            out.started_s = now_s
        if out.started_s is not None and not armed:
            if out.landed_s is None:
                out.landed_s = now_s
            return None  # landed: the crew takes it aside
        if not armed:  # released, arming: it takes off now
            return Seen(self.name, track, now_s, State.WAITING)
        enu = None
        if pos is not None and (pos.lat or pos.lon):
            home = sortie.mission.home
            enu = frame.to_enu(pos.lat / 1e7, pos.lon / 1e7, home.alt + pos.relative_alt / 1e3)
            self.last_pos_wall = float(getattr(pos, "_timestamp", now_wall))
        cur = flight.link.latest("MISSION_CURRENT")
        since = now_s - (self.progress_at if self.progress_at is not None else out.started_s or now_s)
        self.progress_at = now_s
        lost = enu is None or now_wall - self.last_pos_wall > LOST_AFTER_WALL_S
        if lost:
            # flying on without us: along its plan as on schedule since its last look
            self.progress = min(track.duration, self.progress + since)
            return Seen(self.name, track, a.start_s, State.LOST, None, self.progress)
        seq = int(cur.seq) if cur is not None else -1
        self.progress = track.progress(seq, enu, self.progress, max(since, 0.0))
        return Seen(self.name, track, a.start_s, State.HELD if self.held else State.RUNNING, enu, self.progress)


class _FleetRun:
    """The shared state of one fleet flight."""

    def __init__(self, out: Path, speedup: float, options: FlightOptions, report: bool, echo: Echo) -> None:
        self.out, self.speedup, self.options, self.report = out, speedup, options, report
        self._echo_lock = threading.Lock()
        self._echo = echo
        self.stopping = threading.Event()
        self.t0: float | None = None  #: monotonic of the fleet clock's 0 (None: not started)
        self.t0_wall = time.time()
        self.reasons: dict[str, str] = {}
        self._clock_lock = threading.Lock()
        self._fleet_s = 0.0  #: the fleet clock at the last tick
        self._tick = 0.0  #: monotonic of the last tick
        self.rate = speedup  #: vehicle s per wall s since the last tick
        self.points: list[tuple[float, float]] = []  #: (epoch s, fleet s), one a second or so

    def start_clock(self) -> None:
        """The fleet clock starts: every vehicle of the first slots is uploaded and waiting."""
        self.t0, self.t0_wall = time.monotonic(), time.time()
        # it starts a release lead before 0: the first slots are released now, and take off at 0
        self._tick, self._fleet_s = self.t0, -RELEASE_LEAD_WALL_S * self.speedup
        self.points = [(self.t0_wall, self._fleet_s)]

    def tick(self, rates: list[float]) -> None:
        """The watch's look: the clock runs on at the vehicles' median clock rate (their
        ``time_boot_ms`` against the wall), the speed-up when none is measured."""
        if self.t0 is None:
            return
        now, wall = time.monotonic(), time.time()
        with self._clock_lock:
            self._fleet_s += (now - self._tick) * self.rate
            self._tick = now
            self.rate = float(np.median(rates)) if rates else self.speedup
            if wall - self.points[-1][0] >= CLOCK_POINT_WALL_S:
                self.points.append((wall, self._fleet_s))

    def now_s(self) -> float:
        """The fleet clock (vehicle seconds); 0 until it starts."""
        if self.t0 is None:
            return 0.0
        with self._clock_lock:
            return self._fleet_s + (time.monotonic() - self._tick) * self.rate

    def clock(self) -> FleetClock:
        """The fleet clock against the wall clock, for the tlogs' positions."""
        now = self.now_s()
        with self._clock_lock:
            points = [*self.points, (time.time(), now)] if self.t0 is not None else []
        return FleetClock(tuple(w for w, _ in points), tuple(f for _, f in points), self.speedup)

    def echo(self, text: str) -> None:
        with self._echo_lock:
            self._echo(text)


class _RateMeter:
    """A vehicle's clock rate: vehicle s per wall s over the last :data:`RATE_WINDOW_WALL_S`."""

    def __init__(self) -> None:
        self.samples: deque[tuple[float, float]] = deque()

    def add(self, wall: float, vehicle_s: float | None) -> float | None:
        """Record a look; the rate (None: not measured yet)."""
        if vehicle_s is None:
            return None
        if self.samples and vehicle_s < self.samples[-1][1] - 5.0:
            self.samples.clear()  # a new sim or SITL for the next sortie: its clock starts again
        self.samples.append((wall, vehicle_s))
        while len(self.samples) > 2 and wall - self.samples[1][0] >= RATE_WINDOW_WALL_S:
            self.samples.popleft()
        w0, v0 = self.samples[0]
        if wall - w0 < RATE_WINDOW_WALL_S / 2 or vehicle_s <= v0:
            return None
        return (vehicle_s - v0) / (wall - w0)


@dataclass(frozen=True)
class FleetFlight:
    """What the fleet flew: each assignment's outcome, the watch's events, the clocks."""

    outcomes: tuple[dict, ...]
    events: tuple[str, ...]
    clock: FleetClock  #: the fleet clock against the wall clock
    speedup: float
    signal: int | None = None  #: the signal that stopped the fleet
    live_min_m: float = float("inf")  #: the smallest distance the watch saw (its own looks)


def fly_fleet(schedule: Schedule, sorties: dict[str, FleetSortie], sources: dict[str, VehicleSource],
              out: Path, speedup: float = 1.0, options: FlightOptions = FlightOptions(),
              report: bool = True, echo: Echo = print) -> FleetFlight:
    """Fly ``schedule`` with the vehicles of ``sources`` (by name), recording into ``out``.

    Returns when every vehicle has landed (or been given up); a Ctrl-C / SIGTERM (raised
    in this thread) has every flying vehicle RTL or hold, recorded to its landing: the
    result then carries the signal (the caller exits 128 + it).
    """
    run = _FleetRun(out, speedup, options, report, echo)
    frame = LocalFrame(schedule.origin)
    pilots = []
    for name, source in sources.items():
        jobs = [(a, sorties[a.sortie], schedule.tracks[(a.sortie, a.vehicle)]) for a in schedule.for_vehicle(name)]
        if jobs:
            pilots.append(_Pilot(source, jobs, run))
    for p in pilots:
        p.thread.start()
    events: list[str] = []
    signum: int | None = None
    interrupts = 0
    live_min = float("inf")
    held_before: dict[str, bool] = {}
    prepared_by = time.monotonic() + options.ready_timeout
    while any(p.thread.is_alive() for p in pilots):
        try:
            if run.t0 is None:  # the clock starts once the first sorties are uploaded and waiting
                if all(p.phase in ("waiting", "done") or not p.thread.is_alive() for p in pilots) \
                        or time.monotonic() > prepared_by or run.stopping.is_set():
                    run.start_clock()
                    line = "fleet clock started: every vehicle has its first sortie uploaded"
                    events.append(line)
                    run.echo(line)
                time.sleep(LOOK_S)
                continue
            live_min = min(live_min, _look(run, pilots, frame, schedule, events, held_before))
            time.sleep(LOOK_S)
        except KeyboardInterrupt as exc:  # Ctrl-C / SIGTERM (interrupts.install)
            interrupts += 1
            signum = int(getattr(exc, "signum", signal.SIGINT))
            run.stopping.set()
            what = "RTL" if options.on_interrupt == "rtl" else "hold"
            line = (f"fleet interrupted by {signal.Signals(signum).name}: asking every flying vehicle for {what}, "
                    "recording to the landing; no further sortie starts" if interrupts == 1 else
                    "second interrupt: every vehicle stops listening")
            events.append(line)
            run.echo(line)
            for p in pilots:
                with p.lock:
                    flight, phase = p.flight, p.phase
                if flight is not None and phase == "released":
                    flight.request_interrupt(signum)
    for p in pilots:
        p.thread.join()
    outcomes = []
    for p in pilots:
        for o in p.outcomes:
            outcomes.append({"sortie": o.assignment.sortie, "vehicle": p.name, "folder": f"{p.name}/{o.assignment.sortie}",
                             "outcome": o.outcome, "note": o.note, "planned_start_s": round(o.assignment.start_s, 1),
                             "planned_end_s": round(o.assignment.end_s, 1),
                             "started_s": None if o.started_s is None else round(o.started_s, 1),
                             "landed_s": None if o.landed_s is None else round(o.landed_s, 1),
                             "holds": o.holds})
    return FleetFlight(tuple(outcomes), tuple(events), run.clock(), speedup, signum, live_min)


def _look(run: _FleetRun, pilots: list[_Pilot], frame: LocalFrame, schedule: Schedule, events: list[str],
          held_before: dict[str, bool]) -> float:
    """One look of the watch: who is where, whom to hold, whom to release; the smallest
    distance between two vehicles in the air."""
    run.tick([r for r in (p.clock_rate() for p in pilots) if r is not None])
    now_wall = time.time()
    now_s = run.now_s()
    seen = [s for s in (p.seen(frame, now_wall) for p in pilots) if s is not None]
    by_pilot = {p.name: p for p in pilots}
    # waiting for the release: held on the ground; released and arming: taking off now
    current = {s.name: (by_pilot[s.name].want_hold if s.state is not State.WAITING
                        else by_pilot[s.name].phase == "waiting") for s in seen}
    decisions = decide(now_s, seen, schedule.rules, current)
    for s in seen:
        d = decisions[s.name]
        p = by_pilot[s.name]
        run.reasons[s.name] = d.reason
        if s.state is State.WAITING:
            if not d.hold and p.phase == "waiting" and not run.stopping.is_set():
                p.released.set()
                late = now_s - (s.slot_s + RELEASE_LEAD_WALL_S * run.rate)
                line = f"{now_s:.0f} s: {p.name} released for {p.jobs[p.job][0].sortie} ({late:+.0f} s against its slot)"
                events.append(line)
                run.echo(line)
            elif d.hold and now_s >= s.slot_s and held_before.get(s.name) is not True and d.reason:
                line = f"{now_s:.0f} s: {p.name} kept on the ground: {d.reason}"
                events.append(line)
                run.echo(line)
            held_before[s.name] = d.hold and now_s >= s.slot_s
            continue
        if d.hold != p.want_hold and s.state is not State.LOST and not run.stopping.is_set():
            p.want_hold = d.hold
            line = f"{now_s:.0f} s: {'HOLD' if d.hold else 'resume'} {p.name}: {d.reason}"
            events.append(line)
            run.echo(line)
    pts = [s.position for s in seen if s.position is not None and s.state is not State.WAITING]
    if len(pts) < 2:
        return float("inf")
    arr = np.array(pts)
    d = np.linalg.norm(arr[:, None, :] - arr[None, :, :], axis=-1)
    return float(d[np.triu_indices(len(arr), 1)].min())


def _flown_outcome(folder: Path) -> str:
    """The outcome flight.json records (``failed`` when there is none: it never flew)."""
    path = folder / "flight.json"
    if not path.is_file():
        return "failed"
    try:
        data = read_input_json(path, lambda reason: FlightError(reason))
    except FlightError:
        return "failed"
    return str(data.get("outcome", "failed")) if isinstance(data, dict) else "failed"


def write_fleet_json(path: Path, schedule: Schedule, flown: FleetFlight, measured: list[dict],
                     extra: dict | None = None) -> None:
    """fleet.json: the schedule, what was flown, the smallest separation measured."""
    doc = {"schedule": schedule.to_dict(), "flown": list(flown.outcomes), "events": list(flown.events),
           "speedup": flown.speedup,
           "clock": {"wall": [round(w, 3) for w in flown.clock.wall], "fleet_s": [round(f, 2) for f in flown.clock.fleet]},
           "signal": signal.Signals(flown.signal).name if flown.signal is not None else None,
           "separation_measured": measured, **(extra or {})}
    write_text_atomic(path, json.dumps(doc, indent=2, allow_nan=False) + "\n", make_parents=True)


__all__ = ["ConnectedVehicle", "FleetFlight", "SimVehicle", "VehicleSource", "fly_fleet", "write_fleet_json"]

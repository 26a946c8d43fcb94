"""``gcs-planner fleet`` as one library call: schedule the sorties, prove them apart, fly them together.

Writes into ``OUT``: ``schedule.json`` (who flies what when, the proof of every pair,
the notes of what was delayed or reassigned), and after a flight ``fleet.json`` (the
schedule, each sortie's outcome, take-off and landing on the fleet clock, the holds, the
smallest separation measured from the tlogs), ``fleet.html`` (every track on one time
axis) and one folder per vehicle with one ``fly`` folder per sortie.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from gcs_planner.analysis.fleet_separation import FlownFlight, FlownPair, fleet_separation
from gcs_planner.app.fleet_fly import FleetFlight, VehicleSource, fly_fleet, write_fleet_json
from gcs_planner.app.fleet_schedule import (
    FleetSortie,
    FleetVehicle,
    Schedule,
    fleet_clock_note,
    load_sorties,
    make_schedule,
)
from gcs_planner.config.fleet import FleetRules
from gcs_planner.errors import FlightError, LinkError, PlanFailure, PlanningError
from gcs_planner.fileio import json_text, write_text_atomic
from gcs_planner.link.flight import FlightInterrupted, FlightOptions
from gcs_planner.link.position_log import read_positions
from gcs_planner.outdir import written_in_place
from gcs_planner.report.fleet_page import fleet_html

Echo = Callable[[str], None]


@dataclass(frozen=True)
class FleetRequest:
    """What to schedule and fly."""

    sorties: tuple[Path, ...]  #: sortie folders, or folders of them
    out_dir: Path
    vehicles: tuple[FleetVehicle, ...]  #: as the schedule times them
    sources: dict = field(default_factory=dict)  #: vehicle name -> VehicleSource (empty: plan only)
    rules: FleetRules = FleetRules()
    speedup: float = 1.0  #: vehicle seconds per wall second (the sims', the SITLs')
    flight: FlightOptions = FlightOptions()
    report: bool = True  #: each sortie's report.html


@dataclass(frozen=True)
class FleetOutcome:
    """The schedule and, after a flight, what was flown and measured."""

    schedule: Schedule
    flown: FleetFlight | None = None
    measured: tuple[FlownPair, ...] = ()

    @property
    def min_separation_m(self) -> float:
        """The smallest distance between two vehicles, from the tlogs (inf: never together)."""
        return min((p.min_distance_m for p in self.measured), default=math.inf)


def plan_fleet(request: FleetRequest, echo: Echo = print) -> tuple[Schedule, dict[str, FleetSortie]]:
    """Read the sorties and schedule them."""
    sorties = load_sorties(list(request.sorties))
    schedule = make_schedule(sorties, list(request.vehicles), request.rules)
    echo(f"fleet: {len(sorties)} sorties on {len(request.vehicles)} vehicles; {fleet_clock_note(schedule)}")
    for a in schedule.assignments:
        echo(f"  {a.vehicle}: {a.sortie} {a.start_s:7.0f} s -> {a.end_s:7.0f} s{'  ' + a.note if a.note else ''}")
    worst = min(schedule.proofs, key=lambda p: p.worst_clearance_m, default=None)
    if worst is None:
        echo("separation: no two vehicles are ever out together")
    else:
        echo(f"separation proven for {len(schedule.proofs)} pairs out together: closest planned "
             f"{worst.min_distance_m:.0f} m ({worst.a} / {worst.b}), worst clearance "
             f"{worst.worst_clearance_m:.0f} m beyond {request.rules.separation_m:g} m and the margins"
             if schedule.proven else f"separation NOT proven: {'; '.join(schedule.notes)}")
    return schedule, {s.name: s for s in sorties}


def run_fleet(request: FleetRequest, echo: Echo = print) -> FleetOutcome:
    """Schedule (and, with ``sources``, fly) the fleet into ``out_dir``.

    Raises FlightInterrupted (exit 130 / 143) after a Ctrl-C / SIGTERM, FlightError when
    a sortie did not complete; everything is written first.
    """
    schedule, sorties = plan_fleet(request, echo)
    with written_in_place(request.out_dir, "fleet") as out:
        write_text_atomic(out / "schedule.json", json_text(schedule.to_dict(), indent=2) + "\n")
        if not request.sources:
            write_text_atomic(out / "fleet.html", fleet_html(schedule.to_dict(), None, [], [], _planned(schedule)))
            echo(f"plan only: {out / 'schedule.json'}")
            return FleetOutcome(schedule)
        if not schedule.proven:  # nothing flies on a plan that is not proven apart (nothing written)
            raise PlanningError(f"separation NOT proven: {'; '.join(schedule.notes)}; nothing flown "
                                "(--plan-only writes schedule.json with every pair's proof)",
                                PlanFailure.SEPARATION)
        flown = fly_fleet(schedule, sorties, request.sources, out, request.speedup, request.flight,
                          request.report, echo)
        flights = _flown_flights(out, flown, sorties, echo)
        measured = fleet_separation(flights, schedule.origin)
        result = FleetOutcome(schedule, flown, tuple(measured))
        extra = {"min_separation_m": None if not math.isfinite(result.min_separation_m)
                 else round(result.min_separation_m, 2),
                 "live_min_separation_m": None if not math.isfinite(flown.live_min_m) else round(flown.live_min_m, 2),
                 "flown_makespan_s": _flown_makespan(flown)}
        rows = [p.to_dict(flown.clock) for p in measured]
        write_fleet_json(out / "fleet.json", schedule, flown, rows, extra)
        write_text_atomic(out / "fleet.html", fleet_html(schedule.to_dict(), list(flown.outcomes), rows, flights,
                                                         _planned(schedule), clock=flown.clock))
    _say_result(result, echo, out)
    if flown.signal is not None:
        raise FlightInterrupted(f"fleet interrupted: the flying vehicles were asked to "
                                f"{request.flight.on_interrupt.upper()} and recorded; logs in {out}", flown.signal)
    bad = [o for o in flown.outcomes if o["outcome"] != "completed"]
    if bad:
        which = ", ".join(f"{o['sortie']} on {o['vehicle']}: {o['outcome']}" for o in bad)
        raise FlightError(f"{len(bad)} of {len(flown.outcomes)} sorties did not complete ({which}); logs in {out}")
    return result


def _planned(schedule: Schedule) -> list:
    """(vehicle, slot start, trajectory) of every assignment, for the page."""
    return [(a.vehicle, a.start_s, schedule.tracks[(a.sortie, a.vehicle)]) for a in schedule.assignments]


def _flown_makespan(flown: FleetFlight) -> float | None:
    starts = [o["started_s"] for o in flown.outcomes if o["started_s"] is not None]
    ends = [o["landed_s"] for o in flown.outcomes if o["landed_s"] is not None]
    return round(max(ends) - min(starts), 1) if starts and ends else None


def _flown_flights(out: Path, flown: FleetFlight, sorties: dict[str, FleetSortie], echo: Echo) -> list[FlownFlight]:
    flights = []
    for o in flown.outcomes:
        tlog = out / o["folder"] / "flight.tlog"
        if not tlog.is_file():
            continue
        try:
            log = read_positions(tlog)
        except (LinkError, OSError, ValueError) as exc:
            echo(f"no positions from {tlog}: {exc}")
            continue
        flights.append(FlownFlight(f"{o['sortie']} on {o['vehicle']}", o["vehicle"], sorties[o["sortie"]].mission.home,
                                   log.wall, log.lat, log.lon, log.rel_alt, log.armed))
    return flights


def _say_result(result: FleetOutcome, echo: Echo, out: Path) -> None:
    flown = result.flown
    assert flown is not None
    done = sum(o["outcome"] == "completed" for o in flown.outcomes)
    span = _flown_makespan(flown)
    closest = result.measured[0] if result.measured else None
    sep = (f"smallest separation {closest.min_distance_m:.1f} m ({closest.a} / {closest.b}, from the tlogs)"
           if closest is not None and math.isfinite(closest.min_distance_m) else "no two vehicles out together")
    holds = sum(len(o["holds"]) for o in flown.outcomes)
    echo(f"fleet: {done} of {len(flown.outcomes)} sorties completed; first take-off to last landing "
         f"{span if span is not None else float('nan'):.0f} s (planned {result.schedule.makespan_s:.0f} s); "
         f"{sep}; {holds} hold(s); {out / 'fleet.json'}")


__all__ = ["FleetOutcome", "FleetRequest", "VehicleSource", "plan_fleet", "run_fleet"]

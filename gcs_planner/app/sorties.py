"""Split a line's inspection into sorties that each fit one battery with its reserve.

A sortie is a run of consecutive towers (a tower's photo set is never split), flown
from a take-off point: of the site's ``launch_points`` near its first tower and a free
spot beside that tower, the one that makes its transit shortest. Each candidate sortie
is planned like any site (its transit from and back to the take-off point is planned and
re-checked like every other leg; the towers just outside it stay in its scene as
obstacles), and its cost is the planned mission's time and energy
(:func:`gcs_planner.mission.sortie_energy.mission_cost`: the flight-time model's seconds,
the ones ``plan`` prints, split by phase times the battery's powers). A sortie that does
not fit is shrunk by the ratio it overshoots and planned again; one that fits with room
is grown once. So every sortie written has been planned and costed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

from gcs_planner.app.line_slice import slice_towers
from gcs_planner.app.plan import plan_site
from gcs_planner.autopilot import Autopilot
from gcs_planner.config import Site
from gcs_planner.errors import PlanFailure, PlanningError
from gcs_planner.geo import GeoPoint, LocalFrame
from gcs_planner.mission.items import MISSION_CAPACITY
from gcs_planner.mission.sortie_energy import LegCost, mission_cost
from gcs_planner.routing.photo_check import combined_line
from gcs_planner.wording import towers_span

#: Items an ArduCopter without an SD card stores (``MISSION_CAPACITY``: the real 4.7 SITL's)
DEFAULT_MAX_ITEMS = MISSION_CAPACITY[Autopilot.ARDUPILOT]
#: A first guess of one tower's share of a sortie (s), only to size the first try.
GUESS_TOWER_S = 300.0
#: Tries per sortie before taking the best that fitted.
MAX_TRIES = 4
#: Launch points tried per sortie (the nearest its first tower), beside the spot beside it.
LAUNCH_CANDIDATES = 2
#: m of transit a listed launch point may cost beyond the spot beside the first tower
#: and still be tried first (the crew chose it: a road, a clearing); the spot beside is
#: tried first when it saves more. line-100.csv's launch points stand every sixth tower,
#: up to 1.4 km from a sortie's towers: 1 km out and back is 29 Wh of the 166 Wh a
#: default battery gives at 5 m/s and 520 W
LAUNCH_PREFERENCE_M = 100.0


@dataclass(frozen=True)
class Sortie:
    """One planned sortie: which towers, from where, and what it costs."""

    index: int  #: 1-based
    first: int  #: 1-based index of the first inspected tower in the site's order
    last: int  #: inclusive
    tower_ids: tuple[str, ...]
    home: GeoPoint  #: take-off and landing point
    launch: str  #: "launch_points[i]" or "beside <tower>"
    cost: LegCost
    usable_wh: float
    items: int
    output: object  #: the pipeline's PlanOutput

    @property
    def margin(self) -> float:
        """Fraction of the usable energy left at landing (on top of the reserve)."""
        return 1.0 - self.cost.energy_wh / self.usable_wh


def sortie_site(site: Site, first: int, last: int) -> tuple[Site, str]:
    """The site of towers ``first..last`` (1-based, inclusive) and where it takes off."""

    return sortie_sites(site, first, last)[0]


def sortie_sites(site: Site, first: int, last: int) -> list[tuple[Site, str]]:
    """The sortie's site from each take-off point worth trying, best first.

    The candidates are the site's ``launch_points`` nearest the first tower (at most
    ``LAUNCH_CANDIDATES``, within :func:`launch_reach_m`) and the spot beside the first
    tower (the site's home for the first tower), tried by the sortie's transit: the
    metres out to its first tower plus back from its last (:func:`transit_m`), a listed
    launch point first unless the spot beside saves more than :data:`LAUNCH_PREFERENCE_M`.
    A launch point on a hill above the line can leave the first waypoint below the
    take-off point, which the planner refuses (a take-off only climbs), so the next one
    is tried.
    """

    sub = slice_towers(site, first, last)
    beside = (sub, "home" if first == 1 else f"beside {site.towers[first - 1].id}")
    tower = site.towers[first - 1]
    listed = [(transit_m(site, site.launch_points[k], first, last) - LAUNCH_PREFERENCE_M,
               (replace(sub, home=site.launch_points[k]), f"launch_points[{k}] ({d:.0f} m from {tower.id})"))
              for k, d in _nearest_launches(site, first)[0]]
    ranked = sorted(listed + [(transit_m(site, sub.home, first, last), beside)], key=lambda c: c[0])
    return [c for _, c in ranked]


def transit_m(site: Site, home: GeoPoint, first: int, last: int) -> float:
    """Horizontal metres from ``home`` to tower ``first`` plus from tower ``last`` back
    (1-based): the part of a sortie's transit its take-off point decides."""
    frame = LocalFrame(home)
    return sum(_ground_m(frame, t.lat, t.lon, t.ground_alt)
               for t in (site.towers[first - 1], site.towers[last - 1]))


def _ground_m(frame: LocalFrame, lat: float, lon: float, alt: float) -> float:
    """Horizontal metres from ``frame``'s origin to a place."""
    return math.hypot(*frame.to_enu(lat, lon, alt)[:2])


def launch_reach_m(site: Site) -> float:
    """How far (m) a take-off point may be from a sortie's first tower: the usable energy
    flown out and back at cruise power and the fastest allowed speed, nothing inspected.
    A point beyond it cannot fit one battery whatever the sortie."""
    uav = site.uav
    seconds = uav.battery.usable_wh * 3600.0 / uav.battery.cruise_power_w
    return seconds * max(uav.cruise_speed, uav.max_speed) / 2.0


def _nearest_launches(site: Site, first: int) -> tuple[list[tuple[int, float]], list[tuple[int, float]]]:
    """The nearest ``LAUNCH_CANDIDATES`` launch points to tower ``first`` as (index, metres):
    those within :func:`launch_reach_m`, and those beyond it (not planned: a launch point
    tens of km away cost a plan each and failed with a take-off error about site.home)."""
    if not site.launch_points:
        return [], []
    tower = site.towers[first - 1]
    frame = LocalFrame(GeoPoint(tower.lat, tower.lon, tower.ground_alt))
    dist = [_ground_m(frame, p.lat, p.lon, p.alt) for p in site.launch_points]
    nearest = sorted(range(len(dist)), key=dist.__getitem__)[:LAUNCH_CANDIDATES]
    reach = launch_reach_m(site)
    return ([(k, dist[k]) for k in nearest if dist[k] <= reach],
            [(k, dist[k]) for k in nearest if dist[k] > reach])


def plan_sorties(site: Site, *, autopilot: str = "ardupilot", planner: str | None = None,
                 seed: int | None = None, max_items: int = DEFAULT_MAX_ITEMS,
                 echo: Callable[[str], None] = lambda _m: None) -> tuple[Sortie, ...]:
    """Plan the site's inspected towers as battery-sized sorties, in line order.

    Raises
    ------
    PlanningError
        A single tower does not fit one battery (or the item capacity), or a sortie
        cannot be planned.
    """

    order = _inspected(site)
    budget = site.uav.battery.usable_wh
    sorties: list[Sortie] = []
    pos, size = 0, max(1, int(budget / _guess_wh(site)))
    while pos < len(order):
        best = _one_sortie(site, order, pos, size, len(sorties) + 1, autopilot, planner, seed,
                           max_items, echo, plan_site)
        sorties.append(best)
        pos += len(best.tower_ids)
        size = len(best.tower_ids)  # the next sortie starts from what fitted
    return tuple(sorties)


def _one_sortie(site: Site, order: list[int], pos: int, size: int, index: int, autopilot: str,
                planner: str | None, seed: int | None, max_items: int,
                echo: Callable[[str], None], plan_site: Callable) -> Sortie:
    """The longest run of towers from ``order[pos]`` found to fit, in at most MAX_TRIES plans.

    Sizes are scaled by how far the last try was under or over the budget, bounded by
    the largest size known to fit and the smallest known not to.
    """
    budget = site.uav.battery.usable_wh
    remaining = len(order) - pos
    for k, d in _nearest_launches(site, order[pos])[1]:
        echo(f"sortie {index}: launch_points[{k}] is {d:.0f} m from {site.towers[order[pos] - 1].id},"
             f" beyond the {launch_reach_m(site):.0f} m one battery reaches out and back"
             f" ({budget:.0f} Wh usable at {site.uav.battery.cruise_power_w:.0f} W, "
             f"{max(site.uav.cruise_speed, site.uav.max_speed):g} m/s): not tried")
    best: Sortie | None = None
    fail: int | None = None  # smallest size found too big
    for _ in range(MAX_TRIES):
        size = max(1, min(size, remaining, (fail or remaining + 1) - 1))
        if best is not None and size <= len(best.tower_ids):
            break
        first, last = order[pos], order[pos + size - 1]
        candidates = sortie_sites(site, first, last)
        kw = {"autopilot": autopilot, "planner": planner, "seed": seed}
        tried = _costed(site, _plan_from_best_launch(candidates, first, last, index, echo, **kw))
        fits = _fits(tried, site, first, last, index, budget, max_items, echo)
        if not fits and size == 1:
            # one tower from a far launch point: a nearer take-off (the next ones, then
            # beside the tower) may fit where the long transit did not
            while not fits and tried.k + 1 < len(candidates):
                tried = _costed(site, _plan_from_best_launch(candidates, first, last, index, echo,
                                                             skip=tried.k + 1, **kw))
                fits = _fits(tried, site, first, last, index, budget, max_items, echo)
        out, launch, cost, items = tried.out, tried.launch, tried.cost, tried.items
        ratio = min(budget / max(cost.energy_wh, 1e-9), max_items / max(items, 1))
        if fits:
            best = Sortie(index, first, last, tuple(site.towers[i - 1].id for i in order[pos:pos + size]),
                          out.site.home, launch, cost, budget, items, out)
            grown = int(size * ratio)  # as many towers as the overshoot ratio predicts
            if size == remaining or fail == size + 1 or grown <= size:
                break
            size = grown
        else:
            if size == 1:
                raise PlanningError(
                    f"tower {site.towers[first - 1].id} alone needs {cost.energy_wh:.0f} Wh and"
                    f" {items} items from its nearest take-off point; one battery gives"
                    f" {budget:.0f} Wh usable and the vehicle holds {max_items} items: split its"
                    " photo set (inspection.targets)", PlanFailure.BATTERY)
            fail = size
            size = min(size - 1, int(size * ratio))
    if best is None:
        raise PlanningError(f"no sortie from tower {site.towers[order[pos] - 1].id} fitted one"
                            f" battery in {MAX_TRIES} tries", PlanFailure.BATTERY)
    return best


@dataclass(frozen=True)
class _Tried:
    """One planned candidate sortie: the plan, its take-off point and which candidate it was."""

    out: object
    launch: str
    k: int  #: index in :func:`sortie_sites`
    cost: LegCost
    items: int


def _costed(site: Site, planned: tuple[object, str, int]) -> _Tried:
    out, launch, k = planned
    return _Tried(out, launch, k, mission_cost(out.mission, site.uav, wind=site.wind), len(out.mission.items))


def _fits(tried: _Tried, site: Site, first: int, last: int, index: int, budget: float,
          max_items: int, echo: Callable[[str], None]) -> bool:
    """Whether a planned sortie fits the battery and the item capacity (and say so)."""
    cost, items = tried.cost, tried.items
    fits = cost.energy_wh <= budget and items <= max_items
    echo(f"sortie {index}: {towers_span(site.towers[first - 1].id, site.towers[last - 1].id)}"
         f" from {tried.launch}: {cost.energy_wh:.0f} of {budget:.0f} Wh, {items} items:"
         f" {'fits' if fits else 'too much'}")
    return fits


def _plan_from_best_launch(candidates: list[tuple[Site, str]], first: int, last: int, index: int,
                           echo: Callable[[str], None], skip: int = 0, **kw) -> tuple[object, str, int]:
    """Plan towers ``first..last`` from the first take-off point that plans (``candidates``:
    :func:`sortie_sites`, from its ``skip``-th)."""
    for k in range(skip, len(candidates)):
        sub, launch = candidates[k]
        try:
            return plan_site(sub, **kw), launch, k
        except PlanningError as exc:
            if k + 1 == len(candidates):
                raise
            echo(f"sortie {index}: from {launch}: {exc}; trying {candidates[k + 1][1]}")
    raise PlanningError(f"no take-off point left to try for towers {first}-{last}", PlanFailure.BATTERY)


def _inspected(site: Site) -> list[int]:
    """1-based indexes of the towers to photograph, in file (line) order."""
    chosen = set(site.inspection.towers)
    return [i + 1 for i, t in enumerate(site.towers) if not chosen or t.id in chosen]


def _guess_wh(site: Site) -> float:
    return GUESS_TOWER_S * site.uav.battery.hover_power_w / 3600.0


def sortie_summary(s: Sortie) -> dict:
    """One sortie as JSON: towers, take-off point, time, energy and margin."""
    return {
        "sortie": s.index, "folder": f"sortie-{s.index:02d}", "towers": list(s.tower_ids),
        "takeoff": {"lat": s.home.lat, "lon": s.home.lon, "alt": s.home.alt, "from": s.launch},
        "time_s": round(s.cost.time_s, 1), "energy_wh": round(s.cost.energy_wh, 1),
        "usable_wh": round(s.usable_wh, 1), "margin": round(s.margin, 3), "items": s.items,
        "phases_s": {k: round(v, 1) for k, v in s.cost.phases_s},  # what the energy is made of
        # the plan's photos judged (summary.json's photo_quality): usable / planned, GSD
        "photos": combined_line([(getattr(s.output, "summary", None) or {}).get("photo_quality")]),
    }


__all__ = ["DEFAULT_MAX_ITEMS", "LAUNCH_PREFERENCE_M", "Sortie", "launch_reach_m", "plan_sorties", "sortie_site", "sortie_sites", "sortie_summary", "transit_m"]

"""What a crew must know before flying a plan, in words: more items than the vehicle
stores, more energy than the battery gives, photo points dropped.

The same lines go to ``plan``'s stderr, ``summary.json``'s ``warnings``, the report and the
batch index, so a 1828-item, 95-minute job is never shown as plain "ok".
"""

from __future__ import annotations

from gcs_planner.autopilot import Autopilot
from gcs_planner.config import Site
from gcs_planner.mission.items import MISSION_CAPACITY
from gcs_planner.mission.model import Mission
from gcs_planner.mission.sortie_energy import mission_cost
from gcs_planner.routing.route import Route
from gcs_planner.wording import count

#: how each firmware's capacity is described (MISSION_CAPACITY: the real 4.7 SITL's, PX4's)
_WHO = {Autopilot.ARDUPILOT: "an ArduCopter without an SD card stores", Autopilot.PX4: "PX4 stores"}


def crew_warnings(site: Site, mission: Mission, route: Route) -> tuple[str, ...]:
    """The capacity, battery and dropped-photo warnings of one planned mission."""
    out: list[str] = []
    autopilot = mission.flavour.value
    items, cap = len(mission.items), MISSION_CAPACITY[autopilot]  # ArduPilot's home item counts
    if items > cap:
        out.append(f"capacity: {items} mission items, more than the {cap} {_WHO[autopilot]}; "
                   "fly it in battery-sized sorties (plan --sorties)")
    battery = site.uav.battery
    usable = battery.energy_wh * (1.0 - battery.reserve)
    cost = mission_cost(mission, site.uav)
    if cost.energy_wh > usable:
        out.append(f"battery: {cost.energy_wh:.0f} Wh for {cost.time_s / 60:.0f} min, more than the "
                   f"{usable:.0f} Wh the battery gives with its {battery.reserve:.0%} reserve "
                   f"(uav.battery); fly it in sorties (plan --sorties)")
    if route.dropped:
        out.append(f"photos: {count(len(route.dropped), 'photo point')} dropped "
                   f"({route.dropped[0]}{'; ...' if len(route.dropped) > 1 else ''})")
    return tuple(out)


__all__ = ["crew_warnings"]

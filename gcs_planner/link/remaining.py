"""``fly``'s progress line: item k of N, distance to the next stop, and the time left.

The time left comes from the WPNav flight-time model
(:mod:`gcs_planner.mission.flight_time`) fed with the connected vehicle's own parameters
(:func:`read_nav_params`), and is corrected by the flight so far: when the vehicle
reaches an item later (or earlier) than the model said, the rest of the flight is
scaled by the same ratio. With an :class:`~gcs_planner.link.energy_watch.EnergyWatch`,
the line also shows the energy used against the plan's, the draw against the plan's
powers, the charge it would land with at that draw, and how long the battery lasts
above the reserve at the present draw.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gcs_planner.analysis.tracking import planned_route
from gcs_planner.autopilot import Autopilot, family_of
from gcs_planner.errors import LinkError
from gcs_planner.geo import LocalFrame
from gcs_planner.link.params import read_params
from gcs_planner.mission.flight_time import (
    VEHICLE_PARAMS,
    FlightEstimate,
    WpNavParams,
    estimate,
)
from gcs_planner.mission.model import Mission
from gcs_planner.mission.numbering import item_title

#: below this much estimated flight the ratio is too noisy to correct by
_MIN_ELAPSED_FOR_RATIO_S = 20.0


def read_nav_params(link: Any, timeout: float = 1.5) -> WpNavParams:
    """The vehicle's WPNav / RTL / LAND parameters (PARAM_REQUEST_READ); defaults for missing ones.

    ArduPilot names only: another autopilot (or a silent one) gets the firmware defaults.
    """
    if family_of(link) is not Autopilot.ARDUPILOT:
        return WpNavParams()
    try:
        values = read_params(link, VEHICLE_PARAMS, timeout / 2.0, retries=1)
    except (LinkError, OSError, AttributeError):
        return WpNavParams()
    return WpNavParams.from_vehicle({k: v for k, v in values.items() if v is not None})


class Progress:
    """Item k of N, distance to the next NAV item, elapsed and estimated remaining time."""

    def __init__(self, mission: Mission, params: WpNavParams | None = None, energy: Any = None) -> None:
        self.mission = mission
        self.energy = energy  #: an EnergyWatch, or None
        self.seqs, self.points = planned_route(mission)
        self.frame = LocalFrame(mission.home)
        self.total = len(mission.items)
        self.estimate: FlightEstimate = estimate(mission, params)
        self._ratio = 1.0
        self._seq: int | None = None
        self._entered = 0.0  # elapsed vehicle s when the current item became current

    def remaining_s(self, seq: int, elapsed: float) -> float:
        """Vehicle seconds left, ``elapsed`` s into the flight with item ``seq`` current."""
        est = self.estimate
        nav = next((s for s in self.seqs if s >= seq), None)
        if nav is None:
            return 0.0
        if nav != self._seq:
            self._seq, self._entered = nav, elapsed
            planned = est.total_s - est.remaining_from(nav)
            if planned >= _MIN_ELAPSED_FOR_RATIO_S:
                self._ratio = min(2.0, max(0.5, elapsed / planned))
        item = est.item(nav)
        in_item = (elapsed - self._entered) / self._ratio
        left_model = est.remaining_from(nav) - min(item.seconds if item else 0.0, in_item)
        return max(0.0, self._ratio * left_model)

    def line(self, seq: int, pos: Any, elapsed: float) -> str:
        """The progress line for GLOBAL_POSITION_INT ``pos``."""
        k = next((i for i, s in enumerate(self.seqs) if s >= seq), len(self.seqs) - 1)
        here = self.frame.to_enu(pos.lat / 1e7, pos.lon / 1e7, self.frame.origin.alt + pos.relative_alt / 1e3)
        dist = float(np.linalg.norm(self.points[k] - here)) if len(self.points) else 0.0
        left = self.remaining_s(seq, elapsed)
        line = (f"{item_title(self.mission, seq)}, {dist:.0f} m to next, "
                f"elapsed {elapsed:.0f} s, ~{left:.0f} s left (vehicle time)")
        if self.energy is None:
            return line
        line += f"; {self.energy.status()}"
        above = self.energy.seconds_above_reserve()
        if above is not None:
            line += f", battery above the reserve for ~{above:.0f} s at this draw" + (
                " (less than the flight left)" if above < left else "")
        return line

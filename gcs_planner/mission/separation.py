"""Proof that two planned flights stay apart: their trajectories in time, with the model's error as a margin.

Two vehicles are apart at a moment when they are at least ``separation_m`` apart
horizontally, or at least ``vertical_m`` apart in height (the altitude band: where two
paths must cross, one may pass over the other). A flight's planned position comes from
the flight-time model (:mod:`gcs_planner.mission.trajectory`), whose clock is off by up
to ``time_error`` of the flight's elapsed time (measured against the real ArduCopter and
the built-in vehicle: docs/fidelity.md) plus ``start_error_s`` at the take-off. So at
plan time tau the vehicle is somewhere on its planned path between tau - delta and
tau + delta, delta = start_error_s + time_error * tau: the margin, in metres along the
track, is the farthest that part of the path gets from the planned point (horizontally
and vertically, each on its own). Every pair of flights is sampled in time over their
common span and must keep::

    horizontal distance >= separation_m + margin_a + margin_b
    or  vertical distance >= vertical_m + vertical margin_a + vertical margin_b

at every sample. Before its take-off and after its landing a vehicle stands at its
launch point for ``ground_s`` (arming, spool-up; the landing, disarm, carrying it away):
take-off and landing at a shared launch point count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gcs_planner.config.fleet import FleetRules
from gcs_planner.mission.trajectory import Trajectory

_FLEET = FleetRules()  # fleet.yaml's defaults: the proof's, so the two cannot drift apart


@dataclass(frozen=True)
class SeparationRules:
    """How far apart, and how wrong the plan's clock may be.

    Attributes
    ----------
    separation_m : float
        Horizontal distance two vehicles keep (m).
    vertical_m : float
        Height difference that separates two vehicles whatever their horizontal distance
        (m): the altitude band where paths must cross.
    time_error : float
        The flight-time model's error, a fraction of the elapsed flight time (0.03: the
        built-in vehicle flew 0.977-0.987x, the real ArduCopter 0.988-1.010x of it).
    start_error_s : float
        Seconds a take-off may come before or after its slot (arming, the link).
    ground_s : float
        Seconds a vehicle stands at its launch point before its take-off and after its
        landing.
    dt : float
        Seconds between the samples the pairs are compared at (the proof adds the
        distance both may close in half of it at their top speeds).
    """

    separation_m: float = _FLEET.separation_m
    vertical_m: float = _FLEET.vertical_m
    time_error: float = _FLEET.time_error
    start_error_s: float = _FLEET.start_error_s
    ground_s: float = _FLEET.ground_s
    dt: float = 0.5


@dataclass(frozen=True)
class Slot:
    """A flight placed in time: its trajectory (in the fleet's frame) and its start.

    Attributes
    ----------
    name : str
        How the plan names it ("N3 on B").
    track : Trajectory
        Its planned positions, all slots in one frame.
    start_s : float
        MISSION_START on the fleet's clock (s).
    """

    name: str
    track: Trajectory
    start_s: float

    @property
    def end_s(self) -> float:
        """The planned disarm on the fleet's clock."""
        return self.start_s + self.track.duration


@dataclass(frozen=True)
class PairProof:
    """How close two flights come, on the plan and with its margins.

    Attributes
    ----------
    a, b : str
        The two slots' names.
    overlap_s : float
        Seconds both are present (in the air or standing at their launch points).
    min_distance_m : float
        The smallest planned 3-D distance while both are present (inf: never together).
    worst_clearance_m : float
        The smallest of (horizontal distance - margins - separation_m) or, where the
        altitude band holds, (height difference - margins - vertical_m), over time
        (margins: both vehicles' metres along track and the sampling allowance): >= 0
        means apart throughout (inf: never together).
    worst_at_s : float
        When (fleet clock) the worst clearance is reached (NaN: never together).
    margin_m : float
        The horizontal margin (both vehicles' metres along track) at that moment.
    """

    a: str
    b: str
    overlap_s: float
    min_distance_m: float
    worst_clearance_m: float
    worst_at_s: float
    margin_m: float

    @property
    def ok(self) -> bool:
        """True when the pair stays apart by the rules throughout."""
        return self.worst_clearance_m >= 0.0

    def to_dict(self) -> dict:
        """JSON-ready (None for the infinities of a pair never together)."""
        def num(x: float) -> float | None:
            return round(x, 1) if math.isfinite(x) else None
        return {"a": self.a, "b": self.b, "ok": self.ok, "overlap_s": round(self.overlap_s, 1),
                "min_distance_m": num(self.min_distance_m), "worst_clearance_m": num(self.worst_clearance_m),
                "worst_at_s": num(self.worst_at_s), "margin_m": num(self.margin_m)}


@dataclass(frozen=True)
class _Padded:
    """A slot's samples on its own grid, ground time included, with its margins."""

    t: np.ndarray  #: fleet clock
    enu: np.ndarray
    r_h: np.ndarray  #: horizontal margin (m along track)
    r_v: np.ndarray  #: vertical margin (m)
    lo: np.ndarray  #: (3,) bounding box of the positions, margins out
    hi: np.ndarray
    v_h: float = 0.0  #: its largest horizontal speed (m/s)
    v_v: float = 0.0  #: its largest vertical speed


#: s between the plan times a margin window is looked at (positions interpolate between)
WINDOW_STEP_S = 0.5


def margins(track: Trajectory, rules: SeparationRules, dt: float | None = None) -> tuple[np.ndarray, ...]:
    """(t, enu, horizontal margin, vertical margin) of ``track`` sampled every ``dt`` s from
    ``-ground_s`` to its end + ``ground_s`` (plan time, s from MISSION_START).

    The margin at plan time tau is the farthest the planned path gets from its point at
    tau within [tau - delta, tau + delta] (delta = start_error_s + time_error * tau),
    looked at every :data:`WINDOW_STEP_S` and at both ends of the window exactly.
    """
    step = dt or rules.dt
    t = np.arange(-rules.ground_s, track.duration + rules.ground_s + step / 2, step)
    enu = track.at(t)
    delta = rules.start_error_s + rules.time_error * np.clip(t, 0.0, track.duration)
    n_sub = max(1, int(math.ceil(float(delta.max(initial=0.0)) / WINDOW_STEP_S)))
    frac = np.linspace(-1.0, 1.0, 2 * n_sub + 1)
    taus = t[:, None] + delta[:, None] * frac[None, :]  # (n, 2 n_sub + 1)
    r_h = np.zeros(len(t))
    r_v = np.zeros(len(t))
    rows = max(1, 200_000 // taus.shape[1])  # in blocks: bounded memory for long sorties
    for lo in range(0, len(t), rows):
        block = taus[lo:lo + rows]
        pos = [np.interp(block, track.t, track.enu[:, k]) for k in range(3)]
        dx, dy, dz = (pos[k] - enu[lo:lo + rows, k][:, None] for k in range(3))
        r_h[lo:lo + rows] = np.hypot(dx, dy).max(axis=1)
        r_v[lo:lo + rows] = np.abs(dz).max(axis=1)
    return t, enu, r_h, r_v


def _speeds(t: np.ndarray, enu: np.ndarray) -> tuple[float, float]:
    """Largest horizontal and vertical speed along a sampled path (m/s)."""
    if len(t) < 2:
        return 0.0, 0.0
    d = np.diff(enu, axis=0) / np.maximum(np.diff(t), 1e-9)[:, None]
    return float(np.hypot(d[:, 0], d[:, 1]).max()), float(np.abs(d[:, 2]).max())


def _padded(slot: Slot, rules: SeparationRules) -> _Padded:
    t, enu, r_h, r_v = margins(slot.track, rules)
    pad = np.column_stack([r_h, r_h, r_v])
    v_h, v_v = _speeds(slot.track.t, slot.track.enu)
    return _Padded(t + slot.start_s, enu, r_h, r_v, (enu - pad).min(axis=0), (enu + pad).max(axis=0), v_h, v_v)


class SeparationCheck:
    """Checks pairs of slots; each slot's samples and margins are computed once."""

    def __init__(self, rules: SeparationRules) -> None:
        self.rules = rules
        self._cache: dict[tuple[int, float], _Padded] = {}

    def _get(self, slot: Slot) -> _Padded:
        key = (id(slot.track), slot.start_s)
        if key not in self._cache:
            base_key = (id(slot.track), 0.0)
            if base_key not in self._cache:
                self._cache[base_key] = _padded(Slot(slot.name, slot.track, 0.0), self.rules)
            b = self._cache[base_key]
            self._cache[key] = _Padded(b.t + slot.start_s, b.enu, b.r_h, b.r_v, b.lo, b.hi, b.v_h, b.v_v)
        return self._cache[key]

    def pair(self, a: Slot, b: Slot, exact: bool = False) -> PairProof:
        """The proof (or the counter-example) for one pair; without ``exact`` a pair whose
        boxes (margins included) are apart is answered from the boxes (its distances are
        then lower bounds)."""
        pa, pb = self._get(a), self._get(b)
        r = self.rules
        t0, t1 = max(pa.t[0], pb.t[0]), min(pa.t[-1], pb.t[-1])
        never = PairProof(a.name, b.name, 0.0, math.inf, math.inf, math.nan, math.nan)
        if t1 < t0:
            return never
        # far apart all along (boxes, margins included): apart without sampling
        gap_h = np.maximum(0.0, np.maximum(pa.lo[:2] - pb.hi[:2], pb.lo[:2] - pa.hi[:2]))
        gap_v = max(0.0, float(pa.lo[2] - pb.hi[2]), float(pb.lo[2] - pa.hi[2]))
        if not exact and (math.hypot(*gap_h) >= r.separation_m or gap_v >= r.vertical_m):
            return PairProof(a.name, b.name, t1 - t0, math.hypot(*gap_h), math.hypot(*gap_h) - r.separation_m,
                             math.nan, math.nan)
        ts = np.arange(t0, t1 + r.dt / 2, r.dt)
        if len(ts) == 0:
            return never

        def at(p: _Padded) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            pos = np.column_stack([np.interp(ts, p.t, p.enu[:, k]) for k in range(3)])
            return pos, np.interp(ts, p.t, p.r_h), np.interp(ts, p.t, p.r_v)

        xa, ha, va = at(pa)
        xb, hb, vb = at(pb)
        d = xa - xb
        horiz = np.hypot(d[:, 0], d[:, 1])
        vert = np.abs(d[:, 2])
        # between two samples the two may close by half a step at both their top speeds
        gap_h = 0.5 * r.dt * (pa.v_h + pb.v_h)
        gap_v = 0.5 * r.dt * (pa.v_v + pb.v_v)
        clear = np.maximum(horiz - ha - hb - gap_h - r.separation_m, vert - va - vb - gap_v - r.vertical_m)
        k = int(np.argmin(clear))
        return PairProof(a.name, b.name, float(t1 - t0), float(np.min(np.hypot(horiz, vert))),
                         float(clear[k]), float(ts[k]), float(ha[k] + hb[k]))


__all__ = ["PairProof", "SeparationCheck", "SeparationRules", "Slot", "margins"]

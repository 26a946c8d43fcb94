"""How much of a flight the ground station saw: position coverage and its gaps.

A figure computed from samples that are not there is not a figure: a flight whose
position stream never started was reported "completed" with a cross-track RMS of
0.00 m (issue 29). Every summary therefore says what share of the flight (armed to
disarmed, vehicle seconds) had a position sample within :data:`MAX_GAP_S`, and where
the holes were.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

#: vehicle s a position sample stands for (a 10 Hz stream has 0.1 s between samples; a
#: lost sample or two is not a hole)
MAX_GAP_S = 1.0
#: below this share a summary lists the holes (the issue's target: >= 95 % or say so)
GOOD_COVERAGE = 0.95
#: below this share the flight was not seen: ``blind``, never ``completed``. A loaded
#: make test (2026-12-22, 724814d) had one sample slip out after arming before the
#: stream stopped: 1 s of a 134 s flight, and the flight was called completed
MIN_SEEN = 0.05


@dataclass(frozen=True)
class Gap:
    """A hole in the position record: from ``start_s`` (flight time) for ``length_s``."""

    start_s: float
    length_s: float


@dataclass(frozen=True)
class Coverage:
    """Position samples against the flight's span (vehicle seconds)."""

    span_s: float  #: armed to disarmed (NaN: the vehicle's clock never reached us)
    covered_s: float
    samples: int
    gaps: tuple[Gap, ...] = ()

    @property
    def fraction(self) -> float:
        """Covered share of the span, 0..1 (0 without samples or span)."""
        if self.samples == 0 or not math.isfinite(self.span_s) or self.span_s <= 0:
            return 0.0
        return min(1.0, self.covered_s / self.span_s)

    @property
    def blind(self) -> bool:
        """No position sample during the flight, or too few to stand for it (under
        :data:`MIN_SEEN` of a known span)."""
        if self.samples == 0:
            return True
        return math.isfinite(self.span_s) and self.span_s > 0 and self.fraction < MIN_SEEN

    def line(self) -> str:
        """``position coverage 97.1 % of 577 s (2 gaps, longest 12.0 s at 210 s)``."""
        if self.blind:
            span = f" in {self.span_s:.0f} s" if math.isfinite(self.span_s) else ""
            if self.samples:
                return (f"NO POSITION DATA: {self.samples} position sample"
                        f"{'s' if self.samples != 1 else ''} covered {100.0 * self.fraction:.1f} % "
                        f"of the flight{span} (under {100 * MIN_SEEN:.0f} %)")
            return f"NO POSITION DATA: not one position sample arrived during the flight{span}"
        text = f"position coverage {100.0 * self.fraction:.1f} % of {self.span_s:.0f} s"
        if self.gaps:
            worst = max(self.gaps, key=lambda g: g.length_s)
            n = len(self.gaps)
            text += (f" ({n} gap{'s' if n != 1 else ''}, longest {worst.length_s:.1f} s at "
                     f"{worst.start_s:.0f} s)")
        return text

    @classmethod
    def from_dict(cls, data: dict) -> "Coverage":
        """The inverse of :meth:`to_dict` (track.json's ``position_coverage``)."""
        span = data.get("span_s")
        return cls(math.nan if span is None else float(span), float(data.get("covered_s", 0.0)),
                   int(data.get("samples", 0)),
                   tuple(Gap(float(g["start_s"]), float(g["length_s"])) for g in data.get("gaps", ())))

    def to_dict(self) -> dict:
        out = asdict(self)
        out["span_s"] = round(self.span_s, 1) if math.isfinite(self.span_s) else None
        out["covered_s"] = round(self.covered_s, 1)
        out["fraction"] = round(self.fraction, 4)
        out["gaps"] = [{"start_s": round(g.start_s, 1), "length_s": round(g.length_s, 1)} for g in self.gaps]
        return out


def position_coverage(times_s: np.ndarray | list[float], start_s: float, end_s: float,
                      max_gap_s: float = MAX_GAP_S) -> Coverage:
    """Coverage of ``[start_s, end_s]`` by samples at ``times_s`` (vehicle seconds).

    Each sample covers the ``max_gap_s`` after it; a stretch longer than ``max_gap_s``
    without one (before the first, between two, after the last) is a :class:`Gap`.
    """
    if not (math.isfinite(start_s) and math.isfinite(end_s)) or end_s < start_s:
        t = np.asarray(times_s, float)
        return Coverage(math.nan, 0.0, int(len(t)))
    t = np.sort(np.asarray(times_s, float))
    t = t[(t >= start_s) & (t <= end_s)]
    span = end_s - start_s
    if len(t) == 0:
        return Coverage(span, 0.0, 0, (Gap(0.0, span),) if span > max_gap_s else ())
    edges = np.concatenate([[start_s], t, [end_s]])
    steps = np.diff(edges)
    # before the first sample nothing is covered; after each sample up to max_gap_s
    covered = float(np.minimum(steps[1:], max_gap_s).sum())
    gaps = []
    if steps[0] > max_gap_s:
        gaps.append(Gap(0.0, float(steps[0])))
    for k in np.flatnonzero(steps[1:] > max_gap_s):
        gaps.append(Gap(float(t[k] - start_s), float(steps[k + 1])))
    return Coverage(span, covered, int(len(t)), tuple(gaps))

"""The article's height layers: the evaluation function f = g + h + k and Height_State.

In the current layer, ``m`` nodes were added and ``failed = n - m`` were rejected:

- g(m) = 0.5 if m > alpha else 0
- h(n - m) = 0.5 if n - m > beta else 0
- k(n - m) = 1 if n - m > gamma else 0, gamma = r * beta

When f >= 1 the layer changes and the counters restart: at or above the upper bound the
step turns downward, at or below the lower bound upward, then ``height += dh``. So a
layer changes when enough nodes were added AND enough failed, or when very many failed.
"""

from __future__ import annotations

from dataclasses import dataclass


def g_term(added: int, alpha: float) -> float:
    """0.5 once more than ``alpha`` nodes were added in this layer."""
    return 0.5 if added > alpha else 0.0


def h_term(failed: int, beta: float) -> float:
    """0.5 once more than ``beta`` nodes failed in this layer."""
    return 0.5 if failed > beta else 0.0


def k_term(failed: int, gamma: float) -> float:
    """1 once more than ``gamma`` nodes failed in this layer (the search is stuck)."""
    return 1.0 if failed > gamma else 0.0


def evaluate(added: int, failed: int, alpha: float, beta: float, gamma: float) -> float:
    """The article's evaluation f(n, m) = g(m) + h(n - m) + k(n - m)."""
    return g_term(added, alpha) + h_term(failed, beta) + k_term(failed, gamma)


def next_layer(height: float, dh: float, z_min: float, z_max: float) -> tuple[float, float]:
    """Height_State's move: reverse ``dh`` at the bounds, then step; returns (height, dh).

    The new height is clamped to the bounds so a layer never leaves the planning space.
    """
    if height >= z_max:
        dh = -abs(dh)
    elif height <= z_min:
        dh = abs(dh)
    return min(max(height + dh, z_min), z_max), dh


@dataclass
class LayerState:
    """Mutable per-run layer bookkeeping (the article's newnodeT / newnodeF counters)."""

    height: float
    dh: float
    z_min: float
    z_max: float
    alpha: float
    beta: float
    gamma: float
    added: int = 0
    failed: int = 0
    changes: int = 0

    @classmethod
    def start(
        cls, settings: object, dh: float, height: float, z_min: float, z_max: float
    ) -> LayerState:
        """Start at ``height``; ``settings`` has the thresholds ``alpha``, ``beta``, ``r``."""
        alpha, beta, r = settings.alpha, settings.beta, settings.r  # type: ignore[attr-defined]
        return cls(height, abs(dh), z_min, z_max, alpha, beta, r * beta)

    def record(self, added: bool) -> bool:
        """Count one accepted or failed node; change layer if f >= 1. True if it changed."""
        if added:
            self.added += 1
        else:
            self.failed += 1
        if evaluate(self.added, self.failed, self.alpha, self.beta, self.gamma) < 1.0:
            return False
        self.height, self.dh = next_layer(self.height, self.dh, self.z_min, self.z_max)
        self.added = self.failed = 0
        self.changes += 1
        return True

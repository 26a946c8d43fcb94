"""Wind: a steady vector plus seeded gusts (first-order Gauss-Markov, Dryden-like).

Each gust component is an Ornstein-Uhlenbeck process, the first-order shaping filter
of the Dryden spectrum: ``du = -u / tau dt + sigma sqrt(2 / tau) dW``. Its standard
deviation is ``sigma`` and its correlation time ``tau`` (Dryden: length scale over
airspeed). Normal draws come from a numpy Generator in blocks, so the per-step cost is a
few float operations and a run is reproducible for a seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WindParams:
    """Steady wind and gust statistics (ENU)."""

    steady_east: float = 0.0  # m/s, wind velocity toward east
    steady_north: float = 0.0  # m/s, wind velocity toward north
    gust_sigma_xy: float = 0.0  # m/s, standard deviation of each horizontal gust component
    gust_sigma_z: float = 0.0  # m/s, standard deviation of the vertical gust
    gust_tau_s: float = 2.0  # s, correlation time of the gusts

    @classmethod
    def gusts(cls, speed: float, tau_s: float = 2.0) -> "WindParams":
        """Zero-mean gusts whose horizontal components have sigma ``speed / 2``.

        With ``speed`` = 5 the horizontal gust speed is Rayleigh distributed with
        sigma 2.5 m/s: RMS 3.5 m/s, exceeding 5 m/s 14 % of the time.
        """
        return cls(gust_sigma_xy=0.5 * speed, gust_sigma_z=0.1 * speed, gust_tau_s=tau_s)

    @property
    def calm(self) -> bool:
        """True when there is no wind at all."""
        return not (self.steady_east or self.steady_north or self.gust_sigma_xy
                    or self.gust_sigma_z)


class WindModel:
    """Wind velocity as a function of simulated time, advanced step by step."""

    _BLOCK = 4096

    def __init__(self, params: WindParams, dt: float, rng: np.random.Generator) -> None:
        self.params = params
        self._rng = rng
        self._a = math.exp(-dt / params.gust_tau_s)
        self._b = math.sqrt(1.0 - self._a * self._a)  # exact OU discretisation
        self._gust = [0.0, 0.0, 0.0]
        self._noise: list[float] = []
        self._i = 0
        self.velocity: tuple[float, float, float] = (params.steady_east, params.steady_north, 0.0)

    def _draw(self) -> float:
        if self._i >= len(self._noise):
            self._noise = self._rng.standard_normal(self._BLOCK).tolist()
            self._i = 0
        self._i += 1
        return self._noise[self._i - 1]

    def step(self) -> tuple[float, float, float]:
        """Advance one step; return the wind velocity (ENU m/s)."""
        P = self.params
        if P.calm:
            return self.velocity
        a, b, g = self._a, self._b, self._gust
        g[0] = a * g[0] + b * P.gust_sigma_xy * self._draw()
        g[1] = a * g[1] + b * P.gust_sigma_xy * self._draw()
        g[2] = a * g[2] + b * P.gust_sigma_z * self._draw()
        self.velocity = (P.steady_east + g[0], P.steady_north + g[1], g[2])
        return self.velocity
